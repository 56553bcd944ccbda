//! Band-limited resampling of one channel to a lower rate, for recordings whose channels were
//! logged at different rates (see [`super`] for which rate they meet at).
//!
//! Design. Output sample `k` is the input evaluated at its time through a lowpass: with the
//! output at time `t_k` falling at input position `p_k` (in input samples),
//! `y_k = sum_n x_n h(n - p_k)`, where `h` is a windowed sinc (Kaiser window):
//!
//! - passband edge [`PASS_EDGE`] x the output rate, stopband edge [`STOP_EDGE`] x the output
//!   rate (its Nyquist frequency, so nothing above it folds back at all), cutoff half way;
//! - [`ATTENUATION_DB`] = 100 dB, so the passband ripple and the stopband gain are both at most
//!   [`RIPPLE`] = 1e-5 (Kaiser's formulas, beta = 0.1102 (A - 8.7) and length
//!   (A - 7.95) / (14.36 transition) samples, applied at A = 112 dB for margin, see
//!   `DESIGN_DB`). At an output rate of 2048 Hz that is flat within 1e-5 up to 512 Hz and
//!   100 dB down from 1024 Hz; the filter spans 29 output samples (14.1 ms), whatever the
//!   input rate;
//! - zero phase: `h` is symmetric about `p_k`, so no channel is delayed against another.
//!
//! What it does to the measurement: the band of interest is V / 3 m to V / 120 m; its top is
//! 32 Hz at 350 km/h, far below the passband edge of any rate a logger uses (0.25 x 1000 Hz =
//! 250 Hz), so the in-band signal passes with gain 1 +- 1e-5 (RMS change below 1e-5) at any
//! train speed, and content above the new Nyquist frequency is removed before it can alias
//! into the band (at most 1e-5 of its amplitude is left).
//!
//! The kernel is tabulated at `phases` fractional positions per input sample (each row scaled to
//! sum exactly 1, so a constant, such as gravity on a DC-coupled sensor, passes unchanged) and
//! interpolated linearly between rows; with `phases x ratio >= 1024` the interpolation changes
//! the gain by less than 3e-7 at the passband edge. A NaN (a gap) inside the filter's span gives
//! a NaN output: gaps widen by half the span on each side, and so do their flags.
//!
//! Output times are computed from the output index (`p_k = p_0 + k ratio`), never accumulated,
//! so the result does not depend on how the input arrives in pieces.

use std::f64::consts::PI;
use std::sync::Arc;

/// Passband edge, as a fraction of the output rate.
pub const PASS_EDGE: f64 = 0.25;
/// Stopband edge, as a fraction of the output rate (its Nyquist frequency).
pub const STOP_EDGE: f64 = 0.5;
/// Stopband attenuation, dB.
pub const ATTENUATION_DB: f64 = 100.0;
/// Passband ripple and stopband gain, amplitude: 10^(-100/20).
pub const RIPPLE: f64 = 1e-5;

/// The attenuation the kernel is designed for, dB: 12 dB beyond [`ATTENUATION_DB`], because
/// scaling each row to sum exactly 1 moves the whole passband by up to the design ripple, and
/// a kernel of few taps (rates close to each other) sampled at a fractional position strays
/// from the continuous design by as much again; at 112 dB the passband stays within 5e-6 of
/// 1 (measured, `tests/ingest_resample.rs`).
const DESIGN_DB: f64 = ATTENUATION_DB + 12.0;

/// Modified Bessel function of the first kind, order 0 (power series; x up to about 30).
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let (mut term, mut sum, mut k) = (1.0f64, 1.0f64, 1.0f64);
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// The tabulated anti-alias kernel for one rate ratio.
#[derive(Debug, Clone)]
pub struct Kernel {
    /// Input rate / output rate (at least 1).
    ratio: f64,
    /// Half the kernel's span, input samples.
    half: f64,
    /// Taps per side: row tap `j` (of `2 m`) multiplies input `floor(p) - (m - 1) + j`.
    m: usize,
    /// Rows per input sample.
    phases: usize,
    /// `phases + 1` rows of `2 m` weights, row `i` for the fractional position `i / phases`.
    rows: Vec<f64>,
}

