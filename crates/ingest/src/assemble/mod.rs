//! From a file of named signals ([`SignalFile`]) and the config's channel map to a
//! [`Recording`] (whole read, [`read`]) or into a [`RecordingSink`] (streaming, [`stream`]).
//! Every format that implements [`SignalFile`] goes through here; the format modules know
//! their bytes, this module knows bogieval's channels.
//!
//! Steps, the same for every format:
//! 1. the map is resolved against the file's signals ([`map`]: names, units, signs);
//! 2. each signal's pieces are scaled to m/s^2 (km/h) and placed on a uniform grid of their
//!    own rate (`ingest::grid::ChannelGrid`: blocks and time-stamped samples, gaps
//!    NaN-filled and flagged, overlaps, non-finite values);
//! 3. the common grid: when the four accelerations share a rate it is theirs (nothing is
//!    resampled); when they do not, it is the **lowest** of their rates, and the faster
//!    channels are resampled to it with a band-limited anti-alias filter ([`resample`]; the
//!    recording's warnings say which channels, from which rate, and what the filter keeps).
//!    Resampling only ever lowers a rate, so no channel pretends to hold content it never
//!    recorded, and the 3-120 m band (at most 32 Hz at 350 km/h) lies deep in the filter's
//!    flat passband at any rate a logger uses. The grid's origin is the earliest start of the
//!    channels at the common rate; those channels are placed to the nearest sample, the
//!    resampled ones are evaluated exactly on it. A resampled channel starts and ends half
//!    the filter's span (7 ms at 2048 Hz) inside its own data, and its gaps widen by as
//!    much (NaN, flagged); clipping on it is found at its own rate, before the filter rounds
//!    a clipped plateau off;
//! 4. speed samples (any rate, or time-stamped) are put on the recording's time base; NaN
//!    speeds (no fix) are left out and counted.
//!
//! A streaming read hands samples on as soon as all four channels have them, so memory is
//! flat in the file's length when the file delivers its signals together in time (it is not
//! when a format stores one channel after another). It gives up ([`NotStreamed`]) where only
//! a whole read can give the right answer: a time-stamped channel whose rate is not a whole
//! number of Hz (its estimate is refined as it is read), overlapping blocks, speed samples out
//! of time order, a read error, damage in a strict read. The whole read is the same machine
//! delivering into a [`Collector`], holding back only in those cases, so where both work
//! they give the same recording, sample for sample.

mod collect;
pub mod map;
mod mean;
pub mod resample;

pub use collect::Collector;

use crate::IngestError;
use crate::grid::{ChannelGrid, damage_warning, grid_error, hand_over, lead_flag, trim_warning};
use crate::mcap::NotStreamed;
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile};
use bogieval_core::channel::{CHANNELS, Channel, ChannelSet, PerChannel};
use bogieval_core::config::{Config, Quantity};
use bogieval_core::recording::{Damage, Flag, Recording, RecordingSink, SpeedSample, StreamEnd};
use map::{Plan, describe, trim_rate};
use resample::{Kernel, Resampler};
use std::sync::Arc;

/// Samples placed (over all channels) between two hand-overs in a streaming read.
const EMIT_SAMPLES: usize = 1 << 16;

/// Channels whose rates are further apart than this do not go onto one grid: a channel at a
/// thousandth of another's rate is not a vibration signal (a temperature, a status mapped by
/// mistake), and its filter would be long out of all proportion.
pub const MAX_RATE_RATIO: f64 = 1024.0;

/// Samples per channel handed over between two calls of a streaming read's `release`.
pub const RELEASE_SAMPLES: usize = 1 << 20;

/// Read the whole of `file` (named `source`) into a [`Recording`] under `cfg`'s channel map.
/// `strict` refuses a damaged or cut-short file.
pub fn read(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    strict: bool,
) -> Result<Recording, IngestError> {
    read_with_origin(file, source, cfg, strict).map(|(rec, _)| rec)
}

/// [`read`], and the origin of the recording's grid (its sample 0) on the file's clock, ns:
/// for a file with only relative time the recording's `t0_abs_ns` is 0, but the grid still
/// starts at the channels' earliest sample, which is where another signal of the same file
/// must be placed against it ([`crate::extra`]).
pub fn read_with_origin(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    strict: bool,
) -> Result<(Recording, i128), IngestError> {
    // A channel that is the mean of several signals: one more signal of the file.
    if let Some((f, cfg)) = mean::wrap(file, cfg, source)? {
        return read_plain(&f, source, &cfg, strict);
    }
    read_plain(file, source, cfg, strict)
}

