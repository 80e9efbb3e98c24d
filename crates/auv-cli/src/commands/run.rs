//! `auv run SCENARIO.toml [-o OUT.csv|OUT.mcap]`: simulate one scenario.

use crate::diag::{CliError, CliResult, Diagnostic};
use crate::interrupt;
use crate::load;
use crate::output::atomic::AtomicFile;
use crate::output::csv::CsvSink;
use crate::output::mcap::McapSink;
use anyhow::Context;
use auv_core::scenario::build::{IntegratorChoice, Scenario};
use auv_core::scenario::run::{RunError, RunInfo};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One-line help.
pub const ABOUT: &str = "Simulate a scenario file and write the trajectory as CSV or MCAP";

/// Arguments of `auv run`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Output file: `.csv` or `.mcap` (default: `<scenario name>.csv` in the current
    /// directory; `-` writes CSV to standard output).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// Most output samples (rows) a run may write; a scenario asking for more is refused
    /// before anything runs.
    #[arg(long, default_value_t = auv_core::scenario::build::DEFAULT_MAX_SAMPLES)]
    pub max_samples: u64,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CSV.
    Csv,
    /// MCAP (Foxglove).
    Mcap,
}

/// The format of an output path, from its extension.
pub fn format_of(path: &Path) -> CliResult<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("csv") => Ok(Format::Csv),
        Some("mcap") => Ok(Format::Mcap),
        _ => Err(
            Diagnostic::new(path, "cannot tell the output format from the file name")
                .expected("a file name ending in `.csv` or `.mcap`")
                .into(),
        ),
    }
}

/// Metadata recorded in MCAP files.
pub fn metadata(loaded: &load::Loaded) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert(
        "scenario_file".into(),
        loaded.scenario_src.path.display().to_string(),
    );
    m.insert("scenario".into(), loaded.scenario_src.text.clone());
    m.insert(
        "vehicle_file".into(),
        loaded.vehicle_src.path.display().to_string(),
    );
    m.insert("vehicle".into(), loaded.params.name.clone());
    m.insert(
        "frames".into(),
        "positions NED (x north, y east, z down), body FRD; world = ENU for display".into(),
    );
    m.insert("auv_version".into(), env!("CARGO_PKG_VERSION").into());
    m
}

/// Writes the rows of `scenario` to `file` in `format`; stops on interruption.
pub fn write_run(
    scenario: &mut Scenario,
    format: Format,
    file: &mut std::fs::File,
    meta: BTreeMap<String, String>,
    stop: &dyn Fn() -> bool,
) -> anyhow::Result<Result<auv_core::scenario::RunInfo, RunError>> {
    let mut io_err: Option<anyhow::Error> = None;
    let result = match format {
        Format::Csv => write_csv(
            std::io::BufWriter::with_capacity(1 << 16, &mut *file),
            &scenario.columns.names.clone(),
            stop,
            |out| scenario.run(out),
        )?,
        Format::Mcap => {
            let n = scenario.sample_times.len();
            let mut sink = McapSink::new(
                std::io::BufWriter::with_capacity(1 << 16, &mut *file),
                &scenario.columns,
                n,
                meta,
            )?;
            let r = scenario.run(|row| match sink.row(row) {
                Ok(()) => !stop(),
                Err(e) => {
                    io_err = Some(e);
                    false
                }
            });
            if io_err.is_none() && r.is_ok() {
                let mut w = sink.finish()?;
                w.flush()?;
            }
            r
        }
    };
    if let Some(e) = io_err {
        return Err(e);
    }
    Ok(result)
}

/// Writes the rows a run produces as CSV to `out` (flushed at the end), stopping on
/// interruption. An I/O error ends the run and is returned as the outer error.
fn write_csv<W: Write>(
    out: W,
    names: &[String],
    stop: &dyn Fn() -> bool,
    run: impl FnOnce(&mut dyn FnMut(&[f64]) -> bool) -> Result<RunInfo, RunError>,
) -> std::io::Result<Result<RunInfo, RunError>> {
    let mut sink = CsvSink::new(out, names)?;
    let mut io_err = None;
    let r = run(&mut |row| match sink.row(row) {
        Ok(()) => !stop(),
        Err(e) => {
            io_err = Some(e);
            false
        }
    });
    if let Some(e) = io_err {
        return Err(e);
    }
    sink.finish()?;
    Ok(r)
}

/// [`write_csv`] on standard output; `None` when the reader closed the pipe (`| head`),
/// which is not an error of ours.
fn write_stdout(
    names: &[String],
    stop: &dyn Fn() -> bool,
    run: impl FnOnce(&mut dyn FnMut(&[f64]) -> bool) -> Result<RunInfo, RunError>,
) -> CliResult<Option<Result<RunInfo, RunError>>> {
    match write_csv(
        std::io::BufWriter::new(std::io::stdout().lock()),
        names,
        stop,
        run,
    ) {
        Ok(r) => Ok(Some(r)),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(None),
        Err(e) => Err(anyhow::Error::from(e).into()),
    }
}

/// The run's work, or the CLI error of an interrupted or failed run.
fn outcome(result: Result<RunInfo, RunError>, scenario: &Path) -> CliResult<RunInfo> {
    match result {
        Ok(info) => Ok(info),
        Err(RunError::Stopped { t_secs }) => Err(CliError::Interrupted(format!(
            "stopped at t = {t_secs} s; no output written"
        ))),
        Err(e) => Err(anyhow::anyhow!(
            "the simulation of {} failed: {e}; no output written",
            scenario.display()
        )
        .into()),
    }
}

