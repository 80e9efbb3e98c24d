//! The campaign: a parent that makes the inputs and a worker process that runs them.
//!
//! The parent sends each case to the worker (`auv-fuzz --worker TARGET`) over a pipe and
//! reads one status per case back, with a few cases in flight. The worker runs each case
//! under `catch_unwind` (a panic is a finding with its message) and an address-space limit
//! (an allocation sized by an input number fails and aborts the worker). When the worker
//! dies (abort, stack overflow, signal) the oldest case in flight is the culprit; when no
//! status comes within the time bound the worker is killed and the case is a hang. Either
//! way the case is saved to the crash directory and a fresh worker takes over.

use crate::{Rng, Target, Verdict, corpus_dir, mutate::mutate, read_dir_files};
use std::collections::VecDeque;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Settings of a campaign.
#[derive(Debug, Clone)]
pub struct Options {
    /// Most cases to run.
    pub cases: u64,
    /// Most wall-clock time, s.
    pub seconds: f64,
    /// Seed of the input generator.
    pub seed: u64,
    /// Time bound of one case, s.
    pub timeout_secs: f64,
    /// Where crashing inputs are saved (`<dir>/<target>/`).
    pub crash_dir: PathBuf,
    /// Largest input, bytes.
    pub max_len: usize,
    /// The worker's address-space limit, bytes.
    pub memory_limit: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            cases: 10_000,
            seconds: f64::INFINITY,
            seed: 0,
            timeout_secs: 10.0,
            crash_dir: crate::workspace_root().join("target/fuzz-crashes"),
            max_len: 16 * 1024,
            memory_limit: 4 << 30,
        }
    }
}

/// What a campaign found.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Cases run.
    pub cases: u64,
    /// Inputs read and used.
    pub accepted: u64,
    /// Inputs refused with an input error (exit code 2).
    pub rejected: u64,
    /// Findings: (kind, message, saved file).
    pub findings: Vec<(String, String, PathBuf)>,
    /// Wall-clock time, s.
    pub elapsed_secs: f64,
}

/// One status from the worker.
enum Status {
    Verdict(Verdict),
}

struct Worker {
    child: Child,
    /// Cases to the thread that writes them to the worker's standard input: the parent
    /// never blocks on a full pipe (a hung worker reads nothing, and 16 cases in flight
    /// are more than a pipe holds), so it always gets to the time bound.
    cases: Sender<Vec<u8>>,
    statuses: Receiver<Status>,
    stderr: Arc<Mutex<Vec<u8>>>,
}

impl Worker {
    fn spawn(exe: &Path, target: &str, opts: &Options) -> std::io::Result<Self> {
        let mut child = Command::new(exe)
            .args([
                "--worker",
                target,
                "--memory-limit",
                &opts.memory_limit.to_string(),
            ])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()?;
        let mut stdin = BufWriter::new(child.stdin.take().expect("piped"));
        let (cases, to_write) = mpsc::channel::<Vec<u8>>();
        std::thread::spawn(move || {
            // Ends when the worker is gone (a write fails) or the parent drops the sender.
            for case in to_write {
                let framed = stdin
                    .write_all(&(case.len() as u32).to_le_bytes())
                    .and_then(|()| stdin.write_all(&case))
                    .and_then(|()| stdin.flush());
                if framed.is_err() {
                    break;
                }
            }
        });
        let mut out = BufReader::new(child.stdout.take().expect("piped"));
        let (tx, statuses) = mpsc::channel();
        std::thread::spawn(move || {
            loop {
                let mut b = [0u8; 1];
                if out.read_exact(&mut b).is_err() {
                    break;
                }
                let v = match b[0] {
                    0 => Verdict::Accepted,
                    1 => Verdict::Rejected,
                    _ => match read_frame(&mut out) {
                        Some(m) => Verdict::Finding(String::from_utf8_lossy(&m).into_owned()),
                        None => break,
                    },
                };
                if tx.send(Status::Verdict(v)).is_err() {
                    break;
                }
            }
        });
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let mut err = child.stderr.take().expect("piped");
        let sink = stderr.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = err.read(&mut buf) {
                if n == 0 {
                    break;
                }
                let mut s = sink.lock().unwrap_or_else(|e| e.into_inner());
                s.extend_from_slice(&buf[..n]);
                if s.len() > 8192 {
                    let cut = s.len() - 4096;
                    s.drain(..cut);
                }
            }
        });
        Ok(Self {
            child,
            cases,
            statuses,
            stderr,
        })
    }

    /// Queues a case for the worker; an error when the worker is known to be gone.
    fn send(&mut self, case: &[u8]) -> std::io::Result<()> {
        self.cases
            .send(case.to_vec())
            .map_err(|_| std::io::Error::from(std::io::ErrorKind::BrokenPipe))
    }

    /// Kills the worker; its exit status and the end of its standard error.
    fn end(mut self) -> String {
        let _ = self.child.kill();
        let status = self
            .child
            .wait()
            .map(|s| format!("{s}"))
            .unwrap_or_default();
        // The worker's scratch files (it cannot remove them itself when it is killed).
        let _ = std::fs::remove_dir_all(crate::targets::scratch_dir(self.child.id()));
        // Give the reader thread a moment to collect the last words.
        std::thread::sleep(Duration::from_millis(20));
        let err = self.stderr.lock().unwrap_or_else(|e| e.into_inner());
        let tail = String::from_utf8_lossy(&err);
        let tail = tail.lines().rev().take(6).collect::<Vec<_>>();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        format!("worker {status}; stderr: {}", tail.join(" | "))
    }
}

