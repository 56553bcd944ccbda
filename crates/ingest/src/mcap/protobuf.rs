//! Protobuf messages (schema encoding `protobuf`: the schema record holds a serialized
//! `FileDescriptorSet`, its name the message's full name), decoded by the descriptors.
//!
//! `prost-reflect` reads the descriptors (`DescriptorPool::decode`). The values are then
//! picked from the wire format by a plan compiled per wanted set of signals, which visits only
//! the fields on the way to a wanted value and jumps over the rest by their length: no
//! allocation per message, where `DynamicMessage::decode` builds every field of every message
//! (the tests check the plan against `DynamicMessage` on the same bytes). Semantics follow the
//! protobuf rules: a scalar left out of a message is its default (0 in proto3), the last
//! occurrence of a scalar wins, repeated numbers may come packed or one by one, a nested
//! message given twice is merged.
//!
//! Time (see [`super::layout`]): `header.stamp`, `timestamp` or `stamp` of type
//! `google.protobuf.Timestamp` (the foxglove schemas' `timestamp`); a message without it
//! set falls back to `log_time`.

use super::layout::{
    Decoded, FieldSignal, Layout, MessageDecoder, NS_FIELDS, StampRule, Target, join, settle,
    stamp_ns, stamp_targets, targets, under,
};
use prost_reflect::{DescriptorPool, FieldDescriptor, Kind, MessageDescriptor};
use std::collections::HashMap;

/// Deepest nesting of messages walked for signals (protobuf messages may refer to themselves).
const MAX_DEPTH: usize = 16;

/// Most signals listed for one schema, and most fields visited listing them.
const MAX_SIGNALS: usize = 4096;
const MAX_VISITS: usize = 1 << 20;

const TIMESTAMP: &str = "google.protobuf.Timestamp";

/// A protobuf schema: its message descriptor, signals and time rule.
pub(crate) struct ProtoLayout {
    desc: MessageDescriptor,
    signals: Vec<FieldSignal>,
    stamp: StampRule,
}

/// The numeric kinds, by how they are read from the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Num {
    Double,
    Float,
    Int32,
    Int64,
    Uint32,
    Uint64,
    Sint32,
    Sint64,
    Fixed32,
    Fixed64,
    Sfixed32,
    Sfixed64,
}

impl Num {
    fn of(k: &Kind) -> Option<Num> {
        Some(match k {
            Kind::Double => Num::Double,
            Kind::Float => Num::Float,
            Kind::Int32 => Num::Int32,
            Kind::Int64 => Num::Int64,
            Kind::Uint32 => Num::Uint32,
            Kind::Uint64 => Num::Uint64,
            Kind::Sint32 => Num::Sint32,
            Kind::Sint64 => Num::Sint64,
            Kind::Fixed32 => Num::Fixed32,
            Kind::Fixed64 => Num::Fixed64,
            Kind::Sfixed32 => Num::Sfixed32,
            Kind::Sfixed64 => Num::Sfixed64,
            _ => return None,
        })
    }

    /// Wire type of one element: 0 varint, 1 fixed 64-bit, 5 fixed 32-bit.
    fn wire(self) -> u8 {
        match self {
            Num::Double | Num::Fixed64 | Num::Sfixed64 => 1,
            Num::Float | Num::Fixed32 | Num::Sfixed32 => 5,
            _ => 0,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Num::Double => "double",
            Num::Float => "float",
            Num::Int32 => "int32",
            Num::Int64 => "int64",
            Num::Uint32 => "uint32",
            Num::Uint64 => "uint64",
            Num::Sint32 => "sint32",
            Num::Sint64 => "sint64",
            Num::Fixed32 => "fixed32",
            Num::Fixed64 => "fixed64",
            Num::Sfixed32 => "sfixed32",
            Num::Sfixed64 => "sfixed64",
        }
    }

    /// The value of a varint as this kind, exactly as an integer.
    fn of_varint(self, v: u64) -> i128 {
        match self {
            Num::Int32 => v as i32 as i128,
            Num::Uint32 => v as u32 as i128,
            Num::Sint32 => {
                let u = v as u32;
                ((u >> 1) as i32 ^ -((u & 1) as i32)) as i128
            }
            Num::Sint64 => ((v >> 1) as i64 ^ -((v & 1) as i64)) as i128,
            Num::Uint64 => v as i128,
            _ => v as i64 as i128,
        }
    }
}

