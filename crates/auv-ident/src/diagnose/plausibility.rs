//! Is a fitted model physically plausible? Checked on every fit of a diagnosis, nominal or
//! extended; an extended model that fails is never accepted.
//!
//! 1. **Signs that physics fixes** ([`sign_rule`]): damping dissipates (`d1, d2 >= 0` of a
//!    `dof` model, `X_u, X_uu <= 0` of `speed`, a vehicle's diagonal linear and quadratic
//!    damping derivatives `<= 0`, the effects' `d_vv` ... `<= 0`), masses, inertias, time
//!    constants, limits, weights and cross-flow coefficients are positive. A value on the
//!    wrong side by more than two standard errors is a violation (one within two is
//!    consistent with the boundary).
//! 2. **Stability where the nominal is stable**: the eigenvalues of `A = df/dx` at the
//!    operating point (the data's mean speed and commands, the other velocities and angles
//!    zero), by dual numbers. Pure integrators (heading, position) have zero eigenvalues and
//!    count as neither. An extended model with more unstable eigenvalues than its reference
//!    is a violation.
//! 3. **Controls keep their signs**: each dominant entry of the steady-state gain
//!    `G = -A^-1 B` (at least a fifth of the largest of its input's column, on the surge
//!    speed and the rotation rates; the pure integrators left out of `A`) has the sign of the
//!    reference's. A rudder that turns the vehicle the other way is a fit gone wrong.
//!
//!    The steady gain, not the instantaneous `B`: a nominal fit of data with a long dead time
//!    has its `B` reversed (it mimics the delay by an initial response the wrong way) while
//!    its steady turn is right, and the extended model with the dead time must not be refused
//!    for correcting `B`. Not the steady sway and heave velocities: a vehicle's drift in a
//!    steady turn (or dive) is measured at its origin and takes either sign with the origin's
//!    place along the hull, and a nominal model that misses an effect gets it wrong with
//!    confidence (a steering record with a 0.15 m/s current: `dv/ddelta_r` -2.25 in the
//!    nominal fit and -2.29 in the HUGIN start, +1.74 in the truth and in the current's fit,
//!    which was refused for it).
//!
//! 4. **No mode faster than the data resolves**: an eigenvalue of `A` with a modulus above the
//!    Nyquist angular frequency `pi / dt` (median sample interval `dt`) and more than ten
//!    times the reference's fastest is a degenerate fit (a fast mode standing in for a gain:
//!    issue 13's three-effect record gave `a11 = -230`, a mode at -226 1/s from 2 Hz data).
//!
//! The reference of an extended model is the nominal fit; the reference of the nominal fit
//! is the model at its start values (the vehicle file, or the model's own defaults), for the
//! stability check only where those are stable.

use super::wrap::{DynModel, VELOCITIES, is_actuator};
use crate::data::Experiment;
use crate::model::{Equations, OeModel, dims};
use auv_core::Dual;
use nalgebra::DMatrix;

/// The physical sign a parameter must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// At least zero.
    NonNegative,
    /// At most zero.
    NonPositive,
}

/// The sign physics requires of parameter `name` of model `base` (`steering`, `dof:yaw`,
/// a vehicle), if any.
pub fn sign_rule(base: &str, name: &str) -> Option<Sign> {
    use Sign::*;
    let diagonal_linear = ["X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r"];
    if let Some(n) = name.strip_prefix("damping.linear.") {
        return diagonal_linear.contains(&n).then_some(NonPositive);
    }
    if name.starts_with("damping.quadratic.") {
        return Some(NonPositive);
    }
    if matches!(
        name,
        "damping.crossflow.cd_2d" | "weight_n" | "buoyancy_n" | "V_c" | "BG" | "W_BG"
    ) || name.ends_with(".time_constant_s")
        || name.ends_with("_max")
        || name.starts_with("T_")
        || name.starts_with("tau_d_")
    {
        return Some(NonNegative);
    }
    // The effects' quadratic damping per unit mass, and a vehicle's own freed terms.
    if (name.starts_with("d_") && name.len() > 2)
        || ["X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr"].contains(&name)
    {
        return Some(NonPositive);
    }
    if base.starts_with("dof:") {
        return match name {
            "m" | "d1" | "d2" => Some(NonNegative),
            _ => None,
        };
    }
    if base == "speed" {
        return match name {
            "X_u" | "X_uu" => Some(NonPositive),
            _ => None,
        };
    }
    None
}

