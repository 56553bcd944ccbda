//! The whole signal-file reader on damaged copies of the committed test files (ROS 2 blocks
//! and Imu, protobuf, JSON): the input picks a file and drives byte edits (xor at an offset,
//! a cut); `open_signals` and a read of every signal must end with a value or an error.
#![no_main]

use bogieval::ingest::IngestError;
use bogieval::ingest::mcap::open_signals;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};
use libfuzzer_sys::fuzz_target;

#[path = "common/edits.rs"]
mod edits;
use std::sync::OnceLock;

fn base_files() -> &'static [Vec<u8>] {
    static FILES: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    FILES.get_or_init(|| {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/formats/");
        [
            "ros2_imu.mcap",
            "ros2_blocks.mcap",
            "protobuf.mcap",
            "json_other.mcap",
        ]
        .iter()
        .map(|n| {
            let b = std::fs::read(format!("{dir}{n}")).expect("test file");
            // The first 96 KiB keeps each run fast; it holds several chunks.
            b[..b.len().min(96 << 10)].to_vec()
        })
        .collect()
    })
}

struct Check;

impl PieceSink for Check {
    fn piece(&mut self, _: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        match piece {
            Piece::Block { rate_hz, .. } => {
                assert!(rate_hz.is_finite() && rate_hz > 0.0, "{rate_hz}")
            }
            Piece::Stamped { t_ns, values } => assert_eq!(t_ns.len(), values.len()),
        }
        Ok(())
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, edits)) = data.split_first() else {
        return;
    };
    let files = base_files();
    let mut bytes = files[pick as usize % files.len()].clone();
    edits::apply(&mut bytes, edits);
    if let Ok(f) = open_signals(&bytes, "fuzz.mcap") {
        let all: Vec<usize> = (0..f.signals().len()).collect();
        let _ = f.read(&all, &mut Check);
    }
});
