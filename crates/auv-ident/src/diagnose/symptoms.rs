//! Symptoms: where and how a simulation is wrong, in words and numbers.
//!
//! Per output channel, on the held-out residual `e = y - yhat` of the free-run simulation:
//!
//! - **level**: NRMSE fit and the RMS error against the channel's noise level (an error
//!   within 1.3 times the noise is "at the noise level");
//! - **bias**: the mean error, when above a quarter of the RMS error;
//! - **scale**: the slope of `yhat` on `y` (over- or under-prediction), overall and in the
//!   conditions below, when it is off one by more than 5%;
//! - **lag**: the shift of the simulation that best correlates it with the measurement,
//!   when at least 0.2 s;
//! - **when**: the RMS error in sustained turns (`|r|` above half its 95th percentile),
//!   with large commands (above 70% of the largest), and in the 5 s after a command
//!   reversal, against the rest, when 1.5 times larger;
//! - **correlation** of the error with candidate signals: the states' measurements, the
//!   inputs and their magnitude and sign, `sin psi` and `cos psi`, `u - mean(u)`, `|v|v`,
//!   `|r|r`, `phi`; the three strongest with `|rho| >= 0.3`;
//! - **colour**: the lag-one autocorrelation of the error (near one: a dynamic error, not
//!   noise).

use crate::data::{Experiment, interp_linear};
use crate::diagnose::effect::fmt_num;
use crate::diagnose::wrap::is_actuator;
use crate::validate::nrmse_fit;

/// The symptoms of one output channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSymptoms {
    /// Output channel.
    pub channel: String,
    /// NRMSE fit on the held-out data, percent.
    pub fit_percent: f64,
    /// RMS error, channel units.
    pub rms: f64,
    /// RMS error over the channel's noise level.
    pub rms_over_noise: f64,
    /// Mean error (measured - simulated), channel units.
    pub bias: f64,
    /// Slope of the simulation on the measurement (1: right amplitude; 1.25: over-predicted
    /// by 25%).
    pub scale: f64,
    /// Shift of the simulation that best matches the measurement, s (positive: the
    /// simulation leads).
    pub lag_secs: f64,
    /// Conditions with a larger error: `(condition, RMS ratio inside/outside, scale inside)`.
    pub conditions: Vec<(String, f64, f64)>,
    /// Strongest correlations of the error with candidate signals `(signal, rho)`.
    pub correlations: Vec<(String, f64)>,
    /// Lag-one autocorrelation of the error.
    pub lag1: f64,
}

/// RMS error over the noise above which a channel's error is far from explained.
pub const UNEXPLAINED_RMS_OVER_NOISE: f64 = 3.0;

/// The channels whose error is more than [`UNEXPLAINED_RMS_OVER_NOISE`] times the noise,
/// largest first, in words (`theta 205 times the noise, p 13.8 times`), or `None`.
pub fn unexplained(symptoms: &[ChannelSymptoms]) -> Option<String> {
    let mut far: Vec<&ChannelSymptoms> = symptoms
        .iter()
        .filter(|s| s.rms_over_noise > UNEXPLAINED_RMS_OVER_NOISE)
        .collect();
    far.sort_by(|a, b| b.rms_over_noise.total_cmp(&a.rms_over_noise));
    let words: Vec<String> = far
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let times = if k == 0 { " times the noise" } else { "" };
            format!("{} {:.1}{times}", s.channel, s.rms_over_noise)
        })
        .collect();
    (!words.is_empty()).then(|| words.join(", "))
}

impl ChannelSymptoms {
    /// True when the error is at the noise level with nothing systematic in it.
    pub fn explained(&self) -> bool {
        self.rms_over_noise < 1.3 && self.correlations.is_empty() && self.conditions.is_empty()
    }

