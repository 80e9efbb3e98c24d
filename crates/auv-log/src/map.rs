//! The map file (TOML): which topic and field of a log gives each FORMATS.md column, in which
//! unit and frame, and how the streams are put on one time base. `docs/logs.md` documents
//! it for users; unknown keys are errors and every error names its key and position.

use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// A parsed and checked map.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// The time base and stamps.
    #[serde(default)]
    pub time: TimeSpec,
    /// World-frame position -> `x y z` (NED, m).
    pub position: Option<VectorSpec>,
    /// Orientation (quaternion or Euler angles) -> `phi theta psi` (ZYX, rad).
    pub attitude: Option<AttitudeSpec>,
    /// Linear velocity -> `u v w` (body FRD, m/s).
    pub velocity: Option<VectorSpec>,
    /// Angular velocity -> `p q r` (body FRD, rad/s).
    pub angular_velocity: Option<VectorSpec>,
    /// Body wrench (force, torque) -> inputs `X Y Z K M N` (FRD, N and N m).
    pub wrench: Option<WrenchSpec>,
    /// Scalar columns by name.
    #[serde(default)]
    pub columns: BTreeMap<String, ColumnSpec>,
    /// Per-topic settings (stamps, CSV time column).
    #[serde(default)]
    pub topics: BTreeMap<String, TopicSpec>,
}

/// `[time]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// The topic whose stamps are the rows.
    pub base: Option<String>,
    /// Or: rows at this rate, Hz.
    pub rate_hz: Option<f64>,
    /// `header` (default: the message's `header.stamp`, where it has one) or `log` (the
    /// time the logger received it).
    pub stamps: Option<String>,
    /// Gaps longer than this (s) stay gaps; default 5 median sample intervals of each topic.
    pub max_gap_secs: Option<f64>,
    /// `start` (default: `t = 0` at the first row) or `absolute` (seconds since the epoch).
    pub origin: Option<String>,
}

/// A 3-vector of a message (`[position]`, `[velocity]`, `[angular_velocity]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VectorSpec {
    /// Topic.
    pub topic: String,
    /// The message field holding the vector (`pose.pose.position`).
    pub field: String,
    /// `enu` / `ned` (world) or `flu` / `frd` (body).
    pub frame: String,
    /// Names of the three components under `field` (default `x y z`).
    pub components: Option<Vec<String>>,
    /// Unit of the components (default SI: m, m/s, rad/s).
    pub unit: Option<String>,
}

/// `[attitude]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeSpec {
    /// Topic.
    pub topic: String,
    /// The field holding the quaternion (`pose.pose.orientation`) or the Euler angles.
    pub field: String,
    /// `enu_flu` (REP 103: body FLU in world ENU) or `ned_frd` (SNAME).
    pub frame: String,
    /// `quaternion` (default) or `euler` (roll, pitch, yaw about the frame's axes, ZYX).
    pub form: Option<String>,
    /// Component names (default `x y z w` for a quaternion, `x y z` for Euler angles).
    pub components: Option<Vec<String>>,
    /// Unit of Euler angles (`rad` default, `deg`).
    pub unit: Option<String>,
}

/// `[wrench]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrenchSpec {
    /// Topic.
    pub topic: String,
    /// The `geometry_msgs/Wrench` field (default `wrench`, as in `WrenchStamped`).
    pub field: Option<String>,
    /// `flu` (REP 103) or `frd`.
    pub frame: String,
    /// Force unit (default N).
    pub force_unit: Option<String>,
    /// Moment unit (default N m).
    pub torque_unit: Option<String>,
}

/// `[columns.NAME]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnSpec {
    /// Topic.
    pub topic: String,
    /// Field path (`data`, `position[0]`, `fluid_pressure`).
    pub field: String,
    /// Unit of the field (converted to SI).
    pub unit: Option<String>,
    /// REP 103 frame of the field (`enu` for `z` and `psi`, `flu` for body quantities).
    pub frame: Option<String>,
    /// Multiplies the value (after the unit): `-1` flips a sign.
    pub scale: Option<f64>,
    /// Added last, in SI.
    pub offset: Option<f64>,
    /// Zero-order hold (commands) rather than interpolation (states); default by name.
    pub hold: Option<bool>,
    /// This column's gap limit, s.
    pub max_gap_secs: Option<f64>,
    /// Water density for a pressure `z`, kg/m^3.
    pub density_kg_m3: Option<f64>,
    /// Pressure at the surface for a pressure `z`, Pa (default 101325).
    pub surface_pa: Option<f64>,
}

