//! The streaming route (read, segment and measure in one pass, samples dropped as they are
//! used) against the whole-file route (read everything, then measure): the same measurement,
//! bit for bit, on every MCAP file in the repository (fixtures, demo runs, the files written by
//! the Python `mcap` package), on copies with a byte flipped anywhere, and on the MCAP
//! conformance suite (where nothing streams: no acceleration topics). The memory bound is
//! checked too: the streamer never holds more than a bounded stretch of samples.

use bogieval::Config;
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::{self, Measurement};
use bogieval::recording::Damage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

#[path = "support/files.rs"]
mod files;
use files::mcap_files;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The whole-file route: read, then measure (as before streaming existed).
fn whole(path: &Path, cfg: &Config, opts: &ReadOptions) -> Option<(Measurement, Option<Damage>)> {
    let rec = read_recording(path, cfg, opts).ok()?;
    let m = pipeline::measure(&rec, cfg).ok()?;
    Some((m, rec.damage.clone()))
}

/// Compare the two routes on `path`; returns whether it streamed and the samples held.
fn check(path: &Path, cfg: &Config, opts: &ReadOptions) -> (bool, usize) {
    let Some((m, damage, peak)) = pipeline::measure_path(path, cfg, opts) else {
        return (false, 0);
    };
    let (wm, wd) = whole(path, cfg, opts)
        .unwrap_or_else(|| panic!("{} streams but does not read whole", path.display()));
    assert_eq!(damage, wd, "{}: damage", path.display());
    assert_eq!(m.warnings, wm.warnings, "{}: warnings", path.display());
    assert_eq!(m.rejected, wm.rejected, "{}: rejected", path.display());
    assert_eq!(m.sequences, wm.sequences, "{}: sequences", path.display());
    assert_eq!(m, wm, "{}", path.display());
    (true, peak)
}

#[test]
fn every_repository_recording_streams_to_the_whole_file_result() {
    let cfg = Config::default();
    let opts = ReadOptions::default();
    let mut files = mcap_files(&root().join("fixtures"));
    files.extend(mcap_files(&root().join("recordings")));
    files.extend(mcap_files(&root().join("tests/data/mcap")));
    assert!(files.len() >= 15, "found only {} MCAP files", files.len());
    let mut streamed = Vec::new();
    for f in &files {
        let (s, peak) = check(f, &cfg, &opts);
        if s {
            streamed.push((f.clone(), peak));
        }
    }
    // Every one streams, the one-sample layout too (its rate snaps to a whole number of Hz
    // within the first batch, so nothing is revised afterwards).
    for f in &files {
        assert!(
            streamed.iter().any(|(p, _)| p == f),
            "{} was not streamed",
            f.display()
        );
    }
    // The 400 s clean fixture: the streamer held a bounded stretch, not the recording.
    let (_, peak) = streamed
        .iter()
        .find(|(p, _)| p.ends_with("fixtures/clean-qn2.mcap"))
        .expect("clean-qn2 streamed");
    let fs = 2048.0;
    let bound = (150.0 * fs) as usize;
    assert!(
        *peak <= bound,
        "held {peak} samples per channel ({:.0} s), bound {bound}",
        *peak as f64 / fs
    );
}

#[test]
fn a_strict_read_of_a_damaged_file_is_left_to_the_whole_read() {
    let cfg = Config::default();
    let strict = ReadOptions {
        strict: true,
        gps: None,
    };
    let path = root().join("fixtures/truncated-0.6.mcap");
    assert!(pipeline::measure_path(&path, &cfg, &strict).is_none());
    assert!(read_recording(&path, &cfg, &strict).is_err());
}

#[test]
fn nothing_in_the_conformance_suite_streams_or_panics() {
    let Some(files) = files::conformance_files() else {
        return;
    };
    let cfg = Config::default();
    for f in &files {
        let (s, _) = check(f, &cfg, &ReadOptions::default());
        assert!(!s, "{} streamed", f.display());
    }
}

#[test]
fn a_flipped_bit_gives_the_same_result_both_ways() {
    // 48 copies of a demo run (many chunks), each with one bit flipped somewhere; most still
    // stream (a damaged chunk is skipped, a cut record ends the read), and then the two routes
    // agree. (A flip in the chunk holding the channel records loses the whole file: both
    // routes refuse it.)
    let src = root().join("recordings/demo/demo-run1.mcap");
    let clean = std::fs::read(&src).unwrap();
    let dir = std::env::temp_dir().join(format!("bogieval-stream-eq-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut streamed = 0;
    for k in 0..48 {
        let mut bytes = clean.clone();
        let i = rng.random_range(0..bytes.len());
        bytes[i] ^= 1 << rng.random_range(0..8u32);
        let path = dir.join(format!("flip-{k}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        if check(&path, &Config::default(), &ReadOptions::default()).0 {
            streamed += 1;
        }
        std::fs::remove_file(&path).ok();
    }
    std::fs::remove_dir(&dir).ok();
    eprintln!("{streamed} of 48 damaged copies streamed and agreed");
    assert!(
        streamed >= 24,
        "only {streamed} of 48 damaged copies streamed"
    );
}
