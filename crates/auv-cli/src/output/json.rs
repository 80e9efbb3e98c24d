//! JSON reports with non-finite numbers made explicit. JSON has no NaN or infinity: a
//! non-finite number is written as `null`, and the report gets a top-level `non_finite` list
//! naming each one, `{"path": "params.a11", "value": "NaN"}` (`"inf"`, `"-inf"`), so that
//! `null` is never a silent NaN. The file parses with Python's `json` and with `serde_json`.
//!
//! The mechanism is serialisation-level: a probe serializer walks any `Serialize` value and
//! records the path of every non-finite `f32`/`f64`, so a field added to a report later is
//! covered without touching this module.

use serde::Serialize;
use serde::ser::{self, Impossible};
use std::fmt;

/// A non-finite number found in a report: its dotted path and value.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    /// Dotted path (`params.a11`, `iterations[3].cost`).
    pub path: String,
    /// The value (NaN or an infinity).
    pub value: f64,
}

impl NonFinite {
    fn spelled(&self) -> &'static str {
        if self.value.is_nan() {
            "NaN"
        } else if self.value > 0.0 {
            "inf"
        } else {
            "-inf"
        }
    }
}

/// `value` as pretty JSON (with a final newline), non-finite numbers written as `null` and
/// listed under `non_finite` (when `value` is a JSON object); also returns that list, for a
/// note on the terminal.
pub fn to_report_json<T: Serialize>(value: &T) -> anyhow::Result<(String, Vec<NonFinite>)> {
    let found = non_finite(value);
    let mut v = serde_json::to_value(value)?;
    if !found.is_empty()
        && let serde_json::Value::Object(map) = &mut v
    {
        let list: Vec<serde_json::Value> = found
            .iter()
            .map(|f| serde_json::json!({"path": f.path, "value": f.spelled()}))
            .collect();
        map.insert("non_finite".into(), serde_json::Value::Array(list));
    }
    let mut text = serde_json::to_string_pretty(&v)?;
    text.push('\n');
    Ok((text, found))
}

/// The note printed when a report holds non-finite numbers.
pub fn note(file: &std::path::Path, found: &[NonFinite]) -> Option<String> {
    if found.is_empty() {
        return None;
    }
    let names: Vec<String> = found
        .iter()
        .take(5)
        .map(|f| format!("{} = {}", f.path, f.spelled()))
        .collect();
    let more = if found.len() > 5 {
        format!(" and {} more", found.len() - 5)
    } else {
        String::new()
    };
    Some(format!(
        "note: {} holds {} non-finite number(s), written as null and listed under `non_finite`: {}{more}",
        file.display(),
        found.len(),
        names.join(", ")
    ))
}

/// The non-finite numbers in `value`, by path.
pub fn non_finite<T: Serialize + ?Sized>(value: &T) -> Vec<NonFinite> {
    let mut found = Vec::new();
    let _ = value.serialize(Probe {
        path: String::new(),
        found: &mut found,
    });
    found
}

/// The probe's error (never produced: the probe accepts everything).
#[derive(Debug)]
pub struct ProbeError;

impl fmt::Display for ProbeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("probe")
    }
}

impl std::error::Error for ProbeError {}

impl ser::Error for ProbeError {
    fn custom<T: fmt::Display>(_: T) -> Self {
        ProbeError
    }
}

/// Walks a value, recording the path of every non-finite float.
struct Probe<'a> {
    path: String,
    found: &'a mut Vec<NonFinite>,
}

impl<'a> Probe<'a> {
    fn float(self, v: f64) -> Result<(), ProbeError> {
        if !v.is_finite() {
            self.found.push(NonFinite {
                path: self.path,
                value: v,
            });
        }
        Ok(())
    }

    fn child(&mut self, seg: &str, index: bool) -> Probe<'_> {
        let path = if index {
            format!("{}[{seg}]", self.path)
        } else if self.path.is_empty() {
            seg.to_string()
        } else {
            format!("{}.{seg}", self.path)
        };
        Probe {
            path,
            found: self.found,
        }
    }
}

/// A compound value being walked: its path, the next index, the pending map key.
struct Compound<'a> {
    probe: Probe<'a>,
    index: usize,
    key: String,
}

impl<'a> Compound<'a> {
    fn new(probe: Probe<'a>) -> Self {
        Self {
            probe,
            index: 0,
            key: String::new(),
        }
    }

    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        let i = self.index.to_string();
        self.index += 1;
        v.serialize(self.probe.child(&i, true))
    }

    fn field<T: Serialize + ?Sized>(&mut self, name: &str, v: &T) -> Result<(), ProbeError> {
        v.serialize(self.probe.child(name, false))
    }
}

/// Map keys as text (JSON keys are strings).
struct KeyText;

impl ser::Serializer for KeyText {
    type Ok = String;
    type Error = ProbeError;
    type SerializeSeq = Impossible<String, ProbeError>;
    type SerializeTuple = Impossible<String, ProbeError>;
    type SerializeTupleStruct = Impossible<String, ProbeError>;
    type SerializeTupleVariant = Impossible<String, ProbeError>;
    type SerializeMap = Impossible<String, ProbeError>;
    type SerializeStruct = Impossible<String, ProbeError>;
    type SerializeStructVariant = Impossible<String, ProbeError>;

