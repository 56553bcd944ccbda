//! Stretches of the recording no sequence may use: the reader's flags, NaN (or infinite)
//! samples, clipping and flat lines, on any recorded channel (a channel the recording does not
//! carry holds zeros, which would be a flat line everywhere: it is not scanned).
//!
//! Found per channel in one pass each (in parallel), then merged into a sorted list of disjoint
//! sample ranges, each with the causes that made it, worded for the user.

use bogieval_core::channel::{CHANNELS, Channel, ChannelSet, PerChannel};
use bogieval_core::config::SegmentationConfig;
use bogieval_core::recording::{Flag, Recording};
use rayon::prelude::*;
use std::ops::Range;

/// A merged unusable stretch: sample indices `range`, and why, one phrase per cause.
#[derive(Debug, Clone, PartialEq)]
pub struct Bad {
    /// Sample indices of the stretch.
    pub range: Range<usize>,
    /// What is wrong there, one phrase per cause, each with the fix where there is one.
    pub causes: Vec<String>,
}

#[derive(Debug, Clone)]
struct Cause {
    range: Range<usize>,
    text: String,
}

/// All unusable stretches of `rec`'s first `len` samples, merged, in order.
pub fn bad_stretches(rec: &Recording, len: usize, cfg: &SegmentationConfig) -> Vec<Bad> {
    let mut finder = BadFinder::new(rec.sample_rate_hz, cfg);
    finder.set_recorded(rec.recorded);
    finder.push_samples(&PerChannel::from_fn(|c| &rec.accel.get(c)[..len]));
    for f in &rec.flags {
        finder.push_flag(f);
    }
    finder.finish(len);
    finder.merged(len)
}

/// The unusable stretches found so far, as samples arrive in order: a one-pass run finder
/// per channel plus the reader's flags. [`BadFinder::settled_before`] says up to where the list
/// is final, so a streaming segmentation can decide windows before the data ends.
#[derive(Debug, Clone)]
pub struct BadFinder {
    fs: f64,
    cfg: SegmentationConfig,
    scans: [RunScan; 4],
    /// The channels scanned (and whose flags count): the recorded ones.
    recorded: ChannelSet,
    /// The reader's flags as causes, with the flag's channel index (4 for all channels) and its
    /// start time, s, for a chunking-independent order.
    flags: Vec<(f64, usize, Cause)>,
    /// Samples pushed per channel.
    len: usize,
    finished: bool,
}

impl BadFinder {
    /// A finder for data at `fs` Hz under `cfg`.
    pub fn new(fs: f64, cfg: &SegmentationConfig) -> BadFinder {
        let flat_min = ((cfg.flat_line_s * fs).round() as usize).max(2);
        BadFinder {
            fs,
            cfg: cfg.clone(),
            scans: CHANNELS.map(|c| RunScan::new(c, fs, flat_min, cfg)),
            recorded: ChannelSet::ALL,
            flags: Vec::new(),
            len: 0,
            finished: false,
        }
    }

    /// Scan only `channels` (the recording's [`Recording::recorded`]), before any push; all
    /// four by default.
    pub fn set_recorded(&mut self, channels: ChannelSet) {
        self.recorded = channels;
    }

    /// The next samples of all four channels (equally long slices, continuing the previous
    /// push), scanned in parallel.
    pub fn push_samples(&mut self, x: &PerChannel<&[f32]>) {
        let n = x.axle1.len();
        debug_assert!(CHANNELS.iter().all(|&c| x.get(c).len() == n));
        let cfg = &self.cfg;
        let recorded = self.recorded;
        self.scans
            .par_iter_mut()
            .filter(|s| recorded.contains(s.ch))
            .for_each(|s| s.push(x.get(s.ch), cfg));
        self.len += n;
    }

    /// One of the reader's flags (times in s from the first sample); a flag on a channel not
    /// recorded is left out.
    pub fn push_flag(&mut self, f: &Flag) {
        if f.channel.is_some_and(|c| !self.recorded.contains(c)) {
            return;
        }
        let fs = self.fs;
        let a = (f.t_start_s * fs).floor().max(0.0) as usize;
        let b = ((f.t_end_s * fs).ceil().max(0.0) as usize).max(a + 1);
        let who = f
            .channel
            .map_or("all channels".to_string(), |c| c.to_string());
        let cause = Cause {
            range: a..b,
            text: format!("{} on {who} (flagged when reading)", f.reason),
        };
        self.flags
            .push((f.t_start_s, f.channel.map_or(4, |c| c.index()), cause));
    }

