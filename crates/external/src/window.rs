//! The runs set against the measured speed groups: each run's sequences within a group's
//! speed window, averaged into that run's value for the group.

use crate::read::RunMeasurement;
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::Config;
use bogieval_measure::Pool;

/// One run's value for a group.
#[derive(Debug, Clone, PartialEq)]
pub struct RunAtSpeed {
    /// The run's file, as named.
    pub source: String,
    /// Mean speed of the sequences used, km/h.
    pub speed_kmh: f64,
    /// How many of its sequences lie in the window.
    pub sequences: usize,
    /// Their mean band-passed RMS per channel, m/s^2.
    pub rms_mps2: PerChannel<f64>,
}

/// The runs at one group's speed.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupRuns {
    /// `[lo, hi]` km/h.
    pub window_kmh: [f64; 2],
    /// The runs with at least one sequence in the window, in the runs' order.
    pub runs: Vec<RunAtSpeed>,
}

/// The speed window of a group at `speed_kmh`: +- half the group width, km/h.
pub fn window_kmh(cfg: &Config, speed_kmh: f64) -> [f64; 2] {
    let h = 0.5 * cfg.segmentation.group_width_kmh;
    [speed_kmh - h, speed_kmh + h]
}

/// For every group of `pool` (in its order), the runs at its speed.
pub fn at_groups(runs: &[RunMeasurement], pool: &Pool, cfg: &Config) -> Vec<GroupRuns> {
    pool.groups
        .iter()
        .map(|g| {
            let w = window_kmh(cfg, g.speed_kmh);
            let runs = runs
                .iter()
                .filter_map(|r| {
                    let seqs: Vec<_> = r
                        .measurement
                        .sequences
                        .iter()
                        .filter(|s| s.speed_kmh >= w[0] && s.speed_kmh <= w[1])
                        .collect();
                    if seqs.is_empty() {
                        return None;
                    }
                    let n = seqs.len() as f64;
                    let mut sum = [0.0f64; 4];
                    for s in &seqs {
                        for c in CHANNELS {
                            sum[c.index()] += s.rms.get(c);
                        }
                    }
                    Some(RunAtSpeed {
                        source: r.path.clone(),
                        speed_kmh: seqs.iter().map(|s| s.speed_kmh).sum::<f64>() / n,
                        sequences: seqs.len(),
                        rms_mps2: PerChannel::from_fn(|c| sum[c.index()] / n),
                    })
                })
                .collect();
            GroupRuns {
                window_kmh: w,
                runs,
            }
        })
        .collect()
}
