//! `auv linearize VEHICLE.toml --speed U [--json]`: trim a 6-DOF vehicle in steady straight
//! level motion at surge speed `U` and linearise it there: `x' = A x + B u` about the trim,
//! with the state `[x y z phi theta psi u v w p q r | actuator states]` and the input the
//! actuator commands (rev/s, rad). Unused actuator slots are left out, so REMUS 100 (three
//! actuators) has a 15 x 15 `A` and a 15 x 3 `B`.
//!
//! The modes are the eigenvalues of `A` (with the mass matrix in it), each with its natural
//! frequency `|lambda|`, damping ratio `-Re(lambda) / |lambda|` and time constant
//! `-1 / Re(lambda)`. The kinematic states `x`, `y` and `psi` (and `z` for a neutrally
//! buoyant vehicle) are integrators: zero eigenvalues.

use crate::diag::{CliError, CliResult, Diagnostic};
use crate::load;
use auv_core::linearize::{Mode, jacobians};
use auv_core::scenario::build::STATE_NAMES;
use auv_core::trim::trim_straight;
use auv_core::vehicle::{Vehicle, idx};
use nalgebra::{Complex, DMatrix};
use std::collections::BTreeMap;
use std::path::Path;

/// One-line help.
pub const ABOUT: &str =
    "Trim a vehicle in straight level flight, print A, B and the modes (eigenvalues)";

/// Arguments of `auv linearize`.
#[derive(clap::Args)]
pub struct Args {
    /// The vehicle file, or the name of a shipped vehicle (`auv vehicles`).
    pub vehicle: String,
    /// Surge speed of the trim, m/s.
    #[arg(long, allow_hyphen_values = true)]
    pub speed: f64,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// A number in at most 10 characters: `0` for exact zeros, 4 significant digits otherwise.
fn cell(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..9999.5).contains(&v.abs()) {
        let e = v.abs().log10().floor() as i32;
        let s = format!("{v:.*}", (3 - e).max(0) as usize);
        // Rounding may carry into the next decade (0.99996 -> 1.0000): one digit fewer.
        if s.parse::<f64>().is_ok_and(|r| r.abs() >= 10f64.powi(e + 1)) {
            format!("{v:.*}", (2 - e).max(0) as usize)
        } else {
            s
        }
    } else {
        format!("{v:.2e}")
    }
}

fn print_matrix(title: &str, m: &DMatrix<f64>, rows: &[String], cols: &[String]) {
    println!("{title}");
    let widths: Vec<usize> = cols.iter().map(|c| c.len().max(9) + 1).collect();
    print!("{:>14}", "");
    for (c, w) in cols.iter().zip(&widths) {
        print!("{c:>w$}");
    }
    println!();
    for (i, r) in rows.iter().enumerate() {
        print!("{r:>14}");
        for (j, w) in widths.iter().enumerate() {
            print!("{:>w$}", cell(m[(i, j)]));
        }
        println!();
    }
    println!();
}

/// The `--json` report. Serialized through [`crate::output::json::to_report_json`], so a
/// non-finite number (a trim that did not converge, an eigenvalue of a singular system) is
/// written as `null` and listed under `non_finite`, as in the other reports.
#[derive(serde::Serialize)]
struct LinearizeJson<'a> {
    vehicle: &'a str,
    speed_mps: f64,
    trim: TrimJson,
    states: &'a [String],
    inputs: &'a [String],
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    modes: Vec<ModeJson>,
}

#[derive(serde::Serialize)]
struct TrimJson {
    state: BTreeMap<String, f64>,
    input: BTreeMap<String, f64>,
    residual: f64,
    iterations: usize,
}

#[derive(serde::Serialize)]
struct ModeJson {
    re: f64,
    im: f64,
    natural_frequency_rad_s: f64,
    /// `null` for a real mode (no oscillation, no damping ratio).
    damping_ratio: Option<f64>,
    /// `null` for a mode without a time constant (an integrator, an undamped oscillation).
    time_constant_secs: Option<f64>,
    stable: bool,
    integrator: bool,
}

fn mode_json(m: &Mode) -> ModeJson {
    ModeJson {
        re: m.eigenvalue.re,
        im: m.eigenvalue.im,
        natural_frequency_rad_s: m.natural_frequency_rad_s,
        damping_ratio: m.damping_ratio,
        time_constant_secs: m
            .time_constant_secs
            .is_finite()
            .then_some(m.time_constant_secs),
        stable: m.is_stable(),
        integrator: m.is_integrator(),
    }
}