/// `[topics."/name"]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TopicSpec {
    /// `header`, `log` or a field path holding the stamp.
    pub stamp: Option<String>,
    /// CSV logs: the column of the log time (default `%time`, else `t`).
    pub time_column: Option<String>,
    /// Unit of the CSV time column or of an integer stamp field (`ns`, `us`, `ms`, `s`).
    pub time_unit: Option<String>,
}

/// Kinds of quantity, for unit checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// m.
    Length,
    /// rad.
    Angle,
    /// m/s.
    Speed,
    /// rad/s.
    Rate,
    /// rev/s.
    Revs,
    /// N.
    Force,
    /// N m.
    Moment,
    /// Pa (a pressure turned into depth).
    Pressure,
    /// Anything (a column this tool has no physics for).
    Any,
}

/// The factor to SI of `unit` and its kind; `None` for an unknown unit.
pub fn unit_factor(unit: &str) -> Option<(f64, Dim)> {
    use std::f64::consts::PI;
    Some(match unit.trim() {
        "m" => (1.0, Dim::Length),
        "cm" => (0.01, Dim::Length),
        "mm" => (0.001, Dim::Length),
        "ft" => (0.3048, Dim::Length),
        "rad" => (1.0, Dim::Angle),
        "deg" => (PI / 180.0, Dim::Angle),
        "m/s" => (1.0, Dim::Speed),
        "cm/s" => (0.01, Dim::Speed),
        "mm/s" => (0.001, Dim::Speed),
        "kn" | "knot" | "knots" => (1852.0 / 3600.0, Dim::Speed),
        "rad/s" => (1.0, Dim::Rate),
        "deg/s" => (PI / 180.0, Dim::Rate),
        "rev/s" | "rps" => (1.0, Dim::Revs),
        "rpm" => (1.0 / 60.0, Dim::Revs),
        "N" => (1.0, Dim::Force),
        "kN" => (1000.0, Dim::Force),
        "N m" | "N*m" | "Nm" => (1.0, Dim::Moment),
        "kN m" | "kN*m" | "kNm" => (1000.0, Dim::Moment),
        "Pa" => (1.0, Dim::Pressure),
        "kPa" => (1000.0, Dim::Pressure),
        "bar" => (1e5, Dim::Pressure),
        "mbar" => (100.0, Dim::Pressure),
        "dbar" => (1e4, Dim::Pressure),
        "1" => (1.0, Dim::Any),
        _ => return None,
    })
}

/// Nanoseconds per unit of a time unit.
pub fn time_unit_ns(unit: &str) -> Option<i64> {
    Some(match unit.trim() {
        "ns" => 1,
        "us" => 1_000,
        "ms" => 1_000_000,
        "s" => 1_000_000_000,
        _ => return None,
    })
}

/// The units a user may write, for messages.
pub const UNITS: &str = "m, cm, mm, ft, rad, deg, m/s, cm/s, mm/s, kn, rad/s, deg/s, rev/s, rpm, \
                         N, kN, N m, kN m, Pa, kPa, bar, mbar, dbar, 1";

/// What a FORMATS.md column is: its kind of quantity, whether it is held (a command), and
/// how a REP 103 value along the same axis converts (`sign`, and `psi`'s offset).
pub fn column_kind(name: &str) -> (Dim, bool) {
    match name {
        "x" | "y" | "z" => (Dim::Length, false),
        "phi" | "theta" | "psi" => (Dim::Angle, false),
        "u" | "v" | "w" => (Dim::Speed, false),
        "p" | "q" | "r" => (Dim::Rate, false),
        "delta_r" | "delta_s" => (Dim::Angle, true),
        "n" => (Dim::Revs, true),
        "X" | "Y" | "Z" => (Dim::Force, true),
        "K" | "M" | "N" => (Dim::Moment, true),
        n if n.starts_with("delta_") || n.starts_with("fin") => (Dim::Angle, true),
        n if n.starts_with("thr") => (Dim::Any, true),
        _ => (Dim::Any, false),
    }
}

