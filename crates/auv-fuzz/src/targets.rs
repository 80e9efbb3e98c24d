//! The fuzz targets: each feeds its bytes to one reader of the `auv` command the way the
//! command does, renders the diagnostic of a refusal (so the mapping from errors to file,
//! line and column is fuzzed too), and goes on to use what was read (a short run of a
//! scenario, an identification of data) so that values that parse but are extreme reach
//! the code behind the parser.
//!
//! To add a target: write `fn my_target(data: &[u8]) -> Verdict` and `fn gen_my_target(u)`,
//! and add one [`Target`] line to [`TARGETS`]; put seed inputs in
//! `tests/fuzz/corpus/my_target/`.

use crate::generate::{csv_doc, toml_doc};
use crate::{Target, Verdict};
use arbitrary::Unstructured;
use auv_cli::diag::CliError;
use auv_cli::load::{self, Loaded, Runnable, Source};
use auv_core::scenario::build::{DEFAULT_MAX_SAMPLES, IntegratorChoice, Scenario};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Every target, by name.
pub const TARGETS: &[Target] = &[
    Target {
        name: "scenario",
        about: "scenario TOML: parse, build, sample and step limits, sweep plan, a short run",
        run: scenario,
        generate: gen_scenario,
        dictionary: SCENARIO_KEYS,
    },
    Target {
        name: "vehicle",
        about: "vehicle TOML (6-DOF or subsystem file): parse, build, a short run",
        run: vehicle,
        generate: gen_vehicle,
        dictionary: VEHICLE_KEYS,
    },
    Target {
        name: "data_csv",
        about: "measured-data CSV (auv ident / diagnose): parse, a short steering fit",
        run: data_csv,
        generate: gen_data_csv,
        dictionary: CSV_TOKENS,
    },
    Target {
        name: "input_csv",
        about: "logged-command CSV of a scenario's [input_csv]: parse, build, a short run",
        run: input_csv,
        generate: gen_input_csv,
        dictionary: CSV_TOKENS,
    },
    Target {
        name: "summary",
        about: "a sweep's summary.csv on --resume: which runs are done, torn last line",
        run: summary,
        generate: gen_summary,
        dictionary: SUMMARY_TOKENS,
    },
    Target {
        name: "log_mcap",
        about: "MCAP log (ROS 2 CDR, JSON; chunks plain, zstd, lz4): inspect, convert with a map",
        run: crate::log_targets::log_mcap,
        generate: crate::log_gen::mcap_doc,
        dictionary: crate::log_targets::LOG_TOKENS,
    },
    Target {
        name: "log_bag",
        about: "ROS 1 bag (chunks plain, lz4, bz2): inspect, convert with a map",
        run: crate::log_targets::log_bag,
        generate: crate::log_gen::bag_doc,
        dictionary: crate::log_targets::LOG_TOKENS,
    },
    Target {
        name: "log_csv",
        about: "topic CSV log (rostopic echo -p): inspect, convert with a map",
        run: crate::log_targets::log_csv,
        generate: crate::log_gen::topic_csv_doc,
        dictionary: crate::log_targets::TOPIC_CSV_TOKENS,
    },
    Target {
        name: "log_map",
        about: "log map TOML: parse, check, convert three committed logs with it",
        run: crate::log_targets::log_map,
        generate: crate::log_targets::gen_map,
        dictionary: crate::log_targets::MAP_KEYS,
    },
];