impl ProtoLayout {
    /// Decode the `FileDescriptorSet` in `data` and find message `name` in it.
    pub(crate) fn new(name: &str, data: &[u8]) -> Result<Self, String> {
        let pool = DescriptorPool::decode(data)
            .map_err(|e| format!("the schema is not a valid FileDescriptorSet ({e})"))?;
        let desc = pool.get_message_by_name(name).ok_or_else(|| {
            format!("the schema's FileDescriptorSet does not define message `{name}`")
        })?;
        let stamp = stamp_rule(&desc);
        let mut signals = Vec::new();
        collect(&desc, "", 0, &mut signals, &mut 0)?;
        settle(&mut signals, &stamp);
        Ok(ProtoLayout {
            desc,
            signals,
            stamp,
        })
    }

    /// The message descriptor (for the reference decoding in tests).
    #[cfg(test)]
    pub(crate) fn descriptor(&self) -> &MessageDescriptor {
        &self.desc
    }
}

fn is_timestamp(f: &FieldDescriptor) -> bool {
    !f.is_list() && matches!(f.kind(), Kind::Message(m) if m.full_name() == TIMESTAMP)
}

fn stamp_rule(desc: &MessageDescriptor) -> StampRule {
    if let Some(h) = desc.get_field_by_name("header")
        && !h.is_list()
        && let Kind::Message(hm) = h.kind()
        && hm
            .get_field_by_name("stamp")
            .is_some_and(|s| is_timestamp(&s))
    {
        return StampRule::Time("header.stamp".into());
    }
    for name in ["timestamp", "stamp"] {
        if desc
            .get_field_by_name(name)
            .is_some_and(|f| is_timestamp(&f))
        {
            return StampRule::Time(name.into());
        }
    }
    for name in NS_FIELDS {
        if let Some(f) = desc.get_field_by_name(name)
            && !f.is_list()
            && Num::of(&f.kind()).is_some_and(|n| !matches!(n, Num::Double | Num::Float))
        {
            return StampRule::Nanos(name.into());
        }
    }
    StampRule::LogTime
}

fn collect(
    desc: &MessageDescriptor,
    prefix: &str,
    depth: usize,
    out: &mut Vec<FieldSignal>,
    visits: &mut usize,
) -> Result<(), String> {
    for f in desc.fields() {
        *visits += 1;
        if *visits > MAX_VISITS || out.len() > MAX_SIGNALS {
            return Err(format!(
                "message `{}` unrolls to more than {MAX_SIGNALS} signals or {MAX_VISITS} fields",
                desc.full_name()
            ));
        }
        let path = join(prefix, f.name());
        let kind = f.kind();
        if let Some(n) = Num::of(&kind) {
            if f.is_list() {
                out.push(FieldSignal::array(
                    path,
                    format!("repeated {}", n.name()),
                    None,
                ));
            } else {
                out.push(FieldSignal::scalar(path, n.name().to_string()));
            }
        } else if let Kind::Message(m) = kind
            && !f.is_list()
            && !f.is_map()
            && depth < MAX_DEPTH
        {
            collect(&m, &path, depth + 1, out, visits)?;
        }
    }
    Ok(())
}

impl Layout for ProtoLayout {
    fn encoding(&self) -> &'static str {
        "protobuf"
    }

    fn signals(&self) -> &[FieldSignal] {
        &self.signals
    }

    fn stamp(&self) -> &StampRule {
        &self.stamp
    }

    fn decoder(&self, wanted: &[usize]) -> Box<dyn MessageDecoder> {
        let parts = stamp_targets(&self.stamp, &["seconds"], &["nanos"]);
        let t = targets(&self.signals, wanted, &parts);
        let mut map: HashMap<&str, Vec<Target>> = HashMap::new();
        for (p, x) in &t {
            map.entry(p.as_str()).or_default().push(*x);
        }
        let mut defaults = Vec::new();
        let root = compile(&self.desc, "", &map, self.stamp.path(), 0, &mut defaults);
        Box::new(ProtoDecoder { root, defaults })
    }
}

/// How one field is handled.
#[derive(Debug, Clone)]
enum Handle {
    Num {
        num: Num,
        targets: Vec<Target>,
        repeated: bool,
    },
    Sub(Box<MsgPlan>),
}

/// The fields of one message that lead to a wanted value, by field number.
#[derive(Debug, Clone, Default)]
struct MsgPlan {
    fields: Vec<(u32, Handle)>,
    /// Whether this message is the stamp (seeing it sets the stamp, even with both parts 0).
    is_stamp: bool,
}

