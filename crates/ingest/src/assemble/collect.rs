//! A [`RecordingSink`] that keeps everything: what a whole-file read builds its
//! [`Recording`] with, and what a test compares a streaming read with.

use bogieval_core::channel::{CHANNELS, ChannelSet, PerChannel};
use bogieval_core::recording::{Flag, Recording, RecordingSink, SpeedSample, StreamEnd};

/// Collects what a reader delivers into a [`Recording`].
#[derive(Debug, Default)]
pub struct Collector {
    rate_hz: f64,
    accel: PerChannel<Vec<f32>>,
    /// The channels the reader said the recording carries (all four unless told).
    recorded: Option<ChannelSet>,
    flags: Vec<Flag>,
    speed: Vec<SpeedSample>,
    /// Samples per channel expected (a hint, so the vectors need not grow by doubling).
    expect: usize,
}

impl Collector {
    /// An empty collector.
    pub fn new() -> Collector {
        Collector::default()
    }

    /// An empty collector expecting about `samples` per channel.
    pub fn with_expected(samples: usize) -> Collector {
        Collector {
            expect: samples,
            ..Collector::default()
        }
    }

    /// The recording: flags in time order and cut to the samples' length (as a whole-file
    /// read gives them), speed in time order (stable sort; the reader says in a warning if it
    /// was not). `t0_abs_ns` is the absolute time of sample 0 (0 when the file has none).
    pub fn into_recording(mut self, source: &str, t0_abs_ns: u64, end: StreamEnd) -> Recording {
        let len = end.len;
        let rate = self.rate_hz;
        let recorded = self.recorded.unwrap_or(ChannelSet::ALL);
        for c in CHANNELS {
            self.accel.get_mut(c).truncate(len);
        }
        // A channel not recorded holds zeros whatever lane the reader aligned it with.
        for c in recorded.missing() {
            self.accel.get_mut(c).fill(0.0);
        }
        self.flags
            .retain(|f| f.channel.is_none_or(|c| recorded.contains(c)));
        let dur = if rate > 0.0 { len as f64 / rate } else { 0.0 };
        self.flags.retain(|f| f.t_start_s < dur);
        for f in &mut self.flags {
            f.t_end_s = f.t_end_s.min(dur);
        }
        self.flags
            .sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
        self.speed.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        Recording {
            source: source.to_string(),
            sample_rate_hz: rate,
            t0_abs_ns,
            accel: self.accel,
            recorded,
            speed: self.speed,
            flags: self.flags,
            warnings: end.warnings,
            damage: end.damage,
        }
    }
}

impl RecordingSink for Collector {
    fn begin(&mut self, sample_rate_hz: f64) {
        self.rate_hz = sample_rate_hz;
        let n = self.expect;
        for c in CHANNELS {
            self.accel.get_mut(c).reserve_exact(n);
        }
    }

    fn recorded(&mut self, channels: ChannelSet) {
        self.recorded = Some(channels);
    }

    fn samples(&mut self, x: &PerChannel<&[f32]>) {
        for c in CHANNELS {
            let v = self.accel.get_mut(c);
            let add = x.get(c);
            if v.len() + add.len() > v.capacity() {
                // Grow by a quarter, not by doubling: a channel may be an hour long.
                v.reserve_exact(add.len().max(v.capacity() / 4).max(1 << 14));
            }
            v.extend_from_slice(add);
        }
    }

    fn flag(&mut self, f: &Flag) {
        self.flags.push(f.clone());
    }

    fn speed(&mut self, s: &[SpeedSample]) {
        self.speed.extend_from_slice(s);
    }

    fn work(&mut self) {}
}
