//! # auv-ident
//!
//! Identification of underwater vehicle dynamics from logged data: measured experiments
//! ([`data`]), linear and constrained least squares ([`lsq`], [`constrained`]), equation error
//! ([`equation_error`]), the HUGIN black-box start ([`hugin`]), Gauss-Newton output error with
//! exact sensitivities ([`oe`]; affine models are simulated exactly, [`affine`]), validation ([`validate`]) and reports ([`report`]).
//!
//! Models implement [`model::OeModel`]; the decoupled models of auv-core are adapted in
//! [`models`]. The library does no I/O: it parses text it is given and returns strings.
#![warn(missing_docs)]

pub mod affine;
pub mod constrained;
pub mod data;
pub mod derivative;
pub mod diagnose;
pub mod drag;
pub mod equation_error;
pub mod error;
pub mod hugin;
pub mod identify;
pub mod linalg;
pub mod lsq;
pub mod model;
pub mod models;
pub mod oe;
pub mod rates;
pub mod report;
pub mod sim;
pub mod test_models;
pub mod validate;
pub mod vehicle_model;

pub use error::{Error, Result};
