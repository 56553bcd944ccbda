//! Measured against simulated RMS: statistics, deviations, the verdict and the equivalent
//! track quality (DESIGN section 7). No formatting beyond the one-line reasons a failed check
//! carries; `bogieval-report` lays the results out.
//!
//! Owns: the statistics, the predictive check ([`predictive`], with its track pool), the
//! verdict, the campaign-wide judgement ([`judge()`]), the exit status ([`Status`]) and the
//! campaign planner ([`plan`]). Must not import the routes (deterministic, calibrate, fixture)
//! or the reports: they sit above it. It takes the measured side from `bogieval-measure` and
//! the simulated side from `bogieval-simulate`.
//!
//! Conventions:
//! - RMS accelerations in m/s^2 (`_mps2`), speeds in km/h (`_kmh`), frequencies in Hz,
//!   deviations in % (`_pct`), track amplitudes in mm (`_mm`).
//! - Deviation of a level: `100 (simulated mean - measured mean) / measured mean`, positive when
//!   the simulation is above the measurement. The simulated value is the mean over the
//!   realisations.
//! - Inside: `measured min <= simulated mean <= measured max`, both ends included.
//! - Intervals ([`interval`]): with the campaign's predictive replicates
//!   ([`predictive`]) every deviation gets a 95 % interval that covers both the
//!   measured mean's sampling spread (neighbouring sequences share track) and the simulated
//!   mean's (finite realisations); so do the measured means and the equivalent amplitudes.
//! - The verdict ([`rule`] for the default interval rule): every check `pass`, `fail` or
//!   `inconclusive`. Under the paper's rule (`comparison.rule = "paper"`) a check passes when
//!   `|deviation| <= threshold` (with 1e-9 percentage points of slack for the rounding of the
//!   division, so a deviation that is the threshold in decimal passes) and, when
//!   `comparison.require_inside` is set, the simulation is inside.
//! - Best-fitting level: [`BEST_FIT_RULE`].
//! - Equivalent isolated-defect amplitude: RMS is linear in the track amplitude, so the
//!   amplitude that would reproduce the measured mean is
//!   `eta_eq = eta_adm(ref) * measured mean / simulated mean(ref)` per channel; its mean over
//!   the four channels is placed against the UIC 518 limits of the group's speed class. The
//!   same ratio applied to the UIC sigma gives `sigma_eq`. Under `peak` scaling eta_adm is the
//!   quantity that fixed the simulated amplitude, under `sigma` scaling the UIC sigma is;
//!   both are given, and [`EquivalentTrack::scaling`] says which one drove the simulation.

mod evidence;
pub mod external;
pub mod heterogeneity;
mod input;
pub mod interval;
pub mod judge;
pub mod plan;
pub mod predictive;
pub mod rule;
mod stats;
mod status;
mod verdict;

pub use bogieval_simulate::SimulatedLevel;
pub use input::{GroupCase, Growth, MeasuredGroup, MeasuredSequence, PredictedGroup, Predictive};
pub use judge::{judge, predictive_pool};
pub use rule::decide;
pub use stats::{RmsStats, student_t_cdf, student_t_quantile};
pub use status::Status;
pub(crate) use verdict::fmt_limit;
pub use verdict::{
    Check, Direction, FailCriterion, Failure, MoreData, Outcome, UnjudgedGroup, Verdict,
    threshold_pct,
};

use bogieval_core::channel::{Channel, PerChannel};
use bogieval_core::config::{ComparisonConfig, Quality, Scaling, TrackConfig, VerdictRule};
use bogieval_signal::Band;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the best-fitting level is chosen, in words (also printed in reports).
pub const BEST_FIT_RULE: &str = "the simulated level with the smallest mean |deviation| over \
the four channels; a tie goes to the level listed first in comparison.qualities";

