//! The effect library: one file per effect of FORMATS.md ("Effect names").
//!
//! | effect | steering | speed | diving | `dof:<axis>` | 6-DOF vehicle file |
//! |---|---|---|---|---|---|
//! | `surge_speed_variation` | `A (u/u0)^n_a`, `B (u/u0)^n_b` | - (u is the state) | same | - | - (has u) |
//! | `ocean_current` | `v` over ground | `u` over ground (`psi` column) | - (horizontal) | - | `V_c`, `beta_c` in its current model |
//! | `quadratic_damping` | `d_vv`, `d_rr` | - (has `X_uu`) | `d_ww`, `d_qq` | - (has `d2`) | its `X_uu` ... `N_rr` |
//! | `actuator_saturation` | `delta_r_max` | `n_max` | `delta_s_max` | `tau_max` | `<input>_max` per actuator |
//! | `actuator_delay` | `tau_d_delta_r` | `tau_d_n` | `tau_d_delta_s` | `tau_d_tau` | `tau_d_<input>` per actuator |
//! | `actuator_lag` | `T_delta_r` | `T_n` | `T_delta_s` | `T_tau` | its time constant `T_<input>` |
//! | `control_offset` | `delta_r_0` | `n_0` | `delta_s_0` | - (has `g`) | `<input>_0` per actuator |
//! | `sensor_bias` | `b_r` (against `psi`) | - | `b_q` (against `theta`) | - | `b_r` |
//! | `thrust_asymmetry` | `k_asym_delta_r` | `k_asym_n` | `k_asym_delta_s` | `k_asym_tau` (asymmetric drag) | `k_asym_<input>` |
//! | `buoyancy_offset` | `Y_0` (weak: static heel) | - | `Z_0` | - (has `g`) | `W_minus_B`, `x_B` in `g(eta)` |
//! | `restoring_moment` | - (no roll state) | - | - (has `c13`, `c23`) | `W_BG` (roll, pitch) | its `BG` |
//! | `coupling` | `Y_phi`, `N_phi` (`phi` column) | `X_rr` (`r` column) | - | - | the cross-derivatives it lacks |
//!
//! The effects on one actuator (offset, saturation, delay, lag, asymmetry) are a candidate
//! for each actuator input that the data excites. Each module's documentation gives the
//! extension, its physical reading, its start values and its signature test; "-" marks where
//! [`super::Effect::applies`] says why not.

pub mod actuator_delay;
pub mod actuator_lag;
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
        Arc::new(actuator_lag::ActuatorLag),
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
