//! The engine: model track realisations, their response along each section, and campaigns
//! replayed on them.

use super::layout::CutWindows;
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::{Config, Quality};
use bogieval_model::freq;
use bogieval_model::grid::PeriodicGrid;
use bogieval_model::seeds;
use bogieval_model::{BogieSystem, FreqResponse, ModelError, Track, TrackSpec};
use bogieval_signal::BandFilter;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Largest spacing of the grid the response is integrated on, m. The squared response of the
/// shortest wavelength (3 m) has a period of 1.5 m, so on this grid its fastest part is
/// aliased; over a window of hundreds of metres that leaves an error of about 1e-3 of the
/// window's RMS (measured against the exact windowed RMS in the tests), against the 3-15 %
/// spreads the replicates are for, at half the cost of a grid that resolves it.
const DX_MAX_M: f64 = 1.0;

/// The model track realisations every section of a replayed campaign is drawn from: `size`
/// tracks of the reference level, synthesised as the fixture synthesises its sections (eqs.
/// 1-5 over `track.length_m`, scaled by the configured rule, each by its own peak under
/// `peak` scaling) but without the fade-in of eq. 6, which only the first section of a route
/// from rest would have.
///
/// Track `i` has the seed `seeds::derive(seed, "predictive-pool", i)`. Under either scaling the
/// pool's RMS relative to its own mean does not depend on the UIC class or the level (the
/// class only sets the scale), so one pool serves every group.
#[derive(Debug, Clone)]
pub struct TrackPool {
    spec: TrackSpec,
    tracks: Vec<Track>,
    seed: u64,
}

impl TrackPool {
    /// Synthesise the pool (in parallel; the same on every thread count).
    pub fn new(
        cfg: &Config,
        quality: Quality,
        size: usize,
        seed: u64,
    ) -> Result<TrackPool, ModelError> {
        if size == 0 {
            return Err(ModelError::InvalidParameter {
                name: "comparison.pool_tracks".into(),
                value: 0.0,
                expected: "at least 1".into(),
            });
        }
        let mut spec =
            TrackSpec::from_config(&cfg.track, cfg.track.vehicle_top_speed_kmh, quality)?;
        spec.fade_in_m = 0.0;
        let tracks = (0..size)
            .into_par_iter()
            .map(|i| Track::synthesize(&spec, seeds::derive(seed, "predictive-pool", i as u64)))
            .collect();
        Ok(TrackPool { spec, tracks, seed })
    }

    /// Number of tracks.
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// True when the pool holds no track (never: [`TrackPool::new`] refuses size 0).
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The seed the pool was derived from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The spec the tracks were drawn from.
    pub fn spec(&self) -> &TrackSpec {
        &self.spec
    }
}

/// The integral of the squared response over every piece of a set of windows, for every pool
/// track, at one speed: the expensive part, done once per group.
pub(crate) struct WindowTable {
    pub windows: CutWindows,
    /// `integrals[(j * pool + p) * 4 + c]`: piece j on pool track p, channel c,
    /// (m/s^2)^2 m. Piece-major, so replaying one piece for many replicates reads one small
    /// block.
    integrals: Vec<f32>,
    pool: usize,
    /// The expected steady-state RMS per channel of the tracks it uses, m/s^2: their mean
    /// K_eta times the unit RMS (what the model's own simulation estimates, up to its
    /// sampling error).
    pub expected_rms: PerChannel<f64>,
}

impl WindowTable {
    /// Number of pool tracks the table holds (the replicates draw from `0..tracks()`).
    pub fn tracks(&self) -> usize {
        self.pool
    }
}

impl WindowTable {
    /// Window `i`'s RMS per channel when section `s` is pool track `assign(s)`, m/s^2.
    #[inline]
    pub fn window_rms(&self, i: usize, assign: impl Fn(usize) -> usize) -> [f64; 4] {
        let (j0, j1) = (self.windows.starts[i], self.windows.starts[i + 1]);
        let mut ms = [0.0f64; 4];
        for j in j0..j1 {
            let p = assign(self.windows.pieces[j].section);
            let base = (j * self.pool + p) * 4;
            for (m, v) in ms.iter_mut().zip(&self.integrals[base..base + 4]) {
                *m += f64::from(*v);
            }
        }
        let len = self.windows.lengths_m[i];
        ms.map(|m| (m.max(0.0) / len).sqrt())
    }

