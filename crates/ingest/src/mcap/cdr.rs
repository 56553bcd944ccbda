//! ROS 2 messages in CDR (message encoding `cdr`), decoded by the schema text in the file
//! ([`super::ros2msg`]).
//!
//! The wire format (XCDR1 "plain" CDR, as rmw and mcap-ros2-support write it): a 4-byte
//! encapsulation header whose second byte is the representation (0 big-endian, 1
//! little-endian; others, such as XCDR2, are refused), then the fields in order. Each
//! primitive is aligned to its size, counted from the end of the header; strings are a u32
//! length (including the NUL) and the bytes; sequences a u32 count and the elements (aligned
//! only when there is one); fixed arrays just the elements; a nested message its fields; a
//! message with no fields one u8. `wstring` is a u32 count of 4-byte characters.
//!
//! Speed: the schema is compiled once per wanted set of signals into a [`Plan`], a list of
//! ops. A run of fixed-size fields whose first field has the largest alignment in it has a
//! layout fixed relative to its start, so it is one op: align once, check the length once,
//! read the wanted values at precomputed offsets. A `sensor_msgs/Imu` is three ops (stamp,
//! frame id, the 37 doubles). Decoding allocates nothing once the output buffers are warm.

use super::layout::{
    Decoded, FieldSignal, Layout, MAX_ELEMENT_ARRAY, MessageDecoder, NS_FIELDS, StampRule, Target,
    join, settle, stamp_ns, stamp_targets, targets,
};
use super::ros2msg::{self, Array, FieldDef, FieldType, MsgDefs, Prim};
use std::collections::HashMap;

/// Most ops a compiled plan may hold: a schema that unrolls to more is refused (a few
/// thousand fields is already far beyond any sensor message).
const MAX_OPS: usize = 1 << 16;

/// Most signals listed for one schema.
const MAX_SIGNALS: usize = 4096;

/// Most fields visited while listing or compiling a schema (nested messages are unrolled, so
/// a hostile schema could otherwise make that exponential).
const MAX_VISITS: usize = 1 << 20;

fn visit(budget: &mut usize) -> Result<(), String> {
    *budget += 1;
    if *budget > MAX_VISITS {
        return Err(format!(
            "the schema unrolls to more than {MAX_VISITS} fields"
        ));
    }
    Ok(())
}

/// A ROS 2 schema: its definitions, signals and time rule.
pub(crate) struct CdrLayout {
    defs: MsgDefs,
    signals: Vec<FieldSignal>,
    stamp: StampRule,
}

impl CdrLayout {
    /// Parse the schema text of type `name` and list its signals.
    pub(crate) fn new(name: &str, text: &str) -> Result<Self, String> {
        let defs = ros2msg::parse(name, text)?;
        let stamp = stamp_rule(&defs);
        let mut signals = Vec::new();
        collect(&defs, &defs.root, "", &mut signals, &mut 0)?;
        settle(&mut signals, &stamp);
        Ok(CdrLayout {
            defs,
            signals,
            stamp,
        })
    }
}

fn stamp_rule(defs: &MsgDefs) -> StampRule {
    let root = defs.fields(&defs.root);
    let find = |name: &str| {
        root.iter()
            .find(|f| f.name == name && f.array == Array::Single)
    };
    if let Some(FieldType::Msg(h)) = find("header").map(|f| &f.ty)
        && let Some(s) = defs.fields(h).iter().find(|f| f.name == "stamp")
        && let FieldType::Msg(t) = &s.ty
        && s.array == Array::Single
        && ros2msg::is_time(defs, t)
    {
        return StampRule::Time("header.stamp".into());
    }
    for name in ["stamp", "timestamp"] {
        if let Some(FieldType::Msg(t)) = find(name).map(|f| &f.ty)
            && ros2msg::is_time(defs, t)
        {
            return StampRule::Time(name.into());
        }
    }
    for name in NS_FIELDS {
        if let Some(FieldType::Prim(p)) = find(name).map(|f| &f.ty)
            && p.is_integer()
        {
            return StampRule::Nanos(name.into());
        }
    }
    StampRule::LogTime
}

