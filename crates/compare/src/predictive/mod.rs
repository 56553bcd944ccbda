//! The predictive check: how a campaign's measured group means would scatter if the model were
//! right, found by replaying the campaign's own layout on model track.
//!
//! # Why
//! A campaign's sequences are not independent draws: neighbouring 20 s windows lie on the same
//! stretch of track, and in the model most of the spread of the RMS comes from the peak
//! scaling of eq. 5 (each 2000 m realisation is scaled by its own peak, so a whole section is
//! rough or smooth together; the model's own spread over realisations is about 9 %). Four
//! sequences on one section therefore tell little more than one, and a Student t interval over
//! them is far too narrow. Here the sampling distribution of the measured mean is not
//! assumed, it is simulated: the campaign is replayed B times on model track, with every
//! sequence where it was measured.
//!
//! # Method
//! 1. **Layout** ([`layout`]): every sequence at its place along its recording's route, the
//!    start from the GPS speed integrated from the recording's first fix ([`Odometer`]), the
//!    length speed x duration. Each recording is its own route.
//! 2. **Sections.** A route is cut into sections of `track.length_m` (2000 m) at the multiples
//!    of that length, as `bogieval fixture` builds its routes: in the model every section is an
//!    independent realisation scaled by its own peak. A window that crosses a section end has
//!    a piece on each side.
//! 3. **Pool** ([`TrackPool`]): `comparison.pool_tracks` realisations of the reference level.
//!    For each group speed, the steady-state response of every output to each pool track
//!    (frequency-domain solver, through the group's band-pass, by FFT on a grid of at most
//!    1 m) is squared and integrated over every piece (to about 1e-3 of a window's RMS).
//! 4. **Replicates.** In replicate b every section of every route draws a pool track (with
//!    replacement; seed `seeds::derive(seed, "predictive-replicate", b)`); a window's RMS is
//!    the root of its pieces' integrals over its length; the group mean per channel is divided
//!    by the pool's expected steady-state RMS. Replicate b of every group comes from the same
//!    draw, so the replicates carry the correlation between groups and between channels.
//! 5. **Blocks.** Each replicate also keeps its windows' RMS summed by block, (route, section
//!    of the window's midpoint), from which the between-block spread of every replicate is
//!    computed by recording and by section ([`crate::heterogeneity`]): what the
//!    campaign's own spread is tested against and studentised by.
//! 6. **Growth.** For the "how much more data" advice: the same for the group's sequences plus
//!    n more of the group's mean length end to end on fresh track, for n on a grid up to
//!    [`GROWTH_MAX_EXTRA`]; only the spread of the log mean is kept.
//!
//! # What it assumes
//! - The sections are what the model says track is: independent 2000 m realisations of the
//!   ORE B176 spectrum, each scaled by the configured rule. For a campaign made by `bogieval
//!   fixture` that is exactly true (up to its 50 m cross-fades and the fade-in of its first
//!   100 m); for real track it is the hypothesis under test: the interval is the one the
//!   campaign would have if real track varied along the line as the model's does. Track whose
//!   quality drifts over longer distances than 2000 m, or differs between recordings, makes
//!   the real spread wider: the blocks of step 5 are what the comparison tests that with and
//!   widens the intervals by.
//! - Different recordings run on different track. Two runs over the same line share it, and
//!   the interval is then too narrow.
//! - Steady state: the response at a point does not remember the previous section (the
//!   bogie's slowest mode decays within a few metres), and the finite-window effects of the
//!   measurement filter's start-up, which the 5 s margins keep out, are ignored.
//! - The group's sequences are simulated at the group's mean speed (their own speeds differ
//!   by at most `segmentation.group_width_kmh`).
//! - Measurement noise is not replayed: it adds to the measured spread, not to this one.

pub mod layout;
mod replay;

pub use layout::{GroupLayout, Odometer, SequencePlace};
pub use replay::TrackPool;

use crate::heterogeneity::{BlockLevel, BlockReplicates, block_spread_over};
use crate::{Growth, PredictedGroup, Predictive};
use bogieval_core::channel::PerChannel;
use bogieval_core::config::Config;
use bogieval_model::ModelError;
use bogieval_signal::BandFilter;
use layout::Sections;
use rayon::prelude::*;
use replay::{Assignments, WindowTable, window_tables};

/// Extra sequences the growth curve is evaluated at (0 is the campaign itself).
pub const GROWTH_GRID: [usize; 17] = [
    0, 1, 2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200, 300, 450, 720,
];

