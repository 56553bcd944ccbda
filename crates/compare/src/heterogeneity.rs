//! Track that varies more than the model's: the spread of the measured RMS between a group's
//! blocks (its recordings, and the 2000 m sections within them) against the spread the
//! predictive replicates give for the same layout, the test of the model's track assumption,
//! and the studentised replicates that widen the intervals by the excess.
//!
//! # The statistic
//! A group's sequences are cut into blocks at one level: by recording, or by (recording,
//! 2000 m section holding the sequence's midpoint). With `n_j` sequences in block j
//! (`w_j = n_j / n`) and `y_j` the log of the block's mean RMS, the between-block spread is
//! `Q = sum_j w_j (y_j - ybar)^2`, `ybar = sum_j w_j y_j`: per channel, and for the test on
//! the mean over the four channels of `y_j` (one number per group and level). Every
//! replicate of the predictive check gives `Q_b` for the same blocks on model track, so
//! `q = Q / mean_b(Q_b)` is how much more (or less) the campaign's blocks differ than model
//! track would make them, in variance.
//!
//! # The test
//! `ratio = sqrt(q)` (of the channel-mean statistic): 1 on model track. Its 95 % interval is
//! `sqrt(Q / q_0.975(Q_b))` to `sqrt(Q / q_0.025(Q_b))` (Q as a scale times the model's
//! distribution: exact when the extra variation multiplies the model's block deviations), the
//! p-value `(1 + #{Q_b >= Q}) / (B + 1)`. `tau` is the excess standard deviation of ln(block
//! level), `sqrt(max(0, Q - mean Q_b) / (1 - sum w_j^2))` (the moment estimate of a
//! random-effects model with independent block effects).
//!
//! # The widening
//! Under the model the log of a group mean deviates from its centre `l = mean_b ln Y_b` by
//! `ln Y_b - l`. If real track scales those deviations by an unknown factor rho (between
//! recordings, or between sections), `q` estimates rho^2 from the same campaign, and the
//! studentised deviation `(ln Y - l) / sqrt(q)` has the same distribution whatever rho is:
//! the replicates give it, `(ln Y_b - l) / sqrt(q_b)`, each with its own `q_b`. So the
//! measured side of replicate b becomes `exp(l + sqrt(q) (ln Y_b - l) / sqrt(q_b))`: the
//! model's spread times the observed excess, with the small-sample tails of an estimated
//! spread built in (like Student's t over Knapp-Hartung's normal, but from the exact
//! replicates: with J blocks about t with J - 1 degrees of freedom). The intervals are the
//! hull of the model's and of each level's studentised one, so they are never narrower than
//! the model's (the model's spread is the floor the data can only widen) and hold under
//! either kind of variation.

use super::input::MeasuredSequence;
use super::interval::{quantile_sorted, sorted};
use bogieval_core::channel::{CHANNELS, ChannelSet, PerChannel};
use bogieval_core::config::TrackSpread;
use serde::{Deserialize, Serialize};

/// A test is called significant (and warned about) below this p-value.
pub const SIGNIFICANCE: f64 = 0.05;

/// How a group's sequences are cut into blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockLevel {
    /// One block per recording.
    Recordings,
    /// One block per (recording, 2000 m track section of the sequence's midpoint).
    Sections,
}

impl BlockLevel {
    /// In words ("recordings", "track sections").
    pub fn words(self) -> &'static str {
        match self {
            BlockLevel::Recordings => "recordings",
            BlockLevel::Sections => "track sections",
        }
    }
}

/// One cut of a group's sequences into blocks, with the replicates' between-block spread.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockReplicates {
    pub level: BlockLevel,
    /// Number of blocks (at least 2).
    pub n_blocks: usize,
    /// The block of each of the group's sequences, in the group's order.
    pub block_of: Vec<usize>,
    /// `Q_b` per channel for every replicate (not written to reports).
    #[serde(skip)]
    pub spread: Vec<PerChannel<f64>>,
    /// `Q_b` of the channel-mean log block means for every replicate.
    #[serde(skip)]
    pub spread_mean: Vec<f64>,
}

/// The between-block spread `Q` of per-block sums of RMS (`sums[j][c]`, `counts[j]` values):
/// per channel, and of the mean over the channels of the log block means. Blocks without a
/// value are left out.
pub fn block_spread(sums: &[[f64; 4]], counts: &[usize]) -> ([f64; 4], f64) {
    block_spread_over(sums, counts, ChannelSet::ALL)
}

