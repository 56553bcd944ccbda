//! The sequences of every file of a campaign, pooled and grouped by speed: the groups the
//! comparison judges and the model simulates.

use crate::files::FileMeasurement;
use crate::pipeline::SequenceResult;
use crate::segment;
use bogieval_core::channel::ChannelSet;
use bogieval_core::config::Config;

/// A pooled sequence: which file, and its result.
#[derive(Debug, Clone, Copy)]
pub struct Pooled<'a> {
    /// The file, as named.
    pub file: &'a str,
    /// Its measurement.
    pub seq: &'a SequenceResult,
    /// The channels its recording carries.
    pub recorded: ChannelSet,
}

/// One speed group of the pooled sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolGroup {
    /// Its name in reports ("117 km/h"), unique in the campaign.
    pub label: String,
    /// Mean speed of its sequences, km/h (the simulated speed).
    pub speed_kmh: f64,
    /// Its sequences' speeds, km/h, in `members` order.
    pub speeds_kmh: Vec<f64>,
    /// Indices into [`Pool::sequences`].
    pub members: Vec<usize>,
}

/// The sequences of every file, pooled and grouped by speed (`segmentation.group_width_kmh`).
#[derive(Debug, Clone)]
pub struct Pool<'a> {
    /// Every sequence, file by file in input order.
    pub sequences: Vec<Pooled<'a>>,
    /// The groups, in [`segment::group`] order.
    pub groups: Vec<PoolGroup>,
    /// The sample rate the simulated measurement chain uses, Hz: the recordings' (ingest checks
    /// each file's four channels share one), else `simulation.output_rate_hz`.
    pub sample_rate_hz: f64,
}

/// Pool the files' sequences and group them by speed.
pub fn pool<'a>(cfg: &Config, measured: &'a [FileMeasurement]) -> Pool<'a> {
    let sequences: Vec<Pooled> = measured
        .iter()
        .flat_map(|f| {
            let recorded = f.measurement.recorded();
            f.measurement.sequences.iter().map(move |seq| Pooled {
                file: &f.path,
                seq,
                recorded,
            })
        })
        .collect();
    let speeds: Vec<f64> = sequences.iter().map(|p| p.seq.speed_kmh).collect();
    let mut labels: Vec<String> = Vec::new();
    let groups = segment::group(&speeds, cfg.segmentation.group_width_kmh)
        .into_iter()
        .map(|members| {
            let sp: Vec<f64> = members.iter().map(|&i| speeds[i]).collect();
            let mean = sp.iter().sum::<f64>() / sp.len() as f64;
            let label = segment::group_label(mean, &labels);
            labels.push(label.clone());
            PoolGroup {
                label,
                speed_kmh: mean,
                speeds_kmh: sp,
                members,
            }
        })
        .collect();
    let sample_rate_hz = measured
        .iter()
        .map(|m| m.measurement.sample_rate_hz)
        .find(|r| *r > 0.0)
        .unwrap_or(cfg.simulation.output_rate_hz);
    Pool {
        sequences,
        groups,
        sample_rate_hz,
    }
}

#[cfg(test)]
mod tests {
    use crate::segment;

    #[test]
    fn labels_stay_unique() {
        let a = segment::group_label(117.2, &[]);
        let b = segment::group_label(116.8, std::slice::from_ref(&a));
        assert_eq!(a, "117 km/h");
        assert_eq!(b, "116.8 km/h");
    }
}