/// The signals of message `name` under `prefix` (see [`super::layout`] for what counts).
fn collect(
    defs: &MsgDefs,
    name: &str,
    prefix: &str,
    out: &mut Vec<FieldSignal>,
    budget: &mut usize,
) -> Result<(), String> {
    for f in defs.fields(name) {
        visit(budget)?;
        if out.len() > MAX_SIGNALS {
            return Err(format!("more than {MAX_SIGNALS} numeric fields"));
        }
        let path = join(prefix, &f.name);
        match (&f.ty, f.array) {
            (FieldType::Prim(p), Array::Single) if p.is_numeric() => {
                out.push(FieldSignal::scalar(path, f.type_text()));
            }
            (FieldType::Prim(p), Array::Fixed(n)) if p.is_numeric() && n <= MAX_ELEMENT_ARRAY => {
                for i in 0..n {
                    out.push(FieldSignal::scalar(
                        format!("{path}[{i}]"),
                        p.name().to_string(),
                    ));
                }
            }
            (FieldType::Prim(p), Array::Fixed(n)) if p.is_numeric() => {
                out.push(FieldSignal::array(path, f.type_text(), Some(n)));
            }
            (FieldType::Prim(p), Array::Sequence) if p.is_numeric() => {
                out.push(FieldSignal::array(path, f.type_text(), None));
            }
            (FieldType::Msg(m), Array::Single) => collect(defs, m, &path, out, budget)?,
            _ => {}
        }
    }
    Ok(())
}

impl Layout for CdrLayout {
    fn encoding(&self) -> &'static str {
        "ros2msg"
    }

    fn signals(&self) -> &[FieldSignal] {
        &self.signals
    }

    fn stamp(&self) -> &StampRule {
        &self.stamp
    }

    fn decoder(&self, wanted: &[usize]) -> Box<dyn MessageDecoder> {
        let parts = stamp_targets(&self.stamp, &["sec"], &["nanosec"]);
        let t = targets(&self.signals, wanted, &parts);
        match Plan::compile(&self.defs, &t) {
            Ok(plan) => Box::new(plan),
            Err(e) => Box::new(Refused(e)),
        }
    }
}

/// A decoder for a schema that cannot be compiled: every message gets the reason.
struct Refused(String);

impl MessageDecoder for Refused {
    fn decode(&mut self, _: &[u8], _: &mut Decoded) -> Result<(), String> {
        Err(self.0.clone())
    }
}

/// A value read at a fixed offset in a run.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Read {
    offset: u32,
    prim: Prim,
    /// Elements read (a fixed-size array taken as a block), each `prim.size()` bytes.
    count: u32,
    target: Target,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    /// Align to `align`, then `len` bytes of fixed layout with `reads` (a range of
    /// [`Plan::reads`]) at fixed offsets in it.
    Run {
        align: u8,
        len: u32,
        reads: (u32, u32),
    },
    /// A string: u32 length, then that many bytes.
    Str,
    /// A wstring: u32 count, then that many 4-byte characters.
    WStr,
    /// A sequence of primitives, read into `target` when one is wanted.
    Seq { prim: Prim, target: Option<Target> },
    /// `count` (a u32 on the wire when `None`) repetitions of the ops `body` (a range of
    /// [`Plan::ops`]).
    Repeat {
        count: Option<u32>,
        body: (u32, u32),
    },
}

/// A compiled schema: the ops that walk a message and pick the wanted values.
#[derive(Debug, Clone, Default)]
pub(crate) struct Plan {
    ops: Vec<Op>,
    reads: Vec<Read>,
    /// The top-level ops, a range of `ops`.
    top: (u32, u32),
}

/// An open run of fixed-size fields while compiling.
struct OpenRun {
    align: usize,
    len: usize,
    reads: Vec<Read>,
}

struct Compiler<'a> {
    defs: &'a MsgDefs,
    targets: HashMap<&'a str, Vec<Target>>,
    plan: Plan,
    visits: usize,
}

