//! Planning on track that varies more than the model's: a between-block standard deviation
//! `tau` of ln(track level), between recordings or between 2000 m blocks of distance, as
//! `bogieval fixture --quality-spread` and the OC bench's `--between` make it, or as a
//! previous campaign measured it (`comparison.groups[].heterogeneity.tests[].tau`).
//!
//! # What the plan assumes
//! J blocks with shares `w_j` of the group's sequences (`sum w_j = 1`). Block j's track level
//! is the model's times `f_j = exp(tau z_j - tau^2 / 2)` (z_j standard normal, mean factor 1),
//! so the measured group mean is the model's (a replicate of [`super`]) times
//! `F = sum_j w_j f_j`, and its log varies by about `sigma_y^2 + tau^2 sum_j w_j^2` (with
//! `sigma_y` the model's own spread of the log group mean): for J equal blocks
//! `sigma_model^2 / n + tau^2 / J`. More sequences on the same blocks shrink only the first
//! term.
//!
//! # The interval it is judged with
//! `validate` (under `comparison.track_spread = "campaign"`) widens each interval to the hull
//! of the model-only one and one studentised by `q = Q / E(Q_b)`, the campaign's between-block
//! spread of log block means over the model's ([`crate::heterogeneity`]). The plan draws that
//! `Q` with the same blocks: block log means `y_j = sigma_b m_j + tau z_j` (`m_j` standard
//! normal, `sigma_b^2 = sigma_y^2 / sum w_j^2` the model's variance of one block's log mean,
//! `E(Q_b) = sigma_b^2 (1 - sum w_j^2)`), so `q` holds the same `z_j` as `F`. The studentised
//! interval of the log of V is `mean ln V -/+ sqrt((t_(J-1) sqrt(q) sigma_y)^2 + (z
//! sigma_z)^2)`: Student's t quantile with J - 1 degrees of freedom on the measured side
//! (the tails the studentised replicates have), the normal one on the simulated side
//! (`sigma_z`, the spread of the resampled simulated mean). A group in one block keeps the
//! model-only interval, as `validate` does. The approximation: normal block effects, and only
//! the named level studentised (`validate` also studentises the other level and takes the
//! hull, which can only widen further).

use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_model::seeds;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Length of a block of distance, m: the model's (and the fixture's) track section.
pub const BLOCK_M: f64 = 2000.0;

/// Recording counts the plan evaluates when the spread is between recordings.
pub const RECORDINGS: [usize; 24] = [
    1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 40, 50, 60, 80, 100, 120, 150, 200, 250, 300, 400,
];

/// Between what the extra spread lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SpreadBetween {
    /// Between recordings (each on its own stretch of line): blocks are recordings of
    /// `sequences_per_recording` sequences each.
    Recordings,
    /// Between 2000 m blocks of distance along the line: the run's sequences end to end fall
    /// into blocks by their midpoints.
    Blocks,
}

impl SpreadBetween {
    /// In words.
    pub fn words(self) -> &'static str {
        match self {
            SpreadBetween::Recordings => "recordings",
            SpreadBetween::Blocks => "2000 m blocks",
        }
    }
}

/// The extra spread the plan assumes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// tau: standard deviation of ln(track level) between blocks beyond the model's.
    pub tau: f64,
    pub between: SpreadBetween,
    /// Sequences at the speed in each recording (between recordings only).
    pub sequences_per_recording: usize,
    /// Where tau came from, in words ("--spread 0.35", "report.json, group 117 km/h").
    pub source: String,
}

/// The shares of the sequences per block for a layout of `n` sequences.
pub(super) fn block_weights(spread: &Spread, n: usize, window_m: f64) -> Vec<f64> {
    match spread.between {
        SpreadBetween::Recordings => {
            let j = n.div_ceil(spread.sequences_per_recording.max(1));
            vec![1.0 / j as f64; j]
        }
        SpreadBetween::Blocks => {
            let mut counts: Vec<usize> = Vec::new();
            for i in 0..n {
                let j = (((i as f64 + 0.5) * window_m) / BLOCK_M).floor() as usize;
                if counts.len() <= j {
                    counts.resize(j + 1, 0);
                }
                counts[j] += 1;
            }
            counts
                .into_iter()
                .filter(|&k| k > 0)
                .map(|k| k as f64 / n as f64)
                .collect()
        }
    }
}

