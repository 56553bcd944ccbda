//! Hand-made comparison inputs shared by the comparison tests.
#![allow(dead_code)]

use bogieval::PerChannel;
use bogieval::compare::{MeasuredGroup, MeasuredSequence, SimulatedLevel};
use bogieval::config::{Method, Quality, Scaling};
use bogieval::signal::Band;

/// A group whose sequences have the given RMS per channel (all four channels per sequence).
pub fn group(label: &str, speed_kmh: f64, rms: &[[f64; 4]]) -> MeasuredGroup {
    MeasuredGroup {
        label: label.to_string(),
        speed_kmh,
        speed_min_kmh: speed_kmh - 0.8,
        speed_max_kmh: speed_kmh + 0.8,
        band: Band::for_speed(speed_kmh, 3.0, 120.0),
        sequences: rms
            .iter()
            .enumerate()
            .map(|(i, r)| MeasuredSequence {
                source: "run 1.mcap".into(),
                index: i,
                t_start_s: 20.0 * i as f64,
                t_end_s: 20.0 * (i + 1) as f64,
                speed_kmh,
                rms_mps2: PerChannel::from_array(*r),
            })
            .collect(),
        channels: Default::default(),
        not_recorded: Vec::new(),
    }
}

/// The same RMS for all four channels of each sequence.
pub fn flat(values: &[f64]) -> Vec<[f64; 4]> {
    values.iter().map(|&v| [v; 4]).collect()
}

pub fn level(q: Quality, speed_kmh: f64, realizations: &[[f64; 4]]) -> SimulatedLevel {
    SimulatedLevel {
        quality: q,
        speed_kmh,
        seed: 7,
        method: Method::Freq,
        scaling: Scaling::Peak,
        sigma_uic_mm: if q == Quality::QN1 { 1.4 } else { 1.7 },
        eta_adm_mm: if q == Quality::QN1 { 6.0 } else { 10.0 },
        class_label: "120-160 km/h".into(),
        per_realization: realizations
            .iter()
            .map(|r| PerChannel::from_array(*r))
            .collect(),
    }
}
