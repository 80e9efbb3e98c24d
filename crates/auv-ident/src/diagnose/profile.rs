//! Global profile search of a parameter that acts on the data (a dead time): the profile
//! cost `c(g) = min_theta J(theta, g)` over the whole range, the minimum, and its interval.
//!
//! 1. **Scan**: every grid value with an exact simulation and the other parameters
//!    re-fitted (a short Gauss-Newton fit continued from the neighbouring grid value, so the
//!    parameters follow the profile's valley instead of staying at the start's). The grid is
//!    the effect's, thinned for models without an exact (affine) simulator so that at most
//!    [`MAX_SCAN_FITS`] fits are made.
//! 2. **Refine**: full fits at the best grid value and its neighbours, then at the vertex of
//!    the parabola through the three that bracket the least cost, repeated; a best fit
//!    without a neighbour on one side gets one a grid step beyond (the short scan fits can
//!    put the best grid value a step off).
//! 3. **Polish**: a bisection around the best fit down to a sixteenth of the grid step (for a
//!    kink of the profile, where a shifted switch crosses a sample), then the refinement
//!    again.
//! 4. **Interval**: the profile likelihood interval, the values where the cost is within
//!    `chi2_1(0.95) s^2` of the minimum (`s^2` the fit's noise scale, times the inflation of
//!    the residual's autocorrelation), by linear interpolation of the profile. It ends at the
//!    grid's end when the profile does not rise that far.

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::OeModel;
use crate::oe::{self, OeParams, OeReport};

/// Bisection levels of the polish around the refined minimum.
pub const POLISH_LEVELS: usize = 4;

/// Most scan fits for a model that is integrated (not simulated exactly).
pub const MAX_SCAN_FITS: usize = 12;

/// `chi^2` quantile of one degree of freedom at 95%.
pub const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// A profiled parameter's estimate.
pub struct Profile {
    /// The value of the minimum.
    pub value: f64,
    /// The full fit at the minimum.
    pub fit: OeReport,
    /// The data at the minimum.
    pub data: Vec<Experiment>,
    /// The 95% profile interval.
    pub interval: (f64, f64),
    /// Standard error equivalent: half the interval over 1.96.
    pub std_error: f64,
    /// The profile `(value, cost)`, sorted by value.
    pub curve: Vec<(f64, f64)>,
    /// `d theta / d g` along the profile's valley at the minimum (every parameter, model
    /// order), from the fits either side of it about half the interval away (nearer fits
    /// differ by their convergence more than by the valley): how the other parameters move
    /// with the profiled one, so that their intervals can carry its uncertainty.
    pub slope: Option<Vec<f64>>,
    /// The fits of the search: `(value, every parameter in model order)`.
    pub points: Vec<(f64, Vec<f64>)>,
    /// The curvature `c''/2` of the parabola through the bracketing fits.
    pub curvature: Option<f64>,
    /// The grid step near the minimum.
    pub step: f64,
}

/// What a profile search needs of the candidate.
pub struct ProfileProblem<'a> {
    /// The extended model (the profiled parameter held fixed).
    pub model: &'a dyn OeModel,
    /// Index of the profiled parameter in the model's parameters.
    pub index: usize,
    /// The grid of values (increasing).
    pub grid: Vec<f64>,
    /// The start of the other parameters (model order; the profiled slot is overwritten).
    pub start: Vec<f64>,
    /// Full fits.
    pub oe: OeParams,
    /// The inflation of `s^2` for the residual's autocorrelation (1: white).
    pub inflation: f64,
    /// The cost at zero (the model without the effect), when known: it closes the profile
    /// at the range's start.
    pub at_zero: Option<f64>,
    /// A profile already scanned `(value, cost)` (the screening's one-step prediction over
    /// the thinned grid): the scan is not repeated, the refinement starts at its minimum.
    pub scan: Option<Vec<(f64, f64)>>,
    /// Another start `(value, parameters)`: the candidate's fit of the previous round (see
    /// [`crate::diagnose::search::Stage::earlier`]), fitted in full beside the scan's best.
    pub earlier: Option<(f64, Vec<f64>)>,
}

impl ProfileProblem<'_> {
    fn fit_at(
        &self,
        g: f64,
        from: &[f64],
        oe: &OeParams,
        data_at: &dyn Fn(f64) -> Result<Vec<Experiment>>,
    ) -> Option<(f64, OeReport, Vec<Experiment>)> {
        let d = data_at(g).ok()?;
        let mut p = from.to_vec();
        p[self.index] = g;
        oe::fit(self.model, &d, &p, oe.clone())
            .ok()
            .filter(|f| f.cost.is_finite())
            .map(|f| (g, f, d))
    }
}

