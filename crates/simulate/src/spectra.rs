//! The measured and simulated acceleration spectra of a speed group, for the reports' PSD plots.

use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::{Config, Quality};
use bogieval_measure::{CampaignError, Pooled};
use bogieval_model as model;
use bogieval_signal::psd;
use serde::Serialize;

/// A power spectral density, one-sided, (m/s^2)^2/Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Spectrum {
    pub freq_hz: Vec<f64>,
    pub density_mps2sq_per_hz: Vec<f64>,
}

/// A simulated spectrum of one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelSpectrum {
    pub quality: Quality,
    pub spectrum: Spectrum,
}

/// Measured (Welch, averaged over the group's sequences) and simulated PSD of one channel of
/// one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupPsd {
    pub group: String,
    pub channel: Channel,
    pub measured: Spectrum,
    pub simulated: Vec<LevelSpectrum>,
}

/// Highest frequency shown in the PSD plots, Hz: well above every band of interest.
const PSD_PLOT_MAX_HZ: f64 = 40.0;

/// The spectra of every speed group of `pool` (see [`group_psds`]), `sims` one per group.
pub fn pool_psds(
    cfg: &Config,
    pool: &bogieval_measure::Pool,
    sims: &[crate::SimulatedGroup],
) -> Result<Vec<GroupPsd>, CampaignError> {
    let mut out = Vec::new();
    for (g, sim) in pool.groups.iter().zip(sims) {
        out.extend(group_psds(
            cfg,
            &g.label,
            g.speed_kmh,
            &g.members,
            &pool.sequences,
            &sim.k_eta_sq,
        )?);
    }
    Ok(out)
}

/// The measured (mean Welch PSD over the group's sequences) and simulated (expected response
/// PSD of the model) acceleration spectra of one group, per channel, unfiltered.
pub fn group_psds(
    cfg: &Config,
    label: &str,
    speed_kmh: f64,
    members: &[usize],
    pooled: &[Pooled],
    k_eta_sq: &[(Quality, f64)],
) -> Result<Vec<GroupPsd>, CampaignError> {
    let mut out = Vec::new();
    let seq_psds: Vec<&PerChannel<psd::Psd>> = members
        .iter()
        .filter_map(|&i| pooled[i].seq.psd.as_ref())
        .collect();
    if seq_psds.len() != members.len() || seq_psds.is_empty() {
        return Ok(out);
    }
    // One frequency grid for the group: the sequences' common Welch grid, up to the plot limit.
    let Ok(Some(first)) = psd::average(seq_psds.iter().map(|p| p.get(CHANNELS[0]))) else {
        return Ok(out);
    };
    let keep: Vec<usize> = (0..first.freqs_hz.len())
        .filter(|&k| first.freqs_hz[k] > 0.0 && first.freqs_hz[k] <= PSD_PLOT_MAX_HZ)
        .collect();
    let freqs: Vec<f64> = keep.iter().map(|&k| first.freqs_hz[k]).collect();
    // The model's PSD of all four outputs per level, scaled by the mean K_eta^2 of the very
    // realisations the comparison used.
    let mut simulated_all = Vec::new();
    for &(quality, k2) in k_eta_sq {
        let s = model::response_psd_with_k2(cfg, speed_kmh, quality, &freqs, None, k2).map_err(
            |e| CampaignError::Simulation {
                speed_kmh,
                quality,
                message: e.to_string(),
            },
        )?;
        simulated_all.push((quality, s));
    }
    for c in CHANNELS {
        let Ok(Some(mean)) = psd::average(seq_psds.iter().map(|p| p.get(c))) else {
            continue;
        };
        let measured = Spectrum {
            freq_hz: freqs.clone(),
            density_mps2sq_per_hz: keep.iter().map(|&k| mean.density[k]).collect(),
        };
        let simulated = simulated_all
            .iter()
            .map(|(quality, s)| LevelSpectrum {
                quality: *quality,
                spectrum: Spectrum {
                    freq_hz: freqs.clone(),
                    density_mps2sq_per_hz: s.get(c).clone(),
                },
            })
            .collect();
        out.push(GroupPsd {
            group: label.to_string(),
            channel: c,
            measured,
            simulated,
        });
    }
    Ok(out)
}
