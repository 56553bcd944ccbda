//! Puts the samples of one channel on a uniform time grid, whatever layout delivered them.
//!
//! A channel starts at the time of its first sample (`start_ns`, on the file's clock, ns) and
//! sample `i` sits at `start_ns + i / rate_hz`. A block (or a single sample) is placed by its
//! time: within half a sample of the next free slot it is contiguous; later, the slots between
//! are filled with NaN and flagged ("block gap"); earlier but after the previous block's start,
//! the overlapping part of the new block is discarded and the stretch flagged; at or before the
//! previous block's start it is an error (non-monotonic time). A gap longer than
//! [`MAX_GAP_S`] is an error: the two sides are not one recording.
//!
//! Values that are NaN or infinite in the file are stored as NaN and flagged.
//!
//! One-sample layouts (MCAP `{"value"}`, CSV rows) carry no rate: the first
//! [`RATE_PROBE_SAMPLES`] are buffered, the rate is taken from their spacing (the median
//! interval, then the span), snapped to a whole number of Hz when within 1e-4 of it (loggers
//! run at whole rates; times written with few decimals blur the estimate), and otherwise refined
//! from the growing span as the data comes in.

use crate::IngestError;
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::recording::{Flag, RecordingSink};

/// Longest gap inside one recording, s (1 h).
pub const MAX_GAP_S: f64 = 3600.0;

pub use bogieval_core::recording::MAX_RATE_HZ;

/// Samples buffered before a one-sample layout's rate is fixed.
pub const RATE_PROBE_SAMPLES: usize = 64;

/// What went wrong placing a sample; the caller adds file, channel and time context.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum GridError {
    RateMismatch {
        t_ns: i128,
        found_hz: f64,
        expected_hz: f64,
    },
    NonMonotonic {
        t_ns: i128,
        prev_ns: i128,
    },
    GapTooLong {
        t_ns: i128,
        gap_s: f64,
    },
    OffGrid {
        t_ns: i128,
        offset: f64,
        rate_hz: f64,
    },
    TooFewSamples {
        found: usize,
    },
    BadRate {
        t_ns: i128,
        found_hz: f64,
    },
}

fn check_rate(t_ns: i128, rate: f64) -> Result<(), GridError> {
    if rate.is_finite() && rate > 0.0 && rate <= MAX_RATE_HZ {
        Ok(())
    } else {
        Err(GridError::BadRate {
            t_ns,
            found_hz: rate,
        })
    }
}

/// A flagged stretch in sample indices of one channel, `[start, end)`.
#[derive(Debug, Clone, PartialEq)]
struct GridFlag {
    start: usize,
    end: usize,
    kind: FlagKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum FlagKind {
    Gap,
    Overlap,
    NonFinite,
}

/// One channel being assembled.
#[derive(Debug, Default)]
pub(crate) struct ChannelGrid {
    /// Samples from index `taken` on (see [`ChannelGrid::take_front`]).
    pub values: Vec<f32>,
    /// Samples handed out from the front and no longer held.
    taken: usize,
    /// Sample rate, Hz; 0 while unknown.
    rate_hz: f64,
    /// The rate came from the data's own field or was snapped; no refinement.
    rate_fixed: bool,
    start_ns: i128,
    last_t_ns: Option<i128>,
    pending: Vec<(i128, f32)>,
    flags: Vec<GridFlag>,
    /// Samples discarded because blocks overlapped (reported).
    pub overlap_discarded: usize,
}

impl ChannelGrid {
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether any sample arrived.
    pub fn has_data(&self) -> bool {
        self.total_len() > 0 || !self.pending.is_empty()
    }

    /// Samples placed so far, those handed out included.
    pub fn total_len(&self) -> usize {
        self.taken + self.values.len()
    }

    /// The held samples before index `upto` (of the whole channel).
    pub fn front(&self, upto: usize) -> &[f32] {
        let k = upto.saturating_sub(self.taken).min(self.values.len());
        &self.values[..k]
    }