/// The global profile search (see the module documentation). `data_at(g)` is the training
/// data as the model sees it at value `g`.
pub fn search(
    prob: &ProfileProblem,
    data_at: &dyn Fn(f64) -> Result<Vec<Experiment>>,
) -> Result<Profile> {
    let grid = match &prob.scan {
        Some(s) => s.iter().map(|p| p.0).collect(),
        None => thin(&prob.grid, prob.model.is_affine()),
    };
    if grid.is_empty() {
        return Err(Error::TooFewSamples {
            samples: 0,
            params: 1,
        });
    }
    let scan = OeParams {
        max_iterations: 4,
        cost_tolerance: 1e-5,
        ..prob.oe.clone()
    };
    // 1. Scan, continuing the other parameters along the grid.
    let mut curve: Vec<(f64, f64)> = Vec::with_capacity(grid.len() + 4);
    let mut from = prob.start.clone();
    let mut best: Option<(f64, Vec<f64>, f64)> = None;
    if let Some(s) = &prob.scan {
        curve.extend_from_slice(s);
        best = s
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|&(g, c)| (g, prob.start.clone(), c));
    }
    for &g in grid.iter().filter(|_| prob.scan.is_none()) {
        let Some((_, f, _)) = prob.fit_at(g, &from, &scan, data_at) else {
            continue;
        };
        curve.push((g, f.cost));
        if best.as_ref().is_none_or(|b| f.cost < b.2) {
            best = Some((g, f.params.clone(), f.cost));
        }
        from = f.params;
    }
    let Some((g_best, p_best, _)) = best else {
        return Err(Error::TooFewSamples {
            samples: 0,
            params: 1,
        });
    };
    // 2. Refine: full fits at the best grid value and its neighbours, then successive
    //    parabolic interpolation on the bracketing three (the profile has small kinks where
    //    a shifted switch crosses a sample, so one parabola over the grid step is not enough).
    let k = grid.iter().position(|&g| g == g_best).unwrap_or(0);
    let mut fits: Vec<(f64, OeReport, Vec<Experiment>)> = Vec::new();
    for j in [k.wrapping_sub(1), k, k + 1] {
        if let Some(&g) = grid.get(j)
            && let Some(f) = prob.fit_at(g, &p_best, &prob.oe, data_at)
        {
            fits.push(f);
        }
    }
    if let Some((g, from)) = &prob.earlier
        && let Some(f) = prob.fit_at(*g, from, &prob.oe, data_at)
    {
        fits.push(f);
    }
    let h = if grid.len() > 1 {
        (grid[1] - grid[0]).abs()
    } else {
        1.0
    };
    let (first, last) = (grid[0], grid[grid.len() - 1]);
    let mut curvature = None;
    refine(prob, data_at, &mut fits, &mut curvature, h, (first, last));
    // 3. Polish: a bisection around the best fit (steps of a quarter down to a sixteenth of
    //    the grid step), for where the parabola stops at a kink of the profile, then the
    //    parabolic refinement again from the polished bracket.
    let mut step = 0.25 * h;
    for _ in 0..POLISH_LEVELS {
        let Some(b) = fits.iter().min_by(|a, b| a.1.cost.total_cmp(&b.1.cost)) else {
            break;
        };
        let (g0, from, c0) = (b.0, b.1.params.clone(), b.1.cost);
        let mut better = false;
        for g in [g0 - step, g0 + step] {
            if g < first || g > last || fits.iter().any(|f| (f.0 - g).abs() < 1e-3 * h) {
                continue;
            }
            if let Some(f) = prob.fit_at(g, &from, &prob.oe, data_at) {
                better |= f.1.cost < c0;
                fits.push(f);
            }
        }
        if !better {
            step *= 0.5;
        }
    }
    refine(prob, data_at, &mut fits, &mut curvature, h, (first, last));
    let points: Vec<(f64, Vec<f64>)> = fits.iter().map(|f| (f.0, f.1.params.clone())).collect();
    for (g, f, _) in &fits {
        match curve.iter_mut().find(|(x, _)| (x - g).abs() < 1e-12) {
            Some(c) => c.1 = f.cost,
            None => curve.push((*g, f.cost)),
        }
    }
    if let Some(c0) = prob.at_zero.filter(|c| c.is_finite()) {
        curve.push((0.0, c0));
    }
    curve.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (value, fit, data) = fits
        .into_iter()
        .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
        .ok_or(Error::TooFewSamples {
            samples: 0,
            params: 1,
        })?;
    let mut prof = Profile {
        value,
        fit,
        data,
        interval: (value, value),
        std_error: 0.0,
        curve,
        slope: None,
        points,
        curvature,
        step: h,
    };
    prof.set_interval(prob.inflation);
    Ok(prof)
}

