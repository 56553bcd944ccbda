//! The verdict: one check per judged group and channel against the reference level, each
//! `pass`, `fail` or `inconclusive`, and the campaign's outcome. Two rules
//! (`comparison.rule`): `interval` ([`super::rule`], the default) and `paper` (below). A
//! failed check carries a [`Failure`] (which way and by how much the data put the model off),
//! an inconclusive one a [`MoreData`] (about how much more data at that speed would decide).

use super::rule::{self, Evidence};
use super::{ChannelComparison, GroupComparison, Judgement, LevelComparison};
use bogieval_core::channel::Channel;
use bogieval_core::config::{ComparisonConfig, Quality, VerdictRule};
use serde::{Deserialize, Serialize};

/// Slack on the threshold comparisons, percentage points: a deviation that is the threshold
/// in decimal passes despite the rounding of the division.
pub(super) const THRESHOLD_SLACK_PCT: f64 = 1e-9;

/// The outcome of one check or of the campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Within tolerance, and the campaign was able to tell.
    Pass,
    /// The data show the model off by more than the tolerance.
    Fail,
    /// The campaign cannot decide.
    Inconclusive,
}

impl Outcome {
    /// Lower-case name as written in files ("pass", "fail", "inconclusive").
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Pass => "pass",
            Outcome::Fail => "fail",
            Outcome::Inconclusive => "inconclusive",
        }
    }

    /// Upper-case word for verdict lines ("PASS", "FAIL", "INCONCLUSIVE").
    pub fn word(self) -> &'static str {
        match self {
            Outcome::Pass => "PASS",
            Outcome::Fail => "FAIL",
            Outcome::Inconclusive => "INCONCLUSIVE",
        }
    }
}

/// Which way a simulation is off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// The simulation is above the measurement (positive deviation).
    SimulationHigh,
    /// The simulation is below the measurement (negative deviation).
    SimulationLow,
}

impl Direction {
    /// Of a signed deviation.
    pub fn of(deviation_pct: f64) -> Direction {
        if deviation_pct >= 0.0 {
            Direction::SimulationHigh
        } else {
            Direction::SimulationLow
        }
    }

    /// "above" or "below" (the simulation relative to the measurement).
    pub fn word(self) -> &'static str {
        match self {
            Direction::SimulationHigh => "above",
            Direction::SimulationLow => "below",
        }
    }
}

/// What made a check fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailCriterion {
    /// Interval rule: the campaign-wide 95 % interval of the deviation lies beyond the
    /// threshold.
    IntervalBeyondThreshold,
    /// Paper rule: |deviation| above the threshold.
    DeviationAboveThreshold,
    /// Paper rule: the simulation outside the measured min..max.
    OutsideMeasuredRange,
    /// Paper rule: both.
    DeviationAndRange,
}

/// A failed check, as data: what a later "what would explain it" analysis starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    pub criterion: FailCriterion,
    /// Which way the simulation is off.
    pub direction: Direction,
    /// How far off the simulation is at least, % (signed like the deviation): the near end of
    /// the campaign-wide 95 % interval under the interval rule, the deviation itself under
    /// the paper's.
    pub deviation_at_least_pct: f64,
    /// By how much that exceeds the threshold, percentage points (0 when only the range
    /// criterion failed).
    pub excess_pct: f64,
}

/// About how much more data at the group's speed would decide an inconclusive check, if the
/// deviation stayed near its present estimate and the further track were like the model's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MoreData {
    /// The outcome that much more data would most likely reach (pass or fail).
    pub towards: Outcome,
    /// The group's speed, km/h.
    pub speed_kmh: f64,
    /// About this many more sequences; `None` when even [`crate::predictive::GROWTH_MAX_EXTRA`]
    /// would not do.
    pub extra_sequences: Option<usize>,
    /// Their running time, min.
    pub extra_min: Option<f64>,
    /// Their length of track, km.
    pub extra_km: Option<f64>,
    /// More sequences alone would not decide, but more simulated realisations as well would:
    /// the simulated mean's own spread limits the interval.
    pub simulation_limits: bool,
}

/// One check: one channel of one judged group against the reference level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    pub group: String,
    pub speed_kmh: f64,
    pub channel: Channel,
    pub quality: Quality,
    pub measured_mean_mps2: f64,
    pub measured_min_mps2: f64,
    pub measured_max_mps2: f64,
    pub simulated_mean_mps2: f64,
    pub deviation_pct: f64,
    /// 95 % interval of the deviation, `[lo, hi]` %; `None` without a predictive check.
    pub deviation_ci95_pct: Option<[f64; 2]>,
    /// Campaign-wide 95 % interval (all checks together), `[lo, hi]` %.
    pub deviation_campaign_ci95_pct: Option<[f64; 2]>,
    /// The channel's |deviation| limit, %.
    pub threshold_pct: f64,
    /// Interval rule: a pass needs the 95 % interval within +- this, %.
    pub rule_out_pct: Option<f64>,
    pub inside: bool,
    /// Whether inside was required for a pass (paper rule).
    pub require_inside: bool,
    pub outcome: Outcome,
    /// `outcome == pass`.
    pub passed: bool,
    /// Why it did not pass, with the numbers; `None` when it passed.
    pub reason: Option<String>,
    /// Set when the check failed.
    pub failure: Option<Failure>,
    /// Set when the check was inconclusive.
    pub more_data: Option<MoreData>,
}