/// The map's keys, for errors (`columns.z.topic`).
pub fn key(parts: &[&str]) -> String {
    parts.join(".")
}

/// Byte span of the value at dotted `key` in the map text (quoted keys like
/// `topics."/odom"` are given unquoted: `topics./odom.stamp` splits at the first dots only
/// for the known tables).
pub fn span_of(src: &str, key: &str) -> Option<Range<usize>> {
    let table = DeTable::parse(src).ok()?;
    let mut t = table.get_ref();
    let segs = split_key(key);
    let mut span = None;
    for (i, seg) in segs.iter().enumerate() {
        let (_, v) = t.iter().find(|(k, _)| k.get_ref().as_ref() == *seg)?;
        span = Some(v.span());
        if i + 1 < segs.len() {
            match v.get_ref() {
                DeValue::Table(inner) => t = inner,
                _ => return span,
            }
        }
    }
    span
}

/// `columns.z.topic` -> [columns, z, topic]; `topics./a/b.stamp` -> [topics, /a/b, stamp].
fn split_key(key: &str) -> Vec<&str> {
    let mut parts: Vec<&str> = Vec::new();
    let mut rest = key;
    if let Some(r) = rest.strip_prefix("topics.") {
        parts.push("topics");
        match r.rsplit_once('.') {
            Some((topic, last)) if TOPIC_KEYS.contains(&last) => {
                parts.push(topic);
                parts.push(last);
            }
            _ => parts.push(r),
        }
        return parts;
    }
    if let Some(r) = rest.strip_prefix("columns.") {
        parts.push("columns");
        rest = r;
        match rest.rsplit_once('.') {
            Some((name, last)) => {
                parts.push(name);
                parts.push(last);
            }
            None => parts.push(rest),
        }
        return parts;
    }
    key.split('.').collect()
}

const TOPIC_KEYS: [&str; 3] = ["stamp", "time_column", "time_unit"];

