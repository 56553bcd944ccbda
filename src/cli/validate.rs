//! `bogieval validate`: the main job. Recordings in; a report folder and a verdict out.

use super::progress::Bar;
use super::simulate::{MethodArg, ScalingArg};
use bogieval::campaign::{self, CampaignOptions, Status};
use bogieval::config::{TrackSpread, VerdictRule, parse_quality_list};
use bogieval::report;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Compare a measurement campaign with the simulated bogie and give a verdict.
///
/// Every recording (MCAP, TDMS, MDF4, CSV; a folder stands for the recordings in it) is cut into 20 s
/// constant-speed sequences, each band-passed to the track wavelengths 3-120 m at its own speed
/// and reduced to an RMS per channel. Sequences of all files are pooled into groups of about
/// equal speed (within `segmentation.group_width_kmh`). Every group's mean speed is simulated
/// for every quality level (UIC 518 QN1, QN2; R track realisations each) and measured through
/// the same filter. Each deviation = 100 (sim - measured mean) / measured mean gets a 95 %
/// interval from a predictive check: the campaign replayed on model track, every sequence at
/// its place along its recording (neighbouring sequences share track, so they are not
/// independent).
///
/// The verdict (`comparison.rule = "interval"`, the default) takes the reference level: a check
/// fails when its campaign-wide 95 % interval lies beyond the channel's limit (axle 10 %, frame
/// 20 % by default), passes when |deviation| is within the limit and its 95 % interval within
/// 1.5 x the limit, and is inconclusive otherwise, with about how many more sequences at that
/// speed would decide. `--rule paper` applies the paper's rule instead (|deviation| within the
/// limit and the simulation inside the measured min..max; pass or fail).
///
/// With --simulated-runs DIR another model's runs take the built-in model's place as the
/// simulated side (see that option); --compare-builtin shows both models side by side.
///
/// With --track-geometry (one recording) the model also runs over that measured or estimated
/// track along the recording's chainage and is compared signal against signal (correlation and
/// RMS deviation per sequence and channel, thresholds in [comparison.deterministic]); the exit
/// code then follows that comparison, and a refused alignment is exit 2.
///
/// Writes report.md, report.html, report.json, sequences.csv, junit.xml and plots/*.svg to the
/// output folder (replaced as a whole, never half-written).
///
/// Exit codes: 0 pass; 1 validation failed; 2 bad input or usage (a file could not be read,
/// no sequence was found, a bad config); 3 inconclusive (the campaign cannot decide; map it
/// with `--inconclusive pass|fail`). With exit 2 the report is still written for the files
/// that could be used.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Recordings (MCAP, TDMS, MDF4 or CSV files; `bogieval inspect FILE` shows what one holds), or folders holding them.
    #[arg(required = true, value_name = "RECORDING")]
    recordings: Vec<PathBuf>,
    #[command(flatten)]
    read: super::rate::ReadArgs,
    /// Report folder [default: reports/<name of the first recording or folder>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Quality levels to simulate, comma-separated [default: comparison.qualities, QN1,QN2].
    #[arg(long, value_name = "LEVELS")]
    quality: Option<String>,
    /// The level the verdict is taken against [default: comparison.reference_quality, QN2].
    #[arg(long, value_name = "LEVEL")]
    reference: Option<String>,
    /// Track realisations per group and level [default: simulation.realizations, 100].
    #[arg(long, value_name = "N")]
    realizations: Option<usize>,
    /// Seed of the first realisation; realisation r uses seed + r [default: simulation.seed, 0].
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Solver [default: simulation.method, freq].
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Track amplitude scaling: peak (eq. 5) or sigma (eq. 3) [default: track.scaling, peak].
    #[arg(long, value_enum)]
    scaling: Option<ScalingArg>,
    /// Also write the JUnit XML to this file (for CI dashboards).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// One |deviation| limit for every channel, % (overrides the axle and frame thresholds).
    #[arg(long, value_name = "PCT")]
    fail_above: Option<f64>,
    #[command(flatten)]
    geometry: super::deterministic::GeometryArgs,
    #[command(flatten)]
    runs: super::external_runs::RunsArgs,
    /// Verdict rule: interval (pass / fail / inconclusive from 95 % intervals) or paper (the
    /// paper's range + threshold rule) [default: comparison.rule, interval].
    #[arg(long, value_enum)]
    rule: Option<RuleArg>,
    /// Whose track spread the intervals assume: campaign (widened where the campaign's
    /// recordings and 2000 m sections differ more than model track's would) or model (the
    /// model's spread only; assumes real track varies like model track) [default:
    /// comparison.track_spread, campaign].
    #[arg(long, value_enum, value_name = "WHOSE")]
    track_spread: Option<TrackSpreadArg>,
    /// Report an inconclusive campaign as a pass (exit 0) or a failure (exit 1) instead of
    /// exit 3, for a CI that knows two states; the report still says inconclusive.
    #[arg(long, value_enum, value_name = "AS")]
    inconclusive: Option<InconclusiveArg>,
}

/// `--rule`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum RuleArg {
    Interval,
    Paper,
}

/// `--track-spread`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum TrackSpreadArg {
    Campaign,
    Model,
}

/// `--inconclusive`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum InconclusiveArg {
    Pass,
    Fail,
}

