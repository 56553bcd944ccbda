//! Properties: CSV written from a recording reads back the same samples bit for bit; the
//! dedicated block parser agrees with serde_json on every block it accepts (and accepts the
//! plain layouts).

use bogieval::ingest::csv::{self as icsv, CsvWriteOptions};
use bogieval::ingest::json::{parse_fast, parse_serde};
use bogieval::{CHANNELS, Config, PerChannel, Recording};
use proptest::prelude::*;

fn finite_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO,
        -50.0f32..50.0,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn csv_round_trip(
        rate in prop::sample::select(vec![100.0, 1000.0, 2048.0, 2500.0, 333.3]),
        values in prop::collection::vec((finite_f32(), finite_f32(), finite_f32(), finite_f32()), 2..300),
        style in 0usize..4,
    ) {
        let n = values.len();
        let rec = Recording {
            source: "p".into(),
            sample_rate_hz: rate,
            accel: PerChannel::from_array([
                values.iter().map(|v| v.0).collect(),
                values.iter().map(|v| v.1).collect(),
                values.iter().map(|v| v.2).collect(),
                values.iter().map(|v| v.3).collect(),
            ]),
            ..Default::default()
        };
        let (delimiter, decimal_comma) = [(b',', false), (b';', false), (b';', true), (b'\t', false)][style];
        let mut out = Vec::new();
        icsv::write(&rec, &mut out, &CsvWriteOptions { delimiter, decimal_comma, ..Default::default() }).unwrap();
        let back = icsv::read(&out[..], "p.csv", &Config::default()).unwrap();
        prop_assert_eq!(back.len(), n);
        prop_assert!((back.sample_rate_hz - rate).abs() <= 1e-6 * rate, "rate {} vs {}", back.sample_rate_hz, rate);
        prop_assert!(back.flags.is_empty());
        for c in CHANNELS {
            for (a, b) in rec.accel.get(c).iter().zip(back.accel.get(c)) {
                prop_assert_eq!(a.to_bits(), b.to_bits(), "{} {} vs {}", c, a, b);
            }
        }
    }

    #[test]
    fn fast_parser_agrees_with_serde(
        t0 in any::<u64>(),
        rate in 1e-3f64..1e6,
        values in prop::collection::vec(any::<f64>().prop_filter("finite", |v| v.is_finite()), 0..50),
        fmt in prop::collection::vec(0usize..4, 50),
        ws in prop::collection::vec(prop::sample::select(vec!["", " ", "\n", "\t ", "\r\n  "]), 16),
        order in 0usize..6,
        scale in prop::sample::select(vec![1.0, 9.80665]),
    ) {
        let num = |k: usize, v: f64| match fmt[k % fmt.len()] {
            0 => format!("{v:?}"),
            1 => format!("{v:e}"),
            2 => format!("{v:E}"),
            _ => format!("{:.6}", v),
        };
        let w = |k: usize| ws[k % ws.len()];
        let tokens: Vec<String> = values.iter().enumerate().map(|(k, &v)| num(k, v)).collect();
        let vals: Vec<String> = tokens.iter().enumerate().map(|(k, t)| format!("{}{t}{}", w(k), w(k + 1))).collect();
        let rate_tok = num(7, rate);
        let fields = [
            format!("\"t0_ns\"{}:{}{t0}", w(2), w(3)),
            format!("\"rate_hz\":{}{rate_tok}", w(4)),
            format!("\"values\"{}:[{}]", w(5), vals.join(",")),
        ];
        let idx = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]][order];
        let inner = idx.iter().map(|&i| fields[i].as_str()).collect::<Vec<_>>().join(&format!(",{}", w(10)));
        let body = format!("{}{{{}{inner}{}}}{}", w(6), w(7), w(8), w(9));
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let fast = parse_fast(body.as_bytes(), scale, &mut a).expect("plain block takes the fast path");
        let slow = parse_serde(body.as_bytes(), scale, &mut b).unwrap();
        prop_assert_eq!(fast.t0_ns, Some(t0));
        prop_assert_eq!(slow.t0_ns, Some(t0));
        prop_assert!(fast.has_values && slow.has_values);
        // The fast path is correctly rounded: exactly the standard library's parse.
        prop_assert_eq!(fast.rate_hz.map(f64::to_bits), Some(rate_tok.parse::<f64>().unwrap().to_bits()));
        prop_assert_eq!(a.len(), tokens.len());
        for (x, t) in a.iter().zip(&tokens) {
            prop_assert_eq!(x.to_bits(), ((t.parse::<f64>().unwrap() * scale) as f32).to_bits(), "{}", t);
        }
        // serde_json (default features, no `float_roundtrip`) is not always correctly rounded: it
        // may be an ulp or so off (relative 1e-15 for normal numbers); in the f32 samples that is at most one ulp.
        prop_assert!(rel(fast.rate_hz.unwrap(), slow.rate_hz.unwrap()) <= 1e-15);
        prop_assert_eq!(b.len(), a.len());
        for (x, y) in a.iter().zip(&b) {
            prop_assert!(ulps32(*x, *y) <= 1, "{} vs {}", x, y);
        }
    }

    #[test]
    fn one_sample_payload(v in any::<f64>().prop_filter("finite", |v| v.is_finite()), e in any::<bool>()) {
        let tok = if e { format!("{v:e}") } else { format!("{v:?}") };
        let body = format!("{{\"value\": {tok}}}");
        let mut a = Vec::new();
        let h = parse_fast(body.as_bytes(), 1.0, &mut a).unwrap();
        let s = parse_serde(body.as_bytes(), 1.0, &mut a).unwrap();
        prop_assert_eq!(h.value.map(f64::to_bits), Some(tok.parse::<f64>().unwrap().to_bits()));
        prop_assert!(ulps32(h.value.unwrap() as f32, s.value.unwrap() as f32) <= 1);
    }
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