impl MsgPlan {
    fn get(&self, number: u32) -> Option<&Handle> {
        self.fields
            .iter()
            .find(|(n, _)| *n == number)
            .map(|(_, h)| h)
    }
}

/// The plan for message `desc` at `prefix`: only the fields on a path to a target.
fn compile(
    desc: &MessageDescriptor,
    prefix: &str,
    targets: &HashMap<&str, Vec<Target>>,
    stamp: Option<&str>,
    depth: usize,
    defaults: &mut Vec<(u16, f64)>,
) -> MsgPlan {
    let mut plan = MsgPlan {
        is_stamp: stamp == Some(prefix) && !prefix.is_empty(),
        ..MsgPlan::default()
    };
    for f in desc.fields() {
        let path = join(prefix, f.name());
        let kind = f.kind();
        if let Some(num) = Num::of(&kind) {
            if let Some(t) = targets.get(path.as_str()) {
                if !f.is_list() {
                    let d = default_of(&f);
                    defaults.extend(t.iter().filter_map(|x| match x {
                        Target::Value(k) => Some((*k, d)),
                        _ => None,
                    }));
                }
                plan.fields.push((
                    f.number(),
                    Handle::Num {
                        num,
                        targets: t.clone(),
                        repeated: f.is_list(),
                    },
                ));
            }
        } else if let Kind::Message(m) = kind
            && !f.is_list()
            && !f.is_map()
            && depth < MAX_DEPTH
        {
            let wanted_below = targets.keys().any(|k| under(k, &path) && *k != path);
            if wanted_below {
                let sub = compile(&m, &path, targets, stamp, depth + 1, defaults);
                plan.fields.push((f.number(), Handle::Sub(Box::new(sub))));
            }
        }
    }
    plan
}

/// The default of a numeric field (0 in proto3; proto2 may declare another).
fn default_of(f: &FieldDescriptor) -> f64 {
    use prost_reflect::Value;
    match f.default_value() {
        Value::F64(x) => x,
        Value::F32(x) => x as f64,
        Value::I32(x) => x as f64,
        Value::I64(x) => x as f64,
        Value::U32(x) => x as f64,
        Value::U64(x) => x as f64,
        _ => 0.0,
    }
}

struct ProtoDecoder {
    root: MsgPlan,
    /// The wanted scalars and their defaults, which they take when a message leaves them out.
    defaults: Vec<(u16, f64)>,
}

#[derive(Default)]
struct Stamp {
    seen: bool,
    sec: i128,
    nsec: i128,
    ns: Option<i128>,
}

fn varint(b: &mut &[u8]) -> Result<u64, String> {
    let mut v: u64 = 0;
    for i in 0..10 {
        let Some((&byte, rest)) = b.split_first() else {
            return Err("the message ends inside a varint".into());
        };
        *b = rest;
        v |= ((byte & 0x7f) as u64) << (7 * i);
        if byte < 0x80 {
            return Ok(v);
        }
    }
    Err("a varint longer than 10 bytes".into())
}

fn take<'b>(b: &mut &'b [u8], n: u64) -> Result<&'b [u8], String> {
    if n > b.len() as u64 {
        return Err(format!(
            "a field of {n} bytes where {} remain in the message",
            b.len()
        ));
    }
    let (head, rest) = b.split_at(n as usize);
    *b = rest;
    Ok(head)
}

/// Skip one field of wire type `wire` (groups included, nested ones too).
fn skip(b: &mut &[u8], wire: u8, number: u32) -> Result<(), String> {
    match wire {
        0 => varint(b).map(|_| ()),
        1 => take(b, 8).map(|_| ()),
        5 => take(b, 4).map(|_| ()),
        2 => {
            let n = varint(b)?;
            take(b, n).map(|_| ())
        }
        3 => {
            let mut open = vec![number];
            while let Some(&top) = open.last() {
                let key = varint(b)?;
                let (num, w) = ((key >> 3) as u32, (key & 7) as u8);
                match w {
                    3 => {
                        if open.len() > 64 {
                            return Err("groups nested more than 64 deep".into());
                        }
                        open.push(num);
                    }
                    4 if num == top => {
                        open.pop();
                    }
                    4 => return Err(format!("end of group {num} inside group {top}")),
                    w => skip(b, w, num)?,
                }
            }
            Ok(())
        }
        4 => Err(format!("end of group {number} without its start")),
        w => Err(format!("wire type {w} of field {number} does not exist")),
    }
}

