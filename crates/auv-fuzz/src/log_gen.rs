//! Structured generators of vehicle logs: MCAP files (ROS 2 CDR and JSON channels, chunks
//! uncompressed, zstd or lz4) written with the `mcap` crate's writer, ROS 1 bags (chunks
//! uncompressed, lz4 or bz2) written here record by record from the bag format 2.0, and
//! `rostopic echo -p` CSVs. Message bodies are encoded from their definitions with values
//! from the extremes of their range, and now and then with a length that lies or bytes cut
//! off, so that the decoders behind the container formats are reached and tested.

use crate::generate::{chance, number};
use arbitrary::Unstructured;
use std::collections::BTreeMap;
use std::io::Write;

/// A message type the generators know: its name, its ROS 2 and ROS 1 definitions (with the
/// definitions of the types it uses, as recorders embed them), and its fields in order.
struct MsgType {
    ros2: &'static str,
    ros1: &'static str,
    def2: &'static str,
    def1: &'static str,
    fields: &'static [Field],
}

#[derive(Clone, Copy)]
enum Field {
    Header,
    F64,
    F32Array3,
    F64Seq,
    I32,
    U8,
    Str,
}

const TYPES: &[MsgType] = &[
    MsgType {
        ros2: "std_msgs/msg/Float64",
        ros1: "std_msgs/Float64",
        def2: "float64 data\n",
        def1: "float64 data\n",
        fields: &[Field::F64],
    },
    MsgType {
        ros2: "geometry_msgs/msg/Vector3Stamped",
        ros1: "geometry_msgs/Vector3Stamped",
        def2: concat!(
            "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n",
            "================================================================================\n",
            "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
            "================================================================================\n",
            "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        ),
        def1: concat!(
            "Header header\ngeometry_msgs/Vector3 vector\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n",
            "================================================================================\n",
            "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
        ),
        fields: &[Field::Header, Field::F64, Field::F64, Field::F64],
    },
    MsgType {
        ros2: "fuzz_msgs/msg/Sample",
        ros1: "fuzz_msgs/Sample",
        def2: concat!(
            "std_msgs/Header header\nfloat32[3] fin\nfloat64[] position\nint32 n\nuint8 mode\nstring note\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
            "================================================================================\n",
            "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        ),
        def1: concat!(
            "Header header\nfloat32[3] fin\nfloat64[] position\nint32 n\nuint8 mode\nstring note\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
        ),
        fields: &[
            Field::Header,
            Field::F32Array3,
            Field::F64Seq,
            Field::I32,
            Field::U8,
            Field::Str,
        ],
    },
];

const TOPICS: &[&str] = &["/odom", "/depth", "/rpm", "/fins", "/imu", "nav", "/a/b"];

/// An encoder of ROS 1 (packed) or ROS 2 (CDR, little-endian, aligned) message bodies.
struct Enc {
    buf: Vec<u8>,
    cdr: bool,
}

impl Enc {
    fn new(cdr: bool) -> Self {
        Self {
            // The CDR encapsulation header (little-endian); alignment counts from after it.
            buf: if cdr { vec![0, 1, 0, 0] } else { Vec::new() },
            cdr,
        }
    }
    fn align(&mut self, n: usize) {
        if self.cdr {
            while !(self.buf.len() - 4).is_multiple_of(n) {
                self.buf.push(0);
            }
        }
    }
    fn put(&mut self, b: &[u8]) {
        self.align(b.len());
        self.buf.extend_from_slice(b);
    }
    fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str, lie: Option<u32>) {
        let n = if self.cdr { s.len() + 1 } else { s.len() };
        self.u32(lie.unwrap_or(n as u32));
        self.buf.extend_from_slice(s.as_bytes());
        if self.cdr {
            self.buf.push(0);
        }
    }
}

fn value(u: &mut Unstructured<'_>) -> f64 {
    match u.int_in_range(0..=3u8).unwrap_or(0) {
        0 => number(u).parse().unwrap_or(f64::NAN),
        1 => f64::from_bits(u.arbitrary::<u64>().unwrap_or(0)),
        _ => f64::from(u.int_in_range(-1000..=1000i32).unwrap_or(0)) * 0.01,
    }
}

/// A length that mostly tells the truth, and now and then claims up to 4 Gi elements.
fn lie(u: &mut Unstructured<'_>) -> Option<u32> {
    chance(u, 1, 12, false).then(|| match u.int_in_range(0..=2u8).unwrap_or(0) {
        0 => u32::MAX,
        1 => u.arbitrary::<u32>().unwrap_or(7),
        _ => 1 << 28,
    })
}

/// One message body of `ty` stamped `stamp_ns`.
fn encode(u: &mut Unstructured<'_>, ty: &MsgType, cdr: bool, stamp_ns: i64) -> Vec<u8> {
    let mut e = Enc::new(cdr);
    for f in ty.fields {
        match f {
            Field::Header => {
                if !cdr {
                    e.u32(u.arbitrary().unwrap_or(0));
                }
                let sec = stamp_ns.div_euclid(1_000_000_000);
                let nsec = stamp_ns.rem_euclid(1_000_000_000) as u32;
                e.u32(sec as u32);
                // Now and then a nanosecond field beyond 1e9.
                e.u32(if chance(u, 1, 20, false) {
                    u.arbitrary().unwrap_or(u32::MAX)
                } else {
                    nsec
                });
                e.string("base_link", lie(u));
            }
            Field::F64 => e.put(&value(u).to_le_bytes()),
            Field::F32Array3 => {
                for _ in 0..3 {
                    e.put(&(value(u) as f32).to_le_bytes());
                }
            }
            Field::F64Seq => {
                let n = u.int_in_range(0..=4u32).unwrap_or(0);
                e.u32(lie(u).unwrap_or(n));
                for _ in 0..n {
                    e.put(&value(u).to_le_bytes());
                }
            }
            Field::I32 => e.put(&u.arbitrary::<i32>().unwrap_or(0).to_le_bytes()),
            Field::U8 => e.put(&[u.arbitrary::<u8>().unwrap_or(0)]),
            Field::Str => e.string("ok", lie(u)),
        }
    }
    let mut b = e.buf;
    if chance(u, 1, 16, false) {
        let cut = u.int_in_range(0..=b.len()).unwrap_or(0);
        b.truncate(cut);
    }
    b
}

/// Message times: mostly increasing by 10-200 ms from 2023-11-14, now and then a jump,
/// a repeat, or an extreme value.
fn times(u: &mut Unstructured<'_>, n: usize) -> Vec<i64> {
    let mut t: i64 = 1_700_000_000_000_000_000;
    (0..n)
        .map(|_| {
            t = match u.int_in_range(0..=19u8).unwrap_or(0) {
                0 => t,
                1 => u.arbitrary::<i64>().unwrap_or(0),
                2 => t.saturating_sub(50_000_000),
                _ => {
                    t.saturating_add(10_000_000 * i64::from(u.int_in_range(1..=20u8).unwrap_or(1)))
                }
            };
            t
        })
        .collect()
}

/// An MCAP file of 1-3 channels (ROS 2 CDR, or auv's own JSON `/state`) and up to 40
/// messages.
pub fn mcap_doc(u: &mut Unstructured<'_>) -> Vec<u8> {
    let compression = match u.int_in_range(0..=2u8).unwrap_or(0) {
        0 => None,
        1 => Some(mcap::Compression::Zstd),
        _ => Some(mcap::Compression::Lz4),
    };
    let opts = mcap::WriteOptions::new()
        .compression(compression)
        .use_chunks(chance(u, 3, 4, true))
        .chunk_size(Some(u.int_in_range(64..=4096u64).unwrap_or(1024)))
        .emit_summary_records(u.arbitrary().unwrap_or(true));
    let Ok(mut w) = opts.create(std::io::Cursor::new(Vec::new())) else {
        return Vec::new();
    };
    // (channel id, Some(type) for CDR, None for JSON)
    let mut channels: Vec<(u16, Option<&MsgType>)> = Vec::new();
    let n_channels = u.int_in_range(1..=3usize).unwrap_or(1);
    for _ in 0..n_channels {
        let json = chance(u, 1, 5, false);
        let r = if json {
            let schema = br#"{"type":"object","properties":{"t":{"type":"number"},"u":{"type":"number"},"psi":{"type":"number"},"n":{"type":"integer"}}}"#;
            w.add_schema("auv.State", "jsonschema", schema)
                .and_then(|s| w.add_channel(s, "/state", "json", &BTreeMap::new()))
                .map(|c| (c, None))
        } else {
            let ty = &TYPES[u.choose_index(TYPES.len()).unwrap_or(0)];
            let topic = TOPICS[u.choose_index(TOPICS.len()).unwrap_or(0)];
            w.add_schema(ty.ros2, "ros2msg", ty.def2.as_bytes())
                .and_then(|s| w.add_channel(s, topic, "cdr", &BTreeMap::new()))
                .map(|c| (c, Some(ty)))
        };
        if let Ok(c) = r {
            channels.push(c);
        }
    }
    let n = u.int_in_range(0..=40usize).unwrap_or(5);
    for (k, t) in times(u, n).into_iter().enumerate() {
        let (id, ty) = channels[u.choose_index(channels.len()).unwrap_or(0)];
        let data = match ty {
            Some(ty) => encode(u, ty, true, t),
            None => format!(
                "{{\"t\": {}, \"u\": {}, \"psi\": {}, \"n\": {}}}",
                k as f64 * 0.1,
                number(u),
                number(u),
                u.arbitrary::<i64>().unwrap_or(0)
            )
            .into_bytes(),
        };
        let h = mcap::records::MessageHeader {
            channel_id: id,
            sequence: k as u32,
            log_time: t as u64,
            publish_time: t as u64,
        };
        if w.write_to_known_channel(&h, &data).is_err() {
            break;
        }
    }
    if w.finish().is_err() {
        return Vec::new();
    }
    w.into_inner().into_inner()
}

/// A bag record: its header fields and data.
fn bag_record(fields: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
    let mut h = Vec::new();
    for (k, v) in fields {
        h.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
        h.extend_from_slice(k.as_bytes());
        h.push(b'=');
        h.extend_from_slice(v);
    }
    let mut r = Vec::with_capacity(8 + h.len() + data.len());
    r.extend_from_slice(&(h.len() as u32).to_le_bytes());
    r.extend_from_slice(&h);
    r.extend_from_slice(&(data.len() as u32).to_le_bytes());
    r.extend_from_slice(data);
    r
}

fn bag_time(ns: i64) -> [u8; 8] {
    let ns = ns.max(0);
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    b[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    b
}

/// A ROS 1 bag (format 2.0) of 1-3 connections and up to 40 messages in 1-3 chunks, each
/// uncompressed, lz4 or bz2; now and then a chunk that declares another size than it holds.
pub fn bag_doc(u: &mut Unstructured<'_>) -> Vec<u8> {
    let n_conn = u.int_in_range(1..=3u32).unwrap_or(1);
    let conns: Vec<(u32, &MsgType, &str)> = (0..n_conn)
        .map(|i| {
            let ty = &TYPES[u.choose_index(TYPES.len()).unwrap_or(0)];
            let topic = TOPICS[u.choose_index(TOPICS.len()).unwrap_or(0)];
            (i, ty, topic)
        })
        .collect();
    let conn_record = |(id, ty, topic): &(u32, &MsgType, &str)| {
        let def = ty.def1;
        let mut data = Vec::new();
        for (k, v) in [
            ("topic", topic.as_bytes()),
            ("type", ty.ros1.as_bytes()),
            ("md5sum", b"0123456789abcdef0123456789abcdef".as_slice()),
            ("message_definition", def.as_bytes()),
        ] {
            data.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
            data.extend_from_slice(k.as_bytes());
            data.push(b'=');
            data.extend_from_slice(v);
        }
        bag_record(
            &[
                ("op", &[0x07]),
                ("conn", &id.to_le_bytes()),
                ("topic", topic.as_bytes()),
            ],
            &data,
        )
    };
    let n_chunks = u.int_in_range(1..=3usize).unwrap_or(1);
    let n_msgs = u.int_in_range(0..=40usize).unwrap_or(5);
    let ts = times(u, n_msgs);
    let mut body = Vec::new();
    let mut chunk_infos = Vec::new();
    // The bag header record is padded to 4096 bytes, as rosbag writes it, or (mostly, to keep
    // the cases small) to a few bytes past its fields.
    let header_space: usize = if chance(u, 1, 4, false) {
        4096
    } else {
        u.int_in_range(100..=160usize).unwrap_or(128)
    };
    let start = b"#ROSBAG V2.0\n".len() + header_space;
    let per_chunk = n_msgs.div_ceil(n_chunks).max(1);
    let mut written_conns = false;
    for (c, part) in ts.chunks(per_chunk).enumerate().take(n_chunks) {
        let mut inner = Vec::new();
        if !written_conns || chance(u, 1, 3, false) {
            for cr in &conns {
                inner.extend(conn_record(cr));
            }
            written_conns = true;
        }
        for &t in part {
            let (id, ty, _) = conns[u.choose_index(conns.len()).unwrap_or(0)];
            let msg = encode(u, ty, false, t);
            inner.extend(bag_record(
                &[
                    ("op", &[0x02]),
                    ("conn", &id.to_le_bytes()),
                    ("time", &bag_time(t)),
                ],
                &msg,
            ));
        }
        let (name, packed): (&[u8], Vec<u8>) = match u.int_in_range(0..=2u8).unwrap_or(0) {
            0 => (b"none", inner.clone()),
            1 => {
                let mut enc = match lz4::EncoderBuilder::new().build(Vec::new()) {
                    Ok(e) => e,
                    Err(_) => return Vec::new(),
                };
                let _ = enc.write_all(&inner);
                let (out, _) = enc.finish();
                (b"lz4", out)
            }
            _ => {
                let mut enc = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::fast());
                let _ = enc.write_all(&inner);
                (b"bz2", enc.finish().unwrap_or_default())
            }
        };
        let size = lie(u).unwrap_or(inner.len() as u32);
        let pos = start + body.len();
        body.extend(bag_record(
            &[
                ("op", &[0x05]),
                ("compression", name),
                ("size", &size.to_le_bytes()),
            ],
            &packed,
        ));
        chunk_infos.push((
            c,
            pos,
            part.first().copied().unwrap_or(0),
            part.last().copied().unwrap_or(0),
        ));
    }
    let index_pos = start + body.len();
    for cr in &conns {
        body.extend(conn_record(cr));
    }
    for (_, pos, t0, t1) in &chunk_infos {
        let mut data = Vec::new();
        for (id, _, _) in &conns {
            data.extend_from_slice(&id.to_le_bytes());
            data.extend_from_slice(&1u32.to_le_bytes());
        }
        body.extend(bag_record(
            &[
                ("op", &[0x06]),
                ("ver", &1u32.to_le_bytes()),
                ("chunk_pos", &(*pos as u64).to_le_bytes()),
                ("start_time", &bag_time(*t0)),
                ("end_time", &bag_time(*t1)),
                ("count", &(conns.len() as u32).to_le_bytes()),
            ],
            &data,
        ));
    }
    let mut header = bag_record(
        &[
            ("op", &[0x03]),
            ("index_pos", &(index_pos as u64).to_le_bytes()),
            ("conn_count", &n_conn.to_le_bytes()),
            ("chunk_count", &(chunk_infos.len() as u32).to_le_bytes()),
        ],
        &[],
    );
    // Pad the header record's data with spaces to `header_space` bytes.
    let pad = header_space.saturating_sub(header.len());
    let dl = header.len() - 4;
    header[dl..].copy_from_slice(&(pad as u32).to_le_bytes());
    header.extend(std::iter::repeat_n(b' ', pad));
    let mut out = b"#ROSBAG V2.0\n".to_vec();
    out.extend(header);
    out.extend(body);
    out
}

/// A `rostopic echo -p` CSV of one topic (`%time` in ns, `field.`-prefixed columns).
pub fn topic_csv_doc(u: &mut Unstructured<'_>) -> Vec<u8> {
    const COLS: &[&str] = &[
        "field.header.stamp",
        "field.position.x",
        "field.velocity.x",
        "field.orientation.z",
        "field.data",
        "field.header.frame_id",
        "field.fin0",
        "field.fin1",
    ];
    let ncol = u.int_in_range(1..=5usize).unwrap_or(2);
    let mut header = vec!["%time"];
    header.extend((0..ncol).map(|_| COLS[u.choose_index(COLS.len()).unwrap_or(0)]));
    let mut s = header.join(",");
    s.push('\n');
    let rows = u.int_in_range(0..=30usize).unwrap_or(3);
    for t in times(u, rows) {
        let cells: Vec<String> = header
            .iter()
            .map(|&h| match h {
                "%time" | "field.header.stamp" => {
                    if chance(u, 1, 10, false) {
                        number(u)
                    } else {
                        t.to_string()
                    }
                }
                "field.header.frame_id" => "odom".into(),
                _ if chance(u, 1, 10, false) => String::new(),
                _ => number(u),
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_used_up_input_tells_no_lies() {
        // Out of bytes, `ratio(1, 12)` says true; the generators' chances must not.
        let mut u = Unstructured::new(&[]);
        assert!(u.ratio(1u8, 12u8).unwrap());
        assert!(!chance(&mut u, 1, 12, false));
        assert_eq!(lie(&mut u), None);
    }

    /// The generated files are what they claim to be: the readers take most of them.
    #[test]
    fn generated_logs_are_mostly_readable() {
        let mut rng = crate::Rng::new(7);
        for (make, ext) in [
            (mcap_doc as fn(&mut Unstructured<'_>) -> Vec<u8>, "mcap"),
            (bag_doc, "bag"),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let mut ok = 0;
            for i in 0..50 {
                let raw = rng.bytes(600);
                let bytes = make(&mut Unstructured::new(&raw));
                let p = dir.path().join(format!("{i}.{ext}"));
                std::fs::write(&p, &bytes).unwrap();
                if auv_log::inspect_file(&p, true).is_ok_and(|i| !i.topics.is_empty()) {
                    ok += 1;
                }
            }
            assert!(
                ok >= 35,
                "{ext}: only {ok} of 50 generated files were readable"
            );
        }
    }
}
