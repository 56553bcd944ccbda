//! ROS 2 message definitions as MCAP's `ros2msg` schema encoding stores them: the `.msg` text
//! of the channel's type, then the definition of every type it uses, each after a line of
//! `=` characters (three or more) and a `MSG: pkg/Type` line (mcap-ros2-support and rosbag2
//! write it so).
//!
//! Lines follow rosidl's rules: a comment starts at the first `#`; a line is `TYPE NAME`,
//! optionally followed by a default value (ignored: CDR writes every field), or a constant
//! `TYPE NAME=VALUE` (skipped: constants are not serialized). Types: the primitives, `string`
//! and `wstring` (optionally bounded, `string<=10`), and other messages as `pkg/Type`,
//! `pkg/msg/Type` or `Type` (same package; `Header` alone is `std_msgs/Header`); arrays
//! `T[]`, `T[N]`, `T[<=N]`. `builtin_interfaces/Time` and `Duration` are known without being
//! appended.
//!
//! Hand-written rather than through the `ros2msg` crate (0.5): that crate parses single `.msg`
//! files, not the appended form above, and pulls in a code generator (`syn`, `quote`,
//! `prettyplease`, `pest`, `regex`; 46 s of release build on two cores) for the hundred lines
//! needed here, which are only types, names and array shapes.

use std::collections::HashMap;

/// The primitive types of ROS 2 messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Prim {
    Bool,
    Byte,
    Char,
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
    fn parse(s: &str) -> Option<Prim> {
        Some(match s {
            "bool" => Prim::Bool,
            "byte" => Prim::Byte,
            "char" => Prim::Char,
            "int8" => Prim::I8,
            "uint8" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            _ => return None,
        })
    }

    /// Size in bytes, which is also its CDR alignment.
    pub(crate) fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::Byte | Prim::Char | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }

    /// Whether its values are signals (numbers, not flags or characters).
    pub(crate) fn is_numeric(self) -> bool {
        !matches!(self, Prim::Bool | Prim::Byte | Prim::Char)
    }

    /// Whether it can hold a time in ns (a 64-bit integer).
    pub(crate) fn is_integer(self) -> bool {
        matches!(
            self,
            Prim::I8
                | Prim::U8
                | Prim::I16
                | Prim::U16
                | Prim::I32
                | Prim::U32
                | Prim::I64
                | Prim::U64
        )
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Prim::Bool => "bool",
            Prim::Byte => "byte",
            Prim::Char => "char",
            Prim::I8 => "int8",
            Prim::U8 => "uint8",
            Prim::I16 => "int16",
            Prim::U16 => "uint16",
            Prim::I32 => "int32",
            Prim::U32 => "uint32",
            Prim::I64 => "int64",
            Prim::U64 => "uint64",
            Prim::F32 => "float32",
            Prim::F64 => "float64",
        }
    }
}

/// The element type of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum FieldType {
    Prim(Prim),
    String,
    WString,
    /// Another message, by its normalised name `pkg/Type`.
    Msg(String),
}

/// Whether a field is one element or an array of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Array {
    Single,
    /// `T[N]`: N elements, no length on the wire.
    Fixed(usize),
    /// `T[<=N]` or `T[]`: a u32 count, then the elements.
    Sequence,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FieldDef {
    pub name: String,
    pub ty: FieldType,
    pub array: Array,
}

impl FieldDef {
    /// The type as a `.msg` file writes it (for `inspect`).
    pub(crate) fn type_text(&self) -> String {
        let base = match &self.ty {
            FieldType::Prim(p) => p.name().to_string(),
            FieldType::String => "string".into(),
            FieldType::WString => "wstring".into(),
            FieldType::Msg(m) => m.clone(),
        };
        match self.array {
            Array::Single => base,
            Array::Fixed(n) => format!("{base}[{n}]"),
            Array::Sequence => format!("{base}[]"),
        }
    }
}

/// Deepest nesting of messages accepted (a schema that nests deeper, or refers to itself, is
/// refused rather than walked forever).
pub(crate) const MAX_DEPTH: usize = 32;

/// The parsed definitions of one schema: the root type and every type it uses.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MsgDefs {
    pub root: String,
    pub defs: HashMap<String, Vec<FieldDef>>,
}

impl MsgDefs {
    /// The fields of message `name` (`pkg/Type`).
    pub(crate) fn fields(&self, name: &str) -> &[FieldDef] {
        self.defs.get(name).map_or(&[], |v| v.as_slice())
    }
}

