//! `auv ident DATA.csv --model M [--validate V.csv] [-o fitted.toml] [--json report.json]
//! [--plot fit.svg|fit.png]`: identify a model from logged data (FORMATS.md CSV) and print its
//! parameters with 95% intervals, the fit per channel and the residual whiteness verdict.
//!
//! Models: `steering`, `diving`, `speed`, `dof:<axis>`, `lateral`, `longitudinal` (output
//! error from a HUGIN or equation-error start) and `drag` (steady `speed, force` data,
//! `F = d1 v + d2 |v| v + c` with `d1, d2 >= 0`). Without `--validate`, the last
//! `1 - --train-fraction` of each file is held out (the samples are printed).

use crate::diag::{CliError, CliResult, Diagnostic, Location};
use crate::load::read_source;
use crate::output::atomic::write_atomic;
use auv_ident::data::{CsvOptions, Experiment};
use auv_ident::drag::{DragFit, fit_drag, parse_drag_csv, quadratic_fit, select};
use auv_ident::identify::{IdentOptions, Identification, Start, identify};
use auv_ident::oe::OeParams;
use auv_ident::report::{IdentReport, OrderedMap};
use std::path::{Path, PathBuf};

/// One-line help.
pub const ABOUT: &str =
    "Identify a model (steering, diving, speed, dof:<axis>, drag, ...) from logged CSV data";

/// Arguments of `auv ident`.
#[derive(clap::Args)]
pub struct Args {
    /// Measured data (CSV: header, `t` strictly increasing, SNAME columns, SI units). Several
    /// files are fitted jointly.
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// The model: steering, diving, speed, dof:<axis>, lateral, longitudinal, drag.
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
    /// Validation data (not used to fit). Without it, the end of each file is held out.
    #[arg(long)]
    pub validate: Vec<PathBuf>,
    /// Write the fitted model as a vehicle subsystem file (TOML).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Write the identification report (JSON, FORMATS.md).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a plot of measured against simulated on the validation data, with residuals and
    /// their autocorrelation (`.svg` or `.png`, by the extension).
    #[arg(long)]
    pub plot: Option<PathBuf>,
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
    /// Start of the fit: auto, hugin, ee (equation error).
    #[arg(long, default_value = "auto")]
    pub start: String,
    /// Fraction of each file used for training when no --validate is given.
    #[arg(long, default_value_t = 0.7)]
    pub train_fraction: f64,
    /// Hold a parameter at its start value (repeatable).
    #[arg(long)]
    pub fixed: Vec<String>,
    /// Most Gauss-Newton iterations.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
}

