//! The diagnosis report of FORMATS.md (`auv diagnose ... --json FILE`) and its terminal
//! rendering:
//!
//! ```text
//! { "model": "steering",
//!   "nominal":  {"params": {...}, "fit_percent": {"v": 91.0, "r": 90.4}},
//!   "symptoms": ["r over-predicted by 25% in sustained turns; ...", ...],
//!   "findings": [ { "effect": "surge_speed_variation", "evidence": "...",
//!                   "params": {...}, "validation_fit_gain": {"v": 6.9, "r": 8.2} } ],
//!   "extended": {"params": {...}, "fit_percent": {"v": 98.0, "r": 98.6}} }
//! ```
//!
//! Compatible extensions of FORMATS.md: a finding of an effect on one actuator names it
//! (`"actuator": "delta_r"`) and says in words what it found (`"description"`); findings and
//! models carry standard errors and 95% intervals of their parameters; each model carries
//! the result of its plausibility checks. Readers that ignore these keep working.
//!
//! Maps keep the model's parameter and channel order. `validation_fit_gain` of a finding is
//! the gain of its round (over the model before it), so the gains of all findings add up to
//! `extended.fit_percent - nominal.fit_percent`.

use super::effect::fmt_num;
use super::plausibility::Plausibility;
use super::search::{Candidate, Fitted, Outcome, Stage};
use super::{Diagnosis, round_gain};
use crate::report::OrderedMap;
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// The physical checks of a model in the report.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlausibilityLine {
    /// No violation.
    pub passed: bool,
    /// The violations, in words and numbers.
    #[serde(default)]
    pub problems: Vec<String>,
    /// What the checks found and accepted, in words (a physical instability).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl From<&Plausibility> for PlausibilityLine {
    fn from(p: &Plausibility) -> Self {
        Self {
            passed: p.passed,
            problems: p.problems.clone(),
            notes: p.notes.clone(),
        }
    }
}

/// Parameters and held-out fit of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// Parameter values by name, model order.
    pub params: OrderedMap<f64>,
    /// NRMSE fit on the held-out data, percent, per output channel.
    pub fit_percent: OrderedMap<f64>,
    /// Standard errors of the parameters (the profile's for a profiled one).
    #[serde(default)]
    pub std_errors: OrderedMap<f64>,
    /// 95% intervals `[lo, hi]` of the parameters.
    #[serde(default)]
    pub intervals_95: OrderedMap<[f64; 2]>,
    /// The plausibility checks of the fit.
    #[serde(default)]
    pub plausibility: PlausibilityLine,
    /// Noise standard deviation per output channel that the reported fit is weighted by: in
    /// each channel the smaller of its training residuals' level and the data's estimate (the
    /// search's weights); the search's weights throughout where that changes none by more
    /// than 5 % or the refit failed. Units of the channel.
    #[serde(default)]
    pub noise_levels: OrderedMap<f64>,
}

impl ModelSummary {
    /// The summary of a stage; `profiled` gives `(name, standard error, interval)` of the
    /// profiled parameters.
    pub fn of(stage: &Stage, profiled: &[(String, f64, (f64, f64))]) -> Self {
        let f = &stage.fit;
        let names = &f.param_names;
        let lookup = |n: &str| profiled.iter().find(|p| p.0 == n);
        Self {
            params: OrderedMap(
                names
                    .iter()
                    .cloned()
                    .zip(f.params.iter().copied())
                    .collect(),
            ),
            fit_percent: OrderedMap(stage.held.fit_percent.clone()),
            std_errors: OrderedMap(
                names
                    .iter()
                    .zip(&f.std_errors)
                    .map(|(n, s)| (n.clone(), lookup(n).map_or(*s, |p| p.1)))
                    .collect(),
            ),
            intervals_95: OrderedMap(
                names
                    .iter()
                    .zip(&f.ci95)
                    .map(|(n, c)| {
                        let c = lookup(n).map_or(*c, |p| p.2);
                        (n.clone(), [c.0, c.1])
                    })
                    .collect(),
            ),
            plausibility: (&stage.plausibility).into(),
            noise_levels: OrderedMap(Vec::new()),
        }
    }
}

/// A named cause with its evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// Effect name (FORMATS.md).
    pub effect: String,
    /// The actuator input an effect on one actuator acts on (`delta_r`, `n`, `thr3`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<String>,
    /// The finding in words and numbers ("rudder zero offset +1.50 deg").
    #[serde(default)]
    pub description: String,
    /// The evidence in words and numbers.
    pub evidence: String,
    /// The effect's own fitted parameters.
    pub params: OrderedMap<f64>,
    /// Their standard errors.
    #[serde(default)]
    pub std_errors: OrderedMap<f64>,
    /// Their 95% intervals `[lo, hi]` (a profiled parameter's from its profile).
    #[serde(default)]
    pub intervals_95: OrderedMap<[f64; 2]>,
    /// Held-out fit gain of this round, percentage points per channel.
    pub validation_fit_gain: OrderedMap<f64>,
    /// Another effect the data cannot tell apart from this one, with their parameter
    /// correlation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confounded_with: Option<Confounded>,
}

