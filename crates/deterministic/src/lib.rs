//! The deterministic route (DESIGN section 10): the model run over the measured (or estimated)
//! track and compared with the recording signal against signal.
//!
//! Owns: the signal-against-signal route and `estimate-track`. Must not import calibrate,
//! fixture or the reports; it uses the measuring pipeline of `bogieval-measure` (the same
//! windows and filters as the statistical route) and the exit status of `bogieval-compare`.
//!
//! The statistical route asks two questions at once (is the track of the assumed quality, is
//! the bogie model right?). With the track known the second is asked alone, as vehicle
//! acceptance does it (EN 14363, DynoTRAIN): the same stretch of line, simulated and measured.
//!
//! Steps of [`run`], for one recording and one geometry file:
//! 1. [`profile`]: the geometry on a uniform grid, its gaps, the band it was filtered to.
//! 2. [`bogieval_measure::segment::chainage`]: axle 1's chainage from the integrated GPS speed plus `--chainage-start`.
//! 3. The recording's 20 s sequences, exactly as the statistical route cuts them, each
//!    band-passed over its context like the measurement ([`bogieval_measure::pipeline::filter_lanes`]),
//!    in the band of its speed for the wavelengths the measurement and the geometry share.
//! 4. [`align`]: the common chainage offset from the cross-correlation of measured and
//!    simulated axle-box signals (credible or refused), refined per sequence.
//! 5. [`simulate`]: the exact solver over each sequence's context (plus a lead-in) along its
//!    GPS trajectory, speed variations included, filtered through the same band-pass.
//! 6. [`compare`]: correlation and RMS deviation per sequence and channel, the verdict;
//!    [`transmissibility`]: frame / axle-box H1 with coherence against the model's.
//!
//! [`run`] takes a recording held whole (tests, fixtures, a file the streaming readers do not
//! take); [`streamed::run_file`] gives the same result from a file read twice as a stream,
//! memory flat in its length: the alignment needs of each sequence only its correlation sums
//! ([`align::SumsTotal`]), and the comparison of each sequence only its own samples. Both run
//! the same per-sequence steps (the private `route` module), and both take the simulated side
//! of a sequence from a [`simulate::Simulated`].
//!
//! [`estimate`] is the way back: the track from the two axle-box accelerations
//! (`bogieval estimate-track`), so that the frame channels can be validated on the campaign's
//! own track.
//!
//! Conventions: chainage in m along the line in the direction of travel, of axle 1 unless said
//! otherwise (axle 2 is a wheelbase `2 a_b` behind); times in s from the recording's first
//! sample; an offset `d` means true chainage = GPS chainage + d.

pub mod align;
pub mod compare;
pub mod direction;
pub mod estimate;
pub mod external;
pub mod profile;
mod route;
pub mod simulate;
pub mod streamed;
pub mod transmissibility;

pub use compare::{DeterministicOutcome, DeterministicVerdict, NotCompared, SequenceComparison};
pub use direction::ChainageDirection;
pub use profile::{Gap, GeometryBand, Profile};

use align::{Alignment, SequenceSums};
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::{Config, DeterministicThresholds};
use bogieval_core::recording::Recording;
use bogieval_ingest::geometry::TrackGeometry;
use bogieval_measure::segment::chainage::Chainage;
use bogieval_measure::segment::{self, Sequence};
use bogieval_signal::{BandPass, CrossSpectra};
use rayon::prelude::*;
use route::{Groups, Pooled, Setup, View};
use serde::Serialize;
use thiserror::Error;
use transmissibility::Transmissibility;

