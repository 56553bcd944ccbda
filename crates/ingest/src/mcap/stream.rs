//! Streaming MCAP read: the same record loop as [`super::read`], but the samples are handed
//! to a [`RecordingSink`] as soon as all four channels have them, and dropped.
//!
//! Only what the sink can take in order is streamed: block layouts whose blocks do not
//! overlap, the four channels at one rate, GPS speed in time order, and a file that reads
//! without error (damage after the start is fine, as in a whole read, unless `strict`). For
//! anything else the stream stops and says [`NotStreamed`]: the caller then reads the file
//! whole, which gives the exact error or the repair (sorting, rate estimate) and its warning.
//! Whatever is streamed is what the whole read would have held: the same samples, flags and
//! warnings, in the same order.

use super::read::{Batch, Hooks, Stream};
use crate::grid::{ChannelGrid, damage_warning, hand_over, lead_flag, trim_warning};
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::ChannelsConfig;
use bogieval_core::recording::{Damage, RecordingSink, SpeedSample, StreamEnd};

/// The file cannot be streamed; read it whole. The reason is for tests and logs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotStreamed(pub &'static str);

/// The file's bytes are released to the operating system in steps of this many bytes.
const RELEASE_BYTES: usize = 8 << 20;

/// Hands placed samples on to the sink.
struct Tee<'s> {
    sink: &'s mut dyn RecordingSink,
    /// Called with a byte offset: the file before it will not be read again.
    release: &'s (dyn Fn(usize) + Sync),
    released: usize,
    rate: f64,
    /// The first channel's start, ns, once all four have data.
    t0: Option<i128>,
    leads: [usize; 4],
    /// Samples per channel handed over.
    pushed: usize,
    flags_sent: [usize; 4],
    /// Every speed message so far (log time ns, km/h) and how many went to the sink.
    raw_speed: Vec<(u64, f64)>,
    speed_sent: usize,
    last_speed_t: f64,
    stop: Option<&'static str>,
    scratch: PerChannel<Vec<f32>>,
}

impl Tee<'_> {
    fn start(&mut self, grids: &PerChannel<ChannelGrid>) -> Result<bool, &'static str> {
        if self.t0.is_some() {
            return Ok(true);
        }
        if !CHANNELS.iter().all(|&c| grids.get(c).has_data()) {
            return Ok(false);
        }
        let rate = grids.axle1.rate_hz();
        for c in CHANNELS {
            let g = grids.get(c);
            if g.revises() {
                return Err("a one-sample layout or overlapping blocks");
            }
            if (g.rate_hz() - rate).abs() > 1e-6 * rate {
                return Err("channels at different rates");
            }
        }
        let t0 = CHANNELS
            .iter()
            .map(|&c| grids.get(c).start_ns())
            .min()
            .unwrap_or(0);
        self.rate = rate;
        self.t0 = Some(t0);
        self.leads = CHANNELS.map(|c| grids.get(c).lead(t0, rate));
        self.sink.begin(rate);
        for c in CHANNELS {
            let lead = self.leads[c.index()];
            if lead > 0 {
                self.sink.flag(&lead_flag(c, lead, rate));
            }
        }
        Ok(true)
    }

    /// Hand over the flags that can no longer change (all of them when `all`).
    fn flags(&mut self, grids: &PerChannel<ChannelGrid>, all: bool) {
        for c in CHANNELS {
            let g = grids.get(c);
            let i = c.index();
            let upto = if all {
                g.flag_count()
            } else {
                g.settled_flags(self.flags_sent[i])
            };
            for k in self.flags_sent[i]..upto {
                self.sink.flag(&g.flag(k, c, self.leads[i], self.rate));
            }
            self.flags_sent[i] = upto;
        }
    }

    /// Hand over the samples all four channels have; returns the common length.
    fn samples(&mut self, grids: &mut PerChannel<ChannelGrid>) -> usize {
        let avail = CHANNELS
            .iter()
            .map(|&c| self.leads[c.index()] + grids.get(c).total_len())
            .min()
            .unwrap_or(0);
        if avail <= self.pushed {
            return self.pushed;
        }
        let leads = self.leads;
        let g: &PerChannel<ChannelGrid> = grids;
        hand_over(
            self.sink,
            self.pushed,
            avail,
            leads,
            |c, upto| g.get(c).front(upto),
            &mut self.scratch,
        );
        for c in CHANNELS {
            grids
                .get_mut(c)
                .forget_front(avail.saturating_sub(leads[c.index()]));
        }
        self.pushed = avail;
        avail
    }

    fn speed(&mut self) -> Result<(), &'static str> {
        let t0 = self.t0.expect("started");
        let new: Vec<SpeedSample> = self.raw_speed[self.speed_sent..]
            .iter()
            .map(|&(t, v)| SpeedSample {
                t_s: (t as i128 - t0) as f64 / 1e9,
                speed_kmh: v,
            })
            .collect();
        for p in &new {
            if p.t_s < self.last_speed_t {
                return Err("speed messages out of time order");
            }
            self.last_speed_t = p.t_s;
        }
        self.speed_sent = self.raw_speed.len();
        if !new.is_empty() {
            self.sink.speed(&new);
        }
        Ok(())
    }
}

