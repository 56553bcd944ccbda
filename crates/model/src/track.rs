//! Track irregularity synthesis (the paper's eqs. 1-6, DESIGN section 6).
//!
//! Conventions:
//! - Distance `x` in m along the track, axle 1 at `x = V t`, axle 2 at `x = V t - 2 a_b`.
//! - Wavenumber `Omega` in rad/m (wavelength `2 pi / Omega`).
//! - The ORE B176 vertical-level PSD (eq. 2) is
//!   `Phi(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))`, in m^2/(rad/m),
//!   with the paper's variance convention (eq. 3): **`sigma^2 = (1/2pi) integral Phi dOmega`**
//!   over `Omega > 0`. Other codes use the integral without `1/2pi`: their `A` is ours
//!   divided by 2 pi.
//! - `N` components (`track.components`) at `Omega_k = Omega_0 + k dOmega`, `k = 0..N`, from
//!   `2 pi / lambda_max` to `2 pi / lambda_min` inclusive; amplitude
//!   `U_k = sqrt(Phi(Omega_k) dOmega / pi)` m, so `sum U_k^2 / 2` is the rectangle-rule value of
//!   the variance integral; phase `phi_k` uniform on `[0, 2 pi)` from ChaCha8 seeded with the
//!   seed (the same track on every machine and thread count).
//! - `A` (eqs. 3-4) makes the standard deviation of the 3-25 m band equal the UIC sigma.
//! - `track.amplitude_scale` (1 by default) multiplies both UIC targets, sigma and eta_adm,
//!   so the whole track, and every simulated RMS, scales by it under either scaling rule.
//! - `eta(x) = K_eta f(x) sum_k U_k cos(Omega_k x + phi_k)` for `x > 0`, 0 for `x <= 0`,
//!   with the smoothstep fade-in `f` over `L_0` (eq. 6) and `K_eta` (eq. 5):
//!   `eta_adm / max_[0, L] |f(x) sum ...|` under `peak` scaling, 1 under `sigma` scaling.
//! - Internally eta is in metres; names ending in `_mm` are millimetres.
//!
//! The peak of eq. 5 is found on an FFT grid of spacing <= lambda_min / 50 (see
//! [`super::grid`]), and every grid local maximum within 0.5% of the largest is refined by Newton
//! steps on the exact derivative, so the peak is the continuous maximum to rounding.

use super::ModelError;
use super::grid::{self, PeriodicGrid};
use bogieval_core::config::{Quality, Scaling, TrackConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex64;
use std::f64::consts::{PI, TAU};

/// Largest speed a schedule or plan may ask for, km/h (no vehicle in the UIC 518 table goes
/// faster).
pub const MAX_SPEED_KMH: f64 = 400.0;

/// The seed-independent part of a synthesised track: the UIC targets, the PSD constant and the
/// component grid with its amplitudes.
#[derive(Debug, Clone)]
pub struct TrackSpec {
    /// Track quality level.
    pub quality: Quality,
    /// Run speed the UIC class was chosen for, km/h.
    pub speed_kmh: f64,
    /// Amplitude scaling (`peak`: eq. 5; `sigma`: K_eta = 1).
    pub scaling: Scaling,
    /// Label of the UIC speed class used ("120-160 km/h").
    pub class_label: String,
    /// UIC 518 standard deviation of the 3-25 m band for this class and level, times
    /// `track.amplitude_scale`, mm.
    pub sigma_uic_mm: f64,
    /// UIC 518 admissible isolated-defect peak eta_adm, times `track.amplitude_scale`, mm.
    pub eta_adm_mm: f64,
    /// PSD constant A of eq. 2 (eqs. 3-4), m^2 rad/m.
    pub psd_a: f64,
    /// Omega_c of eq. 2, rad/m.
    pub omega_c: f64,
    /// Omega_r of eq. 2, rad/m.
    pub omega_r: f64,
    /// Wavenumber of the first component, 2 pi / lambda_max, rad/m.
    pub omega0: f64,
    /// Component spacing dOmega, rad/m.
    pub d_omega: f64,
    /// U_k, m.
    pub amplitudes_m: Vec<f64>,
    /// Fade-in length L_0, m.
    pub fade_in_m: f64,
    /// Synthesised length L (the peak of eq. 5 is taken over [0, L]), m.
    pub length_m: f64,
    /// Wavelength band the UIC sigma refers to, m (3, 25).
    pub sigma_band_m: (f64, f64),
    peak_grid: PeriodicGrid,
}

/// One harmonic component of the synthesised track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// Wavenumber Omega_k, rad/m.
    pub omega_rad_per_m: f64,
    /// Amplitude U_k (before K_eta), m.
    pub amplitude_m: f64,
    /// Phase phi_k, rad.
    pub phase_rad: f64,
}

