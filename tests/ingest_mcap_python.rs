//! MCAP files written by another implementation: the official Python `mcap` package
//! (`tests/data/mcap/make.py`). Every sample is checked against the formula the script used.

use bogieval::ingest::mcap as imcap;
use bogieval::ingest::{IngestError, ReadOptions, read_recording};
use bogieval::{CHANNELS, Config};
use serde_json::Value;
use std::path::{Path, PathBuf};

const T0_NS: u64 = 1_700_000_000_000_000_000;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mcap")
}

fn expected() -> Vec<Value> {
    let text = std::fs::read_to_string(dir().join("expected.json")).unwrap();
    serde_json::from_str::<Value>(&text)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

/// The script's formulas, computed the same way (single IEEE operations).
fn value(formula: &str, c: usize, i: usize) -> f32 {
    let v = if formula == "grid" {
        ((i * (2 * c + 3) * 37 + 101 * c) % 2001) as f64 - 1000.0
    } else {
        ((i * (c + 1) % 1000003) as f64 - 500001.0) / 1000003.0 * 3.0
    };
    if formula == "grid" {
        (v / 128.0) as f32
    } else {
        v as f32
    }
}

fn check_samples(e: &Value, rec: &bogieval::Recording, upto: usize) {
    let formula = e["formula"].as_str().unwrap();
    let nan_at = e["nan_at"].as_u64().map(|v| v as usize);
    for c in CHANNELS {
        let v = rec.accel.get(c);
        for (i, &x) in v.iter().enumerate().take(upto) {
            if c.index() == 0 && nan_at.is_some_and(|k| i == k || i == k + 1) {
                assert!(x.is_nan(), "{c}[{i}] = {x}, expected NaN");
                continue;
            }
            let want = value(formula, c.index(), i);
            assert_eq!(
                x.to_bits(),
                want.to_bits(),
                "{} {c}[{i}]: {x} vs {want}",
                e["file"]
            );
        }
    }
}

#[test]
fn every_python_variant_reads_exactly() {
    let cfg = Config::default();
    let list = expected();
    assert!(list.len() >= 12);
    for e in list.iter().filter(|e| e.get("truncated_at").is_none()) {
        let name = e["file"].as_str().unwrap();
        let path = dir().join(name);
        let rec = read_recording(
            &path,
            &cfg,
            &ReadOptions {
                strict: true,
                gps: None,
            },
        )
        .unwrap_or_else(|err| panic!("{name}: {err}"));
        let n = e["samples"].as_u64().unwrap() as usize;
        assert_eq!(rec.len(), n, "{name}");
        assert_eq!(rec.sample_rate_hz, 2048.0, "{name}");
        assert_eq!(rec.t0_abs_ns, T0_NS, "{name}");
        assert!(rec.damage.is_none(), "{name}");
        check_samples(e, &rec, n);
        let k = e["speed_samples"].as_u64().unwrap() as usize;
        assert_eq!(rec.speed.len(), k, "{name}");
        for (j, s) in rec.speed.iter().enumerate() {
            assert!(
                (s.t_s - 0.1 * j as f64).abs() < 1e-9,
                "{name} speed {j} t {}",
                s.t_s
            );
            assert!(
                (s.speed_kmh - (80.0 + 0.5 * j as f64)).abs() < 1e-9,
                "{name} speed {j}: {}",
                s.speed_kmh
            );
        }
        if e["nan_at"].is_null() {
            assert!(rec.flags.is_empty(), "{name}: {:?}", rec.flags);
        } else {
            let k = e["nan_at"].as_u64().unwrap() as f64;
            assert_eq!(rec.flags.len(), 1, "{name}: {:?}", rec.flags);
            let f = &rec.flags[0];
            assert!(
                f.reason.contains("non-finite values (NaN/Inf) in `axle1`"),
                "{}",
                f.reason
            );
            assert!(
                (f.t_start_s - k / 2048.0).abs() < 1e-12
                    && (f.t_end_s - (k + 2.0) / 2048.0).abs() < 1e-12,
                "{f:?}"
            );
        }
    }
}

#[test]
fn truncated_file_reads_up_to_the_cut() {
    let cfg = Config::default();
    let e = expected()
        .into_iter()
        .find(|e| e.get("truncated_at").is_some())
        .unwrap();
    let path = dir().join(e["file"].as_str().unwrap());
    let bytes = std::fs::read(&path).unwrap();
    let rec = imcap::read(&bytes, "truncated.mcap", &cfg.channels, false).unwrap();
    let full = e["samples"].as_u64().unwrap() as usize;
    assert!(
        rec.len() > full / 4 && rec.len() < full,
        "{} of {full}",
        rec.len()
    );
    check_samples(&e, &rec, rec.len());
    let d = rec.damage.as_ref().expect("damage recorded");
    assert!(
        d.byte_offset > 0 && d.byte_offset <= bytes.len() as u64,
        "{d:?}"
    );
    assert!((d.last_good_t_s - rec.duration_s()).abs() < 1e-9);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("damaged or cut short at byte") && w.contains("read up to t =")),
        "{:?}",
        rec.warnings
    );
    // Strict: the same file is an error naming the place.
    let err = read_recording(
        &path,
        &cfg,
        &ReadOptions {
            strict: true,
            gps: None,
        },
    )
    .unwrap_err();
    assert!(matches!(err, IngestError::Damaged { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("truncated.mcap")
            && msg.contains("damaged or cut short at byte")
            && msg.contains("last good data at t ="),
        "{msg}"
    );
}
