//! The channel map on bogieval's own MCAP layout (the JSON-block fast path of
//! [`super::mcap`]): a `[channels.<q>]` table's `source` is the topic, its `unit` (the blocks
//! carry none; without it `channels.accel_unit`) and `sign` scale the channel. A speed
//! message names its unit in its key (`speed_kmh`, `speed_mps`), so a speed table's `unit` is
//! not needed there and not applied.

use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::{ChannelsConfig, Quantity};
use bogieval_core::recording::{Flag, Recording, RecordingSink, SpeedSample};
use bogieval_core::units;

/// The JSON-block reader's view of a config.
pub(crate) struct BlockMap {
    /// The config with the tables' sources as the topics.
    pub channels: ChannelsConfig,
    /// What to multiply each channel by after the reader (which scales by
    /// `channels.accel_unit`): the table's unit over that, times the sign.
    pub factor: PerChannel<f64>,
}

impl BlockMap {
    pub fn new(cfg: &ChannelsConfig) -> BlockMap {
        let mut channels = cfg.clone();
        let base = cfg.accel_unit.to_mps2();
        let mut factor = PerChannel::from_fn(|_| 1.0);
        for q in Quantity::ALL {
            let Some(m) = cfg.map(q) else { continue };
            let topic = m.source.trim().to_string();
            match q {
                Quantity::Speed => channels.speed_topic = topic,
                Quantity::Accel(c) => {
                    match c {
                        bogieval_core::Channel::Axle1 => channels.axle1_topic = topic,
                        bogieval_core::Channel::Axle2 => channels.axle2_topic = topic,
                        bogieval_core::Channel::Frame1 => channels.frame1_topic = topic,
                        bogieval_core::Channel::Frame2 => channels.frame2_topic = topic,
                    }
                    let unit = m
                        .unit
                        .as_deref()
                        .and_then(units::parse_accel_unit)
                        .map_or(base, |u| u.to_mps2);
                    *factor.get_mut(c) = unit / base * m.sign;
                }
            }
        }
        BlockMap { channels, factor }
    }

    /// Whether any channel needs scaling after the reader.
    pub fn scales(&self) -> bool {
        CHANNELS.iter().any(|&c| *self.factor.get(c) != 1.0)
    }

    /// Scale a recording the reader made.
    pub fn apply(&self, rec: &mut Recording) {
        for c in CHANNELS {
            let k = *self.factor.get(c);
            if k != 1.0 {
                rec.accel
                    .get_mut(c)
                    .iter_mut()
                    .for_each(|v| *v = (f64::from(*v) * k) as f32);
            }
        }
    }
}

/// A sink that scales each channel before handing it on.
pub(crate) struct Scaled<'a> {
    pub inner: &'a mut dyn RecordingSink,
    pub factor: PerChannel<f64>,
    pub buf: PerChannel<Vec<f32>>,
}

impl RecordingSink for Scaled<'_> {
    fn begin(&mut self, sample_rate_hz: f64) {
        self.inner.begin(sample_rate_hz);
    }

    fn samples(&mut self, x: &PerChannel<&[f32]>) {
        for c in CHANNELS {
            let k = *self.factor.get(c);
            let b = self.buf.get_mut(c);
            b.clear();
            b.extend(x.get(c).iter().map(|&v| (f64::from(v) * k) as f32));
        }
        let buf = &self.buf;
        self.inner
            .samples(&PerChannel::from_fn(|c| buf.get(c).as_slice()));
    }

    fn flag(&mut self, f: &Flag) {
        self.inner.flag(f);
    }

    fn speed(&mut self, s: &[SpeedSample]) {
        self.inner.speed(s);
    }

    fn work(&mut self) {
        self.inner.work();
    }
}
