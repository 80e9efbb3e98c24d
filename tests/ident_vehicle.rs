//! Identification of a chosen subset of the REMUS 100 parameters with exact sensitivities:
//! the parameter-override right-hand side (`auv_core::vehicle::param`) against the vehicle's
//! own `Dynamics::f` and finite differences, and output-error fits of damping and of the
//! ocean current through `auv_ident::vehicle_model::VehicleModel`.
//!
//! REMUS 100 (Fossen's model) has no quadratic damping table: its sway/yaw quadratic drag is
//! the cross-flow strip integral, whose scale is `damping.crossflow.cd_2d`, and its linear
//! damping comes from time constants (`N_r = -M_66 / T_yaw`). The damping fit therefore
//! perturbs `N_r` and `cd_2d` (the brief's `Y_vv` is zero in this file, so `1.3 x Y_vv` would
//! not move the truth).

use crate::vehicle_gen;

use auv_core::Dual;
use auv_core::system::Dynamics;
use auv_core::vehicle::param::{ParamVehicle, VehicleParam};
use auv_core::vehicle::{Current, Vehicle};
use auv_ident::data::Experiment;
use auv_ident::model::OeModel;
use auv_ident::oe::{self, OeParams};
use auv_ident::sim;
use auv_ident::test_models::{SplitMix64, jittered_times};
use auv_ident::validate::validate;
use auv_ident::vehicle_model::VehicleModel;
use nalgebra::SVector;
use vehicle_gen::{remus_file, remus_record};

/// The current by components (they replace speed and direction, so a separate set).
const CARTESIAN_PATHS: [&str; 4] = [
    "current.north_mps",
    "current.east_mps",
    "current.down_mps",
    "damping.linear.N_r",
];

const ALL_PATHS: [&str; 21] = [
    "damping.linear.X_u",
    "damping.linear.Y_v",
    "damping.linear.Z_w",
    "damping.linear.K_p",
    "damping.linear.M_q",
    "damping.linear.N_r",
    "damping.linear.Y_r",
    "damping.quadratic.X_uu",
    "damping.quadratic.Y_vv",
    "damping.quadratic.N_rr",
    "damping.crossflow.cd_2d",
    "current.speed_mps",
    "current.direction_rad",
    "current.down_mps",
    "weight_n",
    "buoyancy_n",
    "thrusters.n.T_nn_forward",
    "fins.delta_r.CL_delta",
    "fins.delta_r.CD_delta2",
    "fins.1.CL_delta",
    "thrusters.0.T_nn_reverse",
];

/// A few generic states: sideslip, angle of attack, rates, roll/pitch, deflected fins.
fn states() -> Vec<(SVector<f64, 20>, SVector<f64, 8>)> {
    let mut rng = SplitMix64::new(7);
    (0..6)
        .map(|k| {
            let mut x = Vehicle::state_euler(
                [
                    0.0,
                    0.0,
                    5.0,
                    rng.range(-0.2, 0.2),
                    rng.range(-0.3, 0.3),
                    rng.range(-3.0, 3.0),
                ],
                [
                    rng.range(0.8, 2.0),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.3, 0.3),
                ],
            );
            // One state with the propeller reversing (its T_nn_reverse acts).
            x[12] = if k == 0 { -8.0 } else { rng.range(5.0, 24.0) };
            x[13] = rng.range(-0.2, 0.2);
            x[14] = rng.range(-0.2, 0.2);
            let mut u = SVector::<f64, 8>::zeros();
            u[0] = rng.range(5.0, 24.0);
            u[1] = rng.range(-0.3, 0.3);
            u[2] = rng.range(-0.3, 0.3);
            (x, u)
        })
        .collect()
}

fn norm(v: &SVector<f64, 20>) -> f64 {
    v.iter().fold(0.0_f64, |a, b| a.max(b.abs()))
}

