//! Frequency-domain solver: the steady-state response to each harmonic component.
//!
//! Component k of the track, `U_k cos(Omega_k x + phi_k)`, reaches axle 1 as
//! `Re[U_k e^{i phi_k} e^{i w t}]` with `w = V Omega_k` (rad/s) and axle 2 a time
//! `tau = 2 a_b / V` later, so the input phasor is `[1, e^{-i w tau}]`. The displacement phasor
//! solves `(K - w^2 M + i w C) P = G [1, e^{-i w tau}]^T`; the output phasors (m/s^2 per m of
//! track amplitude) are `H = S (-w^2 P)` in channel order.
//!
//! Steady-state RMS (the long-run value, independent of the phases):
//! `RMS^2 = K_eta^2 sum_k U_k^2 |H(w_k)|^2 / 2`, times the filter's power gain `|F(f_k)|^2`
//! at `f_k = w_k / 2 pi` when filtered. `|H|^2` depends on the speed only, so
//! [`FreqResponse`] is built once per speed and reused for every realisation and level.
//!
//! [`FreqResponse::windowed_rms`] is the exact mean square over a finite stretch
//! `[x1, x2]` of the steady-state series of one realisation, cross terms between the
//! components included: the time-domain solvers' RMS over their window must equal it (after
//! the transient), which is how the three solvers are checked against each other. Over the
//! default 1850 m window it differs from the steady-state RMS by a few percent per
//! realisation, and the mean over realisations converges to the steady-state value.

use super::grid::PeriodicGrid;
use super::{BogieSystem, ModelError, Track, TrackSpec};
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_signal::BandFilter;
use nalgebra::SMatrix;
use rustfft::num_complex::Complex64;
use std::f64::consts::TAU;

type CMat6 = SMatrix<Complex64, 6, 6>;

/// The output phasors at every component frequency for one speed.
#[derive(Debug, Clone)]
pub struct FreqResponse {
    /// Run speed, km/h.
    pub speed_kmh: f64,
    /// Temporal frequency of each component, Hz.
    pub f_hz: Vec<f64>,
    /// Output phasors per component, channel order, m/s^2 per m.
    pub h: Vec<[Complex64; 4]>,
}

/// `exp(i omega0 j h)` for `j = 0..n`: the carrier of
/// [`FreqResponse::steady_square_integral`].
pub fn carrier(omega0: f64, h: f64, n: usize) -> Vec<Complex64> {
    (0..n)
        .map(|j| Complex64::from_polar(1.0, omega0 * j as f64 * h))
        .collect()
}

/// Output phasors (m/s^2 per m of track amplitude at axle 1) at angular frequency `w` rad/s
/// with axle 2 delayed by `tau_s`.
pub fn output_phasors(sys: &BogieSystem, w: f64, tau_s: f64) -> Result<[Complex64; 4], ModelError> {
    let per_axle = input_phasors(sys, w)?;
    let delay = Complex64::from_polar(1.0, -w * tau_s);
    Ok(per_axle.map(|[h1, h2]| h1 + h2 * delay))
}

/// Output phasors per unit input at each axle on its own, at angular frequency `w` rad/s:
/// `[c][j]` is output c (channel order, m/s^2) per m of eta at axle j+1 with the other
/// axle's input 0. The model is linear and time-invariant in these inputs, so this is
/// independent of the speed (the speed only relates eta2(t) to eta1(t)).
pub fn input_phasors(sys: &BogieSystem, w: f64) -> Result<[[Complex64; 2]; 4], ModelError> {
    let c = |x: f64| Complex64::new(x, 0.0);
    let z: CMat6 = sys.k.map(c) - sys.m.map(c) * c(w * w) + sys.c.map(c) * Complex64::new(0.0, w);
    let rhs = sys.g.map(c);
    let p = z.lu().solve(&rhs).ok_or_else(|| ModelError::IllPosed {
        what: format!("K - w^2 M + i w C is singular at w = {w} rad/s"),
        parameters: "the vehicle parameters (an undamped resonance?)".into(),
    })?;
    let y = sys.s.map(c) * p * c(-w * w);
    Ok(std::array::from_fn(|i| [y[(i, 0)], y[(i, 1)]]))
}

