//! Which reader a file goes to: one table of formats, told apart by content (magic bytes)
//! first and by extension second, that [`super::read_recording`], [`super::stream_recording`]
//! and [`super::inspect`] all dispatch through.
//!
//! - **MCAP** (magic `\x89MCAP0\r\n`, or `.mcap`): bogieval's own JSON-block layout has a fast
//!   path of its own ([`super::mcap`]); every other MCAP file goes to the generic reader of
//!   ROS 2 (CDR), protobuf and JSON messages ([`MCAP_SIGNALS`]) and from there through the
//!   channel map like any file of named signals. The choice is made per file by
//!   [`mcap_route`], from the topics the map names (see there).
//! - **CSV** (`.csv`, `.txt`, `.tsv`; text has no magic): the columns are read as named
//!   signals ([`super::csv::columns`]), with or without a `[channels.<q>]` table, so that
//!   `source`, `unit` and `sign` apply as in every other format.
//! - **Formats of named signals** ([`SIGNAL_FORMATS`]): each a [`SignalFormat`] line giving its
//!   name, extensions, magic test and `open` (TDMS, MDF4, MAT); the file then goes through
//!   [`super::assemble`]. A format whose signals are timed by the channel map (MAT: the time
//!   vector `channels.time_column`, or `--rate`) opens through `open_mapped`
//!   ([`SignalFormat::open_in`]).

use super::IngestError;
use super::json::{parse_accel, parse_speed};
use super::source::SignalFile;
use bogieval_core::config::{ChannelsConfig, Quantity};
use std::path::Path;

/// Called by a reader with a byte offset once it is done with the bytes before it (at open and
/// while reading), so the caller can give a memory map's pages back: a mapped file's pages
/// otherwise stay resident once touched, and the kernel's read-ahead maps the pages around
/// each one touched, so an open that walks a file's segment headers would make the whole file
/// resident. Released bytes may be touched again; their pages are then read back in.
pub type Release<'a> = Option<&'a dyn Fn(usize)>;

/// Opens a file's bytes (named `source` in messages) as a [`SignalFile`], telling `release`
/// what it is done with.
pub type OpenFn =
    for<'a> fn(&'a [u8], &str, Release<'a>) -> Result<Box<dyn SignalFile + 'a>, IngestError>;

/// Opens a file's bytes as a [`SignalFile`] for a format whose signals' time the channel map
/// gives (MAT: `channels.time_column`, `channels.rate_hz`); `describe` is set when the file is
/// opened to be described (`inspect`) rather than read.
pub type MappedOpenFn = for<'a> fn(
    &'a [u8],
    &str,
    &ChannelsConfig,
    bool,
    Release<'a>,
) -> Result<Box<dyn SignalFile + 'a>, IngestError>;

/// A format of named signals: how to recognise it and how to open it.
#[derive(Debug)]
pub struct SignalFormat {
    /// Its name in messages and reports (`TDMS`, `MDF4`).
    pub name: &'static str,
    /// File name extensions, lower case without the dot, for files the magic test misses.
    pub extensions: &'static [&'static str],
    /// Whether the first bytes of a file (up to [`HEAD_BYTES`]) are this format's.
    pub magic: fn(&[u8]) -> bool,
    pub open: OpenFn,
    /// The open that takes the channel map, for a format that needs it; `None`: [`Self::open`].
    pub open_mapped: Option<MappedOpenFn>,
}

impl SignalFormat {
    /// Open `bytes` under the channel map `cfg` ([`Self::open_mapped`] where the format has
    /// one, else [`Self::open`]); `describe` for `inspect`.
    pub fn open_in<'a>(
        &self,
        bytes: &'a [u8],
        source: &str,
        cfg: &ChannelsConfig,
        describe: bool,
        release: Release<'a>,
    ) -> Result<Box<dyn SignalFile + 'a>, IngestError> {
        match self.open_mapped {
            Some(open) => open(bytes, source, cfg, describe, release),
            None => (self.open)(bytes, source, release),
        }
    }
}

/// Box a format's own file type as a [`SignalFile`] (for [`SignalFormat::open`] lines).
pub fn boxed<'a, F: SignalFile + 'a>(
    r: Result<F, IngestError>,
) -> Result<Box<dyn SignalFile + 'a>, IngestError> {
    r.map(|f| Box::new(f) as Box<dyn SignalFile + 'a>)
}

