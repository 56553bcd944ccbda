//! Properties the hardening work adds to the ones that already exist elsewhere (do not
//! duplicate them here):
//! - segmentation windows are 20 s, inside the data and never overlap: `tests/segment_props.rs`
//!   (`sequences_are_sound_and_nothing_is_dropped_silently`);
//! - RMS of a scaled signal scales, the band-pass is linear: `tests/signal_filter.rs`
//!   (`rms_scales_with_the_signal`, `the_filter_is_linear`);
//! - CSV round trip of the four channels: `tests/ingest_proptest.rs` (`csv_round_trip`);
//! - simulated RMS linear in eta_adm (frequency domain): `tests/model_simulate.rs`
//!   (`rms_is_linear_in_eta_adm`).
//!
//! Added here: the CSV round trip with what the older one leaves out (the sparse speed
//! column, rows missing in a gap, a NaN in one channel), and the MCAP round trip over every
//! layout the writer offers, damaged by a cut at an arbitrary byte: what is read back is
//! always a prefix of what was written; and one flipped byte anywhere in a chunked MCAP file
//! never yields a wrong sample (lost samples are NaN and said).

use bogieval::channel::{CHANNELS, PerChannel};
use bogieval::config::Config;
use bogieval::ingest::csv::{self as icsv, CsvWriteOptions};
use bogieval::ingest::mcap::{self as imcap, McapCompression, McapWriteOptions};
use bogieval::recording::{Recording, SpeedSample};
use proptest::prelude::*;
use std::io::Cursor;

