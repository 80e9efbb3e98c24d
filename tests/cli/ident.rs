//! `auv ident` and `auv diagnose` end to end, on data the CLI itself simulates: the shipped
//! REMUS 100 zig-zag scenario (`auv run`), then identified with a model by name (`steering`)
//! and with the vehicle file and a subset of its parameters (FORMATS.md "a vehicle file,
//! optionally with the subset of its parameters to identify").

use crate::common::{root, run_in, stderr};
use std::path::Path;

/// The shipped zig-zag (control at 50 Hz) written at `rate` Hz into `dir/z.csv`.
fn zigzag_csv(dir: &Path, rate: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/remus100_zigzag.toml")).unwrap();
    let text = text.replace(
        "[output]\nrate_hz = 50.0",
        &format!("[output]\nrate_hz = {rate}"),
    );
    assert!(text.contains(&format!("rate_hz = {rate}")));
    std::fs::write(dir.join("z.toml"), text).unwrap();
    let o = run_in(dir, &["run", "z.toml", "-o", "z.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    dir.join("z.csv")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Noise-free data from the file itself, logged at the control rate (50 Hz: a log at 5 Hz
/// places the rudder reversals up to 0.2 s late, which biases `N_r` by 10%): the fit of `N_r` (derived in this file from the yaw
/// time constant, -7.454) and of the cross-flow drag coefficient `cd_2d` (1.1977) returns
/// the file's values to 1e-5, the written vehicle is a valid vehicle file holding the
/// fitted `cd_2d`, and `N_r`, which the file does not hold as a key, is listed in its header.
#[test]
fn vehicle_file_parameters_are_identified_and_written_back() {
    let dir = tempfile::tempdir().unwrap();
    zigzag_csv(dir.path(), "50.0");
    let o = run_in(
        dir.path(),
        &[
            "ident",
            "z.csv",
            "--model",
            "remus100",
            "--param",
            "damping.linear.N_r",
            "--param",
            "damping.crossflow.cd_2d",
            "-o",
            "fitted.toml",
            "--json",
            "rep.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rep = json(&dir.path().join("rep.json"));
    let n_r = rep["params"]["damping.linear.N_r"].as_f64().unwrap();
    let cd = rep["params"]["damping.crossflow.cd_2d"].as_f64().unwrap();
    assert!((n_r + 7.4539746).abs() < 1e-5 * 7.454, "N_r {n_r}");
    assert!((cd - 1.1977288).abs() < 1e-5 * 1.198, "cd_2d {cd}");
    for c in ["u", "v", "r", "psi"] {
        let f = rep["fit_percent"][c].as_f64().unwrap();
        assert!(f > 99.9, "{c} fit {f}");
    }
    let fitted = std::fs::read_to_string(dir.path().join("fitted.toml")).unwrap();
    assert!(
        fitted.contains("# not a key of this file (see the report): damping.linear.N_r"),
        "{fitted}"
    );
    let cd_line = fitted
        .lines()
        .find(|l| l.starts_with("cd_2d"))
        .expect("cd_2d in the fitted file");
    let written: f64 = cd_line.split('=').nth(1).unwrap().trim().parse().unwrap();
    assert!((written - cd).abs() < 1e-12, "{cd_line}");
    // The written file is a vehicle the other commands accept.
    let o = run_in(dir.path(), &["linearize", "fitted.toml", "--speed", "1.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Bad vehicle-model arguments are input errors (exit 2) that name what is wrong.
#[test]
fn vehicle_model_errors_name_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    zigzag_csv(dir.path(), "5.0");
    let cases: [(&[&str], &str); 4] = [
        (
            &["--model", "remus100", "--param", "damping.linear.N_rr"],
            "damping.linear.N_rr",
        ),
        (&["--model", "remus100"], "--param PATH"),
        (
            &["--model", "steering", "--param", "damping.linear.N_r"],
            "known by name",
        ),
        (&["--model", "remus1000"], "did you mean `remus100`?"),
    ];
    for (args, needle) in cases {
        let mut all = vec!["ident", "z.csv"];
        all.extend_from_slice(args);
        let o = run_in(dir.path(), &all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

/// The steering model by name from the zig-zag: the lumped coefficients are written as a
/// subsystem file and the report holds FORMATS.md's keys; the held-out fit of `r` is high
/// (REMUS at 2.5 m/s is close to linear in a 10/10 zig-zag).
#[test]
fn steering_by_name_from_a_zigzag() {
    let dir = tempfile::tempdir().unwrap();
    zigzag_csv(dir.path(), "5.0");
    let o = run_in(
        dir.path(),
        &[
            "ident", "z.csv", "--model", "steering", "-o", "s.toml", "--json", "s.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rep = json(&dir.path().join("s.json"));
    assert_eq!(rep["model"], "steering");
    for p in ["a11", "a12", "a21", "a22", "b1", "b2"] {
        assert!(rep["params"][p].is_f64(), "{p}: {rep}");
        assert!(rep["std_errors"][p].is_f64(), "{p}: {rep}");
    }
    let r = rep["fit_percent"]["r"].as_f64().unwrap();
    assert!(r > 90.0, "r fit {r}");
    assert!(rep["iterations"].as_array().unwrap().len() > 1);
    let s = std::fs::read_to_string(dir.path().join("s.toml")).unwrap();
    assert!(s.contains("[steering]"), "{s}");
}

/// `auv diagnose` on the same data writes the FORMATS.md report and the plot; the REMUS
/// zig-zag run at cruise from rest has a speed that changes (the first 20 s accelerate), so
/// whatever it names, the report is well-formed and findings carry gains per channel.
#[test]
fn diagnose_writes_the_report_and_the_plot() {
    let dir = tempfile::tempdir().unwrap();
    zigzag_csv(dir.path(), "5.0");
    let o = run_in(
        dir.path(),
        &[
            "diagnose", "z.csv", "--model", "steering", "--json", "d.json", "--plot", "d.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("symptoms"), "{out}");
    let rep = json(&dir.path().join("d.json"));
    assert_eq!(rep["model"], "steering");
    for k in ["nominal", "symptoms", "findings", "extended"] {
        assert!(!rep[k].is_null(), "{k}: {rep}");
    }
    assert!(rep["nominal"]["fit_percent"]["r"].is_f64(), "{rep}");
    for f in rep["findings"].as_array().unwrap() {
        assert!(
            f["effect"].is_string() && f["validation_fit_gain"]["r"].is_f64(),
            "{f}"
        );
    }
    // The plot, as PNG: the size of the layout (title, findings panel, per channel v and r a
    // signal, residual and autocorrelation row, the rudder), nominal (red), extended (blue),
    // measured (grey) and band (light grey) all drawn.
    let findings = rep["findings"].as_array().unwrap().len();
    let img = Png::read(&dir.path().join("d.png"));
    let expected_height = 118 + if findings > 0 { 300 } else { 56 } + 2 * 364 + 184 + 10;
    assert_eq!((img.width, img.height), (1400, expected_height));
    for (name, rgb, least) in [
        ("nominal red", [214, 39, 40], 2000),
        ("extended blue", [31, 119, 180], 2000),
        ("measured grey", [70, 70, 70], 500),
        ("confidence band", [215, 215, 215], 10_000),
    ] {
        let n = img.count(rgb);
        assert!(n >= least, "{name}: {n} pixels");
    }
    if findings > 0 {
        // The first finding's gain bars (green).
        assert!(img.count([44, 160, 44]) > 200);
    }
}

/// A decoded RGB(A) PNG.
struct Png {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

impl Png {
    /// Reads and decodes `path` (a well-formed PNG, or the test fails).
    fn read(path: &Path) -> Png {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let step = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            c => panic!("colour type {c:?}"),
        };
        let rgb = buf[..info.buffer_size()]
            .chunks(step)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        Png {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    /// Pixels of exactly this colour.
    fn count(&self, rgb: [u8; 3]) -> usize {
        self.rgb.iter().filter(|p| **p == rgb).count()
    }
}

/// `auv ident --plot` writes SVG or PNG by the file's extension: a well-formed SVG with every
/// panel's labels and units, a PNG of the same layout; another extension is refused before
/// any work (exit 2) and nothing is written.
#[test]
fn ident_plots_are_svg_or_png_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    zigzag_csv(dir.path(), "5.0");
    let o = run_in(
        dir.path(),
        &["ident", "z.csv", "--model", "steering", "--plot", "fit.jpg"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(".svg or .png"), "{}", stderr(&o));
    assert!(!dir.path().join("fit.jpg").exists());
    let o = run_in(
        dir.path(),
        &["ident", "z.csv", "--model", "steering", "--plot", "fit.svg"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.path().join("fit.svg")).unwrap();
    // Steering fits v, r and psi: 118 px of header, three rows of 364 px, the rudder's 184,
    // a margin of 10.
    assert!(
        svg.starts_with(r#"<svg width="1400" height="1404" viewBox="0 0 1400 1404""#),
        "{}",
        &svg[..120]
    );
    assert!(svg.trim_end().ends_with("</svg>"));
    // Well formed as far as this test can tell without an XML parser: every text element
    // closed, nothing left unescaped between tags.
    assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
    for label in [
        "v [m/s]",
        "r [deg/s]",
        "psi [deg]",
        "residual [m/s]",
        "residual [deg/s]",
        "delta_r [deg]",
        "t [s]",
        "autocorrelation",
        "v: held-out fit steering (identified)",
        "r: residual autocorrelation (N = 150)",
        "95% confidence band",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    let o = run_in(
        dir.path(),
        &["ident", "z.csv", "--model", "steering", "--plot", "fit.PNG"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = Png::read(&dir.path().join("fit.PNG"));
    assert_eq!((img.width, img.height), (1400, 1404));
    assert!(img.count([31, 119, 180]) > 2000, "the simulated lines");
    assert!(img.count([255, 255, 255]) < img.rgb.len(), "not blank");
}

use crate::yaw;

/// A compass log (`t, heading, tau`: heading in degrees, wrapped to (-180, 180], no yaw
/// rate) of the yaw degree of freedom of `tests/support/yaw.rs` (independent RK4, heading
/// noise 0.5 deg), as a user would pass it: `auv ident log.csv --model dof:yaw --rename
/// heading=psi --unit psi=deg`. The fit recovers `m`, `d1`, `d2` within 1.5 % (the library
/// test `ident_heading_only` states why), its report fits the heading only, and `auv
/// diagnose` runs on the same log, fits the heading and names no effect.
#[test]
fn heading_only_log_fits_dof_yaw_and_diagnoses() {
    use auv_ident::test_models::SplitMix64;
    let dir = tempfile::tempdir().unwrap();
    let run = yaw::simulate(3000, 41);
    let mut rng = SplitMix64::new(900);
    let psi = run.psi_measured(&mut rng);
    let mut csv = String::from("t,heading,tau\n");
    for k in 0..run.t.len() {
        csv.push_str(&format!(
            "{:.4},{:.4},{}\n",
            run.t[k],
            psi[k].to_degrees(),
            run.tau[k]
        ));
    }
    std::fs::write(dir.path().join("log.csv"), &csv).unwrap();
    let flags = ["--rename", "heading=psi", "--unit", "psi=deg"];
    let mut args = vec![
        "ident", "log.csv", "--model", "dof:yaw", "--json", "rep.json",
    ];
    args.extend(flags);
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let rep = json(&dir.path().join("rep.json"));
    for (name, truth) in &yaw::TRUTH[..3] {
        let est = rep["params"][name].as_f64().unwrap();
        assert!(
            ((est - truth) / truth).abs() < 0.015,
            "{name} = {est}, truth {truth}"
        );
    }
    let fits = rep["fit_percent"].as_object().unwrap();
    assert_eq!(fits.keys().collect::<Vec<_>>(), ["psi"]);
    assert!(fits["psi"].as_f64().unwrap() > 95.0, "{rep}");

    let mut args = vec![
        "diagnose", "log.csv", "--model", "dof:yaw", "--json", "d.json",
    ];
    args.extend(flags);
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let d = json(&dir.path().join("d.json"));
    assert!(
        d["nominal"]["fit_percent"]["psi"].as_f64().unwrap() > 95.0,
        "{d}"
    );
    assert_eq!(d["findings"].as_array().unwrap().len(), 0, "{d}");

    // Neither the rate nor the heading: an input error (exit 2) naming both.
    std::fs::write(
        dir.path().join("tau.csv"),
        "t,tau\n0,0\n0.1,1\n0.2,1\n0.3,0\n",
    )
    .unwrap();
    let o = run_in(dir.path(), &["ident", "tau.csv", "--model", "dof:yaw"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("needs column `r or psi`"),
        "{}",
        stderr(&o)
    );
}

/// The wrench-commanded Matsya (`vehicles/matsya2_wrench.toml`) through the three commands:
/// `auv run` of its shipped scenario (loops on the heave force and yaw moment, an open-loop
/// surge force) reaches its set-points; a scenario replaying a logged wrench (`[input_csv]`
/// with columns `X` and `N`) drives it; `auv ident` of its yaw damping from the run's log,
/// starting from 1.5 times the file's `N_r`, returns the file's -1.02 N m s; and `auv
/// diagnose --model` with the same start runs its nominal fit.
#[test]
fn wrench_commanded_vehicle_runs_identifies_and_diagnoses() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/matsya2_wrench_depth_heading.toml");
    let o = run_in(
        dir.path(),
        &["run", scenario.to_str().unwrap(), "-o", "w.csv"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let t = crate::common::Table::read(&dir.path().join("w.csv"));
    for c in [
        "X", "Y", "Z", "M", "N", "X_actual", "N_actual", "z_ref", "psi_ref",
    ] {
        assert!(
            t.names.iter().any(|n| n == c),
            "no column {c}: {:?}",
            t.names
        );
    }
    assert!(!t.names.iter().any(|n| n == "K"), "{:?}", t.names);
    // Depth held at 1 m, heading at 90 deg, and the surge force moves the vehicle ahead.
    assert!(
        (t.at("z", 48.0) - 1.0).abs() < 0.05,
        "z {}",
        t.at("z", 48.0)
    );
    assert!((t.at("psi", 48.0).to_degrees() - 90.0).abs() < 3.0);
    assert!(t.last("u") > 0.2, "u {}", t.last("u"));
    // The heading loop's moment stays within the axis limit of the file.
    assert!(t.col("N_actual").iter().all(|n| n.abs() <= 4.14 + 1e-12));

    // A logged wrench replayed: X = 8 N from 1 s, N = 1 N m from 2 s.
    std::fs::write(dir.path().join("log.csv"), "t,X,N\n0,0,0\n1,8,0\n2,8,1\n").unwrap();
    std::fs::write(
        dir.path().join("replay.toml"),
        "name = \"replay\"\nvehicle = \"matsya2_wrench\"\nduration_secs = 10.0\n\
         [integrator]\nmethod = \"rk4\"\nstep_secs = 0.01\n[output]\nrate_hz = 20.0\n\
         [input_csv]\nfile = \"log.csv\"\n",
    )
    .unwrap();
    let o = run_in(dir.path(), &["run", "replay.toml", "-o", "replay.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = crate::common::Table::read(&dir.path().join("replay.csv"));
    // First-order lag of 0.05 s: 8 (1 - exp(-0.5 / 0.05)) half a second after the step.
    let lagged = 8.0 * (1.0 - (-10.0f64).exp());
    assert!(
        (r.at("X_actual", 1.5) - lagged).abs() < 1e-6,
        "{}",
        r.at("X_actual", 1.5)
    );
    assert_eq!(r.at("X", 0.5), 0.0);
    assert!(r.last("r") > 0.0 && r.last("u") > 0.1);

    // Identification and diagnosis from the scenario's log, starting from N_r 50 % too large.
    let file = std::fs::read_to_string(root().join("vehicles/matsya2_wrench.toml")).unwrap();
    assert!(file.contains("N_r = -1.02 "));
    std::fs::write(
        dir.path().join("start.toml"),
        file.replace("N_r = -1.02 ", "N_r = -1.53 "),
    )
    .unwrap();
    let o = run_in(
        dir.path(),
        &[
            "ident",
            "w.csv",
            "--model",
            "start.toml",
            "--param",
            "damping.linear.N_r",
            "--json",
            "rep.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rep = json(&dir.path().join("rep.json"));
    let n_r = rep["params"]["damping.linear.N_r"].as_f64().unwrap();
    assert!((n_r + 1.02).abs() < 1e-3, "N_r {n_r}");
    let o = run_in(
        dir.path(),
        &[
            "diagnose",
            "w.csv",
            "--model",
            "start.toml",
            "--param",
            "damping.linear.N_r",
            "--effects",
            "actuator_delay",
            "--json",
            "d.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let d = json(&dir.path().join("d.json"));
    let n_r = d["nominal"]["params"]["damping.linear.N_r"]
        .as_f64()
        .unwrap();
    assert!((n_r + 1.02).abs() < 1e-2, "nominal N_r {n_r}: {d}");
}