/// With every parameter at the vehicle's value the override path reproduces `Dynamics::f`:
/// bit for bit without current (the same code runs, all corrections are exact zeros), to
/// 1e-12 relative with a current (the still-water model at `nu_r` sums the same terms in a
/// different order). Each dual derivative matches a central difference to 1e-6 relative
/// (steps 1e-3 max(|p|, 1) for the parameters that enter linearly, where the difference is
/// exact up to rounding; 1e-5 for the current, truncation and rounding both ~1e-10).
#[test]
fn overrides_match_dynamics_and_finite_differences() {
    let file = remus_file();
    let sets: [&[&str]; 2] = [&ALL_PATHS, &CARTESIAN_PATHS];
    for (paths, current) in sets
        .iter()
        .flat_map(|s| [(*s, Current::NONE), (*s, Current::horizontal(0.3, 0.8))])
    {
        let veh = Vehicle::new(&file).unwrap().with_current(current);
        let params: Vec<VehicleParam> = paths
            .iter()
            .map(|p| VehicleParam::parse(p, &veh).unwrap())
            .collect();
        let pv = ParamVehicle::new(veh.clone());
        let p0: Vec<f64> = params.iter().map(|p| pv.nominal(*p).unwrap()).collect();
        let mut acts = vec![0.0_f64; params.len()];
        for (x, u) in states() {
            let f0 = veh.f(&x, &u);
            let f1 = pv.f_with(&x, &u, &params, &p0);
            let scale = norm(&f0);
            if current == Current::NONE {
                assert_eq!(f0, f1, "bit for bit without current");
            } else {
                assert!(norm(&(f1 - f0)) <= 1e-12 * scale, "{}", norm(&(f1 - f0)));
            }
            let xd = x.map(Dual::cst);
            let ud = u.map(Dual::cst);
            for j in 0..params.len() {
                let pd: Vec<Dual> = p0
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| if k == j { Dual::var(v) } else { Dual::cst(v) })
                    .collect();
                let fd = pv.f_with(&xd, &ud, &params, &pd).map(|d| d.eps);
                let nonlinear = matches!(
                    params[j],
                    VehicleParam::CurrentSpeed
                        | VehicleParam::CurrentDirection
                        | VehicleParam::CurrentDown
                        | VehicleParam::CurrentNorth
                        | VehicleParam::CurrentEast
                );
                let h = if nonlinear {
                    1e-5
                } else {
                    1e-3 * p0[j].abs().max(1.0)
                };
                let (mut pp, mut pm) = (p0.clone(), p0.clone());
                pp[j] += h;
                pm[j] -= h;
                let num =
                    (pv.f_with(&x, &u, &params, &pp) - pv.f_with(&x, &u, &params, &pm)) / (2.0 * h);
                let err = norm(&(fd - num));
                let tol = 1e-6 * norm(&num).max(1e-6 * scale);
                assert!(
                    err <= tol,
                    "{}: dual {fd:?} fd {num:?} err {err:e}",
                    paths[j]
                );
                acts[j] = acts[j].max(norm(&fd));
            }
        }
        // The parameters act: every derivative is nonzero in some state (but the direction
        // of a zero current has no effect).
        for (j, a) in acts.iter().enumerate() {
            if !(current == Current::NONE && params[j] == VehicleParam::CurrentDirection) {
                assert!(*a > 0.0, "{} has no effect", paths[j]);
            }
        }
    }
}

/// The metacentric height moves the centre of gravity: `f_with` at `BG = b` equals the
/// vehicle rebuilt from its file with `z_g = z_b + b` (its `M_RB`, Coriolis terms and
/// restoring moment), to 1e-12 relative (the correction is solved in another order than the
/// rebuilt vehicle's `M^-1`), with and without a current. The file's linear damping is
/// written out as derivatives first, since REMUS's time constants set the roll and pitch
/// damping from BG (the parameter keeps the damping). The dual derivative matches a central
/// difference (step 1e-5 m; `BG` enters `M` nonlinearly) to 1e-6 relative, and at the
/// file's value the override is the vehicle's own `f` (bit for bit without current).
#[test]
fn the_metacentric_height_moves_the_centre_of_gravity_in_the_mass_matrix() {
    let mut file = remus_file();
    let d = Vehicle::new(&file).unwrap().damping().linear().to_owned();
    file.damping.time_constants = None;
    file.damping.linear = Some(auv_core::vehicle::params::LinearDamping {
        X_u: -d[0][0],
        Y_v: -d[1][1],
        Z_w: -d[2][2],
        K_p: -d[3][3],
        M_q: -d[4][4],
        N_r: -d[5][5],
        Y_r: -d[1][5],
        N_v: -d[5][1],
        Z_q: -d[2][4],
        M_w: -d[4][2],
    });
    for current in [Current::NONE, Current::horizontal(0.3, 0.8)] {
        let veh = Vehicle::new(&file).unwrap().with_current(current);
        let bg = VehicleParam::parse("BG_m", &veh).unwrap();
        let pv = ParamVehicle::new(veh.clone());
        let b0 = pv.nominal(bg).unwrap();
        assert!((b0 - 0.02).abs() < 1e-15, "{b0}");
        for (x, u) in states() {
            let (f0, f1) = (veh.f(&x, &u), pv.f_with(&x, &u, &[bg], &[b0]));
            if current == Current::NONE {
                assert_eq!(f0, f1, "bit for bit without current");
            } else {
                assert!(norm(&(f1 - f0)) <= 1e-12 * norm(&f0));
            }
            for b in [0.005, 0.03, 0.06] {
                let mut moved = file.clone();
                moved.r_g_m[2] = file.r_b_m[2] + b;
                let truth = Vehicle::new(&moved).unwrap().with_current(current);
                let f0 = truth.f(&x, &u);
                let f1 = pv.f_with(&x, &u, &[bg], &[b]);
                let err = norm(&(f1 - f0));
                assert!(err <= 1e-12 * norm(&f0), "BG {b}: error {err:e}");
                let h = 1e-5;
                let fd = pv
                    .f_with(&x.map(Dual::cst), &u.map(Dual::cst), &[bg], &[Dual::var(b)])
                    .map(|d| d.eps);
                let num = (pv.f_with(&x, &u, &[bg], &[b + h]) - pv.f_with(&x, &u, &[bg], &[b - h]))
                    / (2.0 * h);
                let e = norm(&(fd - num));
                assert!(e <= 1e-6 * norm(&num), "BG {b}: dual {fd:?} fd {num:?}");
            }
        }
    }
}

