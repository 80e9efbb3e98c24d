//! ROS message definitions, as logs embed them (ROS 2 `ros2msg` schemas in MCAP, ROS 1
//! `message_definition` in bag connection headers), compiled into a decoding plan for the
//! fields a map names.
//!
//! The `.msg` text is parsed by Rerun's `re_ros_msg`; the primitives of the wire formats are
//! read by `re_cdr`'s [`CdrReader`] (ROS 2 CDR: alignment, byte order, bounds) and, for ROS 1's
//! serialisation (little-endian, unaligned), by the small bounds-checked reader below.
//!
//! Why not `re_ros_msg::deserialize::decode_message`: it builds every message as a tree of
//! `BTreeMap<String, Value>` (a few hundred allocations per `nav_msgs/Odometry`, where a map
//! wants a dozen numbers), it recurses through the schema without a depth limit (a schema
//! whose type contains itself overflows the stack: an abort, not an error), and it reserves
//! `Vec::with_capacity(n)` for a sequence of messages with `n` (up to 10^8) read from the
//! message before checking it against the bytes left. The plan here walks the schema once,
//! at compile time, with a depth and size budget; decoding then reads the mapped numbers
//! and skips everything else without allocating, and stops after the last mapped field.

use re_cdr::{BigEndian, ByteOrder, CdrReader, LittleEndian};
use re_ros_msg::MessageSchema;
use re_ros_msg::message_spec::{ArraySize, BuiltInType, ComplexType, MessageSpecification, Type};
use std::collections::HashMap;

/// The wire format of a message definition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// ROS 1: little-endian, unaligned, `time`/`duration` built in.
    Ros1,
    /// ROS 2: CDR with a 4-byte encapsulation header, `builtin_interfaces/Time` as a message.
    Ros2,
}

/// Most nested messages a definition may have (deeper is taken as a recursive type).
const MAX_DEPTH: usize = 48;
/// Most operations a decoding plan may hold (a definition whose nested fixed arrays multiply
/// beyond this is refused rather than expanded).
const MAX_OPS: usize = 200_000;

/// A parsed message definition with the definitions of the types it uses.
#[derive(Debug, Clone)]
pub struct Definition {
    /// The message type (`nav_msgs/msg/Odometry`).
    pub name: String,
    root: MessageSpecification,
    deps: HashMap<String, MessageSpecification>,
    dialect: Dialect,
}

/// What the map wants from a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Want {
    /// A number (any numeric or bool type), as `f64`.
    Number,
    /// A time stamp: a `builtin_interfaces/Time`, a ROS 1 `time`, or an integer field.
    Time,
}

/// Why a wanted field path does not fit a definition.
#[derive(Debug, Clone, PartialEq)]
pub struct PathError {
    /// Index of the wanted field.
    pub want: usize,
    /// What is wrong (`has no field `positon``).
    pub detail: String,
    /// The fields available where the path failed.
    pub known: Vec<String>,
}

/// Scalar wire types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Prim {
    Bool,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Prim {
    fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Prim::F32 | Prim::F64)
    }
}

/// Where a decoded scalar goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Store {
    Skip,
    Num(usize),
    /// Seconds of a time stamp (`times[i] += v * 1e9`).
    Sec(usize),
    /// Nanoseconds of a time stamp (`times[i] += v`).
    Nsec(usize),
    /// An integer taken as a raw time value (the map's `time_unit` scales it).
    RawTime(usize),
}

#[derive(Debug, Clone)]
enum Op {
    Prim(Prim, Store),
    Str,
    /// ROS 1 `time` (unsigned) or `duration` (signed): two 32-bit words.
    Ros1Time {
        signed: bool,
        store: Option<usize>,
    },
    PrimArray {
        prim: Prim,
        fixed: Option<usize>,
        picks: Vec<(usize, Store)>,
    },
    StrArray {
        fixed: Option<usize>,
    },
    Array {
        fixed: Option<usize>,
        skip: Vec<Op>,
        picks: Vec<(usize, Vec<Op>)>,
    },
}

impl Op {
    fn stores(&self) -> bool {
        match self {
            Op::Prim(_, s) => *s != Store::Skip,
            Op::Ros1Time { store, .. } => store.is_some(),
            Op::PrimArray { picks, .. } => !picks.is_empty(),
            Op::Array { picks, .. } => !picks.is_empty(),
            Op::Str | Op::StrArray { .. } => false,
        }
    }
}

/// The decoding plan of one topic: read the wanted fields of each message into slots.
#[derive(Debug, Clone)]
pub struct Plan {
    ops: Vec<Op>,
    dialect: Dialect,
    slots: usize,
    raw_time: Vec<bool>,
}

/// A path segment: `name` or `name[index]`.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Seg<'a> {
    name: &'a str,
    index: Option<usize>,
}

/// Splits `a.b[2].c` into segments; `None` for a malformed path.
fn parse_path(path: &str) -> Option<Vec<Seg<'_>>> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (name, index) = match part.find('[') {
            Some(b) => {
                let inner = part.get(b + 1..)?.strip_suffix(']')?;
                (part.get(..b)?, Some(inner.parse::<usize>().ok()?))
            }
            None => (part, None),
        };
        if name.is_empty() {
            return None;
        }
        segs.push(Seg { name, index });
    }
    Some(segs)
}

