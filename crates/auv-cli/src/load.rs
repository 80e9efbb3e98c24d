//! Reading scenario, vehicle and logged-input files, with every error mapped to file, line,
//! column and field.

use crate::diag::{CliError, CliResult, Diagnostic, Doc, Location, did_you_mean, list};
use crate::shipped;
use auv_core::scenario::build::{LoggedInputs, Scenario};
use auv_core::scenario::error::{Origin, Problem, SpecError};
use auv_core::scenario::spec::ScenarioSpec;
use auv_core::scenario::sweep::SweepPlan;
use auv_core::vehicle::VehicleParams;
use std::path::{Path, PathBuf};

/// A text file and where it came from.
#[derive(Debug, Clone)]
pub struct Source {
    /// Path as given (or `<shipped>/name.toml`).
    pub path: PathBuf,
    /// Contents.
    pub text: String,
}

/// Everything a scenario needs, read and parsed.
pub struct Loaded {
    /// The scenario file.
    pub scenario_src: Source,
    /// The vehicle file.
    pub vehicle_src: Source,
    /// The logged-input CSV, if any.
    pub csv_src: Option<Source>,
    /// Parsed scenario.
    pub spec: ScenarioSpec,
    /// Parsed vehicle.
    pub params: VehicleParams,
    /// Logged inputs.
    pub logged: Option<LoggedInputs>,
}

/// The largest text file read whole (scenario, vehicle, data CSV), bytes: 1 GiB, which a
/// data CSV turns into at most about 4 GiB of doubles (a one-character cell and its comma
/// become 8 bytes).
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

/// Reads a file the user named; a missing file, one that is not text, or one over
/// [`MAX_TEXT_BYTES`] (refused before reading, or once that much was read from a pipe) is
/// an input error.
pub fn read_source(path: &Path) -> CliResult<Source> {
    use std::io::Read;
    let cannot = |e: std::io::Error| -> CliError {
        Diagnostic::new(path, format!("cannot read the file: {e}")).into()
    };
    let too_big = |bytes: String| -> CliError {
        Diagnostic::new(
            path,
            format!(
                "the file is {bytes}, more than auv reads into memory ({})",
                crate::output::space::human(MAX_TEXT_BYTES as f64)
            ),
        )
        .expected(format!("a file of at most {MAX_TEXT_BYTES} bytes"))
        .help("split the data into several files (`auv ident a.csv b.csv` fits them jointly as experiments) or resample it")
        .into()
    };
    let f = std::fs::File::open(path).map_err(cannot)?;
    if let Ok(m) = f.metadata() {
        if m.is_dir() {
            return Err(Diagnostic::new(path, "this is a directory, not a file").into());
        }
        if m.len() > MAX_TEXT_BYTES {
            return Err(too_big(crate::output::space::human(m.len() as f64)));
        }
    }
    let mut bytes = Vec::new();
    f.take(MAX_TEXT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(too_big("larger than that".into()));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        CliError::from(
            Diagnostic::new(
                path,
                format!("the file is not UTF-8 text (line {line}, byte {at})"),
            )
            .expected("a UTF-8 text file"),
        )
    })?;
    Ok(Source {
        path: path.to_path_buf(),
        text,
    })
}

/// The message of a [`read_source`] error, without its file.
fn problem_of(e: &CliError) -> String {
    match e {
        CliError::Input(d) => d.message.clone(),
        e => e.to_string(),
    }
}

/// Parses a TOML file into `T`, reporting errors with position and field.
pub fn parse_toml<T: serde::de::DeserializeOwned>(src: &Source) -> CliResult<T> {
    toml::from_str::<T>(&src.text).map_err(|e| {
        let doc = Doc::new(&src.path, &src.text);
        CliError::from(doc.toml_error(&e))
    })
}

/// True for a vehicle file of decoupled subsystem models rather than a 6-DOF vehicle.
fn subsystem_kind(text: &str) -> Option<String> {
    let k = crate::commands::vehicles::kind_of(text);
    (k != "6-DOF" && k != "invalid").then_some(k)
}

/// Finds a vehicle by reference: a path (relative to `base_dir`) when it contains a `/` or
/// ends in `.toml`, else a shipped name.
pub fn resolve_vehicle(reference: &str, base_dir: &Path) -> Result<Source, String> {
    let looks_like_path = reference.contains('/') || reference.ends_with(".toml");
    if looks_like_path {
        let p = base_dir.join(reference);
        return read_source(&p)
            .map_err(|e| format!("vehicle file {}: {}", p.display(), problem_of(&e)));
    }
    shipped::find(reference)
        .map(|f| Source {
            path: f.path,
            text: f.text,
        })
        .ok_or_else(|| format!("unknown vehicle `{reference}`"))
}

