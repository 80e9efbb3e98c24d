//! Bad input: every error is one screen naming file, line, column and field with what was
//! expected, exits with code 2 and leaves no output file.

use crate::common::*;

/// Runs `auv run bad.toml -o out.csv` on `scenario` (plus extra files) and returns stderr
/// after checking the exit code, the one-screen size and that nothing was written.
fn fails(scenario: &str, extra: &[(&str, &str)]) -> String {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), scenario).unwrap();
    for (name, text) in extra {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let mut before = files(dir.path());
    let o = run_in(dir.path(), &["run", "bad.toml", "-o", "out.csv"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr:\n{e}");
    assert!(e.lines().count() <= 24, "more than a screen:\n{e}");
    before.sort();
    assert_eq!(
        files(dir.path()),
        before,
        "no output or temporary file left:\n{e}"
    );
    e
}

fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "missing {p:?} in:\n{e}");
    }
}

const HEAD: &str = "vehicle = \"remus100\"\nduration_secs = 10.0\n";

#[test]
fn unknown_key_with_did_you_mean() {
    let e = fails(
        &format!("{HEAD}[integrator]\nmethod = \"rk4\"\nstep_sec = 0.02\n"),
        &[],
    );
    has(
        &e,
        &[
            "unknown field `step_sec`",
            "bad.toml:5:1",
            "field: integrator.step_sec",
            "expected: one of",
            "did you mean `step_secs`?",
        ],
    );
    let e = fails("vehicle = \"remus100\"\nduraton_secs = 10.0\n", &[]);
    has(&e, &["bad.toml:2:1", "did you mean `duration_secs`?"]);
}

#[test]
fn unknown_variant_and_wrong_type() {
    let e = fails(&format!("{HEAD}[integrator]\nmethod = \"rk5\"\n"), &[]);
    has(
        &e,
        &[
            "unknown variant `rk5`",
            "bad.toml:4:10",
            "field: integrator.method",
            "did you mean `rk4`?",
        ],
    );
    let e = fails("vehicle = \"remus100\"\nduration_secs = \"ten\"\n", &[]);
    has(
        &e,
        &[
            "invalid type: string \"ten\"",
            "bad.toml:2:17",
            "field: duration_secs",
            "expected: f64",
        ],
    );
}

#[test]
fn missing_field_names_its_table() {
    let e = fails("vehicle = \"remus100\"\n", &[]);
    has(
        &e,
        &[
            "missing field `duration_secs`",
            "bad.toml:1:1",
            "field: duration_secs",
        ],
    );
    let e = fails(
        &format!("{HEAD}[inputs.delta_r_deg.ramp]\nstart_secs = 1.0\nend_secs = 2.0\n"),
        &[],
    );
    has(
        &e,
        &[
            "missing field `to`",
            "bad.toml:3:1",
            "field: inputs.delta_r_deg.ramp.to",
            "[inputs.delta_r_deg.ramp]",
        ],
    );
}

#[test]
fn unknown_vehicle_and_unknown_input_channel() {
    let e = fails("vehicle = \"remus10\"\nduration_secs = 10.0\n", &[]);
    has(
        &e,
        &[
            "unknown vehicle `remus10`",
            "bad.toml:1:11",
            "field: vehicle",
            "did you mean `remus100`?",
        ],
    );
    let e = fails(&format!("{HEAD}[inputs]\ndelta_rr_deg = 5.0\n"), &[]);
    has(
        &e,
        &[
            "no input `delta_rr_deg`",
            "bad.toml:4:1",
            "field: inputs.delta_rr_deg",
            "`delta_r_deg`",
            "did you mean `delta_r_deg`?",
        ],
    );
    // A unit that does not fit the actuator.
    let e = fails(&format!("{HEAD}[inputs]\nn_deg = 5.0\n"), &[]);
    has(
        &e,
        &[
            "`n_deg` is a thruster (rev/s)",
            "bad.toml:4:1",
            "use `n` (rev/s) or `n_rpm`",
        ],
    );
}

