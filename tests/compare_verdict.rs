//! The comparison's arithmetic and the paper's verdict rule on hand-computed cases (the
//! interval rule's are in `compare_interval.rs`).

use bogieval::compare::{
    CompareError, GroupCase, Judgement, MeasuredGroup, UicPlacement, compare, student_t_quantile,
};
use bogieval::config::{ComparisonConfig, Quality, TrackConfig, VerdictRule};
use bogieval::{CHANNELS, Channel};
use proptest::prelude::*;

mod compare_common;
use compare_common::{flat, group, level};

fn case(g: MeasuredGroup, qn1: &[[f64; 4]], qn2: &[[f64; 4]]) -> GroupCase {
    let v = g.speed_kmh;
    GroupCase {
        measured: g,
        simulated: vec![level(Quality::QN1, v, qn1), level(Quality::QN2, v, qn2)],
    }
}

/// The paper's rule: without predictive replicates it is the one `compare` can apply.
fn cfg() -> ComparisonConfig {
    ComparisonConfig {
        rule: VerdictRule::Paper,
        ..ComparisonConfig::default()
    }
}

#[test]
fn paper_like_group_by_hand() {
    // Measured axle1 0.80, 1.00, 1.20, 0.84 -> mean 0.96, min 0.80, max 1.20.
    // QN2 realisations 0.98, 1.00, 1.02 -> mean 1.00: deviation 100 * 0.04 / 0.96 = 4.1667 %.
    // QN1 realisations 0.16 -> deviation 100 * (0.16 - 0.96) / 0.96 = -83.333 %, outside.
    let g = group("117 km/h", 117.0, &flat(&[0.80, 1.00, 1.20, 0.84]));
    let c = case(g, &[[0.16; 4]], &[[0.98; 4], [1.00; 4], [1.02; 4]]);
    let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
    let g = &out.groups[0];
    assert!(g.is_judged());
    let ch = g.channel(Channel::Axle1);
    assert_eq!(ch.measured.n, 4);
    assert!((ch.measured.mean_mps2 - 0.96).abs() < 1e-12);
    assert_eq!((ch.measured.min_mps2, ch.measured.max_mps2), (0.80, 1.20));
    // sd by hand: deviations -0.16, 0.04, 0.24, -0.12 -> ss = 0.0256+0.0016+0.0576+0.0144 = 0.0992.
    let sd = (0.0992f64 / 3.0).sqrt();
    assert!((ch.measured.sd_mps2.unwrap() - sd).abs() < 1e-12);
    let half = 3.182446305 * sd / 2.0;
    let [lo, hi] = ch.measured.ci95_mps2.unwrap();
    assert!((lo - (0.96 - half)).abs() < 1e-8 && (hi - (0.96 + half)).abs() < 1e-8);

    let q2 = ch.level(Quality::QN2).unwrap();
    assert!((q2.simulated.mean_mps2 - 1.0).abs() < 1e-12);
    assert!((q2.simulated.sd_mps2.unwrap() - 0.02).abs() < 1e-12);
    assert!((q2.deviation_pct - 4.166_666_666_7).abs() < 1e-8);
    assert!(q2.inside);
    let q1 = ch.level(Quality::QN1).unwrap();
    assert!((q1.deviation_pct + 83.333_333_333).abs() < 1e-7);
    assert!(!q1.inside);

    // Verdict against QN2: four checks, all pass.
    assert!(out.verdict.passed, "{:?}", out.verdict.failed_reasons);
    assert_eq!(out.verdict.checks.len(), 4);
    assert!(
        out.verdict
            .checks
            .iter()
            .all(|c| c.passed && c.reason.is_none())
    );

    // Best fit: QN2 (mean |dev| 4.17 %) over QN1 (83.3 %).
    assert_eq!(g.best_fit.quality, Quality::QN2);
    assert!((g.best_fit.scores[0].mean_abs_deviation_pct - 83.333_333_333).abs() < 1e-7);

    // eta_eq = 10 mm * 0.96 / 1.00 = 9.6 mm, between QN1 (6 mm) and QN2 (10 mm) of 120-160 km/h.
    let e = &g.equivalent;
    assert!((e.eta_eq_mm.axle1 - 9.6).abs() < 1e-12);
    assert!((e.eta_eq_mean_mm - 9.6).abs() < 1e-12);
    assert_eq!((e.eta_limit_qn1_mm, e.eta_limit_qn2_mm), (6.0, 10.0));
    assert_eq!(e.eta_placement, UicPlacement::BetweenQn1AndQn2);
    assert_eq!(e.class_label, "120-160 km/h");
    // sigma_eq = 1.7 mm * 0.96 = 1.632 mm, between 1.4 and 1.7.
    assert!((e.sigma_eq_mean_mm - 1.632).abs() < 1e-12);
    assert_eq!(e.sigma_placement, UicPlacement::BetweenQn1AndQn2);
}