/// Input the comparison cannot work with.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CompareError {
    /// A group without sequences.
    #[error("group `{group}`: no sequences to compare")]
    EmptyGroup { group: String },
    /// A measured RMS that is not a finite number >= 0.
    #[error(
        "group `{group}`: sequence {index} of `{source_file}` ({t_start_s:.1}-{t_end_s:.1} s): \
         {channel} RMS is {value} m/s^2, expected a finite number >= 0"
    )]
    BadMeasured {
        group: String,
        source_file: String,
        index: usize,
        t_start_s: f64,
        t_end_s: f64,
        channel: Channel,
        value: f64,
    },
    /// A measured mean of zero: no deviation in % can be formed.
    #[error(
        "group `{group}`: measured mean RMS of {channel} is {mean_mps2} m/s^2 over {n} \
         sequences; a deviation in % needs a positive mean (dead or disconnected sensor?)"
    )]
    NonPositiveMeasuredMean {
        group: String,
        channel: Channel,
        mean_mps2: f64,
        n: usize,
    },
    /// A configured level has no simulation for this group.
    #[error(
        "group `{group}` ({speed_kmh:.1} km/h): no simulation for level {quality}, which \
         comparison.qualities lists"
    )]
    MissingLevel {
        group: String,
        speed_kmh: f64,
        quality: Quality,
    },
    /// The same level was simulated twice for one group.
    #[error("group `{group}`: level {quality} given twice")]
    DuplicateLevel { group: String, quality: Quality },
    /// A simulation without realisations.
    #[error("group `{group}`, level {quality}: no realisations")]
    NoRealizations { group: String, quality: Quality },
    /// A simulated RMS that is not a finite number >= 0.
    #[error(
        "group `{group}`, level {quality}, realisation {realization}: {channel} RMS is {value} \
         m/s^2, expected a finite number >= 0"
    )]
    BadSimulated {
        group: String,
        quality: Quality,
        realization: usize,
        channel: Channel,
        value: f64,
    },
    /// The interval rule without a predictive check, or one that does not fit the cases.
    #[error("predictive check: {message}")]
    Predictive { message: String },
    /// A run of another model ([`external`]) whose mean RMS is not a positive number.
    #[error(
        "simulation run `{source_file}` at group `{group}`: {channel} mean RMS is {value} m/s^2, \
         expected a finite number > 0 (a channel without signal in the run?)"
    )]
    BadRun {
        source_file: String,
        group: String,
        channel: Channel,
        value: f64,
    },
    /// A simulated mean of zero: no equivalent amplitude can be formed.
    #[error(
        "group `{group}`, level {quality}: simulated mean RMS of {channel} is 0 m/s^2 (no \
         excitation in the band?)"
    )]
    ZeroSimulatedMean {
        group: String,
        quality: Quality,
        channel: Channel,
    },
}

/// One simulated level against the measurement, for one channel of one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelComparison {
    /// The track quality level simulated.
    pub quality: Quality,
    /// Mean and spread of the simulated RMS over the realisations.
    pub simulated: RmsStats,
    /// 100 (simulated mean - measured mean) / measured mean, %.
    pub deviation_pct: f64,
    /// 95 % interval of the long-run deviation, `[lo, hi]` %, from the predictive check
    /// ([`interval`]); `None` without one.
    pub deviation_ci95_pct: Option<[f64; 2]>,
    /// Whether the simulated mean lies within the measured min..max.
    pub inside: bool,
}

/// One channel of one group: the measured statistics and each simulated level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelComparison {
    pub channel: Channel,
    /// Statistics of the per-sequence RMS. Their `ci95_mps2` is the Student t interval that
    /// treats the sequences as independent (they are not: neighbours share track); it is
    /// not used by the verdict.
    pub measured: RmsStats,
    /// 95 % interval of the long-run measured mean at the group's speed, `[lo, hi]` m/s^2,
    /// from the predictive check: `m E[Y] / [q_0.975(Y), q_0.025(Y)]` ([`interval`]).
    pub mean_ci95_mps2: Option<[f64; 2]>,
    /// One entry per simulated level, in `comparison.qualities` order.
    pub levels: Vec<LevelComparison>,
}

impl ChannelComparison {
    /// The comparison for one level, if simulated.
    pub fn level(&self, q: Quality) -> Option<&LevelComparison> {
        self.levels.iter().find(|l| l.quality == q)
    }
}

/// Mean |deviation| of one level over the four channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelScore {
    pub quality: Quality,
    /// Mean over the channels of |deviation|, %.
    pub mean_abs_deviation_pct: f64,
}

/// Which simulated level fits a group best ([`BEST_FIT_RULE`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestFit {
    /// The winning level.
    pub quality: Quality,
    /// The score of every level, in `comparison.qualities` order.
    pub scores: Vec<LevelScore>,
}

/// Where an equivalent amplitude lies against the UIC 518 limits of the speed class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UicPlacement {
    /// At or below the QN1 limit.
    WithinQn1,
    /// Above the QN1 limit, at or below the QN2 limit.
    BetweenQn1AndQn2,
    /// Above the QN2 limit.
    AboveQn2,
}