/// Most extra sequences the advice looks at (720 x 20 s = 4 h at one speed).
pub const GROWTH_MAX_EXTRA: usize = 720;

/// How many replicates, from which pool, with which seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveOptions {
    /// Replicated campaigns B.
    pub replicates: usize,
    /// Seed of the replicates' draws.
    pub seed: u64,
    /// Also compute the growth curves.
    pub growth: bool,
}

impl PredictiveOptions {
    /// `comparison.replicates` replicates seeded by `simulation.seed`, with growth curves.
    pub fn from_config(cfg: &Config) -> PredictiveOptions {
        PredictiveOptions {
            replicates: cfg.comparison.replicates,
            seed: cfg.simulation.seed,
            growth: true,
        }
    }
}

/// The method in words, as reports print it.
pub fn describe(pool: &TrackPool, opts: &PredictiveOptions, section_m: f64) -> String {
    format!(
        "predictive check: the campaign replayed {} times on model track, every sequence at \
         its place along its recording's route (GPS distance), each route cut into independent \
         {section_m} m sections drawn from {} {} realisations ({} scaling, seeds derived from \
         {}); window RMS from the frequency-domain response through the group's band-pass. \
         Assumes real track varies along the line as the model's sections do and that \
         different recordings ran on different track",
        opts.replicates,
        pool.len(),
        pool.spec().quality,
        pool.spec().scaling.name(),
        pool.seed(),
    )
}

/// Replay a campaign: `groups` are the speed groups' layouts (routes numbered across the whole
/// campaign), `filters` the band-pass each group was measured through (`None`: unfiltered).
pub fn predict(
    cfg: &Config,
    groups: &[GroupLayout],
    filters: &[Option<&dyn BandFilter>],
    pool: &TrackPool,
    opts: &PredictiveOptions,
) -> Result<Predictive, ModelError> {
    if opts.replicates < 2 {
        return Err(ModelError::InvalidParameter {
            name: "comparison.replicates".into(),
            value: opts.replicates as f64,
            expected: "at least 2".into(),
        });
    }
    let section_m = cfg.track.length_m;
    let mut sections = Sections::default();
    let cuts: Vec<_> = groups
        .iter()
        .map(|g| sections.cut(&g.places, section_m))
        .collect();
    let n_sections = sections.len();

    // Per group: its own windows and, for the growth curve, fresh windows end to end.
    let mut tables: Vec<(WindowTable, Option<(WindowTable, usize)>)> = Vec::new();
    for (i, (g, cut)) in groups.iter().zip(cuts).enumerate() {
        let mut sets = vec![(cut, pool.len())];
        let mut fresh_sections = 0;
        let grow = opts.growth && !g.places.is_empty();
        if grow {
            let len = g.distance_m() / g.places.len() as f64;
            let mut fresh = Sections::default();
            let ext = GroupLayout::contiguous(g.speed_kmh, GROWTH_MAX_EXTRA, len);
            sets.push((fresh.cut(&ext.places, section_m), GROWTH_POOL));
            fresh_sections = fresh.len();
        }
        let filter = filters.get(i).copied().flatten();
        let mut made = window_tables(cfg, pool, g.speed_kmh, filter, sets)?.into_iter();
        let own = made.next().expect("one table per set");
        tables.push((own, made.next().map(|t| (t, fresh_sections))));
    }

    let p = pool.len();
    let b = opts.replicates;
    let assign = Assignments::draw(opts.seed, "predictive-replicate", b, n_sections, p);
    let mut out_groups = Vec::with_capacity(groups.len());
    for (gi, (g, (own, ext))) in groups.iter().zip(&tables).enumerate() {
        // Per replicate, the windows' RMS summed by block (route, section of the midpoint):
        // the group sums and the between-block spreads come from them.
        let cut = BlockCut::of(&g.places, section_m);
        let by_block = add_windows_by_block(own, &cut.section_of, cut.n_sections(), &assign, b);
        let sums: Vec<[f64; 4]> = by_block
            .iter()
            .map(|blocks| {
                blocks.iter().fold([0.0; 4], |mut a, s| {
                    for (x, y) in a.iter_mut().zip(s) {
                        *x += y;
                    }
                    a
                })
            })
            .collect();
        let blocks = cut.replicates(&by_block, g.channels);
        drop(by_block);
        let n_own = own.len();
        let mu = own.expected_rms;
        let relative = |acc: &[f64; 4], n: usize| {
            PerChannel::from_fn(|c| acc[c.index()] / n.max(1) as f64 / mu.get(c))
        };
        let relative_means: Vec<PerChannel<f64>> =
            sums.iter().map(|acc| relative(acc, n_own)).collect();
        let mut growth = Vec::new();
        if let Some((ext, fresh)) = ext {
            // The advice needs only a spread: fewer replicates do.
            let nb = b.min(GROWTH_REPLICATES);
            let fa = Assignments::draw(
                opts.seed,
                &format!("predictive-growth-{gi}"),
                nb,
                *fresh,
                ext.tracks(),
            );
            let mut acc = sums[..nb].to_vec();
            let mut k = 0;
            for &extra in &GROWTH_GRID {
                add_windows(ext, k..extra, &fa, &mut acc);
                k = extra;
                growth.push(Growth {
                    extra_sequences: extra,
                    log_sd: PerChannel::from_fn(|c| {
                        let v: Vec<f64> = acc
                            .iter()
                            .map(|a| relative(a, n_own + extra).get(c).ln())
                            .collect();
                        sd(&v)
                    }),
                });
            }
        }
        let mut ids: Vec<usize> = own.windows.pieces.iter().map(|p| p.section).collect();
        ids.sort_unstable();
        ids.dedup();
        out_groups.push(PredictedGroup {
            relative_means,
            distance_m: g.distance_m(),
            sections: ids.len(),
            sequence_length_m: if g.places.is_empty() {
                0.0
            } else {
                g.distance_m() / g.places.len() as f64
            },
            growth,
            blocks,
        });
    }
    Ok(Predictive {
        method: describe(pool, opts, section_m),
        replicates: opts.replicates,
        pool_tracks: pool.len(),
        seed: opts.seed,
        section_length_m: section_m,
        groups: out_groups,
    })
}

