//! Rendering and writing a paper-sized report: 25 + 20 + 2 sequences, 200-point simulated
//! curves and PSDs, a 13 000-point speed profile (10 Hz GPS over 1300 s).
//!
//! `cargo bench --bench report`

#[path = "../tests/report_common/mod.rs"]
mod report_common;

use bogieval::report::{standard_formats, write_reports};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut r = report_common::build_report(25, 20, 200);
    // A denser speed profile, as a real GPS gives.
    let p = &mut r.plots.speed_profiles[0];
    let n = 13_000;
    p.t_s = (0..n).map(|i| i as f64 * 0.1).collect();
    p.speed_kmh = p
        .t_s
        .iter()
        .map(|t| 117.0 + 20.0 * (t / 1300.0) + 0.3 * (t / 7.0).sin())
        .collect();

    let formats = standard_formats();
    let mut g = c.benchmark_group("report");
    for f in &formats {
        g.bench_function(f.name(), |b| {
            b.iter(|| black_box(f.render(black_box(&r)).unwrap()))
        });
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("paper");
    g.bench_function("write_reports (all formats, fsync, swap)", |b| {
        b.iter(|| black_box(write_reports(&dir, &r, None).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
