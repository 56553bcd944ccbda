//! "What would explain it": for each failed check of a validation, the smallest change of one
//! parameter that would bring it within tolerance. A hint from the sensitivities, not a fit:
//! each change is estimated alone, the others held, and different checks may want different
//! changes (`bogieval calibrate` fits them together).
//!
//! For a failed check (group g, channel c) the simulated mean must move into the allowed
//! interval: within the threshold of the measured mean and, when the rule asks for it, inside
//! the measured min..max. With the elasticity `e` of the simulated RMS to parameter p at g's
//! speed ([`super::sensitivity`]), the change in ln p that reaches the nearer end of that
//! interval (aimed [`AIM_INSIDE`] of its width inside) is `d ln RMS / e`. Parameters with
//! `|e|` below [`MIN_ELASTICITY`], or whose change would leave 0.2x-5x, are not offered, nor is
//! the wheelbase (geometry, measured off the drawing). The smallest changes are then run, up
//! to [`MAX_CHECKED`], and the first [`CANDIDATES`] with which the model passes the check are
//! shown with the deviation it gives there; a linear estimate that misses is not shown.
//!
//! The failed checks come from the verdict through one function, [`failed_checks`], the only
//! place that knows the verdict's types.

use super::evaluate::{Evaluator, Target};
use super::sensitivity::{DEFAULT_STEP_LN, elasticities};
use super::{CalibrateError, Param};
use bogieval_compare::{Outcome, Verdict, deviation_pct};
use bogieval_core::channel::{Channel, PerChannel};
use bogieval_core::config::{Config, Quality};
use serde::Serialize;

/// Smallest |elasticity| for which a parameter is offered as an explanation.
pub const MIN_ELASTICITY: f64 = 0.02;
/// How far inside the allowed interval the estimated change aims, as a fraction of its width
/// in ln (so a slightly curved response still lands inside).
pub const AIM_INSIDE: f64 = 0.1;
/// Changes shown per failed check.
pub const CANDIDATES: usize = 3;
/// Most changes run per failed check to find them (smallest first).
pub const MAX_CHECKED: usize = 6;
/// Largest factor a hint may propose (and its inverse the smallest).
pub const MAX_FACTOR: f64 = 5.0;

/// A failed check, as the explanation needs it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedCheck {
    pub group: String,
    pub speed_kmh: f64,
    pub channel: Channel,
    pub measured_mean_mps2: f64,
    pub measured_min_mps2: f64,
    pub measured_max_mps2: f64,
    pub simulated_mean_mps2: f64,
    /// The |deviation| limit, %.
    pub threshold_pct: f64,
    /// Whether the simulation must also lie within the measured min..max.
    pub require_inside: bool,
}

/// The failed checks of a verdict. The one adapter between the verdict's types and the
/// explanation: a new verdict changes this function only.
pub fn failed_checks(v: &Verdict) -> Vec<FailedCheck> {
    v.checks
        .iter()
        .filter(|c| c.outcome == Outcome::Fail)
        .map(|c| FailedCheck {
            group: c.group.clone(),
            speed_kmh: c.speed_kmh,
            channel: c.channel,
            measured_mean_mps2: c.measured_mean_mps2,
            measured_min_mps2: c.measured_min_mps2,
            measured_max_mps2: c.measured_max_mps2,
            simulated_mean_mps2: c.simulated_mean_mps2,
            threshold_pct: c.threshold_pct,
            require_inside: c.require_inside,
        })
        .collect()
}

impl FailedCheck {
    /// The interval the simulated mean must reach, m/s^2; `None` when threshold and range do
    /// not overlap.
    pub fn allowed_mps2(&self) -> Option<(f64, f64)> {
        let m = self.measured_mean_mps2;
        let (mut lo, mut hi) = (
            m * (1.0 - self.threshold_pct / 100.0),
            m * (1.0 + self.threshold_pct / 100.0),
        );
        if self.require_inside {
            lo = lo.max(self.measured_min_mps2);
            hi = hi.min(self.measured_max_mps2);
        }
        (lo > 0.0 && lo <= hi).then_some((lo, hi))
    }

    /// Whether a simulated mean of `sim` m/s^2 passes this check.
    pub fn passes_with(&self, sim: f64) -> bool {
        self.allowed_mps2()
            .is_some_and(|(lo, hi)| lo * (1.0 - 1e-12) <= sim && sim <= hi * (1.0 + 1e-12))
    }
}

