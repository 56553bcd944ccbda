//! The steps of the route for one sequence, shared by the whole-recording route ([`super::run`])
//! and the streamed one ([`super::streamed`]): both call these on the same sequences in the
//! same order, so that they give the same result. A sequence's samples come as a [`View`]: the
//! samples `base..base + len` of the four channels, the whole recording or what a streaming
//! reader still holds.

use super::align::{self, AlignInput, Alignment, STEP_M, SequenceSums};
use super::compare::{self, NotCompared, SequenceComparison};
use super::profile::{Profile, span_m};
use super::simulate::Simulated;
use super::transmissibility::{self, PAIRS, Transmissibility};
use super::{
    ChainageDirection, DeterministicError, DeterministicOptions, DeterministicResult, GeometryBand,
    GeometryInfo, Overlay, SimulationInfo, judged_channels, overlay, simulate,
};
use bogieval_core::channel::{Channel, ChannelSet, PerChannel};
use bogieval_core::config::Config;
use bogieval_ingest::geometry::TrackGeometry;
use bogieval_measure::pipeline::{filter_lanes, psd_nfft};
use bogieval_measure::segment::chainage::Chainage;
use bogieval_measure::segment::speed::SpeedTrack;
use bogieval_measure::segment::{self, Sequence};
use bogieval_model::BogieSystem;
use bogieval_signal::{Band, BandPass, CrossSpectra, welch_cross};
use std::ops::Range;

/// What the route needs of the geometry, the options and the config, made once per run.
#[derive(Clone)]
pub(crate) struct Setup {
    /// The bogie model.
    pub sys: BogieSystem,
    /// The band compared, shortest and longest wavelength, m.
    pub lam: (f64, f64),
    /// The channels the verdict judges.
    pub judged: Vec<Channel>,
    /// What the comparison means, in sentences.
    pub notes: Vec<String>,
    /// Half the alignment's lag range, grid steps.
    pub l_max: usize,
    /// Extra grid points each side of a sequence's simulated alignment signal.
    pub pad: usize,
    /// Half-width of the per-sequence refinement, grid steps.
    pub refine: usize,
    /// Whether the simulated side is another model's run read from a file (for wording).
    pub external: bool,
}

impl Setup {
    /// The geometry indexed, the band chosen, the notes written (before any sample is read).
    pub fn new(
        cfg: &Config,
        geometry: &TrackGeometry,
        opts: &DeterministicOptions,
        source: &str,
    ) -> Result<(Setup, Profile), DeterministicError> {
        let profile = Profile::from_geometry(geometry, cfg.deterministic.max_bridged_gap_m)?;
        let (lam_lo, lam_hi) = comparison_band(cfg, opts)?;
        let judged = judged_channels(geometry, source);
        let mut notes = Vec::new();
        if let Some(src) = geometry.estimated_from() {
            notes.push(if judged.len() == 2 {
                format!(
                    "The track was estimated from the axle-box accelerations of this recording \
                     (`{src}`, bogieval estimate-track): the axle-box channels made the track \
                     and are shown but not judged. The frame channels, driven by it, validate \
                     the suspension on the campaign's own track, with no track recording car \
                     and no assumed track quality level."
                )
            } else {
                format!(
                    "The track was estimated from the axle-boxes of another recording \
                     (`{src}`): every channel of this one is an independent check."
                )
            });
        }
        if let GeometryBand::Band { .. } = opts.band {
            notes.push(format!(
                "The geometry was filtered to {}: measured and simulated signals are compared \
                 only in the band of wavelengths {lam_lo}-{lam_hi} m (its own filter is not \
                 known to bogieval; differences of filter shape near the band edges lower the \
                 correlation a little).",
                opts.band.describe()
            ));
        }
        Ok((Setup::with(cfg, (lam_lo, lam_hi), judged, notes)?, profile))
    }

