//! The interval rule (`comparison.rule = "interval"`, the default).
//!
//! Each check (a judged group's channel against the reference level) has its deviation `d`,
//! its 95 % interval and its campaign-wide 95 % interval ([`super::interval`]); `T` is the
//! channel's threshold and `f` is `comparison.rule_out_factor` (1.5).
//!
//! - **fail** when the campaign-wide interval lies entirely beyond the threshold (`lo > T` or
//!   `hi < -T`): with 95 % confidence for all checks together, the model is off by more than
//!   the tolerance. So a model whose every deviation is within tolerance fails a campaign at
//!   most 5 % of the time, however many checks the campaign has.
//! - **pass** when `|d| <= T` and the 95 % interval lies within `[-f T, f T]`: the deviation is
//!   within tolerance and the campaign was precise enough to rule out a deviation of `f T`.
//!   A model off by `f T` or more on a channel passes that check at most 2.5 % of the time.
//! - **inconclusive** otherwise: the data neither show the model off nor rule out that it
//!   is. Then about how many more sequences at the group's speed would decide, if the
//!   deviation stayed near `d`: the interval's width is scaled by the predictive check's
//!   growth curve (the spread of the group mean with n more sequences on fresh track).
//!
//! The campaign fails when any check fails, passes when every check passes (and at least one
//! group was judged), and is inconclusive otherwise.

use super::interval::{PivotSample, deviation_interval, simultaneous_tail};
use super::verdict::{
    Against, Check, Direction, FailCriterion, Failure, MoreData, Outcome, THRESHOLD_SLACK_PCT,
    fmt_limit, threshold_pct,
};
use super::{ChannelComparison, GroupComparison, LevelComparison};
use crate::predictive::GROWTH_MAX_EXTRA;
use bogieval_core::config::{ComparisonConfig, VerdictRule};

/// Family-wise error of the campaign-wide intervals.
pub const CAMPAIGN_ERROR: f64 = 0.05;
/// Two-sided tail of the per-check intervals.
pub const CHECK_TAIL: f64 = 0.05;

/// What the predictive check says about one check's channel.
#[derive(Debug, Clone)]
pub(super) struct Evidence {
    /// The replicates' `V = Y / Z` at the reference level: the model's first, then one per
    /// block level studentised by the campaign's between-block spread
    /// ([`super::heterogeneity`]). The check's intervals are their hull.
    pub pivots: Vec<PivotSample>,
    /// Standard deviation of ln Z (the simulated mean's own spread).
    pub log_sd_sim: f64,
    /// `(extra sequences, sd of ln Y)` of the group's growth curve for this channel.
    pub growth: Vec<(usize, f64)>,
    /// Mean length and duration of the group's sequences, m and s.
    pub sequence_length_m: f64,
    pub sequence_s: f64,
}

impl Evidence {
    /// The hull of the sets' two-sided intervals of V, set s at tail `tails[s]` (the model's
    /// tail for a set a family lacks).
    fn interval(&self, tails: &[f64]) -> [f64; 2] {
        super::heterogeneity::hull(
            self.pivots
                .iter()
                .enumerate()
                .map(|(s, p)| p.two_sided(tails.get(s).copied().unwrap_or(tails[0]))),
        )
    }
}

/// The decision of one check (see the module docs). `ci` and `campaign_ci` in %.
pub fn decide(
    deviation_pct: f64,
    ci: [f64; 2],
    campaign_ci: [f64; 2],
    threshold_pct: f64,
    rule_out_factor: f64,
) -> Outcome {
    let t = threshold_pct + THRESHOLD_SLACK_PCT;
    if campaign_ci[0] > t || campaign_ci[1] < -t {
        return Outcome::Fail;
    }
    let wide = rule_out_factor * threshold_pct + THRESHOLD_SLACK_PCT;
    if deviation_pct.abs() <= t && ci[0] >= -wide && ci[1] <= wide {
        Outcome::Pass
    } else {
        Outcome::Inconclusive
    }
}

/// The rule in words with the configured numbers (printed in reports).
pub fn rule_text(cfg: &ComparisonConfig) -> String {
    rule_text_against(cfg, &cfg.reference_quality.to_string())
}