/// A group left out of the verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnjudgedGroup {
    pub group: String,
    pub speed_kmh: f64,
    pub n_sequences: usize,
    pub reason: String,
}

/// The campaign's verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The rule applied.
    pub rule: VerdictRule,
    /// The rule in words, with this campaign's numbers.
    pub rule_text: String,
    /// Fail when any check failed; pass when at least one group was judged and every check
    /// passed; inconclusive otherwise (the paper's rule: pass or fail, and no judged group
    /// fails).
    pub outcome: Outcome,
    /// `outcome == pass`.
    pub passed: bool,
    /// The level the checks are taken against.
    pub reference_quality: Quality,
    /// Set when the checks are taken against another model's runs instead of that level: the
    /// model's name ("external: runs/").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external_model: Option<String>,
    /// Per-check two-sided tail probability of the campaign-wide intervals (0.05 for one
    /// check, less for more); `None` under the paper's rule.
    pub campaign_tail: Option<f64>,
    /// Every check, group by group, channels in [`bogieval_core::CHANNELS`] order.
    pub checks: Vec<Check>,
    /// Groups not judged, with the reason.
    pub unjudged: Vec<UnjudgedGroup>,
    /// One sentence per failed check (and one when no group could be judged under the
    /// paper's rule).
    pub failed_reasons: Vec<String>,
    /// One sentence per inconclusive check, saying what would decide it (and one when no
    /// group could be judged under the interval rule).
    pub inconclusive_reasons: Vec<String>,
}

impl Verdict {
    /// What the checks are taken against, in reports: the reference level ("QN2"), or the
    /// other model's name ("external: runs/").
    pub fn against(&self) -> String {
        self.external_model
            .clone()
            .unwrap_or_else(|| self.reference_quality.to_string())
    }

    /// The check of one channel of a group (by label), if the group was judged.
    pub fn check_for(&self, group: &str, channel: Channel) -> Option<&Check> {
        self.checks
            .iter()
            .find(|c| c.group == group && c.channel == channel)
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = (&Check, &Failure)> {
        self.checks
            .iter()
            .filter_map(|c| c.failure.as_ref().map(|f| (c, f)))
    }
}

/// The |deviation| limit of a channel, %.
pub fn threshold_pct(cfg: &ComparisonConfig, c: Channel) -> f64 {
    if c.is_axle() {
        cfg.axle_threshold_pct
    } else {
        cfg.frame_threshold_pct
    }
}

/// Judge the groups. `evidence[g][c]` is the predictive evidence of group g's channel c at the
/// reference level (required by the interval rule, checked by the caller).
pub(super) fn judge(
    groups: &[GroupComparison],
    cfg: &ComparisonConfig,
    evidence: Option<&[Vec<Evidence>]>,
) -> Verdict {
    judge_against(groups, cfg, evidence, &Against::Level)
}

/// What the checks are taken against, for their words: the built-in model's reference level,
/// or another model's runs ([`super::external`]).
pub(super) enum Against {
    /// `comparison.reference_quality` of the built-in model.
    Level,
    /// Another model, by its name in reports ("external: runs/").
    Runs { name: String },
}

impl Against {
    /// The simulated side in a sentence ("QN2", "external: runs/").
    pub(super) fn name(&self, cfg: &ComparisonConfig) -> String {
        match self {
            Against::Level => cfg.reference_quality.to_string(),
            Against::Runs { name } => name.clone(),
        }
    }
}

/// [`judge`], the checks' words naming `against`.
pub(super) fn judge_against(
    groups: &[GroupComparison],
    cfg: &ComparisonConfig,
    evidence: Option<&[Vec<Evidence>]>,
    against: &Against,
) -> Verdict {
    let q = cfg.reference_quality;
    let mut unjudged = Vec::new();
    let mut judged = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        if let Judgement::NotJudged { reason } = &g.judgement {
            unjudged.push(UnjudgedGroup {
                group: g.label.clone(),
                speed_kmh: g.speed_kmh,
                n_sequences: g.n_sequences,
                reason: reason.clone(),
            });
            continue;
        }
        for ch in &g.channels {
            let lvl = ch.level(q).expect("reference level compared");
            judged.push((gi, g, ch, lvl));
        }
    }
    let (checks, campaign_tail) = match (cfg.rule, evidence) {
        (VerdictRule::Interval, Some(ev)) => {
            let (checks, tail) = rule::judge_interval(&judged, ev, cfg, against);
            (checks, Some(tail))
        }
        _ => (
            judged
                .iter()
                .map(|(_, g, ch, lvl)| paper_check(g, ch, lvl, cfg, against))
                .collect(),
            None,
        ),
    };
    let mut failed_reasons = Vec::new();
    let mut inconclusive_reasons = Vec::new();
    for c in &checks {
        match (c.outcome, &c.reason) {
            (Outcome::Fail, Some(r)) => failed_reasons.push(r.clone()),
            (Outcome::Inconclusive, Some(r)) => inconclusive_reasons.push(r.clone()),
            _ => {}
        }
    }
    let paper = cfg.rule == VerdictRule::Paper;
    let outcome = if checks.is_empty() {
        let why = if groups.is_empty() {
            "no group could be judged: no groups of sequences were found".to_string()
        } else {
            format!(
                "no group could be judged: every group has fewer than {} sequences \
                 (comparison.min_sequences); record more at one speed",
                cfg.min_sequences
            )
        };
        if paper {
            failed_reasons.push(why);
            Outcome::Fail
        } else {
            inconclusive_reasons.push(why);
            Outcome::Inconclusive
        }
    } else if checks.iter().any(|c| c.outcome == Outcome::Fail) {
        Outcome::Fail
    } else if checks.iter().all(|c| c.outcome == Outcome::Pass) {
        Outcome::Pass
    } else {
        Outcome::Inconclusive
    };
    Verdict {
        rule: cfg.rule,
        rule_text: rule::rule_text_against(cfg, &against.name(cfg)),
        outcome,
        passed: outcome == Outcome::Pass,
        reference_quality: q,
        external_model: match against {
            Against::Level => None,
            Against::Runs { name } => Some(name.clone()),
        },
        campaign_tail,
        checks,
        unjudged,
        failed_reasons,
        inconclusive_reasons,
    }
}

