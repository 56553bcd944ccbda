//! The measurement band-pass against its design (DESIGN section 4): edges, flatness, stop
//! band, measured tone gains against `power_gain`, zero phase, in-band RMS of a dirty signal,
//! linearity, and the FFT brick-wall variant.

use bogieval::config::{FilterConfig, FilterKind};
use bogieval::signal::{Band, BandFilter, BandPass, SignalError, rms};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

const FS: f64 = 2048.0;

fn cfg() -> FilterConfig {
    FilterConfig::default()
}

fn fft_cfg() -> FilterConfig {
    FilterConfig {
        kind: FilterKind::Fft,
        ..FilterConfig::default()
    }
}

fn paper_bands() -> Vec<Band> {
    [50.0, 117.0, 137.0, 200.0]
        .iter()
        .map(|&v| Band::for_speed(v, 3.0, 120.0))
        .collect()
}

fn tone(n: usize, f: f64, amp: f64, phase: f64) -> Vec<f64> {
    (0..n)
        .map(|i| amp * (2.0 * PI * f * i as f64 / FS + phase).sin())
        .collect()
}

/// Least-squares fit of amp * sin(2 pi f t + phase) to `y` (t = i / FS + t0): (amp, phase).
fn fit_tone(y: &[f64], f: f64, i0: usize) -> (f64, f64) {
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, v) in y.iter().enumerate() {
        let w = 2.0 * PI * f * (i0 + k) as f64 / FS;
        let (s, c) = w.sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        ys += v * s;
        yc += v * c;
    }
    let det = ss * cc - sc * sc;
    let a = (ys * cc - yc * sc) / det; // coefficient of sin
    let b = (yc * ss - ys * sc) / det; // coefficient of cos
    ((a * a + b * b).sqrt(), b.atan2(a))
}

