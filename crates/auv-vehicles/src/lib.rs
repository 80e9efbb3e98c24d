//! The vehicle files shipped with auv (`vehicles/*.toml` at the workspace root), embedded at
//! build time (see `build.rs`) so that an installed `auv` binary or Python wheel lists and
//! loads them by name without the repository. Used by `auv-cli` and `auv-py`; the files are
//! parsed by them, this crate only holds their text.
#![no_std]
#![warn(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/shipped_vehicles.rs"));

/// The shipped vehicle file called `name` (its file stem, e.g. `remus100`).
pub fn get(name: &str) -> Option<&'static str> {
    SHIPPED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}
