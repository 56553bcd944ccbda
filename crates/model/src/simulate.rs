//! Simulated runs and their statistics over track realisations (DESIGN sections 5-6).
//!
//! A request names a speed, a quality level, R realisations (seeds `seed, seed + 1, ...`), the
//! solver and the amplitude scaling, and optionally the measurement filter. Realisations run
//! in parallel (rayon); each is deterministic in its seed and the statistics are taken in
//! realisation order, so the result does not depend on the thread count.
//!
//! RMS per realisation:
//! - `freq`: the steady-state RMS `K_eta sqrt(sum U_k^2 |H|^2 |F|^2 / 2)` (phase-independent,
//!   so under `sigma` scaling every realisation gives the same value).
//! - `exact` / `rk4`: the time series at `simulation.output_rate_hz`, integrated at
//!   `simulation.internal_rate_hz`, RMS over the axle-1 positions
//!   `x = L_0 + 2 a_b + transient_m .. L`. With a filter the run continues
//!   `filter.margin_s` beyond L (the series goes on past L), the whole run is filtered and the
//!   RMS is taken over the same window, so filter start-up and run-out stay outside it.

use super::exact::simulate_cubic;
use super::freq::FreqResponse;
use super::memo::{TrackMemo, TrackSummary};
use super::rk4::simulate_rk4;
use super::{BogieSystem, ModelError, Track, TrackSpec};
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::{Config, Method, Quality, Scaling};
use bogieval_signal::{Band, BandFilter};
use rayon::prelude::*;
use serde::Serialize;

/// What to simulate.
#[derive(Clone, Copy)]
pub struct SimRequest<'a> {
    /// Run speed, km/h.
    pub speed_kmh: f64,
    /// Track quality level.
    pub quality: Quality,
    /// Number of track realisations R.
    pub realizations: usize,
    /// Seed of the first realisation; realisation r uses `seed + r`.
    pub seed: u64,
    /// Solver.
    pub method: Method,
    /// Amplitude scaling of the track.
    pub scaling: Scaling,
    /// Measurement filter applied before the RMS, if any.
    pub filter: Option<&'a dyn BandFilter>,
    /// Tracks already synthesised by earlier requests (used by the `freq` solver, which needs
    /// only K_eta, peak and sigma of each track); `None` synthesises every track.
    pub memo: Option<&'a TrackMemo>,
}

impl<'a> SimRequest<'a> {
    /// A request with the config's realisations, seed, method and scaling, unfiltered.
    pub fn from_config(cfg: &Config, speed_kmh: f64, quality: Quality) -> SimRequest<'a> {
        SimRequest {
            speed_kmh,
            quality,
            realizations: cfg.simulation.realizations,
            seed: cfg.simulation.seed,
            method: cfg.simulation.method,
            scaling: cfg.track.scaling,
            filter: None,
            memo: None,
        }
    }
}

/// Statistics of the simulated RMS over the realisations.
#[derive(Debug, Clone, Serialize)]
pub struct SimStats {
    /// Run speed, km/h.
    pub speed_kmh: f64,
    /// Track quality level.
    pub quality: Quality,
    /// Solver used.
    pub method: Method,
    /// Amplitude scaling used.
    pub scaling: Scaling,
    /// Number of realisations.
    pub realizations: usize,
    /// Seed of the first realisation.
    pub seed: u64,
    /// UIC speed class used ("120-160 km/h").
    pub class_label: String,
    /// UIC sigma target (3-25 m), mm.
    pub sigma_uic_mm: f64,
    /// UIC isolated-defect target eta_adm, mm.
    pub eta_adm_mm: f64,
    /// Whether the measurement filter was applied.
    pub filtered: bool,
    /// The band: the filter's, or the synthesised wavelength band at this speed, Hz.
    pub band: Band,
    /// RMS per realisation, m/s^2.
    pub per_realization: Vec<PerChannel<f64>>,
    /// Mean RMS over realisations, m/s^2.
    pub mean: PerChannel<f64>,
    /// Sample standard deviation of the RMS over realisations (0 for one), m/s^2.
    pub sd: PerChannel<f64>,
    /// Smallest RMS, m/s^2.
    pub min: PerChannel<f64>,
    /// Largest RMS, m/s^2.
    pub max: PerChannel<f64>,
    /// Mean achieved peak |eta| over [0, L], mm.
    pub mean_peak_mm: f64,
    /// Mean achieved sigma of the UIC band (3-25 m), mm.
    pub mean_sigma_mm: f64,
    /// Mean K_eta.
    pub mean_k_eta: f64,
    /// Mean of K_eta^2 over the realisations: the factor [`response_psd_with_k2`] needs, so a
    /// caller that has simulated need not synthesise the tracks again.
    pub mean_k_eta_sq: f64,
}

/// One realisation's time series.
#[derive(Debug, Clone)]
pub struct RunSeries {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Track under axle 1 and axle 2, m.
    pub eta1: Vec<f64>,
    /// See `eta1`.
    pub eta2: Vec<f64>,
    /// The four outputs, m/s^2.
    pub out: PerChannel<Vec<f64>>,
    /// Sample indices of the RMS window, `start..end`.
    pub window: (usize, usize),
}

