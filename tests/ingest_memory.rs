//! The MCAP reader holds the f32 channels plus small buffers, not all decoded messages: the
//! peak heap while reading, measured by a counting allocator, stays near the size of the
//! channels and far below the JSON payload.

use bogieval::ingest::mcap::{self as imcap, McapWriteOptions};
use bogieval::{Config, PerChannel, Recording};
use std::io::Cursor;
use std::sync::atomic::Ordering;

#[path = "support/counting.rs"]
mod counting;
use counting::{NOW, PEAK};

/// (channel bytes, JSON payload bytes, peak heap while reading) for a recording of `seconds`.
fn measure(seconds: f64) -> (usize, usize, usize) {
    let rate = 2048.0;
    let n = (rate * seconds) as usize;
    let rec = Recording {
        source: "m".into(),
        sample_rate_hz: rate,
        t0_abs_ns: 1,
        accel: PerChannel::from_fn(|c| {
            (0..n)
                .map(|i| ((i * (c.index() + 7)) % 1999) as f32 * 0.013 - 12.0)
                .collect()
        }),
        ..Default::default()
    };
    let mut buf = Cursor::new(Vec::new());
    imcap::write(&rec, &mut buf, &McapWriteOptions::default()).unwrap();
    let bytes = buf.into_inner();
    drop(rec);
    let payload: usize = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().data.len())
        .sum();
    let channels = n * 4 * 4;
    let base = NOW.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let back = imcap::read(&bytes, "m.mcap", &Config::default().channels, true).unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    assert_eq!(back.len(), n);
    println!(
        "{seconds} s: channels {:.1} MB, JSON payload {:.1} MB, file {:.1} MB, peak heap while reading {:.1} MB",
        channels as f64 / 1e6,
        payload as f64 / 1e6,
        bytes.len() as f64 / 1e6,
        peak as f64 / 1e6
    );
    // The channels (grown by quarters: under 25% spare) plus two 4 MB batches, the parsed
    // batch and the decompression buffers.
    assert!(
        peak < channels + channels / 4 + (16 << 20),
        "peak {peak} B for {channels} B of channels"
    );
    (channels, payload, peak)
}

#[test]
fn reader_memory_is_bounded_by_the_channels() {
    let (c1, p1, m1) = measure(120.0);
    let (c2, p2, m2) = measure(480.0);
    // What grows with the recording is the channels, not the payload.
    let (dc, dp, dm) = (c2 - c1, p2 - p1, m2.saturating_sub(m1));
    // (Spare capacity is under 25% of a channel at either length, hence the 1.5.)
    assert!(
        dm < dc + dc / 2,
        "peak grew {dm} B for {dc} B more channels"
    );
    assert!(dm < dp * 2 / 3, "peak grew {dm} B for {dp} B more payload");
}
