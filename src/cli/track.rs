//! `bogieval track`: synthesise one track irregularity profile (the paper's Fig. 5).

use super::simulate::ScalingArg;
use anyhow::{Context, bail};
use bogieval::config::Quality;
use bogieval::model::Track;
use bogieval::model::simulate::spec_for;
use bogieval::plot::{Chart, HLine, Series, Style, render_svg};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format of `track`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// `x_m,eta_mm` rows.
    Csv,
    /// One JSON object with the targets, the achieved values and the arrays.
    Json,
}

/// Synthesise the vertical track irregularity eta(x) of one realisation: eq. 1 with the
/// ORE B176 spectrum (eq. 2), A from the UIC sigma (eqs. 3-4), K_eta from the UIC peak (eq. 5)
/// and the fade-in (eq. 6). Prints the achieved peak and 3-25 m sigma next to the UIC
/// targets (on stderr when the profile goes to stdout). The paper drew 2000 m for QN1 and QN2.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Track quality level, QN1 or QN2.
    #[arg(long, default_value = "QN2")]
    quality: Quality,
    /// Speed whose UIC class applies under `track.speed_class = "run"`, km/h (under the
    /// default rule the vehicle's top-speed class applies whatever this is).
    #[arg(long, default_value_t = 117.0)]
    speed: f64,
    /// Synthesised length L, m; eq. 5 takes the peak over [0, L] [default: track.length_m, 2000].
    #[arg(long)]
    length: Option<f64>,
    /// Seed of the phases [default: simulation.seed, 0].
    #[arg(long)]
    seed: Option<u64>,
    /// Sample spacing of the profile, m.
    #[arg(long, default_value_t = 0.05)]
    dx: f64,
    /// Amplitude scaling [default: track.scaling, peak].
    #[arg(long, value_enum)]
    scaling: Option<ScalingArg>,
    /// Output format of the profile.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Write the profile to this file instead of stdout.
    #[arg(long, value_name = "F")]
    out: Option<PathBuf>,
    /// Also draw the profile to this SVG.
    #[arg(long, value_name = "F.svg")]
    plot: Option<PathBuf>,
}

#[derive(Serialize)]
struct TrackJson<'a> {
    quality: Quality,
    seed: u64,
    length_m: f64,
    dx_m: f64,
    scaling: &'a str,
    speed_class: &'a str,
    sigma_uic_mm: f64,
    eta_adm_mm: f64,
    achieved_peak_mm: f64,
    achieved_sigma_mm: f64,
    k_eta: f64,
    x_m: Vec<f64>,
    eta_mm: Vec<f64>,
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    if let Some(l) = args.length {
        if !(l.is_finite() && l > 0.0) {
            bail!("--length {l}: expected a length > 0 m");
        }
        cfg.track.length_m = l;
    }
    if !(args.dx.is_finite() && args.dx > 0.0) {
        bail!("--dx {}: expected a spacing > 0 m", args.dx);
    }
    let n_samples = cfg.track.length_m / args.dx;
    if n_samples > 5e7 {
        bail!(
            "--dx {} over {} m gives {n_samples:.0} samples; expected at most 5e7",
            args.dx,
            cfg.track.length_m
        );
    }
    let scaling = args.scaling.map_or(cfg.track.scaling, Into::into);
    let spec = spec_for(&cfg, args.speed, args.quality, scaling)?;
    let seed = args.seed.unwrap_or(cfg.simulation.seed);
    let track = Track::synthesize(&spec, seed);
    let (lo, hi) = spec.sigma_band_m;
    let eta_mm: Vec<f64> = track
        .sample_grid(args.dx, spec.length_m)
        .iter()
        .map(|e| e * 1e3)
        .collect();
    let x_m: Vec<f64> = (0..eta_mm.len()).map(|i| i as f64 * args.dx).collect();
    let summary = format!(
        "{} seed {seed}, {} m, scaling {}, UIC class {}: peak {:.3} mm (target eta_adm {:.1} mm), \
         sigma({lo:.0}-{hi:.0} m) {:.3} mm (target {:.2} mm), K_eta {:.4}",
        args.quality,
        spec.length_m,
        scaling.name(),
        spec.class_label,
        track.achieved_peak_mm(),
        spec.eta_adm_mm,
        track.achieved_sigma_band_mm(lo, hi),
        spec.sigma_uic_mm,
        track.k_eta()
    );
    let mut sink: Box<dyn Write> = match &args.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create `{}`", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    match args.format {
        Format::Csv => {
            writeln!(sink, "# {summary}")?;
            writeln!(sink, "x_m,eta_mm")?;
            for (x, e) in x_m.iter().zip(&eta_mm) {
                writeln!(sink, "{x:.4},{e:.6}")?;
            }
        }
        Format::Json => {
            let j = TrackJson {
                quality: args.quality,
                seed,
                length_m: spec.length_m,
                dx_m: args.dx,
                scaling: scaling.name(),
                speed_class: &spec.class_label,
                sigma_uic_mm: spec.sigma_uic_mm,
                eta_adm_mm: spec.eta_adm_mm,
                achieved_peak_mm: track.achieved_peak_mm(),
                achieved_sigma_mm: track.achieved_sigma_band_mm(lo, hi),
                k_eta: track.k_eta(),
                x_m: x_m.clone(),
                eta_mm: eta_mm.clone(),
            };
            serde_json::to_writer(&mut sink, &j)?;
            writeln!(sink)?;
        }
    }
    sink.flush()?;
    drop(sink);
    if args.out.is_some() {
        println!("{summary}");
    } else {
        eprintln!("{summary}");
    }
    if let Some(p) = &args.plot {
        let pts: Vec<(f64, f64)> = x_m.into_iter().zip(eta_mm).collect();
        let adm = spec.eta_adm_mm;
        let mut chart = Chart::new(
            format!("synthesised track, {} (seed {seed})", args.quality),
            "distance x (m)",
            "vertical alignment η (mm)",
        )
        .with_series(Series::new("η(x)", pts, Style::Line));
        for y in [adm, -adm] {
            chart = chart.with_hline(HLine {
                y,
                label: format!("±η_adm = {adm} mm"),
                dashed: true,
                color: Some(5),
            });
        }
        let svg = render_svg(&chart, 1000, 400)?;
        std::fs::write(p, svg).with_context(|| format!("cannot write `{}`", p.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