impl UicPlacement {
    /// Place `value` against the two limits.
    pub fn of(value: f64, qn1: f64, qn2: f64) -> UicPlacement {
        if value <= qn1 {
            UicPlacement::WithinQn1
        } else if value <= qn2 {
            UicPlacement::BetweenQn1AndQn2
        } else {
            UicPlacement::AboveQn2
        }
    }

    /// In words, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            UicPlacement::WithinQn1 => "at or below the QN1 limit",
            UicPlacement::BetweenQn1AndQn2 => "between the QN1 and QN2 limits",
            UicPlacement::AboveQn2 => "above the QN2 limit",
        }
    }
}

/// The track amplitude that would make the reference simulation match the measured means.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EquivalentTrack {
    /// The level the ratio is taken against.
    pub reference: Quality,
    /// How the simulated amplitude was fixed (`peak`: by eta_adm, `sigma`: by the UIC sigma).
    pub scaling: Scaling,
    /// UIC 518 speed class of the group ("120-160 km/h").
    pub class_label: String,
    /// eta_adm of the reference level used in the simulation, mm.
    pub eta_adm_ref_mm: f64,
    /// eta_adm(ref) * measured mean / simulated mean, per channel, mm (NaN for a channel the
    /// group does not judge).
    pub eta_eq_mm: PerChannel<f64>,
    /// Mean of `eta_eq_mm` over the channels judged (all four for full recordings), mm.
    pub eta_eq_mean_mm: f64,
    /// UIC isolated-defect limits of the class, QN1 and QN2, mm.
    pub eta_limit_qn1_mm: f64,
    pub eta_limit_qn2_mm: f64,
    /// Where `eta_eq_mean_mm` lies against those limits.
    pub eta_placement: UicPlacement,
    /// 95 % interval of each channel's eta_eq, `[lo, hi]` mm (predictive check).
    pub eta_eq_ci95_mm: Option<PerChannel<[f64; 2]>>,
    /// 95 % interval of `eta_eq_mean_mm`, `[lo, hi]` mm: the pivot of the four channels'
    /// mean ratio, valid when one factor explains all four.
    pub eta_eq_mean_ci95_mm: Option<[f64; 2]>,
    /// UIC sigma of the reference level used in the simulation, mm.
    pub sigma_ref_mm: f64,
    /// sigma(ref) * measured mean / simulated mean, mean over the channels, mm.
    pub sigma_eq_mean_mm: f64,
    /// UIC sigma limits of the class, QN1 and QN2, mm.
    pub sigma_limit_qn1_mm: f64,
    pub sigma_limit_qn2_mm: f64,
    /// Where `sigma_eq_mean_mm` lies against those limits.
    pub sigma_placement: UicPlacement,
    /// 95 % interval of `sigma_eq_mean_mm`, `[lo, hi]` mm.
    pub sigma_eq_mean_ci95_mm: Option<[f64; 2]>,
}

/// Whether a group was judged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Judgement {
    /// Enough sequences: its checks count for the verdict.
    Judged,
    /// Too few sequences; shown, but not part of the verdict.
    NotJudged { reason: String },
}

/// Everything compared for one group of sequences at about the same speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupComparison {
    /// The group's name ("117 km/h").
    pub label: String,
    /// Mean speed of the group's sequences, km/h (the simulated speed).
    pub speed_kmh: f64,
    /// Slowest and fastest sequence speed, km/h.
    pub speed_min_kmh: f64,
    pub speed_max_kmh: f64,
    /// The measurement band at the group's speed.
    pub band: Band,
    /// Number of sequences.
    pub n_sequences: usize,
    /// Judged or not, and why not.
    pub judgement: Judgement,
    /// One entry per channel judged, in [`bogieval_core::CHANNELS`] order (all four unless the recordings
    /// carry fewer).
    pub channels: Vec<ChannelComparison>,
    /// The channels the group's recordings do not carry: not judged, named in the reports.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
    /// The level that fits best.
    pub best_fit: BestFit,
    /// The equivalent track amplitude against the reference level.
    pub equivalent: EquivalentTrack,
    /// Simulation provenance per level: realisations, seed, method.
    pub simulations: Vec<SimulationInfo>,
    /// The sequences themselves (for per-sequence plots).
    pub sequences: Vec<MeasuredSequence>,
    /// How much track the predictive check found the sequences on; `None` without one.
    pub coverage: Option<Coverage>,
    /// The test of the model's track assumption (between recordings and between sections)
    /// and how much it widened the intervals; `None` without a predictive check.
    #[serde(default)]
    pub heterogeneity: Option<heterogeneity::Heterogeneity>,
}

