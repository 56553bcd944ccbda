//! Reuse of synthesised tracks across requests.
//!
//! A realisation's K_eta, achieved peak and achieved sigma depend on the track spec and the
//! seed, not on the run speed: every speed of one UIC speed class and level draws the same
//! components and phases. Under the frequency-domain solver those three numbers are all a
//! realisation needs from its track, and synthesising it (phases, the peak search by inverse
//! FFT and Newton) is most of the cost of a request. A campaign simulates each of its speed
//! groups at every level and a sweep many speeds, so the same tracks come back many times;
//! [`TrackMemo`] computes each once. The values are the ones [`Track::synthesize`] gives,
//! bit for bit, so a memo changes no result.

use super::simulate::spec_for;
use super::{Track, TrackSpec};
use bogieval_core::config::{Config, Method, SpeedClassRule};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// What the frequency-domain route takes from one realisation's track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSummary {
    /// K_eta of eq. 5 (dimensionless).
    pub k_eta: f64,
    /// Largest |eta| over [0, L] after scaling, mm.
    pub peak_mm: f64,
    /// Standard deviation of the components in the spec's sigma band after scaling, mm.
    pub sigma_mm: f64,
}

impl TrackSummary {
    /// The summary of a synthesised track.
    pub fn of(track: &Track) -> TrackSummary {
        let (lo_m, hi_m) = track.spec().sigma_band_m;
        TrackSummary {
            k_eta: track.k_eta(),
            peak_mm: track.achieved_peak_mm(),
            sigma_mm: track.achieved_sigma_band_mm(lo_m, hi_m),
        }
    }
}

/// Everything of a spec a track depends on (all but the run speed), as bits, plus the seed.
type Key = (Vec<u64>, u64);

fn key(spec: &TrackSpec, seed: u64) -> Key {
    let mut k = vec![
        spec.quality as u64,
        spec.scaling as u64,
        spec.eta_adm_mm.to_bits(),
        spec.sigma_uic_mm.to_bits(),
        spec.psd_a.to_bits(),
        spec.omega_c.to_bits(),
        spec.omega_r.to_bits(),
        spec.omega0.to_bits(),
        spec.d_omega.to_bits(),
        spec.fade_in_m.to_bits(),
        spec.length_m.to_bits(),
        spec.sigma_band_m.0.to_bits(),
        spec.sigma_band_m.1.to_bits(),
    ];
    k.extend(spec.amplitudes_m.iter().map(|a| a.to_bits()));
    (k, seed)
}

/// A thread-safe memo of [`TrackSummary`] by (spec, seed); share one across the requests of a
/// campaign or sweep.
#[derive(Debug, Default)]
pub struct TrackMemo {
    map: Mutex<HashMap<Key, Arc<OnceLock<TrackSummary>>>>,
}

impl TrackMemo {
    /// An empty memo.
    pub fn new() -> TrackMemo {
        TrackMemo::default()
    }

    /// The summary of `Track::synthesize(spec, seed)`, synthesised on first use. A thread
    /// asking for a track another is synthesising waits for it (campaign groups start on the
    /// same seeds at once), so each track is synthesised once.
    pub fn summary(&self, spec: &TrackSpec, seed: u64) -> TrackSummary {
        let cell = self.lock().entry(key(spec, seed)).or_default().clone();
        *cell.get_or_init(|| TrackSummary::of(&Track::synthesize(spec, seed)))
    }

    /// Synthesise ahead the tracks a campaign's frequency-domain simulations will use, when
    /// they are known before the recordings are read: with the `vehicle` speed-class rule every
    /// run speed has the vehicle's class, so the tracks are those of `simulation.seed ..
    /// + realizations` at each compared level. Campaigns run this while reading, on the cores
    /// the reading leaves idle. Does nothing under the `run` rule or another solver.
    pub fn prewarm(&self, cfg: &Config) {
        if cfg.track.speed_class != SpeedClassRule::Vehicle || cfg.simulation.method != Method::Freq
        {
            return;
        }
        let specs: Vec<TrackSpec> = cfg
            .comparison
            .qualities
            .iter()
            .filter_map(|&q| {
                spec_for(cfg, cfg.track.vehicle_top_speed_kmh, q, cfg.track.scaling).ok()
            })
            .collect();
        let seed = cfg.simulation.seed;
        let jobs: Vec<(&TrackSpec, u64)> = specs
            .iter()
            .flat_map(|s| {
                (0..cfg.simulation.realizations as u64).map(move |r| (s, seed.wrapping_add(r)))
            })
            .collect();
        jobs.par_iter().for_each(|&(s, seed)| {
            self.summary(s, seed);
        });
    }

    /// Number of tracks held.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// True when no track has been synthesised yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Key, Arc<OnceLock<TrackSummary>>>> {
        // A panic elsewhere cannot leave a half-written entry: insert is one call.
        self.map.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bogieval_core::config::Quality;

    #[test]
    fn prewarming_holds_what_a_campaign_asks_for() {
        let mut cfg = Config::default();
        cfg.simulation.realizations = 7;
        let memo = TrackMemo::new();
        memo.prewarm(&cfg);
        let levels = cfg.comparison.qualities.len();
        assert_eq!(memo.len(), 7 * levels);
        // A group at any speed asks for the same tracks: nothing new is synthesised.
        for &q in &cfg.comparison.qualities {
            let spec = spec_for(&cfg, 83.0, q, cfg.track.scaling).unwrap();
            for r in 0..7 {
                memo.summary(&spec, cfg.simulation.seed + r);
            }
        }
        assert_eq!(memo.len(), 7 * levels);
        cfg.track.speed_class = SpeedClassRule::Run;
        let other = TrackMemo::new();
        other.prewarm(&cfg);
        assert!(other.is_empty());
    }

    #[test]
    fn same_class_and_level_share_tracks_and_values_are_bit_identical() {
        let cfg = Config::default();
        let memo = TrackMemo::new();
        let a = TrackSpec::from_config(&cfg.track, 125.0, Quality::QN2).unwrap();
        let b = TrackSpec::from_config(&cfg.track, 135.0, Quality::QN2).unwrap();
        assert_eq!(a.class_label, b.class_label, "both speeds in one UIC class");
        for seed in 0..3 {
            let direct = TrackSummary::of(&Track::synthesize(&a, seed));
            assert_eq!(memo.summary(&a, seed), direct);
            assert_eq!(memo.summary(&b, seed), direct);
        }
        assert_eq!(memo.len(), 3);
        let q1 = TrackSpec::from_config(&cfg.track, 125.0, Quality::QN1).unwrap();
        let s = memo.summary(&q1, 0);
        assert_eq!(memo.len(), 4, "another level is another track");
        assert_eq!(s, TrackSummary::of(&Track::synthesize(&q1, 0)));
    }
}
