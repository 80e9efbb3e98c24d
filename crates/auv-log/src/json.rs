//! JSON messages (the project's own MCAP, `auv run -o x.mcap`, and other JSON-encoded MCAP
//! channels): fields by path, checked against the channel's JSON schema where it lists
//! `properties`.

use crate::msg::{PathError, Want};
use serde_json::Value;

/// A field path as (name, array index) segments.
type Segments = Vec<(String, Option<usize>)>;

/// The wanted paths of a JSON channel.
#[derive(Debug, Clone)]
pub struct JsonPlan {
    paths: Vec<(Segments, Want)>,
    unit_ns: i64,
}

fn segments(path: &str) -> Option<Segments> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, idx) = match part.find('[') {
            Some(b) => (
                part.get(..b)?,
                Some(part.get(b + 1..)?.strip_suffix(']')?.parse().ok()?),
            ),
            None => (part, None),
        };
        if name.is_empty() {
            return None;
        }
        out.push((name.to_string(), idx));
    }
    Some(out)
}

/// The names under `properties` of a JSON schema object, if it lists them.
fn properties(schema: &Value) -> Option<Vec<String>> {
    schema
        .get("properties")
        .and_then(Value::as_object)
        .map(|o| o.keys().cloned().collect())
}

impl JsonPlan {
    /// The plan for `wants`, checked against `schema` (JSON schema text; an empty or
    /// unparsable schema checks nothing, and a missing field then reads as NaN). A stamp
    /// given as a plain number is in units of `unit_ns` nanoseconds.
    pub fn compile(
        wants: &[(String, Want)],
        schema: &[u8],
        unit_ns: i64,
    ) -> Result<Self, PathError> {
        let schema: Option<Value> = serde_json::from_slice(schema).ok();
        let mut paths = Vec::new();
        for (i, (p, w)) in wants.iter().enumerate() {
            let segs = segments(p).ok_or_else(|| PathError {
                want: i,
                detail: format!("`{p}` is not a field path"),
                known: Vec::new(),
            })?;
            if let Some(s) = &schema {
                let mut node = s;
                for (name, idx) in &segs {
                    let Some(props) = properties(node) else { break };
                    let Some(next) = node.get("properties").and_then(|o| o.get(name)) else {
                        return Err(PathError {
                            want: i,
                            detail: format!("has no field `{p}`"),
                            known: props,
                        });
                    };
                    node = next;
                    if idx.is_some() {
                        match node.get("items") {
                            Some(items) => node = items,
                            None => break,
                        }
                    }
                }
            }
            paths.push((segs, *w));
        }
        Ok(Self { paths, unit_ns })
    }

    /// Stamps come out in ns (a plain number is scaled by the unit when decoded).
    pub fn raw_time(&self, _i: usize) -> bool {
        false
    }

    /// Decodes one JSON message into the slots (NaN for a missing or `null` number).
    pub fn decode(&self, data: &[u8], nums: &mut [f64], times: &mut [i64]) -> Result<(), String> {
        let v: Value = serde_json::from_slice(data).map_err(|e| format!("not JSON: {e}"))?;
        for (i, (segs, want)) in self.paths.iter().enumerate() {
            let mut node = Some(&v);
            for (name, idx) in segs {
                node = node.and_then(|n| n.get(name));
                if let Some(k) = idx {
                    node = node.and_then(|n| n.get(*k));
                }
            }
            match want {
                Want::Number => {
                    if let Some(slot) = nums.get_mut(i) {
                        *slot = match node {
                            Some(Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN),
                            Some(Value::Bool(b)) => f64::from(u8::from(*b)),
                            _ => f64::NAN,
                        };
                    }
                }
                Want::Time => {
                    let ns = match node {
                        // A stamp object {sec, nsec} / {sec, nanosec}.
                        Some(Value::Object(o)) => {
                            let sec = o.get("sec").and_then(Value::as_i64);
                            let ns = o
                                .get("nsec")
                                .or_else(|| o.get("nanosec"))
                                .and_then(Value::as_i64);
                            match (sec, ns) {
                                (Some(s), Some(n)) => {
                                    s.saturating_mul(1_000_000_000).saturating_add(n)
                                }
                                _ => return Err(format!("field {i} is not a time stamp")),
                            }
                        }
                        Some(Value::Number(n)) => n
                            .as_i64()
                            .ok_or_else(|| format!("time stamp {n} is not an integer"))?
                            .saturating_mul(self.unit_ns),
                        _ => return Err("the message has no time stamp field".into()),
                    };
                    if let Some(slot) = times.get_mut(i) {
                        *slot = ns;
                    }
                }
            }
        }
        Ok(())
    }
}