fn read_plain(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    strict: bool,
) -> Result<(Recording, i128), IngestError> {
    let plan = map::resolve(file.signals(), &cfg.channels, source)?;
    let mut out = Collector::with_expected(expected_len(file, &plan));
    let (end, t0) = match run(file, &plan, source, cfg, strict, None, &mut out) {
        Ok(r) => r,
        Err(Stop::Error(e)) => return Err(e),
        Err(Stop::NotStreamed(why)) => unreachable!("a whole read does not give up ({why})"),
    };
    let t0_abs = if file.start_ns().is_some() {
        t0.clamp(0, u64::MAX as i128) as u64
    } else {
        0
    };
    Ok((out.into_recording(source, t0_abs, end), t0))
}

/// Stream `file` into `sink` without holding it (see the module docs). `Err` means: read it
/// with [`read`] instead, which also gives any error; the sink's state is to be thrown away.
/// `release` is called now and then (about every [`RELEASE_SAMPLES`] samples handed over):
/// a memory-mapped file can give its pages back there, since the format readers do not say
/// which bytes they are done with.
pub fn stream(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    strict: bool,
    sink: &mut dyn RecordingSink,
    release: &dyn Fn(),
) -> Result<StreamEnd, NotStreamed> {
    match mean::wrap(file, cfg, source) {
        Ok(Some((f, cfg))) => stream_plain(&f, source, &cfg, strict, sink, release),
        Ok(None) => stream_plain(file, source, cfg, strict, sink, release),
        Err(_) => Err(NotStreamed("the channel map does not resolve")),
    }
}

fn stream_plain(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    strict: bool,
    sink: &mut dyn RecordingSink,
    release: &dyn Fn(),
) -> Result<StreamEnd, NotStreamed> {
    let plan = map::resolve(file.signals(), &cfg.channels, source)
        .map_err(|_| NotStreamed("the channel map does not resolve"))?;
    match run(file, &plan, source, cfg, strict, Some(release), sink) {
        Ok((end, _)) => Ok(end),
        Err(Stop::NotStreamed(why)) => Err(NotStreamed(why)),
        Err(Stop::Error(_)) => Err(NotStreamed("a read error")),
    }
}

/// About how many samples per channel the recording will hold, from the file's metadata.
fn expected_len(file: &dyn SignalFile, plan: &Plan) -> usize {
    let s = file.signals();
    let per: Vec<Option<(u64, f64)>> = CHANNELS
        .iter()
        .map(|&c| {
            let i = &s[plan.accel.get(c).signal];
            Some((i.samples?, i.rate_hz?))
        })
        .collect();
    let Some(per) = per.into_iter().collect::<Option<Vec<_>>>() else {
        return 0;
    };
    let low = per.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    per.iter()
        .map(|&(n, r)| (n as f64 * low / r) as usize)
        .min()
        .unwrap_or(0)
        .min(1 << 31)
}

enum Stop {
    /// The streaming read gave up (the reason).
    NotStreamed(&'static str),
    Error(IngestError),
}

/// What a channel of the common grid is made of.
enum Lane {
    /// Already at the common rate: its grid's own samples.
    Direct,
    /// At another rate, resampled: the input's rate (Hz), the input's first sample in s after
    /// the recording's, half the filter's span in s.
    Resampled {
        r: Resampler,
        rate_in: f64,
        offset_s: f64,
        half_s: f64,
    },
}

/// The common grid, once every channel has data.
struct Started {
    rate: f64,
    /// File-clock time of sample 0, ns.
    t0: i128,
    /// Samples of the common grid before each channel's first.
    leads: [usize; 4],
    lanes: [Lane; 4],
    /// Samples per channel handed over.
    pushed: usize,
    flags_sent: [usize; 4],
}

struct Engine<'a> {
    source: &'a str,
    cfg: &'a Config,
    /// The signals read (indices into `signals()`), and the quantities each feeds.
    wanted: Vec<usize>,
    roles: Vec<Vec<(Quantity, f64)>>,
    streaming: bool,
    /// Streaming reads: called about every [`RELEASE_SAMPLES`] samples handed over.
    release: Option<&'a dyn Fn()>,
    released_at: usize,
    sink: &'a mut dyn RecordingSink,
    /// The channels the file carries; the others ride on a recorded one's signal (see
    /// [`Plan::accel`]) and their flags and warnings are not handed over.
    recorded: ChannelSet,
    grids: PerChannel<ChannelGrid>,
    /// Time of the first acceleration sample read, ns (for messages before the grid exists).
    first_ns: Option<i128>,
    started: Option<Started>,
    /// Speed samples not handed over yet: (file-clock ns, km/h).
    raw_speed: Vec<(i128, f64)>,
    last_speed_t: f64,
    speed_unsorted: bool,
    speed_dropped: usize,
    /// Speed samples handed over.
    speed_count: usize,
    since_emit: usize,
    scaled: Vec<f32>,
    scratch: PerChannel<Vec<f32>>,
    stop: Option<&'static str>,
}