/// True for a well-formed field path (`a.b[2].c`).
pub fn valid_path(path: &str) -> bool {
    parse_path(path).is_some()
}

/// `pkg/msg/Name` and `pkg/Name` as `pkg/Name`.
fn normal_name(name: &str) -> String {
    let name = name.trim();
    match name.split('/').collect::<Vec<_>>().as_slice() {
        [pkg, "msg", n] => format!("{pkg}/{n}"),
        _ => name.to_string(),
    }
}

fn package(name: &str) -> Option<&str> {
    name.split_once('/').map(|(p, _)| p)
}

/// Rejects the `.msg` lines `re_ros_msg` 0.36.3 would panic on instead of returning an error:
/// a default or constant value that is a lone quote (`string s "`), which its literal parser
/// slices as `s[1..len - 1]`.
fn check_text(text: &str) -> Result<(), String> {
    for (i, line) in text.lines().enumerate() {
        let code = line.split('#').next().unwrap_or("");
        if code
            .split(|c: char| c.is_whitespace() || c == '=')
            .any(|tok| tok == "\"" || tok == "'")
        {
            return Err(format!(
                "line {} of the definition has an unterminated string literal",
                i + 1
            ));
        }
    }
    Ok(())
}

impl Definition {
    /// Parses the definition text of message type `name` (the `.msg` of the type, then
    /// `===` separators and `MSG: pkg/Type` sections for the types it uses).
    pub fn parse(name: &str, text: &str, dialect: Dialect) -> Result<Self, String> {
        check_text(text)?;
        let schema =
            MessageSchema::parse(&normal_name(name), text).map_err(|e| format!("{e:#}"))?;
        let mut deps = HashMap::new();
        for d in schema.dependencies {
            deps.insert(normal_name(&d.name), d);
        }
        Ok(Self {
            name: name.to_string(),
            root: schema.spec,
            deps,
            dialect,
        })
    }

    /// The definition a complex field type refers to, looked up as ROS does: an absolute
    /// `pkg/Type`, else a relative `Type` in the package of the message using it (ROS 1 also
    /// takes `Header` as `std_msgs/Header`, and a unique type of that name in any package).
    fn resolve(&self, scope: &str, ty: &ComplexType) -> Option<&MessageSpecification> {
        match ty {
            ComplexType::Absolute { package, name } => {
                self.deps.get(&normal_name(&format!("{package}/{name}")))
            }
            ComplexType::Relative { name } => {
                if let Some(p) = package(scope)
                    && let Some(s) = self.deps.get(&format!("{p}/{name}"))
                {
                    return Some(s);
                }
                if name == "Header"
                    && let Some(s) = self.deps.get("std_msgs/Header")
                {
                    return Some(s);
                }
                let mut found = self
                    .deps
                    .iter()
                    .filter(|(k, _)| k.rsplit('/').next() == Some(name.as_str()));
                match (found.next(), found.next()) {
                    (Some((_, s)), None) => Some(s),
                    _ => None,
                }
            }
        }
    }

    /// The numeric leaf fields of the message as paths (`pose.pose.position.x`,
    /// `pose.covariance[0..36]`), with their types, for `auv log inspect --fields`.
    pub fn fields(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        self.leaves(&self.root, "", 0, &mut out);
        out
    }

    fn leaves(
        &self,
        spec: &MessageSpecification,
        prefix: &str,
        depth: usize,
        out: &mut Vec<(String, String)>,
    ) {
        if depth > MAX_DEPTH || out.len() > 10_000 {
            return;
        }
        for f in &spec.fields {
            let path = if prefix.is_empty() {
                f.name.clone()
            } else {
                format!("{prefix}.{}", f.name)
            };
            self.leaf(spec, &f.ty, path, depth, out);
        }
    }

    fn leaf(
        &self,
        scope: &MessageSpecification,
        ty: &Type,
        path: String,
        depth: usize,
        out: &mut Vec<(String, String)>,
    ) {
        match ty {
            Type::BuiltIn(b) => out.push((path, builtin_name(b).to_string())),
            Type::Array { ty, size } => {
                let n = match size {
                    ArraySize::Fixed(n) => format!("0..{n}"),
                    _ => String::new(),
                };
                match ty.as_ref() {
                    Type::BuiltIn(b) => out.push((format!("{path}[{n}]"), builtin_name(b).into())),
                    inner => self.leaf(scope, inner, format!("{path}[{n}]"), depth + 1, out),
                }
            }
            Type::Complex(c) => {
                if let Some(t) = self.ros1_time(c) {
                    out.push((path, t.to_string()));
                } else if let Some(s) = self.resolve(&scope.name, c) {
                    if is_time_struct(s) {
                        out.push((path.clone(), "time".into()));
                    }
                    match s.underlying_type_if_enum_like() {
                        Ok(Some(b)) => out.push((path, builtin_name(b).into())),
                        _ => self.leaves(s, &path, depth + 1, out),
                    }
                } else {
                    out.push((path, "(undefined type)".into()));
                }
            }
        }
    }

