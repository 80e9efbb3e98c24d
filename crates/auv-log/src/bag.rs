//! ROS 1 bags (format 2.0) through the `rosbag` crate: chunks are read in file order,
//! connection records give each topic's type and message definition, and messages are
//! decoded by field path from that definition.
//!
//! `rosbag` 0.6.3 slices its memory map at the header's `index_pos` without a bounds check
//! (a truncated or unclosed bag would panic), and reserves a chunk's declared decompressed
//! size (up to 4 GiB) before decompressing it, so the header and the record headers of the
//! chunk section are checked here first (a pass over the headers only, seeking past the data).

use crate::error::{Error, Result};
use crate::msg::Dialect;
use crate::source::{Active, Decoder, FileInfo, Format, Request, Sink, TopicInfo, io_err};
use rosbag::{ChunkRecord, MessageRecord, RosBag};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

const VERSION: &[u8] = b"#ROSBAG V2.0\n";

fn corrupt(path: &Path, detail: impl Into<String>) -> Error {
    Error::Corrupt {
        file: path.to_path_buf(),
        detail: detail.into(),
    }
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let w = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
}

/// Checks the bag header record: `index_pos` must lie between the header and the end of
/// the file (0 marks a bag whose recording did not finish).
fn check_header(path: &Path) -> Result<()> {
    let mut f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let len = f.metadata().map_err(|e| io_err(path, e))?.len();
    let mut head = Vec::new();
    f.by_ref()
        .take(64 * 1024)
        .read_to_end(&mut head)
        .map_err(|e| io_err(path, e))?;
    let bad = || corrupt(path, "the bag header record is damaged");
    let rest = head.get(VERSION.len()..).ok_or_else(bad)?;
    let hlen = u32_at(rest, 0).ok_or_else(bad)? as usize;
    let header = rest.get(4..4 + hlen).ok_or_else(bad)?;
    let dlen = u32_at(rest, 4 + hlen).ok_or_else(bad)? as u64;
    let start = (VERSION.len() + 8 + hlen) as u64 + dlen;
    let mut at = 0;
    let mut index_pos = None;
    while at < header.len() {
        let flen = u32_at(header, at).ok_or_else(bad)? as usize;
        let field = header.get(at + 4..at + 4 + flen).ok_or_else(bad)?;
        if let Some(v) = field.strip_prefix(b"index_pos=") {
            let w: [u8; 8] = v.try_into().map_err(|_| bad())?;
            index_pos = Some(u64::from_le_bytes(w));
        }
        at += 4 + flen;
    }
    let index_pos = index_pos.ok_or_else(bad)?;
    if index_pos == 0 {
        return Err(corrupt(
            path,
            "the bag has no index (its recording did not finish): run `rosbag reindex` on it",
        ));
    }
    if index_pos < start || index_pos > len {
        return Err(corrupt(
            path,
            format!(
                "the header puts the index at byte {index_pos}, but the file has {len} bytes (truncated?)"
            ),
        ));
    }
    check_chunks(path, &mut f, start, index_pos)
}

/// Largest decompressed chunk accepted (the `rosbag` crate reserves a chunk's declared
/// size before decompressing it; recorders write chunks of about 768 KiB).
const CHUNK_LIMIT: u64 = 256 << 20;
/// Largest record header in the chunk section (a chunk's or an index's: tens of bytes).
const HEADER_LIMIT: u64 = 64 << 10;

/// The fields of a record header (`len name=value` ...).
fn header_fields(h: &[u8]) -> Option<Vec<(&[u8], &[u8])>> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < h.len() {
        let flen = u32_at(h, at)? as usize;
        let field = h.get(at + 4..(at + 4).checked_add(flen)?)?;
        let eq = field.iter().position(|&b| b == b'=')?;
        out.push((&field[..eq], &field[eq + 1..]));
        at += 4 + flen;
    }
    Some(out)
}

/// Walks the record headers of the chunk section (`start..index_pos`) and checks what the
/// `rosbag` crate would trust: every record lies within the section, and a chunk's declared
/// decompressed size is at most [`CHUNK_LIMIT`] (and, uncompressed, its stored size).
fn check_chunks(path: &Path, f: &mut std::fs::File, start: u64, index_pos: u64) -> Result<()> {
    use std::io::{Seek, SeekFrom};
    let mut pos = start;
    let mut word = [0u8; 4];
    let mut read_u32 = |f: &mut std::fs::File, at: u64| -> Result<u32> {
        f.read_exact(&mut word).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => corrupt(
                path,
                format!("the file ends in the record at byte {at} (truncated?)"),
            ),
            _ => io_err(path, e),
        })?;
        Ok(u32::from_le_bytes(word))
    };
    f.seek(SeekFrom::Start(start))
        .map_err(|e| io_err(path, e))?;
    let mut header = Vec::new();
    while pos < index_pos {
        let beyond = |what: &str, n: u64| {
            corrupt(
                path,
                format!(
                    "the record at byte {pos} declares a {what} of {n} bytes, beyond the chunk section (which ends at byte {index_pos})"
                ),
            )
        };
        if index_pos - pos < 8 {
            return Err(beyond("record", 8));
        }
        let hlen = u64::from(read_u32(f, pos)?);
        if hlen > HEADER_LIMIT || pos + 8 + hlen > index_pos {
            return Err(beyond("header", hlen));
        }
        header.resize(hlen as usize, 0);
        f.read_exact(&mut header).map_err(|e| io_err(path, e))?;
        let dlen = u64::from(read_u32(f, pos)?);
        let end = pos + 8 + hlen + dlen;
        if end > index_pos {
            return Err(beyond("data length", dlen));
        }
        let fields = header_fields(&header)
            .ok_or_else(|| corrupt(path, format!("the record header at byte {pos} is damaged")))?;
        let field = |name: &[u8]| fields.iter().find(|(k, _)| *k == name).map(|(_, v)| *v);
        if field(b"op") == Some(&[0x05][..]) {
            let size = field(b"size")
                .and_then(|v| <[u8; 4]>::try_from(v).ok())
                .map(|w| u64::from(u32::from_le_bytes(w)));
            let compression = field(b"compression").unwrap_or(b"");
            match size {
                Some(size) if size > CHUNK_LIMIT => {
                    return Err(corrupt(
                        path,
                        format!(
                            "the chunk at byte {pos} declares {size} bytes of messages, more than the {} MiB this reader accepts in one chunk",
                            CHUNK_LIMIT >> 20
                        ),
                    ));
                }
                Some(size) if compression == b"none" && size != dlen => {
                    return Err(corrupt(
                        path,
                        format!(
                            "the uncompressed chunk at byte {pos} declares {size} bytes of messages but holds {dlen}"
                        ),
                    ));
                }
                _ => {}
            }
        }
        f.seek(SeekFrom::Start(end)).map_err(|e| io_err(path, e))?;
        pos = end;
    }
    Ok(())
}

