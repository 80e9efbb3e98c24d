//! Vehicle logs in: readers of ROS 2 MCAP (CDR messages decoded from the schema the file
//! embeds), ROS 1 bags, the project's own JSON MCAP and topic CSV exports, and the map file
//! that turns their topics into the FORMATS.md columns on one time base.
//!
//! This crate does file input (it is at the edge, used by the `auv` command and the Python
//! module); it writes nothing. The result is a plain [`Table`] of `f64` columns, which the
//! front ends write as CSV or hand to identification.
//!
//! ```no_run
//! use auv_log::{LogPath, Map, Options, convert};
//! let src = std::fs::read_to_string("map.toml").unwrap();
//! let map = Map::parse(&src).unwrap();
//! let table = convert(&[LogPath::parse("run1.mcap")], &map, &src, &Options::default()).unwrap();
//! println!("{} rows of {:?}", table.t_secs.len(), table.names);
//! ```
#![warn(missing_docs)]
// Errors carry their context as values (file, topic, field, the fields there are, the map
// span) and occur once per run, never in a loop: their size costs nothing measurable.
#![allow(clippy::result_large_err)]

mod bag;
mod convert;
mod csv_log;
mod defaults;
mod error;
pub mod frames;
pub mod grid;
mod json;
pub mod map;
mod mcap_log;
pub mod msg;
mod source;

pub use convert::{Options, Report, Table, TopicReport, convert};
pub use csv_log::parse_time_ns;
pub use defaults::auv_mcap_map;
pub use error::{Error, Result};
pub use map::Map;
pub use source::{FileInfo, Format, LogPath, TopicInfo, detect};

use std::path::Path;

/// The topics of one log file (counts, rates, spans; with `fields`, the numeric fields of
/// each topic's definition).
pub fn inspect_file(path: &Path, fields: bool) -> Result<FileInfo> {
    match detect(path)? {
        Format::Mcap => mcap_log::inspect(path, fields),
        Format::Bag => bag::inspect(path, fields),
        Format::Csv => csv_log::inspect(&LogPath {
            path: path.to_path_buf(),
            topic: None,
        }),
    }
}

/// The topics of a log argument (a file, a CSV with `TOPIC=`, or a ROS 2 bag directory).
pub fn inspect(log: &LogPath, fields: bool) -> Result<Vec<FileInfo>> {
    let mut out = Vec::new();
    for path in source::expand(log)? {
        let mut info = inspect_file(&path, fields)?;
        if info.format == Format::Csv
            && let (Some(t), Some(first)) = (&log.topic, info.topics.first_mut())
        {
            first.topic = t.clone();
        }
        out.push(info);
    }
    Ok(out)
}
