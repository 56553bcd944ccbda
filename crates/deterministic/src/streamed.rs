//! The deterministic route on a recording file read as a stream: memory flat in the
//! recording's length, the result that of [`super::run`] on the same file read whole.
//!
//! The common offset of the alignment needs every sequence before the first one can be
//! compared, and a sequence's comparison needs its samples at the full rate; holding those
//! for the whole run is what this avoids. So the file is read twice through the ingest crate's
//! streaming readers ([`ingest::stream_recording`]), each time keeping only the samples a
//! sequence not yet done still needs:
//!
//! 1. **Alignment.** The samples are segmented as they come (the statistical route's
//!    [`Segmenter`]). A sequence is taken as soon as it is final, its samples are in and a
//!    GPS sample later than its context has arrived: its axle-box signals are band-passed,
//!    put on the chainage grid and correlated with the model's response to the geometry
//!    ([`super::align::sequence_sums`]), and its sums are added to the run's
//!    ([`super::align::SumsTotal`], `2 (2 l_max + 1) + 1` numbers) and dropped. The chainage
//!    over a sequence is the integrated speed of the GPS samples so far, which is the final
//!    chainage there: the speed track is cleaned sample by sample against the last kept one
//!    and integrated from the start, and the condition on the GPS keeps the sequence away
//!    from the held speed past the last sample. At the end: the whole speed track (small,
//!    kept whole), its chainage, the list of sequences and the common offset.
//! 2. **Comparison.** With the offset known, each sequence is taken once its samples are in:
//!    its alignment sums are made again for the refinement (an FFT of a few thousand points:
//!    cheaper than keeping them), the simulated side comes from a [`Simulated`] (the model
//!    over the geometry, [`ModelOverGeometry`]; a file of simulated signals could stand in for
//!    it), both are band-passed and compared, and the frame / axle-box cross-spectra of its
//!    window are added to its speed group's sums (the groups are known from the first read).
//!    Only the comparison, one overlay per group and the pooled spectra are kept.
//!
//! Memory is then the readers' batches plus about two sequences' samples (20 s windows and
//! their filter margins), the speed track, the geometry, and a few hundred bytes per
//! sequence of results. Sequences are worked on in parallel in the batches the reader
//! delivers, and summed in time order, as the whole-recording route sums them.
//!
//! A file is not streamed (the caller reads it whole and runs [`super::run`]) when the
//! streaming readers do not take it (a separate GPS file, ...) or when GPS samples come out of
//! time order after sequences were decided (then the streamed segmentation may differ).

use super::align::{SequenceSums, SumsTotal};
use super::direction::{mirror_back, mirrored, mirrored_options};
use super::route::{self, Groups, Outcome, Pooled, Setup, View};
use super::simulate::{ModelOverGeometry, Simulated};
use super::{
    ChainageDirection, DeterministicError, DeterministicOptions, DeterministicResult, compare,
    refused_reason,
};
use bogieval_core::channel::{CHANNELS, ChannelSet, PerChannel};
use bogieval_core::config::Config;
use bogieval_core::recording::{Flag, RecordingSink, SpeedSample};
use bogieval_ingest::geometry::TrackGeometry;
use bogieval_ingest::{self as ingest, ReadOptions};
use bogieval_measure::segment::chainage::Chainage;
use bogieval_measure::segment::{self, Segmenter, Sequence};
use bogieval_signal::CrossSpectra;
use rayon::prelude::*;
use std::path::Path;

/// A streamed run's result, with the memory bound at work.
#[derive(Debug, Clone)]
pub struct Streamed {
    /// What the route found.
    pub result: DeterministicResult,
    /// The most samples per channel held at once, over both reads.
    pub peak_held_samples: usize,
}

/// Run the route on the recording file at `path` as a stream (see the module docs); `None`
/// when it cannot be streamed: then read it whole ([`ingest::read_recording`], which also
/// gives any read error) and call [`super::run`].
pub fn run_file(
    cfg: &Config,
    path: &Path,
    read: &ReadOptions,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
) -> Option<Result<Streamed, DeterministicError>> {
    if opts.direction == ChainageDirection::Decreasing {
        let r = run_increasing(
            cfg,
            path,
            read,
            &mirrored(geometry),
            &mirrored_options(opts),
        )?;
        return Some(r.map(|s| Streamed {
            result: mirror_back(s.result, opts),
            ..s
        }));
    }
    run_increasing(cfg, path, read, geometry, opts)
}