/// The target called `name`.
pub fn find(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

const SCENARIO_KEYS: &[&str] = &[
    "name",
    "vehicle",
    "duration_secs",
    "[integrator]",
    "method",
    "\"rk4\"",
    "\"rk45\"",
    "step_secs",
    "rtol",
    "atol",
    "max_step_secs",
    "min_step_secs",
    "[output]",
    "rate_hz",
    "[initial]",
    "x",
    "y",
    "z",
    "phi",
    "theta",
    "psi_deg",
    "u",
    "v",
    "w",
    "p",
    "q",
    "r",
    "[current]",
    "speed_mps",
    "beta_c_deg",
    "down_mps",
    "[control]",
    "[control.depth]",
    "[control.heading]",
    "[control.speed]",
    "[control.pitch]",
    "setpoints",
    "setpoints_deg",
    "kp",
    "ki",
    "kd",
    "output",
    "limit",
    "bias",
    "derivative_filter_secs",
    "[inputs]",
    "n_rpm",
    "delta_r_deg",
    "delta_s",
    "steps",
    "ramp",
    "sine",
    "zigzag",
    "constant",
    "start_secs",
    "end_secs",
    "from",
    "to",
    "amplitude",
    "period_secs",
    "freq_hz",
    "phase_deg",
    "offset",
    "threshold_deg",
    "first_sign",
    "angle",
    "[sweep]",
    "seed",
    "[[sweep.disperse]]",
    "path",
    "dist",
    "\"normal\"",
    "\"uniform\"",
    "std",
    "mean",
    "low",
    "high",
    "half_width",
    "relative",
    "[[sweep.metric]]",
    "kind",
    "\"final\"",
    "channel",
    "target",
    "band",
    "[input_csv]",
    "file",
    "\"commands.csv\"",
    "columns",
    " = ",
    "\n",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    "=",
    "#",
    "'''",
    "\"\"\"",
    "\\u0000",
    "\"vehicle.toml\"",
    "\"hugin.toml\"",
];

const VEHICLE_KEYS: &[&str] = &[
    "name",
    "mass_kg",
    "length_m",
    "diameter_m",
    "r_g_m",
    "r_b_m",
    "weight_n",
    "buoyancy_n",
    "[inertia]",
    "[added_mass]",
    "[damping]",
    "[damping.linear]",
    "[damping.quadratic]",
    "[damping.crossflow]",
    "cd_2d",
    "X_u",
    "Y_v",
    "N_r",
    "Z_w",
    "M_q",
    "K_p",
    "X_uu",
    "[[thrusters]]",
    "T_nn_forward",
    "T_nn_reverse",
    "time_constant_s",
    "max_rpm",
    "position_m",
    "direction",
    "[[fins]]",
    "CL_delta",
    "area_m2",
    "limit_deg",
    "rate_limit_deg_s",
    "[steering]",
    "a11",
    "a12",
    "a21",
    "a22",
    "b1",
    "b2",
    "u0",
    "[diving]",
    "[speed]",
    " = ",
    "\n",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    "=",
    "[0.0, 0.0, 0.0]",
];

const CSV_TOKENS: &[&str] = &[
    "t",
    "u",
    "v",
    "w",
    "p",
    "q",
    "r",
    "x",
    "y",
    "z",
    "phi",
    "theta",
    "psi",
    "delta_r",
    "delta_s",
    "n",
    "n_rpm",
    "delta_r_deg",
    ",",
    "\n",
    "\r\n",
    "\"",
    ",,",
    "nan",
    "inf",
    "-inf",
    " ",
    "\u{feff}",
    "t,t",
];

const SUMMARY_TOKENS: &[&str] = &[
    "run,status,x,reason\n",
    "ok",
    "failed",
    ",",
    "\n",
    "\"",
    "999",
    "18446744073709551615",
    "-1",
    "0",
    "1",
];

/// The scratch directory of the process `pid` (`/dev/shm/auv-fuzz-PID`, in memory where
/// there is a tmpfs: the summary and log targets write a file per case). The parent of a
/// campaign removes its workers' directories when they end, killed or not. The environment
/// variable `AUV_FUZZ_SCRATCH` puts them in another directory (the tests give each campaign
/// its own, to check that exactly its workers' directories went away).
pub fn scratch_dir(pid: u32) -> PathBuf {
    let tmp = if let Some(d) = std::env::var_os("AUV_FUZZ_SCRATCH") {
        PathBuf::from(d)
    } else if Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    tmp.join(format!("auv-fuzz-{pid}"))
}

/// A directory with the files that fuzzed scenarios may refer to (`commands.csv`,
/// `vehicle.toml`, `hugin.toml`), made once per process.
pub(crate) fn base_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| scratch_dir(std::process::id()));
    // Made again when removed (the tests remove it between in-process replays).
    if !dir.join("hugin.toml").is_file() {
        let _ = std::fs::create_dir_all(dir);
        let _ = std::fs::write(
            dir.join("commands.csv"),
            "t,delta_r,n_rpm\n0,0,1500\n1.5,0.1,1500\n3,-0.1,1200\n",
        );
        for (file, name) in [("vehicle.toml", "remus100"), ("hugin.toml", "hugin4500")] {
            if let Some(f) = auv_cli::shipped::find(name) {
                let _ = std::fs::write(dir.join(file), f.text);
            }
        }
    }
    dir
}

