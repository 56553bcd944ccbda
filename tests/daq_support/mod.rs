//! Shared by the TDMS and MDF4 file tests: the source recording, the generator's manifest, a
//! sink that keeps what a reader delivers, and the comparison of the two.
#![allow(dead_code)]

use bogieval::ingest::IngestError;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};
use std::collections::BTreeMap;
use std::path::PathBuf;

pub fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats")
}

pub fn manifest() -> serde_json::Value {
    let text = std::fs::read_to_string(dir().join("manifest.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The source recording's samples, exactly as its JSON holds them: topic -> values.
pub fn source() -> BTreeMap<String, Vec<f64>> {
    source_at("source.mcap")
}

/// [`source`] of another recording in bogieval's layout in the folder (`mat_source.mcap`).
pub fn source_at(name: &str) -> BTreeMap<String, Vec<f64>> {
    let bytes = std::fs::read(dir().join(name)).unwrap();
    let mut blocks: BTreeMap<String, Vec<(u64, Vec<f64>)>> = BTreeMap::new();
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic.starts_with("/accel/") {
            let values = v["values"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            blocks
                .entry(m.channel.topic.clone())
                .or_default()
                .push((v["t0_ns"].as_u64().unwrap(), values));
        } else {
            out.entry(m.channel.topic.clone())
                .or_insert_with(Vec::new)
                .push(v["speed_kmh"].as_f64().unwrap());
        }
    }
    for (topic, mut b) in blocks {
        b.sort_by_key(|x| x.0);
        out.insert(topic, b.into_iter().flat_map(|x| x.1).collect());
    }
    out
}

/// One delivered piece: uniform (`rate` Some) or stamped.
#[derive(Debug, Clone)]
pub struct Got {
    pub t_ns: Vec<i128>,
    pub values: Vec<f64>,
    pub rate: Option<f64>,
}

/// Keeps every piece, per wanted signal, and the order signals came in.
#[derive(Default)]
pub struct Keep {
    pub pieces: BTreeMap<usize, Vec<Got>>,
    pub order: Vec<usize>,
}

impl PieceSink for Keep {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        self.order.push(signal);
        let got = match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => Got {
                t_ns: vec![t_ns],
                values: values.to_vec(),
                rate: Some(rate_hz),
            },
            Piece::Stamped { t_ns, values } => {
                assert_eq!(t_ns.len(), values.len());
                Got {
                    t_ns: t_ns.to_vec(),
                    values: values.to_vec(),
                    rate: None,
                }
            }
        };
        self.pieces.entry(signal).or_default().push(got);
        Ok(())
    }
}

impl Keep {
    /// Signal `s`'s samples, and each sample's time (ns).
    pub fn series(&self, s: usize) -> (Vec<i128>, Vec<f64>) {
        let mut t = Vec::new();
        let mut v = Vec::new();
        for p in self.pieces.get(&s).map(|p| p.as_slice()).unwrap_or(&[]) {
            match p.rate {
                Some(rate) => {
                    let t0 = p.t_ns[0];
                    t.extend(
                        (0..p.values.len()).map(|i| t0 + (i as f64 * 1e9 / rate).round() as i128),
                    );
                }
                None => t.extend_from_slice(&p.t_ns),
            }
            v.extend_from_slice(&p.values);
        }
        (t, v)
    }
}

/// The values manifest entry `s` says the file holds, from the source samples.
pub fn expected(s: &serde_json::Value, src: &BTreeMap<String, Vec<f64>>) -> Vec<f64> {
    let topic = s["topic"].as_str().unwrap();
    let n = s["samples"].as_u64().unwrap() as usize;
    let scale = s["scale"].as_f64().unwrap();
    let stored = s["stored"].as_str().unwrap();
    src[topic][..n]
        .iter()
        .map(|&x| {
            let v = x * scale;
            match stored {
                "f32" => v as f32 as f64,
                "f64" => v,
                other => {
                    let step: f64 = other.strip_prefix("counts:").unwrap().parse().unwrap();
                    (v / step).round() * step
                }
            }
        })
        .collect()
}

/// Check every signal of manifest `entry` in `file`: name, unit, rate, count, start, every
/// sample and its time.
pub fn check_file(file: &dyn SignalFile, entry: &serde_json::Value, name: &str) {
    let src = source();
    let sigs = entry["signals"].as_array().unwrap();
    let idx: Vec<usize> = sigs
        .iter()
        .map(|s| {
            let n = s["name"].as_str().unwrap();
            file.signals()
                .iter()
                .position(|i| i.name == n)
                .unwrap_or_else(|| panic!("{name}: no signal {n} in {:?}", file.signals()))
        })
        .collect();
    let mut keep = Keep::default();
    let end = file.read(&idx, &mut keep).unwrap();
    assert_eq!(end.damage, None, "{name}");
    for (k, s) in sigs.iter().enumerate() {
        let info = &file.signals()[idx[k]];
        let what = format!("{name} {}", info.name);
        assert_eq!(info.unit.as_deref(), s["unit"].as_str(), "{what}");
        let rate = s["rate_hz"].as_f64().unwrap();
        assert!(
            (info.rate_hz.unwrap() - rate).abs() < 1e-9 * rate,
            "{what}: {info:?}"
        );
        let n = s["samples"].as_u64().unwrap();
        assert_eq!(info.samples, Some(n), "{what}");
        let start = s["start_ns"].as_i64().unwrap() as i128;
        assert_eq!(info.start_ns, Some(start), "{what}");
        let (t, v) = keep.series(k);
        let want = expected(s, &src);
        assert_eq!(v.len(), want.len(), "{what}");
        for (i, (a, b)) in v.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{what}: sample {i}: {a} != {b}"
            );
        }
        for (i, &ti) in t.iter().enumerate() {
            let want_t = start + (i as f64 * 1e9 / rate).round() as i128;
            assert!(
                (ti - want_t).abs() <= 1,
                "{what}: time of sample {i}: {ti} != {want_t}"
            );
        }
    }
}
