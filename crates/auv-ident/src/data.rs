//! Measured data: experiments with non-uniform time, named channels and missing samples, and
//! the CSV format of FORMATS.md (parsed from text; the library opens no files).
//!
//! A missing sample is `NaN` in a channel. Outputs with missing samples simply contribute no
//! residual there; inputs are held (zero-order hold) from their last valid sample.

use crate::error::{Error, Result};
use std::io::Read;
use std::ops::Range;

/// One named channel of an experiment (SNAME name, SI units, radians; `NaN` = missing).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Column name, e.g. `v`, `r`, `psi`, `delta_r`.
    pub name: String,
    /// One value per time sample; `NaN` where missing.
    pub values: Vec<f64>,
}

/// One experiment: strictly increasing (possibly non-uniform) time and named channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// A name for reports (the file name, or `exp1`...).
    pub name: String,
    t: Vec<f64>,
    channels: Vec<Channel>,
}

/// Which samples of an experiment went to training and which to validation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitInfo {
    /// Sample indices used for fitting.
    pub train: Range<usize>,
    /// Sample indices held out for validation.
    pub validate: Range<usize>,
}

impl Experiment {
    /// An experiment with time `t_secs` (finite, strictly increasing) and no channels yet.
    pub fn new(name: impl Into<String>, t_secs: Vec<f64>) -> Result<Self> {
        for (i, w) in t_secs.windows(2).enumerate() {
            if !(w[1] > w[0]) {
                return Err(Error::TimeNotIncreasing {
                    line: i + 1,
                    t_prev_secs: w[0],
                    t_secs: w[1],
                });
            }
        }
        if let Some(i) = t_secs.iter().position(|t| !t.is_finite()) {
            return Err(Error::MissingTime { line: i });
        }
        Ok(Self {
            name: name.into(),
            t: t_secs,
            channels: Vec::new(),
        })
    }

    /// Adds (or replaces) a channel; builder form of [`Experiment::insert`].
    pub fn with(mut self, name: impl Into<String>, values: Vec<f64>) -> Result<Self> {
        self.insert(name, values)?;
        Ok(self)
    }

    /// Adds a channel, replacing one of the same name. Its length must equal the time's.
    pub fn insert(&mut self, name: impl Into<String>, values: Vec<f64>) -> Result<()> {
        let name = name.into();
        if values.len() != self.t.len() {
            return Err(Error::ChannelLength {
                name,
                expected: self.t.len(),
                got: values.len(),
            });
        }
        match self.channels.iter_mut().find(|c| c.name == name) {
            Some(c) => c.values = values,
            None => self.channels.push(Channel { name, values }),
        }
        Ok(())
    }

    /// Sample times, s.
    pub fn t(&self) -> &[f64] {
        &self.t
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Duration from first to last sample, s.
    pub fn duration_secs(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The channels, in insertion (column) order.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The channel names, in column order.
    pub fn channel_names(&self) -> Vec<&str> {
        self.channels.iter().map(|c| c.name.as_str()).collect()
    }

    /// A channel's values, if present.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }

    /// A channel's values, or [`Error::MissingColumn`] naming it and the model.
    pub fn require(&self, model: &str, name: &str) -> Result<&[f64]> {
        self.channel(name).ok_or_else(|| Error::MissingColumn {
            model: model.to_string(),
            column: name.to_string(),
        })
    }

    /// The first non-missing value of a channel.
    pub fn first_valid(&self, name: &str) -> Option<f64> {
        self.channel(name)?.iter().copied().find(|v| v.is_finite())
    }

    /// Mean of the non-missing values of a channel.
    pub fn mean(&self, name: &str) -> Option<f64> {
        let (s, n) = self
            .channel(name)?
            .iter()
            .filter(|v| v.is_finite())
            .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
        (n > 0).then(|| s / n as f64)
    }

    /// Number of non-missing samples of a channel (0 when absent).
    pub fn valid_count(&self, name: &str) -> usize {
        self.channel(name)
            .map(|c| c.iter().filter(|v| v.is_finite()).count())
            .unwrap_or(0)
    }

    /// The samples `range` as a new experiment (same channels).
    pub fn slice(&self, range: Range<usize>) -> Experiment {
        Experiment {
            name: self.name.clone(),
            t: self.t[range.clone()].to_vec(),
            channels: self
                .channels
                .iter()
                .map(|c| Channel {
                    name: c.name.clone(),
                    values: c.values[range.clone()].to_vec(),
                })
                .collect(),
        }
    }

    /// Splits in time: the first `train_fraction` of the samples for fitting, the rest for
    /// validation. Each part needs at least `min_samples` samples.
    pub fn split(
        &self,
        train_fraction: f64,
        min_samples: usize,
    ) -> Result<(Experiment, Experiment, SplitInfo)> {
        if !(train_fraction > 0.0 && train_fraction < 1.0) {
            return Err(Error::InvalidOption {
                option: "train_fraction",
                value: train_fraction,
                expected: "strictly between 0 and 1",
            });
        }
        let n = self.len();
        let k = (n as f64 * train_fraction).round() as usize;
        if k < min_samples || n - k < min_samples {
            return Err(Error::SplitTooSmall {
                samples: n,
                fraction: train_fraction,
                min: min_samples,
            });
        }
        let info = SplitInfo {
            train: 0..k,
            validate: k..n,
        };
        Ok((self.slice(0..k), self.slice(k..n), info))
    }

    /// The input `name` with missing samples filled by holding the last valid value (and the
    /// first valid value before it). Error when absent or never valid.
    pub fn held_input(&self, model: &str, name: &str) -> Result<Vec<f64>> {
        let c = self.require(model, name)?;
        let first =
            c.iter()
                .copied()
                .find(|v| v.is_finite())
                .ok_or_else(|| Error::NoValidSamples {
                    column: name.to_string(),
                })?;
        let mut last = first;
        Ok(c.iter()
            .map(|&v| {
                if v.is_finite() {
                    last = v;
                }
                last
            })
            .collect())
    }
}

/// Unit of a column in the file, converted to SI on reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Degrees, converted to radians.
    Degrees,
    /// Revolutions per minute, converted to rev/s.
    Rpm,
}

impl Unit {
    /// `deg`/`degrees` or `rpm`.
    pub fn parse(column: &str, unit: &str) -> Result<Unit> {
        match unit {
            "deg" | "degree" | "degrees" => Ok(Unit::Degrees),
            "rpm" => Ok(Unit::Rpm),
            _ => Err(Error::UnknownUnit {
                column: column.to_string(),
                unit: unit.to_string(),
            }),
        }
    }