fn read_frame(r: &mut impl Read) -> Option<Vec<u8>> {
    let mut len = [0u8; 4];
    r.read_exact(&mut len).ok()?;
    let n = u32::from_le_bytes(len) as usize;
    let mut v = vec![0u8; n];
    r.read_exact(&mut v).ok()?;
    Some(v)
}

/// FNV-1a, for file names of saved cases.
fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The input generator of a campaign: corpus mutations, structured inputs, and mutations of
/// structured inputs.
pub struct Inputs<'a> {
    target: &'a Target,
    corpus: Vec<Vec<u8>>,
    rng: Rng,
    max_len: usize,
}

impl<'a> Inputs<'a> {
    /// The generator of `target`, seeded.
    pub fn new(target: &'a Target, seed: u64, max_len: usize) -> Self {
        let corpus: Vec<Vec<u8>> = read_dir_files(&corpus_dir(target.name))
            .into_iter()
            .map(|(_, b)| b)
            .collect();
        Self {
            target,
            corpus,
            rng: Rng::new(seed),
            max_len,
        }
    }

    /// Seeds in the corpus.
    pub fn corpus_len(&self) -> usize {
        self.corpus.len()
    }

    /// The next input.
    pub fn next_case(&mut self) -> Vec<u8> {
        let structured = |rng: &mut Rng, t: &Target| {
            let n = 64 + rng.below(1024);
            let raw = rng.bytes(n);
            let mut u = arbitrary::Unstructured::new(&raw);
            (t.generate)(&mut u)
        };
        let pick = self.rng.below(8);
        let mut data = if self.corpus.is_empty() || pick < 2 {
            structured(&mut self.rng, self.target)
        } else {
            self.corpus[self.rng.below(self.corpus.len())].clone()
        };
        if pick != 0 {
            let other = if self.corpus.is_empty() || self.rng.one_in(2) {
                structured(&mut self.rng, self.target)
            } else {
                self.corpus[self.rng.below(self.corpus.len())].clone()
            };
            mutate(
                &mut self.rng,
                &mut data,
                &other,
                self.target.dictionary,
                self.max_len,
            );
        }
        data
    }
}

/// Runs a campaign of `target` with the worker binary `exe`; `progress` is told the report
/// every few seconds.
pub fn campaign(
    exe: &Path,
    target: &Target,
    opts: &Options,
    mut progress: impl FnMut(&Report),
) -> std::io::Result<Report> {
    const IN_FLIGHT: usize = 16;
    let started = Instant::now();
    let mut report = Report::default();
    let mut inputs = Inputs::new(target, opts.seed, opts.max_len);
    let mut worker = Worker::spawn(exe, target.name, opts)?;
    let mut flight: VecDeque<Vec<u8>> = VecDeque::new();
    let mut sent = 0u64;
    let timeout = Duration::from_secs_f64(opts.timeout_secs);
    let mut last_progress = Instant::now();
    let crash_dir = opts.crash_dir.join(target.name);
    let save = |kind: &str, case: &[u8], msg: &str, report: &mut Report| {
        let _ = std::fs::create_dir_all(&crash_dir);
        let p = crash_dir.join(format!("{kind}-{:016x}", fnv(case)));
        let _ = std::fs::write(&p, case);
        let _ = std::fs::write(p.with_extension("txt"), msg);
        report.findings.push((kind.to_string(), msg.to_string(), p));
    };
    let out_of_time = |started: &Instant| started.elapsed().as_secs_f64() >= opts.seconds;
    loop {
        while flight.len() < IN_FLIGHT && sent < opts.cases && !out_of_time(&started) {
            let case = inputs.next_case();
            if worker.send(&case).is_err() {
                // The worker is gone: its statuses tell which case it died on.
                flight.push_back(case);
                break;
            }
            flight.push_back(case);
            sent += 1;
        }
        if flight.is_empty() {
            break;
        }
        match worker.statuses.recv_timeout(timeout) {
            Ok(Status::Verdict(v)) => {
                let case = flight.pop_front().expect("a case in flight");
                report.cases += 1;
                match v {
                    Verdict::Accepted => report.accepted += 1,
                    Verdict::Rejected => report.rejected += 1,
                    Verdict::Finding(m) => save("finding", &case, &m, &mut report),
                }
            }
            Err(e) => {
                let kind = match e {
                    RecvTimeoutError::Timeout => "hang",
                    RecvTimeoutError::Disconnected => "crash",
                };
                let case = flight.pop_front().expect("a case in flight");
                report.cases += 1;
                let words = worker.end();
                let msg = if kind == "hang" {
                    format!("no answer within {} s; {words}", opts.timeout_secs)
                } else {
                    words
                };
                save(kind, &case, &msg, &mut report);
                // The other cases in flight are sent again to a new worker.
                worker = Worker::spawn(exe, target.name, opts)?;
                let rest: Vec<Vec<u8>> = flight.drain(..).collect();
                for c in rest {
                    if worker.send(&c).is_ok() {
                        flight.push_back(c);
                    }
                }
            }
        }
        if last_progress.elapsed() >= Duration::from_secs(5) {
            report.elapsed_secs = started.elapsed().as_secs_f64();
            progress(&report);
            last_progress = Instant::now();
        }
    }
    let _ = worker.end();
    report.elapsed_secs = started.elapsed().as_secs_f64();
    Ok(report)
}