    /// Add the RMS of windows `windows` to `acc[k]` for replicates `b0 + k`, per channel,
    /// m/s^2 (window by window, so each piece's block stays in cache across replicates).
    pub fn accumulate(
        &self,
        windows: std::ops::Range<usize>,
        assign: &Assignments,
        b0: usize,
        acc: &mut [[f64; 4]],
    ) {
        for i in windows {
            for (k, a) in acc.iter_mut().enumerate() {
                let r = self.window_rms(i, |s| assign.get(s, b0 + k));
                for (x, y) in a.iter_mut().zip(r) {
                    *x += y;
                }
            }
        }
    }

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.windows.lengths_m.len()
    }
}

/// Build the tables of several window sets at one speed in one pass over the pool (each pool
/// track's response is computed once and integrated over every set's pieces). Set `i` uses
/// the first `sets[i].1` pool tracks (at most all of them).
pub(crate) fn window_tables(
    cfg: &Config,
    pool: &TrackPool,
    speed_kmh: f64,
    filter: Option<&dyn BandFilter>,
    sets: Vec<(CutWindows, usize)>,
) -> Result<Vec<WindowTable>, ModelError> {
    let sets: Vec<(CutWindows, usize)> = sets
        .into_iter()
        .map(|(w, k)| (w, k.clamp(1, pool.len())))
        .collect();
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let spec = &pool.spec;
    let fr = FreqResponse::new(&sys, spec, speed_kmh)?;
    let grid = PeriodicGrid::new(spec.d_omega, spec.len(), DX_MAX_M);
    let h = grid.h;
    let reach = sets
        .iter()
        .flat_map(|s| s.0.pieces.iter().map(|p| p.b_m))
        .fold(0.0f64, f64::max);
    let n = (reach / h).ceil() as usize + 2;
    let carrier = freq::carrier(spec.omega0, h, n);
    // per_track[p][set] = the set's piece integrals on track p, piece-major by channel.
    let used = sets.iter().map(|s| s.1).max().unwrap_or(0);
    let per_track: Vec<Vec<Vec<[f32; 4]>>> = pool.tracks[..used]
        .par_iter()
        .enumerate()
        .map(|(ti, track)| {
            let cum = fr.steady_square_integral(track, filter, &grid, &carrier);
            // Between grid points the running integral is interpolated linearly (its error is
            // second order in h, a fraction of a per mille of a window).
            let at = |c: usize, x: f64| -> f64 {
                let cum = cum.get(CHANNELS[c]);
                let u = (x / h).clamp(0.0, (n - 1) as f64);
                let j = (u.floor() as usize).min(n - 2);
                let f = u - j as f64;
                cum[j] + f * (cum[j + 1] - cum[j])
            };
            sets.iter()
                .map(|(set, k)| {
                    if ti >= *k {
                        return Vec::new();
                    }
                    set.pieces
                        .iter()
                        .map(|p| std::array::from_fn(|c| (at(c, p.b_m) - at(c, p.a_m)) as f32))
                        .collect()
                })
                .collect()
        })
        .collect();
    let ms_unit = fr.unit_mean_square(spec, filter);
    Ok(sets
        .into_iter()
        .enumerate()
        .map(|(si, (windows, np))| {
            let pieces = windows.pieces.len();
            let mut integrals = vec![0.0f32; pieces * np * 4];
            for (p, t) in per_track[..np].iter().enumerate() {
                for (j, v) in t[si].iter().enumerate() {
                    integrals[(j * np + p) * 4..(j * np + p) * 4 + 4].copy_from_slice(v);
                }
            }
            // Each set is replayed against its own tracks: their expected RMS.
            let mean_k = pool.tracks[..np].iter().map(|t| t.k_eta()).sum::<f64>() / np as f64;
            WindowTable {
                windows,
                integrals,
                pool: np,
                expected_rms: ms_unit.map(|_, m| mean_k * m.sqrt()),
            }
        })
        .collect())
}

/// Which pool track each section is in each replicate: drawn with replacement, so a replicate
/// campaign's sections are independent draws from the pool's distribution (without
/// replacement they would understate the spread of a long campaign's mean by the
/// finite-population factor). Replicate b's draws come from the stream
/// `seeds::derive(seed, purpose, b)`, in section order; they are stored section-major.
pub(crate) struct Assignments {
    replicates: usize,
    /// `idx[s * replicates + b]`.
    idx: Vec<u32>,
}

