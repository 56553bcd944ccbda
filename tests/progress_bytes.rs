//! Reading is counted in bytes: one long recording moves the progress as it is read, not 0/1
//! until it is done. A 6 min recording of noise (about 13 MB of zstd MCAP, more than one of
//! the readers' 8 MB reporting steps) and the small MCAP test file are read as a campaign
//! with a [`Progress`] that keeps what it is told.

use bogieval::campaign::{CampaignOptions, read_files};
use bogieval::channel::PerChannel;
use bogieval::config::Config;
use bogieval::ingest::ReadOptions;
use bogieval::ingest::mcap::{McapWriteOptions, write};
use bogieval::model::TrackMemo;
use bogieval::progress::Progress;
use bogieval::recording::{Recording, SpeedSample};
use std::path::PathBuf;
use std::sync::Mutex;

/// Keeps the byte stages and the advances it is told.
#[derive(Default)]
struct Log {
    stages: Mutex<Vec<(String, u64)>>,
    advances: Mutex<Vec<u64>>,
}

impl Progress for Log {
    fn stage(&self, _: &str, _: u64) {}
    fn step(&self) {}
    fn finish(&self) {}
    fn stage_bytes(&self, name: &str, total_bytes: u64) {
        self.stages
            .lock()
            .unwrap()
            .push((name.to_string(), total_bytes));
    }
    fn advance(&self, bytes: u64) {
        self.advances.lock().unwrap().push(bytes);
    }
}

/// 6 min at 2048 Hz of noise that zstd cannot squeeze much, at 100 km/h.
fn long_noise_recording(path: &std::path::Path) {
    let n = 6 * 60 * 2048;
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let rec = Recording {
        source: path.display().to_string(),
        sample_rate_hz: 2048.0,
        accel: PerChannel::from_fn(|_| (0..n).map(|_| next() as f32).collect()),
        speed: (0..=360)
            .map(|i| SpeedSample {
                t_s: i as f64,
                speed_kmh: 100.0,
            })
            .collect(),
        ..Recording::default()
    };
    let f = std::fs::File::create(path).unwrap();
    write(
        &rec,
        std::io::BufWriter::new(f),
        &McapWriteOptions::default(),
    )
    .unwrap();
}

#[test]
fn a_long_file_moves_the_progress_as_it_is_read() {
    let tmp = tempfile::tempdir().unwrap();
    let long = tmp.path().join("long.mcap");
    long_noise_recording(&long);
    let small = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats/source.mcap");
    let lens = [&long, &small].map(|p| std::fs::metadata(p).unwrap().len());
    assert!(lens[0] > 9 << 20, "the long file is only {} bytes", lens[0]);
    let log = Log::default();
    let opts = CampaignOptions {
        inputs: vec![long.clone(), small.clone()],
        read: ReadOptions::default(),
        command_line: vec![],
        timestamp_utc: String::new(),
    };
    let (measured, failures) =
        read_files(&Config::default(), &opts, &log, &TrackMemo::new()).unwrap();
    assert!(failures.is_empty(), "{failures:?}");
    assert_eq!(measured.len(), 2);
    assert!(!measured[0].measurement.sequences.is_empty());
    let stages = log.stages.lock().unwrap().clone();
    assert_eq!(
        stages,
        [("reading recordings".to_string(), lens[0] + lens[1])]
    );
    let advances = log.advances.lock().unwrap().clone();
    // Every byte counted once, and the long file in more than one step (the small one, 0.7 MB,
    // in one: it is done before the first report).
    assert_eq!(advances.iter().sum::<u64>(), lens[0] + lens[1]);
    assert!(advances.len() >= 3, "advances {advances:?}");
    assert!(
        advances.iter().all(|&a| a > 0 && a < lens[0]),
        "advances {advances:?}"
    );
}

/// `measure_path_with` reports offsets inside the file, the first before its end.
#[test]
fn a_streamed_read_reports_offsets_inside_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let long = tmp.path().join("long.mcap");
    long_noise_recording(&long);
    let len = std::fs::metadata(&long).unwrap().len();
    let seen = Mutex::new(Vec::new());
    let r = bogieval::pipeline::measure_path_with(
        &long,
        &Config::default(),
        &ReadOptions::default(),
        &|at| seen.lock().unwrap().push(at),
    );
    assert!(r.is_some(), "streamed");
    let seen = seen.into_inner().unwrap();
    assert!(!seen.is_empty());
    assert!(seen.iter().all(|&a| a <= len), "{seen:?} of {len}");
    assert!(seen[0] < len, "{seen:?} of {len}");
}