/// The formats of named signals this build reads. Adding a format is adding its line here.
pub static SIGNAL_FORMATS: &[SignalFormat] = &[
    SignalFormat {
        name: "TDMS",
        extensions: &["tdms", "tdms_index"],
        // An index file is routed to the reader, which refuses it with the reason.
        magic: |h| super::tdms::is_tdms(h) || super::tdms::is_tdms_index(h),
        open: |b, s, r| boxed(super::tdms::TdmsFile::open_with_release(b, s, r)),
        open_mapped: None,
    },
    SignalFormat {
        name: "MDF4",
        extensions: &["mf4", "mdf"],
        // Any MDF version: the reader refuses MDF 3 with a conversion hint.
        magic: super::mdf4::is_mdf,
        open: |b, s, r| boxed(super::mdf4::Mdf4File::open_with_release(b, s, r)),
        open_mapped: None,
    },
    SignalFormat {
        name: "MAT",
        extensions: &["mat"],
        // MAT v5 and v7.3 (HDF5): the reader refuses v7.3 with advice.
        magic: super::mat::is_mat,
        // Without a map: a time vector found by its name, no `--rate`.
        open: |b, s, r| {
            let opts = super::mat::MatOptions::default();
            boxed(super::mat::MatFile::open_with_release(b, s, &opts, r))
        },
        open_mapped: Some(|b, s, cfg, describe, r| {
            let opts = super::mat::MatOptions::from_channels(cfg, describe);
            boxed(super::mat::MatFile::open_with_release(b, s, &opts, r))
        }),
    },
];

/// The generic MCAP reader (ROS 2 CDR, protobuf, JSON messages, any field path) for MCAP files
/// that are not in bogieval's JSON-block layout; `None` in a build without it, where every
/// MCAP file goes to the JSON-block reader.
pub static MCAP_SIGNALS: Option<OpenFn> = Some(|b, s, _| boxed(super::mcap::open_signals(b, s)));

/// Bytes of a file's start that the magic tests look at.
pub const HEAD_BYTES: usize = 16;

/// The formats [`super::read_recording`] tells apart.
#[derive(Debug, Clone, Copy)]
pub enum Format {
    Mcap,
    Csv,
    /// A format of named signals from [`SIGNAL_FORMATS`].
    Signals(&'static SignalFormat),
}

impl PartialEq for Format {
    fn eq(&self, other: &Format) -> bool {
        self.name() == other.name()
    }
}

impl Format {
    /// Its name in messages and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Format::Mcap => "MCAP",
            Format::Csv => "CSV",
            Format::Signals(f) => f.name,
        }
    }
}

/// Pick the format by content (magic bytes: MCAP, then each of [`SIGNAL_FORMATS`]) and then
/// by extension.
pub fn detect_format(path: &Path, head: &[u8]) -> Option<Format> {
    detect_in(SIGNAL_FORMATS, path, head)
}

fn detect_in(table: &'static [SignalFormat], path: &Path, head: &[u8]) -> Option<Format> {
    if head.starts_with(::mcap::MAGIC) {
        return Some(Format::Mcap);
    }
    if let Some(f) = table.iter().find(|f| (f.magic)(head)) {
        return Some(Format::Signals(f));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())?;
    match ext.as_str() {
        "mcap" => Some(Format::Mcap),
        "csv" | "txt" | "tsv" => Some(Format::Csv),
        e => table
            .iter()
            .find(|f| f.extensions.contains(&e))
            .map(Format::Signals),
    }
}

/// What the formats are, for the error on a file that is none of them.
pub fn known_formats() -> String {
    let mut v = vec!["MCAP (magic bytes or .mcap)".to_string()];
    for f in SIGNAL_FORMATS {
        let ext: Vec<String> = f.extensions.iter().map(|e| format!(".{e}")).collect();
        v.push(format!("{} (magic bytes or {})", f.name, ext.join(", ")));
    }
    v.push("CSV (.csv, .txt, .tsv)".to_string());
    v.join(", ")
}

/// Whether a file name looks like a recording of a known format (for folders of them).
pub fn is_recording_name(path: &Path) -> bool {
    let Some(ext) = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
    else {
        return false;
    };
    matches!(ext.as_str(), "mcap" | "csv")
        || SIGNAL_FORMATS
            .iter()
            .any(|f| f.extensions.contains(&ext.as_str()))
}

/// Which reader an MCAP file goes to.
#[derive(Debug, Clone, Copy)]
pub enum McapRoute {
    /// bogieval's JSON-block layout: [`super::mcap::read`] / [`super::mcap::stream`].
    Blocks,
    /// Any other layout: the generic reader, then [`super::assemble`].
    Signals(OpenFn),
}

/// Messages looked at, at most, to decide an MCAP file's route.
const ROUTE_SCAN_MESSAGES: usize = 20_000;

