//! The JSON path against the reference: the input is a JSON message. Its layout is taken from
//! itself (as for a schemaless topic) and every signal decoded by bogieval's streaming walker
//! must equal what `serde_json::Value` holds at that path. Inputs starting with `S` are a
//! JSON schema and a message (split at the first NUL), which must be read or refused without
//! a panic.
#![no_main]

use bogieval::ingest::mcap::decode_message;
use libfuzzer_sys::fuzz_target;
use serde_json::Value;

fn at<'v>(v: &'v Value, path: &str) -> Option<&'v Value> {
    path.split('.').try_fold(v, |cur, seg| cur.get(seg))
}

fuzz_target!(|data: &[u8]| {
    if let Some(rest) = data.strip_prefix(b"S") {
        let cut = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
        let msg = rest.get(cut + 1..).unwrap_or(&[]);
        let _ = decode_message("s", "jsonschema", &rest[..cut], "json", msg);
        return;
    }
    let Ok(ours) = decode_message("", "", &[], "json", data) else {
        return;
    };
    let v: Value = serde_json::from_slice(data).expect("decoded, so valid JSON");
    for (path, values, _) in &ours.fields {
        // Members a dotted path cannot name (empty, or with a `.`) are not signals, so every
        // signal's path finds its value.
        let x = at(&v, path).unwrap_or_else(|| panic!("{path} missing"));
        let want: Vec<f64> = match x {
            Value::Number(n) => vec![n.as_f64().unwrap()],
            Value::Array(a) => a.iter().map(|e| e.as_f64().unwrap()).collect(),
            other => panic!("{path}: {other}"),
        };
        assert_eq!(values, &want, "{path}");
    }
});
