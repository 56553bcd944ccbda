//! `bogieval validate`: the main job. Recordings in; a report folder and a verdict out.

use super::progress::Bar;
use super::simulate::{MethodArg, ScalingArg};
use bogieval::campaign::{self, CampaignOptions, Status};
use bogieval::config::parse_quality_list;
use bogieval::ingest::ReadOptions;
use bogieval::report;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Compare a measurement campaign with the simulated bogie and give a verdict.
///
/// Every recording (MCAP or CSV; a folder stands for the recordings in it) is cut into 20 s
/// constant-speed sequences, each band-passed to the track wavelengths 3-120 m at its own speed
/// and reduced to an RMS per channel. Sequences of all files are pooled into groups of about
/// equal speed (within `segmentation.group_width_kmh`). Every group's mean speed is simulated
/// for every quality level (UIC 518 QN1, QN2; R track realisations each) and measured through
/// the same filter. The verdict takes the reference level: a group passes when every channel's
/// |deviation| = |100 (sim - measured mean) / measured mean| is within its threshold (axle 10%,
/// frame 20% by default) and the simulation lies inside the measured min..max.
///
/// Writes report.md, report.html, report.json, sequences.csv, junit.xml and plots/*.svg to the
/// output folder (replaced as a whole, never half-written).
///
/// Exit codes: 0 pass; 1 validation failed; 2 bad input or usage (a file could not be read,
/// no sequence was found, a bad config). With exit 2 the report is still written for the
/// files that could be used.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Recordings (MCAP or CSV files), or folders holding them.
    #[arg(required = true, value_name = "RECORDING")]
    recordings: Vec<PathBuf>,
    /// A separate GPS log for the recordings: CSV `time_s, speed_kmh` or NMEA 0183.
    #[arg(long, value_name = "FILE")]
    gps: Option<PathBuf>,
    /// Refuse damaged or cut-short files instead of using the data before the damage.
    #[arg(long)]
    strict: bool,
    /// Sample rate, Hz, of a CSV file without a time column: its rows are 1/HZ s apart (sets
    /// `channels.rate_hz`; a `Sample rate` line before the file's header does the same, and a
    /// file with a time column takes its rate from the times).
    #[arg(long, value_name = "HZ")]
    rate: Option<f64>,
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
    if let Some(r) = args.rate {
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
        read: ReadOptions {
            strict: args.strict,
            gps: args.gps.clone(),
        },
        command_line: std::env::args().collect(),
        timestamp_utc: campaign::timestamp_utc(),
    };
    let outcome = campaign::run(&cfg, &opts, &Bar::new())?;
    let written = report::write_reports(&out, &outcome.report, args.junit.as_deref())?;

    for f in &outcome.failures {
        eprintln!("error: {}: {}", f.path, f.error);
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
        "{:<14} {:<7} {:>10} {:>10} {:>9} {:>7}  result",
        "group", "channel", "measured", "simulated", "dev %", "limit"
    );
    for c in &v.checks {
        println!(
            "{:<14} {:<7} {:>10.3} {:>10.3} {:>+9.1} {:>7.0}  {}",
            c.group,
            c.channel.name(),
            c.measured_mean_mps2,
            c.simulated_mean_mps2,
            c.deviation_pct,
            c.threshold_pct,
            if c.passed { "pass" } else { "FAIL" }
        );
    }
    for u in &v.unjudged {
        println!("{:<14} not judged: {}", u.group, u.reason);
    }
    let status = outcome.status();
    let verdict = match status {
        Status::Passed => "PASS".to_string(),
        Status::Failed => "FAIL".to_string(),
        Status::BadInput => "INCOMPLETE (bad input)".to_string(),
    };
    println!(
        "verdict against {}: {verdict}; report: {}",
        v.reference_quality,
        written.dir.display()
    );
    for r in &v.failed_reasons {
        println!("  - {r}");
    }
    Ok(match status {
        Status::Passed => ExitCode::SUCCESS,
        Status::Failed => ExitCode::from(1),
        Status::BadInput => ExitCode::from(2),
    })
}
