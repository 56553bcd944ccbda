//! Operating characteristics of the verdict, measured on campaigns whose truth is known: each
//! campaign is made by the model itself ([`bogieval_fixture`], in memory), measured by
//! [`bogieval_measure::pipeline::measure`] and judged by [`crate::campaign::build_report`], exactly as
//! `bogieval validate` would judge the file `bogieval fixture` writes.
//!
//! A row is a campaign length and a truth: the track amplitude factor `scale` the fixture
//! applies (1 = the model is perfect; 1.35 = the real track is 35 % rougher than the model's,
//! so the model reads about 26 % low; 0.75 = the model reads 33 % high). The true long-run
//! deviation of every check is then `100 (1 / scale - 1)` %. The schedule is the default
//! fixture's shape stretched: half the time at 117 km/h, a 10 s ramp, half at 137 km/h (3 min
//! is exactly `fixture::DEFAULT_PROFILE`).
//!
//! `benches/verdict_oc.rs` prints the README's table from these rows; `tests/verdict_oc.rs`
//! runs a reduced version. [`layout`] judges campaigns of several recordings laid out like a
//! given one (the demo's, `benches/demo_oc.rs`).

pub mod layout;

use crate::campaign::{self, CampaignError, CampaignOptions, FileMeasurement, NoProgress};
use bogieval_compare::Outcome;
use bogieval_compare::predictive::TrackPool;
use bogieval_core::config::Config;
use bogieval_fixture::{self as fixture, FixtureOptions, SpeedProfile};
use bogieval_model::TrackMemo;
use thiserror::Error;

/// A campaign that could not be made or judged.
#[derive(Debug, Error)]
pub enum OcError {
    #[error("fixture: {0}")]
    Fixture(#[from] fixture::FixtureError),
    #[error("measuring the fixture: {0}")]
    Measure(String),
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A campaign's layout (its truth files) could not be read.
    #[error("layout: {0}")]
    Layout(String),
}

/// The schedule of a campaign of `minutes`: half at 117 km/h, a 10 s ramp, half at 137 km/h.
pub fn two_speed_profile(minutes: f64) -> SpeedProfile {
    let total = minutes * 60.0;
    let half = 0.5 * (total - 10.0);
    let text = format!(
        "0-{a}:117,{a}-{b}:117>137,{b}-{c}:137",
        a = fmt_s(half),
        b = fmt_s(half + 10.0),
        c = fmt_s(total)
    );
    SpeedProfile::parse(&text).expect("a valid two-speed schedule")
}

fn fmt_s(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// One judged campaign, reduced to what the table counts.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignResult {
    /// The fixture's route seed.
    pub seed: u64,
    /// The track amplitude factor.
    pub scale: f64,
    pub outcome: Outcome,
    /// The paper's rule on the same comparison (pass or fail).
    pub paper_outcome: Outcome,
    /// Per check: its outcome, and whether its 95 % interval covers the true deviation.
    pub checks: Vec<(Outcome, bool)>,
    /// Half-widths of the checks' 95 % intervals, percentage points.
    pub half_widths_pct: Vec<f64>,
    /// Groups whose test of the model's track assumption is significant (p < 0.05).
    pub significant_groups: usize,
}

/// How a campaign's track varies beyond the model's own variation: between its recordings
/// and between the 2000 m sections of each. The default is the model's world (one recording,
/// no extra variation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heterogeneity {
    /// The campaign is this many recordings, each the two-speed schedule of `minutes /
    /// recordings` (1: one recording of the whole length).
    pub recordings: usize,
    /// s: recording i's track amplitude is multiplied by `exp(s z_i - s^2 / 2)`, z_i standard
    /// normal from the stream `seeds::rng(seed, "oc-recording-factor", i)` (mean factor 1).
    pub between_recordings: f64,
    /// `--quality-spread` of every recording: each 2000 m section's own factor.
    pub within_recordings: f64,
}

impl Default for Heterogeneity {
    fn default() -> Self {
        Heterogeneity {
            recordings: 1,
            between_recordings: 0.0,
            within_recordings: 0.0,
        }
    }
}

