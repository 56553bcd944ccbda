//! MCAP recordings: the default layout of DESIGN section 2, read and written.
//!
//! Topics come from `channels.*_topic`. Acceleration messages are JSON blocks
//! `{"t0_ns", "rate_hz", "values"}` (schema `bogie.AccelBlock`, schema encoding `jsonschema`,
//! message encoding `json`, `log_time = t0_ns`) or one sample `{"value"}` timed by `log_time`.
//! Speed messages are `{"speed_kmh"}` or `{"speed_mps"}` timed by `log_time`.
//!
//! Time base: `Recording::t0_abs_ns` is the earliest first-sample time over the four channels
//! (log_time clock, ns); every time in the recording is in s from it.
//!
//! Any other MCAP layout is read as a [`crate::source::SignalFile`] by
//! [`open_signals`]: ROS 2 messages (`ros2msg` schemas, CDR), protobuf (an embedded
//! `FileDescriptorSet`) and JSON (`jsonschema` or schemaless), every numeric field a signal
//! named by topic and field path (`signals.rs`, with the rules in `layout.rs`). Both readers
//! share the record loop of `records.rs`.

mod cdr;
mod json_fields;
mod layout;
mod messages;
mod protobuf;
mod rate;
mod read;
mod records;
mod ros2msg;
mod signals;
mod stream;
mod write;

pub use messages::{MessageRef, Messages};
pub use read::read;
pub use signals::{
    DecodedMessage, McapSignals, PEEK_BYTES, STAMPED_BATCH, decode_message, open_signals,
};
pub use stream::{NotStreamed, stream};
pub use write::{McapCompression, McapWriteOptions, SpeedUnit, write};

/// Schema name of an acceleration block topic.
pub const ACCEL_SCHEMA: &str = "bogie.AccelBlock";
/// Schema name of the speed topic.
pub const SPEED_SCHEMA: &str = "bogie.Speed";
/// Schema encoding of our topics.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of our topics.
pub const MESSAGE_ENCODING: &str = "json";