impl Kernel {
    /// The kernel that takes a signal at `fs_in` Hz to `fs_out` Hz (`fs_out <= fs_in`).
    pub fn design(fs_in: f64, fs_out: f64) -> Kernel {
        let ratio = fs_in / fs_out;
        assert!(
            ratio.is_finite() && ratio >= 1.0 - 1e-12,
            "resampling only lowers the rate ({fs_in} Hz to {fs_out} Hz)"
        );
        let ratio = ratio.max(1.0);
        // Frequencies in cycles per input sample.
        let fc = 0.5 * (PASS_EDGE + STOP_EDGE) / ratio;
        let width = (STOP_EDGE - PASS_EDGE) / ratio;
        let a = DESIGN_DB;
        let beta = 0.1102 * (a - 8.7);
        let half = 0.5 * (a - 7.95) / (14.36 * width);
        let m = half.ceil() as usize;
        let phases = ((1024.0 / ratio).ceil() as usize).max(16);
        let i0_beta = bessel_i0(beta);
        let taps = 2 * m;
        let mut rows = vec![0.0; (phases + 1) * taps];
        for (i, row) in rows.chunks_exact_mut(taps).enumerate() {
            let phi = i as f64 / phases as f64;
            for (j, w) in row.iter_mut().enumerate() {
                let tau = j as f64 - (m as f64 - 1.0) - phi;
                *w = if tau.abs() < half {
                    let r = tau / half;
                    let window = bessel_i0(beta * (1.0 - r * r).sqrt()) / i0_beta;
                    let x = 2.0 * fc * tau;
                    let sinc = if x.abs() < 1e-12 {
                        1.0
                    } else {
                        (PI * x).sin() / (PI * x)
                    };
                    2.0 * fc * sinc * window
                } else {
                    0.0
                };
            }
            let s: f64 = row.iter().sum();
            row.iter_mut().for_each(|w| *w /= s);
        }
        Kernel {
            ratio,
            half,
            m,
            phases,
            rows,
        }
    }

    /// Input rate / output rate.
    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// Half the kernel's span, in input samples.
    pub fn half_span_in(&self) -> f64 {
        self.half
    }

    /// Taps per output sample.
    pub fn taps(&self) -> usize {
        2 * self.m
    }

    /// Input samples needed before a position: the first tap of position `p` is input
    /// `floor(p) - lookback()`.
    pub fn lookback(&self) -> usize {
        self.m - 1
    }

    /// The interpolated weights for fractional position `frac` (in [0, 1)): a row and the
    /// weight of the next one.
    fn rows_at(&self, frac: f64) -> (&[f64], &[f64], f64) {
        let t = frac * self.phases as f64;
        let i = (t as usize).min(self.phases - 1);
        let a = t - i as f64;
        let taps = self.taps();
        (
            &self.rows[i * taps..(i + 1) * taps],
            &self.rows[(i + 1) * taps..(i + 2) * taps],
            a,
        )
    }

    /// The output at fractional position `frac`, from the `taps()` inputs starting at `x[0]`
    /// (input `floor(p) - lookback()`).
    pub fn eval(&self, x: &[f32], frac: f64) -> f64 {
        let (r0, r1, a) = self.rows_at(frac);
        let x = &x[..r0.len()];
        // Four lanes each, so the sums vectorise.
        let (mut s0, mut s1) = ([0.0f64; 4], [0.0f64; 4]);
        let (xc, r0c, r1c) = (x.chunks_exact(4), r0.chunks_exact(4), r1.chunks_exact(4));
        let (xt, r0t, r1t) = (xc.remainder(), r0c.remainder(), r1c.remainder());
        for ((xv, w0), w1) in xc.zip(r0c).zip(r1c) {
            for l in 0..4 {
                let v = f64::from(xv[l]);
                s0[l] += v * w0[l];
                s1[l] += v * w1[l];
            }
        }
        let (mut t0, mut t1) = (s0.iter().sum::<f64>(), s1.iter().sum::<f64>());
        for ((&v, &w0), &w1) in xt.iter().zip(r0t).zip(r1t) {
            t0 += f64::from(v) * w0;
            t1 += f64::from(v) * w1;
        }
        t0 + a * (t1 - t0)
    }