/// One single-parameter change proposed for a failed check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub param: Param,
    pub key: String,
    pub symbol: String,
    pub unit: String,
    /// Elasticity of the check's simulated RMS to it.
    pub elasticity: f64,
    /// The proposed factor on its value.
    pub factor: f64,
    /// Its value now and the proposed one, the key's unit.
    pub value: f64,
    pub proposed: f64,
    /// The model run at the proposed value: deviation %, and whether the check passes.
    pub checked_deviation_pct: f64,
    pub checked_passes: bool,
}

/// The hint for one failed check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckHint {
    pub check: FailedCheck,
    /// Its deviation now, %.
    pub deviation_pct: f64,
    /// The smallest changes, smallest first (empty when none is within reach).
    pub candidates: Vec<Candidate>,
    /// Why there are none, when there are none.
    pub note: Option<String>,
}

/// The elasticities of one failed group, for the tornado plot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupElasticities {
    pub group: String,
    pub speed_kmh: f64,
    /// Per parameter (in [`Param::ALL`] order): its symbol and the RMS elasticity per channel.
    pub params: Vec<(String, PerChannel<f64>)>,
}

/// The hints of a failed validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Explanation {
    /// The level the checks are against.
    pub quality: Quality,
    /// Step of the central differences, ln of the parameter.
    pub step_ln: f64,
    pub hints: Vec<CheckHint>,
    /// The failed groups' elasticities.
    pub groups: Vec<GroupElasticities>,
}