/// Runs `auv ident`.
pub fn execute(args: Args) -> CliResult {
    let mut opts = CsvOptions::default();
    for r in &args.rename {
        opts = opts.rename_spec(r).map_err(|_| {
            Diagnostic::new("--rename", format!("`{r}` is not a rename"))
                .expected("FROM=TO, e.g. heading=psi")
        })?;
    }
    for u in &args.unit {
        opts = opts.unit_spec(u).map_err(|e| {
            Diagnostic::new("--unit", format!("`{u}`: {e}"))
                .expected("COLUMN=UNIT with UNIT deg or rpm")
        })?;
    }
    let plot_format = args
        .plot
        .as_deref()
        .map(|p| crate::plot::Format::of(p, "--plot"))
        .transpose()?;
    if args.model == "drag" {
        if args.plot.is_some() {
            return Err(Diagnostic::new("--plot", "`--model drag` has no plot")
                .expected("--plot with a dynamic model (steering, diving, speed, ...)")
                .into());
        }
        return drag(&args);
    }
    let data = read_all(&args.data, &opts, args.map.as_deref())?;
    let valid = read_all(&args.validate, &opts, args.map.as_deref())?;
    let start = match args.start.as_str() {
        "auto" => Start::Auto,
        "hugin" => Start::Hugin,
        "ee" | "equation_error" => Start::EquationError,
        s => {
            return Err(Diagnostic::new("--start", format!("unknown start `{s}`"))
                .expected("auto, hugin or ee")
                .into());
        }
    };
    let vehicle = crate::load::vehicle_model(&args.model, &args.params, &args.outputs)?;
    let iopts = IdentOptions {
        model: args.model.clone(),
        vehicle: vehicle.clone(),
        u0: args.u0,
        start,
        oe: OeParams {
            fixed: args.fixed.clone(),
            max_iterations: args.max_iterations,
            ..OeParams::default()
        },
        train_fraction: args.train_fraction,
        ..IdentOptions::default()
    };
    let file = args.data[0].clone();
    let id = identify(
        &data,
        (!valid.is_empty()).then_some(valid.as_slice()),
        &iopts,
    )
    .map_err(|e| ident_error(&file, e))?;
    print_identification(&args, &data, &id);
    if let Some(p) = &args.json {
        let (text, non_finite) = crate::output::json::to_report_json(&id.report)?;
        write_atomic(p, text.as_bytes())?;
        println!("report written to {}", p.display());
        if let Some(n) = crate::output::json::note(p, &non_finite) {
            eprintln!("{n}");
        }
    }
    if let (Some(p), Some(v)) = (&args.output, &vehicle) {
        // The vehicle file with the fitted values written in (a current is not part of a
        // vehicle file: it stays in the report).
        let (f, left_out) = v.fitted_file(&id.oe.params);
        let text = toml::to_string(&f).map_err(anyhow::Error::from)?;
        let mut header = format!(
            "# {} with {} identified by auv ident from {}\n",
            args.model,
            args.params.join(", "),
            list_files(&args.data)
        );
        for (name, value) in &left_out {
            header.push_str(&format!(
                "# not a key of this file (see the report): {name} = {value}\n"
            ));
        }
        write_atomic(p, format!("{header}{text}").as_bytes())?;
        println!("fitted vehicle written to {}", p.display());
    } else if let Some(p) = &args.output {
        let name = file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("fitted")
            .to_string();
        let mut f = id
            .model
            .to_subsystem_file(&name, &id.oe.params)
            .map_err(|e| ident_error(&file, e))?;
        f.description = format!(
            "{} identified by auv ident from {}",
            id.oe.model,
            list_files(&args.data)
        );
        let text = toml::to_string(&f).map_err(anyhow::Error::from)?;
        write_atomic(p, text.as_bytes())?;
        println!("fitted model written to {}", p.display());
    }
    if let (Some(p), Some(format)) = (&args.plot, plot_format) {
        let fig = crate::plot::from::identification(&id)
            .ok_or_else(|| anyhow::anyhow!("no validation data to plot"))?;
        crate::plot::write(&fig, p, format)?;
        println!("plot written to {}", p.display());
    }
    Ok(())
}