/// Why the deterministic route cannot run at all.
#[derive(Debug, Error)]
pub enum DeterministicError {
    /// The recording has no GPS speed, so no chainage.
    #[error("the recording has no GPS speed, so its chainage is unknown: give a GPS log (`--gps`)")]
    NoSpeed,
    /// The geometry cannot be used.
    #[error("track geometry: {0}")]
    Geometry(String),
    /// The geometry's band and the measurement's do not overlap.
    #[error(
        "the geometry's band ({geometry}) and the measurement band ({lo}-{hi} m, `filter` \
         section) share no wavelength: nothing can be compared"
    )]
    NoCommonBand {
        /// The geometry's band in words.
        geometry: String,
        /// Measurement band, m.
        lo: f64,
        /// Measurement band, m.
        hi: f64,
    },
    /// The model refused its parameters or input.
    #[error("model: {0}")]
    Model(#[from] bogieval_model::ModelError),
    /// The recording cannot be filtered at its rate.
    #[error("filter: {0}")]
    Signal(#[from] bogieval_signal::SignalError),
    /// A recording that cannot be used (too short, ...).
    #[error("recording `{source_name}`: {message}")]
    Recording {
        /// The recording.
        source_name: String,
        /// What is wrong.
        message: String,
    },
}

/// What the route is run with, besides the config.
#[derive(Debug, Clone, PartialEq)]
pub struct DeterministicOptions {
    /// Chainage of axle 1 at the recording's first sample, m (before alignment).
    pub chainage_start_m: f64,
    /// The band the geometry was filtered to.
    pub band: GeometryBand,
    /// Whether the recording's chainage grows or falls with the distance run.
    pub direction: ChainageDirection,
}

impl Default for DeterministicOptions {
    fn default() -> Self {
        DeterministicOptions {
            chainage_start_m: 0.0,
            band: GeometryBand::Raw,
            direction: ChainageDirection::Increasing,
        }
    }
}

/// The geometry as the report describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryInfo {
    /// The file.
    pub file: String,
    /// Its grid spacing, m.
    pub spacing_m: f64,
    /// First chainage, m.
    pub chainage_from_m: f64,
    /// Last chainage, m.
    pub chainage_to_m: f64,
    /// Whether its level is the mean of two rails.
    pub sides_averaged: bool,
    /// Which columns were read, their unit, the encoding and the row order, in words.
    pub columns: String,
    /// Whether the recording's chainage grew or fell along the run.
    pub chainage_direction: ChainageDirection,
    /// Whether irregular spacing was resampled.
    pub resampled: bool,
    /// The band it was filtered to.
    pub band: GeometryBand,
    /// The recording it was estimated from (`bogieval estimate-track`), if it was.
    pub estimated_from: Option<String>,
    /// Its gaps.
    pub gaps: Vec<Gap>,
}

/// How the simulation was made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationInfo {
    /// The solver in words.
    pub solver: String,
    /// Integration rate, Hz.
    pub internal_rate_hz: f64,
    /// Output rate (the recording's), Hz.
    pub output_rate_hz: f64,
    /// Lead-in before each context, s.
    pub lead_in_s: f64,
}

/// One sequence's measured and simulated signals for an overlay plot: a stretch of the window,
/// decimated for drawing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Overlay {
    /// The speed group.
    pub group: String,
    /// The sequence's number.
    pub index: usize,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Band-passed measurement per channel, m/s^2.
    pub measured_mps2: PerChannel<Vec<f64>>,
    /// Band-passed simulation per channel, m/s^2.
    pub simulated_mps2: PerChannel<Vec<f64>>,
}

/// Everything the deterministic route found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeterministicResult {
    /// The recording.
    pub recording: String,
    /// The geometry.
    pub geometry: GeometryInfo,
    /// The band compared, shortest wavelength, m.
    pub wavelength_min_m: f64,
    /// The band compared, longest wavelength, m.
    pub wavelength_max_m: f64,
    /// The common offset found (`alignment.offset_m`), m.
    pub alignment_offset_m: f64,
    /// The alignment in full.
    pub alignment: Alignment,
    /// How the model was run.
    pub simulation: SimulationInfo,
    /// Another model's output read from a file (`validate --simulated`) in place of the
    /// built-in model over a geometry; `None` for the built-in model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub external: Option<external::ExternalInfo>,
    /// The verdict's thresholds.
    pub thresholds: DeterministicThresholds,
    /// The compared sequences.
    pub sequences: Vec<SequenceComparison>,
    /// The sequences that could not be compared.
    pub not_compared: Vec<NotCompared>,
    /// Frame / axle-box transmissibility per group and pair.
    pub transmissibility: Vec<Transmissibility>,
    /// One overlay per group.
    pub overlays: Vec<Overlay>,
    /// The verdict.
    pub verdict: DeterministicVerdict,
    /// What the comparison means, in sentences (an estimated track, a filtered geometry).
    pub notes: Vec<String>,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

/// Seconds of each window drawn in the overlays.
pub const OVERLAY_S: f64 = 5.0;
/// Rate of the overlay samples, Hz (the signals are band-limited below 15 Hz).
pub const OVERLAY_RATE_HZ: f64 = 128.0;

/// The channels a validation on this geometry judges: all, except on a track estimated from
/// this very recording's axle-boxes (then the frame channels only).
pub fn judged_channels(geometry: &TrackGeometry, recording: &str) -> Vec<Channel> {
    let same = geometry.estimated_from().is_some_and(|src| {
        let name = |p: &str| {
            std::path::Path::new(p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.to_string())
        };
        name(src) == name(recording)
    });
    if same {
        vec![Channel::Frame1, Channel::Frame2]
    } else {
        CHANNELS.to_vec()
    }
}

