//! The model side: the simulated mean RMS and the expected PSD at each group's speed for one
//! set of parameter values, re-run as often as a fit needs while the measurement stays put.
//!
//! A run is what `validate` compares ([`bogieval_simulate::simulate_level`]): the reference level
//! (`comparison.reference_quality`), the config's realisations and seeds, measured through the
//! recordings' band-pass; the PSD is [`bogieval_model::response_psd_with_k2`] with the mean
//! K_eta^2 of the same realisations, unfiltered like the measured Welch PSDs. The solver is
//! always the frequency-domain one (exact for the linear model, and what makes hundreds of runs
//! take milliseconds); the seeds never change, so two runs differ only by the parameters
//! (common random numbers), and the tracks are synthesised once for all runs ([`TrackMemo`]).
//!
//! The track amplitude `track.amplitude_scale` enters by linearity: every simulated RMS is
//! proportional to it and every PSD to its square (the model is linear and the amplitude
//! multiplies the track under either scaling rule; `tests` check this against runs with the
//! amplitude in the config). Runs are made at amplitude 1 and scaled, so a fit of the amplitude
//! synthesises no track again.

use super::{CalibrateError, Param};
use bogieval_core::channel::PerChannel;
use bogieval_core::config::{Config, Method, Quality};
use bogieval_model::{self as model, TrackMemo};
use bogieval_signal::psd;
use bogieval_simulate::simulate_level;
use rayon::prelude::*;

/// One speed at which the model is run, and the PSD bins wanted there.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Run speed, km/h.
    pub speed_kmh: f64,
    /// Frequencies of the PSD, Hz (may be empty).
    pub freqs_hz: Vec<f64>,
    /// The Welch segment length (samples at the evaluator's sample rate) of the measured
    /// PSDs at those frequencies: the model's PSD is then the expected Welch estimate
    /// (smoothed by [`psd::welch_window`]); `None` gives the PSD itself.
    pub welch_nfft: Option<usize>,
}

/// Steps per bin of the grid the model PSD is evaluated on before the Welch window.
const WINDOW_STEPS_PER_BIN: usize = 4;
/// Half-width of the Welch window applied, bins (its energy beyond is below 1e-4).
const WINDOW_HALF_WIDTH_BINS: usize = 4;

/// The model's outputs at one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Mean simulated RMS over the realisations, band-passed, per channel, m/s^2.
    pub rms_mps2: PerChannel<f64>,
    /// Expected PSD (or expected Welch estimate, see [`Target::welch_nfft`]) at the target's
    /// frequencies, per channel, (m/s^2)^2/Hz.
    pub psd: PerChannel<Vec<f64>>,
    /// Relative standard error of the mean RMS from the finite number of realisations (the
    /// spread of K_eta over them; the same for every channel with this solver).
    pub mc_rel_se: f64,
}

/// Runs the model for parameter values at fixed targets (see the module docs).
#[derive(Debug)]
pub struct Evaluator {
    base: Config,
    targets: Vec<Target>,
    sample_rate_hz: f64,
    quality: Quality,
    memo: TrackMemo,
    /// The Welch window per segment length used by the targets.
    windows: std::collections::HashMap<usize, Vec<(f64, f64)>>,
}

impl Evaluator {
    /// An evaluator around `cfg` (whose values are the start of every parameter not given to
    /// [`Evaluator::eval`]) at `targets`, measuring through band-passes designed at
    /// `sample_rate_hz`, on track level `quality`. The tracks are synthesised here.
    pub fn new(
        cfg: &Config,
        targets: Vec<Target>,
        sample_rate_hz: f64,
        quality: Quality,
    ) -> Evaluator {
        let mut base = cfg.clone();
        base.simulation.method = Method::Freq;
        let memo = TrackMemo::new();
        let mut warm = base.clone();
        warm.track.amplitude_scale = 1.0;
        warm.comparison.qualities = vec![quality];
        memo.prewarm(&warm);
        let windows = targets
            .iter()
            .filter_map(|t| t.welch_nfft)
            .map(|n| {
                let w = psd::welch_window(n, WINDOW_STEPS_PER_BIN, WINDOW_HALF_WIDTH_BINS);
                // Renormalised: the energy beyond the half-width is dropped, not lost.
                let total: f64 = w.iter().map(|x| x.1).sum();
                (n, w.into_iter().map(|(d, x)| (d, x / total)).collect())
            })
            .collect();
        Evaluator {
            base,
            targets,
            sample_rate_hz,
            quality,
            memo,
            windows,
        }
    }