/// Reads and parses a 6-DOF vehicle file.
pub fn load_vehicle(src: &Source) -> CliResult<VehicleParams> {
    if let Some(kind) = subsystem_kind(&src.text) {
        return Err(Diagnostic::new(
            &src.path,
            format!("this vehicle file holds decoupled subsystem models ({kind}), not a 6-DOF vehicle"),
        )
        .expected("a 6-DOF vehicle file (`auv vehicles` lists them as 6-DOF)")
        .help("subsystem models are used by `auv ident`; `auv run` and `auv sweep` simulate 6-DOF vehicles")
        .into());
    }
    parse_toml(src)
}

/// Loads a scenario, its vehicle and its logged inputs (a 6-DOF vehicle).
pub fn load(path: &Path) -> CliResult<Loaded> {
    let (scenario_src, spec, vehicle_src) = read_scenario(path)?;
    load_six_dof(path, scenario_src, spec, vehicle_src)
}

/// What `auv run` simulates: a 6-DOF scenario, or one of a subsystem file's steering model.
pub enum Runnable {
    /// A 6-DOF vehicle's scenario.
    SixDof(Box<Loaded>),
    /// A steering model's scenario (HUGIN 4500).
    Steering(Box<SteeringLoaded>),
}

/// Loads the scenario at `path` for `auv run`: reads the files once, and tells the 6-DOF
/// vehicles from the subsystem files (which need a `[steering]` model).
pub fn load_runnable(path: &Path) -> CliResult<Runnable> {
    let (scenario_src, spec, vehicle_src) = read_scenario(path)?;
    match subsystem_kind(&vehicle_src.text) {
        Some(kind) => load_steering(kind, scenario_src, spec, vehicle_src)
            .map(|s| Runnable::Steering(Box::new(s))),
        None => load_six_dof(path, scenario_src, spec, vehicle_src)
            .map(|l| Runnable::SixDof(Box::new(l))),
    }
}

/// Loads a scenario already read (`src.path` names it; files it refers to are looked up
/// relative to `src.path`'s directory), as [`load_runnable`] does.
pub fn load_runnable_source(src: Source) -> CliResult<Runnable> {
    let path = src.path.clone();
    let (scenario_src, spec, vehicle_src) = scenario_of(src)?;
    match subsystem_kind(&vehicle_src.text) {
        Some(kind) => load_steering(kind, scenario_src, spec, vehicle_src)
            .map(|s| Runnable::Steering(Box::new(s))),
        None => load_six_dof(&path, scenario_src, spec, vehicle_src)
            .map(|l| Runnable::SixDof(Box::new(l))),
    }
}

/// The scenario file, parsed, and its vehicle file (found, not parsed).
fn read_scenario(path: &Path) -> CliResult<(Source, ScenarioSpec, Source)> {
    scenario_of(read_source(path)?)
}

/// [`read_scenario`] of a file already read.
fn scenario_of(scenario_src: Source) -> CliResult<(Source, ScenarioSpec, Source)> {
    let path = scenario_src.path.clone();
    let spec: ScenarioSpec = parse_toml(&scenario_src)?;
    let doc = Doc::new(&scenario_src.path, &scenario_src.text);
    let base = path.parent().unwrap_or(Path::new("."));
    let vehicle_src = resolve_vehicle(&spec.vehicle, base).map_err(|msg| {
        let mut d = doc.at_field("vehicle", true, msg);
        let names = shipped::names();
        d = d.expected(format!(
            "a vehicle file path (relative to the scenario) or a shipped vehicle: {}",
            list(&names.iter().map(String::as_str).collect::<Vec<_>>())
        ));
        if let Some(s) = did_you_mean(&spec.vehicle, names.iter().map(String::as_str)) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        CliError::from(d)
    })?;
    Ok((scenario_src, spec, vehicle_src))
}