fn list_files(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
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
pub fn data_error(path: &Path, text: &str, e: auv_ident::Error) -> CliError {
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

/// Errors of the identification itself: input errors when the data cannot support the
/// model (exit code 2), others (a diverged simulation) exit 1.
pub fn ident_error(path: &Path, e: auv_ident::Error) -> CliError {
    use auv_ident::Error as E;
    match e {
        E::Core(_) | E::NonFiniteCost { .. } | E::QpFailed { .. } => {
            CliError::Other(anyhow::anyhow!("{e}"))
        }
        _ => Diagnostic::new(path, e.to_string()).into(),
    }
}

fn print_identification(args: &Args, data: &[Experiment], id: &Identification) {
    let oe = &id.oe;
    println!(
        "{} from {} ({} samples), start: {}",
        oe.model,
        list_files(&args.data),
        data.iter().map(|e| e.len()).sum::<usize>(),
        id.start_method
    );
    for (e, s) in data.iter().zip(&id.split) {
        println!(
            "  {}: samples {}..{} fitted, {}..{} held out for validation",
            e.name, s.train.start, s.train.end, s.validate.start, s.validate.end
        );
    }
    println!();
    println!(
        "{:>5} {:>14} {:>14} {:>14}",
        "iter", "cost", "gradient norm", "step"
    );
    for r in &oe.iterations {
        println!(
            "{:>5} {:>14.6e} {:>14.4e} {:>14.4e}{}",
            r.iteration,
            r.cost,
            r.gradient_norm,
            r.step,
            if r.reweighted {
                "  (channel weights re-estimated)"
            } else {
                ""
            }
        );
    }
    println!("stopped: {:?}", oe.termination);
    println!();
    println!(
        "{:>8} {:>14} {:>12} {:>30}",
        "param", "value", "std error", "95% interval"
    );
    for j in 0..oe.params.len() {
        if oe.free[j] {
            let (lo, hi) = oe.ci95[j];
            println!(
                "{:>8} {:>14.6} {:>12.3e} {:>30}{}",
                oe.param_names[j],
                oe.params[j],
                oe.std_errors[j],
                format!("[{lo:.6}, {hi:.6}]"),
                if oe.at_bound.contains(&oe.param_names[j]) {
                    "  AT BOUND"
                } else {
                    ""
                }
            );
        } else {
            println!(
                "{:>8} {:>14.6} {:>12} {:>30}",
                oe.param_names[j], oe.params[j], "fixed", ""
            );
        }
    }
    for name in &oe.at_bound {
        let v = oe.param(name).unwrap_or(f64::NAN);
        println!(
            "note: {name} = {v} is at a bound of the parameter: the data drive it past the bound, so the bound, not the data, set it, and its std error and interval do not hold; check the model (a missing effect, a sign or direction held fixed), or hold it with --fixed {name}"
        );
    }
    println!();
    let on = if id.held_out {
        "held-out data"
    } else {
        "the training data"
    };
    println!("fit on {on} (free run from the first sample):");
    for c in &id.validation.channels {
        let w = &c.whiteness;
        let verdict = if w.white {
            format!("white (Ljung-Box p = {:.2})", w.p_value)
        } else {
            format!(
                "NOT white (Ljung-Box p = {:.1e}, {} of {} lags outside the 95% band)",
                w.p_value, w.outside, w.lags
            )
        };
        let corr: Vec<String> = c
            .inputs
            .iter()
            .filter(|i| i.significant)
            .map(|i| format!("correlates with {} (|rho| = {:.2})", i.input, i.max_abs))
            .collect();
        println!(
            "  {:>6}: {:>6.1}%  mse {:.3e}  residuals {verdict}{}",
            c.channel,
            c.fit_percent,
            c.mse,
            if corr.is_empty() {
                String::new()
            } else {
                format!("; {}", corr.join(", "))
            }
        );
    }
    if id
        .validation
        .channels
        .iter()
        .any(|c| !c.whiteness.white && c.channel != "psi")
    {
        println!("the residuals carry structure the model does not explain: try `auv diagnose`");
    }
}

/// `--model drag`: per axis (and direction) in the file, the unconstrained quadratic of
/// seed 000 Table 8 and the physical fit with `d1, d2 >= 0`.
fn drag(args: &Args) -> CliResult {
    let file = &args.data[0];
    let src = read_source(file)?;
    let samples = parse_drag_csv(&src.text).map_err(|e| data_error(file, &src.text, e))?;
    let mut axes: Vec<Option<String>> = Vec::new();
    for s in &samples {
        if !axes.contains(&s.axis) {
            axes.push(s.axis.clone());
        }
    }
    let mut report = IdentReport {
        model: "drag".into(),
        params: OrderedMap::default(),
        std_errors: OrderedMap::default(),
        fit_percent: OrderedMap::default(),
        iterations: Vec::new(),
        intervals_95: OrderedMap::default(),
        mse: OrderedMap::default(),
        whiteness: OrderedMap::default(),
        termination: None,
        samples: samples.len(),
        validated_on: "training".into(),
        at_bound: Vec::new(),
    };
    let mut toml_out = String::from(
        "# Drag laws F = d1 v + d2 |v| v + c (N, m/s) identified by auv ident, d1, d2 >= 0\n",
    );
    for axis in &axes {
        let sel = select(&samples, axis.as_deref(), None);
        let label = axis.clone().unwrap_or_else(|| "all".into());
        let pts: Vec<(f64, f64)> = sel.iter().map(|s| (s.speed, s.force)).collect();
        println!("{label}: {} points", pts.len());
        // The thesis's fit of the first direction (magnitudes).
        if let Some(first) = sel.first().and_then(|s| s.direction.clone()) {
            let one: Vec<(f64, f64)> = select(&samples, axis.as_deref(), Some(&first))
                .iter()
                .map(|s| (s.speed.abs(), s.force.abs()))
                .collect();
            if let Ok((c, _)) = quadratic_fit(&one) {
                println!(
                    "  quadratic fit of `{first}` (seed 000 Table 8 form): F = {:.4} v^2 + {:.4} v + {:.4}",
                    c[0], c[1], c[2]
                );
                if c[1] < 0.0 {
                    println!("    (negative linear term: unphysical damping)");
                }
            }
        }
        let fit = fit_drag(&pts, true).map_err(|e| ident_error(file, e))?;
        print_drag(&fit);
        let prefix = if axes.len() > 1 {
            format!("{label}.")
        } else {
            String::new()
        };
        let yhat: Vec<f64> = pts.iter().map(|p| fit.force(p.0)).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        for (k, n) in ["d1", "d2"].into_iter().enumerate() {
            if fit.at_bound[k] {
                report.at_bound.push(format!("{prefix}{n}"));
            }
        }
        for (k, (n, v)) in [("d1", fit.d1), ("d2", fit.d2), ("c", fit.c)]
            .into_iter()
            .enumerate()
        {
            report.params.0.push((format!("{prefix}{n}"), v));
            report
                .std_errors
                .0
                .push((format!("{prefix}{n}"), fit.std_errors[k]));
        }
        report.fit_percent.0.push((
            format!("{prefix}force"),
            auv_ident::validate::nrmse_fit(&y, &yhat),
        ));
        toml_out.push_str(&format!(
            "\n[{label}]\nd1 = {}\nd2 = {}\nc = {}\n",
            fit.d1, fit.d2, fit.c
        ));
    }
    if let Some(p) = &args.json {
        let (text, non_finite) = crate::output::json::to_report_json(&report)?;
        write_atomic(p, text.as_bytes())?;
        println!("report written to {}", p.display());
        if let Some(n) = crate::output::json::note(p, &non_finite) {
            eprintln!("{n}");
        }
    }
    if let Some(p) = &args.output {
        write_atomic(p, toml_out.as_bytes())?;
        println!("drag laws written to {}", p.display());
    }
    Ok(())
}

fn print_drag(f: &DragFit) {
    let se = |k: usize| {
        if f.std_errors[k].is_finite() {
            format!("+- {:.3} (95%)", 1.96 * f.std_errors[k])
        } else {
            "(at bound)".to_string()
        }
    };
    println!("  physical fit (d1, d2 >= 0): F = d1 v + d2 |v| v + c");
    println!(
        "    d1 = {:>10.4} N s/m      {}",
        f.d1,
        if f.at_bound[0] {
            "(at bound)".into()
        } else {
            se(0)
        }
    );
    println!(
        "    d2 = {:>10.4} N s^2/m^2  {}",
        f.d2,
        if f.at_bound[1] {
            "(at bound)".into()
        } else {
            se(1)
        }
    );
    println!("    c  = {:>10.4} N          {}", f.c, se(2));
    println!("    rms residual {:.3} N", f.rms);
}
