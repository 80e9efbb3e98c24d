//! `auv sweep SCENARIO.toml --runs N [--seed S] [--jobs J] [-o DIR] [--resume]`: Monte Carlo
//! runs of a scenario with the dispersions and metrics of its `[sweep]` section.
//!
//! Output directory:
//! - `summary.csv`: one row per run, in run order: `run`, `status` (`ok`/`failed`), the drawn
//!   value of every dispersed setting (column named by its path), every metric (column named
//!   by the metric), `reason` (why a run failed). Rows are written whole, flushed and
//!   fsynced at least once a second, so an interruption (Ctrl-C, SIGTERM, kill) leaves every
//!   finished run on disk; a torn last line after a hard kill is dropped by `--resume`.
//! - `sweep.json`: seed, run count, scenario fingerprint, and the statistics of the last
//!   invocation (written atomically).
//! - `runs/run_NNNNNN.csv|mcap` with `--trajectories`: per-run trajectories, each written
//!   atomically before its summary row.
//!
//! Each run draws from its own random streams `(seed, run, dispersion)`, so results do not
//! depend on `--jobs` or on the order runs finish in; a resumed sweep equals an uninterrupted
//! one.

use crate::commands::run::{Format, metadata};
use crate::diag::{CliError, CliResult, Diagnostic};
use crate::interrupt;
use crate::load::{self, Loaded};
use crate::output::atomic::{AtomicFile, write_atomic};
use crate::output::csv::{CsvSink, push_number, push_text};
use crate::output::mcap::McapSink;
use anyhow::Context;
use auv_core::scenario::rng::mix64;
use auv_core::scenario::sweep::{RunOutcome, SweepPlan};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{IsTerminal, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod summary;
pub use summary::{Done, read_done, reorder_summary};

/// One-line help.
pub const ABOUT: &str =
    "Monte Carlo sweep of a scenario: dispersed parameters, per-run metrics, summary CSV";

/// Arguments of `auv sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML) with a `[sweep]` section.
    pub scenario: PathBuf,
    /// Number of runs.
    #[arg(long)]
    pub runs: u64,
    /// Seed of the random draws (default: `[sweep] seed`, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory (default: `<scenario name>_sweep`).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Complete an interrupted sweep in the output directory: only the missing runs are run.
    #[arg(long)]
    pub resume: bool,
    /// Also write every run's trajectory to `runs/` in this format.
    #[arg(long, value_parser = ["csv", "mcap"])]
    pub trajectories: Option<String>,
    /// No progress bar or summary line.
    #[arg(short, long)]
    pub quiet: bool,
    /// Most output samples of one run (each goes through the metrics, and with
    /// `--trajectories` to a file); more is refused before the sweep starts.
    #[arg(long, default_value_t = auv_core::scenario::build::DEFAULT_MAX_SAMPLES)]
    pub max_samples: u64,
}

/// Rows kept for reordering at most: workers wait when they get this far ahead of the
/// writer, which bounds memory whatever the number of runs.
const WINDOW: u64 = 4096;

/// A fingerprint of the inputs of a sweep (scenario, vehicle and logged-input texts).
fn fingerprint(l: &Loaded) -> String {
    let mut h: u64 = 0x243F_6A88_85A3_08D3;
    for text in [&l.scenario_src.text, &l.vehicle_src.text]
        .into_iter()
        .chain(l.csv_src.as_ref().map(|s| &s.text))
    {
        for chunk in text.as_bytes().chunks(8) {
            let mut w = [0u8; 8];
            w[..chunk.len()].copy_from_slice(chunk);
            h = mix64(h ^ u64::from_le_bytes(w));
        }
        h = mix64(h ^ text.len() as u64);
    }
    format!("{h:016x}")
}

/// The summary header.
fn header(plan: &SweepPlan) -> String {
    let mut line = String::from("run,status");
    for d in &plan.dispersed {
        line.push(',');
        push_text(&mut line, &d.path);
    }
    for (name, _) in &plan.metrics {
        line.push(',');
        push_text(&mut line, name);
    }
    line.push_str(",reason\n");
    line
}

/// One summary row.
fn row(o: &RunOutcome) -> String {
    let mut line = String::with_capacity(256);
    line.push_str(&o.run.to_string());
    line.push_str(if o.failure.is_some() {
        ",failed"
    } else {
        ",ok"
    });
    for &v in &o.draws {
        line.push(',');
        push_number(&mut line, v);
    }
    for &v in &o.metrics {
        line.push(',');
        push_number(&mut line, v);
    }
    line.push(',');
    if let Some(r) = &o.failure {
        // One row is one line (a resume reads the summary a line at a time).
        push_text(&mut line, &r.replace(['\n', '\r'], " "));
    }
    line.push('\n');
    line
}