fn wrap(p: f64) -> f64 {
    (p + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn edges_are_minus_6_db_zero_phase() {
    for band in paper_bands() {
        let f = BandPass::new(band, &cfg()).unwrap();
        for edge in [band.lo_hz, band.hi_hz] {
            let g = f.power_gain(edge);
            // -3 dB per pass, -6 dB in amplitude for both passes: power gain 1/4.
            assert!(
                (g - 0.25).abs() < 2e-3,
                "{band:?} edge {edge}: power gain {g}"
            );
        }
    }
}

#[test]
fn passband_is_flat_to_a_tenth_of_a_db() {
    for band in paper_bands() {
        let f = BandPass::new(band, &cfg()).unwrap();
        let (a, b) = (2.0 * band.lo_hz, 0.5 * band.hi_hz);
        for k in 0..=200 {
            let fr = a * (b / a).powf(k as f64 / 200.0);
            let db = 10.0 * f.power_gain(fr).log10();
            assert!(db.abs() < 0.1, "{band:?} at {fr} Hz: {db} dB");
        }
    }
}

#[test]
fn stop_band_has_the_fourth_order_attenuation() {
    for band in paper_bands() {
        let f = BandPass::new(band, &cfg()).unwrap();
        // Analog 4th order, one pass: |H|^2 = x^8 / (1 + x^8) at x = f / f_lo = 0.1;
        // zero phase squares it again: power gain about 1e-16 (-160 dB).
        let x8 = 0.1f64.powi(8);
        let analog = (x8 / (1.0 + x8)).powi(2);
        let low = f.power_gain(band.lo_hz / 10.0);
        assert!(
            (low / analog - 1.0).abs() < 0.02,
            "{band:?}: {low} vs {analog}"
        );
        // Above: the bilinear transform only steepens the low-pass towards Nyquist.
        let analog_hi = (1.0 / (1.0 + 1e8f64)).powi(2);
        let high = f.power_gain(10.0 * band.hi_hz);
        assert!(
            high <= analog_hi * 1.01 && high > 0.0,
            "{band:?}: {high} vs {analog_hi}"
        );
        assert!(10.0 * high.log10() < -159.0);
    }
}

#[test]
fn measured_tone_gain_is_the_designed_gain() {
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let f = BandPass::new(band, &cfg()).unwrap();
    let n = (FS * 80.0) as usize;
    let (i0, i1) = ((FS * 20.0) as usize, (FS * 60.0) as usize);
    let freqs = [
        0.5 * band.lo_hz,
        band.lo_hz,
        2.0 * band.lo_hz,
        1.0,
        5.0,
        band.hi_hz,
        1.5 * band.hi_hz,
        2.0 * band.hi_hz,
    ];
    for fr in freqs {
        let x = tone(n, fr, 1.0, 0.3);
        let mut y = x.clone();
        f.apply(&mut y, FS);
        let (amp, _) = fit_tone(&y[i0..i1], fr, i0);
        let want = f.power_gain(fr).sqrt();
        assert!(
            (amp / want - 1.0).abs() < 0.01,
            "{fr} Hz: measured {amp}, designed {want}"
        );
    }
}

#[test]
fn in_band_tones_keep_their_phase() {
    let band = Band::for_speed(137.0, 3.0, 120.0);
    let f = BandPass::new(band, &cfg()).unwrap();
    let n = (FS * 60.0) as usize;
    let (i0, i1) = ((FS * 15.0) as usize, (FS * 45.0) as usize);
    for (fr, ph) in [
        (0.6, 0.0),
        (1.0, 1.0),
        (3.3, -2.0),
        (9.0, 2.5),
        (band.lo_hz, 0.7),
    ] {
        let mut y = tone(n, fr, 1.0, ph);
        f.apply(&mut y, FS);
        let (_, got) = fit_tone(&y[i0..i1], fr, i0);
        assert!(wrap(got - ph).abs() < 1e-3, "{fr} Hz: phase {got} vs {ph}");
    }
    // A single-pass (causal) filter would shift a 3.3 Hz tone by a large fraction of a cycle;
    // the cross-correlation of broadband input and output peaks at lag 0.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
    let mut y = x.clone();
    f.apply(&mut y, FS);
    let xc = |lag: i64| -> f64 {
        (i0..i1)
            .map(|i| x[i] * y[(i as i64 + lag) as usize])
            .sum::<f64>()
    };
    let peak = (-200..=200)
        .max_by(|a, b| xc(*a).total_cmp(&xc(*b)))
        .unwrap();
    assert_eq!(peak, 0);
}

/// In-band tones + drift + high-frequency tones + white noise, filtered with 5 s margins like
/// a sequence: the RMS over the 20 s window is the in-band tones' RMS.
#[test]
fn rms_of_a_dirty_signal_is_the_in_band_rms() {
    for kind in [FilterKind::Butterworth, FilterKind::Fft] {
        let band = Band::for_speed(117.0, 3.0, 120.0);
        let c = FilterConfig {
            kind,
            ..FilterConfig::default()
        };
        let f = BandPass::new(band, &c).unwrap();
        let n = (FS * 30.0) as usize;
        let in_band = [(1.0, 1.0), (2.5, 0.5), (5.0, 0.3)];
        let out_band = [(0.05, 5.0), (50.0, 2.0), (120.0, 1.0), (300.0, 1.5)];
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut x: Vec<f64> = (0..n).map(|_| 1.7 * (rng.random::<f64>() - 0.5)).collect();
        for (k, (fr, a)) in in_band.iter().chain(&out_band).enumerate() {
            for (v, t) in x.iter_mut().zip(tone(n, *fr, *a, k as f64)) {
                *v += t;
            }
        }
        x.iter_mut().for_each(|v| *v += 0.8); // a DC offset too
        let want = (in_band.iter().map(|(_, a)| a * a / 2.0).sum::<f64>()).sqrt();
        f.apply(&mut x, FS);
        let got = rms(&x[(5.0 * FS) as usize..(25.0 * FS) as usize]);
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "{kind:?}: rms {got}, in-band {want}"
        );
    }
}

/// Filtering a window with 5 s margins gives the same RMS as filtering the whole run.
#[test]
fn margins_keep_start_up_out_of_the_window() {
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let f = BandPass::new(band, &cfg()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = (FS * 300.0) as usize;
    // Broadband, plus low-frequency content near the band edge (the slowest to settle).
    let mut x: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
    for (v, t) in x.iter_mut().zip(tone(n, 0.3, 0.5, 0.0)) {
        *v += t + 0.2;
    }
    let mut whole = x.clone();
    f.apply(&mut whole, FS);
    for start_s in [50.0, 130.0, 222.0] {
        let (i0, i1) = ((start_s * FS) as usize, ((start_s + 20.0) * FS) as usize);
        let m = (5.0 * FS) as usize;
        let mut ctx = x[i0 - m..i1 + m].to_vec();
        f.apply(&mut ctx, FS);
        let a = rms(&ctx[m..m + (i1 - i0)]);
        let b = rms(&whole[i0..i1]);
        assert!(
            (a / b - 1.0).abs() < 0.005,
            "window at {start_s} s: {a} vs {b}"
        );
    }
}

#[test]
fn other_sample_rates_are_redesigned() {
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let f = BandPass::new(band, &cfg()).unwrap();
    let fs = 200.0;
    let n = (fs * 80.0) as usize;
    for fr in [0.2, 1.0, 10.83, 20.0] {
        let mut y: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * fr * i as f64 / fs).sin())
            .collect();
        f.try_apply(&mut y, fs).unwrap();
        let mid = &y[(20.0 * fs) as usize..(60.0 * fs) as usize];
        let want = f.power_gain_at(fr, fs).unwrap().sqrt();
        // A tone over a whole number of cycles: rms = amp / sqrt 2.
        let amp = rms(mid) * 2f64.sqrt();
        assert!(
            (amp / want - 1.0).abs() < 0.01,
            "{fr} Hz at {fs}: {amp} vs {want}"
        );
    }
    // Same design rate, same answer.
    let g = BandPass::with_design_rate(band, &cfg(), fs).unwrap();
    assert_eq!(g.power_gain(3.0), f.power_gain_at(3.0, fs).unwrap());
}