/// 1-based line and column of byte `pos` in `src`.
pub fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(src.len());
    let before = src.get(..pos).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl Map {
    /// Parses and checks a map's text.
    pub fn parse(src: &str) -> Result<Map> {
        let map: Map = toml::from_str(src).map_err(Error::MapToml)?;
        map.check(src)?;
        Ok(map)
    }

    /// A map error at `key`.
    pub fn err(src: &str, key: &str, detail: impl Into<String>, expected: Option<&str>) -> Error {
        Error::Map {
            key: key.to_string(),
            span: span_of(src, key),
            detail: detail.into(),
            expected: expected.map(str::to_string),
        }
    }

    fn check(&self, src: &str) -> Result<()> {
        let e = |k: &str, d: String, x: &str| Self::err(src, k, d, Some(x));
        let t = &self.time;
        match (&t.base, t.rate_hz) {
            (Some(_), Some(_)) => {
                return Err(e(
                    "time.rate_hz",
                    "give `base` or `rate_hz`, not both".into(),
                    "one time base",
                ));
            }
            (None, Some(r)) if !(r > 0.0 && r.is_finite()) => {
                return Err(e(
                    "time.rate_hz",
                    format!("rate {r} is not positive"),
                    "a rate in Hz > 0",
                ));
            }
            _ => {}
        }
        if let Some(s) = &t.stamps
            && s != "header"
            && s != "log"
        {
            return Err(e(
                "time.stamps",
                format!("unknown stamps `{s}`"),
                "`header` or `log`",
            ));
        }
        if let Some(o) = &t.origin
            && o != "start"
            && o != "absolute"
        {
            return Err(e(
                "time.origin",
                format!("unknown origin `{o}`"),
                "`start` or `absolute`",
            ));
        }
        if let Some(g) = t.max_gap_secs
            && !(g > 0.0)
        {
            return Err(e(
                "time.max_gap_secs",
                format!("gap limit {g} is not positive"),
                "seconds > 0 (`inf` for no limit)",
            ));
        }
        let world_body = ["enu", "ned", "flu", "frd"];
        for (name, v, dim) in [
            ("position", &self.position, Dim::Length),
            ("velocity", &self.velocity, Dim::Speed),
            ("angular_velocity", &self.angular_velocity, Dim::Rate),
        ] {
            let Some(v) = v else { continue };
            let frames: &[&str] = if name == "position" {
                &["enu", "ned"]
            } else {
                &world_body
            };
            if !frames.contains(&v.frame.as_str()) {
                return Err(e(
                    &key(&[name, "frame"]),
                    format!("unknown frame `{}`", v.frame),
                    &frames.join(", "),
                ));
            }
            self.check_field(src, &key(&[name, "field"]), &v.field)?;
            if let Some(c) = &v.components
                && c.len() != 3
            {
                return Err(e(
                    &key(&[name, "components"]),
                    format!("{} components", c.len()),
                    "three names, e.g. [\"x\", \"y\", \"z\"]",
                ));
            }
            if let Some(u) = &v.unit {
                check_unit(src, &key(&[name, "unit"]), u, dim)?;
            }
        }
        if let Some(a) = &self.attitude {
            if !["enu_flu", "ned_frd"].contains(&a.frame.as_str()) {
                return Err(e(
                    "attitude.frame",
                    format!("unknown frame `{}`", a.frame),
                    "`enu_flu` (REP 103) or `ned_frd` (SNAME)",
                ));
            }
            self.check_field(src, "attitude.field", &a.field)?;
            let euler = match a.form.as_deref() {
                None | Some("quaternion") => false,
                Some("euler") => true,
                Some(f) => {
                    return Err(e(
                        "attitude.form",
                        format!("unknown form `{f}`"),
                        "`quaternion` or `euler`",
                    ));
                }
            };
            let n = if euler { 3 } else { 4 };
            if let Some(c) = &a.components
                && c.len() != n
            {
                return Err(e(
                    "attitude.components",
                    format!("{} components", c.len()),
                    if euler {
                        "three names (roll, pitch, yaw)"
                    } else {
                        "four names (x, y, z, w)"
                    },
                ));
            }
            if let Some(u) = &a.unit {
                if !euler {
                    return Err(e(
                        "attitude.unit",
                        "a quaternion has no unit".into(),
                        "no `unit` (or `form = \"euler\"`)",
                    ));
                }
                check_unit(src, "attitude.unit", u, Dim::Angle)?;
            }
        }
        if let Some(w) = &self.wrench {
            if !["flu", "frd"].contains(&w.frame.as_str()) {
                return Err(e(
                    "wrench.frame",
                    format!("unknown frame `{}`", w.frame),
                    "`flu` (REP 103) or `frd`",
                ));
            }
            if let Some(f) = &w.field {
                self.check_field(src, "wrench.field", f)?;
            }
            if let Some(u) = &w.force_unit {
                check_unit(src, "wrench.force_unit", u, Dim::Force)?;
            }
            if let Some(u) = &w.torque_unit {
                check_unit(src, "wrench.torque_unit", u, Dim::Moment)?;
            }
        }
        for (name, c) in &self.columns {
            let k = |f: &str| format!("columns.{name}.{f}");
            if name.is_empty() || name == "t" || name.contains([',', '"', '\n']) {
                return Err(Self::err(
                    src,
                    &format!("columns.{name}"),
                    format!("`{name}` cannot be a column name"),
                    Some("a FORMATS.md column name (`z`, `psi`, `delta_r`, `n`, ...)"),
                ));
            }
            for (group, cols) in [
                ("position", ["x", "y", "z"]),
                ("attitude", ["phi", "theta", "psi"]),
                ("velocity", ["u", "v", "w"]),
                ("angular_velocity", ["p", "q", "r"]),
            ] {
                let given = match group {
                    "position" => self.position.is_some(),
                    "attitude" => self.attitude.is_some(),
                    "velocity" => self.velocity.is_some(),
                    _ => self.angular_velocity.is_some(),
                };
                if given && cols.contains(&name.as_str()) {
                    return Err(Self::err(
                        src,
                        &format!("columns.{name}"),
                        format!("column `{name}` is also given by [{group}]"),
                        Some("each column from one place"),
                    ));
                }
            }
            if self.wrench.is_some() && ["X", "Y", "Z", "K", "M", "N"].contains(&name.as_str()) {
                return Err(Self::err(
                    src,
                    &format!("columns.{name}"),
                    format!("column `{name}` is also given by [wrench]"),
                    Some("each column from one place"),
                ));
            }
            self.check_field(src, &k("field"), &c.field)?;
            let (dim, _) = column_kind(name);
            if let Some(u) = &c.unit {
                let (_, udim) = unit_factor(u).ok_or_else(|| {
                    Self::err(src, &k("unit"), format!("unknown unit `{u}`"), Some(UNITS))
                })?;
                let ok = dim == Dim::Any
                    || udim == dim
                    || udim == Dim::Any
                    || (name == "z" && udim == Dim::Pressure);
                if !ok {
                    return Err(Self::err(
                        src,
                        &k("unit"),
                        format!("unit `{u}` does not fit column `{name}`"),
                        Some(&format!("a unit of {}", dim_name(dim))),
                    ));
                }
                if udim == Dim::Pressure && c.density_kg_m3.is_none() {
                    return Err(Self::err(
                        src,
                        &k("unit"),
                        format!("depth from a pressure in `{u}` needs the water density"),
                        Some("`density_kg_m3 = 1025.0` (sea water) or `1000.0` (fresh water)"),
                    ));
                }
            }
            let pressure = c
                .unit
                .as_deref()
                .and_then(unit_factor)
                .is_some_and(|(_, d)| d == Dim::Pressure);
            if !pressure && (c.density_kg_m3.is_some() || c.surface_pa.is_some()) {
                return Err(Self::err(
                    src,
                    &k(if c.density_kg_m3.is_some() {
                        "density_kg_m3"
                    } else {
                        "surface_pa"
                    }),
                    "only a depth from a pressure takes a density and a surface pressure",
                    Some("`unit = \"Pa\"` (or kPa, bar, dbar, mbar) on column `z`"),
                ));
            }
            if let Some(d) = c.density_kg_m3
                && !(d > 0.0 && d.is_finite())
            {
                return Err(Self::err(
                    src,
                    &k("density_kg_m3"),
                    format!("density {d} is not positive"),
                    Some("kg/m^3 > 0"),
                ));
            }
            if let Some(g) = c.max_gap_secs
                && !(g > 0.0)
            {
                return Err(Self::err(
                    src,
                    &k("max_gap_secs"),
                    format!("gap limit {g} is not positive"),
                    Some("seconds > 0 (`inf` for no limit)"),
                ));
            }
            for (f, v) in [("scale", c.scale), ("offset", c.offset)] {
                if let Some(v) = v
                    && !v.is_finite()
                {
                    return Err(Self::err(
                        src,
                        &k(f),
                        format!("{f} {v} is not finite"),
                        Some("a finite number"),
                    ));
                }
            }
            if let Some(fr) = &c.frame {
                let allowed: &[&str] = match name.as_str() {
                    "z" | "psi" => &["enu", "ned"],
                    "phi" | "theta" | "u" | "v" | "w" | "p" | "q" | "r" | "X" | "Y" | "Z" | "K"
                    | "M" | "N" => &["flu", "frd"],
                    _ => &[],
                };
                if allowed.is_empty() {
                    return Err(Self::err(
                        src,
                        &k("frame"),
                        format!("column `{name}` takes no frame"),
                        Some(if name == "x" || name == "y" {
                            "an ENU position converts as a vector: use the [position] table"
                        } else {
                            "no `frame` (or `scale = -1.0` to flip a sign)"
                        }),
                    ));
                }
                if !allowed.contains(&fr.as_str()) {
                    return Err(Self::err(
                        src,
                        &k("frame"),
                        format!("unknown frame `{fr}` for column `{name}`"),
                        Some(&allowed.join(" or ")),
                    ));
                }
            }
        }
        for (topic, t) in &self.topics {
            let k = |f: &str| format!("topics.{topic}.{f}");
            if let Some(s) = &t.stamp
                && s != "header"
                && s != "log"
            {
                self.check_field(src, &k("stamp"), s)?;
            }
            if let Some(u) = &t.time_unit
                && time_unit_ns(u).is_none()
            {
                return Err(Self::err(
                    src,
                    &k("time_unit"),
                    format!("unknown time unit `{u}`"),
                    Some("ns, us, ms or s"),
                ));
            }
        }
        if self.position.is_none()
            && self.attitude.is_none()
            && self.velocity.is_none()
            && self.angular_velocity.is_none()
            && self.wrench.is_none()
            && self.columns.is_empty()
        {
            return Err(Error::Map {
                key: String::new(),
                span: Some(0..0),
                detail: "the map gives no column".into(),
                expected: Some(
                    "[position], [attitude], [velocity], [angular_velocity], [wrench] or [columns.NAME] tables".into(),
                ),
            });
        }
        Ok(())
    }

    fn check_field(&self, src: &str, key: &str, path: &str) -> Result<()> {
        if crate::msg::valid_path(path) {
            Ok(())
        } else {
            Err(Self::err(
                src,
                key,
                format!("`{path}` is not a field path"),
                Some("field names joined by `.`, array elements as `name[0]`"),
            ))
        }
    }

    /// The stamp choice of `topic`: `header`, `log` or a field path.
    pub fn stamp_of(&self, topic: &str) -> &str {
        self.topics
            .get(topic)
            .and_then(|t| t.stamp.as_deref())
            .or(self.time.stamps.as_deref())
            .unwrap_or("header")
    }
}

