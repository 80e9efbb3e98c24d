//! The diagnosis's integration tests, one test binary (the other library tests are
//! `tests/suite.rs`): `cargo test --release --workspace --test diagnosis diagnose_extended::`.

mod diagnose_gen;
mod vehicle_gen;

mod diagnose_dof;
mod diagnose_extended;
mod diagnose_report;
mod diagnose_seeds;
mod diagnose_steering;
mod diagnose_vehicle;