/// `pkg/msg/Type` and `pkg/Type` both become `pkg/Type`.
fn normalise(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').filter(|p| !p.is_empty()).collect();
    match parts.as_slice() {
        [pkg, "msg", t] => format!("{pkg}/{t}"),
        _ => parts.join("/"),
    }
}

fn package_of(name: &str) -> &str {
    name.split('/').next().unwrap_or("")
}

fn parse_count(s: &str, line: &str) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .map_err(|_| format!("array size `{s}` in `{line}` is not a number"))
}

/// One field line (comment already removed), or `None` for a constant.
fn parse_line(line: &str, pkg: &str) -> Result<Option<FieldDef>, String> {
    let line = line.trim();
    let (ty, rest) = line
        .split_once(char::is_whitespace)
        .ok_or_else(|| format!("`{line}` has a type but no field name"))?;
    let rest = rest.trim_start();
    if rest.contains('=') {
        return Ok(None);
    }
    let name = rest
        .split_whitespace()
        .next()
        .unwrap_or_default()
        .to_string();
    let (base, array) = match ty.find('[') {
        None => (ty, Array::Single),
        Some(i) => {
            let inner = ty[i + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("`{ty}` in `{line}` has no closing `]`"))?;
            let array = if inner.is_empty() {
                Array::Sequence
            } else if let Some(n) = inner.strip_prefix("<=") {
                parse_count(n, line)?;
                Array::Sequence
            } else {
                Array::Fixed(parse_count(inner, line)?)
            };
            (&ty[..i], array)
        }
    };
    let base = base.split_once("<=").map_or(base, |(b, _)| b);
    let ty = match base {
        "string" => FieldType::String,
        "wstring" => FieldType::WString,
        "time" => FieldType::Msg("builtin_interfaces/Time".into()),
        "duration" => FieldType::Msg("builtin_interfaces/Duration".into()),
        "Header" => FieldType::Msg("std_msgs/Header".into()),
        b => match Prim::parse(b) {
            Some(p) => FieldType::Prim(p),
            None if b.contains('/') => FieldType::Msg(normalise(b)),
            None if b.is_empty() => return Err(format!("`{line}` has an empty type")),
            None => FieldType::Msg(format!("{pkg}/{b}")),
        },
    };
    Ok(Some(FieldDef { name, ty, array }))
}

/// Parse the schema text of type `name` (the schema record's name, `sensor_msgs/msg/Imu`).
pub(crate) fn parse(name: &str, text: &str) -> Result<MsgDefs, String> {
    let root = normalise(name);
    let mut defs: HashMap<String, Vec<FieldDef>> = HashMap::new();
    let mut current = root.clone();
    let mut fields: Vec<FieldDef> = Vec::new();
    let mut first_line = true;
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        if line.len() >= 3 && line.bytes().all(|b| b == b'=') {
            defs.insert(std::mem::take(&mut current), std::mem::take(&mut fields));
            first_line = true;
            continue;
        }
        if first_line && let Some(m) = line.strip_prefix("MSG:") {
            current = normalise(m.trim());
            first_line = false;
            continue;
        }
        first_line = false;
        if current.is_empty() {
            return Err(format!(
                "a definition after a `===` line has no `MSG: pkg/Type` line (at `{line}`)"
            ));
        }
        let pkg = package_of(&current).to_string();
        if let Some(f) = parse_line(line, &pkg).map_err(|e| format!("type `{current}`: {e}"))? {
            fields.push(f);
        }
    }
    defs.insert(current, fields);
    defs.remove("");
    for builtin in ["builtin_interfaces/Time", "builtin_interfaces/Duration"] {
        defs.entry(builtin.into()).or_insert_with(|| {
            vec![
                FieldDef {
                    name: "sec".into(),
                    ty: FieldType::Prim(Prim::I32),
                    array: Array::Single,
                },
                FieldDef {
                    name: "nanosec".into(),
                    ty: FieldType::Prim(Prim::U32),
                    array: Array::Single,
                },
            ]
        });
    }
    let defs = MsgDefs { root, defs };
    check(&defs, &defs.root, 0)?;
    Ok(defs)
}