/// Replicates per chunk of the parallel replay.
const CHUNK: usize = 256;

/// Replicates of the growth curve, and the pool tracks its fresh sections are drawn from: it
/// only needs a standard deviation, for advice given as "about".
const GROWTH_REPLICATES: usize = 1000;
const GROWTH_POOL: usize = 128;

/// Add the RMS of windows `range` of `table` to `acc[b]` for every replicate b, in parallel.
fn add_windows(
    table: &WindowTable,
    range: std::ops::Range<usize>,
    assign: &Assignments,
    acc: &mut [[f64; 4]],
) {
    let range = range.start.min(table.len())..range.end.min(table.len());
    acc.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(ci, chunk)| table.accumulate(range.clone(), assign, ci * CHUNK, chunk));
}

/// The windows' RMS of every replicate summed by section block: `out[b][j]` per channel.
fn add_windows_by_block(
    table: &WindowTable,
    block_of: &[usize],
    n_blocks: usize,
    assign: &Assignments,
    b: usize,
) -> Vec<Vec<[f64; 4]>> {
    let mut acc = vec![vec![[0.0f64; 4]; n_blocks]; b];
    acc.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(ci, chunk)| {
            for (i, &j) in block_of.iter().enumerate().take(table.len()) {
                for (k, a) in chunk.iter_mut().enumerate() {
                    let r = table.window_rms(i, |s| assign.get(s, ci * CHUNK + k));
                    for (x, y) in a[j].iter_mut().zip(r) {
                        *x += y;
                    }
                }
            }
        });
    acc
}

/// The between-block spread of one replicate's block sums: per channel and channel mean.
type BlockSpreadFn<'a> = dyn Fn(&[[f64; 4]]) -> ([f64; 4], f64) + Sync + 'a;

/// A group's sequences cut into blocks: by (route, 2000 m section of the window's midpoint),
/// and those grouped by route.
struct BlockCut {
    /// Section block of each window, numbered in order of first use.
    section_of: Vec<usize>,
    /// Route block of each section block, numbered in order of first use.
    route_of_section: Vec<usize>,
    n_routes: usize,
}

impl BlockCut {
    fn of(places: &[SequencePlace], section_m: f64) -> BlockCut {
        let mut sections = std::collections::HashMap::new();
        let mut routes = std::collections::HashMap::new();
        let mut route_of_section = Vec::new();
        let section_of = places
            .iter()
            .map(|p| {
                let k = ((p.x_start_m + 0.5 * p.length_m) / section_m).floor() as i64;
                let next = sections.len();
                *sections.entry((p.route, k)).or_insert_with(|| {
                    let nr = routes.len();
                    route_of_section.push(*routes.entry(p.route).or_insert(nr));
                    next
                })
            })
            .collect();
        BlockCut {
            section_of,
            route_of_section,
            n_routes: routes.len(),
        }
    }