impl FreqResponse {
    /// Phasors for every component of `spec` at `speed_kmh`.
    pub fn new(
        sys: &BogieSystem,
        spec: &TrackSpec,
        speed_kmh: f64,
    ) -> Result<FreqResponse, ModelError> {
        if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "speed_kmh".into(),
                value: speed_kmh,
                expected: "a finite speed > 0 km/h".into(),
            });
        }
        let v = speed_kmh / 3.6;
        let tau = 2.0 * sys.a_b / v;
        let mut f_hz = Vec::with_capacity(spec.len());
        let mut h = Vec::with_capacity(spec.len());
        for k in 0..spec.len() {
            let w = v * spec.omega(k);
            f_hz.push(w / TAU);
            h.push(output_phasors(sys, w, tau)?);
        }
        Ok(FreqResponse { speed_kmh, f_hz, h })
    }

    /// Amplitude gain of the zero-phase filter per component (1 without a filter).
    fn amp_gain(&self, filter: Option<&dyn BandFilter>) -> Vec<f64> {
        match filter {
            Some(f) => self
                .f_hz
                .iter()
                .map(|&fk| f.power_gain(fk).max(0.0).sqrt())
                .collect(),
            None => vec![1.0; self.f_hz.len()],
        }
    }

    /// `sum_k U_k^2 |H_c|^2 |F|^2 / 2` per channel: the steady-state mean square for K_eta = 1,
    /// (m/s^2)^2.
    pub fn unit_mean_square(
        &self,
        spec: &TrackSpec,
        filter: Option<&dyn BandFilter>,
    ) -> PerChannel<f64> {
        let g = self.amp_gain(filter);
        PerChannel::from_fn(|c| {
            let i = c.index();
            (0..self.h.len())
                .map(|k| 0.5 * (spec.amplitudes_m[k] * g[k]).powi(2) * self.h[k][i].norm_sqr())
                .sum()
        })
    }

    /// Steady-state RMS per channel, m/s^2, for a track scaled by `k_eta`.
    pub fn steady_rms(
        &self,
        spec: &TrackSpec,
        k_eta: f64,
        filter: Option<&dyn BandFilter>,
    ) -> PerChannel<f64> {
        self.unit_mean_square(spec, filter)
            .map(|_, ms| k_eta * ms.sqrt())
    }

    /// The response coefficients of `track` per channel, m/s^2:
    /// `b_k = K_eta U_k exp(i phi_k) |F(f_k)| H_c(w_k)`, so that output c at axle-1 position x
    /// is `Re sum_k b_k exp(i Omega_k x)` in the steady state (through the zero-phase filter
    /// when one is given).
    pub fn response_coefficients(
        &self,
        track: &Track,
        filter: Option<&dyn BandFilter>,
    ) -> PerChannel<Vec<Complex64>> {
        let g = self.amp_gain(filter);
        let coef = track.complex_amplitudes();
        let k_eta = track.k_eta();
        PerChannel::from_fn(|c| {
            let i = c.index();
            (0..coef.len())
                .map(|k| coef[k] * self.h[k][i] * (k_eta * g[k]))
                .collect()
        })
    }

    /// The running integral of the squared steady-state response of every output to
    /// `track`, `S_c(x_j) = integral from 0 to x_j of y_c(x)^2 dx` by the trapezoid rule, at
    /// axle-1 positions `x_j = j h`, `j = 0..carrier.len()`, (m/s^2)^2 m, with `h` the spacing
    /// of `grid` and `carrier[j] = exp(i omega0 x_j)` ([`carrier`], shared by every track of a
    /// spec). The response itself comes from one inverse FFT per channel over the
    /// carrier-free period of the component grid (see [`super::grid`]) times the carrier:
    /// exact to rounding, at any length. A window's mean square is then a difference of two
    /// values over its length.
    pub fn steady_square_integral(
        &self,
        track: &Track,
        filter: Option<&dyn BandFilter>,
        grid: &PeriodicGrid,
        carrier: &[Complex64],
    ) -> PerChannel<Vec<f64>> {
        let b = self.response_coefficients(track, filter);
        let half_h = 0.5 * grid.h;
        PerChannel::from_fn(|c| {
            let q = grid.carrier_free(b.get(c));
            let mut out = Vec::with_capacity(carrier.len());
            let (mut acc, mut prev) = (0.0, None);
            // The carrier-free sum repeats with the period of `q`.
            for (e, qj) in carrier.iter().zip(q.iter().cycle()) {
                let y = (e * qj).re;
                let y2 = y * y;
                if let Some(p) = prev {
                    acc += half_h * (p + y2);
                }
                prev = Some(y2);
                out.push(acc);
            }
            out
        })
    }

    /// The exact RMS over `x1_m..x2_m` (axle-1 position) of the steady-state response to
    /// `track`, m/s^2, with the cross terms between components.
    pub fn windowed_rms(
        &self,
        track: &Track,
        x1_m: f64,
        x2_m: f64,
        filter: Option<&dyn BandFilter>,
    ) -> PerChannel<f64> {
        let spec = track.spec();
        let n = spec.len();
        let width = x2_m - x1_m;
        let xc = 0.5 * (x1_m + x2_m);
        // I(nu) = (1/W) integral e^{i nu x} dx over the window.
        let avg = |nu: f64| {
            let arg = 0.5 * nu * width;
            let sinc = if arg.abs() < 1e-12 {
                1.0
            } else {
                arg.sin() / arg
            };
            Complex64::from_polar(sinc, nu * xc)
        };
        // Difference terms depend on k - l, sum terms on k + l.
        let diff: Vec<Complex64> = (0..n).map(|m| avg(m as f64 * spec.d_omega)).collect();
        let sum: Vec<Complex64> = (0..2 * n - 1)
            .map(|m| avg(2.0 * spec.omega0 + m as f64 * spec.d_omega))
            .collect();
        let coefs = self.response_coefficients(track, filter);
        let mut out = [0.0; 4];
        for c in CHANNELS {
            let i = c.index();
            let b = coefs.get(c);
            let (mut t1, mut t2) = (0.0, Complex64::new(0.0, 0.0));
            for k in 0..n {
                // Hermitian: sum over l of b_k conj(b_l) I(k - l), taking k >= l twice.
                t1 += b[k].norm_sqr();
                for l in 0..k {
                    t1 += 2.0 * (b[k] * b[l].conj() * diff[k - l]).re;
                }
                for l in 0..n {
                    t2 += b[k] * b[l] * sum[k + l];
                }
            }
            out[i] = (0.5 * (t1 + t2.re)).max(0.0).sqrt();
        }
        PerChannel::from_array(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bogieval_core::config::VehicleParams;

    /// A 1-DOF check: with the track and the bogie made inert, each wheelset on its contact
    /// spring over a rigid rail is a single-mass oscillator (mass m_w, spring 2k_H, damper 2c_b
    /// to a fixed frame) whose acceleration amplitude is known in closed form.
    #[test]
    fn single_mass_oscillator_closed_form() {
        let v = VehicleParams {
            bogie_mass_kg: 1e12,
            bogie_pitch_inertia_kg_m2: 1e12,
            rail_mass_kg: 1e-6,
            rail_stiffness_n_per_m: 1e15,
            contact_stiffness_n_per_m: 2.0e6,
            ..VehicleParams::default()
        };
        let sys = BogieSystem::assemble(&v);
        let (m, k, c) = (1400.0, 2.0 * (2.0e6 + 0.616e6), 2.0 * 9.05e3);
        let kh = 2.0 * 2.0e6;
        for w in [5.0, 40.0, 60.0, 150.0] {
            let h = output_phasors(&sys, w, 0.1).unwrap();
            // m x'' + c x' + k x = kh eta  ->  |x''| = w^2 kh / |k - w^2 m + i w c|.
            let expect = w * w * kh / Complex64::new(k - w * w * m, w * c).norm();
            assert!(
                (h[0].norm() / expect - 1.0).abs() < 1e-5,
                "w {w}: {} vs {expect}",
                h[0].norm()
            );
        }
    }

    #[test]
    fn static_limit_is_rigid_lift() {
        // At very low frequency the vehicle follows the track: H ~ -w^2 on every output.
        let sys = BogieSystem::new(&VehicleParams::default()).unwrap();
        let w = 1e-3;
        let h = output_phasors(&sys, w, 0.0).unwrap();
        for hc in h {
            assert!(
                (hc + Complex64::new(w * w, 0.0)).norm() < 1e-6 * w * w,
                "{hc}"
            );
        }
    }
}
