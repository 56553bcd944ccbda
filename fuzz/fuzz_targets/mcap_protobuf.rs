//! The protobuf path against the reference: the input is a payload for one of the messages
//! of `tests/data/formats/protobuf.mcap` (its embedded FileDescriptorSet). Where
//! prost-reflect's `DynamicMessage` decodes the payload, bogieval's plan must too, with the
//! same value for every signal (NaN compared as NaN). Inputs starting with 0xff are taken as
//! a FileDescriptorSet of their own, which must be read or refused without a panic.
#![no_main]

use bogieval::ingest::mcap::decode_message;
use libfuzzer_sys::fuzz_target;
use prost_reflect::{DescriptorPool, DynamicMessage, Value};
use std::sync::OnceLock;

/// (message name, FileDescriptorSet) of each schema in the test file.
fn schemas() -> &'static [(String, Vec<u8>)] {
    static S: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    S.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/data/formats/protobuf.mcap"
        );
        let bytes = std::fs::read(path).expect("the protobuf test file");
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut v: Vec<(String, Vec<u8>)> = summary
            .schemas
            .values()
            .map(|s| (s.name.clone(), s.data.to_vec()))
            .collect();
        v.sort();
        v
    })
}

fn reference(msg: &DynamicMessage, path: &str) -> Option<Vec<f64>> {
    let mut cur = msg.clone();
    let segs: Vec<&str> = path.split('.').collect();
    for (i, s) in segs.iter().enumerate() {
        let v = cur.get_field_by_name(s)?.into_owned();
        let last = i + 1 == segs.len();
        let num = |v: &Value| match v {
            Value::F64(x) => Some(*x),
            Value::F32(x) => Some(*x as f64),
            Value::I32(x) => Some(*x as f64),
            Value::I64(x) => Some(*x as f64),
            Value::U32(x) => Some(*x as f64),
            Value::U64(x) => Some(*x as f64),
            _ => None,
        };
        match v {
            Value::Message(m) if !last => cur = m,
            Value::List(l) if last => return l.iter().map(num).collect(),
            v if last => return num(&v).map(|x| vec![x]),
            _ => return None,
        }
    }
    None
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

fuzz_target!(|data: &[u8]| {
    let Some((&first, payload)) = data.split_first() else {
        return;
    };
    if first == 0xff {
        let _ = decode_message(
            "bogie.proto.AccelBlock",
            "protobuf",
            payload,
            "protobuf",
            &[],
        );
        let _ = decode_message("x", "protobuf", payload, "protobuf", payload);
        return;
    }
    let s = schemas();
    let (name, fds) = &s[first as usize % s.len()];
    let ours = decode_message(name, "protobuf", fds, "protobuf", payload);
    let pool = DescriptorPool::decode(fds.as_slice()).unwrap();
    let desc = pool.get_message_by_name(name).unwrap();
    let Ok(msg) = DynamicMessage::decode(desc, payload) else {
        return;
    };
    let ours = ours.unwrap_or_else(|e| panic!("the reference decodes, ours failed: {e}"));
    for (path, values, _) in &ours.fields {
        let want = reference(&msg, path).expect("the reference has the field");
        assert!(same(values, &want), "{path}: {values:?} vs {want:?}");
    }
});
