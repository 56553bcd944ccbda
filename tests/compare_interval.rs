//! The interval rule on hand-made predictive replicates whose quantiles are known: the
//! intervals' arithmetic, the three outcomes at their edges, the campaign-wide intervals, the
//! simulated mean's own spread, the equivalent track's interval and the "more data" advice.

use bogieval::compare::{
    CompareError, GroupCase, Growth, Outcome, PredictedGroup, Predictive, compare, compare_with,
    student_t_quantile,
};
use bogieval::config::{ComparisonConfig, Quality, TrackConfig, VerdictRule};
use bogieval::{CHANNELS, Channel, PerChannel};
use proptest::prelude::*;

mod compare_common;
use compare_common::{flat, group, level};

const B: usize = 4000;

/// Normal quantile (Student t with a huge number of degrees of freedom).
fn z(p: f64) -> f64 {
    student_t_quantile(p, 1e9)
}

/// Replicates `exp(s z_k)` for the normal quantiles z_k of a grid of B, in the order
/// `k = (b * prime) % B` (different primes give groups that are practically independent).
fn lognormal(s: f64, prime: usize) -> Vec<PerChannel<f64>> {
    (0..B)
        .map(|b| {
            let k = (b * prime + prime / 2) % B;
            PerChannel::from_array([(s * z((k as f64 + 0.5) / B as f64)).exp(); 4])
        })
        .collect()
}

fn predicted(relative_means: Vec<PerChannel<f64>>, growth: Vec<Growth>) -> PredictedGroup {
    PredictedGroup {
        relative_means,
        distance_m: 6500.0,
        sections: 4,
        sequence_length_m: 650.0,
        growth,
        blocks: Vec::new(),
    }
}

fn predictive(groups: Vec<PredictedGroup>) -> Predictive {
    Predictive {
        method: "hand-made".into(),
        replicates: B,
        pool_tracks: 16,
        seed: 3,
        section_length_m: 2000.0,
        groups,
    }
}

/// A group of 10 sequences whose every channel's RMS is `meas`, simulated QN2 `sim` times
/// each factor of `realizations` (all 1: no simulated spread) and QN1 at 0.6 of it.
fn case(label: &str, meas: f64, sim: [f64; 4], realizations: &[f64]) -> GroupCase {
    let speed = 117.0;
    let reals = |k: f64| -> Vec<[f64; 4]> {
        realizations
            .iter()
            .map(|f| sim.map(|s| s * k * f))
            .collect()
    };
    GroupCase {
        measured: group(label, speed, &flat(&[meas; 10])),
        simulated: vec![
            level(Quality::QN1, speed, &reals(0.6)),
            level(Quality::QN2, speed, &reals(1.0)),
        ],
    }
}

fn cfg() -> ComparisonConfig {
    ComparisonConfig::default()
}

