//! The CSV recording reader on arbitrary bytes (as the file's content).
#![no_main]

use bogieval::config::ChannelsConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let cfg = ChannelsConfig::default();
    if let Ok(rec) = bogieval::ingest::csv::read(data, "fuzz.csv", &cfg) {
        // What the reader returns must be self-consistent: four channels of one length.
        let n = rec.accel.axle1.len();
        assert_eq!(rec.accel.axle2.len(), n);
        assert_eq!(rec.accel.frame1.len(), n);
        assert_eq!(rec.accel.frame2.len(), n);
        assert!(rec.sample_rate_hz.is_finite() && rec.sample_rate_hz > 0.0);
        assert!(rec.speed.iter().all(|s| s.speed_kmh.is_finite() && s.t_s.is_finite()));
    }
});
