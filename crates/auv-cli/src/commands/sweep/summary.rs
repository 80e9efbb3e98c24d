//! The summary file of a sweep on `--resume`: which runs it holds (read streaming), and
//! putting its rows back in run order when an interrupted invocation left them out of it.
//!
//! An invocation writes its rows in run order, but one that is interrupted (Ctrl-C, a full
//! disk) also writes the runs that finished after the first missing one, so the file has
//! gaps; the resume fills them by appending. The file is then a few ascending *segments*
//! (one per invocation), and [`reorder_summary`] merges them: a k-way merge into a temporary
//! file renamed over the summary, memory of one line per segment whatever the number of
//! rows, the summary whole on disk at every moment.

use crate::diag::{CliResult, Diagnostic};
use anyhow::Context;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::fs::FileExt;
use std::path::Path;

/// The runs a summary already holds: their indices, sorted (memory in proportion to the
/// rows on disk, not to `--runs`).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Done(Vec<u64>);

impl Done {
    /// Whether run `i` is done.
    pub fn contains(&self, i: u64) -> bool {
        self.0.binary_search(&i).is_ok()
    }

    /// Number of runs done.
    pub fn count(&self) -> u64 {
        self.0.len() as u64
    }
}

/// Which runs below `runs` a summary file already holds; drops a torn last line (no
/// newline) from the file. Reads the file streaming, a line at a time, keeping only the run
/// index of each line (a line of any length costs no memory).
pub fn read_done(path: &Path, expected_header: &str, runs: u64) -> CliResult<Done> {
    let f = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, &f);
    let mut offset: u64 = 0;
    let mut line_no = 0usize;
    let mut head = Vec::new();
    let mut done = Vec::new();
    loop {
        // One line: its first field (up to 24 bytes kept), whether it ended in '\n'.
        let start = offset;
        let mut first = Vec::new();
        let mut in_first = true;
        let mut ended = false;
        let keep_head = line_no == 0;
        loop {
            let buf = r.fill_buf().with_context(|| format!("cannot read {}", path.display()))?;
            if buf.is_empty() {
                break;
            }
            let (n, nl) = match buf.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (buf.len(), false),
            };
            let piece = &buf[..n - usize::from(nl)];
            if keep_head {
                if head.len() <= expected_header.len() {
                    head.extend_from_slice(&piece[..piece.len().min(expected_header.len() + 1)]);
                }
            } else if in_first {
                let upto = piece.iter().position(|&b| b == b',');
                let part = &piece[..upto.unwrap_or(piece.len())];
                if first.len() < 24 {
                    first.extend_from_slice(&part[..part.len().min(24 - first.len())]);
                }
                in_first = upto.is_none();
            }
            r.consume(n);
            offset += n as u64;
            if nl {
                ended = true;
                break;
            }
        }
        if offset == start {
            break; // end of file
        }
        if !ended {
            // A torn last line (a hard kill while appending): drop it.
            drop(r);
            f.set_len(start)?;
            f.sync_all()?;
            break;
        }
        line_no += 1;
        if keep_head {
            head.push(b'\n');
            if head != expected_header.as_bytes() {
                return Err(Diagnostic::new(
                    path,
                    "this summary was written by a different sweep (its columns differ)",
                )
                .expected(format!("the header {}", expected_header.trim_end()))
                .help("run without --resume into a new directory")
                .into());
            }
            continue;
        }
        match std::str::from_utf8(&first).ok().and_then(|s| s.parse::<u64>().ok()) {
            Some(i) if i < runs => done.push(i),
            Some(_) => {}
            None => {
                return Err(Diagnostic::new(
                    path,
                    format!("line {line_no} is not a summary row (it does not start with a run number)"),
                )
                .expected("rows `run,status,...` as this sweep writes them")
                .help("remove the line, or start the sweep again in a new directory")
                .into());
            }
        }
    }
    if line_no == 0 {
        return Err(Diagnostic::new(path, "the summary has no header line")
            .expected(format!("the header {}", expected_header.trim_end()))
            .help("run without --resume into a new directory")
            .into());
    }
    done.sort_unstable();
    done.dedup();
    Ok(Done(done))
}

impl Done {
    /// True when the runs done are `0..count` (an uninterrupted prefix): appending the
    /// others keeps the summary in run order.
    pub fn is_prefix(&self) -> bool {
        self.0.last().is_none_or(|&l| l + 1 == self.count())
    }
}

/// The run index of a summary row (its first field).
fn run_of(line: &[u8]) -> Option<u64> {
    let end = line
        .iter()
        .position(|&b| b == b',' || b == b'\n')
        .unwrap_or(line.len());
    std::str::from_utf8(&line[..end]).ok()?.trim().parse().ok()
}

/// Reads a byte range of a file through positioned reads (several readers share one file).
struct Range<'a> {
    f: &'a File,
    pos: u64,
    end: u64,
}

impl Read for Range<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let want = (self.end - self.pos).min(buf.len() as u64) as usize;
        if want == 0 {
            return Ok(0);
        }
        let n = self.f.read_at(&mut buf[..want], self.pos)?;
        self.pos += n as u64;
        Ok(n)
    }
}