/// One standard normal (Box-Muller; `rand` alone has no normal distribution).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// What the spread does to each replicate of one campaign size: the factor on the measured
/// mean, and the studentised intervals of V per channel (per-check and campaign-wide), when
/// there are at least two blocks.
pub(super) struct Draws {
    pub factor: Vec<f64>,
    pub check: Vec<PerChannel<[f64; 2]>>,
    pub campaign: Vec<PerChannel<[f64; 2]>>,
    pub blocks: usize,
}

/// The draws for `b` replicates with block shares `w`, the model's log spreads `ln_y` and
/// `ln_z` per channel (measured and simulated side), per-check tail `check_tail` and
/// campaign-wide tail `campaign_tail` (two-sided). `within`: the shares of the blocks the
/// interval is studentised over instead, with no extra spread between them (one recording:
/// its factor is invisible in its data, and `validate` studentises its 2000 m sections).
#[allow(clippy::too_many_arguments)]
pub(super) fn draws(
    tau: f64,
    w: &[f64],
    within: Option<&[f64]>,
    ln_y: &[Vec<f64>],
    ln_z: &[Vec<f64>],
    seed: u64,
    n: usize,
    check_tail: f64,
    campaign_tail: f64,
) -> Draws {
    let b = ln_y[0].len();
    let (wq, tau_q) = match within {
        Some(v) => (v, 0.0),
        None => (w, tau),
    };
    let j = wq.len();
    let sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1).max(1) as f64).sqrt()
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sigma_y: Vec<f64> = ln_y.iter().map(|v| sd(v)).collect();
    let sigma_z: Vec<f64> = ln_z.iter().map(|v| sd(v)).collect();
    let centre: Vec<f64> = (0..4).map(|c| mean(&ln_y[c]) - mean(&ln_z[c])).collect();
    let sum_w2: f64 = wq.iter().map(|x| x * x).sum();
    // The model's spread of one block's log mean, from the channels' mean sigma_y.
    let sigma_y_mean = sigma_y.iter().sum::<f64>() / 4.0;
    let sigma_b = sigma_y_mean / sum_w2.sqrt();
    let e_q = sigma_b * sigma_b * (1.0 - sum_w2);
    let df = (j as f64 - 1.0).max(1.0);
    let quant = |tail: f64| {
        (
            crate::student_t_quantile(1.0 - 0.5 * tail, df),
            crate::student_t_quantile(1.0 - 0.5 * tail, 1e9),
        )
    };
    let (t_check, z_check) = quant(check_tail);
    let (t_camp, z_camp) = quant(campaign_tail);
    let mut factor = Vec::with_capacity(b);
    let mut check = Vec::with_capacity(b);
    let mut campaign = Vec::with_capacity(b);
    for i in 0..b {
        let mut rng =
            ChaCha8Rng::seed_from_u64(seeds::derive(seed, &format!("plan-spread-{n}"), i as u64));
        let mut f = 0.0;
        let mut zs = Vec::with_capacity(w.len());
        for &wj in w {
            let z = normal(&mut rng);
            f += wj * (tau * z - 0.5 * tau * tau).exp();
            zs.push(z);
        }
        factor.push(f);
        if j < 2 || e_q <= 0.0 {
            continue;
        }
        let y: Vec<f64> = (0..j)
            .map(|k| sigma_b * normal(&mut rng) + tau_q * zs.get(k).copied().unwrap_or(0.0))
            .collect();
        let ybar: f64 = wq.iter().zip(&y).map(|(a, b)| a * b).sum();
        let q = wq
            .iter()
            .zip(&y)
            .map(|(a, b)| a * (b - ybar).powi(2))
            .sum::<f64>()
            / e_q;
        let interval = |t: f64, z: f64| {
            PerChannel::from_fn(|c| {
                let k = c.index();
                let h = ((t * q.sqrt() * sigma_y[k]).powi(2) + (z * sigma_z[k]).powi(2)).sqrt();
                [(centre[k] - h).exp(), (centre[k] + h).exp()]
            })
        };
        check.push(interval(t_check, z_check));
        campaign.push(interval(t_camp, z_camp));
    }
    Draws {
        factor,
        check,
        campaign,
        blocks: w.len(),
    }
}