/// Refuses, before anything is written, a sweep that cannot fit: runs of more than
/// `--max-samples` samples, or summary rows and trajectories of the `todo` runs beyond the free
/// space of the output directory's file system.
fn check_room(
    args: &Args,
    loaded: &Loaded,
    plan: &SweepPlan,
    traj: Option<Format>,
    dir: &Path,
    todo: u64,
    copy_bytes: u64,
) -> CliResult {
    use crate::output::space::{available_bytes, human, trajectory_bytes};
    let nominal = loaded.scenario()?;
    // A summary row: every column as a 24-character number at most, the reason aside.
    let row_bytes = 24.0 * (3 + plan.dispersed.len() + plan.metrics.len()) as f64;
    let mut need = row_bytes * todo as f64 + copy_bytes as f64;
    let mut what = if copy_bytes > 0 {
        format!("{todo} summary rows and a copy of the summary (to put it in run order)")
    } else {
        format!("{todo} summary rows")
    };
    // Every sample of every run goes through the metrics (and to the trajectory).
    nominal
        .check_samples(args.max_samples)
        .map_err(|e| loaded.spec_error(&e))?;
    if let Some(fmt) = traj {
        let per_run = trajectory_bytes(&nominal, fmt, &metadata(loaded))?;
        need += per_run * todo as f64;
        what = format!(
            "{todo} runs x {} per trajectory ({} samples each, estimated from the nominal run) and the summary rows",
            human(per_run),
            nominal.sample_times.count()
        );
    }
    if let Some(avail) = available_bytes(dir)
        && need > avail as f64
    {
        let key = if traj.is_some() { "--trajectories" } else { "--runs" };
        return Err(Diagnostic::new(
            dir,
            format!(
                "the sweep would not fit on disk: {what} need about {}, and the file system has {} free",
                human(need),
                human(avail as f64)
            ),
        )
        .field(key)
        .expected(format!("at most {} on this file system", human(avail as f64)))
        .help("free space, write to another directory with -o, lower --runs, or leave out --trajectories")
        .into());
    }
    Ok(())
}

/// Removes the temporary files ([`AtomicFile`]'s `.NAME.XXXXXX.partial`) that a process
/// killed while writing left in `dir` (best effort).
fn remove_partials(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.ends_with(".partial") && e.path().is_file() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Writes `bytes` to `f` as far as it goes: the number of bytes written, and the error that
/// stopped it (a full disk part way through).
fn write_some(f: &mut File, bytes: &[u8]) -> (usize, std::io::Result<()>) {
    let mut done = 0;
    while done < bytes.len() {
        match f.write(&bytes[done..]) {
            Ok(0) => return (done, Err(std::io::ErrorKind::WriteZero.into())),
            Ok(n) => done += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return (done, Err(e)),
        }
    }
    (done, Ok(()))
}

/// Peak resident memory of this process, KiB (Linux; 0 elsewhere).
pub fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// CPU time (user + system) used by this process so far, s (Linux; 0 elsewhere). `/proc`
/// reports it in USER_HZ ticks, 100 per second on Linux.
pub fn cpu_secs() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command name in parentheses; utime and stime are 14 and 15.
            let rest = &s[s.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            let ut: f64 = f.get(11)?.parse().ok()?;
            let st: f64 = f.get(12)?.parse().ok()?;
            Some((ut + st) / 100.0)
        })
        .unwrap_or(0.0)
}

struct Meta {
    seed: u64,
    fingerprint: String,
}

fn read_meta(path: &Path) -> CliResult<Meta> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Diagnostic::new(path, format!("cannot read: {e}")))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Diagnostic::new(path, format!("not a sweep record: {e}")))?;
    let seed = v["seed"]
        .as_u64()
        .ok_or_else(|| Diagnostic::new(path, "no `seed` in the sweep record"))?;
    let fp = v["fingerprint"].as_str().unwrap_or("").to_string();
    Ok(Meta {
        seed,
        fingerprint: fp,
    })
}