impl Heterogeneity {
    /// The amplitude factor of recording `i` of the campaign with seed `seed`.
    pub fn recording_factor(&self, seed: u64, i: usize) -> f64 {
        let s = self.between_recordings;
        if s == 0.0 {
            return 1.0;
        }
        let mut rng = fixture::seeds::rng(seed, "oc-recording-factor", i as u64);
        let z = fixture::effects::standard_normal(&mut rng);
        (s * z - 0.5 * s * s).exp()
    }

    /// The fixture seed of recording `i` (the campaign's own seed for a one-recording
    /// campaign, so those rows are the model-world rows).
    pub fn recording_seed(&self, seed: u64, i: usize) -> u64 {
        if self.recordings <= 1 {
            seed
        } else {
            fixture::seeds::derive(seed, "oc-recording", i as u64)
        }
    }

    /// In words, for tables ("6 recordings, s = 0.2 between them").
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if self.recordings > 1 {
            parts.push(format!("{} recordings", self.recordings));
        }
        if self.between_recordings > 0.0 {
            parts.push(format!(
                "s = {} between recordings",
                self.between_recordings
            ));
        }
        if self.within_recordings > 0.0 {
            parts.push(format!("--quality-spread {}", self.within_recordings));
        }
        if parts.is_empty() {
            "model track".to_string()
        } else {
            parts.join(", ")
        }
    }
}

/// Make one campaign of `minutes` with route seed `seed` and judge it at every track
/// amplitude factor of `scales`. `memo` and `pool` are shared across campaigns run with one
/// config (the model's tracks do not depend on the campaign).
///
/// The fixture is made once, at factor 1; the campaign at factor s is that recording with
/// every sample multiplied by s. The model is linear, so this is the recording `bogieval
/// fixture --quality-scale s` makes from the same seed, up to the logger's 1e-3 m/s^2
/// quantisation (applied before the factor here, after it there; `tests/verdict_oc.rs` checks
/// the two agree), and the rows of one length share their tracks.
pub fn run_campaigns(
    cfg: &Config,
    minutes: f64,
    scales: &[f64],
    seed: u64,
    memo: &TrackMemo,
    pool: &TrackPool,
) -> Result<Vec<CampaignResult>, OcError> {
    run_heterogeneous(
        cfg,
        minutes,
        &Heterogeneity::default(),
        scales,
        seed,
        memo,
        pool,
    )
}

/// [`run_campaigns`] on track that varies beyond the model's: the campaign is
/// `het.recordings` recordings (fixture seeds [`Heterogeneity::recording_seed`]), recording i
/// made at `--quality-scale` [`Heterogeneity::recording_factor`] and `--quality-spread`
/// `het.within_recordings`. The mean of every factor is 1, so the true long-run deviation is
/// still `100 (1 / scale - 1)`.
pub fn run_heterogeneous(
    cfg: &Config,
    minutes: f64,
    het: &Heterogeneity,
    scales: &[f64],
    seed: u64,
    memo: &TrackMemo,
    pool: &TrackPool,
) -> Result<Vec<CampaignResult>, OcError> {
    let n = het.recordings.max(1);
    let mut base = Vec::with_capacity(n);
    for i in 0..n {
        let opts = FixtureOptions {
            profile: two_speed_profile(minutes / n as f64),
            quality: cfg.comparison.reference_quality,
            quality_scale: het.recording_factor(seed, i),
            quality_spread: het.within_recordings,
            seed: het.recording_seed(seed, i),
            ..FixtureOptions::default()
        };
        let g = fixture::generate::generate(cfg, &opts, "oc.mcap")?;
        base.push(g.recording);
    }
    scales
        .iter()
        .map(|&scale| {
            let recs = base
                .iter()
                .map(|r| {
                    let mut rec = r.clone();
                    if scale != 1.0 {
                        for c in bogieval_core::CHANNELS {
                            rec.accel
                                .get_mut(c)
                                .iter_mut()
                                .for_each(|v| *v = (f64::from(*v) * scale) as f32);
                        }
                    }
                    rec
                })
                .collect();
            judge(cfg, recs, minutes, scale, seed, memo, pool)
        })
        .collect()
}

