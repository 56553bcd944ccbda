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
pub mod profile;
pub mod simulate;
pub mod transmissibility;

pub use compare::{DeterministicOutcome, DeterministicVerdict, NotCompared, SequenceComparison};
pub use direction::ChainageDirection;
pub use profile::{Gap, GeometryBand, Profile};

use align::{AlignInput, Alignment, Credibility, STEP_M, SequenceSums};
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::{Config, DeterministicThresholds};
use bogieval_core::recording::Recording;
use bogieval_ingest::geometry::TrackGeometry;
use bogieval_measure::pipeline::{filter_lanes, psd_nfft};
use bogieval_measure::segment::chainage::Chainage;
use bogieval_measure::segment::{self, Sequence};
use bogieval_model::BogieSystem;
use bogieval_signal::{Band, BandPass, CrossSpectra, welch_cross};
use profile::span_m;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;
use transmissibility::{PAIRS, Transmissibility};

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

/// A sequence with what the route needs of it.
struct Prepared<'a> {
    seq: &'a Sequence,
    group: String,
    filter: BandPass,
    align: Option<AlignInput>,
}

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

/// Run the deterministic route on one recording (see the module docs).
pub fn run(
    cfg: &Config,
    rec: &Recording,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
) -> Result<DeterministicResult, DeterministicError> {
    if opts.direction == ChainageDirection::Decreasing {
        return direction::run_decreasing(cfg, rec, geometry, opts);
    }
    let d = &cfg.deterministic;
    let fs = rec.sample_rate_hz;
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let profile = Profile::from_geometry(geometry, d.max_bridged_gap_m)?;
    let (lam_lo, lam_hi) = opts
        .band
        .comparison_band(cfg.filter.wavelength_min_m, cfg.filter.wavelength_max_m)
        .ok_or_else(|| DeterministicError::NoCommonBand {
            geometry: opts.band.describe(),
            lo: cfg.filter.wavelength_min_m,
            hi: cfg.filter.wavelength_max_m,
        })?;
    let seg = segment::segment(rec, cfg);
    let (track, _) = segment::speed::build_track(&rec.speed, &cfg.segmentation);
    let chainage = Chainage::from_speed(&track.samples, opts.chainage_start_m)
        .ok_or(DeterministicError::NoSpeed)?;
    let mut warnings = profile.warnings.clone();
    for w in track.pieces.windows(2) {
        warnings.push(format!(
            "GPS gap from {:.1} to {:.1} s: the chainage is interpolated across it; sequences \
             after it rely on their own refined offset",
            w[0].t_end_s, w[1].t_start_s
        ));
    }
    // Only the channels the recording carries are judged.
    let judged: Vec<Channel> = judged_channels(geometry, &rec.source)
        .into_iter()
        .filter(|&c| rec.recorded.contains(c))
        .collect();
    let mut notes = Vec::new();
    if !rec.recorded.is_all() {
        notes.push(format!(
            "The recording does not carry {}: not judged.",
            bogieval_core::channel::ChannelSet::of(rec.recorded.missing()).names()
        ));
    }
    if let Some(src) = geometry.estimated_from() {
        notes.push(if judged.len() == 2 {
            format!(
                "The track was estimated from the axle-box accelerations of this recording \
                 (`{src}`, bogieval estimate-track): the axle-box channels made the track and \
                 are shown but not judged. The frame channels, driven by it, validate the \
                 suspension on the campaign's own track, with no track recording car and no \
                 assumed track quality level."
            )
        } else {
            format!(
                "The track was estimated from the axle-boxes of another recording (`{src}`): \
                 every channel of this one is an independent check."
            )
        });
    }
    if let GeometryBand::Band { .. } = opts.band {
        notes.push(format!(
            "The geometry was filtered to {}: measured and simulated signals are compared only \
             in the band of wavelengths {lam_lo}-{lam_hi} m (its own filter is not known to \
             bogieval; differences of filter shape near the band edges lower the correlation \
             a little).",
            opts.band.describe()
        ));
    }

    // Groups, labelled as the statistical route labels them.
    let speeds: Vec<f64> = seg.sequences.iter().map(|s| s.speed_kmh).collect();
    let mut group_of = vec![String::new(); speeds.len()];
    let mut labels: Vec<String> = Vec::new();
    let groups = segment::group(&speeds, cfg.segmentation.group_width_kmh);
    for members in &groups {
        let mean = members.iter().map(|&i| speeds[i]).sum::<f64>() / members.len() as f64;
        let label = segment::group_label(mean, &labels);
        labels.push(label.clone());
        for &i in members {
            group_of[i] = label.clone();
        }
    }

    let accel = PerChannel::from_fn(|c| rec.accel.get(c).as_slice());
    let window_m = d.alignment_window_m;
    let l_max = (window_m / STEP_M).round() as usize;
    let pad = (2.0 * lam_hi / STEP_M).ceil() as usize;
    let prepared: Vec<Prepared> = seg
        .sequences
        .par_iter()
        .zip(group_of.par_iter())
        .map(|(s, g)| -> Result<Prepared, DeterministicError> {
            let band = Band::for_speed(s.speed_kmh, lam_lo, lam_hi);
            let filter = BandPass::with_design_rate(band, &cfg.filter, fs)?;
            let (t0, t1) = (s.t_start_s, s.t_end_s);
            let speed_mps = chainage.mean_speed_mps(t0, t1);
            let (xa, xb) = (chainage.at(t0), chainage.at(t1));
            let on_profile = xa - 2.0 * sys.a_b >= profile.x0_m && xb <= profile.end_m();
            let align = if on_profile && speed_mps > 0.0 {
                let lanes = filter_lanes(&accel, s.context.clone(), &filter, fs)?;
                let off = s.window.start - s.context.start;
                let n = ((xb - xa) / STEP_M).floor() as usize + 1;
                let mut m = [Vec::with_capacity(n), Vec::with_capacity(n)];
                for j in 0..n {
                    let t = chainage.time_at(xa + j as f64 * STEP_M).unwrap_or(t0);
                    let pos =
                        (t * fs - s.window.start as f64).clamp(0.0, (s.window.len() - 1) as f64);
                    let i = pos.floor() as usize;
                    let u = pos - i as f64;
                    let i1 = (i + 1).min(s.window.len() - 1);
                    for (c, mc) in m.iter_mut().enumerate() {
                        let a = lanes[off + i][c];
                        let b = lanes[off + i1][c];
                        mc.push(a + u * (b - a));
                    }
                }
                Some(AlignInput {
                    speed_mps,
                    x_start_m: xa,
                    measured: m,
                })
            } else {
                None
            };
            Ok(Prepared {
                seq: s,
                group: g.clone(),
                filter,
                align,
            })
        })
        .collect::<Result<_, _>>()?;

    let sums: Vec<Option<SequenceSums>> = prepared
        .par_iter()
        .map(|p| {
            p.align
                .as_ref()
                .map(|a| align::sequence_sums(a, &profile, &sys, &p.filter, l_max, pad))
        })
        .collect();
    let used: Vec<SequenceSums> = sums.iter().flatten().cloned().collect();
    let crit = Credibility {
        min_correlation: d.min_alignment_correlation,
        max_sidelobe: d.max_alignment_sidelobe,
        exclusion_m: d.alignment_exclusion_m,
    };
    let mut alignment = align::combine(&used, l_max, opts.chainage_start_m, window_m, &crit);
    if seg.sequences.is_empty() {
        alignment.reason =
            Some("the recording has no constant-speed sequence (see `bogieval sequences`)".into());
        alignment.credible = false;
    } else if used.is_empty() {
        alignment.reason = Some(format!(
            "no sequence lies on the geometry: the recording's GPS chainage runs {} (start \
             {:.1} m, --chainage-start), the geometry {}",
            span_m(
                chainage.at(seg.sequences[0].t_start_s),
                chainage.at(seg.sequences[seg.sequences.len() - 1].t_end_s),
                1
            ),
            opts.chainage_start_m,
            span_m(profile.x0_m, profile.end_m(), 1)
        ));
    }

    let mut result = DeterministicResult {
        recording: rec.source.clone(),
        geometry: GeometryInfo {
            file: geometry.source.clone(),
            spacing_m: profile.dx_m,
            chainage_from_m: profile.x0_m,
            chainage_to_m: profile.end_m(),
            sides_averaged: geometry.sides_averaged,
            columns: geometry.columns.clone(),
            chainage_direction: ChainageDirection::Increasing,
            resampled: profile.resampled,
            band: opts.band.clone(),
            estimated_from: geometry.estimated_from().map(str::to_string),
            gaps: profile.gaps.clone(),
        },
        wavelength_min_m: lam_lo,
        wavelength_max_m: lam_hi,
        alignment_offset_m: alignment.offset_m,
        alignment: alignment.clone(),
        simulation: SimulationInfo {
            solver: "exact discretisation (model::exact::simulate_cubic): the track eta(x(t)) \
                     along the GPS chainage at the output rate, cubic between samples, held \
                     linearly at the internal rate"
                .into(),
            internal_rate_hz: simulate::internal_rate(cfg, fs).0,
            output_rate_hz: fs,
            lead_in_s: d.lead_in_s,
        },
        thresholds: cfg.comparison.deterministic.clone(),
        sequences: Vec::new(),
        not_compared: Vec::new(),
        transmissibility: Vec::new(),
        overlays: Vec::new(),
        verdict: compare::verdict(&[], &judged, &cfg.comparison.deterministic),
        notes,
        warnings,
    };
    result.transmissibility = transmissibility_of(
        &sys,
        &prepared,
        &accel,
        fs,
        (&groups, &labels),
        (lam_lo, lam_hi),
    )?;
    if !alignment.credible {
        result.verdict.refused_reason = Some(format!(
            "no credible alignment of `{}` on `{}`: {}",
            rec.source,
            geometry.source,
            alignment.reason.as_deref().unwrap_or("")
        ));
        return Ok(result);
    }

    // Compare every sequence at its refined offset.
    let l_star = ((alignment.offset_m / STEP_M).round() as isize + l_max as isize) as usize;
    let refine = (d.refine_window_m / STEP_M).round() as usize;
    let thresholds = &cfg.comparison.deterministic;
    type Outcome = (Result<SequenceComparison, NotCompared>, Option<Overlay>);
    let outcomes: Vec<Outcome> = prepared
        .par_iter()
        .zip(sums.par_iter())
        .map(|(p, s)| -> Result<Outcome, DeterministicError> {
            let q = p.seq;
            let (offset_m, local) = match s {
                Some(s) if refine > 0 => {
                    let rho = s.correlation();
                    let lo = l_star.saturating_sub(refine);
                    let hi = (l_star + refine).min(rho.len() - 1);
                    let (i, frac, v) = align::peak(&rho, lo, hi);
                    if v >= d.min_alignment_correlation {
                        ((i as f64 + frac - l_max as f64) * STEP_M, v)
                    } else {
                        (alignment.offset_m, rho[l_star])
                    }
                }
                Some(s) => (alignment.offset_m, s.correlation()[l_star]),
                None => (alignment.offset_m, f64::NAN),
            };
            let not = |reason: String| NotCompared {
                index: q.index,
                t_start_s: q.t_start_s,
                t_end_s: q.t_end_s,
                reason,
            };
            let c0 = chainage.at(q.context.start as f64 / fs) + offset_m;
            let c1 = chainage.at(q.context.end as f64 / fs) + offset_m;
            if let Err(why) = profile.check_covers(c0 - 2.0 * sys.a_b, c1) {
                return Ok((Err(not(format!("its filter context {why}"))), None));
            }
            let positions = |t0: f64, r: f64, m: usize| {
                let mut x = chainage.positions(t0, r, m);
                x.iter_mut().for_each(|x| *x += offset_m);
                x
            };
            let sim = simulate::simulate_span(
                cfg,
                &sys,
                &profile,
                &positions,
                fs,
                q.context.start,
                q.context.len(),
            )?;
            let mut sim_lanes: Vec<[f64; 4]> = (0..q.context.len())
                .map(|i| [sim.axle1[i], sim.axle2[i], sim.frame1[i], sim.frame2[i]])
                .collect();
            p.filter.try_apply_lanes(&mut sim_lanes, fs)?;
            let meas = filter_lanes(&accel, q.context.clone(), &p.filter, fs)?;
            let w = q.window.start - q.context.start..q.window.end - q.context.start;
            let lane = |v: &[[f64; 4]], c: Channel| -> Vec<f64> {
                v[w.clone()].iter().map(|x| x[c.index()]).collect()
            };
            let channels = PerChannel::from_fn(|c| {
                compare::channel_metrics(
                    &lane(&meas, c),
                    &lane(&sim_lanes, c),
                    c,
                    thresholds,
                    judged.contains(&c),
                )
            });
            let overlay = overlay(p, &meas, &sim_lanes, w.clone(), fs);
            Ok((
                Ok(SequenceComparison {
                    index: q.index,
                    group: p.group.clone(),
                    t_start_s: q.t_start_s,
                    t_end_s: q.t_end_s,
                    speed_kmh: q.speed_kmh,
                    chainage_start_m: chainage.at(q.t_start_s) + offset_m,
                    chainage_end_m: chainage.at(q.t_end_s) + offset_m,
                    offset_m,
                    alignment_correlation: local,
                    channels,
                }),
                Some(overlay),
            ))
        })
        .collect::<Result<_, _>>()?;
    let mut seen_groups: Vec<String> = Vec::new();
    for (o, ov) in outcomes {
        match o {
            Ok(c) => {
                if !seen_groups.contains(&c.group)
                    && let Some(ov) = ov
                {
                    seen_groups.push(c.group.clone());
                    result.overlays.push(ov);
                }
                result.sequences.push(c);
            }
            Err(n) => result.not_compared.push(n),
        }
    }
    result.verdict = compare::verdict(&result.sequences, &judged, thresholds);
    Ok(result)
}

