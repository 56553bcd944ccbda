//! Exact discretisation of the 12-state model (the fast path for time series).
//!
//! Over one step `h` the input is taken as linear between its samples (first-order hold);
//! the state then advances exactly:
//! `q_{n+1} = Phi q_n + Gamma1 u_n + Gamma2 (u_{n+1} - u_n)` with `Phi = e^{A h}`,
//! `Gamma1 = int_0^h e^{A s} ds B`, `Gamma2 = int_0^h e^{A s} (h - s)/h ds B`, all read off one
//! 16 x 16 matrix exponential `exp([[A, B, 0], [0, 0, I/h], [0, 0, 0]] h)` (computed on the
//! similarity-scaled system, so its entries are of one order). Unconditionally stable.
//!
//! The axle outputs carry `2 k_H (z_w - z_r - eta) / m_w`, a small difference of large terms,
//! so the hold's interpolation error in eta is amplified (a plain 2048 Hz hold reads the axle
//! RMS about 4% low, 16384 Hz 0.07% low). Two drivers:
//! - [`simulate_series`]: input arrays at the internal rate (e.g. 16384 Hz), output every
//!   `decimation`-th sample. The `decimation` steps between outputs are folded into one lifted
//!   step (`Phi^d` and one input matrix per input sample), the result is identical to
//!   stepping one by one.
//! - [`simulate_cubic`]: input arrays at the output rate; between output samples the input is
//!   the 4-point cubic (Lagrange) interpolant, held linearly at `upsample` internal points per
//!   output step. That is exactly `simulate_series` fed with the cubic-upsampled arrays
//!   ([`upsample_cubic`]), but the interpolation is folded into the lifted step: four input
//!   samples per output step, no internal-rate arrays; and the hold is corrected for its
//!   known bias (see [`simulate_cubic`]).
//!
//! Decimation: outputs are the exact states at the output instants (sample picking, no
//! anti-alias filter). The model is linear and time-invariant and the track input is
//! band-limited to `V / lambda_min` (under 13 Hz up to 140 km/h), so the outputs carry no
//! content above it to alias except the start transient (smoothed by the fade-in) and the
//! hold residue near multiples of the internal rate, which the dynamics attenuate; the tests
//! check that the series' power above 100 Hz is negligible.

use super::system::{Mat12, Vec12};
use super::{BogieSystem, ModelError};
use bogieval_core::channel::PerChannel;
use nalgebra::{SMatrix, SVector};

type Mat16 = SMatrix<f64, 16, 16>;
type In = SMatrix<f64, 12, 2>;

/// The one-step first-order-hold discretisation.
#[derive(Debug, Clone)]
pub struct Discretization {
    /// Step, s.
    pub h: f64,
    /// e^{A h}.
    pub phi: Mat12,
    /// Input matrix on u_n: Gamma1 - Gamma2.
    pub e0: In,
    /// Input matrix on u_{n+1}: Gamma2.
    pub e1: In,
}

impl Discretization {
    /// Discretise `sys` with step `h_s` and a first-order hold of the input.
    pub fn first_order_hold(sys: &BogieSystem, h_s: f64) -> Discretization {
        // Similarity scaling: velocities divided by a frequency scale w.
        let w = (0..6)
            .map(|i| (sys.k[(i, i)] / sys.m[(i, i)]).sqrt())
            .fold(1.0, f64::max);
        let mut d = SVector::<f64, 16>::repeat(1.0);
        for i in 6..12 {
            d[i] = 1.0 / w;
        }
        let mut aug = Mat16::zeros();
        aug.fixed_view_mut::<12, 12>(0, 0).copy_from(&sys.a);
        aug.fixed_view_mut::<12, 2>(0, 12).copy_from(&sys.b);
        aug.fixed_view_mut::<2, 2>(12, 14)
            .copy_from(&(SMatrix::<f64, 2, 2>::identity() / h_s));
        let scaled = Mat16::from_fn(|i, j| aug[(i, j)] * d[j] / d[i] * h_s);
        let e = scaled.exp();
        let ex = Mat16::from_fn(|i, j| e[(i, j)] * d[i] / d[j]);
        let phi = ex.fixed_view::<12, 12>(0, 0).into_owned();
        let g1: In = ex.fixed_view::<12, 2>(0, 12).into_owned();
        let g2: In = ex.fixed_view::<12, 2>(0, 14).into_owned();
        Discretization {
            h: h_s,
            phi,
            e0: g1 - g2,
            e1: g2,
        }
    }