    fn serialize_str(self, v: &str) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_bool(self, v: bool) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_i64(self, v: i64) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_u64(self, v: u64) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_f64(self, v: f64) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_char(self, v: char) -> Result<String, ProbeError> {
        Ok(v.to_string())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<String, ProbeError> {
        Ok(variant.to_string())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<String, ProbeError> {
        v.serialize(self)
    }
    fn serialize_i8(self, v: i8) -> Result<String, ProbeError> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<String, ProbeError> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<String, ProbeError> {
        self.serialize_i64(v.into())
    }
    fn serialize_u8(self, v: u8) -> Result<String, ProbeError> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<String, ProbeError> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<String, ProbeError> {
        self.serialize_u64(v.into())
    }
    fn serialize_f32(self, v: f32) -> Result<String, ProbeError> {
        self.serialize_f64(v.into())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<String, ProbeError> {
        Ok("<bytes>".into())
    }
    fn serialize_none(self) -> Result<String, ProbeError> {
        Ok("null".into())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<String, ProbeError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<String, ProbeError> {
        Ok("null".into())
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<String, ProbeError> {
        Ok(name.into())
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: &T,
    ) -> Result<String, ProbeError> {
        Ok(variant.into())
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStruct, ProbeError> {
        Err(ProbeError)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, ProbeError> {
        Err(ProbeError)
    }
}

impl<'a> ser::Serializer for Probe<'a> {
    type Ok = ();
    type Error = ProbeError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_f64(self, v: f64) -> Result<(), ProbeError> {
        self.float(v)
    }
    fn serialize_f32(self, v: f32) -> Result<(), ProbeError> {
        self.float(v.into())
    }
    fn serialize_bool(self, _: bool) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_char(self, _: char) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), ProbeError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), ProbeError> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), ProbeError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        mut self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), ProbeError> {
        v.serialize(self.child(variant, false))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, ProbeError> {
        Ok(Compound::new(self))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, ProbeError> {
        Ok(Compound::new(self))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, ProbeError> {
        Ok(Compound::new(self))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, ProbeError> {
        let path = join(&self.path, variant);
        Ok(Compound::new(Probe {
            path,
            found: self.found,
        }))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, ProbeError> {
        Ok(Compound::new(self))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, ProbeError> {
        Ok(Compound::new(self))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, ProbeError> {
        let path = join(&self.path, variant);
        Ok(Compound::new(Probe {
            path,
            found: self.found,
        }))
    }
}

fn join(path: &str, seg: &str) -> String {
    if path.is_empty() {
        seg.to_string()
    } else {
        format!("{path}.{seg}")
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        self.element(v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        self.element(v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        self.element(v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        self.element(v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), ProbeError> {
        self.key = k.serialize(KeyText).unwrap_or_else(|_| "?".into());
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProbeError> {
        let key = std::mem::take(&mut self.key);
        self.field(&key, v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), ProbeError> {
        self.field(name, v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = ProbeError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), ProbeError> {
        self.field(name, v)
    }
    fn end(self) -> Result<(), ProbeError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Iter {
        cost: f64,
        step: Option<f64>,
    }

    #[derive(Serialize)]
    struct Report {
        model: &'static str,
        params: BTreeMap<String, f64>,
        iterations: Vec<Iter>,
        fit: (f64, f32),
    }

    #[test]
    fn non_finite_numbers_are_null_and_listed_by_path() {
        let mut params = BTreeMap::new();
        params.insert("a11".to_string(), f64::NAN);
        params.insert("a12".to_string(), -0.5);
        let r = Report {
            model: "steering",
            params,
            iterations: vec![
                Iter {
                    cost: 1.0,
                    step: None,
                },
                Iter {
                    cost: f64::INFINITY,
                    step: Some(f64::NEG_INFINITY),
                },
            ],
            fit: (90.0, f32::NAN),
        };
        let (text, found) = to_report_json(&r).unwrap();
        let paths: Vec<&str> = found.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "params.a11",
                "iterations[1].cost",
                "iterations[1].step",
                "fit[1]"
            ]
        );
        // serde_json reads it back; the values are null, the list names them.
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(v["params"]["a11"].is_null());
        assert_eq!(v["params"]["a12"], -0.5);
        assert!(v["iterations"][1]["cost"].is_null());
        assert_eq!(v["non_finite"][0]["path"], "params.a11");
        assert_eq!(v["non_finite"][0]["value"], "NaN");
        assert_eq!(v["non_finite"][1]["value"], "inf");
        assert_eq!(v["non_finite"][2]["value"], "-inf");
        assert!(!text.contains("NaN,") && !text.contains(": NaN"));
        // A finite report is unchanged: no `non_finite` key.
        let (plain, none) = to_report_json(&Iter {
            cost: 2.0,
            step: None,
        })
        .unwrap();
        assert!(none.is_empty());
        assert!(!plain.contains("non_finite"));
    }
}
