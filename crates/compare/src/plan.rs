//! Planning a campaign: how many 20 s sequences at one speed the interval rule needs before
//! a perfect model passes with 90 % probability, and before a model off by
//! `rule_out_factor` x the tolerance (1.5 x) fails with 90 % probability.
//!
//! The same machinery as the verdict ([`crate::predictive`], [`crate::rule`]): for n
//! sequences end to end at the speed, on model track, B replicated campaigns give the
//! sampling distribution of the measured mean; the simulated mean's comes from resampling the
//! model's R realisations at the speed. A replicate is judged as `validate` would judge it,
//! with every deviation shifted by the assumed error of the model: 0 (perfect), `-k T` (the
//! simulation reads `k T` low on every channel) or `+k T` (high). The probabilities are the
//! shares of replicates that pass or fail. One speed group's four channels are judged
//! together; a campaign with several groups has more checks, so its campaign-wide intervals
//! are a little wider and it needs a little more data to fail a model. A campaign of fewer
//! than `comparison.min_sequences` sequences is not judged by `validate` (inconclusive), and so
//! not here either.
//!
//! With [`PlanRequest::spread`] the track varies more than the model's, between recordings or
//! between 2000 m blocks ([`spread`]): the measured side of every replicate is then multiplied
//! by the blocks' track factor and judged on the interval `validate` widens for it, so the
//! plan says how many recordings (or km of distinct track) are needed, not only sequences.

pub mod runs;
pub mod spread;

use crate::interval::{
    PivotSample, bootstrap_indices, deviation_interval, simulation_ratios, simultaneous_tail,
};
use crate::predictive::{self, ConstantRun, PredictiveOptions, TrackPool};
use crate::rule::{CAMPAIGN_ERROR, CHECK_TAIL};
use crate::{Outcome, decide};
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::{Config, Method};
use bogieval_model::{self as model, SimRequest, TrackMemo};
use bogieval_signal::{Band, BandPass};
use serde::Serialize;
use thiserror::Error;

/// Sequence counts the plan evaluates (up to 4 h at 20 s).
pub const COUNTS: [usize; 31] = [
    1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 18, 21, 24, 27, 30, 36, 42, 48, 54, 60, 72, 84, 96, 120,
    150, 180, 240, 360, 480, 720,
];

/// The probability the plan asks for.
pub const TARGET: f64 = 0.9;

/// A plan that cannot be made.
#[derive(Debug, Error)]
pub enum PlanError {
    #[error("plan option `{name}` = {value}: expected {expected}")]
    Option {
        name: &'static str,
        value: String,
        expected: String,
    },
    #[error("model: {0}")]
    Model(String),
}

/// What to plan for.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The test speed, km/h.
    pub speed_kmh: f64,
    /// |deviation| tolerance per channel, % (the config's axle and frame thresholds, or one
    /// value for all). Below 100 / `comparison.rule_out_factor` (66.7 % at 1.5): the model
    /// "k T low" reads 1 - k T / 100 of the truth.
    pub tolerance_pct: PerChannel<f64>,
    /// The setting one tolerance for all came from (`--tolerance`), named in errors; `None`
    /// when `tolerance_pct` holds the config's thresholds.
    pub tolerance_key: Option<&'static str>,
    /// Length of one sequence, s.
    pub sequence_s: f64,
    /// Sample rate the band-pass is designed at, Hz.
    pub sample_rate_hz: f64,
    /// Extra spread of the track between blocks (`None`: track varies as the model's).
    pub spread: Option<spread::Spread>,
}

impl PlanRequest {
    /// The config's thresholds, sequence length and output rate at `speed_kmh`.
    pub fn from_config(cfg: &Config, speed_kmh: f64) -> PlanRequest {
        PlanRequest {
            speed_kmh,
            tolerance_pct: PerChannel::from_fn(|c| crate::threshold_pct(&cfg.comparison, c)),
            tolerance_key: None,
            sequence_s: cfg.segmentation.sequence_s,
            sample_rate_hz: cfg.simulation.output_rate_hz,
            spread: None,
        }
    }
}

/// The rule's behaviour at one campaign size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanRow {
    /// Sequences at the speed, end to end.
    pub sequences: usize,
    /// Their running time, min.
    pub minutes: f64,
    /// Their length of track, km.
    pub km: f64,
    /// Recordings they are spread over (only with a spread between recordings).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recordings: Option<usize>,
    /// Blocks (recordings or 2000 m blocks) the spread is drawn over (only with a spread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocks: Option<usize>,
    /// Median half-width of the 95 % interval of the deviation over the replicates, per
    /// channel, percentage points.
    pub half_width_pct: PerChannel<f64>,
    /// A perfect model: probability of pass, of inconclusive and of fail.
    pub perfect_pass: f64,
    pub perfect_inconclusive: f64,
    pub perfect_fail: f64,
    /// A model `k T` low on every channel: probability of fail and of pass.
    pub low_fail: f64,
    pub low_pass: f64,
    /// A model `k T` high on every channel: probability of fail and of pass.
    pub high_fail: f64,
    pub high_pass: f64,
}