    /// Forget the held samples before index `upto` (of the whole channel).
    pub fn forget_front(&mut self, upto: usize) {
        let k = upto.saturating_sub(self.taken).min(self.values.len());
        self.values.drain(..k);
        self.taken += k;
    }

    /// Whether samples were placed before the first block's stated rate was known (one-sample
    /// layouts), or any block overlapped another: the grid then revises what it holds.
    pub fn revises(&self) -> bool {
        !self.rate_fixed || self.overlap_discarded > 0
    }

    /// Its flags from number `from` on that can no longer change (a run of non-finite values
    /// may still grow while the data is within its merge distance), in channel samples.
    pub fn settled_flags(&self, from: usize) -> usize {
        let merge = (self.rate_hz / 10.0).max(1.0) as usize;
        let end = self.total_len();
        let mut k = from;
        while k < self.flags.len() {
            let f = &self.flags[k];
            if f.kind == FlagKind::NonFinite && k + 1 == self.flags.len() && f.end + merge >= end {
                break;
            }
            k += 1;
        }
        k
    }

    /// Number of flags so far.
    pub fn flag_count(&self) -> usize {
        self.flags.len()
    }

    /// Give back spare capacity over 5%.
    pub fn shrink(&mut self) {
        if self.values.capacity() > self.values.len() + self.values.len() / 20 + 4096 {
            self.values.shrink_to_fit();
        }
    }

    /// Add a block of samples, the first at `t0_ns`, spaced `1 / rate_hz`.
    pub fn push_block(
        &mut self,
        t0_ns: i128,
        rate_hz: f64,
        values: &[f32],
    ) -> Result<(), GridError> {
        if values.is_empty() {
            return Ok(());
        }
        check_rate(t0_ns, rate_hz)?;
        if self.rate_hz == 0.0 && self.total_len() == 0 {
            self.rate_hz = rate_hz;
            self.rate_fixed = true;
            self.start_ns = t0_ns;
            self.last_t_ns = Some(t0_ns);
            self.append(values);
            return Ok(());
        }
        if (rate_hz - self.rate_hz).abs() > 1e-9 * self.rate_hz {
            return Err(GridError::RateMismatch {
                t_ns: t0_ns,
                found_hz: rate_hz,
                expected_hz: self.rate_hz,
            });
        }
        if let Some(prev) = self.last_t_ns
            && t0_ns <= prev
        {
            return Err(GridError::NonMonotonic {
                t_ns: t0_ns,
                prev_ns: prev,
            });
        }
        self.last_t_ns = Some(t0_ns);
        let d = self.slot(t0_ns) - self.total_len() as f64;
        self.place(t0_ns, d, values)
    }

    /// Add one sample at `t_ns` (one-sample layouts).
    pub fn push_point(&mut self, t_ns: i128, value: f32) -> Result<(), GridError> {
        if let Some(prev) = self.last_t_ns
            && t_ns <= prev
        {
            return Err(GridError::NonMonotonic {
                t_ns,
                prev_ns: prev,
            });
        }
        self.last_t_ns = Some(t_ns);
        if self.rate_hz == 0.0 {
            self.pending.push((t_ns, value));
            if self.pending.len() >= RATE_PROBE_SAMPLES {
                self.settle()?;
            }
            return Ok(());
        }
        self.place_point(t_ns, value)
    }

    fn place_point(&mut self, t_ns: i128, value: f32) -> Result<(), GridError> {
        let pos = self.slot(t_ns);
        let off = pos - pos.round();
        if off.abs() > 0.2 {
            return Err(GridError::OffGrid {
                t_ns,
                offset: off,
                rate_hz: self.rate_hz,
            });
        }
        let d = pos - self.total_len() as f64;
        self.place(t_ns, d, &[value])?;
        let idx = self.total_len() - 1;
        if !self.rate_fixed && idx >= 1024 && idx.is_multiple_of(1024) && t_ns > self.start_ns {
            self.rate_hz = idx as f64 * 1e9 / (t_ns - self.start_ns) as f64;
        }
        Ok(())
    }