#[test]
fn the_interval_is_the_pivot_of_the_replicates() {
    // V = Y (no simulated spread): the 95 % interval of the deviation is
    // 100 (t exp(+-1.96 s) - 1) with t = sim / measured.
    let s = 0.05;
    let c = case("g", 1.0, [1.02, 1.02, 1.1, 1.1], &[1.0; 20]);
    let p = predictive(vec![predicted(lognormal(s, 7), Vec::new())]);
    let out = compare_with(&[c], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
    let g = &out.groups[0];
    for (ch, t) in [(Channel::Axle1, 1.02), (Channel::Frame1, 1.1)] {
        let l = g.channel(ch).level(Quality::QN2).unwrap();
        let [lo, hi] = l.deviation_ci95_pct.unwrap();
        let (elo, ehi) = (
            100.0 * (t * (-1.959964 * s).exp() - 1.0),
            100.0 * (t * (1.959964 * s).exp() - 1.0),
        );
        assert!(
            (lo - elo).abs() < 0.02 && (hi - ehi).abs() < 0.02,
            "{lo} {hi} vs {elo} {ehi}"
        );
        // The measured mean's interval: m E[Y] / [q_hi, q_lo].
        let [mlo, mhi] = g.channel(ch).mean_ci95_mps2.unwrap();
        let ey = (0.5 * s * s).exp();
        assert!((mlo - ey * (-1.959964 * s).exp()).abs() < 2e-4, "{mlo}");
        assert!((mhi - ey * (1.959964 * s).exp()).abs() < 2e-4, "{mhi}");
    }
    // Axle +2 %: interval about [-7.6, +12.6] lies within +-15 and |d| <= 10: pass. Frame
    // +10 % is within its 20 % limit and the interval within +-30: pass.
    assert_eq!(out.verdict.outcome, Outcome::Pass);
    assert!(
        out.verdict
            .checks
            .iter()
            .all(|c| c.outcome == Outcome::Pass && c.passed)
    );
    let e = &g.equivalent;
    let [elo, ehi] = e.eta_eq_mean_ci95_mm.unwrap();
    assert!(elo < e.eta_eq_mean_mm && e.eta_eq_mean_mm < ehi);
    // One common factor: the mean ratio's interval is eta_adm r / [q_hi, q_lo] of V.
    let r = (2.0 / 1.02 + 2.0 / 1.1) / 4.0;
    assert!(
        (elo - 10.0 * r * (-1.959964 * s).exp()).abs() < 0.01,
        "{elo}"
    );
    assert!(
        (ehi - 10.0 * r * (1.959964 * s).exp()).abs() < 0.01,
        "{ehi}"
    );
    let [slo, _] = e.sigma_eq_mean_ci95_mm.unwrap();
    assert!((slo / elo - 1.7 / 10.0).abs() < 1e-12);
}

#[test]
fn outcomes_at_their_edges() {
    let s = 0.05; // +-9.8 % in log
    let run = |sim: f64| {
        let c = case("g", 1.0, [sim; 4], &[1.0; 20]);
        let p = predictive(vec![predicted(lognormal(s, 7), Vec::new())]);
        compare_with(&[c], Some(&p), &cfg(), &TrackConfig::default()).unwrap()
    };
    let axle = |o: &bogieval::compare::Comparison| {
        o.verdict.check_for("g", Channel::Axle1).unwrap().clone()
    };
    // +4 %: hi = 1.04 e^0.098 - 1 = 14.7 % < 15: pass.
    assert_eq!(axle(&run(1.04)).outcome, Outcome::Pass);
    // +5 %: hi 15.8 % > 15: inconclusive, towards pass.
    let c = axle(&run(1.05));
    assert_eq!(c.outcome, Outcome::Inconclusive);
    assert_eq!(c.more_data.unwrap().towards, Outcome::Pass);
    assert!(
        c.reason
            .as_ref()
            .unwrap()
            .contains("cannot decide against the 10 % limit")
    );
    // +22 %: lo = 1.22 e^-0.098 - 1 = +10.6 % > 10, but the four identical channels'
    // campaign-wide interval is the same (one independent check), so: fail.
    let o = run(1.22);
    let c = axle(&o);
    assert_eq!(c.outcome, Outcome::Fail);
    let f = c.failure.unwrap();
    assert!(
        f.deviation_at_least_pct > 10.0
            && (f.excess_pct - (f.deviation_at_least_pct - 10.0)).abs() < 1e-12
    );
    assert_eq!(o.verdict.outcome, Outcome::Fail);
    assert!(!o.verdict.passed);
    // The frame (20 %) at +22 %: |d| > 20, the interval reaches below 20: inconclusive,
    // towards fail.
    let fr = o.verdict.check_for("g", Channel::Frame1).unwrap();
    assert_eq!(fr.outcome, Outcome::Inconclusive);
    assert_eq!(fr.more_data.unwrap().towards, Outcome::Fail);
    // -12 %: hi = 0.88 e^0.098 - 1 = -2.9 %: not beyond -10; |d| > 10: inconclusive.
    assert_eq!(axle(&run(0.88)).outcome, Outcome::Inconclusive);
    // -20 %: hi = 0.8 e^0.098 - 1 = -11.8 % < -10: fail, the simulation low.
    let c = axle(&run(0.8));
    assert_eq!(c.outcome, Outcome::Fail);
    assert_eq!(
        c.failure.unwrap().direction,
        bogieval::compare::Direction::SimulationLow
    );
}

#[test]
fn campaign_wide_intervals_widen_with_independent_checks() {
    // Two independent groups: the per-check tail is about 1 - 0.95^(1/2) = 2.53 %, so the
    // campaign-wide interval reaches z(1 - 0.0127) = 2.24 sd instead of 1.96.
    let s = 0.05;
    let p = predictive(vec![
        predicted(lognormal(s, 7), Vec::new()),
        predicted(lognormal(s, 1999), Vec::new()),
    ]);
    let cases = [
        case("a", 1.0, [1.0; 4], &[1.0; 20]),
        case("b", 1.0, [1.0; 4], &[1.0; 20]),
    ];
    let out = compare_with(&cases, Some(&p), &cfg(), &TrackConfig::default()).unwrap();
    let tail = out.verdict.campaign_tail.unwrap();
    let sidak = 1.0 - 0.95f64.sqrt();
    assert!((tail - sidak).abs() < 0.004, "{tail} vs {sidak}");
    let c = out.verdict.check_for("a", Channel::Axle1).unwrap();
    let [clo, chi] = c.deviation_campaign_ci95_pct.unwrap();
    let [lo, hi] = c.deviation_ci95_pct.unwrap();
    assert!(clo < lo && chi > hi);
    let expect = 100.0 * ((z(1.0 - 0.5 * tail) * s).exp() - 1.0);
    assert!((chi - expect).abs() < 0.15, "{chi} vs {expect}");
    // One group alone: the campaign-wide interval is the marginal one.
    let one = compare_with(
        &cases[..1],
        Some(&predictive(vec![predicted(lognormal(s, 7), Vec::new())])),
        &cfg(),
        &TrackConfig::default(),
    )
    .unwrap();
    let c1 = one.verdict.check_for("a", Channel::Axle1).unwrap();
    assert_eq!(c1.deviation_campaign_ci95_pct, c1.deviation_ci95_pct);
}

#[test]
fn the_simulated_means_own_spread_widens_the_interval() {
    let s = 0.03;
    let p = predictive(vec![predicted(lognormal(s, 7), Vec::new())]);
    let exact = case("g", 1.0, [1.0; 4], &[1.0; 10]);
    // 10 realisations spread by +-20 %: the simulated mean's relative sd is about
    // 0.2 sqrt(10/11)... / sqrt(10) = 6 %, twice the measured side's 3 %.
    let spread: Vec<f64> = (0..10).map(|r| 0.8 + 0.4 * r as f64 / 9.0).collect();
    let mean = spread.iter().sum::<f64>() / 10.0;
    let spread: Vec<f64> = spread.iter().map(|v| v / mean).collect();
    let noisy = case("g", 1.0, [1.0; 4], &spread);
    let w = |c: GroupCase| {
        let o = compare_with(&[c], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
        let [lo, hi] = o.groups[0]
            .channel(Channel::Axle1)
            .level(Quality::QN2)
            .unwrap()
            .deviation_ci95_pct
            .unwrap();
        hi - lo
    };
    let (we, wn) = (w(exact), w(noisy));
    let sd_sim: f64 =
        (spread.iter().map(|v| (v - 1.0).powi(2)).sum::<f64>() / 10.0).sqrt() / 10f64.sqrt();
    let expect = (s * s + sd_sim * sd_sim).sqrt() / s;
    assert!(
        (wn / we / expect - 1.0).abs() < 0.08,
        "{} vs {expect}",
        wn / we
    );
}

#[test]
fn more_data_is_what_the_growth_curve_says() {
    // Spread 0.05 now, 0.025 with 30 more sequences (linear in between): at +5 % the pass
    // needs hi <= 15, i.e. 1.05 exp(1.96 sd) <= 1.15: sd <= 0.0464, reached at about
    // 30 (0.05 - 0.0464) / 0.025 = 4.3 -> 5 more sequences.
    let growth = vec![
        Growth {
            extra_sequences: 0,
            log_sd: PerChannel::from_array([0.05; 4]),
        },
        Growth {
            extra_sequences: 30,
            log_sd: PerChannel::from_array([0.025; 4]),
        },
    ];
    let p = predictive(vec![predicted(lognormal(0.05, 7), growth)]);
    let c = case("g", 1.0, [1.05; 4], &[1.0; 20]);
    let out = compare_with(&[c], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
    let ch = out.verdict.check_for("g", Channel::Axle1).unwrap();
    let m = ch.more_data.unwrap();
    assert_eq!(m.towards, Outcome::Pass);
    assert_eq!(m.extra_sequences, Some(5), "{m:?}");
    assert!((m.extra_min.unwrap() - 5.0 * 20.0 / 60.0).abs() < 1e-9);
    assert!((m.extra_km.unwrap() - 3.25).abs() < 1e-9);
    assert!(
        ch.reason
            .as_ref()
            .unwrap()
            .contains("about 5 more sequences at 117 km/h")
    );
    assert_eq!(out.verdict.outcome, Outcome::Inconclusive);
    assert!(!out.verdict.inconclusive_reasons.is_empty());
}

#[test]
fn predictive_input_is_checked() {
    let c = case("g", 1.0, [1.0; 4], &[1.0; 5]);
    // The interval rule needs replicates.
    let e = compare(std::slice::from_ref(&c), &cfg(), &TrackConfig::default()).unwrap_err();
    assert!(matches!(e, CompareError::Predictive { .. }), "{e}");
    assert!(e.to_string().contains("comparison.rule"), "{e}");
    // One group of replicates per case.
    let p = predictive(vec![]);
    let e = compare_with(
        std::slice::from_ref(&c),
        Some(&p),
        &cfg(),
        &TrackConfig::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("0 groups of replicates for 1 groups"),
        "{e}"
    );
    // Bad numbers are refused with the replicate named.
    let mut y = lognormal(0.05, 7);
    y[17].frame2 = f64::NAN;
    let e = compare_with(
        std::slice::from_ref(&c),
        Some(&predictive(vec![predicted(y, Vec::new())])),
        &cfg(),
        &TrackConfig::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("replicate 17"), "{e}");
    // The paper's rule does without, and ignores the intervals when given.
    let paper = ComparisonConfig {
        rule: VerdictRule::Paper,
        ..cfg()
    };
    let a = compare(std::slice::from_ref(&c), &paper, &TrackConfig::default()).unwrap();
    let p = predictive(vec![predicted(lognormal(0.05, 7), Vec::new())]);
    let b = compare_with(&[c], Some(&p), &paper, &TrackConfig::default()).unwrap();
    assert_eq!(a.verdict.outcome, b.verdict.outcome);
    assert!(b.verdict.checks[0].deviation_ci95_pct.is_some());
    assert!(a.verdict.checks[0].deviation_ci95_pct.is_none());
}

#[test]
fn no_judged_group_is_inconclusive_under_the_interval_rule() {
    let mut c = case("g", 1.0, [1.0; 4], &[1.0; 5]);
    c.measured.sequences.truncate(2);
    let p = predictive(vec![predicted(lognormal(0.05, 7), Vec::new())]);
    let out = compare_with(&[c], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
    assert_eq!(out.verdict.outcome, Outcome::Inconclusive);
    assert!(out.verdict.checks.is_empty() && out.verdict.failed_reasons.is_empty());
    assert!(out.verdict.inconclusive_reasons[0].contains("no group could be judged"));
}

proptest! {
    // Each case runs the comparison twice on 4000 replicates: a few dozen cases suffice.
    #![proptest_config(ProptestConfig::with_cases(32))]

    // The outcome depends on ratios only: scaling every measured and simulated RMS by one
    // factor changes no interval and no outcome.
    #[test]
    fn outcomes_are_scale_invariant(
        meas in 0.3f64..3.0,
        sim in prop::array::uniform4(0.3f64..3.0),
        s in 0.01f64..0.2,
        k in 0.01f64..100.0,
    ) {
        let p = predictive(vec![predicted(lognormal(s, 7), Vec::new())]);
        let a = compare_with(&[case("g", meas, sim, &[1.0, 0.9, 1.1])], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
        let b = compare_with(&[case("g", meas * k, sim.map(|v| v * k), &[1.0, 0.9, 1.1])], Some(&p), &cfg(), &TrackConfig::default()).unwrap();
        for c in CHANNELS {
            let (ca, cb) = (a.verdict.check_for("g", c).unwrap(), b.verdict.check_for("g", c).unwrap());
            let (ia, ib) = (ca.deviation_ci95_pct.unwrap(), cb.deviation_ci95_pct.unwrap());
            prop_assert!((ia[0] - ib[0]).abs() < 1e-7 && (ia[1] - ib[1]).abs() < 1e-7);
            let near = |v: f64, lim: f64| (v.abs() - lim).abs() < 1e-6;
            let edge = near(ca.deviation_pct, ca.threshold_pct)
                || ia.iter().any(|v| near(*v, ca.threshold_pct) || near(*v, 1.5 * ca.threshold_pct));
            prop_assert!(edge || ca.outcome == cb.outcome);
            // A check's outcome is what the rule says of its numbers.
            let camp = ca.deviation_campaign_ci95_pct.unwrap();
            prop_assert_eq!(ca.outcome, bogieval::compare::decide(ca.deviation_pct, ia, camp, ca.threshold_pct, 1.5));
        }
        // The campaign: any fail fails, all pass passes.
        let outs: Vec<Outcome> = a.verdict.checks.iter().map(|c| c.outcome).collect();
        let expect = if outs.contains(&Outcome::Fail) {
            Outcome::Fail
        } else if outs.iter().all(|o| *o == Outcome::Pass) {
            Outcome::Pass
        } else {
            Outcome::Inconclusive
        };
        prop_assert_eq!(a.verdict.outcome, expect);
    }
}
