//! CSV logs: one topic per file. `rostopic echo -p` exports (`%time` in ns, `field.`-prefixed
//! names, arrays as `field.name0`, `field.name1`, ...) and plain CSVs whose time column and
//! unit the map states. Read row by row (the `csv` crate), keeping only the mapped columns.

use crate::error::{Error, Result};
use crate::msg::Want;
use crate::source::{FileInfo, Format, LogPath, Request, Sink, TopicInfo, io_err};
use std::path::Path;

/// The topic a CSV log stands for: `TOPIC=` given on the command line, else the file name
/// without its extension.
pub fn topic_of(lp: &LogPath) -> String {
    lp.topic.clone().unwrap_or_else(|| {
        lp.path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("csv")
            .to_string()
    })
}

/// True when map topic `want` names CSV topic `have` (a leading `/` is optional).
pub fn same_topic(want: &str, have: &str) -> bool {
    want.trim_start_matches('/') == have.trim_start_matches('/')
}

/// A header name as a field path: `field.` dropped.
fn field_name(h: &str) -> &str {
    let h = h.trim();
    h.strip_prefix("field.").unwrap_or(h)
}

/// The column of field path `path`: `a.b[2]` is `a.b2` in a `rostopic` export.
fn column_of(names: &[String], path: &str) -> Option<usize> {
    if let Some(i) = names.iter().position(|n| n == path) {
        return Some(i);
    }
    let flat = path.replace(['[', ']'], "");
    names.iter().position(|n| *n == flat)
}

/// Parses a time value (integer or decimal, optionally with an exponent) in units of
/// `unit_ns` nanoseconds, exactly for integers and plain decimals.
pub fn parse_time_ns(s: &str, unit_ns: i64) -> Option<i64> {
    let s = s.trim();
    if s.is_empty() {
        return None;
    }
    if let Ok(i) = s.parse::<i64>() {
        return i.checked_mul(unit_ns);
    }
    if !s.contains(['e', 'E']) {
        let (neg, body) = match s.strip_prefix('-') {
            Some(b) => (true, b),
            None => (false, s.strip_prefix('+').unwrap_or(s)),
        };
        let (int, frac) = body.split_once('.')?;
        if !int.bytes().all(|b| b.is_ascii_digit()) || !frac.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let whole: i64 = if int.is_empty() { 0 } else { int.parse().ok()? };
        let mut ns = whole.checked_mul(unit_ns)?;
        // The fraction, digit by digit, as long as it resolves a nanosecond.
        let mut scale = unit_ns;
        let mut rem: i64 = 0;
        for d in frac.bytes() {
            if scale % 10 != 0 {
                // Below 1 ns: round on the next digit.
                if d >= b'5' {
                    rem += 1;
                }
                break;
            }
            scale /= 10;
            rem += i64::from(d - b'0') * scale;
        }
        ns = ns.checked_add(rem)?;
        return Some(if neg { -ns } else { ns });
    }
    let v: f64 = s.parse().ok()?;
    let ns = v * unit_ns as f64;
    (ns.is_finite() && ns.abs() < 9.2e18).then(|| ns.round() as i64)
}

/// The log-time column and its unit: the map's `time_column`, else `%time` (ns), else `t`
/// (s); `None` when there is none.
fn time_column(names: &[String], req: Option<&Request>) -> Option<(usize, i64, String)> {
    if let Some(r) = req
        && let Some(c) = &r.time_column
    {
        let i = names.iter().position(|n| n == c || n == field_name(c))?;
        return Some((i, r.time_unit_ns.unwrap_or(1_000_000_000), c.clone()));
    }
    let unit = req.and_then(|r| r.time_unit_ns);
    if let Some(i) = names.iter().position(|n| n == "%time") {
        return Some((i, unit.unwrap_or(1), "%time".into()));
    }
    names
        .iter()
        .position(|n| n == "t")
        .map(|i| (i, unit.unwrap_or(1_000_000_000), "t".into()))
}

fn reader(path: &Path) -> Result<csv::Reader<std::fs::File>> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    Ok(csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .trim(csv::Trim::All)
        .from_reader(f))
}

fn csv_err(path: &Path, e: &csv::Error) -> Error {
    if let csv::ErrorKind::Io(io) = e.kind() {
        return Error::Io {
            file: path.to_path_buf(),
            source: std::io::Error::new(io.kind(), io.to_string()),
        };
    }
    let line = e.position().map_or(0, |p| p.line());
    let detail = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("the row has {len} cells, the header {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "the row is not UTF-8 text".into(),
        _ => e.to_string(),
    };
    Error::BadCsv {
        file: path.to_path_buf(),
        line,
        column: 0,
        detail,
    }
}

fn header(path: &Path, r: &mut csv::Reader<std::fs::File>) -> Result<Vec<String>> {
    let h = r.byte_headers().map_err(|e| csv_err(path, &e))?;
    let names: Vec<String> = h
        .iter()
        .map(|c| field_name(&String::from_utf8_lossy(c)).to_string())
        .collect();
    if names.iter().all(|n| n.is_empty()) {
        return Err(Error::BadCsv {
            file: path.to_path_buf(),
            line: 1,
            column: 0,
            detail: "the file has no header line".into(),
        });
    }
    Ok(names)
}

