//! The errors of reading vehicle logs and map files. Variants carry the values a message needs
//! (file, topic, field, line, the map key and its byte span), not prose.

use std::ops::Range;
use std::path::PathBuf;

/// Result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong reading logs and maps. Every variant is bad input (the CLI
/// exits 2) except [`Error::Io`] (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system could not read a file.
    #[error("{}: cannot read the file: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A file named on the command line does not exist or is not a file.
    #[error("{}: no such file", file.display())]
    NoSuchFile {
        /// The file.
        file: PathBuf,
    },
    /// A file whose format is none of the supported log formats.
    #[error("{}: not a vehicle log this tool reads ({what})", file.display())]
    UnknownFormat {
        /// The file.
        file: PathBuf,
        /// What was found instead.
        what: String,
    },
    /// The file is damaged or cut short (a truncated MCAP or bag, a bad record).
    #[error("{}: the log is damaged or truncated: {detail}", file.display())]
    Corrupt {
        /// The file.
        file: PathBuf,
        /// What the reader found.
        detail: String,
    },
    /// A message of a mapped topic could not be decoded with its schema.
    #[error("{}: topic `{topic}`: message {index} cannot be decoded: {detail}", file.display())]
    BadMessage {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// 0-based index of the message on its topic.
        index: u64,
        /// What the decoder found.
        detail: String,
    },
    /// A mapped topic's schema (message definition) cannot be used.
    #[error("{}: topic `{topic}` ({schema}): {detail}", file.display())]
    BadSchema {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// The schema (message type) name.
        schema: String,
        /// What is wrong with it.
        detail: String,
    },
    /// A mapped topic uses a message or schema encoding this reader does not decode.
    #[error(
        "{}: topic `{topic}` has schema encoding `{schema_encoding}` and message encoding \
         `{message_encoding}`, which this reader does not decode",
        file.display()
    )]
    UnsupportedEncoding {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// The schema encoding (`ros2msg`, `protobuf`, ...).
        schema_encoding: String,
        /// The message encoding (`cdr`, `json`, ...).
        message_encoding: String,
    },
    /// A line of a CSV log is malformed.
    #[error("{}:{line}: {detail}", file.display())]
    BadCsv {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column (field index), 0 when unknown.
        column: usize,
        /// What is wrong.
        detail: String,
    },
    /// The map file is not valid TOML or does not fit the map's layout (unknown keys, wrong
    /// types, missing keys).
    #[error("map: {0}")]
    MapToml(#[source] toml::de::Error),
    /// A value of the map file is wrong (its key and byte span say where).
    #[error("map: `{key}`: {detail}")]
    Map {
        /// Dotted key of the map (`columns.z.unit`).
        key: String,
        /// Byte span of the key's value in the map text, when known.
        span: Option<Range<usize>>,
        /// What is wrong.
        detail: String,
        /// What was expected.
        expected: Option<String>,
    },
    /// The map names a topic no given log has.
    #[error("map: `{key}`: no log has topic `{topic}`")]
    MissingTopic {
        /// Dotted key of the map.
        key: String,
        /// Byte span of the key's value in the map text, when known.
        span: Option<Range<usize>>,
        /// The topic.
        topic: String,
        /// The topics the logs have.
        known: Vec<String>,
    },
    /// The map names a field a topic's messages do not have, or one that is not a number.
    #[error("map: `{key}`: topic `{topic}` ({schema}) {detail}")]
    MissingField {
        /// Dotted key of the map.
        key: String,
        /// Byte span of the key's value in the map text, when known.
        span: Option<Range<usize>>,
        /// The topic.
        topic: String,
        /// Its message type.
        schema: String,
        /// The field path.
        field: String,
        /// What is wrong (`has no field `x``, `field `x` is a string, not a number`).
        detail: String,
        /// The fields available at the level where the path failed.
        known: Vec<String>,
    },
    /// A mapped topic has no message in the logs (or none in the time span).
    #[error("topic `{topic}` has no messages")]
    NoMessages {
        /// The topic.
        topic: String,
    },
    /// The mapped topics do not overlap in time: there is no row to write.
    #[error("the mapped topics have no common time span ({detail})")]
    NoOverlap {
        /// The spans.
        detail: String,
    },
    /// Two rows of the time base are not distinct in seconds (stamps a few ns apart far from
    /// the origin, or a span beyond the 64-bit nanosecond range).
    #[error(
        "the time base ({base}) has rows {row} and {next} at t = {t_secs} s and {t_next_secs} s: \
         not increasing in seconds (stamps spanning more than 292 years, or closer than the \
         resolution of a double at that time); set [time] rate_hz or check the stamps"
    )]
    BadTimeBase {
        /// How the time base was chosen.
        base: String,
        /// 0-based row.
        row: usize,
        /// The next row.
        next: usize,
        /// Its time, s.
        t_secs: f64,
        /// The next row's time, s.
        t_next_secs: f64,
    },
}

impl Error {
    /// True for errors in the user's input (exit code 2): everything but [`Error::Io`].
    pub fn is_input(&self) -> bool {
        !matches!(self, Error::Io { .. })
    }

    /// The map key and span this error points at, if it is an error of the map.
    pub fn map_location(&self) -> Option<(&str, Option<Range<usize>>)> {
        match self {
            Error::Map { key, span, .. }
            | Error::MissingTopic { key, span, .. }
            | Error::MissingField { key, span, .. } => Some((key, span.clone())),
            _ => None,
        }
    }
}
