//! Simulated RMS against speed, the paper's Fig. 6, measured like the recordings.

use crate::group::band_pass;
use bogieval_core::channel::PerChannel;
use bogieval_core::config::{Config, Method, Quality};
use bogieval_measure::CampaignError;
use bogieval_model::{self as model, SimRequest, TrackMemo};
use rayon::prelude::*;
use serde::Serialize;

/// Simulated RMS against speed for one level (the paper's Fig. 6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RmsCurve {
    pub quality: Quality,
    pub speed_kmh: Vec<f64>,
    /// Mean simulated RMS at each speed, per channel, m/s^2.
    pub rms_mps2: PerChannel<Vec<f64>>,
}

/// Realisations behind the RMS-against-speed curves (their spread is not shown).
const CURVE_REALIZATIONS: usize = 20;

/// Simulated RMS against speed (the paper's Fig. 6, measured like the recordings), from 40 km/h
/// to 10 km/h past the fastest group in 10 km/h steps plus the group speeds themselves, with
/// the frequency-domain solver.
pub fn rms_curves(
    cfg: &Config,
    group_speeds: &[f64],
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<Vec<RmsCurve>, CampaignError> {
    let top = group_speeds
        .iter()
        .copied()
        .fold(cfg.track.vehicle_top_speed_kmh, f64::max)
        + 10.0;
    let mut speeds: Vec<f64> = (4..)
        .map(|k| 10.0 * k as f64)
        .take_while(|v| *v <= top)
        .collect();
    speeds.extend_from_slice(group_speeds);
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() < 0.05);
    let mut curves = Vec::new();
    for &quality in &cfg.comparison.qualities {
        let points: Vec<Result<PerChannel<f64>, CampaignError>> = speeds
            .par_iter()
            .map(|&v| {
                let err = |message: String| CampaignError::Simulation {
                    speed_kmh: v,
                    quality,
                    message,
                };
                let (_, filter) = band_pass(cfg, v, quality, sample_rate_hz)?;
                let mut req = SimRequest::from_config(cfg, v, quality);
                req.realizations = cfg.simulation.realizations.min(CURVE_REALIZATIONS);
                req.method = Method::Freq;
                req.filter = Some(&filter);
                req.memo = Some(memo);
                let s = model::simulate(cfg, &req).map_err(|e| err(e.to_string()))?;
                Ok(s.mean)
            })
            .collect();
        let points = points.into_iter().collect::<Result<Vec<_>, _>>()?;
        curves.push(RmsCurve {
            quality,
            speed_kmh: speeds.clone(),
            rms_mps2: PerChannel::from_fn(|c| points.iter().map(|p| *p.get(c)).collect()),
        });
    }
    Ok(curves)
}
