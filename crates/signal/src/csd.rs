//! Cross-spectral density by Welch's method, and what follows from it: the H1 estimate of a
//! transfer function and the coherence.
//!
//! Convention as [`super::psd`]: one-sided densities, segments with their mean removed and a
//! periodic Hann window, scaled by 1 / (fs sum w^2), bins other than DC and Nyquist doubled.
//! The cross density of input x and output y is `G_xy = 2 conj(X) Y / (fs sum w^2)` averaged
//! over segments, so for y = h * x (a linear system) `G_xy = H G_xx`.
//!
//! - H1 estimate: `H1 = G_xy / G_xx`, unbiased by noise on the output (the frame channels);
//!   noise on the input x biases it low.
//! - Coherence: `gamma^2 = |G_xy|^2 / (G_xx G_yy)`, 1 for a noise-free linear relation, lower
//!   with noise, non-linearity or other inputs. With one segment it is 1 whatever the signals,
//!   so it means something only over many segments (spectra of several sequences may be
//!   pooled with [`CrossSpectra::add`]).

use super::SignalError;
use super::psd::{bin_freqs, density_scale, for_each_segment, one_sided_factor};
use rustfft::num_complex::Complex64;

/// Welch auto and cross densities of an input x and an output y, and how many segments they
/// average.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// Bin frequencies, Hz.
    pub freqs_hz: Vec<f64>,
    /// One-sided density of x, (unit of x)^2/Hz.
    pub gxx: Vec<f64>,
    /// One-sided density of y, (unit of y)^2/Hz.
    pub gyy: Vec<f64>,
    /// One-sided cross density of x to y, (unit x)(unit y)/Hz.
    pub gxy: Vec<Complex64>,
    /// Segments averaged.
    pub segments: usize,
}

/// The Welch cross spectra of `x` (input) and `y` (output) sampled at `fs_hz`: segments of
/// `nfft` samples overlapping by the fraction `overlap`.
pub fn welch_cross(
    x: &[f64],
    y: &[f64],
    fs_hz: f64,
    nfft: usize,
    overlap: f64,
) -> Result<CrossSpectra, SignalError> {
    let bins = nfft / 2 + 1;
    let mut gxx = vec![0.0; bins];
    let mut gyy = vec![0.0; bins];
    let mut gxy = vec![Complex64::new(0.0, 0.0); bins];
    let segments = for_each_segment([x, y], fs_hz, nfft, overlap, |[sx, sy]| {
        for k in 0..bins {
            gxx[k] += sx[k].norm_sqr();
            gyy[k] += sy[k].norm_sqr();
            gxy[k] += sx[k].conj() * sy[k];
        }
    })?;
    let scale = density_scale(segments, fs_hz, nfft);
    for k in 0..bins {
        let s = scale * one_sided_factor(k, nfft);
        gxx[k] *= s;
        gyy[k] *= s;
        gxy[k] *= s;
    }
    Ok(CrossSpectra {
        freqs_hz: bin_freqs(bins, fs_hz, nfft),
        gxx,
        gyy,
        gxy,
        segments,
    })
}

impl CrossSpectra {
    /// Pool `other` (same grid) into `self`, weighting each by its number of segments: the
    /// densities of all segments of both, as one Welch estimate over them.
    pub fn add(&mut self, other: &CrossSpectra) -> Result<(), SignalError> {
        if other.freqs_hz.len() != self.freqs_hz.len() || other.freqs_hz != self.freqs_hz {
            return Err(SignalError::PsdGridMismatch {
                a: self.freqs_hz.len(),
                b: other.freqs_hz.len(),
            });
        }
        let (na, nb) = (self.segments as f64, other.segments as f64);
        let (wa, wb) = (na / (na + nb), nb / (na + nb));
        for k in 0..self.gxx.len() {
            self.gxx[k] = wa * self.gxx[k] + wb * other.gxx[k];
            self.gyy[k] = wa * self.gyy[k] + wb * other.gyy[k];
            self.gxy[k] = self.gxy[k] * wa + other.gxy[k] * wb;
        }
        self.segments += other.segments;
        Ok(())
    }

