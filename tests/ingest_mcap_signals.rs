//! MCAP files of other layouts, written by the official writers (ROS 2 CDR by
//! mcap-ros2-support, protobuf by mcap-protobuf-support, JSON by mcap) from one source
//! recording (`tests/data/formats/generate_mcap.py`), read as signal files: every signal is
//! listed with its unit, rate, count and start, and every sample and time read back equals the
//! source's, recomputed here from the source's own JSON (exactly: float32 fields are compared
//! with the f32 of the same f64 expression). Damaged and cut copies give the data before the
//! damage, never a panic; so do the files of the MCAP conformance suite.

use bogieval::ingest::IngestError;
use bogieval::ingest::mcap::{McapSignals, open_signals};
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

#[path = "support/files.rs"]
mod files;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats")
}

/// The source recording, read independently of bogieval's readers: per channel the blocks
/// (t0_ns, values) as f64, and the speed messages (log_time, km/h).
struct Source {
    blocks: HashMap<String, Vec<(i128, Vec<f64>)>>,
    speed: Vec<(i128, f64)>,
}

fn source() -> Source {
    let bytes = std::fs::read(data_dir().join("source.mcap")).unwrap();
    let mut blocks: HashMap<String, Vec<(i128, Vec<f64>)>> = HashMap::new();
    let mut speed = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let name = m.channel.topic.rsplit('/').next().unwrap().to_string();
        if m.channel.topic == "/gps/speed" {
            speed.push((m.log_time as i128, v["speed_kmh"].as_f64().unwrap()));
        } else {
            let vals = v["values"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            blocks
                .entry(name)
                .or_default()
                .push((v["t0_ns"].as_i64().unwrap() as i128, vals));
        }
    }
    Source { blocks, speed }
}

fn expected() -> Value {
    let text = std::fs::read_to_string(data_dir().join("expected_mcap.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Everything a read delivered for one wanted signal.
#[derive(Default, Debug)]
struct Got {
    /// Blocks: (t_ns, rate_hz, length).
    blocks: Vec<(i128, f64, usize)>,
    /// Stamped pieces' times.
    times: Vec<i128>,
    values: Vec<f64>,
}

#[derive(Default)]
struct Collect(Vec<Got>);

impl PieceSink for Collect {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        if self.0.len() <= signal {
            self.0.resize_with(signal + 1, Got::default);
        }
        let g = &mut self.0[signal];
        match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                g.blocks.push((t_ns, rate_hz, values.len()));
                g.values.extend_from_slice(values);
            }
            Piece::Stamped { t_ns, values } => {
                assert_eq!(t_ns.len(), values.len());
                g.times.extend_from_slice(t_ns);
                g.values.extend_from_slice(values);
            }
        }
        Ok(())
    }
}

/// What one expected field should give: (times of blocks or samples, values).
struct Want {
    shape_block: bool,
    times: Vec<i128>,
    values: Vec<f64>,
}

fn conv(v: f64, sign: f64, divisor: f64, f32_field: bool) -> f64 {
    let x = sign * (v / divisor);
    if f32_field { x as f32 as f64 } else { x }
}

fn want(src: &Source, exp: &Value, file: &Value, f: &Value) -> Want {
    let t0 = exp["t0_ns"].as_i64().unwrap() as i128;
    let (sign, div) = (f["sign"].as_f64().unwrap(), f["divisor"].as_f64().unwrap());
    let is32 = f["dtype"] == "f32";
    let slice = file["slice"].as_array().map(|s| {
        (
            s[0].as_u64().unwrap() as usize,
            s[1].as_u64().unwrap() as usize,
        )
    });
    let channel = f["source"].as_str().unwrap();
    if channel == "speed" {
        let keep = |t: i128| match slice {
            None => true,
            Some((a, b)) => {
                t * 2048 >= a as i128 * 1_000_000_000 && t * 2048 < b as i128 * 1_000_000_000
            }
        };
        let sp: Vec<&(i128, f64)> = src.speed.iter().filter(|(t, _)| keep(*t)).collect();
        return Want {
            shape_block: false,
            times: sp.iter().map(|(t, _)| t0 + t).collect(),
            values: sp.iter().map(|(_, v)| conv(*v, sign, div, is32)).collect(),
        };
    }
    let blocks = &src.blocks[channel];
    match slice {
        None => Want {
            shape_block: true,
            times: blocks.iter().map(|(t, _)| t0 + t).collect(),
            values: blocks
                .iter()
                .flat_map(|(_, v)| v.iter().map(|&x| conv(x, sign, div, is32)))
                .collect(),
        },
        Some((a, b)) => {
            let all: Vec<f64> = blocks.iter().flat_map(|(_, v)| v.iter().copied()).collect();
            Want {
                shape_block: false,
                times: (a..b)
                    .map(|i| t0 + (i as i128 * 1_000_000_000 + 1024) / 2048)
                    .collect(),
                values: all[a..b]
                    .iter()
                    .map(|&x| conv(x, sign, div, is32))
                    .collect(),
            }
        }
    }
}

