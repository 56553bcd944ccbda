//! The assembler's streaming read against the MCAP fast path on the same recording: wall time
//! and peak heap of "read + segment + measure every sequence" (what `bogieval sequences`
//! does), once through `ingest::mcap::stream` on the MCAP file's bytes, once through
//! `ingest::assemble::stream` on the in-memory test double of a format reader
//! (`tests/signals_support`) holding the same recording as named signals, delivered in 1 s
//! windows as a TDMS file's segments would be.
//!
//! `cargo bench --bench assemble -- FILE.mcap [--runs N]` (`benches/formats.sh` runs it on its
//! 1 h campaign). Without a file, a 10 min fixture is made in memory. The source data (the
//! file's bytes, the double's signals) is allocated before the measurement starts, so the
//! peak heap is what the read itself adds.

#[path = "../tests/alloc_support/mod.rs"]
mod alloc_support;
#[path = "../tests/signals_support/mod.rs"]
mod signals_support;

use bogieval::Config;
use bogieval::fixture::make::{WriteOptions, make_fixture};
use bogieval::fixture::{FixtureOptions, OutputFormat, SpeedProfile};
use bogieval::ingest::{ReadOptions, assemble, mcap as imcap, read_recording};
use bogieval::pipeline::{Measurement, Streamer};
use signals_support::{Delivery, MemSignals};
use std::time::Instant;

/// Run `f` and return its result, the wall time (s) and the heap it added at its peak (B).
fn measured<T>(f: impl FnOnce() -> T) -> (T, f64, usize) {
    let t = Instant::now();
    let (out, peak) = alloc_support::peak_added(f);
    (out, t.elapsed().as_secs_f64(), peak)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let mut runs = 3;
    let mut file = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--runs" => runs = it.next().and_then(|n| n.parse().ok()).expect("--runs N"),
            f => file = Some(f.to_string()),
        }
    }
    let cfg = Config::default();
    let (bytes, rec, name) = match &file {
        Some(f) => {
            let rec = read_recording(f.as_ref(), &cfg, &ReadOptions::default())
                .expect("a readable MCAP file");
            (std::fs::read(f).expect("the file"), rec, f.clone())
        }
        None => {
            let o = FixtureOptions {
                profile: SpeedProfile::parse("0-340:117,340-355:117>137,355-600:137").unwrap(),
                ..FixtureOptions::default()
            };
            let (bytes, _, g) = make_fixture(
                &cfg,
                &o,
                OutputFormat::Mcap,
                "bench.mcap",
                &WriteOptions::default(),
            )
            .unwrap();
            (bytes, g.recording, "10 min fixture (in memory)".to_string())
        }
    };
    let mut double = MemSignals::from_recording(
        &rec,
        ["axle1", "axle2", "frame1", "frame2", "speed_kmh"],
        [
            Some("m/s^2"),
            Some("m/s^2"),
            Some("m/s^2"),
            Some("m/s^2"),
            Some("km/h"),
        ],
        [1.0; 5],
        rec.t0_abs_ns as i128,
    );
    double.start_ns = Some(rec.t0_abs_ns as i128);
    double.delivery = Delivery::Windows {
        lengths_s: vec![1.0],
        max_piece: usize::MAX,
    };
    let secs = rec.duration_s();
    drop(rec);

    let mut rows = Vec::new();
    let mut results: Vec<Measurement> = Vec::new();
    for route in [
        "MCAP JSON blocks (ingest::mcap::stream)",
        "test double (ingest::assemble::stream)",
    ] {
        let (mut wall, mut heap) = (Vec::new(), 0usize);
        for _ in 0..runs {
            let (m, s, peak) = measured(|| {
                let mut st = Streamer::new(&cfg);
                let end = if route.starts_with("MCAP") {
                    imcap::stream(&bytes, &name, &cfg.channels, false, &mut st, &|_| {})
                        .expect("streams")
                } else {
                    assemble::stream(&double, &name, &cfg, false, &mut st, &|| {}).expect("streams")
                };
                st.finish(name.clone(), end).expect("a measurement")
            });
            wall.push(s);
            heap = heap.max(peak);
            results.push(m);
        }
        rows.push((route, median(wall), heap));
    }
    let (a, b) = (&results[0], &results[results.len() - 1]);
    assert_eq!(
        a.sequences.len(),
        b.sequences.len(),
        "both routes find the same sequences"
    );
    let mut worst: f64 = 0.0;
    for (x, y) in a.sequences.iter().zip(&b.sequences) {
        assert_eq!(x.t_start_s, y.t_start_s);
        for c in bogieval::CHANNELS {
            worst = worst.max((x.rms.get(c) - y.rms.get(c)).abs() / y.rms.get(c));
        }
    }
    println!(
        "recording: {name}, {secs:.0} s, 4 x {} Hz; {} sequences",
        a.sample_rate_hz,
        a.sequences.len()
    );
    println!();
    println!("| route | wall s (median of {runs}) | peak heap MB |");
    println!("|---|---:|---:|");
    for (route, s, heap) in &rows {
        println!("| {route} | {s:.2} | {:.1} |", *heap as f64 / 1e6);
    }
    println!();
    println!("largest relative RMS difference between the routes: {worst:.1e}");
}
