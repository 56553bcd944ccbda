//! The measurement band-pass: Butterworth (default) or FFT brick-wall, zero phase.
//!
//! Butterworth: an order-n high-pass at the band's low edge cascaded with an order-n low-pass
//! at its high edge (n = `filter.order`, 4 by default: four biquad sections in all), run
//! forward and then backward. The backward pass cancels the phase and squares the amplitude
//! response, so at each band edge the complete filter has amplitude |H|^2 = 1/2 (-6 dB) and
//! power gain |H|^4 = 1/4.
//!
//! Edges: before filtering, the signal's mean is removed (the high-pass would remove it anyway;
//! doing it first keeps an offset's start-up step out) and the signal is extended at each end by
//! its odd reflection (`2 x[0] - x[k]`) over 3 (2 S + 1) samples for S sections (as scipy's
//! `sosfiltfilt`), so it starts and ends without a step. Both are linear operations, so the
//! filter is linear. The pipeline also gives every sequence `filter.margin_s` of real data on
//! each side.
//!
//! Sample rate: [`BandFilter::power_gain`] has no sample-rate argument, so a [`BandPass`] is
//! designed at a *design rate* (2048 Hz unless built with [`BandPass::with_design_rate`]) and
//! `power_gain` is the exact digital response at that rate. [`BandPass::power_gain_at`] gives it
//! at any other rate. [`BandFilter::apply`] redesigns the sections for the rate it is given when
//! that differs from the design rate.
//!
//! FFT brick-wall: the whole signal is transformed (real FFT), every bin outside
//! [lo, hi] is zeroed, and it is transformed back. Power gain 1 inside the band, 0 outside.
//! It treats the signal as periodic, so its edges need the margins even more.

use super::butterworth::{cascade_gain_sq, check_order, filtfilt, filtfilt_lanes, sections};
use super::{Band, BandFilter, SignalError};
use biquad::Coefficients;
use bogieval_core::config::{FilterConfig, FilterKind};
use rustfft::num_complex::Complex;

/// Sample rate a [`BandPass`] is designed at unless told otherwise, Hz (the paper's logger).
pub const DEFAULT_DESIGN_RATE_HZ: f64 = 2048.0;

/// Check a band against a sample rate: finite, 0 < lo < hi < fs/2.
pub fn check_band(band: Band, sample_rate_hz: f64) -> Result<(), SignalError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(SignalError::BadSampleRate { sample_rate_hz });
    }
    let Band { lo_hz, hi_hz } = band;
    if !(lo_hz.is_finite() && hi_hz.is_finite() && lo_hz > 0.0 && lo_hz < hi_hz) {
        return Err(SignalError::BadBand { lo_hz, hi_hz });
    }
    let nyquist_hz = 0.5 * sample_rate_hz;
    if hi_hz >= nyquist_hz {
        return Err(SignalError::BandOutsideNyquist {
            lo_hz,
            hi_hz,
            sample_rate_hz,
            nyquist_hz,
        });
    }
    Ok(())
}

/// The measurement band-pass filter for one band (see the module docs).
#[derive(Debug, Clone)]
pub struct BandPass {
    band: Band,
    kind: FilterKind,
    order: usize,
    design_rate_hz: f64,
    /// High-pass sections then low-pass sections at the design rate (empty for FFT).
    sections: Vec<Coefficients<f64>>,
}

impl BandPass {
    /// The filter `cfg` describes (kind, order) for `band`, designed at
    /// [`DEFAULT_DESIGN_RATE_HZ`].
    pub fn new(band: Band, cfg: &FilterConfig) -> Result<BandPass, SignalError> {
        BandPass::with_design_rate(band, cfg, DEFAULT_DESIGN_RATE_HZ)
    }

    /// The filter `cfg` describes for `band`, designed at `design_rate_hz` (the rate
    /// [`BandFilter::power_gain`] refers to and the rate `apply` needs no redesign for).
    pub fn with_design_rate(
        band: Band,
        cfg: &FilterConfig,
        design_rate_hz: f64,
    ) -> Result<BandPass, SignalError> {
        check_band(band, design_rate_hz)?;
        let sections = match cfg.kind {
            FilterKind::Butterworth => {
                check_order(cfg.order)?;
                design(band, cfg.order, design_rate_hz)
            }
            FilterKind::Fft => Vec::new(),
        };
        Ok(BandPass {
            band,
            kind: cfg.kind,
            order: cfg.order,
            design_rate_hz,
            sections,
        })
    }