#[test]
fn higher_orders_are_steeper() {
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let gain = |order: usize, fr: f64| {
        let c = FilterConfig {
            order,
            ..FilterConfig::default()
        };
        BandPass::new(band, &c).unwrap().power_gain(fr)
    };
    for order in [2, 4, 6, 8] {
        assert!(
            (gain(order, band.lo_hz) - 0.25).abs() < 2e-3,
            "order {order}"
        );
    }
    assert!(gain(8, 0.5 * band.lo_hz) < gain(4, 0.5 * band.lo_hz));
    assert!(gain(4, 0.5 * band.lo_hz) < gain(2, 0.5 * band.lo_hz));
}

#[test]
fn bad_bands_are_refused_with_the_numbers() {
    let e = BandPass::new(
        Band {
            lo_hz: 1.0,
            hi_hz: 1500.0,
        },
        &cfg(),
    )
    .unwrap_err();
    assert!(matches!(e, SignalError::BandOutsideNyquist { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("1500") && msg.contains("1024") && msg.contains("2048"),
        "{msg}"
    );
    for (lo, hi) in [(0.0, 10.0), (5.0, 2.0), (f64::NAN, 3.0), (-1.0, 3.0)] {
        let e = BandPass::new(
            Band {
                lo_hz: lo,
                hi_hz: hi,
            },
            &cfg(),
        )
        .unwrap_err();
        assert!(matches!(e, SignalError::BadBand { .. }), "{lo}-{hi}: {e}");
    }
    let odd = FilterConfig {
        order: 3,
        ..FilterConfig::default()
    };
    assert_eq!(
        BandPass::new(
            Band {
                lo_hz: 1.0,
                hi_hz: 10.0
            },
            &odd
        )
        .unwrap_err(),
        SignalError::BadOrder { order: 3 }
    );
    // A band that fits 2048 Hz but not 16 Hz: try_apply says so and leaves x; apply gives NaN.
    let f = BandPass::new(
        Band {
            lo_hz: 1.0,
            hi_hz: 10.0,
        },
        &cfg(),
    )
    .unwrap();
    let mut x = vec![1.0; 100];
    assert!(f.try_apply(&mut x, 16.0).is_err());
    assert!(x.iter().all(|v| *v == 1.0));
    f.apply(&mut x, 16.0);
    assert!(x.iter().all(|v| v.is_nan()));
    assert!(f.power_gain_at(5.0, -3.0).is_err());
    // Short and empty inputs do not panic.
    for len in [0, 1, 2, 5] {
        let mut x = vec![0.5; len];
        f.apply(&mut x, FS);
        assert!(x.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn brick_wall_passes_the_band_and_nothing_else() {
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let f = BandPass::new(band, &fft_cfg()).unwrap();
    let n = (FS * 20.0) as usize; // bins every 0.05 Hz
    for (fr, want) in [
        (0.1, 0.0),
        (0.3, 1.0),
        (5.0, 1.0),
        (10.8, 1.0),
        (11.0, 0.0),
        (60.0, 0.0),
    ] {
        assert_eq!(f.power_gain(fr), want);
        let mut y = tone(n, fr, 1.0, 0.4);
        f.apply(&mut y, FS);
        let got = rms(&y) * 2f64.sqrt();
        assert!((got - want).abs() < 1e-9, "{fr} Hz: {got}");
    }
}

#[test]
fn four_lanes_give_the_single_channel_result() {
    let band = Band::for_speed(137.0, 3.0, 120.0);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = (FS * 12.0) as usize;
    let chans: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            (0..n)
                .map(|_| rng.random::<f64>() - 0.5 + k as f64)
                .collect()
        })
        .collect();
    for c in [cfg(), fft_cfg()] {
        let f = BandPass::new(band, &c).unwrap();
        let mut lanes: Vec<[f64; 4]> = (0..n)
            .map(|i| std::array::from_fn(|k| chans[k][i]))
            .collect();
        f.try_apply_lanes(&mut lanes, FS).unwrap();
        for (k, x) in chans.iter().enumerate() {
            let mut one = x.clone();
            f.try_apply(&mut one, FS).unwrap();
            for i in 0..n {
                assert!(
                    (one[i] - lanes[i][k]).abs() < 1e-12,
                    "{:?} lane {k} sample {i}",
                    c.kind
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn the_filter_is_linear(
        xs in prop::collection::vec(-10.0f64..10.0, 600..1500),
        a in -3.0f64..3.0,
        b in -3.0f64..3.0,
        seed in 0u64..1000,
        fft in any::<bool>(),
    ) {
        let c = if fft { fft_cfg() } else { cfg() };
        let f = BandPass::new(Band { lo_hz: 20.0, hi_hz: 300.0 }, &c).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ys: Vec<f64> = xs.iter().map(|_| 20.0 * (rng.random::<f64>() - 0.5)).collect();
        let mut comb: Vec<f64> = xs.iter().zip(&ys).map(|(x, y)| a * x + b * y).collect();
        let (mut fx, mut fy) = (xs.clone(), ys.clone());
        f.apply(&mut comb, FS);
        f.apply(&mut fx, FS);
        f.apply(&mut fy, FS);
        for i in 0..comb.len() {
            let lin = a * fx[i] + b * fy[i];
            prop_assert!((comb[i] - lin).abs() < 1e-9 * (1.0 + lin.abs()), "sample {i}");
        }
    }

    #[test]
    fn rms_scales_with_the_signal(
        xs in prop::collection::vec(-100.0f64..100.0, 1..2000),
        c in -50.0f64..50.0,
    ) {
        let scaled: Vec<f64> = xs.iter().map(|x| c * x).collect();
        let (r, rs) = (rms(&xs), rms(&scaled));
        prop_assert!((rs - c.abs() * r).abs() <= 1e-12 * (1.0 + rs));
        prop_assert!(r >= 0.0 && r <= xs.iter().fold(0.0f64, |m, x| m.max(x.abs())) + 1e-12);
    }
}
