//! Wrench-commanded vehicles (issue 15 item 5): a vehicle file with `[inputs] kind =
//! "wrench"` takes the controller's body wrench `X Y Z K M N` as its inputs in place of
//! thruster commands.
//!
//! The reference: the same vehicle with its thrusters (`vehicles/matsya2.toml`), whose thrust
//! this test allocates by hand, `tau = sum_j [d_j; r_j x d_j] T_j(n_j)` with
//! `T_j = T_nn |n| n` (forward or reverse coefficient), from the file's numbers and not
//! through auv-core's actuator code. With the thrusters' generalized force fed as the
//! wrench, both vehicles have the same right-hand side and the same trajectory to rounding
//! (1e-12).

use auv_core::integrate::{ConstantInput, Integrator, Rk4, simulate};
use auv_core::system::Dynamics;
use auv_core::vehicle::params::{InputKind, InputsParams, PerAxis, WrenchAxisName};
use auv_core::vehicle::{Current, Vehicle, VehicleParams, idx};
use nalgebra::SVector;

fn file(name: &str) -> VehicleParams {
    let path = format!("{}/vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Matsya 2.0 with all six wrench axes in place of its thrusters, no lag, no limit.
fn wrench_twin(thr: &VehicleParams, lag: Option<f64>) -> VehicleParams {
    let mut w = thr.clone();
    w.thrusters.clear();
    w.inputs = InputsParams {
        kind: InputKind::Wrench,
        axes: None,
        time_constant_s: lag.map(PerAxis::All),
        limit: None,
    };
    w
}

/// The generalized force of the file's thrusters at shaft speeds `n` (rev/s), by hand.
fn allocated_thrust(p: &VehicleParams, n: &[f64]) -> [f64; 6] {
    let mut tau = [0.0; 6];
    for (t, &n) in p.thrusters.iter().zip(n) {
        assert_eq!(t.T_nu_forward, 0.0, "thrust independent of speed");
        let k = if n > 0.0 {
            t.T_nn_forward
        } else {
            t.T_nn_reverse.unwrap_or(t.T_nn_forward)
        };
        let thrust = k * n.abs() * n;
        let norm = t.direction.iter().map(|x| x * x).sum::<f64>().sqrt();
        let d = t.direction.map(|x| x / norm);
        let r = t.position_m;
        let m = [
            r[1] * d[2] - r[2] * d[1],
            r[2] * d[0] - r[0] * d[2],
            r[0] * d[1] - r[1] * d[0],
        ];
        for i in 0..3 {
            tau[i] += d[i] * thrust;
            tau[3 + i] += m[i] * thrust;
        }
    }
    tau
}

/// A small generator (xorshift64*), so the states are reproducible.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (v as f64 / (1u64 << 53) as f64)
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// At 200 random states (attitudes to 0.6 rad, velocities and rates of a pool vehicle, shaft
/// speeds over their whole range, with and without a current), the rigid-body rates of the
/// wrench vehicle fed the allocated thrust equal the thruster vehicle's to 1e-12.
#[test]
fn right_hand_side_equals_the_thruster_vehicle() {
    let thr_file = file("matsya2");
    let thr = Vehicle::new(&thr_file).unwrap();
    let wr = Vehicle::new(&wrench_twin(&thr_file, None)).unwrap();
    assert!(wr.is_wrench_commanded() && !thr.is_wrench_commanded());
    assert_eq!(wr.input_names(), ["X", "Y", "Z", "K", "M", "N"]);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for k in 0..200 {
        let current = if k % 2 == 0 {
            Current::NONE
        } else {
            Current::horizontal(rng.uniform(0.0, 0.5), rng.uniform(-3.0, 3.0))
        };
        let (thr, wr) = (
            thr.clone().with_current(current),
            wr.clone().with_current(current),
        );
        let mut x = SVector::<f64, 20>::zeros();
        for i in 0..3 {
            x[i] = rng.uniform(-5.0, 5.0);
            x[idx::PHI + i] = rng.uniform(-0.6, 0.6);
            x[idx::U + i] = rng.uniform(-0.6, 0.6);
            x[idx::P + i] = rng.uniform(-0.5, 0.5);
        }
        let mut xw = x;
        let n: Vec<f64> = (0..6).map(|_| rng.uniform(-50.0, 50.0)).collect();
        for (j, v) in n.iter().enumerate() {
            x[idx::ACT + j] = *v;
        }
        let cmd =
            SVector::<f64, 8>::from_fn(|j, _| if j < 6 { rng.uniform(-50.0, 50.0) } else { 0.0 });
        let tau = allocated_thrust(&thr_file, &n);
        let mut u = SVector::<f64, 8>::zeros();
        u.as_mut_slice()[..6].copy_from_slice(&tau);
        // The wrench axes have no lag: their states are unused (left at an arbitrary value).
        for j in 0..6 {
            xw[idx::ACT + j] = 7.0;
        }
        let a = thr.f(&x, &cmd);
        let b = wr.f(&xw, &u);
        for i in 0..12 {
            assert!(
                close(a[i], b[i], 1e-12),
                "state {k}, rate {i}: {} vs {}",
                a[i],
                b[i]
            );
        }
        for j in 0..6 {
            assert_eq!(b[idx::ACT + j], 0.0, "unused wrench state moves");
        }
    }
}

/// 15 s of an open-loop manoeuvre (after `scenarios/matsya_surge_depth.toml`: surge, heave
/// and sway thrusters with differential pairs, so the vehicle turns, side-slips, sinks and
/// pitches through the Munk moment), each thruster running at its constant command from the
/// start: the wrench
/// vehicle fed the allocated thrust follows the same trajectory, to 1e-12 at every 0.05 s
/// sample, with and without a lag on its axes (a lagged axis at rest at its command).
#[test]
fn trajectory_equals_the_thruster_vehicle() {
    let thr_file = file("matsya2");
    let thr = Vehicle::new(&thr_file).unwrap();
    let n = [35.0, 30.0, 50.0, 40.0, -20.0, -25.0];
    let tau = allocated_thrust(&thr_file, &n);
    let run = |sys: &Vehicle, x0: SVector<f64, 20>, u: SVector<f64, 8>| {
        let times: Vec<f64> = (0..=300).map(|k| k as f64 * 0.05).collect();
        let mut integ = Rk4::rk4(0.0125, &x0);
        let mut x = x0;
        let mut out = Vec::new();
        simulate(
            sys,
            &mut integ,
            0.0,
            &mut x,
            &mut ConstantInput(u),
            &times,
            |_, _, x, _| out.push(*x),
        )
        .unwrap();
        assert_eq!(integ.stats().steps_accepted, 1200);
        out
    };
    let mut x0 = SVector::<f64, 20>::zeros();
    let mut cmd = SVector::<f64, 8>::zeros();
    for j in 0..6 {
        x0[idx::ACT + j] = n[j];
        cmd[j] = n[j];
    }
    let want = run(&thr, x0, cmd);
    let mut u = SVector::<f64, 8>::zeros();
    u.as_mut_slice()[..6].copy_from_slice(&tau);
    for lag in [None, Some(0.05)] {
        let wr = Vehicle::new(&wrench_twin(&thr_file, lag)).unwrap();
        let mut xw = SVector::<f64, 20>::zeros();
        if lag.is_some() {
            xw.as_mut_slice()[idx::ACT..idx::ACT + 6].copy_from_slice(&tau);
        }
        let got = run(&wr, xw, u);
        for (k, (a, b)) in want.iter().zip(&got).enumerate() {
            for i in 0..12 {
                assert!(
                    close(a[i], b[i], 1e-12),
                    "lag {lag:?}, sample {k}, state {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
        }
        // The manoeuvre moves every degree of freedom the thrusters reach.
        let last = want.last().unwrap();
        // (At 15 s: u 0.19 m/s, v -0.26 m/s, 2.8 m deep, turning at 1.2 rad/s.)
        assert!(
            last[idx::U] > 0.1
                && last[idx::V].abs() > 0.1
                && last[idx::Z] > 0.5
                && last[idx::R].abs() > 0.5,
            "{:?}",
            &last.as_slice()[..12]
        );
    }
}

/// A lagged axis is a first-order lag to its command, saturated at its limit: from rest, a
/// 10 N surge command reaches `10 (1 - exp(-t / 0.2))`, and a 30 N heave command against a
/// 16 N limit reaches `16 (1 - exp(-t / 0.2))` (RK4 at 1 ms: error below 1e-10).
#[test]
fn lag_and_saturation_of_a_wrench_axis() {
    let mut f = wrench_twin(&file("matsya2"), Some(0.2));
    f.inputs.axes = Some(vec![WrenchAxisName::X, WrenchAxisName::Z]);
    f.inputs.limit = Some(PerAxis::Axes([None, None, Some(16.0), None, None, None]));
    let v = Vehicle::new(&f).unwrap();
    assert_eq!(v.input_names(), ["X", "Z"]);
    let mut u = SVector::<f64, 8>::zeros();
    u[0] = 10.0;
    u[1] = 30.0;
    let x0 = SVector::<f64, 20>::zeros();
    let times: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    let mut integ = Rk4::rk4(1e-3, &x0);
    let mut x = x0;
    simulate(
        &v,
        &mut integ,
        0.0,
        &mut x,
        &mut ConstantInput(u),
        &times,
        |_, t, x, _| {
            let lag = 1.0 - (-t / 0.2).exp();
            assert!((x[idx::ACT] - 10.0 * lag).abs() < 1e-10, "X at {t}");
            assert!((x[idx::ACT + 1] - 16.0 * lag).abs() < 1e-10, "Z at {t}");
        },
    )
    .unwrap();
    // The acting force drives the vehicle: after 1 s it moves ahead and down.
    assert!(x[idx::U] > 0.1 && x[idx::W] > 0.1);
}

/// The vehicle file's `[inputs]`: parsed, checked with errors that name the field, and
/// written back unchanged (`auv ident -o` writes the file).
#[test]
fn inputs_table_parses_checks_and_round_trips() {
    let shipped = file("matsya2_wrench");
    assert_eq!(shipped.input_names(), ["X", "Y", "Z", "M", "N"]);
    let v = Vehicle::new(&shipped).unwrap();
    assert_eq!(v.input_names(), ["X", "Y", "Z", "M", "N"]);
    let text = toml::to_string(&shipped).unwrap();
    let back: VehicleParams = toml::from_str(&text).unwrap();
    assert_eq!(back, shipped);

    let base = std::fs::read_to_string(format!(
        "{}/vehicles/matsya2.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let without_thrusters = base.split("[[thrusters]]").next().unwrap().to_string();
    let build = |extra: &str, keep_thrusters: bool| -> Result<Vehicle, String> {
        let head = if keep_thrusters {
            &base
        } else {
            &without_thrusters
        };
        let p: VehicleParams =
            toml::from_str(&format!("{head}\n{extra}")).map_err(|e| e.message().to_string())?;
        Vehicle::new(&p).map_err(|e| e.to_string())
    };
    let err = |extra: &str, keep: bool| build(extra, keep).err().unwrap();
    assert!(build("[inputs]\nkind = \"wrench\"\n", false).is_ok());
    assert!(build("[inputs]\nkind = \"actuators\"\n", true).is_ok());
    assert!(
        err("[inputs]\nkind = \"wrench\"\n", true)
            .starts_with("inputs.kind: a wrench-commanded vehicle")
    );
    assert_eq!(
        err(
            "[inputs]\nkind = \"wrench\"\naxes = [\"X\", \"N\", \"X\"]\n",
            false
        ),
        "inputs.axes: lists an axis twice"
    );
    assert_eq!(
        err(
            "[inputs]\nkind = \"wrench\"\naxes = [\"X\"]\ntime_constant_s = { N = 0.1 }\n",
            false
        ),
        "inputs.time_constant_s.N: sets an axis that inputs.axes does not list"
    );
    assert_eq!(
        err(
            "[inputs]\nkind = \"wrench\"\ntime_constant_s = -0.1\n",
            false
        ),
        "inputs.time_constant_s.X = -0.1 is invalid: expected > 0"
    );
    assert_eq!(
        err("[inputs]\nkind = \"wrench\"\nlimit = { Z = 0.0 }\n", false),
        "inputs.limit.Z = 0 is invalid: expected > 0"
    );
    assert!(
        err("[inputs]\ntime_constant_s = 0.1\n", true)
            .starts_with("inputs.time_constant_s: is a setting of a wrench-commanded vehicle")
    );
    assert!(
        err("[inputs]\nkind = \"wrench\"\nlimit = { Q = 1.0 }\n", false)
            .contains("unknown field `Q`")
    );
    assert!(err("[inputs]\nkind = \"torque\"\n", false).contains("unknown variant `torque`"));
    assert!(
        err("[inputs]\nkind = \"wrench\"\naxes = [\"R\"]\n", false).contains("unknown variant `R`")
    );
}
