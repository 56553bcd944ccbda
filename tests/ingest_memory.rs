//! The MCAP reader holds the f32 channels plus small buffers, not all decoded messages: the
//! peak heap while reading, measured by a counting allocator, stays near the size of the
//! channels and far below the JSON payload. The streaming read of a file of named signals
//! (through the assembler, channels at different rates included) holds what does not grow
//! with the file: its peak heap is the same for 2 min and for 8 min.

mod alloc_support;
mod signals_support;

use bogieval::ingest::assemble;
use bogieval::ingest::mcap::{self as imcap, McapWriteOptions};
use bogieval::{Config, PerChannel, Recording};
use std::io::Cursor;
use std::sync::atomic::Ordering;

use alloc_support::{NOW, PEAK};

/// The tests share the counters: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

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
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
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

/// Peak heap while streaming `seconds` of four channels (one of them at 5120 Hz, so it is
/// resampled) and a 10 Hz speed, in 0.5 s windows, into the streaming measurement.
fn streamed_peak(seconds: f64) -> usize {
    use signals_support::{Data, MemSignals};
    let mut f = MemSignals::new();
    for (k, rate) in [2048.0, 2048.0, 5120.0, 2048.0].into_iter().enumerate() {
        let n = (rate * seconds) as usize;
        let values = (0..n)
            .map(|i| ((i * (k + 7)) % 1999) as f64 * 0.013 - 12.0)
            .collect();
        f = f.with(
            ["axle1", "axle2", "frame1", "frame2"][k],
            None,
            Data::Uniform {
                t0_ns: 0,
                rate_hz: rate,
                values,
            },
        );
    }
    let n = (10.0 * seconds) as usize;
    f = f.with(
        "speed",
        None,
        Data::Stamped {
            t_ns: (0..n as i128).map(|i| i * 100_000_000).collect(),
            values: vec![117.0; n],
        },
    );
    let cfg = Config::default();
    let base = NOW.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let mut sink = bogieval::pipeline::Streamer::new(&cfg);
    let end = assemble::stream(&f, "m.sig", &cfg, false, &mut sink, &|| {}).unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    // Every sample but the resampled channel's filter span at the ends.
    assert!(
        (end.len as f64 - 2048.0 * seconds).abs() < 40.0,
        "{}",
        end.len
    );
    let m = sink.finish("m.sig".into(), end).unwrap();
    assert!(!m.sequences.is_empty());
    println!(
        "{seconds} s of signals streamed: peak heap {:.1} MB ({} sequences)",
        peak as f64 / 1e6,
        m.sequences.len()
    );
    peak
}

#[test]
fn streaming_a_file_of_signals_holds_no_more_for_a_longer_file() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let short = streamed_peak(120.0);
    let long = streamed_peak(480.0);
    // Four times the data; the whole recording would be 4 x 4 bytes x 2048 x 360 s = 12 MB
    // more. What may grow: the speed track and the results (kilobytes).
    assert!(
        long < short + (1 << 20),
        "peak {long} B for 8 min against {short} B for 2 min"
    );
}