/// Run the deterministic route on one recording held whole (see the module docs): for a
/// recording already in memory (tests, fixtures) and for a file that cannot be streamed;
/// [`streamed::run_file`] gives the same result from a file without holding it.
pub fn run(
    cfg: &Config,
    rec: &Recording,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
) -> Result<DeterministicResult, DeterministicError> {
    if opts.direction == ChainageDirection::Decreasing {
        return direction::run_decreasing(cfg, rec, geometry, opts);
    }
    let fs = rec.sample_rate_hz;
    let (mut su, profile) = Setup::new(cfg, geometry, opts, &rec.source)?;
    route::judge_recorded(&mut su, rec.recorded);
    let sim = simulate::ModelOverGeometry {
        cfg,
        sys: &su.sys,
        profile: &profile,
    };
    let line = (profile.x0_m, profile.end_m());
    let base = |alignment: Alignment| {
        let mut r = route::base_result(
            cfg,
            &su,
            &profile,
            &rec.source,
            geometry,
            opts,
            fs,
            alignment,
        );
        r.warnings = profile.warnings.clone();
        r
    };
    let refused = |a: &Alignment| refused_reason(&rec.source, geometry, a);
    run_on(cfg, rec, &su, &sim, opts, line, &base, &refused)
}

/// The whole-recording route against any simulated side `sim` on the stretch of line
/// `line` (m): `base` makes the result before any sequence is compared (geometry or file,
/// alignment, simulation, notes, the simulated side's own warnings), `refused` says why an
/// alignment that is not credible refuses the comparison.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_on(
    cfg: &Config,
    rec: &Recording,
    su: &Setup,
    sim: &dyn simulate::Simulated,
    opts: &DeterministicOptions,
    line: (f64, f64),
    base: &dyn Fn(Alignment) -> DeterministicResult,
    refused: &dyn Fn(&Alignment) -> String,
) -> Result<DeterministicResult, DeterministicError> {
    let fs = rec.sample_rate_hz;
    let seg = segment::segment(rec, cfg);
    let (track, _) = segment::speed::build_track(&rec.speed, &cfg.segmentation);
    let chainage = Chainage::from_speed(&track.samples, opts.chainage_start_m)
        .ok_or(DeterministicError::NoSpeed)?;
    let groups = Groups::of(&seg.sequences, cfg);
    let view = View {
        base: 0,
        accel: PerChannel::from_fn(|c| rec.accel.get(c).as_slice()),
    };
    let seqs = &seg.sequences;
    let filters: Vec<BandPass> = seqs
        .par_iter()
        .map(|s| route::sequence_filter(su, cfg, s, fs))
        .collect::<Result<_, _>>()?;
    let sums: Vec<Option<SequenceSums>> = seqs
        .par_iter()
        .zip(filters.par_iter())
        .map(|(s, f)| route::sequence_sums(su, sim, &view, s, f, &chainage, fs))
        .collect::<Result<_, _>>()?;
    let mut total = align::SumsTotal::new(su.l_max);
    sums.iter().flatten().for_each(|s| total.add(s));
    let span = (!seqs.is_empty()).then(|| {
        (
            chainage.at(seqs[0].t_start_s),
            chainage.at(seqs[seqs.len() - 1].t_end_s),
        )
    });
    let alignment = route::alignment(&total, cfg, su, opts, seqs.len(), span, line);
    let mut result = base(alignment.clone());
    result.warnings.extend(route::gps_gap_warnings(&track));
    let spectra: Vec<[Option<CrossSpectra>; 2]> = seqs
        .par_iter()
        .map(|s| route::window_spectra(&view, s, fs))
        .collect();
    if !su.external {
        // Against the built-in model's frequency response.
        let mut pooled = Pooled::new(&groups, seqs.len());
        for (i, s) in spectra.into_iter().enumerate() {
            pooled.add(i, s)?;
        }
        result.transmissibility = pooled.finish(su, &groups, seqs);
    } else if alignment.credible {
        // Against another model's own outputs over the same windows, at the common offset
        // (the sequences it does not cover are left out of both sides).
        let covered: Vec<bool> = seqs
            .iter()
            .map(|s| {
                let x0 = chainage.at(s.window.start as f64 / fs) + alignment.offset_m;
                let x1 = chainage.at(s.window.end as f64 / fs) + alignment.offset_m;
                sim.covers(x0 - 2.0 * su.sys.a_b, x1).is_ok()
            })
            .collect();
        let sim_spectra: Vec<[Option<CrossSpectra>; 2]> = seqs
            .par_iter()
            .zip(&covered)
            .map(|(s, &ok)| -> Result<_, DeterministicError> {
                if !ok {
                    return Ok([None, None]);
                }
                let positions = |t0: f64, r: f64, m: usize| {
                    let mut x = chainage.positions(t0, r, m);
                    x.iter_mut().for_each(|x| *x += alignment.offset_m);
                    x
                };
                let out = sim.span(&positions, fs, s.window.start, s.window.len())?;
                let lane =
                    |c: Channel| -> Vec<f32> { out.get(c).iter().map(|&v| v as f32).collect() };
                let lanes = PerChannel::from_fn(lane);
                let v = View {
                    base: s.window.start,
                    accel: PerChannel::from_fn(|c| lanes.get(c).as_slice()),
                };
                Ok(route::window_spectra(&v, s, fs))
            })
            .collect::<Result<_, _>>()?;
        let mut measured = Pooled::new(&groups, seqs.len());
        let mut simulated = Pooled::new(&groups, seqs.len());
        let pairs = spectra.into_iter().zip(sim_spectra).zip(&covered);
        for (i, ((m, s), ok)) in pairs.enumerate() {
            if *ok {
                measured.add(i, m)?;
                simulated.add(i, s)?;
            }
        }
        result.transmissibility = measured.finish_against(simulated, su, &groups, seqs);
    }
    if !alignment.credible {
        result.verdict.refused_reason = Some(refused(&alignment));
        return Ok(result);
    }

    // Compare every sequence at its refined offset.
    let outcomes: Vec<route::Outcome> = (0..seqs.len())
        .into_par_iter()
        .map(|i| {
            route::compare_sequence(
                cfg,
                su,
                &view,
                &seqs[i],
                &groups.group_of[i],
                &filters[i],
                sums[i].as_ref(),
                &alignment,
                &chainage,
                sim,
                fs,
            )
        })
        .collect::<Result<_, _>>()?;
    route::take_outcomes(&mut result, outcomes);
    result.verdict = compare::verdict(&result.sequences, &su.judged, &cfg.comparison.deterministic);
    Ok(result)
}