    /// The factor from this unit to SI.
    pub fn to_si(self) -> f64 {
        match self {
            Unit::Degrees => core::f64::consts::PI / 180.0,
            Unit::Rpm => 1.0 / 60.0,
        }
    }
}

/// How to read a CSV file into an [`Experiment`].
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// Column renames `(name in the file, SNAME name)`, applied first.
    pub rename: Vec<(String, String)>,
    /// Unit conversions `(column after renaming, unit in the file)`.
    pub units: Vec<(String, Unit)>,
    /// Angle channels to unwrap (after unit conversion). Default: `psi`.
    pub unwrap: Vec<String>,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            rename: Vec::new(),
            units: Vec::new(),
            unwrap: vec!["psi".to_string()],
        }
    }
}

impl CsvOptions {
    /// Adds a rename from a `from=to` specification (the CLI's `--rename heading=psi`).
    pub fn rename_spec(mut self, spec: &str) -> Result<Self> {
        let (from, to) = split_spec(spec)?;
        self.rename.push((from.to_string(), to.to_string()));
        Ok(self)
    }

    /// Adds a unit from a `column=unit` specification (the CLI's `--unit psi=deg`).
    pub fn unit_spec(mut self, spec: &str) -> Result<Self> {
        let (col, unit) = split_spec(spec)?;
        self.units.push((col.to_string(), Unit::parse(col, unit)?));
        Ok(self)
    }
}

fn split_spec(spec: &str) -> Result<(&str, &str)> {
    match spec.split_once('=') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => Ok((a.trim(), b.trim())),
        _ => Err(Error::UnknownUnit {
            column: spec.to_string(),
            unit: String::new(),
        }),
    }
}

/// Reads CSV from a reader (see [`parse_csv`]).
pub fn read_csv<R: Read>(mut reader: R, name: &str, opts: &CsvOptions) -> Result<Experiment> {
    let mut text = String::new();
    reader
        .read_to_string(&mut text)
        .map_err(|_| Error::NotANumber {
            line: 0,
            column: String::new(),
            value: "<unreadable or not UTF-8>".to_string(),
        })?;
    parse_csv(&text, name, opts)
}

/// Parses CSV text in the FORMATS.md layout: a header line, one row per sample, comma
/// separated, `.` decimal point, column `t` in seconds strictly increasing. Empty cells and
/// `nan` are missing samples. Renames, unit conversions and heading unwrapping follow `opts`.
pub fn parse_csv(text: &str, name: &str, opts: &CsvOptions) -> Result<Experiment> {
    parse_csv_noting(text, name, opts).map(|(e, _)| e)
}

/// Infinite values of one column that [`parse_csv_noting`] took as missing samples.
#[derive(Debug, Clone, PartialEq)]
pub struct InfiniteCells {
    /// The column (after renaming).
    pub column: String,
    /// How many cells were `inf` or `-inf`.
    pub count: usize,
    /// 1-based line of the first.
    pub first_line: usize,
}