    /// What every simulated side shares: the bogie, the band `lam` (m), the channels judged,
    /// the notes, the alignment's grid sizes.
    pub fn with(
        cfg: &Config,
        lam: (f64, f64),
        judged: Vec<Channel>,
        notes: Vec<String>,
    ) -> Result<Setup, DeterministicError> {
        let d = &cfg.deterministic;
        Ok(Setup {
            sys: BogieSystem::new(&cfg.vehicle)?,
            lam,
            judged,
            notes,
            l_max: (d.alignment_window_m / STEP_M).round() as usize,
            pad: (2.0 * lam.1 / STEP_M).ceil() as usize,
            refine: (d.refine_window_m / STEP_M).round() as usize,
            external: false,
        })
    }
}

/// Judge only the channels in `recorded` (a recording that carries a subset of the four), and
/// say which are left out.
pub(crate) fn judge_recorded(su: &mut Setup, recorded: ChannelSet) {
    if recorded.is_all() {
        return;
    }
    su.judged.retain(|&c| recorded.contains(c));
    su.notes.push(format!(
        "The recording does not carry {}: not judged.",
        ChannelSet::of(recorded.missing()).names()
    ));
}

/// The band of wavelengths compared, m: the measurement band, within the geometry's own
/// band when it was filtered.
pub(crate) fn comparison_band(
    cfg: &Config,
    opts: &DeterministicOptions,
) -> Result<(f64, f64), DeterministicError> {
    opts.band
        .comparison_band(cfg.filter.wavelength_min_m, cfg.filter.wavelength_max_m)
        .ok_or_else(|| DeterministicError::NoCommonBand {
            geometry: opts.band.describe(),
            lo: cfg.filter.wavelength_min_m,
            hi: cfg.filter.wavelength_max_m,
        })
}

/// The samples `base..base + len` of the four channels, m/s^2.
pub(crate) struct View<'a> {
    /// Index of the first sample held.
    pub base: usize,
    /// The samples held.
    pub accel: PerChannel<&'a [f32]>,
}

impl View<'_> {
    /// [`filter_lanes`] over the sample indices `r` (of the recording).
    fn lanes(
        &self,
        r: Range<usize>,
        filter: &BandPass,
        fs: f64,
    ) -> Result<Vec<[f64; 4]>, DeterministicError> {
        Ok(filter_lanes(
            &self.accel,
            r.start - self.base..r.end - self.base,
            filter,
            fs,
        )?)
    }

    /// One channel over the sample indices `r`, as f64.
    fn lane(&self, c: Channel, r: &Range<usize>) -> Vec<f64> {
        self.accel.get(c)[r.start - self.base..r.end - self.base]
            .iter()
            .map(|&v| f64::from(v))
            .collect()
    }
}

/// A warning per GPS gap of the speed track.
pub(crate) fn gps_gap_warnings(track: &SpeedTrack) -> Vec<String> {
    track
        .pieces
        .windows(2)
        .map(|w| {
            format!(
                "GPS gap from {:.1} to {:.1} s: the chainage is interpolated across it; \
                 sequences after it rely on their own refined offset",
                w[0].t_end_s, w[1].t_start_s
            )
        })
        .collect()
}

/// The speed groups, labelled as the statistical route labels them.
pub(crate) struct Groups {
    /// Members (indices into the sequences, increasing) per group.
    pub groups: Vec<Vec<usize>>,
    /// Each group's label.
    pub labels: Vec<String>,
    /// Each sequence's group label.
    pub group_of: Vec<String>,
}

impl Groups {
    /// The groups of `seqs` under `cfg.segmentation.group_width_kmh`.
    pub fn of(seqs: &[Sequence], cfg: &Config) -> Groups {
        let speeds: Vec<f64> = seqs.iter().map(|s| s.speed_kmh).collect();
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
        Groups {
            groups,
            labels,
            group_of,
        }
    }
}

/// The band-pass of a sequence: the band of its speed for the wavelengths compared.
pub(crate) fn sequence_filter(
    su: &Setup,
    cfg: &Config,
    s: &Sequence,
    fs: f64,
) -> Result<BandPass, DeterministicError> {
    let band = Band::for_speed(s.speed_kmh, su.lam.0, su.lam.1);
    Ok(BandPass::with_design_rate(band, &cfg.filter, fs)?)
}