fn run_increasing(
    cfg: &Config,
    path: &Path,
    read: &ReadOptions,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
) -> Option<Result<Streamed, DeterministicError>> {
    let source = path.display().to_string();
    let (su, profile) = match Setup::new(cfg, geometry, opts, &source) {
        Ok(su) => su,
        Err(e) => return Some(Err(e)),
    };
    let sim = ModelOverGeometry {
        cfg,
        sys: &su.sys,
        profile: &profile,
    };

    // 1. The alignment.
    let mut first = AlignPass::new(cfg, &su, &sim, opts.chainage_start_m);
    let end = ingest::stream_recording(path, cfg, read, &mut first).ok()?;
    let fs = first.fs;
    let recorded = first.recorded;
    let done = match first.finish(end.len)? {
        Ok(done) => done,
        Err(e) => return Some(Err(e)),
    };
    let seqs = &done.sequences;
    let chainage = &done.chainage;
    let mut warnings = profile.warnings.clone();
    warnings.extend(route::gps_gap_warnings(&done.track));
    let span = (!seqs.is_empty()).then(|| {
        (
            chainage.at(seqs[0].t_start_s),
            chainage.at(seqs[seqs.len() - 1].t_end_s),
        )
    });
    let line = (profile.x0_m, profile.end_m());
    let alignment = route::alignment(&done.total, cfg, &su, opts, seqs.len(), span, line);
    // Only the channels the recording carries are judged.
    let mut su = su.clone();
    route::judge_recorded(&mut su, recorded);
    let mut result = route::base_result(
        cfg,
        &su,
        &profile,
        &source,
        geometry,
        opts,
        fs,
        alignment.clone(),
    );
    result.warnings = warnings;
    let groups = Groups::of(seqs, cfg);
    let mut peak = done.peak_held;

    // 2. The comparison and the spectra (not read again when there is nothing to do).
    if !seqs.is_empty() {
        let mut second = ComparePass {
            cfg,
            su: &su,
            fs,
            seqs,
            groups: &groups,
            chainage,
            alignment: alignment.credible.then_some(&alignment),
            sim: &sim,
            buf: PerChannel::default(),
            base: 0,
            next: 0,
            pooled: Pooled::new(&groups, seqs.len()),
            result: &mut result,
            error: None,
            peak_held: 0,
        };
        ingest::stream_recording(path, cfg, read, &mut second).ok()?;
        second.work_on(usize::MAX);
        if second.next < seqs.len() {
            // The second read ended before a sequence's samples: the file changed.
            return None;
        }
        if let Some(e) = second.error {
            return Some(Err(e));
        }
        peak = peak.max(second.peak_held);
        let pooled = second.pooled;
        result.transmissibility = pooled.finish(&su, &groups, seqs);
    }
    if !alignment.credible {
        result.verdict.refused_reason = Some(refused_reason(&source, geometry, &alignment));
    } else {
        result.verdict =
            compare::verdict(&result.sequences, &su.judged, &cfg.comparison.deterministic);
    }
    Some(Ok(Streamed {
        result,
        peak_held_samples: peak,
    }))
}

/// What the first read found.
struct AlignDone {
    sequences: Vec<Sequence>,
    track: segment::speed::SpeedTrack,
    chainage: Chainage,
    total: SumsTotal,
    peak_held: usize,
}

/// The first read: segmentation and the alignment sums, sequence by sequence.
struct AlignPass<'a> {
    cfg: &'a Config,
    su: &'a Setup,
    sim: &'a dyn Simulated,
    start_m: f64,
    fs: f64,
    seg: Option<Segmenter<'a>>,
    /// Samples `base..base + buf.axle1.len()`.
    buf: PerChannel<Vec<f32>>,
    base: usize,
    /// The GPS samples so far, as delivered.
    gps: Vec<SpeedSample>,
    /// Final sequences whose sums are not made yet, in time order.
    pending: Vec<Sequence>,
    total: SumsTotal,
    error: Option<DeterministicError>,
    peak_held: usize,
    /// The channels the recording carries (the reader says so before `begin`).
    recorded: ChannelSet,
}