/// [`block_spread`] with the channel mean taken over `channels` only (a group that judges a
/// subset of the four); the per-channel spreads are all four's.
pub fn block_spread_over(
    sums: &[[f64; 4]],
    counts: &[usize],
    channels: ChannelSet,
) -> ([f64; 4], f64) {
    let n: usize = counts.iter().sum();
    if n == 0 {
        return ([0.0; 4], 0.0);
    }
    let mut logs: Vec<(f64, [f64; 4])> = Vec::with_capacity(counts.len());
    for (s, &k) in sums.iter().zip(counts) {
        if k > 0 {
            logs.push((
                k as f64 / n as f64,
                s.map(|v| (v / k as f64).max(f64::MIN_POSITIVE).ln()),
            ));
        }
    }
    let spread = |f: &dyn Fn(&[f64; 4]) -> f64| {
        let m: f64 = logs.iter().map(|(w, y)| w * f(y)).sum();
        logs.iter()
            .map(|(w, y)| w * (f(y) - m).powi(2))
            .sum::<f64>()
    };
    let per = std::array::from_fn(|c| spread(&|y| y[c]));
    let mean = if channels.is_all() {
        spread(&|y| 0.25 * y.iter().sum::<f64>())
    } else {
        let k = channels.len().max(1) as f64;
        spread(&|y| channels.iter().map(|c| y[c.index()]).sum::<f64>() / k)
    };
    (per, mean)
}

/// Sum the per-sequence RMS of `values` into `n_blocks` blocks.
pub fn sums_by_block(
    values: impl Iterator<Item = [f64; 4]>,
    block_of: &[usize],
    n_blocks: usize,
) -> (Vec<[f64; 4]>, Vec<usize>) {
    let mut sums = vec![[0.0; 4]; n_blocks];
    let mut counts = vec![0usize; n_blocks];
    for (v, &j) in values.zip(block_of) {
        for (s, x) in sums[j].iter_mut().zip(v) {
            *s += x;
        }
        counts[j] += 1;
    }
    (sums, counts)
}

/// The test of the model's track assumption at one block level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpreadTest {
    pub level: BlockLevel,
    /// Blocks the group's sequences fall into.
    pub blocks: usize,
    /// Measured between-block spread over model track's (ratio of standard deviations of
    /// the log block means, the four channels' mean): 1 when the track varies as the
    /// model's.
    pub ratio: f64,
    /// Its 95 % interval.
    pub ratio_ci95: [f64; 2],
    /// P-value of "the track varies between these blocks as model track does" against
    /// "more".
    pub p_value: f64,
    /// The same ratio per channel.
    pub ratio_per_channel: PerChannel<f64>,
    /// Excess standard deviation of ln(block level) over the model's, random-effects
    /// moment estimate (0 when the spread is not above the model's).
    pub tau: f64,
}

/// A group's heterogeneity: the tests and what they did to the intervals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heterogeneity {
    /// `comparison.track_spread`: `campaign` widens the intervals, `model` only tests.
    pub track_spread: TrackSpread,
    /// One test per block level with at least two blocks (recordings, then sections; a cut
    /// that gives the same blocks as the one before is left out).
    pub tests: Vec<SpreadTest>,
    /// Some test has `p_value < 0.05`.
    pub significant: bool,
    /// Width of the reference level's 95 % deviation intervals over the model-only ones,
    /// per channel (1: not widened).
    pub width_factor: PerChannel<f64>,
}

impl Heterogeneity {
    /// True when some channel's interval was widened by more than 1 %.
    pub fn widened(&self) -> bool {
        self.width_factor.iter().any(|(_, f)| *f > 1.01)
    }

    /// The test with the largest ratio, if any.
    pub fn strongest(&self) -> Option<&SpreadTest> {
        self.tests.iter().max_by(|a, b| a.ratio.total_cmp(&b.ratio))
    }
}

/// The studentisation of one block level: `sqrt(q)` per channel for the campaign and
/// `1 / sqrt(q_b)` per channel for every replicate.
pub(super) struct Studentised {
    k_obs: PerChannel<f64>,
    inv: Vec<PerChannel<f64>>,
}

/// The smallest `q_b` a replicate is divided by (two blocks with equal means would give 0).
const Q_FLOOR: f64 = 1e-12;