/// Every type used is defined and nesting stays within [`MAX_DEPTH`] (memoised: a schema that
/// uses one type many times over is checked once per type).
fn check(defs: &MsgDefs, name: &str, depth: usize) -> Result<(), String> {
    fn depth_of<'a>(
        defs: &'a MsgDefs,
        name: &'a str,
        level: usize,
        memo: &mut HashMap<&'a str, usize>,
    ) -> Result<usize, String> {
        if level > MAX_DEPTH {
            return Err(format!(
                "type `{name}` nests more than {MAX_DEPTH} messages deep (or refers to itself)"
            ));
        }
        if let Some(&d) = memo.get(name) {
            return Ok(d);
        }
        let Some(fields) = defs.defs.get(name) else {
            return Err(format!(
                "type `{name}` is used but its definition is not in the schema"
            ));
        };
        let mut d = 0;
        for f in fields {
            if let FieldType::Msg(m) = &f.ty {
                d = d.max(1 + depth_of(defs, m, level + 1, memo)?);
            }
        }
        if level + d > MAX_DEPTH {
            return Err(format!(
                "type `{name}` nests more than {MAX_DEPTH} messages deep (or refers to itself)"
            ));
        }
        memo.insert(name, d);
        Ok(d)
    }
    depth_of(defs, name, depth, &mut HashMap::new()).map(|_| ())
}

/// Whether `name` is a time type (`builtin_interfaces/Time`, or a message with exactly the
/// fields `sec` and `nanosec`).
pub(crate) fn is_time(defs: &MsgDefs, name: &str) -> bool {
    let f = defs.fields(name);
    name == "builtin_interfaces/Time"
        || (f.len() == 2
            && f[0].name == "sec"
            && f[1].name == "nanosec"
            && f.iter().all(|x| x.array == Array::Single))
}

#[cfg(test)]
mod tests {
    use super::*;

    const IMU: &str = "# This is a message to hold data from an IMU\n\
std_msgs/Header header # time\n\n\
geometry_msgs/Quaternion orientation\n\
float64[9] orientation_covariance # Row major about x, y, z axes\n\
geometry_msgs/Vector3 linear_acceleration\n\
================================================================================\n\
MSG: std_msgs/Header\n\
builtin_interfaces/Time stamp\n\
string frame_id\n\
================================================================================\n\
MSG: geometry_msgs/Quaternion\n\
float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n\
================================================================================\n\
MSG: geometry_msgs/Vector3\n\
float64 x\nfloat64 y\nfloat64 z\n";

    #[test]
    fn imu_with_appended_definitions() {
        let d = parse("sensor_msgs/msg/Imu", IMU).unwrap();
        assert_eq!(d.root, "sensor_msgs/Imu");
        let f = d.fields("sensor_msgs/Imu");
        assert_eq!(f.len(), 4);
        assert_eq!(f[0].ty, FieldType::Msg("std_msgs/Header".into()));
        assert_eq!(f[2].array, Array::Fixed(9));
        assert_eq!(d.fields("geometry_msgs/Quaternion").len(), 4);
        assert!(is_time(&d, "builtin_interfaces/Time"));
        assert_eq!(d.fields("std_msgs/Header")[1].ty, FieldType::String);
    }

    #[test]
    fn constants_defaults_bounds_and_local_types() {
        let t = "int32 X=5\nstring FOO=\"a\"\nstring<=10 name \"ab\"\nfloat32[<=5] vals [1.0, 2.0]\n\
                 uint8[] data\nint64 k 7\nVector3 local\nstring<=4[3] tags\nbool[2] flags\n\
                 ===\nMSG: pkg/Vector3\nfloat64 x\n";
        let d = parse("pkg/msg/T", t).unwrap();
        let f = d.fields("pkg/T");
        let names: Vec<&str> = f.iter().map(|x| x.name.as_str()).collect();
        assert_eq!(
            names,
            ["name", "vals", "data", "k", "local", "tags", "flags"]
        );
        assert_eq!(f[0].ty, FieldType::String);
        assert_eq!(f[1].array, Array::Sequence);
        assert_eq!(f[4].ty, FieldType::Msg("pkg/Vector3".into()));
        assert_eq!(f[5].array, Array::Fixed(3));
        assert_eq!(f[5].ty, FieldType::String);
    }

    #[test]
    fn bad_schemas_are_refused_with_the_reason() {
        let e = parse("a/B", "pkg/Missing m\n").unwrap_err();
        assert!(e.contains("`pkg/Missing` is used but"), "{e}");
        let e = parse("a/B", "a/B self\n").unwrap_err();
        assert!(e.contains("nests more than"), "{e}");
        let e = parse("a/B", "float64[x] v\n").unwrap_err();
        assert!(e.contains("not a number"), "{e}");
        let e = parse("a/B", "float64\n").unwrap_err();
        assert!(e.contains("no field name"), "{e}");
        let e = parse("a/B", "float64[3 v\n").unwrap_err();
        assert!(e.contains("closing"), "{e}");
    }
}