/// An effect confounded with a finding: the data fits both equally well.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Confounded {
    /// Effect name.
    pub effect: String,
    /// Its actuator, for an effect on one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<String>,
    /// Its parameters when fitted in place of the finding.
    pub params: OrderedMap<f64>,
    /// Correlation of the two effects' first parameters when fitted together (when both
    /// are free there; a profiled one is not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation: Option<f64>,
}

/// The diagnosis report (FORMATS.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnosisReport {
    /// Nominal model name.
    pub model: String,
    /// The nominal model.
    pub nominal: ModelSummary,
    /// Symptoms in words and numbers.
    pub symptoms: Vec<String>,
    /// Significant effects, strongest first (in the order they were accepted).
    pub findings: Vec<Finding>,
    /// The extended model (the nominal one when nothing was found).
    pub extended: ModelSummary,
}

impl DiagnosisReport {
    /// Names of the findings, in order.
    pub fn effects(&self) -> Vec<&str> {
        self.findings.iter().map(|f| f.effect.as_str()).collect()
    }
}

/// The evidence sentence of a fitted candidate.
pub fn evidence(f: &Fitted) -> String {
    let gains: Vec<String> = f
        .gain
        .iter()
        .map(|(c, g)| format!("{g:+.2} pp {c}"))
        .collect();
    format!(
        "held-out fit {}; held-out cost {:+.1}%; BIC {:+.1}, AIC {:+.1} for {} added parameter{}; signature: {}",
        gains.join(", "),
        -100.0 * f.cost_reduction,
        f.delta_bic,
        f.delta_aic,
        f.own.len(),
        if f.own.len() == 1 { "" } else { "s" },
        f.signature.text
    )
}

/// The finding of an accepted candidate.
pub fn finding(c: &Candidate, f: &Fitted) -> Finding {
    Finding {
        effect: c.effect.to_string(),
        actuator: c.actuator.clone(),
        description: f.description.clone(),
        evidence: evidence(f),
        params: OrderedMap(f.own.iter().map(|(n, v, _)| (n.clone(), *v)).collect()),
        std_errors: OrderedMap(f.own.iter().map(|(n, _, s)| (n.clone(), *s)).collect()),
        intervals_95: OrderedMap(
            f.own
                .iter()
                .zip(&f.intervals)
                .map(|((n, _, _), i)| (n.clone(), [i.0, i.1]))
                .collect(),
        ),
        validation_fit_gain: OrderedMap(f.gain.clone()),
        confounded_with: None,
    }
}

