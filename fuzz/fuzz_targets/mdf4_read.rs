//! MDF4 reader fuzzing, two ways chosen by the first input byte: even, the rest of the input
//! is the file; odd, the input drives xor edits and a cut of a committed test file (written by
//! asammdf), so the mutations land in well-formed blocks. Every file that opens is read in
//! full into a sink that checks each piece.
#![no_main]

#[path = "common/daq.rs"]
mod daq;

use bogieval::ingest::mdf4::Mdf4File;
use libfuzzer_sys::fuzz_target;

const SEEDS: [&[u8]; 2] = [
    include_bytes!("../../tests/data/formats/mdf_extra.mf4"),
    include_bytes!("../../tests/data/formats/mdf_dz_small.mf4"),
];

fuzz_target!(|data: &[u8]| {
    let Some(bytes) = daq::bytes_for(data, &SEEDS) else {
        return;
    };
    if let Ok(file) = Mdf4File::open(&bytes, "fuzz") {
        daq::read_all(&file);
    }
});