/// Measure and judge the recordings of one campaign made at track amplitude factor `scale`.
fn judge(
    cfg: &Config,
    recs: Vec<bogieval_core::Recording>,
    minutes: f64,
    scale: f64,
    seed: u64,
    memo: &TrackMemo,
    pool: &TrackPool,
) -> Result<CampaignResult, OcError> {
    let files = recs
        .into_iter()
        .enumerate()
        .map(|(i, rec)| {
            let name = format!("oc-{minutes}min-x{scale}-seed{seed}-{i}.mcap");
            measured(cfg, rec, name)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let report = judged(cfg, &files, memo, pool)?;
    Ok(result_of(cfg, &report, scale, seed))
}

/// A recording held in memory, measured as `validate` measures its file (named `name`); the
/// samples are dropped once measured.
fn measured(
    cfg: &Config,
    mut rec: bogieval_core::Recording,
    name: String,
) -> Result<FileMeasurement, OcError> {
    rec.source = name.clone();
    let measurement = bogieval_measure::pipeline::measure(&rec, cfg)
        .map_err(|e| OcError::Measure(e.to_string()))?;
    Ok(FileMeasurement {
        path: name,
        format: "mcap".into(),
        damage: None,
        measurement,
    })
}

/// Measured files judged as `validate` judges the folder that holds them.
fn judged(
    cfg: &Config,
    files: &[FileMeasurement],
    memo: &TrackMemo,
    pool: &TrackPool,
) -> Result<bogieval_report::ValidationReport, OcError> {
    Ok(campaign::build_report(
        cfg,
        &CampaignOptions::default(),
        files,
        &[],
        &NoProgress,
        memo,
        pool,
    )?)
}

/// What the table counts of one judged campaign, whose true track amplitude factor is `scale`.
fn result_of(
    cfg: &Config,
    report: &bogieval_report::ValidationReport,
    scale: f64,
    seed: u64,
) -> CampaignResult {
    let truth = 100.0 * (1.0 / scale - 1.0);
    let v = &report.comparison.verdict;
    let checks = v
        .checks
        .iter()
        .map(|c| {
            let covered = c
                .deviation_ci95_pct
                .is_some_and(|[lo, hi]| lo <= truth && truth <= hi);
            (c.outcome, covered)
        })
        .collect();
    let half_widths_pct = v
        .checks
        .iter()
        .filter_map(|c| c.deviation_ci95_pct.map(|[lo, hi]| 0.5 * (hi - lo)))
        .collect();
    let paper = bogieval_compare::paper_verdict(&report.comparison.groups, &cfg.comparison);
    let significant_groups = report
        .comparison
        .groups
        .iter()
        .filter(|g| g.heterogeneity.as_ref().is_some_and(|h| h.significant))
        .count();
    CampaignResult {
        seed,
        scale,
        outcome: v.outcome,
        paper_outcome: paper.outcome,
        checks,
        half_widths_pct,
        significant_groups,
    }
}

/// The counts of one row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RowSummary {
    pub campaigns: usize,
    pub pass: usize,
    pub fail: usize,
    pub inconclusive: usize,
    /// Campaigns the paper's rule fails.
    pub paper_fail: usize,
    pub checks: usize,
    /// Checks whose 95 % interval covers the true deviation.
    pub covered: usize,
    pub check_pass: usize,
    pub check_fail: usize,
    /// Median half-width of the checks' 95 % intervals, percentage points.
    pub median_half_width_pct: f64,
}

impl RowSummary {
    /// Count a row's campaigns.
    pub fn of(results: &[CampaignResult]) -> RowSummary {
        let mut s = RowSummary {
            campaigns: results.len(),
            ..RowSummary::default()
        };
        let mut widths = Vec::new();
        for r in results {
            match r.outcome {
                Outcome::Pass => s.pass += 1,
                Outcome::Fail => s.fail += 1,
                Outcome::Inconclusive => s.inconclusive += 1,
            }
            s.paper_fail += usize::from(r.paper_outcome == Outcome::Fail);
            for &(o, cov) in &r.checks {
                s.checks += 1;
                s.covered += usize::from(cov);
                s.check_pass += usize::from(o == Outcome::Pass);
                s.check_fail += usize::from(o == Outcome::Fail);
            }
            widths.extend_from_slice(&r.half_widths_pct);
        }
        widths.sort_by(f64::total_cmp);
        s.median_half_width_pct = bogieval_compare::interval::quantile_sorted(&widths, 0.5);
        s
    }

    /// A share in %.
    pub fn pct(part: usize, whole: usize) -> f64 {
        if whole == 0 {
            f64::NAN
        } else {
            100.0 * part as f64 / whole as f64
        }
    }
}