    fn ros1_time(&self, c: &ComplexType) -> Option<&'static str> {
        match (self.dialect, c) {
            (Dialect::Ros1, ComplexType::Relative { name }) if name == "time" => Some("time"),
            (Dialect::Ros1, ComplexType::Relative { name }) if name == "duration" => {
                Some("duration")
            }
            _ => None,
        }
    }

    /// Compiles the plan that reads `wants` (field paths and what each must be) from every
    /// message: slot `i` of [`Plan::decode`] receives `wants[i]`.
    pub fn compile(&self, wants: &[(String, Want)]) -> Result<Plan, PathError> {
        let mut parsed = Vec::new();
        for (i, (p, w)) in wants.iter().enumerate() {
            let segs = parse_path(p).ok_or_else(|| PathError {
                want: i,
                detail: format!(
                    "`{p}` is not a field path (expected names joined by `.`, arrays as `name[0]`)"
                ),
                known: Vec::new(),
            })?;
            parsed.push(Wanted {
                slot: i,
                want: *w,
                segs,
            });
        }
        let refs: Vec<(&Wanted, usize)> = parsed.iter().map(|w| (w, 0)).collect();
        let mut c = Compiler {
            def: self,
            ops: 0,
            raw_time: vec![false; wants.len()],
        };
        let mut ops = c.structure(&self.root, &refs, 0)?;
        // Nothing after the last mapped field needs decoding.
        let last = ops.iter().rposition(Op::stores).map_or(0, |i| i + 1);
        ops.truncate(last);
        Ok(Plan {
            ops,
            dialect: self.dialect,
            slots: wants.len(),
            raw_time: c.raw_time,
        })
    }
}

fn builtin_name(b: &BuiltInType) -> &'static str {
    match b {
        BuiltInType::Bool => "bool",
        BuiltInType::Byte => "byte",
        BuiltInType::Char => "char",
        BuiltInType::Float32 => "float32",
        BuiltInType::Float64 => "float64",
        BuiltInType::Int8 => "int8",
        BuiltInType::Int16 => "int16",
        BuiltInType::Int32 => "int32",
        BuiltInType::Int64 => "int64",
        BuiltInType::UInt8 => "uint8",
        BuiltInType::UInt16 => "uint16",
        BuiltInType::UInt32 => "uint32",
        BuiltInType::UInt64 => "uint64",
        BuiltInType::String(_) => "string",
        BuiltInType::WString(_) => "wstring",
    }
}

fn prim_of(b: &BuiltInType) -> Option<Prim> {
    Some(match b {
        BuiltInType::Bool => Prim::Bool,
        BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => Prim::U8,
        BuiltInType::Int8 => Prim::I8,
        BuiltInType::Int16 => Prim::I16,
        BuiltInType::UInt16 => Prim::U16,
        BuiltInType::Int32 => Prim::I32,
        BuiltInType::UInt32 => Prim::U32,
        BuiltInType::Int64 => Prim::I64,
        BuiltInType::UInt64 => Prim::U64,
        BuiltInType::Float32 => Prim::F32,
        BuiltInType::Float64 => Prim::F64,
        BuiltInType::String(_) | BuiltInType::WString(_) => return None,
    })
}

/// `builtin_interfaces/Time`-like: `sec` and `nanosec` (or `nsec`) fields.
fn is_time_struct(s: &MessageSpecification) -> bool {
    let has = |n: &str| s.fields.iter().any(|f| f.name == n);
    s.fields.len() == 2 && has("sec") && (has("nanosec") || has("nsec"))
}

struct Wanted<'a> {
    slot: usize,
    want: Want,
    segs: Vec<Seg<'a>>,
}

struct Compiler<'d> {
    def: &'d Definition,
    ops: usize,
    raw_time: Vec<bool>,
}