/// The track a group's sequences cover, as the predictive check laid them out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Sum of the sequences' lengths, m.
    pub distance_m: f64,
    /// Distinct track sections they lie on.
    pub sections: usize,
}

impl GroupComparison {
    /// The comparison of one channel. Panics when the group does not judge `c` (see
    /// [`GroupComparison::try_channel`]).
    pub fn channel(&self, c: Channel) -> &ChannelComparison {
        self.try_channel(c)
            .unwrap_or_else(|| panic!("group `{}` does not judge {c}", self.label))
    }

    /// The comparison of one channel, `None` when the group does not judge it.
    pub fn try_channel(&self, c: Channel) -> Option<&ChannelComparison> {
        self.channels.iter().find(|ch| ch.channel == c)
    }

    /// True when the group's checks count for the verdict.
    pub fn is_judged(&self) -> bool {
        matches!(self.judgement, Judgement::Judged)
    }
}

/// Where a simulated level's numbers came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationInfo {
    pub quality: Quality,
    pub speed_kmh: f64,
    pub realizations: usize,
    /// Seed of realisation 0; realisation r used seed + r.
    pub seed: u64,
    pub method: bogieval_core::config::Method,
    pub scaling: Scaling,
    pub sigma_uic_mm: f64,
    pub eta_adm_mm: f64,
    pub class_label: String,
}

/// Where the intervals came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntervalMethod {
    /// The predictive check in words (its method and assumptions).
    pub method: String,
    /// Replicated campaigns.
    pub replicates: usize,
    /// Model track realisations the sections were drawn from.
    pub pool_tracks: usize,
    /// Seed of the replicates, the pool and the resampling of the simulated means.
    pub seed: u64,
    /// Track section length, m.
    pub section_length_m: f64,
    /// How the simulated means' own uncertainty enters, in words.
    pub simulation_uncertainty: String,
}

/// The whole comparison of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Groups in the order given.
    pub groups: Vec<GroupComparison>,
    pub verdict: Verdict,
    /// Where the intervals came from; `None` without a predictive check.
    pub intervals: Option<IntervalMethod>,
    /// [`BEST_FIT_RULE`].
    pub best_fit_rule: String,
    /// The settings the verdict used.
    pub settings: ComparisonConfig,
    /// Things worth knowing that did not stop the comparison.
    pub warnings: Vec<String>,
    /// Set when the simulated side is another model's runs ([`external`]): the checks are
    /// then taken against that model, not a built-in level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<external::ExternalModel>,
}

/// Compare every group with its simulations and judge the campaign without a predictive
/// check: only the paper's rule can judge then (the interval rule is refused with
/// [`CompareError::Predictive`]). See [`compare_with`].
pub fn compare(
    cases: &[GroupCase],
    cfg: &ComparisonConfig,
    track: &TrackConfig,
) -> Result<Comparison, CompareError> {
    compare_with(cases, None, cfg, track)
}

/// Compare every group with its simulations and judge the campaign.
///
/// `predictive` gives the sampling distribution of the group means under the model (one
/// entry per case, in order; see [`crate::predictive`]): every deviation, measured mean and
/// equivalent amplitude then gets its 95 % interval ([`interval`]), and the interval rule can
/// judge. `track` gives the UIC 518 speed class of each group (for the limits the equivalent
/// amplitude is placed against). Errors on input that cannot be compared (see
/// [`CompareError`]); a group with too few sequences is not an error but is left unjudged.
pub fn compare_with(
    cases: &[GroupCase],
    predictive: Option<&Predictive>,
    cfg: &ComparisonConfig,
    track: &TrackConfig,
) -> Result<Comparison, CompareError> {
    compare_against(
        cases,
        predictive,
        cfg,
        track,
        None,
        &verdict::Against::Level,
    )
}

