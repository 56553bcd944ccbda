//! Power spectral density by Welch's method.
//!
//! Convention: one-sided density in (unit)^2/Hz, so that the variance of the signal equals
//! the sum of `density * df` over all bins (df = fs / nfft), i.e. the integral of the one-sided
//! PSD over 0..fs/2. Each segment has its mean removed and is weighted by a periodic Hann
//! window; the estimate is scaled by 1 / (fs * sum w^2), the bins other than DC and Nyquist are
//! doubled to fold the negative frequencies in, and segments are averaged. This is the
//! convention of scipy's `welch(..., scaling="density", detrend="constant")`.

use super::SignalError;
use serde::{Deserialize, Serialize};

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Psd {
    /// Bin frequencies, Hz, from 0 in steps of fs / nfft.
    pub freqs_hz: Vec<f64>,
    /// One-sided density at each bin, (unit)^2/Hz.
    pub density: Vec<f64>,
}

impl Psd {
    /// Bin spacing, Hz (0 for fewer than two bins).
    pub fn df_hz(&self) -> f64 {
        match self.freqs_hz.as_slice() {
            [a, b, ..] => b - a,
            _ => 0.0,
        }
    }

    /// The variance in `lo_hz..=hi_hz`: the sum of density * df over the bins inside.
    pub fn band_power(&self, lo_hz: f64, hi_hz: f64) -> f64 {
        let df = self.df_hz();
        self.freqs_hz
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= lo_hz && **f <= hi_hz)
            .map(|(_, d)| d * df)
            .sum()
    }

    /// The same spectrum without the bins above `max_hz` (keeps reports small).
    pub fn truncated(self, max_hz: f64) -> Psd {
        let keep = self.freqs_hz.partition_point(|f| *f <= max_hz);
        // Fresh vectors of the kept length, and the full ones freed whole: a campaign keeps
        // one PSD per sequence and channel, and shrinking in place would leave each of them
        // pinning a block 16 times its size (memory then grows with the recording).
        Psd {
            freqs_hz: self.freqs_hz[..keep].to_vec(),
            density: self.density[..keep].to_vec(),
        }
    }
}

/// Welch PSD of `x` sampled at `fs_hz`: segments of `nfft` samples overlapping by the
/// fraction `overlap` (0.5 is usual), see the module docs for the scaling.
pub fn welch(x: &[f64], fs_hz: f64, nfft: usize, overlap: f64) -> Result<Psd, SignalError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(SignalError::BadSampleRate {
            sample_rate_hz: fs_hz,
        });
    }
    if nfft < 2 || x.len() < nfft || !(0.0..1.0).contains(&overlap) {
        return Err(SignalError::BadWelch {
            len: x.len(),
            nfft,
            overlap,
        });
    }
    let step = (nfft - (overlap * nfft as f64).round() as usize).max(1);
    let window = super::plans::hann(nfft);
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let fft = super::plans::forward(nfft);
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    let mut acc = vec![0.0; spec.len()];
    let mut segments = 0usize;
    let mut start = 0;
    while start + nfft <= x.len() {
        let seg = &x[start..start + nfft];
        let mean = seg.iter().sum::<f64>() / nfft as f64;
        for ((b, v), w) in buf.iter_mut().zip(seg).zip(window.iter()) {
            *b = (v - mean) * w;
        }
        fft.process(&mut buf, &mut spec)
            .expect("buffers sized by the planner");
        for (a, c) in acc.iter_mut().zip(&spec) {
            *a += c.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let scale = 1.0 / (segments as f64 * fs_hz * w2);
    let nyquist_bin = nfft.is_multiple_of(2).then_some(nfft / 2);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let one_sided = if k == 0 || Some(k) == nyquist_bin {
                1.0
            } else {
                2.0
            };
            a * scale * one_sided
        })
        .collect();
    let df = fs_hz / nfft as f64;
    let freqs_hz = (0..acc.len()).map(|k| k as f64 * df).collect();
    Ok(Psd { freqs_hz, density })
}

/// The spectral window of a [`welch`] estimate with segments of `nfft` samples: the weights
/// with which the expected estimate at a bin averages the true one-sided PSD around it,
/// `E[P(f_k)] = sum_j weight_j S(f_k + offset_j df)` (df = fs / nfft).
///
/// Offsets run over `-half_width..=half_width` bins in steps of `1 / per_bin`; the weight of
/// offset `d` is `|W(d)|^2 / (nfft sum w^2) / per_bin`, with `W` the transform of the periodic
/// Hann window at `d` bins: a sample of the continuous window (which integrates to 1 over
/// the offsets) times the step. The weights sum to 1 less the window's energy beyond
/// `half_width` bins (below 1e-4 from 4 bins on). A model spectrum compared with Welch
/// estimates goes through this first, so a resonance or a notch narrower than a few bins is
/// smoothed in both alike.
pub fn welch_window(nfft: usize, per_bin: usize, half_width: usize) -> Vec<(f64, f64)> {
    let w = super::plans::hann(nfft);
    let w2: f64 = w.iter().map(|x| x * x).sum();
    let per = per_bin.max(1);
    let span = (half_width * per) as i64;
    (-span..=span)
        .map(|j| {
            let d = j as f64 / per as f64;
            let step = std::f64::consts::TAU * d / nfft as f64;
            let (mut re, mut im) = (0.0, 0.0);
            for (n, &wn) in w.iter().enumerate() {
                let (s, c) = (step * n as f64).sin_cos();
                re += wn * c;
                im -= wn * s;
            }
            (d, (re * re + im * im) / (nfft as f64 * w2) / per as f64)
        })
        .collect()
}

/// The bin-by-bin mean of spectra on one frequency grid (e.g. a group's sequences); `None`
/// for no spectra.
pub fn average<'a>(psds: impl IntoIterator<Item = &'a Psd>) -> Result<Option<Psd>, SignalError> {
    let mut it = psds.into_iter();
    let Some(first) = it.next() else {
        return Ok(None);
    };
    let mut sum = first.density.clone();
    let mut n = 1usize;
    for p in it {
        if p.freqs_hz.len() != first.freqs_hz.len() || p.df_hz() != first.df_hz() {
            return Err(SignalError::PsdGridMismatch {
                a: first.freqs_hz.len(),
                b: p.freqs_hz.len(),
            });
        }
        sum.iter_mut().zip(&p.density).for_each(|(s, d)| *s += d);
        n += 1;
    }
    sum.iter_mut().for_each(|s| *s /= n as f64);
    Ok(Some(Psd {
        freqs_hz: first.freqs_hz.clone(),
        density: sum,
    }))
}
