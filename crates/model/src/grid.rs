//! Fast evaluation of a cosine series on a uniform wavenumber grid,
//! `S(x) = Re sum_k c_k exp(i Omega_k x)` with `Omega_k = omega0 + k d_omega`, `k = 0..N`.
//!
//! Two FFT evaluators, both exact up to rounding (no interpolation):
//! - `PeriodicGrid`: without the carrier `exp(i omega0 x)` the sum is periodic in
//!   `P = 2 pi / d_omega`; one inverse FFT of size `M` (a power of two) gives it on the grid
//!   `x_j = j P / M` for every period at once. Used for the peak search of eq. 5, where the
//!   grid spacing is ours to choose.
//! - [`sample_uniform`]: any start and spacing, by the chirp-z transform (Bluestein's
//!   identity `k j = (k^2 + j^2 - (j - k)^2) / 2` turns the sum into a convolution), done in
//!   blocks of a few thousand points so the FFTs stay small and cache-resident.
//!
//! [`direct_sum`] is the slow obvious reference the tests hold both against.

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// The slow reference: `sum_k amp_k cos(Omega_k x + phase_k)`.
pub fn direct_sum(omega0: f64, d_omega: f64, amp: &[f64], phase: &[f64], x: f64) -> f64 {
    amp.iter()
        .zip(phase)
        .enumerate()
        .map(|(k, (&u, &p))| u * ((omega0 + k as f64 * d_omega) * x + p).cos())
        .sum()
}

/// FFT of size `m` over one period `2 pi / d_omega` of the carrier-free sum.
#[derive(Clone)]
pub struct PeriodicGrid {
    m: usize,
    /// Grid spacing `P / m`, m.
    pub h: f64,
    fft: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for PeriodicGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PeriodicGrid")
            .field("m", &self.m)
            .field("h", &self.h)
            .finish()
    }
}

impl PeriodicGrid {
    /// A grid with spacing at most `dx_max_m` holding at least `n_components` points.
    pub fn new(d_omega: f64, n_components: usize, dx_max_m: f64) -> PeriodicGrid {
        let period = std::f64::consts::TAU / d_omega;
        let want = ((period / dx_max_m).ceil() as usize).max(n_components);
        let m = want.next_power_of_two();
        let fft = FftPlanner::new().plan_fft_inverse(m);
        PeriodicGrid {
            m,
            h: period / m as f64,
            fft,
        }
    }

    /// `Q_j = sum_k c_k exp(i k d_omega x_j)` for `x_j = j h`, `j = 0..m` (one period).
    pub fn carrier_free(&self, coef: &[Complex64]) -> Vec<Complex64> {
        let mut buf = vec![Complex64::new(0.0, 0.0); self.m];
        buf[..coef.len()].copy_from_slice(coef);
        self.fft.process(&mut buf);
        buf
    }
}