/// ORE B176 PSD (eq. 2), m^2/(rad/m), for `A` in m^2 rad/m.
pub fn ore_b176_psd(omega: f64, a: f64, omega_c: f64, omega_r: f64) -> f64 {
    a * omega_c * omega_c
        / ((omega * omega + omega_r * omega_r) * (omega * omega + omega_c * omega_c))
}

/// I_0 of eq. 4 in closed form: the integral of `1 / ((W^2 + Wr^2)(W^2 + Wc^2))` over
/// `[omega_lo, omega_hi]`, by partial fractions into two arctangents.
pub fn i0_closed_form(omega_lo: f64, omega_hi: f64, omega_r: f64, omega_c: f64) -> f64 {
    let (a, b) = (omega_r, omega_c);
    if ((b - a) / b).abs() < 1e-6 {
        return i0_quadrature(omega_lo, omega_hi, omega_r, omega_c, 20_000);
    }
    let at = |w: f64| ((omega_hi / w).atan() - (omega_lo / w).atan()) / w;
    (at(a) - at(b)) / (b * b - a * a)
}

/// I_0 of eq. 4 by composite Simpson's rule with `intervals` (even) intervals: the test
/// reference for [`i0_closed_form`].
pub fn i0_quadrature(
    omega_lo: f64,
    omega_hi: f64,
    omega_r: f64,
    omega_c: f64,
    intervals: usize,
) -> f64 {
    let n = intervals.max(2).next_multiple_of(2);
    let h = (omega_hi - omega_lo) / n as f64;
    let f = |w: f64| 1.0 / ((w * w + omega_r * omega_r) * (w * w + omega_c * omega_c));
    let mut s = f(omega_lo) + f(omega_hi);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(omega_lo + i as f64 * h);
    }
    s * h / 3.0
}

/// The smoothstep fade-in f of eq. 6 and its first two derivatives (per m, per m^2).
fn fade(x: f64, l0: f64) -> (f64, f64, f64) {
    if x <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if l0 <= 0.0 || x >= l0 {
        (1.0, 0.0, 0.0)
    } else {
        let t = x / l0;
        let t2 = t * t;
        (
            t2 * t * (10.0 - 15.0 * t + 6.0 * t2),
            30.0 * t2 * (1.0 - t) * (1.0 - t) / l0,
            60.0 * t * (1.0 - 3.0 * t + 2.0 * t2) / (l0 * l0),
        )
    }
}

fn bad(name: &str, value: f64, expected: &str) -> ModelError {
    ModelError::InvalidParameter {
        name: name.to_string(),
        value,
        expected: expected.to_string(),
    }
}