/// The route of the MCAP file `bytes` under the channel map of `cfg`. The JSON-block path is
/// taken unless the generic reader is built in ([`MCAP_SIGNALS`]) and
/// - a `[channels.<q>]` table sets a `field` (a path into a message: not our layout), or
/// - a topic the map names (a table's `source`, else the `*_topic` shorthand) has, in its first
///   message, a message encoding other than `json`, or a payload that is not one of our blocks
///   (`{"t0_ns","rate_hz","values"}` / `{"value"}`) or speeds (`{"speed_kmh"}` /
///   `{"speed_mps"}`), or
/// - no topic the map names is in the file and some topic's encoding is not `json`, or
/// - `channels.not_recorded` lists a channel, or a custom map's acceleration topic is not
///   among the first messages (the assembler handles a subset of the channels).
///
/// The first messages of the file are read to decide (at most 20 000, fewer
/// once every named topic was seen); a file whose start is damaged takes the JSON-block path,
/// which says where the damage is.
pub fn mcap_route(bytes: &[u8], cfg: &ChannelsConfig) -> McapRoute {
    route_with(bytes, cfg, MCAP_SIGNALS)
}

fn route_with(bytes: &[u8], cfg: &ChannelsConfig, generic: Option<OpenFn>) -> McapRoute {
    let Some(open) = generic else {
        return McapRoute::Blocks;
    };
    if Quantity::ALL.iter().any(|&q| {
        cfg.map(q)
            .is_some_and(|m| m.field.is_some() || m.mean_of.len() > 1)
    }) {
        // A `field`, or a channel as the mean of several topics: signals by the schema,
        // through the assembler.
        return McapRoute::Signals(open);
    }
    if !cfg.not_recorded.is_empty() {
        // A subset of the channels: the assembler knows channels not recorded.
        return McapRoute::Signals(open);
    }
    let named: Vec<(Quantity, String)> = Quantity::ALL
        .iter()
        .map(|&q| {
            let t = cfg.map(q).map_or(cfg.topic(q), |m| m.source.trim());
            (q, t.to_string())
        })
        .collect();
    let mut seen = vec![false; named.len()];
    let mut foreign = false;
    let mut any_not_json = false;
    // The guarded message loop: mcap's `MessageStream` trusts a damaged file's lengths.
    let mut messages = super::mcap::Messages::new(bytes);
    for _ in 0..ROUTE_SCAN_MESSAGES {
        let Some(()) = messages.next_with(|m| {
            let json = m.message_encoding == super::mcap::MESSAGE_ENCODING;
            any_not_json |= !json;
            for (k, (q, t)) in named.iter().enumerate() {
                if seen[k] || m.topic != *t {
                    continue;
                }
                seen[k] = true;
                let ours = json
                    && match q {
                        Quantity::Speed => parse_speed(m.data).is_ok(),
                        Quantity::Accel(_) => {
                            let mut v = Vec::new();
                            parse_accel(m.data, 1.0, &mut v).is_ok_and(|h| {
                                (h.has_values && h.rate_hz.is_some()) || h.value.is_some()
                            })
                        }
                    };
                foreign |= !ours;
            }
        }) else {
            break;
        };
        if seen.iter().all(|&s| s) {
            break;
        }
    }
    // A custom map may leave an acceleration out (see `ChannelsConfig::not_recorded`).
    let accel_missing = cfg.is_custom_map() && !seen[..4].iter().all(|&s| s);
    if foreign || accel_missing || (!seen.iter().any(|&s| s) && any_not_json) {
        McapRoute::Signals(open)
    } else {
        McapRoute::Blocks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{PieceSink, ReadEnd, SignalInfo};

    /// A format for the table test: files starting `TEST`, or named `.tst`.
    struct Probe;

    impl SignalFile for Probe {
        fn format_name(&self) -> String {
            "TEST".into()
        }
        fn start_ns(&self) -> Option<i128> {
            None
        }
        fn properties(&self) -> Vec<(String, String)> {
            Vec::new()
        }
        fn signals(&self) -> &[SignalInfo] {
            &[]
        }
        fn read(&self, _: &[usize], _: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
            Ok(ReadEnd::default())
        }
    }

    fn open_probe(bytes: &[u8], source: &str) -> Result<Probe, IngestError> {
        if bytes.starts_with(b"TEST") {
            Ok(Probe)
        } else {
            Err(IngestError::format(source, "not a test file"))
        }
    }

    static TABLE: &[SignalFormat] = &[SignalFormat {
        name: "TEST",
        extensions: &["tst"],
        magic: |h| h.starts_with(b"TEST"),
        open: |b, s, _| boxed(open_probe(b, s)),
        open_mapped: None,
    }];

    #[test]
    fn content_first_then_extension() {
        let p = Path::new;
        assert_eq!(
            detect_in(TABLE, p("x.csv"), b"TEST0001"),
            Some(Format::Signals(&TABLE[0]))
        );
        assert_eq!(
            detect_in(TABLE, p("x.tst"), b"time_s,a"),
            Some(Format::Signals(&TABLE[0]))
        );
        assert_eq!(
            detect_in(TABLE, p("x.TST"), b"").map(|f| f.name()),
            Some("TEST")
        );
        assert_eq!(
            detect_in(TABLE, p("x.bin"), ::mcap::MAGIC),
            Some(Format::Mcap)
        );
        assert_eq!(
            detect_in(TABLE, p("x.mcap"), b"garbage!"),
            Some(Format::Mcap)
        );
        assert_eq!(detect_in(TABLE, p("x.tsv"), b"a\tb"), Some(Format::Csv));
        assert_eq!(detect_in(TABLE, p("x.bin"), b"garbage!"), None);
        assert_eq!(detect_in(TABLE, p("noext"), b"TES"), None);
        // The entry's `open` works through the box.
        let f = (TABLE[0].open)(b"TEST", "t.tst", None).unwrap();
        assert_eq!(f.format_name(), "TEST");
        let e = (TABLE[0].open)(b"nope", "t.tst", None)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("t.tst") && e.contains("not a test file"), "{e}");
    }

    fn routes(bytes: &[u8], cfg: &ChannelsConfig) -> &'static str {
        let open: OpenFn = |b, s, _| boxed(open_probe(b, s));
        match route_with(bytes, cfg, Some(open)) {
            McapRoute::Blocks => "blocks",
            McapRoute::Signals(_) => "signals",
        }
    }

    /// An MCAP file with one topic `/imu` in `encoding`, a message `payload`.
    fn one_topic(topic: &str, encoding: &str, payload: &[u8]) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        {
            let mut w = ::mcap::Writer::new(&mut buf).unwrap();
            let ch = w
                .add_channel(0, topic, encoding, &Default::default())
                .unwrap();
            let header = ::mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 1,
                publish_time: 1,
            };
            w.write_to_known_channel(&header, payload).unwrap();
            w.finish().unwrap();
        }
        buf.into_inner()
    }

    #[test]
    fn mcap_route_follows_the_named_topics() {
        let cfg = ChannelsConfig::default();
        let block = br#"{"t0_ns":1,"rate_hz":2048.0,"values":[0.5,0.25]}"#;
        assert_eq!(
            routes(&one_topic("/accel/axle1", "json", block), &cfg),
            "blocks"
        );
        assert_eq!(
            routes(
                &one_topic("/accel/axle1", "json", br#"{"value":0.5}"#),
                &cfg
            ),
            "blocks"
        );
        // A named topic in another encoding, or JSON that is not a block.
        assert_eq!(
            routes(&one_topic("/accel/axle1", "cdr", b"\x00\x01\x00\x00"), &cfg),
            "signals"
        );
        assert_eq!(
            routes(&one_topic("/accel/axle1", "json", br#"{"z":0.5}"#), &cfg),
            "signals"
        );
        // No named topic: JSON files keep the block path (and its error), others do not.
        assert_eq!(routes(&one_topic("/imu", "json", block), &cfg), "blocks");
        assert_eq!(
            routes(&one_topic("/imu", "protobuf", b"\x08"), &cfg),
            "signals"
        );
        // A table naming the topic, or any `field`, decides it too.
        let mut mapped = cfg.clone();
        mapped.axle1 = Some(bogieval_core::config::ChannelMap {
            source: "/imu".into(),
            field: None,
            unit: None,
            sign: 1.0,
            mean_of: Vec::new(),
            signs: Vec::new(),
        });
        assert_eq!(
            routes(&one_topic("/imu", "cdr", b"\x00"), &mapped),
            "signals"
        );
        // A custom map whose other accelerations are not in the file leaves them not recorded:
        // the assembler's route, which knows a subset.
        assert_eq!(
            routes(&one_topic("/imu", "json", block), &mapped),
            "signals"
        );
        mapped.axle1.as_mut().unwrap().field = Some("values".into());
        assert_eq!(
            routes(&one_topic("/imu", "json", block), &mapped),
            "signals"
        );
        // Without the generic reader every MCAP file takes the block path.
        assert!(matches!(
            route_with(&one_topic("/imu", "cdr", b"\x00"), &cfg, None),
            McapRoute::Blocks
        ));
    }
}