impl Profile {
    /// Sets the 95% interval and the standard error with `s^2` inflated by `inflation` (the
    /// residual's autocorrelation): where the profile crosses the threshold
    /// `cost + chi2_1(0.95) s^2 inflation`. Within the refined bracket the local parabola gives
    /// the crossing (linear interpolation of a parabola sampled coarsely would cut it short),
    /// beyond it the curve itself.
    pub fn set_interval(&mut self, inflation: f64) {
        let (value, h) = (self.value, self.step);
        let delta = CHI2_1_95 * self.fit.noise_scale * inflation.max(1.0);
        let threshold = self.fit.cost + delta;
        let curve = &self.curve;
        let (mut lo, mut hi) = interval(curve, value, threshold);
        if let Some(a) = self.curvature {
            let half = (delta / a).sqrt();
            let (first, last) = (
                curve.first().map_or(value, |c| c.0),
                curve.last().map_or(value, |c| c.0),
            );
            // The parabola's crossing when it lies within a grid step of the minimum (the
            // curve has no points between), else the curve's.
            if half < h {
                lo = (value - half).max(first);
                hi = (value + half).min(last);
            }
        }
        self.interval = (lo, hi);
        self.std_error = (hi - lo) / (2.0 * 1.959_963_984_540_054);
        self.slope = valley_slope(&self.points, value, 0.5 * (hi - lo));
    }
}

/// `d theta / d g` from the fits nearest `value - w` below and `value + w` above `value`.
fn valley_slope(points: &[(f64, Vec<f64>)], value: f64, w: f64) -> Option<Vec<f64>> {
    let nearest = |target: f64, below: bool| {
        points
            .iter()
            .filter(|p| if below { p.0 < value } else { p.0 > value })
            .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
    };
    let (a, c) = (nearest(value - w, true)?, nearest(value + w, false)?);
    Some(
        a.1.iter()
            .zip(&c.1)
            .map(|(x, y)| (y - x) / (c.0 - a.0))
            .collect(),
    )
}

/// The grid for the scan: all of it for an exactly simulated model, else every k-th value
/// (at most [`MAX_SCAN_FITS`]).
pub fn thin(grid: &[f64], exact: bool) -> Vec<f64> {
    if exact || grid.len() <= MAX_SCAN_FITS {
        return grid.to_vec();
    }
    let step = grid.len().div_ceil(MAX_SCAN_FITS);
    let mut g: Vec<f64> = grid.iter().copied().step_by(step).collect();
    if let Some(&last) = grid.last()
        && g.last() != Some(&last)
    {
        g.push(last);
    }
    g
}

/// Most successive parabolic steps of the refinement.
const REFINE_STEPS: usize = 8;

type Fits = Vec<(f64, OeReport, Vec<Experiment>)>;

/// Successive parabolic interpolation on the three fits that bracket the least cost (the
/// profile has small kinks where a shifted switch crosses a sample, so one parabola over the
/// grid step is not enough). A best fit without a neighbour on one side gets one there, a
/// grid step `h` away (within `range`), so the bracket is never left open. Sets `curvature`
/// to the last bracket's.
fn refine(
    prob: &ProfileProblem,
    data_at: &dyn Fn(f64) -> Result<Vec<Experiment>>,
    fits: &mut Fits,
    curvature: &mut Option<f64>,
    h: f64,
    (first, last): (f64, f64),
) {
    let mut widened = 0;
    let mut steps = 0;
    while steps < REFINE_STEPS {
        let Some(best) = (0..fits.len()).min_by(|&a, &b| fits[a].1.cost.total_cmp(&fits[b].1.cost))
        else {
            return;
        };
        let Some((i0, i1, i2)) = bracket(fits) else {
            // Open on one side: a fit a grid step beyond the best, where the range allows.
            let g = fits[best].0;
            let has_left = fits.iter().any(|f| f.0 < g);
            let next = if has_left { g + h } else { g - h };
            if widened >= 2 || next < first - 1e-12 || next > last + 1e-12 {
                return;
            }
            widened += 1;
            let from = fits[best].1.params.clone();
            match prob.fit_at(next.clamp(first, last), &from, &prob.oe, data_at) {
                Some(f) => fits.push(f),
                None => return,
            }
            continue;
        };
        steps += 1;
        let (a, b, c) = (&fits[i0], &fits[i1], &fits[i2]);
        *curvature = curv((a.0, a.1.cost), (b.0, b.1.cost), (c.0, c.1.cost));
        let Some(v) = vertex((a.0, a.1.cost), (b.0, b.1.cost), (c.0, c.1.cost)) else {
            return;
        };
        // Converged: the vertex is within a thousandth of the grid step of a fitted value.
        if !(v > a.0 && v < c.0) || fits.iter().any(|f| (f.0 - v).abs() < 1e-3 * h) {
            return;
        }
        let from = b.1.params.clone();
        match prob.fit_at(v, &from, &prob.oe, data_at) {
            Some(f) => fits.push(f),
            None => return,
        }
    }
}

