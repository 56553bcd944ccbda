//! Welch PSD: Parseval against the variance, tones, a naive-DFT reference, errors, averaging.

use bogieval::signal::SignalError;
use bogieval::signal::psd::{self, welch};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| 3.0 * (rng.random::<f64>() - 0.5) + 0.4)
        .collect()
}

fn variance(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
}

#[test]
fn parseval_total_power_is_the_variance() {
    // A 20 s window at 2048 Hz, the pipeline's segment length.
    let x = noise(40960, 1);
    let p = welch(&x, 2048.0, 8192, 0.5).unwrap();
    assert_eq!(p.freqs_hz.len(), 4097);
    assert_eq!(p.df_hz(), 0.25);
    assert_eq!(*p.freqs_hz.last().unwrap(), 1024.0);
    let total = p.band_power(0.0, 1024.0);
    let var = variance(&x);
    assert!(
        (total / var - 1.0).abs() < 0.02,
        "sum {total} vs variance {var}"
    );
    // White noise is flat: the density is about variance / (fs/2) in every part of the band.
    for (lo, hi) in [(10.0, 100.0), (400.0, 500.0), (900.0, 1000.0)] {
        let d = p.band_power(lo, hi) / (hi - lo);
        assert!((d / (var / 1024.0) - 1.0).abs() < 0.1, "{lo}-{hi} Hz: {d}");
    }
}

#[test]
fn a_tone_carries_half_its_amplitude_squared() {
    let fs = 2048.0;
    let x: Vec<f64> = (0..40960)
        .map(|i| 1.5 * (2.0 * PI * 7.3 * i as f64 / fs).sin() + 0.2)
        .collect();
    let p = welch(&x, fs, 8192, 0.5).unwrap();
    // The Hann window spreads a tone over a few bins; all of it is near 7.3 Hz.
    let near = p.band_power(6.3, 8.3);
    assert!((near / (1.5 * 1.5 / 2.0) - 1.0).abs() < 0.01, "{near}");
    let peak = p
        .density
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap()
        .0;
    assert!((p.freqs_hz[peak] - 7.3).abs() <= 0.25);
}

#[test]
fn the_welch_window_predicts_how_a_tone_spreads_over_the_bins() {
    // A tone between bins (7.3 Hz = bin 29.2 at 0.25 Hz): the estimate at each bin near it is
    // its power times the window at the bin's offset from the tone, over df.
    let fs = 2048.0;
    let x: Vec<f64> = (0..40960)
        .map(|i| 1.5 * (2.0 * PI * 7.3 * i as f64 / fs).sin())
        .collect();
    let p = welch(&x, fs, 8192, 0.5).unwrap();
    let per_bin = 5;
    let win = psd::welch_window(8192, per_bin, 4);
    let total: f64 = win.iter().map(|w| w.1).sum();
    assert!((total - 1.0).abs() < 1e-4 && total < 1.0, "{total}");
    for k in 27..=31usize {
        let d = k as f64 - 29.2;
        let w = win
            .iter()
            .find(|(o, _)| (o - d).abs() < 1e-9)
            .expect("offset on the grid")
            .1;
        let expect = 1.5 * 1.5 / 2.0 * w * per_bin as f64 / p.df_hz();
        let got = p.density[k];
        assert!(
            (got / expect - 1.0).abs() < 0.02,
            "bin {k}: {got} vs {expect}"
        );
    }
}

/// One segment, no overlap: the estimate is the Hann-windowed periodogram, checked against a
/// naive O(n^2) DFT.
#[test]
fn one_segment_matches_a_naive_dft() {
    let fs = 100.0;
    for n in [64usize, 63] {
        let x = noise(n, 9);
        let p = welch(&x, fs, n, 0.0).unwrap();
        let mean = x.iter().sum::<f64>() / n as f64;
        let w: Vec<f64> = (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
            .collect();
        let w2: f64 = w.iter().map(|v| v * v).sum();
        assert_eq!(p.density.len(), n / 2 + 1);
        for k in 0..=n / 2 {
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..n {
                let a = -2.0 * PI * (k * j) as f64 / n as f64;
                re += (x[j] - mean) * w[j] * a.cos();
                im += (x[j] - mean) * w[j] * a.sin();
            }
            let two = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            let want = two * (re * re + im * im) / (fs * w2);
            let got = p.density[k];
            assert!(
                (got - want).abs() <= 1e-10 * (1.0 + want),
                "n {n} bin {k}: {got} vs {want}"
            );
            assert!((p.freqs_hz[k] - k as f64 * fs / n as f64).abs() < 1e-12);
        }
    }
}

#[test]
fn bad_arguments_are_refused() {
    let x = noise(100, 2);
    for (nfft, ov) in [(128, 0.5), (1, 0.5), (64, 1.0), (64, -0.1), (64, f64::NAN)] {
        let e = welch(&x, 2048.0, nfft, ov).unwrap_err();
        assert!(
            matches!(e, SignalError::BadWelch { .. }),
            "{nfft} {ov}: {e}"
        );
        assert!(e.to_string().contains("100 samples"));
    }
    assert!(matches!(
        welch(&x, 0.0, 64, 0.5).unwrap_err(),
        SignalError::BadSampleRate { .. }
    ));
}

#[test]
fn averaging_and_truncation() {
    let a = welch(&noise(4096, 3), 512.0, 512, 0.5).unwrap();
    let b = welch(&noise(4096, 4), 512.0, 512, 0.5).unwrap();
    let m = psd::average([&a, &b]).unwrap().unwrap();
    for k in 0..m.density.len() {
        assert!((m.density[k] - 0.5 * (a.density[k] + b.density[k])).abs() < 1e-15);
    }
    assert!(psd::average(std::iter::empty()).unwrap().is_none());
    let c = welch(&noise(4096, 5), 512.0, 256, 0.5).unwrap();
    assert!(matches!(
        psd::average([&a, &c]),
        Err(SignalError::PsdGridMismatch { .. })
    ));
    let t = a.clone().truncated(64.0);
    assert_eq!(t.freqs_hz.len(), 65);
    assert_eq!(*t.freqs_hz.last().unwrap(), 64.0);
    assert_eq!(t.density[..], a.density[..65]);
}