/// The middle [`OVERLAY_S`] of a sequence's window, at about [`OVERLAY_RATE_HZ`].
fn overlay(
    p: &Prepared,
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
        group: p.group.clone(),
        index: p.seq.index,
        t_s: idx
            .iter()
            .map(|&i| (p.seq.context.start + i) as f64 / fs)
            .collect(),
        measured_mps2: pick(meas),
        simulated_mps2: pick(sim),
    }
}

/// The measured transmissibility of every group against the model's (no track needed).
fn transmissibility_of(
    sys: &BogieSystem,
    prepared: &[Prepared],
    accel: &PerChannel<&[f32]>,
    fs: f64,
    (groups, labels): (&[Vec<usize>], &[String]),
    (lam_lo, lam_hi): (f64, f64),
) -> Result<Vec<Transmissibility>, DeterministicError> {
    let mut out = Vec::new();
    for (members, label) in groups.iter().zip(labels) {
        let speed = members
            .iter()
            .map(|&i| prepared[i].seq.speed_kmh)
            .sum::<f64>()
            / members.len() as f64;
        let band = Band::for_speed(speed, lam_lo, lam_hi);
        for pair in PAIRS {
            let spectra: Vec<CrossSpectra> = members
                .par_iter()
                .filter_map(|&i| {
                    let w = &prepared[i].seq.window;
                    let nfft = psd_nfft(fs, w.len())?;
                    let lane = |c: Channel| -> Vec<f64> {
                        accel.get(c)[w.clone()]
                            .iter()
                            .map(|&v| f64::from(v))
                            .collect()
                    };
                    welch_cross(&lane(pair.0), &lane(pair.1), fs, nfft, 0.5).ok()
                })
                .collect();
            let mut it = spectra.into_iter();
            let Some(mut pooled) = it.next() else {
                continue;
            };
            for s in it {
                pooled.add(&s)?;
            }
            out.push(transmissibility::transmissibility(
                sys, label, speed, band, pair, &pooled,
            ));
        }
    }
    Ok(out)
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