    /// Fix the rate of a one-sample layout from the buffered samples, then place them.
    fn settle(&mut self) -> Result<(), GridError> {
        let pending = std::mem::take(&mut self.pending);
        let n = pending.len();
        if n < 2 {
            return Err(GridError::TooFewSamples { found: n });
        }
        let mut diffs: Vec<i128> = pending.windows(2).map(|w| w[1].0 - w[0].0).collect();
        diffs.sort_unstable();
        let dt_med = diffs[diffs.len() / 2] as f64;
        let (t_first, t_last) = (pending[0].0, pending[n - 1].0);
        let k_last = ((t_last - t_first) as f64 / dt_med).round();
        let mut rate = k_last * 1e9 / (t_last - t_first) as f64;
        let snapped = rate.round();
        self.rate_fixed = false;
        if snapped > 0.0 && (rate - snapped).abs() <= 1e-4 * rate {
            rate = snapped;
            self.rate_fixed = true;
        }
        check_rate(t_first, rate)?;
        self.rate_hz = rate;
        self.start_ns = t_first;
        for (t, v) in pending {
            self.place_point(t, v)?;
        }
        Ok(())
    }

    /// Position of `t_ns` on the grid, in samples from the start.
    fn slot(&self, t_ns: i128) -> f64 {
        (t_ns - self.start_ns) as f64 * self.rate_hz / 1e9
    }

    fn place(&mut self, t_ns: i128, d: f64, mut values: &[f32]) -> Result<(), GridError> {
        let len = self.total_len();
        if d >= 0.5 {
            let k = d.round() as usize;
            let gap_s = k as f64 / self.rate_hz;
            if gap_s > MAX_GAP_S {
                return Err(GridError::GapTooLong { t_ns, gap_s });
            }
            self.grow(k);
            self.values.resize(self.values.len() + k, f32::NAN);
            self.flags.push(GridFlag {
                start: len,
                end: len + k,
                kind: FlagKind::Gap,
            });
        } else if d <= -0.5 {
            let k = ((-d).round() as usize).min(self.values.len());
            let skip = k.min(values.len());
            self.flags.push(GridFlag {
                start: len - k,
                end: len,
                kind: FlagKind::Overlap,
            });
            self.overlap_discarded += skip;
            values = &values[skip..];
        }
        self.append(values);
        Ok(())
    }

    /// Room for `extra` more samples, growing by a quarter at a time (not doubling), so the
    /// spare capacity stays under 25% of the channel.
    fn grow(&mut self, extra: usize) {
        let v = &mut self.values;
        if v.len() + extra > v.capacity() {
            v.reserve_exact(extra.max(v.capacity() / 4).max(1 << 14));
        }
    }

    fn append(&mut self, values: &[f32]) {
        let from = self.values.len();
        self.grow(values.len());
        self.values.extend_from_slice(values);
        if values.iter().all(|v| v.is_finite()) {
            return;
        }
        let merge = (self.rate_hz / 10.0).max(1.0) as usize;
        for j in from..self.values.len() {
            if self.values[j].is_finite() {
                continue;
            }
            self.values[j] = f32::NAN;
            let i = self.taken + j;
            match self.flags.last_mut() {
                Some(f) if f.kind == FlagKind::NonFinite && i <= f.end + merge => f.end = i + 1,
                _ => self.flags.push(GridFlag {
                    start: i,
                    end: i + 1,
                    kind: FlagKind::NonFinite,
                }),
            }
        }
    }

