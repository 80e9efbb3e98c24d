//! Output files: atomic writes, CSV and MCAP, room on disk.
pub mod atomic;
pub mod csv;
pub mod json;
pub mod mcap;
pub mod space;
