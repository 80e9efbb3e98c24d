//! Vehicle logs in (issue 15): the readers and the map against fixtures written by the
//! `rosbags` package from closed-form signals (tests/data/logs/make_fixtures.py states
//! them). Every expected number below comes from those formulas and the REP 103 -> SNAME
//! rules, not from the code under test.
//!
//! Tolerances: values read on their own stamps pass through a few floating-point operations
//! (quaternion -> matrix -> atan2/asin, a pressure -> depth division), so they agree to
//! ~1e-15 relative; 1e-12 leaves a margin of 1000. Linear signals interpolated linearly are
//! exact up to the same rounding.

// auv_log::Error is large (it carries file, line and field context), as auv-log allows.
#![allow(clippy::result_large_err)]

use auv_log::{Error, LogPath, Map, Options, Table, convert};
use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;

const T0_NS: i64 = 1_700_000_000_000_000_000;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/logs")
        .join(name)
}

fn run(files: &[&str], map: &str) -> Result<Table, Error> {
    let m = Map::parse(map)?;
    let logs: Vec<LogPath> = files
        .iter()
        .map(|f| LogPath::parse(&fixture(f).to_string_lossy()))
        .collect();
    convert(&logs, &m, map, &Options::default())
}

fn col<'a>(t: &'a Table, name: &str) -> &'a [f64] {
    let i = t
        .names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", t.names));
    &t.columns[i]
}

/// Absolute seconds from T0 of each row.
fn abs_t(t: &Table) -> Vec<f64> {
    t.t_secs
        .iter()
        .map(|s| s + (t.t0_ns - T0_NS) as f64 / 1e9)
        .collect()
}

const SENSORS_MAP: &str = r#"
[time]
base = "/odom"

[position]
topic = "/odom"
field = "pose.pose.position"
frame = "enu"

[attitude]
topic = "/odom"
field = "pose.pose.orientation"
frame = "enu_flu"

[velocity]
topic = "/odom"
field = "twist.twist.linear"
frame = "flu"

[angular_velocity]
topic = "/imu"
field = "angular_velocity"
frame = "flu"

[wrench]
topic = "/wrench"
frame = "flu"

[columns.n]
topic = "/rpm"
field = "data"
unit = "rpm"

[columns.depth]
topic = "/pressure"
field = "fluid_pressure"
unit = "Pa"
density_kg_m3 = 1025.0
max_gap_secs = 0.5
"#;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The fixture's messages as SNAME columns, checked row by row (ROS 2 MCAP and ROS 1 bag).
#[test]
fn ros2_mcap_and_ros1_bag_give_the_sname_signals() {
    for file in ["sensors.mcap", "sensors.bag"] {
        let t = run(&[file], SENSORS_MAP).unwrap_or_else(|e| panic!("{file}: {e}"));
        // /rpm has no header: its log times (T0 + 3 ms) start the common span, so the
        // /odom stamps from 0.1 s to 2.0 s are the rows.
        let ts = abs_t(&t);
        assert_eq!(ts.len(), 20, "{file}");
        assert!(
            close(ts[0], 0.1, 1e-12) && close(ts[19], 2.0, 1e-12),
            "{file}: {ts:?}"
        );
        for (k, &s) in ts.iter().enumerate() {
            let chk = |name: &str, want: f64| {
                let got = col(&t, name)[k];
                assert!(
                    close(got, want, 1e-12),
                    "{file} t={s}: {name} = {got}, expected {want}"
                );
            };
            // ENU (2 + 0.5 t, -1 + 1.5 t, -3 - 0.1 t) -> NED (north, east, down).
            chk("x", -1.0 + 1.5 * s);
            chk("y", 2.0 + 0.5 * s);
            chk("z", 3.0 + 0.1 * s);
            // FLU roll, pitch, yaw about ENU -> phi = roll, theta = -pitch, psi = 90 deg - yaw
            // (unwrapped: continuous from its first value in (-pi, pi]).
            chk("phi", 0.1 * s.sin());
            chk("theta", -(0.05 + 0.02 * s));
            chk("psi", FRAC_PI_2 - (3.0 + 1.2 * s));
            // Body FLU -> FRD: y and z change sign.
            chk("u", 1.2);
            chk("v", -(0.1 + 0.05 * s));
            chk("w", 0.02);
            chk("p", 0.01);
            chk("q", 0.02);
            chk("r", -0.3);
            // The wrench (20 Hz, on the rows' stamps) held: FLU -> FRD.
            chk("X", 10.0 + s);
            chk("Y", -2.0);
            chk("Z", 3.0);
            chk("K", 0.1);
            chk("M", -0.2);
            chk("N", -0.5 * s);
            // /rpm at log times T0 + 125 j ms + 3 ms, held: the last one at or before the row.
            let j = ((s * 1000.0).round() as i64 - 3).div_euclid(125);
            chk("n", (1200.0 + 100.0 * 0.125 * j as f64) / 60.0);
            // Depth from pressure: linear in t, so interpolation is exact; no samples from
            // 0.75 s to 1.5 s, a gap longer than the column's 0.5 s limit: left missing.
            let d = col(&t, "depth")[k];
            if s > 0.75 + 1e-9 && s < 1.5 - 1e-9 {
                assert!(d.is_nan(), "{file} t={s}: depth {d} across the gap");
            } else {
                chk("depth", 3.0 + 0.1 * s);
            }
        }
        let rep = |topic: &str| {
            t.report
                .topics
                .iter()
                .find(|r| r.topic == topic)
                .unwrap()
                .clone()
        };
        assert_eq!(rep("/odom").stamps, "header stamps");
        assert_eq!(rep("/rpm").stamps, "log times (no header stamp)");
        assert_eq!(rep("/pressure").gaps, 0, "the default limit is 5 x 0.25 s");
        assert_eq!(rep("/wrench").messages, 41);
    }
}