impl<'a> Compiler<'a> {
    /// Compile the fields of `name` at `prefix` into ops appended to `ops`; `run` is the open
    /// run, if any.
    fn message(
        &mut self,
        name: &str,
        prefix: &str,
        ops: &mut Vec<Op>,
        run: &mut Option<OpenRun>,
    ) -> Result<(), String> {
        let fields: &[FieldDef] = self.defs.fields(name);
        if fields.is_empty() {
            // ROS 2 serializes an empty message as one u8.
            self.fixed(1, 1, Vec::new(), ops, run);
        }
        for f in fields {
            visit(&mut self.visits)?;
            if ops.len() + self.plan.ops.len() > MAX_OPS {
                return Err(format!("the schema unrolls to more than {MAX_OPS} steps"));
            }
            let path = join(prefix, &f.name);
            let wanted = |c: &Compiler, p: &str| c.targets.get(p).cloned().unwrap_or_default();
            match (&f.ty, f.array) {
                (FieldType::Prim(p), Array::Single) => {
                    let reads = wanted(self, &path)
                        .into_iter()
                        .map(|target| Read {
                            offset: 0,
                            prim: *p,
                            count: 1,
                            target,
                        })
                        .collect();
                    self.fixed(p.size(), p.size(), reads, ops, run);
                }
                (FieldType::Prim(p), Array::Fixed(n)) => {
                    let mut reads: Vec<Read> = wanted(self, &path)
                        .into_iter()
                        .map(|target| Read {
                            offset: 0,
                            prim: *p,
                            count: n as u32,
                            target,
                        })
                        .collect();
                    if n <= MAX_ELEMENT_ARRAY {
                        for i in 0..n {
                            for target in wanted(self, &format!("{path}[{i}]")) {
                                reads.push(Read {
                                    offset: (i * p.size()) as u32,
                                    prim: *p,
                                    count: 1,
                                    target,
                                });
                            }
                        }
                    }
                    let len = n
                        .checked_mul(p.size())
                        .filter(|&l| l < u32::MAX as usize / 2)
                        .ok_or_else(|| format!("field `{path}`: array of {n} is too long"))?;
                    self.fixed(p.size(), len, reads, ops, run);
                }
                (FieldType::Prim(p), Array::Sequence) => {
                    self.close(ops, run);
                    let target = wanted(self, &path).into_iter().next();
                    ops.push(Op::Seq { prim: *p, target });
                }
                (FieldType::String, Array::Single) => {
                    self.close(ops, run);
                    ops.push(Op::Str);
                }
                (FieldType::WString, Array::Single) => {
                    self.close(ops, run);
                    ops.push(Op::WStr);
                }
                (FieldType::Msg(m), Array::Single) => {
                    let m = m.clone();
                    self.message(&m, &path, ops, run)?;
                }
                (ty, array) => {
                    // An array of strings or of messages: a loop over a body of its own.
                    self.close(ops, run);
                    let mut body = Vec::new();
                    let mut body_run = None;
                    match ty {
                        FieldType::String => body.push(Op::Str),
                        FieldType::WString => body.push(Op::WStr),
                        FieldType::Msg(m) => {
                            let m = m.clone();
                            // Fields inside arrays of messages are not signals: no targets.
                            self.message(&m, "\u{0}", &mut body, &mut body_run)?;
                        }
                        FieldType::Prim(_) => unreachable!("primitive arrays handled above"),
                    }
                    self.close(&mut body, &mut body_run);
                    let start = self.plan.ops.len() as u32;
                    self.plan.ops.extend(body);
                    let end = self.plan.ops.len() as u32;
                    let count = match array {
                        Array::Fixed(n) => Some(n as u32),
                        _ => None,
                    };
                    ops.push(Op::Repeat {
                        count,
                        body: (start, end),
                    });
                }
            }
        }
        Ok(())
    }

