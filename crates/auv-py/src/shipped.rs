//! The vehicle files shipped with auv, embedded at build time (crate `auv-vehicles`).

use auv_vehicles::SHIPPED;

/// `{name: TOML text}` of the shipped vehicles.
#[pyo3::pyfunction]
pub fn shipped_vehicles() -> std::collections::BTreeMap<&'static str, &'static str> {
    SHIPPED.iter().copied().collect()
}