/// The log of every replicate's measured-side relative mean `y` and simulated ratio `z`,
/// per channel ([`CHANNELS`] order).
pub(super) fn logs(y: &[PerChannel<f64>], z: &[PerChannel<f64>]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let per = |v: &[PerChannel<f64>]| {
        CHANNELS
            .iter()
            .map(|&c| v.iter().map(|x| x.get(c).ln()).collect())
            .collect()
    };
    (per(y), per(z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_by_midpoint_and_recordings_by_count() {
        let s = Spread {
            tau: 0.2,
            between: SpreadBetween::Blocks,
            sequences_per_recording: 1,
            source: String::new(),
        };
        // 650 m windows: midpoints 325, 975, 1625, 2275, 2925 m -> 3 in block 0, 2 in block 1.
        let w = block_weights(&s, 5, 650.0);
        assert_eq!(w, vec![0.6, 0.4]);
        let r = Spread {
            between: SpreadBetween::Recordings,
            sequences_per_recording: 4,
            ..s
        };
        assert_eq!(block_weights(&r, 12, 650.0), vec![1.0 / 3.0; 3]);
    }

    #[test]
    fn the_track_factor_has_mean_one_and_the_right_spread() {
        // Flat model replicates: all the spread is the track's, tau^2 / J in ln.
        let b = 4000;
        let ln_y = vec![vec![0.0; b]; 4];
        let ln_z = vec![vec![0.0; b]; 4];
        let j = 4;
        let d = draws(0.3, &vec![0.25; j], None, &ln_y, &ln_z, 7, 12, 0.05, 0.02);
        let m = d.factor.iter().sum::<f64>() / b as f64;
        assert!((m - 1.0).abs() < 0.01, "{m}");
        let l: Vec<f64> = d.factor.iter().map(|f| f.ln()).collect();
        let lm = l.iter().sum::<f64>() / b as f64;
        let sd = (l.iter().map(|x| (x - lm).powi(2)).sum::<f64>() / b as f64).sqrt();
        assert!((sd / (0.3 / 2.0) - 1.0).abs() < 0.08, "{sd}");
        assert_eq!(d.blocks, 4);
        // No model spread: e_q is 0, nothing to studentise by.
        assert!(d.check.is_empty());
    }

    #[test]
    fn studentised_intervals_cover_the_track_effect_about_as_asked() {
        // Model spread 3 % per group mean, tau 0.3 over 6 recordings: the studentised
        // per-check interval of ln(V F) covers the truth (0) in about 95 % of replicates.
        let b = 4000;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let ln_y: Vec<Vec<f64>> = (0..4)
            .map(|_| (0..b).map(|_| 0.03 * normal(&mut rng)).collect())
            .collect();
        let ln_z = vec![vec![0.0; b]; 4];
        let d = draws(0.3, &[1.0 / 6.0; 6], None, &ln_y, &ln_z, 11, 6, 0.05, 0.02);
        let covered = (0..b)
            .filter(|&i| {
                let v = ln_y[0][i].exp() * d.factor[i];
                let [lo, hi] = d.check[i].axle1;
                // The deviation's interval covers the truth when V's interval holds V F.
                lo <= v && v <= hi
            })
            .count() as f64
            / b as f64;
        assert!((0.92..=0.98).contains(&covered), "{covered}");
    }
}