/// The plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub speed_kmh: f64,
    /// Tolerance per channel, %.
    pub tolerance_pct: PerChannel<f64>,
    /// The factor k of the "off" model (`comparison.rule_out_factor`).
    pub off_factor: f64,
    pub sequence_s: f64,
    /// Probability asked for.
    pub target: f64,
    pub rows: Vec<PlanRow>,
    /// Fewest sequences (of [`COUNTS`]) from which a perfect model passes with `target`
    /// probability; `None` within 720.
    pub to_pass: Option<usize>,
    /// Fewest sequences from which a model off by `k T` fails with `target` probability,
    /// whichever way it is off.
    pub to_fail: Option<usize>,
    /// How it was computed, in words.
    pub method: String,
    /// The extra track spread planned for (absent: track like the model's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread: Option<spread::Spread>,
    /// How many runs of another model a group needs (`plan --runs-spread`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub runs: Option<runs::RunsPlan>,
}

/// The first count from which `p` stays at or above the target.
fn first_staying(rows: &[PlanRow], p: impl Fn(&PlanRow) -> f64) -> Option<usize> {
    let mut found = None;
    for r in rows.iter().rev() {
        if p(r) >= TARGET {
            found = Some(r.sequences);
        } else {
            break;
        }
    }
    found
}