fn finite_f32() -> impl Strategy<Value = f32> {
    any::<f32>().prop_filter("finite", |v| v.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// Samples, gap, one-channel NaN and speed samples all come back from a CSV.
    #[test]
    fn csv_round_trip_with_speed_and_gaps(
        rate in prop::sample::select(vec![100.0, 512.0, 2048.0, 333.3]),
        values in prop::collection::vec([finite_f32(), finite_f32(), finite_f32(), finite_f32()], 30..300),
        gap in (0.1f64..0.8, 1usize..8),
        lone_nan in (0usize..1000, 0usize..4),
        speed in prop::collection::vec((0usize..1000, 0.0f64..400.0), 0..12),
        style in 0usize..3,
    ) {
        let n = values.len();
        let g0 = ((gap.0 * n as f64) as usize).clamp(3, n - 3);
        let g1 = (g0 + gap.1).min(n - 2);
        let mut accel: PerChannel<Vec<f32>> =
            PerChannel::from_fn(|c| values.iter().map(|v| v[c.index()]).collect());
        for c in CHANNELS {
            accel.get_mut(c)[g0..g1].fill(f32::NAN);
        }
        let nan_at = lone_nan.0 % n;
        accel.get_mut(CHANNELS[lone_nan.1])[nan_at] = f32::NAN;
        let mut rows: Vec<usize> = speed.iter().map(|s| s.0 % n).filter(|i| !(g0..g1).contains(i)).collect();
        rows.sort_unstable();
        rows.dedup();
        let speeds: Vec<SpeedSample> = rows
            .iter()
            .zip(&speed)
            .map(|(&i, s)| SpeedSample { t_s: i as f64 / rate, speed_kmh: s.1 })
            .collect();
        let rec = Recording {
            source: "p".into(),
            sample_rate_hz: rate,
            accel,
            speed: speeds.clone(),
            ..Default::default()
        };
        let (delimiter, decimal_comma) = [(b',', false), (b';', true), (b'\t', false)][style];
        let mut out = Vec::new();
        icsv::write(&rec, &mut out, &CsvWriteOptions { delimiter, decimal_comma, ..Default::default() }).unwrap();
        let back = icsv::read(&out[..], "p.csv", &Config::default()).unwrap();
        prop_assert_eq!(back.len(), n);
        prop_assert!((back.sample_rate_hz - rate).abs() <= 1e-6 * rate);
        for c in CHANNELS {
            for (i, (a, b)) in rec.accel.get(c).iter().zip(back.accel.get(c)).enumerate() {
                prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{} sample {}: {} vs {}", c, i, a, b);
            }
        }
        // The gap is listed, not silently bridged.
        let (t0, t1) = (g0 as f64 / rate, g1 as f64 / rate);
        prop_assert!(
            back.flags.iter().any(|f| f.t_start_s <= t0 + 1e-9 && f.t_end_s >= t1 - 1e-9),
            "gap {}..{} s not flagged: {:?}", t0, t1, back.flags
        );
        prop_assert_eq!(back.speed.len(), speeds.len());
        for (a, b) in speeds.iter().zip(&back.speed) {
            prop_assert!((a.t_s - b.t_s).abs() <= 1e-9 * (1.0 + a.t_s));
            prop_assert_eq!(a.speed_kmh.to_bits(), b.speed_kmh.to_bits());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// An MCAP file cut at any byte reads back as a prefix of the recording (or as a clear
    /// error when too little is left), in every layout; with strict reading a cut file is an
    /// error unless the cut is past the last message.
    #[test]
    fn mcap_cut_anywhere_reads_a_prefix(
        layout in 0usize..5,
        n in 200usize..2000,
        block in prop::sample::select(vec![16usize, 64, 300]),
        keep in 0.0f64..1.0,
        seed in any::<u32>(),
    ) {
        let rate = 512.0;
        let rec = Recording {
            source: "p".into(),
            sample_rate_hz: rate,
            t0_abs_ns: 1_000_000_000_000,
            accel: PerChannel::from_fn(|c| {
                (0..n).map(|i| ((i as u32).wrapping_mul(2654435761) ^ seed ^ c.index() as u32) as f32 * 1e-9).collect()
            }),
            speed: (0..n / 512 + 1).map(|k| SpeedSample { t_s: k as f64, speed_kmh: 80.0 + k as f64 }).collect(),
            ..Default::default()
        };
        let (compression, chunked, with_summary) = [
            (McapCompression::Zstd, true, true),
            (McapCompression::Lz4, true, true),
            (McapCompression::None, true, true),
            (McapCompression::None, false, true),
            (McapCompression::Zstd, true, false),
        ][layout];
        let opts = McapWriteOptions {
            compression,
            chunked,
            with_summary,
            with_indexes: with_summary,
            chunk_size: 4096,
            block_len_samples: block,
            ..McapWriteOptions::default()
        };
        let mut out = Cursor::new(Vec::new());
        imcap::write(&rec, &mut out, &opts).unwrap();
        let bytes = out.into_inner();
        let cut = (keep * bytes.len() as f64) as usize;
        let cfg = Config::default().channels;
        if let Ok(back) = imcap::read(&bytes[..cut], "p.mcap", &cfg, false) {
            prop_assert!(back.len() <= n);
            prop_assert!((back.sample_rate_hz - rate).abs() < 1e-9);
            for c in CHANNELS {
                prop_assert_eq!(back.accel.get(c).len(), back.len());
                for (a, b) in rec.accel.get(c).iter().zip(back.accel.get(c)) {
                    prop_assert_eq!(a.to_bits(), b.to_bits());
                }
            }
            for (a, b) in rec.speed.iter().zip(&back.speed) {
                prop_assert_eq!(a, b);
            }
            // Data was lost: the recording says so.
            if back.len() < n {
                prop_assert!(back.damage.is_some(), "{} of {} samples and no damage noted", back.len(), n);
            }
        }
        let strict = imcap::read(&bytes[..cut], "p.mcap", &cfg, true);
        if let Ok(back) = strict {
            prop_assert_eq!(back.len(), n, "strict reading returned a cut recording");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// One flipped byte anywhere in a chunked MCAP file (every message under a chunk CRC)
    /// never yields a wrong sample: the read is an error, or every finite sample equals the
    /// one written at the same absolute time, and samples lost to a skipped chunk are NaN and
    /// said in a warning.
    #[test]
    fn mcap_flipped_byte_never_gives_wrong_samples(
        layout in 0usize..3,
        at in 0.0f64..1.0,
        mask in 1u8..=255,
    ) {
        let rate = 512.0;
        let n = 4096;
        let rec = Recording {
            source: "p".into(),
            sample_rate_hz: rate,
            t0_abs_ns: 1_000_000_000_000,
            accel: PerChannel::from_fn(|c| {
                (0..n).map(|i| (i % 251) as f32 * 0.01 + c.index() as f32).collect()
            }),
            speed: (0..8).map(|k| SpeedSample { t_s: k as f64, speed_kmh: 80.0 }).collect(),
            ..Default::default()
        };
        let compression = [McapCompression::Zstd, McapCompression::Lz4, McapCompression::None][layout];
        let opts = McapWriteOptions {
            compression,
            chunk_size: 4096,
            block_len_samples: 64,
            ..McapWriteOptions::default()
        };
        let mut out = Cursor::new(Vec::new());
        imcap::write(&rec, &mut out, &opts).unwrap();
        let mut bytes = out.into_inner();
        let k = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
        bytes[k] ^= mask;
        let cfg = Config::default().channels;
        if let Ok(back) = imcap::read(&bytes, "p.mcap", &cfg, false) {
            prop_assert!((back.sample_rate_hz - rate).abs() < 1e-9);
            let shift_ns = back.t0_abs_ns as i128 - rec.t0_abs_ns as i128;
            let shift = (shift_ns as f64 * rate / 1e9).round() as i64;
            prop_assert!((shift as f64 * 1e9 / rate - shift_ns as f64).abs() < 1.0, "t0 off the grid");
            let mut lost = 0;
            for c in CHANNELS {
                for (j, b) in back.accel.get(c).iter().enumerate() {
                    let i = j as i64 + shift;
                    prop_assert!(i >= 0 && (i as usize) < n, "sample at index {} outside the original", i);
                    if b.is_nan() {
                        lost += 1;
                    } else {
                        prop_assert_eq!(b.to_bits(), rec.accel.get(c)[i as usize].to_bits(), "{} sample {}", c, i);
                    }
                }
            }
            if lost > 0 || back.len() < n {
                prop_assert!(
                    back.damage.is_some() || !back.warnings.is_empty(),
                    "{} samples lost without a word", lost
                );
            }
        }
    }
}