#[test]
fn log_times_are_used_when_the_map_says_so() {
    let map = SENSORS_MAP.replace("base = \"/odom\"", "base = \"/odom\"\nstamps = \"log\"");
    let t = run(&["sensors.mcap"], &map).unwrap();
    // Log times are 7 ms after the stamps; /rpm's (3 ms) no longer start the span.
    let ts = abs_t(&t);
    assert!(close(ts[0], 0.007, 1e-12), "{ts:?}");
    assert_eq!(ts.len(), 21);
    assert!(t.report.topics.iter().all(|r| r.stamps == "log times"));
    // The samples are the same, 7 ms later: x at row k is still -1 + 1.5 (0.1 k).
    for (k, x) in col(&t, "x").iter().enumerate() {
        assert!(close(*x, -1.0 + 1.5 * 0.1 * k as f64, 1e-12));
    }
}

#[test]
fn duplicate_and_out_of_order_stamps_are_reported_and_sorted() {
    let map = r#"
[time]
base = "/pose"
[position]
topic = "/pose"
field = "pose.position"
frame = "enu"
"#;
    for file in ["sensors.mcap", "sensors.bag"] {
        let t = run(&[file], map).unwrap();
        let r = &t.report.topics[0];
        assert_eq!(
            (r.messages, r.out_of_order, r.duplicates),
            (12, 1, 1),
            "{file}"
        );
        assert_eq!(t.t_secs.len(), 11);
        for (k, x) in col(&t, "x").iter().enumerate() {
            let s = 0.2 * k as f64;
            assert!(close(*x, -1.0 + 1.5 * s, 1e-12), "{file} row {k}: {x}");
            assert!(close(t.t_secs[k], s, 1e-12));
        }
    }
}

/// A world-frame (ENU) velocity is rotated into the body by the attitude at each row.
#[test]
fn world_velocity_is_rotated_into_the_body_frame() {
    let map = r#"
[time]
base = "/odom"
[attitude]
topic = "/odom"
field = "pose.pose.orientation"
frame = "enu_flu"
[velocity]
topic = "/twist"
field = "twist.linear"
frame = "enu"
"#;
    let t = run(&["sensors.mcap"], map).unwrap();
    assert_eq!(
        t.t_secs.len(),
        21,
        "the /odom stamps over the span of /twist (0 to 2 s)"
    );
    for k in 0..t.t_secs.len() {
        let s = abs_t(&t)[k];
        // NED velocity of ENU (0.5, 1.5, -0.1), in the body by R^T with R = Rz Ry Rx of the
        // SNAME angles (written out here, independently of the crate's frames module).
        let (phi, th, psi) = (
            0.1 * s.sin(),
            -(0.05 + 0.02 * s),
            FRAC_PI_2 - (3.0 + 1.2 * s),
        );
        let (sf, cf, st, ct, sp, cp) = (
            phi.sin(),
            phi.cos(),
            th.sin(),
            th.cos(),
            psi.sin(),
            psi.cos(),
        );
        let r = [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ];
        let v = [1.5, 0.5, 0.1];
        for (c, name) in ["u", "v", "w"].iter().enumerate() {
            let want = r[0][c] * v[0] + r[1][c] * v[1] + r[2][c] * v[2];
            let got = col(&t, name)[k];
            assert!(close(got, want, 1e-12), "t={s} {name}: {got} vs {want}");
        }
    }
}

