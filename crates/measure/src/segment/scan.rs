//! The greedy scan for sequences along each piece of the speed track, and the listing of
//! what is not used.

use super::quality::Bad;
use super::speed::{SpeedTrack, window_speed};
use super::{RejectKind, Rejected, SCAN_STEP_S, Sequence};
use bogieval_core::config::{Config, SegmentationConfig};
use std::ops::Range;

pub struct Scanned {
    pub sequences: Vec<Sequence>,
    pub rejected: Vec<Rejected>,
    /// After each accepted sequence: where the scan stood and how many rejections it had
    /// listed (a point it can resume from).
    pub marks: Vec<(Checkpoint, usize)>,
}

/// A point to resume the scan from: just after an accepted sequence, with no failing run
/// open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Checkpoint {
    /// Index of the speed piece the scan is in.
    pub piece: usize,
    /// The next candidate window's first sample.
    pub i: usize,
    /// The next sequence's number.
    pub next_index: usize,
}

impl Checkpoint {
    /// The start of the recording.
    pub const START: Checkpoint = Checkpoint {
        piece: 0,
        i: 0,
        next_index: 1,
    };
}

/// A run of consecutive candidate windows that failed the speed test.
struct FailRun {
    start: usize,
    /// Windows whose mean was below the minimum speed.
    low: usize,
    /// Windows at or above the minimum speed whose spread was too large.
    spread: usize,
    /// Smallest spread among those, km/h.
    min_spread: f64,
    lo_kmh: f64,
    hi_kmh: f64,
}

impl FailRun {
    fn new(start: usize) -> FailRun {
        FailRun {
            start,
            low: 0,
            spread: 0,
            min_spread: f64::INFINITY,
            lo_kmh: f64::INFINITY,
            hi_kmh: f64::NEG_INFINITY,
        }
    }

    fn into_rejected(self, end: usize, fs: f64, g: &SegmentationConfig) -> Rejected {
        let range = format!("speed {:.1}-{:.1} km/h", self.lo_kmh, self.hi_kmh);
        let low = format!(
            "mean speed below `segmentation.min_speed_kmh` = {} km/h",
            g.min_speed_kmh
        );
        let spread = format!(
            "speed not constant: it varies by at least {:.1} km/h over every {} s window \
             (limit `segmentation.speed_band_kmh` = {} km/h; raise it to accept such windows)",
            self.min_spread, g.sequence_s, g.speed_band_kmh
        );
        let reason = match (self.low > 0, self.spread > 0) {
            (true, false) => format!("{low} ({range})"),
            (false, _) => format!("{spread} ({range})"),
            (true, true) => format!("{range}: partly {low}; where faster, {spread}"),
        };
        Rejected {
            t_start_s: self.start as f64 / fs,
            t_end_s: end as f64 / fs,
            kind: RejectKind::Speed,
            reason,
        }
    }
}

/// The bad stretches overlapping `r` (`bad` sorted and disjoint).
fn overlapping<'a>(bad: &'a [Bad], r: &Range<usize>) -> &'a [Bad] {
    let a = bad.partition_point(|b| b.range.end <= r.start);
    let b = bad.partition_point(|b| b.range.start < r.end);
    &bad[a..b.max(a)]
}

/// The window widened by up to `margin` samples each side, within `0..len` and clean data.
fn context(window: &Range<usize>, bad: &[Bad], margin: usize, len: usize) -> Range<usize> {
    let j = bad.partition_point(|b| b.range.end <= window.start);
    let left_limit = if j > 0 { bad[j - 1].range.end } else { 0 };
    let right_limit = bad.get(j).map_or(len, |b| b.range.start.min(len));
    window.start.saturating_sub(margin).max(left_limit)..(window.end + margin).min(right_limit)
}

fn data_reason(at_s: f64, bads: &[Bad]) -> String {
    let mut causes: Vec<&str> = Vec::new();
    for b in bads {
        for c in &b.causes {
            if !causes.contains(&c.as_str()) {
                causes.push(c);
            }
        }
    }
    let shown = causes.len().min(3);
    let mut s = format!(
        "window at t = {at_s:.1} s has constant speed but unusable data: {}",
        causes[..shown].join("; ")
    );
    if causes.len() > shown {
        s.push_str(&format!("; and {} more", causes.len() - shown));
    }
    s
}