/// `S(x0 + j dx)` for `j = 0..n` by the blocked chirp-z transform.
pub fn sample_uniform(
    omega0: f64,
    d_omega: f64,
    coef: &[Complex64],
    x0: f64,
    dx: f64,
    n: usize,
) -> Vec<f64> {
    let nc = coef.len();
    let mut out = vec![0.0; n];
    if n == 0 || nc == 0 {
        return out;
    }
    // FFT length F >= block + nc - 1; blocks of about 8 k points unless the job is smaller.
    let f_len = (n + nc - 1).min(8192.max(4 * nc)).next_power_of_two();
    let block = f_len - nc + 1;
    let theta = d_omega * dx;
    let chirp = |m: f64| Complex64::from_polar(1.0, 0.5 * theta * m * m);

    let mut planner = FftPlanner::new();
    let fwd = planner.plan_fft_forward(f_len);
    let inv = planner.plan_fft_inverse(f_len);
    let mut scratch = vec![
        Complex64::new(0.0, 0.0);
        fwd.get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len())
    ];

    // Kernel b_m = z^{-m^2/2} for m = -(nc-1)..block-1, wrapped; its FFT, scaled by 1/F.
    let mut bhat = vec![Complex64::new(0.0, 0.0); f_len];
    for (m, b) in bhat.iter_mut().enumerate().take(block) {
        *b = chirp(m as f64).conj();
    }
    for m in 1..nc {
        bhat[f_len - m] = chirp(m as f64).conj();
    }
    fwd.process_with_scratch(&mut bhat, &mut scratch);
    let scale = 1.0 / f_len as f64;
    bhat.iter_mut().for_each(|b| *b *= scale);

    // Pre- and post-multipliers, the same for every block.
    let pre: Vec<Complex64> = (0..nc).map(|k| chirp(k as f64)).collect();
    let post: Vec<Complex64> = (0..block)
        .map(|j| {
            let jf = j as f64;
            Complex64::from_polar(1.0, 0.5 * theta * jf * jf + omega0 * jf * dx)
        })
        .collect();

    let mut buf = vec![Complex64::new(0.0, 0.0); f_len];
    let mut j0 = 0;
    while j0 < n {
        let xs = x0 + j0 as f64 * dx;
        // c_k exp(i Omega_k xs) z^{k^2/2}; exp(i k d_omega xs) by recurrence (nc steps).
        let step = Complex64::from_polar(1.0, d_omega * xs);
        let mut rot = Complex64::from_polar(1.0, omega0 * xs);
        for k in 0..nc {
            buf[k] = coef[k] * rot * pre[k];
            rot *= step;
        }
        buf[nc..]
            .iter_mut()
            .for_each(|b| *b = Complex64::new(0.0, 0.0));
        fwd.process_with_scratch(&mut buf, &mut scratch);
        buf.iter_mut().zip(&bhat).for_each(|(a, b)| *a *= b);
        inv.process_with_scratch(&mut buf, &mut scratch);
        let len = block.min(n - j0);
        for j in 0..len {
            out[j0 + j] = (post[j] * buf[j]).re;
        }
        j0 += len;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(n: usize) -> (Vec<f64>, Vec<f64>, Vec<Complex64>) {
        let amp: Vec<f64> = (0..n).map(|k| 1.0 / (1.0 + k as f64)).collect();
        let phase: Vec<f64> = (0..n).map(|k| (k as f64 * 1.7).sin() * 3.0).collect();
        let coef = amp
            .iter()
            .zip(&phase)
            .map(|(&a, &p)| Complex64::from_polar(a, p))
            .collect();
        (amp, phase, coef)
    }

    #[test]
    fn chirp_z_equals_direct_sum_across_blocks() {
        let (amp, phase, coef) = series(37);
        let (o0, dom, x0, dx) = (0.05, 0.0213, -3.3, 0.0173);
        // Several blocks: 37 components -> F = 8192, block 8156.
        let n = 20_000;
        let fast = sample_uniform(o0, dom, &coef, x0, dx, n);
        for j in (0..n).step_by(997).chain([n - 1]) {
            let x = x0 + j as f64 * dx;
            let slow = direct_sum(o0, dom, &amp, &phase, x);
            assert!(
                (fast[j] - slow).abs() < 1e-10,
                "j {j}: {} vs {slow}",
                fast[j]
            );
        }
    }

    #[test]
    fn short_request_uses_small_fft() {
        let (amp, phase, coef) = series(5);
        let fast = sample_uniform(1.0, 0.1, &coef, 0.5, 0.3, 3);
        for (j, v) in fast.iter().enumerate() {
            let slow = direct_sum(1.0, 0.1, &amp, &phase, 0.5 + 0.3 * j as f64);
            assert!((v - slow).abs() < 1e-12);
        }
    }

    #[test]
    fn periodic_grid_equals_direct_sum() {
        let (amp, phase, coef) = series(50);
        let (o0, dom) = (0.0523, 0.00683);
        let g = PeriodicGrid::new(dom, 50, 0.06);
        let q = g.carrier_free(&coef);
        for j in [0usize, 1, 777, 16_000, 30_000] {
            let x = j as f64 * g.h;
            let v = (Complex64::from_polar(1.0, o0 * x) * q[j % q.len()]).re;
            let slow = direct_sum(o0, dom, &amp, &phase, x);
            assert!((v - slow).abs() < 1e-9, "j {j}: {v} vs {slow}");
        }
    }
}
