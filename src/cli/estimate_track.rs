//! `bogieval estimate-track`: the vertical track level under a recording, from its axle-boxes.

use anyhow::{Context, bail};
use bogieval::deterministic::direction::estimate_track_directed;
use bogieval::deterministic::estimate::EstimatedTrack;
use bogieval::fixture::output::{check_target, write_atomic};
use bogieval::ingest::geometry::{ESTIMATED_FROM_KEY, write_geometry};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Estimate the vertical track level (3-120 m) under a recording from its two axle-box
/// accelerations.
///
/// The wheel follows the rail: in the band an axle-box acceleration is the second time
/// derivative of the level under its wheel, filtered by the model's wheel-to-track transfer.
/// That transfer is inverted (both axles together: axle 2 runs over the same rail a wheelbase
/// later), the result integrated twice and put on the chainage (the integrated GPS speed plus
/// --chainage-start). Written as `chainage_m,level_mm` every deterministic.estimate_dx_m
/// (0.25 m): flat over 3-120 m, regularised outside (high-pass at 240 m, low-pass at 1.5 m);
/// stretches without usable data (no speed, below segmentation.min_speed_kmh, bad samples, and
/// deterministic.estimate_edge_m at their ends) are gaps. Prints per 200 m section the standard
/// deviation of the D1 band (3-25 m) against the UIC 518 QN1/QN2 limits of the config.
///
/// `validate RECORDING --track-geometry FILE.csv` then validates the suspension (the frame
/// channels) on the campaign's own track.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording (MCAP, TDMS, MDF4 or CSV; `bogieval inspect` shows what it holds).
    #[arg(value_name = "RECORDING")]
    recording: PathBuf,
    /// Where to write the profile (CSV `chainage_m,level_mm`).
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
    /// Chainage of axle 1 at the recording's first sample, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    chainage_start: f64,
    /// Whether the chainage grows (`increasing`) or falls (`decreasing`: a train running
    /// towards lower kilometres) with the distance run from --chainage-start; the profile is
    /// written in increasing chainage either way.
    #[arg(long, value_name = "DIR", default_value = "increasing")]
    chainage_direction: String,
    #[command(flatten)]
    read: super::rate::ReadArgs,
    /// Also draw the profile, its PSD against ORE B176 at QN1 and QN2, and the section
    /// standard deviations against the UIC limits to this SVG.
    #[arg(long, value_name = "F.svg")]
    plot: Option<PathBuf>,
    /// Replace the output files if they exist.
    #[arg(long)]
    force: bool,
}

fn print(est: &EstimatedTrack, out: &Path) {
    println!(
        "wrote {} ({} points every {} m over {} stretch(es))",
        out.display(),
        est.chainage_m.len(),
        est.chainage_m
            .get(1)
            .zip(est.chainage_m.first())
            .map_or(0.0, |(b, a)| b - a),
        est.stretches
            .iter()
            .filter(|s| s.chainage_to_m > s.chainage_from_m)
            .count()
    );
    for s in &est.stretches {
        if s.chainage_to_m > s.chainage_from_m {
            println!(
                "  {:7.1}-{:7.1} s at {:.0}-{:.0} km/h: chainage {:.1}-{:.1} m",
                s.t_start_s,
                s.t_end_s,
                s.speed_min_kmh,
                s.speed_max_kmh,
                s.chainage_from_m,
                s.chainage_to_m
            );
        } else {
            println!(
                "  {:7.1}-{:7.1} s: too short for an estimate",
                s.t_start_s, s.t_end_s
            );
        }
    }
    println!(
        "{:>10} {:>10} {:>8} {:>12} {:>8} {:>8}  level",
        "from (m)", "to (m)", "km/h", "sd D1 (mm)", "QN1", "QN2"
    );
    for s in &est.sections {
        println!(
            "{:>10.0} {:>10.0} {:>8.1} {:>12.2} {:>8.2} {:>8.2}  {}",
            s.from_m, s.to_m, s.speed_kmh, s.sd_d1_mm, s.sigma_qn1_mm, s.sigma_qn2_mm, s.placement
        );
    }
    if let Some(p) = &est.psd {
        println!(
            "PSD: {} Welch segments of {} m; references ORE B176 at the UIC sigma of {} ({:.0} km/h class)",
            p.segments,
            p.segment_m,
            p.reference
                .iter()
                .map(|r| format!("{} {} mm", r.quality, r.sigma_mm))
                .collect::<Vec<_>>()
                .join(", "),
            p.reference_speed_kmh
        );
    }
    for w in &est.warnings {
        eprintln!("warning: {w}");
    }
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    args.read.rate.apply(&mut cfg)?;
    if !args.chainage_start.is_finite() {
        bail!(
            "--chainage-start {}: expected a chainage in m",
            args.chainage_start
        );
    }
    check_target(&args.out, args.force)?;
    if let Some(p) = &args.plot {
        check_target(p, args.force)?;
    }
    let read = args.read.options();
    let rec = bogieval::ingest::read_recording(&args.recording, &cfg, &read)?;
    let direction = bogieval::deterministic::ChainageDirection::parse(&args.chainage_direction)
        .map_err(|e| anyhow::anyhow!("--chainage-direction: {e}"))?;
    let est = estimate_track_directed(&cfg, &rec, args.chainage_start, direction)
        .with_context(|| format!("estimating the track under `{}`", args.recording.display()))?;
    let provenance = vec![
        (ESTIMATED_FROM_KEY.to_string(), rec.source.clone()),
        (
            "generator".to_string(),
            concat!("bogieval ", env!("CARGO_PKG_VERSION"), " estimate-track").to_string(),
        ),
        (
            "chainage_start_m".to_string(),
            args.chainage_start.to_string(),
        ),
        (
            "chainage_direction".to_string(),
            direction.name().to_string(),
        ),
        (
            "band_m".to_string(),
            format!(
                "{}-{} (flat; zero-phase 4th-order Butterworth roll-off at {} m and {} m)",
                cfg.filter.wavelength_min_m,
                cfg.filter.wavelength_max_m,
                0.5 * cfg.filter.wavelength_min_m,
                2.0 * cfg.filter.wavelength_max_m
            ),
        ),
    ];
    let comments = vec![
        "the vertical level (mean of the two rails) estimated from the axle-box accelerations \
         by inverting the bogie-track model; chainage of axle 1 = --chainage-start + integrated \
         GPS speed; a jump in chainage is a stretch without an estimate"
            .to_string(),
    ];
    let mut buf = Vec::new();
    write_geometry(
        &mut buf,
        &est.chainage_m,
        &est.level_m,
        &provenance,
        &comments,
    )?;
    write_atomic(&args.out, &buf, args.force)?;
    if let Some(p) = &args.plot {
        let svg = bogieval::report::estimate_figure(&est)?;
        write_atomic(p, svg.as_bytes(), args.force)?;
    }
    print(&est, &args.out);
    Ok(ExitCode::SUCCESS)
}
