//! Our writers read back by our readers, in every option combination.

use bogieval::ingest::csv::{self as icsv, CsvWriteOptions};
use bogieval::ingest::mcap::{self as imcap, McapCompression, McapWriteOptions, SpeedUnit};
use bogieval::recording::SpeedSample;
use bogieval::{CHANNELS, Config, PerChannel, Recording};
use std::io::Cursor;

/// A deterministic recording: 4 channels, `n` samples at `rate`, distinct values per channel.
fn synth(n: usize, rate: f64) -> Recording {
    let accel = PerChannel::from_fn(|c| {
        (0..n)
            .map(|i| {
                let t = i as f64 / rate;
                ((c.index() as f64 + 1.0) * (2.0 * std::f64::consts::PI * 7.3 * t).sin()
                    + 0.01 * i as f64 / n as f64) as f32
            })
            .collect()
    });
    let speed = (0..(n as f64 / rate * 2.0) as usize)
        .map(|k| SpeedSample {
            t_s: k as f64 * 0.5,
            speed_kmh: 100.0 + k as f64 * 0.25,
        })
        .collect();
    Recording {
        source: "synth".into(),
        sample_rate_hz: rate,
        t0_abs_ns: 1_700_000_000_000_000_000,
        accel,
        speed,
        ..Default::default()
    }
}

fn assert_same(a: &Recording, b: &Recording, speed_tol: f64) {
    assert_eq!(a.sample_rate_hz, b.sample_rate_hz);
    assert_eq!(a.len(), b.len());
    for c in CHANNELS {
        let (x, y) = (a.accel.get(c), b.accel.get(c));
        for i in 0..x.len() {
            assert!(
                x[i].to_bits() == y[i].to_bits() || (x[i].is_nan() && y[i].is_nan()),
                "{c} sample {i}: {} vs {}",
                x[i],
                y[i]
            );
        }
    }
    assert_eq!(a.speed.len(), b.speed.len());
    for (s, t) in a.speed.iter().zip(&b.speed) {
        assert!((s.t_s - t.t_s).abs() <= speed_tol, "{} vs {}", s.t_s, t.t_s);
        assert!((s.speed_kmh - t.speed_kmh).abs() < 1e-9);
    }
}

#[test]
fn mcap_every_option_combination() {
    let rec = synth(2048 * 2 + 77, 2048.0);
    let cfg = Config::default();
    for compression in [
        McapCompression::None,
        McapCompression::Zstd,
        McapCompression::Lz4,
    ] {
        for chunked in [false, true] {
            for with_summary in [false, true] {
                for with_indexes in [false, true] {
                    for one_sample_messages in [false, true] {
                        for speed_unit in [SpeedUnit::Kmh, SpeedUnit::Mps] {
                            let opts = McapWriteOptions {
                                compression,
                                chunked,
                                chunk_size: 64 * 1024,
                                block_len_samples: 300,
                                with_summary,
                                with_indexes,
                                speed_unit,
                                one_sample_messages,
                                ..Default::default()
                            };
                            let mut buf = Cursor::new(Vec::new());
                            imcap::write(&rec, &mut buf, &opts).unwrap();
                            let back = imcap::read(buf.get_ref(), "rt.mcap", &cfg.channels, true)
                                .unwrap_or_else(|e| panic!("{opts:?}: {e}"));
                            assert_eq!(back.t0_abs_ns, rec.t0_abs_ns);
                            assert!(back.flags.is_empty(), "{:?}", back.flags);
                            assert!(back.damage.is_none());
                            assert_same(&rec, &back, 1e-9);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn mcap_gap_survives_round_trip() {
    let mut rec = synth(4096, 1024.0);
    for c in CHANNELS {
        for v in &mut rec.accel.get_mut(c)[1000..1500] {
            *v = f32::NAN;
        }
    }
    let mut buf = Cursor::new(Vec::new());
    imcap::write(&rec, &mut buf, &McapWriteOptions::default()).unwrap();
    let back = imcap::read(
        buf.get_ref(),
        "gap.mcap",
        &Config::default().channels,
        false,
    )
    .unwrap();
    assert_same(&rec, &back, 1e-9);
    assert_eq!(back.flags.len(), 4, "{:?}", back.flags);
    assert!(
        back.flags[0]
            .reason
            .contains("block gap of 0.488 s (500 samples missing)"),
        "{}",
        back.flags[0].reason
    );
}

#[test]
fn csv_every_delimiter() {
    let rec = synth(2048 + 5, 2048.0);
    let cfg = Config::default();
    for (delimiter, decimal_comma) in [(b',', false), (b';', false), (b';', true), (b'\t', false)] {
        let mut out = Vec::new();
        icsv::write(
            &rec,
            &mut out,
            &CsvWriteOptions {
                delimiter,
                decimal_comma,
                ..Default::default()
            },
        )
        .unwrap();
        let back = icsv::read(&out[..], "rt.csv", &cfg).unwrap();
        assert!(back.flags.is_empty());
        assert_same(&rec, &back, 0.5 / 2048.0);
    }
}

#[test]
fn csv_refuses_decimal_comma_with_comma_delimiter_on_write() {
    let rec = synth(100, 100.0);
    let e = icsv::write(
        &rec,
        Vec::new(),
        &CsvWriteOptions {
            delimiter: b',',
            decimal_comma: true,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("ambiguous"), "{e}");
}