impl Compiler<'_> {
    fn count(&mut self, n: usize, slot: usize) -> Result<(), PathError> {
        self.ops += n;
        if self.ops > MAX_OPS {
            return Err(PathError {
                want: slot,
                detail: format!("the message definition expands to more than {MAX_OPS} fields"),
                known: Vec::new(),
            });
        }
        Ok(())
    }

    /// The ops of a message, reading the wanted paths (each at segment `.1`).
    fn structure(
        &mut self,
        spec: &MessageSpecification,
        wants: &[(&Wanted, usize)],
        depth: usize,
    ) -> Result<Vec<Op>, PathError> {
        let slot0 = wants.first().map_or(0, |w| w.0.slot);
        if depth > MAX_DEPTH {
            return Err(PathError {
                want: slot0,
                detail: format!(
                    "the message definition nests deeper than {MAX_DEPTH} levels (a type that contains itself?)"
                ),
                known: Vec::new(),
            });
        }
        for (w, k) in wants {
            let Some(seg) = w.segs.get(*k) else { continue };
            if !spec.fields.iter().any(|f| f.name == seg.name) {
                return Err(PathError {
                    want: w.slot,
                    detail: format!(
                        "has no field `{}`{}",
                        join(&w.segs[..=*k]),
                        if *k > 0 {
                            format!(" (`{}` is a {})", join(&w.segs[..*k]), spec.name)
                        } else {
                            String::new()
                        }
                    ),
                    known: spec.fields.iter().map(|f| f.name.clone()).collect(),
                });
            }
        }
        let mut ops = Vec::new();
        for field in &spec.fields {
            let sub: Vec<(&Wanted, usize)> = wants
                .iter()
                .filter(|(w, k)| w.segs.get(*k).is_some_and(|s| s.name == field.name))
                .copied()
                .collect();
            self.field(spec, &field.ty, &sub, depth, &mut ops)?;
        }
        Ok(ops)
    }

    /// The ops of one field of type `ty`; `wants` name this field at their segment `.1`.
    fn field(
        &mut self,
        scope: &MessageSpecification,
        ty: &Type,
        wants: &[(&Wanted, usize)],
        depth: usize,
        ops: &mut Vec<Op>,
    ) -> Result<(), PathError> {
        let slot0 = wants.first().map_or(0, |w| w.0.slot);
        self.count(1, slot0)?;
        match ty {
            Type::BuiltIn(b) => {
                for (w, k) in wants {
                    self.scalar_ok(w, *k, b, false)?;
                }
                let store = match wants.last() {
                    None => Store::Skip,
                    Some((w, _)) => self.store_of(w, b),
                };
                ops.push(match prim_of(b) {
                    Some(p) => Op::Prim(p, store),
                    None => match b {
                        BuiltInType::WString(_) => {
                            return Err(PathError {
                                want: slot0,
                                detail: "has a `wstring` field before the mapped fields; its CDR layout differs between middlewares, so it cannot be skipped reliably".into(),
                                known: Vec::new(),
                            });
                        }
                        _ => Op::Str,
                    },
                });
            }
            Type::Array { ty: elem, size } => {
                let fixed = match size {
                    ArraySize::Fixed(n) => Some(*n),
                    _ => None,
                };
                for (w, k) in wants {
                    let seg = &w.segs[*k];
                    let Some(i) = seg.index else {
                        return Err(PathError {
                            want: w.slot,
                            detail: format!(
                                "field `{}` is an array: name one element, e.g. `{}[0]`",
                                join(&w.segs[..=*k]),
                                join(&w.segs[..=*k])
                            ),
                            known: Vec::new(),
                        });
                    };
                    if let Some(n) = fixed
                        && i >= n
                    {
                        return Err(PathError {
                            want: w.slot,
                            detail: format!(
                                "field `{}`: index {i} is out of range (the array has {n} elements)",
                                join(&w.segs[..=*k])
                            ),
                            known: Vec::new(),
                        });
                    }
                }
                match elem.as_ref() {
                    Type::BuiltIn(b) => {
                        let mut picks = Vec::new();
                        for (w, k) in wants {
                            self.scalar_ok(w, *k, b, true)?;
                            picks.push((w.segs[*k].index.unwrap_or(0), self.store_of(w, b)));
                        }
                        picks.sort_by_key(|p| p.0);
                        if picks.windows(2).any(|w| w[0].0 == w[1].0) {
                            return Err(PathError {
                                want: slot0,
                                detail: "maps one array element twice (as a number and as a stamp)"
                                    .into(),
                                known: Vec::new(),
                            });
                        }
                        ops.push(match prim_of(b) {
                            Some(prim) => Op::PrimArray { prim, fixed, picks },
                            None => match b {
                                BuiltInType::WString(_) => {
                                    return Err(PathError {
                                        want: slot0,
                                        detail: "has a `wstring[]` field before the mapped fields, which cannot be skipped reliably".into(),
                                        known: Vec::new(),
                                    });
                                }
                                _ => Op::StrArray { fixed },
                            },
                        });
                    }
                    inner => {
                        let mut skip = Vec::new();
                        self.field(scope, inner, &[], depth + 1, &mut skip)?;
                        let mut indices: Vec<usize> =
                            wants.iter().filter_map(|(w, k)| w.segs[*k].index).collect();
                        indices.sort_unstable();
                        indices.dedup();
                        let mut picks = Vec::new();
                        for i in indices {
                            // The element's own type: the wanted paths continue inside it.
                            let sub: Vec<(&Wanted, usize)> = wants
                                .iter()
                                .filter(|(w, k)| w.segs[*k].index == Some(i))
                                .copied()
                                .collect();
                            let mut body = Vec::new();
                            self.element(scope, inner, &sub, depth + 1, &mut body)?;
                            picks.push((i, body));
                        }
                        ops.push(Op::Array { fixed, skip, picks });
                    }
                }
            }
            Type::Complex(c) => {
                if let Some(kind) = self.def.ros1_time(c) {
                    let mut store = None;
                    for (w, k) in wants {
                        if w.segs.len() == k + 1 && w.want == Want::Time {
                            store = Some(w.slot);
                        } else {
                            return Err(PathError {
                                want: w.slot,
                                detail: format!(
                                    "field `{}` is a ROS 1 `{kind}`: map it as a time stamp",
                                    join(&w.segs[..=*k])
                                ),
                                known: Vec::new(),
                            });
                        }
                    }
                    ops.push(Op::Ros1Time {
                        signed: kind == "duration",
                        store,
                    });
                    return Ok(());
                }
                let Some(spec) = self.def.resolve(&scope.name, c) else {
                    let name = match c {
                        ComplexType::Absolute { package, name } => format!("{package}/{name}"),
                        ComplexType::Relative { name } => name.clone(),
                    };
                    return Err(PathError {
                        want: slot0,
                        detail: format!(
                            "uses type `{name}`, which the log's message definition does not define"
                        ),
                        known: Vec::new(),
                    });
                };
                if let Ok(Some(b)) = spec.underlying_type_if_enum_like() {
                    let b = b.clone();
                    return self.field(scope, &Type::BuiltIn(b), wants, depth, ops);
                }
                // Wanted as a whole: only a time stamp may be.
                let mut inner = Vec::new();
                for (w, k) in wants {
                    if w.segs.len() == k + 1 {
                        if w.want == Want::Time && is_time_struct(spec) {
                            for f in &spec.fields {
                                let p = match &f.ty {
                                    Type::BuiltIn(b) => prim_of(b),
                                    _ => None,
                                };
                                let Some(p) = p else {
                                    return Err(PathError {
                                        want: w.slot,
                                        detail: format!(
                                            "field `{}` is not a time stamp",
                                            join(&w.segs)
                                        ),
                                        known: Vec::new(),
                                    });
                                };
                                let store = if f.name == "sec" {
                                    Store::Sec(w.slot)
                                } else {
                                    Store::Nsec(w.slot)
                                };
                                ops.push(Op::Prim(p, store));
                            }
                            return Ok(());
                        }
                        return Err(PathError {
                            want: w.slot,
                            detail: format!(
                                "field `{}` is a message ({}), not a number: name one of its fields",
                                join(&w.segs),
                                spec.name
                            ),
                            known: spec.fields.iter().map(|f| f.name.clone()).collect(),
                        });
                    }
                    inner.push((*w, k + 1));
                }
                let body = self.structure(spec, &inner, depth + 1)?;
                ops.extend(body);
            }
        }
        Ok(())
    }

    /// An element of an array of messages: the wanted paths continue past the array's segment.
    fn element(
        &mut self,
        scope: &MessageSpecification,
        ty: &Type,
        wants: &[(&Wanted, usize)],
        depth: usize,
        ops: &mut Vec<Op>,
    ) -> Result<(), PathError> {
        match ty {
            Type::Complex(_) => {
                // Re-enter as if the element were a field named by the same segment, with the
                // paths continuing after it: `field` consumes the segment at `k`.
                self.field(scope, ty, wants, depth, ops)
            }
            _ => Err(PathError {
                want: wants.first().map_or(0, |w| w.0.slot),
                detail: "nested arrays are not ROS messages".into(),
                known: Vec::new(),
            }),
        }
    }

    fn scalar_ok(
        &mut self,
        w: &Wanted,
        k: usize,
        b: &BuiltInType,
        in_array: bool,
    ) -> Result<(), PathError> {
        let here = join(&w.segs[..=k]);
        if w.segs.len() > k + 1 {
            return Err(PathError {
                want: w.slot,
                detail: format!(
                    "field `{here}` is a {}, it has no field `{}`",
                    builtin_name(b),
                    w.segs[k + 1].name
                ),
                known: Vec::new(),
            });
        }
        if !in_array && w.segs[k].index.is_some() {
            return Err(PathError {
                want: w.slot,
                detail: format!(
                    "field `{}` is a {}, not an array",
                    w.segs[k].name,
                    builtin_name(b)
                ),
                known: Vec::new(),
            });
        }
        match prim_of(b) {
            None => Err(PathError {
                want: w.slot,
                detail: format!("field `{here}` is a {}, not a number", builtin_name(b)),
                known: Vec::new(),
            }),
            Some(p) if w.want == Want::Time && !p.is_integer() => Err(PathError {
                want: w.slot,
                detail: format!(
                    "field `{here}` is a {}, not a time stamp (a Time message or an integer)",
                    builtin_name(b)
                ),
                known: Vec::new(),
            }),
            Some(_) => {
                if w.want == Want::Time {
                    self.raw_time[w.slot] = true;
                }
                Ok(())
            }
        }
    }

    fn store_of(&self, w: &Wanted, _b: &BuiltInType) -> Store {
        match w.want {
            Want::Number => Store::Num(w.slot),
            Want::Time => Store::RawTime(w.slot),
        }
    }
}