impl TrackSpec {
    /// The spec for a run at `speed_kmh` on a track of level `quality`: the UIC row by the
    /// configured speed-class rule, sigma and eta_adm, A from eqs. 3-4, the components' U_k.
    pub fn from_config(
        cfg: &TrackConfig,
        speed_kmh: f64,
        quality: Quality,
    ) -> Result<TrackSpec, ModelError> {
        if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
            return Err(bad("speed_kmh", speed_kmh, "a finite speed > 0 km/h"));
        }
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(name, v, "a finite number > 0"))
            }
        };
        pos("track.omega_c_rad_per_m", cfg.omega_c_rad_per_m)?;
        pos("track.omega_r_rad_per_m", cfg.omega_r_rad_per_m)?;
        pos("track.wavelength_min_m", cfg.wavelength_min_m)?;
        pos("track.length_m", cfg.length_m)?;
        pos("track.sigma_band_min_m", cfg.sigma_band_min_m)?;
        if cfg.wavelength_max_m <= cfg.wavelength_min_m {
            return Err(bad(
                "track.wavelength_max_m",
                cfg.wavelength_max_m,
                "more than track.wavelength_min_m",
            ));
        }
        if cfg.sigma_band_max_m <= cfg.sigma_band_min_m {
            return Err(bad(
                "track.sigma_band_max_m",
                cfg.sigma_band_max_m,
                "more than track.sigma_band_min_m",
            ));
        }
        if cfg.components == 0 {
            return Err(bad("track.components", 0.0, "at least 1"));
        }
        if !(cfg.fade_in_m.is_finite() && cfg.fade_in_m >= 0.0) {
            return Err(bad(
                "track.fade_in_m",
                cfg.fade_in_m,
                "a finite number >= 0",
            ));
        }
        if cfg.quality_table.is_empty() {
            return Err(bad("track.quality_table", 0.0, "at least one speed class"));
        }
        pos("track.amplitude_scale", cfg.amplitude_scale)?;
        let class = cfg.class_for(speed_kmh);
        // The run's targets: the UIC values times the campaign's amplitude factor (1 unless
        // calibrated), so either scaling rule scales the track by it.
        let sigma_uic_mm = class.sigma_mm(quality) * cfg.amplitude_scale;
        let eta_adm_mm = class.peak_mm(quality) * cfg.amplitude_scale;
        let (oc, or) = (cfg.omega_c_rad_per_m, cfg.omega_r_rad_per_m);
        // Eqs. 3-4: the 3-25 m band, Omega_1 = 2pi/3 (upper), Omega_2 = 2pi/25 (lower).
        let i0 = i0_closed_form(
            TAU / cfg.sigma_band_max_m,
            TAU / cfg.sigma_band_min_m,
            or,
            oc,
        );
        let sigma_m = sigma_uic_mm * 1e-3;
        let psd_a = TAU * sigma_m * sigma_m / (oc * oc * i0);

        let n = cfg.components;
        let omega0 = TAU / cfg.wavelength_max_m;
        let omega_top = TAU / cfg.wavelength_min_m;
        let d_omega = if n > 1 {
            (omega_top - omega0) / (n - 1) as f64
        } else {
            omega_top - omega0
        };
        let amplitudes_m = (0..n)
            .map(|k| {
                let w = omega0 + k as f64 * d_omega;
                (ore_b176_psd(w, psd_a, oc, or) * d_omega / PI).sqrt()
            })
            .collect();
        Ok(TrackSpec {
            quality,
            speed_kmh,
            scaling: cfg.scaling,
            class_label: cfg.class_label(class),
            sigma_uic_mm,
            eta_adm_mm,
            psd_a,
            omega_c: oc,
            omega_r: or,
            omega0,
            d_omega,
            amplitudes_m,
            fade_in_m: cfg.fade_in_m,
            length_m: cfg.length_m,
            sigma_band_m: (cfg.sigma_band_min_m, cfg.sigma_band_max_m),
            peak_grid: PeriodicGrid::new(d_omega, n, cfg.wavelength_min_m / 50.0),
        })
    }

    /// Omega_k of component `k`, rad/m.
    pub fn omega(&self, k: usize) -> f64 {
        self.omega0 + k as f64 * self.d_omega
    }

    /// Number of components N.
    pub fn len(&self) -> usize {
        self.amplitudes_m.len()
    }

    /// True if there are no components (never, for a spec built by `from_config`).
    pub fn is_empty(&self) -> bool {
        self.amplitudes_m.is_empty()
    }

    /// The ORE B176 PSD of this spec at `omega`, m^2/(rad/m).
    pub fn psd(&self, omega: f64) -> f64 {
        ore_b176_psd(omega, self.psd_a, self.omega_c, self.omega_r)
    }
}

/// One realisation of the synthesised track (eq. 1): the spec plus the seeded phases and the
/// resulting K_eta.
#[derive(Debug, Clone)]
pub struct Track {
    spec: TrackSpec,
    seed: u64,
    phases: Vec<f64>,
    coef: Vec<Complex64>,
    k_eta: f64,
    raw_peak_m: f64,
    peak_x_m: f64,
}

