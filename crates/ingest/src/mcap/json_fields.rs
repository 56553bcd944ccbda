//! JSON messages (message encoding `json`) with any layout: the signals come from the
//! channel's JSON schema (schema encoding `jsonschema`) or, without one, from the topic's first
//! message.
//!
//! From a schema: `properties` are walked (local `$ref`s to `#/...` followed), `number` and
//! `integer` properties are scalars, `array`s of them blocks, `object`s are descended into; a
//! property's `unit` (or `units`) string is its unit. From a message: numbers are scalars,
//! arrays of numbers (or empty arrays) blocks, objects descended into.
//!
//! Decoding walks the payload with serde_json's streaming deserializer and a trie of the
//! wanted paths: members on no wanted path are skipped without being built, so a message
//! costs one pass over its bytes and no allocation beyond the values kept. A wanted array is
//! taken as raw text and its numbers parsed by bogieval's own number parser
//! (`ingest::json::parse_number`, correctly rounded, several times faster than serde's), with
//! the general walk as the fallback for anything but plain numbers. A message that lacks a
//! wanted field gives no value for it.

use super::layout::{
    Decoded, FieldSignal, JSON_NSEC, JSON_SEC, Layout, MessageDecoder, NS_FIELDS, Shape, StampRule,
    Target, join, nameable, settle, stamp_ns, stamp_targets, targets,
};
use crate::json::parse_number;
use serde::de::{DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::Value;
use serde_json::value::RawValue;
use std::fmt;

/// Deepest nesting walked for signals, and most signals listed.
const MAX_DEPTH: usize = 32;
const MAX_SIGNALS: usize = 4096;

/// A JSON layout: signals and time rule.
pub(crate) struct JsonLayout {
    encoding: &'static str,
    signals: Vec<FieldSignal>,
    stamp: StampRule,
}

fn has_time_members<'a>(mut keys: impl Iterator<Item = &'a str> + Clone) -> bool {
    keys.clone().any(|k| JSON_SEC.contains(&k)) && keys.any(|k| JSON_NSEC.contains(&k))
}

/// The schema node after following a local `$ref` chain (at most 16 links).
fn resolve<'a>(root: &'a Value, mut node: &'a Value) -> &'a Value {
    for _ in 0..16 {
        match node.get("$ref").and_then(Value::as_str) {
            Some(r) if r.starts_with('#') => match root.pointer(&r[1..]) {
                Some(n) => node = n,
                None => break,
            },
            _ => break,
        }
    }
    node
}

fn types(node: &Value) -> Vec<&str> {
    match node.get("type") {
        Some(Value::String(s)) => vec![s.as_str()],
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    }
}

fn is_number_type(node: &Value) -> bool {
    types(node)
        .iter()
        .any(|t| *t == "number" || *t == "integer")
}

/// The properties of a schema object node, if it is one.
fn properties<'a>(root: &'a Value, node: &'a Value) -> Option<&'a serde_json::Map<String, Value>> {
    resolve(root, node)
        .get("properties")
        .and_then(Value::as_object)
}

impl JsonLayout {
    /// The layout a JSON schema describes.
    pub(crate) fn from_schema(schema: &[u8]) -> Result<Self, String> {
        let root: Value = serde_json::from_slice(schema)
            .map_err(|e| format!("the JSON schema is not valid JSON ({e})"))?;
        let mut signals = Vec::new();
        schema_signals(&root, &root, "", 0, &mut signals)?;
        let top = properties(&root, &root);
        let time_at = |path: &[&str]| {
            let mut node = &root;
            for p in path {
                node = properties(&root, node)?.get(*p)?;
            }
            let props = properties(&root, node)?;
            has_time_members(props.keys().map(String::as_str)).then_some(())
        };
        let ns_field = |name: &str| top.and_then(|t| t.get(name)).is_some_and(is_number_type);
        let stamp = pick_stamp(time_at, ns_field);
        Ok(Self::finish("jsonschema", signals, stamp))
    }

    /// The layout of a schemaless topic, from one of its messages.
    pub(crate) fn from_message(msg: &[u8]) -> Result<Self, String> {
        let v: Value = serde_json::from_slice(msg)
            .map_err(|e| format!("the first message is not valid JSON ({e})"))?;
        if !v.is_object() {
            return Err("the first message is not a JSON object".into());
        }
        let mut signals = Vec::new();
        message_signals(&v, "", 0, &mut signals)?;
        let time_at = |path: &[&str]| {
            let mut node = &v;
            for p in path {
                node = node.get(*p)?;
            }
            let o = node.as_object()?;
            has_time_members(o.keys().map(String::as_str)).then_some(())
        };
        let ns_field = |name: &str| v.get(name).is_some_and(Value::is_number);
        let stamp = pick_stamp(time_at, ns_field);
        Ok(Self::finish("json", signals, stamp))
    }