/// Make the plan. `memo` and `pool` may be shared with other work on the same config.
pub fn plan(
    cfg: &Config,
    req: &PlanRequest,
    pool: &TrackPool,
    memo: &TrackMemo,
) -> Result<Plan, PlanError> {
    let bad = |name, value: f64, expected: &str| PlanError::Option {
        name,
        value: value.to_string(),
        expected: expected.to_string(),
    };
    if !(req.speed_kmh.is_finite() && req.speed_kmh >= cfg.segmentation.min_speed_kmh) {
        return Err(bad(
            "--speed",
            req.speed_kmh,
            &format!(
                "a speed in km/h of at least segmentation.min_speed_kmh = {}",
                cfg.segmentation.min_speed_kmh
            ),
        ));
    }
    if req.speed_kmh > bogieval_model::track::MAX_SPEED_KMH {
        return Err(bad("--speed", req.speed_kmh, "at most 400 km/h"));
    }
    // The "low" model reads `1 - k T / 100` of the truth (validate's deviation d = -k T), so a
    // tolerance of 100 / k or more would ask for a simulation of zero or less.
    let k = cfg.comparison.rule_out_factor;
    let largest = 100.0 / k;
    for (c, &t) in req.tolerance_pct.iter() {
        let name = req.tolerance_key.unwrap_or(if c.is_axle() {
            "comparison.axle_threshold_pct"
        } else {
            "comparison.frame_threshold_pct"
        });
        if !(t.is_finite() && t > 0.0 && k * t < 100.0) {
            return Err(bad(
                name,
                t,
                &format!(
                    "a percentage > 0 and below {} (100 / comparison.rule_out_factor {}): the \
                     plan judges a model {} x the tolerance low, which reads zero or less from \
                     there",
                    crate::fmt_limit(largest),
                    crate::fmt_limit(k),
                    crate::fmt_limit(k),
                ),
            ));
        }
    }
    if !(req.sequence_s.is_finite() && req.sequence_s > 0.0) {
        return Err(bad(
            "segmentation.sequence_s",
            req.sequence_s,
            "a positive duration in s",
        ));
    }
    if let Some(sp) = &req.spread {
        if !(sp.tau.is_finite() && (0.0..=2.0).contains(&sp.tau)) {
            return Err(bad(
                "--spread",
                sp.tau,
                "a standard deviation of ln(track level) between 0 and 2 (0.35 is a campaign whose \
                 recordings differ by about 35 %)",
            ));
        }
        if sp.between == spread::SpreadBetween::Recordings
            && !(1..=COUNTS[COUNTS.len() - 1]).contains(&sp.sequences_per_recording)
        {
            return Err(bad(
                "--per-recording",
                sp.sequences_per_recording as f64,
                &format!(
                    "a number of sequences per recording from 1 to {}",
                    COUNTS[COUNTS.len() - 1]
                ),
            ));
        }
    }
    let model_err = |e: String| PlanError::Model(e);
    let band = Band::for_speed(
        req.speed_kmh,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    let filter = BandPass::with_design_rate(band, &cfg.filter, req.sample_rate_hz)
        .map_err(|e| model_err(e.to_string()))?;
    // The simulated side: the model's own realisations at the speed, as `validate` makes them.
    let mut sim = SimRequest::from_config(cfg, req.speed_kmh, cfg.comparison.reference_quality);
    sim.method = Method::Freq;
    sim.filter = Some(&filter);
    sim.memo = Some(memo);
    let sim = model::simulate(cfg, &sim).map_err(|e| model_err(e.to_string()))?;
    let opts = PredictiveOptions::from_config(cfg);
    let idx: Vec<Vec<usize>> = (0..opts.replicates)
        .map(|b| bootstrap_indices(opts.seed, b, sim.per_realization.len()))
        .collect();
    let z = simulation_ratios(&sim.per_realization, &idx);

    let run = ConstantRun {
        speed_kmh: req.speed_kmh,
        filter: Some(&filter),
        window_m: req.speed_kmh / 3.6 * req.sequence_s,
    };
    // Campaign sizes: sequences end to end, or (spread between recordings) whole recordings.
    let per_rec = req
        .spread
        .as_ref()
        .filter(|s| s.between == spread::SpreadBetween::Recordings)
        .map(|s| s.sequences_per_recording);
    let counts: Vec<usize> = match per_rec {
        Some(kr) => spread::RECORDINGS
            .iter()
            .map(|&j| j * kr)
            .filter(|&n| n <= 2 * COUNTS[COUNTS.len() - 1])
            .collect(),
        None => COUNTS.to_vec(),
    };
    let ys = predictive::contiguous_replicates(cfg, pool, &run, &counts, &opts)
        .map_err(|e| model_err(e.to_string()))?;
    let rows = counts
        .iter()
        .zip(&ys)
        .map(|(&n, y)| {
            let judged = n >= cfg.comparison.min_sequences;
            let extra = req.spread.as_ref().map(|sp| {
                let w = spread::block_weights(sp, n, run.window_m);
                // One recording: `validate` studentises its 2000 m sections instead.
                let within = (w.len() == 1).then(|| {
                    let blocks = spread::Spread {
                        between: spread::SpreadBetween::Blocks,
                        ..sp.clone()
                    };
                    spread::block_weights(&blocks, n, run.window_m)
                });
                (w, within, sp.tau)
            });
            row(
                n,
                judged,
                y,
                &z,
                req,
                k,
                run.window_m,
                extra.as_ref().map(|(w, within, tau)| Extra {
                    weights: w.as_slice(),
                    within: within.as_deref(),
                    tau: *tau,
                    seed: opts.seed,
                }),
            )
        })
        .map(|mut r| {
            r.recordings = per_rec.map(|kr| r.sequences / kr);
            r
        })
        .collect::<Vec<_>>();
    let to_pass = first_staying(&rows, |r| r.perfect_pass);
    let to_fail = first_staying(&rows, |r| r.low_fail.min(r.high_fail));
    Ok(Plan {
        speed_kmh: req.speed_kmh,
        tolerance_pct: req.tolerance_pct,
        off_factor: k,
        sequence_s: req.sequence_s,
        target: TARGET,
        rows,
        to_pass,
        to_fail,
        spread: req.spread.clone(),
        runs: None,
        method: format!(
            "{}{}; one speed group of four channels judged by the interval rule (a check passes \
             when |d| <= T and its 95 % interval lies within +-{} T, fails when its \
             campaign-wide interval lies beyond T); {} simulated realisations resampled for \
             the simulated mean; sequences of {} s end to end; a campaign of fewer than {} \
             sequence{} is not judged (comparison.min_sequences), so inconclusive",
            predictive::describe(pool, &opts, cfg.track.length_m),
            match &req.spread {
                Some(sp) => format!(
                    "; every replicate's measured mean multiplied by its blocks' track factors \
                     exp(tau z - tau^2 / 2), tau = {} between {} ({}), and judged on the \
                     interval widened for it (the hull of the model-only one and one \
                     studentised by the blocks' spread, Student's t with blocks - 1 degrees of \
                     freedom)",
                    sp.tau,
                    sp.between.words(),
                    sp.source
                ),
                None => String::new(),
            },
            k,
            sim.per_realization.len(),
            req.sequence_s,
            cfg.comparison.min_sequences,
            if cfg.comparison.min_sequences == 1 {
                ""
            } else {
                "s"
            }
        ),
    })
}

/// An extra track spread for [`row`]: the blocks' shares, those studentised over instead (one
/// recording), tau and the seed of the draws.
struct Extra<'a> {
    weights: &'a [f64],
    within: Option<&'a [f64]>,
    tau: f64,
    seed: u64,
}