/// [`parse_csv`], also saying which columns had infinite cells: a logged `inf` (a sensor's
/// overflow, a division by zero upstream) is a missing sample like `nan`, and the caller
/// reports it rather than fitting to it.
pub fn parse_csv_noting(
    text: &str,
    name: &str,
    opts: &CsvOptions,
) -> Result<(Experiment, Vec<InfiniteCells>)> {
    let mut infinite: Vec<InfiniteCells> = Vec::new();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(Error::NoHeader)?;
    let mut names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    for n in names.iter_mut() {
        if let Some((_, to)) = opts.rename.iter().find(|(from, _)| from == n) {
            *n = to.clone();
        }
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(Error::DuplicateColumn { name: n.clone() });
        }
    }
    let t_col = names
        .iter()
        .position(|n| n == "t")
        .ok_or_else(|| Error::MissingColumn {
            model: "data".to_string(),
            column: "t".to_string(),
        })?;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut prev: Option<f64> = None;
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').collect();
        if fields.len() != names.len() {
            return Err(Error::RaggedRow {
                line,
                expected: names.len(),
                got: fields.len(),
            });
        }
        for (j, f) in fields.iter().enumerate() {
            let f = f.trim();
            let v = if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                f.parse::<f64>().map_err(|_| Error::NotANumber {
                    line,
                    column: names[j].clone(),
                    value: f.to_string(),
                })?
            };
            let v = if v.is_infinite() && j != t_col {
                match infinite.iter_mut().find(|c| c.column == names[j]) {
                    Some(c) => c.count += 1,
                    None => infinite.push(InfiniteCells {
                        column: names[j].clone(),
                        count: 1,
                        first_line: line,
                    }),
                }
                f64::NAN
            } else {
                v
            };
            if j == t_col {
                if !v.is_finite() {
                    return Err(Error::MissingTime { line });
                }
                if let Some(p) = prev
                    && !(v > p)
                {
                    return Err(Error::TimeNotIncreasing {
                        line,
                        t_prev_secs: p,
                        t_secs: v,
                    });
                }
                prev = Some(v);
            }
            cols[j].push(v);
        }
    }
    let t = std::mem::take(&mut cols[t_col]);
    let mut exp = Experiment {
        name: name.to_string(),
        t,
        channels: Vec::new(),
    };
    for (j, values) in cols.into_iter().enumerate() {
        if j == t_col {
            continue;
        }
        exp.channels.push(Channel {
            name: names[j].clone(),
            values,
        });
    }
    for (col, unit) in &opts.units {
        let c = exp
            .channels
            .iter_mut()
            .find(|c| &c.name == col)
            .ok_or_else(|| Error::MissingColumn {
                model: "units".to_string(),
                column: col.clone(),
            })?;
        let k = unit.to_si();
        c.values.iter_mut().for_each(|v| *v *= k);
    }
    for col in &opts.unwrap {
        if let Some(c) = exp.channels.iter_mut().find(|c| &c.name == col) {
            unwrap_angle(&mut c.values);
        }
    }
    Ok((exp, infinite))
}

/// Unwraps an angle series in place (radians): each step between consecutive valid samples
/// is taken in `(-pi, pi]`. Missing samples stay missing.
pub fn unwrap_angle(values: &mut [f64]) {
    use core::f64::consts::PI;
    let mut last: Option<(f64, f64)> = None; // (raw, unwrapped)
    for v in values.iter_mut() {
        if !v.is_finite() {
            continue;
        }
        let raw = *v;
        if let Some((raw_prev, unw_prev)) = last {
            let mut d = raw - raw_prev;
            d -= 2.0 * PI * ((d + PI) / (2.0 * PI)).floor();
            if d <= -PI {
                d += 2.0 * PI;
            }
            *v = unw_prev + d;
        }
        last = Some((raw, *v));
    }
}

/// Linear interpolation of `(t, y)` at `tq` (clamped at the ends; missing samples skipped).
pub fn interp_linear(t: &[f64], y: &[f64], tq: &[f64]) -> Vec<f64> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(_, y)| y.is_finite())
        .map(|(&t, &y)| (t, y))
        .collect();
    if pts.is_empty() {
        return vec![f64::NAN; tq.len()];
    }
    let mut k = 0;
    tq.iter()
        .map(|&q| {
            if q <= pts[0].0 {
                return pts[0].1;
            }
            if q >= pts[pts.len() - 1].0 {
                return pts[pts.len() - 1].1;
            }
            while pts[k + 1].0 < q {
                k += 1;
            }
            let ((t0, y0), (t1, y1)) = (pts[k], pts[k + 1]);
            y0 + (y1 - y0) * (q - t0) / (t1 - t0)
        })
        .collect()
}