    /// Add a fixed-size item (alignment `align`, `len` bytes, `reads` at offsets relative to
    /// it) to the open run, or open a new one when its alignment exceeds the run's.
    fn fixed(
        &mut self,
        align: usize,
        len: usize,
        reads: Vec<Read>,
        ops: &mut Vec<Op>,
        run: &mut Option<OpenRun>,
    ) {
        if run.as_ref().is_some_and(|r| align > r.align) {
            self.close(ops, run);
        }
        let r = run.get_or_insert_with(|| OpenRun {
            align,
            len: 0,
            reads: Vec::new(),
        });
        let at = r.len.next_multiple_of(align);
        r.reads.extend(reads.into_iter().map(|mut x| {
            x.offset += at as u32;
            x
        }));
        r.len = at + len;
    }

    fn close(&mut self, ops: &mut Vec<Op>, run: &mut Option<OpenRun>) {
        if let Some(r) = run.take() {
            let start = self.plan.reads.len() as u32;
            self.plan.reads.extend(r.reads);
            ops.push(Op::Run {
                align: r.align as u8,
                len: r.len as u32,
                reads: (start, self.plan.reads.len() as u32),
            });
        }
    }
}

impl Plan {
    /// Compile the root type of `defs`, reading the fields named in `targets` into them.
    pub(crate) fn compile(defs: &MsgDefs, targets: &[(String, Target)]) -> Result<Plan, String> {
        let mut map: HashMap<&str, Vec<Target>> = HashMap::new();
        for (p, t) in targets {
            map.entry(p.as_str()).or_default().push(*t);
        }
        let mut c = Compiler {
            defs,
            targets: map,
            plan: Plan::default(),
            visits: 0,
        };
        let mut top = Vec::new();
        let mut run = None;
        c.message(&defs.root, "", &mut top, &mut run)?;
        c.close(&mut top, &mut run);
        let start = c.plan.ops.len() as u32;
        c.plan.ops.extend(top);
        c.plan.top = (start, c.plan.ops.len() as u32);
        Ok(c.plan)
    }
}

/// The reading position in one message.
struct Cursor<'b> {
    data: &'b [u8],
    pos: usize,
    le: bool,
}