    /// The targets, in order.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The level the model runs at.
    pub fn quality(&self) -> Quality {
        self.quality
    }

    /// The base config with `values` set: the complete config a run with them stands for.
    pub fn config_with(&self, values: &[(Param, f64)]) -> Config {
        let mut cfg = self.base.clone();
        for &(p, v) in values {
            p.set(&mut cfg, v);
        }
        cfg
    }

    /// The value of `p` in the base config.
    pub fn start(&self, p: Param) -> f64 {
        p.get(&self.base)
    }

    /// Run the model at every target with `values` set (others at the base config's).
    pub fn eval(&self, values: &[(Param, f64)]) -> Result<Vec<Output>, CalibrateError> {
        self.eval_targets(values, &self.targets)
    }

    /// Run the model at target `i` only.
    pub fn eval_one(&self, values: &[(Param, f64)], i: usize) -> Result<Output, CalibrateError> {
        let mut out = self.eval_targets(values, std::slice::from_ref(&self.targets[i]))?;
        Ok(out.remove(0))
    }

    fn eval_targets(
        &self,
        values: &[(Param, f64)],
        targets: &[Target],
    ) -> Result<Vec<Output>, CalibrateError> {
        let mut cfg = self.config_with(values);
        let a = cfg.track.amplitude_scale;
        cfg.track.amplitude_scale = 1.0;
        let described = || {
            values
                .iter()
                .map(|(p, v)| format!("{} = {v}", p.key()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        targets
            .par_iter()
            .map(|t| {
                let model_err = |message: String| CalibrateError::Model {
                    speed_kmh: t.speed_kmh,
                    values: described(),
                    message,
                };
                let s = simulate_level(
                    &cfg,
                    t.speed_kmh,
                    self.quality,
                    self.sample_rate_hz,
                    &self.memo,
                )
                .map_err(|e| model_err(e.to_string()))?;
                let k2 = s.mean_k_eta_sq * a * a;
                let psd = match (t.welch_nfft, self.windows.get(&t.welch_nfft.unwrap_or(0))) {
                    (Some(nfft), Some(win)) if !t.freqs_hz.is_empty() => {
                        let df = self.sample_rate_hz / nfft as f64;
                        windowed_psd(&cfg, t, self.quality, k2, df, win)
                    }
                    _ => model::response_psd_with_k2(
                        &cfg,
                        t.speed_kmh,
                        self.quality,
                        &t.freqs_hz,
                        None,
                        k2,
                    ),
                }
                .map_err(|e| model_err(e.to_string()))?;
                let r = s.per_realization.len() as f64;
                let m = s.mean.axle1;
                let mc_rel_se = if r > 1.0 && m > 0.0 {
                    s.sd.axle1 / m / r.sqrt()
                } else {
                    0.0
                };
                Ok(Output {
                    rms_mps2: s.mean.map(|_, v| a * v),
                    psd,
                    mc_rel_se,
                })
            })
            .collect()
    }
}

/// The model's expected Welch estimate at the target's bins (spaced `df` apart): its PSD on a
/// grid `WINDOW_STEPS_PER_BIN` times finer around them, averaged with the window's weights.
fn windowed_psd(
    cfg: &Config,
    t: &Target,
    quality: Quality,
    k2: f64,
    df: f64,
    window: &[(f64, f64)],
) -> Result<PerChannel<Vec<f64>>, bogieval_model::ModelError> {
    let step = df / WINDOW_STEPS_PER_BIN as f64;
    let lo = t.freqs_hz[0] - WINDOW_HALF_WIDTH_BINS as f64 * df;
    let hi = t.freqs_hz[t.freqs_hz.len() - 1] + WINDOW_HALF_WIDTH_BINS as f64 * df;
    let n = ((hi - lo) / step).round() as usize + 1;
    // Negative frequencies are folded onto the one-sided spectrum: none are in a band.
    let fine: Vec<f64> = (0..n).map(|i| (lo + i as f64 * step).abs()).collect();
    let p = model::response_psd_with_k2(cfg, t.speed_kmh, quality, &fine, None, k2)?;
    Ok(p.map(|_, fine_p| {
        t.freqs_hz
            .iter()
            .map(|&f| {
                window
                    .iter()
                    .map(|&(d, w)| {
                        let i = ((f + d * df - lo) / step).round() as usize;
                        w * fine_p[i.min(n - 1)]
                    })
                    .sum()
            })
            .collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use bogieval_core::CHANNELS;

    #[test]
    fn the_amplitude_factor_is_the_config_key_scaled_linearly() {
        // The shortcut (run at amplitude 1, then scale) against the model run with the key set
        // in the config, which synthesises tracks scaled by it.
        let cfg = Config::default();
        let freqs = vec![1.0, 4.5, 9.0];
        let targets = vec![Target {
            speed_kmh: 117.0,
            freqs_hz: freqs.clone(),
            welch_nfft: None,
        }];
        let ev = Evaluator::new(&cfg, targets, 2048.0, Quality::QN2);
        let got = ev.eval(&[(Param::AmplitudeScale, 1.37)]).unwrap();
        let mut direct_cfg = cfg.clone();
        direct_cfg.track.amplitude_scale = 1.37;
        let memo = TrackMemo::new();
        let s = simulate_level(&direct_cfg, 117.0, Quality::QN2, 2048.0, &memo).unwrap();
        let psd = model::response_psd_with_k2(
            &direct_cfg,
            117.0,
            Quality::QN2,
            &freqs,
            None,
            s.mean_k_eta_sq,
        )
        .unwrap();
        for c in CHANNELS {
            let rel = got[0].rms_mps2.get(c) / s.mean.get(c) - 1.0;
            assert!(rel.abs() < 1e-12, "{c}: {rel}");
            for (a, b) in got[0].psd.get(c).iter().zip(psd.get(c)) {
                assert!((a / b - 1.0).abs() < 1e-12, "{c}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_windowed_psd_of_a_smooth_spectrum_is_close_to_it() {
        // The window smooths (by up to a few percent near the frame's resonance and the notch
        // the wheelbase puts beside it) but keeps the power: the sums over the bins agree.
        let cfg = Config::default();
        let freqs: Vec<f64> = (4..40).map(|k| k as f64 * 0.25).collect();
        let mk = |welch_nfft| Target {
            speed_kmh: 117.0,
            freqs_hz: freqs.clone(),
            welch_nfft,
        };
        let ev = Evaluator::new(&cfg, vec![mk(None), mk(Some(8192))], 2048.0, Quality::QN2);
        let out = ev.eval(&[]).unwrap();
        for c in CHANNELS {
            for (a, b) in out[0].psd.get(c).iter().zip(out[1].psd.get(c)) {
                assert!((b / a - 1.0).abs() < 0.1, "{c}: {a} vs {b}");
            }
            let (sa, sb): (f64, f64) = (
                out[0].psd.get(c).iter().sum(),
                out[1].psd.get(c).iter().sum(),
            );
            assert!((sb / sa - 1.0).abs() < 0.01, "{c}: {sa} vs {sb}");
        }
    }
}
