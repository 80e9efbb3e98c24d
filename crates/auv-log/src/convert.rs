//! Logs + map -> the FORMATS.md table: requests per topic, streaming every file through its
//! reader into per-topic sample series (mapped fields only), frame and unit conversion, then
//! the rows (a topic's stamps or a rate) with states interpolated and commands held.

use crate::error::{Error, Result};
use crate::frames;
use crate::grid::{self, Samples};
use crate::map::{self, Map, column_kind, time_unit_ns, unit_factor};
use crate::msg::Want;
use crate::source::{self, Format, LogPath, Request, Sink};
use std::collections::BTreeMap;

/// Options from the command line.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Rows at this rate (Hz), overriding the map's `[time]`.
    pub rate_hz: Option<f64>,
}

/// The converted data: FORMATS.md columns on one time base.
#[derive(Debug, Clone)]
pub struct Table {
    /// Column names after `t`, in FORMATS.md order (states, then inputs, then others).
    pub names: Vec<String>,
    /// `t`, s (from the first row unless the map says `origin = "absolute"`).
    pub t_secs: Vec<f64>,
    /// One series per name, NaN where missing.
    pub columns: Vec<Vec<f64>>,
    /// The absolute stamp of `t = 0`, ns since the epoch.
    pub t0_ns: i64,
    /// What was read and how.
    pub report: Report,
}

/// How the table was made.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// The time base (`/odom stamps`, `10 Hz`).
    pub base: String,
    /// Per mapped topic.
    pub topics: Vec<TopicReport>,
}

/// One mapped topic as read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TopicReport {
    /// Topic.
    pub topic: String,
    /// Messages read.
    pub messages: usize,
    /// `header stamps`, `log times`, `log times (no header)`.
    pub stamps: String,
    /// Messages whose stamp was earlier than the one before (sorted).
    pub out_of_order: usize,
    /// Messages with a stamp already seen (the last one kept).
    pub duplicates: usize,
    /// The gap limit used, s.
    pub max_gap_secs: f64,
    /// Intervals longer than the limit (left missing in the table).
    pub gaps: usize,
    /// First and last stamp, ns.
    pub span_ns: (i64, i64),
}

/// Most rows a rate may make (a guard against stamps that span centuries).
const MAX_ROWS: i64 = 50_000_000;

/// A column computed from one topic's samples (on its own stamps).
struct Derived {
    name: String,
    req: usize,
    values: Vec<f64>,
    hold: bool,
    max_gap_secs: Option<f64>,
    angle: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum VecFrame {
    Enu,
    Ned,
    Flu,
    Frd,
}

fn vec_frame(s: &str) -> VecFrame {
    match s {
        "enu" => VecFrame::Enu,
        "ned" => VecFrame::Ned,
        "flu" => VecFrame::Flu,
        _ => VecFrame::Frd,
    }
}

enum Out {
    Scalar {
        name: String,
        req: usize,
        slot: usize,
        factor: f64,
        rep103: bool,
        scale: f64,
        offset: f64,
        pressure: Option<(f64, f64)>,
        hold: bool,
        max_gap_secs: Option<f64>,
    },
    Vector {
        names: [&'static str; 3],
        req: usize,
        slots: [usize; 3],
        frame: VecFrame,
        factor: f64,
        hold: bool,
    },
    Attitude {
        req: usize,
        slots: Vec<usize>,
        enu: bool,
        factor: f64,
    },
}

struct Builder<'a> {
    map: &'a Map,
    src: &'a str,
    requests: Vec<Request>,
    /// Per request: the map key that named its topic first.
    topic_keys: Vec<String>,
    outs: Vec<Out>,
}

impl<'a> Builder<'a> {
    fn request(&mut self, topic: &str, key: &str) -> usize {
        if let Some(i) = self.requests.iter().position(|r| r.topic == topic) {
            return i;
        }
        let t = self.map.topics.get(topic);
        let stamp_choice = self.map.stamp_of(topic);
        let stamp_key = if t.and_then(|t| t.stamp.as_ref()).is_some() {
            format!("topics.{topic}.stamp")
        } else {
            "time.stamps".into()
        };
        let (stamp, stamp_optional) = match stamp_choice {
            "log" => (None, false),
            "header" => (Some("header.stamp".to_string()), true),
            path => (Some(path.to_string()), false),
        };
        self.requests.push(Request {
            topic: topic.to_string(),
            wants: Vec::new(),
            keys: Vec::new(),
            stamp,
            stamp_key,
            stamp_optional,
            time_column: t.and_then(|t| t.time_column.clone()),
            time_unit_ns: t
                .and_then(|t| t.time_unit.as_deref())
                .and_then(time_unit_ns),
        });
        self.topic_keys.push(key.to_string());
        self.requests.len() - 1
    }

