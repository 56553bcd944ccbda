//! `bogieval simulate`: the simulated RMS of the four outputs at one speed and track level,
//! mean and spread over track realisations.

use anyhow::Context;
use bogieval::config::{Config, Method, Quality, Scaling};
use bogieval::model::simulate::{series_rms, simulate_run, spec_for};
use bogieval::model::{BogieSystem, RunSeries, SimRequest, SimStats, Track, simulate};
use bogieval::signal::{Band, BandFilter, BandPass};
use bogieval::{CHANNELS, PerChannel};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Solver choice on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    /// Steady state per harmonic component: exact for the linear model, fast (the default).
    Freq,
    /// Time series by exact discretisation (matrix exponential).
    Exact,
    /// Time series by fourth-order Runge-Kutta (the paper's method; slowest).
    Rk4,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Freq => Method::Freq,
            MethodArg::Exact => Method::Exact,
            MethodArg::Rk4 => Method::Rk4,
        }
    }
}

/// Amplitude scaling on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ScalingArg {
    /// Eq. 5: the largest |eta| over the track equals the UIC isolated-defect limit.
    Peak,
    /// Eq. 3 alone: the 3-25 m standard deviation equals the UIC sigma.
    Sigma,
}

impl From<ScalingArg> for Scaling {
    fn from(s: ScalingArg) -> Scaling {
        match s {
            ScalingArg::Peak => Scaling::Peak,
            ScalingArg::Sigma => Scaling::Sigma,
        }
    }
}

/// Output format of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned text for people.
    Table,
    /// One JSON object.
    Json,
}

/// Simulate the bogie-track model at one speed on one track quality level.
///
/// The track is synthesised from the ORE B176 spectrum (300 components, wavelengths 3-120 m)
/// scaled to the UIC 518 limits of the class of the vehicle's top speed (the paper: 140 km/h,
/// so sigma 1.4/1.7 mm and eta_adm 6/10 mm for QN1/QN2). Each realisation is a new random
/// track (seeds S, S+1, ...); the RMS of each output (m/s^2) is reported as mean, sd, min and
/// max over them. Outputs: axle1/axle2 = axle-box accelerations, frame1/frame2 = bogie frame
/// above axle 1/2. Defaults come from the config (`simulation`, `track` sections).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run speed, km/h. The paper's measurements: 117 and 137 km/h.
    #[arg(long, default_value_t = 117.0)]
    speed: f64,
    /// Track quality level, QN1 (good) or QN2 (poorer, still in service).
    #[arg(long, default_value = "QN2")]
    quality: Quality,
    #[command(flatten)]
    solver: SolverArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Also write the first realisation's time series (exact solver, output rate) to this
    /// CSV: time_s, eta1_mm, eta2_mm, axle1, axle2, frame1, frame2 (m/s^2; filtered with
    /// --filtered).
    #[arg(long, value_name = "F.csv")]
    series: Option<PathBuf>,
    #[command(flatten)]
    geometry: GeometryRun,
}

/// The measurement filter for a run at `speed_kmh` under the config.
pub fn filter_for(cfg: &Config, speed_kmh: f64) -> anyhow::Result<BandPass> {
    let band = Band::for_speed(
        speed_kmh,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    BandPass::with_design_rate(band, &cfg.filter, cfg.simulation.output_rate_hz)
        .with_context(|| format!("measurement filter for {speed_kmh} km/h"))
}

/// Round to 4 significant digits (for band edges in reports).
pub fn sig4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let p = 10f64.powi(3 - x.abs().log10().floor() as i32);
    (x * p).round() / p
}

#[derive(Serialize)]
struct ChannelJson {
    rms_mean: f64,
    rms_sd: f64,
    rms_min: f64,
    rms_max: f64,
}