#[test]
fn equivalent_amplitude_per_channel_and_placement() {
    // Ratios measured/simulated 0.5, 0.5, 1.2, 1.2 -> eta_eq 5, 5, 12, 12 mm, mean 8.5 mm.
    let g = group("137 km/h", 137.0, &[[1.0, 1.0, 1.2, 1.2]; 3]);
    let c = case(g, &[[0.3; 4]], &[[2.0, 2.0, 1.0, 1.0]]);
    let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
    let e = &out.groups[0].equivalent;
    assert!((e.eta_eq_mm.axle1 - 5.0).abs() < 1e-12);
    assert!((e.eta_eq_mm.frame2 - 12.0).abs() < 1e-12);
    assert!((e.eta_eq_mean_mm - 8.5).abs() < 1e-12);
    assert_eq!(UicPlacement::of(6.0, 6.0, 10.0), UicPlacement::WithinQn1);
    assert_eq!(
        UicPlacement::of(10.0, 6.0, 10.0),
        UicPlacement::BetweenQn1AndQn2
    );
    assert_eq!(UicPlacement::of(10.01, 6.0, 10.0), UicPlacement::AboveQn2);
}

#[test]
fn exactly_at_the_threshold_passes_and_just_above_fails() {
    // Measured 0.5, 1.0, 1.5 -> mean exactly 1.0, range 0.5-1.5.
    let meas = flat(&[0.5, 1.0, 1.5]);
    let run = |axle: f64, frame: f64| {
        let g = group("100 km/h", 100.0, &meas);
        let c = case(g, &[[0.2; 4]], &[[axle, axle, frame, frame]]);
        compare(&[c], &cfg(), &TrackConfig::default())
            .unwrap()
            .verdict
    };
    // Axle +10 % and frame +20 %: exactly the limits (in decimal) pass.
    let v = run(1.1, 1.2);
    assert!(v.passed, "{:?}", v.failed_reasons);
    // And -10 % / -20 %.
    assert!(run(0.9, 0.8).passed);
    // Just above on the axles fails, frames still pass.
    let v = run(1.100_001, 1.2);
    assert!(!v.passed);
    let failed: Vec<_> = v.checks.iter().filter(|c| !c.passed).collect();
    assert_eq!(failed.len(), 2);
    assert!(
        failed
            .iter()
            .all(|c| c.channel.is_axle() && c.threshold_pct == 10.0)
    );
    assert_eq!(
        failed[0].reason.as_deref().unwrap(),
        "axle1 at 100 km/h: simulated QN2 1.10 m/s² is 10.0% above the measured mean 1.00 \
         m/s² (limit 10%)"
    );
    // Just below the frame limit on the low side.
    let v = run(1.0, 0.799_999);
    assert_eq!(v.checks.iter().filter(|c| !c.passed).count(), 2);
    assert!(v.failed_reasons[0].contains("frame1 at 100 km/h"));
    assert!(v.failed_reasons[0].contains("20.0% below the measured mean 1.00 m/s² (limit 20%)"));
}