/// The issue's pool runs: two `rostopic echo -p` exports (navigation with Euler angles in
/// degrees, jittered and duplicated stamps; the wrench at 100 Hz), merged onto the nav stamps.
#[test]
fn rostopic_csv_exports_merge_onto_one_time_base() {
    let map = r#"
[time]
base = "nav"
[columns.x]
topic = "nav"
field = "position.x"
[columns.psi]
topic = "nav"
field = "orientation.z"
unit = "deg"
[columns.u]
topic = "nav"
field = "velocity.x"
[columns.X]
topic = "wrench"
field = "wrench.force.x"
[columns.N]
topic = "wrench"
field = "wrench.torque.z"
"#;
    let t = run(&["nav.csv", "wrench.csv"], map).unwrap();
    let nav = t.report.topics.iter().find(|r| r.topic == "nav").unwrap();
    assert_eq!(
        (nav.messages, nav.duplicates, nav.stamps.as_str()),
        (12, 1, "header stamps")
    );
    let jitter_ms = [0, 3, -2, 0, 4, 1, -3, 0, 2, 0, 0];
    assert_eq!(t.t_secs.len(), 11);
    for (k, &j) in jitter_ms.iter().enumerate() {
        let s = (50 * k as i64 + j) as f64 / 1000.0;
        assert!(close(abs_t(&t)[k], s, 1e-12));
        assert!(close(col(&t, "x")[k], 1.0 + s, 1e-12));
        // 170 deg + 40 deg/s, wrapped to (-180, 180] in the export, unwrapped here.
        assert!(close(
            col(&t, "psi")[k],
            (170.0 + 40.0 * s).to_radians(),
            1e-12
        ));
        assert!(close(col(&t, "u")[k], 1.0, 1e-15));
        // The wrench at 100 Hz, held: the last sample at or before the row.
        let i = (s * 100.0 + 1e-9).floor();
        assert!(close(col(&t, "X")[k], 5.0 + i / 100.0, 1e-12), "row {k}");
        assert!(close(col(&t, "N")[k], 0.25 * i, 1e-12), "row {k}");
    }
}

#[test]
fn a_rate_makes_a_uniform_grid_with_gaps_left_empty() {
    let map = r#"
[time]
rate_hz = 10.0
max_gap_secs = 0.3
[columns.depth]
topic = "/pressure"
field = "fluid_pressure"
unit = "kPa"
density_kg_m3 = 1025.0
"#;
    let t = run(&["sensors.mcap"], map).unwrap();
    assert_eq!(t.t_secs.len(), 21);
    let d = col(&t, "depth");
    for (k, s) in t.t_secs.iter().enumerate() {
        if *s > 0.75 && *s < 1.5 {
            assert!(d[k].is_nan(), "t={s}");
        } else {
            // Pa read as kPa: 1000 x the pressure, the surface subtracted in Pa.
            let p = 101325.0 + 1025.0 * 9.80665 * (3.0 + 0.1 * s);
            let want = (1000.0 * p - 101325.0) / (1025.0 * 9.80665);
            assert!(
                (d[k] - want).abs() <= 1e-9 * want,
                "t={s}: {} vs {want}",
                d[k]
            );
        }
    }
    assert_eq!(t.report.topics[0].gaps, 1);
}

fn expect_map_error(map: &str, key: &str, contains: &str) {
    let e = run(&["sensors.mcap"], map).expect_err("an error");
    let (k, span) = e
        .map_location()
        .unwrap_or_else(|| panic!("not a map error: {e}"));
    assert_eq!(k, key, "{e}");
    assert!(span.is_some(), "{e}: no position");
    assert!(e.to_string().contains(contains), "{e}");
}