/// One element of kind `num` with wire type `num.wire()`, as (exact integer, f64).
fn element(b: &mut &[u8], num: Num) -> Result<(i128, f64), String> {
    Ok(match num.wire() {
        0 => {
            let i = num.of_varint(varint(b)?);
            (i, i as f64)
        }
        1 => {
            let x: [u8; 8] = take(b, 8)?.try_into().expect("8 bytes");
            match num {
                Num::Double => {
                    let f = f64::from_le_bytes(x);
                    (f as i128, f)
                }
                Num::Fixed64 => {
                    let u = u64::from_le_bytes(x);
                    (u as i128, u as f64)
                }
                _ => {
                    let i = i64::from_le_bytes(x);
                    (i as i128, i as f64)
                }
            }
        }
        _ => {
            let x: [u8; 4] = take(b, 4)?.try_into().expect("4 bytes");
            match num {
                Num::Float => {
                    let f = f32::from_le_bytes(x) as f64;
                    (f as i128, f)
                }
                Num::Fixed32 => {
                    let u = u32::from_le_bytes(x);
                    (u as i128, u as f64)
                }
                _ => {
                    let i = i32::from_le_bytes(x);
                    (i as i128, i as f64)
                }
            }
        }
    })
}

fn put(t: Target, (i, f): (i128, f64), repeated: bool, out: &mut Decoded, st: &mut Stamp) {
    match t {
        Target::Value(k) => {
            let v = &mut out.fields[k as usize].values;
            if repeated {
                v.push(f);
            } else {
                // A scalar: its default is already there; the last occurrence wins.
                v.clear();
                v.push(f);
            }
        }
        Target::Rate(k) => out.fields[k as usize].rate_hz = Some(f),
        Target::StampSec => st.sec = i,
        Target::StampNsec => st.nsec = i,
        Target::StampNs => st.ns = Some(i),
    }
}

/// The hot loop of block messages: packed `float` or `double` into value targets at once.
/// False (nothing done) for other kinds or targets.
fn packed_floats(
    p: &[u8],
    num: Num,
    targets: &[Target],
    out: &mut Decoded,
) -> Result<bool, String> {
    let size = match num {
        Num::Float => 4,
        Num::Double => 8,
        _ => return Ok(false),
    };
    if !targets.iter().all(|t| matches!(t, Target::Value(_))) {
        return Ok(false);
    }
    if !p.len().is_multiple_of(size) {
        return Err(format!(
            "packed {} field of {} bytes, not a whole number of elements",
            num.name(),
            p.len()
        ));
    }
    for t in targets {
        let Target::Value(k) = t else { continue };
        let v = &mut out.fields[*k as usize].values;
        if size == 4 {
            v.extend(
                p.chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64),
            );
        } else {
            v.extend(
                p.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))),
            );
        }
    }
    Ok(true)
}

fn walk(mut b: &[u8], plan: &MsgPlan, out: &mut Decoded, st: &mut Stamp) -> Result<(), String> {
    if plan.is_stamp {
        st.seen = true;
    }
    while !b.is_empty() {
        let key = varint(&mut b)?;
        let (number, wire) = ((key >> 3) as u32, (key & 7) as u8);
        if number == 0 {
            return Err("field number 0".into());
        }
        match plan.get(number) {
            None => skip(&mut b, wire, number)?,
            Some(Handle::Sub(sub)) => {
                if wire != 2 {
                    return Err(format!(
                        "field {number} is a message but has wire type {wire}"
                    ));
                }
                let n = varint(&mut b)?;
                walk(take(&mut b, n)?, sub, out, st)?;
            }
            Some(Handle::Num {
                num,
                targets,
                repeated,
            }) => {
                if wire == num.wire() {
                    let e = element(&mut b, *num)?;
                    for &t in targets {
                        put(t, e, *repeated, out, st);
                    }
                } else if wire == 2 {
                    // Packed repeated numbers.
                    let n = varint(&mut b)?;
                    let mut p = take(&mut b, n)?;
                    if *repeated && packed_floats(p, *num, targets, out)? {
                        continue;
                    }
                    while !p.is_empty() {
                        let e = element(&mut p, *num)?;
                        for &t in targets {
                            put(t, e, *repeated, out, st);
                        }
                    }
                } else {
                    return Err(format!(
                        "field {number} ({}) has wire type {wire}, expected {}",
                        num.name(),
                        num.wire()
                    ));
                }
            }
        }
    }
    Ok(())
}

