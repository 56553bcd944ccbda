//! Intervals from the predictive replicates: of every deviation, of the measured means, of the
//! equivalent track, and the campaign-wide (simultaneous) intervals of the verdict's checks.
//!
//! # The pivot
//! Write the measured mean of a group and channel as `m = a mu Y` and the simulated mean as
//! `s = mu Z`: `mu` is the model's expected RMS, `a` the factor by which the real response
//! exceeds the model's (1 for a perfect model; the long-run deviation is
//! `delta = 100 (1 / a - 1)`), `Y` the campaign's sampling factor (its distribution is what
//! the predictive replicates give) and `Z` the simulation's own (the mean of R realisations
//! over its expectation; its distribution comes from resampling the R realisations). Then
//! `1 / a = (s / m) V` with `V = Y / Z`, and V's distribution does not depend on `a`:
//! replicate b gives `V_b = Y_b / Z_b`. The 95 % interval of delta is
//! `[100 ((s / m) q_0.025(V) - 1), 100 ((s / m) q_0.975(V) - 1)]`; it covers the true delta
//! in 95 % of campaigns when the replicates are right, whatever delta is (the deviation is a
//! scale: RMS is linear in the track amplitude). The measured mean's own interval, of the
//! long-run mean `a mu` at this speed, is `[m / q_0.975(Y), m / q_0.025(Y)]`.
//!
//! The simulation's `Z_b` resamples the R realisations with replacement, with the same
//! indices for every group, level and channel in replicate b (realisation r has seed
//! `seed + r` everywhere, so the groups' simulated means share their errors).
//!
//! # Campaign-wide intervals
//! The verdict's checks are several (groups x channels), and a campaign fails when any one
//! fails, so their false-fail rates add up. From the joint replicates: for each replicate the
//! smallest two-sided tail probability over the checks (by the rank of its `V_b` among each
//! check's replicates); the 5 % quantile gamma of that minimum is the per-check tail
//! probability at which all checks' intervals hold together with 95 % probability. The
//! simultaneous interval of a check is its `[q_gamma/2, q_1-gamma/2]` interval; with one check
//! gamma is 5 % and it equals the marginal one.

use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_model::seeds;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Quantile `p` (0..1) of sorted values, linear between order statistics (type 7).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let i = h.floor() as usize;
    let f = h - i as f64;
    if i + 1 >= n {
        sorted[n - 1]
    } else {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    }
}

/// Sorted copy.
pub fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// The resampling of the simulated means: for replicate b, R indices drawn with replacement
/// from 0..R, from the stream `seeds::derive(seed, "simulation-bootstrap-<R>", b)`.
pub fn bootstrap_indices(seed: u64, b: usize, r: usize) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seeds::derive(
        seed,
        &format!("simulation-bootstrap-{r}"),
        b as u64,
    ));
    (0..r).map(|_| rng.random_range(0..r)).collect()
}

/// `Z_b` per channel for every replicate: the resampled mean over the plain mean, of the
/// per-realisation RMS `values` (at least one).
pub fn simulation_ratios(
    values: &[PerChannel<f64>],
    indices: &[Vec<usize>],
) -> Vec<PerChannel<f64>> {
    let r = values.len() as f64;
    let mean = PerChannel::from_fn(|c| values.iter().map(|v| *v.get(c)).sum::<f64>() / r);
    indices
        .iter()
        .map(|idx| {
            let mut s = [0.0f64; 4];
            for &i in idx {
                for c in CHANNELS {
                    s[c.index()] += values[i].get(c);
                }
            }
            PerChannel::from_fn(|c| s[c.index()] / r / mean.get(c))
        })
        .collect()
}

/// The replicates' `V = Y / Z` of one check, sorted, with its quantiles.
#[derive(Debug, Clone)]
pub struct PivotSample {
    /// `V_b` in replicate order (for the joint, campaign-wide computation).
    pub values: Vec<f64>,
    /// The same, sorted.
    pub sorted: Vec<f64>,
}

impl PivotSample {
    pub fn new(values: Vec<f64>) -> PivotSample {
        let sorted = sorted(&values);
        PivotSample { values, sorted }
    }