/// The JSON shape of one simulated point (also used by `sweep`).
#[derive(Serialize)]
pub struct StatsJson {
    speed_kmh: f64,
    quality: Quality,
    realizations: usize,
    seed: u64,
    method: Method,
    filtered: bool,
    band_hz: [f64; 2],
    channels: PerChannel<ChannelJson>,
    scaling: Scaling,
    speed_class: String,
    sigma_uic_mm: f64,
    eta_adm_mm: f64,
    achieved_peak_mm: f64,
    achieved_sigma_mm: f64,
    k_eta_mean: f64,
}

impl From<&SimStats> for StatsJson {
    fn from(s: &SimStats) -> StatsJson {
        StatsJson {
            speed_kmh: s.speed_kmh,
            quality: s.quality,
            realizations: s.realizations,
            seed: s.seed,
            method: s.method,
            filtered: s.filtered,
            band_hz: [sig4(s.band.lo_hz), sig4(s.band.hi_hz)],
            channels: PerChannel::from_fn(|c| ChannelJson {
                rms_mean: *s.mean.get(c),
                rms_sd: *s.sd.get(c),
                rms_min: *s.min.get(c),
                rms_max: *s.max.get(c),
            }),
            scaling: s.scaling,
            speed_class: s.class_label.clone(),
            sigma_uic_mm: s.sigma_uic_mm,
            eta_adm_mm: s.eta_adm_mm,
            achieved_peak_mm: s.mean_peak_mm,
            achieved_sigma_mm: s.mean_sigma_mm,
            k_eta_mean: s.mean_k_eta,
        }
    }
}

fn print_table(s: &SimStats) {
    println!(
        "{:.1} km/h, {}, UIC class {} (sigma {:.2} mm, eta_adm {:.1} mm), scaling {}",
        s.speed_kmh,
        s.quality,
        s.class_label,
        s.sigma_uic_mm,
        s.eta_adm_mm,
        s.scaling.name()
    );
    println!(
        "method {}, {} realisations from seed {}, {} band {:.4}-{:.2} Hz",
        s.method.name(),
        s.realizations,
        s.seed,
        if s.filtered {
            "filtered to"
        } else {
            "unfiltered, track"
        },
        s.band.lo_hz,
        s.band.hi_hz
    );
    println!(
        "achieved track (mean): peak {:.2} mm, sigma(3-25 m) {:.2} mm, K_eta {:.3}",
        s.mean_peak_mm, s.mean_sigma_mm, s.mean_k_eta
    );
    println!("RMS acceleration, m/s^2:");
    println!(
        "{:<8} {:>8} {:>8} {:>8} {:>8}",
        "channel", "mean", "sd", "min", "max"
    );
    for c in CHANNELS {
        println!(
            "{:<8} {:>8.4} {:>8.4} {:>8.4} {:>8.4}",
            c.name(),
            s.mean.get(c),
            s.sd.get(c),
            s.min.get(c),
            s.max.get(c)
        );
    }
}

/// Write one realisation's time series (exact solver) to `path`.
fn write_series(
    path: &Path,
    cfg: &Config,
    req: &SimRequest,
    filter: Option<&dyn BandFilter>,
) -> anyhow::Result<()> {
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let spec = spec_for(cfg, req.speed_kmh, req.quality, req.scaling)?;
    let track = Track::synthesize(&spec, req.seed);
    let extend = if filter.is_some() {
        req.speed_kmh / 3.6 * cfg.filter.margin_s
    } else {
        0.0
    };
    let mut run = simulate_run(cfg, &sys, &track, req.speed_kmh, Method::Exact, extend)?;
    series_rms(&mut run, filter);
    let header = format!(
        "bogieval simulate: {} km/h, {}, seed {}, scaling {}, exact solver at {} Hz (internal {} Hz){}",
        req.speed_kmh,
        req.quality,
        req.seed,
        req.scaling.name(),
        run.rate_hz,
        cfg.simulation.internal_rate_hz,
        if filter.is_some() {
            ", outputs band-pass filtered"
        } else {
            ""
        },
    );
    write_run_csv(path, &header, &run)
}