/// The verdict of a CLI error: an input error (exit code 2) is acceptable once its
/// diagnostic renders; anything else is a finding.
pub(crate) fn refused(e: CliError) -> Verdict {
    let text = e.to_string();
    match e.exit_code() {
        2 if text.starts_with("error: ") => Verdict::Rejected,
        code => Verdict::Finding(format!("exit code {code} (not 2) for bad input: {text}")),
    }
}

pub(crate) fn text_of(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Runs the first samples of `sc` when that is cheap (at most 8 samples and 5,000 steps),
/// checking that every row it writes has finite states. A run that fails (diverges) is an
/// acceptable outcome: `auv run` reports it with exit code 1.
fn short_run(sc: &mut Scenario) -> Option<String> {
    sc.sample_times = sc.sample_times.prefix(8);
    match &mut sc.integrator {
        IntegratorChoice::Rk4 { step_secs } => {
            if sc.sample_times.last() / *step_secs > 5_000.0 {
                return None;
            }
        }
        IntegratorChoice::Rk45(c) => c.max_steps = 5_000,
    }
    let mut bad = None;
    // Any error of the run (the model failed, the run stopped) is an accepted outcome; the
    // finding is a non-finite row emitted before it.
    let _ = sc.run(|row| {
        if let Some(k) = (0..13).find(|&k| !row[k].is_finite()) {
            bad = Some(format!("row at t = {} has non-finite column {k}", row[0]));
            return false;
        }
        true
    });
    bad
}

/// Scenario TOML, as `auv run` / `auv sweep` read it.
pub fn scenario(data: &[u8]) -> Verdict {
    let Some(text) = text_of(data) else {
        return Verdict::Rejected; // read_source refuses non-UTF-8 with a diagnostic
    };
    let src = Source {
        path: base_dir().join("fuzz.toml"),
        text: text.to_string(),
    };
    match load::load_runnable_source(src) {
        Err(e) => refused(e),
        Ok(Runnable::SixDof(l)) => {
            let mut sc = match l.scenario() {
                Ok(sc) => sc,
                Err(e) => return refused(e),
            };
            if let Err(e) = sc.check_samples(DEFAULT_MAX_SAMPLES) {
                return refused(l.spec_error(&e));
            }
            if let Err(e) = l.sweep_plan() {
                return refused(e);
            }
            match short_run(&mut sc) {
                Some(m) => Verdict::Finding(m),
                None => Verdict::Accepted,
            }
        }
        Ok(Runnable::Steering(s)) => {
            let mut sc = match s.scenario() {
                Ok(sc) => sc,
                Err(e) => return refused(e),
            };
            if let Err(e) = sc.check_samples(DEFAULT_MAX_SAMPLES) {
                return refused(s.spec_error(&e));
            }
            sc.sample_times = sc.sample_times.prefix(20);
            if let IntegratorChoice::Rk4 { step_secs } = sc.integrator
                && sc.sample_times.last() / step_secs > 20_000.0
            {
                return Verdict::Accepted;
            }
            if let IntegratorChoice::Rk45(c) = &mut sc.integrator {
                c.max_steps = 20_000;
            }
            let _ = sc.run(|_| true);
            Verdict::Accepted
        }
    }
}

fn gen_scenario(u: &mut Unstructured<'_>) -> Vec<u8> {
    const TABLES: &[&str] = &[
        "",
        "[integrator]",
        "[output]",
        "[initial]",
        "[current]",
        "[control]",
        "[inputs]",
        "[control.depth]",
        "[control.heading]",
        "[sweep]",
        "[[sweep.disperse]]",
        "[[sweep.metric]]",
        "[input_csv]",
        "[inputs.delta_r_deg]",
        "[control.depth.pitch]",
    ];
    const KEYS: &[&str] = &[
        "duration_secs",
        "method",
        "step_secs",
        "rtol",
        "atol",
        "max_step_secs",
        "rate_hz",
        "x",
        "z",
        "psi_deg",
        "u",
        "speed_mps",
        "beta_c_deg",
        "n_rpm",
        "delta_r_deg",
        "delta_s",
        "steps",
        "setpoints",
        "kp",
        "ki",
        "kd",
        "output",
        "limit",
        "seed",
        "path",
        "dist",
        "std",
        "low",
        "high",
        "name",
        "kind",
        "channel",
        "file",
        "columns",
        "ramp",
        "sine",
        "zigzag",
        "amplitude",
        "period_secs",
        "threshold_deg",
        "start_secs",
        "relative",
    ];
    let vehicle = match u.int_in_range(0..=3u8).unwrap_or(0) {
        0 => "vehicle = \"remus100\"",
        1 => "vehicle = \"vehicle.toml\"",
        2 => "vehicle = \"hugin.toml\"",
        _ => "vehicle = \"matsya2\"",
    };
    toml_doc(u, &[vehicle, "duration_secs = 2.0"], TABLES, KEYS)
}

/// A fixed short scenario (parsed once) for the vehicle and input-CSV targets.
fn fixed_spec(with_csv: bool) -> auv_core::scenario::spec::ScenarioSpec {
    let text = if with_csv {
        "vehicle = \"remus100\"\nduration_secs = 2.0\n[input_csv]\nfile = \"commands.csv\"\n"
    } else {
        "vehicle = \"remus100\"\nduration_secs = 2.0\n[inputs]\nn_rpm = 1500\ndelta_r_deg = 5\n"
    };
    toml::from_str(text).expect("the fixed scenario parses")
}

fn remus_source() -> Source {
    let f = auv_cli::shipped::find("remus100").expect("remus100 is shipped");
    Source {
        path: f.path,
        text: f.text,
    }
}

/// Vehicle TOML, as a scenario's `vehicle` file is read.
pub fn vehicle(data: &[u8]) -> Verdict {
    let Some(text) = text_of(data) else {
        return Verdict::Rejected;
    };
    let src = Source {
        path: PathBuf::from("vehicle.toml"),
        text: text.to_string(),
    };
    let kind = auv_cli::commands::vehicles::kind_of(text);
    if kind != "6-DOF" && kind != "invalid" {
        let file: auv_core::models::SubsystemFile = match load::parse_toml(&src) {
            Ok(f) => f,
            Err(e) => return refused(e),
        };
        if let Some(model) = file.steering {
            let spec: auv_core::scenario::spec::ScenarioSpec = toml::from_str(
                "vehicle = \"x.toml\"\nduration_secs = 2.0\n[inputs]\ndelta_r_deg = 5\n",
            )
            .expect("parses");
            if let Ok(mut sc) =
                auv_core::scenario::subsystem::SteeringScenario::build(&spec, &model)
            {
                sc.sample_times = sc.sample_times.prefix(20);
                let _ = sc.run(|_| true);
            }
        }
        return Verdict::Accepted;
    }
    let params = match load::load_vehicle(&src) {
        Ok(p) => p,
        Err(e) => return refused(e),
    };
    let loaded = Loaded {
        scenario_src: Source {
            path: PathBuf::from("fixed.toml"),
            text: String::new(),
        },
        vehicle_src: src,
        csv_src: None,
        spec: fixed_spec(false),
        params,
        logged: None,
    };
    let mut sc = match loaded.scenario() {
        Ok(sc) => sc,
        Err(e) => return refused(e),
    };
    match short_run(&mut sc) {
        Some(m) => Verdict::Finding(m),
        None => Verdict::Accepted,
    }
}

fn gen_vehicle(u: &mut Unstructured<'_>) -> Vec<u8> {
    const TABLES: &[&str] = &[
        "",
        "[inertia]",
        "[added_mass]",
        "[damping.linear]",
        "[damping.quadratic]",
        "[damping.crossflow]",
        "[[thrusters]]",
        "[[fins]]",
        "[steering]",
    ];
    toml_doc(u, &["name = \"fuzz\""], TABLES, VEHICLE_KEYS)
}

/// Measured-data CSV, as `auv ident` reads it, then a short steering fit when it has the
/// columns.
pub fn data_csv(data: &[u8]) -> Verdict {
    use auv_cli::commands::ident::{data_error, ident_error};
    use auv_ident::data::{CsvOptions, parse_csv};
    let Some(text) = text_of(data) else {
        return Verdict::Rejected;
    };
    let path = Path::new("data.csv");
    let opts = CsvOptions::default();
    let exp = match parse_csv(text, "data", &opts) {
        Ok(e) => e,
        Err(e) => return refused(data_error(path, text, e)),
    };
    // A fit costs milliseconds: one accepted input in 16 (by a hash of its bytes, so a
    // replay does the same) is fitted.
    let fit = data
        .iter()
        .fold(0u32, |h, &b| h.wrapping_mul(31).wrapping_add(b.into()))
        .is_multiple_of(16);
    if fit
        && ["v", "r", "delta_r"]
            .iter()
            .all(|c| exp.channel(c).is_some())
        && exp.len() <= 60
    {
        let iopts = auv_ident::identify::IdentOptions {
            // Five iterations, and a simulation budget of 100,000 blocks of the exact
            // simulator (the command's 50 M lets a fit on data with a spike of 1e19 take
            // a minute; the work is bounded, not a hang, but a fuzz case must be short).
            oe: auv_ident::oe::OeParams {
                max_iterations: 5,
                step_control: auv_core::integrate::StepControl {
                    max_steps: 100_000,
                    ..auv_ident::sim::default_step_control()
                },
                ..Default::default()
            },
            ..Default::default()
        };
        if let Err(e) = auv_ident::identify::identify(&[exp], None, &iopts) {
            // Exit 2 for data that cannot support the model, 1 for a fit that failed
            // numerically: both are reported, neither aborts.
            let _ = ident_error(path, e).to_string();
        }
    }
    Verdict::Accepted
}

fn gen_data_csv(u: &mut Unstructured<'_>) -> Vec<u8> {
    csv_doc(
        u,
        &["t", "u", "v", "r", "psi", "delta_r", "n", "w", "q", "theta"],
        "t",
    )
}

/// Logged-command CSV of a scenario's `[input_csv]`, then the scenario built on it.
pub fn input_csv(data: &[u8]) -> Verdict {
    let Some(text) = text_of(data) else {
        return Verdict::Rejected;
    };
    let src = Source {
        path: PathBuf::from("commands.csv"),
        text: text.to_string(),
    };
    let logged = match load::read_logged(&src) {
        Ok(l) => l,
        Err(e) => return refused(e),
    };
    let vsrc = remus_source();
    let params = load::load_vehicle(&vsrc).expect("remus100 loads");
    let loaded = Loaded {
        scenario_src: Source {
            path: PathBuf::from("fixed.toml"),
            text: String::new(),
        },
        vehicle_src: vsrc,
        csv_src: Some(src),
        spec: fixed_spec(true),
        params,
        logged: Some(logged),
    };
    let mut sc = match loaded.scenario() {
        Ok(sc) => sc,
        Err(e) => return refused(e),
    };
    match short_run(&mut sc) {
        Some(m) => Verdict::Finding(m),
        None => Verdict::Accepted,
    }
}

fn gen_input_csv(u: &mut Unstructured<'_>) -> Vec<u8> {
    csv_doc(
        u,
        &[
            "t",
            "delta_r",
            "delta_r_deg",
            "n_rpm",
            "delta_s",
            "n",
            "thr1",
        ],
        "t",
    )
}

/// The header the summary target's sweep writes.
const SUMMARY_HEADER: &str = "run,status,x,reason\n";

/// A sweep's `summary.csv` read on `--resume` (1000 runs): the runs found must be below
/// 1000, and the file afterwards must be the input up to its last whole line.
pub fn summary(data: &[u8]) -> Verdict {
    use auv_cli::commands::sweep::read_done;
    // One file per worker, rewritten for each case.
    let path = base_dir().join("summary.csv");
    if std::fs::write(&path, data).is_err() {
        return Verdict::Finding("cannot write the summary file".into());
    }
    let r = read_done(&path, SUMMARY_HEADER, 1000);
    let after = std::fs::read(&path).unwrap_or_default();
    let whole = data.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    match r {
        Ok(done) => {
            if after != data[..whole] {
                return Verdict::Finding(format!(
                    "the summary was cut to {} bytes, not to its last whole line ({whole})",
                    after.len()
                ));
            }
            if (0..1000).filter(|&i| done.contains(i)).count() as u64 != done.count() {
                return Verdict::Finding("a done run index is not below --runs".into());
            }
            Verdict::Accepted
        }
        Err(e) => refused(e),
    }
}

fn gen_summary(u: &mut Unstructured<'_>) -> Vec<u8> {
    let mut s = String::from(SUMMARY_HEADER);
    let n = u.int_in_range(0..=30usize).unwrap_or(3);
    for _ in 0..n {
        let i = if crate::generate::chance(u, 7, 8, true) {
            u.int_in_range(0..=1200u64).unwrap_or(0).to_string()
        } else {
            crate::generate::number(u)
        };
        let ok = u.arbitrary::<bool>().unwrap_or(true);
        s.push_str(&format!(
            "{i},{},{},{}\n",
            if ok { "ok" } else { "failed" },
            crate::generate::number(u),
            if ok {
                ""
            } else {
                "\"non-finite state, at t = 3 s\""
            }
        ));
    }
    if crate::generate::chance(u, 1, 4, false) {
        s.push_str("17,ok,0.5");
    }
    s.into_bytes()
}
