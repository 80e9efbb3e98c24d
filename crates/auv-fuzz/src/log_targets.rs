//! Fuzz targets of the vehicle-log readers (`crates/auv-log`): MCAP, ROS 1 bags, topic CSVs
//! and the map file, each read the way `auv log convert` reads it
//! ([`auv_cli::commands::log::convert`], its errors rendered as the command prints them).
//!
//! A log case is written to a file (the readers take paths; the file is in `/dev/shm` where
//! there is one), its topics are listed as `auv log inspect --fields` lists them, and it is
//! converted: without a map when it is auv's own MCAP, else with a map made from what the
//! inspection found (up to four numeric fields of one topic as columns, the rows at that
//! topic's stamps or at 10 Hz), so that the message decoders and the time base are reached.
//! A converted table must be consistent: one value per row and column, times finite and
//! increasing. A map case is parsed and applied to three small committed logs.

use crate::Verdict;
use crate::targets::{base_dir, refused, text_of};
use arbitrary::Unstructured;
use auv_cli::commands::log::{convert, log_error};
use auv_log::{LogPath, Table};
use std::path::PathBuf;

/// MCAP (ROS 2 CDR, ROS 1, JSON channels; chunks plain, zstd, lz4).
pub fn log_mcap(data: &[u8]) -> Verdict {
    log_file(data, "case.mcap")
}

/// ROS 1 bag (v2.0; chunks plain, lz4, bz2).
pub fn log_bag(data: &[u8]) -> Verdict {
    log_file(data, "case.bag")
}

/// A topic CSV (`rostopic echo -p` export; topic `nav` from its file name).
pub fn log_csv(data: &[u8]) -> Verdict {
    log_file(data, "nav.csv")
}

/// A map file, applied to the committed logs `ros2_sensors.mcap`, `nav.csv` and
/// `wrench.csv` (topics `/odom`, `/imu`, `/wrench`, `/rpm`, `/pressure`, ..., `nav`,
/// `wrench`).
pub fn log_map(data: &[u8]) -> Verdict {
    if text_of(data).is_none() {
        return Verdict::Rejected; // read_source refuses non-UTF-8 with a diagnostic
    }
    let map = base_dir().join("map.toml");
    if std::fs::write(&map, data).is_err() {
        return Verdict::Finding("cannot write the map file".into());
    }
    let logs: Vec<LogPath> = map_logs()
        .iter()
        .map(|p| LogPath {
            path: p.clone(),
            topic: None,
        })
        .collect();
    converted(convert(&logs, Some(&map), None))
}

/// The logs the map target applies maps to, copied from the corpus (again when removed).
fn map_logs() -> Vec<PathBuf> {
    let dir = base_dir().join("logs");
    let root = crate::workspace_root().join("tests/fuzz/corpus");
    [
        "log_mcap/ros2_sensors.mcap",
        "log_csv/nav.csv",
        "log_csv/wrench.csv",
    ]
    .iter()
    .map(|rel| {
        let from = root.join(rel);
        let to = dir.join(from.file_name().unwrap_or_default());
        if !to.is_file() {
            let _ = std::fs::create_dir_all(&dir);
            let _ = std::fs::copy(&from, &to);
        }
        to
    })
    .collect()
}

fn log_file(data: &[u8], name: &str) -> Verdict {
    let path = base_dir().join(name);
    if std::fs::write(&path, data).is_err() {
        return Verdict::Finding("cannot write the log file".into());
    }
    let lp = LogPath {
        path: path.clone(),
        topic: None,
    };
    let infos = match auv_log::inspect(&lp, true) {
        Ok(i) => i,
        Err(e) => return refused(log_error(e, None)),
    };
    if auv_log::auv_mcap_map(&infos).is_some() {
        return converted(convert(std::slice::from_ref(&lp), None, None));
    }
    let Some(text) = generic_map(&infos, data) else {
        return Verdict::Accepted; // no numeric field to convert
    };
    let map = base_dir().join("generated_map.toml");
    if std::fs::write(&map, text).is_err() {
        return Verdict::Finding("cannot write the map file".into());
    }
    converted(convert(std::slice::from_ref(&lp), Some(&map), None))
}