/// Write a run's time series to `path`: a `#` header line (what was run, and the RMS window),
/// then `time_s,eta1_mm,eta2_mm,axle1,axle2,frame1,frame2` (m/s^2).
fn write_run_csv(path: &Path, header: &str, run: &RunSeries) -> anyhow::Result<()> {
    let file = std::fs::File::create(path)
        .with_context(|| format!("cannot create `{}`", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(
        w,
        "# {header}; RMS window samples {}..{}",
        run.window.0, run.window.1
    )?;
    writeln!(w, "time_s,eta1_mm,eta2_mm,axle1,axle2,frame1,frame2")?;
    for i in 0..run.out.axle1.len() {
        writeln!(
            w,
            "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            i as f64 / run.rate_hz,
            run.eta1[i] * 1e3,
            run.eta2[i] * 1e3,
            run.out.axle1[i],
            run.out.axle2[i],
            run.out.frame1[i],
            run.out.frame2[i]
        )?;
    }
    w.flush()
        .with_context(|| format!("cannot write `{}`", path.display()))?;
    Ok(())
}

/// A deterministic run over a track geometry (`--track-geometry`).
#[derive(Debug, clap::Args)]
pub struct GeometryRun {
    /// Run over this track geometry (CSV `chainage_m,level_mm`, as `validate --track-geometry`
    /// takes it) instead of synthesised tracks: one run at --speed along it with the exact
    /// solver, its RMS per channel (--quality, --realizations and --method do not apply).
    #[arg(long, value_name = "FILE.csv")]
    track_geometry: Option<PathBuf>,
    /// Chainage of axle 1 where the RMS window starts, m [default: a wheelbase and
    /// filter.margin_s of run after the geometry's start].
    #[arg(
        long,
        value_name = "M",
        allow_hyphen_values = true,
        requires = "track_geometry"
    )]
    from: Option<f64>,
    /// Chainage where it ends, m [default: filter.margin_s of run before the geometry's end].
    #[arg(
        long,
        value_name = "M",
        allow_hyphen_values = true,
        requires = "track_geometry"
    )]
    to: Option<f64>,
}

#[derive(Serialize)]
struct GeometryRunJson<'a> {
    geometry: &'a str,
    speed_kmh: f64,
    from_m: f64,
    to_m: f64,
    filtered: bool,
    band_hz: [f64; 2],
    rms_mps2: PerChannel<f64>,
}

/// `simulate --track-geometry`: one run over the geometry.
fn run_on_geometry(args: &Args, cfg: &Config, path: &Path) -> anyhow::Result<ExitCode> {
    use bogieval::deterministic::{Profile, simulate::constant_speed_run};
    let geo = bogieval::ingest::geometry::read_geometry_file_with(path, cfg.geometry.as_ref())?;
    let profile = Profile::from_geometry(&geo, cfg.deterministic.max_bridged_gap_m)?;
    for w in &profile.warnings {
        eprintln!("warning: {w}");
    }
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let v = args.speed / 3.6;
    let margin = if args.solver.filtered {
        cfg.filter.margin_s
    } else {
        0.0
    };
    let from = args
        .geometry
        .from
        .unwrap_or(profile.x0_m + cfg.vehicle.wheelbase_m + v * margin);
    let to = args.geometry.to.unwrap_or(profile.end_m() - v * margin);
    let filter = args.solver.filter(cfg, args.speed)?;
    let mut run = constant_speed_run(cfg, &sys, &profile, args.speed, (from, to), margin)?;
    let rms = series_rms(&mut run, filter.as_ref().map(|f| f as &dyn BandFilter));
    let band = filter.as_ref().map_or_else(
        || {
            Band::for_speed(
                args.speed,
                cfg.track.wavelength_min_m,
                cfg.track.wavelength_max_m,
            )
        },
        |f| f.band(),
    );
    if let Some(p) = &args.series {
        let header = format!(
            "bogieval simulate --track-geometry {}: {} km/h, axle 1 from {from} to {to} m, exact \
             solver at {} Hz (internal {} Hz){}",
            path.display(),
            args.speed,
            run.rate_hz,
            bogieval::deterministic::simulate::internal_rate(cfg, run.rate_hz).0,
            if filter.is_some() {
                ", outputs band-pass filtered"
            } else {
                ""
            }
        );
        write_run_csv(p, &header, &run)?;
    }
    match args.format {
        Format::Table => {
            println!(
                "run over {} at {:.1} km/h, axle 1 from {from:.1} to {to:.1} m ({:.1} s), exact \
                 solver, {} {:.4}-{:.2} Hz",
                path.display(),
                args.speed,
                (to - from) / v,
                if filter.is_some() {
                    "filtered to"
                } else {
                    "unfiltered; track band"
                },
                band.lo_hz,
                band.hi_hz
            );
            println!("RMS acceleration, m/s^2:");
            for c in CHANNELS {
                println!("{:<8} {:>8.4}", c.name(), rms.get(c));
            }
        }
        Format::Json => println!(
            "{}",
            serde_json::to_string(&GeometryRunJson {
                geometry: &path.display().to_string(),
                speed_kmh: args.speed,
                from_m: from,
                to_m: to,
                filtered: filter.is_some(),
                band_hz: [sig4(band.lo_hz), sig4(band.hi_hz)],
                rms_mps2: rms,
            })?
        ),
    }
    Ok(ExitCode::SUCCESS)
}