/// The topic of a CSV log: its columns, row count and time span (from `%time` or `t`).
pub fn inspect(lp: &LogPath) -> Result<FileInfo> {
    let path = &lp.path;
    let mut r = reader(path)?;
    let names = header(path, &mut r)?;
    let tcol = time_column(&names, None);
    let mut count = 0u64;
    let mut span: Option<(i64, i64)> = None;
    let mut rec = csv::ByteRecord::new();
    while r
        .read_byte_record(&mut rec)
        .map_err(|e| csv_err(path, &e))?
    {
        count += 1;
        if let Some((i, unit, _)) = &tcol
            && let Some(ns) = rec
                .get(*i)
                .and_then(|c| std::str::from_utf8(c).ok())
                .and_then(|s| parse_time_ns(s, *unit))
        {
            span = Some(match span {
                None => (ns, ns),
                Some((a, b)) => (a.min(ns), b.max(ns)),
            });
        }
    }
    Ok(FileInfo {
        path: path.clone(),
        format: Format::Csv,
        topics: vec![TopicInfo {
            topic: topic_of(lp),
            schema: if names.iter().any(|n| n == "%time") {
                "rostopic CSV".into()
            } else {
                "CSV".into()
            },
            encoding: "csv".into(),
            count,
            span_ns: span,
            fields: names.iter().map(|n| (n.clone(), "column".into())).collect(),
        }],
    })
}

/// Streams the requests on this file's topic into `sink`.
pub fn read(lp: &LogPath, requests: &[Request], sink: &mut dyn Sink) -> Result<Vec<bool>> {
    let path = &lp.path;
    let topic = topic_of(lp);
    let mut found = vec![false; requests.len()];
    let mine: Vec<usize> = (0..requests.len())
        .filter(|&i| same_topic(&requests[i].topic, &topic))
        .collect();
    if mine.is_empty() {
        return Ok(found);
    }
    let mut r = reader(path)?;
    let names = header(path, &mut r)?;
    struct Plan {
        req: usize,
        cols: Vec<usize>,
        stamp: Option<(usize, i64)>,
        time: (usize, i64),
    }
    let mut plans = Vec::new();
    for &i in &mine {
        let req = &requests[i];
        found[i] = true;
        let missing = |key: &str, field: &str, detail: String| Error::MissingField {
            key: key.to_string(),
            span: None,
            topic: req.topic.clone(),
            schema: "CSV".into(),
            field: field.to_string(),
            detail,
            known: names.clone(),
        };
        let mut cols = Vec::new();
        for (k, (p, _)) in req.wants.iter().enumerate() {
            let c = column_of(&names, p).ok_or_else(|| {
                missing(
                    req.keys.get(k).map_or("", String::as_str),
                    p,
                    format!("has no column `{p}` (nor `field.{p}`)"),
                )
            })?;
            cols.push(c);
        }
        let time = time_column(&names, Some(req)).ok_or_else(|| {
            let key = format!("topics.{}.time_column", req.topic);
            match &req.time_column {
                Some(c) => missing(&key, c, format!("has no column `{c}`")),
                None => missing(
                    &key,
                    "%time",
                    "has no time column `%time` or `t`: name it with `time_column` (and its `time_unit`)".into(),
                ),
            }
        })?;
        let stamp = match &req.stamp {
            None => None,
            Some(s) => match column_of(&names, s) {
                Some(c) => Some((
                    c,
                    req.time_unit_ns
                        .filter(|_| req.time_column.is_none())
                        .unwrap_or(1),
                )),
                None if req.stamp_optional => {
                    sink.no_stamp(i);
                    None
                }
                None => {
                    return Err(missing(
                        &req.stamp_key,
                        s,
                        format!("has no column `{s}` for the stamp"),
                    ));
                }
            },
        };
        plans.push(Plan {
            req: i,
            cols,
            stamp,
            time: (time.0, time.1),
        });
    }
    let mut rec = csv::ByteRecord::new();
    let mut nums: Vec<f64> = Vec::new();
    while r
        .read_byte_record(&mut rec)
        .map_err(|e| csv_err(path, &e))?
    {
        let line = rec.position().map_or(0, |p| p.line());
        let cell = |c: usize| -> &str {
            rec.get(c)
                .and_then(|b| std::str::from_utf8(b).ok())
                .unwrap_or("")
                .trim()
        };
        for p in &plans {
            let req = &requests[p.req];
            let bad = |c: usize, what: &str| Error::BadCsv {
                file: path.clone(),
                line,
                column: c + 1,
                detail: format!(
                    "`{}` in column `{}` is not {what}",
                    cell(c),
                    names.get(c).map_or("", String::as_str)
                ),
            };
            let log_ns =
                parse_time_ns(cell(p.time.0), p.time.1).ok_or_else(|| bad(p.time.0, "a time"))?;
            nums.clear();
            for (k, &c) in p.cols.iter().enumerate() {
                let s = cell(c);
                let v = if s.is_empty() || s.eq_ignore_ascii_case("nan") {
                    f64::NAN
                } else {
                    match req.wants.get(k).map(|w| w.1) {
                        Some(Want::Time) => parse_time_ns(s, 1).map_or(f64::NAN, |t| t as f64),
                        _ => match s {
                            "True" | "true" => 1.0,
                            "False" | "false" => 0.0,
                            _ => s.parse::<f64>().map_err(|_| bad(c, "a number"))?,
                        },
                    }
                };
                nums.push(v);
            }
            let stamp = match p.stamp {
                Some((c, unit)) => {
                    Some(parse_time_ns(cell(c), unit).ok_or_else(|| bad(c, "a time stamp"))?)
                }
                None => None,
            };
            sink.sample(p.req, log_ns, &nums, stamp);
        }
    }
    Ok(found)
}