/// A TOML string literal.
fn quoted(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// A map of up to four numeric fields of the first topic that has any, as columns `c0`..;
/// rows at that topic's stamps, or (by a bit of the input's hash) at 10 Hz.
fn generic_map(infos: &[auv_log::FileInfo], data: &[u8]) -> Option<String> {
    let topic = infos
        .iter()
        .flat_map(|f| &f.topics)
        .find(|t| !t.fields.is_empty())?;
    let hash = data
        .iter()
        .fold(0u32, |h, &b| h.wrapping_mul(31).wrapping_add(b.into()));
    let mut s = String::from("[time]\n");
    if hash & 1 == 0 {
        s.push_str(&format!("base = {}\n", quoted(&topic.topic)));
    } else {
        s.push_str("rate_hz = 10.0\n");
    }
    for (i, (field, _)) in topic.fields.iter().take(4).enumerate() {
        s.push_str(&format!(
            "[columns.c{i}]\ntopic = {}\nfield = {}\n",
            quoted(&topic.topic),
            quoted(field)
        ));
    }
    Some(s)
}

/// The verdict of a conversion: an input error is a refusal; a table must be consistent.
fn converted(r: auv_cli::diag::CliResult<Table>) -> Verdict {
    match r {
        Err(e) => refused(e),
        Ok(t) => match table_problem(&t) {
            Some(m) => Verdict::Finding(m),
            None => Verdict::Accepted,
        },
    }
}

/// What is wrong with a converted table, if anything: every column has one value per row,
/// and the times are finite and strictly increasing (the data CSV's rule, FORMATS.md).
fn table_problem(t: &Table) -> Option<String> {
    if t.columns.len() != t.names.len() {
        return Some(format!(
            "{} columns for {} names",
            t.columns.len(),
            t.names.len()
        ));
    }
    for (n, c) in t.names.iter().zip(&t.columns) {
        if c.len() != t.t_secs.len() {
            return Some(format!(
                "column {n} has {} values for {} rows",
                c.len(),
                t.t_secs.len()
            ));
        }
    }
    if let Some(k) = t.t_secs.iter().position(|s| !s.is_finite()) {
        return Some(format!("row {k} has t = {}", t.t_secs[k]));
    }
    if let Some(k) = t.t_secs.windows(2).position(|w| !(w[1] > w[0])) {
        return Some(format!(
            "t is not increasing at row {}: {} then {}",
            k + 1,
            t.t_secs[k],
            t.t_secs[k + 1]
        ));
    }
    None
}

/// Keys and tokens of the map file.
pub const MAP_KEYS: &[&str] = &[
    "[time]",
    "base",
    "stamps",
    "\"header\"",
    "\"log\"",
    "max_gap_secs",
    "origin",
    "\"start\"",
    "\"absolute\"",
    "rate_hz",
    "[position]",
    "[attitude]",
    "[velocity]",
    "[angular_velocity]",
    "[wrench]",
    "topic",
    "field",
    "frame",
    "\"enu\"",
    "\"ned\"",
    "\"enu_flu\"",
    "\"ned_frd\"",
    "\"flu\"",
    "\"frd\"",
    "components",
    "form",
    "\"euler\"",
    "unit",
    "\"deg\"",
    "\"rpm\"",
    "\"Pa\"",
    "\"kn\"",
    "force_unit",
    "torque_unit",
    "[columns.z]",
    "[columns.n]",
    "[columns.psi]",
    "[columns.delta_r]",
    "density_kg_m3",
    "surface_pa",
    "scale",
    "offset",
    "hold",
    "[topics.\"/rpm\"]",
    "stamp",
    "time_column",
    "time_unit",
    "\"ms\"",
    "\"/odom\"",
    "\"/imu\"",
    "\"/wrench\"",
    "\"/rpm\"",
    "\"/pressure\"",
    "\"nav\"",
    "\"wrench\"",
    "\"pose.pose.position\"",
    "\"pose.pose.orientation\"",
    "\"twist.twist.linear\"",
    "\"angular_velocity\"",
    "\"fluid_pressure\"",
    "\"data\"",
    "\"position\"",
    "\"orientation\"",
    "\"header.stamp\"",
    "\"a[3]\"",
    " = ",
    "\n",
    "[",
    "]",
    "\"",
    "inf",
    "nan",
    "-1e308",
];

/// Tokens of the binary log formats: magic numbers, record fields, compression names.
pub const LOG_TOKENS: &[&str] = &[
    "MCAP0\r\n",
    "#ROSBAG V2.0\n",
    "op=\u{5}",
    "compression=lz4",
    "compression=bz2",
    "compression=none",
    "size=",
    "index_pos=",
    "conn=",
    "topic=/odom",
    "message_definition=",
    "ros2msg",
    "cdr",
    "json",
    "zstd",
    "lz4",
    "float64 data\n",
    "float64[] x\n",
    "string s\n",
    "\u{0}\u{0}\u{0}\u{0}",
    "\u{0}\u{1}\u{0}\u{0}",
];

/// Tokens of topic CSVs.
pub const TOPIC_CSV_TOKENS: &[&str] = &[
    "%time",
    "field.",
    "field.header.stamp",
    "field.position.x",
    "field.data",
    "field.fin0",
    "1700000000000000000",
    "9223372036854775807",
    "-9223372036854775808",
    ",",
    "\n",
    "\r\n",
    "\"",
    "nan",
    "inf",
];

/// A map file over the committed logs' topics and fields.
pub fn gen_map(u: &mut Unstructured<'_>) -> Vec<u8> {
    const TABLES: &[&str] = &[
        "[time]",
        "[position]",
        "[attitude]",
        "[velocity]",
        "[angular_velocity]",
        "[wrench]",
        "[columns.z]",
        "[columns.n]",
        "[columns.psi]",
        "[columns.u]",
        "[columns.delta_r]",
        "[topics.\"/rpm\"]",
        "[topics.nav]",
    ];
    const KEYS: &[&str] = &[
        "base",
        "stamps",
        "max_gap_secs",
        "origin",
        "rate_hz",
        "topic",
        "field",
        "frame",
        "components",
        "form",
        "unit",
        "force_unit",
        "density_kg_m3",
        "surface_pa",
        "scale",
        "offset",
        "hold",
        "stamp",
        "time_column",
        "time_unit",
        "\"/odom\"",
        "\"/imu\"",
        "\"/wrench\"",
        "\"/rpm\"",
        "\"/pressure\"",
        "\"nav\"",
        "\"wrench\"",
        "\"pose.pose.position\"",
        "\"pose.pose.orientation\"",
        "\"twist.twist.linear\"",
        "\"fluid_pressure\"",
        "\"data\"",
        "\"position\"",
        "\"orientation\"",
        "\"velocity\"",
        "\"enu\"",
        "\"flu\"",
        "\"enu_flu\"",
        "\"deg\"",
        "\"Pa\"",
        "\"rpm\"",
        "\"log\"",
    ];
    crate::generate::toml_doc(u, &["[time]", "base = \"/odom\""], TABLES, KEYS)
}