/// The run's geometry: sample rate, window and length in samples.
fn run_layout(cfg: &Config, speed_kmh: f64, extend_m: f64) -> (f64, f64, usize, (usize, usize)) {
    let v = speed_kmh / 3.6;
    let fs = cfg.simulation.output_rate_hz;
    let t = &cfg.track;
    let x_start = t.fade_in_m + cfg.vehicle.wheelbase_m + t.transient_m;
    let i0 = (x_start / v * fs).ceil() as usize;
    let i1 = (t.length_m / v * fs).floor() as usize + 1;
    let n = ((t.length_m + extend_m) / v * fs).floor() as usize + 1;
    (v, fs, n.max(i1), (i0, i1))
}

/// Simulate one realisation in the time domain with `method` (`exact` or `rk4`), running
/// `extend_m` beyond L. `eta` and outputs are sampled at `simulation.output_rate_hz`.
pub fn simulate_run(
    cfg: &Config,
    sys: &BogieSystem,
    track: &Track,
    speed_kmh: f64,
    method: Method,
    extend_m: f64,
) -> Result<RunSeries, ModelError> {
    if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
        return Err(super::error::invalid_request(
            "speed_kmh",
            speed_kmh,
            "a finite speed > 0 km/h",
        ));
    }
    let (v, fs, n, window) = run_layout(cfg, speed_kmh, extend_m);
    let dx = v / fs;
    // One extra sample closes the last interval.
    let eta1 = track.sample_range(0.0, dx, n + 1);
    let eta2 = track.sample_range(-2.0 * sys.a_b, dx, n + 1);
    let up = (cfg.simulation.internal_rate_hz / fs).round().max(1.0) as usize;
    let out = match method {
        Method::Exact | Method::Freq => simulate_cubic(sys, &eta1, &eta2, fs, up)?,
        Method::Rk4 => simulate_rk4(sys, &eta1, &eta2, fs, up)?,
    };
    let (mut eta1, mut eta2) = (eta1, eta2);
    eta1.truncate(n);
    eta2.truncate(n);
    Ok(RunSeries {
        rate_hz: fs,
        eta1,
        eta2,
        out,
        window,
    })
}

/// RMS over the run's window, filtering the whole series first if a filter is given.
pub fn series_rms(run: &mut RunSeries, filter: Option<&dyn BandFilter>) -> PerChannel<f64> {
    let (i0, i1) = run.window;
    PerChannel::from_fn(|c| {
        let y = run.out.get_mut(c);
        if let Some(f) = filter {
            f.apply(y, run.rate_hz);
        }
        let w = &y[i0.min(y.len())..i1.min(y.len())];
        (w.iter().map(|v| v * v).sum::<f64>() / w.len().max(1) as f64).sqrt()
    })
}