fn join(segs: &[Seg]) -> String {
    segs.iter()
        .map(|s| match s.index {
            Some(i) => format!("{}[{i}]", s.name),
            None => s.name.to_string(),
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// The primitives of a wire format, bounds-checked: every read fails cleanly at the end of
/// the message.
trait Wire {
    fn prim(&mut self, p: Prim) -> Result<f64, String>;
    fn prim_i64(&mut self, p: Prim) -> Result<i64, String>;
    fn skip_prims(&mut self, p: Prim, n: usize) -> Result<(), String>;
    fn skip_string(&mut self) -> Result<(), String>;
    fn count(&mut self) -> Result<usize, String>;
    fn remaining(&self) -> usize;
}

struct Cdr<'a, BO: ByteOrder>(CdrReader<'a, BO>);

fn eof<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

impl<BO: ByteOrder> Wire for Cdr<'_, BO> {
    fn prim(&mut self, p: Prim) -> Result<f64, String> {
        let r = &mut self.0;
        Ok(match p {
            Prim::Bool => f64::from(r.read_u8().map_err(eof)?),
            Prim::I8 => f64::from(r.read_i8().map_err(eof)?),
            Prim::U8 => f64::from(r.read_u8().map_err(eof)?),
            Prim::I16 => f64::from(r.read_i16().map_err(eof)?),
            Prim::U16 => f64::from(r.read_u16().map_err(eof)?),
            Prim::I32 => f64::from(r.read_i32().map_err(eof)?),
            Prim::U32 => f64::from(r.read_u32().map_err(eof)?),
            Prim::I64 => r.read_i64().map_err(eof)? as f64,
            Prim::U64 => r.read_u64().map_err(eof)? as f64,
            Prim::F32 => f64::from(r.read_f32().map_err(eof)?),
            Prim::F64 => r.read_f64().map_err(eof)?,
        })
    }

    fn prim_i64(&mut self, p: Prim) -> Result<i64, String> {
        let r = &mut self.0;
        Ok(match p {
            Prim::I64 => r.read_i64().map_err(eof)?,
            Prim::U64 => i64::try_from(r.read_u64().map_err(eof)?)
                .map_err(|_| "a time stamp beyond 2^63 ns".to_string())?,
            p => self.prim(p)? as i64,
        })
    }

    fn skip_prims(&mut self, p: Prim, n: usize) -> Result<(), String> {
        if n == 0 {
            return Ok(());
        }
        let bytes = n
            .checked_mul(p.size())
            .ok_or_else(|| "an array longer than the message".to_string())?;
        self.0.align(p.size()).map_err(eof)?;
        self.0.read_bytes(bytes).map_err(eof)?;
        Ok(())
    }

    fn skip_string(&mut self) -> Result<(), String> {
        self.0.read_byte_sequence().map_err(eof)?;
        Ok(())
    }

    fn count(&mut self) -> Result<usize, String> {
        let n = self.0.read_u32().map_err(eof)? as usize;
        if n > self.0.remaining() {
            return Err(format!(
                "a sequence of {n} elements in the {} bytes left of the message",
                self.0.remaining()
            ));
        }
        Ok(n)
    }

    fn remaining(&self) -> usize {
        self.0.remaining()
    }
}

/// ROS 1 serialisation: little-endian, no alignment, `u32` lengths.
struct Ros1<'a> {
    data: &'a [u8],
}