impl MessageDecoder for ProtoDecoder {
    fn decode(&mut self, payload: &[u8], out: &mut Decoded) -> Result<(), String> {
        for &(k, d) in &self.defaults {
            out.fields[k as usize].values.push(d);
        }
        let mut st = Stamp::default();
        walk(payload, &self.root, out, &mut st)?;
        out.stamp_ns = match st {
            Stamp { ns: Some(ns), .. } => Some(ns),
            Stamp {
                seen: true,
                sec,
                nsec,
                ..
            } => Some(stamp_ns(sec, nsec)),
            _ => None,
        };
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use prost_reflect::{DynamicMessage, Value};

    /// The reference: `DynamicMessage` decodes the whole message; the value at `path`.
    pub(crate) fn reference(desc: &MessageDescriptor, payload: &[u8], path: &str) -> Vec<f64> {
        let msg = DynamicMessage::decode(desc.clone(), payload).expect("reference decodes");
        let mut cur = msg;
        let segs: Vec<&str> = path.split('.').collect();
        for (i, s) in segs.iter().enumerate() {
            let v = cur.get_field_by_name(s).expect("field exists").into_owned();
            let last = i + 1 == segs.len();
            let num = |v: &Value| match v {
                Value::F64(x) => *x,
                Value::F32(x) => *x as f64,
                Value::I32(x) => *x as f64,
                Value::I64(x) => *x as f64,
                Value::U32(x) => *x as f64,
                Value::U64(x) => *x as f64,
                other => panic!("not a number: {other:?}"),
            };
            match v {
                Value::Message(m) if !last => cur = m,
                Value::List(l) if last => return l.iter().map(num).collect(),
                v if last => return vec![num(&v)],
                v => panic!("unexpected {v:?} at {s}"),
            }
        }
        unreachable!()
    }

    #[test]
    fn the_plan_agrees_with_dynamic_message_on_every_message_of_the_test_file() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/data/formats/protobuf.mcap"
        );
        let bytes = std::fs::read(path).unwrap();
        let mut layouts: HashMap<String, (ProtoLayout, Box<dyn MessageDecoder>)> = HashMap::new();
        let mut checked = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap();
            let (l, d) = layouts.entry(schema.name.clone()).or_insert_with(|| {
                let l = ProtoLayout::new(&schema.name, &schema.data).unwrap();
                let all: Vec<usize> = (0..l.signals().len()).collect();
                let d = l.decoder(&all);
                (l, d)
            });
            let mut out = Decoded::default();
            out.reset(l.signals().len());
            d.decode(&m.data, &mut out).unwrap();
            for (s, f) in l.signals().iter().zip(&out.fields) {
                assert_eq!(
                    f.values,
                    reference(l.descriptor(), &m.data, &s.path),
                    "{}",
                    s.path
                );
                if let Some(r) = &s.rate_field {
                    assert_eq!(f.rate_hz, Some(reference(l.descriptor(), &m.data, r)[0]));
                }
            }
            let secs = reference(l.descriptor(), &m.data, "timestamp.seconds")[0] as i128;
            let nanos = reference(l.descriptor(), &m.data, "timestamp.nanos")[0] as i128;
            assert_eq!(out.stamp_ns, Some(secs * 1_000_000_000 + nanos));
            checked += 1;
        }
        assert_eq!(checked, 1650);
        let gnss = &layouts["bogie.proto.Gnss"].0;
        let paths: Vec<&str> = gnss.signals().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "latitude",
                "longitude",
                "ground.speed_knots",
                "ground.course_deg",
                "satellites"
            ]
        );
    }

    #[test]
    fn varints_zigzag_and_skips() {
        let mut b: &[u8] = &[0xac, 0x02];
        assert_eq!(varint(&mut b).unwrap(), 300);
        assert_eq!(Num::Sint32.of_varint(3), -2);
        assert_eq!(Num::Sint64.of_varint(4), 2);
        assert_eq!(Num::Int32.of_varint(u64::MAX), -1);
        let mut b: &[u8] = &[0xff; 11];
        assert!(varint(&mut b).is_err());
        // A group with a nested group and a varint inside, then a varint.
        let mut b: &[u8] = &[0x08, 0x01, 0x13, 0x08, 0x05, 0x14, 0x0c, 0x20];
        skip(&mut b, 3, 1).unwrap();
        assert_eq!(b, &[0x20]);
        let mut b: &[u8] = &[0x0a, 0x05, 1, 2];
        assert!(skip(&mut b, 2, 1).is_err());
    }
}
