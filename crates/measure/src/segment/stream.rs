//! Segmentation while the data is still coming in.
//!
//! The greedy scan decides a window from the speed over it and the data quality up to
//! `filter.margin_s` past it, so a sequence is final long before the recording ends. The
//! [`Segmenter`] takes the samples, the reader's flags and the GPS samples in time order; at
//! each [`Segmenter::advance`] it scans from where the last final sequence ended over what is
//! known so far, and keeps every sequence (and every rejection before it) whose context lies
//! before [`BadFinder::settled_before`]: nothing that arrives later can change those. The
//! rest of that scan is thrown away and redone at the next advance. [`Segmenter::keep_from`]
//! says which samples a later sequence may still need, so a streaming reader can drop the rest.
//!
//! The result does not depend on how the data was cut into pushes: [`super::segment`] is this
//! with one push. One condition: GPS samples must come in time order. When one arrives out of
//! order nothing more is decided until [`Segmenter::finish`], which then sorts them as the
//! one-push route does; if sequences had already been decided, [`Segmenter::finish`] says the
//! streamed result cannot be trusted and the caller reads the file whole instead.

use super::quality::BadFinder;
use super::scan::{self, Checkpoint};
use super::{Rejected, Segmentation, Sequence, SpeedTrack, speed};
use bogieval_core::channel::PerChannel;
use bogieval_core::config::Config;
use bogieval_core::recording::{Flag, SpeedSample};

/// Incremental segmentation of one recording (see the module docs).
#[derive(Debug)]
pub struct Segmenter<'c> {
    cfg: &'c Config,
    fs: f64,
    /// Window length, samples.
    n: usize,
    /// Filter margin, samples.
    margin: usize,
    finder: BadFinder,
    gps: Vec<SpeedSample>,
    /// GPS samples have come out of time order.
    disordered: bool,
    /// A GPS sample came out of order after sequences had been decided.
    broken: bool,
    /// Samples pushed (per channel).
    len: usize,
    from: Checkpoint,
    sequences: Vec<Sequence>,
    rejected: Vec<Rejected>,
    /// How many of `sequences` were handed out.
    handed: usize,
    /// The final speed track and its warnings, once finished.
    track: Option<(SpeedTrack, Vec<String>)>,
}

/// The streamed result could differ from reading the file whole: GPS samples came out of time
/// order after sequences had been decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reordered;

impl<'c> Segmenter<'c> {
    /// A segmenter for data at `fs` Hz (positive and finite) under `cfg`.
    pub fn new(fs: f64, cfg: &'c Config) -> Segmenter<'c> {
        let g = &cfg.segmentation;
        Segmenter {
            cfg,
            fs,
            n: ((g.sequence_s * fs).round() as usize).max(1),
            margin: (cfg.filter.margin_s * fs).round() as usize,
            finder: BadFinder::new(fs, g),
            gps: Vec::new(),
            disordered: false,
            broken: false,
            len: 0,
            from: Checkpoint::START,
            sequences: Vec::new(),
            rejected: Vec::new(),
            handed: 0,
            track: None,
        }
    }

    /// Judge only `channels` (the recording's recorded ones), before any push; all four by
    /// default.
    pub fn set_recorded(&mut self, channels: bogieval_core::channel::ChannelSet) {
        self.finder.set_recorded(channels);
    }

    /// The next samples of the four channels (equally long, continuing the previous push).
    pub fn push_samples(&mut self, x: &PerChannel<&[f32]>) {
        self.finder.push_samples(x);
        self.len += x.axle1.len();
    }

    /// A flag of the reader (a block gap, non-finite values, ...), before its samples.
    pub fn push_flag(&mut self, f: &Flag) {
        self.finder.push_flag(f);
    }

    /// GPS samples, s from the first acceleration sample, in time order.
    pub fn push_speed(&mut self, s: &[SpeedSample]) {
        for p in s {
            if let Some(last) = self.gps.last()
                && p.t_s < last.t_s
            {
                self.disordered = true;
                if !self.sequences.is_empty() || !self.rejected.is_empty() {
                    self.broken = true;
                }
            }
            self.gps.push(*p);
        }
    }

    /// Samples pushed so far, per channel.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Decide what can be decided; returns the sequences that became final.
    pub fn advance(&mut self) -> &[Sequence] {
        if !self.disordered && self.len > 0 {
            let h = self.finder.settled_before();
            let (track, _) = speed::build_track(&self.gps, &self.cfg.segmentation);
            let bad = self.finder.merged(self.len);
            let sc = scan::scan(&track, &bad, self.len, self.fs, self.cfg, &self.from);
            let last_final = sc.marks.iter().rposition(|(m, _)| {
                let w = &sc.sequences[m.next_index - self.from.next_index - 1].window;
                w.end + self.margin < h
            });
            if let Some(k) = last_final {
                let (mark, n_rejected) = sc.marks[k];
                let n_seq = mark.next_index - self.from.next_index;
                let mut seqs = sc.sequences;
                seqs.truncate(n_seq);
                let mut rej = sc.rejected;
                rej.truncate(n_rejected);
                self.sequences.extend(seqs);
                self.rejected.extend(rej);
                self.from = mark;
            }
        }
        self.hand_out()
    }

    fn hand_out(&mut self) -> &[Sequence] {
        let new = &self.sequences[self.handed..];
        self.handed = self.sequences.len();
        new
    }

    /// The first sample a sequence not yet handed out may use (its context included); samples
    /// before it are no longer needed.
    pub fn keep_from(&self) -> usize {
        if self.disordered {
            return 0;
        }
        let gps_h = self
            .gps
            .last()
            .map_or(0, |p| (p.t_s.max(0.0) * self.fs).floor() as usize);
        let h = self.finder.settled_before().min(gps_h).min(self.len);
        // Every window starting before h - n - margin was decided at the last advance.
        let start = self.from.i.max(h.saturating_sub(self.n + self.margin));
        start.saturating_sub(self.margin)
    }

    /// The data ended after `len` samples (at most those pushed): decide the rest. Returns the
    /// sequences that became final.
    pub fn finish(&mut self, len: usize) -> Result<&[Sequence], Reordered> {
        if self.broken {
            return Err(Reordered);
        }
        let len = len.min(self.len);
        self.finder.finish(len);
        let (track, warnings) = speed::build_track(&self.gps, &self.cfg.segmentation);
        let bad = self.finder.merged(len);
        let sc = scan::scan(&track, &bad, len, self.fs, self.cfg, &self.from);
        self.sequences.extend(sc.sequences);
        self.rejected.extend(sc.rejected);
        self.len = len;
        self.track = Some((track, warnings));
        Ok(self.hand_out())
    }

    /// Everything, after [`Segmenter::finish`]: the sequences, the rejections (sorted), the
    /// warnings of the speed track and the track.
    pub fn into_segmentation(self) -> Segmentation {
        let g = &self.cfg.segmentation;
        let (track, warnings) = self
            .track
            .unwrap_or_else(|| speed::build_track(&self.gps, g));
        let mut rejected = self.rejected;
        rejected.extend(scan::no_speed(&track, self.len as f64 / self.fs, g));
        rejected.sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
        Segmentation {
            sequences: self.sequences,
            rejected,
            warnings,
            speed_track: track,
        }
    }
}
