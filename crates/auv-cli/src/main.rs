//! The `auv` command: simulate scenarios, run Monte Carlo sweeps, linearise vehicles, list
//! the shipped vehicles (and identify and diagnose models, see `auv help`).
//!
//! Exit codes: 0 success, 1 failure (I/O, a simulation that diverged), 2 bad input (the
//! message names file, line, column and field), 130 interrupted.

fn main() {
    auv_cli::main();
}
