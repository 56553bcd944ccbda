//! MCAP inputs that are wrong in one way each: the error (or flag) must say what and where.

use bogieval::config::AccelUnit;
use bogieval::ingest::IngestError;
use bogieval::ingest::mcap::{self as imcap, McapCompression, McapWriteOptions};
use bogieval::{Config, Recording};
use std::collections::BTreeMap;
use std::io::Cursor;

const T0: u64 = 1_000_000_000_000;
const TOPICS: [&str; 4] = [
    "/accel/axle1",
    "/accel/axle2",
    "/accel/frame1",
    "/accel/frame2",
];

struct Msg {
    topic: String,
    log_time: u64,
    payload: String,
}

fn block(t0_ns: u64, rate: f64, values: &[f64]) -> String {
    let v: Vec<String> = values.iter().map(|x| format!("{x:?}")).collect();
    format!(
        "{{\"t0_ns\":{t0_ns},\"rate_hz\":{rate:?},\"values\":[{}]}}",
        v.join(",")
    )
}

/// `n` blocks of `len` samples at `rate` on all four topics; value = block index.
fn normal(n: usize, len: usize, rate: f64) -> Vec<Msg> {
    let mut out = Vec::new();
    for b in 0..n {
        let t = T0 + (b * len) as u64 * (1e9 / rate) as u64;
        for topic in TOPICS {
            out.push(Msg {
                topic: topic.into(),
                log_time: t,
                payload: block(t, rate, &vec![b as f64; len]),
            });
        }
    }
    out
}

fn build_with(
    msgs: &[Msg],
    schema_encoding: &str,
    message_encoding: &str,
    chunked: bool,
) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .use_chunks(chunked)
        .chunk_size(Some(4096))
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let s = w
        .add_schema("bogie.AccelBlock", schema_encoding, b"{}")
        .unwrap();
    let mut ids: BTreeMap<String, u16> = BTreeMap::new();
    for (seq, m) in msgs.iter().enumerate() {
        let id = *ids.entry(m.topic.clone()).or_insert_with(|| {
            w.add_channel(s, &m.topic, message_encoding, &BTreeMap::new())
                .unwrap()
        });
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: seq as u32,
                log_time: m.log_time,
                publish_time: m.log_time,
            },
            m.payload.as_bytes(),
        )
        .unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

fn build(msgs: &[Msg]) -> Vec<u8> {
    build_with(msgs, "jsonschema", "json", true)
}

fn read(bytes: &[u8]) -> Result<Recording, IngestError> {
    imcap::read(bytes, "bad.mcap", &Config::default().channels, false)
}

fn err(bytes: &[u8]) -> String {
    let e = read(bytes).unwrap_err().to_string();
    assert!(
        e.starts_with("bad.mcap") || e.contains("in bad.mcap"),
        "{e}"
    );
    e
}

#[test]
fn block_gap_is_nan_filled_and_flagged() {
    let mut m = normal(4, 100, 100.0);
    for x in m.iter_mut().skip(8) {
        x.log_time += 2_000_000_000;
        x.payload = x.payload.replace(
            &format!("\"t0_ns\":{}", x.log_time - 2_000_000_000),
            &format!("\"t0_ns\":{}", x.log_time),
        );
    }
    let rec = read(&build(&m)).unwrap();
    assert_eq!(rec.len(), 400 + 200);
    assert!(rec.accel.axle1[200..400].iter().all(|v| v.is_nan()));
    assert_eq!(rec.accel.axle1[400], 2.0);
    assert_eq!(rec.flags.len(), 4);
    assert!(
        rec.warnings.iter().any(|w| w.contains(
            "channel `frame2`: 1 block gap(s), 2.000 s in all, filled with NaN and flagged"
        )),
        "{:?}",
        rec.warnings
    );
    for f in &rec.flags {
        assert!(
            f.reason
                .starts_with("block gap of 2.000 s (200 samples missing)"),
            "{}",
            f.reason
        );
        assert_eq!((f.t_start_s, f.t_end_s), (2.0, 4.0));
    }
}

#[test]
fn absurd_gap_is_an_error() {
    let mut m = normal(2, 100, 100.0);
    m.push(Msg {
        topic: TOPICS[1].into(),
        log_time: T0 + 7200 * 1_000_000_000,
        payload: block(T0 + 7200 * 1_000_000_000, 100.0, &[1.0; 10]),
    });
    let e = err(&build(&m));
    assert!(
        e.contains(
            "channel `axle2`: gap of 7198.000 s at t = 7200.000000 s, longer than the 3600 s"
        ),
        "{e}"
    );
}

