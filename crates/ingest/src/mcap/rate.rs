//! The sample rate of a signal whose messages do not say it, from their stamps.
//!
//! Given the stamps of consecutive messages and how many samples each holds, the stamps are
//! fitted by least squares to a line in the sample index (`t = t0 + n / rate`). The rate
//! reported is the simplest fraction `p / q` (smallest `q`, at most [`MAX_DENOMINATOR`])
//! inside the fit's uncertainty, so 2048-Hz stamps rounded to whole ns give 2048 exactly, and
//! 51200/30 Hz stamps give 5120/3; when no such fraction fits, the fitted value itself. The
//! uncertainty is the largest of 2 ns (the rounding of two stamps) and the largest residual,
//! over the time the stamps span.

/// Messages looked at to estimate a rate (the first ones of the signal).
pub(crate) const RATE_BLOCKS: usize = 16;

/// Largest denominator of the fraction a rate is snapped to.
const MAX_DENOMINATOR: u64 = 1000;

/// What the stamps say about the rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RateFit {
    pub rate_hz: f64,
    /// Largest deviation of a stamp from the fitted line, in sample periods.
    pub worst_residual: f64,
}

impl RateFit {
    /// Whether the stamps lie on a uniform grid (every one within a quarter period of it).
    pub(crate) fn is_uniform(&self) -> bool {
        self.worst_residual < 0.25
    }
}

/// Fit the rate of messages stamped `t_ns` holding `len` samples each, in order; `None` with
/// fewer than two messages, no samples, or stamps that do not advance.
pub(crate) fn fit(blocks: &[(i128, usize)]) -> Option<RateFit> {
    if blocks.len() < 2 {
        return None;
    }
    let t0 = blocks[0].0;
    let mut n = 0usize;
    let pts: Vec<(f64, f64)> = blocks
        .iter()
        .map(|&(t, len)| {
            let p = (n as f64, (t - t0) as f64);
            n += len;
            p
        })
        .collect();
    let k = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / k, b + y / k));
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + (x - mx) * (x - mx), b + (x - mx) * (y - my))
    });
    if sxx <= 0.0 {
        return None;
    }
    let ns_per_sample = sxy / sxx;
    if !(ns_per_sample.is_finite() && ns_per_sample > 0.0) {
        return None;
    }
    let worst_ns = pts
        .iter()
        .map(|&(x, y)| (y - (my + ns_per_sample * (x - mx))).abs())
        .fold(0.0, f64::max);
    let span_ns = pts.last().map_or(0.0, |p| p.1).abs().max(1.0);
    let raw = 1e9 / ns_per_sample;
    let rel = 2.0 * worst_ns.max(2.0) / span_ns;
    let rate_hz = simplest(raw * (1.0 - rel), raw * (1.0 + rel)).unwrap_or(raw);
    Some(RateFit {
        rate_hz,
        worst_residual: worst_ns / ns_per_sample,
    })
}

/// The fraction with the smallest denominator in `[lo, hi]` (0 < lo <= hi), if its
/// denominator is at most [`MAX_DENOMINATOR`] (continued fractions, Stern-Brocot order).
fn simplest(lo: f64, hi: f64) -> Option<f64> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return None;
    }
    // Convergent matrices: (p1, q1) = (1, 0), (p0, q0) = (0, 1).
    let (mut p0, mut q0, mut p1, mut q1) = (0u64, 1u64, 1u64, 0u64);
    let (mut a, mut b) = (lo, hi);
    for _ in 0..40 {
        let f = a.floor();
        if f + 1.0 <= b || f == a {
            // An integer lies in [a, b]: the smallest one above a (or a itself).
            let m = if f == a { f } else { f + 1.0 } as u64;
            let (p, q) = (m * p1 + p0, m * q1 + q0);
            return (q <= MAX_DENOMINATOR && q > 0).then(|| p as f64 / q as f64);
        }
        let m = f as u64;
        (p0, q0, p1, q1) = (p1, q1, m * p1 + p0, m * q1 + q0);
        if q1 > MAX_DENOMINATOR {
            return None;
        }
        let (na, nb) = (1.0 / (b - f), 1.0 / (a - f));
        (a, b) = (na, nb);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamps(rate: f64, lens: &[usize], jitter_ns: &[i128]) -> Vec<(i128, usize)> {
        let mut n = 0usize;
        lens.iter()
            .enumerate()
            .map(|(i, &l)| {
                let t = 1_700_000_000_000_000_000i128
                    + (n as f64 * 1e9 / rate).round() as i128
                    + jitter_ns.get(i).copied().unwrap_or(0);
                n += l;
                (t, l)
            })
            .collect()
    }

    #[test]
    fn rounded_stamps_give_the_exact_rate() {
        for rate in [2048.0, 1000.0, 2560.0, 51200.0, 5120.0 / 3.0, 100.0, 1.0] {
            let f = fit(&stamps(rate, &[256; 16], &[])).unwrap();
            assert_eq!(f.rate_hz, rate, "{rate}");
            assert!(f.is_uniform());
            // One sample per message, as sensor_msgs/Imu.
            let f = fit(&stamps(rate, &[1; 16], &[])).unwrap();
            assert!(
                (f.rate_hz - rate).abs() < 1e-9 * rate,
                "{rate}: {}",
                f.rate_hz
            );
        }
        // Blocks of unequal length.
        let f = fit(&stamps(2048.0, &[100, 300, 17, 256, 256], &[])).unwrap();
        assert_eq!(f.rate_hz, 2048.0);
    }

    #[test]
    fn jittered_and_irregular_stamps() {
        // 20 us of jitter on 125 ms blocks: still 2048 (the uncertainty covers it).
        let j = [0, 20_000, -15_000, 5_000, -20_000, 10_000, 0, 3_000];
        let f = fit(&stamps(2048.0, &[256; 8], &j)).unwrap();
        assert_eq!(f.rate_hz, 2048.0);
        assert!(f.is_uniform());
        // GPS fixes at irregular times: not uniform.
        let irregular = [
            (0, 1),
            (1_000_000_000, 1),
            (1_400_000_000, 1),
            (3_000_000_000, 1),
        ];
        assert!(!fit(&irregular).unwrap().is_uniform());
        assert_eq!(fit(&[(5, 3)]), None);
        assert_eq!(fit(&[(5, 0), (9, 0)]), None);
        assert_eq!(fit(&[(5, 3), (5, 3)]), None);
        assert_eq!(fit(&[(9, 3), (5, 3)]), None);
    }

    #[test]
    fn simplest_fraction() {
        assert_eq!(simplest(2047.9, 2048.1), Some(2048.0));
        assert_eq!(simplest(1706.66, 1706.67), Some(5120.0 / 3.0));
        assert_eq!(simplest(0.33, 0.34), Some(1.0 / 3.0));
        assert_eq!(simplest(3.0, 3.0), Some(3.0));
        assert_eq!(
            simplest(std::f64::consts::PI, std::f64::consts::PI + 1e-12),
            None
        );
        assert_eq!(simplest(-1.0, 1.0), None);
    }
}
