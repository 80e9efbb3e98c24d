//! The command examples of the docs, run as tests (trycmd): every ```` ```console ```` block of
//! the files below is a sequence of `$ auv ...` commands with their expected output (`[..]`
//! elides part of a line, `...` whole lines, `? 2` is the exit code). They run in order, in a
//! fresh directory that holds the shipped `scenarios/`, `vehicles/` and `examples/data/`, and
//! the docs' fixtures (`docs/fixtures/`), as a user's checkout would.
//!
//! A changed output shows as a diff naming the doc's line; mend the doc, not the test.

use std::path::Path;
use std::time::Duration;

/// Runs the console blocks of `docs/<name>.md`.
fn run_doc(name: &str) {
    let root = crate::common::root();
    let dir = tempfile::tempdir().unwrap();
    // trycmd runs `<name>.md` with `<name>.in/` as its working directory.
    let case = dir.path().join(format!("{name}.md"));
    std::fs::copy(root.join("docs").join(format!("{name}.md")), &case).unwrap();
    let cwd = dir.path().join(format!("{name}.in"));
    std::fs::create_dir_all(cwd.join("examples")).unwrap();
    for (from, to) in [
        ("scenarios", "scenarios"),
        ("vehicles", "vehicles"),
        ("examples/data", "examples/data"),
    ] {
        copy_dir(&root.join(from), &cwd.join(to));
    }
    copy_dir(&root.join("docs/fixtures"), &cwd);
    trycmd::TestCases::new()
        .register_bin("auv", Path::new(env!("CARGO_BIN_EXE_auv")))
        .timeout(Duration::from_secs(300))
        .case(&case)
        .run();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let path = entry.path();
        if path.is_dir() {
            copy_dir(&path, &to.join(entry.file_name()));
        } else {
            std::fs::copy(&path, to.join(entry.file_name())).unwrap();
        }
    }
}

#[test]
fn scenarios_md() {
    run_doc("scenarios");
}

#[test]
fn sweeps_md() {
    run_doc("sweeps");
}

#[test]
fn linearize_md() {
    run_doc("linearize");
}

#[test]
fn identification_md() {
    run_doc("identification");
}

#[test]
fn errors_md() {
    run_doc("errors");
}

#[test]
fn logs_md() {
    run_doc("logs");
}

#[test]
fn diagnosis_md() {
    run_doc("diagnosis");
}