    /// The Butterworth sections for `sample_rate_hz`: the stored ones at the design rate,
    /// designed afresh at any other rate.
    fn sections_at(&self, sample_rate_hz: f64) -> std::borrow::Cow<'_, [Coefficients<f64>]> {
        if sample_rate_hz == self.design_rate_hz {
            std::borrow::Cow::Borrowed(&self.sections)
        } else {
            std::borrow::Cow::Owned(design(self.band, self.order, sample_rate_hz))
        }
    }

    /// The rate the filter was designed at, Hz.
    pub fn design_rate_hz(&self) -> f64 {
        self.design_rate_hz
    }

    /// Butterworth or FFT.
    pub fn kind(&self) -> FilterKind {
        self.kind
    }

    /// Power gain of the complete zero-phase filter at `f_hz` when run at `sample_rate_hz`.
    pub fn power_gain_at(&self, f_hz: f64, sample_rate_hz: f64) -> Result<f64, SignalError> {
        check_band(self.band, sample_rate_hz)?;
        Ok(match self.kind {
            FilterKind::Fft => self.brick_wall_gain(f_hz),
            FilterKind::Butterworth if sample_rate_hz == self.design_rate_hz => {
                cascade_gain_sq(&self.sections, f_hz, sample_rate_hz).powi(2)
            }
            FilterKind::Butterworth => {
                let s = design(self.band, self.order, sample_rate_hz);
                cascade_gain_sq(&s, f_hz, sample_rate_hz).powi(2)
            }
        })
    }

    /// Filter `x`, sampled at `sample_rate_hz`, in place with zero phase; an error when the band
    /// does not fit that rate (then `x` is left as it was).
    pub fn try_apply(&self, x: &mut [f64], sample_rate_hz: f64) -> Result<(), SignalError> {
        check_band(self.band, sample_rate_hz)?;
        if x.is_empty() {
            return Ok(());
        }
        match self.kind {
            FilterKind::Fft => brick_wall(self.band, x, sample_rate_hz),
            FilterKind::Butterworth => {
                let s = self.sections_at(sample_rate_hz);
                let pad = self.pad_len(x.len(), s.len());
                let mut ext = odd_extension(x, pad);
                filtfilt(&s, &mut ext);
                x.copy_from_slice(&ext[pad..pad + x.len()]);
            }
        }
        Ok(())
    }

    /// [`BandPass::try_apply`] on `L` signals at once, interleaved (`x[i][lane]`, e.g. the four
    /// channels of a sequence); each lane comes out exactly as `try_apply` would give it.
    pub fn try_apply_lanes<const L: usize>(
        &self,
        x: &mut [[f64; L]],
        sample_rate_hz: f64,
    ) -> Result<(), SignalError> {
        check_band(self.band, sample_rate_hz)?;
        if x.is_empty() {
            return Ok(());
        }
        match self.kind {
            FilterKind::Fft => {
                let mut lane = vec![0.0; x.len()];
                for l in 0..L {
                    lane.iter_mut().zip(x.iter()).for_each(|(d, s)| *d = s[l]);
                    brick_wall(self.band, &mut lane, sample_rate_hz);
                    x.iter_mut().zip(&lane).for_each(|(d, s)| d[l] = *s);
                }
            }
            FilterKind::Butterworth => {
                let s = self.sections_at(sample_rate_hz);
                let pad = self.pad_len(x.len(), s.len());
                let mut ext = odd_extension_lanes(x, pad);
                filtfilt_lanes(&s, &mut ext);
                x.copy_from_slice(&ext[pad..pad + x.len()]);
            }
        }
        Ok(())
    }

    /// Samples of odd reflection added at each end: 3 (2 S + 1) for S sections (scipy's
    /// `sosfiltfilt` default; 27 for order 4), at most n - 1. A longer reflection (one period
    /// of the low edge was tried) costs a quarter more work and measured no better at an edge
    /// without margin (worst RMS error 1.2% against 0.6% with the short pad, tests/segment_measure.rs).
    fn pad_len(&self, n: usize, sections: usize) -> usize {
        (3 * (2 * sections + 1)).min(n - 1)
    }

    fn brick_wall_gain(&self, f_hz: f64) -> f64 {
        let f = f_hz.abs();
        if f >= self.band.lo_hz && f <= self.band.hi_hz {
            1.0
        } else {
            0.0
        }
    }
}

impl BandFilter for BandPass {
    fn band(&self) -> Band {
        self.band
    }

    /// Power gain at the design rate ([`BandPass::design_rate_hz`]).
    fn power_gain(&self, f_hz: f64) -> f64 {
        match self.kind {
            FilterKind::Fft => self.brick_wall_gain(f_hz),
            FilterKind::Butterworth => {
                cascade_gain_sq(&self.sections, f_hz, self.design_rate_hz).powi(2)
            }
        }
    }

