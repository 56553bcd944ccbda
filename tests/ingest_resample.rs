//! The anti-alias resampler for channels at different rates, held to its design: gain 1
//! within 1e-5 up to a quarter of the output rate and at most 1e-5 from half the output rate
//! on, measured on the kernel as applied and on sines pushed through it; and the measurement's
//! in-band RMS is the same from a resampled channel as from the original, with strong content
//! above the new Nyquist frequency that would alias into the band without the filter.

use bogieval::config::FilterConfig;
use bogieval::ingest::assemble::resample::{
    ATTENUATION_DB, Kernel, PASS_EDGE, RIPPLE, Resampler, STOP_EDGE,
};
use bogieval::signal::{Band, BandFilter, BandPass};
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;
use std::sync::Arc;

const RATES: [(f64, f64); 5] = [
    (2048.0, 2000.0),
    (2048.0, 5120.0 / 3.0),
    (5120.0, 2048.0),
    (2560.0, 2048.0),
    (51200.0, 1000.0),
];

#[test]
fn the_kernel_meets_its_specification() {
    assert_eq!(RIPPLE, 10f64.powf(-ATTENUATION_DB / 20.0));
    for (fs_in, fs_out) in RATES {
        let k = Kernel::design(fs_in, fs_out);
        let (mut pass, mut stop): (f64, f64) = (0.0, 0.0);
        for frac in [0.0, 0.13, 0.5, 0.77, 0.999] {
            for i in 0..=200 {
                let f = PASS_EDGE * fs_out * i as f64 / 200.0;
                pass = pass.max((k.gain(f, fs_in, frac) - 1.0).abs());
            }
            for i in 0..=400 {
                let f = STOP_EDGE * fs_out + (0.5 * fs_in - STOP_EDGE * fs_out) * i as f64 / 400.0;
                stop = stop.max(k.gain(f, fs_in, frac));
            }
        }
        println!(
            "{fs_in} Hz -> {fs_out:.3} Hz: {} taps, passband |gain - 1| <= {pass:.2e}, stopband gain <= {stop:.2e}",
            k.taps()
        );
        assert!(pass <= RIPPLE, "{fs_in} -> {fs_out}: passband {pass}");
        assert!(stop <= RIPPLE, "{fs_in} -> {fs_out}: stopband {stop}");
    }
}

/// Amplitude of the `f_hz` component of `y` (sampled at `fs` from `t0_s`), least squares.
fn amplitude(y: &[f32], fs: f64, t0_s: f64, f_hz: f64) -> f64 {
    let (mut ss, mut cc, mut sc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &v) in y.iter().enumerate() {
        let w = 2.0 * PI * f_hz * (t0_s + i as f64 / fs);
        let (s, c) = w.sin_cos();
        ss += s * s;
        cc += c * c;
        sc += s * c;
        ys += f64::from(v) * s;
        yc += f64::from(v) * c;
    }
    let det = ss * cc - sc * sc;
    let a = (ys * cc - yc * sc) / det;
    let b = (yc * ss - ys * sc) / det;
    a.hypot(b)
}

/// Push `x` (at `fs_in`) through a resampler to `fs_out`; the output and its first time (s).
fn run(fs_in: f64, fs_out: f64, x: &[f32]) -> (Vec<f32>, f64) {
    let k = Arc::new(Kernel::design(fs_in, fs_out));
    let p0 = k.lookback() as f64 + 0.37;
    let mut r = Resampler::new(k, p0, f64::INFINITY);
    for piece in x.chunks(3001) {
        r.push(piece);
    }
    (r.front(usize::MAX).to_vec(), p0 / fs_in)
}

#[test]
fn sines_come_through_as_the_design_says() {
    for (fs_in, fs_out) in [(5120.0, 2048.0), (2048.0, 5120.0 / 3.0)] {
        let n = (fs_in * 4.0) as usize;
        let tone = |f: f64| -> Vec<f32> {
            (0..n)
                .map(|i| (2.0 * PI * f * i as f64 / fs_in).sin() as f32)
                .collect()
        };
        // In the passband: amplitude 1 (f32 samples: 1e-7).
        for f in [0.3, 12.0, 64.0, 0.2 * fs_out, PASS_EDGE * fs_out] {
            let (y, t0) = run(fs_in, fs_out, &tone(f));
            let a = amplitude(&y, fs_out, t0, f);
            assert!(
                (a - 1.0).abs() < RIPPLE + 2e-6,
                "{fs_in}->{fs_out}: {f} Hz gain {a}"
            );
        }
        // Above the new Nyquist frequency: what is left where it folds to.
        for f in [STOP_EDGE * fs_out + 1.0, fs_out - 5.0, 0.45 * fs_in]
            .into_iter()
            .filter(|&f| f < 0.49 * fs_in)
        {
            let (y, t0) = run(fs_in, fs_out, &tone(f));
            let alias = (f - (f / fs_out).round() * fs_out).abs();
            let a = amplitude(&y, fs_out, t0, alias);
            assert!(
                a < 2.0 * RIPPLE,
                "{fs_in}->{fs_out}: {f} Hz folds to {alias} Hz with {a}"
            );
        }
    }
}