    /// The kernel's gain at `f_hz` for an input at `fs_in` Hz and an output falling at
    /// fractional position `frac`: |sum_j w_j exp(-i 2 pi f tau_j)| with the interpolated
    /// weights, i.e. the design as it is applied (tests hold it to the specification).
    pub fn gain(&self, f_hz: f64, fs_in: f64, frac: f64) -> f64 {
        let (r0, r1, a) = self.rows_at(frac);
        let (mut re, mut im) = (0.0, 0.0);
        for (j, (&w0, &w1)) in r0.iter().zip(r1).enumerate() {
            let w = w0 + a * (w1 - w0);
            let tau = j as f64 - (self.m as f64 - 1.0) - frac;
            let ph = -2.0 * PI * f_hz / fs_in * tau;
            re += w * ph.cos();
            im += w * ph.sin();
        }
        re.hypot(im)
    }
}

/// One channel being resampled as its samples arrive.
#[derive(Debug)]
pub struct Resampler {
    kernel: Arc<Kernel>,
    /// Input position (input samples from the channel's first sample) of output 0.
    p0: f64,
    /// Inputs from index `in_base` on that later outputs still need.
    input: Vec<f32>,
    in_base: usize,
    /// Outputs from index `out_base` on, not yet handed out.
    out: Vec<f32>,
    out_base: usize,
    /// |x| at or above this is clipping (m/s^2): found here, at the input rate, since the
    /// filter would round a clipped plateau off.
    clip: f32,
    clip_open: Option<usize>,
    /// Runs of clipped input samples, `[start, end)` input indices, not yet taken.
    clip_runs: Vec<(usize, usize)>,
}

impl Resampler {
    /// A resampler whose output 0 falls at input position `p0` (at least
    /// `kernel.lookback()`, so its first tap exists).
    pub fn new(kernel: Arc<Kernel>, p0: f64, clip_mps2: f64) -> Resampler {
        debug_assert!(p0 >= kernel.lookback() as f64);
        Resampler {
            kernel,
            p0,
            input: Vec::new(),
            in_base: 0,
            out: Vec::new(),
            out_base: 0,
            clip: clip_mps2 as f32,
            clip_open: None,
            clip_runs: Vec::new(),
        }
    }

    /// Input position of output `k`.
    fn position(&self, k: usize) -> f64 {
        self.p0 + k as f64 * self.kernel.ratio
    }

    /// Outputs made so far, those handed out included.
    pub fn total_len(&self) -> usize {
        self.out_base + self.out.len()
    }

    /// Take the next input samples (the channel's, in order) and make every output they
    /// complete.
    pub fn push(&mut self, x: &[f32]) {
        let first = self.in_base + self.input.len();
        for (i, &v) in x.iter().enumerate() {
            let clipped = v.abs() >= self.clip;
            match (clipped, self.clip_open) {
                (true, None) => self.clip_open = Some(first + i),
                (false, Some(a)) => {
                    if a < first + i {
                        self.clip_runs.push((a, first + i));
                    }
                    self.clip_open = None;
                }
                _ => {}
            }
        }
        self.input.extend_from_slice(x);
        let end = self.in_base + self.input.len();
        let (back, taps) = (self.kernel.lookback(), self.kernel.taps());
        loop {
            let p = self.position(self.total_len());
            let i = p.floor() as usize;
            if i + taps - back > end {
                break;
            }
            let from = i - back - self.in_base;
            let y = self.kernel.eval(&self.input[from..], p - i as f64);
            self.out.push(y as f32);
        }
        // Forget the inputs no later output needs, in large steps.
        let need = (self.position(self.total_len()).floor() as usize).saturating_sub(back);
        let drop = need.saturating_sub(self.in_base).min(self.input.len());
        if drop >= 1 << 14 && drop >= self.input.len() / 2 {
            self.input.drain(..drop);
            self.in_base += drop;
        }
    }

