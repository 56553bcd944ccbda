//! The four measured (and simulated) vertical accelerations.
//!
//! Axle 1 is the leading axle. "Frame 1" is the bogie frame directly above axle 1, at
//! +a_b from the bogie centre; "frame 2" is above axle 2, at -a_b. All accelerations are
//! vertical, positive upwards, in m/s^2.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the four acceleration channels, in the fixed order used by every array in bogieval
/// (`[axle1, axle2, frame1, frame2]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    /// Axle-box of the leading axle.
    Axle1,
    /// Axle-box of the trailing axle.
    Axle2,
    /// Bogie frame above axle 1.
    Frame1,
    /// Bogie frame above axle 2.
    Frame2,
}

/// The channels in array order.
pub const CHANNELS: [Channel; 4] = [
    Channel::Axle1,
    Channel::Axle2,
    Channel::Frame1,
    Channel::Frame2,
];

impl Channel {
    /// Index of this channel in `[axle1, axle2, frame1, frame2]` arrays.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The lower-case name used in files, configs and reports (`axle1`, ...).
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            Channel::Axle1 => "axle1",
            Channel::Axle2 => "axle2",
            Channel::Frame1 => "frame1",
            Channel::Frame2 => "frame2",
        }
    }

    /// True for the axle-box channels (their threshold differs from the frame's).
    #[inline]
    pub fn is_axle(self) -> bool {
        matches!(self, Channel::Axle1 | Channel::Axle2)
    }

    /// Parse a channel name as written in files (`axle1`, ...), case-insensitive.
    pub fn from_name(s: &str) -> Option<Channel> {
        CHANNELS
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A value per channel, in [`CHANNELS`] order, serialised as `{"axle1":..,"axle2":..,..}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PerChannel<T> {
    pub axle1: T,
    pub axle2: T,
    pub frame1: T,
    pub frame2: T,
}

impl<T> PerChannel<T> {
    /// Build from a function of the channel.
    pub fn from_fn(mut f: impl FnMut(Channel) -> T) -> Self {
        PerChannel {
            axle1: f(Channel::Axle1),
            axle2: f(Channel::Axle2),
            frame1: f(Channel::Frame1),
            frame2: f(Channel::Frame2),
        }
    }

    /// Build from an array in [`CHANNELS`] order.
    pub fn from_array([axle1, axle2, frame1, frame2]: [T; 4]) -> Self {
        PerChannel {
            axle1,
            axle2,
            frame1,
            frame2,
        }
    }

    /// The value of one channel.
    pub fn get(&self, c: Channel) -> &T {
        match c {
            Channel::Axle1 => &self.axle1,
            Channel::Axle2 => &self.axle2,
            Channel::Frame1 => &self.frame1,
            Channel::Frame2 => &self.frame2,
        }
    }

    /// The value of one channel, mutably.
    pub fn get_mut(&mut self, c: Channel) -> &mut T {
        match c {
            Channel::Axle1 => &mut self.axle1,
            Channel::Axle2 => &mut self.axle2,
            Channel::Frame1 => &mut self.frame1,
            Channel::Frame2 => &mut self.frame2,
        }
    }

    /// Apply a function to every channel's value.
    pub fn map<U>(&self, mut f: impl FnMut(Channel, &T) -> U) -> PerChannel<U> {
        PerChannel::from_fn(|c| f(c, self.get(c)))
    }

    /// Iterate `(channel, value)` in [`CHANNELS`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Channel, &T)> {
        CHANNELS.into_iter().map(move |c| (c, self.get(c)))
    }
}

/// A set of channels: which of the four a recording carries. Most campaigns record all four
/// (the default, [`ChannelSet::ALL`]); many instrument one axle-box and the frame above it
/// only. Serialised as the list of its channels' names, in [`CHANNELS`] order.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelSet(u8);

impl ChannelSet {
    /// All four channels.
    pub const ALL: ChannelSet = ChannelSet(0b1111);
    /// No channel.
    pub const EMPTY: ChannelSet = ChannelSet(0);

    /// The set holding `channels`.
    pub fn of(channels: impl IntoIterator<Item = Channel>) -> ChannelSet {
        let mut s = ChannelSet::EMPTY;
        for c in channels {
            s.insert(c);
        }
        s
    }

    /// True when `c` is in the set.
    #[inline]
    pub fn contains(self, c: Channel) -> bool {
        self.0 & (1 << c.index()) != 0
    }

    /// Add `c`.
    pub fn insert(&mut self, c: Channel) {
        self.0 |= 1 << c.index();
    }

    /// Take `c` out.
    pub fn remove(&mut self, c: Channel) {
        self.0 &= !(1 << c.index());
    }

    /// True when all four channels are in the set.
    pub fn is_all(self) -> bool {
        self == ChannelSet::ALL
    }

    /// True when no channel is in the set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Number of channels in the set.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The channels in the set, in [`CHANNELS`] order.
    pub fn iter(self) -> impl Iterator<Item = Channel> {
        CHANNELS.into_iter().filter(move |&c| self.contains(c))
    }

    /// The channels not in the set, in [`CHANNELS`] order.
    pub fn missing(self) -> impl Iterator<Item = Channel> {
        CHANNELS.into_iter().filter(move |&c| !self.contains(c))
    }

    /// The channels in both sets.
    pub fn intersection(self, other: ChannelSet) -> ChannelSet {
        ChannelSet(self.0 & other.0)
    }

    /// The channels in either set.
    pub fn union(self, other: ChannelSet) -> ChannelSet {
        ChannelSet(self.0 | other.0)
    }

    /// True when the set holds an axle-box channel (`estimate-track` needs one).
    pub fn has_axle(self) -> bool {
        self.iter().any(Channel::is_axle)
    }

    /// Names of the channels in the set, comma-separated (`axle1, frame1`), for messages.
    pub fn names(self) -> String {
        self.iter()
            .map(Channel::name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl Default for ChannelSet {
    /// All four: a recording carries every channel unless its map says otherwise.
    fn default() -> Self {
        ChannelSet::ALL
    }
}

impl fmt::Debug for ChannelSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for ChannelSet {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for ChannelSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(ChannelSet::of(Vec::<Channel>::deserialize(d)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_set_holds_what_was_put_in() {
        let s = ChannelSet::of([Channel::Frame1, Channel::Axle1]);
        assert_eq!(
            s.iter().collect::<Vec<_>>(),
            [Channel::Axle1, Channel::Frame1]
        );
        assert_eq!(
            s.missing().collect::<Vec<_>>(),
            [Channel::Axle2, Channel::Frame2]
        );
        assert_eq!((s.len(), s.is_all(), s.has_axle()), (2, false, true));
        assert_eq!(s.names(), "axle1, frame1");
        assert!(ChannelSet::default().is_all());
        assert!(!ChannelSet::of([Channel::Frame2]).has_axle());
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, r#"["axle1","frame1"]"#);
        assert_eq!(serde_json::from_str::<ChannelSet>(&json).unwrap(), s);
    }
}