fn dim_name(d: Dim) -> &'static str {
    match d {
        Dim::Length => "length (m, cm, mm, ft; Pa, kPa, bar, dbar for a depth from pressure)",
        Dim::Angle => "angle (rad, deg)",
        Dim::Speed => "speed (m/s, cm/s, mm/s, kn)",
        Dim::Rate => "angular rate (rad/s, deg/s)",
        Dim::Revs => "shaft speed (rev/s, rpm)",
        Dim::Force => "force (N, kN)",
        Dim::Moment => "moment (N m, kN m)",
        Dim::Pressure => "pressure (Pa, kPa, bar, mbar, dbar)",
        Dim::Any => "any kind",
    }
}

fn check_unit(src: &str, key: &str, unit: &str, dim: Dim) -> Result<()> {
    match unit_factor(unit) {
        Some((_, d)) if d == dim => Ok(()),
        Some(_) => Err(Map::err(
            src,
            key,
            format!("unit `{unit}` does not fit here"),
            Some(&format!("a unit of {}", dim_name(dim))),
        )),
        None => Err(Map::err(
            src,
            key,
            format!("unknown unit `{unit}`"),
            Some(UNITS),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_bad_values_name_their_key_and_line() {
        let e = Map::parse("[columns.z]\ntopic = \"/d\"\nfeild = \"data\"\n").unwrap_err();
        let Error::MapToml(t) = &e else {
            panic!("{e:?}")
        };
        assert!(t.message().contains("unknown field `feild`"), "{t}");
        let src = "[columns.psi]\ntopic = \"/h\"\nfield = \"data\"\nunit = \"m/s\"\n";
        let e = Map::parse(src).unwrap_err();
        let Error::Map { key, span, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(key, "columns.psi.unit");
        let s = span.clone().unwrap();
        assert_eq!(&src[s.clone()], "\"m/s\"");
        assert_eq!(line_col(src, s.start), (4, 8));
        let src = "[time]\nbase = \"/odom\"\n[topics.\"/odom\"]\nstamp = \"hdr.stamp[\"\n[columns.z]\ntopic=\"/odom\"\nfield=\"a\"\n";
        let e = Map::parse(src).unwrap_err();
        let (k, s) = e.map_location().unwrap();
        assert_eq!(k, "topics./odom.stamp");
        assert_eq!(line_col(src, s.unwrap().start).0, 4);
    }

    #[test]
    fn units_convert_to_si() {
        assert_eq!(unit_factor("rpm"), Some((1.0 / 60.0, Dim::Revs)));
        assert!((unit_factor("deg").unwrap().0 - std::f64::consts::PI / 180.0).abs() < 1e-18);
        assert_eq!(time_unit_ns("ms"), Some(1_000_000));
        assert_eq!(unit_factor("furlong"), None);
    }
}