impl<'a> Ros1<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.data.len() {
            return Err("unexpected end of message".into());
        }
        let (a, b) = self.data.split_at(n);
        self.data = b;
        Ok(a)
    }

    fn word<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let b = self.take(N)?;
        let mut w = [0u8; N];
        w.copy_from_slice(b);
        Ok(w)
    }
}

impl Wire for Ros1<'_> {
    fn prim(&mut self, p: Prim) -> Result<f64, String> {
        Ok(match p {
            Prim::Bool | Prim::U8 => f64::from(self.word::<1>()?[0]),
            Prim::I8 => f64::from(i8::from_le_bytes(self.word()?)),
            Prim::I16 => f64::from(i16::from_le_bytes(self.word()?)),
            Prim::U16 => f64::from(u16::from_le_bytes(self.word()?)),
            Prim::I32 => f64::from(i32::from_le_bytes(self.word()?)),
            Prim::U32 => f64::from(u32::from_le_bytes(self.word()?)),
            Prim::I64 => i64::from_le_bytes(self.word()?) as f64,
            Prim::U64 => u64::from_le_bytes(self.word()?) as f64,
            Prim::F32 => f64::from(f32::from_le_bytes(self.word()?)),
            Prim::F64 => f64::from_le_bytes(self.word()?),
        })
    }

    fn prim_i64(&mut self, p: Prim) -> Result<i64, String> {
        Ok(match p {
            Prim::I64 => i64::from_le_bytes(self.word()?),
            Prim::U64 => i64::try_from(u64::from_le_bytes(self.word()?))
                .map_err(|_| "a time stamp beyond 2^63 ns".to_string())?,
            p => self.prim(p)? as i64,
        })
    }

    fn skip_prims(&mut self, p: Prim, n: usize) -> Result<(), String> {
        let bytes = n
            .checked_mul(p.size())
            .ok_or_else(|| "an array longer than the message".to_string())?;
        self.take(bytes).map(|_| ())
    }

    fn skip_string(&mut self) -> Result<(), String> {
        let n = u32::from_le_bytes(self.word()?) as usize;
        self.take(n).map(|_| ())
    }

    fn count(&mut self) -> Result<usize, String> {
        let n = u32::from_le_bytes(self.word()?) as usize;
        if n > self.data.len() {
            return Err(format!(
                "a sequence of {n} elements in the {} bytes left of the message",
                self.data.len()
            ));
        }
        Ok(n)
    }

    fn remaining(&self) -> usize {
        self.data.len()
    }
}