/// Scan the pieces of `track` from `from` on (pieces before `from.piece` and samples before
/// `from.i` are not looked at).
pub fn scan(
    track: &SpeedTrack,
    bad: &[Bad],
    len: usize,
    fs: f64,
    cfg: &Config,
    from: &Checkpoint,
) -> Scanned {
    let g = &cfg.segmentation;
    let n = ((g.sequence_s * fs).round() as usize).max(1);
    let step = ((SCAN_STEP_S * fs).round() as usize).max(1);
    let margin = (cfg.filter.margin_s * fs).round() as usize;
    let mut out = Scanned {
        sequences: Vec::new(),
        rejected: Vec::new(),
        marks: Vec::new(),
    };
    let pieces = track.pieces.iter().zip(&track.piece_ranges).enumerate();
    for (p, (piece, idx)) in pieces.skip(from.piece) {
        let samples = &track.samples[idx.clone()];
        let first = ((piece.t_start_s.max(0.0) * fs).ceil() as usize).min(len);
        let last = ((piece.t_end_s * fs + 1e-9).floor().max(0.0) as usize).min(len);
        if last <= first {
            continue;
        }
        let mut i = if p == from.piece {
            first.max(from.i)
        } else {
            first
        };
        let mut run: Option<FailRun> = None;
        while i + n <= last {
            let w = i..i + n;
            let ws = window_speed(samples, w.start as f64 / fs, w.end as f64 / fs);
            let spread = ws.max_kmh - ws.min_kmh;
            let low = ws.mean_kmh < g.min_speed_kmh;
            if low || spread > g.speed_band_kmh + 1e-9 {
                let r = run.get_or_insert_with(|| FailRun::new(i));
                if low {
                    r.low += 1;
                } else {
                    r.spread += 1;
                    r.min_spread = r.min_spread.min(spread);
                }
                r.lo_kmh = r.lo_kmh.min(ws.min_kmh);
                r.hi_kmh = r.hi_kmh.max(ws.max_kmh);
                i += step;
                continue;
            }
            if let Some(r) = run.take() {
                out.rejected.push(r.into_rejected(i, fs, g));
            }
            let hits = overlapping(bad, &w);
            if hits.is_empty() {
                out.sequences.push(Sequence {
                    index: from.next_index + out.sequences.len(),
                    t_start_s: w.start as f64 / fs,
                    t_end_s: w.end as f64 / fs,
                    speed_kmh: ws.mean_kmh,
                    speed_spread_kmh: spread,
                    context: context(&w, bad, margin, len),
                    window: w,
                });
                i += n;
                let mark = Checkpoint {
                    piece: p,
                    i,
                    next_index: from.next_index + out.sequences.len(),
                };
                out.marks.push((mark, out.rejected.len()));
            } else {
                let bad_end = hits.iter().map(|b| b.range.end).max().unwrap_or(w.end);
                out.rejected.push(Rejected {
                    t_start_s: w.start as f64 / fs,
                    t_end_s: w.end.max(bad_end) as f64 / fs,
                    kind: RejectKind::Data,
                    reason: data_reason(w.start as f64 / fs, hits),
                });
                i = bad_end.max(i + 1);
            }
        }
        if let Some(r) = run.take() {
            out.rejected.push(r.into_rejected(last, fs, g));
        } else if i < last {
            out.rejected.push(Rejected {
                t_start_s: i as f64 / fs,
                t_end_s: last as f64 / fs,
                kind: RejectKind::TooShort,
                reason: format!(
                    "{:.1} s left before the speed track ends (GPS gap or end of data), shorter \
                     than `segmentation.sequence_s` = {} s",
                    (last - i) as f64 / fs,
                    g.sequence_s
                ),
            });
        }
    }
    out
}

/// The stretches of `0..dur_s` without speed: before the first piece, between pieces (GPS
/// gaps), after the last, or everything when there is no GPS.
pub fn no_speed(track: &SpeedTrack, dur_s: f64, g: &SegmentationConfig) -> Vec<Rejected> {
    let mut out = Vec::new();
    let mut push = |a: f64, b: f64, reason: String| {
        let (a, b) = (a.max(0.0), b.min(dur_s));
        if b > a {
            out.push(Rejected {
                t_start_s: a,
                t_end_s: b,
                kind: RejectKind::NoSpeed,
                reason,
            });
        }
    };
    let Some(first) = track.pieces.first() else {
        let why = if track.samples_in == 0 {
            "no GPS speed in the recording: give a GPS file (`--gps`) or check the speed \
             topic/column (`channels.speed_topic`, `channels.speed_column`)"
                .to_string()
        } else {
            format!(
                "no usable GPS speed: all {} samples were dropped (see the warnings)",
                track.samples_in
            )
        };
        push(0.0, dur_s, why);
        return out;
    };
    push(
        0.0,
        first.t_start_s,
        format!(
            "no GPS speed before t = {:.1} s (the GPS starts later; check \
             `channels.gps_time_offset_s`)",
            first.t_start_s
        ),
    );
    for w in track.pieces.windows(2) {
        let gap = w[1].t_start_s - w[0].t_end_s;
        push(
            w[0].t_end_s,
            w[1].t_start_s,
            format!(
                "no speed from t = {:.1} s to {:.1} s: GPS gap of {gap:.1} s (limit \
                 `segmentation.max_gps_gap_s` = {} s; raise it to interpolate across)",
                w[0].t_end_s, w[1].t_start_s, g.max_gps_gap_s
            ),
        );
    }
    let last = track.pieces.last().expect("non-empty");
    push(
        last.t_end_s,
        dur_s,
        format!("no GPS speed after t = {:.1} s", last.t_end_s),
    );
    out
}
