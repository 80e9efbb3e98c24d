//! Sweep members in lanes against the same members run alone, bit for bit: every shipped
//! scenario with a `[sweep]` section, and sweeps made to exercise what lanes must choose lane
//! by lane (PID ticks, zig-zag reversals, fin saturation and rate limits reached at different
//! times, thrusters, members that diverge).

use super::*;
use crate::scenario::spec::{ScenarioSpec, SweepSpec};
use crate::scenario::{RunOutcome, SweepPlan};
use crate::vehicle::VehicleParams;
use std::string::String;
use std::vec::Vec;

fn root(rel: &str) -> String {
    std::format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn scenario_file(name: &str) -> ScenarioSpec {
    let text = std::fs::read_to_string(root(&std::format!("scenarios/{name}.toml"))).unwrap();
    toml::from_str(&text).expect("scenario parses")
}

fn vehicle_of(spec: &ScenarioSpec) -> VehicleParams {
    let text = std::fs::read_to_string(root(&std::format!("vehicles/{}.toml", spec.vehicle)))
        .expect("a shipped vehicle");
    toml::from_str(&text).expect("vehicle parses")
}

/// `spec` with its `[sweep]` section replaced by `sweep` (TOML of the section's body).
fn with_sweep(mut spec: ScenarioSpec, sweep: &str) -> ScenarioSpec {
    spec.sweep = Some(toml::from_str::<SweepSpec>(sweep).expect("sweep parses"));
    spec
}

fn same(a: &RunOutcome, b: &RunOutcome) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    a.run == b.run
        && bits(&a.draws) == bits(&b.draws)
        && bits(&a.metrics) == bits(&b.metrics)
        && a.failure == b.failure
        && a.stopped == b.stopped
}

/// Runs 0..`n` alone and in groups of 1, 2, 4 and 8 lanes (and as `run_group` chooses):
/// every outcome bit for bit the same. Returns the lone runs.
fn check_plan(plan: &SweepPlan, n: u64) -> Vec<RunOutcome> {
    let seed = 7;
    let runs: Vec<u64> = (0..n).collect();
    let want: Vec<RunOutcome> = runs.iter().map(|&r| plan.run(seed, r, |_| true)).collect();
    let never = || false;
    let widths: [(usize, Vec<RunOutcome>); 5] = [
        (1, plan.run_group_in::<1>(seed, &runs, &never)),
        (2, plan.run_group_in::<2>(seed, &runs, &never)),
        (4, plan.run_group_in::<4>(seed, &runs, &never)),
        (8, plan.run_group_in::<8>(seed, &runs, &never)),
        (0, plan.run_group(seed, &runs, &never)),
    ];
    for (w, got) in &widths {
        assert_eq!(got.len(), want.len());
        for (g, e) in got.iter().zip(&want) {
            assert!(
                same(g, e),
                "width {w}, run {}: {g:?}\n  alone: {e:?}",
                e.run
            );
        }
    }
    want
}

/// True when the members `0..L` of `plan` run together to the end (not apart).
fn together<const L: usize>(plan: &SweepPlan) -> bool {
    let mut scenarios: Vec<_> = (0..L as u64)
        .map(|r| plan.scenario(&plan.draws(7, r)).unwrap())
        .collect();
    let mut states: Vec<Vec<_>> = (0..L)
        .map(|_| {
            plan.metrics
                .iter()
                .map(|(_, m)| MetricState::new(m))
                .collect()
        })
        .collect();
    run_together::<L>(&mut scenarios, &mut states, &|| false) == Together::Done
}

fn plan_of(spec: &ScenarioSpec) -> SweepPlan {
    SweepPlan::new(spec, &vehicle_of(spec), None).expect("sweep plan")
}

#[test]
fn shipped_sweeps_give_the_same_bits_in_lanes() {
    let dir = root("scenarios");
    let mut swept = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains("[sweep]") {
            continue;
        }
        let spec: ScenarioSpec = toml::from_str(&text).unwrap();
        let plan = plan_of(&spec);
        let out = check_plan(&plan, 9);
        assert!(
            out.iter().all(|o| o.failure.is_none()),
            "{path:?}: a run failed"
        );
        swept += 1;
    }
    assert!(swept >= 2, "the shipped sweeps were found ({swept})");
    // The REMUS sweep (current, cross-flow drag, heading dispersed) runs in lanes; the Matsya
    // 2.0 sweep disperses vehicle parameters lanes do not vary, and runs alone.
    let remus = plan_of(&scenario_file("remus100_turn_current"));
    assert_eq!(remus.lanes_blocked(), None);
    assert!(together::<4>(&remus));
    let matsya = plan_of(&scenario_file("matsya2_depth_heading"));
    let why = matsya.lanes_blocked().expect("blocked");
    assert!(why.contains("vehicle.damping.quadratic.Z_ww"), "{why}");
}