/// An output path that is a directory is an input error (exit 2), found before the run.
pub fn not_a_directory(dest: &Path) -> CliResult {
    if dest.is_dir() {
        return Err(Diagnostic::new(dest, "the output path is a directory")
            .expected("a file name ending in `.csv` or `.mcap`")
            .help("name a file in it, e.g. -o DIR/run.csv")
            .into());
    }
    Ok(())
}

fn describe(s: &Scenario) -> String {
    match s.integrator {
        IntegratorChoice::Rk4 { step_secs } => format!("RK4 h = {step_secs} s"),
        IntegratorChoice::Rk45(c) => format!("RK45 rtol {:e} atol {:e}", c.rtol, c.atol),
    }
}

/// Runs `auv run`.
pub fn execute(args: Args) -> CliResult {
    interrupt::install();
    let loaded = match load::load_runnable(&args.scenario)? {
        load::Runnable::SixDof(l) => *l,
        load::Runnable::Steering(s) => return run_steering(&args, &s),
    };
    let mut scenario = loaded.scenario()?;
    scenario
        .check_samples(args.max_samples)
        .map_err(|e| loaded.spec_error(&e))?;
    let stem = loaded.spec.name.clone().unwrap_or_else(|| {
        args.scenario
            .file_stem()
            .map_or("out".into(), |s| s.to_string_lossy().into_owned())
    });
    let started = Instant::now();
    let stop = || interrupt::requested();
    let to_stdout = args.output.as_deref() == Some(Path::new("-"));
    let (result, dest) = if to_stdout {
        let names = scenario.columns.names.clone();
        match write_stdout(&names, &stop, |out| scenario.run(out))? {
            Some(r) => (r, None),
            None => return Ok(()),
        }
    } else {
        let dest = args
            .output
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{stem}.csv")));
        let format = format_of(&dest)?;
        not_a_directory(&dest)?;
        let mut file = AtomicFile::create(&dest)?;
        let r = write_run(&mut scenario, format, file.file(), metadata(&loaded), &stop)
            .with_context(|| format!("writing {}", dest.display()))?;
        if r.is_ok() {
            file.commit()?;
        }
        // On failure `file` is dropped here and the partial file removed.
        (r, Some(dest))
    };
    let elapsed = started.elapsed();
    let info = outcome(result, &args.scenario)?;
    if !args.quiet
        && let Some(dest) = dest
    {
        eprintln!(
            "wrote {}: {} samples x {} columns; {} s simulated and written in {:.1} ms ({}, {} steps, {} RHS evaluations)",
            dest.display(),
            info.samples,
            scenario.columns.len(),
            scenario.sample_times.last(),
            elapsed.as_secs_f64() * 1e3,
            describe(&scenario),
            info.stats.steps_accepted,
            info.stats.rhs_evals,
        );
    }
    Ok(())
}

/// `auv run` of a scenario whose vehicle is a steering subsystem (HUGIN 4500, seed 001
/// eq. 30): CSV only (no pose for Foxglove: the model has no position).
fn run_steering(args: &Args, loaded: &load::SteeringLoaded) -> CliResult {
    use auv_core::scenario::subsystem::STEERING_COLUMNS;
    let mut scenario = loaded.scenario()?;
    scenario
        .check_samples(args.max_samples)
        .map_err(|e| loaded.spec_error(&e))?;
    let stem = loaded.spec.name.clone().unwrap_or_else(|| {
        args.scenario
            .file_stem()
            .map_or("out".into(), |s| s.to_string_lossy().into_owned())
    });
    let dest = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.csv")));
    if dest.as_path() != Path::new("-") && format_of(&dest)? == Format::Mcap {
        return Err(Diagnostic::new(
            &dest,
            "MCAP output needs a 6-DOF vehicle (the steering model has no pose to show)",
        )
        .expected("a `.csv` output file")
        .into());
    }
    let names: Vec<String> = STEERING_COLUMNS.iter().map(|s| s.to_string()).collect();
    let started = Instant::now();
    let stop = || interrupt::requested();
    let (result, written) = if dest.as_path() == Path::new("-") {
        match write_stdout(&names, &stop, |out| scenario.run(out))? {
            Some(r) => (r, None),
            None => return Ok(()),
        }
    } else {
        not_a_directory(&dest)?;
        let mut file = AtomicFile::create(&dest)?;
        let r = write_csv(
            std::io::BufWriter::with_capacity(1 << 16, file.file()),
            &names,
            &stop,
            |out| scenario.run(out),
        )
        .with_context(|| format!("writing {}", dest.display()))?;
        if r.is_ok() {
            file.commit()?;
        }
        // On failure `file` is dropped here and the partial file removed.
        (r, Some(dest))
    };
    let info = outcome(result, &args.scenario)?;
    if !args.quiet
        && let Some(dest) = written
    {
        eprintln!(
            "wrote {}: {} samples x {} columns (steering model of {}); {} s simulated and written in {:.1} ms ({} steps)",
            dest.display(),
            info.samples,
            names.len(),
            loaded.vehicle_src.path.display(),
            scenario.sample_times.last(),
            started.elapsed().as_secs_f64() * 1e3,
            info.stats.steps_accepted,
        );
    }
    Ok(())
}