    /// The symptoms in one sentence.
    pub fn sentence(&self) -> String {
        let c = &self.channel;
        let mut parts = Vec::new();
        if self.rms_over_noise < 1.3 {
            parts.push(format!(
                "error at the noise level (RMS {:.2} times the noise)",
                self.rms_over_noise
            ));
        } else {
            parts.push(format!(
                "RMS error {} ({:.1} times the noise)",
                fmt_num(self.rms),
                self.rms_over_noise
            ));
        }
        if (self.scale - 1.0).abs() > 0.05 {
            parts.push(scale_words(c, self.scale, ""));
        }
        if self.bias.abs() > 0.25 * self.rms && self.rms_over_noise >= 1.3 {
            parts.push(format!(
                "simulation biased by {} ({:.0}% of its RMS error)",
                fmt_num(-self.bias),
                100.0 * self.bias.abs() / self.rms
            ));
        }
        if self.lag_secs.abs() >= 0.2 {
            parts.push(format!(
                "the simulation {} the measurement by {:.1} s",
                if self.lag_secs > 0.0 { "leads" } else { "lags" },
                self.lag_secs.abs()
            ));
        }
        for (cond, ratio, scale) in &self.conditions {
            let mut s = format!("error {ratio:.1}x larger {cond}");
            if (scale - 1.0).abs() > 0.05 {
                s = format!("{}; {s}", scale_words(c, *scale, cond));
            }
            parts.push(s);
        }
        if !self.correlations.is_empty() {
            let list: Vec<String> = self
                .correlations
                .iter()
                .map(|(n, r)| format!("{n} (rho = {r:.2})"))
                .collect();
            parts.push(format!("error correlates with {}", list.join(", ")));
        }
        if self.lag1 > 0.8 && self.rms_over_noise >= 1.3 {
            parts.push(format!(
                "coloured (lag-one autocorrelation {:.2}: a dynamic error, not noise)",
                self.lag1
            ));
        }
        format!("{c} (fit {:.1}%): {}", self.fit_percent, parts.join("; "))
    }
}

fn scale_words(c: &str, scale: f64, cond: &str) -> String {
    let sp = if cond.is_empty() {
        String::new()
    } else {
        format!(" {cond}")
    };
    if scale > 1.0 {
        format!("{c} over-predicted by {:.0}%{sp}", 100.0 * (scale - 1.0))
    } else {
        format!("{c} under-predicted by {:.0}%{sp}", 100.0 * (1.0 - scale))
    }
}

/// Noise level of a sampled channel, robust to the signal's own curvature: the residual of
/// each sample against the line through its two neighbours (as
/// [`crate::oe::data_noise_std`]), scaled by its white-noise variance `1 + a^2 + b^2`, and
/// the median absolute value of that turned into a standard deviation (`1.4826 MAD`). The
/// plain RMS of those residuals counts the curvature of every transient as noise; the median
/// ignores the transients as long as they cover less than half of the record.
pub fn robust_noise_std(t: &[f64], y: &[f64]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(_, v)| v.is_finite())
        .map(|(&t, &v)| (t, v))
        .collect();
    if pts.len() < 5 {
        return None;
    }
    let mut e: Vec<f64> = pts
        .windows(3)
        .map(|w| {
            let b = (w[1].0 - w[0].0) / (w[2].0 - w[0].0);
            let a = 1.0 - b;
            ((w[1].1 - (a * w[0].1 + b * w[2].1)) / (1.0 + a * a + b * b).sqrt()).abs()
        })
        .collect();
    e.sort_by(f64::total_cmp);
    Some(1.4826 * e[e.len() / 2])
}

/// `n (1 - rho) / (1 + rho)`: the number of independent samples in `n` samples of an AR(1)
/// series with lag-one autocorrelation `rho` (clamped to `[0, 0.99]`).
pub fn effective_samples(n: usize, lag1: f64) -> f64 {
    let r = lag1.clamp(0.0, 0.99);
    n as f64 * (1.0 - r) / (1.0 + r)
}

