//! `auv log inspect`, `auv log convert` and logs with `--map` in `auv ident` end to end: the
//! committed ROS 2 MCAP fixture (tests/data/logs, written by rosbags), the CLI's own MCAP, and
//! bad logs, which exit 2 with the reason and write nothing.

use crate::common::{Table, root, run_in, scenario, stderr};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    root().join("tests/data/logs").join(name)
}

const MAP: &str = r#"[time]
base = "/odom"

[position]
topic = "/odom"
field = "pose.pose.position"
frame = "enu"

[attitude]
topic = "/odom"
field = "pose.pose.orientation"
frame = "enu_flu"

[columns.n]
topic = "/rpm"
field = "data"
unit = "rpm"
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn inspect_lists_topics_with_types_counts_and_rates() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture("sensors.mcap");
    let o = run_in(dir.path(), &["log", "inspect", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.contains("/odom"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains("nav_msgs/msg/Odometry") && line.contains(" 21 "),
        "{line}"
    );
    assert!(line.contains("10.00"), "10 Hz: {line}");
    let o = run_in(
        dir.path(),
        &["log", "inspect", "--fields", f.to_str().unwrap()],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("pose.pose.orientation.w  (float64)"), "{out}");
}

#[test]
fn convert_writes_the_formats_csv() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "map.toml", MAP);
    let f = fixture("sensors.mcap");
    let o = run_in(
        dir.path(),
        &[
            "log",
            "convert",
            f.to_str().unwrap(),
            "--map",
            "map.toml",
            "-o",
            "out.csv",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("/rpm: 17 messages, log times (no header stamp)"),
        "{out}"
    );
    let t = Table::read(&dir.path().join("out.csv"));
    assert_eq!(t.names, ["t", "x", "y", "z", "phi", "theta", "psi", "n"]);
    // Rows from 0.1 s (the first /rpm log time, 3 ms, starts the span) to 2.0 s; t from 0.
    assert_eq!(t.rows, 20);
    assert_eq!(t.col("t")[0], 0.0);
    // x (north) = ENU y = -1 + 1.5 t_abs, t_abs = t + 0.1.
    let x = t.at("x", 0.5);
    assert!((x - (-1.0 + 1.5 * 0.6)).abs() < 1e-12, "{x}");
}

fn expect_bad(dir: &Path, args: &[&str], needle: &str) {
    let o = run_in(dir, args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: expected `{needle}` in\n{err}"
    );
    let left: Vec<String> = crate::common::files(dir)
        .into_iter()
        .filter(|f| f.contains("out"))
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn bad_logs_and_maps_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "map.toml", MAP);
    // A truncated MCAP.
    let bytes = std::fs::read(fixture("sensors.mcap")).unwrap();
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    expect_bad(
        d,
        &[
            "log", "convert", "cut.mcap", "--map", "map.toml", "-o", "out.csv",
        ],
        "truncated",
    );
    // A map naming a topic the log does not have: the map's line and column, and a hint.
    write(
        d,
        "typo.toml",
        &MAP.replace("topic = \"/rpm\"", "topic = \"/rpn\""),
    );
    let f = fixture("sensors.mcap");
    let f = f.to_str().unwrap();
    expect_bad(
        d,
        &["log", "convert", f, "--map", "typo.toml", "-o", "out.csv"],
        "no log has topic `/rpn`",
    );
    let o = run_in(
        d,
        &["log", "convert", f, "--map", "typo.toml", "-o", "out.csv"],
    );
    let err = stderr(&o);
    assert!(err.contains("typo.toml:15:9"), "{err}");
    assert!(err.contains("did you mean `/rpm`?"), "{err}");
    // A field the message does not have, with the fields it has.
    write(
        d,
        "field.toml",
        &MAP.replace("pose.pose.position", "pose.pose.positon"),
    );
    expect_bad(
        d,
        &["log", "convert", f, "--map", "field.toml", "-o", "out.csv"],
        "has no field `pose.pose.positon`",
    );
    let o = run_in(
        d,
        &["log", "convert", f, "--map", "field.toml", "-o", "out.csv"],
    );
    let err = stderr(&o);
    assert!(
        err.contains("field.toml:6:9") && err.contains("did you mean `position`?"),
        "{err}"
    );
    // An unknown key of the map.
    write(
        d,
        "key.toml",
        &MAP.replace("frame = \"enu\"", "frme = \"enu\""),
    );
    expect_bad(
        d,
        &["log", "convert", f, "--map", "key.toml", "-o", "out.csv"],
        "unknown field `frme`",
    );
    // Schemas this reader cannot use: a protobuf channel, and a ROS 2 definition that uses a
    // type it does not define.
    unknown_schema_mcap(&d.join("proto.mcap"), "protobuf", "protobuf", b"\x0a\x00");
    unknown_schema_mcap(
        &d.join("undef.mcap"),
        "ros2msg",
        "cdr",
        b"geometry_msgs/Point p\nfloat64 data\n",
    );
    write(
        d,
        "one.toml",
        "[columns.n]\ntopic = \"/rpm\"\nfield = \"data\"\n",
    );
    expect_bad(
        d,
        &[
            "log",
            "convert",
            "proto.mcap",
            "--map",
            "one.toml",
            "-o",
            "out.csv",
        ],
        "schema encoding `protobuf`",
    );
    expect_bad(
        d,
        &[
            "log",
            "convert",
            "undef.mcap",
            "--map",
            "one.toml",
            "-o",
            "out.csv",
        ],
        "uses type `geometry_msgs/Point`, which the log's message definition does not define",
    );
    // Not a log at all, and a missing file.
    write(d, "notes.bin", "\u{1}\u{2}\u{3}");
    expect_bad(
        d,
        &[
            "log",
            "convert",
            "notes.bin",
            "--map",
            "map.toml",
            "-o",
            "out.csv",
        ],
        "not a vehicle log",
    );
    expect_bad(
        d,
        &[
            "log",
            "convert",
            "nope.mcap",
            "--map",
            "map.toml",
            "-o",
            "out.csv",
        ],
        "no such file",
    );
}