    /// Close the runs still open at the end of the data.
    pub fn finish(&mut self, len: usize) {
        if !self.finished {
            let cfg = &self.cfg;
            for s in &mut self.scans {
                if self.recorded.contains(s.ch) {
                    s.finish(len, cfg);
                }
            }
            self.finished = true;
        }
    }

    /// Every stretch that starts before this sample index is known, with its final extent
    /// when it also ends before it; a stretch ending at or after it may still grow. Equals the
    /// data length once finished.
    pub fn settled_before(&self) -> usize {
        if self.finished {
            return usize::MAX;
        }
        self.scans
            .iter()
            .map(|s| s.open_start().unwrap_or(self.len))
            .min()
            .unwrap_or(0)
            .min(self.len)
    }

    /// The stretches found so far within `0..len`, merged and in order. The order does not
    /// depend on how the data was chunked: channel causes in channel order, then the flags by
    /// time and channel, sorted stably by range.
    pub fn merged(&self, len: usize) -> Vec<Bad> {
        let mut flags: Vec<&(f64, usize, Cause)> = self.flags.iter().collect();
        flags.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut causes: Vec<Cause> = self
            .scans
            .iter()
            .flat_map(|s| s.out.iter().cloned())
            .chain(
                flags
                    .into_iter()
                    // A flag starting at or after the end (in time, as the reader trims them)
                    // is dropped.
                    .filter(|(t, _, c)| c.range.start < len && *t < len as f64 / self.fs)
                    .map(|(_, _, c)| Cause {
                        range: c.range.start..c.range.end.min(len),
                        text: c.text.clone(),
                    }),
            )
            .collect();
        causes.sort_by_key(|c| (c.range.start, c.range.end));
        let mut out: Vec<Bad> = Vec::new();
        for c in causes {
            match out.last_mut() {
                Some(b) if c.range.start <= b.range.end => {
                    b.range.end = b.range.end.max(c.range.end);
                    if !b.causes.contains(&c.text) {
                        b.causes.push(c.text);
                    }
                }
                _ => out.push(Bad {
                    range: c.range,
                    causes: vec![c.text],
                }),
            }
        }
        out
    }
}

/// Incremental NaN, clipping and flat-line run finder of one channel. Blocks of samples that
/// are all finite, below the clip level and all different from their neighbours (nearly every
/// block of a live signal) are recognised by two branch-free scans and skipped.
#[derive(Debug, Clone)]
struct RunScan {
    ch: Channel,
    fs: f64,
    flat_min: usize,
    clip_f32: f32,
    /// Global index of the next sample.
    pos: usize,
    /// The last sample pushed (NaN before the first).
    prev: f32,
    /// Start of the current NaN run, if in one.
    nan_start: Option<usize>,
    /// Start and peak |a| of the current clipping run, if in one.
    clip_run: Option<(usize, f64)>,
    /// Start and value of the current run of equal values.
    flat_start: usize,
    flat_value: f32,
    out: Vec<Cause>,
    /// Skip clean blocks (off only to test the shortcut against the per-sample path).
    fast: bool,
}

impl RunScan {
    fn new(ch: Channel, fs: f64, flat_min: usize, cfg: &SegmentationConfig) -> Self {
        RunScan {
            ch,
            fs,
            flat_min,
            // The f32 comparison must agree with the f64 one: |a| >= clip exactly as f64.
            clip_f32: clip_threshold_f32(cfg.clip_level_mps2),
            pos: 0,
            prev: f32::NAN,
            nan_start: None,
            clip_run: None,
            flat_start: 0,
            flat_value: f32::NAN,
            out: Vec::new(),
            fast: true,
        }
    }

    fn in_run(&self) -> bool {
        self.nan_start.is_some() || self.clip_run.is_some()
    }

    /// The earliest start of a run that is still open (a flat run is always open: it may
    /// still reach `flat_min`).
    fn open_start(&self) -> Option<usize> {
        let mut m = if self.pos > 0 {
            Some(self.flat_start)
        } else {
            None
        };
        for s in [self.nan_start, self.clip_run.map(|r| r.0)]
            .into_iter()
            .flatten()
        {
            m = Some(m.map_or(s, |v: usize| v.min(s)));
        }
        m
    }