impl Plan {
    /// Number of slots (the wanted fields).
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// True when wanted time slot `i` is a plain integer (scaled by the map's `time_unit`)
    /// rather than a Time message (nanoseconds).
    pub fn raw_time(&self, i: usize) -> bool {
        self.raw_time.get(i).copied().unwrap_or(false)
    }

    /// Decodes one message: `nums[i]` and `times[i]` (ns, or the raw integer) receive the
    /// wanted field `i` (numbers and times respectively; other entries are left as they are).
    pub fn decode(
        &self,
        payload: &[u8],
        nums: &mut [f64],
        times: &mut [i64],
    ) -> Result<(), String> {
        if nums.len() < self.slots || times.len() < self.slots {
            return Err("slot buffers shorter than the plan".into());
        }
        for (i, raw) in self.raw_time.iter().enumerate() {
            if !raw {
                times[i] = 0;
            }
        }
        match self.dialect {
            Dialect::Ros1 => run(&self.ops, &mut Ros1 { data: payload }, nums, times),
            Dialect::Ros2 => {
                let (head, body) = payload.split_at_checked(4).ok_or_else(|| {
                    "a CDR message shorter than its 4-byte encapsulation header".to_string()
                })?;
                match (head[0], head[1]) {
                    (0, 1) => run(
                        &self.ops,
                        &mut Cdr(CdrReader::<LittleEndian>::new(body)),
                        nums,
                        times,
                    ),
                    (0, 0) => run(
                        &self.ops,
                        &mut Cdr(CdrReader::<BigEndian>::new(body)),
                        nums,
                        times,
                    ),
                    (a, b) => Err(format!(
                        "CDR encapsulation {a:#04x}{b:02x} is not plain CDR (0x0000 or 0x0001)"
                    )),
                }
            }
        }
    }
}

fn put(store: Store, v: f64, raw: i64, nums: &mut [f64], times: &mut [i64]) {
    match store {
        Store::Skip => {}
        Store::Num(i) => nums[i] = v,
        Store::Sec(i) => times[i] = times[i].saturating_add(raw.saturating_mul(1_000_000_000)),
        Store::Nsec(i) => times[i] = times[i].saturating_add(raw),
        Store::RawTime(i) => times[i] = raw,
    }
}

