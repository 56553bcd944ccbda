//! Structured MCAP fuzzing: start from a valid small recording written by
//! `ingest::mcap::write` in one of five layouts (zstd, lz4, uncompressed chunks, unchunked,
//! no summary), then let the input drive byte edits (xor at an offset, a cut) so the mutations
//! land in otherwise well-formed records, chunk bodies and JSON payloads.
#![no_main]

use bogieval::channel::PerChannel;
use bogieval::config::ChannelsConfig;
use bogieval::ingest::mcap::{McapCompression, McapWriteOptions, write};
use bogieval::recording::{Recording, SpeedSample};
use libfuzzer_sys::fuzz_target;

#[path = "common/edits.rs"]
mod edits;
use std::sync::OnceLock;

fn base_files() -> &'static [Vec<u8>] {
    static FILES: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    FILES.get_or_init(|| {
        let rate = 256.0;
        let n = 1024;
        let rec = Recording {
            source: "base".into(),
            sample_rate_hz: rate,
            t0_abs_ns: 1_700_000_000_000_000_000,
            accel: PerChannel::from_fn(|c| {
                (0..n)
                    .map(|i| ((i as f32) * 0.05 + c.index() as f32).sin())
                    .collect()
            }),
            speed: (0..5)
                .map(|k| SpeedSample {
                    t_s: k as f64,
                    speed_kmh: 100.0,
                })
                .collect(),
            ..Recording::default()
        };
        let layouts = [
            (McapCompression::Zstd, true, true),
            (McapCompression::Lz4, true, true),
            (McapCompression::None, true, true),
            (McapCompression::None, false, true),
            (McapCompression::Zstd, true, false),
        ];
        layouts
            .iter()
            .map(|&(compression, chunked, with_summary)| {
                let opts = McapWriteOptions {
                    compression,
                    chunked,
                    with_summary,
                    with_indexes: with_summary,
                    chunk_size: 4096,
                    block_len_samples: 64,
                    ..McapWriteOptions::default()
                };
                let mut out = std::io::Cursor::new(Vec::new());
                write(&rec, &mut out, &opts).expect("base file writes");
                out.into_inner()
            })
            .collect()
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, edits)) = data.split_first() else {
        return;
    };
    let files = base_files();
    let mut bytes = files[pick as usize % files.len()].clone();
    edits::apply(&mut bytes, edits);
    let cfg = ChannelsConfig::default();
    let _ = bogieval::ingest::mcap::read(&bytes, "fuzz.mcap", &cfg, false);
    let _ = bogieval::ingest::mcap::read(&bytes, "fuzz.mcap", &cfg, true);
});