/// [`rule_text`], naming the simulated side `q` ("QN2", "external: runs/").
pub fn rule_text_against(cfg: &ComparisonConfig, q: &str) -> String {
    let (a, f) = (cfg.axle_threshold_pct, cfg.frame_threshold_pct);
    let k = cfg.rule_out_factor;
    match cfg.rule {
        VerdictRule::Interval => format!(
            "interval rule, against {q}: every check's deviation d = 100 (simulated - measured \
             mean) / measured mean gets a 95 % interval from the predictive check (the campaign \
             replayed on model track) and a campaign-wide 95 % interval that holds for all \
             checks together. A check fails when its campaign-wide interval lies entirely \
             beyond its limit (axle-box {a} %, frame {f} %): the data show the model off by \
             more than the limit. It passes when |d| is within its limit and its 95 % interval \
             lies within {k} x the limit (axle-box {ar} %, frame {fr} %): the campaign rules \
             out a deviation that large. Otherwise it is inconclusive. The campaign fails when \
             any check fails, passes when every check passes, and is inconclusive otherwise; \
             a group needs at least {n} sequences to be judged",
            a = fmt_limit(a),
            f = fmt_limit(f),
            k = fmt_limit(k),
            ar = fmt_limit(k * a),
            fr = fmt_limit(k * f),
            n = cfg.min_sequences,
        ),
        VerdictRule::Paper => format!(
            "paper rule, against {q}: a check passes when |d| = |100 (simulated - measured \
             mean) / measured mean| is within its limit (axle-box {a} %, frame {f} %){inside}; \
             the campaign passes when every check of the judged groups passes, and fails \
             otherwise (also when no group could be judged); a group needs at least {n} \
             sequences to be judged",
            a = fmt_limit(a),
            f = fmt_limit(f),
            inside = if cfg.require_inside {
                " and the simulated mean lies within the measured min..max"
            } else {
                ""
            },
            n = cfg.min_sequences,
        ),
    }
}

type Judged<'a> = (
    usize,
    &'a GroupComparison,
    &'a ChannelComparison,
    &'a LevelComparison,
);

/// The checks of the judged groups under the interval rule, and the per-check tail of the
/// model's campaign-wide intervals.
///
/// Each set of replicates (the model's, and each block level's studentised one) is a family
/// of its own: its per-check tail is found over all checks from that set's joint replicates
/// (a check without that set takes its model set), and each check's campaign-wide interval
/// is the hull of its sets' intervals at their family's tail.
pub(super) fn judge_interval(
    judged: &[Judged],
    evidence: &[Vec<Evidence>],
    cfg: &ComparisonConfig,
    against: &Against,
) -> (Vec<Check>, f64) {
    let evs: Vec<&Evidence> = judged
        .iter()
        .map(|(gi, g, ch, _)| {
            // Evidence comes in the group's `channels` order (the channels it judges).
            let j = g
                .channels
                .iter()
                .position(|x| x.channel == ch.channel)
                .expect("a judged channel of its group");
            &evidence[*gi][j]
        })
        .collect();
    let n_sets = evs.iter().map(|e| e.pivots.len()).max().unwrap_or(1);
    let tails: Vec<f64> = (0..n_sets)
        .map(|s| {
            let family: Vec<&PivotSample> = evs
                .iter()
                .map(|e| e.pivots.get(s).unwrap_or(&e.pivots[0]))
                .collect();
            simultaneous_tail(&family, CAMPAIGN_ERROR)
        })
        .collect();
    let checks = judged
        .iter()
        .zip(&evs)
        .map(|(&(_, g, ch, lvl), ev)| interval_check(g, ch, lvl, ev, &tails, cfg, against))
        .collect();
    (checks, tails[0])
}