fn open(name: &str) -> (Vec<u8>, String) {
    let p = data_dir().join(name);
    (std::fs::read(&p).unwrap(), p.display().to_string())
}

/// The signal index of (topic, field).
fn find(f: &McapSignals, topic: &str, field: &str) -> usize {
    f.signals()
        .iter()
        .position(|s| s.name == topic && s.field.as_deref() == Some(field))
        .unwrap_or_else(|| {
            let have: Vec<String> = f
                .signals()
                .iter()
                .map(|s| format!("{} {:?}", s.name, s.field))
                .collect();
            panic!("no signal {topic} {field}; have {have:?}")
        })
}

fn files(exp: &Value) -> Vec<String> {
    let mut v: Vec<String> = exp
        .as_object()
        .unwrap()
        .keys()
        .filter(|k| k.ends_with(".mcap"))
        .cloned()
        .collect();
    v.sort();
    v
}

#[test]
fn every_file_lists_its_signals_with_unit_rate_count_and_start() {
    let (src, exp) = (source(), expected());
    for name in files(&exp) {
        let file = &exp[&name];
        let (bytes, path) = open(&name);
        let f = open_signals(&bytes, &path).unwrap();
        assert!(
            f.format_name().contains(file["encoding"].as_str().unwrap()),
            "{name}: {}",
            f.format_name()
        );
        for fe in file["fields"].as_array().unwrap() {
            let topic = fe["topic"].as_str().unwrap();
            let field = fe["field"].as_str().unwrap();
            let s = &f.signals()[find(&f, topic, field)];
            let w = want(&src, &exp, file, fe);
            assert_eq!(s.unit.as_deref(), fe["unit"].as_str(), "{name} {topic}");
            assert_eq!(s.start_ns, Some(w.times[0]), "{name} {topic}");
            assert_eq!(s.samples, Some(w.values.len() as u64), "{name} {topic}");
            let rate = if fe["source"] == "speed" { 1.0 } else { 2048.0 };
            assert_eq!(s.rate_hz, Some(rate), "{name} {topic}");
            let time = s.properties.iter().find(|p| p.0 == "time").unwrap();
            let want_time = match (fe["time"].as_str().unwrap(), s.name.as_str()) {
                ("log_time", _) => "log_time",
                (_, t) if t.starts_with("/rig/frame") => "stamp_ns (ns)",
                (_, "/rig/axle2")
                | (_, "/sensors/axle1")
                | (_, "/sensors/axle2")
                | (_, "/sensors/frame1")
                | (_, "/sensors/frame2")
                | (_, "/gnss") => "timestamp",
                _ => "header.stamp",
            };
            assert_eq!(time.1, want_time, "{name} {topic}");
        }
        // The stamp and rate fields are not signals; covariances are elements.
        for s in f.signals() {
            let field = s.field.as_deref().unwrap();
            assert!(
                !field.contains("stamp") && !field.contains("sample_rate"),
                "{name}: {field}"
            );
        }
        if name == "ros2_imu.mcap" {
            let covs = f
                .signals()
                .iter()
                .filter(|s| {
                    s.name == "/bogie/axlebox1/imu"
                        && s.field
                            .as_deref()
                            .unwrap()
                            .starts_with("orientation_covariance[")
                })
                .count();
            assert_eq!(covs, 9);
        }
    }
}

