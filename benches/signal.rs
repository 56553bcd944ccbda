//! Signal benches: the band-pass over 1 h of 4 channels at 2048 Hz, RMS, Welch on a 20 s
//! window, and `pipeline::measure` on a synthetic 1 h recording.
//!
//! Run: `cargo bench --bench signal` (add `-- filter` etc. to pick one).
//!
//! On a shared, loaded machine wall-clock figures mostly measure the neighbours. With
//! `BOGIEVAL_CPU_TIMES=1` the bench first prints the CPU time the working thread itself spent
//! (Linux `/proc/thread-self/schedstat`) on one single-threaded `segment`, `measure`, and 1 h
//! filter run, which contention inflates far less.

use bogieval::Config;
use bogieval::channel::{CHANNELS, PerChannel};
use bogieval::pipeline::measure;
use bogieval::recording::{Recording, SpeedSample};
use bogieval::signal::{Band, BandFilter, BandPass, rms, welch};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

const FS: f64 = 2048.0;
const HOUR: usize = 3600 * 2048;

fn signal(n: usize, seed: u64) -> Vec<f64> {
    // Tones plus a cheap LCG noise: deterministic, broadband.
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    (0..n)
        .map(|i| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let t = i as f64 / FS;
            (2.0 * PI * 1.3 * t).sin() + 0.4 * (2.0 * PI * 7.7 * t).sin() + noise
        })
        .collect()
}

/// 1 h at 2048 Hz: 117 and 137 km/h stretches of 5 min joined by 60 s ramps, GPS at 1 Hz.
fn hour_recording() -> Recording {
    let speed = |t: f64| {
        let cycle = t % 720.0;
        match cycle {
            c if c < 300.0 => 117.0,
            c if c < 360.0 => 117.0 + 20.0 * (c - 300.0) / 60.0,
            c if c < 660.0 => 137.0,
            c => 137.0 - 20.0 * (c - 660.0) / 60.0,
        }
    };
    let accel = PerChannel::from_fn(|c| {
        signal(HOUR, c.index() as u64)
            .into_iter()
            .map(|v| v as f32)
            .collect::<Vec<f32>>()
    });
    Recording {
        source: "bench-1h".into(),
        sample_rate_hz: FS,
        accel,
        speed: (0..=3600)
            .map(|k| SpeedSample {
                t_s: k as f64,
                speed_kmh: speed(k as f64),
            })
            .collect(),
        ..Recording::default()
    }
}

/// CPU time of the calling thread, ns (Linux), or `None`.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn cpu_time<T>(label: &str, f: impl FnOnce() -> T) -> T {
    let (a, t) = (thread_cpu_ns(), std::time::Instant::now());
    let r = f();
    if let (Some(a), Some(b)) = (a, thread_cpu_ns()) {
        println!(
            "cpu time {label}: {:.1} ms (wall {:.1} ms)",
            (b - a) as f64 / 1e6,
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    r
}

fn cpu_time_report(rec: &Recording, cfg: &Config, filter: &BandPass) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    pool.install(|| {
        cpu_time("segment 1 h", || bogieval::segment::segment(rec, cfg));
        cpu_time("measure 1 h (1 thread)", || measure(rec, cfg).unwrap());
        let mut x: Vec<f64> = rec.accel.axle1.iter().map(|&v| f64::from(v)).collect();
        cpu_time("filter 1 h, 1 channel", || filter.apply(&mut x, FS));
        let ch = CHANNELS.map(|c| rec.accel.get(c));
        let mut lanes: Vec<[f64; 4]> = (0..HOUR)
            .map(|i| std::array::from_fn(|k| f64::from(ch[k][i])))
            .collect();
        cpu_time("filter 1 h, 4 channels as lanes", || {
            filter.try_apply_lanes(&mut lanes, FS).unwrap()
        });
    });
}

fn benches(c: &mut Criterion) {
    let cfg = Config::default();
    let band = Band::for_speed(117.0, 3.0, 120.0);
    let filter = BandPass::new(band, &cfg.filter).unwrap();

    let mut g = c.benchmark_group("filter_1h_4ch");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.throughput(Throughput::Elements(4 * HOUR as u64));
    let mut chans: Vec<Vec<f64>> = (0..4).map(|k| signal(HOUR, k)).collect();
    g.bench_function("butterworth_1_thread", |b| {
        b.iter(|| {
            for x in chans.iter_mut() {
                filter.apply(black_box(x), FS);
            }
        })
    });
    g.bench_function("butterworth_rayon", |b| {
        b.iter(|| {
            chans
                .par_iter_mut()
                .for_each(|x| filter.apply(black_box(x), FS))
        })
    });
    let mut lanes: Vec<[f64; 4]> = (0..HOUR)
        .map(|i| std::array::from_fn(|k| chans[k][i]))
        .collect();
    drop(chans);
    g.bench_function("butterworth_4_lanes_1_thread", |b| {
        b.iter(|| filter.try_apply_lanes(black_box(&mut lanes), FS).unwrap())
    });
    g.finish();
    drop(lanes);

    let window = signal(20 * 2048, 9);
    let mut g = c.benchmark_group("window_20s");
    g.bench_function("rms", |b| b.iter(|| rms(black_box(&window))));
    g.bench_function("welch_nfft8192", |b| {
        b.iter(|| welch(black_box(&window), FS, 8192, 0.5).unwrap())
    });
    let mut ctx = signal(30 * 2048, 10);
    g.bench_function("butterworth_30s_context", |b| {
        b.iter(|| filter.apply(black_box(&mut ctx), FS))
    });
    g.finish();

    let rec = hour_recording();
    if std::env::var_os("BOGIEVAL_CPU_TIMES").is_some() {
        cpu_time_report(&rec, &cfg, &filter);
    }
    let n_seq = measure(&rec, &cfg).unwrap().sequences.len();
    println!(
        "measure bench: {n_seq} sequences in 1 h ({} channels)",
        CHANNELS.len()
    );
    let mut g = c.benchmark_group("measure_1h");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("measure", |b| {
        b.iter(|| measure(black_box(&rec), &cfg).unwrap())
    });
    g.finish();
}

criterion_group!(signal_benches, benches);
criterion_main!(signal_benches);