#[test]
fn a_map_naming_a_missing_topic_or_field_says_which() {
    expect_map_error(
        "[columns.z]\ntopic = \"/depth\"\nfield = \"data\"\n",
        "columns.z.topic",
        "no log has topic `/depth`",
    );
    let e = run(
        &["sensors.mcap"],
        "[position]\ntopic = \"/odom\"\nfield = \"pose.pose.positon\"\nframe = \"enu\"\n",
    )
    .unwrap_err();
    let Error::MissingField {
        key, known, detail, ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(key, "position.field");
    assert!(known.contains(&"position".to_string()), "{known:?}");
    assert!(detail.contains("pose.pose.positon"), "{detail}");
    expect_map_error(
        "[columns.n]\ntopic = \"/rpm\"\nfield = \"data.x\"\n",
        "columns.n.field",
        "float64, it has no field `x`",
    );
    expect_map_error(
        "[columns.n]\ntopic = \"/odom\"\nfield = \"child_frame_id\"\n",
        "columns.n.field",
        "not a number",
    );
    expect_map_error(
        "[columns.n]\ntopic = \"/odom\"\nfield = \"pose.covariance[36]\"\n",
        "columns.n.field",
        "out of range",
    );
    // A named stamp field must exist (the default `header.stamp` may be absent).
    expect_map_error(
        "[topics.\"/rpm\"]\nstamp = \"header.stamp\"\n[columns.n]\ntopic = \"/rpm\"\nfield = \"data\"\n",
        "topics./rpm.stamp",
        "has no field `header`",
    );
}

#[test]
fn truncated_and_damaged_logs_are_errors() {
    for file in ["sensors.mcap", "sensors.bag"] {
        let bytes = std::fs::read(fixture(file)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(file);
        std::fs::write(&p, &bytes[..bytes.len() * 2 / 3]).unwrap();
        let m = Map::parse(SENSORS_MAP).unwrap();
        let e = convert(
            &[LogPath::parse(&p.to_string_lossy())],
            &m,
            SENSORS_MAP,
            &Options::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::Corrupt { .. }), "{file}: {e:?}");
        assert!(e.is_input());
    }
}

/// Hostile bytes: the fixtures with bytes overwritten at random (seeded) must give a table
/// or an error, never a panic (the process would abort in the CLI).
#[test]
fn damaged_bytes_never_panic() {
    let m = Map::parse(SENSORS_MAP).unwrap();
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let dir = tempfile::tempdir().unwrap();
    for file in ["sensors.mcap", "sensors.bag", "nav.csv"] {
        let bytes = std::fs::read(fixture(file)).unwrap();
        let p = dir.path().join(file);
        let mut errors = 0;
        for _ in 0..150 {
            let mut b = bytes.clone();
            for _ in 0..(1 + next() % 8) {
                let i = (next() as usize) % b.len();
                b[i] = next() as u8;
            }
            if next() % 4 == 0 {
                b.truncate((next() as usize) % b.len());
            }
            std::fs::write(&p, &b).unwrap();
            let r = std::panic::catch_unwind(|| {
                convert(
                    &[LogPath::parse(&p.to_string_lossy())],
                    &m,
                    SENSORS_MAP,
                    &Options::default(),
                )
            });
            match r {
                Ok(Ok(_)) => {}
                Ok(Err(_)) => errors += 1,
                Err(_) => panic!("{file}: the reader panicked on damaged bytes"),
            }
            let _ = std::panic::catch_unwind(|| auv_log::inspect_file(&p, true))
                .unwrap_or_else(|_| panic!("{file}: inspect panicked"));
        }
        assert!(errors > 0, "{file}: damage was never noticed");
    }
}

#[test]
fn inspect_lists_topics_types_counts_and_fields() {
    let info = auv_log::inspect_file(&fixture("sensors.mcap"), true).unwrap();
    let odom = info.topics.iter().find(|t| t.topic == "/odom").unwrap();
    assert_eq!(odom.schema, "nav_msgs/msg/Odometry");
    assert_eq!((odom.encoding.as_str(), odom.count), ("cdr", 21));
    assert_eq!(
        odom.span_ns,
        Some((T0_NS + 7_000_000, T0_NS + 2_007_000_000))
    );
    assert!(
        odom.fields
            .iter()
            .any(|(p, ty)| p == "pose.pose.orientation.w" && ty == "float64")
    );
    assert!(odom.fields.iter().any(|(p, _)| p == "header.stamp"));
    let bag = auv_log::inspect_file(&fixture("sensors.bag"), true).unwrap();
    let imu = bag.topics.iter().find(|t| t.topic == "/imu").unwrap();
    assert_eq!((imu.schema.as_str(), imu.count), ("sensor_msgs/Imu", 41));
    assert!(
        imu.fields
            .iter()
            .any(|(p, ty)| p == "header.stamp" && ty == "time")
    );
    for t in [
        "/odom",
        "/pose",
        "/twist",
        "/wrench",
        "/imu",
        "/pressure",
        "/rpm",
    ] {
        assert!(info.topics.iter().any(|x| x.topic == t), "{t}");
        assert!(bag.topics.iter().any(|x| x.topic == t), "{t}");
    }
}
