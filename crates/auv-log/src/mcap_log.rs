//! MCAP logs, read as a stream (the `mcap` crate's sans-I/O linear reader, fed 1 MiB at a
//! time): ROS 2 messages (`ros2msg` schema, CDR), ROS 1 messages (`ros1msg`, `ros1`) and
//! JSON messages (the project's own `auv run -o x.mcap`, Foxglove JSON). Memory holds one
//! record at a time, whatever the file's size.

use crate::error::{Error, Result};
use crate::json::JsonPlan;
use crate::msg::{Definition, Dialect};
use crate::source::{
    Active, Decoder, FileInfo, Format, Request, Sink, TopicInfo, compile_with_stamp, io_err,
};
use mcap::records::{Record, op};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// Bytes handed to the reader per read.
const READ_SIZE: usize = 1 << 20;
/// Largest record (and decompressed message) accepted; a length beyond it is corruption.
const RECORD_LIMIT: usize = 256 << 20;

struct Schema {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// Walks every record of the file, handing each to `f`.
fn walk(path: &Path, mut f: impl FnMut(Record<'_>) -> Result<()>) -> Result<()> {
    let mut file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let corrupt = |e: mcap::McapError| Error::Corrupt {
        file: path.to_path_buf(),
        detail: match e {
            mcap::McapError::UnexpectedEof => {
                "the file ends in the middle of a record (truncated?)".into()
            }
            e => e.to_string(),
        },
    };
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(RECORD_LIMIT),
    );
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need.clamp(1, READ_SIZE));
                let n = loop {
                    match file.read(buf) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => return Err(io_err(path, e)),
                    }
                };
                reader.notify_read(n);
            }
            LinearReadEvent::Record { opcode, data } => {
                // Only the records this reader uses are parsed, and only once their declared
                // string lengths are known to fit in the record: the `mcap` crate reserves a
                // string's declared length (up to 4 GiB) before it reads it.
                if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
                    continue;
                }
                check_lengths(opcode, data).map_err(|detail| Error::Corrupt {
                    file: path.to_path_buf(),
                    detail,
                })?;
                let rec = mcap::parse_record(opcode, data).map_err(corrupt)?;
                f(rec)?;
            }
        }
    }
    Ok(())
}

/// Checks that every length-prefixed field of a Schema or Channel record lies within the
/// record (`data`, the record's content without opcode and length); a Message record has
/// none. The message says which field claims how many bytes.
fn check_lengths(opcode: u8, data: &[u8]) -> std::result::Result<(), String> {
    struct Cur<'a> {
        data: &'a [u8],
        at: usize,
        what: &'static str,
    }
    impl Cur<'_> {
        fn skip(&mut self, n: usize, field: &str) -> std::result::Result<(), String> {
            match self.at.checked_add(n) {
                Some(end) if end <= self.data.len() => {
                    self.at = end;
                    Ok(())
                }
                _ => Err(format!(
                    "a {} record of {} bytes declares a {field} of {n} bytes at byte {}",
                    self.what,
                    self.data.len(),
                    self.at
                )),
            }
        }
        fn len_prefixed(&mut self, field: &str) -> std::result::Result<usize, String> {
            let at = self.at;
            self.skip(4, field)?;
            let w = &self.data[at..at + 4];
            let n = u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize;
            self.skip(n, field)?;
            Ok(n)
        }
    }
    match opcode {
        op::SCHEMA => {
            let mut c = Cur {
                data,
                at: 0,
                what: "Schema",
            };
            c.skip(2, "schema id")?;
            c.len_prefixed("schema name")?;
            c.len_prefixed("schema encoding")?;
            c.len_prefixed("schema data")?;
        }
        op::CHANNEL => {
            let mut c = Cur {
                data,
                at: 0,
                what: "Channel",
            };
            c.skip(4, "channel and schema id")?;
            c.len_prefixed("topic")?;
            c.len_prefixed("message encoding")?;
            let start = c.at + 4;
            let map_len = c.len_prefixed("metadata map")?;
            let mut m = Cur {
                data: &data[start..start + map_len],
                at: 0,
                what: "Channel metadata",
            };
            while m.at < m.data.len() {
                m.len_prefixed("metadata key")?;
                m.len_prefixed("metadata value")?;
            }
        }
        _ => {}
    }
    Ok(())
}

fn dialect_of(schema_encoding: &str, message_encoding: &str) -> Option<Option<Dialect>> {
    match (schema_encoding, message_encoding) {
        ("ros2msg", "cdr") => Some(Some(Dialect::Ros2)),
        ("ros1msg", "ros1") => Some(Some(Dialect::Ros1)),
        ("jsonschema" | "", "json") => Some(None),
        _ => None,
    }
}