#[test]
fn the_measurement_band_is_in_the_flat_passband_at_any_speed() {
    for fs_out in [1000.0, 5120.0 / 3.0, 2048.0, 5000.0] {
        let k = Kernel::design(2.3 * fs_out, fs_out);
        for kmh in [30.0, 80.0, 117.0, 137.0, 200.0, 350.0] {
            let band = Band::for_speed(kmh, 3.0, 120.0);
            for f in [band.lo_hz, band.hi_hz, 2.0 * band.hi_hz] {
                let g = k.gain(f, 2.3 * fs_out, 0.4);
                assert!(
                    (g - 1.0).abs() <= RIPPLE,
                    "{fs_out} Hz, {kmh} km/h, {f} Hz: {g}"
                );
            }
        }
    }
}

/// RMS of `x` (at `fs`, from `t0_s`) after the measurement band-pass for `kmh`, over
/// `[a, b)` s.
fn band_rms(x: &[f32], fs: f64, t0_s: f64, kmh: f64, a: f64, b: f64) -> f64 {
    let cfg = FilterConfig::default();
    let band = Band::for_speed(kmh, cfg.wavelength_min_m, cfg.wavelength_max_m);
    let f = BandPass::with_design_rate(band, &cfg, fs).unwrap();
    let mut y: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    f.apply(&mut y, fs);
    let i0 = ((a - t0_s) * fs).round() as usize;
    let i1 = ((b - t0_s) * fs).round() as usize;
    (y[i0..i1].iter().map(|v| v * v).sum::<f64>() / (i1 - i0) as f64).sqrt()
}

#[test]
fn in_band_rms_is_preserved_and_nothing_folds_into_the_band() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (fs_in, fs_out) in [(5120.0, 2048.0), (2048.0, 2000.0), (51200.0, 1000.0)] {
        let secs = 40.0;
        // Track-like content from 0.2 to 60 Hz and gravity, which the resampled channel
        // must keep, and strong tones above the new Nyquist frequency placed to fold to 3-8 Hz
        // without the filter, which it must remove.
        let keep: Vec<(f64, f64, f64)> = (0..12)
            .map(|_| {
                (
                    rng.random_range(0.2..60.0),
                    rng.random_range(0.1..1.0),
                    rng.random_range(0.0..6.3),
                )
            })
            .collect();
        let fold: Vec<(f64, f64, f64)> = (1..8)
            .flat_map(|k| [k as f64 * fs_out - 5.0, k as f64 * fs_out + 3.3])
            .filter(|&f| f > STOP_EDGE * fs_out && f < 0.45 * fs_in)
            .map(|f| (f, 50.0, rng.random_range(0.0..6.3)))
            .collect();
        let signal = |t: f64, with_fold: bool| {
            let mut v = 9.81;
            for &(f, a, p) in keep.iter().chain(if with_fold { &fold[..] } else { &[] }) {
                v += a * (2.0 * PI * f * t + p).sin();
            }
            v as f32
        };
        let n = (fs_in * secs) as usize;
        let x: Vec<f32> = (0..n).map(|i| signal(i as f64 / fs_in, true)).collect();
        let (y, t0) = run(fs_in, fs_out, &x);
        // What an ideal resampler gives: the kept content, sampled at the output times.
        let ideal: Vec<f32> = (0..y.len())
            .map(|i| signal(t0 + i as f64 / fs_out, false))
            .collect();
        for kmh in [40.0, 117.0, 250.0, 350.0] {
            let (a, b) = (10.0, 30.0);
            let want = band_rms(&ideal, fs_out, t0, kmh, a, b);
            let got = band_rms(&y, fs_out, t0, kmh, a, b);
            let dev = (got - want).abs() / want;
            println!(
                "{fs_in} -> {fs_out} Hz ({} folding tones), {kmh} km/h: in-band RMS {want:.6}, resampled {got:.6} ({dev:.1e})",
                fold.len()
            );
            assert!(
                dev < 2e-5,
                "{fs_in} -> {fs_out}, {kmh} km/h: {want} -> {got}"
            );
        }
    }
}