#[test]
fn overlap_is_flagged_and_warned() {
    let mut m = normal(3, 100, 100.0);
    // axle2's third block starts 50 samples early.
    let x = &mut m[9];
    assert_eq!(x.topic, TOPICS[1]);
    let t = x.log_time - 500_000_000;
    x.log_time = t;
    x.payload = block(t, 100.0, &[7.0; 100]);
    let rec = read(&build(&m)).unwrap();
    let f = rec
        .flags
        .iter()
        .find(|f| f.reason.contains("overlap"))
        .unwrap();
    assert!(
        f.reason
            .contains("block overlap of 0.500 s (50 samples delivered twice) in `axle2`"),
        "{}",
        f.reason
    );
    assert_eq!((f.t_start_s, f.t_end_s), (1.5, 2.0));
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("`axle2`: 50 sample(s) delivered twice")),
        "{:?}",
        rec.warnings
    );
    // The later copy is discarded, its remaining samples follow; axle2 is then 50 shorter than
    // the rest, so all are trimmed, with a warning.
    assert_eq!(rec.accel.axle2[200], 7.0);
    assert_eq!(rec.len(), 250);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("channels of different length at the end"))
    );
}

#[test]
fn non_monotonic_block_is_an_error() {
    let mut m = normal(3, 100, 100.0);
    let x = &mut m[10]; // frame1, block 2 -> put it before block 1
    let t = T0 + 500_000_000;
    x.log_time = t;
    x.payload = block(t, 100.0, &[1.0; 100]);
    let e = err(&build(&m));
    assert!(e.contains("channel `frame1`: time 0.500000 s is not after the previous 1.000000 s (non-monotonic time)"), "{e}");
}

#[test]
fn nan_and_inf_are_flagged() {
    let mut m = normal(2, 100, 100.0);
    m[1].payload = m[1].payload.replacen("[0.0,0.0,", "[NaN,Infinity,", 1);
    m[2].payload = m[2].payload.replacen("[0.0,", "[1e39,", 1);
    let rec = read(&build(&m)).unwrap();
    assert!(
        rec.accel.axle2[0].is_nan() && rec.accel.axle2[1].is_nan() && rec.accel.frame1[0].is_nan()
    );
    let reasons: Vec<_> = rec.flags.iter().map(|f| f.reason.as_str()).collect();
    assert_eq!(
        reasons,
        [
            "non-finite values (NaN/Inf) in `axle2`",
            "non-finite values (NaN/Inf) in `frame1`"
        ]
    );
}

#[test]
fn missing_channel_is_named() {
    let m: Vec<Msg> = normal(2, 100, 100.0)
        .into_iter()
        .filter(|m| m.topic != TOPICS[3])
        .collect();
    let e = err(&build(&m));
    assert!(e.contains("channel `frame2` (topic `/accel/frame2`) not found; present are topics `/accel/axle1`, `/accel/axle2`, `/accel/frame1`"), "{e}");
}

#[test]
fn no_acceleration_topics_lists_the_present_ones() {
    let m = vec![Msg {
        topic: "/imu".into(),
        log_time: T0,
        payload: "{}".into(),
    }];
    let e = err(&build(&m));
    assert!(e.starts_with("no acceleration channels found in bad.mcap: topics present are `/imu`; expected `/accel/axle1`"), "{e}");
}

#[test]
fn rate_mismatch_between_channels() {
    let mut m = normal(2, 100, 100.0);
    for x in m.iter_mut().filter(|x| x.topic == TOPICS[2]) {
        x.payload = x.payload.replace("\"rate_hz\":100.0", "\"rate_hz\":50.0");
    }
    let e = err(&build(&m));
    assert!(e.contains("channel `frame1`: sample rate 50 Hz at t = 0.000000 s, expected 100 Hz (the rate of `axle1`"), "{e}");
}

#[test]
fn rate_change_within_a_channel() {
    let mut m = normal(3, 100, 100.0);
    m[8].payload = m[8]
        .payload
        .replace("\"rate_hz\":100.0", "\"rate_hz\":200.0");
    let e = err(&build(&m));
    assert!(e.contains("channel `axle1`: sample rate 200 Hz at t = 2.000000 s, expected 100 Hz (the rate of its first block)"), "{e}");
}

