//! What every log reader does: list a file's topics, and stream the wanted fields of the
//! wanted topics into a [`Sink`], message by message.

use crate::error::{Error, Result};
use crate::msg::{Definition, Dialect, Plan, Want};
use std::path::{Path, PathBuf};

/// A log file and, for a CSV log, the topic name it stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogPath {
    /// The file (or a ROS 2 bag directory).
    pub path: PathBuf,
    /// The topic of a CSV log (default: its file name without the extension).
    pub topic: Option<String>,
}

impl LogPath {
    /// `PATH` or, for a CSV log, `TOPIC=PATH` (a path that exists as given wins).
    pub fn parse(arg: &str) -> Self {
        if !Path::new(arg).exists()
            && let Some((topic, path)) = arg.split_once('=')
            && !topic.is_empty()
        {
            return Self {
                path: PathBuf::from(path),
                topic: Some(topic.to_string()),
            };
        }
        Self {
            path: PathBuf::from(arg),
            topic: None,
        }
    }
}

/// The formats this crate reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// MCAP (ROS 2 CDR, ROS 1 or JSON messages).
    Mcap,
    /// ROS 1 bag (v2.0).
    Bag,
    /// A CSV export of one topic (`rostopic echo -p`) or a plain CSV.
    Csv,
}

impl Format {
    /// A name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Format::Mcap => "MCAP",
            Format::Bag => "ROS 1 bag",
            Format::Csv => "CSV",
        }
    }
}

/// One topic of a log, for `auv log inspect`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Topic name.
    pub topic: String,
    /// Message type (`nav_msgs/msg/Odometry`; `csv` for a CSV log).
    pub schema: String,
    /// Message encoding (`cdr`, `ros1`, `json`, `csv`).
    pub encoding: String,
    /// Number of messages.
    pub count: u64,
    /// First and last log time, ns since the epoch (for a CSV: its time column).
    pub span_ns: Option<(i64, i64)>,
    /// Numeric fields (path, type) from the definition, when it could be read.
    pub fields: Vec<(String, String)>,
}

/// A log's topics.
#[derive(Debug, Clone, PartialEq)]
pub struct FileInfo {
    /// The file.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Its topics, in order of first appearance.
    pub topics: Vec<TopicInfo>,
}

/// The fields wanted from one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Topic.
    pub topic: String,
    /// Field paths and what each must be; slot `i` of [`Sink::sample`] is `wants[i]`.
    pub wants: Vec<(String, Want)>,
    /// The map key that asked for each want (for errors).
    pub keys: Vec<String>,
    /// The stamp field (`header.stamp`) when the map reads header stamps; `None`: log times.
    pub stamp: Option<String>,
    /// The map key of the stamp choice (for errors).
    pub stamp_key: String,
    /// True when the stamp is the map's default `header.stamp` (a topic without it falls
    /// back to log times, and the report says so); false when the map names the field.
    pub stamp_optional: bool,
    /// CSV logs: the column of the log time.
    pub time_column: Option<String>,
    /// ns per unit of an integer stamp field or CSV time column, when the map says.
    pub time_unit_ns: Option<i64>,
}

impl Request {
    /// The wants with the stamp (a time) appended last, when there is one.
    pub(crate) fn all_wants(&self) -> Vec<(String, Want)> {
        let mut w = self.wants.clone();
        if let Some(s) = &self.stamp {
            w.push((s.clone(), Want::Time));
        }
        w
    }
}

/// Receives the decoded messages.
pub trait Sink {
    /// One message of request `request`, logged at `log_ns`; `nums[i]`/`times[i]` hold want
    /// `i` (numbers as `f64`, NaN when missing; times in ns, or `None` when the topic has
    /// no stamp field and the log time stands in).
    fn sample(&mut self, request: usize, log_ns: i64, nums: &[f64], stamp_ns: Option<i64>);