fn write_trajectory(
    plan: &SweepPlan,
    dir: &Path,
    run: u64,
    fmt: Format,
    seed: u64,
    meta: &BTreeMap<String, String>,
    stop: &dyn Fn() -> bool,
) -> anyhow::Result<RunOutcome> {
    let ext = if fmt == Format::Csv { "csv" } else { "mcap" };
    let dest = dir.join(format!("run_{run:06}.{ext}"));
    let mut file = AtomicFile::create(&dest)?;
    let mut io_err: Option<anyhow::Error> = None;
    let outcome = match fmt {
        Format::Csv => {
            let mut sink = CsvSink::new(std::io::BufWriter::new(file.file()), &plan.columns.names)?;
            let o = plan.run(seed, run, |r| match sink.row(r) {
                Ok(()) => !stop(),
                Err(e) => {
                    io_err = Some(e.into());
                    false
                }
            });
            sink.finish()?;
            o
        }
        Format::Mcap => {
            let mut m = meta.clone();
            m.insert("run".into(), run.to_string());
            m.insert("seed".into(), seed.to_string());
            let mut sink =
                McapSink::new(std::io::BufWriter::new(file.file()), &plan.columns, 0, m)?;
            let o = plan.run(seed, run, |r| match sink.row(r) {
                Ok(()) => !stop(),
                Err(e) => {
                    io_err = Some(e);
                    false
                }
            });
            let mut w = sink.finish()?;
            w.flush()?;
            o
        }
    };
    if let Some(e) = io_err {
        return Err(e);
    }
    // A failed run keeps its trajectory up to the failure: that is what one wants to look at.
    if !outcome.stopped {
        file.commit()?;
    }
    Ok(outcome)
}