fn ulps32(a: f32, b: f32) -> u32 {
    let (x, y) = (a.to_bits() as i32, b.to_bits() as i32);
    if (x < 0) != (y < 0) {
        return if a == b { 0 } else { u32::MAX };
    }
    x.abs_diff(y)
}

mod damaged {
    use bogieval::ingest::csv as icsv;
    use bogieval::ingest::mcap::{self as imcap, McapCompression, McapWriteOptions};
    use bogieval::{Config, PerChannel, Recording};
    use proptest::prelude::*;
    use std::io::Cursor;
    use std::sync::OnceLock;

    fn files() -> &'static [Vec<u8>; 3] {
        static FILES: OnceLock<[Vec<u8>; 3]> = OnceLock::new();
        FILES.get_or_init(|| {
            let rec = Recording {
                source: "f".into(),
                sample_rate_hz: 512.0,
                t0_abs_ns: 5,
                accel: PerChannel::from_fn(|c| {
                    (0..1024)
                        .map(|i| (i * (c.index() + 1)) as f32 * 0.25)
                        .collect()
                }),
                ..Default::default()
            };
            [
                McapCompression::None,
                McapCompression::Zstd,
                McapCompression::Lz4,
            ]
            .map(|compression| {
                let mut buf = Cursor::new(Vec::new());
                let opts = McapWriteOptions {
                    compression,
                    chunk_size: 4096,
                    block_len_samples: 64,
                    ..Default::default()
                };
                imcap::write(&rec, &mut buf, &opts).unwrap();
                buf.into_inner()
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

        /// Cut and spoiled files give data up to the damage or a clean error, never a panic.
        #[test]
        fn spoiled_mcap_never_panics(
            which in 0usize..3,
            cut in 0.0f64..1.0,
            flips in prop::collection::vec((0.0f64..1.0, 1u8..=255), 0..4),
        ) {
            let mut b = files()[which].clone();
            let len = ((b.len() as f64 * cut) as usize).max(1);
            b.truncate(len);
            for (pos, x) in flips {
                let k = ((b.len() as f64 * pos) as usize).min(b.len() - 1);
                b[k] ^= x;
            }
            let cfg = Config::default();
            if let Ok(rec) = imcap::read(&b, "s.mcap", &cfg.channels, false) {
                // A spoiled time can open a gap (at most MAX_GAP_S, NaN-filled), nothing more.
                prop_assert!(rec.duration_s() <= 2.0 + 2.0 * bogieval::ingest::MAX_GAP_S);
                prop_assert!(rec.accel.axle1.len() == rec.accel.frame2.len());
            }
            let _ = imcap::read(&b, "s.mcap", &cfg.channels, true);
        }

        /// Arbitrary text as CSV: a recording or a clean error, never a panic.
        #[test]
        fn arbitrary_csv_never_panics(lines in prop::collection::vec("[0-9a-z_,;\t .#\"-]{0,40}", 0..40)) {
            let text = format!("time_s,axle1,axle2,frame1,frame2\n{}", lines.join("\n"));
            let _ = icsv::read(text.as_bytes(), "a.csv", &Config::default());
            let _ = icsv::read(lines.join("\r\n").as_bytes(), "a.csv", &Config::default());
        }

        /// Arbitrary text as NMEA: a log or a clean error, never a panic.
        #[test]
        fn arbitrary_nmea_never_panics(lines in prop::collection::vec("[$*,A-Z0-9.]{0,60}", 0..30)) {
            let _ = bogieval::ingest::nmea::parse(lines.join("\n").as_bytes(), "a.nmea");
        }
    }
}