/// The worker: reads cases from standard input, answers one status each on standard output.
pub fn worker(target: &Target, memory_limit: u64) -> std::io::Result<()> {
    use nix::sys::resource::{Resource, setrlimit};
    setrlimit(Resource::RLIMIT_AS, memory_limit, memory_limit).map_err(std::io::Error::from)?;
    let last_panic: &'static Mutex<String> = Box::leak(Box::new(Mutex::new(String::new())));
    std::panic::set_hook(Box::new(move |info| {
        let mut m = last_panic.lock().unwrap_or_else(|e| e.into_inner());
        *m = format!("panic: {info}");
    }));
    let mut input = BufReader::new(std::io::stdin().lock());
    let mut out = BufWriter::new(std::io::stdout().lock());
    while let Some(case) = read_frame(&mut input) {
        let v = std::panic::catch_unwind(|| (target.run)(&case)).unwrap_or_else(|_| {
            let m = last_panic.lock().unwrap_or_else(|e| e.into_inner());
            Verdict::Finding(m.clone())
        });
        match v {
            Verdict::Accepted => out.write_all(&[0])?,
            Verdict::Rejected => out.write_all(&[1])?,
            Verdict::Finding(m) => {
                out.write_all(&[2])?;
                out.write_all(&(m.len() as u32).to_le_bytes())?;
                out.write_all(m.as_bytes())?;
            }
        }
        out.flush()?;
    }
    Ok(())
}

/// Runs `target` on `case` in this process (replay of a saved case): its verdict, a panic
/// as a finding.
pub fn replay(target: &Target, case: &[u8]) -> Verdict {
    std::panic::catch_unwind(|| (target.run)(case))
        .unwrap_or_else(|e| Verdict::Finding(format!("panic: {:?}", e.downcast_ref::<String>())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn big(_: &mut arbitrary::Unstructured<'_>) -> Vec<u8> {
        vec![b'x'; 60_000]
    }

    fn never(_: &[u8]) -> Verdict {
        Verdict::Accepted
    }

    #[test]
    fn a_worker_that_never_answers_is_killed_and_reported() {
        // A "worker" that reads nothing and never answers (as a worker stuck in its first
        // case): the cases (60 kB each, 16 in flight: far more than a 64 kB pipe holds)
        // cannot all be written to it, and the parent must still reach its time bound,
        // kill it, report a hang, and move on. Three cases: three hangs of 0.3 s each.
        let dir = tempfile::tempdir().unwrap();
        let exe = dir.path().join("stuck-worker");
        std::fs::write(&exe, "#!/bin/sh\nexec sleep 600\n").unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
        let target = Target {
            name: "stuck-probe",
            about: "a worker that never answers",
            run: never,
            generate: big,
            dictionary: &[],
        };
        let opts = Options {
            cases: 3,
            timeout_secs: 0.3,
            crash_dir: dir.path().join("crashes"),
            max_len: 1 << 20,
            ..Options::default()
        };
        let (tx, rx) = mpsc::channel();
        let probe = exe.clone();
        std::thread::spawn(move || {
            let _ = tx.send(campaign(&probe, &target, &opts, |_| {}).map_err(|e| e.to_string()));
        });
        // 3 x 0.3 s plus spawning; 30 s means the parent is stuck (the old blocking write).
        let report = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the campaign is stuck on a worker that never answers")
            .unwrap();
        assert_eq!(report.cases, 3, "{report:?}");
        assert_eq!(report.findings.len(), 3, "{report:?}");
        for (kind, msg, path) in &report.findings {
            assert_eq!(kind, "hang", "{msg}");
            assert!(msg.starts_with("no answer within 0.3 s"), "{msg}");
            assert!(path.is_file(), "{}", path.display());
        }
        assert!(report.elapsed_secs < 10.0, "{report:?}");
    }
}