    /// The held outputs before index `upto` (of the whole channel).
    pub fn front(&self, upto: usize) -> &[f32] {
        let k = upto.saturating_sub(self.out_base).min(self.out.len());
        &self.out[..k]
    }

    /// Forget the held outputs before index `upto`.
    pub fn forget_front(&mut self, upto: usize) {
        let k = upto.saturating_sub(self.out_base).min(self.out.len());
        self.out.drain(..k);
        self.out_base += k;
    }

    /// The clipped runs found since the last call (input indices `[start, end)`); a run still
    /// going on is given up to the last input and continues from there, so every clipped
    /// input is reported before the outputs it reaches are handed out.
    pub fn take_clip_runs(&mut self) -> Vec<(usize, usize)> {
        let end = self.in_base + self.input.len();
        if let Some(a) = self.clip_open
            && a < end
        {
            self.clip_runs.push((a, end));
            self.clip_open = Some(end);
        }
        std::mem::take(&mut self.clip_runs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_i0_known_values() {
        assert!((bessel_i0(0.0) - 1.0).abs() < 1e-15);
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_4).abs() < 1e-14);
        assert!((bessel_i0(10.0) - 2_815.716_628_466_254).abs() < 1e-9);
    }

    #[test]
    fn rows_sum_to_one_and_span_is_rate_independent() {
        for (fs_in, fs_out) in [(2048.0, 2000.0), (5120.0, 2048.0), (51200.0, 1000.0)] {
            let k = Kernel::design(fs_in, fs_out);
            for row in k.rows.chunks_exact(k.taps()) {
                assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            }
            // 2 x half / ratio output samples: 28.98 for 112 dB and a transition of 0.25 fs_out.
            let span_out = 2.0 * k.half_span_in() / k.ratio();
            assert!((span_out - 28.98).abs() < 0.01, "{span_out}");
        }
    }

    #[test]
    fn chunking_does_not_change_the_output() {
        let k = Arc::new(Kernel::design(5120.0, 2048.0));
        let x: Vec<f32> = (0..20_000)
            .map(|i| ((i as f32) * 0.37).sin() + 0.1 * ((i * 7 % 13) as f32))
            .collect();
        let p0 = k.lookback() as f64 + 0.3;
        let mut one = Resampler::new(k.clone(), p0, 1e9);
        one.push(&x);
        let mut many = Resampler::new(k, p0, 1e9);
        let mut at = 0;
        for step in [1, 7, 1000, 3, 20_000].iter().cycle() {
            let end = (at + step).min(x.len());
            many.push(&x[at..end]);
            at = end;
            if at == x.len() {
                break;
            }
        }
        assert_eq!(one.total_len(), many.total_len());
        assert_eq!(one.front(usize::MAX), many.front(usize::MAX));
        // Outputs end half a span before the inputs do.
        let last_t = (one.total_len() - 1) as f64 * 2.5 + p0;
        assert!(last_t + k_half(2.5) <= x.len() as f64);
    }

    fn k_half(ratio: f64) -> f64 {
        Kernel::design(2048.0 * ratio, 2048.0).half_span_in()
    }

    #[test]
    fn clipping_is_found_at_the_input_rate() {
        let k = Arc::new(Kernel::design(4096.0, 2048.0));
        let mut r = Resampler::new(k.clone(), k.lookback() as f64, 5.0);
        let mut x = vec![0.0f32; 1000];
        x[100..140].fill(5.0);
        x[990..].fill(-6.0);
        r.push(&x);
        assert_eq!(r.take_clip_runs(), vec![(100, 140), (990, 1000)]);
        r.push(&[-7.0, 0.0, 0.0]);
        assert_eq!(r.take_clip_runs(), vec![(1000, 1001)]);
        assert_eq!(r.take_clip_runs(), vec![]);
    }
}