    /// As [`BandPass::try_apply`]; when the band does not fit `sample_rate_hz` the output is
    /// all NaN, so no RMS computed from it can pass for a number (call `try_apply` to get the
    /// error instead).
    fn apply(&self, x: &mut [f64], sample_rate_hz: f64) {
        if self.try_apply(x, sample_rate_hz).is_err() {
            x.fill(f64::NAN);
        }
    }
}

/// A zero-phase Butterworth high-pass of order `order` at `corner_hz` over `x` (sampled at
/// `sample_rate_hz`), in place: the high-pass half of [`BandPass`], with the same mean removal,
/// odd-reflection padding and forward-backward run, so its amplitude is
/// `1 / (1 + (corner / f)^(2 order))` (-6 dB at the corner). For signals that must keep all
/// their content above a corner, e.g. before integrating an acceleration.
pub fn high_pass_zero_phase(
    x: &mut [f64],
    corner_hz: f64,
    order: usize,
    sample_rate_hz: f64,
) -> Result<(), SignalError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(SignalError::BadSampleRate { sample_rate_hz });
    }
    let nyquist_hz = 0.5 * sample_rate_hz;
    if !(corner_hz.is_finite() && corner_hz > 0.0 && corner_hz < nyquist_hz) {
        return Err(SignalError::BandOutsideNyquist {
            lo_hz: corner_hz,
            hi_hz: corner_hz,
            sample_rate_hz,
            nyquist_hz,
        });
    }
    check_order(order)?;
    if x.is_empty() {
        return Ok(());
    }
    let s = sections(true, order, corner_hz, sample_rate_hz);
    let pad = (3 * (2 * s.len() + 1)).min(x.len() - 1);
    let mut ext = odd_extension(x, pad);
    filtfilt(&s, &mut ext);
    x.copy_from_slice(&ext[pad..pad + x.len()]);
    Ok(())
}

/// High-pass sections at the low edge followed by low-pass sections at the high edge.
fn design(band: Band, order: usize, fs: f64) -> Vec<Coefficients<f64>> {
    let mut s = sections(true, order, band.lo_hz, fs);
    s.extend(sections(false, order, band.hi_hz, fs));
    s
}

/// `x` minus its mean, extended by `pad` samples of odd reflection at each end.
fn odd_extension(x: &[f64], pad: usize) -> Vec<f64> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let (first, last) = (x[0] - mean, x[n - 1] - mean);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|k| 2.0 * first - (x[k] - mean)));
    ext.extend(x.iter().map(|v| v - mean));
    ext.extend((1..=pad).map(|k| 2.0 * last - (x[n - 1 - k] - mean)));
    ext
}

/// [`odd_extension`] lane by lane.
fn odd_extension_lanes<const L: usize>(x: &[[f64; L]], pad: usize) -> Vec<[f64; L]> {
    let n = x.len();
    let mut mean = [0.0; L];
    for v in x {
        for l in 0..L {
            mean[l] += v[l];
        }
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);
    let centred = |i: usize| -> [f64; L] { std::array::from_fn(|l| x[i][l] - mean[l]) };
    let (first, last) = (centred(0), centred(n - 1));
    let reflect =
        |edge: [f64; L], v: [f64; L]| -> [f64; L] { std::array::from_fn(|l| 2.0 * edge[l] - v[l]) };
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|k| reflect(first, centred(k))));
    ext.extend((0..n).map(centred));
    ext.extend((1..=pad).map(|k| reflect(last, centred(n - 1 - k))));
    ext
}

/// Zero every FFT bin of `x` outside the band (a periodic, ideal band-pass).
fn brick_wall(band: Band, x: &mut [f64], fs: f64) {
    let n = x.len();
    let fwd = super::plans::forward(n);
    let inv = super::plans::inverse(n);
    let mut spec = fwd.make_output_vec();
    fwd.process(x, &mut spec)
        .expect("buffers sized by the planner");
    let df = fs / n as f64;
    for (k, c) in spec.iter_mut().enumerate() {
        let f = k as f64 * df;
        if f < band.lo_hz || f > band.hi_hz {
            *c = Complex::new(0.0, 0.0);
        }
    }
    // The DC bin is always zeroed (lo > 0); the Nyquist bin of an even length too (hi < fs/2).
    inv.process(&mut spec, x)
        .expect("buffers sized by the planner, DC and Nyquist bins real");
    let scale = 1.0 / n as f64;
    x.iter_mut().for_each(|v| *v *= scale);
}