/// Why the comparison was refused: no credible alignment.
fn refused_reason(source: &str, geometry: &TrackGeometry, alignment: &Alignment) -> String {
    format!(
        "no credible alignment of `{}` on `{}`: {}",
        source,
        geometry.source,
        alignment.reason.as_deref().unwrap_or("")
    )
}

/// The middle [`OVERLAY_S`] of a sequence's window, at about [`OVERLAY_RATE_HZ`].
fn overlay(
    group: &str,
    seq: &Sequence,
    meas: &[[f64; 4]],
    sim: &[[f64; 4]],
    w: std::ops::Range<usize>,
    fs: f64,
) -> Overlay {
    let step = (fs / OVERLAY_RATE_HZ).round().max(1.0) as usize;
    let len = ((OVERLAY_S * fs) as usize).min(w.len());
    let a = w.start + (w.len() - len) / 2;
    let idx: Vec<usize> = (a..a + len).step_by(step).collect();
    let pick =
        |v: &[[f64; 4]]| PerChannel::from_fn(|c| idx.iter().map(|&i| v[i][c.index()]).collect());
    Overlay {
        group: group.to_string(),
        index: seq.index,
        t_s: idx
            .iter()
            .map(|&i| (seq.context.start + i) as f64 / fs)
            .collect(),
        measured_mps2: pick(meas),
        simulated_mps2: pick(sim),
    }
}

/// The status a validation with a track geometry ends with: bad input of the campaign first,
/// then the deterministic verdict (a refused comparison is bad input: the geometry does not
/// fit the recording). Without a geometry, the campaign's own status.
pub fn combined_status(
    campaign: bogieval_compare::Status,
    det: Option<&DeterministicResult>,
) -> bogieval_compare::Status {
    use bogieval_compare::Status;
    match det {
        None => campaign,
        Some(_) if campaign == Status::BadInput => Status::BadInput,
        Some(d) => match d.outcome() {
            DeterministicOutcome::Pass => Status::Passed,
            DeterministicOutcome::Fail => Status::Failed,
            DeterministicOutcome::Refused => Status::BadInput,
        },
    }
}

impl DeterministicResult {
    /// The outcome, as the exit code reports it.
    pub fn outcome(&self) -> DeterministicOutcome {
        if self.verdict.refused_reason.is_some() && self.sequences.is_empty() {
            DeterministicOutcome::Refused
        } else {
            self.verdict.outcome
        }
    }
}