#[test]
fn every_sample_and_time_equals_the_source() {
    let (src, exp) = (source(), expected());
    for name in files(&exp) {
        let file = &exp[&name];
        let (bytes, path) = open(&name);
        let f = open_signals(&bytes, &path).unwrap();
        let fields = file["fields"].as_array().unwrap();
        let wanted: Vec<usize> = fields
            .iter()
            .map(|fe| {
                find(
                    &f,
                    fe["topic"].as_str().unwrap(),
                    fe["field"].as_str().unwrap(),
                )
            })
            .collect();
        let mut sink = Collect::default();
        let end = f.read(&wanted, &mut sink).unwrap();
        assert_eq!(end.damage, None, "{name}");
        assert!(end.warnings.is_empty(), "{name}: {:?}", end.warnings);
        for (k, fe) in fields.iter().enumerate() {
            let w = want(&src, &exp, file, fe);
            let g = &sink.0[k];
            let what = format!("{name} {}", fe["topic"]);
            assert_eq!(g.values.len(), w.values.len(), "{what}");
            let bad = g.values.iter().zip(&w.values).position(|(a, b)| a != b);
            assert_eq!(bad, None, "{what}: first different sample");
            if w.shape_block {
                let starts: Vec<i128> = g.blocks.iter().map(|b| b.0).collect();
                assert_eq!(starts, w.times, "{what}");
                assert!(
                    g.blocks.iter().all(|b| b.1 == 2048.0 && b.2 == 256),
                    "{what}"
                );
                assert!(g.times.is_empty());
            } else {
                assert_eq!(g.times, w.times, "{what}");
                assert!(g.blocks.is_empty());
            }
        }
    }
}

/// The values of signal (topic, field) read from `bytes`, and how the read ended.
fn read_one(
    bytes: &[u8],
    topic: &str,
    field: &str,
) -> Option<(Got, bogieval::ingest::source::ReadEnd)> {
    let f = open_signals(bytes, "damaged.mcap").ok()?;
    let i = f
        .signals()
        .iter()
        .position(|s| s.name == topic && s.field.as_deref() == Some(field))?;
    let mut sink = Collect::default();
    let end = f.read(&[i], &mut sink).ok()?;
    Some((sink.0.into_iter().next().unwrap_or_default(), end))
}

#[test]
fn cut_copies_give_the_data_before_the_cut() {
    let (src, exp) = (source(), expected());
    for name in files(&exp) {
        let file = &exp[&name];
        let fe = &file["fields"][0];
        let (topic, field) = (fe["topic"].as_str().unwrap(), fe["field"].as_str().unwrap());
        let w = want(&src, &exp, file, fe);
        let (bytes, _) = open(&name);
        let mut longest = 0;
        for k in 1..24 {
            let cut = bytes.len() * k / 24;
            let Some((g, end)) = read_one(&bytes[..cut], topic, field) else {
                continue;
            };
            let n = g.values.len();
            assert_eq!(g.values[..], w.values[..n], "{name} cut at {cut}");
            let d = end.damage.expect("a cut file reports damage");
            assert!(d.byte_offset <= cut as u64, "{name}: {d:?}");
            // The damage is in `damage`, not worded again in the warnings (the assembler
            // words it, as for every format).
            assert!(
                !end.warnings.iter().any(|m| m.contains("cut short")),
                "{name}: {:?}",
                end.warnings
            );
            assert!(n >= longest, "{name}: a longer cut gave less data");
            longest = n;
        }
        assert!(
            longest * 2 > w.values.len(),
            "{name}: {longest} of {}",
            w.values.len()
        );
    }
}

#[test]
fn a_damaged_chunk_is_skipped_with_a_warning_and_the_rest_is_read() {
    let (src, exp) = (source(), expected());
    let name = "ros2_blocks.mcap";
    let file = &exp[name];
    let fe = &file["fields"][1];
    let w = want(&src, &exp, file, fe);
    let (mut bytes, _) = open(name);
    // A byte in the middle of the file lies inside a chunk's compressed data.
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    let (g, end) = read_one(&bytes, fe["topic"].as_str().unwrap(), "data").unwrap();
    assert_eq!(end.damage, None);
    assert!(
        end.warnings
            .iter()
            .any(|m| m.contains("is damaged") && m.contains("skipped")),
        "{:?}",
        end.warnings
    );
    assert!(g.values.len() < w.values.len() && g.values.len() > w.values.len() / 2);
    // Every block read is the source's block at that time.
    let mut at = 0;
    for &(t, _, n) in &g.blocks {
        let k = w.times.iter().position(|&x| x == t).expect("a source time");
        assert_eq!(g.values[at..at + n], w.values[k * 256..k * 256 + n]);
        at += n;
    }
}

#[test]
fn any_cut_of_the_imu_file_reads_without_panic() {
    let (bytes, _) = open("ros2_imu.mcap");
    let step = bytes.len() / 97;
    for cut in (0..bytes.len()).step_by(step.max(1)) {
        let b = &bytes[..cut];
        if let Ok(f) = open_signals(b, "cut.mcap") {
            let all: Vec<usize> = (0..f.signals().len()).collect();
            let _ = f.read(&all, &mut Collect::default());
        }
    }
}