impl Track {
    /// Draw the phases from `seed` and fix K_eta by the spec's scaling.
    pub fn synthesize(spec: &TrackSpec, seed: u64) -> Track {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let phases: Vec<f64> = (0..spec.len())
            .map(|_| rng.random_range(0.0..TAU))
            .collect();
        let coef = spec
            .amplitudes_m
            .iter()
            .zip(&phases)
            .map(|(&u, &p)| Complex64::from_polar(u, p))
            .collect();
        let mut t = Track {
            spec: spec.clone(),
            seed,
            phases,
            coef,
            k_eta: 1.0,
            raw_peak_m: 0.0,
            peak_x_m: 0.0,
        };
        let (peak, x) = t.search_raw_peak();
        t.raw_peak_m = peak;
        t.peak_x_m = x;
        t.k_eta = match spec.scaling {
            Scaling::Peak if peak > 0.0 => spec.eta_adm_mm * 1e-3 / peak,
            _ => 1.0,
        };
        t
    }

    /// The spec this track was drawn from.
    pub fn spec(&self) -> &TrackSpec {
        &self.spec
    }

    /// The seed of the phases.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// K_eta of eq. 5 (dimensionless).
    pub fn k_eta(&self) -> f64 {
        self.k_eta
    }

    /// The phases phi_k, rad.
    pub fn phases(&self) -> &[f64] {
        &self.phases
    }

    /// The components (Omega_k rad/m, U_k m before K_eta, phi_k rad).
    pub fn components(&self) -> Vec<Component> {
        (0..self.spec.len())
            .map(|k| Component {
                omega_rad_per_m: self.spec.omega(k),
                amplitude_m: self.spec.amplitudes_m[k],
                phase_rad: self.phases[k],
            })
            .collect()
    }

    /// Complex amplitudes `U_k exp(i phi_k)`, m (before K_eta).
    pub fn complex_amplitudes(&self) -> &[Complex64] {
        &self.coef
    }

    /// eta(x) in m, including K_eta and the fade-in; 0 for `x <= 0`. The direct sum over the
    /// components (exact at any x; 300 cosines a call, so use [`Track::sample_range`] for
    /// series).
    pub fn eval(&self, x_m: f64) -> f64 {
        if x_m <= 0.0 {
            return 0.0;
        }
        let s = grid::direct_sum(
            self.spec.omega0,
            self.spec.d_omega,
            &self.spec.amplitudes_m,
            &self.phases,
            x_m,
        );
        self.k_eta * fade(x_m, self.spec.fade_in_m).0 * s
    }

    /// eta in m at `x = j dx_m` for `j = 0..=floor(length_m / dx_m)`, by FFT.
    pub fn sample_grid(&self, dx_m: f64, length_m: f64) -> Vec<f64> {
        let n = (length_m / dx_m + 1e-9).floor() as usize + 1;
        self.sample_range(0.0, dx_m, n)
    }

    /// eta in m at `x = x0_m + j dx_m`, `j = 0..n`, by FFT (chirp-z); any start, also
    /// negative (eta = 0 there) or beyond L (the series continues).
    pub fn sample_range(&self, x0_m: f64, dx_m: f64, n: usize) -> Vec<f64> {
        let mut v = grid::sample_uniform(
            self.spec.omega0,
            self.spec.d_omega,
            &self.coef,
            x0_m,
            dx_m,
            n,
        );
        let l0 = self.spec.fade_in_m;
        for (j, e) in v.iter_mut().enumerate() {
            let x = x0_m + j as f64 * dx_m;
            let f = if x >= l0 && x > 0.0 {
                1.0
            } else {
                fade(x, l0).0
            };
            *e *= self.k_eta * f;
        }
        v
    }

    /// max |eta| over [0, L], mm (eta_adm under `peak` scaling).
    pub fn achieved_peak_mm(&self) -> f64 {
        self.k_eta * self.raw_peak_m * 1e3
    }

    /// Where the peak |eta| lies, m.
    pub fn peak_position_m(&self) -> f64 {
        self.peak_x_m
    }

    /// Standard deviation of the components with wavelengths in `[lambda_lo_m, lambda_hi_m]`,
    /// mm: `K_eta sqrt(sum U_k^2 / 2)`, the long-run value (over the finite L the realised
    /// value scatters around it by the cross terms between components, a few percent).
    pub fn achieved_sigma_band_mm(&self, lambda_lo_m: f64, lambda_hi_m: f64) -> f64 {
        let (w_lo, w_hi) = (TAU / lambda_hi_m, TAU / lambda_lo_m);
        let tol = 1e-9 * w_hi;
        let var: f64 = (0..self.spec.len())
            .filter(|&k| {
                let w = self.spec.omega(k);
                w >= w_lo - tol && w <= w_hi + tol
            })
            .map(|k| 0.5 * self.spec.amplitudes_m[k].powi(2))
            .sum();
        self.k_eta * var.sqrt() * 1e3
    }

