//! The MCAP layout decoder on arbitrary bytes: it must return a recording or an error, never
//! panic or hang. Both the lenient (read up to the damage) and the strict mode are run.
#![no_main]

use bogieval::config::ChannelsConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let cfg = ChannelsConfig::default();
    let _ = bogieval::ingest::mcap::read(data, "fuzz.mcap", &cfg, false);
    let _ = bogieval::ingest::mcap::read(data, "fuzz.mcap", &cfg, true);
});
