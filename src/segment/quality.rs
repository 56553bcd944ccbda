//! Stretches of the recording no sequence may use: the reader's flags, NaN (or infinite)
//! samples, clipping and flat lines, on any channel.
//!
//! Found per channel in one pass each (in parallel), then merged into a sorted list of disjoint
//! sample ranges, each with the causes that made it, worded for the user.

use crate::channel::{CHANNELS, Channel};
use crate::config::SegmentationConfig;
use crate::recording::Recording;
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
    let fs = rec.sample_rate_hz;
    let flat_min = ((cfg.flat_line_s * fs).round() as usize).max(2);
    let mut causes: Vec<Cause> = CHANNELS
        .par_iter()
        .flat_map_iter(|&c| channel_causes(c, &rec.accel.get(c)[..len], fs, flat_min, cfg))
        .collect();
    for f in &rec.flags {
        let a = (f.t_start_s * fs).floor().clamp(0.0, len as f64) as usize;
        let b = ((f.t_end_s * fs).ceil().clamp(0.0, len as f64) as usize).max(a + 1);
        if a >= len {
            continue;
        }
        let who = f
            .channel
            .map_or("all channels".to_string(), |c| c.to_string());
        causes.push(Cause {
            range: a..b.min(len),
            text: format!("{} on {who} (flagged when reading)", f.reason),
        });
    }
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

/// NaN, clipping and flat-line runs of one channel, in one pass. Blocks of samples that are
/// all finite, below the clip level and all different from their neighbours (nearly every
/// block of a live signal) are recognised by two branch-free scans and skipped.
fn channel_causes(
    ch: Channel,
    x: &[f32],
    fs: f64,
    flat_min: usize,
    cfg: &SegmentationConfig,
) -> Vec<Cause> {
    const BLOCK: usize = 1024;
    let mut scan = RunScan::new(ch, fs, flat_min, cfg);
    let mut i = 0;
    while i < x.len() {
        let end = (i + BLOCK).min(x.len());
        let block = &x[i..end];
        let prev = if i > 0 { x[i - 1] } else { f32::NAN };
        let in_range = block
            .iter()
            .fold(true, |ok, v| ok & (v.abs() < scan.clip_f32));
        let changing = block
            .iter()
            .zip(std::iter::once(&prev).chain(block.iter()))
            .fold(true, |ok, (v, p)| ok & (v != p));
        if in_range && changing && !scan.in_run() {
            // Every sample differs from the one before: the open run of equal values ends at
            // the block's start, and the new one is its last sample alone.
            if i > 0 {
                scan.close_flat(x, i);
            }
            scan.flat_start = end - 1;
        } else {
            for k in i..end {
                scan.step(x, k);
            }
        }
        i = end;
    }
    scan.finish(x);
    scan.out
}

/// State of the one-pass run finder of [`channel_causes`].
struct RunScan<'a> {
    ch: Channel,
    fs: f64,
    flat_min: usize,
    cfg: &'a SegmentationConfig,
    clip_f32: f32,
    /// Start of the current NaN run, if in one.
    nan_start: Option<usize>,
    /// Start and peak |a| of the current clipping run, if in one.
    clip_run: Option<(usize, f64)>,
    /// Start of the current run of equal values.
    flat_start: usize,
    out: Vec<Cause>,
}

impl<'a> RunScan<'a> {
    fn new(ch: Channel, fs: f64, flat_min: usize, cfg: &'a SegmentationConfig) -> Self {
        RunScan {
            ch,
            fs,
            flat_min,
            cfg,
            // The f32 comparison must agree with the f64 one: |a| >= clip exactly as f64.
            clip_f32: clip_threshold_f32(cfg.clip_level_mps2),
            nan_start: None,
            clip_run: None,
            flat_start: 0,
            out: Vec::new(),
        }
    }

    fn in_run(&self) -> bool {
        self.nan_start.is_some() || self.clip_run.is_some()
    }

    fn step(&mut self, x: &[f32], k: usize) {
        let v = x[k];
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
            self.push_clip(a..k, peak);
        }
        if k > 0 && v != x[k - 1] {
            self.close_flat(x, k);
            self.flat_start = k;
        }
    }

    fn finish(&mut self, x: &[f32]) {
        let n = x.len();
        if let Some(a) = self.nan_start.take() {
            self.push_nan(a..n);
        }
        if let Some((a, peak)) = self.clip_run.take() {
            self.push_clip(a..n, peak);
        }
        if n > 0 {
            self.close_flat(x, n);
        }
    }

    fn close_flat(&mut self, x: &[f32], end: usize) {
        let a = self.flat_start;
        if end - a >= self.flat_min && x[a].is_finite() {
            let r = a..end;
            self.out.push(Cause {
                text: format!(
                    "{}: flat line, value {} for {:.2} s (limit `segmentation.flat_line_s` = {} \
                     s): a dead sensor or a stuck logger",
                    self.ch,
                    x[a],
                    (r.end - r.start) as f64 / self.fs,
                    self.cfg.flat_line_s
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

    fn push_clip(&mut self, r: Range<usize>, peak: f64) {
        self.out.push(Cause {
            range: r,
            text: format!(
                "{}: clipping, |a| up to {peak:.1} m/s^2 at or above \
                 `segmentation.clip_level_mps2` = {} m/s^2 (raise it if the sensor's range is \
                 larger)",
                self.ch, self.cfg.clip_level_mps2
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
    use crate::channel::PerChannel;
    use crate::recording::Flag;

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
        let mut got: Vec<_> = channel_causes(Channel::Axle1, &x, fs, 400, &cfg)
            .into_iter()
            .map(|c| c.range)
            .collect();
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