fn stats_of(vals: &[PerChannel<f64>]) -> [PerChannel<f64>; 4] {
    let n = vals.len() as f64;
    let mean = PerChannel::from_fn(|c| vals.iter().map(|v| *v.get(c)).sum::<f64>() / n);
    let sd = PerChannel::from_fn(|c| {
        if vals.len() < 2 {
            return 0.0;
        }
        let m = *mean.get(c);
        (vals.iter().map(|v| (v.get(c) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    });
    let min = PerChannel::from_fn(|c| vals.iter().map(|v| *v.get(c)).fold(f64::INFINITY, f64::min));
    let max = PerChannel::from_fn(|c| {
        vals.iter()
            .map(|v| *v.get(c))
            .fold(f64::NEG_INFINITY, f64::max)
    });
    [mean, sd, min, max]
}

/// The spec for a request (the request's scaling overrides the config's).
pub fn spec_for(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    scaling: Scaling,
) -> Result<TrackSpec, ModelError> {
    let mut spec = TrackSpec::from_config(&cfg.track, speed_kmh, quality)?;
    spec.scaling = scaling;
    Ok(spec)
}

/// Run the request: R realisations in parallel, statistics in realisation order.
pub fn simulate(cfg: &Config, req: &SimRequest) -> Result<SimStats, ModelError> {
    if req.realizations == 0 {
        return Err(super::error::invalid_request(
            "realizations",
            0,
            "at least 1",
        ));
    }
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let spec = spec_for(cfg, req.speed_kmh, req.quality, req.scaling)?;
    let v = req.speed_kmh / 3.6;
    let extend_m = if req.filter.is_some() {
        v * cfg.filter.margin_s
    } else {
        0.0
    };
    let freq = match req.method {
        Method::Freq => {
            let fr = FreqResponse::new(&sys, &spec, req.speed_kmh)?;
            Some(fr.unit_mean_square(&spec, req.filter))
        }
        _ => None,
    };
    let results: Vec<(PerChannel<f64>, f64, f64, f64)> = (0..req.realizations)
        .into_par_iter()
        .map(|r| {
            let seed = req.seed.wrapping_add(r as u64);
            if let (Some(ms), Some(memo)) = (&freq, req.memo) {
                let t = memo.summary(&spec, seed);
                let rms = ms.map(|_, m| t.k_eta * m.sqrt());
                return Ok((rms, t.peak_mm, t.sigma_mm, t.k_eta));
            }
            let track = Track::synthesize(&spec, seed);
            let rms = match &freq {
                Some(ms) => ms.map(|_, m| track.k_eta() * m.sqrt()),
                None => {
                    let mut run =
                        simulate_run(cfg, &sys, &track, req.speed_kmh, req.method, extend_m)?;
                    series_rms(&mut run, req.filter)
                }
            };
            let t = TrackSummary::of(&track);
            Ok((rms, t.peak_mm, t.sigma_mm, t.k_eta))
        })
        .collect::<Result<_, ModelError>>()?;
    let per: Vec<PerChannel<f64>> = results.iter().map(|r| r.0).collect();
    let [mean, sd, min, max] = stats_of(&per);
    let n = results.len() as f64;
    let band = match req.filter {
        Some(f) => f.band(),
        None => Band::for_speed(
            req.speed_kmh,
            cfg.track.wavelength_min_m,
            cfg.track.wavelength_max_m,
        ),
    };
    Ok(SimStats {
        speed_kmh: req.speed_kmh,
        quality: req.quality,
        method: req.method,
        scaling: req.scaling,
        realizations: req.realizations,
        seed: req.seed,
        class_label: spec.class_label.clone(),
        sigma_uic_mm: spec.sigma_uic_mm,
        eta_adm_mm: spec.eta_adm_mm,
        filtered: req.filter.is_some(),
        band,
        per_realization: per,
        mean,
        sd,
        min,
        max,
        mean_peak_mm: results.iter().map(|r| r.1).sum::<f64>() / n,
        mean_sigma_mm: results.iter().map(|r| r.2).sum::<f64>() / n,
        mean_k_eta: results.iter().map(|r| r.3).sum::<f64>() / n,
        mean_k_eta_sq: results.iter().map(|r| r.3 * r.3).sum::<f64>() / n,
    })
}

/// Expected one-sided acceleration PSD, (m/s^2)^2/Hz, of each output at `freqs_hz` for a run
/// at `speed_kmh` on level `quality` under the config's scaling, optionally through the
/// filter's power gain.
///
/// The track's one-sided PSD in time frequency at speed V is `Phi(2 pi f / V) / V` under the
/// paper's convention (its integral over f is sigma^2); the output PSD is
/// `K^2 |H(2 pi f)|^2 Phi(2 pi f / V) / V |F(f)|^2` inside the synthesised band
/// `[V / lambda_max, V / lambda_min]` and 0 outside. K enters as the root mean square of
/// K_eta over the config's realisations (`simulation.realizations` from `simulation.seed`;
/// exactly 1 under `sigma` scaling), so the PSD's integral equals the mean over those
/// realisations of the steady-state mean square.
pub fn response_psd(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    freqs_hz: &[f64],
    filter: Option<&dyn BandFilter>,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    let spec = spec_for(cfg, speed_kmh, quality, cfg.track.scaling)?;
    let r = cfg.simulation.realizations.max(1);
    let k2 = (0..r)
        .into_par_iter()
        .map(|i| {
            Track::synthesize(&spec, cfg.simulation.seed.wrapping_add(i as u64))
                .k_eta()
                .powi(2)
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum::<f64>()
        / r as f64;
    response_psd_with_k2(cfg, speed_kmh, quality, freqs_hz, filter, k2)
}

/// [`response_psd`] with the mean K_eta^2 given (e.g. [`SimStats::mean_k_eta_sq`] of the same
/// realisations), so no track is synthesised.
pub fn response_psd_with_k2(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    freqs_hz: &[f64],
    filter: Option<&dyn BandFilter>,
    k2: f64,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let spec = spec_for(cfg, speed_kmh, quality, cfg.track.scaling)?;
    let v = speed_kmh / 3.6;
    let tau = 2.0 * sys.a_b / v;
    let band = Band::for_speed(
        speed_kmh,
        cfg.track.wavelength_min_m,
        cfg.track.wavelength_max_m,
    );
    let tol = 1e-9 * band.hi_hz;
    let mut out = PerChannel::from_fn(|_| Vec::with_capacity(freqs_hz.len()));
    for &f in freqs_hz {
        let vals = if f >= band.lo_hz - tol && f <= band.hi_hz + tol {
            let w = std::f64::consts::TAU * f;
            let h = super::freq::output_phasors(&sys, w, tau)?;
            let g = filter.map_or(1.0, |fl| fl.power_gain(f));
            let track_psd = spec.psd(w / v) / v;
            h.map(|hc| k2 * hc.norm_sqr() * track_psd * g)
        } else {
            [0.0; 4]
        };
        for c in CHANNELS {
            out.get_mut(c).push(vals[c.index()]);
        }
    }
    Ok(out)
}