    /// The layout a JSON schema describes, with the members of the topic's first message
    /// that the schema leaves out added (a schema need not list every member).
    pub(crate) fn from_schema_and_message(
        schema: &[u8],
        first: Option<&[u8]>,
    ) -> Result<Self, String> {
        let mut l = Self::from_schema(schema)?;
        let Some(m) = first.and_then(|m| Self::from_message(m).ok()) else {
            return Ok(l);
        };
        if l.stamp == StampRule::LogTime {
            l.stamp = m.stamp.clone();
        }
        for s in m.signals {
            if !l.signals.iter().any(|x| x.path == s.path) {
                l.signals.push(s);
            }
        }
        settle(&mut l.signals, &l.stamp);
        Ok(l)
    }

    fn finish(encoding: &'static str, mut signals: Vec<FieldSignal>, stamp: StampRule) -> Self {
        settle(&mut signals, &stamp);
        JsonLayout {
            encoding,
            signals,
            stamp,
        }
    }
}

fn pick_stamp(
    time_at: impl Fn(&[&str]) -> Option<()>,
    ns_field: impl Fn(&str) -> bool,
) -> StampRule {
    if time_at(&["header", "stamp"]).is_some() {
        return StampRule::Time("header.stamp".into());
    }
    for name in ["stamp", "timestamp"] {
        if time_at(&[name]).is_some() {
            return StampRule::Time(name.into());
        }
    }
    for name in NS_FIELDS {
        if ns_field(name) {
            return StampRule::Nanos(name.into());
        }
    }
    StampRule::LogTime
}

fn schema_signals(
    root: &Value,
    node: &Value,
    prefix: &str,
    depth: usize,
    out: &mut Vec<FieldSignal>,
) -> Result<(), String> {
    let Some(props) = properties(root, node) else {
        return Ok(());
    };
    if depth > MAX_DEPTH || out.len() > MAX_SIGNALS {
        return Err(format!(
            "the JSON schema nests deeper than {MAX_DEPTH} or holds more than {MAX_SIGNALS} numbers"
        ));
    }
    for (name, p) in props.iter().filter(|(n, _)| nameable(n)) {
        let path = join(prefix, name);
        let p = resolve(root, p);
        let unit = ["unit", "units"]
            .iter()
            .find_map(|k| p.get(*k).and_then(Value::as_str))
            .map(str::to_string);
        let t = types(p);
        if is_number_type(p) {
            let mut s = FieldSignal::scalar(path, t.join("|"));
            s.unit = unit;
            out.push(s);
        } else if t.contains(&"array") {
            if let Some(items) = p.get("items").map(|i| resolve(root, i))
                && is_number_type(items)
            {
                let mut s =
                    FieldSignal::array(path, format!("array of {}", types(items).join("|")), None);
                s.unit = unit.or_else(|| {
                    ["unit", "units"]
                        .iter()
                        .find_map(|k| items.get(*k).and_then(Value::as_str))
                        .map(str::to_string)
                });
                out.push(s);
            }
        } else {
            schema_signals(root, p, &path, depth + 1, out)?;
        }
    }
    Ok(())
}

fn message_signals(
    v: &Value,
    prefix: &str,
    depth: usize,
    out: &mut Vec<FieldSignal>,
) -> Result<(), String> {
    let Some(o) = v.as_object() else {
        return Ok(());
    };
    if depth > MAX_DEPTH || out.len() > MAX_SIGNALS {
        return Err(format!(
            "the message nests deeper than {MAX_DEPTH} or holds more than {MAX_SIGNALS} numbers"
        ));
    }
    for (name, x) in o.iter().filter(|(n, _)| nameable(n)) {
        let path = join(prefix, name);
        match x {
            Value::Number(_) => out.push(FieldSignal::scalar(path, "number".into())),
            Value::Array(a) if a.iter().all(Value::is_number) => {
                out.push(FieldSignal::array(path, "array of number".into(), None));
            }
            Value::Object(_) => message_signals(x, &path, depth + 1, out)?,
            _ => {}
        }
    }
    Ok(())
}