/// The hints for `checks` under `cfg` (the config the validation ran), measured through
/// band-passes at `sample_rate_hz`.
pub fn explain(
    cfg: &Config,
    checks: &[FailedCheck],
    sample_rate_hz: f64,
) -> Result<Explanation, CalibrateError> {
    let quality = cfg.comparison.reference_quality;
    let mut speeds: Vec<(String, f64)> = Vec::new();
    for c in checks {
        if !speeds.iter().any(|(g, _)| *g == c.group) {
            speeds.push((c.group.clone(), c.speed_kmh));
        }
    }
    let targets = speeds
        .iter()
        .map(|(_, v)| Target {
            speed_kmh: *v,
            freqs_hz: Vec::new(),
            welch_nfft: None,
        })
        .collect();
    let ev = Evaluator::new(cfg, targets, sample_rate_hz, quality);
    let (_, el) = elasticities(&ev, &[], &Param::ALL, DEFAULT_STEP_LN)?;
    let gi = |group: &str| speeds.iter().position(|(g, _)| g == group).expect("listed");

    let mut hints = Vec::with_capacity(checks.len());
    for check in checks {
        let g = gi(&check.group);
        let sim = check.simulated_mean_mps2;
        let deviation = deviation_pct(sim, check.measured_mean_mps2);
        let Some((lo, hi)) = check.allowed_mps2() else {
            hints.push(CheckHint {
                check: check.clone(),
                deviation_pct: deviation,
                candidates: Vec::new(),
                note: Some(
                    "the threshold and the measured range do not overlap: no simulated value \
                     can pass"
                        .into(),
                ),
            });
            continue;
        };
        let (l_lo, l_hi) = ((lo / sim).ln(), (hi / sim).ln());
        let width = l_hi - l_lo;
        let need = if l_lo > 0.0 {
            l_lo + AIM_INSIDE * width
        } else {
            l_hi - AIM_INSIDE * width
        };
        let mut cands: Vec<(Param, f64, f64)> = el
            .iter()
            .filter(|pe| pe.param != Param::Wheelbase)
            .filter_map(|pe| {
                let e = *pe.groups[g].rms.get(check.channel);
                let ln_f = need / e;
                (e.abs() >= MIN_ELASTICITY && ln_f.abs() <= MAX_FACTOR.ln())
                    .then_some((pe.param, e, ln_f))
            })
            .collect();
        cands.sort_by(|a, b| a.2.abs().total_cmp(&b.2.abs()));
        cands.truncate(MAX_CHECKED);
        let mut out = Vec::with_capacity(CANDIDATES);
        let mut failed_checks = 0;
        for (p, e, ln_f) in cands {
            if out.len() == CANDIDATES {
                break;
            }
            let value = ev.start(p);
            let proposed = value * ln_f.exp();
            let new_sim = *ev
                .eval_one(&[(p, proposed)], g)?
                .rms_mps2
                .get(check.channel);
            if !check.passes_with(new_sim) {
                // The response bends too much for the linear estimate: not offered.
                failed_checks += 1;
                continue;
            }
            out.push(Candidate {
                param: p,
                key: p.key().to_string(),
                symbol: p.symbol().to_string(),
                unit: p.unit().to_string(),
                elasticity: e,
                factor: ln_f.exp(),
                value,
                proposed,
                checked_deviation_pct: deviation_pct(new_sim, check.measured_mean_mps2),
                checked_passes: check.passes_with(new_sim),
            });
        }
        let note = out.is_empty().then(|| {
            format!(
                "no single parameter within 0.2x-5x moves this RMS enough to pass (a {:+.0} % \
                 change is needed; {failed_checks} linear estimate(s) missed when run)",
                100.0 * need.exp_m1()
            )
        });
        hints.push(CheckHint {
            check: check.clone(),
            deviation_pct: deviation,
            candidates: out,
            note,
        });
    }
    let groups = speeds
        .iter()
        .enumerate()
        .map(|(g, (label, v))| GroupElasticities {
            group: label.clone(),
            speed_kmh: *v,
            params: el
                .iter()
                .map(|pe| (pe.param.symbol().to_string(), pe.groups[g].rms))
                .collect(),
        })
        .collect();
    Ok(Explanation {
        quality,
        step_ln: DEFAULT_STEP_LN,
        hints,
        groups,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(sim: f64) -> FailedCheck {
        FailedCheck {
            group: "117 km/h".into(),
            speed_kmh: 117.0,
            channel: Channel::Frame1,
            measured_mean_mps2: 1.0,
            measured_min_mps2: 0.85,
            measured_max_mps2: 1.3,
            simulated_mean_mps2: sim,
            threshold_pct: 20.0,
            require_inside: true,
        }
    }

    #[test]
    fn the_allowed_interval_is_threshold_and_range_together() {
        let c = check(0.6);
        assert_eq!(c.allowed_mps2(), Some((0.85, 1.2)));
        assert!(c.passes_with(0.9) && !c.passes_with(0.84) && !c.passes_with(1.21));
        let mut loose = c.clone();
        loose.require_inside = false;
        assert_eq!(loose.allowed_mps2(), Some((0.8, 1.2)));
        let mut apart = c;
        apart.measured_min_mps2 = 1.25;
        assert_eq!(apart.allowed_mps2(), None);
    }

    #[test]
    fn a_frame_that_reads_low_is_explained_by_the_suspension_and_the_track() {
        // The model's frame RMS at 117 km/h, and a measurement 30 % above it.
        let cfg = Config::default();
        let ev = Evaluator::new(
            &cfg,
            vec![Target {
                speed_kmh: 117.0,
                freqs_hz: Vec::new(),
                welch_nfft: None,
            }],
            2048.0,
            Quality::QN2,
        );
        let sim = ev.eval(&[]).unwrap()[0].rms_mps2.frame1;
        let mut c = check(sim);
        c.measured_mean_mps2 = sim * 1.3;
        c.measured_min_mps2 = sim * 1.0;
        c.measured_max_mps2 = sim * 1.6;
        let e = explain(&cfg, &[c], 2048.0).unwrap();
        let h = &e.hints[0];
        assert!((h.deviation_pct + 100.0 * 0.3 / 1.3).abs() < 1e-9);
        assert!(!h.candidates.is_empty(), "{h:?}");
        // The track amplitude moves every RMS one for one: a factor just above 1.3 x 0.8 = 1.04
        // brings the frame within 20 % (aimed a tenth of the allowed width inside).
        let a = h
            .candidates
            .iter()
            .find(|c| c.param == Param::AmplitudeScale)
            .expect("the track amplitude is a candidate");
        assert!((a.elasticity - 1.0).abs() < 1e-6, "{}", a.elasticity);
        assert!(a.factor > 1.04 && a.factor < 1.1, "{}", a.factor);
        for cand in &h.candidates {
            assert!(cand.checked_passes, "{cand:?}");
        }
        // Smallest change first.
        let ln: Vec<f64> = h.candidates.iter().map(|c| c.factor.ln().abs()).collect();
        assert!(ln.windows(2).all(|w| w[0] <= w[1]), "{ln:?}");
        assert_eq!(e.groups[0].params.len(), Param::ALL.len());
    }
}