/// Puts the rows of a summary (header first) in run order, when they are not: returns
/// whether it rewrote the file. The rows must be whole lines (as after [`read_done`]).
pub fn reorder_summary(path: &Path) -> anyhow::Result<bool> {
    let f = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let len = f.metadata()?.len();
    // One pass: the header's length and where each ascending segment starts.
    let mut r = BufReader::with_capacity(
        1 << 16,
        Range {
            f: &f,
            pos: 0,
            end: len,
        },
    );
    let mut line = Vec::new();
    let header_len = r.read_until(b'\n', &mut line)? as u64;
    let mut starts = vec![header_len];
    let mut at = header_len;
    let mut last: Option<u64> = None;
    loop {
        line.clear();
        let n = r.read_until(b'\n', &mut line)? as u64;
        if n == 0 {
            break;
        }
        let run = run_of(&line).with_context(|| {
            format!("{}: a row at byte {at} has no run number", path.display())
        })?;
        if last.is_some_and(|l| run < l) {
            starts.push(at);
        }
        last = Some(run);
        at += n;
    }
    drop(r);
    if starts.len() == 1 {
        return Ok(false);
    }
    // The merge: the current row of every segment in a heap by run index.
    let mut readers: Vec<BufReader<Range<'_>>> = starts
        .iter()
        .zip(starts.iter().skip(1).chain(std::iter::once(&len)))
        .map(|(&pos, &end)| BufReader::with_capacity(8192, Range { f: &f, pos, end }))
        .collect();
    let mut lines: Vec<Vec<u8>> = vec![Vec::new(); readers.len()];
    let mut heap = BinaryHeap::new();
    let next = |k: usize,
                    readers: &mut [BufReader<Range<'_>>],
                    lines: &mut [Vec<u8>],
                    heap: &mut BinaryHeap<Reverse<(u64, usize)>>|
     -> anyhow::Result<()> {
        lines[k].clear();
        if readers[k].read_until(b'\n', &mut lines[k])? > 0 {
            let run = run_of(&lines[k]).context("a summary row without a run number")?;
            heap.push(Reverse((run, k)));
        }
        Ok(())
    };
    for k in 0..readers.len() {
        next(k, &mut readers, &mut lines, &mut heap)?;
    }
    let mut out = crate::output::atomic::AtomicFile::create(path)?;
    {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out.file());
        let mut head = vec![0u8; header_len as usize];
        f.read_exact_at(&mut head, 0)?;
        w.write_all(&head)?;
        while let Some(Reverse((_, k))) = heap.pop() {
            w.write_all(&lines[k])?;
            next(k, &mut readers, &mut lines, &mut heap)?;
        }
        w.flush()
            .with_context(|| format!("cannot write the reordered {}", path.display()))?;
    }
    out.commit()?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "run,status,x_final,reason\n";

    fn row(i: u64) -> String {
        // A reason with a comma in quotes: only the first field is the run index.
        format!("{i},ok,{}.5,\"a, b\"\n", i * 3)
    }

    fn file_of(runs: &[u64]) -> String {
        let mut s = String::from(HEADER);
        for &i in runs {
            s.push_str(&row(i));
        }
        s
    }

    #[test]
    fn a_summary_with_gaps_filled_by_a_resume_becomes_the_uninterrupted_one() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.csv");
        // The first invocation stopped with runs 3, 4 and 8 missing (it had also written
        // the runs that finished after the first gap): not a prefix, so the resume that
        // appends them reorders.
        std::fs::write(&p, file_of(&[0, 1, 2, 5, 6, 7, 9])).unwrap();
        let Ok(done) = read_done(&p, HEADER, 10) else {
            panic!("read_done refused a valid summary")
        };
        assert_eq!(done.count(), 7);
        assert!(!done.is_prefix(), "runs 3, 4 and 8 are missing");
        assert!(!done.contains(3) && done.contains(9));
        std::fs::write(&p, file_of(&[0, 1, 2, 5, 6, 7, 9, 3, 4, 8])).unwrap();
        assert!(reorder_summary(&p).unwrap(), "the file was rewritten");
        let want = file_of(&(0..10).collect::<Vec<_>>());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), want);
        // Already in order: left alone.
        assert!(!reorder_summary(&p).unwrap());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), want);
        // No temporary file is left beside it.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["summary.csv"]);
    }

    #[test]
    fn an_in_order_prefix_needs_no_reordering_and_a_torn_last_line_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.csv");
        let mut text = file_of(&[0, 1, 2, 3]);
        text.push_str("4,ok,12"); // a hard kill in the middle of an append
        std::fs::write(&p, &text).unwrap();
        let Ok(done) = read_done(&p, HEADER, 10) else {
            panic!("read_done refused a valid summary")
        };
        assert_eq!(done.count(), 4);
        assert!(done.is_prefix());
        assert!((0..4).all(|i| done.contains(i)) && !done.contains(4));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), file_of(&[0, 1, 2, 3]));
        // A gap at the start is not a prefix.
        std::fs::write(&p, file_of(&[1, 2])).unwrap();
        let Ok(done) = read_done(&p, HEADER, 10) else {
            panic!("read_done refused a valid summary")
        };
        assert!(!done.is_prefix());
    }
}
