//! The workspace's integration tests of the libraries, as two test binaries instead of one per
//! file (matklad, "Delete Cargo Integration Tests"): this one (the core, identification, the
//! seed examples and the log readers) and `tests/diagnosis.rs` (the diagnosis, whose tests take
//! most of the time; two binaries also compile in parallel). Each file of `tests/` is a module of
//! one of them; run one with a filter: `cargo test --release --workspace --test suite
//! ident_hugin::`. The CLI's end-to-end tests are `tests/cli/main.rs` (auv-cli's `cli` test).

// Shared generators and the seed examples' code (the examples build the same files as binaries).
#[path = "../examples/lib/common.rs"]
mod common;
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