/// Runs `auv sweep`.
pub fn execute(args: Args) -> CliResult {
    interrupt::install();
    let loaded = load::load(&args.scenario)?;
    let plan = loaded.sweep_plan()?;
    if loaded.spec.sweep.is_none() && !args.quiet {
        eprintln!("note: the scenario has no [sweep] section: every run is the nominal scenario");
    }
    let stem = loaded.spec.name.clone().unwrap_or_else(|| {
        args.scenario
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned())
    });
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}_sweep")));
    let summary_path = dir.join("summary.csv");
    let meta_path = dir.join("sweep.json");
    let fp = fingerprint(&loaded);
    let head = header(&plan);
    let runs = args.runs;
    let mut seed = args
        .seed
        .or(loaded.spec.sweep.as_ref().and_then(|s| s.seed))
        .unwrap_or(0);

    let (done, already) = if args.resume {
        if !summary_path.exists() {
            return Err(
                Diagnostic::new(&summary_path, "nothing to resume: no summary here")
                    .help("run without --resume to start the sweep")
                    .into(),
            );
        }
        let meta = read_meta(&meta_path)?;
        if args.seed.is_some_and(|s| s != meta.seed) {
            return Err(Diagnostic::new(
                &meta_path,
                format!(
                    "the sweep was started with seed {}, not {}",
                    meta.seed,
                    args.seed.unwrap()
                ),
            )
            .help("resume without --seed, or start a new sweep in another directory")
            .into());
        }
        if meta.fingerprint != fp {
            return Err(Diagnostic::new(&meta_path, "the scenario, vehicle or input files changed since the sweep started")
                .help("resuming would mix results of different scenarios: start a new sweep in another directory")
                .into());
        }
        seed = meta.seed;
        // Temporary files of writes a hard kill interrupted.
        remove_partials(&dir);
        remove_partials(&dir.join("runs"));
        let done = read_done(&summary_path, &head, runs)?;
        let n = done.count();
        (done, n)
    } else {
        if summary_path.exists() {
            return Err(
                Diagnostic::new(&summary_path, "this directory already holds a sweep")
                    .help("pass --resume to complete it, or choose another directory with -o")
                    .into(),
            );
        }
        if dir.exists() && !dir.is_dir() {
            return Err(Diagnostic::new(&dir, "the output path is a file, not a directory")
                .expected("a directory for summary.csv and sweep.json (created if missing)")
                .help("choose another directory with -o")
                .into());
        }
        (Done::default(), 0)
    };
    let traj = args.trajectories.as_deref().map(|t| {
        if t == "csv" {
            Format::Csv
        } else {
            Format::Mcap
        }
    });
    // A resume that fills gaps puts the summary back in run order at the end: a copy of it.
    let reorder = args.resume && !done.is_prefix();
    let copy_bytes = if reorder {
        std::fs::metadata(&summary_path).map_or(0, |m| m.len())
    } else {
        0
    };
    check_room(&args, &loaded, &plan, traj, &dir, runs - already, copy_bytes)?;
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let runs_dir = dir.join("runs");
    if traj.is_some() {
        std::fs::create_dir_all(&runs_dir)?;
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let record = |stats: Option<serde_json::Value>| -> anyhow::Result<()> {
        let mut v = serde_json::json!({
            "seed": seed,
            "runs": runs,
            "fingerprint": fp,
            "scenario": loaded.scenario_src.path.display().to_string(),
            "vehicle": loaded.vehicle_src.path.display().to_string(),
            "auv_version": env!("CARGO_PKG_VERSION"),
        });
        if let Some(s) = stats {
            v["last_invocation"] = s;
        }
        write_atomic(&meta_path, serde_json::to_string_pretty(&v)?.as_bytes())
    };
    // Open (or create) the summary for appending.
    let mut summary = if args.resume {
        OpenOptions::new().append(true).open(&summary_path)?
    } else {
        record(None)?;
        // The header appears whole or not at all.
        if let Err(e) = write_atomic(&summary_path, head.as_bytes()) {
            let _ = std::fs::remove_file(&meta_path);
            return Err(e.context(format!("sweep in {}", dir.display())).into());
        }
        OpenOptions::new().append(true).open(&summary_path)?
    };
    summary.seek(SeekFrom::End(0))?;
    let mut good_len = summary.metadata()?.len();

    let todo = runs - already;
    let bar = if args.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(runs);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {elapsed_precise} [{wide_bar}] {pos}/{len} runs  {rate}  ETA {eta}  {msg}",
            )
            .expect("valid template")
            .with_key("rate", |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0} runs/s", s.per_sec());
            })
            .progress_chars("=> "),
        );
        b.set_position(already);
        b.reset_eta();
        b
    };
    // Runs in SIMD lanes when the scenario allows it (`AUV_SWEEP_LANES=0` runs them one by
    // one, for comparison: the summary is the same bytes).
    let lanes = traj.is_none()
        && plan.group_lanes() > 1
        && std::env::var_os("AUV_SWEEP_LANES").is_none_or(|v| v != "0");
    let group = if lanes { plan.group_lanes() as u64 } else { 1 };
    if !args.quiet
        && let Some(why) = plan.lanes_blocked()
    {
        eprintln!("note: runs one at a time, not in SIMD lanes: {why}");
    }
    let started = Instant::now();
    let meta = metadata(&loaded);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let next = AtomicU64::new(0);
    let written = AtomicU64::new(0);
    let abort_runs = || interrupt::count() >= 2;
    let failed_io = AtomicBool::new(false);
    // Room for a whole window, so that workers never wait for the writer while it fsyncs.
    let (tx, rx) = mpsc::sync_channel::<(u64, Result<String, String>)>(WINDOW as usize);
    let mut failed = 0u64;
    let mut completed = 0u64;
    let mut write_error: Option<anyhow::Error> = None;
    std::thread::scope(|s| {
        let done = &done;
        let plan = &plan;
        let meta = &meta;
        let runs_dir = &runs_dir;
        let next = &next;
        let written = &written;
        let failed_io = &failed_io;
        s.spawn(move || {
            pool.broadcast(|_| {
                let tx = tx.clone();
                'work: loop {
                    if interrupt::requested() || failed_io.load(Ordering::Relaxed) {
                        break;
                    }
                    // A group of consecutive runs (one per SIMD lane, or one).
                    let first = next.fetch_add(group, Ordering::Relaxed);
                    if first >= runs {
                        break;
                    }
                    let ids: Vec<u64> = (first..runs.min(first + group))
                        .filter(|&i| !done.contains(i))
                        .collect();
                    let Some(&last) = ids.last() else {
                        continue;
                    };
                    while last >= written.load(Ordering::Acquire) + WINDOW
                        && !interrupt::requested()
                    {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    let outcomes: Vec<(u64, anyhow::Result<RunOutcome>)> = match traj {
                        None if lanes => ids
                            .iter()
                            .copied()
                            .zip(plan.run_group(seed, &ids, &abort_runs).into_iter().map(Ok))
                            .collect(),
                        None => ids
                            .iter()
                            .map(|&i| (i, Ok(plan.run(seed, i, |_| !abort_runs()))))
                            .collect(),
                        Some(fmt) => ids
                            .iter()
                            .map(|&i| {
                                let o = write_trajectory(
                                    plan,
                                    runs_dir,
                                    i,
                                    fmt,
                                    seed,
                                    meta,
                                    &abort_runs,
                                );
                                (i, o)
                            })
                            .collect(),
                    };
                    for (i, outcome) in outcomes {
                        let msg = match outcome {
                            Ok(o) if o.stopped => continue,
                            Ok(o) => Ok(row(&o)),
                            Err(e) => Err(format!("{e:#}")),
                        };
                        if tx.send((i, msg)).is_err() {
                            break 'work;
                        }
                    }
                }
            });
            drop(tx);
        });
        // The writer: rows in run order through a bounded reorder buffer.
        let mut pending: BTreeMap<u64, String> = BTreeMap::new();
        let mut cursor = 0u64;
        let advance = |c: &mut u64| {
            while *c < runs && done.contains(*c) {
                *c += 1;
            }
        };
        advance(&mut cursor);
        written.store(cursor, Ordering::Release);
        let mut batch = String::new();
        let mut last_sync = Instant::now();
        let mut flush = |batch: &mut String, sync: bool| -> anyhow::Result<()> {
            if !batch.is_empty() {
                let (written, res) = write_some(&mut summary, batch.as_bytes());
                if let Err(e) = res {
                    // Keep whole rows only: cut the file after the last complete row.
                    let keep = batch.as_bytes()[..written]
                        .iter()
                        .rposition(|&b| b == b'\n')
                        .map_or(0, |i| i + 1);
                    let _ = summary.set_len(good_len + keep as u64);
                    let _ = summary.sync_data();
                    batch.clear();
                    return Err(anyhow::Error::from(e).context(
                        "cannot append to summary.csv (its rows up to here are whole; --resume completes the sweep once there is room)",
                    ));
                }
                good_len += written as u64;
                batch.clear();
            }
            if sync {
                summary.sync_data()?;
            }
            Ok(())
        };
        loop {
            let msg = rx.recv_timeout(Duration::from_millis(200));
            match msg {
                Ok((i, Ok(line))) => {
                    if line.contains(",failed,") {
                        failed += 1;
                    }
                    pending.insert(i, line);
                }
                Ok((i, Err(e))) => {
                    write_error.get_or_insert_with(|| anyhow::anyhow!("run {i}: {e}"));
                    failed_io.store(true, Ordering::Relaxed);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            while let Some(line) = pending.remove(&cursor) {
                batch.push_str(&line);
                completed += 1;
                cursor += 1;
                advance(&mut cursor);
            }
            written.store(cursor, Ordering::Release);
            bar.set_position(already + completed);
            if failed > 0 {
                bar.set_message(format!("{failed} failed"));
            }
            let due = last_sync.elapsed() >= Duration::from_secs(1);
            if (due || batch.len() > 1 << 16)
                && let Err(e) = flush(&mut batch, due)
            {
                write_error.get_or_insert(e);
                failed_io.store(true, Ordering::Relaxed);
            }
            if due {
                last_sync = Instant::now();
            }
        }
        // Interrupted runs leave gaps: write what finished after them too (resume fills the
        // gaps; rows stay whole).
        for (_, line) in std::mem::take(&mut pending) {
            batch.push_str(&line);
            completed += 1;
        }
        if let Err(e) = flush(&mut batch, true) {
            write_error.get_or_insert(e);
        }
    });
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let stats = serde_json::json!({
        "jobs": jobs,
        "runs_done": completed,
        "runs_failed": failed,
        "elapsed_secs": elapsed,
        "runs_per_sec": if elapsed > 0.0 { completed as f64 / elapsed } else { 0.0 },
        "peak_rss_kib": peak_rss_kib(),
        "cpu_secs": cpu_secs(),
        "interrupted": interrupt::requested(),
    });
    record(Some(stats))?;
    if let Some(e) = write_error {
        return Err(CliError::Other(
            e.context(format!("sweep in {}", dir.display())),
        ));
    }
    drop(summary);
    if reorder {
        // The rows this resume appended fill gaps: the summary becomes what an uninterrupted
        // sweep writes (byte for byte once complete), atomically.
        reorder_summary(&summary_path).map_err(|e| {
            CliError::Other(e.context(format!(
                "cannot put {} in run order (its rows are all there; `--resume` tries again)",
                summary_path.display()
            )))
        })?;
    }
    let total = already + completed;
    if interrupt::requested() && total < runs {
        return Err(CliError::Interrupted(format!(
            "{total} of {runs} runs are in {}; complete them with `auv sweep {} --runs {runs} -o {} --resume`",
            summary_path.display(),
            args.scenario.display(),
            dir.display()
        )));
    }
    if !args.quiet {
        eprintln!(
            "{} runs ({} ok, {} failed) in {:.2} s: {:.1} runs/s with {} jobs; summary in {}",
            completed,
            completed - failed,
            failed,
            elapsed,
            completed as f64 / elapsed.max(1e-9),
            jobs,
            summary_path.display()
        );
        if todo == 0 {
            eprintln!("nothing to do: all {runs} runs were already done");
        }
    }
    Ok(())
}
