//! The streamed deterministic route (`deterministic::streamed::run_file`, what `validate
//! --track-geometry` runs) against the whole-recording one (`deterministic::run` on the file
//! read whole) on a fixture with its exact track: the same result, every number within float
//! tolerance (correlations, RMS deviations, offsets, transmissibility, verdict; the report
//! section and JUnit are made from it), for a chainage increasing and decreasing along the run,
//! and for a refused alignment; while holding a few sequences' samples, not the recording.

use bogieval::Config;
use bogieval::deterministic::streamed::{Streamed, run_file};
use bogieval::deterministic::{
    self, ChainageDirection, DeterministicOptions, DeterministicOutcome, DeterministicResult,
};
use bogieval::ingest::geometry::{TrackGeometry, read_geometry_file_with};
use bogieval::ingest::{ReadOptions, read_recording};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

/// A 6 min fixture (117, a ramp, 137 km/h; noise, out-of-band content, GPS noise) and its
/// track, made once.
fn fixture() -> &'static (tempfile::TempDir, PathBuf, TrackGeometry) {
    static F: OnceLock<(tempfile::TempDir, PathBuf, TrackGeometry)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("s.mcap");
        let track = dir.path().join("s.track.csv");
        let out = Command::new(BIN)
            .args(["fixture", "--out", rec.to_str().unwrap()])
            .args(["--track-out", track.to_str().unwrap()])
            .args(["--profile", "0-170:117,170-180:117>137,180-360:137"])
            .args(["--seed", "5", "--noise", "0.05", "--out-of-band"])
            .args(["--gps-noise-kmh", "0.1"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let geo = read_geometry_file_with(&track, None).unwrap();
        (dir, rec, geo)
    })
}

/// Both routes on `rec`.
fn both(
    rec: &Path,
    geo: &TrackGeometry,
    opts: &DeterministicOptions,
) -> (DeterministicResult, Streamed) {
    let cfg = Config::default();
    let read = ReadOptions::default();
    let whole = read_recording(rec, &cfg, &read).unwrap();
    let w = deterministic::run(&cfg, &whole, geo, opts).unwrap();
    let s = run_file(&cfg, rec, &read, geo, opts)
        .expect("an MCAP fixture streams")
        .unwrap();
    (w, s)
}

/// Every leaf of `a` and `b` equal, numbers within `tol` relative (to at least 1); the
/// largest relative difference found.
fn same(a: &Value, b: &Value, path: &str, tol: f64, worst: &mut f64) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let (kx, ky): (Vec<_>, Vec<_>) = (x.keys().collect(), y.keys().collect());
            assert_eq!(kx, ky, "keys at {path}");
            for (k, v) in x {
                same(v, &y[k], &format!("{path}.{k}"), tol, worst);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "length at {path}");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                same(u, v, &format!("{path}[{i}]"), tol, worst);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let d = (x - y).abs() / x.abs().max(y.abs()).max(1.0);
            assert!(d <= tol, "{path}: {x} vs {y}");
            *worst = worst.max(d);
        }
        _ => assert_eq!(a, b, "at {path}"),
    }
}

fn assert_same(w: &DeterministicResult, s: &DeterministicResult) -> f64 {
    let mut worst = 0.0;
    same(
        &serde_json::to_value(w).unwrap(),
        &serde_json::to_value(s).unwrap(),
        "",
        1e-9,
        &mut worst,
    );
    worst
}

/// Samples per channel of the fixture.
fn recording_len(rec: &Path) -> usize {
    read_recording(rec, &Config::default(), &ReadOptions::default())
        .unwrap()
        .len()
}

#[test]
fn streamed_equals_whole_with_the_chainage_increasing() {
    let (_d, rec, geo) = fixture();
    let opts = DeterministicOptions {
        chainage_start_m: 20.0,
        ..DeterministicOptions::default()
    };
    let (w, s) = both(rec, geo, &opts);
    assert!(w.alignment.credible, "{:?}", w.alignment.reason);
    assert_eq!(w.outcome(), DeterministicOutcome::Pass);
    assert!(w.sequences.len() >= 14, "{} compared", w.sequences.len());
    assert_eq!(w.overlays.len(), 2);
    assert_eq!(w.transmissibility.len(), 4);
    let worst = assert_same(&w, &s.result);
    eprintln!(
        "increasing: {} sequences, worst relative difference {worst:e}, peak held {} of {} \
         samples",
        w.sequences.len(),
        s.peak_held_samples,
        recording_len(rec)
    );
    // A bounded stretch (the readers' batches, sequences waiting for the segmenter to settle
    // and their margins), not the 360 s recording: the statistical streamer's bound,
    // tests/stream_equivalence.rs.
    let bound = (150.0 * 2048.0) as usize;
    assert!(
        s.peak_held_samples <= bound,
        "held {} samples per channel, bound {bound}",
        s.peak_held_samples
    );
}

#[test]
fn streamed_equals_whole_with_the_chainage_decreasing() {
    let (d, rec, geo) = fixture();
    // The same track on a reversed axis: c' = 50000 - c, and the run towards lower chainage.
    let rows: String = geo
        .chainage_m
        .iter()
        .zip(&geo.level_m)
        .rev()
        .map(|(c, l)| format!("{},{}\n", 50000.0 - c, l * 1e3))
        .collect();
    let path = d.path().join("reversed.csv");
    std::fs::write(&path, format!("chainage_m,level_mm\n{rows}")).unwrap();
    let rev = read_geometry_file_with(&path, None).unwrap();
    let opts = DeterministicOptions {
        chainage_start_m: 49980.0,
        direction: ChainageDirection::Decreasing,
        ..DeterministicOptions::default()
    };
    let (w, s) = both(rec, &rev, &opts);
    assert!(w.alignment.credible, "{:?}", w.alignment.reason);
    assert_eq!(w.outcome(), DeterministicOutcome::Pass);
    assert!(w.sequences.len() >= 14, "{} compared", w.sequences.len());
    assert!(w.sequences[0].chainage_start_m > w.sequences[0].chainage_end_m);
    let worst = assert_same(&w, &s.result);
    eprintln!("decreasing: worst relative difference {worst:e}");
}

#[test]
fn streamed_equals_whole_when_refused() {
    let (_d, rec, geo) = fixture();
    // Far off the line: no sequence lies on the geometry; the transmissibility is still measured.
    let opts = DeterministicOptions {
        chainage_start_m: 200_000.0,
        ..DeterministicOptions::default()
    };
    let (w, s) = both(rec, geo, &opts);
    assert_eq!(w.outcome(), DeterministicOutcome::Refused);
    assert!(
        w.alignment
            .reason
            .as_deref()
            .is_some_and(|r| r.contains("no sequence lies on the geometry")),
        "{:?}",
        w.alignment.reason
    );
    assert_eq!(w.transmissibility.len(), 4);
    assert_same(&w, &s.result);
}