/// Judge every replicate of one campaign size under the three truths; a size `validate` does
/// not judge (`judged` false: fewer than `comparison.min_sequences`) is inconclusive in every
/// replicate. `extra`: an extra track spread ([`spread`]).
#[allow(clippy::too_many_arguments)]
fn row(
    n: usize,
    judged: bool,
    y: &[PerChannel<f64>],
    z: &[PerChannel<f64>],
    req: &PlanRequest,
    k: f64,
    window_m: f64,
    extra: Option<Extra>,
) -> PlanRow {
    let pivots: Vec<PivotSample> = CHANNELS
        .iter()
        .map(|&c| {
            PivotSample::new(
                y.iter()
                    .zip(z)
                    .map(|(yb, zb)| yb.get(c) / zb.get(c))
                    .collect(),
            )
        })
        .collect();
    let refs: Vec<&PivotSample> = pivots.iter().collect();
    let tail = simultaneous_tail(&refs, CAMPAIGN_ERROR);
    let q: Vec<[f64; 2]> = pivots.iter().map(|p| p.two_sided(CHECK_TAIL)).collect();
    let qc: Vec<[f64; 2]> = pivots.iter().map(|p| p.two_sided(tail)).collect();
    let b = y.len();
    let draws = extra.map(|e| {
        let (ln_y, ln_z) = spread::logs(y, z);
        spread::draws(
            e.tau, e.weights, e.within, &ln_y, &ln_z, e.seed, n, CHECK_TAIL, tail,
        )
    });
    // Replicate i's pivot (with the track factor of a spread) and its intervals of V, per-check
    // and campaign-wide: the model's, or their hull with the studentised ones.
    let pivot = |i: usize, ci: usize| -> f64 {
        pivots[ci].values[i] * draws.as_ref().map_or(1.0, |d| d.factor[i])
    };
    let intervals = |i: usize, c: Channel| -> ([f64; 2], [f64; 2]) {
        let ci = c.index();
        match draws.as_ref().filter(|d| !d.check.is_empty()) {
            Some(d) => (
                crate::heterogeneity::hull([q[ci], *d.check[i].get(c)].into_iter()),
                crate::heterogeneity::hull([qc[ci], *d.campaign[i].get(c)].into_iter()),
            ),
            None => (q[ci], qc[ci]),
        }
    };
    // Outcome of replicate i with every channel's simulation off by `shift(c)` %: the
    // observed simulated/measured ratio is (1 + shift / 100) / V_i.
    let judge = |i: usize, shift: &dyn Fn(Channel) -> f64| -> Outcome {
        if !judged {
            return Outcome::Inconclusive;
        }
        let mut any_open = false;
        for c in CHANNELS {
            let ci = c.index();
            let t = (1.0 + shift(c) / 100.0) / pivot(i, ci);
            let d = 100.0 * (t - 1.0);
            let thr = *req.tolerance_pct.get(c);
            let (qi, qci) = intervals(i, c);
            match decide(
                d,
                deviation_interval(t, qi),
                deviation_interval(t, qci),
                thr,
                k,
            ) {
                Outcome::Fail => return Outcome::Fail,
                Outcome::Inconclusive => any_open = true,
                Outcome::Pass => {}
            }
        }
        if any_open {
            Outcome::Inconclusive
        } else {
            Outcome::Pass
        }
    };
    let share = |shift: &dyn Fn(Channel) -> f64, o: Outcome| -> f64 {
        (0..b).filter(|&i| judge(i, shift) == o).count() as f64 / b as f64
    };
    let zero = |_: Channel| 0.0;
    let low = |c: Channel| -k * req.tolerance_pct.get(c);
    let high = |c: Channel| k * req.tolerance_pct.get(c);
    let half_width_pct = PerChannel::from_fn(|c| {
        let ci = c.index();
        let mut w: Vec<f64> = (0..b)
            .map(|i| {
                let [lo, hi] = deviation_interval(1.0 / pivot(i, ci), intervals(i, c).0);
                0.5 * (hi - lo)
            })
            .collect();
        w.sort_by(f64::total_cmp);
        crate::interval::quantile_sorted(&w, 0.5)
    });
    PlanRow {
        sequences: n,
        minutes: n as f64 * req.sequence_s / 60.0,
        km: n as f64 * window_m / 1000.0,
        recordings: None,
        blocks: draws.as_ref().map(|d| d.blocks),
        half_width_pct,
        perfect_pass: share(&zero, Outcome::Pass),
        perfect_inconclusive: share(&zero, Outcome::Inconclusive),
        perfect_fail: share(&zero, Outcome::Fail),
        low_fail: share(&low, Outcome::Fail),
        low_pass: share(&low, Outcome::Pass),
        high_fail: share(&high, Outcome::Fail),
        high_pass: share(&high, Outcome::Pass),
    }
}
