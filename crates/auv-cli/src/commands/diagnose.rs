//! `auv diagnose DATA.csv --model M [--validate V.csv] [--json F] [--plot F.svg|F.png]`: what the
//! model's simulation gets wrong on held-out data, the physical cause, the extended model,
//! and the gain (DESIGN.md, "Diagnosis: the loop").
//!
//! Prints the symptoms, every candidate effect of every round with its evidence and verdict,
//! the findings with their parameters, and the held-out fit before and after per channel.
//! `--json` writes the FORMATS.md diagnosis report, `--plot` (SVG or PNG) measured, nominal and
//! extended simulations of the (first) held-out experiment, residuals, their autocorrelation
//! and the findings' gains.

use crate::diag::{CliError, CliResult, Diagnostic, Location};
use crate::load::read_source;
use crate::output::atomic::write_atomic;
use auv_ident::data::{CsvOptions, Experiment};
use auv_ident::diagnose::{DiagnoseOptions, all_effects, diagnose};
use auv_ident::identify::Start;
use std::path::{Path, PathBuf};

/// One-line help.
pub const ABOUT: &str =
    "Diagnose a model on logged data: symptoms, the physical cause, the extended model, the gain";

/// Arguments of `auv diagnose`.
#[derive(clap::Args)]
pub struct Args {
    /// Measured data (CSV: header, `t` strictly increasing, SNAME columns, SI units). Several
    /// files are fitted jointly.
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// The nominal model: steering, diving, speed, dof:<axis>, lateral, longitudinal.
    #[arg(long)]
    pub model: String,
    /// With a vehicle as `--model` (a 6-DOF vehicle file or a shipped vehicle name): a
    /// parameter to identify, by its dotted path in the file (`damping.linear.N_r`,
    /// `fins.delta_r.CL_delta`, `current.speed_mps`, ...). Repeatable.
    #[arg(long = "param")]
    pub params: Vec<String>,
    /// With a vehicle as `--model`: the measured channels to fit (comma separated; default
    /// u, v, w, p, q, r, phi, theta, psi, z, those present in the data).
    #[arg(long, value_delimiter = ',')]
    pub outputs: Vec<String>,
    /// Held-out data (never fitted). Without it, the end of each file is held out.
    #[arg(long)]
    pub validate: Vec<PathBuf>,
    /// Write the diagnosis report (JSON, FORMATS.md).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a plot of measured, nominal and extended simulations on the held-out data, with
    /// residuals, their autocorrelation and each finding's gain (`.svg` or `.png`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Only these candidate effects (comma separated FORMATS.md names; default all).
    #[arg(long, value_delimiter = ',')]
    pub effects: Vec<String>,
    /// Read DATA (and --validate) as vehicle logs with this map file (docs/logs.md): each
    /// argument is one experiment, its files joined by commas (`nav.csv,wrench.csv`).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Rename a column: `--rename heading=psi` (repeatable).
    #[arg(long)]
    pub rename: Vec<String>,
    /// Convert a column to SI: `--unit psi=deg`, `--unit n=rpm` (repeatable).
    #[arg(long)]
    pub unit: Vec<String>,
    /// Cruise speed u0, m/s (default: mean `u` of the data where the model needs it).
    #[arg(long)]
    pub u0: Option<f64>,
    /// Fraction of each file used for training when no --validate is given.
    #[arg(long, default_value_t = 0.7)]
    pub train_fraction: f64,
    /// Most effects to accept.
    #[arg(long, default_value_t = 4)]
    pub max_findings: usize,
    /// Worker threads for the candidate fits (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Simulate logged command switches at their rows (default: when the commands are logged
    /// in the state rows, place each switch inside its sample interval as part of the fit).
    #[arg(long)]
    pub no_command_timing: bool,
}

