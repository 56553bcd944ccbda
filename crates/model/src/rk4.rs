//! Classical fourth-order Runge-Kutta on the same state-space model (the paper's method),
//! kept as the independent reference for the exact discretisation.
//!
//! The input is given at the output rate; at the RK4 stages (step starts, midpoints, ends) it
//! is the same 4-point cubic interpolant the exact solver uses ([`super::exact`]), evaluated on
//! the fly. Step `h = 1 / (rate_hz * substeps)`; the default `16384 Hz` (substeps 8 at
//! 2048 Hz) puts the fastest mode (rail on contact spring, about 4100 rad/s) at `w h = 0.25`,
//! well inside RK4's stability region, and the tests show the RMS converged to 1e-4 by
//! comparing with half the step.

use super::exact::cubic_weights;
use super::system::Vec12;
use super::{BogieSystem, ModelError};
use bogieval_core::channel::PerChannel;
use nalgebra::SVector;

/// Output series (m/s^2) at `rate_hz` for inputs (m) sampled at `rate_hz`, RK4 with
/// `substeps` steps per sample, starting at rest; `len - 1` outputs as for
/// [`super::exact::simulate_cubic`].
pub fn simulate_rk4(
    sys: &BogieSystem,
    eta1: &[f64],
    eta2: &[f64],
    rate_hz: f64,
    substeps: usize,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    if eta1.len() != eta2.len() || eta1.len() < 2 {
        return Err(ModelError::Input(format!(
            "eta1 has {} samples, eta2 {}: expected the same number, at least 2",
            eta1.len(),
            eta2.len()
        )));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) || substeps == 0 {
        return Err(ModelError::Input(format!(
            "rate {rate_hz} Hz, {substeps} substeps: expected a rate > 0 and at least 1 substep"
        )));
    }
    let h = 1.0 / (rate_hz * substeps as f64);
    let half: Vec<[f64; 4]> = (0..=2 * substeps)
        .map(|j| cubic_weights(j as f64 / (2 * substeps) as f64))
        .collect();
    let at = |x: &[f64], i: isize| x[i.clamp(0, x.len() as isize - 1) as usize];
    let (a, b) = (&sys.a, &sys.b);
    let f = |q: &Vec12, u: &SVector<f64, 2>| a * q + b * u;
    let n_out = eta1.len() - 1;
    let mut out = PerChannel::from_fn(|_| Vec::with_capacity(n_out));
    let mut q = Vec12::zeros();
    for i in 0..n_out {
        let ii = i as isize;
        let n1 = [at(eta1, ii - 1), eta1[i], eta1[i + 1], at(eta1, ii + 2)];
        let n2 = [at(eta2, ii - 1), eta2[i], eta2[i + 1], at(eta2, ii + 2)];
        let u_at = |j: usize| {
            let w = &half[j];
            SVector::<f64, 2>::new(
                w.iter().zip(&n1).map(|(a, b)| a * b).sum(),
                w.iter().zip(&n2).map(|(a, b)| a * b).sum(),
            )
        };
        let y = sys.output(&q, &SVector::<f64, 2>::new(eta1[i], eta2[i]));
        out.axle1.push(y[0]);
        out.axle2.push(y[1]);
        out.frame1.push(y[2]);
        out.frame2.push(y[3]);
        for s in 0..substeps {
            let (u0, um, u1) = (u_at(2 * s), u_at(2 * s + 1), u_at(2 * s + 2));
            let k1 = f(&q, &u0);
            let k2 = f(&(q + k1 * (0.5 * h)), &um);
            let k3 = f(&(q + k2 * (0.5 * h)), &um);
            let k4 = f(&(q + k3 * h), &u1);
            q += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
    }
    Ok(out)
}