/// Indices `(left, best, right)` of the fits that bracket the least cost (sorted by value):
/// the best and its nearest neighbours on either side.
fn bracket(fits: &[(f64, OeReport, Vec<Experiment>)]) -> Option<(usize, usize, usize)> {
    let best = (0..fits.len()).min_by(|&a, &b| fits[a].1.cost.total_cmp(&fits[b].1.cost))?;
    let g = fits[best].0;
    let left = (0..fits.len())
        .filter(|&i| fits[i].0 < g)
        .max_by(|&a, &b| fits[a].0.total_cmp(&fits[b].0))?;
    let right = (0..fits.len())
        .filter(|&i| fits[i].0 > g)
        .min_by(|&a, &b| fits[a].0.total_cmp(&fits[b].0))?;
    Some((left, best, right))
}

/// The curvature `c''/2` of the parabola through three points (None unless positive).
pub fn curv(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<f64> {
    let d1 = (b.1 - a.1) / (b.0 - a.0);
    let d2 = (c.1 - b.1) / (c.0 - b.0);
    let k = (d2 - d1) / (c.0 - a.0);
    (k > 0.0 && k.is_finite()).then_some(k)
}

/// The abscissa of the minimum of the parabola through three points (None when it opens
/// downwards or is degenerate).
pub fn vertex(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<f64> {
    let d1 = (b.1 - a.1) / (b.0 - a.0);
    let d2 = (c.1 - b.1) / (c.0 - b.0);
    let curv = (d2 - d1) / (c.0 - a.0);
    if !(curv > 0.0) {
        return None;
    }
    let v = 0.5 * (a.0 + b.0) - d1 / (2.0 * curv);
    v.is_finite().then_some(v)
}

/// Where the sorted profile `curve` crosses `threshold` on either side of `at`, by linear
/// interpolation; the curve's ends where it stays below.
pub fn interval(curve: &[(f64, f64)], at: f64, threshold: f64) -> (f64, f64) {
    let k = curve
        .iter()
        .position(|&(g, _)| g >= at - 1e-12)
        .unwrap_or(curve.len().saturating_sub(1));
    let cross = |i: usize, j: usize| {
        let (a, b) = (curve[i], curve[j]);
        if (b.1 - a.1).abs() < 1e-300 {
            return b.0;
        }
        a.0 + (threshold - a.1) * (b.0 - a.0) / (b.1 - a.1)
    };
    let mut lo = curve.first().map_or(at, |c| c.0);
    for i in (0..k).rev() {
        if curve[i].1 > threshold {
            lo = cross(i, i + 1).min(at);
            break;
        }
    }
    let mut hi = curve.last().map_or(at, |c| c.0);
    for i in k + 1..curve.len() {
        if curve[i].1 > threshold {
            hi = cross(i - 1, i).max(at);
            break;
        }
    }
    (lo.min(at), hi.max(at))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_and_interval_of_a_parabola() {
        let f = |g: f64| 3.0 * (g - 1.3) * (g - 1.3) + 10.0;
        let v = vertex((1.0, f(1.0)), (1.2, f(1.2)), (1.5, f(1.5))).unwrap();
        assert!((v - 1.3).abs() < 1e-12);
        let curve: Vec<(f64, f64)> = (0..=30)
            .map(|k| k as f64 * 0.1)
            .map(|g| (g, f(g)))
            .collect();
        // Cost within 3 of the minimum: |g - 1.3| <= 1.
        let (lo, hi) = interval(&curve, 1.3, 13.0);
        // Linear interpolation of a parabola on a 0.1 grid: within 0.01.
        assert!(
            (lo - 0.3).abs() < 0.01 && (hi - 2.3).abs() < 0.01,
            "{lo} {hi}"
        );
        // A profile that never rises enough: the interval is the whole grid.
        let (lo, hi) = interval(&curve, 1.3, 100.0);
        assert_eq!((lo, hi), (0.0, 3.0));
    }
}