/// Test every block level of a group and, under `campaign` spread, studentise it.
pub(super) fn assess(
    sequences: &[MeasuredSequence],
    blocks: &[BlockReplicates],
    mode: TrackSpread,
    channels: ChannelSet,
) -> (Heterogeneity, Vec<Studentised>) {
    let mut tests = Vec::new();
    let mut studs = Vec::new();
    for br in blocks {
        if br.n_blocks < 2 || br.spread.is_empty() || br.block_of.len() != sequences.len() {
            continue;
        }
        // A channel the group does not judge enters as a constant (no spread), never NaN.
        let (sums, counts) = sums_by_block(
            sequences.iter().map(|s| {
                CHANNELS.map(|c| {
                    if channels.contains(c) {
                        *s.rms_mps2.get(c)
                    } else {
                        1.0
                    }
                })
            }),
            &br.block_of,
            br.n_blocks,
        );
        let (q_obs, q_obs_mean) = block_spread_over(&sums, &counts, channels);
        let b = br.spread.len() as f64;
        let e0 = PerChannel::from_fn(|c| br.spread.iter().map(|q| *q.get(c)).sum::<f64>() / b);
        let e0_mean = br.spread_mean.iter().sum::<f64>() / b;
        let sorted_mean = sorted(&br.spread_mean);
        let exceed = br.spread_mean.iter().filter(|&&q| q >= q_obs_mean).count();
        let n: usize = counts.iter().sum();
        let sum_w2: f64 = counts.iter().map(|&k| (k as f64 / n as f64).powi(2)).sum();
        let tau2 = (q_obs_mean - e0_mean).max(0.0) / (1.0 - sum_w2).max(1e-12);
        tests.push(SpreadTest {
            level: br.level,
            blocks: br.n_blocks,
            ratio: (q_obs_mean / e0_mean).sqrt(),
            ratio_ci95: [
                (q_obs_mean / quantile_sorted(&sorted_mean, 0.975)).sqrt(),
                (q_obs_mean / quantile_sorted(&sorted_mean, 0.025).max(Q_FLOOR)).sqrt(),
            ],
            p_value: (1.0 + exceed as f64) / (b + 1.0),
            ratio_per_channel: PerChannel::from_fn(|c| (q_obs[c.index()] / e0.get(c)).sqrt()),
            tau: tau2.sqrt(),
        });
        if mode == TrackSpread::Campaign {
            studs.push(Studentised {
                k_obs: PerChannel::from_fn(|c| (q_obs[c.index()] / e0.get(c)).sqrt()),
                inv: br
                    .spread
                    .iter()
                    .map(|q| PerChannel::from_fn(|c| (e0.get(c) / q.get(c).max(Q_FLOOR)).sqrt()))
                    .collect(),
            });
        }
    }
    let significant = tests.iter().any(|t| t.p_value < SIGNIFICANCE);
    (
        Heterogeneity {
            track_spread: mode,
            tests,
            significant,
            width_factor: PerChannel::from_array([1.0; 4]),
        },
        studs,
    )
}

/// The replicates' relative group means `y` studentised by `st` (see the module docs).
pub(super) fn widen(y: &[PerChannel<f64>], st: &Studentised) -> Vec<PerChannel<f64>> {
    let b = y.len() as f64;
    let centre = PerChannel::from_fn(|c| y.iter().map(|v| v.get(c).ln()).sum::<f64>() / b);
    y.iter()
        .zip(&st.inv)
        .map(|(v, inv)| {
            PerChannel::from_fn(|c| {
                let l = *centre.get(c);
                (l + st.k_obs.get(c) * (v.get(c).ln() - l) * inv.get(c)).exp()
            })
        })
        .collect()
}

/// The 95 % interval of a group's measured mean relative to the mean, per channel (lo / m,
/// hi / m): what `validate` reports as `mean_ci95_mps2`. From the model's replicates
/// `relative_means` (centred by their mean of Y), hulled under `mode = campaign` with one
/// set studentised by each block level of `blocks` (see the module docs, "The widening").
/// `calibrate` weights the group means by it, so its fit and the verdict carry the same
/// uncertainty.
pub fn relative_mean_interval(
    sequences: &[MeasuredSequence],
    relative_means: &[PerChannel<f64>],
    blocks: &[BlockReplicates],
    mode: TrackSpread,
    channels: ChannelSet,
) -> PerChannel<[f64; 2]> {
    let (_, studs) = assess(sequences, blocks, mode, channels);
    let mut ysets: Vec<Vec<PerChannel<f64>>> = vec![relative_means.to_vec()];
    for st in &studs {
        ysets.push(widen(relative_means, st));
    }
    mean_interval_of(&ysets, &PerChannel::from_array([1.0; 4]))
}