#[test]
fn the_default_layout_reads_generically_too() {
    let (bytes, path) = open("source.mcap");
    let f = open_signals(&bytes, &path).unwrap();
    let s = &f.signals()[find(&f, "/accel/axle1", "values")];
    assert_eq!(s.rate_hz, Some(2048.0));
    assert_eq!(s.samples, Some(400 * 256));
    let sp = &f.signals()[find(&f, "/gps/speed", "speed_kmh")];
    assert_eq!(sp.samples, Some(50));
    let mps = &f.signals()[find(&f, "/gps/speed", "speed_mps")];
    assert_eq!(mps.samples, None, "absent from the messages");
}

#[test]
fn the_python_fixtures_of_the_default_layout_read_without_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mcap");
    let paths = files::mcap_files(&dir);
    for p in paths {
        let bytes = std::fs::read(&p).unwrap();
        let f = open_signals(&bytes, "x.mcap").unwrap();
        let one = p.ends_with("one_sample.mcap");
        let i = find(&f, "/accel/axle1", if one { "value" } else { "values" });
        let mut sink = Collect::default();
        let end = f.read(&[i], &mut sink).unwrap();
        let n = sink.0.first().map_or(0, |g| g.values.len());
        let cut = p.ends_with("truncated.mcap");
        assert_eq!(end.damage.is_some(), cut, "{}", p.display());
        assert!(n > 0, "{}", p.display());
    }
}

#[test]
fn every_conformance_file_opens_or_is_refused_cleanly() {
    let Some(paths) = files::conformance_files() else {
        return;
    };
    let (mut opened, mut refused, mut with_signals) = (0, 0, 0);
    for p in &paths {
        let bytes = std::fs::read(p).unwrap();
        let name = p.display().to_string();
        let r = std::panic::catch_unwind(|| match open_signals(&bytes, &name) {
            Ok(f) => {
                let all: Vec<usize> = (0..f.signals().len()).collect();
                let r = f.read(&all, &mut Collect::default());
                (true, !all.is_empty(), r.is_ok())
            }
            Err(e) => {
                assert!(e.to_string().starts_with(&name), "{e}");
                (false, false, true)
            }
        });
        let (ok, sig, read_ok) = r.unwrap_or_else(|_| panic!("{name}: panicked"));
        if ok && name.contains("Message") {
            // Their encodings (`a`, `c`) are not ones bogieval reads: said, not ignored.
            let f = open_signals(&bytes, &name).unwrap();
            assert!(
                f.properties()
                    .iter()
                    .any(|(k, v)| k.starts_with("topic ") && v.starts_with("not read")),
                "{name}: {:?}",
                f.properties()
            );
        }
        assert!(read_ok, "{name}: read failed");
        if ok {
            opened += 1;
        } else {
            refused += 1;
        }
        if sig {
            with_signals += 1;
        }
    }
    println!(
        "{} files: {opened} opened ({with_signals} with signals), {refused} refused",
        paths.len()
    );
    assert_eq!(opened + refused, paths.len());
}

#[test]
fn blocks_whose_rate_cannot_be_told_are_skipped_with_one_warning_each() {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new().create(&mut out).unwrap();
    let meta = std::collections::BTreeMap::new();
    let same = w.add_channel(0, "/same_time", "json", &meta).unwrap();
    let zero = w.add_channel(0, "/zero_rate", "json", &meta).unwrap();
    for k in 0..40u32 {
        let at = |channel_id, log_time| mcap::records::MessageHeader {
            channel_id,
            sequence: k,
            log_time,
            publish_time: log_time,
        };
        w.write_to_known_channel(&at(same, 5), br#"{"values": [1.0, 2.0]}"#)
            .unwrap();
        let t = 5 + k as u64 * 1000;
        w.write_to_known_channel(&at(zero, t), br#"{"rate_hz": 0, "values": [1.0]}"#)
            .unwrap();
    }
    w.finish().unwrap();
    drop(w);
    let bytes = out.into_inner();
    let f = open_signals(&bytes, "x.mcap").unwrap();
    let wanted = [
        find(&f, "/same_time", "values"),
        find(&f, "/zero_rate", "values"),
    ];
    let mut sink = Collect::default();
    let end = f.read(&wanted, &mut sink).unwrap();
    assert!(sink.0.iter().all(|g| g.values.is_empty()));
    for topic in ["/same_time", "/zero_rate"] {
        let w: Vec<&String> = end.warnings.iter().filter(|m| m.contains(topic)).collect();
        assert_eq!(w.len(), 1, "{:?}", end.warnings);
        assert!(w[0].contains("40 block(s) skipped"), "{}", w[0]);
    }
}