fn run<W: Wire>(ops: &[Op], w: &mut W, nums: &mut [f64], times: &mut [i64]) -> Result<(), String> {
    for op in ops {
        match op {
            Op::Prim(p, store) => match store {
                Store::Skip => w.skip_prims(*p, 1)?,
                Store::Num(_) => {
                    let v = w.prim(*p)?;
                    put(*store, v, 0, nums, times);
                }
                _ => {
                    let v = w.prim_i64(*p)?;
                    put(*store, 0.0, v, nums, times);
                }
            },
            Op::Str => w.skip_string()?,
            Op::Ros1Time { signed, store } => {
                let s = w.prim_i64(if *signed { Prim::I32 } else { Prim::U32 })?;
                let ns = w.prim_i64(if *signed { Prim::I32 } else { Prim::U32 })?;
                if let Some(i) = store {
                    times[*i] = s.saturating_mul(1_000_000_000).saturating_add(ns);
                }
            }
            Op::PrimArray { prim, fixed, picks } => {
                let n = match fixed {
                    Some(n) => *n,
                    None => w.count()?,
                };
                let mut at = 0;
                for (i, store) in picks {
                    if *i >= n {
                        return Err(format!(
                            "the array has {n} elements, the map wants element {i}"
                        ));
                    }
                    w.skip_prims(*prim, i.saturating_sub(at))?;
                    if matches!(store, Store::Num(_)) {
                        let v = w.prim(*prim)?;
                        put(*store, v, 0, nums, times);
                    } else {
                        let v = w.prim_i64(*prim)?;
                        put(*store, 0.0, v, nums, times);
                    }
                    at = i + 1;
                }
                w.skip_prims(*prim, n - at)?;
            }
            Op::StrArray { fixed } => {
                let n = match fixed {
                    Some(n) => *n,
                    None => w.count()?,
                };
                if n > w.remaining() {
                    return Err(format!("an array of {n} strings longer than the message"));
                }
                for _ in 0..n {
                    w.skip_string()?;
                }
            }
            Op::Array { fixed, skip, picks } => {
                let n = match fixed {
                    Some(n) => *n,
                    None => w.count()?,
                };
                if n > w.remaining() {
                    return Err(format!("an array of {n} messages longer than the message"));
                }
                let mut next = picks.iter().peekable();
                for i in 0..n {
                    match next.peek() {
                        Some((j, body)) if *j == i => {
                            run(body, w, nums, times)?;
                            next.next();
                        }
                        _ => run(skip, w, nums, times)?,
                    }
                }
                if let Some((j, _)) = next.next() {
                    return Err(format!(
                        "the array has {n} elements, the map wants element {j}"
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cdr_le(body: &[u8]) -> Vec<u8> {
        let mut v = vec![0, 1, 0, 0];
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn plan_reads_wanted_fields_and_skips_the_rest() {
        let text = "string name\nfloat64[] xs\nPoint p\nint32 k\n================\nMSG: pkg/Point\nfloat32 x\nfloat64 y\n";
        let def = Definition::parse("pkg/msg/T", text, Dialect::Ros2).unwrap();
        let plan = def
            .compile(&[("p.y".into(), Want::Number), ("xs[1]".into(), Want::Number)])
            .unwrap();
        // name "ab\0" (len 3), xs = [1.5, 2.5], p = (x 0.5f32, y -4.0), k = 7 (not decoded).
        let mut b = Vec::new();
        b.extend_from_slice(&3u32.to_le_bytes());
        b.extend_from_slice(b"ab\0");
        b.push(0); // pad to 4
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&[0; 4]); // float64 elements align to 8
        b.extend_from_slice(&1.5f64.to_le_bytes());
        b.extend_from_slice(&2.5f64.to_le_bytes());
        b.extend_from_slice(&0.5f32.to_le_bytes());
        b.extend_from_slice(&[0; 4]); // pad to 8
        b.extend_from_slice(&(-4.0f64).to_le_bytes());
        let mut nums = [f64::NAN; 2];
        let mut times = [0i64; 2];
        plan.decode(&cdr_le(&b), &mut nums, &mut times).unwrap();
        assert_eq!(nums, [-4.0, 2.5]);
        // A sequence count beyond the message is an error, not an allocation.
        let mut bad = b.clone();
        bad[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(plan.decode(&cdr_le(&bad), &mut nums, &mut times).is_err());
        // Cut short: an error.
        assert!(
            plan.decode(&cdr_le(&b[..20]), &mut nums, &mut times)
                .is_err()
        );
    }

    #[test]
    fn ros1_time_and_header_resolve() {
        let text = "Header header\nfloat64 data\n================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";
        let def = Definition::parse("std_msgs/Stamped", text, Dialect::Ros1).unwrap();
        let plan = def
            .compile(&[
                ("data".into(), Want::Number),
                ("header.stamp".into(), Want::Time),
            ])
            .unwrap();
        let mut b = Vec::new();
        b.extend_from_slice(&9u32.to_le_bytes());
        b.extend_from_slice(&12u32.to_le_bytes());
        b.extend_from_slice(&345u32.to_le_bytes());
        b.extend_from_slice(&1u32.to_le_bytes());
        b.push(b'x');
        b.extend_from_slice(&0.25f64.to_le_bytes());
        let mut nums = [f64::NAN; 2];
        let mut times = [0i64; 2];
        plan.decode(&b, &mut nums, &mut times).unwrap();
        assert_eq!(nums[0], 0.25);
        assert_eq!(times[1], 12_000_000_345);
    }

    #[test]
    fn hostile_definitions_are_errors() {
        // A type that contains itself: refused at compile time, not a stack overflow.
        let text = "Node next\nfloat64 v\n================\nMSG: pkg/Node\nNode next\nfloat64 v\n";
        let def = Definition::parse("pkg/Node", text, Dialect::Ros2).unwrap();
        let e = def.compile(&[("v".into(), Want::Number)]).unwrap_err();
        assert!(e.detail.contains("deeper"), "{}", e.detail);
        // Types that double at each level (2^24 fields from 24 lines): refused by the budget.
        let mut text = String::from("L0 a\nL0 b\nfloat64 v\n");
        for i in 0..24 {
            text.push_str(&format!("===\nMSG: pkg/L{i}\nL{} a\nL{} b\n", i + 1, i + 1));
        }
        text.push_str("===\nMSG: pkg/L24\nfloat64 x\n");
        let def = Definition::parse("pkg/T", &text, Dialect::Ros2).unwrap();
        let e = def.compile(&[("v".into(), Want::Number)]).unwrap_err();
        assert!(e.detail.contains("expands"), "{}", e.detail);
        // A lone quote as a default value (re_ros_msg 0.36.3 would slice it and panic).
        assert!(Definition::parse("pkg/T", "string s \"\n", Dialect::Ros2).is_err());
        assert!(Definition::parse("pkg/T", "string S='\n", Dialect::Ros2).is_err());
        // An undefined type is named.
        let def = Definition::parse("pkg/T", "Missing m\nfloat64 v\n", Dialect::Ros2).unwrap();
        let e = def.compile(&[("v".into(), Want::Number)]).unwrap_err();
        assert!(e.detail.contains("`Missing`"), "{}", e.detail);
    }
}
