//! # auv-core
//!
//! Dynamics of autonomous underwater vehicles after Fossen (*Handbook of Marine Craft
//! Hydrodynamics and Motion Control*, 2021): the 6-DOF rigid-body and hydrodynamic model,
//! actuators, the decoupled subsystems of the identification literature (speed, steering,
//! diving, single DOF), Runge-Kutta integrators with error control and dense output,
//! linearisation with exact Jacobians, and PID control.
//!
//! `#![no_std]` without the `std` feature (maths from `libm`); the simulation step path never
//! allocates. The `alloc` feature adds heap-backed states (identification) and scenarios.
//!
//! Conventions: SNAME names (`u v w p q r`, `X_u`, `N_r`...), SI units, NED position, body-fixed
//! velocities, angles in radians.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod dual_n;
pub mod error;
pub mod integrate;
pub mod lanes;
pub mod real;
pub mod system;

// 6-DOF vehicle model (Fossen).
pub mod actuators;
pub mod hydro;
pub mod kinematics;
pub mod plain;
pub mod restoring;
pub mod rigid_body;
pub mod vehicle;

// Decoupled subsystems, linearisation, trim and control.
pub mod linearize;
pub mod models;
pub mod pid;
pub mod trim;

// Scenarios: input schedules, closed-loop missions, Monte Carlo dispersions.
#[cfg(feature = "alloc")]
pub mod scenario;

pub use dual_n::DualN;
pub use error::Error;
pub use lanes::Lanes;
pub use real::{Dual, Real};
pub use system::{Dynamics, OdeState, System};
