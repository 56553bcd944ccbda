//! The route: per-section peak scaling and joins without a step.

use bogieval::Config;
use bogieval::config::Quality;
use bogieval::fixture::sections::build_route;
use bogieval::fixture::{FixtureOptions, SpeedProfile};

fn route_for(
    quality: Quality,
    scale: f64,
    seed: u64,
    length_m: f64,
) -> bogieval::fixture::sections::BuiltRoute {
    let cfg = Config::default();
    let opts = FixtureOptions {
        profile: SpeedProfile::parse("0-300:137").unwrap(),
        quality,
        quality_scale: scale,
        seed,
        ..FixtureOptions::default()
    };
    build_route(&cfg, &opts, length_m).unwrap()
}

#[test]
fn every_section_peaks_at_eta_adm_times_the_scale() {
    for (q, scale, eta_adm) in [
        (Quality::QN2, 1.0, 10.0),
        (Quality::QN1, 1.0, 6.0),
        (Quality::QN2, 1.5, 10.0),
    ] {
        let b = route_for(q, scale, 11, 7000.0);
        assert_eq!(b.sections.len(), 4);
        let join = 50.0;
        for s in &b.sections {
            assert_eq!(s.eta_adm_mm, eta_adm);
            assert!(
                (s.peak_mm - eta_adm * scale).abs() < 1e-9 * eta_adm,
                "{s:?}"
            );
            // Check on the route itself where the section's peak is not in a join: the route
            // reaches the peak there and nowhere in the section's own part goes above it.
            let in_join = s.index > 0 && s.peak_x_m < s.x_start_m + join;
            if !in_join {
                let at = b.route.eval(s.peak_x_m).abs() * 1e3;
                assert!(
                    (at - s.peak_mm).abs() < 1e-3 * s.peak_mm,
                    "{at} vs {}",
                    s.peak_mm
                );
                let i0 =
                    ((s.x_start_m + if s.index > 0 { join } else { 0.0 }) / b.route.dx_m) as usize;
                let i1 = (s.x_end_m / b.route.dx_m) as usize;
                let grid_max = b.route.eta_m[i0..i1]
                    .iter()
                    .fold(0.0f64, |m, e| m.max(e.abs()))
                    * 1e3;
                assert!(
                    grid_max <= s.peak_mm * (1.0 + 1e-9) && grid_max > 0.999 * s.peak_mm,
                    "{grid_max} {}",
                    s.peak_mm
                );
            }
        }
        // Sections differ (own seeds), so their sigmas are not all equal... but their peaks are.
        let seeds: std::collections::BTreeSet<u64> = b.sections.iter().map(|s| s.seed).collect();
        assert_eq!(seeds.len(), b.sections.len());
    }
}

#[test]
fn sections_join_without_a_step() {
    let b = route_for(Quality::QN2, 1.0, 5, 9000.0);
    let r = &b.route;
    let dx = r.dx_m;
    let slope: Vec<f64> = r.eta_m.windows(2).map(|w| (w[1] - w[0]) / dx).collect();
    let n_per = (2000.0 / dx).round() as usize;
    let n_join = (50.0 / dx).round() as usize;
    let mut join_max: f64 = 0.0;
    let mut else_max: f64 = 0.0;
    let mut boundary_max: f64 = 0.0;
    for (i, s) in slope.iter().enumerate() {
        let k = i / n_per;
        let within = i % n_per;
        if k > 0 && within < n_join {
            join_max = join_max.max(s.abs());
        } else if i > n_per / 10 {
            // Leave out the fade-in at the route start.
            else_max = else_max.max(s.abs());
        }
        if k > 0 && (within <= 1 || within + 1 >= n_per) {
            boundary_max = boundary_max.max(s.abs());
        }
    }
    println!(
        "max slope: joins {join_max:.3e}, elsewhere {else_max:.3e}, at the boundaries {boundary_max:.3e} m/m"
    );
    assert!(else_max > 0.0);
    assert!(
        join_max <= 1.2 * else_max,
        "joins {join_max} elsewhere {else_max}"
    );
    assert!(boundary_max <= else_max);
    // Second differences at the boundaries are no larger than elsewhere (no kink).
    let curv = |i: usize| (r.eta_m[i + 1] - 2.0 * r.eta_m[i] + r.eta_m[i - 1]).abs() / (dx * dx);
    let curv_else = (n_per / 10..n_per).map(curv).fold(0.0, f64::max);
    for k in 1..b.sections.len() {
        let i = k * n_per;
        assert!(
            curv(i) <= curv_else,
            "kink at section {k}: {} vs {curv_else}",
            curv(i)
        );
    }
}

#[test]
fn joins_keep_the_variance() {
    // 80 joins: the mean square of eta over the 50 m cross-fades against the mean of the two
    // neighbouring sections' mean squares. A constant-power fade keeps it (ratio 1); a plain
    // linear fade of two independent draws would give 2/3. Over 80 joins of 50 m the estimate
    // scatters by about 4 % (seeds 1, 2, 3, 77: 1.013, 1.041, 0.979, 1.071).
    let b = route_for(Quality::QN2, 1.0, 77, 80.5 * 2000.0);
    let r = &b.route;
    let n_per = (2000.0 / r.dx_m).round() as usize;
    let n_join = (50.0 / r.dx_m).round() as usize;
    let ms = |a: &[f64]| a.iter().map(|e| e * e).sum::<f64>() / a.len() as f64;
    let (mut join, mut around) = (0.0, 0.0);
    for k in 1..b.sections.len() - 1 {
        let i = k * n_per;
        join += ms(&r.eta_m[i..i + n_join]);
        let prev = ms(&r.eta_m[i - n_per + n_join..i]);
        let next = ms(&r.eta_m[i + n_join..i + n_per]);
        around += 0.5 * (prev + next);
    }
    let ratio = join / around;
    println!("mean square in the joins / around them: {ratio:.3}");
    assert!((0.88..1.12).contains(&ratio), "{ratio}");
}

#[test]
fn the_uic_class_follows_the_speed_class_rule() {
    // Default rule: the vehicle's top speed (140 km/h, class 120-160, QN2 peak 10 mm) whatever
    // the run speed; under `run` each section takes the highest speed scheduled on it.
    let mut cfg = Config::default();
    let opts = FixtureOptions {
        profile: SpeedProfile::parse("0-110:70,110-140:70>110,140-200:110").unwrap(),
        ..FixtureOptions::default()
    };
    let length = opts.profile.length_m();
    let b = build_route(&cfg, &opts, length).unwrap();
    assert!(
        b.sections
            .iter()
            .all(|s| s.eta_adm_mm == 10.0 && s.class_speed_kmh == 140.0)
    );
    cfg.track.speed_class = bogieval::config::SpeedClassRule::Run;
    let b = build_route(&cfg, &opts, length).unwrap();
    // 110 s at 70 km/h is 2139 m: section 0 sees only 70 km/h (class <= 80, 16 mm), section 1
    // the ramp to 110 km/h (class 80-120, 12 mm).
    assert_eq!(b.sections[0].class_speed_kmh, 70.0);
    assert_eq!(b.sections[0].eta_adm_mm, 16.0);
    assert!((b.sections[0].peak_mm - 16.0).abs() < 1e-9);
    assert_eq!(b.sections[1].class_speed_kmh, 110.0);
    assert_eq!(b.sections[1].eta_adm_mm, 12.0);
}
