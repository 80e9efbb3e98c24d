//! The effect library: one file per effect of FORMATS.md ("Effect names").
//!
//! | effect | steering | speed | diving | `dof:<axis>` |
//! |---|---|---|---|---|
//! | `surge_speed_variation` | `A (u/u0)^n_a`, `B (u/u0)^n_b` | - (u is the state) | same | - |
//! | `ocean_current` | `v` over ground | `u` over ground (`psi` column) | - (horizontal) | - |
//! | `quadratic_damping` | `d_vv`, `d_rr` | - (has `X_uu`) | `d_ww`, `d_qq` | - (has `d2`) |
//! | `actuator_saturation` | `delta_max` | `n_max` | `delta_max` | `tau_max` |
//! | `actuator_delay` | `tau_d` | `tau_d` | `tau_d` | `tau_d` |
//! | `control_offset` | `delta_0` | `n_0` | `delta_0` | - (has `g`) |
//! | `sensor_bias` | `b_r` (against `psi`) | - | `b_q` (against `theta`) | - |
//! | `thrust_asymmetry` | `k_asym` | `k_asym` | `k_asym` | `k_asym` (asymmetric drag) |
//! | `buoyancy_offset` | `Y_0` (weak: static heel) | - | `Z_0` | - (has `g`) |
//! | `restoring_moment` | - (no roll state) | - | - (has `c13`, `c23`) | `W_BG` (roll, pitch) |
//! | `coupling` | `Y_phi`, `N_phi` (`phi` column) | `X_rr` (`r` column) | - | - |
//!
//! Each module's documentation gives the extension, its physical reading, its start values
//! and its signature test; "-" marks where [`super::Effect::applies`] says why not.

pub mod actuator_delay;
pub mod actuator_saturation;
pub mod buoyancy_offset;
pub mod control_offset;
pub mod coupling;
pub mod ocean_current;
pub mod quadratic_damping;
pub mod restoring_moment;
pub mod sensor_bias;
pub mod surge_speed_variation;
pub mod thrust_asymmetry;

use super::Effect;
use std::sync::Arc;

/// Every effect, in the order of FORMATS.md.
pub fn all_effects() -> Vec<Arc<dyn Effect>> {
    vec![
        Arc::new(surge_speed_variation::SurgeSpeedVariation),
        Arc::new(ocean_current::OceanCurrent),
        Arc::new(quadratic_damping::QuadraticDamping),
        Arc::new(actuator_saturation::ActuatorSaturation),
        Arc::new(actuator_delay::ActuatorDelay),
        Arc::new(control_offset::ControlOffset),
        Arc::new(sensor_bias::SensorBias),
        Arc::new(thrust_asymmetry::ThrustAsymmetry),
        Arc::new(buoyancy_offset::BuoyancyOffset),
        Arc::new(restoring_moment::RestoringMoment),
        Arc::new(coupling::Coupling),
    ]
}

/// The effect of that FORMATS.md name.
pub fn effect_by_name(name: &str) -> Option<Arc<dyn Effect>> {
    all_effects().into_iter().find(|e| e.name() == name)
}