/// Run the read; returns how it ended and the file-clock time of sample 0.
fn run(
    file: &dyn SignalFile,
    plan: &Plan,
    source: &str,
    cfg: &Config,
    strict: bool,
    release: Option<&dyn Fn()>,
    sink: &mut dyn RecordingSink,
) -> Result<(StreamEnd, i128), Stop> {
    let (wanted, roles) = plan.wanted();
    let streaming = release.is_some();
    let mut e = Engine {
        source,
        cfg,
        wanted,
        roles,
        streaming,
        release,
        released_at: 0,
        sink,
        recorded: plan.recorded,
        grids: PerChannel::from_fn(|_| ChannelGrid::new()),
        first_ns: None,
        started: None,
        raw_speed: Vec::new(),
        last_speed_t: f64::NEG_INFINITY,
        speed_unsorted: false,
        speed_dropped: 0,
        speed_count: 0,
        since_emit: 0,
        scaled: Vec::new(),
        scratch: PerChannel::default(),
        stop: None,
    };
    let wanted = e.wanted.clone();
    let result = file.read(&wanted, &mut e);
    if let Some(why) = e.stop {
        return Err(Stop::NotStreamed(why));
    }
    let end = result.map_err(Stop::Error)?;
    if streaming && strict && end.damage.is_some() {
        return Err(Stop::NotStreamed("damage in a strict read"));
    }
    e.finish(file, plan, end, strict)
}

impl PieceSink for Engine<'_> {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        if let Piece::Stamped { t_ns, values } = piece
            && t_ns.len() != values.len()
        {
            return Err(IngestError::format(
                self.source,
                format!(
                    "a piece of signal {} with {} values and {} times (a reader's fault)",
                    self.wanted[signal],
                    values.len(),
                    t_ns.len()
                ),
            ));
        }
        let roles = std::mem::take(&mut self.roles[signal]);
        let mut r = Ok(());
        for &(q, f) in &roles {
            r = match q {
                Quantity::Accel(c) => self.place(c, f, &piece),
                Quantity::Speed => self.speed_piece(f, &piece),
            };
            if r.is_err() {
                break;
            }
        }
        self.roles[signal] = roles;
        r?;
        if self.since_emit >= EMIT_SAMPLES {
            self.emit(false)?;
        }
        Ok(())
    }
}