fn interval_check(
    g: &GroupComparison,
    ch: &ChannelComparison,
    lvl: &LevelComparison,
    ev: &Evidence,
    tails: &[f64],
    cfg: &ComparisonConfig,
    against: &Against,
) -> Check {
    let thr = threshold_pct(cfg, ch.channel);
    let k = cfg.rule_out_factor;
    let m = &ch.measured;
    let sim = lvl.simulated.mean_mps2;
    let ratio = sim / m.mean_mps2;
    let d = lvl.deviation_pct;
    let q_check = ev.interval(&[CHECK_TAIL]);
    let q_camp = ev.interval(tails);
    let ci = deviation_interval(ratio, q_check);
    let camp = deviation_interval(ratio, q_camp);
    let outcome = decide(d, ci, camp, thr, k);
    let dir = Direction::of(d);
    let head = format!(
        "{} at {:.0} km/h: simulated {} {sim:.2} m/s² is {:.1} % {} the measured mean {:.2} \
         m/s² (95 % interval of the deviation {} to {} %)",
        ch.channel,
        g.speed_kmh,
        against.name(cfg),
        d.abs(),
        dir.word(),
        m.mean_mps2,
        signed1(ci[0]),
        signed1(ci[1]),
    );
    let mut failure = None;
    let mut more_data = None;
    let reason = match outcome {
        Outcome::Pass => None,
        Outcome::Fail => {
            let at_least = if camp[0] > thr { camp[0] } else { camp[1] };
            failure = Some(Failure {
                criterion: FailCriterion::IntervalBeyondThreshold,
                direction: Direction::of(at_least),
                deviation_at_least_pct: at_least,
                excess_pct: at_least.abs() - thr,
            });
            Some(format!(
                "{head}; with campaign-wide 95 % confidence it is at least {:.1} % {}, beyond \
                 the {} % limit",
                at_least.abs(),
                Direction::of(at_least).word(),
                fmt_limit(thr),
            ))
        }
        Outcome::Inconclusive => {
            let need = more_data_for(d, ratio, ev, [q_check, q_camp], thr, k, g.speed_kmh);
            let advice = match (need.extra_sequences, need.extra_min, need.extra_km) {
                (Some(n), Some(min), Some(km)) => format!(
                    "about {n} more sequence{} at {:.0} km/h ({}, {:.1} km of further track) \
                     would likely {} it, if the deviation stays near {} %",
                    if n == 1 { "" } else { "s" },
                    g.speed_kmh,
                    running_time(min),
                    km,
                    if need.towards == Outcome::Pass {
                        "pass"
                    } else {
                        "fail"
                    },
                    signed1(d)
                ),
                _ if need.simulation_limits => match against {
                    Against::Level => format!(
                        "more sequences alone would likely not decide it at a deviation near \
                         {} %: the simulated mean's own spread (its {} realisations) limits \
                         the interval, so raise simulation.realizations (--realizations) too",
                        signed1(d),
                        lvl.simulated.n
                    ),
                    Against::Runs { .. } => format!(
                        "more sequences alone would likely not decide it at a deviation near \
                         {} %: the simulated mean's own spread (its {} runs) limits the \
                         interval, so simulate more runs at {:.0} km/h too",
                        signed1(d),
                        lvl.simulated.n,
                        g.speed_kmh
                    ),
                },
                _ => format!(
                    "even {GROWTH_MAX_EXTRA} more sequences at {:.0} km/h would likely not \
                     decide it at a deviation near {} %",
                    g.speed_kmh,
                    signed1(d)
                ),
            };
            more_data = Some(need);
            Some(format!(
                "{head} cannot decide against the {} % limit (a pass must rule out {} %); \
                 {advice}",
                fmt_limit(thr),
                fmt_limit(k * thr),
            ))
        }
    };
    Check {
        deviation_ci95_pct: Some(ci),
        deviation_campaign_ci95_pct: Some(camp),
        rule_out_pct: Some(k * thr),
        outcome,
        passed: outcome == Outcome::Pass,
        reason,
        failure,
        more_data,
        ..Check::of(g, ch, lvl, thr)
    }
}

/// A running time given in min, in words: whole minutes, or seconds under one (one 20 s
/// sequence is not "1 min").
pub fn running_time(min: f64) -> String {
    if min < 1.0 {
        format!("{:.0} s", 60.0 * min)
    } else {
        format!("{min:.0} min")
    }
}

fn signed1(v: f64) -> String {
    format!("{v:+.1}")
}

/// The spread of ln Y with `extra` more sequences, by linear interpolation of the growth
/// curve (its last point beyond it).
fn growth_sd(growth: &[(usize, f64)], extra: usize) -> f64 {
    match growth.iter().position(|&(n, _)| n >= extra) {
        Some(0) => growth[0].1,
        Some(i) => {
            let (n0, s0) = growth[i - 1];
            let (n1, s1) = growth[i];
            s0 + (s1 - s0) * (extra - n0) as f64 / (n1 - n0) as f64
        }
        None => growth.last().map_or(0.0, |g| g.1),
    }
}