/// The result of the checks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plausibility {
    /// No violation.
    pub passed: bool,
    /// The violations, in words and numbers.
    pub problems: Vec<String>,
    /// Eigenvalues of `A` at the operating point with a positive real part, 1/s.
    pub unstable: Vec<f64>,
    /// What the checks found and accepted, in words (an instability that is the physics of
    /// a fitted parameter: the Munk moment).
    pub notes: Vec<String>,
}

/// What an extended model is compared with: the nominal fit's linear part.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Unstable eigenvalues of the reference.
    pub unstable: usize,
    /// `(input name, state name, gain)` of the reference's dominant steady control gains.
    pub control: Vec<(String, String, f64)>,
    /// The largest eigenvalue modulus of the reference's `A`, 1/s.
    pub fastest: f64,
}

/// The largest eigenvalue modulus of `a`, 1/s (infinite when `a` is not finite).
fn fastest(a: &DMatrix<f64>) -> f64 {
    if a.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    crate::linalg::eigenvalues(a).map_or(f64::INFINITY, |ev| {
        ev.iter().map(|l| l.norm()).fold(0.0, f64::max)
    })
}

/// The Nyquist angular frequency `pi / dt` of the data, rad/s (`dt` the median interval).
fn nyquist(train: &[Experiment]) -> f64 {
    let mut dt: Vec<f64> = train
        .iter()
        .flat_map(|e| e.t().windows(2).map(|w| w[1] - w[0]))
        .collect();
    if dt.is_empty() {
        return f64::INFINITY;
    }
    dt.sort_by(f64::total_cmp);
    std::f64::consts::PI / dt[dt.len() / 2]
}

/// The operating point of a linearisation: states and inputs by name.
fn operating_point(model: &dyn OeModel, train: &[Experiment]) -> (Vec<f64>, Vec<f64>) {
    let mean = |name: &str| -> f64 {
        let (mut s, mut n) = (0.0, 0usize);
        for e in train {
            if let Some(c) = e.channel(name) {
                for v in c.iter().filter(|v| v.is_finite()) {
                    s += v;
                    n += 1;
                }
            }
        }
        if n > 0 { s / n as f64 } else { 0.0 }
    };
    let inputs: Vec<f64> = model.inputs().iter().map(|n| mean(n)).collect();
    let first = |name: &str| -> Option<f64> {
        if name == "u" || is_actuator(name) {
            Some(mean(name))
        } else {
            Some(0.0)
        }
    };
    let p: Vec<f64> = model.params().iter().map(|s| s.value).collect();
    let mut x = vec![0.0; model.states().len()];
    model.initial_state(&first, &p, &mut x);
    // Velocities other than u, and the angles, at zero; the actuator states as set.
    for (xi, s) in x.iter_mut().zip(model.states()) {
        if (VELOCITIES.contains(&s.as_str()) && s != "u")
            || matches!(s.as_str(), "phi" | "theta" | "psi" | "x" | "y")
        {
            *xi = 0.0;
        }
    }
    (x, inputs)
}

/// `A = df/dx` and `B = df/du` of `model` at `(x, u)` and parameters `p`, by dual numbers.
pub fn linear_parts(
    model: &DynModel,
    p: &[f64],
    x: &[f64],
    u: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let d = dims(&**model);
    let pd: Vec<Dual> = p.iter().map(|&v| Dual::cst(v)).collect();
    let mut a = DMatrix::zeros(d.nx, d.nx);
    let mut b = DMatrix::zeros(d.nx, d.nu);
    let mut f = vec![Dual::default(); d.nx];
    for j in 0..d.nx + d.nu {
        let xd: Vec<Dual> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual::new(v, f64::from(u8::from(i == j))))
            .collect();
        let ud: Vec<Dual> = u
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual::new(v, f64::from(u8::from(d.nx + i == j))))
            .collect();
        <DynModel as Equations<Dual>>::rhs(model, 0.0, &xd, &ud, &pd, &mut f);
        for i in 0..d.nx {
            let v = if f[i].eps.is_finite() {
                f[i].eps
            } else {
                f64::NAN
            };
            if j < d.nx {
                a[(i, j)] = v;
            } else {
                b[(i, j - d.nx)] = v;
            }
        }
    }
    (a, b)
}