/// The paper's rule: |deviation| within the threshold and, with `require_inside`, the
/// simulation within the measured min..max. The intervals are shown when known but do not
/// enter.
fn paper_check(
    g: &GroupComparison,
    ch: &ChannelComparison,
    lvl: &LevelComparison,
    cfg: &ComparisonConfig,
    against: &Against,
) -> Check {
    let threshold = threshold_pct(cfg, ch.channel);
    let dev_ok = lvl.deviation_pct.abs() <= threshold + THRESHOLD_SLACK_PCT;
    let inside_ok = lvl.inside || !cfg.require_inside;
    let passed = dev_ok && inside_ok;
    let m = &ch.measured;
    let sim = lvl.simulated.mean_mps2;
    let direction = Direction::of(lvl.deviation_pct);
    let reason = (!passed).then(|| {
        let mut s = format!(
            "{} at {:.0} km/h: simulated {} {sim:.2} m/s² is {:.1}% {} the measured mean \
             {:.2} m/s² (limit {}%)",
            ch.channel,
            g.speed_kmh,
            against.name(cfg),
            lvl.deviation_pct.abs(),
            direction.word(),
            m.mean_mps2,
            fmt_limit(threshold),
        );
        if !inside_ok {
            s.push_str(if dev_ok { " but" } else { " and" });
            s.push_str(&format!(
                " outside the measured range {:.2}-{:.2} m/s²",
                m.min_mps2, m.max_mps2
            ));
        }
        s
    });
    let failure = (!passed).then(|| Failure {
        criterion: match (dev_ok, inside_ok) {
            (false, false) => FailCriterion::DeviationAndRange,
            (false, true) => FailCriterion::DeviationAboveThreshold,
            _ => FailCriterion::OutsideMeasuredRange,
        },
        direction,
        deviation_at_least_pct: lvl.deviation_pct,
        excess_pct: (lvl.deviation_pct.abs() - threshold).max(0.0),
    });
    let outcome = if passed { Outcome::Pass } else { Outcome::Fail };
    Check {
        require_inside: cfg.require_inside,
        outcome,
        passed,
        reason,
        failure,
        ..Check::of(g, ch, lvl, threshold)
    }
}

impl Check {
    /// The check of one level of a channel with its numbers (and the level's interval), not
    /// yet judged: a pass with no reason until a rule says otherwise.
    pub(super) fn of(
        g: &GroupComparison,
        ch: &ChannelComparison,
        lvl: &LevelComparison,
        threshold_pct: f64,
    ) -> Check {
        let m = &ch.measured;
        Check {
            group: g.label.clone(),
            speed_kmh: g.speed_kmh,
            channel: ch.channel,
            quality: lvl.quality,
            measured_mean_mps2: m.mean_mps2,
            measured_min_mps2: m.min_mps2,
            measured_max_mps2: m.max_mps2,
            simulated_mean_mps2: lvl.simulated.mean_mps2,
            deviation_pct: lvl.deviation_pct,
            deviation_ci95_pct: lvl.deviation_ci95_pct,
            deviation_campaign_ci95_pct: None,
            threshold_pct,
            rule_out_pct: None,
            inside: lvl.inside,
            require_inside: false,
            outcome: Outcome::Pass,
            passed: true,
            reason: None,
            failure: None,
            more_data: None,
        }
    }
}

/// A limit in %, without trailing zeros ("10", "12.5").
pub(crate) fn fmt_limit(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
