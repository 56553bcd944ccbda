//! A damaged first chunk (where a writer puts the channel records) no longer loses the whole
//! file when the file has a summary section: the channels are taken from the summary, the
//! damaged chunk is skipped and flagged, and the rest is read. Without a summary, the file is
//! refused as before, with the same message.

use bogieval::Config;
use bogieval::ingest::{ReadOptions, read_recording};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of `src` with one bit flipped at byte `at`.
fn flipped(src: &Path, at: usize, name: &str) -> (tempfile::TempDir, PathBuf) {
    let mut bytes = std::fs::read(src).unwrap();
    bytes[at] ^= 0x10;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, &bytes).unwrap();
    (dir, path)
}

#[test]
fn channels_come_from_the_summary_when_the_first_chunk_is_damaged() {
    let src = root().join("recordings/demo/demo-run1.mcap");
    let cfg = Config::default();
    let whole = read_recording(&src, &cfg, &ReadOptions::default()).unwrap();
    let (_dir, path) = flipped(&src, 2000, "first-chunk.mcap");
    let rec = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
    let all = rec.warnings.join("\n");
    assert!(
        all.contains("taken from the file's summary section"),
        "{all}"
    );
    assert!(
        all.contains("is damaged") && all.contains("was skipped"),
        "{all}"
    );
    // The damaged chunk was the first: the recording starts after it (channels whose first
    // block came later start with NaN, flagged), and its end is the clean file's, sample for
    // sample.
    let lost = whole.len() - rec.len();
    assert!(
        lost > 0 && lost < whole.len() / 4,
        "lost {lost} of {}",
        whole.len()
    );
    let tail = (60.0 * rec.sample_rate_hz) as usize;
    for c in bogieval::CHANNELS {
        let (a, b) = (rec.accel.get(c), whole.accel.get(c));
        let same = a[a.len() - tail..]
            .iter()
            .zip(&b[b.len() - tail..])
            .all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{c}: the last 60 s differ from the clean file");
    }
    let m = bogieval::pipeline::measure(&rec, &cfg).unwrap();
    assert!(m.sequences.len() >= 4, "{} sequences", m.sequences.len());
    // The strict reading still refuses the damaged file.
    let strict = ReadOptions {
        strict: true,
        gps: None,
    };
    assert!(read_recording(&path, &cfg, &strict).is_err());
}

#[test]
fn without_a_summary_the_damaged_file_is_refused_as_before() {
    let src = root().join("tests/data/mcap/chunked_zstd_nosummary.mcap");
    let (_dir, path) = flipped(&src, 600, "nosummary.mcap");
    let e = read_recording(&path, &Config::default(), &ReadOptions::default())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("no channel record defined") || e.contains("no acceleration channels"),
        "{e}"
    );
}