/// [`compare_with`], with the simulated means' sampling factors `z_given` (per case, one per
/// replicate) in place of the realisations' resampling, and the checks' words naming
/// `against`: what [`external`] judges another model's runs with.
fn compare_against(
    cases: &[GroupCase],
    predictive: Option<&Predictive>,
    cfg: &ComparisonConfig,
    track: &TrackConfig,
    z_given: Option<&[Vec<PerChannel<f64>>]>,
    against: &verdict::Against,
) -> Result<Comparison, CompareError> {
    if let Some(p) = predictive {
        evidence::check_predictive(p, cases.len())?;
    } else if cfg.rule == VerdictRule::Interval {
        return Err(CompareError::Predictive {
            message: "the interval rule (comparison.rule = \"interval\") needs the campaign's \
                      predictive replicates; none were given"
                .into(),
        });
    }
    let mut warnings = Vec::new();
    let mut groups = Vec::with_capacity(cases.len());
    for case in cases {
        groups.push(compare_group(case, cfg, track, &mut warnings)?);
    }
    let evidence =
        predictive.map(|p| evidence::attach_intervals(&mut groups, cases, p, cfg, z_given));
    for g in &groups {
        if let Some(h) = &g.heterogeneity
            && h.significant
            && let Some(t) = h.strongest()
        {
            let widened = match (h.track_spread, h.widened()) {
                (bogieval_core::config::TrackSpread::Model, _) => {
                    "the intervals assume model track (comparison.track_spread = \"model\") \
                     and are too narrow for this campaign; set it to \"campaign\" to widen them"
                        .to_string()
                }
                (_, true) => format!(
                    "the intervals of its deviations have been widened for it (up to {:.1} x)",
                    h.width_factor
                        .iter()
                        .map(|(_, f)| *f)
                        .fold(1.0f64, f64::max)
                ),
                (_, false) => "its intervals were already wider than that needs".to_string(),
            };
            warnings.push(format!(
                "group `{}`: {}; {widened}",
                g.label,
                heterogeneity::describe_test(g.speed_kmh, t),
            ));
        }
    }
    let verdict = verdict::judge_against(&groups, cfg, evidence.as_deref(), against);
    Ok(Comparison {
        groups,
        verdict,
        intervals: predictive.map(|p| IntervalMethod {
            method: p.method.clone(),
            replicates: p.replicates,
            pool_tracks: p.pool_tracks,
            seed: p.seed,
            section_length_m: p.section_length_m,
            simulation_uncertainty: evidence::SIMULATION_UNCERTAINTY.to_string(),
        }),
        best_fit_rule: BEST_FIT_RULE.to_string(),
        settings: cfg.clone(),
        warnings,
        external: None,
    })
}

/// The paper's verdict (`comparison.rule = "paper"`) on groups already compared, whatever rule
/// `cfg` names: for reporting both rules side by side (the operating characteristics do).
pub fn paper_verdict(groups: &[GroupComparison], cfg: &ComparisonConfig) -> Verdict {
    let paper = ComparisonConfig {
        rule: VerdictRule::Paper,
        ..cfg.clone()
    };
    verdict::judge(groups, &paper, None)
}