#[test]
fn outside_the_dispersion_fails_when_required() {
    // frame2: 1.03, 1.98, 1.98, 1.98, 1.78 -> mean 1.75, range 1.03-1.98. Simulated 2.04:
    // 16.57 % above (within 20 %) but outside the range.
    let mut rows = vec![[1.5, 1.5, 1.6, 1.03]];
    rows.extend([[1.5, 1.5, 1.6, 1.98]; 3]);
    rows.push([1.5, 1.5, 1.6, 1.78]);
    let g = group("137 km/h", 137.0, &rows);
    let c = case(g, &[[0.3; 4]], &[[1.5, 1.5, 1.6, 2.04]]);
    let out = compare(std::slice::from_ref(&c), &cfg(), &TrackConfig::default()).unwrap();
    let v = &out.verdict;
    assert!(!v.passed);
    assert_eq!(v.failed_reasons.len(), 1);
    assert_eq!(
        v.failed_reasons[0],
        "frame2 at 137 km/h: simulated QN2 2.04 m/s² is 16.6% above the measured mean 1.75 \
         m/s² (limit 20%) but outside the measured range 1.03-1.98 m/s²"
    );
    let chk = v
        .checks
        .iter()
        .find(|c| c.channel == Channel::Frame2)
        .unwrap();
    assert!(!chk.inside && !chk.passed && chk.require_inside);
    assert!((chk.deviation_pct - 100.0 * 0.29 / 1.75).abs() < 1e-9);

    // Without require_inside the same numbers pass.
    let relaxed = ComparisonConfig {
        require_inside: false,
        ..cfg()
    };
    let out = compare(&[c], &relaxed, &TrackConfig::default()).unwrap();
    assert!(out.verdict.passed, "{:?}", out.verdict.failed_reasons);
}

#[test]
fn both_deviation_and_range_failing_says_and() {
    let g = group("117 km/h", 117.0, &flat(&[0.9, 1.0, 1.1]));
    let c = case(g, &[[0.2; 4]], &[[1.5; 4]]);
    let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
    assert_eq!(out.verdict.failed_reasons.len(), 4);
    assert!(
        out.verdict.failed_reasons[0].ends_with(
            "is 50.0% above the measured mean 1.00 m/s² (limit 10%) and outside the measured \
             range 0.90-1.10 m/s²"
        ),
        "{}",
        out.verdict.failed_reasons[0]
    );
}

#[test]
fn small_groups_are_not_judged_and_no_judged_group_fails_the_campaign() {
    let small = case(
        group("90 km/h", 90.0, &flat(&[1.0, 1.1])),
        &[[0.2; 4]],
        &[[5.0; 4]],
    );
    let good = case(
        group("117 km/h", 117.0, &flat(&[0.9, 1.0, 1.1])),
        &[[0.2; 4]],
        &[[1.0; 4]],
    );
    // The small group's huge deviation does not count; the good group passes.
    let out = compare(&[small.clone(), good], &cfg(), &TrackConfig::default()).unwrap();
    assert!(out.verdict.passed, "{:?}", out.verdict.failed_reasons);
    assert_eq!(out.verdict.checks.len(), 4);
    assert_eq!(out.verdict.unjudged.len(), 1);
    let u = &out.verdict.unjudged[0];
    assert_eq!((u.group.as_str(), u.n_sequences), ("90 km/h", 2));
    assert_eq!(
        u.reason,
        "2 sequences, fewer than the 3 needed (comparison.min_sequences)"
    );
    assert!(matches!(
        out.groups[0].judgement,
        Judgement::NotJudged { .. }
    ));
    // Its statistics are still there for the report.
    assert_eq!(out.groups[0].channel(Channel::Axle1).measured.n, 2);

    // Only the small group: nothing judged, the campaign fails with a reason.
    let out = compare(&[small], &cfg(), &TrackConfig::default()).unwrap();
    assert!(!out.verdict.passed);
    assert!(out.verdict.checks.is_empty());
    assert!(
        out.verdict.failed_reasons[0].starts_with("no group could be judged"),
        "{:?}",
        out.verdict.failed_reasons
    );
    // No groups at all also fails.
    let out = compare(&[], &cfg(), &TrackConfig::default()).unwrap();
    assert!(!out.verdict.passed);
    assert!(out.verdict.failed_reasons[0].contains("no groups"));
}