impl<'a> AlignPass<'a> {
    fn new(cfg: &'a Config, su: &'a Setup, sim: &'a dyn Simulated, start_m: f64) -> AlignPass<'a> {
        AlignPass {
            cfg,
            su,
            sim,
            start_m,
            fs: 0.0,
            seg: None,
            buf: PerChannel::default(),
            base: 0,
            gps: Vec::new(),
            pending: Vec::new(),
            total: SumsTotal::new(su.l_max),
            error: None,
            peak_held: 0,
            recorded: ChannelSet::ALL,
        }
    }

    /// The chainage from the GPS samples so far.
    fn chainage_so_far(&self) -> Option<Chainage> {
        let (track, _) = segment::speed::build_track(&self.gps, &self.cfg.segmentation);
        Chainage::from_speed(&track.samples, self.start_m)
    }

    /// Segment what came since the last call, make the sums of the sequences that are ready
    /// (all pending ones on the final `chainage`), drop the samples no later sequence needs.
    fn catch_up(&mut self, chainage: Option<&Chainage>) {
        let Some(seg) = &mut self.seg else { return };
        let from = seg.len() - self.base;
        if from < self.buf.axle1.len() {
            let buf = &self.buf;
            seg.push_samples(&PerChannel::from_fn(|c| &buf.get(c)[from..]));
            let new = seg.advance();
            self.pending.extend_from_slice(new);
        }
        let held_to = self.base + self.buf.axle1.len();
        let gps_last = self.gps.last().map_or(f64::NEG_INFINITY, |p| p.t_s);
        let fs = self.fs;
        let ready = match chainage {
            Some(_) => self.pending.len(),
            None => self
                .pending
                .iter()
                .take_while(|s| s.context.end <= held_to && (s.context.end as f64) / fs < gps_last)
                .count(),
        };
        if ready > 0 && self.error.is_none() {
            let built;
            let chainage = match chainage {
                Some(c) => Some(c),
                None => {
                    built = self.chainage_so_far();
                    built.as_ref()
                }
            };
            if let Some(chainage) = chainage {
                let view = View {
                    base: self.base,
                    accel: PerChannel::from_fn(|c| self.buf.get(c).as_slice()),
                };
                let (cfg, su, sim) = (self.cfg, self.su, self.sim);
                let sums: Result<Vec<Option<SequenceSums>>, DeterministicError> = self.pending
                    [..ready]
                    .par_iter()
                    .map(|s| {
                        let filter = route::sequence_filter(su, cfg, s, fs)?;
                        route::sequence_sums(su, sim, &view, s, &filter, chainage, fs)
                    })
                    .collect();
                match sums {
                    Ok(sums) => sums.iter().flatten().for_each(|s| self.total.add(s)),
                    Err(e) => self.error = Some(e),
                }
                self.pending.drain(..ready);
            }
        }
        let Some(seg) = &self.seg else { return };
        let mut keep = seg.keep_from().max(self.base);
        if let Some(s) = self.pending.first() {
            keep = keep.min(s.context.start.max(self.base));
        }
        let drop = keep - self.base;
        // Drop in large steps, so the copying stays a small part of the work.
        if drop > 0 && drop >= self.buf.axle1.len() / 2 {
            for c in CHANNELS {
                self.buf.get_mut(c).drain(..drop);
            }
            self.base = keep;
        }
    }

    /// The rest, once the reader is done after `len` samples; `None` when the stream cannot
    /// be trusted (GPS out of order after sequences were decided, no sample rate).
    fn finish(mut self, len: usize) -> Option<Result<AlignDone, DeterministicError>> {
        self.catch_up(None);
        let mut seg = self.seg.take()?;
        let rest = seg.finish(len).ok()?.to_vec();
        self.pending.extend(rest);
        let segmentation = seg.into_segmentation();
        let Some(chainage) = Chainage::from_speed(&segmentation.speed_track.samples, self.start_m)
        else {
            return Some(Err(DeterministicError::NoSpeed));
        };
        // Every sample the pending sequences need is still held; the segmenter is done.
        let fs = self.fs;
        let view = View {
            base: self.base,
            accel: PerChannel::from_fn(|c| self.buf.get(c).as_slice()),
        };
        let (cfg, su, sim) = (self.cfg, self.su, self.sim);
        let sums: Result<Vec<Option<SequenceSums>>, DeterministicError> = self
            .pending
            .par_iter()
            .map(|s| {
                let filter = route::sequence_filter(su, cfg, s, fs)?;
                route::sequence_sums(su, sim, &view, s, &filter, &chainage, fs)
            })
            .collect();
        if let Some(e) = self.error {
            return Some(Err(e));
        }
        match sums {
            Ok(sums) => sums.iter().flatten().for_each(|s| self.total.add(s)),
            Err(e) => return Some(Err(e)),
        }
        Some(Ok(AlignDone {
            sequences: segmentation.sequences,
            track: segmentation.speed_track,
            chainage,
            total: self.total,
            peak_held: self.peak_held,
        }))
    }
}

impl RecordingSink for AlignPass<'_> {
    fn begin(&mut self, sample_rate_hz: f64) {
        self.fs = sample_rate_hz;
        if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
            let mut seg = Segmenter::new(sample_rate_hz, self.cfg);
            seg.set_recorded(self.recorded);
            self.seg = Some(seg);
        }
    }

    fn recorded(&mut self, channels: ChannelSet) {
        self.recorded = channels;
    }

    fn samples(&mut self, x: &PerChannel<&[f32]>) {
        for c in CHANNELS {
            self.buf.get_mut(c).extend_from_slice(x.get(c));
        }
        self.peak_held = self.peak_held.max(self.buf.axle1.len());
    }

    fn flag(&mut self, f: &Flag) {
        if let Some(seg) = &mut self.seg {
            seg.push_flag(f);
        }
    }

    fn speed(&mut self, s: &[SpeedSample]) {
        self.gps.extend_from_slice(s);
        if let Some(seg) = &mut self.seg {
            seg.push_speed(s);
        }
    }

    fn work(&mut self) {
        self.catch_up(None);
    }
}