/// A sequence's alignment sums ([`align::sequence_sums`]): its two band-passed axle-box
/// signals on the chainage grid of its window against the model's response to the geometry
/// around it; `None` when the window is not on the geometry. Needs the sequence's context in
/// `view` and the chainage over its window.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sequence_sums(
    su: &Setup,
    sim: &dyn Simulated,
    view: &View,
    s: &Sequence,
    filter: &BandPass,
    chainage: &Chainage,
    fs: f64,
) -> Result<Option<SequenceSums>, DeterministicError> {
    let (t0, t1) = (s.t_start_s, s.t_end_s);
    let speed_mps = chainage.mean_speed_mps(t0, t1);
    let (xa, xb) = (chainage.at(t0), chainage.at(t1));
    if !(sim.on_line(xa - 2.0 * su.sys.a_b, xb) && speed_mps > 0.0) {
        return Ok(None);
    }
    let lanes = view.lanes(s.context.clone(), filter, fs)?;
    let off = s.window.start - s.context.start;
    let n = ((xb - xa) / STEP_M).floor() as usize + 1;
    let mut m = [Vec::with_capacity(n), Vec::with_capacity(n)];
    for j in 0..n {
        let t = chainage.time_at(xa + j as f64 * STEP_M).unwrap_or(t0);
        let pos = (t * fs - s.window.start as f64).clamp(0.0, (s.window.len() - 1) as f64);
        let i = pos.floor() as usize;
        let u = pos - i as f64;
        let i1 = (i + 1).min(s.window.len() - 1);
        for (c, mc) in m.iter_mut().enumerate() {
            let a = lanes[off + i][c];
            let b = lanes[off + i1][c];
            mc.push(a + u * (b - a));
        }
    }
    let input = AlignInput {
        speed_mps,
        x_start_m: xa,
        measured: m,
    };
    let simulated = sim.alignment_signals(&input, filter, su.l_max, su.pad);
    Ok(Some(align::sums(&input, &simulated, su.l_max, su.pad)))
}

/// The alignment from the sums of every sequence used (`total`), with the reason when there
/// was nothing to align: no sequence, or none on the geometry (`span`: the GPS chainage from
/// the first sequence's start to the last one's end).
pub(crate) fn alignment(
    total: &align::SumsTotal,
    cfg: &Config,
    su: &Setup,
    opts: &DeterministicOptions,
    sequences: usize,
    span: Option<(f64, f64)>,
    line_m: (f64, f64),
) -> Alignment {
    let sim_name = if su.external {
        "simulation"
    } else {
        "geometry"
    };
    let d = &cfg.deterministic;
    let crit = align::Credibility {
        min_correlation: d.min_alignment_correlation,
        max_sidelobe: d.max_alignment_sidelobe,
        exclusion_m: d.alignment_exclusion_m,
    };
    let mut a = total.alignment(su.l_max, opts.chainage_start_m, d.alignment_window_m, &crit);
    if sequences == 0 {
        a.reason =
            Some("the recording has no constant-speed sequence (see `bogieval sequences`)".into());
        a.credible = false;
    } else if total.count() == 0 {
        let (x0, x1) = span.unwrap_or((f64::NAN, f64::NAN));
        a.reason = Some(format!(
            "no sequence lies on the {}: the recording's GPS chainage runs {} (start \
             {:.1} m, --chainage-start), the {} {}",
            sim_name,
            span_m(x0, x1, 1),
            opts.chainage_start_m,
            sim_name,
            span_m(line_m.0, line_m.1, 1)
        ));
    }
    a
}