    /// Settle a one-sample layout that ended before the probe filled.
    pub fn finish(&mut self) -> Result<(), GridError> {
        if self.rate_hz == 0.0 && !self.pending.is_empty() {
            self.settle()?;
        }
        Ok(())
    }

    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    pub fn start_ns(&self) -> i128 {
        self.start_ns
    }
}

/// The four channels put on one grid.
/// The flag of a channel that starts `lead` samples after the first channel.
pub(crate) fn lead_flag(c: Channel, lead: usize, rate: f64) -> Flag {
    Flag {
        t_start_s: 0.0,
        t_end_s: lead as f64 / rate,
        channel: Some(c),
        reason: format!(
            "channel `{c}` starts {:.3} s after the first channel",
            lead as f64 / rate
        ),
    }
}

/// Hand the samples `pushed..avail` of the common grid to `sink` (a streaming read): channel
/// `c`'s sample `i` of the grid is its own sample `i - leads[c]`, which `front(c, upto)` gives
/// among those it holds before its index `upto`, and NaN before its first. The caller then
/// forgets what was handed over (`avail - leads[c]` of each channel).
pub(crate) fn hand_over<'a>(
    sink: &mut dyn RecordingSink,
    pushed: usize,
    avail: usize,
    leads: [usize; 4],
    front: impl Fn(Channel, usize) -> &'a [f32],
    scratch: &mut PerChannel<Vec<f32>>,
) {
    if CHANNELS.iter().all(|&c| pushed >= leads[c.index()]) {
        // The usual case: the channels' own samples.
        sink.samples(&PerChannel::from_fn(|c| front(c, avail - leads[c.index()])));
        return;
    }
    // A channel that starts late gets NaN before its first sample.
    for c in CHANNELS {
        let lead = leads[c.index()];
        let v = scratch.get_mut(c);
        v.clear();
        let nan_end = lead.min(avail);
        if pushed < nan_end {
            v.resize(nan_end - pushed, f32::NAN);
        }
        if avail > lead {
            v.extend_from_slice(front(c, avail - lead));
        }
    }
    sink.samples(&PerChannel::from_fn(|c| scratch.get(c).as_slice()));
}

/// The warning for a channel longer than the common length by `extra` samples.
pub(crate) fn trim_warning(c: Channel, extra: usize, common: usize, rate: f64) -> String {
    format!(
        "channels of different length at the end: `{c}` trimmed by {extra} sample(s) ({:.3} s) to the common length of {common} samples ({:.3} s)",
        extra as f64 / rate,
        common as f64 / rate
    )
}

impl ChannelGrid {
    /// How many samples after the recording's first sample (at `t0_ns`) this channel starts, at
    /// the recording's rate (Hz; every channel's rate was checked to match it).
    pub fn lead(&self, t0_ns: i128, rate: f64) -> usize {
        ((self.start_ns - t0_ns) as f64 * rate / 1e9).round() as usize
    }

    /// The channel's warnings (gaps, overlaps) when it starts `lead` samples late.
    pub fn warnings(&self, c: Channel, lead: usize, rate: f64) -> Vec<String> {
        let mut out = Vec::new();
        let gaps: Vec<&GridFlag> = self
            .flags
            .iter()
            .filter(|f| f.kind == FlagKind::Gap)
            .collect();
        if !gaps.is_empty() {
            let missing: usize = gaps.iter().map(|f| f.end - f.start).sum();
            out.push(format!(
                "channel `{c}`: {} block gap(s), {:.3} s in all, filled with NaN and flagged (no sequence will use them)",
                gaps.len(),
                missing as f64 / rate
            ));
        }
        if self.overlap_discarded > 0 {
            let first = self
                .flags
                .iter()
                .find(|f| matches!(f.kind, FlagKind::Overlap))
                .map(|f| format!(", the first at t = {:.3} s", (f.start + lead) as f64 / rate))
                .unwrap_or_default();
            out.push(format!(
                "channel `{c}`: {} sample(s) delivered twice by overlapping blocks{first}; the later copies were discarded and the stretches flagged",
                self.overlap_discarded
            ));
        }
        out
    }