    /// The H1 transfer estimate `G_xy / G_xx` per bin (NaN where x has no power).
    pub fn h1(&self) -> Vec<Complex64> {
        self.gxy
            .iter()
            .zip(&self.gxx)
            .map(|(&g, &xx)| {
                if xx > 0.0 {
                    g / xx
                } else {
                    Complex64::new(f64::NAN, f64::NAN)
                }
            })
            .collect()
    }

    /// The coherence `|G_xy|^2 / (G_xx G_yy)` per bin, in [0, 1] (NaN where either has no
    /// power).
    pub fn coherence(&self) -> Vec<f64> {
        (0..self.gxx.len())
            .map(|k| {
                let d = self.gxx[k] * self.gyy[k];
                if d > 0.0 {
                    (self.gxy[k].norm_sqr() / d).min(1.0)
                } else {
                    f64::NAN
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::welch;

    /// A deterministic white signal (a linear congruential generator), zero mean.
    fn broadband(n: usize, _fs: f64) -> Vec<f64> {
        let mut x: u64 = 12345;
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn auto_densities_equal_welch() {
        let fs = 256.0;
        let x = broadband(8192, fs);
        let y: Vec<f64> = x.iter().map(|v| 0.5 * v).collect();
        let c = welch_cross(&x, &y, fs, 1024, 0.5).unwrap();
        let p = welch(&x, fs, 1024, 0.5).unwrap();
        for k in 0..p.density.len() {
            assert!((c.gxx[k] - p.density[k]).abs() <= 1e-12 * p.density[k].max(1e-30));
            assert!((c.gyy[k] - 0.25 * p.density[k]).abs() <= 1e-12 * p.density[k].max(1e-30));
        }
    }

    #[test]
    fn h1_recovers_a_delay_and_gain_with_unit_coherence() {
        // y[n] = 2 x[n - 3]: H = 2 exp(-i w 3 / fs).
        let fs = 256.0;
        let x = broadband(16384, fs);
        let y: Vec<f64> = (0..x.len())
            .map(|i| if i >= 3 { 2.0 * x[i - 3] } else { 0.0 })
            .collect();
        let c = welch_cross(&x, &y, fs, 1024, 0.5).unwrap();
        let h = c.h1();
        let g = c.coherence();
        for (k, &f) in c.freqs_hz.iter().enumerate() {
            if !(5.0..100.0).contains(&f) {
                continue;
            }
            let expect = Complex64::from_polar(2.0, -std::f64::consts::TAU * f * 3.0 / fs);
            assert!((h[k] - expect).norm() < 0.02, "f {f}: {} vs {expect}", h[k]);
            assert!(g[k] > 0.99, "f {f}: coherence {}", g[k]);
        }
    }

    #[test]
    fn pooling_two_halves_equals_their_segment_weighted_mean() {
        let fs = 128.0;
        let x = broadband(8192, fs);
        let y: Vec<f64> = x.iter().map(|v| v * v).collect();
        let mut a = welch_cross(&x[..4096], &y[..4096], fs, 512, 0.5).unwrap();
        let b = welch_cross(&x[4096..], &y[4096..], fs, 512, 0.0).unwrap();
        let (na, nb) = (a.segments as f64, b.segments as f64);
        let expect = (a.gxx[7] * na + b.gxx[7] * nb) / (na + nb);
        a.add(&b).unwrap();
        assert_eq!(a.segments, (na + nb) as usize);
        assert!((a.gxx[7] - expect).abs() < 1e-12 * expect);
        let other = welch_cross(&x, &y, fs, 256, 0.5).unwrap();
        assert!(a.add(&other).is_err());
    }
}