/// The result before any sequence is compared: geometry, alignment, simulation, notes (the
/// warnings are the caller's to fill).
#[allow(clippy::too_many_arguments)]
pub(crate) fn base_result(
    cfg: &Config,
    su: &Setup,
    profile: &Profile,
    source: &str,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
    fs: f64,
    alignment: Alignment,
) -> DeterministicResult {
    DeterministicResult {
        recording: source.to_string(),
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
        wavelength_min_m: su.lam.0,
        wavelength_max_m: su.lam.1,
        alignment_offset_m: alignment.offset_m,
        alignment,
        simulation: SimulationInfo {
            solver: "exact discretisation (model::exact::simulate_cubic): the track eta(x(t)) \
                     along the GPS chainage at the output rate, cubic between samples, held \
                     linearly at the internal rate"
                .into(),
            internal_rate_hz: simulate::internal_rate(cfg, fs).0,
            output_rate_hz: fs,
            lead_in_s: cfg.deterministic.lead_in_s,
        },
        external: None,
        thresholds: cfg.comparison.deterministic.clone(),
        sequences: Vec::new(),
        not_compared: Vec::new(),
        transmissibility: Vec::new(),
        overlays: Vec::new(),
        verdict: compare::verdict(&[], &su.judged, &cfg.comparison.deterministic),
        notes: su.notes.clone(),
        warnings: Vec::new(),
    }
}

/// A sequence compared, or why not, and its overlay.
pub(crate) type Outcome = (Result<SequenceComparison, NotCompared>, Option<Overlay>);