/// Runs `auv linearize`.
pub fn execute(args: Args) -> CliResult {
    let src = load::resolve_vehicle(&args.vehicle, Path::new(".")).map_err(|msg| {
        let names = crate::shipped::names();
        let mut d = Diagnostic::new(&args.vehicle, msg).expected(format!(
            "a vehicle file or a shipped vehicle: {}",
            crate::diag::list(&names.iter().map(String::as_str).collect::<Vec<_>>())
        ));
        if let Some(s) = crate::diag::did_you_mean(&args.vehicle, names.iter().map(String::as_str))
        {
            d = d.help(format!("did you mean `{s}`?"));
        }
        CliError::from(d)
    })?;
    let params = load::load_vehicle(&src)?;
    let vehicle = Vehicle::new(&params).map_err(|e| {
        let loaded_err = auv_core::scenario::error::SpecError::vehicle(e);
        let doc = crate::diag::Doc::new(&src.path, &src.text);
        match loaded_err.spec() {
            Some(s) => CliError::from(doc.at_field(&s.path, true, s.problem.to_string())),
            None => Diagnostic::new(&src.path, loaded_err.to_string()).into(),
        }
    })?;
    if !args.speed.is_finite() {
        return Err(
            Diagnostic::new("--speed", format!("{} is not a speed", args.speed))
                .expected("a finite speed in m/s")
                .into(),
        );
    }
    let trim = trim_straight(&vehicle, args.speed)
        .map_err(|e| anyhow::anyhow!("cannot trim {} at {} m/s: {e}", params.name, args.speed))?;
    let (a, b) = jacobians(&vehicle, &trim.x, &trim.u);
    let n_act = vehicle.actuators().len();
    let n = idx::ACT + n_act;
    let names: Vec<String> = vehicle.input_names().to_vec();
    let mut states: Vec<String> = STATE_NAMES.iter().map(|s| s.to_string()).collect();
    states.extend(names.iter().map(|n| format!("{n}_actual")));
    let am = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let bm = DMatrix::from_fn(n, n_act, |i, j| b[(i, j)]);
    let lambdas: Vec<Complex<f64>> = auv_ident::linalg::eigenvalues(&am)
        .map_err(|e| anyhow::anyhow!("the modes of {} at {} m/s: {e}", params.name, args.speed))?
        .iter()
        .copied()
        .collect();
    let scale = am.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    let mut modes: Vec<Mode> = lambdas
        .iter()
        .map(|l| Mode::from_eigenvalue(*l, 1e-9 * scale))
        .collect();
    modes.sort_by(|p, q| {
        p.natural_frequency_rad_s
            .total_cmp(&q.natural_frequency_rad_s)
            .then(p.eigenvalue.im.total_cmp(&q.eigenvalue.im))
    });
    if args.json {
        let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect())
                .collect()
        };
        let pairs = |keys: &[String], vals: &[f64]| -> BTreeMap<String, f64> {
            keys.iter().cloned().zip(vals.iter().copied()).collect()
        };
        let report = LinearizeJson {
            vehicle: &params.name,
            speed_mps: args.speed,
            trim: TrimJson {
                state: pairs(&states, trim.x.as_slice()),
                input: pairs(&names, trim.u.as_slice()),
                residual: trim.report.residual,
                iterations: trim.report.iterations,
            },
            states: &states,
            inputs: &names,
            a: rows(&am),
            b: rows(&bm),
            modes: modes.iter().map(mode_json).collect(),
        };
        let (text, non_finite) = crate::output::json::to_report_json(&report)?;
        print!("{text}");
        if let Some(n) = crate::output::json::note(Path::new("the --json report"), &non_finite) {
            eprintln!("{n}");
        }
        return Ok(());
    }
    println!(
        "{} trimmed at u = {} m/s (residual {:.1e} after {} Newton iterations)",
        params.name, args.speed, trim.report.residual, trim.report.iterations
    );
    print!("  commands:");
    for (k, v) in names.iter().zip(trim.u.iter()) {
        let (val, unit) = match vehicle.actuators()[names.iter().position(|n| n == k).unwrap()] {
            auv_core::actuators::Actuator::Thruster(_) => (v * 60.0, "rpm"),
            auv_core::actuators::Actuator::Fin(_) => (v.to_degrees(), "deg"),
            auv_core::actuators::Actuator::Wrench(w) => (*v, if w.axis < 3 { "N" } else { "N m" }),
        };
        print!("  {k} = {} {unit}", cell(val));
    }
    println!();
    println!(
        "  attitude: theta = {} deg, phi = {} deg; w = {} m/s, v = {} m/s\n",
        cell(trim.theta_rad.to_degrees()),
        cell(trim.phi_rad.to_degrees()),
        cell(trim.w_mps),
        cell(trim.v_mps)
    );
    print_matrix(
        "A = df/dx (1/s; rows d(state)/dt, columns state)",
        &am,
        &states,
        &states,
    );
    print_matrix(
        "B = df/du (rows d(state)/dt, columns command: rev/s, rad)",
        &bm,
        &states,
        &names,
    );
    println!("modes (eigenvalues of A), slowest first");
    println!(
        "{:>4} {:>24} {:>14} {:>10} {:>14}  ",
        "#", "eigenvalue (1/s)", "w_n (rad/s)", "zeta", "tau (s)"
    );
    for (k, m) in modes.iter().enumerate() {
        let l = m.eigenvalue;
        let ev = if l.im == 0.0 {
            cell(l.re)
        } else {
            format!(
                "{} {} {}j",
                cell(l.re),
                if l.im < 0.0 { "-" } else { "+" },
                cell(l.im.abs())
            )
        };
        let zeta = m.damping_ratio.map_or("-".to_string(), cell);
        let tau = if m.time_constant_secs.is_finite() {
            cell(m.time_constant_secs)
        } else {
            "inf".into()
        };
        let note = if m.is_integrator() {
            "integrator"
        } else if !m.is_stable() {
            "UNSTABLE"
        } else {
            ""
        };
        println!(
            "{:>4} {:>24} {:>14} {:>10} {:>14}  {note}",
            k + 1,
            ev,
            cell(m.natural_frequency_rad_s),
            zeta,
            tau
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::cell;

    #[test]
    fn cells_keep_four_significant_digits_in_ten_characters() {
        assert_eq!(cell(0.0), "0");
        assert_eq!(cell(-1.23456), "-1.235");
        assert_eq!(cell(123.456), "123.5");
        assert_eq!(cell(0.00123456), "0.001235");
        assert_eq!(cell(-2.5e-7), "-2.50e-7");
        assert_eq!(cell(31030.0), "3.10e4");
        assert_eq!(cell(0.99996), "1.000");
        assert_eq!(cell(9.99996), "10.00");
        assert!(cell(-9999.99).len() <= 10);
    }
}