/// [`load`] after [`read_scenario`]: the 6-DOF vehicle and the logged inputs.
fn load_six_dof(
    path: &Path,
    scenario_src: Source,
    spec: ScenarioSpec,
    vehicle_src: Source,
) -> CliResult<Loaded> {
    let doc = Doc::new(&scenario_src.path, &scenario_src.text);
    let base = path.parent().unwrap_or(Path::new("."));
    let params = load_vehicle(&vehicle_src)?;
    let (csv_src, logged) = match &spec.input_csv {
        Some(c) => {
            let p = base.join(&c.file);
            let src = read_source(&p).map_err(|e| {
                CliError::from(doc.at_field(
                    "input_csv.file",
                    true,
                    format!("{}: {}", p.display(), problem_of(&e)),
                ))
            })?;
            let logged = read_logged(&src)?;
            (Some(src), Some(logged))
        }
        None => (None, None),
    };
    Ok(Loaded {
        scenario_src,
        vehicle_src,
        csv_src,
        spec,
        params,
        logged,
    })
}

impl Loaded {
    /// Builds the runnable scenario.
    pub fn scenario(&self) -> CliResult<Scenario> {
        Scenario::build(&self.spec, &self.params, self.logged.as_ref())
            .map_err(|e| self.spec_error(&e))
    }

    /// Builds the sweep plan.
    pub fn sweep_plan(&self) -> CliResult<SweepPlan> {
        SweepPlan::new(&self.spec, &self.params, self.logged.as_ref())
            .map_err(|e| self.spec_error(&e))
    }

    /// Maps a scenario build error to a diagnostic in the file it concerns.
    pub fn spec_error(&self, e: &SpecError) -> CliError {
        spec_error_in(
            &self.scenario_src,
            &self.vehicle_src,
            self.csv_src.as_ref(),
            e,
        )
    }
}

/// A scenario whose vehicle is a subsystem file with a `[steering]` model (HUGIN 4500).
pub struct SteeringLoaded {
    /// The scenario file.
    pub scenario_src: Source,
    /// The vehicle file.
    pub vehicle_src: Source,
    /// Parsed scenario.
    pub spec: ScenarioSpec,
    /// The vehicle file's steering model.
    pub model: auv_core::models::Steering,
}

impl SteeringLoaded {
    /// Builds the runnable scenario.
    pub fn scenario(&self) -> CliResult<auv_core::scenario::subsystem::SteeringScenario> {
        auv_core::scenario::subsystem::SteeringScenario::build(&self.spec, &self.model)
            .map_err(|e| self.spec_error(&e))
    }

    /// Maps a scenario build error to a diagnostic in the file it concerns.
    pub fn spec_error(&self, e: &SpecError) -> CliError {
        spec_error_in(&self.scenario_src, &self.vehicle_src, None, e)
    }
}

/// A scenario whose vehicle file holds subsystem models of `kind`: its steering model, or an
/// error when it has none.
fn load_steering(
    kind: String,
    scenario_src: Source,
    spec: ScenarioSpec,
    vehicle_src: Source,
) -> CliResult<SteeringLoaded> {
    let file: auv_core::models::SubsystemFile = parse_toml(&vehicle_src)?;
    let Some(model) = file.steering else {
        return Err(Diagnostic::new(
            &vehicle_src.path,
            format!("this vehicle file holds decoupled subsystem models ({kind}) but no [steering] model"),
        )
        .expected("a 6-DOF vehicle file, or a subsystem file with a [steering] table")
        .help("`auv run` simulates 6-DOF vehicles and the lumped steering model of the seeds")
        .into());
    };
    Ok(SteeringLoaded {
        scenario_src,
        vehicle_src,
        spec,
        model,
    })
}