/// Runs `auv diagnose`.
pub fn execute(args: Args) -> CliResult {
    let mut csv = CsvOptions::default();
    for r in &args.rename {
        csv = csv.rename_spec(r).map_err(|_| {
            Diagnostic::new("--rename", format!("`{r}` is not a rename"))
                .expected("FROM=TO, e.g. heading=psi")
        })?;
    }
    for u in &args.unit {
        csv = csv.unit_spec(u).map_err(|e| {
            Diagnostic::new("--unit", format!("`{u}`: {e}"))
                .expected("COLUMN=UNIT with UNIT deg or rpm")
        })?;
    }
    let plot_format = args
        .plot
        .as_deref()
        .map(|p| crate::plot::Format::of(p, "--plot"))
        .transpose()?;
    let data = read_all(&args.data, &csv, args.map.as_deref())?;
    let valid = read_all(&args.validate, &csv, args.map.as_deref())?;
    let vehicle = crate::load::vehicle_model(&args.model, &args.params, &args.outputs)?;
    let mut opts = DiagnoseOptions {
        model: args.model.clone(),
        vehicle,
        u0: args.u0,
        start: Start::Auto,
        train_fraction: args.train_fraction,
        max_findings: args.max_findings,
        threads: args.threads,
        command_timing: !args.no_command_timing,
        ..DiagnoseOptions::default()
    };
    if !args.effects.is_empty() {
        let all = all_effects();
        let known: Vec<&str> = all.iter().map(|e| e.name()).collect();
        for name in &args.effects {
            if !known.contains(&name.as_str()) {
                let mut d = Diagnostic::new("--effects", format!("unknown effect `{name}`"))
                    .expected(known.join(", "));
                if let Some(h) = crate::diag::did_you_mean(name, known.iter().copied()) {
                    d = d.help(format!("did you mean `{h}`?"));
                }
                return Err(d.into());
            }
        }
        opts.effects = all
            .into_iter()
            .filter(|e| args.effects.iter().any(|n| n == e.name()))
            .collect();
    }
    let file = args.data[0].clone();
    let d = diagnose(
        &data,
        (!valid.is_empty()).then_some(valid.as_slice()),
        &opts,
    )
    .map_err(|e| diagnose_error(&file, e))?;
    print!("{}", d.text());
    if let Some(p) = &args.json {
        let (text, non_finite) = crate::output::json::to_report_json(&d.report)?;
        write_atomic(p, text.as_bytes())?;
        println!("report written to {}", p.display());
        if let Some(n) = crate::output::json::note(p, &non_finite) {
            eprintln!("{n}");
        }
    }
    if let (Some(p), Some(format)) = (&args.plot, plot_format) {
        let fig = crate::plot::from::diagnosis(&d)
            .ok_or_else(|| anyhow::anyhow!("no held-out data to plot"))?;
        crate::plot::write(&fig, p, format)?;
        println!("plot written to {}", p.display());
    }
    Ok(())
}

fn read_all(paths: &[PathBuf], opts: &CsvOptions, map: Option<&Path>) -> CliResult<Vec<Experiment>> {
    if let Some(m) = map {
        return crate::commands::log::experiments(paths, m);
    }
    paths
        .iter()
        .map(|p| {
            let src = read_source(p)?;
            let name = p.file_name().and_then(|s| s.to_str()).unwrap_or("data");
            let (exp, infinite) = auv_ident::data::parse_csv_noting(&src.text, name, opts)
                .map_err(|e| data_error(p, &src.text, e))?;
            for c in infinite {
                eprintln!(
                    "note: {}: {} value(s) of `{}` are infinite (first at line {}); they are missing samples, like empty cells",
                    p.display(),
                    c.count,
                    c.column,
                    c.first_line
                );
            }
            Ok(exp)
        })
        .collect()
}

/// A data error with the file and, where the error has one, the line.
fn data_error(path: &Path, text: &str, e: auv_ident::Error) -> CliError {
    use auv_ident::Error as E;
    let line = match &e {
        E::RaggedRow { line, .. }
        | E::NotANumber { line, .. }
        | E::MissingTime { line }
        | E::TimeNotIncreasing { line, .. } => Some(*line),
        _ => None,
    };
    let mut d = Diagnostic::new(path, e.to_string());
    if let Some(l) = line
        && l > 0
    {
        d = d.at(Location::of_line(text, l, 1));
    }
    d.into()
}

/// Input errors when the data cannot support the model (exit 2); a diverged simulation
/// exits 1.
fn diagnose_error(path: &Path, e: auv_ident::Error) -> CliError {
    use auv_ident::Error as E;
    match e {
        E::Core(_) | E::NonFiniteCost { .. } | E::QpFailed { .. } => {
            CliError::Other(anyhow::anyhow!("{e}"))
        }
        _ => Diagnostic::new(path, e.to_string()).into(),
    }
}
