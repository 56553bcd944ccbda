//! Root mean square.
//!
//! RMS here is taken about zero, sqrt(mean(x^2)), with no mean removed: it is applied to
//! band-passed signals, whose mean is zero by construction. An empty slice has no RMS: NaN.

/// sqrt(mean(x^2)) of `x`; NaN when `x` is empty (or holds a NaN).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    // Four accumulators: independent sums the compiler can vectorise.
    let mut acc = [0.0f64; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * v;
        }
    }
    let tail: f64 = rest.iter().map(|v| v * v).sum();
    ((acc.iter().sum::<f64>() + tail) / x.len() as f64).sqrt()
}

/// As [`rms`] for f32 samples, accumulated in f64.
pub fn rms_f32(x: &[f32]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = x.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
    (sum / x.len() as f64).sqrt()
}

/// [`rms`] of each lane of interleaved signals (`x[i][lane]`); NaN lanes when `x` is empty.
pub fn rms_lanes<const L: usize>(x: &[[f64; L]]) -> [f64; L] {
    if x.is_empty() {
        return [f64::NAN; L];
    }
    let mut acc = [0.0f64; L];
    for v in x {
        for l in 0..L {
            acc[l] += v[l] * v[l];
        }
    }
    acc.map(|a| (a / x.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_separate_rms() {
        let x: Vec<[f64; 3]> = (0..1001)
            .map(|i| [i as f64, -(i as f64).sqrt(), (i % 7) as f64])
            .collect();
        let r = rms_lanes(&x);
        for l in 0..3 {
            let lane: Vec<f64> = x.iter().map(|v| v[l]).collect();
            assert!((r[l] - rms(&lane)).abs() <= 1e-12 * rms(&lane));
        }
        assert!(rms_lanes::<2>(&[]).iter().all(|v| v.is_nan()));
    }

    #[test]
    fn known_values() {
        assert_eq!(rms(&[3.0, -4.0, 3.0, -4.0, 0.0]), (50.0f64 / 5.0).sqrt());
        assert!((rms_f32(&[1.0, -1.0, 1.0]) - 1.0).abs() < 1e-15);
        assert!(rms(&[]).is_nan() && rms_f32(&[]).is_nan());
    }

    #[test]
    fn sine_rms_is_amplitude_over_sqrt2() {
        let n = 2048 * 4;
        let x: Vec<f64> = (0..n)
            .map(|i| 2.0 * (2.0 * std::f64::consts::PI * 3.0 * i as f64 / 2048.0).sin())
            .collect();
        assert!((rms(&x) - 2.0 / 2f64.sqrt()).abs() < 1e-12);
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        assert!((rms_f32(&x32) - rms(&x)).abs() < 1e-6);
    }
}