/// Maps a scenario build error to a diagnostic in the file it concerns.
fn spec_error_in(
    scenario_src: &Source,
    vehicle_src: &Source,
    csv_src: Option<&Source>,
    e: &SpecError,
) -> CliError {
    let Some(e) = e.spec() else {
        // Not an error of a field (the builders return none such).
        return Diagnostic::new(&scenario_src.path, e.to_string()).into();
    };
    {
        let src = match e.origin {
            Origin::Scenario => scenario_src,
            Origin::Vehicle => vehicle_src,
            Origin::InputCsv => csv_src.unwrap_or(scenario_src),
        };
        let doc = Doc::new(&src.path, &src.text);
        let key_problem = matches!(
            e.problem,
            Problem::UnknownChannel { .. }
                | Problem::WrongUnit { .. }
                | Problem::DrivenTwice { .. }
                | Problem::Conflict { .. }
        );
        let mut d = if e.origin == Origin::InputCsv {
            let header = src.text.lines().next().unwrap_or("");
            let col = header
                .find(e.path.as_str())
                .map_or(1, |b| header[..b].chars().count() + 1);
            let mut d = Diagnostic::new(&src.path, e.problem.to_string())
                .field(format!("column {}", e.path));
            let mut loc = Location::of_line(&src.text, 1, col);
            loc.len = e.path.chars().count().max(1);
            d = d.at(loc);
            d
        } else {
            // The field itself, or the nearest enclosing key present in the file (for a
            // request too large, the duration when the rate or step is a default).
            let mut path = e.path.clone();
            let mut d = doc.at_field(&path, !key_problem, e.problem.to_string());
            if d.location.is_none()
                && matches!(
                    e.problem,
                    Problem::TooManySamples { .. } | Problem::TooManySteps { .. }
                )
            {
                d = doc.at_field("duration_secs", true, e.problem.to_string());
            }
            while d.location.is_none() {
                match path.rfind(['.', '[']) {
                    Some(i) => {
                        path.truncate(i);
                        d = doc.at_field(&path, false, e.problem.to_string());
                    }
                    None => break,
                }
            }
            d.field = Some(e.path.clone());
            d
        };
        match &e.problem {
            Problem::UnknownChannel { name, known } | Problem::UnknownColumn { name, known } => {
                d = d.expected(format!(
                    "one of {}",
                    list(&known.iter().map(String::as_str).collect::<Vec<_>>())
                ));
                if let Some(s) = did_you_mean(name, known.iter().map(String::as_str)) {
                    d = d.help(format!("did you mean `{s}`?"));
                }
            }
            Problem::Invalid { expected, .. } => d = d.expected(*expected),
            Problem::Model(auv_core::Error::InvalidParameter { expected, .. })
            | Problem::Model(auv_core::Error::InvalidActuatorParameter { expected, .. })
            | Problem::Model(auv_core::Error::NotDissipative { expected, .. }) => {
                d = d.expected(*expected)
            }
            Problem::WrongUnit { hint, .. } => d = d.help(hint.clone()),
            Problem::TooManySamples { .. } => {
                d = d.help(
                    "lower `output.rate_hz` or `duration_secs`, or raise the limit with --max-samples N",
                )
            }
            Problem::TooManySteps { .. } => {
                d = d.help(
                    "raise `integrator.step_secs`, lower `control.rate_hz`, shorten `duration_secs`, or use `method = \"rk45\"` (adaptive steps)",
                )
            }
            _ => {}
        }
        if e.origin == Origin::Vehicle {
            d.message = format!("vehicle {}: {}", vehicle_src.path.display(), d.message);
        }
        CliError::from(d)
    }
}

/// Parses a logged-command CSV: header with `t`, one row per sample, strictly increasing `t`.
/// Empty cells and `nan` are missing samples: the previous value holds (the first valid value
/// before it).
pub fn read_logged(src: &Source) -> CliResult<LoggedInputs> {
    let text = &src.text;
    let err = |line: usize, col: usize, len: usize, msg: String| -> CliError {
        let mut loc = Location::of_line(text, line, col);
        loc.len = len.max(1);
        Diagnostic::new(&src.path, msg).at(loc).into()
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(Diagnostic::new(&src.path, "the input CSV is empty")
            .expected("a header line with `t` and input columns, then one row per sample")
            .into());
    };
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let Some(t_col) = names.iter().position(|n| n == "t") else {
        let mut d = Diagnostic::new(&src.path, "the input CSV has no `t` column")
            .at(Location::of_line(text, hline + 1, 1));
        d = d.expected("a time column named `t` (s)");
        if let Some(s) = did_you_mean("t", names.iter().map(String::as_str)) {
            d = d.help(format!("did you mean to name `{s}` as `t`?"));
        }
        return Err(d.into());
    };
    let starts: Vec<usize> = {
        let mut v = Vec::new();
        let mut c = 1;
        for cell in header.split(',') {
            v.push(c);
            c += cell.chars().count() + 1;
        }
        v
    };
    let mut times = Vec::new();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for (i, line) in lines {
        let lno = i + 1;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != names.len() {
            return Err(err(
                lno,
                1,
                line.chars().count(),
                format!(
                    "row has {} cells, the header has {}",
                    cells.len(),
                    names.len()
                ),
            ));
        }
        let mut c = 1;
        for (k, cell) in cells.iter().enumerate() {
            let s = cell.trim();
            let v = if s.is_empty() || s.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                s.parse::<f64>().map_err(|_| {
                    let e = err(
                        lno,
                        c,
                        cell.chars().count(),
                        format!("`{s}` is not a number (column `{}`)", names[k]),
                    );
                    if let CliError::Input(mut d) = e {
                        d.field = Some(format!("column {}", names[k]));
                        d.expected = Some("a number (empty or `nan` for a missing sample)".into());
                        CliError::Input(d)
                    } else {
                        e
                    }
                })?
            };
            if k == t_col {
                if !v.is_finite() {
                    return Err(err(
                        lno,
                        c,
                        cell.chars().count(),
                        "the time `t` is missing or not finite".into(),
                    ));
                }
                if let Some(&prev) = times.last()
                    && !(v > prev)
                {
                    let e = err(
                        lno,
                        c,
                        cell.chars().count(),
                        format!("time is not increasing: t = {v} s follows t = {prev} s"),
                    );
                    return Err(match e {
                        CliError::Input(mut d) => {
                            d.field = Some("column t".into());
                            d.expected = Some("strictly increasing times".into());
                            CliError::Input(d)
                        }
                        e => e,
                    });
                }
                times.push(v);
            } else {
                cols[k].push(v);
            }
            c += cell.chars().count() + 1;
        }
    }
    if times.is_empty() {
        return Err(
            Diagnostic::new(&src.path, "the input CSV has a header but no data rows")
                .at(Location::of_line(text, hline + 1, 1))
                .expected("at least one row of samples after the header")
                .into(),
        );
    }
    let mut columns = Vec::new();
    for (k, name) in names.iter().enumerate() {
        if k == t_col {
            continue;
        }
        let mut v = std::mem::take(&mut cols[k]);
        let Some(first) = v.iter().copied().find(|x| x.is_finite()) else {
            let mut loc = Location::of_line(text, hline + 1, starts[k]);
            loc.len = name.chars().count();
            return Err(
                Diagnostic::new(&src.path, format!("column `{name}` has no values"))
                    .at(loc)
                    .field(format!("column {name}"))
                    .into(),
            );
        };
        let mut last = first;
        for x in v.iter_mut() {
            if x.is_finite() {
                last = *x;
            } else {
                *x = last;
            }
        }
        columns.push((name.clone(), v));
    }
    Ok(LoggedInputs {
        times_secs: times,
        columns,
    })
}