fn default_out(first: &Path) -> PathBuf {
    let stem = first
        .file_stem()
        .or_else(|| first.file_name())
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty() && s != "." && s != "..")
        .unwrap_or_else(|| "campaign".to_string());
    PathBuf::from("reports").join(stem)
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    if let Some(q) = &args.quality {
        cfg.comparison.qualities = parse_quality_list(q)?;
    }
    if let Some(r) = &args.reference {
        cfg.comparison.reference_quality = r.parse()?;
        if !cfg
            .comparison
            .qualities
            .contains(&cfg.comparison.reference_quality)
        {
            cfg.comparison
                .qualities
                .push(cfg.comparison.reference_quality);
            cfg.comparison.qualities.sort();
        }
    }
    if let Some(n) = args.realizations {
        cfg.simulation.realizations = n;
    }
    if let Some(s) = args.seed {
        cfg.simulation.seed = s;
    }
    if let Some(m) = args.method {
        cfg.simulation.method = m.into();
    }
    if let Some(s) = args.scaling {
        cfg.track.scaling = s.into();
    }
    if let Some(p) = args.fail_above {
        cfg.comparison.axle_threshold_pct = p;
        cfg.comparison.frame_threshold_pct = p;
    }
    if let Some(r) = args.rule {
        cfg.comparison.rule = match r {
            RuleArg::Interval => VerdictRule::Interval,
            RuleArg::Paper => VerdictRule::Paper,
        };
    }
    if let Some(t) = args.track_spread {
        cfg.comparison.track_spread = match t {
            TrackSpreadArg::Campaign => TrackSpread::Campaign,
            TrackSpreadArg::Model => TrackSpread::Model,
        };
    }
    if let Some(r) = args.read.rate.rate {
        cfg.channels.rate_hz = Some(r);
    }
    // Command-line values go through the same checks as the file's.
    cfg.validate()?;

    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.recordings[0]));
    let opts = CampaignOptions {
        inputs: args.recordings.clone(),
        read: args.read.options(),
        command_line: std::env::args().collect(),
        timestamp_utc: campaign::timestamp_utc(),
    };
    let track = args.geometry.prepare(&args.recordings, &cfg)?;
    let mut outcome = match args.runs.options() {
        Some(runs) => bogieval::external_runs::run(&cfg, &opts, &runs, &Bar::new())?,
        None => campaign::run(&cfg, &opts, &Bar::new())?,
    };
    if let Some(t) = &track {
        outcome.report.deterministic = Some(t.run(&cfg, &opts.read)?);
    }
    let written = report::write_reports(&out, &outcome.report, args.junit.as_deref())?;

    for f in &outcome.failures {
        eprintln!("error: {f}");
    }
    for f in &outcome.report.inputs {
        for w in &f.warnings {
            if w.contains(&f.path) {
                eprintln!("warning: {w}");
            } else {
                eprintln!("warning: {}: {w}", f.path);
            }
        }
    }
    for w in outcome.report.all_warnings() {
        eprintln!("warning: {w}");
    }
    let v = &outcome.report.comparison.verdict;
    println!(
        "{:<14} {:<7} {:>10} {:>10} {:>8} {:>17} {:>6}  result",
        "group", "channel", "measured", "simulated", "dev %", "95 % interval", "limit"
    );
    for c in &v.checks {
        let ci = c.deviation_ci95_pct.map_or_else(
            || "n/a".to_string(),
            |[lo, hi]| format!("{lo:+.1} to {hi:+.1}"),
        );
        println!(
            "{:<14} {:<7} {:>10.3} {:>10.3} {:>+8.1} {:>17} {:>6.0}  {}",
            c.group,
            c.channel.name(),
            c.measured_mean_mps2,
            c.simulated_mean_mps2,
            c.deviation_pct,
            ci,
            c.threshold_pct,
            c.outcome.word()
        );
    }
    for u in &v.unjudged {
        println!("{:<14} not judged: {}", u.group, u.reason);
    }
    let status = outcome.status();
    let verdict = match status {
        Status::BadInput => "INCOMPLETE (bad input)".to_string(),
        _ => v.outcome.word().to_string(),
    };
    println!(
        "verdict against {} ({} rule): {verdict}; report: {}",
        v.against(),
        v.rule.name(),
        written.dir.display()
    );
    for r in v.failed_reasons.iter().chain(&v.inconclusive_reasons) {
        println!("  - {r}");
    }
    if let Some(b) = &outcome.report.builtin_reference {
        println!(
            "built-in model against {} (reference; the external model's verdict sets the exit \
             code): {}",
            b.verdict.against(),
            b.verdict.outcome.word()
        );
    }
    // With a track geometry the deterministic verdict sets the exit code.
    let status = match &outcome.report.deterministic {
        Some(d) => {
            super::deterministic::print_summary(d);
            bogieval::deterministic::combined_status(status, Some(d))
        }
        None => status,
    };
    let code = match (status, args.inconclusive) {
        (Status::Inconclusive, Some(InconclusiveArg::Pass)) => {
            println!("  (inconclusive reported as a pass: --inconclusive pass)");
            0
        }
        (Status::Inconclusive, Some(InconclusiveArg::Fail)) => {
            println!("  (inconclusive reported as a failure: --inconclusive fail)");
            1
        }
        (s, _) => s.exit_code(),
    };
    Ok(ExitCode::from(code))
}