#[test]
fn different_lengths_are_trimmed_with_a_warning() {
    let mut m = normal(2, 100, 100.0);
    m.push(Msg {
        topic: TOPICS[0].into(),
        log_time: T0 + 2_000_000_000,
        payload: block(T0 + 2_000_000_000, 100.0, &[5.0; 30]),
    });
    let rec = read(&build(&m)).unwrap();
    assert_eq!(rec.len(), 200);
    assert!(
        rec.warnings.iter().any(|w| w.contains(
            "`axle1` trimmed by 30 sample(s) (0.300 s) to the common length of 200 samples"
        )),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn wrong_schema_encoding() {
    let e = err(&build_with(&normal(1, 10, 100.0), "protobuf", "json", true));
    assert!(
        e.contains("topic `/accel/axle1`: schema encoding `protobuf`, expected `jsonschema`"),
        "{e}"
    );
}

#[test]
fn wrong_message_encoding() {
    let e = err(&build_with(
        &normal(1, 10, 100.0),
        "jsonschema",
        "cdr",
        false,
    ));
    assert!(
        e.contains("topic `/accel/axle1`: message encoding `cdr`, expected `json`"),
        "{e}"
    );
}

#[test]
fn string_in_values() {
    let mut m = normal(2, 10, 100.0);
    m[5].payload = m[5]
        .payload
        .replacen("0.0]", "\"abc\"]", 1)
        .replacen("1.0]", "\"abc\"]", 1);
    let e = err(&build(&m));
    assert!(e.contains("topic `/accel/axle2`, message at t = 0.100000 s: `values[9]` is a string (\"abc\"), expected a number"), "{e}");
}

#[test]
fn block_without_rate() {
    let mut m = normal(1, 10, 100.0);
    m[0].payload = format!("{{\"t0_ns\":{T0},\"values\":[1,2]}}");
    let e = err(&build(&m));
    assert!(
        e.contains("a block without `rate_hz`, expected `rate_hz` (Hz) with every block"),
        "{e}"
    );
}

fn written(with_summary: bool, chunked: bool) -> (Recording, Vec<u8>) {
    let n = 2048 * 3;
    let rec = Recording {
        source: "w".into(),
        sample_rate_hz: 2048.0,
        t0_abs_ns: T0,
        accel: bogieval::PerChannel::from_fn(|c| {
            (0..n).map(|i| (i % 97) as f32 + c.index() as f32).collect()
        }),
        ..Default::default()
    };
    let mut buf = Cursor::new(Vec::new());
    let opts = McapWriteOptions {
        chunked,
        with_summary,
        with_indexes: with_summary,
        chunk_size: 16 * 1024,
        compression: McapCompression::Zstd,
        ..Default::default()
    };
    imcap::write(&rec, &mut buf, &opts).unwrap();
    (rec, buf.into_inner())
}

#[test]
fn no_summary_reads_fully() {
    let (rec, bytes) = written(false, true);
    assert!(
        mcap::Summary::read(&bytes)
            .unwrap()
            .is_none_or(|s| s.chunk_indexes.is_empty())
    );
    let back = read(&bytes).unwrap();
    assert_eq!(back.accel.frame2, rec.accel.frame2);
    assert!(back.damage.is_none());
}

#[test]
fn cut_short_unchunked_file() {
    let (rec, bytes) = written(false, false);
    let cut = &bytes[..bytes.len() / 2 + 13];
    let back = read(cut).unwrap();
    assert!(!back.is_empty() && back.len() < rec.len());
    assert_eq!(&back.accel.axle1[..], &rec.accel.axle1[..back.len()]);
    let d = back.damage.unwrap();
    assert!(
        d.message.contains("ended in the middle of a record"),
        "{}",
        d.message
    );
    let e = imcap::read(cut, "cut.mcap", &Config::default().channels, true)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("cut.mcap: damaged or cut short at byte"),
        "{e}"
    );
}

#[test]
fn corrupt_chunk_stops_before_it() {
    let (rec, mut bytes) = written(true, true);
    // Spoil 64 bytes in the middle of the file: some chunk's compressed data is hit.
    let k = bytes.len() / 2;
    for b in &mut bytes[k..k + 64] {
        *b ^= 0x55;
    }
    let back = read(&bytes).unwrap();
    let d = back.damage.clone().expect("damage");
    assert!(back.len() < rec.len() && !back.is_empty(), "{}", back.len());
    assert_eq!(&back.accel.frame1[..], &rec.accel.frame1[..back.len()]);
    assert!(d.byte_offset as usize >= k / 2, "{d:?}");
}

#[test]
fn unit_g_converts() {
    let mut cfg = Config::default();
    cfg.channels.accel_unit = AccelUnit::G;
    let m = normal(2, 10, 100.0);
    let rec = imcap::read(&build(&m), "g.mcap", &cfg.channels, true).unwrap();
    assert_eq!(rec.accel.axle1[15], 9.80665f32);
}

#[test]
fn absurd_rate_is_refused() {
    let mut m = normal(1, 10, 100.0);
    m[0].payload = m[0]
        .payload
        .replace("\"rate_hz\":100.0", "\"rate_hz\":1e300");
    let e = err(&build(&m));
    assert!(
        e.contains("`rate_hz` is 1e300, expected a positive sample rate up to 100000 Hz"),
        "{e}"
    );
}

#[test]
fn one_sample_messages_with_ns_spacing_are_refused() {
    let m: Vec<Msg> = (0..100)
        .flat_map(|i| {
            TOPICS.map(|t| Msg {
                topic: t.into(),
                log_time: T0 + i,
                payload: format!("{{\"value\":{i}}}"),
            })
        })
        .collect();
    let e = err(&build(&m));
    assert!(e.contains("channel `axle1`: sample rate 1000000000 Hz at t = 0.000000 s, expected a positive rate up to 100000 Hz"), "{e}");
}
