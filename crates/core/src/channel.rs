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