impl Hooks for Tee<'_> {
    fn between(&mut self) {
        self.sink.work();
    }

    fn after(&mut self, batch: &Batch, grids: &mut PerChannel<ChannelGrid>) -> bool {
        self.raw_speed.extend_from_slice(&batch.speed);
        match self.start(grids) {
            Ok(false) => return true,
            Err(why) => {
                self.stop = Some(why);
                return false;
            }
            Ok(true) => {}
        }
        if CHANNELS.iter().any(|&c| grids.get(c).revises()) {
            self.stop = Some("overlapping blocks");
            return false;
        }
        self.flags(grids, false);
        self.samples(grids);
        if let Err(why) = self.speed() {
            self.stop = Some(why);
            return false;
        }
        if batch.fed >= self.released + RELEASE_BYTES {
            self.released = batch.fed;
            (self.release)(batch.fed);
        }
        true
    }
}

/// Stream the MCAP file `bytes` (named `source`) into `sink`; see the module docs. `release`
/// is told, now and then, the byte offset before which the file is done with (a memory map
/// can give those pages back, so the file's size does not count either).
pub fn stream(
    bytes: &[u8],
    source: &str,
    cfg: &ChannelsConfig,
    strict: bool,
    sink: &mut dyn RecordingSink,
    release: &(dyn Fn(usize) + Sync),
) -> Result<StreamEnd, NotStreamed> {
    let scale = cfg.accel_unit.to_mps2();
    let mut st = Stream::new(bytes, source, cfg, strict);
    let mut grids: PerChannel<ChannelGrid> = PerChannel::from_fn(|_| ChannelGrid::new());
    let mut tee = Tee {
        sink,
        release,
        released: 0,
        rate: 0.0,
        t0: None,
        leads: [0; 4],
        pushed: 0,
        flags_sent: [0; 4],
        raw_speed: Vec::new(),
        speed_sent: 0,
        last_speed_t: f64::NEG_INFINITY,
        stop: None,
        scratch: PerChannel::default(),
    };
    st.run(&mut grids, scale, &mut tee)
        .map_err(|_| NotStreamed("a read error"))?;
    if let Some(why) = tee.stop {
        return Err(NotStreamed(why));
    }
    if st.error.is_some() {
        return Err(NotStreamed("a read error"));
    }
    if st.records.damage().is_some() && strict {
        return Err(NotStreamed("damage in a strict read"));
    }
    for c in CHANNELS {
        grids
            .get_mut(c)
            .finish()
            .map_err(|_| NotStreamed("a read error"))?;
    }
    match tee.start(&grids) {
        Ok(true) => {}
        Ok(false) => return Err(NotStreamed("a channel without data")),
        Err(why) => return Err(NotStreamed(why)),
    }
    if st.speed.is_empty() {
        return Err(NotStreamed("no GPS speed"));
    }
    tee.flags(&grids, true);
    let len = tee.samples(&mut grids);
    // `after` ran for every batch, the last (empty) one too, so `raw_speed` holds every speed
    // message the filler read.
    tee.speed().map_err(NotStreamed)?;
    let rate = tee.rate;
    st.note_skipped();
    let mut warnings = std::mem::take(&mut st.warnings);
    for c in CHANNELS {
        let w = grids
            .get(c)
            .warnings(c, tee.leads[c.index()], rate)
            .into_iter();
        warnings.extend(w.map(|w| format!("{source}: {w}")));
    }
    for c in CHANNELS {
        let total = tee.leads[c.index()] + grids.get(c).total_len();
        if total > len {
            let w = trim_warning(c, total - len, len, rate);
            warnings.push(format!("{source}: {w}"));
        }
    }
    let damage = st.records.take_damage().map(|(off, message)| {
        let last_good_t_s = len as f64 / rate;
        warnings.push(damage_warning(source, off, &message, last_good_t_s));
        Damage {
            byte_offset: off,
            last_good_t_s,
            message,
        }
    });
    Ok(StreamEnd {
        len,
        warnings,
        damage,
    })
}