impl Diagnosis {
    /// The terminal report: symptoms, candidates per round, findings with evidence and
    /// parameters, and the fit before and after per channel.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let r = &self.report;
        let _ = writeln!(s, "diagnosis of the `{}` model", r.model);
        let _ = writeln!(
            s,
            "  held-out data: {} experiment(s), {} samples{}",
            self.validation_data.len(),
            self.validation_data.iter().map(|e| e.len()).sum::<usize>(),
            if self.held_out { "" } else { " (NOT held out)" }
        );
        let noise: Vec<String> = self
            .noise
            .iter()
            .map(|(c, v)| format!("{c} {}", fmt_num(*v)))
            .collect();
        let _ = writeln!(s, "  noise levels (weights): {}", noise.join(", "));
        for (which, m) in [("nominal", &r.nominal), ("extended", &r.extended)] {
            let own: Vec<String> = m
                .noise_levels
                .0
                .iter()
                .map(|(c, v)| format!("{c} {}", fmt_num(*v)))
                .collect();
            if !own.is_empty() && m.noise_levels.0 != self.noise {
                let _ = writeln!(
                    s,
                    "  {which} fit reported at its residuals' noise levels: {}",
                    own.join(", ")
                );
            }
        }
        let _ = writeln!(s, "\nsymptoms");
        for sym in &r.symptoms {
            let _ = writeln!(s, "  - {sym}");
        }
        for (k, round) in self.rounds.iter().enumerate() {
            if round.candidates.is_empty() {
                continue;
            }
            let base = if round.accepted_before.is_empty() {
                "nominal".to_string()
            } else {
                let names: Vec<String> = round
                    .accepted_before
                    .iter()
                    .map(|l| l.to_string())
                    .collect();
                format!("nominal + {}", names.join(" + "))
            };
            let _ = writeln!(
                s,
                "\nround {} (against {base}; {:.2} s)",
                k + 1,
                round.seconds
            );
            let _ = writeln!(
                s,
                "  {:<22} {:>9} {:>9} {:>8}  {:<5} {:>7}  verdict",
                "candidate", "d cost", "best gain", "dBIC", "sign.", "time"
            );
            for c in &round.candidates {
                let label = c.label().to_string();
                match &c.outcome {
                    Outcome::NotApplicable(why) => {
                        let _ = writeln!(s, "  {label:<22} not applicable: {why}");
                    }
                    Outcome::Failed(e) => {
                        let _ = writeln!(s, "  {label:<22} fit failed: {e}");
                    }
                    Outcome::Screened(why) => {
                        let _ = writeln!(s, "  {label:<22} screened out: {why}");
                    }
                    Outcome::Fitted(f) => {
                        let best = f.gain.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
                        let verdict = if round.accepted.as_ref() == Some(&c.label()) {
                            "ACCEPTED".to_string()
                        } else if f.significant {
                            "significant, weaker".to_string()
                        } else {
                            format!("dropped: {}", f.failed.join("; "))
                        };
                        let _ = writeln!(
                            s,
                            "  {:<22} {:>8.1}% {:>6.2} pp {:>8.1}  {:<5} {:>6.2}s  {verdict}",
                            label,
                            -100.0 * f.cost_reduction,
                            best,
                            f.delta_bic,
                            if f.signature.passed { "yes" } else { "no" },
                            c.seconds
                        );
                    }
                }
            }
            if let Some(d) = &round.dropped {
                let _ = writeln!(
                    s,
                    "  then {} dropped: beside the measured effect, keeping it changes the BIC by {:+.1} and the held-out cost by {:+.1}% (no evidence left)",
                    d.label,
                    d.delta_bic,
                    -100.0 * d.cost_reduction
                );
            }
        }
        let _ = writeln!(s, "\nfindings");
        if r.findings.is_empty() {
            let far = self
                .rounds
                .first()
                .and_then(|round| super::symptoms::unexplained(&round.symptoms));
            match far {
                None => {
                    let _ = writeln!(s, "  none: the {} model explains the data", r.model);
                }
                Some(far) => {
                    let _ = writeln!(
                        s,
                        "  none named, but the {} model does not explain the data ({far}): the cause is not among the candidates",
                        r.model
                    );
                }
            }
        }
        for (k, f) in r.findings.iter().enumerate() {
            let on = f
                .actuator
                .as_ref()
                .map(|a| format!(" ({})", super::actuator_words(a)))
                .unwrap_or_default();
            let _ = writeln!(s, "  {}. {}{on}: {}", k + 1, f.effect, f.description);
            if let Some(c) = &f.confounded_with {
                let on = c
                    .actuator
                    .as_ref()
                    .map(|a| format!(" on the {}", super::actuator_words(a)))
                    .unwrap_or_default();
                let corr = c
                    .correlation
                    .map(|r| format!(" (parameter correlation {r:+.3})"))
                    .unwrap_or_default();
                let _ = writeln!(
                    s,
                    "     CONFOUNDED with {}{on}: the data cannot tell them apart{corr}",
                    c.effect
                );
            }
            let p: Vec<String> = f
                .params
                .0
                .iter()
                .map(|(n, v)| format!("{n} = {}", fmt_num(*v)))
                .collect();
            let _ = writeln!(s, "     parameters: {}", p.join(", "));
            let _ = writeln!(s, "     evidence: {}", f.evidence);
        }
        let _ = writeln!(s, "\nheld-out fit, percent");
        let _ = writeln!(
            s,
            "  {:<8} {:>9} {:>9} {:>8}",
            "channel", "nominal", "extended", "gain"
        );
        for (c, g) in round_gain(&r.nominal.fit_percent.0, &r.extended.fit_percent.0) {
            let n = r.nominal.fit_percent.get(&c).copied().unwrap_or(f64::NAN);
            let e = r.extended.fit_percent.get(&c).copied().unwrap_or(f64::NAN);
            let _ = writeln!(s, "  {c:<8} {n:>9.2} {e:>9.2} {g:>+8.2}");
        }
        let _ = writeln!(s, "\nextended model parameters");
        for (n, v) in &r.extended.params.0 {
            let _ = writeln!(s, "  {n:<10} {}", fmt_num(*v));
        }
        let _ = writeln!(s, "\n(diagnosis took {:.2} s)", self.seconds);
        s
    }
}