impl Engine<'_> {
    fn bail(&mut self, why: &'static str) -> IngestError {
        self.stop = Some(why);
        IngestError::format(self.source, format!("streaming stopped: {why}"))
    }

    fn place(&mut self, c: Channel, factor: f64, piece: &Piece<'_>) -> Result<(), IngestError> {
        let source = self.source;
        let base = *self.first_ns.get_or_insert(match piece {
            Piece::Block { t_ns, .. } => *t_ns,
            Piece::Stamped { t_ns, .. } => t_ns.first().copied().unwrap_or(0),
        });
        let g = self.grids.get_mut(c);
        match *piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                self.scaled.clear();
                self.scaled
                    .extend(values.iter().map(|&v| (v * factor) as f32));
                g.push_block(t_ns, rate_hz, &self.scaled)
                    .map_err(|e| grid_error(source, c, e, base))?;
                self.since_emit += values.len();
            }
            Piece::Stamped { t_ns, values } => {
                for (&t, &v) in t_ns.iter().zip(values) {
                    g.push_point(t, (v * factor) as f32)
                        .map_err(|e| grid_error(source, c, e, base))?;
                }
                self.since_emit += values.len();
            }
        }
        Ok(())
    }

    fn speed_piece(&mut self, factor: f64, piece: &Piece<'_>) -> Result<(), IngestError> {
        let mut add = |t: i128, v: f64| {
            let kmh = v * factor;
            if kmh.is_finite() {
                self.raw_speed.push((t, kmh));
            } else {
                self.speed_dropped += 1;
            }
        };
        match *piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                for (i, &v) in values.iter().enumerate() {
                    add(t_ns + (i as f64 * 1e9 / rate_hz).round() as i128, v);
                }
            }
            Piece::Stamped { t_ns, values } => {
                for (&t, &v) in t_ns.iter().zip(values) {
                    add(t, v);
                }
            }
        }
        Ok(())
    }

    /// Set up the common grid once every channel's rate is known; false before that. A whole
    /// read waits for the end (`fin`) when a channel's rate is still being refined or blocks
    /// overlap: only then are its rate and samples final.
    fn start(&mut self, fin: bool) -> Result<bool, IngestError> {
        if self.started.is_some() {
            return Ok(true);
        }
        if !CHANNELS
            .iter()
            .all(|&c| self.grids.get(c).rate_hz() > 0.0 && self.grids.get(c).total_len() > 0)
        {
            return Ok(false);
        }
        if CHANNELS.iter().any(|&c| self.grids.get(c).revises()) {
            if self.streaming {
                return Err(self.bail(
                    "a time-stamped channel whose rate is not a whole number of Hz, or overlapping blocks",
                ));
            }
            if !fin {
                return Ok(false);
            }
        }
        let rates = CHANNELS.map(|c| self.grids.get(c).rate_hz());
        let rate = rates.iter().copied().fold(f64::INFINITY, f64::min);
        if let Some(c) = CHANNELS
            .into_iter()
            .find(|c| rates[c.index()] > MAX_RATE_RATIO * rate)
        {
            if self.streaming {
                return Err(self.bail("rates too far apart"));
            }
            let slow = CHANNELS
                .into_iter()
                .find(|c| rates[c.index()] == rate)
                .expect("the lowest rate is some channel's");
            let base = self.first_ns.unwrap_or(0);
            return Err(IngestError::RateMismatch {
                file: self.source.to_string(),
                channel: c.name().to_string(),
                t_s: (self.grids.get(c).start_ns() - base) as f64 / 1e9,
                found_hz: rates[c.index()],
                expected_hz: rate,
                basis: format!(
                    "the rate of `{slow}`, the lowest, which the channels are resampled to; rates more than {MAX_RATE_RATIO} times apart cannot share one grid: is the map right?"
                ),
            });
        }
        let same = |r: f64| (r - rate).abs() <= 1e-6 * rate;
        let starts = CHANNELS.map(|c| self.grids.get(c).start_ns());
        let t_ref = CHANNELS
            .iter()
            .filter(|c| same(rates[c.index()]))
            .map(|c| starts[c.index()])
            .min()
            .expect("the lowest rate is some channel's");
        // Index on the common grid (from t_ref) of each channel's first sample, and the
        // resamplers' input positions of their first outputs.
        let mut kernels: Vec<(f64, Arc<Kernel>)> = Vec::new();
        let mut first = [0i64; 4];
        let mut p0 = [0.0f64; 4];
        for c in CHANNELS {
            let i = c.index();
            if same(rates[i]) {
                first[i] = ((starts[i] - t_ref) as f64 * rate / 1e9).round() as i64;
                continue;
            }
            let k = match kernels.iter().find(|(r, _)| *r == rates[i]) {
                Some((_, k)) => k.clone(),
                None => {
                    let k = Arc::new(Kernel::design(rates[i], rate));
                    kernels.push((rates[i], k.clone()));
                    k
                }
            };
            // Output j sits at input position off + j ratio; the first needs its first tap.
            let off = (t_ref - starts[i]) as f64 * rates[i] / 1e9;
            let j = ((k.lookback() as f64 - off) / k.ratio()).ceil();
            first[i] = j as i64;
            p0[i] = (off + j * k.ratio()).max(k.lookback() as f64);
        }
        let k_min = *first.iter().min().expect("four channels");
        let t0 = t_ref + (k_min as f64 * 1e9 / rate).round() as i128;
        let leads = first.map(|k| (k - k_min) as usize);
        let clip = self.cfg.segmentation.clip_level_mps2;
        let lanes = CHANNELS.map(|c| {
            let i = c.index();
            if same(rates[i]) {
                return Lane::Direct;
            }
            let k = kernels
                .iter()
                .find(|(r, _)| *r == rates[i])
                .expect("designed above")
                .1
                .clone();
            let half_s = k.half_span_in() / rates[i];
            Lane::Resampled {
                r: Resampler::new(k, p0[i], clip),
                rate_in: rates[i],
                offset_s: (starts[i] - t0) as f64 / 1e9,
                half_s,
            }
        });
        if !self.recorded.is_all() {
            self.sink.recorded(self.recorded);
        }
        self.sink.begin(rate);
        for c in self.recorded.iter() {
            let lead = leads[c.index()];
            if lead > 0 {
                self.sink.flag(&lead_flag(c, lead, rate));
            }
        }
        self.started = Some(Started {
            rate,
            t0,
            leads,
            lanes,
            pushed: 0,
            flags_sent: [0; 4],
        });
        Ok(true)
    }

    /// Hand over what can be handed over (everything when `fin`).
    fn emit(&mut self, fin: bool) -> Result<(), IngestError> {
        self.since_emit = 0;
        if !self.start(fin)? {
            return Ok(());
        }
        if self.streaming && CHANNELS.iter().any(|&c| self.grids.get(c).revises()) {
            return Err(self.bail("overlapping blocks"));
        }
        self.flags(fin);
        self.resample();
        let moved = self.samples();
        self.speed()?;
        if self.streaming && moved {
            self.sink.work();
            let pushed = self.started.as_ref().map_or(0, |s| s.pushed);
            if let Some(release) = self.release
                && pushed >= self.released_at + RELEASE_SAMPLES
            {
                release();
                self.released_at = pushed;
            }
        }
        Ok(())
    }

    /// Hand over the grids' flags that can no longer change (all when `fin`).
    fn flags(&mut self, fin: bool) {
        let st = self.started.as_mut().expect("started");
        for c in CHANNELS {
            let i = c.index();
            let g = self.grids.get(c);
            let upto = if fin {
                g.flag_count()
            } else {
                g.settled_flags(st.flags_sent[i])
            };
            let keep = self.recorded.contains(c);
            for k in st.flags_sent[i]..upto {
                if !keep {
                    continue;
                }
                let f = match &st.lanes[i] {
                    Lane::Direct => g.flag(k, c, st.leads[i], st.rate),
                    Lane::Resampled {
                        rate_in,
                        offset_s,
                        half_s,
                        ..
                    } => {
                        let mut f = g.flag(k, c, 0, *rate_in);
                        f.t_start_s = (f.t_start_s + offset_s - half_s).max(0.0);
                        f.t_end_s += offset_s + half_s;
                        f
                    }
                };
                self.sink.flag(&f);
            }
            st.flags_sent[i] = upto;
        }
    }

    /// Move the resampled channels' new samples through their filters (in parallel when
    /// there are several), and hand over the clipping found on the way.
    fn resample(&mut self) {
        let st = self.started.as_mut().expect("started");
        let PerChannel {
            axle1,
            axle2,
            frame1,
            frame2,
        } = &mut self.grids;
        let mut work: Vec<(Channel, &mut Lane, &mut ChannelGrid)> = Vec::new();
        for ((c, lane), g) in CHANNELS
            .into_iter()
            .zip(st.lanes.iter_mut())
            .zip([axle1, axle2, frame1, frame2])
        {
            if matches!(lane, Lane::Resampled { .. }) {
                work.push((c, lane, g));
            }
        }
        use rayon::prelude::*;
        let clip = self.cfg.segmentation.clip_level_mps2;
        let flags: Vec<Vec<Flag>> = work
            .par_iter_mut()
            .map(|(c, lane, g)| {
                let Lane::Resampled {
                    r,
                    rate_in,
                    offset_s,
                    half_s,
                } = lane
                else {
                    unreachable!("only resampled lanes");
                };
                let all = g.total_len();
                r.push(g.front(all));
                g.forget_front(all);
                r.take_clip_runs()
                    .into_iter()
                    .map(|(a, b)| Flag {
                        t_start_s: (*offset_s + a as f64 / *rate_in - *half_s).max(0.0),
                        t_end_s: *offset_s + b as f64 / *rate_in + *half_s,
                        channel: Some(*c),
                        reason: format!(
                            "clipping in `{c}` at its own rate of {} Hz (|a| >= {clip} m/s^2, before resampling)",
                            trim_rate(*rate_in)
                        ),
                    })
                    .collect()
            })
            .collect();
        for f in flags.iter().flatten() {
            if f.channel.is_none_or(|c| self.recorded.contains(c)) {
                self.sink.flag(f);
            }
        }
    }

    /// Hand over the samples all four channels have; true when any moved.
    fn samples(&mut self) -> bool {
        let st = self.started.as_mut().expect("started");
        let grids = &mut self.grids;
        let len = |c: Channel| match &st.lanes[c.index()] {
            Lane::Direct => grids.get(c).total_len(),
            Lane::Resampled { r, .. } => r.total_len(),
        };
        let avail = CHANNELS
            .iter()
            .map(|&c| st.leads[c.index()] + len(c))
            .min()
            .unwrap_or(0);
        if avail <= st.pushed {
            return false;
        }
        let leads = st.leads;
        let (lanes, g) = (&st.lanes, &*grids);
        hand_over(
            self.sink,
            st.pushed,
            avail,
            leads,
            |c, upto| match &lanes[c.index()] {
                Lane::Direct => g.get(c).front(upto),
                Lane::Resampled { r, .. } => r.front(upto),
            },
            &mut self.scratch,
        );
        for c in CHANNELS {
            let upto = avail.saturating_sub(leads[c.index()]);
            match &mut st.lanes[c.index()] {
                Lane::Direct => grids.get_mut(c).forget_front(upto),
                Lane::Resampled { r, .. } => r.forget_front(upto),
            }
        }
        st.pushed = avail;
        true
    }

    /// Hand over the speed samples read so far.
    fn speed(&mut self) -> Result<(), IngestError> {
        let t0 = self.started.as_ref().expect("started").t0;
        if self.raw_speed.is_empty() {
            return Ok(());
        }
        let mut out = Vec::with_capacity(self.raw_speed.len());
        for &(t, v) in &self.raw_speed {
            let t_s = (t - t0) as f64 / 1e9;
            if t_s < self.last_speed_t {
                if self.streaming {
                    return Err(self.bail("speed samples out of time order"));
                }
                self.speed_unsorted = true;
            }
            self.last_speed_t = self.last_speed_t.max(t_s);
            out.push(SpeedSample { t_s, speed_kmh: v });
        }
        self.raw_speed.clear();
        self.speed_count += out.len();
        self.sink.speed(&out);
        Ok(())
    }

    /// After the read: settle the grids, hand over the rest, say what the user should know.
    fn finish(
        mut self,
        file: &dyn SignalFile,
        plan: &Plan,
        end: ReadEnd,
        strict: bool,
    ) -> Result<(StreamEnd, i128), Stop> {
        let source = self.source;
        let signals = file.signals();
        let base = self.first_ns.unwrap_or(0);
        let damage_note = end
            .damage
            .as_ref()
            .map(|d| {
                format!(
                    " (the file is damaged at byte {}: {})",
                    d.byte_offset, d.message
                )
            })
            .unwrap_or_default();
        for c in CHANNELS {
            let g = self.grids.get_mut(c);
            g.finish()
                .map_err(|e| Stop::Error(grid_error(source, c, e, base)))?;
            if !g.has_data() {
                if self.streaming {
                    return Err(Stop::NotStreamed("a channel without data"));
                }
                let s = &signals[plan.accel.get(c).signal];
                return Err(Stop::Error(IngestError::MissingChannel {
                    file: source.to_string(),
                    channel: c.name().to_string(),
                    source_name: format!("signal {}", describe(s)),
                    problem: format!("has no samples{damage_note}"),
                }));
            }
        }
        self.emit(true).map_err(|e| match self.stop {
            Some(why) => Stop::NotStreamed(why),
            None => Stop::Error(e),
        })?;
        let st = self.started.take().expect("every channel has data");
        let (rate, len) = (st.rate, st.pushed);
        let mut warnings: Vec<String> = end
            .warnings
            .iter()
            .map(|w| format!("{source}: {w}"))
            .collect();
        warnings.extend(plan.notes.iter().cloned());
        let mut tail = 0usize;
        for c in CHANNELS {
            let i = c.index();
            let g = self.grids.get(c);
            let w = match &st.lanes[i] {
                Lane::Direct => g.warnings(c, st.leads[i], rate),
                Lane::Resampled {
                    rate_in,
                    offset_s,
                    half_s,
                    ..
                } => {
                    tail = tail.max((2.0 * half_s * rate).ceil() as usize + 2);
                    let lead_in = (offset_s * rate_in).round().max(0.0) as usize;
                    g.warnings(c, lead_in, *rate_in)
                }
            };
            if self.recorded.contains(c) {
                warnings.extend(w.into_iter().map(|w| format!("{source}: {w}")));
            }
        }
        for c in self.recorded.iter() {
            let i = c.index();
            let total = st.leads[i]
                + match &st.lanes[i] {
                    Lane::Direct => self.grids.get(c).total_len(),
                    Lane::Resampled { r, .. } => r.total_len(),
                };
            // A channel longer than a resampled one by the filter's span: said in the note.
            if total > len && total - len > tail {
                let w = trim_warning(c, total - len, len, rate);
                warnings.push(format!("{source}: {w}"));
            }
        }
        if let Some(note) = resampling_note(&st, signals, plan, self.cfg) {
            warnings.push(format!("{source}: {note}"));
        }
        if self.streaming && self.speed_count == 0 {
            warnings.push(no_speed_warning(source));
        }
        if let Some(r) = &plan.speed {
            let s = describe(&signals[r.signal]);
            if self.speed_dropped > 0 {
                warnings.push(format!(
                    "{source}: {} speed sample(s) of {s} are NaN or infinite (no GPS fix) and were left out",
                    self.speed_dropped
                ));
            }
            if self.speed_unsorted {
                warnings.push(format!(
                    "{source}: speed samples of {s} were not in time order; sorted"
                ));
            }
        }
        let damage = match end.damage {
            None => None,
            Some(d) => {
                let last_good_t_s = len as f64 / rate;
                if strict {
                    return Err(Stop::Error(IngestError::Damaged {
                        file: source.to_string(),
                        byte_offset: d.byte_offset,
                        last_good_t_s,
                        message: d.message,
                    }));
                }
                warnings.push(damage_warning(
                    source,
                    d.byte_offset,
                    &d.message,
                    last_good_t_s,
                ));
                Some(Damage {
                    byte_offset: d.byte_offset,
                    last_good_t_s,
                    message: d.message,
                })
            }
        };
        Ok((
            StreamEnd {
                len,
                warnings,
                damage,
            },
            st.t0,
        ))
    }
}