/// Pearson correlation over pairs where both are finite (0 when undefined).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    if pairs.len() < 3 {
        return 0.0;
    }
    let n = pairs.len() as f64;
    let (ma, mb) = pairs
        .iter()
        .fold((0.0, 0.0), |(s, t), (x, y)| (s + x / n, t + y / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in &pairs {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// Lag-one autocorrelation of a series (pooled over segments, missing values skipped).
pub fn lag_one(segments: &[Vec<f64>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for s in segments {
        let v: Vec<f64> = s.iter().copied().filter(|x| x.is_finite()).collect();
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        for w in v.windows(2) {
            num += (w[0] - m) * (w[1] - m);
        }
        den += v.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
    }
    if den > 0.0 { num / den } else { 0.0 }
}

/// Candidate signals of one experiment, by name, sampled like the experiment.
fn signals(e: &Experiment, inputs: &[String], u_mean: Option<f64>) -> Vec<(String, Vec<f64>)> {
    let mut out = Vec::new();
    for name in ["u", "v", "w", "p", "q", "r", "phi", "theta"] {
        if let Some(c) = e.channel(name) {
            if name == "u" {
                let m = u_mean.unwrap_or(0.0);
                out.push(("u - mean(u)".to_string(), c.iter().map(|x| x - m).collect()));
            } else {
                out.push((name.to_string(), c.to_vec()));
            }
            if matches!(name, "v" | "r" | "w" | "q") {
                out.push((
                    format!("|{name}|{name}"),
                    c.iter().map(|x| x * x.abs()).collect(),
                ));
            }
        }
    }
    if let Some(psi) = e.channel("psi") {
        out.push(("sin psi".to_string(), psi.iter().map(|x| x.sin()).collect()));
        out.push(("cos psi".to_string(), psi.iter().map(|x| x.cos()).collect()));
    }
    for i in inputs.iter().filter(|n| is_actuator(n)) {
        if let Ok(c) = e.held_input(&e.name, i) {
            out.push((format!("|{i}|"), c.iter().map(|x| x.abs()).collect()));
            out.push((format!("sign({i})"), c.iter().map(|x| x.signum()).collect()));
            out.push((i.clone(), c));
        }
    }
    out
}

fn rms(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    (f.iter().map(|x| x * x).sum::<f64>() / f.len().max(1) as f64).sqrt()
}

/// Slope of `yhat` on `y` (through the means).
fn slope(y: &[f64], yhat: &[f64]) -> f64 {
    let pairs: Vec<(f64, f64)> = y
        .iter()
        .zip(yhat)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pairs.len().max(1) as f64;
    let (my, mh) = pairs
        .iter()
        .fold((0.0, 0.0), |(s, t), (a, b)| (s + a / n, t + b / n));
    let (mut syh, mut syy) = (0.0, 0.0);
    for (a, b) in &pairs {
        syh += (a - my) * (b - mh);
        syy += (a - my) * (a - my);
    }
    if syy > 0.0 { syh / syy } else { 1.0 }
}

/// The symptoms of every output channel: `outputs[c]` measured in `data` against the
/// simulated `sim_outputs[exp][c]`; `inputs` are the model's input names.
pub fn channel_symptoms(
    outputs: &[String],
    inputs: &[String],
    data: &[Experiment],
    sim_outputs: &[Vec<Vec<f64>>],
) -> Vec<ChannelSymptoms> {
    let u_all: Vec<f64> = data
        .iter()
        .filter_map(|e| e.channel("u"))
        .flat_map(|c| c.iter().copied().filter(|x| x.is_finite()))
        .collect();
    let u_mean = (!u_all.is_empty()).then(|| u_all.iter().sum::<f64>() / u_all.len() as f64);
    let sigs: Vec<Vec<(String, Vec<f64>)>> =
        data.iter().map(|e| signals(e, inputs, u_mean)).collect();
    let mut out = Vec::new();
    for (c, name) in outputs.iter().enumerate() {
        if data.iter().all(|e| e.channel(name).is_none()) {
            continue;
        }
        let (mut y, mut yh, mut res, mut segs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut noise_acc, mut noise_n) = (0.0, 0usize);
        let mut best_lag = (0.0, f64::NEG_INFINITY);
        let mut lag_scores: Vec<(f64, f64)> = (-30..=30).map(|k| (k as f64 * 0.1, 0.0)).collect();
        for (k, e) in data.iter().enumerate() {
            let m = e
                .channel(name)
                .map(|v| v.to_vec())
                .unwrap_or_else(|| vec![f64::NAN; e.len()]);
            let s = &sim_outputs[k][c];
            let r: Vec<f64> = m.iter().zip(s).map(|(a, b)| a - b).collect();
            if let Some(sd) = robust_noise_std(e.t(), &m) {
                let n = m.iter().filter(|v| v.is_finite()).count();
                noise_acc += sd * sd * n as f64;
                noise_n += n;
            }
            for (shift, score) in lag_scores.iter_mut() {
                let tq: Vec<f64> = e.t().iter().map(|t| t - *shift).collect();
                let shifted = interp_linear(e.t(), s, &tq);
                *score += pearson(&m, &shifted) * m.len() as f64;
            }
            y.extend(m);
            yh.extend(s.iter().copied());
            segs.push(r.clone());
            res.extend(r);
        }
        for &(shift, score) in &lag_scores {
            if score > best_lag.1 + 1e-9 * score.abs() {
                best_lag = (shift, score);
            }
        }
        let zero = lag_scores[30].1;
        let lag_secs = if best_lag.1 > zero * (1.0 + 1e-4) {
            best_lag.0
        } else {
            0.0
        };
        let noise = if noise_n > 0 {
            (noise_acc / noise_n as f64).sqrt()
        } else {
            0.0
        };
        let e_rms = rms(&res);
        let valid: Vec<f64> = res.iter().copied().filter(|x| x.is_finite()).collect();
        let bias = valid.iter().sum::<f64>() / valid.len().max(1) as f64;
        // Conditions.
        let mut conditions = Vec::new();
        let pooled = |name: &str| -> Option<Vec<f64>> {
            let mut v = Vec::new();
            for s in &sigs {
                let (_, c) = s.iter().find(|(n, _)| n == name)?;
                v.extend(c.iter().copied());
            }
            Some(v)
        };
        let mut masks: Vec<(String, Vec<bool>)> = Vec::new();
        if let Some(r) = pooled("r") {
            let mut a: Vec<f64> = r
                .iter()
                .filter(|x| x.is_finite())
                .map(|x| x.abs())
                .collect();
            a.sort_by(f64::total_cmp);
            if !a.is_empty() {
                let thr = 0.5 * a[(a.len() * 95 / 100).min(a.len() - 1)];
                masks.push((
                    format!("in sustained turns (|r| > {} rad/s)", fmt_num(thr)),
                    r.iter().map(|x| x.abs() > thr).collect(),
                ));
            }
        }
        if let Some(i) = inputs.iter().find(|n| is_actuator(n))
            && let Some(cmd) = pooled(i)
        {
            let m = cmd.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            masks.push((
                format!("with large commands (|{i}| > {})", fmt_num(0.7 * m)),
                cmd.iter().map(|x| x.abs() > 0.7 * m && m > 0.0).collect(),
            ));
            let mut after = Vec::with_capacity(cmd.len());
            for e in data {
                let c = e
                    .held_input(&e.name, i)
                    .unwrap_or_else(|_| vec![0.0; e.len()]);
                let t = e.t();
                let mut last_rev = f64::NEG_INFINITY;
                let mut prev_sign = 0.0;
                for k in 0..c.len() {
                    let s = c[k].signum();
                    if c[k] != 0.0 && prev_sign != 0.0 && s != prev_sign {
                        last_rev = t[k];
                    }
                    if c[k] != 0.0 {
                        prev_sign = s;
                    }
                    after.push(t[k] - last_rev <= 5.0);
                }
            }
            masks.push((format!("in the 5 s after a reversal of {i}"), after));
        }
        for (label, mask) in masks {
            let inside: Vec<f64> = res
                .iter()
                .zip(&mask)
                .filter(|(_, m)| **m)
                .map(|(r, _)| *r)
                .collect();
            let outside: Vec<f64> = res
                .iter()
                .zip(&mask)
                .filter(|(_, m)| !**m)
                .map(|(r, _)| *r)
                .collect();
            let fi =
                inside.iter().filter(|x| x.is_finite()).count() as f64 / valid.len().max(1) as f64;
            if !(0.05..=0.95).contains(&fi) {
                continue;
            }
            let ratio = rms(&inside) / rms(&outside).max(1e-300);
            if ratio >= 1.5 && e_rms > 1.3 * noise {
                let yi: Vec<f64> = y
                    .iter()
                    .zip(&mask)
                    .filter(|(_, m)| **m)
                    .map(|(a, _)| *a)
                    .collect();
                let hi: Vec<f64> = yh
                    .iter()
                    .zip(&mask)
                    .filter(|(_, m)| **m)
                    .map(|(a, _)| *a)
                    .collect();
                conditions.push((label, ratio, slope(&yi, &hi)));
            }
        }
        // Correlations.
        let mut corr: Vec<(String, f64)> = Vec::new();
        if e_rms > 1.3 * noise {
            let names: Vec<String> = sigs
                .first()
                .map(|s| s.iter().map(|(n, _)| n.clone()).collect())
                .unwrap_or_default();
            for n in names {
                if n == *name {
                    continue;
                }
                if let Some(v) = pooled(&n) {
                    let rho = pearson(&res, &v);
                    if rho.abs() >= 0.3 {
                        corr.push((n, rho));
                    }
                }
            }
            corr.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            corr.truncate(3);
        }
        out.push(ChannelSymptoms {
            channel: name.clone(),
            fit_percent: nrmse_fit(&y, &yh),
            rms: e_rms,
            rms_over_noise: if noise > 0.0 {
                e_rms / noise
            } else {
                f64::INFINITY
            },
            bias,
            scale: slope(&y, &yh),
            lag_secs,
            conditions,
            correlations: corr,
            lag1: lag_one(&segs),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(name: &str, rms_over_noise: f64) -> ChannelSymptoms {
        ChannelSymptoms {
            channel: name.into(),
            fit_percent: 50.0,
            rms: rms_over_noise,
            rms_over_noise,
            bias: 0.0,
            scale: 1.0,
            lag_secs: 0.0,
            conditions: Vec::new(),
            correlations: Vec::new(),
            lag1: 0.0,
        }
    }

    /// Channels more than three times the noise are listed, largest first; at 3.0 or below
    /// the model is not said to miss anything.
    #[test]
    fn the_channels_far_above_the_noise_are_named_largest_first() {
        let s = [
            channel("u", 1.1),
            channel("theta", 205.1),
            channel("p", 13.8),
        ];
        assert_eq!(
            unexplained(&s).as_deref(),
            Some("theta 205.1 times the noise, p 13.8")
        );
        assert_eq!(unexplained(&[channel("u", 3.0), channel("v", 0.9)]), None);
    }
}