fn compare_group(
    case: &GroupCase,
    cfg: &ComparisonConfig,
    track: &TrackConfig,
    warnings: &mut Vec<String>,
) -> Result<GroupComparison, CompareError> {
    let g = &case.measured;
    let name = g.label.clone();
    if g.sequences.is_empty() {
        return Err(CompareError::EmptyGroup { group: name });
    }
    if g.channels.is_empty() {
        return Err(CompareError::EmptyGroup { group: name });
    }
    for s in &g.sequences {
        for c in g.channels.iter() {
            let v = *s.rms_mps2.get(c);
            if !(v.is_finite() && v >= 0.0) {
                return Err(CompareError::BadMeasured {
                    group: name,
                    source_file: s.source.clone(),
                    index: s.index,
                    t_start_s: s.t_start_s,
                    t_end_s: s.t_end_s,
                    channel: c,
                    value: v,
                });
            }
        }
    }
    let levels = select_levels(case, cfg, warnings)?;

    // Per-level simulated statistics per channel.
    let mut sim_stats: Vec<PerChannel<RmsStats>> = Vec::with_capacity(levels.len());
    for lvl in &levels {
        if lvl.per_realization.is_empty() {
            return Err(CompareError::NoRealizations {
                group: name,
                quality: lvl.quality,
            });
        }
        for (r, pc) in lvl.per_realization.iter().enumerate() {
            for (c, &v) in pc.iter() {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(CompareError::BadSimulated {
                        group: name,
                        quality: lvl.quality,
                        realization: r,
                        channel: c,
                        value: v,
                    });
                }
            }
        }
        let st = PerChannel::from_fn(|c| {
            let v: Vec<f64> = lvl.per_realization.iter().map(|p| *p.get(c)).collect();
            RmsStats::of(&v).expect("non-empty")
        });
        if let Some((c, _)) = st
            .iter()
            .find(|(c, s)| g.channels.contains(*c) && s.mean_mps2 <= 0.0)
        {
            return Err(CompareError::ZeroSimulatedMean {
                group: name,
                quality: lvl.quality,
                channel: c,
            });
        }
        if (lvl.speed_kmh - g.speed_kmh).abs() > 0.05 {
            warnings.push(format!(
                "group `{name}`: level {} was simulated at {:.2} km/h but the group's mean speed \
                 is {:.2} km/h",
                lvl.quality, lvl.speed_kmh, g.speed_kmh
            ));
        }
        sim_stats.push(st);
    }

    let mut channels = Vec::with_capacity(4);
    for c in g.channels.iter() {
        let vals: Vec<f64> = g.sequences.iter().map(|s| *s.rms_mps2.get(c)).collect();
        let measured = RmsStats::of(&vals).expect("non-empty group");
        if measured.mean_mps2 <= 0.0 {
            return Err(CompareError::NonPositiveMeasuredMean {
                group: name,
                channel: c,
                mean_mps2: measured.mean_mps2,
                n: measured.n,
            });
        }
        let lv = levels
            .iter()
            .zip(&sim_stats)
            .map(|(lvl, st)| {
                let sim = *st.get(c);
                LevelComparison {
                    quality: lvl.quality,
                    simulated: sim,
                    deviation_pct: deviation_pct(sim.mean_mps2, measured.mean_mps2),
                    deviation_ci95_pct: None,
                    inside: measured.contains(sim.mean_mps2),
                }
            })
            .collect();
        channels.push(ChannelComparison {
            channel: c,
            measured,
            mean_ci95_mps2: None,
            levels: lv,
        });
    }

    let best_fit = best_fit(&channels, &levels);
    let reference = levels
        .iter()
        .position(|l| l.quality == cfg.reference_quality)
        .expect("select_levels keeps the reference level");
    let equivalent = equivalent_track(&channels, levels[reference], &sim_stats[reference], track);
    // The limits come from the track config's class; a simulation made with other UIC values
    // (a glue or config mismatch) would make eta_eq meaningless against them.
    // The simulated targets are the class's times `track.amplitude_scale` (1 unless calibrated).
    let a = track.amplitude_scale;
    for l in &levels {
        let class = track.class_for(l.speed_kmh);
        if (l.eta_adm_mm - a * class.peak_mm(l.quality)).abs() > 1e-9
            || (l.sigma_uic_mm - a * class.sigma_mm(l.quality)).abs() > 1e-9
        {
            warnings.push(format!(
                "group `{name}`: level {} was simulated with eta_adm {} mm and sigma {} mm, but \
                 the UIC class {} of the track config gives {} mm and {} mm",
                l.quality,
                l.eta_adm_mm,
                l.sigma_uic_mm,
                track.class_label(class),
                a * class.peak_mm(l.quality),
                a * class.sigma_mm(l.quality)
            ));
        }
    }

    let n = g.sequences.len();
    let judgement = if n < cfg.min_sequences {
        Judgement::NotJudged {
            reason: format!(
                "{n} sequence{}, fewer than the {} needed (comparison.min_sequences)",
                if n == 1 { "" } else { "s" },
                cfg.min_sequences
            ),
        }
    } else {
        Judgement::Judged
    };

    Ok(GroupComparison {
        label: name,
        speed_kmh: g.speed_kmh,
        speed_min_kmh: g.speed_min_kmh,
        speed_max_kmh: g.speed_max_kmh,
        band: g.band,
        n_sequences: n,
        judgement,
        channels,
        not_recorded: g.not_recorded.clone(),
        best_fit,
        equivalent,
        simulations: levels
            .iter()
            .map(|l| SimulationInfo {
                quality: l.quality,
                speed_kmh: l.speed_kmh,
                realizations: l.per_realization.len(),
                seed: l.seed,
                method: l.method,
                scaling: l.scaling,
                sigma_uic_mm: l.sigma_uic_mm,
                eta_adm_mm: l.eta_adm_mm,
                class_label: l.class_label.clone(),
            })
            .collect(),
        sequences: g.sequences.clone(),
        coverage: None,
        heterogeneity: None,
    })
}

