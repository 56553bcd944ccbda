//! Measuring a recording while it is read: the reader hands the samples to a [`Streamer`],
//! which segments them as they come ([`Segmenter`]), measures each sequence as soon as it is
//! final (while the reader parses the next batch) and drops every sample no later sequence
//! can use. Memory is then the reader's two batches plus about two sequences of samples
//! (a 20 s window, its margins and what arrived since the last final sequence), whatever the
//! length of the recording. The result is the one [`super::measure`] gives for the same file
//! read whole (tested on every committed recording).

use super::{Measurement, Samples, SequenceResult, finish, measure_sequences};
use crate::segment::{Rejected, Segmenter, Sequence};
use bogieval_core::channel::{CHANNELS, ChannelSet, PerChannel};
use bogieval_core::config::Config;
use bogieval_core::recording::{Damage, Flag, RecordingSink, SpeedSample, StreamEnd};
use bogieval_ingest::{self as ingest, ReadOptions};
use std::path::Path;

/// A [`RecordingSink`] that measures (see the module docs).
#[derive(Debug)]
pub struct Streamer<'c> {
    cfg: &'c Config,
    fs: f64,
    seg: Option<Segmenter<'c>>,
    /// Samples `base..base + buf.axle1.len()`.
    buf: PerChannel<Vec<f32>>,
    base: usize,
    /// Final sequences not measured yet.
    queued: Vec<Sequence>,
    // Samples from `seg.len()` on are in `buf` but not yet scanned by the segmenter.
    outcomes: Vec<Result<SequenceResult, Rejected>>,
    /// Most samples per channel held at once.
    peak_held: usize,
    /// The channels the recording carries (the reader says so when not all four).
    recorded: ChannelSet,
}

impl<'c> Streamer<'c> {
    /// A streamer measuring under `cfg`.
    pub fn new(cfg: &'c Config) -> Streamer<'c> {
        Streamer {
            cfg,
            fs: 0.0,
            seg: None,
            buf: PerChannel::default(),
            base: 0,
            queued: Vec::new(),
            outcomes: Vec::new(),
            peak_held: 0,
            recorded: ChannelSet::ALL,
        }
    }

    /// The most samples per channel held at any time (the memory bound at work).
    pub fn peak_held_samples(&self) -> usize {
        self.peak_held
    }

    /// Scan the samples that came since the last call, decide what can be decided, measure
    /// the sequences that became final, then drop the samples no later sequence needs.
    fn catch_up(&mut self) {
        let Some(seg) = &mut self.seg else { return };
        let from = seg.len() - self.base;
        if from < self.buf.axle1.len() {
            let buf = &self.buf;
            seg.push_samples(&PerChannel::from_fn(|c| &buf.get(c)[from..]));
            let new = seg.advance();
            self.queued.extend_from_slice(new);
        }
        self.measure_queued();
        let Some(seg) = &self.seg else { return };
        let keep = seg.keep_from().max(self.base);
        let drop = keep - self.base;
        // Drop in large steps, so the copying stays a small part of the work.
        if drop > 0 && drop >= self.buf.axle1.len() / 2 {
            for c in CHANNELS {
                self.buf.get_mut(c).drain(..drop);
            }
            self.base = keep;
        }
    }

    fn measure_queued(&mut self) {
        if self.queued.is_empty() {
            return;
        }
        let view = Samples {
            base: self.base,
            accel: PerChannel::from_fn(|c| self.buf.get(c).as_slice()),
            recorded: self.recorded,
        };
        let out = measure_sequences(&view, &self.queued, self.fs, self.cfg);
        self.outcomes.extend(out);
        self.queued.clear();
    }

    /// The measurement, once the reader is done (`end` says how long the recording was and
    /// what the reader has to say). `None` when the stream cannot be trusted (GPS out of
    /// order after sequences were decided): read the file whole instead.
    pub fn finish(mut self, source: String, end: StreamEnd) -> Option<Measurement> {
        self.catch_up();
        let mut seg = self.seg.take()?;
        self.queued = seg.finish(end.len).ok()?.to_vec();
        self.measure_queued();
        let segmentation = seg.into_segmentation();
        Some(finish(
            source,
            self.fs,
            end.len,
            self.cfg,
            segmentation,
            self.outcomes,
            end.warnings,
            end.damage.as_ref(),
            self.recorded,
        ))
    }
}

impl RecordingSink for Streamer<'_> {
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
        // Only kept here; scanned in `work`, while the reader parses the next batch.
        for c in CHANNELS {
            let b = self.buf.get_mut(c);
            if self.recorded.contains(c) {
                b.extend_from_slice(x.get(c));
            } else {
                // Zeros, as a whole read holds them (see `Recording::accel`).
                b.resize(b.len() + x.get(c).len(), 0.0);
            }
        }
        self.peak_held = self.peak_held.max(self.buf.axle1.len());
    }

    fn flag(&mut self, f: &Flag) {
        if let Some(seg) = &mut self.seg {
            seg.push_flag(f);
        }
    }

    fn speed(&mut self, s: &[SpeedSample]) {
        if let Some(seg) = &mut self.seg {
            seg.push_speed(s);
        }
    }

    fn work(&mut self) {
        self.catch_up();
    }
}

/// Read and measure the file at `path` in one pass without holding it, when it can be
/// streamed (see [`ingest::stream_recording`]); `None` otherwise: then read it whole with
/// [`ingest::read_recording`] and measure it with [`super::measure`].
pub fn measure_path(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
) -> Option<(Measurement, Option<Damage>, usize)> {
    measure_path_with(path, cfg, opts, &|_| {})
}

/// [`measure_path`], telling `read_to` the byte offsets of the file the read gets past (see
/// [`ingest::stream_recording_with`]).
pub fn measure_path_with(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
    read_to: &(dyn Fn(u64) + Sync),
) -> Option<(Measurement, Option<Damage>, usize)> {
    let mut streamer = Streamer::new(cfg);
    let end = ingest::stream_recording_with(path, cfg, opts, &mut streamer, read_to).ok()?;
    streamer.seg.as_ref()?;
    let damage = end.damage.clone();
    let peak = streamer.peak_held_samples();
    let m = streamer.finish(path.display().to_string(), end)?;
    Some((m, damage, peak))
}