    /// The stamp of request `request` is not in the log's messages: log times stand in.
    fn no_stamp(&mut self, request: usize);
}

/// Tells the format from the first bytes (and a CSV by its extension or first line).
pub fn detect(path: &Path) -> Result<Format> {
    use std::io::Read;
    if path.is_dir() {
        return Ok(Format::Mcap);
    }
    let mut f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut head = [0u8; 16];
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io_err(path, e)),
        }
    }
    let head = &head[..n];
    if head.starts_with(mcap::MAGIC) {
        return Ok(Format::Mcap);
    }
    if head.starts_with(b"#ROSBAG V2.0\n") {
        return Ok(Format::Bag);
    }
    if head.starts_with(b"#ROSBAG") {
        return Err(Error::UnknownFormat {
            file: path.to_path_buf(),
            what: "a ROS bag of another version than 2.0".into(),
        });
    }
    if head.starts_with(b"SQLite format 3") {
        return Err(Error::UnknownFormat {
            file: path.to_path_buf(),
            what: "a ROS 2 bag in SQLite storage (.db3); record with `--storage mcap`, or convert with `ros2 bag convert`".into(),
        });
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "csv" || ext == "txt" || std::str::from_utf8(head).is_ok_and(|s| s.contains(',')) {
        return Ok(Format::Csv);
    }
    Err(Error::UnknownFormat {
        file: path.to_path_buf(),
        what: if n == 0 {
            "an empty file".into()
        } else {
            "neither MCAP, a ROS 1 bag nor CSV".into()
        },
    })
}

/// The files of a log argument: a file, or the `.mcap` files of a ROS 2 bag directory.
pub fn expand(lp: &LogPath) -> Result<Vec<PathBuf>> {
    let p = &lp.path;
    if p.is_dir() {
        let rd = std::fs::read_dir(p).map_err(|e| io_err(p, e))?;
        let mut files: Vec<PathBuf> = Vec::new();
        let mut db3 = false;
        for entry in rd {
            let entry = entry.map_err(|e| io_err(p, e))?;
            let f = entry.path();
            match f.extension().and_then(|e| e.to_str()) {
                Some("mcap") => files.push(f),
                Some("db3") => db3 = true,
                _ => {}
            }
        }
        files.sort();
        if files.is_empty() {
            return Err(Error::UnknownFormat {
                file: p.clone(),
                what: if db3 {
                    "a ROS 2 bag in SQLite storage (.db3); record with `--storage mcap`, or convert with `ros2 bag convert`".into()
                } else {
                    "a directory without .mcap files".into()
                },
            });
        }
        return Ok(files);
    }
    if !p.is_file() {
        return Err(Error::NoSuchFile { file: p.clone() });
    }
    Ok(vec![p.clone()])
}

pub(crate) fn io_err(path: &Path, e: std::io::Error) -> Error {
    if e.kind() == std::io::ErrorKind::NotFound {
        Error::NoSuchFile {
            file: path.to_path_buf(),
        }
    } else {
        Error::Io {
            file: path.to_path_buf(),
            source: e,
        }
    }
}

/// A decoder of one topic's messages in one file.
pub(crate) enum Decoder {
    /// ROS 1 or ROS 2 messages from their definition.
    Ros(Plan),
    /// JSON messages: the wanted paths.
    Json(crate::json::JsonPlan),
}

impl Decoder {
    /// A decoder for ROS messages of type `schema` with definition `text`; field errors name
    /// the map key of the want.
    pub(crate) fn ros(
        file: &Path,
        req: &Request,
        schema: &str,
        text: &[u8],
        dialect: Dialect,
    ) -> Result<(Decoder, bool)> {
        let bad = |detail: String| Error::BadSchema {
            file: file.to_path_buf(),
            topic: req.topic.clone(),
            schema: schema.to_string(),
            detail,
        };
        let text =
            std::str::from_utf8(text).map_err(|_| bad("the definition is not UTF-8".into()))?;
        let def = Definition::parse(schema, text, dialect).map_err(bad)?;
        compile_with_stamp(req, schema, |wants| def.compile(wants))
            .map(|(p, s)| (Decoder::Ros(p), s))
    }