    fn n_sections(&self) -> usize {
        self.route_of_section.len()
    }

    /// The block levels with at least two blocks (recordings, then sections when they cut
    /// finer), with every replicate's between-block spread.
    fn replicates(
        &self,
        by_block: &[Vec<[f64; 4]>],
        channels: bogieval_core::channel::ChannelSet,
    ) -> Vec<BlockReplicates> {
        let counts_sec = {
            let mut c = vec![0usize; self.n_sections()];
            for &j in &self.section_of {
                c[j] += 1;
            }
            c
        };
        let counts_route = {
            let mut c = vec![0usize; self.n_routes];
            for (j, &k) in counts_sec.iter().enumerate() {
                c[self.route_of_section[j]] += k;
            }
            c
        };
        let to_routes = |blocks: &[[f64; 4]]| {
            let mut r = vec![[0.0f64; 4]; self.n_routes];
            for (j, s) in blocks.iter().enumerate() {
                for (x, y) in r[self.route_of_section[j]].iter_mut().zip(s) {
                    *x += y;
                }
            }
            r
        };
        let spreads = |f: &BlockSpreadFn<'_>| {
            let both: Vec<([f64; 4], f64)> = by_block.par_iter().map(|b| f(b)).collect();
            let per = both
                .iter()
                .map(|(p, _)| PerChannel::from_array(*p))
                .collect();
            let mean = both.iter().map(|(_, m)| *m).collect();
            (per, mean)
        };
        let mut out = Vec::new();
        if self.n_routes >= 2 {
            let (spread, spread_mean) =
                spreads(&|b| block_spread_over(&to_routes(b), &counts_route, channels));
            out.push(BlockReplicates {
                level: BlockLevel::Recordings,
                n_blocks: self.n_routes,
                block_of: self
                    .section_of
                    .iter()
                    .map(|&j| self.route_of_section[j])
                    .collect(),
                spread,
                spread_mean,
            });
        }
        if self.n_sections() >= 2 && self.n_sections() > self.n_routes {
            let (spread, spread_mean) = spreads(&|b| block_spread_over(b, &counts_sec, channels));
            out.push(BlockReplicates {
                level: BlockLevel::Sections,
                n_blocks: self.n_sections(),
                block_of: self.section_of.clone(),
                spread,
                spread_mean,
            });
        }
        out
    }
}

/// A run at constant speed, laid out by [`contiguous_replicates`].
#[derive(Clone, Copy)]
pub struct ConstantRun<'a> {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// The band-pass the windows are measured through (`None`: unfiltered).
    pub filter: Option<&'a dyn BandFilter>,
    /// Length of one window, m (speed x sequence duration).
    pub window_m: f64,
}

/// The replicates of a constant-speed run: `max(counts)` windows end to end on one route;
/// for each `n` of `counts` (ascending) and each of `opts.replicates` replicates, the relative
/// mean of the first n windows per channel (`out[k][b]`). What `bogieval plan` evaluates the
/// rule on.
pub fn contiguous_replicates(
    cfg: &Config,
    pool: &TrackPool,
    run: &ConstantRun,
    counts: &[usize],
    opts: &PredictiveOptions,
) -> Result<Vec<Vec<PerChannel<f64>>>, ModelError> {
    let max = counts.iter().copied().max().unwrap_or(0);
    let layout = GroupLayout::contiguous(run.speed_kmh, max, run.window_m);
    let mut sections = Sections::default();
    let cut = sections.cut(&layout.places, cfg.track.length_m);
    let n_sections = sections.len();
    let table = window_tables(
        cfg,
        pool,
        run.speed_kmh,
        run.filter,
        vec![(cut, pool.len())],
    )?
    .pop()
    .expect("one table");
    let assign = Assignments::draw(
        opts.seed,
        "plan-replicate",
        opts.replicates,
        n_sections,
        pool.len(),
    );
    let mu = table.expected_rms;
    let mut acc = vec![[0.0f64; 4]; opts.replicates];
    let mut k = 0;
    Ok(counts
        .iter()
        .map(|&n| {
            add_windows(&table, k..n, &assign, &mut acc);
            k = n;
            acc.iter()
                .map(|a| PerChannel::from_fn(|c| a[c.index()] / n.max(1) as f64 / mu.get(c)))
                .collect()
        })
        .collect())
}

/// Sample standard deviation (0 for fewer than two values).
fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}