/// The measured means' 95 % intervals, `m` per channel times [`relative_mean_interval`],
/// from the sets of measured-side replicates (the model's first).
pub(super) fn mean_interval_of(
    ysets: &[Vec<PerChannel<f64>>],
    m: &PerChannel<f64>,
) -> PerChannel<[f64; 2]> {
    let base = &ysets[0];
    let b = base.len() as f64;
    PerChannel::from_fn(|c| {
        let mean_y = base.iter().map(|r| *r.get(c)).sum::<f64>() / b;
        let m = *m.get(c);
        hull(ysets.iter().map(|y| {
            let s = sorted(&y.iter().map(|r| *r.get(c)).collect::<Vec<_>>());
            [
                m * mean_y / quantile_sorted(&s, 0.975),
                m * mean_y / quantile_sorted(&s, 0.025),
            ]
        }))
    })
}

/// The hull of intervals.
pub(super) fn hull(intervals: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    intervals.fold([f64::INFINITY, f64::NEG_INFINITY], |a, b| {
        [a[0].min(b[0]), a[1].max(b[1])]
    })
}

/// The sentence reports print for a group's strongest test ("the sequences at 117 km/h vary
/// 2.30 x more between recordings (6 blocks) than model track would make them (95 %:
/// 1.60-3.40, p = 0.002)").
pub fn describe_test(speed_kmh: f64, t: &SpreadTest) -> String {
    format!(
        "the sequences at {speed_kmh:.0} km/h vary {:.2} x {} between {} ({} blocks) than \
         model track would make them (95 %: {:.2}-{:.2}, {})",
        if t.ratio >= 1.0 {
            t.ratio
        } else {
            1.0 / t.ratio
        },
        if t.ratio >= 1.0 { "more" } else { "less" },
        t.level.words(),
        t.blocks,
        t.ratio_ci95[0],
        t.ratio_ci95[1],
        fmt_p(t.p_value),
    )
}

/// A p-value as reports print it: "p = 0.03", or "p below 0.001".
pub fn fmt_p(p: f64) -> String {
    if p < 0.001 {
        "p below 0.001".to_string()
    } else if p < 0.01 {
        format!("p = {p:.3}")
    } else {
        format!("p = {p:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_by_hand() {
        // Two blocks of equal weight, means e and 1: logs 1 and 0, Q = 0.25.
        let e = std::f64::consts::E;
        let (per, mean) = block_spread(&[[2.0 * e; 4], [2.0; 4]], &[2, 2]);
        for q in per {
            assert!((q - 0.25).abs() < 1e-12);
        }
        assert!((mean - 0.25).abs() < 1e-12);
        // Weights 3:1, logs 0 and 1: mean 0.25, Q = 0.75 * 0.0625 + 0.25 * 0.5625 = 0.1875.
        let (per, _) = block_spread(&[[3.0; 4], [e; 4]], &[3, 1]);
        assert!((per[0] - 0.1875).abs() < 1e-12);
        // One block: no spread.
        assert_eq!(block_spread(&[[1.0; 4]], &[3]).1, 0.0);
        let (s, k) = sums_by_block([[1.0; 4], [2.0; 4], [4.0; 4]].into_iter(), &[0, 1, 0], 2);
        assert_eq!((s[0][0], s[1][0], k), (5.0, 2.0, vec![2, 1]));
    }

    #[test]
    fn widening_scales_the_deviations_by_the_observed_over_the_replicate_excess() {
        let y: Vec<PerChannel<f64>> = [0.9, 1.0, 1.1]
            .iter()
            .map(|&v| PerChannel::from_array([v; 4]))
            .collect();
        let st = Studentised {
            k_obs: PerChannel::from_array([2.0; 4]),
            inv: vec![PerChannel::from_array([1.0; 4]); 3],
        };
        let w = widen(&y, &st);
        let l = (0.9f64.ln() + 1.1f64.ln()) / 3.0;
        for (a, b) in y.iter().zip(&w) {
            let want = (l + 2.0 * (a.axle1.ln() - l)).exp();
            assert!((b.axle1 - want).abs() < 1e-12);
        }
        assert_eq!(hull([[1.0, 2.0], [0.5, 1.5]].into_iter()), [0.5, 2.0]);
    }
}