    /// The interval `[q_(tail/2), q_(1 - tail/2)]` of V.
    pub fn two_sided(&self, tail: f64) -> [f64; 2] {
        [
            quantile_sorted(&self.sorted, 0.5 * tail),
            quantile_sorted(&self.sorted, 1.0 - 0.5 * tail),
        ]
    }

    /// Two-sided tail probability of replicate b's value among all, from its mid-rank.
    fn tail_of(&self, b: usize) -> f64 {
        let v = self.values[b];
        let below = self.sorted.partition_point(|&x| x < v);
        let not_above = self.sorted.partition_point(|&x| x <= v);
        let n = self.sorted.len() as f64;
        let mid = 0.5 * (below + not_above) as f64 / n;
        (2.0 * mid.min(1.0 - mid)).clamp(0.0, 1.0)
    }
}

/// The per-check tail probability gamma at which the two-sided intervals of all `checks` hold
/// together in `1 - family` of the replicates (see the module docs). With no check, `family`.
pub fn simultaneous_tail(checks: &[&PivotSample], family: f64) -> f64 {
    let Some(first) = checks.first() else {
        return family;
    };
    let b = first.values.len();
    let mins: Vec<f64> = (0..b)
        .map(|i| {
            checks
                .iter()
                .map(|c| c.tail_of(i))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let s = sorted(&mins);
    // The largest gamma with at most `family` of the replicates' minima below it; never wider
    // than the marginal interval.
    quantile_sorted(&s, family).min(family).max(1.0 / b as f64)
}

/// The deviation interval, %, for simulated over measured `t = s / m` and V's interval.
pub fn deviation_interval(t: f64, v: [f64; 2]) -> [f64; 2] {
    [100.0 * (t * v[0] - 1.0), 100.0 * (t * v[1] - 1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_hand() {
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile_sorted(&s, 0.0), 1.0);
        assert_eq!(quantile_sorted(&s, 1.0), 5.0);
        assert_eq!(quantile_sorted(&s, 0.5), 3.0);
        assert!((quantile_sorted(&s, 0.1) - 1.4).abs() < 1e-12);
        assert!(quantile_sorted(&[], 0.5).is_nan());
    }

    #[test]
    fn one_check_keeps_the_marginal_tail_and_independent_checks_share_it_out() {
        // Independent uniform-ish samples: with k independent checks the per-check tail is
        // about 1 - 0.95^(1/k) (Sidak).
        let n = 20_000;
        let make = |k: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(k);
            PivotSample::new((0..n).map(|_| rng.random_range(0.0..1.0)).collect())
        };
        let a = make(1);
        let g1 = simultaneous_tail(&[&a], 0.05);
        assert!((g1 - 0.05).abs() < 0.004, "{g1}");
        let many: Vec<PivotSample> = (0..8).map(make).collect();
        let refs: Vec<&PivotSample> = many.iter().collect();
        let g8 = simultaneous_tail(&refs, 0.05);
        let sidak = 1.0 - 0.95f64.powf(1.0 / 8.0);
        assert!((g8 - sidak).abs() < 0.0015, "{g8} vs {sidak}");
        // Identical checks behave as one.
        let same = simultaneous_tail(&[&a, &a, &a], 0.05);
        assert!((same - g1).abs() < 1e-12);
    }

    #[test]
    fn bootstrap_means_scatter_as_the_standard_error() {
        // R values with sd 1 about 10: the resampled mean over the mean has sd about
        // (1 / sqrt(R)) / 10.
        let r = 100;
        let vals: Vec<PerChannel<f64>> = (0..r)
            .map(|i| {
                let x = 10.0 + ((i as f64 + 0.5) / r as f64 - 0.5) * 12f64.sqrt();
                PerChannel::from_array([x; 4])
            })
            .collect();
        let idx: Vec<Vec<usize>> = (0..4000).map(|b| bootstrap_indices(3, b, r)).collect();
        let z = simulation_ratios(&vals, &idx);
        let v: Vec<f64> = z.iter().map(|p| p.axle1).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        let expect = (1.0 / (r as f64).sqrt()) / 10.0 * ((r - 1) as f64 / r as f64).sqrt();
        assert!(
            (m - 1.0).abs() < 1e-3 && (sd / expect - 1.0).abs() < 0.05,
            "{m} {sd} {expect}"
        );
    }
}
