//! Fixture benches: what a minute of synthetic campaign costs, stage by stage (route
//! synthesis, track read-out at the internal rate, the whole generation with the exact solver,
//! and the truth measurement), so `bogieval fixture` stays quick enough for long bench
//! campaigns.

use bogieval::Config;
use bogieval::fixture::generate::{axle_inputs, generate};
use bogieval::fixture::make::{WriteOptions, encode, measure_truth};
use bogieval::fixture::sections::build_route;
use bogieval::fixture::{FixtureOptions, OutputFormat, SpeedProfile};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let cfg = Config::default();
    let opts = FixtureOptions {
        profile: SpeedProfile::parse("0-60:137").unwrap(),
        ..FixtureOptions::default()
    };
    let length = opts.profile.length_m();
    let mut g = c.benchmark_group("fixture, 60 s at 137 km/h");
    g.sample_size(10);
    g.bench_function("route (2 sections of 2000 m, 1 cm grid)", |b| {
        b.iter(|| build_route(&cfg, black_box(&opts), length).unwrap())
    });
    let built = build_route(&cfg, &opts, length).unwrap();
    let n = (60.0 * cfg.simulation.internal_rate_hz) as usize + 1;
    g.bench_function("axle inputs at 16384 Hz", |b| {
        b.iter(|| {
            axle_inputs(
                black_box(&opts),
                &built,
                2.5,
                cfg.simulation.internal_rate_hz,
                n,
            )
        })
    });
    g.bench_function("generate (route, inputs, exact solver, effects)", |b| {
        b.iter(|| generate(&cfg, black_box(&opts), "b.mcap").unwrap())
    });
    let made = generate(&cfg, &opts, "b.mcap").unwrap();
    g.bench_function("truth (pipeline::measure on the clean recording)", |b| {
        b.iter(|| measure_truth(&cfg, black_box(&made)).unwrap())
    });
    g.bench_function("encode MCAP", |b| {
        b.iter(|| {
            encode(
                black_box(&made.recording),
                OutputFormat::Mcap,
                &cfg,
                &WriteOptions::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(fixture, benches);
criterion_main!(fixture);