    fn push(&mut self, x: &[f32], cfg: &SegmentationConfig) {
        // A block no longer than `flat_min` cannot hold a whole reportable flat run, so only
        // the runs through its ends matter; below 16 samples the per-sample path is as quick.
        let block_len = self.flat_min.min(1024);
        let fast = self.fast && block_len >= 16;
        let mut i = 0;
        while i < x.len() {
            let end = if fast {
                (i + block_len).min(x.len())
            } else {
                x.len()
            };
            let block = &x[i..end];
            let prev = if i > 0 { x[i - 1] } else { self.prev };
            let clip = self.clip_f32;
            // A plain fold, so it vectorises (NaN fails the test too).
            if fast && !self.in_run() && block.iter().fold(true, |ok, v| ok & (v.abs() < clip)) {
                self.skip_block(block, prev, cfg);
            } else {
                for (k, &v) in block.iter().enumerate() {
                    let p = if i + k > 0 { x[i + k - 1] } else { self.prev };
                    self.step(self.pos + k, v, p, cfg);
                }
            }
            self.pos += block.len();
            i = end;
        }
        if let Some(&last) = x.last() {
            self.prev = last;
        }
    }

    /// [`RunScan::step`] over a block of finite samples below the clip level, outside NaN
    /// and clipping runs, at most `flat_min` long: the open flat run goes on through the
    /// samples equal to `prev` (the one before the block); if the block leaves it, it closes
    /// there and the run through the block's end opens. The runs in between are shorter than
    /// `flat_min` and so never reported.
    fn skip_block(&mut self, block: &[f32], prev: f32, cfg: &SegmentationConfig) {
        let g0 = self.pos;
        let n = block.len();
        let p = block.iter().take_while(|&&v| v == prev).count();
        if p == n {
            return;
        }
        if g0 + p > 0 {
            self.close_flat(g0 + p, cfg);
        }
        let last = block[n - 1];
        let mut q = n - 1;
        while q > p && block[q - 1] == last {
            q -= 1;
        }
        self.flat_start = g0 + q;
        self.flat_value = last;
    }

    fn step(&mut self, k: usize, v: f32, prev: f32, cfg: &SegmentationConfig) {
        if !v.is_finite() {
            self.nan_start.get_or_insert(k);
        } else if let Some(a) = self.nan_start.take() {
            self.push_nan(a..k);
        }
        if v.is_finite() && v.abs() >= self.clip_f32 {
            let peak = f64::from(v.abs());
            match &mut self.clip_run {
                Some((_, p)) => *p = p.max(peak),
                None => self.clip_run = Some((k, peak)),
            }
        } else if let Some((a, peak)) = self.clip_run.take() {
            self.push_clip(a..k, peak, cfg);
        }
        if k == 0 {
            self.flat_value = v;
        } else if v != prev {
            self.close_flat(k, cfg);
            self.flat_start = k;
            self.flat_value = v;
        }
    }

    /// Close the open runs at the end of the data, `n` samples (at most the samples pushed).
    fn finish(&mut self, n: usize, cfg: &SegmentationConfig) {
        if let Some(a) = self.nan_start.take() {
            self.push_nan(a..n);
        }
        if let Some((a, peak)) = self.clip_run.take() {
            self.push_clip(a..n, peak, cfg);
        }
        if n > 0 {
            self.close_flat(n, cfg);
        }
    }

    fn close_flat(&mut self, end: usize, cfg: &SegmentationConfig) {
        let a = self.flat_start;
        if end - a >= self.flat_min && self.flat_value.is_finite() {
            let r = a..end;
            self.out.push(Cause {
                text: format!(
                    "{}: flat line, value {} for {:.2} s (limit `segmentation.flat_line_s` = {} \
                     s): a dead sensor or a stuck logger",
                    self.ch,
                    self.flat_value,
                    (r.end - r.start) as f64 / self.fs,
                    cfg.flat_line_s
                ),
                range: r,
            });
        }
    }

    fn push_nan(&mut self, r: Range<usize>) {
        self.out.push(Cause {
            text: format!(
                "{}: {:.3} s of NaN (missing data)",
                self.ch,
                (r.end - r.start) as f64 / self.fs
            ),
            range: r,
        });
    }

    fn push_clip(&mut self, r: Range<usize>, peak: f64, cfg: &SegmentationConfig) {
        self.out.push(Cause {
            range: r,
            text: format!(
                "{}: clipping, |a| up to {peak:.1} m/s^2 at or above \
                 `segmentation.clip_level_mps2` = {} m/s^2 (raise it if the sensor's range is \
                 larger)",
                self.ch, cfg.clip_level_mps2
            ),
        });
    }
}

