//! Room on disk: the free space of the file system a path is (or will be) on, and the size of
//! a trajectory file estimated from the first samples of the nominal run, so that a sweep that
//! cannot fit is refused before it starts.

use crate::commands::run::Format;
use crate::output::csv::CsvSink;
use crate::output::mcap::McapSink;
use auv_core::scenario::Scenario;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

/// Bytes available to an unprivileged writer on the file system of `path` or, when it does
/// not exist yet, of its nearest existing ancestor; `None` when it cannot be told.
pub fn available_bytes(path: &Path) -> Option<u64> {
    let mut p = path;
    loop {
        if p.exists() {
            break;
        }
        p = match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => q,
            _ => Path::new("."),
        };
        if p == Path::new(".") {
            break;
        }
    }
    let st = nix::sys::statvfs::statvfs(p).ok()?;
    Some((st.blocks_available() as u64).saturating_mul(st.fragment_size() as u64))
}

/// Estimated size of one run's trajectory file, bytes: a line through the file sizes after
/// 64 and 128 samples of `scenario` (the nominal run), extended to all its samples. Counts
/// the file's fixed part (header, MCAP schemas, metadata and summary) once.
pub fn trajectory_bytes(
    scenario: &Scenario,
    fmt: Format,
    meta: &BTreeMap<String, String>,
) -> anyhow::Result<f64> {
    let size = |n: u64| {
        let mut sc = scenario.clone();
        sc.sample_times = sc.sample_times.prefix(n);
        written_bytes(&mut sc, fmt, meta)
    };
    let (s64, s128) = (size(64)?, size(128)?);
    let per_sample = (s128 as f64 - s64 as f64).max(0.0) / 64.0;
    let fixed = (s64 as f64 - 64.0 * per_sample).max(0.0);
    Ok(fixed + per_sample * scenario.sample_times.count() as f64)
}

/// Size of the file of `scenario`'s run (a short one) written in memory.
fn written_bytes(
    scenario: &mut Scenario,
    fmt: Format,
    meta: &BTreeMap<String, String>,
) -> anyhow::Result<u64> {
    let n = scenario.sample_times.len();
    let mut io_err = None;
    let bytes = match fmt {
        Format::Csv => {
            let mut out = Vec::new();
            let mut sink = CsvSink::new(&mut out, &scenario.columns.names)?;
            let _ = scenario.run(|r| match sink.row(r) {
                Ok(()) => true,
                Err(e) => {
                    io_err = Some(anyhow::Error::from(e));
                    false
                }
            });
            sink.finish()?;
            out.len()
        }
        Format::Mcap => {
            let mut sink =
                McapSink::new(Cursor::new(Vec::new()), &scenario.columns, n, meta.clone())?;
            let _ = scenario.run(|r| match sink.row(r) {
                Ok(()) => true,
                Err(e) => {
                    io_err = Some(e);
                    false
                }
            });
            sink.finish()?.into_inner().len()
        }
    };
    match io_err {
        Some(e) => Err(e),
        None => Ok(bytes as u64),
    }
}

/// `n` bytes in words (`1.2 GB`).
pub fn human(n: f64) -> String {
    const UNITS: [&str; 6] = ["bytes", "kB", "MB", "GB", "TB", "PB"];
    let mut v = n;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} bytes")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}