#[test]
fn zero_or_bad_measured_values_are_refused() {
    let zero = case(
        group("117 km/h", 117.0, &[[0.0, 1.0, 1.0, 1.0]; 3]),
        &[[0.2; 4]],
        &[[1.0; 4]],
    );
    let e = compare(&[zero], &cfg(), &TrackConfig::default()).unwrap_err();
    assert!(matches!(
        e,
        CompareError::NonPositiveMeasuredMean {
            channel: Channel::Axle1,
            n: 3,
            ..
        }
    ));
    let msg = e.to_string();
    assert!(
        msg.contains("`117 km/h`") && msg.contains("axle1") && msg.contains("positive mean"),
        "{msg}"
    );

    let neg = case(
        group("117 km/h", 117.0, &[[1.0, -0.5, 1.0, 1.0]; 3]),
        &[[0.2; 4]],
        &[[1.0; 4]],
    );
    let msg = compare(&[neg], &cfg(), &TrackConfig::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("axle2 RMS is -0.5") && msg.contains("run 1.mcap"),
        "{msg}"
    );

    let nan = case(
        group("117 km/h", 117.0, &[[1.0, 1.0, f64::NAN, 1.0]; 3]),
        &[[0.2; 4]],
        &[[1.0; 4]],
    );
    let msg = compare(&[nan], &cfg(), &TrackConfig::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("frame1 RMS is NaN"), "{msg}");

    let empty = case(group("117 km/h", 117.0, &[]), &[[0.2; 4]], &[[1.0; 4]]);
    assert!(matches!(
        compare(&[empty], &cfg(), &TrackConfig::default()),
        Err(CompareError::EmptyGroup { .. })
    ));
}

#[test]
fn bad_simulations_are_refused() {
    let g = || group("117 km/h", 117.0, &flat(&[0.9, 1.0, 1.1]));
    // No QN2 simulation although the config lists it.
    let missing = GroupCase {
        measured: g(),
        simulated: vec![level(Quality::QN1, 117.0, &[[0.2; 4]])],
    };
    let msg = compare(&[missing], &cfg(), &TrackConfig::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("no simulation for level QN2"), "{msg}");
    // Zero realisations.
    let none = case(g(), &[[0.2; 4]], &[]);
    assert!(matches!(
        compare(&[none], &cfg(), &TrackConfig::default()),
        Err(CompareError::NoRealizations {
            quality: Quality::QN2,
            ..
        })
    ));
    // A zero simulated mean (no division by zero in eta_eq).
    let zero = case(g(), &[[0.2; 4]], &[[1.0, 1.0, 0.0, 1.0]]);
    assert!(matches!(
        compare(&[zero], &cfg(), &TrackConfig::default()),
        Err(CompareError::ZeroSimulatedMean {
            channel: Channel::Frame1,
            ..
        })
    ));
    // Duplicate level.
    let mut dup = case(g(), &[[0.2; 4]], &[[1.0; 4]]);
    dup.simulated.push(level(Quality::QN2, 117.0, &[[1.0; 4]]));
    assert!(matches!(
        compare(&[dup], &cfg(), &TrackConfig::default()),
        Err(CompareError::DuplicateLevel { .. })
    ));
}

#[test]
fn only_the_reference_level_may_be_simulated() {
    let only = ComparisonConfig {
        qualities: vec![Quality::QN2],
        ..cfg()
    };
    let c = case(
        group("117 km/h", 117.0, &flat(&[0.9, 1.0, 1.1])),
        &[[0.2; 4]],
        &[[1.0; 4]],
    );
    let out = compare(&[c], &only, &TrackConfig::default()).unwrap();
    assert!(out.verdict.passed);
    assert_eq!(out.groups[0].channels[0].levels.len(), 1);
    // The unused QN1 simulation is reported, not silently dropped.
    assert!(
        out.warnings.iter().any(|w| w.contains("QN1")),
        "{:?}",
        out.warnings
    );
    // Limits still come from the speed class although QN1 was not simulated.
    assert_eq!(out.groups[0].equivalent.eta_limit_qn1_mm, 6.0);
}

#[test]
fn best_fit_tie_goes_to_the_first_listed_level() {
    // Mean exactly 1.0; QN1 at 0.75 (-25 %) and QN2 at 1.25 (+25 %): equal mean |deviation|
    // (all exact in binary).
    let c = case(
        group("117 km/h", 117.0, &flat(&[0.5, 1.0, 1.5])),
        &[[0.75; 4]],
        &[[1.25; 4]],
    );
    let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
    assert_eq!(out.groups[0].best_fit.quality, Quality::QN1);
    let reordered = ComparisonConfig {
        qualities: vec![Quality::QN2, Quality::QN1],
        ..cfg()
    };
    let c = case(
        group("117 km/h", 117.0, &flat(&[0.5, 1.0, 1.5])),
        &[[0.75; 4]],
        &[[1.25; 4]],
    );
    let out = compare(&[c], &reordered, &TrackConfig::default()).unwrap();
    assert_eq!(out.groups[0].best_fit.quality, Quality::QN2);
}

