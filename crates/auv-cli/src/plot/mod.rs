//! The `--plot` figures of `auv ident` and `auv diagnose`, drawn with `plotters` to SVG or
//! PNG (by the file's extension).
//!
//! A [`Figure`] holds what is drawn, taken from the library's results ([`from`]): the
//! held-out experiment, the simulation of each model on it, and for a diagnosis the
//! findings' held-out fit gains. [`render`] draws, per output channel, the measured samples
//! (markers) with each model's free-run simulation (solid or dashed line, distinct colour),
//! the residuals below, and their autocorrelation with the 95% band `+-1.96/sqrt(N)` on the
//! right (as MATLAB's `resid`); then the inputs, and for a diagnosis a bar panel of each
//! finding's gain per channel. Angles and rates are shown in degrees ([`units`]).
//!
//! Text is drawn with an embedded DejaVu Sans (`assets/fonts`, Bitstream Vera licence), so
//! the PNG looks the same on every machine and nothing needs system font libraries.

mod draw;
pub mod from;
mod text;
pub mod units;

use crate::diag::{CliResult, Diagnostic};
use std::path::Path;

/// The file format, from the extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (text stays text).
    Svg,
    /// A PNG image.
    Png,
}

impl Format {
    /// The format of `path` by its extension (`.svg` or `.png`, any case); any other is a
    /// bad argument of `flag` (exit 2), reported before any work is done.
    pub fn of(path: &Path, flag: &str) -> CliResult<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(Self::Svg),
            Some("png") => Ok(Self::Png),
            _ => Err(Diagnostic::new(
                flag,
                format!("cannot tell the plot format of `{}`", path.display()),
            )
            .expected("a file name ending in .svg or .png")
            .into()),
        }
    }
}

/// How a model's simulation is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// A solid line (the identified or extended model).
    Solid,
    /// A dashed line (the nominal model of a diagnosis).
    Dashed,
}

/// A model whose simulation is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Legend label, e.g. `nominal`.
    pub label: String,
    /// Line style (and colour: solid blue, dashed red).
    pub line: Line,
}

/// One output channel: measured samples and each model's simulation at the same times.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// FORMATS.md name, e.g. `r`.
    pub name: String,
    /// Measured values, SI (`NaN` = missing).
    pub measured: Vec<f64>,
    /// One simulation per [`Figure::models`], SI (`NaN` where there is none).
    pub simulated: Vec<Vec<f64>>,
    /// Held-out NRMSE fit percent per model.
    pub fit_percent: Vec<f64>,
}

/// An input channel as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// FORMATS.md name, e.g. `delta_r`.
    pub name: String,
    /// Values, SI (`NaN` = missing).
    pub values: Vec<f64>,
}

/// A diagnosis finding and its held-out gain.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// Legend label: the effect, and what it names (actuator, parameters).
    pub label: String,
    /// `(channel, gain in percentage points of fit)`.
    pub per_channel: Vec<(String, f64)>,
}

/// Everything a figure shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title line.
    pub title: String,
    /// A second line: which data, how many samples.
    pub note: String,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// The simulated models, in drawing order.
    pub models: Vec<Model>,
    /// Output channels.
    pub channels: Vec<Channel>,
    /// Inputs.
    pub inputs: Vec<Input>,
    /// Findings (diagnosis only; `None` for identification).
    pub gains: Option<Vec<Gain>>,
}

/// Draws `fig` and returns the file's bytes (the caller writes them atomically).
pub fn render(fig: &Figure, format: Format) -> anyhow::Result<Vec<u8>> {
    draw::render(fig, format)
}

/// Renders and writes the figure to `path`, atomically.
pub fn write(fig: &Figure, path: &Path, format: Format) -> CliResult {
    let bytes = render(fig, format)?;
    crate::output::atomic::write_atomic(path, &bytes)?;
    Ok(())
}