/// Build the library request from arguments and config.
/// Solver options shared by `simulate` and `sweep`; each one left out takes the config's value.
#[derive(Debug, clap::Args)]
pub struct SolverArgs {
    /// Number of track realisations per point [default: simulation.realizations, 100].
    #[arg(long)]
    pub realizations: Option<usize>,
    /// Seed of the first realisation; realisation r uses seed + r [default: simulation.seed, 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Solver [default: simulation.method, freq]. `freq` gives each track's long-run
    /// (steady-state) RMS; `exact` and `rk4` give the RMS of a 2000 m run, which matches the
    /// frequency-domain response of the same track over the same stretch to 0.01% and scatters
    /// around the long-run value by a few percent per realisation.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Amplitude scaling [default: track.scaling, peak]. The two differ by about 1.4x.
    #[arg(long, value_enum)]
    pub scaling: Option<ScalingArg>,
    /// Band-pass the outputs to the track band at each speed, [V/120 m, V/3 m], with the
    /// measurement filter (`filter` section) before the RMS, as the paper did with the
    /// measurements.
    #[arg(long)]
    pub filtered: bool,
}

impl SolverArgs {
    /// The request for one point: the config's simulation settings with these options on top.
    pub fn request<'a>(&self, cfg: &Config, speed: f64, quality: Quality) -> SimRequest<'a> {
        let mut req = SimRequest::from_config(cfg, speed, quality);
        if let Some(r) = self.realizations {
            req.realizations = r;
        }
        if let Some(s) = self.seed {
            req.seed = s;
        }
        if let Some(m) = self.method {
            req.method = m.into();
        }
        if let Some(s) = self.scaling {
            req.scaling = s.into();
        }
        req
    }

    /// The measurement filter at `speed_kmh` when `--filtered` is given.
    pub fn filter(&self, cfg: &Config, speed_kmh: f64) -> anyhow::Result<Option<BandPass>> {
        if self.filtered {
            filter_for(cfg, speed_kmh).map(Some)
        } else {
            Ok(None)
        }
    }
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let cfg = super::load_config(config)?;
    if let Some(path) = &args.geometry.track_geometry {
        return run_on_geometry(&args, &cfg, path);
    }
    let filter = args.solver.filter(&cfg, args.speed)?;
    let mut req = args.solver.request(&cfg, args.speed, args.quality);
    req.filter = filter.as_ref().map(|f| f as &dyn BandFilter);
    let stats = simulate(&cfg, &req)?;
    if let Some(path) = &args.series {
        write_series(path, &cfg, &req, req.filter)?;
    }
    match args.format {
        Format::Table => print_table(&stats),
        Format::Json => println!("{}", serde_json::to_string(&StatsJson::from(&stats))?),
    }
    Ok(ExitCode::SUCCESS)
}
