//! Runs/s of a shipped sweep alone and in lanes (`SweepPlan::run_group`), in one process:
//! `cargo run --release -p auv-core --example sweep_lanes_speed [scenario] [runs]`
//! (default `remus100_turn_current`, 400 runs; three interleaved rounds, the best kept).

use auv_core::scenario::SweepPlan;
use auv_core::scenario::spec::ScenarioSpec;
use auv_core::vehicle::VehicleParams;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("remus100_turn_current", |s| s.as_str());
    let runs: u64 = args.get(2).map_or(400, |s| s.parse().expect("a run count"));
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let spec: ScenarioSpec =
        toml::from_str(&std::fs::read_to_string(format!("{root}/scenarios/{name}.toml")).unwrap())
            .unwrap();
    let params: VehicleParams = toml::from_str(
        &std::fs::read_to_string(format!("{root}/vehicles/{}.toml", spec.vehicle)).unwrap(),
    )
    .unwrap();
    let plan = SweepPlan::new(&spec, &params, None).unwrap();
    let ids: Vec<u64> = (0..runs).collect();
    let never = || false;
    let (mut alone, mut lanes) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        let t = Instant::now();
        let a = plan.run_each(1, &ids, &never);
        alone = alone.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let b = plan.run_group(1, &ids, &never);
        lanes = lanes.min(t.elapsed().as_secs_f64());
        if std::env::var_os("BASE").is_some() {
            let t = Instant::now();
            let _ = plan.run_group_in::<4>(1, &ids, &never);
            eprintln!(
                "baseline 4 lanes {:.0} runs/s",
                runs as f64 / t.elapsed().as_secs_f64()
            );
        }
        // The same bits (NaN metrics included).
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    let steps = spec.duration_secs / spec.integrator.step_secs.unwrap_or(0.01);
    println!(
        "{name}: {runs} runs; alone {:.0} runs/s ({:.2} M steps/s); lanes x{} {:.0} runs/s ({:.2} M steps/s); {:.2}x{}",
        runs as f64 / alone,
        runs as f64 * steps / alone / 1e6,
        plan.group_lanes(),
        runs as f64 / lanes,
        runs as f64 * steps / lanes / 1e6,
        alone / lanes,
        plan.lanes_blocked()
            .map_or(String::new(), |w| format!(" (alone: {w})")),
    );
}