impl Layout for JsonLayout {
    fn encoding(&self) -> &'static str {
        self.encoding
    }

    fn signals(&self) -> &[FieldSignal] {
        &self.signals
    }

    fn stamp(&self) -> &StampRule {
        &self.stamp
    }

    fn decoder(&self, wanted: &[usize]) -> Box<dyn MessageDecoder> {
        let parts = stamp_targets(&self.stamp, &JSON_SEC, &JSON_NSEC);
        let mut trie = Trie {
            nodes: vec![Node::default()],
        };
        for (path, t) in targets(&self.signals, wanted, &parts) {
            trie.insert(&path, t);
        }
        let arrays = wanted
            .iter()
            .map(|&i| self.signals[i].shape == Shape::Array)
            .collect();
        Box::new(JsonDecoder { trie, arrays })
    }
}

#[derive(Default)]
struct Node {
    children: Vec<(String, usize)>,
    targets: Vec<Target>,
}

/// The wanted paths, member by member.
struct Trie {
    nodes: Vec<Node>,
}

impl Trie {
    fn insert(&mut self, path: &str, t: Target) {
        let mut at = 0;
        for seg in path.split('.') {
            at = match self.nodes[at].children.iter().find(|(k, _)| k == seg) {
                Some(&(_, c)) => c,
                None => {
                    self.nodes.push(Node::default());
                    let c = self.nodes.len() - 1;
                    self.nodes[at].children.push((seg.to_string(), c));
                    c
                }
            };
        }
        self.nodes[at].targets.push(t);
    }
}

struct JsonDecoder {
    trie: Trie,
    /// Per wanted signal: whether it is an array (a scalar given as an array is not taken).
    arrays: Vec<bool>,
}

#[derive(Default)]
struct Stamp {
    sec: Option<i128>,
    nsec: Option<i128>,
    ns: Option<i128>,
}

struct Ctx<'a> {
    trie: &'a Trie,
    arrays: &'a [bool],
    out: &'a mut Decoded,
    st: &'a mut Stamp,
}

struct NodeSeed<'c, 'a> {
    node: usize,
    ctx: &'c mut Ctx<'a>,
}

impl Ctx<'_> {
    fn number(&mut self, node: usize, exact: i128, f: f64) {
        for &t in &self.trie.nodes[node].targets {
            match t {
                Target::Value(k) if !self.arrays[k as usize] => {
                    let v = &mut self.out.fields[k as usize].values;
                    v.clear();
                    v.push(f);
                }
                Target::Value(_) => {}
                Target::Rate(k) => self.out.fields[k as usize].rate_hz = Some(f),
                Target::StampSec => self.st.sec = Some(exact),
                Target::StampNsec => self.st.nsec = Some(exact),
                Target::StampNs => self.st.ns = Some(exact),
            }
        }
    }
}

impl Ctx<'_> {
    /// The wanted array whose values are all node `c` holds (no other target, nothing
    /// below), if that is what it is: its values take the fast path.
    fn plain_array(&self, c: usize) -> Option<u16> {
        let n = &self.trie.nodes[c];
        match n.targets.as_slice() {
            [Target::Value(k)] if n.children.is_empty() && self.arrays[*k as usize] => Some(*k),
            _ => None,
        }
    }
}

/// Append the numbers of the JSON array `b` to `out` with bogieval's correctly rounded number
/// parser (the hot loop of block messages); false, with `out` as it was, when `b` is anything
/// but an array of plain numbers.
fn numbers(b: &[u8], out: &mut Vec<f64>) -> bool {
    let start = out.len();
    let ws = |i: &mut usize| {
        while *i < b.len() && matches!(b[*i], b' ' | b'\n' | b'\r' | b'\t') {
            *i += 1;
        }
    };
    let mut i = 0;
    ws(&mut i);
    if b.get(i) != Some(&b'[') {
        return false;
    }
    i += 1;
    ws(&mut i);
    if b.get(i) == Some(&b']') {
        i += 1;
    } else {
        loop {
            let Some((v, n)) = parse_number(&b[i..]) else {
                out.truncate(start);
                return false;
            };
            out.push(v);
            i += n;
            ws(&mut i);
            match b.get(i) {
                Some(b',') => {
                    i += 1;
                    ws(&mut i);
                }
                Some(b']') => {
                    i += 1;
                    break;
                }
                _ => {
                    out.truncate(start);
                    return false;
                }
            }
        }
    }
    ws(&mut i);
    if i != b.len() {
        out.truncate(start);
        return false;
    }
    true
}