/// The second read: each sequence compared and its spectra pooled as its samples are in.
struct ComparePass<'a, 'r> {
    cfg: &'a Config,
    su: &'a Setup,
    fs: f64,
    seqs: &'a [Sequence],
    groups: &'a Groups,
    chainage: &'a Chainage,
    /// The alignment, when credible (else only the spectra are made).
    alignment: Option<&'a super::Alignment>,
    sim: &'a dyn Simulated,
    /// Samples `base..base + buf.axle1.len()`.
    buf: PerChannel<Vec<f32>>,
    base: usize,
    /// The first sequence not done.
    next: usize,
    pooled: Pooled,
    result: &'r mut DeterministicResult,
    error: Option<DeterministicError>,
    peak_held: usize,
}

impl ComparePass<'_, '_> {
    /// Do the sequences whose samples are in (all of them up to `upto` samples), in
    /// parallel; take their results in time order; drop the samples done with.
    fn work_on(&mut self, upto: usize) {
        let held_to = (self.base + self.buf.axle1.len()).min(upto);
        let ready = self.seqs[self.next..]
            .iter()
            .take_while(|s| s.context.end <= held_to)
            .count();
        if ready > 0 && self.error.is_none() {
            let (cfg, su, fs) = (self.cfg, self.su, self.fs);
            let view = View {
                base: self.base,
                accel: PerChannel::from_fn(|c| self.buf.get(c).as_slice()),
            };
            type Done = ([Option<CrossSpectra>; 2], Option<Outcome>);
            let done: Result<Vec<Done>, DeterministicError> = (self.next..self.next + ready)
                .into_par_iter()
                .map(|i| {
                    let s = &self.seqs[i];
                    let spectra = route::window_spectra(&view, s, fs);
                    let Some(alignment) = self.alignment else {
                        return Ok((spectra, None));
                    };
                    let filter = route::sequence_filter(su, cfg, s, fs)?;
                    let sums =
                        route::sequence_sums(su, self.sim, &view, s, &filter, self.chainage, fs)?;
                    let outcome = route::compare_sequence(
                        cfg,
                        su,
                        &view,
                        s,
                        &self.groups.group_of[i],
                        &filter,
                        sums.as_ref(),
                        alignment,
                        self.chainage,
                        self.sim,
                        fs,
                    )?;
                    Ok((spectra, Some(outcome)))
                })
                .collect();
            match done {
                Ok(done) => {
                    for (k, (spectra, outcome)) in done.into_iter().enumerate() {
                        if let Err(e) = self.pooled.add(self.next + k, spectra) {
                            self.error = Some(e);
                            break;
                        }
                        route::take_outcomes(self.result, outcome);
                    }
                }
                Err(e) => self.error = Some(e),
            }
        }
        self.next += ready;
        let keep = self
            .seqs
            .get(self.next)
            .map_or(self.base + self.buf.axle1.len(), |s| {
                s.context.start.max(self.base)
            });
        let drop = keep - self.base;
        if drop > 0 && drop >= self.buf.axle1.len() / 2 {
            for c in CHANNELS {
                self.buf.get_mut(c).drain(..drop);
            }
            self.base = keep;
        }
    }
}

impl RecordingSink for ComparePass<'_, '_> {
    fn begin(&mut self, _sample_rate_hz: f64) {}

    fn samples(&mut self, x: &PerChannel<&[f32]>) {
        let n = x.axle1.len();
        if self.next >= self.seqs.len() {
            // Nothing left to do: count the samples, keep none.
            self.base += self.buf.axle1.len() + n;
            CHANNELS.iter().for_each(|&c| self.buf.get_mut(c).clear());
            return;
        }
        for c in CHANNELS {
            self.buf.get_mut(c).extend_from_slice(x.get(c));
        }
        self.peak_held = self.peak_held.max(self.buf.axle1.len());
    }

    fn flag(&mut self, _f: &Flag) {}

    fn speed(&mut self, _s: &[SpeedSample]) {}

    fn work(&mut self) {
        self.work_on(usize::MAX);
    }
}