    /// `d` steps folded into one: `q_{n+d} = Phi^d q_n + sum_{j=0..=d} W_j u_{n+j}`.
    fn lifted(&self, d: usize) -> (Mat12, Vec<In>) {
        let mut pows = vec![Mat12::identity()];
        for i in 1..=d {
            pows.push(pows[i - 1] * self.phi);
        }
        let w = (0..=d)
            .map(|j| {
                let mut m = In::zeros();
                if j < d {
                    m += pows[d - 1 - j] * self.e0;
                }
                if j >= 1 {
                    m += pows[d - j] * self.e1;
                }
                m
            })
            .collect();
        (pows[d], w)
    }
}

fn check_inputs(
    eta1: &[f64],
    eta2: &[f64],
    rate_hz: f64,
    factor: usize,
    what: &str,
) -> Result<(), ModelError> {
    if eta1.len() != eta2.len() {
        return Err(ModelError::Input(format!(
            "eta1 has {} samples, eta2 {}: they must be sampled together",
            eta1.len(),
            eta2.len()
        )));
    }
    if eta1.is_empty() {
        return Err(ModelError::Input("no samples".into()));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(ModelError::Input(format!(
            "sample rate {rate_hz} Hz: expected > 0"
        )));
    }
    if factor == 0 {
        return Err(ModelError::Input(format!("{what} 0: expected at least 1")));
    }
    if let Some(i) = eta1.iter().chain(eta2).position(|v| !v.is_finite()) {
        return Err(ModelError::Input(format!(
            "sample {} of {} is not finite",
            i % eta1.len(),
            if i < eta1.len() { "eta1" } else { "eta2" }
        )));
    }
    Ok(())
}

/// Outputs at the states of `qs` with inputs `us` into per-channel vectors.
fn push_output(sys: &BogieSystem, out: &mut PerChannel<Vec<f64>>, q: &Vec12, u1: f64, u2: f64) {
    let y = sys.output(q, &SVector::<f64, 2>::new(u1, u2));
    out.axle1.push(y[0]);
    out.axle2.push(y[1]);
    out.frame1.push(y[2]);
    out.frame2.push(y[3]);
}

/// Time series of the four outputs (m/s^2) for inputs `eta1`, `eta2` (m) sampled at
/// `internal_rate_hz` (first-order hold between samples), starting at rest; output at every
/// `decimation`-th input sample (`0, d, 2d, ...`), so at `internal_rate_hz / decimation`.
pub fn simulate_series(
    sys: &BogieSystem,
    eta1: &[f64],
    eta2: &[f64],
    internal_rate_hz: f64,
    decimation: usize,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    check_inputs(eta1, eta2, internal_rate_hz, decimation, "decimation")?;
    let d = decimation;
    let disc = Discretization::first_order_hold(sys, 1.0 / internal_rate_hz);
    let (phid, w) = disc.lifted(d);
    let n_out = (eta1.len() - 1) / d + 1;
    let mut out = PerChannel::from_fn(|_| Vec::with_capacity(n_out));
    let mut q = Vec12::zeros();
    for i in 0..n_out {
        let n = i * d;
        push_output(sys, &mut out, &q, eta1[n], eta2[n]);
        if i + 1 < n_out {
            let mut next = phid * q;
            for (j, wj) in w.iter().enumerate() {
                next += wj * SVector::<f64, 2>::new(eta1[n + j], eta2[n + j]);
            }
            q = next;
        }
    }
    Ok(out)
}

