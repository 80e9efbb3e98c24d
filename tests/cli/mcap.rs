//! `auv run -o X.mcap`: what Foxglove needs (well-known schemas, JSON encoding, nanosecond
//! log times, frames) and exact agreement with the CSV of the same run.

use crate::common::*;
use serde_json::Value;
use std::collections::BTreeMap;

fn quat_to_euler(q: &Value) -> (f64, f64, f64) {
    let (x, y, z, w) = (
        q["x"].as_f64().unwrap(),
        q["y"].as_f64().unwrap(),
        q["z"].as_f64().unwrap(),
        q["w"].as_f64().unwrap(),
    );
    let phi = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let theta = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let psi = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (phi, theta, psi)
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

#[test]
fn mcap_has_foxglove_pose_and_round_trips_every_value() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("remus100_turn.toml");
    for out in ["t.csv", "t.mcap"] {
        let o = run_in(dir.path(), &["run", s.to_str().unwrap(), "-o", out, "-q"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let csv = Table::read(&dir.path().join("t.csv"));
    let bytes = std::fs::read(dir.path().join("t.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let mut topics = BTreeMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(ch.message_encoding, "json");
        serde_json::from_slice::<Value>(&schema.data).expect("the schema is JSON");
        topics.insert(ch.topic.clone(), schema.name.clone());
    }
    let expect: BTreeMap<String, String> = [
        ("/tf", "foxglove.FrameTransform"),
        ("/pose", "foxglove.PoseInFrame"),
        ("/path", "foxglove.PosesInFrame"),
        ("/state", "auv.State"),
        ("/input", "auv.Input"),
        ("/actuator", "auv.Actuator"),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(topics, expect, "no /setpoint without feedback loops");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, 60_000_000_000);

    let mut n_state = 0;
    let mut n_tf = 0;
    let mut path_len = 0;
    let row_of = |ns: u64| (ns / 20_000_000) as usize;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        // Log time is the simulation time in ns: 20 ms per sample at 50 Hz.
        assert_eq!(m.log_time, m.publish_time);
        match m.channel.topic.as_str() {
            "/state" => {
                let i = row_of(m.log_time);
                assert_eq!(m.log_time, i as u64 * 20_000_000);
                // Shortest round-trip decimals in both files: the values are identical.
                for name in [
                    "t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                ] {
                    assert_eq!(
                        v[name].as_f64().unwrap(),
                        csv.col(name)[i],
                        "{name} at row {i}"
                    );
                }
                assert!(
                    (v["psi_deg"].as_f64().unwrap() - csv.col("psi")[i].to_degrees()).abs() < 1e-12
                );
                n_state += 1;
            }
            "/input" | "/actuator" => {
                let i = row_of(m.log_time);
                for (k, val) in v.as_object().unwrap() {
                    assert_eq!(val.as_f64().unwrap(), csv.col(k)[i], "{k} at row {i}");
                }
            }
            "/tf" => {
                n_tf += 1;
                let i = row_of(m.log_time);
                assert_eq!(
                    v["timestamp"]["sec"].as_u64().unwrap() * 1_000_000_000
                        + v["timestamp"]["nsec"].as_u64().unwrap(),
                    m.log_time
                );
                match v["child_frame_id"].as_str().unwrap() {
                    "ned" => {
                        // world (ENU, Z up) <- ned: 180 deg about (1, 1, 0)/sqrt 2.
                        assert_eq!(v["parent_frame_id"], "world");
                        let r = &v["rotation"];
                        let h = std::f64::consts::FRAC_1_SQRT_2;
                        assert_eq!(
                            (
                                r["x"].as_f64(),
                                r["y"].as_f64(),
                                r["z"].as_f64(),
                                r["w"].as_f64()
                            ),
                            (Some(h), Some(h), Some(0.0), Some(0.0))
                        );
                    }
                    "body" => {
                        assert_eq!(v["parent_frame_id"], "ned");
                        let tr = &v["translation"];
                        assert_eq!(tr["x"].as_f64().unwrap(), csv.col("x")[i]);
                        assert_eq!(tr["y"].as_f64().unwrap(), csv.col("y")[i]);
                        assert_eq!(tr["z"].as_f64().unwrap(), csv.col("z")[i]);
                        // The quaternion is the ZYX Euler rotation: back to angles within 1e-12.
                        let (phi, theta, psi) = quat_to_euler(&v["rotation"]);
                        assert!((phi - csv.col("phi")[i]).abs() < 1e-12);
                        assert!((theta - csv.col("theta")[i]).abs() < 1e-12);
                        assert!(
                            wrap(psi - csv.col("psi")[i]).abs() < 1e-12,
                            "psi {psi} vs {}",
                            csv.col("psi")[i]
                        );
                    }
                    other => panic!("unexpected frame {other}"),
                }
            }
            "/pose" => {
                assert_eq!(v["frame_id"], "ned");
                let i = row_of(m.log_time);
                assert_eq!(
                    v["pose"]["position"]["x"].as_f64().unwrap(),
                    csv.col("x")[i]
                );
            }
            "/path" => {
                // The whole path at the start, so the 3D panel shows it from the first frame.
                assert_eq!(m.log_time, 0);
                let poses = v["poses"].as_array().unwrap();
                path_len = poses.len();
                assert_eq!(
                    poses.last().unwrap()["position"]["y"].as_f64().unwrap(),
                    csv.last("y")
                );
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(n_state, csv.rows);
    assert_eq!(n_tf, 2 * csv.rows);
    assert_eq!(path_len, csv.rows);
}