/// About how many more sequences would decide an inconclusive check (see the module docs).
fn more_data_for(
    d: f64,
    ratio: f64,
    ev: &Evidence,
    [q_check, q_camp]: [[f64; 2]; 2],
    thr: f64,
    k: f64,
    speed_kmh: f64,
) -> MoreData {
    let towards = if d.abs() <= thr {
        Outcome::Pass
    } else {
        Outcome::Fail
    };
    let med = super::interval::quantile_sorted(&ev.pivots[0].sorted, 0.5).ln();
    let s_now = (growth_sd(&ev.growth, 0).powi(2) + ev.log_sd_sim.powi(2)).sqrt();
    let scaled = |q: [f64; 2], s: f64| -> [f64; 2] {
        let f = if s_now > 0.0 { s / s_now } else { 1.0 };
        q.map(|v| (med + (v.ln() - med) * f).exp())
    };
    let decides = |extra: usize, sim_sd: f64| -> bool {
        let s = (growth_sd(&ev.growth, extra).powi(2) + sim_sd.powi(2)).sqrt();
        let ci = deviation_interval(ratio, scaled(q_check, s));
        let camp = deviation_interval(ratio, scaled(q_camp, s));
        decide(d, ci, camp, thr, k) == towards
    };
    let found = if ev.growth.is_empty() {
        None
    } else {
        (1..=GROWTH_MAX_EXTRA).find(|&n| decides(n, ev.log_sd_sim))
    };
    // Out of reach by measuring alone, but not with an exact simulated mean: the
    // realisations are the bottleneck.
    let simulation_limits =
        found.is_none() && !ev.growth.is_empty() && decides(GROWTH_MAX_EXTRA, 0.0);
    MoreData {
        towards,
        speed_kmh,
        extra_sequences: found,
        extra_min: found.map(|n| n as f64 * ev.sequence_s / 60.0),
        extra_km: found.map(|n| n as f64 * ev.sequence_length_m / 1000.0),
        simulation_limits,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decisions_at_the_edges() {
        // Threshold 10, factor 1.5.
        let d = |dev, ci: [f64; 2], camp: [f64; 2]| decide(dev, ci, camp, 10.0, 1.5);
        assert_eq!(d(2.0, [-8.0, 12.0], [-12.0, 16.0]), Outcome::Pass);
        assert_eq!(
            d(2.0, [-8.0, 15.0], [-12.0, 16.0]),
            Outcome::Pass,
            "15 is 1.5 x 10"
        );
        assert_eq!(d(2.0, [-8.0, 15.1], [-12.0, 16.0]), Outcome::Inconclusive);
        assert_eq!(
            d(10.0, [5.0, 14.0], [3.0, 16.0]),
            Outcome::Pass,
            "at the limit"
        );
        assert_eq!(d(10.5, [5.0, 14.0], [3.0, 16.0]), Outcome::Inconclusive);
        assert_eq!(d(25.0, [15.0, 35.0], [10.5, 40.0]), Outcome::Fail);
        assert_eq!(
            d(25.0, [15.0, 35.0], [10.0, 40.0]),
            Outcome::Inconclusive,
            "10 is in"
        );
        assert_eq!(d(-30.0, [-40.0, -20.0], [-45.0, -10.2]), Outcome::Fail);
    }

    #[test]
    fn running_times_under_a_minute_are_in_seconds() {
        assert_eq!(running_time(20.0 / 60.0), "20 s");
        assert_eq!(running_time(40.0 / 60.0), "40 s");
        assert_eq!(running_time(1.0), "1 min");
        assert_eq!(running_time(140.0 / 60.0), "2 min");
    }

    #[test]
    fn growth_is_interpolated() {
        let g = [(0, 0.10), (10, 0.05), (20, 0.04)];
        assert_eq!(growth_sd(&g, 0), 0.10);
        assert!((growth_sd(&g, 5) - 0.075).abs() < 1e-12);
        assert_eq!(growth_sd(&g, 20), 0.04);
        assert_eq!(growth_sd(&g, 99), 0.04);
    }
}
