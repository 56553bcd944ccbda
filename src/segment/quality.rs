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

/// NaN, clipping and flat-line runs of one channel.
fn channel_causes(
    ch: Channel,
    x: &[f32],
    fs: f64,
    flat_min: usize,
    cfg: &SegmentationConfig,
) -> Vec<Cause> {
    let clip = cfg.clip_level_mps2;
    let mut out = Vec::new();
    let dur = |r: &Range<usize>| (r.end - r.start) as f64 / fs;
    // Non-finite runs.
    let mut i = 0;
    while i < x.len() {
        if !x[i].is_finite() {
            let a = i;
            while i < x.len() && !x[i].is_finite() {
                i += 1;
            }
            let r = a..i;
            out.push(Cause {
                text: format!("{ch}: {:.3} s of NaN (missing data)", dur(&r)),
                range: r,
            });
        } else {
            i += 1;
        }
    }
    // Clipping runs (|a| at or above the sensor's range).
    let mut i = 0;
    while i < x.len() {
        if f64::from(x[i].abs()) >= clip && x[i].is_finite() {
            let a = i;
            let mut peak = 0.0f64;
            while i < x.len() && f64::from(x[i].abs()) >= clip && x[i].is_finite() {
                peak = peak.max(f64::from(x[i].abs()));
                i += 1;
            }
            out.push(Cause {
                range: a..i,
                text: format!(
                    "{ch}: clipping, |a| up to {peak:.1} m/s^2 at or above \
                     `segmentation.clip_level_mps2` = {clip} m/s^2 (raise it if the sensor's \
                     range is larger)"
                ),
            });
        } else {
            i += 1;
        }
    }
    // Flat lines: runs of one repeated value.
    let mut a = 0;
    for i in 1..=x.len() {
        if i == x.len() || x[i] != x[a] {
            if i - a >= flat_min && x[a].is_finite() {
                let r = a..i;
                out.push(Cause {
                    text: format!(
                        "{ch}: flat line, value {} for {:.2} s (limit `segmentation.flat_line_s` \
                         = {} s): a dead sensor or a stuck logger",
                        x[a],
                        dur(&r),
                        cfg.flat_line_s
                    ),
                    range: r,
                });
            }
            a = i;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::PerChannel;
    use crate::recording::Flag;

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
