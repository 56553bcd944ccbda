//! Descriptive statistics of a set of RMS values and the Student t quantile for the interval
//! of the mean.
//!
//! The t quantile is computed, not looked up: the t distribution's CDF is written through the
//! regularised incomplete beta function (continued fraction, modified Lentz), and the quantile
//! is found by bisection on that CDF to 1e-12 relative. For 1 and 2 degrees of freedom the
//! closed forms are used (and serve the tests as analytic references). The result agrees with
//! printed tables to every printed digit (t(0.975, 4) = 2.7764, t(0.975, 19) = 2.0930,
//! t(0.975, 24) = 2.0639).

use serde::{Deserialize, Serialize};

/// Summary of a set of RMS accelerations (per-sequence RMS of a group, or per-realisation RMS
/// of a simulation), all in m/s^2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RmsStats {
    /// Number of values (sequences or realisations).
    pub n: usize,
    /// Arithmetic mean, m/s^2.
    pub mean_mps2: f64,
    /// Sample standard deviation (divisor n - 1), m/s^2; `None` for a single value.
    pub sd_mps2: Option<f64>,
    /// Smallest value, m/s^2.
    pub min_mps2: f64,
    /// Largest value, m/s^2.
    pub max_mps2: f64,
    /// 95 % confidence interval of the mean, `[lo, hi]` m/s^2: mean -/+ t(0.975, n - 1) sd / sqrt(n);
    /// `None` for a single value.
    pub ci95_mps2: Option<[f64; 2]>,
}

impl RmsStats {
    /// Summarise `values`. `None` when there are none. The caller checks that they are finite.
    pub fn of(values: &[f64]) -> Option<RmsStats> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (sd, ci) = if n >= 2 {
            let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
            let sd = (ss / (n - 1) as f64).sqrt();
            let half = student_t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt();
            (Some(sd), Some([mean - half, mean + half]))
        } else {
            (None, None)
        };
        Some(RmsStats {
            n,
            mean_mps2: mean,
            sd_mps2: sd,
            min_mps2: min,
            max_mps2: max,
            ci95_mps2: ci,
        })
    }

    /// True when `x` lies within `[min, max]` (both ends included).
    pub fn contains(&self, x: f64) -> bool {
        self.min_mps2 <= x && x <= self.max_mps2
    }
}

/// Quantile of Student's t distribution: the `t` with P(T <= t) = `p`, for `df` > 0 degrees of
/// freedom and 0 < `p` < 1. Returns NaN outside that domain.
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && df > 0.0 && df.is_finite()) {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    if p < 0.5 {
        return -student_t_quantile(1.0 - p, df);
    }
    if df == 1.0 {
        return (std::f64::consts::PI * (p - 0.5)).tan();
    }
    if df == 2.0 {
        return (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
    }
    // Bracket, then bisect on the CDF (monotone); 200 halvings are far more than enough.
    let mut lo = 0.0_f64;
    let mut hi = 1.0_f64;
    while student_t_cdf(hi, df) < p {
        lo = hi;
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// CDF of Student's t distribution with `df` degrees of freedom at `t`.
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    // P(|T| > |t|) = I_{df / (df + t^2)}(df / 2, 1 / 2).
    let x = df / (df + t * t);
    let tail = 0.5 * reg_inc_beta(0.5 * df, 0.5, x);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// Regularised incomplete beta function I_x(a, b) for a, b > 0, 0 <= x <= 1.
fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    // The continued fraction converges fast for x < (a + 1) / (a + b + 2); use the symmetry
    // I_x(a, b) = 1 - I_{1-x}(b, a) on the other side.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cont_frac(a, b, x) / a
    } else {
        1.0 - front * beta_cont_frac(b, a, 1.0 - x) / b
    }
}

/// Continued fraction of the incomplete beta function, evaluated by the modified Lentz method.
fn beta_cont_frac(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    const EPS: f64 = 1e-16;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - (a + b) * x / (a + 1.0));
    let mut f = d;
    for m in 1..=10_000 {
        let m = m as f64;
        // Even step: d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m)).
        let num = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        d = 1.0 / guard(1.0 + num * d);
        c = guard(1.0 + num / c);
        f *= c * d;
        // Odd step: d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)).
        let num = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
        d = 1.0 / guard(1.0 + num * d);
        c = guard(1.0 + num / c);
        let step = c * d;
        f *= step;
        if (step - 1.0).abs() < EPS {
            break;
        }
    }
    f
}