impl Cursor<'_> {
    /// Align to `a` (counted from the end of the 4-byte header) and take `n` bytes.
    fn take(&mut self, a: usize, n: usize) -> Result<usize, String> {
        let at = 4 + (self.pos - 4).next_multiple_of(a.max(1));
        match at.checked_add(n) {
            Some(end) if end <= self.data.len() => {
                self.pos = end;
                Ok(at)
            }
            _ => Err(format!(
                "payload of {} bytes ends before a field of {n} bytes at byte {at}",
                self.data.len()
            )),
        }
    }

    fn u32(&mut self) -> Result<u32, String> {
        let at = self.take(4, 4)?;
        let b: [u8; 4] = self.data[at..at + 4].try_into().expect("4 bytes");
        Ok(if self.le {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    /// The element count of a sequence of `size`-byte elements, checked against what is left.
    fn count(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(size.max(1)) > self.data.len() - self.pos {
            return Err(format!(
                "a sequence of {n} elements at byte {} runs past the payload's {} bytes",
                self.pos,
                self.data.len()
            ));
        }
        Ok(n)
    }
}

/// Read primitive `p` at `b[at..]` as f64 (64-bit integers lose precision past 2^53).
#[inline]
fn num(b: &[u8], at: usize, p: Prim, le: bool) -> f64 {
    macro_rules! rd {
        ($t:ty, $n:expr) => {{
            let x: [u8; $n] = b[at..at + $n].try_into().expect("bounds checked");
            if le {
                <$t>::from_le_bytes(x)
            } else {
                <$t>::from_be_bytes(x)
            }
        }};
    }
    match p {
        Prim::Bool | Prim::Byte | Prim::Char | Prim::U8 => b[at] as f64,
        Prim::I8 => b[at] as i8 as f64,
        Prim::I16 => rd!(i16, 2) as f64,
        Prim::U16 => rd!(u16, 2) as f64,
        Prim::I32 => rd!(i32, 4) as f64,
        Prim::U32 => rd!(u32, 4) as f64,
        Prim::I64 => rd!(i64, 8) as f64,
        Prim::U64 => rd!(u64, 8) as f64,
        Prim::F32 => rd!(f32, 4) as f64,
        Prim::F64 => rd!(f64, 8),
    }
}

/// Read primitive `p` at `b[at..]` as an exact integer (for stamps).
fn int(b: &[u8], at: usize, p: Prim, le: bool) -> i128 {
    macro_rules! rd {
        ($t:ty, $n:expr) => {{
            let x: [u8; $n] = b[at..at + $n].try_into().expect("bounds checked");
            (if le {
                <$t>::from_le_bytes(x)
            } else {
                <$t>::from_be_bytes(x)
            }) as i128
        }};
    }
    match p {
        Prim::I16 => rd!(i16, 2),
        Prim::U16 => rd!(u16, 2),
        Prim::I32 => rd!(i32, 4),
        Prim::U32 => rd!(u32, 4),
        Prim::I64 => rd!(i64, 8),
        Prim::U64 => rd!(u64, 8),
        Prim::I8 => b[at] as i8 as i128,
        _ => num(b, at, p, le) as i128,
    }
}

/// Stamp parts seen in one message.
#[derive(Default)]
struct Stamp {
    sec: Option<i128>,
    nsec: Option<i128>,
    ns: Option<i128>,
}

fn store(
    b: &[u8],
    at: usize,
    p: Prim,
    le: bool,
    target: Target,
    out: &mut Decoded,
    st: &mut Stamp,
) {
    match target {
        Target::Value(i) => out.fields[i as usize].values.push(num(b, at, p, le)),
        Target::Rate(i) => out.fields[i as usize].rate_hz = Some(num(b, at, p, le)),
        Target::StampSec => st.sec = Some(int(b, at, p, le)),
        Target::StampNsec => st.nsec = Some(int(b, at, p, le)),
        Target::StampNs => st.ns = Some(int(b, at, p, le)),
    }
}

impl Plan {
    fn run_ops(
        &self,
        (start, end): (u32, u32),
        c: &mut Cursor,
        out: &mut Decoded,
        st: &mut Stamp,
    ) -> Result<(), String> {
        for op in &self.ops[start as usize..end as usize] {
            match *op {
                Op::Run { align, len, reads } => {
                    let at = c.take(align as usize, len as usize)?;
                    for r in &self.reads[reads.0 as usize..reads.1 as usize] {
                        let o = at + r.offset as usize;
                        if r.count == 1 {
                            store(c.data, o, r.prim, c.le, r.target, out, st);
                        } else if let Target::Value(i) = r.target {
                            let sz = r.prim.size();
                            let v = &mut out.fields[i as usize].values;
                            v.extend(
                                (0..r.count as usize)
                                    .map(|k| num(c.data, o + k * sz, r.prim, c.le)),
                            );
                        }
                    }
                }
                Op::Str => {
                    let n = c.count(1)?;
                    c.take(1, n)?;
                }
                Op::WStr => {
                    let n = c.count(4)?;
                    c.take(4, n * 4)?;
                }
                Op::Seq { prim, target } => {
                    let sz = prim.size();
                    let n = c.count(sz)?;
                    if n == 0 {
                        continue;
                    }
                    let at = c.take(sz, n * sz)?;
                    if let Some(Target::Value(i)) = target {
                        let v = &mut out.fields[i as usize].values;
                        let bytes = &c.data[at..at + n * sz];
                        extend(v, bytes, prim, c.le);
                    }
                }
                Op::Repeat { count, body } => {
                    let n = match count {
                        Some(n) => n as usize,
                        None => c.count(1)?,
                    };
                    for _ in 0..n {
                        let before = c.pos;
                        self.run_ops(body, c, out, st)?;
                        if c.pos == before {
                            return Err("an array element of no bytes".into());
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Append the primitives in `bytes` to `v` (the hot loop of block messages).
fn extend(v: &mut Vec<f64>, bytes: &[u8], p: Prim, le: bool) {
    match (p, le) {
        (Prim::F32, true) => v.extend(
            bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64),
        ),
        (Prim::F64, true) => v.extend(
            bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))),
        ),
        _ => {
            let sz = p.size();
            v.extend((0..bytes.len() / sz).map(|k| num(bytes, k * sz, p, le)));
        }
    }
}

impl MessageDecoder for Plan {
    fn decode(&mut self, payload: &[u8], out: &mut Decoded) -> Result<(), String> {
        if payload.len() < 4 {
            return Err(format!(
                "payload of {} bytes, shorter than the 4-byte CDR header",
                payload.len()
            ));
        }
        let le = match payload[1] {
            0 => false,
            1 => true,
            k => {
                return Err(format!(
                    "CDR representation {k:#04x} (expected 0x00 or 0x01, plain CDR; XCDR2 and parameter lists are not read)"
                ));
            }
        };
        let mut c = Cursor {
            data: payload,
            pos: 4,
            le,
        };
        let mut st = Stamp::default();
        self.run_ops(self.top, &mut c, out, &mut st)?;
        out.stamp_ns = match st {
            Stamp { ns: Some(ns), .. } => Some(ns),
            Stamp {
                sec: Some(s),
                nsec: Some(n),
                ..
            } => Some(stamp_ns(s, n)),
            _ => None,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slow, obvious CDR writer for the tests: appends with alignment from the header's end.
    struct W(Vec<u8>);
    impl W {
        fn new() -> Self {
            W(vec![0, 1, 0, 0])
        }
        fn pad(&mut self, a: usize) {
            while !(self.0.len() - 4).is_multiple_of(a) {
                self.0.push(0);
            }
        }
        fn u8(&mut self, v: u8) {
            self.0.push(v);
        }
        fn i32(&mut self, v: i32) {
            self.pad(4);
            self.0.extend(v.to_le_bytes());
        }
        fn u32(&mut self, v: u32) {
            self.pad(4);
            self.0.extend(v.to_le_bytes());
        }
        fn f32(&mut self, v: f32) {
            self.pad(4);
            self.0.extend(v.to_le_bytes());
        }
        fn f64(&mut self, v: f64) {
            self.pad(8);
            self.0.extend(v.to_le_bytes());
        }
        fn str(&mut self, s: &str) {
            self.u32(s.len() as u32 + 1);
            self.0.extend(s.as_bytes());
            self.0.push(0);
        }
    }

    const SCHEMA: &str = "std_msgs/Header header\nuint8 flag\nfloat64 gain\nfloat32 sample_rate\n\
        float32[] data\nstring[] names\nuint8 after\nfloat64[3] v\nPart[2] parts\nfloat64 tail\n\
        ===\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
        ===\nMSG: pkg/Part\nstring s\nfloat64 x\n";

    fn message() -> Vec<u8> {
        let mut w = W::new();
        w.i32(1_700_000_000);
        w.u32(123_456_789);
        w.str("imu_link");
        w.u8(7);
        w.f64(-2.5);
        w.f32(2048.0);
        w.u32(3);
        for x in [0.5f32, -1.25, 3.0] {
            w.f32(x);
        }
        w.u32(2);
        w.str("a");
        w.str("bc");
        w.u8(9);
        for x in [1.0, 2.0, 3.0] {
            w.f64(x);
        }
        for (s, x) in [("p", 10.0), ("qq", 20.0)] {
            w.str(s);
            w.f64(x);
        }
        w.f64(99.0);
        w.0
    }

    fn decode_all(layout: &CdrLayout, msg: &[u8]) -> Vec<(String, Vec<f64>, Option<f64>)> {
        let wanted: Vec<usize> = (0..layout.signals().len()).collect();
        let mut d = layout.decoder(&wanted);
        let mut out = Decoded::default();
        out.reset(wanted.len());
        d.decode(msg, &mut out).unwrap();
        assert_eq!(out.stamp_ns, Some(1_700_000_000_123_456_789));
        layout
            .signals()
            .iter()
            .zip(out.fields)
            .map(|(s, f)| (s.path.clone(), f.values, f.rate_hz))
            .collect()
    }

    #[test]
    fn signals_times_and_rates_of_a_mixed_message() {
        let l = CdrLayout::new("pkg/msg/Mixed", SCHEMA).unwrap();
        assert_eq!(l.stamp, StampRule::Time("header.stamp".into()));
        let got = decode_all(&l, &message());
        let want: Vec<(String, Vec<f64>, Option<f64>)> = vec![
            ("flag".into(), vec![7.0], None),
            ("gain".into(), vec![-2.5], None),
            ("data".into(), vec![0.5, -1.25, 3.0], Some(2048.0)),
            ("after".into(), vec![9.0], None),
            ("v[0]".into(), vec![1.0], None),
            ("v[1]".into(), vec![2.0], None),
            ("v[2]".into(), vec![3.0], None),
            ("tail".into(), vec![99.0], None),
        ];
        assert_eq!(got, want);
    }

    #[test]
    fn one_wanted_field_and_big_endian() {
        let l = CdrLayout::new("pkg/msg/Mixed", SCHEMA).unwrap();
        let i = l.signals().iter().position(|s| s.path == "tail").unwrap();
        let mut d = l.decoder(&[i]);
        let mut out = Decoded::default();
        out.reset(1);
        d.decode(&message(), &mut out).unwrap();
        assert_eq!(out.fields[0].values, [99.0]);
        // The same layout big-endian: a two-field message written by hand.
        let l = CdrLayout::new("a/B", "uint8 k\nfloat64 x\n").unwrap();
        let mut d = l.decoder(&[1]);
        let mut m = vec![0, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0];
        m.extend(1.5f64.to_be_bytes());
        out.reset(1);
        d.decode(&m, &mut out).unwrap();
        assert_eq!(out.fields[0].values, [1.5]);
        assert_eq!(out.stamp_ns, None);
    }

    #[test]
    fn runs_merge_fixed_fields() {
        // Stamp run, frame id, one run for the rest: three ops, as the module docs say.
        let imu = "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] oc\n\
            geometry_msgs/Vector3 linear_acceleration\nfloat64[9] lc\n\
            ===\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
            ===\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n\
            ===\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
        let l = CdrLayout::new("sensor_msgs/msg/Imu", imu).unwrap();
        let i = l
            .signals()
            .iter()
            .position(|s| s.path == "linear_acceleration.z")
            .unwrap();
        let plan = Plan::compile(&l.defs, &targets(&l.signals, &[i], &[])).unwrap();
        assert_eq!(plan.ops.len(), 3, "{:?}", plan.ops);
        assert_eq!(
            plan.reads,
            [Read {
                offset: 8 * (4 + 9 + 2),
                prim: Prim::F64,
                count: 1,
                target: Target::Value(0)
            }]
        );
    }

    #[test]
    fn short_and_absurd_payloads_are_errors() {
        let l = CdrLayout::new("pkg/msg/Mixed", SCHEMA).unwrap();
        let wanted: Vec<usize> = (0..l.signals().len()).collect();
        let mut d = l.decoder(&wanted);
        let mut out = Decoded::default();
        let m = message();
        for cut in 0..m.len() {
            out.reset(wanted.len());
            assert!(d.decode(&m[..cut], &mut out).is_err(), "cut at {cut}");
        }
        let mut huge = m.clone();
        // The `data` count (after stamp 8, frame id 4 + 9, flag, gain at 24, rate at 32).
        huge[4 + 36..4 + 40].copy_from_slice(&u32::MAX.to_le_bytes());
        out.reset(wanted.len());
        let e = d.decode(&huge, &mut out).unwrap_err();
        assert!(e.contains("runs past"), "{e}");
        let mut xcdr2 = m;
        xcdr2[1] = 7;
        assert!(d.decode(&xcdr2, &mut out).unwrap_err().contains("XCDR2"));
    }
}