/// The topics of an MCAP file (message counts and log-time spans from a pass over it);
/// with `fields`, the numeric fields of each ROS definition.
pub fn inspect(path: &Path, fields: bool) -> Result<FileInfo> {
    let mut schemas: HashMap<u16, Schema> = HashMap::new();
    let mut channels: HashMap<u16, usize> = HashMap::new();
    let mut topics: Vec<TopicInfo> = Vec::new();
    walk(path, |rec| {
        match rec {
            Record::Schema { header, data } => {
                schemas.entry(header.id).or_insert_with(|| Schema {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                });
            }
            Record::Channel(c) => {
                if let std::collections::hash_map::Entry::Vacant(slot) = channels.entry(c.id) {
                    let s = schemas.get(&c.schema_id);
                    let mut info = TopicInfo {
                        topic: c.topic.clone(),
                        schema: s.map_or_else(String::new, |s| s.name.clone()),
                        encoding: c.message_encoding.clone(),
                        count: 0,
                        span_ns: None,
                        fields: Vec::new(),
                    };
                    if fields
                        && let Some(s) = s
                        && let Some(Some(d)) = dialect_of(&s.encoding, &c.message_encoding)
                        && let Ok(text) = std::str::from_utf8(&s.data)
                        && let Ok(def) = Definition::parse(&s.name, text, d)
                    {
                        info.fields = def.fields();
                    }
                    if fields
                        && let Some(s) = s
                        && c.message_encoding == "json"
                    {
                        info.fields = json_fields(&s.data);
                    }
                    slot.insert(topics.len());
                    topics.push(info);
                }
            }
            Record::Message { header, .. } => {
                if let Some(&i) = channels.get(&header.channel_id)
                    && let Some(t) = topics.get_mut(i)
                {
                    t.count += 1;
                    let ns = i64::try_from(header.log_time).unwrap_or(i64::MAX);
                    t.span_ns = Some(match t.span_ns {
                        None => (ns, ns),
                        Some((a, b)) => (a.min(ns), b.max(ns)),
                    });
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    // Channels listed once per file, merged by topic (a topic may have several publishers).
    let mut merged: Vec<TopicInfo> = Vec::new();
    for t in topics {
        match merged.iter_mut().find(|m| m.topic == t.topic) {
            Some(m) => {
                m.count += t.count;
                m.span_ns = match (m.span_ns, t.span_ns) {
                    (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
                    (x, None) | (None, x) => x,
                };
            }
            None => merged.push(t),
        }
    }
    Ok(FileInfo {
        path: path.to_path_buf(),
        format: Format::Mcap,
        topics: merged,
    })
}

/// Top-level numeric properties of a JSON schema.
fn json_fields(schema: &[u8]) -> Vec<(String, String)> {
    let Ok(v) = serde_json::from_slice::<serde_json::Value>(schema) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    fn walk(v: &serde_json::Value, prefix: &str, out: &mut Vec<(String, String)>, depth: usize) {
        let Some(props) = v.get("properties").and_then(|p| p.as_object()) else {
            return;
        };
        for (k, p) in props {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match p.get("type").and_then(|t| t.as_str()) {
                Some("object") if depth < 16 => walk(p, &path, out, depth + 1),
                Some(t @ ("number" | "integer" | "boolean")) => out.push((path, t.to_string())),
                _ => {}
            }
        }
    }
    walk(&v, "", &mut out, 0);
    out
}

/// Streams the requested topics of an MCAP file into `sink`. Returns, per request, whether
/// the file has the topic.
pub fn read(path: &Path, requests: &[Request], sink: &mut dyn Sink) -> Result<Vec<bool>> {
    let mut found = vec![false; requests.len()];
    let mut schemas: HashMap<u16, Schema> = HashMap::new();
    let mut channels: HashMap<u16, String> = HashMap::new();
    // Per channel: the readers of the requests on its topic (none for unmapped topics).
    let mut active: HashMap<u16, Vec<Active>> = HashMap::new();
    walk(path, |rec| {
        match rec {
            Record::Schema { header, data } => {
                schemas.entry(header.id).or_insert_with(|| Schema {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                });
            }
            Record::Channel(c) => {
                if channels.contains_key(&c.id) {
                    return Ok(());
                }
                let mut readers = Vec::new();
                for (i, req) in requests.iter().enumerate() {
                    if req.topic != c.topic {
                        continue;
                    }
                    found[i] = true;
                    let schema = schemas.get(&c.schema_id);
                    let (sname, senc, sdata) = match schema {
                        Some(s) => (s.name.as_str(), s.encoding.as_str(), s.data.as_slice()),
                        None => ("(no schema)", "", &[][..]),
                    };
                    let (dec, has_stamp) = match dialect_of(senc, &c.message_encoding) {
                        Some(Some(d)) => {
                            if schema.is_none() {
                                return Err(Error::BadSchema {
                                    file: path.to_path_buf(),
                                    topic: c.topic.clone(),
                                    schema: sname.into(),
                                    detail: "the channel has no schema to decode its messages with"
                                        .into(),
                                });
                            }
                            Decoder::ros(path, req, sname, sdata, d)?
                        }
                        Some(None) => {
                            let unit = req.time_unit_ns.unwrap_or(1);
                            let (p, s) = compile_with_stamp(req, sname, |w| {
                                JsonPlan::compile(w, sdata, unit)
                            })?;
                            (Decoder::Json(p), s)
                        }
                        None => {
                            return Err(Error::UnsupportedEncoding {
                                file: path.to_path_buf(),
                                topic: c.topic.clone(),
                                schema_encoding: senc.to_string(),
                                message_encoding: c.message_encoding.clone(),
                            });
                        }
                    };
                    if req.stamp.is_some() && !has_stamp {
                        sink.no_stamp(i);
                    }
                    readers.push(Active::new(i, req, dec, has_stamp));
                }
                if !readers.is_empty() {
                    active.insert(c.id, readers);
                }
                channels.insert(c.id, c.topic);
            }
            Record::Message { header, data } => {
                if let Some(readers) = active.get_mut(&header.channel_id) {
                    let topic = channels.get(&header.channel_id).map_or("", String::as_str);
                    let ns = i64::try_from(header.log_time).unwrap_or(i64::MAX);
                    for a in readers.iter_mut() {
                        a.message(path, topic, ns, &data, sink)?;
                    }
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok(found)
}