/// Compare one sequence at its refined offset (a credible `alignment` given): the simulated
/// side from `sim` along the aligned chainage, both band-passed by `filter` over the context,
/// correlation and RMS deviation per channel over the window.
#[allow(clippy::too_many_arguments)]
pub(crate) fn compare_sequence(
    cfg: &Config,
    su: &Setup,
    view: &View,
    q: &Sequence,
    group: &str,
    filter: &BandPass,
    sums: Option<&SequenceSums>,
    alignment: &Alignment,
    chainage: &Chainage,
    sim: &dyn Simulated,
    fs: f64,
) -> Result<Outcome, DeterministicError> {
    let d = &cfg.deterministic;
    let l_max = su.l_max;
    let l_star = ((alignment.offset_m / STEP_M).round() as isize + l_max as isize) as usize;
    let (offset_m, local) = match sums {
        Some(s) if su.refine > 0 => {
            let rho = s.correlation();
            let lo = l_star.saturating_sub(su.refine);
            let hi = (l_star + su.refine).min(rho.len() - 1);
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
    if let Err(why) = sim.covers(c0 - 2.0 * su.sys.a_b, c1) {
        return Ok((Err(not(format!("its filter context {why}"))), None));
    }
    let positions = |t0: f64, r: f64, m: usize| {
        let mut x = chainage.positions(t0, r, m);
        x.iter_mut().for_each(|x| *x += offset_m);
        x
    };
    let out = sim.span(&positions, fs, q.context.start, q.context.len())?;
    let mut sim_lanes: Vec<[f64; 4]> = (0..q.context.len())
        .map(|i| [out.axle1[i], out.axle2[i], out.frame1[i], out.frame2[i]])
        .collect();
    filter.try_apply_lanes(&mut sim_lanes, fs)?;
    let meas = view.lanes(q.context.clone(), filter, fs)?;
    let w = q.window.start - q.context.start..q.window.end - q.context.start;
    let lane = |v: &[[f64; 4]], c: Channel| -> Vec<f64> {
        v[w.clone()].iter().map(|x| x[c.index()]).collect()
    };
    let thresholds = &cfg.comparison.deterministic;
    let channels = PerChannel::from_fn(|c| {
        compare::channel_metrics(
            &lane(&meas, c),
            &lane(&sim_lanes, c),
            c,
            thresholds,
            su.judged.contains(&c),
        )
    });
    let ov = overlay(group, q, &meas, &sim_lanes, w.clone(), fs);
    Ok((
        Ok(SequenceComparison {
            index: q.index,
            group: group.to_string(),
            t_start_s: q.t_start_s,
            t_end_s: q.t_end_s,
            speed_kmh: q.speed_kmh,
            chainage_start_m: chainage.at(q.t_start_s) + offset_m,
            chainage_end_m: chainage.at(q.t_end_s) + offset_m,
            offset_m,
            alignment_correlation: local,
            channels,
        }),
        Some(ov),
    ))
}

/// Take the outcomes of the next sequences (in order) into the result: a compared one in its
/// list, the first of its group with its overlay; the others in `not_compared`.
pub(crate) fn take_outcomes(
    result: &mut DeterministicResult,
    outcomes: impl IntoIterator<Item = Outcome>,
) {
    for (o, ov) in outcomes {
        match o {
            Ok(c) => {
                if !result.overlays.iter().any(|o| o.group == c.group)
                    && let Some(ov) = ov
                {
                    result.overlays.push(ov);
                }
                result.sequences.push(c);
            }
            Err(n) => result.not_compared.push(n),
        }
    }
}

/// The cross-spectra of a sequence's raw window for each pair of [`PAIRS`] (`None` where the
/// window is too short for a PSD).
pub(crate) fn window_spectra(view: &View, s: &Sequence, fs: f64) -> [Option<CrossSpectra>; 2] {
    let w = &s.window;
    PAIRS.map(|pair| {
        let nfft = psd_nfft(fs, w.len())?;
        welch_cross(&view.lane(pair.0, w), &view.lane(pair.1, w), fs, nfft, 0.5).ok()
    })
}

/// The frame / axle-box spectra pooled per group and pair, sequence by sequence in time order
/// (so that the streamed route pools them as the whole-recording one does, holding one sum per
/// group and pair).
pub(crate) struct Pooled {
    /// Group of each sequence (index into `sums`).
    group_index: Vec<usize>,
    /// Per group and pair, the sum so far.
    sums: Vec<[Option<CrossSpectra>; 2]>,
}

impl Pooled {
    /// Nothing pooled yet, for `groups`.
    pub fn new(groups: &Groups, sequences: usize) -> Pooled {
        let mut group_index = vec![usize::MAX; sequences];
        for (g, members) in groups.groups.iter().enumerate() {
            for &i in members {
                group_index[i] = g;
            }
        }
        Pooled {
            group_index,
            sums: (0..groups.groups.len()).map(|_| [None, None]).collect(),
        }
    }

    /// Add sequence `i`'s spectra (sequences in increasing `i`).
    pub fn add(
        &mut self,
        i: usize,
        spectra: [Option<CrossSpectra>; 2],
    ) -> Result<(), DeterministicError> {
        let Some(g) = self.sums.get_mut(self.group_index[i]) else {
            return Ok(());
        };
        for (acc, s) in g.iter_mut().zip(spectra) {
            let Some(s) = s else { continue };
            match acc {
                None => *acc = Some(s),
                Some(a) => a.add(&s)?,
            }
        }
        Ok(())
    }

    /// The transmissibility of every group and pair against another model's, whose
    /// spectra over the same windows are `simulated`.
    pub fn finish_against(
        self,
        simulated: Pooled,
        su: &Setup,
        groups: &Groups,
        seqs: &[Sequence],
    ) -> Vec<Transmissibility> {
        let mut out = Vec::new();
        let all = groups.groups.iter().zip(&groups.labels);
        for (((members, label), sums), sim) in all.zip(self.sums).zip(simulated.sums) {
            let speed =
                members.iter().map(|&i| seqs[i].speed_kmh).sum::<f64>() / members.len() as f64;
            let band = Band::for_speed(speed, su.lam.0, su.lam.1);
            for ((pair, pooled), sim) in PAIRS.into_iter().zip(sums).zip(sim) {
                if let (Some(pooled), Some(sim)) = (pooled, sim) {
                    out.push(transmissibility::transmissibility_against(
                        label, speed, band, pair, &pooled, &sim,
                    ));
                }
            }
        }
        out
    }

    /// The transmissibility of every group and pair against the model's.
    pub fn finish(self, su: &Setup, groups: &Groups, seqs: &[Sequence]) -> Vec<Transmissibility> {
        let mut out = Vec::new();
        for ((members, label), sums) in groups.groups.iter().zip(&groups.labels).zip(self.sums) {
            let speed =
                members.iter().map(|&i| seqs[i].speed_kmh).sum::<f64>() / members.len() as f64;
            let band = Band::for_speed(speed, su.lam.0, su.lam.1);
            for (pair, pooled) in PAIRS.into_iter().zip(sums) {
                if let Some(pooled) = pooled {
                    out.push(transmissibility::transmissibility(
                        &su.sys, label, speed, band, pair, &pooled,
                    ));
                }
            }
        }
        out
    }
}