    fn want(&mut self, req: usize, path: String, key: String) -> usize {
        let r = &mut self.requests[req];
        if let Some(i) = r.wants.iter().position(|(p, _)| *p == path) {
            return i;
        }
        r.wants.push((path, Want::Number));
        r.keys.push(key);
        r.wants.len() - 1
    }

    fn vector_slots(
        &mut self,
        table: &str,
        topic: &str,
        field: &str,
        components: &[String],
    ) -> (usize, Vec<usize>) {
        let req = self.request(topic, &format!("{table}.topic"));
        let slots = components
            .iter()
            .map(|c| self.want(req, format!("{field}.{c}"), format!("{table}.field")))
            .collect();
        (req, slots)
    }

    fn build(map: &'a Map, src: &'a str) -> Result<Self> {
        let mut b = Builder {
            map,
            src,
            requests: Vec::new(),
            topic_keys: Vec::new(),
            outs: Vec::new(),
        };
        let xyz = || ["x", "y", "z"].map(String::from).to_vec();
        if let Some(p) = &map.position {
            let comps = p.components.clone().unwrap_or_else(xyz);
            let (req, s) = b.vector_slots("position", &p.topic, &p.field, &comps);
            let factor = p.unit.as_deref().and_then(unit_factor).map_or(1.0, |u| u.0);
            b.outs.push(Out::Vector {
                names: ["x", "y", "z"],
                req,
                slots: [s[0], s[1], s[2]],
                frame: vec_frame(&p.frame),
                factor,
                hold: false,
            });
        }
        if let Some(a) = &map.attitude {
            let euler = a.form.as_deref() == Some("euler");
            let comps = a.components.clone().unwrap_or_else(|| {
                if euler {
                    xyz()
                } else {
                    ["x", "y", "z", "w"].map(String::from).to_vec()
                }
            });
            let (req, slots) = b.vector_slots("attitude", &a.topic, &a.field, &comps);
            let factor = if euler {
                a.unit.as_deref().and_then(unit_factor).map_or(1.0, |u| u.0)
            } else {
                f64::NAN
            };
            b.outs.push(Out::Attitude {
                req,
                slots,
                enu: a.frame == "enu_flu",
                factor,
            });
        }
        for (table, spec, names) in [
            ("velocity", &map.velocity, ["u", "v", "w"]),
            ("angular_velocity", &map.angular_velocity, ["p", "q", "r"]),
        ] {
            let Some(v) = spec else { continue };
            let frame = vec_frame(&v.frame);
            if matches!(frame, VecFrame::Enu | VecFrame::Ned) && map.attitude.is_none() {
                return Err(Map::err(
                    src,
                    &format!("{table}.frame"),
                    format!(
                        "a {table} in the world frame `{}` is rotated into the body frame by the attitude, and the map has no [attitude]",
                        v.frame
                    ),
                    Some("an [attitude] table, or a body frame (`flu`, `frd`)"),
                ));
            }
            let comps = v.components.clone().unwrap_or_else(xyz);
            let (req, s) = b.vector_slots(table, &v.topic, &v.field, &comps);
            let factor = v.unit.as_deref().and_then(unit_factor).map_or(1.0, |u| u.0);
            b.outs.push(Out::Vector {
                names,
                req,
                slots: [s[0], s[1], s[2]],
                frame,
                factor,
                hold: false,
            });
        }
        if let Some(w) = &map.wrench {
            let field = w.field.clone().unwrap_or_else(|| "wrench".into());
            let frame = vec_frame(&w.frame);
            for (part, names, unit) in [
                ("force", ["X", "Y", "Z"], &w.force_unit),
                ("torque", ["K", "M", "N"], &w.torque_unit),
            ] {
                let (req, s) =
                    b.vector_slots("wrench", &w.topic, &format!("{field}.{part}"), &xyz());
                let factor = unit.as_deref().and_then(unit_factor).map_or(1.0, |u| u.0);
                b.outs.push(Out::Vector {
                    names,
                    req,
                    slots: [s[0], s[1], s[2]],
                    frame,
                    factor,
                    hold: true,
                });
            }
        }
        for (name, c) in &map.columns {
            let req = b.request(&c.topic, &format!("columns.{name}.topic"));
            let slot = b.want(req, c.field.clone(), format!("columns.{name}.field"));
            let (factor, dim) = c
                .unit
                .as_deref()
                .and_then(unit_factor)
                .unwrap_or((1.0, map::Dim::Any));
            let pressure = (dim == map::Dim::Pressure).then(|| {
                (
                    c.density_kg_m3.unwrap_or(1025.0),
                    c.surface_pa.unwrap_or(101_325.0),
                )
            });
            let (_, held) = column_kind(name);
            b.outs.push(Out::Scalar {
                name: name.clone(),
                req,
                slot,
                factor,
                rep103: matches!(c.frame.as_deref(), Some("enu" | "flu")),
                scale: c.scale.unwrap_or(1.0),
                offset: c.offset.unwrap_or(0.0),
                pressure,
                hold: c.hold.unwrap_or(held),
                max_gap_secs: c.max_gap_secs,
            });
        }
        if let Some(base) = &map.time.base {
            b.request(base, "time.base");
        }
        Ok(b)
    }
}

/// Collects samples per request.
struct Collector {
    samples: Vec<Samples>,
    no_stamp: Vec<bool>,
}

impl Sink for Collector {
    fn sample(&mut self, request: usize, log_ns: i64, nums: &[f64], stamp_ns: Option<i64>) {
        if let Some(s) = self.samples.get_mut(request) {
            s.t.push(stamp_ns.unwrap_or(log_ns));
            for (k, v) in nums.iter().enumerate() {
                if let Some(col) = s.values.get_mut(k) {
                    col.push(*v);
                }
            }
        }
    }