/// The real parts of `A`'s eigenvalues that are positive beyond round-off.
fn unstable(a: &DMatrix<f64>) -> Vec<f64> {
    if a.iter().any(|v| !v.is_finite()) {
        return vec![f64::INFINITY];
    }
    let Ok(ev) = crate::linalg::eigenvalues(a) else {
        return vec![f64::INFINITY];
    };
    let scale = ev.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let tol = 1e-7 * scale + 1e-9;
    let mut v: Vec<f64> = ev.iter().map(|l| l.re).filter(|&re| re > tol).collect();
    v.sort_by(|a, b| b.total_cmp(a));
    v.dedup_by(|a, b| (*a - *b).abs() <= tol);
    v
}

/// The steady-state gain `G = -A^-1 B` on the states that something depends on (a state
/// whose column of `A` is zero, a pure integrator such as the heading, is left out; its row
/// is zero). `None` when that `A` is singular.
fn steady_gain(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let keep: Vec<usize> = (0..n)
        .filter(|&j| (0..n).any(|i| a[(i, j)] != 0.0))
        .collect();
    let ar = DMatrix::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])]);
    let br = DMatrix::from_fn(keep.len(), b.ncols(), |i, j| b[(keep[i], j)]);
    let g = ar.lu().solve(&br)?;
    let mut out = DMatrix::zeros(n, b.ncols());
    for (k, &i) in keep.iter().enumerate() {
        for j in 0..b.ncols() {
            out[(i, j)] = -g[(k, j)];
        }
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The velocities whose steady response to a control has a sign physics fixes: the surge
/// speed and the rotation rates (not the sway and heave drift; see the module documentation).
const SIGNED_RESPONSES: [&str; 4] = ["u", "p", "q", "r"];

/// The dominant control gains of `g` (per actuator input, on [`SIGNED_RESPONSES`]).
fn dominant_control(model: &dyn OeModel, b: &DMatrix<f64>) -> Vec<(String, String, f64)> {
    let states = model.states();
    let inputs = model.inputs();
    let mut out = Vec::new();
    for (j, input) in inputs.iter().enumerate() {
        if !is_actuator(input) {
            continue;
        }
        let rows: Vec<usize> = (0..states.len())
            .filter(|&i| SIGNED_RESPONSES.contains(&states[i].as_str()))
            .collect();
        let big = rows.iter().map(|&i| b[(i, j)].abs()).fold(0.0, f64::max);
        if !(big > 0.0) {
            continue;
        }
        for &i in &rows {
            if b[(i, j)].abs() >= 0.2 * big {
                out.push((input.clone(), states[i].clone(), b[(i, j)]));
            }
        }
    }
    out
}

/// The reference of model `model` at parameters `p` (the nominal fit, or the start).
pub fn reference(model: &DynModel, p: &[f64], train: &[Experiment]) -> Reference {
    let (x, u) = operating_point(&**model, train);
    let (a, b) = linear_parts(model, p, &x, &u);
    Reference {
        unstable: unstable(&a).len(),
        fastest: fastest(&a),
        control: steady_gain(&a, &b)
            .map(|g| dominant_control(&**model, &g))
            .unwrap_or_default(),
    }
}

/// Checks a fit of `model` (`params`, `std_errors` in model order) of nominal model `base`
/// against `reference` (see the module documentation).
pub fn check(
    base: &str,
    model: &DynModel,
    params: &[f64],
    std_errors: &[f64],
    train: &[Experiment],
    reference: Option<&Reference>,
) -> Plausibility {
    let mut problems = Vec::new();
    for ((spec, &v), &se) in model.params().iter().zip(params).zip(std_errors) {
        let Some(rule) = sign_rule(base, &spec.name) else {
            continue;
        };
        let wrong = match rule {
            Sign::NonNegative => -v,
            Sign::NonPositive => v,
        };
        if wrong > 0.0 && wrong > 2.0 * se {
            let what = match rule {
                Sign::NonNegative => "must be positive",
                Sign::NonPositive => "must be negative (dissipative)",
            };
            problems.push(format!(
                "{} = {} +- {} {what}",
                spec.name,
                super::effect::fmt_num(v),
                super::effect::fmt_num(se)
            ));
        }
    }
    let (x, u) = operating_point(&**model, train);
    let (a, b) = linear_parts(model, params, &x, &u);
    let unstable = unstable(&a);
    let mut notes = Vec::new();
    // The linear part at the Munk share zero when the instability is the Munk moment's: its
    // steady gains are the ones compared (an unstable straight run has no steady state, and
    // `-A^-1 B` turns its sign with `det A`).
    let mut at_zero = None;
    if let Some(r) = reference {
        if unstable.len() > r.unstable {
            match physical_instability(model, params, &x, &u, r, &unstable) {
                Some((note, a0, b0)) => {
                    notes.push(note);
                    at_zero = Some((a0, b0));
                }
                None => problems.push(format!(
                    "unstable where the reference is stable: eigenvalue {}",
                    real_parts(&unstable)
                )),
            }
        }
        let fast = fastest(&a);
        let limit = nyquist(train).max(10.0 * r.fastest);
        if fast > limit {
            problems.push(format!(
                "a mode at {} 1/s, faster than the data resolves (limit {} 1/s: the Nyquist \
                 frequency and ten times the reference's fastest mode)",
                super::effect::fmt_num(fast),
                super::effect::fmt_num(limit)
            ));
        }
        let states = model.states();
        let inputs = model.inputs();
        let (a_gain, b_gain) = at_zero.as_ref().map_or((&a, &b), |(a0, b0)| (a0, b0));
        let g = steady_gain(a_gain, b_gain).unwrap_or_else(|| DMatrix::zeros(b.nrows(), b.ncols()));
        for (input, state, b0) in &r.control {
            let (Some(j), Some(i)) = (
                inputs.iter().position(|n| n == input),
                states.iter().position(|n| n == state),
            ) else {
                continue;
            };
            let bv = g[(i, j)];
            if bv * b0 < 0.0 {
                problems.push(format!(
                    "the steady gain d{state}/d{input} = {} has the opposite sign of the reference's {}",
                    super::effect::fmt_num(bv),
                    super::effect::fmt_num(*b0)
                ));
            }
        }
    }
    Plausibility {
        passed: problems.is_empty(),
        problems,
        unstable,
        notes,
    }
}

/// `real part 0.3758 1/s` or `real parts 0.4, 0.1 1/s`.
fn real_parts(v: &[f64]) -> String {
    format!(
        "real part{} {} 1/s",
        if v.len() > 1 { "s" } else { "" },
        v.iter()
            .map(|x| super::effect::fmt_num(*x))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Parameters whose physics destabilises a vehicle: the Munk moment turns a hull away from
/// its flow (a bare spheroid is directionally unstable; fins or the hull's lift must
/// overcome it), so a fitted share of it may leave the straight run unstable, as the real
/// vehicle is, the nonlinear cross-flow drag bounding the motion.
const PHYSICALLY_DESTABILISING: [&str; 1] = ["f_munk"];

/// When the unstable eigenvalues beyond the reference's all go with the destabilising
/// parameters back at zero (the value of a file that drops the Munk moments; the other
/// fitted values kept), the instability is theirs: a note in words instead of a violation,
/// and the linear part `(A, B)` at zero, whose steady gains are then compared. (Zero, not
/// the spec's start value, so that the note holds in every later round too.)
fn physical_instability(
    model: &DynModel,
    params: &[f64],
    x: &[f64],
    u: &[f64],
    reference: &Reference,
    unstable_now: &[f64],
) -> Option<(String, DMatrix<f64>, DMatrix<f64>)> {
    let specs = model.params();
    let mut back = params.to_vec();
    let mut named = Vec::new();
    for (k, spec) in specs.iter().enumerate() {
        if PHYSICALLY_DESTABILISING.contains(&spec.name.as_str()) && back[k] != 0.0 {
            named.push(format!(
                "{} = {}",
                spec.name,
                super::effect::fmt_num(back[k])
            ));
            back[k] = 0.0;
        }
    }
    if named.is_empty() {
        return None;
    }
    let (a, b) = linear_parts(model, &back, x, u);
    if unstable(&a).len() > reference.unstable {
        return None;
    }
    let note = format!(
        "unstable at the operating point (eigenvalue {}) by the Munk moment ({}) alone: the \
         directional instability of a hull, which the real vehicle has too, not a fit gone wrong",
        real_parts(unstable_now),
        named.join(", ")
    );
    Some((note, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_rules() {
        assert_eq!(sign_rule("dof:yaw", "d2"), Some(Sign::NonNegative));
        assert_eq!(sign_rule("dof:yaw", "g"), None);
        assert_eq!(
            sign_rule("remus100", "damping.linear.N_r"),
            Some(Sign::NonPositive)
        );
        assert_eq!(sign_rule("remus100", "damping.linear.N_v"), None);
        assert_eq!(sign_rule("steering", "d_rr"), Some(Sign::NonPositive));
        assert_eq!(sign_rule("steering", "T_delta_r"), Some(Sign::NonNegative));
        assert_eq!(sign_rule("steering", "a22"), None);
    }

    /// Sway and yaw `v' = -d v + k r + delta_r`, `r' = -f_munk g v - r` with `d = 0.1`,
    /// `k = 1` (the `u r` term): the Munk share `f_munk` alone makes the straight run unstable
    /// (det `0.1 + f_munk g k` < 0 for `f_munk g > 0.1`, with `g = -1` here, as on REMUS).
    struct Munkish;

    impl<T: auv_core::Real> crate::model::Equations<T> for Munkish {
        fn rhs(&self, _t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
            dx[0] = -(p[0] * x[0]) + x[1] + u[0];
            dx[1] = p[1] * x[0] - x[1];
        }
        fn output(&self, x: &[T], _u: &[T], _p: &[T], y: &mut [T]) {
            y[0] = x[0];
            y[1] = x[1];
        }
    }

    impl OeModel for Munkish {
        fn name(&self) -> String {
            "munkish".into()
        }
        fn states(&self) -> Vec<String> {
            vec!["v".into(), "r".into()]
        }
        fn inputs(&self) -> Vec<String> {
            vec!["delta_r".into()]
        }
        fn outputs(&self) -> Vec<String> {
            vec!["v".into(), "r".into()]
        }
        fn params(&self) -> Vec<crate::model::ParamSpec> {
            vec![
                crate::model::ParamSpec::free("d", 0.1),
                crate::model::ParamSpec::bounded("f_munk", 0.0, 0.0, 1.0),
            ]
        }
    }

    /// An instability that goes with `f_munk` at zero passes with a note, the steady gains
    /// compared at zero (the unstable fit's `dv/ddelta_r` is -2.5 against the reference's
    /// +10: `det A` changed sign); one that stays (the damping `d` gone negative) is
    /// refused, `f_munk` or not.
    #[test]
    fn the_munk_moments_instability_is_noted_not_refused() {
        let m: DynModel = std::sync::Arc::new(Munkish);
        let se = [0.01; 2];
        let reference = reference(&m, &[0.1, 0.0], &[]);
        assert_eq!(reference.unstable, 0);
        // f_munk 0.5: det = 0.1 - 0.5 < 0, eigenvalues (-1.1 +- sqrt(0.81 + 2)) / 2: +0.288.
        let p = check("remus100", &m, &[0.1, 0.5], &se, &[], Some(&reference));
        assert!(p.passed, "{p:?}");
        assert!((p.unstable[0] - 0.288).abs() < 1e-3, "{:?}", p.unstable);
        assert!(
            p.notes[0].contains("Munk moment (f_munk = 0.5"),
            "{:?}",
            p.notes
        );
        // d = -1.5 with f_munk 0.5: still unstable at f_munk = 0 (eigenvalue +1.5).
        let p = check("remus100", &m, &[-1.5, 0.5], &se, &[], Some(&reference));
        assert!(!p.passed && p.problems[0].contains("unstable"), "{p:?}");
        assert!(p.notes.is_empty());
    }

    /// The lumped steering model (states `v r psi`, input `delta_r`) of the tests.
    fn steering() -> DynModel {
        std::sync::Arc::new(crate::models::CoreModel::new(
            crate::test_models::reference_steering(),
            "steering",
            &["v", "r", "psi"],
            &["delta_r"],
        ))
    }

    /// The steady sway drift's sign is not compared (a nominal fit that misses a current gets
    /// it wrong), the turn's is.
    #[test]
    fn the_sway_drift_may_take_either_sign() {
        let m = steering();
        // A nominal fit of steering data with an unmodelled 0.15 m/s current (seed 1073 of
        // tests/diagnose_extended.rs): its sway equation nearly singular, and the current's
        // fit, the truth's coefficients.
        let nominal = [
            -0.0018165,
            0.886015,
            -0.00036623,
            -0.632741,
            1.045726,
            -0.750544,
        ];
        let truth = [-0.9, -1.1, -0.25, -1.2, 0.25, -1.0];
        let gain = |p: &[f64]| {
            let (a, b) = linear_parts(&m, p, &[0.0; 3], &[0.0]);
            steady_gain(&a, &b).unwrap()
        };
        let (gn, gt) = (gain(&nominal), gain(&truth));
        // dv/ddelta_r: -2.25 against +1.74 (truth: -A^-1 B = (1.739, -1.196)); dr/ddelta_r:
        // -1.18 against -1.196, the same turn.
        assert!((gt[(0, 0)] - 1.739).abs() < 1e-3 && (gt[(1, 0)] + 1.196).abs() < 1e-3);
        assert!((gn[(0, 0)] + 2.25).abs() < 0.05 && gn[(1, 0)] < 0.0, "{gn}");
        let reference = reference(&m, &nominal, &[]);
        assert!(
            !reference.control.is_empty() && reference.control.iter().all(|(_, s, _)| s == "r"),
            "{:?}",
            reference.control
        );
        let p = check("steering", &m, &truth, &[0.01; 6], &[], Some(&reference));
        assert!(p.passed, "{p:?}");
    }

    /// Issue 13's extended model from a local dead-time search: `a22 = +5.9` (unstable yaw)
    /// and `b2 = +0.83` (the rudder reversed) against the nominal's -1.2 and -1.0.
    #[test]
    fn an_unstable_yaw_and_a_reversed_rudder_are_refused() {
        let m = steering();
        let good = [-0.9, -1.1, -0.25, -1.2, 0.25, -1.0];
        let se = [0.01; 6];
        let reference = reference(&m, &good, &[]);
        assert_eq!(reference.unstable, 0);
        let ok = check("steering", &m, &good, &se, &[], Some(&reference));
        assert!(ok.passed, "{ok:?}");
        let unstable = [-0.9, -1.1, -0.25, 5.9, 0.25, -1.0];
        let p = check("steering", &m, &unstable, &se, &[], Some(&reference));
        assert!(!p.passed && p.problems[0].contains("unstable"), "{p:?}");
        // The yaw mode's eigenvalue: trace 5.0, det -5.31 - 0.275: +5.9 and -0.95.
        assert!((p.unstable[0] - 5.9).abs() < 0.1, "{:?}", p.unstable);
        // Issue 13's three-effect record: stable, the steady gains' signs right, and a mode
        // at -226 1/s (trace -225.8, det 138).
        let degenerate = [-229.7, -412.7, 2.525, 3.935, -116.8, 0.571];
        let two_hz = [Experiment::new("2 Hz", (0..20).map(|k| 0.5 * k as f64).collect()).unwrap()];
        let p = check("steering", &m, &degenerate, &se, &two_hz, Some(&reference));
        assert!(
            !p.passed && p.problems.iter().any(|s| s.starts_with("a mode at 22")),
            "{p:?}"
        );
        let reversed = [-0.9, -1.1, -0.25, -1.2, 0.25, 0.83];
        let p = check("steering", &m, &reversed, &se, &[], Some(&reference));
        assert!(
            !p.passed && p.problems.iter().any(|s| s.contains("dr/ddelta_r")),
            "{p:?}"
        );
    }

    #[test]
    fn negative_quadratic_damping_beyond_two_standard_errors_is_implausible() {
        use crate::models::CoreModel;
        use auv_core::models::{Axis, Dof};
        let m: DynModel = std::sync::Arc::new(CoreModel::new(
            Dof {
                axis: Axis::Yaw,
                m: 1.0,
                d1: 1.0,
                d2: 1.0,
                g: 0.0,
            },
            "dof:yaw",
            &["r"],
            &["tau"],
        ));
        // The pool fit of issue 13: d2 = -31.6 +- 7.3.
        let p = check(
            "dof:yaw",
            &m,
            &[10.0, 5.0, -31.6, 0.0],
            &[1.0, 1.0, 7.3, 1.0],
            &[],
            None,
        );
        assert!(
            !p.passed && p.problems[0].starts_with("d2 = -31.60"),
            "{p:?}"
        );
        // Within two standard errors of zero: consistent with no quadratic damping.
        let p = check(
            "dof:yaw",
            &m,
            &[10.0, 5.0, -10.0, 0.0],
            &[1.0, 1.0, 7.3, 1.0],
            &[],
            None,
        );
        assert!(p.passed, "{p:?}");
    }
}