impl Assignments {
    pub fn draw(
        seed: u64,
        purpose: &str,
        replicates: usize,
        sections: usize,
        pool: usize,
    ) -> Assignments {
        let per_rep: Vec<Vec<u32>> = (0..replicates)
            .into_par_iter()
            .map(|b| {
                let mut rng = ChaCha8Rng::seed_from_u64(seeds::derive(seed, purpose, b as u64));
                (0..sections)
                    .map(|_| rng.random_range(0..pool) as u32)
                    .collect()
            })
            .collect();
        let mut idx = vec![0u32; replicates * sections];
        for (b, r) in per_rep.iter().enumerate() {
            for (s, &p) in r.iter().enumerate() {
                idx[s * replicates + b] = p;
            }
        }
        Assignments { replicates, idx }
    }

    /// Pool track of section `s` in replicate `b`.
    #[inline]
    pub fn get(&self, s: usize, b: usize) -> usize {
        self.idx[s * self.replicates + b] as usize
    }
}

#[cfg(test)]
mod tests {
    use super::super::layout::{Sections, SequencePlace};
    use super::*;
    use bogieval_signal::{Band, BandPass};

    /// The window integrals reproduce the exact windowed RMS of the steady-state response
    /// (the frequency-domain solver's own reference, cross terms included), filtered.
    #[test]
    fn window_rms_equals_the_exact_windowed_rms() {
        let cfg = Config::default();
        let pool = TrackPool::new(&cfg, Quality::QN2, 3, 7).unwrap();
        let speed = 117.0;
        let band = Band::for_speed(speed, 3.0, 120.0);
        let filter = BandPass::with_design_rate(band, &cfg.filter, 2048.0).unwrap();
        let places = [
            SequencePlace {
                route: 0,
                x_start_m: 137.3,
                length_m: 650.0,
            },
            SequencePlace {
                route: 0,
                x_start_m: 1700.0,
                length_m: 650.0,
            },
        ];
        let mut sections = Sections::default();
        let cut = sections.cut(&places, cfg.track.length_m);
        let tables = window_tables(&cfg, &pool, speed, Some(&filter), vec![(cut, 3)]).unwrap();
        let t = &tables[0];
        let sys = BogieSystem::new(&cfg.vehicle).unwrap();
        let fr = FreqResponse::new(&sys, pool.spec(), speed).unwrap();
        for p in 0..pool.len() {
            // Window 0 lies inside section 0.
            let got = PerChannel::from_array(t.window_rms(0, |_| p));
            let want = fr.windowed_rms(&pool.tracks[p], 137.3, 787.3, Some(&filter));
            for c in CHANNELS {
                let (g, w) = (*got.get(c), *want.get(c));
                assert!((g / w - 1.0).abs() < 1.5e-3, "track {p} {c}: {g} vs {w}");
            }
            // Window 1 crosses into section 1: its mean square is the length-weighted sum of
            // the two sections' pieces.
            let q = (p + 1) % pool.len();
            let got = PerChannel::from_array(t.window_rms(1, |s| [p, q][s]));
            let a = fr.windowed_rms(&pool.tracks[p], 1700.0, 2000.0, Some(&filter));
            let b = fr.windowed_rms(&pool.tracks[q], 0.0, 350.0, Some(&filter));
            for c in CHANNELS {
                let want = ((300.0 * a.get(c).powi(2) + 350.0 * b.get(c).powi(2)) / 650.0).sqrt();
                assert!((got.get(c) / want - 1.0).abs() < 1.5e-3, "{c}");
            }
        }
        // The expected RMS is the pool's mean K_eta times the unit RMS.
        let unit = fr.unit_mean_square(pool.spec(), Some(&filter));
        let mean_k = pool.tracks.iter().map(|t| t.k_eta()).sum::<f64>() / 3.0;
        assert!((t.expected_rms.axle1 / (mean_k * unit.axle1.sqrt()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn assignments_repeat_and_cover_the_pool() {
        let a = Assignments::draw(5, "predictive-replicate", 4, 1000, 16);
        let b = Assignments::draw(5, "predictive-replicate", 6, 1000, 16);
        let col = |x: &Assignments, r: usize| (0..1000).map(|s| x.get(s, r)).collect::<Vec<_>>();
        // Replicate 3 is the same whatever the number of replicates; replicates differ.
        assert_eq!(col(&a, 3), col(&b, 3));
        assert_ne!(col(&a, 3), col(&a, 2));
        let c = col(&a, 3);
        assert!((0..16).all(|p| c.contains(&p)) && c.iter().all(|&p| p < 16));
    }
}
