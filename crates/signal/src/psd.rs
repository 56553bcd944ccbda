//! Power spectral density by Welch's method.
//!
//! Convention: one-sided density in (unit)^2/Hz, so that the variance of the signal equals
//! the sum of `density * df` over all bins (df = fs / nfft), i.e. the integral of the one-sided
//! PSD over 0..fs/2. Each segment has its mean removed and is weighted by a periodic Hann
//! window; the estimate is scaled by 1 / (fs * sum w^2), the bins other than DC and Nyquist are
//! doubled to fold the negative frequencies in, and segments are averaged. This is the
//! convention of scipy's `welch(..., scaling="density", detrend="constant")`.

use super::SignalError;
use rustfft::num_complex::Complex;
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
    let mut acc: Vec<f64> = Vec::new();
    let segments = for_each_segment([x], fs_hz, nfft, overlap, |[spec]| {
        if acc.is_empty() {
            acc = vec![0.0; spec.len()];
        }
        for (a, c) in acc.iter_mut().zip(spec) {
            *a += c.norm_sqr();
        }
    })?;
    let scale = density_scale(segments, fs_hz, nfft);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| a * scale * one_sided_factor(k, nfft))
        .collect();
    Ok(Psd {
        freqs_hz: bin_freqs(acc.len(), fs_hz, nfft),
        density,
    })
}

/// The Welch segment loop shared by the auto and cross spectra: checks the arguments, then
/// for each segment of the `L` signals (mean removed, periodic Hann window) hands the `L`
/// spectra (bins 0..=nfft/2) to `f`; returns the number of segments. The signals must be at
/// least `nfft` long; the segments run over the shortest.
pub(crate) fn for_each_segment<const L: usize>(
    xs: [&[f64]; L],
    fs_hz: f64,
    nfft: usize,
    overlap: f64,
    mut f: impl FnMut([&[Complex<f64>]; L]),
) -> Result<usize, SignalError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(SignalError::BadSampleRate {
            sample_rate_hz: fs_hz,
        });
    }
    let len = xs.iter().map(|x| x.len()).min().unwrap_or(0);
    if nfft < 2 || len < nfft || !(0.0..1.0).contains(&overlap) {
        return Err(SignalError::BadWelch { len, nfft, overlap });
    }
    let step = (nfft - (overlap * nfft as f64).round() as usize).max(1);
    let window = super::plans::hann(nfft);
    let fft = super::plans::forward(nfft);
    let mut buf = fft.make_input_vec();
    let mut specs: [Vec<Complex<f64>>; L] = std::array::from_fn(|_| fft.make_output_vec());
    let mut segments = 0usize;
    let mut start = 0;
    while start + nfft <= len {
        for (x, spec) in xs.iter().zip(specs.iter_mut()) {
            let seg = &x[start..start + nfft];
            let mean = seg.iter().sum::<f64>() / nfft as f64;
            for ((b, v), w) in buf.iter_mut().zip(seg).zip(window.iter()) {
                *b = (v - mean) * w;
            }
            fft.process(&mut buf, spec)
                .expect("buffers sized by the planner");
        }
        f(std::array::from_fn(|l| specs[l].as_slice()));
        segments += 1;
        start += step;
    }
    Ok(segments)
}

/// 1 / (segments fs sum w^2): the density scale of summed |X|^2 (periodic Hann window).
pub(crate) fn density_scale(segments: usize, fs_hz: f64, nfft: usize) -> f64 {
    let w2: f64 = super::plans::hann(nfft).iter().map(|w| w * w).sum();
    1.0 / (segments as f64 * fs_hz * w2)
}

/// 2 for the bins that fold in negative frequencies, 1 for DC and (even nfft) Nyquist.
pub(crate) fn one_sided_factor(k: usize, nfft: usize) -> f64 {
    if k == 0 || (nfft.is_multiple_of(2) && k == nfft / 2) {
        1.0
    } else {
        2.0
    }
}

/// The frequencies of `bins` bins spaced fs / nfft from 0, Hz.
pub(crate) fn bin_freqs(bins: usize, fs_hz: f64, nfft: usize) -> Vec<f64> {
    let df = fs_hz / nfft as f64;
    (0..bins).map(|k| k as f64 * df).collect()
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