/// An MCAP with one `/rpm` channel of the given encodings and one message.
fn unknown_schema_mcap(path: &Path, schema_encoding: &str, message_encoding: &str, schema: &[u8]) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::Writer::new(f).unwrap();
    let s = w
        .add_schema("test/msg/Odd", schema_encoding, schema)
        .unwrap();
    let c = w
        .add_channel(s, "/rpm", message_encoding, &Default::default())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: c,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        },
        &[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    )
    .unwrap();
    w.finish().unwrap();
}

/// The CLI's own MCAP converts back without a map: the same numbers as its CSV (states to
/// the last bit, JSON numbers are written shortest-round-trip; `t` from integer-ns log times,
/// to 0.5 ns).
#[test]
fn auv_mcap_converts_back_to_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scenario("remus100_zigzag.toml");
    let sc = sc.to_str().unwrap();
    for out in ["run.csv", "run.mcap"] {
        let o = run_in(d, &["run", sc, "-o", out]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = run_in(d, &["log", "convert", "run.mcap", "-o", "back.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = Table::read(&d.join("run.csv"));
    let b = Table::read(&d.join("back.csv"));
    assert_eq!(a.rows, b.rows);
    for n in &a.names {
        let (x, y) = (a.col(n), b.col(n));
        let tol = if n == "t" { 1e-9 } else { 1e-12 };
        for k in 0..a.rows {
            let scale = x[k].abs().max(1.0);
            assert!(
                (x[k] - y[k]).abs() <= tol * scale,
                "{n}[{k}]: {} vs {}",
                x[k],
                y[k]
            );
        }
    }
    // `auv ident` reads the same log with a map: the same fit as from the CSV.
    let map = "[time]\nbase = \"/state\"\nstamps = \"log\"\n\
               [columns.v]\ntopic = \"/state\"\nfield = \"v\"\n\
               [columns.r]\ntopic = \"/state\"\nfield = \"r\"\n\
               [columns.u]\ntopic = \"/state\"\nfield = \"u\"\n\
               [columns.psi]\ntopic = \"/state\"\nfield = \"psi\"\n\
               [columns.delta_r]\ntopic = \"/input\"\nfield = \"delta_r\"\n";
    write(d, "m.toml", map);
    let fit = |args: &[&str]| {
        let o = run_in(d, args);
        assert!(o.status.success(), "{}", stderr(&o));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("r.json")).unwrap()).unwrap();
        j["params"]["a22"].as_f64().unwrap()
    };
    let from_csv = fit(&[
        "ident", "run.csv", "--model", "steering", "--json", "r.json",
    ]);
    let from_log = fit(&[
        "ident", "run.mcap", "--map", "m.toml", "--model", "steering", "--json", "r.json",
    ]);
    assert!(
        (from_csv - from_log).abs() <= 1e-6 * from_csv.abs(),
        "{from_csv} vs {from_log}"
    );
}