/// The smallest f32 whose value as f64 is at least `clip` (so `|v| >= it` in f32 is exactly
/// `f64::from(|v|) >= clip`).
fn clip_threshold_f32(clip: f64) -> f32 {
    let mut t = clip as f32;
    if f64::from(t) < clip {
        t = t.next_up();
    }
    while f64::from(t.next_down()) >= clip {
        t = t.next_down();
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_threshold_is_exact() {
        for c in [490.0, 0.1, 1e-3, 123.456789] {
            let t = clip_threshold_f32(c);
            assert!(f64::from(t) >= c && f64::from(t.next_down()) < c, "{c}");
        }
    }

    #[test]
    fn runs_at_block_edges_and_the_ends() {
        // Runs straddling the 1024-sample blocks and the ends of the data.
        let n = 5000;
        let fs = 1000.0;
        let noise = |k: usize| ((k * 7919) % 101) as f32 * 0.01 - 0.5;
        let mut x: Vec<f32> = (0..n).map(noise).collect();
        x[1020..1030].fill(f32::NAN);
        x[2040..2050].fill(-700.0);
        x[3000..3600].fill(1.0);
        x[4990..].fill(f32::NAN);
        x[0..2].fill(900.0);
        x[3672..4096].fill(2.0); // ends at a block edge, the next block is clean
        let cfg = SegmentationConfig::default();
        let mut scan = RunScan::new(Channel::Axle1, fs, 400, &cfg);
        scan.push(&x, &cfg);
        scan.finish(n, &cfg);
        let mut got: Vec<_> = scan.out.into_iter().map(|c| c.range).collect();
        got.sort_by_key(|r| r.start);
        // The -700 run is clipping; it is also flat but only 10 samples long.
        assert_eq!(
            got,
            vec![
                0..2,
                1020..1030,
                2040..2050,
                3000..3600,
                3672..4096,
                4990..5000
            ]
        );
    }

    #[test]
    fn skipping_clean_blocks_matches_the_per_sample_scan() {
        use rand::{RngExt, SeedableRng};
        let cfg = SegmentationConfig::default();
        for seed in 0..40u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let n = 20_000;
            // Coarsely quantised noise: equal neighbours are common, as in real files.
            let mut x: Vec<f32> = (0..n)
                .map(|_| (rng.random_range(-3i32..=3) as f32) * 0.001)
                .collect();
            for _ in 0..rng.random_range(0..6) {
                let a = rng.random_range(0..n);
                let b = (a + rng.random_range(1..300)).min(n);
                let fill = match rng.random_range(0..3) {
                    0 => f32::NAN,
                    1 => 700.0,
                    _ => 0.25,
                };
                x[a..b].fill(fill);
            }
            let flat_min = [16, 40, 64, 200][seed as usize % 4];
            let mut fast = RunScan::new(Channel::Frame1, 1000.0, flat_min, &cfg);
            let mut slow = fast.clone();
            slow.fast = false;
            let mut i = 0;
            while i < n {
                let j = (i + rng.random_range(1..3000)).min(n);
                fast.push(&x[i..j], &cfg);
                slow.push(&x[i..j], &cfg);
                assert_eq!(fast.open_start(), slow.open_start(), "seed {seed} at {j}");
                i = j;
            }
            fast.finish(n, &cfg);
            slow.finish(n, &cfg);
            let ranges = |s: &RunScan| -> Vec<(Range<usize>, String)> {
                s.out
                    .iter()
                    .map(|c| (c.range.clone(), c.text.clone()))
                    .collect()
            };
            assert_eq!(ranges(&fast), ranges(&slow), "seed {seed}");
        }
    }

    #[test]
    fn finds_and_merges_each_kind() {
        let n = 1000;
        let fs = 100.0;
        let noise = |k: usize| ((k * 7919) % 101) as f32 * 0.01 - 0.5;
        let mut accel = PerChannel::from_fn(|_| (0..n).map(noise).collect::<Vec<f32>>());
        accel.axle1[100..110].fill(f32::NAN);
        accel.frame2[105..120].fill(600.0); // clipping, overlapping the NaN: merged
        accel.axle2[500..560].fill(0.25); // flat for 0.6 s > 0.5 s
        accel.frame1[700..740].fill(0.25); // flat for 0.4 s: fine
        let rec = Recording {
            sample_rate_hz: fs,
            accel,
            flags: vec![Flag {
                t_start_s: 8.0,
                t_end_s: 8.5,
                channel: None,
                reason: "block gap of 0.500 s".into(),
            }],
            ..Recording::default()
        };
        let bad = bad_stretches(&rec, n, &SegmentationConfig::default());
        let ranges: Vec<_> = bad.iter().map(|b| b.range.clone()).collect();
        assert_eq!(ranges, vec![100..120, 500..560, 800..850]);
        assert_eq!(bad[0].causes.len(), 2);
        assert!(bad[0].causes[0].contains("axle1") && bad[0].causes[0].contains("NaN"));
        assert!(bad[0].causes[1].contains("frame2: clipping") && bad[0].causes[1].contains("600"));
        assert!(bad[1].causes[0].contains("axle2: flat line"));
        assert!(bad[2].causes[0].contains("block gap") && bad[2].causes[0].contains("all"));
    }
}
