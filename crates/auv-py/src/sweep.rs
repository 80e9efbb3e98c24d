//! Monte Carlo sweeps: runs of an `auv_core::scenario::SweepPlan` on a rayon pool, GIL
//! released, returned as one array of numbers plus the failure reasons.

use auv_core::scenario::{RunOutcome, SweepPlan};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::errors::ScenarioError;
use crate::scenario::{PyScenario, spec_err};

/// Runs per batch and thread between two checks for Ctrl-C.
const BATCH_PER_THREAD: u64 = 256;

/// `(column names, rows, failure reasons)` of a run range.
pub type SweepRows<'py> = (Vec<String>, Bound<'py, PyArray2<f64>>, Vec<Option<String>>);

/// Runs `start..stop` of the sweep of `sc` with seed `seed` on `jobs` threads (0: all
/// cores), GIL released. Returns `(names, values, failures)`: `names` = `run`, the dispersed
/// paths, the metric names; `values` one row per run in run order (the run index as a float
/// first); `failures` the reason of each failed run, `None` for the others.
pub fn sweep_rows<'py>(
    sc: &PyScenario,
    py: Python<'py>,
    seed: u64,
    start: u64,
    stop: u64,
    jobs: usize,
) -> PyResult<SweepRows<'py>> {
    {
        let this = sc;
        if stop < start {
            return Err(ScenarioError::new_err(format!(
                "run range {start}..{stop} is reversed"
            )));
        }
        let params = this.vehicle.six_dof("a sweep")?;
        let plan = SweepPlan::new(&this.spec, params, this.logged.as_ref())
            .map_err(|e| spec_err(e, &this.origin, &this.vehicle.origin))?;
        let mut names = vec!["run".to_string()];
        names.extend(plan.dispersed.iter().map(|d| d.path.clone()));
        names.extend(plan.metrics.iter().map(|(n, _)| n.clone()));
        let ncol = names.len();

        let pool = if jobs == 0 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(jobs)
                    .build()
                    .map_err(|e| ScenarioError::new_err(e.to_string()))?,
            )
        };
        let threads = pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
        let batch = BATCH_PER_THREAD * threads as u64;

        let group = plan.group_lanes() as u64;
        if let Some(why) = plan.lanes_blocked() {
            let msg =
                std::ffi::CString::new(format!("runs one at a time, not in SIMD lanes: {why}"))
                    .unwrap_or_default();
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                &msg,
                1,
            )?;
        }
        let n = (stop - start) as usize;
        let mut values = Vec::with_capacity(n * ncol);
        let mut failures = Vec::with_capacity(n);
        let mut next = start;
        while next < stop {
            let end = stop.min(next + batch);
            let outcomes: Vec<RunOutcome> = py.detach(|| {
                // Every pool thread takes the next run index until the batch is done (dynamic
                // scheduling, as `auv sweep` does), then the runs are put back in order.
                let counter = AtomicU64::new(next);
                let work = |_: rayon::BroadcastContext<'_>| {
                    let mut mine = Vec::new();
                    loop {
                        // A group of runs, one per SIMD lane when the sweep runs in lanes.
                        let i = counter.fetch_add(group, Ordering::Relaxed);
                        if i >= end {
                            break;
                        }
                        let ids: Vec<u64> = (i..end.min(i + group)).collect();
                        mine.extend(plan.run_group(seed, &ids, &|| false));
                    }
                    mine
                };
                let parts: Vec<Vec<RunOutcome>> = match &pool {
                    Some(p) => p.broadcast(work),
                    None => rayon::broadcast(work),
                };
                let mut all: Vec<RunOutcome> = parts.into_iter().flatten().collect();
                all.sort_unstable_by_key(|o| o.run);
                all
            });
            for o in outcomes {
                values.push(o.run as f64);
                values.extend_from_slice(&o.draws);
                values.extend_from_slice(&o.metrics);
                failures.push(o.failure);
            }
            next = end;
            // Ctrl-C in Python interrupts between batches.
            py.check_signals()?;
        }
        let arr = Array2::from_shape_vec((n, ncol), values)
            .map_err(|e| ScenarioError::new_err(e.to_string()))?;
        Ok((names, arr.into_pyarray(py), failures))
    }
}
