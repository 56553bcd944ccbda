//! `bogieval fixture`: write a synthetic recording with known truth.

use anyhow::Context;
use bogieval::config::Quality;
use bogieval::fixture::{self, Effects, FixtureOptions, SpeedProfile, make::WriteOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Make a synthetic campaign recording from the model, with a truth file beside it.
///
/// The track is synthesised section by section (2000 m each, own seed, own peak = eta_adm x
/// quality scale), the bogie model runs over it at the scheduled speed, measurement effects
/// are added, and the recording is written as MCAP or CSV (by the extension of --out) with
/// FILE.truth.json: the true in-band RMS of every 20 s window the segmenter will pick.
/// The same seed gives the same bytes.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output recording: FILE.mcap (default layout, zstd chunks, summary) or FILE.csv.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Speed schedule: segments START-END:SPEED or START-END:V0>V1 (s, km/h), contiguous from 0.
    #[arg(long, value_name = "SPEC", default_value = fixture::DEFAULT_PROFILE)]
    profile: String,
    /// Track quality level: QN1 or QN2.
    #[arg(long, default_value = "QN2")]
    quality: Quality,
    /// Factor on the track amplitude (1.5 = a track 50 % worse than the level).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    quality_scale: f64,
    /// Spread of the track quality between 2000 m sections: each section's amplitude is also
    /// multiplied by exp(S z - S^2/2), z standard normal from the section's seed (mean factor
    /// 1; 0.3 is a line whose sections differ like a real one's). The truth file gives each
    /// section's factor.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    quality_spread: f64,
    /// Route seed (section and effect seeds are derived from it).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// GPS fix rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 1.0)]
    gps_rate: f64,
    /// GPS speed noise, km/h RMS.
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    gps_noise_kmh: f64,
    /// Accelerometer white noise, m/s^2 RMS per sample (0 = clean).
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    noise: f64,
    /// Add content the band-pass must remove: drift below V/120 m and 0.2 m rail corrugation
    /// (about 160-190 Hz at 117-137 km/h).
    #[arg(long)]
    out_of_band: bool,
    /// Logger resolution (quantisation step), m/s^2; 0 keeps full f32 precision.
    #[arg(long, value_name = "X", default_value_t = 1e-3)]
    resolution: f64,
    /// Three GPS dropouts of 2 x segmentation.max_gps_gap_s each.
    #[arg(long)]
    dropouts: bool,
    /// A 2 s hole in the acceleration blocks.
    #[arg(long)]
    gap: bool,
    /// Keep only this fraction of the file's bytes (a logger that lost power), e.g. 0.6.
    #[arg(long, value_name = "FRACTION")]
    truncate: Option<f64>,
    /// CSV delimiter: `,`, `;` or `tab`.
    #[arg(long, value_name = "CHAR", default_value = ",")]
    delimiter: String,
    /// CSV with decimal commas (needs `--delimiter ';'` or tab).
    #[arg(long)]
    decimal_comma: bool,
    /// Also write the exact track under the fixture to this geometry CSV
    /// (`chainage_m,level_mm`; chainage of axle 1 from its position at the first sample), for
    /// `validate --track-geometry`.
    #[arg(long, value_name = "FILE.csv")]
    track_out: Option<PathBuf>,
    /// Spacing of the --track-out points, m (the route itself is on a 1 cm grid).
    #[arg(long, value_name = "M", default_value_t = 0.25)]
    track_dx: f64,
    /// Replace FILE, FILE.truth.json (and the --track-out file) if they exist.
    #[arg(long)]
    force: bool,
}

fn delimiter(s: &str) -> anyhow::Result<u8> {
    match s {
        "," => Ok(b','),
        ";" => Ok(b';'),
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        _ => anyhow::bail!("--delimiter `{s}`: expected `,`, `;` or `tab`"),
    }
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let cfg = super::load_config(config)?;
    let profile = SpeedProfile::parse(&args.profile).context("--profile")?;
    let opts = FixtureOptions {
        profile,
        quality: args.quality,
        quality_scale: args.quality_scale,
        quality_spread: args.quality_spread,
        seed: args.seed,
        effects: Effects {
            noise_mps2: args.noise,
            out_of_band: args.out_of_band,
            resolution_mps2: args.resolution,
            gps_rate_hz: args.gps_rate,
            gps_noise_kmh: args.gps_noise_kmh,
            dropouts: args.dropouts,
            block_gap: args.gap,
        },
        truncate: args.truncate,
        ..FixtureOptions::default()
    };
    let wopts = WriteOptions {
        delimiter: delimiter(&args.delimiter)?,
        decimal_comma: args.decimal_comma,
        force: args.force,
        track_out: args.track_out.clone().map(|path| fixture::make::TrackOut {
            path,
            dx_m: args.track_dx,
        }),
    };
    let w = fixture::make::write_fixture(&cfg, &opts, &args.out, &wopts)?;
    let t = &w.truth;
    println!(
        "wrote {} ({} bytes{}), {:.1} s, {:.0} m over {} track section(s), {} {} x {}",
        w.path.display(),
        w.written_bytes,
        match opts.truncate {
            Some(f) => format!(", cut to {f} of {} bytes", w.full_bytes),
            None => String::new(),
        },
        t.duration_s,
        t.distance_m,
        t.sections.len(),
        t.quality,
        t.scaling,
        t.quality_scale
    );
    println!("truth: {}", w.truth_path.display());
    if let Some(p) = &w.track_path {
        println!("track: {} (every {} m)", p.display(), args.track_dx);
    }
    for s in &t.stretches {
        match &s.mean_rms_mps2 {
            Some(m) => println!(
                "  {:6.1}-{:6.1} s at {:5.1} km/h: {} window(s), mean RMS axle1 {:.3} axle2 {:.3} frame1 {:.3} frame2 {:.3} m/s^2",
                s.t_start_s,
                s.t_end_s,
                s.speed_kmh,
                s.windows.len(),
                m.axle1,
                m.axle2,
                m.frame1,
                m.frame2
            ),
            None => println!(
                "  {:6.1}-{:6.1} s at {:5.1} km/h: no window",
                s.t_start_s, s.t_end_s, s.speed_kmh
            ),
        }
    }
    Ok(ExitCode::SUCCESS)
}