#[test]
fn interval_of_the_mean_uses_t_with_n_minus_1_degrees() {
    // 25 sequences (the paper's 117 km/h group) and 20 (137 km/h).
    for (n, t_table) in [(25usize, 2.0639), (20, 2.0930), (5, 2.7764)] {
        let vals: Vec<f64> = (0..n).map(|i| 0.75 + 0.02 * i as f64).collect();
        let g = group("g", 117.0, &flat(&vals));
        let c = case(g, &[[0.2; 4]], &[[1.0; 4]]);
        let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
        let m = &out.groups[0].channel(Channel::Frame1).measured;
        let half = (m.ci95_mps2.unwrap()[1] - m.ci95_mps2.unwrap()[0]) / 2.0;
        let expect = t_table * m.sd_mps2.unwrap() / (n as f64).sqrt();
        assert!(
            (half / expect - 1.0).abs() < 5e-5,
            "n = {n}: {half} vs {expect}"
        );
        assert!((student_t_quantile(0.975, (n - 1) as f64) - t_table).abs() < 5e-5);
    }
}

proptest! {
    // Scaling every measured and simulated RMS by the same factor changes no deviation,
    // inside flag, verdict or equivalent amplitude (all are ratios).
    #[test]
    fn verdict_is_scale_invariant(
        meas in prop::collection::vec(prop::array::uniform4(0.2f64..3.0), 3..12),
        sim in prop::collection::vec(prop::array::uniform4(0.2f64..3.0), 1..6),
        k in 0.01f64..100.0,
    ) {
        let scaled = |rows: &[[f64; 4]]| -> Vec<[f64; 4]> {
            rows.iter().map(|r| r.map(|v| v * k)).collect()
        };
        let a = compare(
            &[case(group("g", 120.0, &meas), &[[0.1; 4]], &sim)],
            &cfg(),
            &TrackConfig::default(),
        ).unwrap();
        let b = compare(
            &[case(group("g", 120.0, &scaled(&meas)), &[[0.1 * k; 4]], &scaled(&sim))],
            &cfg(),
            &TrackConfig::default(),
        ).unwrap();
        for c in CHANNELS {
            let (la, lb) = (
                a.groups[0].channel(c).level(Quality::QN2).unwrap(),
                b.groups[0].channel(c).level(Quality::QN2).unwrap(),
            );
            prop_assert!((la.deviation_pct - lb.deviation_pct).abs() < 1e-9 * (1.0 + la.deviation_pct.abs()));
        }
        prop_assert!((a.groups[0].equivalent.eta_eq_mean_mm - b.groups[0].equivalent.eta_eq_mean_mm).abs() < 1e-9);
        // Pass/fail may only differ where a deviation sits within rounding of a limit.
        for (ca, cb) in a.verdict.checks.iter().zip(&b.verdict.checks) {
            let near = (ca.deviation_pct.abs() - ca.threshold_pct).abs() < 1e-6;
            prop_assert!(near || ca.passed == cb.passed || ca.inside != cb.inside);
        }
        // Verdict equals "every check passes".
        prop_assert_eq!(a.verdict.passed, a.verdict.checks.iter().all(|c| c.passed));
        for chk in &a.verdict.checks {
            let expect = chk.deviation_pct.abs() <= chk.threshold_pct + 1e-9 && chk.inside;
            prop_assert_eq!(chk.passed, expect);
        }
    }
}

#[test]
fn simulation_with_other_uic_values_than_the_track_config_is_warned_about() {
    let g = group("117 km/h", 117.0, &flat(&[0.9, 1.0, 1.1]));
    let mut c = case(g, &[[0.2; 4]], &[[1.0; 4]]);
    let out = compare(std::slice::from_ref(&c), &cfg(), &TrackConfig::default()).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    // Simulated with the 80-120 km/h class's QN2 peak (12 mm) while the config says 10 mm.
    c.simulated[1].eta_adm_mm = 12.0;
    let out = compare(&[c], &cfg(), &TrackConfig::default()).unwrap();
    assert_eq!(out.warnings.len(), 1);
    assert!(
        out.warnings[0].contains("eta_adm 12 mm") && out.warnings[0].contains("10 mm"),
        "{}",
        out.warnings[0]
    );
}
