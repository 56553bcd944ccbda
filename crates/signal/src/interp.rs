//! Interpolation of uniformly sampled signals and profiles.
//!
//! Catmull-Rom: the cubic through four neighbouring samples whose slope at each knot is the
//! central difference, so the interpolant is C1-continuous and exact for quadratics. For a
//! sinusoid its error is below 0.25 % of the amplitude at 12 samples per
//! period (a 3 m wavelength on a 0.25 m grid) and of order 1e-5 at 300 (1 cm). The end
//! samples are repeated beyond the ends.

/// Where position `pos` (in samples) falls among `n` samples: `Ok((i, u))` between samples
/// `i` and `i + 1` at fraction `u` in [0, 1), or `Err(k)` with the end sample `k` it is held
/// at (`pos` outside `[0, n - 1)`, or NaN). `n` must be at least 1.
fn locate(n: usize, pos: f64) -> Result<(usize, f64), usize> {
    if pos.is_nan() || pos <= 0.0 {
        return Err(0);
    }
    let i = pos.floor() as usize;
    if i + 1 >= n {
        return Err(n - 1);
    }
    Ok((i, pos - i as f64))
}

/// The Catmull-Rom interpolant of `samples` at fractional position `pos` (in samples, 0 at the
/// first); positions outside `[0, len - 1]` take the end value. NaN for no samples.
pub fn catmull_rom(samples: &[f64], pos: f64) -> f64 {
    let n = samples.len();
    if n == 0 {
        return f64::NAN;
    }
    let (i, u) = match locate(n, pos) {
        Ok(iu) => iu,
        Err(k) => return samples[k],
    };
    let at = |j: isize| samples[j.clamp(0, n as isize - 1) as usize];
    let i = i as isize;
    let (p0, p1, p2, p3) = (at(i - 1), at(i), at(i + 1), at(i + 2));
    // Horner form.
    let a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
    let b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
    let c = -0.5 * p0 + 0.5 * p2;
    ((a * u + b) * u + c) * u + p1
}

/// Linear interpolation of `samples` at fractional position `pos`, ends held.
pub fn linear(samples: &[f64], pos: f64) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    match locate(samples.len(), pos) {
        Ok((i, u)) => samples[i] + u * (samples[i + 1] - samples[i]),
        Err(k) => samples[k],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catmull_rom_is_exact_for_quadratics_and_holds_the_ends() {
        let x: Vec<f64> = (0..10)
            .map(|i| 0.5 * (i * i) as f64 - 3.0 * i as f64)
            .collect();
        for pos in [1.25, 3.5, 7.9] {
            let want = 0.5 * pos * pos - 3.0 * pos;
            assert!((catmull_rom(&x, pos) - want).abs() < 1e-12, "{pos}");
        }
        assert_eq!(catmull_rom(&x, -2.0), x[0]);
        assert_eq!(catmull_rom(&x, 20.0), x[9]);
        assert_eq!(catmull_rom(&x, 4.0), x[4]);
        assert!(catmull_rom(&[], 1.0).is_nan());
    }

    #[test]
    fn sinusoid_error_at_twelve_samples_per_period() {
        let k = std::f64::consts::TAU / 12.0;
        let x: Vec<f64> = (0..200).map(|i| (k * i as f64).sin()).collect();
        let worst = (200..1800)
            .map(|j| {
                let p = j as f64 * 0.0917;
                (catmull_rom(&x, p) - (k * p).sin()).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 2.5e-3, "{worst}");
        assert!((linear(&x, 2.5) - 0.5 * (x[2] + x[3])).abs() < 1e-15);
    }
}