/// Zero-order-hold sampling of a piecewise-constant signal `(t, y)` at `tq`: the value of the
/// last sample at or before each query (the first value before the start).
pub fn interp_hold(t: &[f64], y: &[f64], tq: &[f64]) -> Vec<f64> {
    let mut k = 0;
    tq.iter()
        .map(|&q| {
            while k + 1 < t.len() && t[k + 1] <= q {
                k += 1;
            }
            y[k]
        })
        .collect()
}

/// Averages of a piecewise-constant signal (value `y[k]` held on `[t[k], t[k+1])`, the last
/// value held on) over the intervals `[tq[i], tq[i] + dt)`: the input a uniformly sampled model
/// sees when the true input switches between its grid points.
pub fn interval_means(t: &[f64], y: &[f64], tq: &[f64], dt: f64) -> Vec<f64> {
    let mut k = 0;
    tq.iter()
        .map(|&a| {
            let b = a + dt;
            while k + 1 < t.len() && t[k + 1] <= a {
                k += 1;
            }
            let mut acc = 0.0;
            let mut j = k;
            let mut lo = a;
            loop {
                let hi = if j + 1 < t.len() { t[j + 1].min(b) } else { b };
                if hi > lo {
                    acc += y[j] * (hi - lo);
                    lo = hi;
                }
                if lo >= b || j + 1 >= t.len() {
                    break;
                }
                j += 1;
            }
            if lo < b {
                acc += y[j] * (b - lo);
            }
            acc / dt
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_missing_renames_units_and_unwraps() {
        let text = "t,heading,v,rudder\n0.0,170,0.1,5\n0.13,,nan,5\n0.2,-170,0.3,\n\n";
        let opts = CsvOptions::default()
            .rename_spec("heading=psi")
            .unwrap()
            .rename_spec("rudder=delta_r")
            .unwrap()
            .unit_spec("psi=deg")
            .unwrap()
            .unit_spec("delta_r=deg")
            .unwrap();
        let e = parse_csv(text, "a", &opts).unwrap();
        assert_eq!(e.t(), &[0.0, 0.13, 0.2]);
        let psi = e.channel("psi").unwrap();
        // 170 deg then -170 deg: the heading went on by +20 deg, not back by 340 deg.
        assert!((psi[2] - 190f64.to_radians()).abs() < 1e-12, "{psi:?}");
        assert!(psi[1].is_nan());
        assert!(e.channel("v").unwrap()[1].is_nan());
        let held = e.held_input("steering", "delta_r").unwrap();
        assert!((held[2] - 5f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_line_and_column() {
        let o = CsvOptions::default();
        assert_eq!(
            parse_csv("t,v\n0,1\n0.5,2\n0.4,3\n", "a", &o).unwrap_err(),
            Error::TimeNotIncreasing {
                line: 4,
                t_prev_secs: 0.5,
                t_secs: 0.4
            }
        );
        assert!(matches!(
            parse_csv("t,v\n0,x\n", "a", &o).unwrap_err(),
            Error::NotANumber { line: 2, .. }
        ));
        assert!(matches!(
            parse_csv("t,v\n0,1,2\n", "a", &o).unwrap_err(),
            Error::RaggedRow { line: 2, .. }
        ));
        let e = parse_csv("t,v\n0,1\n1,2\n", "a", &o).unwrap();
        assert_eq!(
            e.require("steering", "r").unwrap_err().to_string(),
            "model `steering` needs column `r`, which the data does not have"
        );
    }

    #[test]
    fn split_reports_indices() {
        let e = Experiment::new("a", (0..10).map(|i| i as f64).collect())
            .unwrap()
            .with("v", vec![0.0; 10])
            .unwrap();
        let (tr, va, info) = e.split(0.7, 2).unwrap();
        assert_eq!(info.train, 0..7);
        assert_eq!(info.validate, 7..10);
        assert_eq!((tr.len(), va.len()), (7, 3));
        assert!(e.split(0.95, 2).is_err());
    }

    #[test]
    fn interpolation() {
        let t = [0.0, 1.0, 3.0];
        let y = [0.0, 2.0, 6.0];
        assert_eq!(interp_linear(&t, &y, &[0.5, 2.0, 4.0]), vec![1.0, 4.0, 6.0]);
        assert_eq!(
            interp_hold(&t, &y, &[0.5, 1.0, 2.9, 3.5]),
            vec![0.0, 2.0, 2.0, 6.0]
        );
        // [0.5, 1.5): half at 0, half at 2; [2.5, 3.5): half at 2, half at 6.
        assert_eq!(
            interval_means(&t, &y, &[0.5, 2.5, 4.0], 1.0),
            vec![1.0, 4.0, 6.0]
        );
    }
}