#[test]
fn pid_ticks_and_thrusters_in_lanes() {
    // Matsya 2.0's depth and heading PID on four thrusters, the gains and start dispersed:
    // the loops' outputs hit their limits at different ticks in different lanes.
    let spec = with_sweep(
        scenario_file("matsya2_depth_heading"),
        r#"
        [[disperse]]
        path = "control.heading.kp"
        dist = "uniform"
        low = 2.0
        high = 30.0
        [[disperse]]
        path = "control.depth.kd"
        dist = "normal"
        std = 0.3
        relative = true
        [[disperse]]
        path = "initial.psi_deg"
        dist = "normal"
        std = 30.0
        [[metric]]
        name = "psi_final"
        channel = "psi"
        kind = "final"
        [[metric]]
        name = "z_max"
        channel = "z"
        kind = "max"
        [[metric]]
        name = "n_max"
        channel = "r"
        kind = "max_abs"
        "#,
    );
    let plan = plan_of(&spec);
    assert_eq!(plan.lanes_blocked(), None);
    assert!(together::<4>(&plan));
    check_plan(&plan, 9);
}

#[test]
fn zigzag_reversals_and_fin_limits_in_lanes() {
    // REMUS 100 zig-zags in a current with amplitudes beyond the rudder's limit: reversals at
    // different ticks, saturation and rate limits in some lanes only.
    let spec = with_sweep(
        scenario_file("remus100_zigzag"),
        r#"
        [[disperse]]
        path = "inputs.delta_r_deg.zigzag.amplitude"
        dist = "uniform"
        low = 5.0
        high = 40.0
        [[disperse]]
        path = "current.speed_mps"
        dist = "uniform"
        low = 0.1
        high = 0.6
        [[disperse]]
        path = "vehicle.damping.crossflow.cd_2d"
        dist = "normal"
        std = 0.2
        relative = true
        [[metric]]
        name = "r_max"
        channel = "r"
        kind = "max_abs"
        [[metric]]
        name = "psi_final"
        channel = "psi_deg"
        kind = "final"
        [[metric]]
        name = "rudder_rms"
        channel = "delta_r_actual"
        kind = "rms_error"
        target = 0.0
        "#,
    );
    let plan = plan_of(&spec);
    assert!(together::<4>(&plan));
    check_plan(&plan, 9);
}

#[test]
fn diverging_members_leave_the_lanes_with_their_own_error() {
    // Initial north positions up to 2e9 m: some members start beyond the divergence bound
    // (1e9 on every state), the others run; each gets its lone run's metrics or error.
    let spec = with_sweep(
        scenario_file("remus100_turn"),
        r#"
        [[disperse]]
        path = "initial.x"
        dist = "uniform"
        low = 0.0
        high = 2e9
        [[metric]]
        name = "x_final"
        channel = "x"
        kind = "final"
        "#,
    );
    let plan = plan_of(&spec);
    let out = check_plan(&plan, 9);
    assert!(out.iter().any(|o| o.failure.is_some()), "some members fail");
    assert!(out.iter().any(|o| o.failure.is_none()), "some members run");
    assert!(!together::<4>(&plan));
}

#[test]
fn every_shipped_scenario_runs_in_lanes_as_alone() {
    // Each shipped scenario (every shipped vehicle kind: fins, thrusters, a commanded wrench,
    // PID, zig-zag, logged-style steps) with its heading and a current dispersed.
    let dir = root("scenarios");
    let mut together_count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let spec: ScenarioSpec = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let spec = with_sweep(
            spec,
            r#"
            [[disperse]]
            path = "initial.psi_deg"
            dist = "normal"
            std = 20.0
            [[disperse]]
            path = "current.speed_mps"
            dist = "uniform"
            low = 0.05
            high = 0.4
            [[metric]]
            name = "x_final"
            channel = "x"
            kind = "final"
            [[metric]]
            name = "q_max"
            channel = "q"
            kind = "max_abs"
            "#,
        );
        // Vehicles of the decoupled subsystem models (HUGIN 4500's steering) have no sweep.
        let text = std::fs::read_to_string(root(&std::format!("vehicles/{}.toml", spec.vehicle)))
            .expect("a shipped vehicle");
        let Ok(params) = toml::from_str::<VehicleParams>(&text) else {
            continue;
        };
        let plan = SweepPlan::new(&spec, &params, None).expect("sweep plan");
        check_plan(&plan, 5);
        if plan.lanes_blocked().is_none() {
            assert!(together::<4>(&plan), "{path:?} runs in lanes");
            together_count += 1;
        }
    }
    assert!(
        together_count >= 10,
        "{together_count} scenarios ran in lanes"
    );
}
