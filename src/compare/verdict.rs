//! The verdict: one check per judged group and channel against the reference level, with a
//! reason in words for every failure.

use super::{ChannelComparison, GroupComparison, Judgement, LevelComparison};
use crate::channel::Channel;
use crate::config::{ComparisonConfig, Quality};
use serde::{Deserialize, Serialize};

/// Slack on the threshold comparison, percentage points (see the module docs).
const THRESHOLD_SLACK_PCT: f64 = 1e-9;

/// One pass/fail check: one channel of one judged group against the reference level.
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
    /// The channel's |deviation| limit, %.
    pub threshold_pct: f64,
    pub inside: bool,
    /// Whether inside was required for a pass.
    pub require_inside: bool,
    pub passed: bool,
    /// Why it failed, with the numbers; `None` when it passed.
    pub reason: Option<String>,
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
    /// True when at least one group was judged and every check passed.
    pub passed: bool,
    /// The level the checks are taken against.
    pub reference_quality: Quality,
    /// Every check, group by group, channels in [`crate::CHANNELS`] order.
    pub checks: Vec<Check>,
    /// Groups not judged, with the reason.
    pub unjudged: Vec<UnjudgedGroup>,
    /// One sentence per failed check (and one when no group could be judged).
    pub failed_reasons: Vec<String>,
}

impl Verdict {
    /// The check of one channel of a group (by label), if the group was judged.
    pub fn check_for(&self, group: &str, channel: Channel) -> Option<&Check> {
        self.checks
            .iter()
            .find(|c| c.group == group && c.channel == channel)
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

pub(super) fn judge(groups: &[GroupComparison], cfg: &ComparisonConfig) -> Verdict {
    let q = cfg.reference_quality;
    let mut checks = Vec::new();
    let mut unjudged = Vec::new();
    let mut failed_reasons = Vec::new();
    for g in groups {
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
            let check = make_check(g, ch, lvl, cfg);
            if let Some(r) = &check.reason {
                failed_reasons.push(r.clone());
            }
            checks.push(check);
        }
    }
    if checks.is_empty() {
        let why = if groups.is_empty() {
            "no group could be judged: no groups of sequences were found".to_string()
        } else {
            format!(
                "no group could be judged: every group has fewer than {} sequences \
                 (comparison.min_sequences)",
                cfg.min_sequences
            )
        };
        failed_reasons.push(why);
    }
    Verdict {
        passed: failed_reasons.is_empty(),
        reference_quality: q,
        checks,
        unjudged,
        failed_reasons,
    }
}

fn make_check(
    g: &GroupComparison,
    ch: &ChannelComparison,
    lvl: &LevelComparison,
    cfg: &ComparisonConfig,
) -> Check {
    let threshold = threshold_pct(cfg, ch.channel);
    let dev_ok = lvl.deviation_pct.abs() <= threshold + THRESHOLD_SLACK_PCT;
    let inside_ok = lvl.inside || !cfg.require_inside;
    let passed = dev_ok && inside_ok;
    let m = &ch.measured;
    let sim = lvl.simulated.mean_mps2;
    let reason = (!passed).then(|| {
        let dir = if lvl.deviation_pct >= 0.0 {
            "above"
        } else {
            "below"
        };
        let mut s = format!(
            "{} at {:.0} km/h: simulated {} {sim:.2} m/s² is {:.1}% {dir} the measured mean \
             {:.2} m/s² (limit {}%)",
            ch.channel,
            g.speed_kmh,
            lvl.quality,
            lvl.deviation_pct.abs(),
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
    Check {
        group: g.label.clone(),
        speed_kmh: g.speed_kmh,
        channel: ch.channel,
        quality: lvl.quality,
        measured_mean_mps2: m.mean_mps2,
        measured_min_mps2: m.min_mps2,
        measured_max_mps2: m.max_mps2,
        simulated_mean_mps2: sim,
        deviation_pct: lvl.deviation_pct,
        threshold_pct: threshold,
        inside: lvl.inside,
        require_inside: cfg.require_inside,
        passed,
        reason,
    }
}

/// A limit in %, without trailing zeros ("10", "12.5").
fn fmt_limit(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