/// The simulated levels of a case in `comparison.qualities` order; each must be present once.
pub(crate) fn select_levels<'a>(
    case: &'a GroupCase,
    cfg: &ComparisonConfig,
    warnings: &mut Vec<String>,
) -> Result<Vec<&'a SimulatedLevel>, CompareError> {
    let g = &case.measured;
    let mut out = Vec::with_capacity(cfg.qualities.len());
    for &q in &cfg.qualities {
        let mut found = case.simulated.iter().filter(|l| l.quality == q);
        let first = found.next().ok_or(CompareError::MissingLevel {
            group: g.label.clone(),
            speed_kmh: g.speed_kmh,
            quality: q,
        })?;
        if found.next().is_some() {
            return Err(CompareError::DuplicateLevel {
                group: g.label.clone(),
                quality: q,
            });
        }
        out.push(first);
    }
    if !cfg.qualities.contains(&cfg.reference_quality) {
        return Err(CompareError::MissingLevel {
            group: g.label.clone(),
            speed_kmh: g.speed_kmh,
            quality: cfg.reference_quality,
        });
    }
    for l in &case.simulated {
        if !cfg.qualities.contains(&l.quality) {
            warnings.push(format!(
                "group `{}`: a simulation for level {} was given but comparison.qualities does \
                 not list it; it is not compared",
                g.label, l.quality
            ));
        }
    }
    Ok(out)
}

/// 100 (simulated - measured) / measured, %. The caller ensures `measured` > 0.
pub fn deviation_pct(simulated: f64, measured: f64) -> f64 {
    100.0 * (simulated - measured) / measured
}

fn best_fit(channels: &[ChannelComparison], levels: &[&SimulatedLevel]) -> BestFit {
    let scores: Vec<LevelScore> = levels
        .iter()
        .enumerate()
        .map(|(i, l)| LevelScore {
            quality: l.quality,
            mean_abs_deviation_pct: channels
                .iter()
                .map(|c| c.levels[i].deviation_pct.abs())
                .sum::<f64>()
                / channels.len() as f64,
        })
        .collect();
    let mut best = 0;
    for (i, s) in scores.iter().enumerate() {
        if s.mean_abs_deviation_pct < scores[best].mean_abs_deviation_pct {
            best = i;
        }
    }
    BestFit {
        quality: scores[best].quality,
        scores,
    }
}

fn equivalent_track(
    channels: &[ChannelComparison],
    reference: &SimulatedLevel,
    sim: &PerChannel<RmsStats>,
    track: &TrackConfig,
) -> EquivalentTrack {
    // NaN for a channel not judged; the means are over the judged ones.
    let ratio = PerChannel::from_fn(|c| {
        channels
            .iter()
            .find(|ch| ch.channel == c)
            .map_or(f64::NAN, |ch| ch.measured.mean_mps2 / sim.get(c).mean_mps2)
    });
    let mean_ratio =
        channels.iter().map(|ch| ratio.get(ch.channel)).sum::<f64>() / channels.len() as f64;
    let eta_eq = ratio.map(|_, r| reference.eta_adm_mm * r);
    let eta_mean = reference.eta_adm_mm * mean_ratio;
    let sigma_mean = reference.sigma_uic_mm * mean_ratio;
    let class = track.class_for(reference.speed_kmh);
    EquivalentTrack {
        reference: reference.quality,
        scaling: reference.scaling,
        class_label: track.class_label(class),
        eta_adm_ref_mm: reference.eta_adm_mm,
        eta_eq_mm: eta_eq,
        eta_eq_mean_mm: eta_mean,
        eta_limit_qn1_mm: class.peak_qn1_mm,
        eta_limit_qn2_mm: class.peak_qn2_mm,
        eta_placement: UicPlacement::of(eta_mean, class.peak_qn1_mm, class.peak_qn2_mm),
        sigma_ref_mm: reference.sigma_uic_mm,
        sigma_eq_mean_mm: sigma_mean,
        sigma_limit_qn1_mm: class.sigma_qn1_mm,
        sigma_limit_qn2_mm: class.sigma_qn2_mm,
        sigma_placement: UicPlacement::of(sigma_mean, class.sigma_qn1_mm, class.sigma_qn2_mm),
        eta_eq_ci95_mm: None,
        eta_eq_mean_ci95_mm: None,
        sigma_eq_mean_ci95_mm: None,
    }
}