/// ln Gamma(x) for x > 0: Stirling's series at x >= 15 (truncation error below 1e-15 there), shifted
/// down by the recurrence Gamma(x + 1) = x Gamma(x) for smaller x.
fn ln_gamma(x: f64) -> f64 {
    let mut shift = 0.0;
    let mut z = x;
    while z < 15.0 {
        shift += z.ln();
        z += 1.0;
    }
    let inv = 1.0 / z;
    let inv2 = inv * inv;
    let series = inv
        * (1.0 / 12.0
            - inv2 * (1.0 / 360.0 - inv2 * (1.0 / 1260.0 - inv2 * (1.0 / 1680.0 - inv2 / 1188.0))));
    (z - 0.5) * z.ln() - z + 0.5 * (2.0 * std::f64::consts::PI).ln() + series - shift
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_known_values() {
        // Gamma(1) = Gamma(2) = 1, Gamma(1/2) = sqrt(pi), Gamma(5) = 24, Gamma(20.5) from the
        // recurrence from sqrt(pi).
        assert!(ln_gamma(1.0).abs() < 1e-14);
        assert!(ln_gamma(2.0).abs() < 1e-14);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        let mut g = std::f64::consts::PI.sqrt().ln();
        let mut z = 0.5;
        while z < 20.5 {
            g += f64::ln(z);
            z += 1.0;
        }
        assert!((ln_gamma(20.5) - g).abs() < 1e-12);
    }

    #[test]
    fn t_cdf_matches_closed_form_for_one_degree() {
        for &t in &[-5.0f64, -1.0, -0.2, 0.0, 0.3, 1.0, 2.5, 12.0] {
            let exact = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((student_t_cdf(t, 1.0) - exact).abs() < 1e-13, "t = {t}");
        }
    }

    #[test]
    fn t_cdf_matches_closed_form_for_two_degrees() {
        for &t in &[-3.0f64, -0.5, 0.0, 0.7, 4.0] {
            let exact = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!((student_t_cdf(t, 2.0) - exact).abs() < 1e-13, "t = {t}");
        }
    }

    #[test]
    fn t_quantile_table_values() {
        // Printed tables of Student's t, four decimals.
        let table = [
            (0.975, 1.0, 12.7062),
            (0.975, 2.0, 4.3027),
            (0.975, 3.0, 3.1824),
            (0.975, 4.0, 2.7764),
            (0.975, 9.0, 2.2622),
            (0.975, 19.0, 2.0930),
            (0.975, 24.0, 2.0639),
            (0.975, 30.0, 2.0423),
            (0.975, 120.0, 1.9799),
            (0.95, 10.0, 1.8125),
            (0.995, 5.0, 4.0321),
            (0.9, 15.0, 1.3406),
        ];
        for (p, df, t) in table {
            let q = student_t_quantile(p, df);
            assert!((q - t).abs() < 5e-5, "t({p}, {df}) = {q}, table {t}");
        }
    }

    #[test]
    fn t_quantile_is_the_inverse_of_the_cdf_and_tends_to_normal() {
        for &df in &[3.0, 7.0, 24.0, 500.0] {
            for &p in &[0.6, 0.9, 0.975, 0.999] {
                let q = student_t_quantile(p, df);
                assert!((student_t_cdf(q, df) - p).abs() < 1e-11);
                assert!((student_t_quantile(1.0 - p, df) + q).abs() < 1e-12);
            }
        }
        // Normal 97.5 % point 1.959964.
        assert!((student_t_quantile(0.975, 1e6) - 1.959964).abs() < 1e-5);
        assert!(student_t_quantile(1.0, 5.0).is_nan());
        assert!(student_t_quantile(0.9, 0.0).is_nan());
    }

    #[test]
    fn stats_by_hand() {
        // 1, 2, 3, 4: mean 2.5, sd sqrt(5/3), half-width t(0.975, 3) sd / 2.
        let s = RmsStats::of(&[2.0, 4.0, 1.0, 3.0]).unwrap();
        assert_eq!(s.n, 4);
        assert_eq!(s.mean_mps2, 2.5);
        assert_eq!((s.min_mps2, s.max_mps2), (1.0, 4.0));
        let sd = (5.0f64 / 3.0).sqrt();
        assert!((s.sd_mps2.unwrap() - sd).abs() < 1e-15);
        let half = 3.182446305284263 * sd / 2.0;
        let [lo, hi] = s.ci95_mps2.unwrap();
        assert!((lo - (2.5 - half)).abs() < 1e-9 && (hi - (2.5 + half)).abs() < 1e-9);
        assert!(s.contains(1.0) && s.contains(4.0) && !s.contains(4.0000001));

        let one = RmsStats::of(&[0.7]).unwrap();
        assert_eq!((one.sd_mps2, one.ci95_mps2), (None, None));
        assert!(RmsStats::of(&[]).is_none());
    }
}
