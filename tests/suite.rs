//! The workspace's integration tests, as one test binary (one link of the crate graph instead of
//! one per file; matklad, "Delete Cargo Integration Tests"). Each file of `tests/` is a module;
//! run one with a filter: `cargo test --release --workspace --test suite diagnose_extended::`.
//! The CLI's end-to-end tests are the other binary, `tests/cli/main.rs` (auv-cli's `cli` test).

// Shared generators and the seed examples' code (the examples build the same files as binaries).
#[path = "../examples/lib/common.rs"]
mod common;
mod diagnose_gen;
#[path = "../examples/lib/gavia.rs"]
mod gavia;
#[path = "../examples/lib/hugin.rs"]
mod hugin;
#[path = "../examples/lib/mako.rs"]
mod mako;
#[path = "../examples/lib/matsya_control.rs"]
mod matsya_control;
#[path = "../examples/lib/matsya_drag.rs"]
mod matsya_drag;
#[path = "../examples/lib/matsya_dynamics.rs"]
mod matsya_dynamics;
mod vehicle_gen;
#[path = "support/yaw.rs"]
mod yaw;

mod core_energy;
mod core_linearize;
mod core_linearize_trim;
mod core_models;
mod core_pid;
mod core_remus100;
mod core_vehicle;
mod core_vehicle_dynamics;
mod core_wrench;
mod diagnose_dof;
mod diagnose_extended;
mod diagnose_report;
mod diagnose_seeds;
mod diagnose_steering;
mod diagnose_vehicle;
mod examples_gavia;
mod examples_hugin;
mod examples_mako;
mod examples_matsya;
mod ident_affine;
mod ident_drag;
mod ident_extension;
mod ident_gavia;
mod ident_heading_only;
mod ident_hugin;
mod ident_output_error;
mod ident_pipeline;
mod ident_sensitivity_lanes;
mod ident_vehicle;
mod ident_wrench;
mod log_readers;