    /// Decodes one message into the slots.
    pub(crate) fn decode(
        &self,
        data: &[u8],
        nums: &mut [f64],
        times: &mut [i64],
    ) -> Result<(), String> {
        match self {
            Decoder::Ros(p) => p.decode(data, nums, times),
            Decoder::Json(j) => j.decode(data, nums, times),
        }
    }
}

/// Compiles the request's wants (and its stamp, last) with `compile`; when the map's
/// default `header.stamp` is not in the messages, compiles without it and says so (`false`).
pub(crate) fn compile_with_stamp<P>(
    req: &Request,
    schema: &str,
    compile: impl Fn(&[(String, Want)]) -> Result<P, crate::msg::PathError>,
) -> Result<(P, bool)> {
    let field_err = |e: crate::msg::PathError| {
        let (key, field) = match req.wants.get(e.want) {
            Some(w) => (
                req.keys.get(e.want).cloned().unwrap_or_default(),
                w.0.clone(),
            ),
            None => (req.stamp_key.clone(), req.stamp.clone().unwrap_or_default()),
        };
        Error::MissingField {
            key,
            span: None,
            topic: req.topic.clone(),
            schema: schema.to_string(),
            field,
            detail: e.detail,
            known: e.known,
        }
    };
    let all = req.all_wants();
    match compile(&all) {
        Ok(p) => Ok((p, req.stamp.is_some())),
        Err(e) if req.stamp_optional && req.stamp.is_some() && e.want == req.wants.len() => {
            let p = compile(&req.wants).map_err(field_err)?;
            Ok((p, false))
        }
        Err(e) => Err(field_err(e)),
    }
}

impl Decoder {
    fn raw_time(&self, i: usize) -> bool {
        match self {
            Decoder::Ros(p) => p.raw_time(i),
            Decoder::Json(j) => j.raw_time(i),
        }
    }
}

/// A mapped topic being read from one file: its decoder and buffers.
pub(crate) struct Active {
    /// Index of the request.
    pub req: usize,
    dec: Decoder,
    has_stamp: bool,
    n_wants: usize,
    unit_ns: i64,
    count: u64,
    nums: Vec<f64>,
    times: Vec<i64>,
}

impl Active {
    /// Starts reading request `req_idx` with `dec`; `has_stamp` when its plan reads the stamp.
    pub(crate) fn new(req_idx: usize, req: &Request, dec: Decoder, has_stamp: bool) -> Self {
        let n = req.wants.len() + 1;
        Self {
            req: req_idx,
            dec,
            has_stamp,
            n_wants: req.wants.len(),
            unit_ns: req.time_unit_ns.unwrap_or(1),
            count: 0,
            nums: vec![f64::NAN; n],
            times: vec![0; n],
        }
    }

    /// Decodes one message and hands it to the sink.
    pub(crate) fn message(
        &mut self,
        file: &Path,
        topic: &str,
        log_ns: i64,
        data: &[u8],
        sink: &mut dyn Sink,
    ) -> Result<()> {
        self.nums.fill(f64::NAN);
        self.times.fill(0);
        self.dec
            .decode(data, &mut self.nums, &mut self.times)
            .map_err(|detail| Error::BadMessage {
                file: file.to_path_buf(),
                topic: topic.to_string(),
                index: self.count,
                detail,
            })?;
        self.count += 1;
        let stamp = if self.has_stamp {
            let k = self.n_wants;
            let raw = self.times[k];
            Some(if self.dec.raw_time(k) {
                raw.saturating_mul(self.unit_ns)
            } else {
                raw
            })
        } else {
            None
        };
        sink.sample(self.req, log_ns, &self.nums[..self.n_wants], stamp);
        Ok(())
    }
}