impl<'de> DeserializeSeed<'de> for NodeSeed<'_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for NodeSeed<'_, '_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_u64<E>(self, v: u64) -> Result<(), E> {
        self.ctx.number(self.node, v as i128, v as f64);
        Ok(())
    }
    fn visit_i64<E>(self, v: i64) -> Result<(), E> {
        self.ctx.number(self.node, v as i128, v as f64);
        Ok(())
    }
    fn visit_f64<E>(self, v: f64) -> Result<(), E> {
        self.ctx.number(self.node, v as i128, v);
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let ctx = self.ctx;
        let arrays: Vec<u16> = ctx.trie.nodes[self.node]
            .targets
            .iter()
            .filter_map(|t| match t {
                Target::Value(k) if ctx.arrays[*k as usize] => Some(*k),
                _ => None,
            })
            .collect();
        match arrays.as_slice() {
            [] => while seq.next_element::<IgnoredAny>()?.is_some() {},
            [k] => {
                let v = &mut ctx.out.fields[*k as usize].values;
                v.clear();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
            }
            ks => {
                while let Some(x) = seq.next_element::<f64>()? {
                    for k in ks {
                        ctx.out.fields[*k as usize].values.push(x);
                    }
                }
            }
        }
        Ok(())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let ctx = self.ctx;
        let node = self.node;
        while let Some(child) = map.next_key_seed(KeySeed {
            children: &ctx.trie.nodes[node].children,
        })? {
            match child {
                Some(c) if ctx.plain_array(c).is_some() => {
                    let k = ctx.plain_array(c).expect("checked");
                    let raw: &RawValue = map.next_value()?;
                    let v = &mut ctx.out.fields[k as usize].values;
                    v.clear();
                    if !numbers(raw.get().as_bytes(), v) {
                        // Not a plain array of numbers: the general walk, for its value or
                        // its error.
                        NodeSeed {
                            node: c,
                            ctx: &mut *ctx,
                        }
                        .deserialize(&mut serde_json::Deserializer::from_str(raw.get()))
                        .map_err(serde::de::Error::custom)?;
                    }
                }
                Some(c) => map.next_value_seed(NodeSeed {
                    node: c,
                    ctx: &mut *ctx,
                })?,
                None => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        Ok(())
    }
}

/// Reads a member name and says which child of the node it is, if any.
struct KeySeed<'t> {
    children: &'t [(String, usize)],
}

impl<'de> DeserializeSeed<'de> for KeySeed<'_> {
    type Value = Option<usize>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Option<usize>, D::Error> {
        d.deserialize_str(self)
    }
}

impl<'de> Visitor<'de> for KeySeed<'_> {
    type Value = Option<usize>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a member name")
    }
    fn visit_str<E>(self, v: &str) -> Result<Option<usize>, E> {
        Ok(self.children.iter().find(|(k, _)| k == v).map(|&(_, c)| c))
    }
}

