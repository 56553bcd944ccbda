//! `bogieval sweep`: RMS of every output against speed per track level (the paper's Fig. 6).

use super::simulate::{SolverArgs, StatsJson};
use anyhow::{Context, bail};
use bogieval::config::{Quality, parse_quality_list};
use bogieval::model::{SimStats, simulate};
use bogieval::plot::{Chart, ErrorBar, Series, Style, render_grid};
use bogieval::progress::Progress;
use bogieval::signal::BandFilter;
use bogieval::{CHANNELS, Channel};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format of `sweep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One row per speed, mean RMS per channel and level.
    Table,
    /// A JSON array of the `simulate --format json` objects.
    Json,
    /// One row per speed and level: mean, sd, min, max per channel.
    Csv,
}

/// Simulate a range of speeds on each track level: the paper's Fig. 6 (RMS acceleration of
/// the axles and the frame against speed for QN1 and QN2, 50-140 km/h).
///
/// Every (speed, level) point is a full `simulate` run (R realisations, seeds S, S+1, ...);
/// the points run in parallel. The UIC class follows `track.speed_class` (by default the
/// vehicle's top-speed class for every speed, as in the paper).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Speeds, km/h: `start:stop:step` (inclusive) or a comma list (`50,117,137`).
    #[arg(long, default_value = "50:140:10")]
    speeds: String,
    /// Track levels, comma-separated.
    #[arg(long, default_value = "QN1,QN2")]
    quality: String,
    #[command(flatten)]
    solver: SolverArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Also draw the RMS against speed (four panels, mean with min-max bars) to this SVG.
    #[arg(long, value_name = "F.svg")]
    plot: Option<PathBuf>,
}

/// Parse `start:stop:step` (inclusive) or `a,b,c`, km/h.
fn parse_speeds(s: &str) -> anyhow::Result<Vec<f64>> {
    let num = |t: &str| -> anyhow::Result<f64> {
        let v: f64 = t
            .trim()
            .parse()
            .with_context(|| format!("--speeds `{s}`: `{t}` is not a number"))?;
        if !(v.is_finite() && v > 0.0) {
            bail!("--speeds `{s}`: {v} km/h is not a speed > 0");
        }
        Ok(v)
    };
    let parts: Vec<&str> = s.split(':').collect();
    let v: Vec<f64> = match parts.as_slice() {
        [a, b, c] => {
            let (a, b, c) = (num(a)?, num(b)?, num(c)?);
            if b < a {
                bail!("--speeds `{s}`: stop {b} is below start {a}");
            }
            let n = ((b - a) / c + 1e-9).floor() as usize;
            if n > 10_000 {
                bail!("--speeds `{s}`: {} speeds, expected at most 10000", n + 1);
            }
            (0..=n).map(|i| a + i as f64 * c).collect()
        }
        [_] => s
            .split(',')
            .filter(|t| !t.trim().is_empty())
            .map(num)
            .collect::<anyhow::Result<_>>()?,
        _ => bail!("--speeds `{s}`: expected start:stop:step or a comma list"),
    };
    if v.is_empty() {
        bail!("--speeds `{s}`: no speeds");
    }
    Ok(v)
}

fn run_points(
    cfg: &bogieval::Config,
    args: &Args,
    speeds: &[f64],
    qualities: &[Quality],
) -> anyhow::Result<Vec<SimStats>> {
    let points: Vec<(f64, Quality)> = speeds
        .iter()
        .flat_map(|&v| qualities.iter().map(move |&q| (v, q)))
        .collect();
    // Speeds of one UIC class share their tracks: synthesise each once.
    let memo = bogieval::model::TrackMemo::new();
    let bar = super::progress::Bar::new();
    bar.stage("sweep points", points.len() as u64);
    let out = points
        .par_iter()
        .map(|&(v, q)| {
            let filter = args.solver.filter(cfg, v)?;
            let mut req = args.solver.request(cfg, v, q);
            req.filter = filter.as_ref().map(|f| f as &dyn BandFilter);
            req.memo = Some(&memo);
            let s = simulate(cfg, &req).with_context(|| format!("{v} km/h, {q}"))?;
            bar.step();
            Ok(s)
        })
        .collect::<anyhow::Result<Vec<_>>>();
    bar.finish();
    out
}

fn print_table(stats: &[SimStats], qualities: &[Quality]) {
    let first = &stats[0];
    println!(
        "RMS acceleration (mean over {} realisations from seed {}), m/s^2; method {}, scaling {}, {}",
        first.realizations,
        first.seed,
        first.method.name(),
        first.scaling.name(),
        if first.filtered {
            "filtered to the band"
        } else {
            "unfiltered"
        }
    );
    let mut header = format!("{:>7}", "km/h");
    for q in qualities {
        for c in CHANNELS {
            header.push_str(&format!(" {:>11}", format!("{}.{}", c.name(), q)));
        }
    }
    println!("{header}");
    for row in stats.chunks(qualities.len()) {
        let mut line = format!("{:>7.1}", row[0].speed_kmh);
        for s in row {
            for c in CHANNELS {
                line.push_str(&format!(" {:>11.4}", s.mean.get(c)));
            }
        }
        println!("{line}");
    }
}

fn print_csv(stats: &[SimStats]) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(std::io::stdout());
    let mut header = vec![
        "speed_kmh".to_string(),
        "quality".into(),
        "method".into(),
        "scaling".into(),
        "filtered".into(),
        "band_lo_hz".into(),
        "band_hi_hz".into(),
    ];
    for c in CHANNELS {
        for k in ["mean", "sd", "min", "max"] {
            header.push(format!("{}_rms_{k}", c.name()));
        }
    }
    w.write_record(&header)?;
    for s in stats {
        let mut rec = vec![
            s.speed_kmh.to_string(),
            s.quality.to_string(),
            s.method.name().to_string(),
            s.scaling.name().to_string(),
            s.filtered.to_string(),
            format!("{:.6}", s.band.lo_hz),
            format!("{:.6}", s.band.hi_hz),
        ];
        for c in CHANNELS {
            for v in [s.mean.get(c), s.sd.get(c), s.min.get(c), s.max.get(c)] {
                rec.push(format!("{v:.6}"));
            }
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

fn write_plot(path: &Path, stats: &[SimStats], qualities: &[Quality]) -> anyhow::Result<()> {
    let title = |c: Channel| match c {
        Channel::Axle1 => "axle 1",
        Channel::Axle2 => "axle 2",
        Channel::Frame1 => "frame above axle 1",
        Channel::Frame2 => "frame above axle 2",
    };
    let charts: Vec<Chart> = CHANNELS
        .iter()
        .map(|&c| {
            let mut chart = Chart::new(title(c), "speed (km/h)", "RMS acceleration (m/s²)");
            for (qi, q) in qualities.iter().enumerate() {
                let pts: Vec<(f64, f64)> = stats
                    .iter()
                    .filter(|s| s.quality == *q)
                    .map(|s| (s.speed_kmh, *s.mean.get(c)))
                    .collect();
                chart = chart.with_series(
                    Series::new(format!("{q} mean"), pts, Style::LineMarkers).with_color(qi),
                );
                for s in stats.iter().filter(|s| s.quality == *q) {
                    chart = chart.with_error_bar(ErrorBar {
                        x: s.speed_kmh,
                        lo: *s.min.get(c),
                        hi: *s.max.get(c),
                        mid: None,
                        label: format!("{q} min-max"),
                        color: Some(qi),
                    });
                }
            }
            chart
        })
        .collect();
    let svg = render_grid(&charts, 2, 1100, 800)?;
    std::fs::write(path, svg).with_context(|| format!("cannot write `{}`", path.display()))?;
    Ok(())
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let cfg = super::load_config(config)?;
    let speeds = parse_speeds(&args.speeds)?;
    let qualities = parse_quality_list(&args.quality).context("--quality")?;
    let stats = run_points(&cfg, &args, &speeds, &qualities)?;
    match args.format {
        Format::Table => print_table(&stats, &qualities),
        Format::Json => {
            let v: Vec<StatsJson> = stats.iter().map(StatsJson::from).collect();
            println!("{}", serde_json::to_string(&v)?);
        }
        Format::Csv => print_csv(&stats)?,
    }
    if let Some(p) = &args.plot {
        write_plot(p, &stats, &qualities)?;
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::parse_speeds;

    #[test]
    fn speeds_parse() {
        assert_eq!(parse_speeds("50:140:10").unwrap().len(), 10);
        assert_eq!(parse_speeds("117, 137").unwrap(), vec![117.0, 137.0]);
        assert!(parse_speeds("50:40:10").is_err());
        assert!(
            parse_speeds("fast")
                .unwrap_err()
                .to_string()
                .contains("fast")
        );
        assert!(parse_speeds("-5").is_err());
    }
}