/// 4-point Lagrange weights for the nodes -1, 0, 1, 2 at `s` in [0, 1].
pub(crate) fn cubic_weights(s: f64) -> [f64; 4] {
    [
        -s * (s - 1.0) * (s - 2.0) / 6.0,
        (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
        -(s + 1.0) * s * (s - 2.0) / 2.0,
        (s + 1.0) * s * (s - 1.0) / 6.0,
    ]
}

/// Sample `i` of `x` for the cubic stencil: held at the ends.
#[inline]
fn at(x: &[f64], i: isize) -> f64 {
    x[i.clamp(0, x.len() as isize - 1) as usize]
}

/// `x` (length n) upsampled by `factor` with the 4-point cubic interpolant (ends held):
/// `(n - 1) factor + 1` samples, the originals at every `factor`-th place.
pub fn upsample_cubic(x: &[f64], factor: usize) -> Vec<f64> {
    if x.is_empty() || factor == 0 {
        return Vec::new();
    }
    let w: Vec<[f64; 4]> = (0..factor)
        .map(|j| cubic_weights(j as f64 / factor as f64))
        .collect();
    let mut out = Vec::with_capacity((x.len() - 1) * factor + 1);
    for i in 0..x.len() as isize - 1 {
        let nodes = [at(x, i - 1), at(x, i), at(x, i + 1), at(x, i + 2)];
        for wj in &w {
            out.push(wj.iter().zip(&nodes).map(|(a, b)| a * b).sum());
        }
    }
    out.push(x[x.len() - 1]);
    out
}

/// Time series of the outputs (m/s^2) at the input's own rate `rate_hz`, for inputs sampled at
/// that rate: cubic interpolation to `upsample` internal steps per sample, first-order hold
/// between those, exact discretisation, starting at rest.
///
/// Hold correction: the linear piece between two knots lies off the smooth input by
/// `u'' t (h - t) / 2`, so a first-order hold feeds the state the input plus `h^2 u'' / 12` on
/// average (for a sinusoid `u (1 - (w h)^2 / 12)`); the quasi-static contact term turns that
/// into an axle bias of `-(2 k_H / m_w) h^2 / 12` relative (-6.6e-4 at 16384 Hz, -1.1% at
/// 4096 Hz, the same at every speed). The knots are therefore lowered by `h^2 u'' / 12`
/// (u'' of the cubic piece), which removes the bias to the next order: measured -1.2e-5 at
/// 16384 Hz, -2.2e-4 at 4096 Hz, -3.6e-3 with no upsampling at 2048 Hz
/// (`tests/model_solvers.rs`).
///
/// Output sample i is at `i / rate_hz`, for `i = 0..len - 1` (the last input sample only
/// closes the last interval).
pub fn simulate_cubic(
    sys: &BogieSystem,
    eta1: &[f64],
    eta2: &[f64],
    rate_hz: f64,
    upsample: usize,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    simulate_cubic_with(sys, eta1, eta2, rate_hz, upsample, true)
}

/// Second derivatives (in units of the sample step) of the 4-point Lagrange weights at `s`.
fn cubic_weights_dd(s: f64) -> [f64; 4] {
    [1.0 - s, 3.0 * s - 2.0, 1.0 - 3.0 * s, s]
}

fn simulate_cubic_with(
    sys: &BogieSystem,
    eta1: &[f64],
    eta2: &[f64],
    rate_hz: f64,
    upsample: usize,
    hold_correction: bool,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    check_inputs(eta1, eta2, rate_hz, upsample, "upsample factor")?;
    if eta1.len() < 2 {
        return Err(ModelError::Input("at least 2 samples needed".into()));
    }
    let d = upsample;
    let disc = Discretization::first_order_hold(sys, 1.0 / (rate_hz * d as f64));
    let (phid, w) = disc.lifted(d);
    // Fold the cubic weights into the lifted input matrices: V_m for nodes m = -1..=2.
    // With the hold correction the knots are `u - h^2 u'' / 12` (h the internal step), u'' from
    // the cubic piece itself.
    let corr = if hold_correction {
        -1.0 / (12.0 * (d * d) as f64)
    } else {
        0.0
    };
    let mut v = [In::zeros(); 4];
    for (j, wj) in w.iter().enumerate() {
        let s = j as f64 / d as f64;
        let (l, ldd) = (cubic_weights(s), cubic_weights_dd(s));
        for m in 0..4 {
            v[m] += wj * (l[m] + corr * ldd[m]);
        }
    }
    let vm = SMatrix::<f64, 12, 8>::from_fn(|r, c| v[c / 2][(r, c % 2)]);
    let n_out = eta1.len() - 1;
    let mut out = PerChannel::from_fn(|_| Vec::with_capacity(n_out));
    let mut q = Vec12::zeros();
    for i in 0..n_out {
        push_output(sys, &mut out, &q, eta1[i], eta2[i]);
        let ii = i as isize;
        let u = SVector::<f64, 8>::from([
            at(eta1, ii - 1),
            at(eta2, ii - 1),
            eta1[i],
            eta2[i],
            eta1[i + 1],
            eta2[i + 1],
            at(eta1, ii + 2),
            at(eta2, ii + 2),
        ]);
        q = phid * q + vm * u;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bogieval_core::config::VehicleParams;

    fn sys() -> BogieSystem {
        BogieSystem::new(&VehicleParams::default()).unwrap()
    }

    #[test]
    fn hold_matrices_match_series_definition() {
        // Gamma1 = sum of Phi^j-like integrals: check against a fine midpoint quadrature.
        let s = sys();
        let h = 1.0 / 4096.0;
        let d = Discretization::first_order_hold(&s, h);
        let n = 2000;
        let mut g1 = In::zeros();
        let mut g2 = In::zeros();
        for i in 0..n {
            let t = (i as f64 + 0.5) * h / n as f64;
            let e = (s.a * t).exp() * s.b * (h / n as f64);
            g1 += e;
            g2 += e * ((h - t) / h);
        }
        let tol = 1e-5 * g1.norm();
        assert!(
            (d.e0 + d.e1 - g1).norm() < tol,
            "{}",
            (d.e0 + d.e1 - g1).norm()
        );
        assert!((d.e1 - g2).norm() < tol);
        assert!((d.phi - (s.a * h).exp()).norm() < 1e-9);
    }

    #[test]
    fn lifted_equals_single_steps() {
        let s = sys();
        let n = 81;
        let e1: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64 * 0.05).sin()).collect();
        let e2: Vec<f64> = (0..n)
            .map(|i| 1e-3 * (i as f64 * 0.05 - 0.4).sin())
            .collect();
        let one = simulate_series(&s, &e1, &e2, 8192.0, 1).unwrap();
        let lifted = simulate_series(&s, &e1, &e2, 8192.0, 8).unwrap();
        assert_eq!(lifted.axle1.len(), 11);
        for i in 0..11 {
            for (a, b) in [(&one.axle1, &lifted.axle1), (&one.frame2, &lifted.frame2)] {
                assert!((a[8 * i] - b[i]).abs() < 1e-9 * a[8 * i].abs().max(1e-3));
            }
        }
    }

    #[test]
    fn cubic_path_equals_series_on_upsampled_input() {
        let s = sys();
        let n = 200;
        let e1: Vec<f64> = (0..n)
            .map(|i| 1e-3 * (i as f64 * 0.03).sin().powi(3))
            .collect();
        let e2: Vec<f64> = (0..n)
            .map(|i| 1e-3 * (i as f64 * 0.021 + 1.0).cos())
            .collect();
        let a = simulate_cubic_with(&s, &e1, &e2, 2048.0, 8, false).unwrap();
        let b = simulate_series(
            &s,
            &upsample_cubic(&e1, 8),
            &upsample_cubic(&e2, 8),
            16384.0,
            8,
        )
        .unwrap();
        for i in 0..n - 1 {
            assert!(
                (a.axle2[i] - b.axle2[i]).abs() < 1e-9 * b.axle2[i].abs().max(1e-2),
                "{i}"
            );
            assert!(
                (a.frame1[i] - b.frame1[i]).abs() < 1e-9 * b.frame1[i].abs().max(1e-2),
                "{i}"
            );
        }
    }

    #[test]
    fn upsample_keeps_nodes_and_cubics() {
        let x: Vec<f64> = (0..10)
            .map(|i| (i as f64).powi(3) - 2.0 * i as f64)
            .collect();
        let u = upsample_cubic(&x, 4);
        assert_eq!(u.len(), 37);
        for (i, xi) in x.iter().enumerate() {
            assert!((u[4 * i] - xi).abs() < 1e-12);
        }
        // Interior pieces reproduce a cubic exactly.
        let t = 3.25;
        assert!((u[13] - (t * t * t - 2.0 * t)).abs() < 1e-10);
    }

    #[test]
    fn static_input_settles_to_rigid_lift() {
        // Constant eta: after the transient the accelerations vanish (static deflection).
        let s = sys();
        let e = vec![2e-3; 2049 * 4];
        let out = simulate_cubic(&s, &e, &e, 2048.0, 4).unwrap();
        assert!(out.axle1.last().unwrap().abs() < 1e-6);
        assert!(out.frame1.last().unwrap().abs() < 1e-6);
    }

    #[test]
    fn mismatched_inputs_are_refused() {
        let s = sys();
        let e = simulate_series(&s, &[0.0; 3], &[0.0; 4], 1000.0, 1).unwrap_err();
        assert!(
            e.to_string().contains("3") && e.to_string().contains("4"),
            "{e}"
        );
        let e = simulate_series(&s, &[0.0, f64::NAN], &[0.0; 2], 1000.0, 1).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }
}