impl MessageDecoder for JsonDecoder {
    fn decode(&mut self, payload: &[u8], out: &mut Decoded) -> Result<(), String> {
        let mut st = Stamp::default();
        let mut ctx = Ctx {
            trie: &self.trie,
            arrays: &self.arrays,
            out,
            st: &mut st,
        };
        let mut de = serde_json::Deserializer::from_slice(payload);
        NodeSeed {
            node: 0,
            ctx: &mut ctx,
        }
        .deserialize(&mut de)
        .and_then(|()| de.end())
        .map_err(|e| format!("payload is not valid JSON or has a non-number in an array ({e})"))?;
        out.stamp_ns = match st {
            Stamp { ns: Some(ns), .. } => Some(ns),
            Stamp {
                sec: Some(s), nsec, ..
            } => Some(stamp_ns(s, nsec.unwrap_or(0))),
            _ => None,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(l: &JsonLayout, msg: &str) -> (Option<i128>, Vec<Vec<f64>>, Vec<Option<f64>>) {
        let wanted: Vec<usize> = (0..l.signals().len()).collect();
        let mut d = l.decoder(&wanted);
        let mut out = Decoded::default();
        out.reset(wanted.len());
        d.decode(msg.as_bytes(), &mut out).unwrap();
        (
            out.stamp_ns,
            out.fields.iter().map(|f| f.values.clone()).collect(),
            out.fields.iter().map(|f| f.rate_hz).collect(),
        )
    }

    #[test]
    fn our_own_block_layout_read_generically() {
        let schema = br#"{"type":"object","properties":{"t0_ns":{"type":"integer"},"rate_hz":{"type":"number"},"values":{"type":"array","items":{"type":"number"}}}}"#;
        let l = JsonLayout::from_schema(schema).unwrap();
        assert_eq!(l.stamp, StampRule::Nanos("t0_ns".into()));
        let paths: Vec<&str> = l.signals().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(paths, ["values"]);
        assert_eq!(l.signals()[0].rate_field.as_deref(), Some("rate_hz"));
        let (t, v, r) = decode(
            &l,
            r#"{"t0_ns": 1700000000000000001, "rate_hz": 2048.0, "values": [0.5, -1, 2e-3]}"#,
        );
        assert_eq!(t, Some(1_700_000_000_000_000_001));
        assert_eq!(v, [vec![0.5, -1.0, 0.002]]);
        assert_eq!(r, [Some(2048.0)]);
    }

    #[test]
    fn members_a_dotted_path_cannot_name_are_not_signals() {
        // Found by the mcap_json fuzz target: `{"": {"t": 28}}` gave a signal `t`.
        let msg = r#"{"": {"t": 28}, "a.b": 1, "a": {"b": 2}, "c": 3}"#;
        let l = JsonLayout::from_message(msg.as_bytes()).unwrap();
        let paths: Vec<&str> = l.signals().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(paths, ["a.b", "c"]);
        assert_eq!(decode(&l, msg).1, [vec![2.0], vec![3.0]]);
        let schema = br#"{"type":"object","properties":{"":{"type":"object","properties":{"t":{"type":"number"}}},"x.y":{"type":"number"},"z":{"type":"number"}}}"#;
        let l = JsonLayout::from_schema(schema).unwrap();
        let paths: Vec<&str> = l.signals().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(paths, ["z"]);
    }

    #[test]
    fn nested_paths_refs_units_and_stamps() {
        let schema = br##"{"type":"object","$defs":{"T":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}}},
            "properties":{"timestamp":{"$ref":"#/$defs/T"},"accel":{"type":"object","properties":{"z":{"type":"number","unit":"g"},"x":{"type":["number","null"]}}},"note":{"type":"string"}}}"##;
        let l = JsonLayout::from_schema(schema).unwrap();
        assert_eq!(l.stamp, StampRule::Time("timestamp".into()));
        let s: Vec<(&str, Option<&str>)> = l
            .signals()
            .iter()
            .map(|s| (s.path.as_str(), s.unit.as_deref()))
            .collect();
        assert_eq!(s, [("accel.x", None), ("accel.z", Some("g"))]);
        let (t, v, _) = decode(
            &l,
            r#"{"note":"a \"b\" {","accel":{"extra":[1,{"q":2}],"z":-0.25},"timestamp":{"nsec":5,"sec":2}}"#,
        );
        assert_eq!(t, Some(2_000_000_005));
        assert_eq!(v, [vec![], vec![-0.25]]);
    }

    #[test]
    fn schemaless_topics_take_the_layout_of_a_message() {
        let l = JsonLayout::from_message(
            br#"{"header":{"stamp":{"sec":1,"nanosec":2},"frame_id":"x"},"speed":{"kmh":80.5},"list":[1,2],"names":["a"]}"#,
        )
        .unwrap();
        assert_eq!(l.stamp, StampRule::Time("header.stamp".into()));
        let paths: Vec<&str> = l.signals().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(paths, ["list", "speed.kmh"]);
        assert!(JsonLayout::from_message(b"[1]").is_err());
        assert!(JsonLayout::from_message(b"{").is_err());
    }

    #[test]
    fn bad_payloads_are_errors_not_panics() {
        let l = JsonLayout::from_message(br#"{"v":[1.0],"k":1}"#).unwrap();
        let wanted: Vec<usize> = (0..l.signals().len()).collect();
        let mut d = l.decoder(&wanted);
        let mut out = Decoded::default();
        for bad in [
            &b"{\"v\":[1,\"x\"]}"[..],
            b"{\"v\":[1",
            b"{} x",
            b"",
            b"{\"k\":1e999}",
        ] {
            out.reset(wanted.len());
            assert!(
                d.decode(bad, &mut out).is_err(),
                "{}",
                String::from_utf8_lossy(bad)
            );
        }
    }
}
