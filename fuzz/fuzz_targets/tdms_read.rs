//! TDMS reader fuzzing, two ways chosen by the first input byte: even, the rest of the input
//! is the file; odd, the input drives xor edits and a cut of a committed test file (written by
//! the generator's byte writer, checked with npTDMS's reader), so the mutations land in
//! well-formed segments. Every file that opens is read in full into a sink that checks each
//! piece.
#![no_main]

#[path = "common/daq.rs"]
mod daq;

use bogieval::ingest::tdms::TdmsFile;
use libfuzzer_sys::fuzz_target;

const SEEDS: [&[u8]; 2] = [
    include_bytes!("../../tests/data/formats/hand_bigendian.tdms"),
    include_bytes!("../../tests/data/formats/hand_incremental.tdms"),
];

fuzz_target!(|data: &[u8]| {
    let Some(bytes) = daq::bytes_for(data, &SEEDS) else {
        return;
    };
    if let Ok(file) = TdmsFile::open(&bytes, "fuzz") {
        daq::read_all(&file);
    }
});