/// The warning for a file of signals without a speed signal (with `--gps` the whole read
/// merges one afterwards, and [`crate::read_recording`] warns only if it did not).
pub(crate) fn no_speed_warning(source: &str) -> String {
    format!(
        "{source}: no GPS speed: no [channels.speed] table and no signal named `speed` or `speed_kmh`, or the speed signal holds no finite sample; without speed no sequence can be found: map the speed signal (`bogieval inspect {source}` lists the signals) or give a separate GPS log (`--gps FILE`, CSV or NMEA)"
    )
}

/// What the resampling did, for the report's input table; `None` when nothing was resampled.
fn resampling_note(
    st: &Started,
    signals: &[crate::source::SignalInfo],
    plan: &Plan,
    cfg: &Config,
) -> Option<String> {
    let mut moved = Vec::new();
    let mut half_ms: f64 = 0.0;
    for c in plan.recorded.iter() {
        if let Lane::Resampled {
            rate_in, half_s, ..
        } = &st.lanes[c.index()]
        {
            moved.push(format!(
                "`{c}` ({} from {} Hz)",
                describe(&signals[plan.accel.get(c).signal]),
                trim_rate(*rate_in)
            ));
            half_ms = half_ms.max(half_s * 1e3);
        }
    }
    if moved.is_empty() {
        return None;
    }
    let fs = st.rate;
    let pass = resample::PASS_EDGE * fs;
    let v_max_kmh = pass * cfg.filter.wavelength_min_m * 3.6;
    Some(format!(
        "channels at different rates: {} resampled to {} Hz, the lowest channel rate, by a zero-phase Kaiser-windowed sinc anti-alias filter (gain 1 within {:.0e} up to {} Hz, at least {:.0} dB down from {} Hz); the {} m wavelength stays in its flat band up to {:.0} km/h; a resampled channel loses {:.1} ms at each end and beside each gap (half the filter's span)",
        moved.join(", "),
        trim_rate(fs),
        resample::RIPPLE,
        trim_rate(pass),
        resample::ATTENUATION_DB,
        trim_rate(resample::STOP_EDGE * fs),
        trim_rate(cfg.filter.wavelength_min_m),
        v_max_kmh,
        half_ms
    ))
}