/// The models `auv ident` and `auv diagnose` know by name (besides `dof:<axis>`); any other
/// `--model` is a vehicle file or a shipped vehicle.
const NAMED_MODELS: [&str; 6] = [
    "steering",
    "diving",
    "speed",
    "lateral",
    "longitudinal",
    "drag",
];

/// `--model` as a 6-DOF vehicle (a path, or a shipped vehicle name) with the `--param`
/// paths to identify, measuring `--outputs` (all rigid-body channels when empty); `None`
/// for a model known by name.
pub fn vehicle_model(
    model: &str,
    params: &[String],
    outputs: &[String],
) -> CliResult<Option<auv_ident::models::VehicleFile>> {
    if NAMED_MODELS.contains(&model) || model.starts_with("dof:") {
        if !params.is_empty() {
            return Err(Diagnostic::new(
                "--param",
                format!("`--param` selects parameters of a vehicle file; `{model}` is a model known by name"),
            )
            .help("its parameters are all fitted; hold some with --fixed")
            .into());
        }
        return Ok(None);
    }
    let src = resolve_vehicle(model, Path::new(".")).map_err(|msg| {
        let is_path = model.contains('/') || model.ends_with(".toml");
        let msg = if is_path {
            msg
        } else {
            format!("unknown model `{model}`")
        };
        let names = shipped::names();
        let mut known: Vec<&str> = NAMED_MODELS.to_vec();
        known.push("dof:<axis>");
        known.extend(names.iter().map(String::as_str));
        let mut d = Diagnostic::new("--model", msg).expected(format!(
            "a model name, a 6-DOF vehicle file or a shipped vehicle: {}",
            list(&known)
        ));
        if let Some(s) = did_you_mean(model, known.iter().copied()) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        CliError::from(d)
    })?;
    let file = load_vehicle(&src)?;
    if params.is_empty() {
        return Err(Diagnostic::new(
            "--param",
            format!(
                "a vehicle model needs the parameters to identify ({})",
                src.path.display()
            ),
        )
        .expected(
            "--param PATH (repeatable), e.g. --param damping.linear.N_r --param current.speed_mps",
        )
        .into());
    }
    let paths: Vec<&str> = params.iter().map(String::as_str).collect();
    let outs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    auv_ident::models::VehicleFile::new(file, &paths, &outs)
        .map(Some)
        .map_err(|e| {
            Diagnostic::new("--param", e.to_string())
                .expected("dotted paths of the vehicle file's keys (damping.linear.N_r, fins.delta_r.CL_delta, weight_n, ...) or current.speed_mps, current.direction_rad")
                .into()
        })
}