#[test]
fn semantic_errors_point_at_the_value() {
    let e = fails(&format!("{HEAD}[output]\nrate_hz = -5.0\n"), &[]);
    has(
        &e,
        &[
            "-5 is invalid",
            "bad.toml:4:11",
            "field: output.rate_hz",
            "expected: a finite number > 0",
        ],
    );
    let e = fails(
        &format!(
            "{HEAD}[inputs]\ndelta_r_deg = {{ steps = [[0.0, 1.0], [2.0, 3.0], [1.0, 0.0]] }}\n"
        ),
        &[],
    );
    has(
        &e,
        &[
            "times must increase strictly: 1 s follows 2 s",
            "bad.toml:4:",
            "field: inputs.delta_r_deg.steps[2]",
        ],
    );
    let e = fails(&format!("{HEAD}[initial]\npsi = 0.1\npsi_deg = 5.0\n"), &[]);
    has(
        &e,
        &[
            "`psi` and `psi_deg` cannot both be given",
            "bad.toml:5:1",
            "field: initial.psi_deg",
        ],
    );
}

#[test]
fn non_physical_vehicle_parameter_maps_to_the_vehicle_file() {
    // A negative rudder time constant: Vehicle::new rejects it by table, index and key; the
    // CLI finds that key in the vehicle file.
    let veh = std::fs::read_to_string(root().join("vehicles/remus100.toml")).unwrap();
    let bad = veh.replacen("time_constant_s = 0.1\n", "time_constant_s = -0.1\n", 1);
    let line = bad
        .lines()
        .position(|l| l == "time_constant_s = -0.1")
        .unwrap()
        + 1;
    let e = fails(
        "vehicle = \"veh.toml\"\nduration_secs = 10.0\n",
        &[("veh.toml", &bad)],
    );
    has(
        &e,
        &[
            "vehicle veh.toml",
            "fins[0].time_constant_s = -0.1 is invalid",
            &format!("--> veh.toml:{line}:19"),
            "field: fins[0].time_constant_s",
            "expected: > 0",
        ],
    );
}

#[test]
fn bad_input_csv() {
    let scen = format!("{HEAD}[input_csv]\nfile = \"cmd.csv\"\n");
    let e = fails(
        &scen,
        &[(
            "cmd.csv",
            "t,delta_r_deg,n_rpm\n0,0,1000\n1,5,1000\n1,5,1200\n",
        )],
    );
    has(
        &e,
        &[
            "time is not increasing: t = 1 s follows t = 1 s",
            "cmd.csv:4:1",
            "field: column t",
            "expected: strictly increasing times",
        ],
    );
    let e = fails(&scen, &[("cmd.csv", "t,delta_r_deg,n_rpm\n")]);
    has(&e, &["header but no data rows", "cmd.csv:1:1"]);
    let e = fails(&scen, &[("cmd.csv", "")]);
    has(&e, &["the input CSV is empty", "cmd.csv"]);
    let e = fails(&scen, &[("cmd.csv", "t,delta_r_deg\n0,0\n1,abc\n")]);
    has(
        &e,
        &[
            "`abc` is not a number",
            "cmd.csv:3:3",
            "field: column delta_r_deg",
        ],
    );
    let e = fails(&scen, &[("cmd.csv", "time,delta_r\n0,0\n")]);
    has(&e, &["no `t` column", "cmd.csv:1:1"]);
    let e = fails(
        &format!("{HEAD}[input_csv]\nfile = \"cmd.csv\"\ncolumns = [\"delta_rr\"]\n"),
        &[("cmd.csv", "t,delta_r\n0,0\n")],
    );
    has(
        &e,
        &[
            "no output column `delta_rr`",
            "field: input_csv.columns[0]",
            "did you mean `delta_r`?",
        ],
    );
}

#[test]
fn subsystem_vehicle_without_steering_is_not_simulated_by_run() {
    // `auv run` simulates 6-DOF vehicles and the lumped steering model (HUGIN 4500); Gavia's
    // file holds the fin models only.
    let e = fails("vehicle = \"gavia\"\nduration_secs = 10.0\n", &[]);
    has(
        &e,
        &[
            "decoupled subsystem models",
            "no [steering] model",
            "gavia.toml",
        ],
    );
}

#[test]
fn missing_scenario_file_and_bad_output_name() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["run", "nope.toml"]);
    assert_eq!(o.status.code(), Some(2));
    has(&stderr(&o), &["nope.toml", "cannot read the file"]);
    let s = scenario("remus100_turn.toml");
    let o = run_in(dir.path(), &["run", s.to_str().unwrap(), "-o", "out.txt"]);
    assert_eq!(o.status.code(), Some(2));
    has(
        &stderr(&o),
        &[
            "out.txt",
            "expected: a file name ending in `.csv` or `.mcap`",
        ],
    );
    assert!(files(dir.path()).is_empty());
}
