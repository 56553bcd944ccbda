//! Campaigns of several recordings laid out like a given campaign: the same schedules, track
//! level and measurement effects, other route seeds. This answers "would a campaign shaped
//! like this one decide, or was its verdict the luck of its seeds?", the check the demo
//! campaign (`recordings/demo`) is held to by `benches/demo_oc.rs`.
//!
//! The layout is read from the truth files `bogieval fixture` writes beside each recording
//! (schedule, quality, amplitude factor, seed, effects), so it is the committed campaign's own
//! and not a copy of its commands. Campaign `i` gives recording `k` the route seed
//! `seed_k + offset + i`, where `seed_k` is the recording's own seed: recordings keep their
//! distinct seeds, and no campaign reuses the committed one's when `offset > 0`.

use super::{CampaignResult, OcError, result_of};
use bogieval_compare::predictive::TrackPool;
use bogieval_core::config::Config;
use bogieval_fixture::{self as fixture, Effects, FixtureOptions, SpeedProfile, Truth};
use bogieval_model::TrackMemo;
use std::path::Path;

/// Everything that makes one recording of a layout but its seed.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutRecording {
    /// The recording's file name (for the campaign's report).
    pub name: String,
    /// Its fixture options, with the committed recording's seed.
    pub options: FixtureOptions,
    /// The rate its accelerations were written at, Hz (the truth's
    /// `simulation.output_rate_hz`): the campaigns are made at the same rate.
    pub output_rate_hz: f64,
}

/// The layout of the campaign whose truth files are `truth_paths`
/// (`FILE.truth.json` beside each recording).
pub fn layout_from_truths(truth_paths: &[&Path]) -> Result<Vec<LayoutRecording>, OcError> {
    truth_paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .map_err(|e| OcError::Layout(format!("{}: {e}", p.display())))?;
            let t: Truth = serde_json::from_str(&text)
                .map_err(|e| OcError::Layout(format!("{}: not a truth file: {e}", p.display())))?;
            let profile = SpeedProfile::parse(&t.profile)
                .map_err(|e| OcError::Layout(format!("{}: profile: {e}", p.display())))?;
            let e = &t.effects;
            let options = FixtureOptions {
                profile,
                quality: t.quality,
                quality_scale: t.quality_scale,
                seed: t.seed,
                effects: Effects {
                    noise_mps2: e.noise_mps2,
                    out_of_band: e.out_of_band,
                    resolution_mps2: e.resolution_mps2,
                    gps_rate_hz: e.gps_rate_hz,
                    gps_noise_kmh: e.gps_noise_kmh,
                    dropouts: !e.gps_dropouts.is_empty(),
                    block_gap: e.block_gap.is_some(),
                },
                join_m: t.join.length_m,
                grid_dx_m: t.join.grid_dx_m,
                truncate: e.truncate_fraction,
                ..FixtureOptions::default()
            };
            Ok(LayoutRecording {
                name: t.recording,
                options,
                output_rate_hz: t.simulation.output_rate_hz,
            })
        })
        .collect()
}

/// One judged campaign of a layout.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutResult {
    /// The counts, as [`super::run_campaigns`] gives them (its `seed` is the first
    /// recording's).
    pub result: CampaignResult,
    /// The smallest distance, percentage points, between a check's campaign-wide 95 %
    /// interval and the +- limit a pass must rule out (negative when an interval reaches past
    /// it); NaN without intervals.
    pub margin_pp: f64,
    /// The check with that smallest margin, e.g. `117 km/h axle1`.
    pub tightest: String,
    /// Sequences the campaign measured, all files together.
    pub sequences: usize,
}

/// Make the campaign of `layout` with every seed moved by `shift` and judge it as
/// `bogieval validate` judges the folder of its files (a perfect model: the true deviation is
/// 0).
pub fn run_layout(
    cfg: &Config,
    layout: &[LayoutRecording],
    shift: u64,
    memo: &TrackMemo,
    pool: &TrackPool,
) -> Result<LayoutResult, OcError> {
    let mut files = Vec::with_capacity(layout.len());
    for r in layout {
        let opts = FixtureOptions {
            seed: r.options.seed + shift,
            ..r.options.clone()
        };
        let mut at_rate = cfg.clone();
        at_rate.simulation.output_rate_hz = r.output_rate_hz;
        let g = fixture::generate::generate(&at_rate, &opts, &r.name)?;
        drop(g.truth_recording);
        files.push(super::measured(cfg, g.recording, r.name.clone())?);
    }
    let sequences = files.iter().map(|f| f.measurement.sequences.len()).sum();
    let report = super::judged(cfg, &files, memo, pool)?;
    let first_seed = layout.first().map_or(0, |r| r.options.seed + shift);
    let mut margin_pp = f64::NAN;
    let mut tightest = String::new();
    for c in &report.comparison.verdict.checks {
        if let (Some([lo, hi]), Some(k)) = (c.deviation_campaign_ci95_pct, c.rule_out_pct) {
            let m = k - lo.abs().max(hi.abs());
            if margin_pp.is_nan() || m < margin_pp {
                margin_pp = m;
                tightest = format!("{:.0} km/h {}", c.speed_kmh, c.channel);
            }
        }
    }
    Ok(LayoutResult {
        result: result_of(cfg, &report, 1.0, first_seed),
        margin_pp,
        tightest,
        sequences,
    })
}