fn open(path: &Path) -> Result<RosBag> {
    check_header(path)?;
    RosBag::new(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::InvalidData => corrupt(path, e.to_string()),
        _ => io_err(path, e),
    })
}

/// A record of a bag's chunks.
enum Item<'a, 'b> {
    Conn(&'b rosbag::record_types::Connection<'a>),
    Msg {
        conn: u32,
        time: u64,
        data: &'a [u8],
    },
}

/// Calls `f` for every connection and message record, in file order.
fn walk(path: &Path, mut f: impl FnMut(Item<'_, '_>) -> Result<()>) -> Result<()> {
    let bag = open(path)?;
    let bad = |e: rosbag::Error| corrupt(path, e.to_string().replace("rosbag::Error: ", ""));
    for rec in bag.chunk_records() {
        match rec.map_err(bad)? {
            ChunkRecord::Chunk(chunk) => {
                for m in chunk.messages() {
                    match m.map_err(bad)? {
                        MessageRecord::Connection(c) => f(Item::Conn(&c))?,
                        MessageRecord::MessageData(d) => f(Item::Msg {
                            conn: d.conn_id,
                            time: d.time,
                            data: d.data,
                        })?,
                    }
                }
            }
            ChunkRecord::IndexData(_) => {}
        }
    }
    Ok(())
}

/// The topics of a bag (a pass over all chunks).
pub fn inspect(path: &Path, fields: bool) -> Result<FileInfo> {
    let mut conns: HashMap<u32, usize> = HashMap::new();
    let mut topics: Vec<TopicInfo> = Vec::new();
    walk(path, |item| {
        match item {
            Item::Conn(c) => {
                if conns.contains_key(&c.id) {
                    return Ok(());
                }
                let i = match topics.iter().position(|t| t.topic == c.topic) {
                    Some(i) => i,
                    None => {
                        let mut info = TopicInfo {
                            topic: c.topic.to_string(),
                            schema: c.tp.to_string(),
                            encoding: "ros1".into(),
                            count: 0,
                            span_ns: None,
                            fields: Vec::new(),
                        };
                        if fields
                            && let Ok(d) = crate::msg::Definition::parse(
                                c.tp,
                                c.message_definition,
                                Dialect::Ros1,
                            )
                        {
                            info.fields = d.fields();
                        }
                        topics.push(info);
                        topics.len() - 1
                    }
                };
                conns.insert(c.id, i);
            }
            Item::Msg { conn, time, .. } => {
                if let Some(&i) = conns.get(&conn)
                    && let Some(t) = topics.get_mut(i)
                {
                    let ns = i64::try_from(time).unwrap_or(i64::MAX);
                    t.count += 1;
                    t.span_ns = Some(match t.span_ns {
                        None => (ns, ns),
                        Some((a, b)) => (a.min(ns), b.max(ns)),
                    });
                }
            }
        }
        Ok(())
    })?;
    Ok(FileInfo {
        path: path.to_path_buf(),
        format: Format::Bag,
        topics,
    })
}

/// Streams the requested topics of a bag into `sink`; per request, whether the bag has it.
pub fn read(path: &Path, requests: &[Request], sink: &mut dyn Sink) -> Result<Vec<bool>> {
    let mut found = vec![false; requests.len()];
    let mut active: HashMap<u32, (String, Vec<Active>)> = HashMap::new();
    let mut seen: HashMap<u32, ()> = HashMap::new();
    walk(path, |item| {
        match item {
            Item::Conn(c) => {
                if seen.insert(c.id, ()).is_some() {
                    return Ok(());
                }
                let mut readers = Vec::new();
                for (i, req) in requests.iter().enumerate() {
                    if req.topic != c.topic {
                        continue;
                    }
                    found[i] = true;
                    let (dec, has_stamp) = Decoder::ros(
                        path,
                        req,
                        c.tp,
                        c.message_definition.as_bytes(),
                        Dialect::Ros1,
                    )?;
                    if req.stamp.is_some() && !has_stamp {
                        sink.no_stamp(i);
                    }
                    readers.push(Active::new(i, req, dec, has_stamp));
                }
                if !readers.is_empty() {
                    active.insert(c.id, (c.topic.to_string(), readers));
                }
            }
            Item::Msg { conn, time, data } => {
                if let Some((topic, readers)) = active.get_mut(&conn) {
                    let ns = i64::try_from(time).unwrap_or(i64::MAX);
                    for a in readers.iter_mut() {
                        a.message(path, topic, ns, data, sink)?;
                    }
                }
            }
        }
        Ok(())
    })?;
    Ok(found)
}