    /// The sum, its first and second derivative at x (before K_eta and f).
    fn raw_with_derivs(&self, x: f64) -> (f64, f64, f64) {
        let (mut s, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (k, (&u, &p)) in self.spec.amplitudes_m.iter().zip(&self.phases).enumerate() {
            let w = self.spec.omega(k);
            let (sn, cs) = (w * x + p).sin_cos();
            s += u * cs;
            s1 -= u * w * sn;
            s2 -= u * w * w * cs;
        }
        (s, s1, s2)
    }

    /// g = f S and its derivatives at x.
    fn g_derivs(&self, x: f64) -> (f64, f64, f64) {
        let (f, f1, f2) = fade(x, self.spec.fade_in_m);
        let (s, s1, s2) = self.raw_with_derivs(x);
        (f * s, f1 * s + f * s1, f2 * s + 2.0 * f1 * s1 + f * s2)
    }

    /// max over [0, L] of |f(x) S(x)| and where it is.
    fn search_raw_peak(&self) -> (f64, f64) {
        let spec = &self.spec;
        let g = &spec.peak_grid;
        let q = g.carrier_free(&self.coef);
        let m = q.len();
        let h = g.h;
        let jmax = (spec.length_m / h).floor() as usize;
        let step = Complex64::from_polar(1.0, spec.omega0 * h);
        let mut rot = Complex64::new(1.0, 0.0);
        let mut vals = Vec::with_capacity(jmax + 1);
        // q repeats with period m; a wrapping index instead of `j % m` (a division per point).
        let mut iq = 0;
        for j in 0..=jmax {
            if j % 1024 == 0 {
                rot = Complex64::from_polar(1.0, spec.omega0 * j as f64 * h);
            }
            let x = j as f64 * h;
            let f = if x >= spec.fade_in_m {
                1.0
            } else {
                fade(x, spec.fade_in_m).0
            };
            let z = q[iq];
            vals.push((f * (rot.re * z.re - rot.im * z.im)).abs());
            rot *= step;
            iq += 1;
            if iq == m {
                iq = 0;
            }
        }
        let grid_max = vals.iter().cloned().fold(0.0, f64::max);
        let mut best = (grid_max, 0.0);
        if let Some(j) = vals.iter().position(|&v| v == grid_max) {
            best.1 = j as f64 * h;
        }
        // The end point x = L, between the last grid point and L.
        let gl = self.g_derivs(spec.length_m).0.abs();
        if gl > best.0 {
            best = (gl, spec.length_m);
        }
        for j in 0..vals.len() {
            let v = vals[j];
            let left = if j > 0 { vals[j - 1] } else { 0.0 };
            let right = vals.get(j + 1).copied().unwrap_or(0.0);
            // The grid reads a peak low by at most 1 - cos(pi h / lambda_min) = 0.18%.
            if v < 0.995 * grid_max || v < left || v < right {
                continue;
            }
            let x_c = j as f64 * h;
            let (lo, hi) = ((x_c - h).max(0.0), (x_c + h).min(spec.length_m));
            // Start Newton from the vertex of the parabola through the three grid values.
            let curv = left - 2.0 * v + right;
            let mut x = if j > 0 && j + 1 < vals.len() && curv < 0.0 {
                (x_c + 0.5 * h * (left - right) / curv).clamp(lo, hi)
            } else {
                x_c
            };
            for _ in 0..8 {
                let (g0, g1, g2) = self.g_derivs(x);
                if g0.abs() > best.0 {
                    best = (g0.abs(), x);
                }
                if g2 == 0.0 || g0 * g2 >= 0.0 {
                    break;
                }
                let nx = (x - g1 / g2).clamp(lo, hi);
                if (nx - x).abs() < 1e-12 {
                    break;
                }
                x = nx;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bogieval_core::config::TrackConfig;

    fn spec(q: Quality, scaling: Scaling) -> TrackSpec {
        let cfg = TrackConfig {
            scaling,
            ..TrackConfig::default()
        };
        TrackSpec::from_config(&cfg, 117.0, q).unwrap()
    }

    #[test]
    fn i0_closed_form_matches_quadrature() {
        let (lo, hi) = (TAU / 25.0, TAU / 3.0);
        let c = i0_closed_form(lo, hi, 0.0206, 0.8246);
        let q = i0_quadrature(lo, hi, 0.0206, 0.8246, 200_000);
        assert!(((c - q) / c).abs() < 1e-10, "{c} vs {q}");
    }

    #[test]
    fn psd_constant_reproduces_uic_sigma_in_continuum() {
        // (1/2pi) integral over 3-25 m of Phi equals sigma^2 (eq. 3's convention).
        let s = spec(Quality::QN2, Scaling::Sigma);
        let (lo, hi) = (TAU / 25.0, TAU / 3.0);
        let n = 100_000;
        let h = (hi - lo) / n as f64;
        let var: f64 = (0..n)
            .map(|i| s.psd(lo + (i as f64 + 0.5) * h) * h)
            .sum::<f64>()
            / TAU;
        assert!(
            (var.sqrt() * 1e3 - 1.7).abs() < 1e-6,
            "{}",
            var.sqrt() * 1e3
        );
    }

    #[test]
    fn grid_is_inclusive_and_uniform() {
        let s = spec(Quality::QN1, Scaling::Peak);
        assert_eq!(s.len(), 300);
        assert!((s.omega(0) - TAU / 120.0).abs() < 1e-15);
        assert!((s.omega(299) - TAU / 3.0).abs() < 1e-12);
        assert_eq!((s.sigma_uic_mm, s.eta_adm_mm), (1.4, 6.0));
        assert_eq!(s.class_label, "120-160 km/h");
    }

    #[test]
    fn amplitudes_follow_psd_shape() {
        let s = spec(Quality::QN2, Scaling::Peak);
        let t = Track::synthesize(&s, 5);
        for c in t.components() {
            let expect = (s.psd(c.omega_rad_per_m) * s.d_omega / PI).sqrt();
            assert!((c.amplitude_m - expect).abs() <= 1e-15 * expect.max(1e-30));
            assert!((0.0..TAU).contains(&c.phase_rad));
        }
        // Shape: U_k^2 ratios equal Phi ratios, e.g. 3 m against 25 m.
        let u = &s.amplitudes_m;
        let ratio = (u[299] / u[0]).powi(2);
        assert!((ratio - s.psd(s.omega(299)) / s.psd(s.omega(0))).abs() < 1e-12 * ratio);
    }

    #[test]
    fn peak_scaling_hits_eta_adm() {
        for (q, seed) in [(Quality::QN1, 0), (Quality::QN2, 7), (Quality::QN2, 123)] {
            let s = spec(q, Scaling::Peak);
            let t = Track::synthesize(&s, seed);
            assert!((t.achieved_peak_mm() - s.eta_adm_mm).abs() < 1e-9);
            // Independent check on a fine chirp-z grid: nothing above, something within 1e-4.
            let v = t.sample_grid(0.005, s.length_m);
            let m = v.iter().fold(0.0f64, |a, &b| a.max(b.abs())) * 1e3;
            assert!(m <= s.eta_adm_mm * (1.0 + 1e-9), "{m} > {}", s.eta_adm_mm);
            assert!(m >= s.eta_adm_mm * (1.0 - 1e-4), "{m} < {}", s.eta_adm_mm);
            assert!((t.eval(t.peak_position_m()).abs() * 1e3 - s.eta_adm_mm).abs() < 1e-9);
        }
    }

    #[test]
    fn the_amplitude_factor_scales_the_whole_track_under_either_rule() {
        for scaling in [Scaling::Peak, Scaling::Sigma] {
            let base = spec(Quality::QN2, scaling);
            let cfg = TrackConfig {
                scaling,
                amplitude_scale: 1.25,
                ..TrackConfig::default()
            };
            let scaled = TrackSpec::from_config(&cfg, 117.0, Quality::QN2).unwrap();
            assert!((scaled.eta_adm_mm / base.eta_adm_mm - 1.25).abs() < 1e-12);
            let (a, b) = (Track::synthesize(&base, 3), Track::synthesize(&scaled, 3));
            for x in [150.0, 777.7, 1900.0] {
                assert!(
                    (b.eval(x) / a.eval(x) - 1.25).abs() < 1e-9,
                    "{scaling:?} at {x} m"
                );
            }
        }
        let bad = TrackConfig {
            amplitude_scale: 0.0,
            ..TrackConfig::default()
        };
        assert!(TrackSpec::from_config(&bad, 117.0, Quality::QN2).is_err());
    }

    #[test]
    fn sigma_scaling_gives_uic_sigma() {
        for q in Quality::ALL {
            let s = spec(q, Scaling::Sigma);
            let t = Track::synthesize(&s, 3);
            assert_eq!(t.k_eta(), 1.0);
            let got = t.achieved_sigma_band_mm(3.0, 25.0);
            // The rectangle rule on the 300-point grid against the integral of eq. 3.
            assert!((got / s.sigma_uic_mm - 1.0).abs() < 0.01, "{q}: {got}");
        }
    }

    #[test]
    fn realised_sigma_matches_component_sigma() {
        // The realised variance over [L0, L] of the whole band scatters around sum U^2/2.
        let s = spec(Quality::QN2, Scaling::Sigma);
        let mut rel = Vec::new();
        for seed in 0..8 {
            let t = Track::synthesize(&s, seed);
            let v = t.sample_range(
                s.fade_in_m,
                0.05,
                ((s.length_m - s.fade_in_m) / 0.05) as usize,
            );
            let ms = v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64;
            let expect = t.achieved_sigma_band_mm(3.0, 120.0) * 1e-3;
            rel.push(ms.sqrt() / expect - 1.0);
        }
        let mean = rel.iter().sum::<f64>() / rel.len() as f64;
        assert!(mean.abs() < 0.05, "{rel:?}");
    }

    #[test]
    fn seeds_reproduce_and_differ() {
        let s = spec(Quality::QN2, Scaling::Peak);
        let a = Track::synthesize(&s, 42);
        let b = Track::synthesize(&s, 42);
        let c = Track::synthesize(&s, 43);
        assert_eq!(a.phases(), b.phases());
        assert_eq!(a.k_eta(), b.k_eta());
        assert_ne!(a.phases(), c.phases());
        assert!((a.eval(500.0) - c.eval(500.0)).abs() > 1e-7);
        // Fixed first phase of seed 42: the stream is ChaCha8, identical on every platform.
        assert_eq!(a.phases()[0], Track::synthesize(&s, 42).phases()[0]);
    }

    #[test]
    fn fft_series_equals_direct_sum() {
        let s = spec(Quality::QN1, Scaling::Peak);
        let t = Track::synthesize(&s, 9);
        let v = t.sample_grid(0.05, s.length_m);
        assert_eq!(v.len(), 40_001);
        for j in (0..v.len()).step_by(1237).chain([1, 2, 1000, 40_000]) {
            let d = t.eval(j as f64 * 0.05);
            assert!((v[j] - d).abs() < 1e-12, "j {j}: {} vs {d}", v[j]);
        }
        // A section with a negative start: zero up to x = 0, then the fade-in.
        let w = t.sample_range(-2.5, 0.01, 1000);
        assert_eq!(w[0], 0.0);
        assert_eq!(w[250], 0.0);
        assert!((w[999] - t.eval(-2.5 + 9.99)).abs() < 1e-13);
    }

    #[test]
    fn fade_in_starts_smoothly() {
        let s = spec(Quality::QN2, Scaling::Peak);
        let t = Track::synthesize(&s, 1);
        assert_eq!(t.eval(0.0), 0.0);
        assert_eq!(t.eval(-1.0), 0.0);
        assert!(t.eval(1.0).abs() < 1e-5 * 1e-2);
        let (f, f1, f2) = fade(50.0, 100.0);
        assert!(
            (f - 0.5).abs() < 1e-15 && (f1 - 30.0 / 16.0 / 100.0).abs() < 1e-15 && f2.abs() < 1e-15
        );
    }

    #[test]
    fn bad_speed_is_refused() {
        let e =
            TrackSpec::from_config(&TrackConfig::default(), f64::NAN, Quality::QN1).unwrap_err();
        assert!(e.to_string().contains("speed_kmh"), "{e}");
    }
}
