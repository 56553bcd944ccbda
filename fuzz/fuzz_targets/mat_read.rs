//! MAT reader fuzzing, two ways chosen by the first input byte: even, the rest of the input
//! is the file; odd, the input drives xor edits and a cut of a committed test file (one
//! compressed variable written by scipy, one big-endian file written byte by byte), so the
//! mutations land in well-formed elements. Every file that opens is read in full into a sink
//! that checks each piece, once timed by name and once at a `--rate` (so untimed signals are
//! read too).
#![no_main]

#[path = "common/daq.rs"]
mod daq;

use bogieval::ingest::mat::{MatFile, MatOptions};
use libfuzzer_sys::fuzz_target;

const SEEDS: [&[u8]; 2] = [
    include_bytes!("../../tests/data/formats/mat_bigendian.mat"),
    include_bytes!("../../tests/data/formats/mat_mbs.mat"),
];

fuzz_target!(|data: &[u8]| {
    let Some(bytes) = daq::bytes_for(data, &SEEDS) else {
        return;
    };
    for opts in [
        MatOptions::default(),
        MatOptions {
            rate_hz: Some(256.0),
            ..MatOptions::default()
        },
    ] {
        if let Ok(file) = MatFile::open(&bytes, "fuzz", &opts) {
            daq::read_all(&file);
        }
    }
});
