//! A reduced run of the verdict's operating characteristics (`benches/verdict_oc.rs` makes the
//! README's table): campaigns the model makes itself, judged as `validate` judges them, so a
//! change that breaks the calibration of the intervals turns CI red.
//!
//! - 20 campaigns of 3 min (the default fixture schedule) with a perfect model: at most 3 are
//!   failed (the rule's campaign-wide false-fail rate is at most 5 %; 3 of 20 would already be
//!   very unlikely at 5 %), and their 95 % intervals cover the true deviation 0 in most
//!   checks.
//! - 10 campaigns of 20 min (2 x 10 min at 117 and 137 km/h) on track 1.35 x rougher than the
//!   model's (the model reads 26 % low): every one is failed.
//! - 5 campaigns of 20 min in 6 recordings whose track amplitudes differ by a lognormal
//!   factor (s = 0.35, mean 1) with a perfect model: the test of the track assumption sees
//!   it, none is failed, and the widened intervals cover the truth in most checks (with the
//!   model-only intervals the same campaigns cover it far less often).

use bogieval::Config;
use bogieval::compare::Outcome;
use bogieval::model::TrackMemo;
use bogieval::oc::{self, RowSummary};

#[test]
fn short_perfect_campaigns_are_rarely_failed_and_long_biased_ones_always() {
    let cfg = Config::default();
    let memo = TrackMemo::new();
    let pool = bogieval::campaign::predictive_pool(&cfg).unwrap();

    let short: Vec<_> = (0..20)
        .map(|i| oc::run_campaigns(&cfg, 3.0, &[1.0], 500 + i, &memo, &pool).unwrap())
        .map(|mut r| r.remove(0))
        .collect();
    let s = RowSummary::of(&short);
    assert_eq!(s.campaigns, 20);
    assert!(
        s.fail <= 3,
        "{} of 20 perfect 3 min campaigns failed: {s:?}",
        s.fail
    );
    assert_eq!(s.checks, 160, "two groups of four checks each");
    assert!(
        s.covered as f64 >= 0.8 * s.checks as f64,
        "the 95 % intervals cover 0 in only {} of {} checks",
        s.covered,
        s.checks
    );
    // Four 20 s sequences per speed cannot rule out 15 % on the axle-boxes.
    assert!(s.pass <= 1, "{s:?}");

    let long: Vec<_> = (0..10)
        .map(|i| oc::run_campaigns(&cfg, 20.0, &[1.35], 600 + i, &memo, &pool).unwrap())
        .map(|mut r| r.remove(0))
        .collect();
    for r in &long {
        assert_eq!(r.outcome, Outcome::Fail, "seed {}: {r:?}", r.seed);
    }
    let l = RowSummary::of(&long);
    assert_eq!(l.pass, 0);
    assert!(l.covered as f64 >= 0.8 * l.checks as f64, "{l:?}");
}

/// The operating characteristics scale a recording instead of making it again: that is the
/// recording `--quality-scale` makes from the same seed, up to the logger's quantisation.
#[test]
fn a_scaled_recording_is_the_scaled_track_recording() {
    use bogieval::fixture::{FixtureOptions, SpeedProfile, generate::generate};
    let cfg = Config::default();
    let opts = FixtureOptions {
        profile: SpeedProfile::parse("0-45:117").unwrap(),
        seed: 9,
        ..FixtureOptions::default()
    };
    let base = generate(&cfg, &opts, "a").unwrap().recording;
    let scaled = generate(
        &cfg,
        &FixtureOptions {
            quality_scale: 1.35,
            ..opts
        },
        "b",
    )
    .unwrap()
    .recording;
    let mut by_factor = base.clone();
    for c in bogieval::CHANNELS {
        by_factor
            .accel
            .get_mut(c)
            .iter_mut()
            .for_each(|v| *v = (f64::from(*v) * 1.35) as f32);
    }
    let a = bogieval::pipeline::measure(&scaled, &cfg).unwrap();
    let b = bogieval::pipeline::measure(&by_factor, &cfg).unwrap();
    assert_eq!(a.sequences.len(), 2);
    assert_eq!(a.sequences.len(), b.sequences.len());
    for (x, y) in a.sequences.iter().zip(&b.sequences) {
        for c in bogieval::CHANNELS {
            let (u, v) = (*x.rms.get(c), *y.rms.get(c));
            assert!((u / v - 1.0).abs() < 1e-3, "{c}: {u} vs {v}");
        }
    }
}

#[test]
fn track_varying_between_recordings_widens_the_intervals_instead_of_failing() {
    let cfg = Config::default();
    let memo = TrackMemo::new();
    let pool = bogieval::campaign::predictive_pool(&cfg).unwrap();
    let het = oc::Heterogeneity {
        recordings: 6,
        between_recordings: 0.35,
        within_recordings: 0.0,
    };
    let model_only = Config {
        comparison: bogieval::config::ComparisonConfig {
            track_spread: bogieval::config::TrackSpread::Model,
            ..cfg.comparison.clone()
        },
        ..cfg.clone()
    };
    let mut wide = Vec::new();
    let mut narrow = Vec::new();
    for i in 0..5 {
        let seed = 700 + i;
        wide.push(oc::run_heterogeneous(&cfg, 20.0, &het, &[1.0], seed, &memo, &pool).unwrap());
        narrow.push(
            oc::run_heterogeneous(&model_only, 20.0, &het, &[1.0], seed, &memo, &pool).unwrap(),
        );
    }
    let wide: Vec<_> = wide.into_iter().map(|mut r| r.remove(0)).collect();
    let narrow: Vec<_> = narrow.into_iter().map(|mut r| r.remove(0)).collect();
    let w = RowSummary::of(&wide);
    let n = RowSummary::of(&narrow);
    assert_eq!(w.fail, 0, "{wide:?}");
    assert_eq!(w.checks, 40);
    assert!(
        w.covered >= 32,
        "widened intervals cover 0 in {} of 40",
        w.covered
    );
    assert!(
        n.covered + 6 <= w.covered,
        "model-only {} vs widened {} of 40",
        n.covered,
        w.covered
    );
    // Six recordings 0.35 apart in log amplitude: the test sees it in most groups.
    let seen: usize = wide.iter().map(|r| r.significant_groups).sum();
    assert!(seen >= 6, "significant in {seen} of 10 groups");
    assert!(
        w.median_half_width_pct > 1.5 * n.median_half_width_pct,
        "{w:?} {n:?}"
    );
}