    fn no_stamp(&mut self, request: usize) {
        if let Some(n) = self.no_stamp.get_mut(request) {
            *n = true;
        }
    }
}

/// Reads `files` (one experiment) with `map` (its TOML text `src` locates errors).
pub fn convert(files: &[LogPath], map: &Map, src: &str, opts: &Options) -> Result<Table> {
    let b = Builder::build(map, src)?;
    let mut col = Collector {
        samples: b
            .requests
            .iter()
            .map(|r| Samples {
                t: Vec::new(),
                values: vec![Vec::new(); r.wants.len()],
            })
            .collect(),
        no_stamp: vec![false; b.requests.len()],
    };
    let mut found = vec![false; b.requests.len()];
    let mut known_topics: Vec<String> = Vec::new();
    let locate = |e: Error| -> Error {
        match e {
            Error::MissingField {
                key,
                span: None,
                topic,
                schema,
                field,
                detail,
                known,
            } => Error::MissingField {
                span: map::span_of(src, &key),
                key,
                topic,
                schema,
                field,
                detail,
                known,
            },
            e => e,
        }
    };
    for lp in files {
        for path in source::expand(lp)? {
            let one = LogPath {
                path: path.clone(),
                topic: lp.topic.clone(),
            };
            let f = match source::detect(&path)? {
                Format::Mcap => crate::mcap_log::read(&path, &b.requests, &mut col),
                Format::Bag => crate::bag::read(&path, &b.requests, &mut col),
                Format::Csv => {
                    known_topics.push(crate::csv_log::topic_of(&one));
                    crate::csv_log::read(&one, &b.requests, &mut col)
                }
            }
            .map_err(locate)?;
            for (a, x) in found.iter_mut().zip(f) {
                *a |= x;
            }
        }
    }
    if let Some(i) = found.iter().position(|f| !f) {
        // The topics the logs do have, for the message.
        for lp in files {
            for path in source::expand(lp)? {
                if source::detect(&path)? != Format::Csv
                    && let Ok(info) = crate::inspect_file(&path, false)
                {
                    known_topics.extend(info.topics.into_iter().map(|t| t.topic));
                }
            }
        }
        known_topics.sort();
        known_topics.dedup();
        let key = b.topic_keys[i].clone();
        return Err(Error::MissingTopic {
            span: map::span_of(src, &key),
            key,
            topic: b.requests[i].topic.clone(),
            known: known_topics,
        });
    }
    finish(&b, col, opts)
}

fn finish(b: &Builder, col: Collector, opts: &Options) -> Result<Table> {
    let map = b.map;
    let mut reports = Vec::new();
    let mut samples = col.samples;
    for (i, s) in samples.iter_mut().enumerate() {
        let req = &b.requests[i];
        if s.t.is_empty() {
            return Err(Error::NoMessages {
                topic: req.topic.clone(),
            });
        }
        let messages = s.t.len();
        let o = s.order();
        let gap_ns = match map.time.max_gap_secs {
            Some(g) => secs_to_ns(g),
            None => grid::median_interval(&s.t).map_or(i64::MAX, |m| m.saturating_mul(5)),
        };
        reports.push(TopicReport {
            topic: req.topic.clone(),
            messages,
            stamps: match (&req.stamp, col.no_stamp[i]) {
                (None, _) => "log times".into(),
                (Some(_), true) => "log times (no header stamp)".into(),
                (Some(p), false) if p == "header.stamp" => "header stamps".into(),
                (Some(p), false) => format!("stamps from `{p}`"),
            },
            out_of_order: o.out_of_order,
            duplicates: o.duplicates,
            max_gap_secs: ns_to_secs(gap_ns),
            gaps: grid::count_gaps(&s.t, gap_ns),
            span_ns: (s.t[0], s.t[s.t.len() - 1]),
        });
    }
    // Columns on each topic's own stamps.
    let mut derived: Vec<Derived> = Vec::new();
    let mut world: Vec<(usize, [&'static str; 3])> = Vec::new();
    for out in &b.outs {
        match out {
            Out::Scalar {
                name,
                req,
                slot,
                factor,
                rep103,
                scale,
                offset,
                pressure,
                hold,
                max_gap_secs,
            } => {
                let values = samples[*req].values[*slot]
                    .iter()
                    .map(|&raw| {
                        let mut v = raw * factor;
                        if let Some((rho, p0)) = pressure {
                            v = (v - p0) / (rho * 9.80665);
                        }
                        if *rep103 {
                            v = frames::scalar_from_rep103(name, v);
                        }
                        v * scale + offset
                    })
                    .collect();
                derived.push(Derived {
                    name: name.clone(),
                    req: *req,
                    values,
                    hold: *hold,
                    max_gap_secs: *max_gap_secs,
                    angle: matches!(name.as_str(), "phi" | "theta" | "psi"),
                });
            }
            Out::Vector {
                names,
                req,
                slots,
                frame,
                factor,
                hold,
            } => {
                let s = &samples[*req];
                let mut cols = [Vec::new(), Vec::new(), Vec::new()];
                for k in 0..s.t.len() {
                    let v = slots.map(|j| s.values[j][k] * factor);
                    let v = match frame {
                        VecFrame::Enu => frames::ned_from_enu(v),
                        VecFrame::Flu => frames::frd_from_flu(v),
                        VecFrame::Ned | VecFrame::Frd => v,
                    };
                    for c in 0..3 {
                        cols[c].push(v[c]);
                    }
                }
                // A world-frame velocity is resampled in NED and rotated on the rows.
                let rotate = names[0] != "x" && matches!(frame, VecFrame::Enu | VecFrame::Ned);
                if rotate {
                    world.push((derived.len(), *names));
                }
                for (c, values) in cols.into_iter().enumerate() {
                    derived.push(Derived {
                        name: names[c].to_string(),
                        req: *req,
                        values,
                        hold: *hold,
                        max_gap_secs: None,
                        angle: false,
                    });
                }
            }
            Out::Attitude {
                req,
                slots,
                enu,
                factor,
            } => {
                let s = &samples[*req];
                let mut cols = [Vec::new(), Vec::new(), Vec::new()];
                for k in 0..s.t.len() {
                    let e = if slots.len() == 4 {
                        let q = [0, 1, 2, 3].map(|j| s.values[slots[j]][k]);
                        let r = frames::matrix_of_quaternion(q);
                        if *enu {
                            frames::euler_of_matrix(&frames::ned_frd_from_enu_flu(&r))
                        } else {
                            frames::euler_of_matrix(&r)
                        }
                    } else {
                        let a = [0, 1, 2].map(|j| s.values[slots[j]][k] * factor);
                        if *enu {
                            let r = frames::matrix_of_euler(a[0], a[1], a[2]);
                            frames::euler_of_matrix(&frames::ned_frd_from_enu_flu(&r))
                        } else {
                            a
                        }
                    };
                    for c in 0..3 {
                        cols[c].push(e[c]);
                    }
                }
                for (c, values) in cols.into_iter().enumerate() {
                    derived.push(Derived {
                        name: ["phi", "theta", "psi"][c].to_string(),
                        req: *req,
                        values,
                        hold: false,
                        max_gap_secs: None,
                        angle: true,
                    });
                }
            }
        }
    }
    for d in &mut derived {
        if d.angle {
            frames::unwrap(&mut d.values);
        }
    }
    // The rows.
    let used: Vec<usize> = {
        let mut u: Vec<usize> = derived.iter().map(|d| d.req).collect();
        u.sort_unstable();
        u.dedup();
        u
    };
    let start = used.iter().map(|&r| samples[r].t[0]).max().unwrap_or(0);
    let ends = |held: bool| {
        used.iter()
            .filter(|&&r| derived.iter().any(|d| d.req == r && d.hold == held))
            .map(|&r| samples[r].t[samples[r].t.len() - 1])
            .min()
    };
    let end = ends(false).or_else(|| ends(true)).unwrap_or(start);
    if end < start {
        let spans: Vec<String> = reports
            .iter()
            .map(|r| {
                format!(
                    "{} {:.3}..{:.3} s",
                    r.topic,
                    ns_to_secs(r.span_ns.0),
                    ns_to_secs(r.span_ns.1)
                )
            })
            .collect();
        return Err(Error::NoOverlap {
            detail: spans.join(", "),
        });
    }
    let rate = opts.rate_hz.or(map.time.rate_hz);
    let (rows, base): (Vec<i64>, String) = match rate {
        Some(hz) => {
            let dt = (1e9 / hz).round() as i64;
            if dt < 1 {
                return Err(Error::Map {
                    key: "time.rate_hz".into(),
                    span: map::span_of(b.src, "time.rate_hz"),
                    detail: format!("rate {hz} Hz is above 1 GHz"),
                    expected: Some("a rate in Hz below 1e9".into()),
                });
            }
            let span = end.checked_sub(start).unwrap_or(i64::MAX);
            let n = span / dt + 1;
            if n > MAX_ROWS {
                return Err(Error::NoOverlap {
                    detail: format!(
                        "{hz} Hz over {:.0} s is {n} rows, more than {MAX_ROWS}",
                        ns_to_secs(span)
                    ),
                });
            }
            ((0..n).map(|k| start + k * dt).collect(), format!("{hz} Hz"))
        }
        None => {
            let topic = map
                .time
                .base
                .clone()
                .unwrap_or_else(|| default_base(b, &derived));
            let r = b
                .requests
                .iter()
                .position(|q| q.topic == topic)
                .unwrap_or(0);
            let rows = samples[r]
                .t
                .iter()
                .copied()
                .filter(|&t| t >= start && t <= end)
                .collect();
            let how = if map.time.base.is_some() {
                ""
            } else {
                " (default: the first state's topic; set [time] base or rate_hz)"
            };
            (rows, format!("{topic} stamps{how}"))
        }
    };
    if rows.is_empty() {
        return Err(Error::NoOverlap {
            detail: format!("no row of the time base ({base}) falls in the common span"),
        });
    }
    let mut names: Vec<String> = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for d in &derived {
        let s = &samples[d.req];
        let gap_ns = match d.max_gap_secs.or(map.time.max_gap_secs) {
            Some(g) => secs_to_ns(g),
            None => grid::median_interval(&s.t).map_or(i64::MAX, |m| m.saturating_mul(5)),
        };
        let v = if d.hold {
            grid::hold(&s.t, &d.values, &rows, gap_ns)
        } else {
            grid::interpolate(&s.t, &d.values, &rows, gap_ns)
        };
        names.push(d.name.clone());
        columns.push(v);
    }
    // World-frame velocities into the body frame, row by row, with the attitude.
    if !world.is_empty() {
        let find = |n: &str| names.iter().position(|m| m == n);
        let (Some(ip), Some(it), Some(iy)) = (find("phi"), find("theta"), find("psi")) else {
            return Err(Error::Map {
                key: "attitude".into(),
                span: None,
                detail: "world-frame velocities need the attitude".into(),
                expected: None,
            });
        };
        for (first, _) in &world {
            for k in 0..rows.len() {
                let e = [columns[ip][k], columns[it][k], columns[iy][k]];
                let v = [
                    columns[*first][k],
                    columns[first + 1][k],
                    columns[first + 2][k],
                ];
                let bv = frames::body_from_ned(e, v);
                for c in 0..3 {
                    columns[first + c][k] = bv[c];
                }
            }
        }
    }
    // FORMATS.md order.
    const ORDER: [&str; 21] = [
        "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "delta_r", "delta_s",
        "n", "X", "Y", "Z", "K", "M", "N",
    ];
    let rank = |n: &str| ORDER.iter().position(|o| *o == n).unwrap_or(ORDER.len());
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by(|&a, &b| {
        rank(&names[a])
            .cmp(&rank(&names[b]))
            .then(names[a].cmp(&names[b]))
    });
    let names: Vec<String> = order.iter().map(|&i| names[i].clone()).collect();
    let mut cols: BTreeMap<usize, Vec<f64>> = columns.into_iter().enumerate().collect();
    let columns: Vec<Vec<f64>> = order
        .iter()
        .map(|i| cols.remove(i).unwrap_or_default())
        .collect();
    let t0 = match map.time.origin.as_deref() {
        Some("absolute") => 0,
        _ => rows.first().copied().unwrap_or(0),
    };
    let t_secs: Vec<f64> = rows
        .iter()
        .map(|&t| ns_to_secs(t.saturating_sub(t0)))
        .collect();
    if t_secs.len() == 1 && !t_secs[0].is_finite() {
        return Err(Error::BadTimeBase {
            base,
            row: 0,
            next: 0,
            t_secs: t_secs[0],
            t_next_secs: t_secs[0],
        });
    }
    if let Some(k) = t_secs
        .windows(2)
        .position(|w| !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]))
    {
        return Err(Error::BadTimeBase {
            base,
            row: k,
            next: k + 1,
            t_secs: t_secs[k],
            t_next_secs: t_secs[k + 1],
        });
    }
    Ok(Table {
        names,
        t_secs,
        columns,
        t0_ns: t0,
        report: Report {
            base,
            topics: reports,
        },
    })
}

/// The topic of the first state column, else of the first column.
fn default_base(b: &Builder, derived: &[Derived]) -> String {
    let d = derived.iter().find(|d| !d.hold).or(derived.first());
    d.map_or_else(String::new, |d| b.requests[d.req].topic.clone())
}

fn secs_to_ns(s: f64) -> i64 {
    if s.is_finite() {
        (s * 1e9).round().clamp(0.0, i64::MAX as f64) as i64
    } else {
        i64::MAX
    }
}

fn ns_to_secs(ns: i64) -> f64 {
    if ns == i64::MAX {
        f64::INFINITY
    } else if ns.unsigned_abs() < 1 << 53 {
        // Exact in f64, so one correctly rounded division.
        ns as f64 / 1e9
    } else {
        // Stamps since the epoch: whole seconds and the rest apart.
        (ns / 1_000_000_000) as f64 + (ns % 1_000_000_000) as f64 / 1e9
    }
}
