//! Model benches (DESIGN section 9 targets): one point of 100 frequency-domain realisations
//! (< 50 ms), a full Fig. 6 sweep (< 1 s), one 2000 m run at 50 km/h as a 2048 Hz time series
//! by exact discretisation (< 30 ms) and by RK4, and track synthesis with the peak search.

use bogieval::Config;
use bogieval::config::{Method, Quality, Scaling};
use bogieval::model::simulate::{simulate_run, spec_for};
use bogieval::model::{BogieSystem, SimRequest, Track, TrackMemo, simulate};
use criterion::{Criterion, criterion_group, criterion_main};
use rayon::prelude::*;
use std::hint::black_box;

fn req(speed: f64, q: Quality) -> SimRequest<'static> {
    SimRequest {
        speed_kmh: speed,
        quality: q,
        realizations: 100,
        seed: 0,
        method: Method::Freq,
        scaling: Scaling::Peak,
        filter: None,
        memo: None,
    }
}

fn benches(c: &mut Criterion) {
    let cfg = Config::default();
    c.bench_function("freq 117 km/h QN2 x 100 realisations", |b| {
        b.iter(|| simulate(&cfg, black_box(&req(117.0, Quality::QN2))).unwrap())
    });
    let points: Vec<(f64, Quality)> = (5..=14)
        .flat_map(|v| Quality::ALL.map(|q| (v as f64 * 10.0, q)))
        .collect();
    c.bench_function(
        "sweep 10 speeds x 2 levels x 100 realisations (freq)",
        |b| {
            b.iter(|| {
                points
                    .par_iter()
                    .map(|&(v, q)| simulate(&cfg, &req(v, q)).unwrap().mean.axle1)
                    .sum::<f64>()
            })
        },
    );
    c.bench_function(
        "sweep 10 speeds x 2 levels x 100 realisations (freq), tracks shared as `bogieval sweep` does",
        |b| {
            b.iter(|| {
                let memo = TrackMemo::new();
                points
                    .par_iter()
                    .map(|&(v, q)| {
                        let mut r = req(v, q);
                        r.memo = Some(&memo);
                        simulate(&cfg, &r).unwrap().mean.axle1
                    })
                    .sum::<f64>()
            })
        },
    );
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(&cfg, 50.0, Quality::QN2, Scaling::Peak).unwrap();
    c.bench_function("track synthesis + peak search (2000 m)", |b| {
        b.iter(|| Track::synthesize(&spec, black_box(7)).k_eta())
    });
    let track = Track::synthesize(&spec, 7);
    let mut g = c.benchmark_group("2000 m at 50 km/h, 2048 Hz output");
    g.sample_size(10);
    for internal in [16384.0, 2048.0] {
        let mut cfg_i = cfg.clone();
        cfg_i.simulation.internal_rate_hz = internal;
        g.bench_function(format!("exact, internal {internal} Hz"), |b| {
            b.iter(|| {
                simulate_run(&cfg_i, &sys, &track, 50.0, Method::Exact, 0.0)
                    .unwrap()
                    .out
                    .axle1
                    .len()
            })
        });
    }
    g.bench_function("rk4, step 1/16384 s", |b| {
        b.iter(|| {
            simulate_run(&cfg, &sys, &track, 50.0, Method::Rk4, 0.0)
                .unwrap()
                .out
                .axle1
                .len()
        })
    });
    g.finish();
}

criterion_group!(model, benches);
criterion_main!(model);