/// The Munk moments: `added_mass.munk_fraction` is 0 on REMUS (whose file drops them), and
/// `f_with` at fraction `f` equals the file's vehicle plus `f` times the difference between
/// the vehicle that keeps them (`drop_munk_moments = false`) and the one that drops them, to
/// 1e-12 relative (the force is linear in `f`; at `f = 1` it is the keeping vehicle), with
/// and without a current. The dual derivative is that difference too (1e-9 relative).
#[test]
fn the_munk_fraction_puts_back_the_dropped_added_mass_terms() {
    let file = remus_file();
    let mut keep = file.clone();
    keep.added_mass.drop_munk_moments = false;
    for current in [Current::NONE, Current::horizontal(0.3, 0.8)] {
        let veh = Vehicle::new(&file).unwrap().with_current(current);
        let kept = Vehicle::new(&keep).unwrap().with_current(current);
        let munk = VehicleParam::parse("added_mass.munk_fraction", &veh).unwrap();
        let pv = ParamVehicle::new(veh.clone());
        assert_eq!(pv.nominal(munk), Some(0.0));
        assert_eq!(ParamVehicle::new(kept.clone()).nominal(munk), Some(1.0));
        for (x, u) in states() {
            let (f0, f1) = (veh.f(&x, &u), kept.f(&x, &u));
            assert!(norm(&(f1 - f0)) > 1e-3 * norm(&f0), "the Munk terms act");
            for f in [0.0, 0.05, 0.5, 1.0] {
                let want = f0 + (f1 - f0) * f;
                let got = pv.f_with(&x, &u, &[munk], &[f]);
                let err = norm(&(got - want));
                assert!(err <= 1e-12 * norm(&want), "f {f}: error {err:e}");
                let d = pv
                    .f_with(
                        &x.map(Dual::cst),
                        &u.map(Dual::cst),
                        &[munk],
                        &[Dual::var(f)],
                    )
                    .map(|d| d.eps);
                let e = norm(&(d - (f1 - f0)));
                assert!(e <= 1e-9 * norm(&(f1 - f0)), "f {f}: dual error {e:e}");
            }
        }
    }
}

/// Zig-zag-like rudder program: +-10 deg switched every 6-9 s (seeded), propeller constant.
fn zigzag(t: &[f64], rng: &mut SplitMix64) -> Vec<f64> {
    let amp = 10f64.to_radians();
    let mut sign = 1.0;
    let mut next = rng.range(6.0, 9.0);
    t.iter()
        .map(|&tk| {
            if tk >= next {
                sign = -sign;
                next = tk + rng.range(6.0, 9.0);
            }
            sign * amp
        })
        .collect()
}

