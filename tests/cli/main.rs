//! The `auv` binary end to end, one test binary (auv-cli's `cli` test) with a module per
//! command: `cargo test --release --workspace --test cli sweep::`.

mod common;
mod docs;
#[path = "../support/yaw.rs"]
mod yaw;

mod errors;
mod faults;
mod ident;
mod log;
mod mcap;
mod run;
mod sweep;
mod vehicles;