    /// Flag number `k` of channel `c` as the recording's flag (times from its first sample).
    pub fn flag(&self, k: usize, c: Channel, lead: usize, rate: f64) -> Flag {
        let f = &self.flags[k];
        let (s, e) = ((f.start + lead) as f64 / rate, (f.end + lead) as f64 / rate);
        let n = f.end - f.start;
        let reason = match f.kind {
            FlagKind::Gap => {
                format!("block gap of {:.3} s ({n} samples missing) in `{c}`", e - s)
            }
            FlagKind::Overlap => format!(
                "block overlap of {:.3} s ({n} samples delivered twice) in `{c}`",
                e - s
            ),
            FlagKind::NonFinite => format!("non-finite values (NaN/Inf) in `{c}`"),
        };
        Flag {
            t_start_s: s,
            t_end_s: e,
            channel: Some(c),
            reason,
        }
    }
}

#[derive(Debug)]
pub(crate) struct Assembled {
    pub accel: PerChannel<Vec<f32>>,
    pub rate_hz: f64,
    /// File-clock time of sample 0, ns.
    pub t0_ns: i128,
    pub flags: Vec<Flag>,
    pub warnings: Vec<String>,
}

/// Why the channels could not share one grid.
#[derive(Debug)]
pub(crate) enum AssembleError {
    Grid(Channel, GridError),
    RateMismatch {
        channel: Channel,
        found_hz: f64,
        expected_hz: f64,
        t_ns: i128,
    },
}

/// Align the four channels on the earliest start, NaN-filling (and flagging) a channel that
/// started later, and trim all to the shortest, with a warning.
pub(crate) fn assemble(grids: PerChannel<ChannelGrid>) -> Result<Assembled, AssembleError> {
    let mut grids = grids;
    for c in CHANNELS {
        grids
            .get_mut(c)
            .finish()
            .map_err(|e| AssembleError::Grid(c, e))?;
    }
    let rate = grids.axle1.rate_hz();
    for c in CHANNELS {
        let g = grids.get(c);
        if (g.rate_hz() - rate).abs() > 1e-6 * rate {
            return Err(AssembleError::RateMismatch {
                channel: c,
                found_hz: g.rate_hz(),
                expected_hz: rate,
                t_ns: g.start_ns(),
            });
        }
    }
    let t0 = CHANNELS
        .iter()
        .map(|&c| grids.get(c).start_ns())
        .min()
        .unwrap_or(0);
    let mut flags = Vec::new();
    let mut warnings = Vec::new();
    let mut accel: PerChannel<Vec<f32>> = PerChannel::default();
    for c in CHANNELS {
        let g = grids.get_mut(c);
        let lead = g.lead(t0, rate);
        let mut values = std::mem::take(&mut g.values);
        if lead > 0 {
            values.splice(0..0, std::iter::repeat_n(f32::NAN, lead));
            flags.push(lead_flag(c, lead, rate));
        }
        warnings.extend(g.warnings(c, lead, rate));
        flags.extend((0..g.flags.len()).map(|k| g.flag(k, c, lead, rate)));
        *accel.get_mut(c) = values;
    }
    let common = CHANNELS
        .iter()
        .map(|&c| accel.get(c).len())
        .min()
        .unwrap_or(0);
    for c in CHANNELS {
        let v = accel.get_mut(c);
        if v.len() > common {
            warnings.push(trim_warning(c, v.len() - common, common, rate));
            v.truncate(common);
        }
    }
    flags.retain(|f| f.t_start_s < common as f64 / rate);
    for f in &mut flags {
        f.t_end_s = f.t_end_s.min(common as f64 / rate);
    }
    flags.sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
    Ok(Assembled {
        accel,
        rate_hz: rate,
        t0_ns: t0,
        flags,
        warnings,
    })
}

/// The warning for a file read up to damage at byte `off`.
pub fn damage_warning(source: &str, off: u64, message: &str, last_good_t_s: f64) -> String {
    format!(
        "{source}: damaged or cut short at byte {off} ({message}); read up to t = {last_good_t_s:.3} s, anything after is lost"
    )
}