fn trial(truth: &Vehicle, seed: u64, secs: f64) -> Experiment {
    let mut rng = SplitMix64::new(seed);
    let n = (secs * 10.0) as usize;
    let t = jittered_times(n, 0.1, 0.3, &mut rng);
    let rudder = zigzag(&t, &mut rng);
    let mut x0 = Vehicle::state_euler(
        [0.0, 0.0, 10.0, 0.0, 0.0, 0.3],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    x0[12] = 20.0;
    remus_record("zigzag", truth, &t, rudder, x0, &mut rng)
}

fn mean_fit(model: &VehicleModel, e: &Experiment, p: &[f64]) -> f64 {
    let v = validate(
        model,
        std::slice::from_ref(e),
        p,
        None,
        &sim::default_step_control(),
    )
    .unwrap();
    let keep = ["v", "r", "psi"];
    let f: Vec<f64> = v
        .channels
        .iter()
        .filter(|c| keep.contains(&c.channel.as_str()))
        .map(|c| c.fit_percent)
        .collect();
    f.iter().sum::<f64>() / f.len() as f64
}

/// N_r and cd_2d 1.3 x the file's: the fit from the file's values puts the truth inside the
/// 95% intervals (1.96 standard errors), the intervals are narrow (< 5% of the value), and
/// the held-out fit of `v r psi` gains over 5 points to above 90%.
#[test]
fn fits_damping_of_remus_from_a_zigzag() {
    let file = remus_file();
    let paths = ["damping.linear.N_r", "damping.crossflow.cd_2d"];
    let nominal = VehicleModel::from_params(&file, &paths).unwrap();
    let p_file = oe::default_start(&nominal);
    let truth_p: Vec<f64> = p_file.iter().map(|v| 1.3 * v).collect();
    let truth = {
        let pv = nominal.vehicle();
        let mut f = file.clone();
        // N_r comes from T_yaw = M_66 / D_66: 1.3 x N_r is T_yaw / 1.3.
        let t_yaw = f.param("damping.time_constants.T_yaw").unwrap();
        f.set_param("damping.time_constants.T_yaw", t_yaw / 1.3)
            .unwrap();
        f.set_param("damping.crossflow.cd_2d", truth_p[1]).unwrap();
        let v = Vehicle::new(&f).unwrap();
        let check = ParamVehicle::new(v.clone());
        let n_r = check.nominal(VehicleParam::Linear(5, 5)).unwrap();
        assert!((n_r - truth_p[0]).abs() < 1e-12 * n_r.abs());
        assert!(pv.nominal(VehicleParam::Linear(5, 5)).unwrap() < 0.0);
        v
    };
    let train = trial(&truth, 11, 60.0);
    let held = trial(&truth, 12, 40.0);
    let t0 = std::time::Instant::now();
    let rep = oe::fit(
        &nominal,
        std::slice::from_ref(&train),
        &p_file,
        OeParams::default(),
    )
    .unwrap();
    let secs = t0.elapsed().as_secs_f64();
    for (k, name) in paths.iter().enumerate() {
        let (p, se) = (rep.params[k], rep.std_errors[k]);
        eprintln!(
            "{name}: file {:.5} truth {:.5} fit {p:.5} +- {se:.5}",
            p_file[k], truth_p[k]
        );
        assert!((p - truth_p[k]).abs() < 1.96 * se, "{name}: {p} +- {se}");
        // Informative data: the interval is far narrower than the 30% perturbation.
        assert!(se < 0.05 * truth_p[k].abs(), "{name}: se {se}");
    }
    let (before, after) = (
        mean_fit(&nominal, &held, &p_file),
        mean_fit(&nominal, &held, &rep.params),
    );
    eprintln!(
        "fit {secs:.2} s, {} iterations; held-out v r psi fit {before:.1}% -> {after:.1}%",
        rep.iterations.len()
    );
    assert!(after > before + 5.0 && after > 90.0, "{before} -> {after}");
    assert_eq!(nominal.params().len(), 2);
}

/// A 0.3 m/s current towards 45 deg, fitted from no current. At zero speed the direction has
/// no effect (its sensitivity is exactly zero and output error rightly refuses it as not
/// identifiable), so the fit runs in two stages: the NED components `current.north_mps`,
/// `current.east_mps` from zero, then `current.speed_mps`, `current.direction_rad` from
/// their polar form. Recovered: speed within 0.01 m/s, direction within 2 deg, both within
/// the 95% intervals (1.96 standard errors).
#[test]
fn fits_the_ocean_current_from_zero() {
    let file = remus_file();
    let (speed, beta) = (0.3, 45f64.to_radians());
    let truth = Vehicle::new(&file)
        .unwrap()
        .with_current(Current::horizontal(speed, beta));
    let train = trial(&truth, 21, 60.0);
    let polar =
        VehicleModel::from_params(&file, &["current.speed_mps", "current.direction_rad"]).unwrap();
    let start = oe::default_start(&polar);
    assert_eq!(start, vec![0.0, 0.0]);
    let err = oe::fit(
        &polar,
        std::slice::from_ref(&train),
        &start,
        OeParams::default(),
    );
    assert!(err.is_err(), "direction at zero speed is not identifiable");
    let ned = VehicleModel::from_params(&file, &["current.north_mps", "current.east_mps"]).unwrap();
    let t0 = std::time::Instant::now();
    let r1 = oe::fit(
        &ned,
        std::slice::from_ref(&train),
        &[0.0, 0.0],
        OeParams::default(),
    )
    .unwrap();
    let (n, e) = (r1.params[0], r1.params[1]);
    let rep = oe::fit(
        &polar,
        std::slice::from_ref(&train),
        &[n.hypot(e), e.atan2(n)],
        OeParams::default(),
    )
    .unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let (s, b) = (rep.params[0], rep.params[1]);
    let (ss, sb) = (rep.std_errors[0], rep.std_errors[1]);
    eprintln!(
        "north/east {n:.4} {e:.4} ({} it); current {s:.4} +- {ss:.4} m/s towards {:.2} +- {:.2} deg ({} it), {secs:.2} s",
        r1.iterations.len(),
        b.to_degrees(),
        sb.to_degrees(),
        rep.iterations.len()
    );
    assert!((s - speed).abs() < 0.01, "speed {s}");
    assert!((b - beta).abs() < 2f64.to_radians(), "direction {b}");
    assert!((s - speed).abs() < 1.96 * ss, "speed {s} +- {ss}");
    assert!((b - beta).abs() < 1.96 * sb, "direction {b} +- {sb}");
}

/// A free rudder time constant far shorter than the steps that the state's error control
/// takes on a steady run: REMUS at 1200 rpm with one rudder step at 10 s, then 290 s of a
/// steady turn, sampled at 2 Hz, `fins.delta_r.time_constant_s` free at 0.013 s. The step
/// limit of `OeModel::max_step` (3 T) keeps the sensitivities finite and equal to central
/// differences of the simulated outputs (to 1e-3 of their largest value: the difference
/// quotient of two simulations at rtol 1e-6). Without it Dormand-Prince's steps grow beyond
/// its stability limit (h > 3.3 T) once the fin rests at its command: here the yaw rate's
/// sensitivity is then off by 1.2 % of the largest at 12.5 s, and after the longer steady
/// stretches of the REMUS BG diagnosis (round 3) the sensitivities went to infinity.
#[test]
fn sensitivities_of_a_fast_free_fin_lag_stay_finite_on_a_steady_run() {
    use auv_ident::sim::Direction;
    let file = remus_file();
    let truth = Vehicle::new(&file).unwrap();
    let mut rng = SplitMix64::new(7);
    let t: Vec<f64> = (0..600).map(|k| k as f64 * 0.5).collect();
    let rudder: Vec<f64> = t
        .iter()
        .map(|&tk| if tk < 10.0 { 0.0 } else { 0.1 })
        .collect();
    let mut x0 = Vehicle::state_euler(
        [0.0, 0.0, 10.0, 0.0, 0.0, 0.0],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    x0[12] = 20.0;
    let e = remus_record("steady", &truth, &t, rudder, x0, &mut rng);
    let model = VehicleModel::from_params(&file, &["fins.delta_r.time_constant_s"]).unwrap();
    let p = [0.013];
    assert!((model.max_step(&p) - 0.039).abs() < 1e-12);
    let control = sim::default_step_control();
    let x0m = sim::initial_state(&model, &e, &p);
    let s = sim::simulate(&model, &e, &p, &x0m, &[Direction::Param(0)], &control).unwrap();
    let h = 1e-4 * p[0];
    let plus = sim::simulate(&model, &e, &[p[0] + h], &x0m, &[], &control).unwrap();
    let minus = sim::simulate(&model, &e, &[p[0] - h], &x0m, &[], &control).unwrap();
    let ny = model.outputs().len();
    let mut largest = 0f64;
    for k in 0..t.len() {
        for c in 0..ny {
            let d = s.sensitivity(k, c, 0);
            assert!(d.is_finite(), "sample {k} channel {c}: {d}");
            largest = largest.max(d.abs());
        }
    }
    assert!(largest > 0.0);
    for k in 0..t.len() {
        for c in 0..ny {
            let fd = (plus.output(c)[k] - minus.output(c)[k]) / (2.0 * h);
            let d = s.sensitivity(k, c, 0);
            assert!(
                (d - fd).abs() <= 1e-3 * largest,
                "sample {k} channel {c}: {d} vs {fd} (largest {largest})"
            );
        }
    }
}
