//! The NMEA 0183 parser on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(log) = bogieval::ingest::nmea::parse(data, "fuzz.nmea") {
        for f in &log.samples {
            assert!(f.speed_kmh.is_finite(), "non-finite speed {f:?}");
        }
    }
});
