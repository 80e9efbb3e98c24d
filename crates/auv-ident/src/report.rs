//! The identification report of FORMATS.md (`auv ident ... --json FILE`):
//!
//! ```text
//! { "model": "steering",
//!   "params": {"a11": -1.01, ...},
//!   "std_errors": {"a11": 0.004, ...},
//!   "fit_percent": {"v": 98.7, "r": 99.1},
//!   "iterations": [{"cost": ..., "gradient_norm": ..., "step": ...}, ...] }
//! ```
//!
//! Extra keys (`intervals_95`, `mse`, `whiteness`, `termination`, `samples`, `validated_on`,
//! and `at_bound` when a parameter ended at a bound) extend the contract compatibly. Maps keep
//! the model's parameter and channel order.

use crate::oe::{IterationRecord, OeReport, TerminationReason};
use crate::validate::ValidationReport;
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A map that keeps insertion order in JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderedMap<V>(pub Vec<(String, V)>);

impl<V> Default for OrderedMap<V> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<V> OrderedMap<V> {
    /// The value of `key`.
    pub fn get(&self, key: &str) -> Option<&V> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

impl<V: Serialize> Serialize for OrderedMap<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for OrderedMap<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Vis<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Vis<V> {
            type Value = OrderedMap<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = a.next_entry()? {
                    v.push((k, x));
                }
                Ok(OrderedMap(v))
            }
        }
        d.deserialize_map(Vis(std::marker::PhantomData))
    }
}

/// One line of the iteration table in the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationLine {
    /// Cost after the iteration.
    pub cost: f64,
    /// Gradient norm at its start.
    pub gradient_norm: f64,
    /// Step norm.
    pub step: f64,
}

impl From<&IterationRecord> for IterationLine {
    fn from(r: &IterationRecord) -> Self {
        Self {
            cost: r.cost,
            gradient_norm: r.gradient_norm,
            step: r.step,
        }
    }
}

/// Whiteness verdict of one channel in the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WhitenessLine {
    /// Ljung-Box p-value over lags 1..25.
    pub p_value: f64,
    /// Lags outside `+-1.96/sqrt(N)`.
    pub outside_band: usize,
    /// Lags tested.
    pub lags: usize,
    /// Verdict at 5%.
    pub white: bool,
}

/// The identification report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentReport {
    /// Model name.
    pub model: String,
    /// Fitted parameters.
    pub params: OrderedMap<f64>,
    /// Their standard errors.
    pub std_errors: OrderedMap<f64>,
    /// NRMSE fit per output channel, percent (on the validation data when given).
    pub fit_percent: OrderedMap<f64>,
    /// The iteration table.
    pub iterations: Vec<IterationLine>,
    /// 95% confidence intervals `[lo, hi]`.
    #[serde(default)]
    pub intervals_95: OrderedMap<[f64; 2]>,
    /// Mean squared error per channel (validation data when given).
    #[serde(default)]
    pub mse: OrderedMap<f64>,
    /// Residual whiteness per channel.
    #[serde(default)]
    pub whiteness: OrderedMap<WhitenessLine>,
    /// Why the fit stopped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub termination: Option<TerminationReason>,
    /// Number of measurements fitted.
    #[serde(default)]
    pub samples: usize,
    /// `"validation"` when the fit percentages are on held-out data, else `"training"`.
    #[serde(default)]
    pub validated_on: String,
    /// The parameters that ended at one of their bounds (the bound, not the data, set them;
    /// their `std_errors` and `intervals_95` do not hold there). Absent when none did.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub at_bound: Vec<String>,
}

impl IdentReport {
    /// The report of an output-error fit and its validation (`held_out`: the validation was
    /// on data not used to fit).
    pub fn from_oe(oe: &OeReport, validation: &ValidationReport, held_out: bool) -> Self {
        let names = &oe.param_names;
        Self {
            model: oe.model.clone(),
            params: OrderedMap(
                names
                    .iter()
                    .cloned()
                    .zip(oe.params.iter().copied())
                    .collect(),
            ),
            std_errors: OrderedMap(
                names
                    .iter()
                    .cloned()
                    .zip(oe.std_errors.iter().copied())
                    .collect(),
            ),
            fit_percent: OrderedMap(validation.fit_percent()),
            iterations: oe.iterations.iter().map(IterationLine::from).collect(),
            intervals_95: OrderedMap(
                names
                    .iter()
                    .cloned()
                    .zip(oe.ci95.iter().map(|&(a, b)| [a, b]))
                    .collect(),
            ),
            mse: OrderedMap(
                validation
                    .channels
                    .iter()
                    .map(|c| (c.channel.clone(), c.mse))
                    .collect(),
            ),
            whiteness: OrderedMap(
                validation
                    .channels
                    .iter()
                    .map(|c| {
                        (
                            c.channel.clone(),
                            WhitenessLine {
                                p_value: c.whiteness.p_value,
                                outside_band: c.whiteness.outside,
                                lags: c.whiteness.lags,
                                white: c.whiteness.white,
                            },
                        )
                    })
                    .collect(),
            ),
            termination: Some(oe.termination),
            samples: oe.n_residuals,
            validated_on: if held_out { "validation" } else { "training" }.to_string(),
            at_bound: oe.at_bound.clone(),
        }
    }
}