/// True when `warning` is [`damage_warning`]'s for damage at byte `off`.
pub fn says_damage(warning: &str, off: u64) -> bool {
    warning.contains(&format!("damaged or cut short at byte {off} ("))
}

/// A grid error as the user reads it: file, channel, time in s from `base_ns` (the file
/// clock's time of the recording's first sample, or of the first sample read).
pub(crate) fn grid_error(source: &str, c: Channel, e: GridError, base_ns: i128) -> IngestError {
    let s = |t: i128| (t - base_ns) as f64 / 1e9;
    let file = source.to_string();
    let channel = c.name().to_string();
    match e {
        GridError::RateMismatch {
            t_ns,
            found_hz,
            expected_hz,
        } => IngestError::RateMismatch {
            file,
            channel,
            t_s: s(t_ns),
            found_hz,
            expected_hz,
            basis: "the rate of its first block".into(),
        },
        GridError::NonMonotonic { t_ns, prev_ns } => IngestError::NonMonotonic {
            file,
            channel,
            t_s: s(t_ns),
            prev_t_s: s(prev_ns),
        },
        GridError::GapTooLong { t_ns, gap_s } => IngestError::GapTooLong {
            file,
            channel,
            t_s: s(t_ns),
            gap_s,
            limit_s: MAX_GAP_S,
        },
        GridError::OffGrid {
            t_ns,
            offset,
            rate_hz,
        } => IngestError::OffGrid {
            file,
            channel,
            t_s: s(t_ns),
            offset,
            rate_hz,
        },
        GridError::TooFewSamples { found } => IngestError::TooFewSamples {
            file,
            channel,
            found,
        },
        GridError::BadRate { t_ns, found_hz } => IngestError::BadRate {
            file,
            channel,
            t_s: s(t_ns),
            found_hz,
            max_hz: MAX_RATE_HZ,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NS: i128 = 1_000_000_000;

    #[test]
    fn a_damage_warning_is_recognised_by_its_offset() {
        let w = damage_warning("cut.tdms", 1234, "segment 3 at byte 99 cut short", 2.5);
        assert!(says_damage(&w, 1234));
        assert!(!says_damage(&w, 123) && !says_damage(&w, 99));
    }

    #[test]
    fn contiguous_blocks_and_gap() {
        let mut g = ChannelGrid::new();
        g.push_block(0, 100.0, &[1.0; 10]).unwrap();
        g.push_block(NS / 10, 100.0, &[2.0; 10]).unwrap();
        // 2 s gap
        g.push_block(NS / 5 + 2 * NS, 100.0, &[3.0; 10]).unwrap();
        assert_eq!(g.values.len(), 230);
        assert!(g.values[20..220].iter().all(|v| v.is_nan()));
        assert_eq!(g.values[220], 3.0);
        assert_eq!(g.flags.len(), 1);
    }

    #[test]
    fn overlap_discards_later_copy() {
        let mut g = ChannelGrid::new();
        g.push_block(0, 100.0, &[1.0; 10]).unwrap();
        g.push_block(NS / 20, 100.0, &[2.0; 10]).unwrap();
        assert_eq!(g.values.len(), 15);
        assert_eq!(g.overlap_discarded, 5);
        assert_eq!(g.flags[0].kind, FlagKind::Overlap);
    }

    #[test]
    fn points_snap_rate() {
        let mut g = ChannelGrid::new();
        for i in 0..300i128 {
            g.push_point(i * NS / 2048, i as f32).unwrap();
        }
        g.finish().unwrap();
        assert_eq!(g.rate_hz(), 2048.0);
        assert_eq!(g.values.len(), 300);
        assert_eq!(g.values[299], 299.0);
    }

    #[test]
    fn backwards_point_is_error() {
        let mut g = ChannelGrid::new();
        g.push_point(10, 1.0).unwrap();
        assert!(matches!(
            g.push_point(10, 1.0),
            Err(GridError::NonMonotonic { .. })
        ));
    }
}
