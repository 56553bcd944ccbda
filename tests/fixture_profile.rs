//! The speed-schedule parser: good specs, and bad ones with errors that say which segment and
//! what was expected.

use bogieval::fixture::{ProfileError, SpeedProfile};
use proptest::prelude::*;

fn err(spec: &str) -> String {
    SpeedProfile::parse(spec).unwrap_err().to_string()
}

#[test]
fn the_issue_example_parses() {
    let p = SpeedProfile::parse("0-60:0>117,60-560:117,560-600:117>137,600-1000:137").unwrap();
    assert_eq!(p.segments().len(), 4);
    assert_eq!(p.duration_s(), 1000.0);
    let st = p.constant_stretches();
    assert_eq!(st.len(), 2);
    assert_eq!(
        (st[0].t0_s, st[0].t1_s, st[0].speed_kmh),
        (60.0, 560.0, 117.0)
    );
    assert_eq!(
        (st[1].t0_s, st[1].t1_s, st[1].speed_kmh),
        (600.0, 1000.0, 137.0)
    );
    assert_eq!(p.speed_kmh(580.0), 127.0);
}

#[test]
fn whitespace_and_decimals_are_accepted() {
    let p = SpeedProfile::parse(" 0-12.5 : 80 , 12.5-20:80 > 90.5 ").unwrap();
    assert_eq!(p.duration_s(), 20.0);
    assert_eq!(p.speed_kmh(20.0), 90.5);
    assert_eq!(p.to_string(), "0-12.5:80,12.5-20:80>90.5");
}

#[test]
fn standing_still_is_allowed() {
    let p = SpeedProfile::parse("0-10:0,10-30:0>72,30-40:72>0").unwrap();
    // 20 s ramp to 20 m/s: 200 m; 10 s down: 100 m.
    assert!((p.length_m() - 300.0).abs() < 1e-9);
}

#[test]
fn bad_specs_name_the_segment_and_the_fix() {
    assert_eq!(SpeedProfile::parse("").unwrap_err(), ProfileError::Empty);
    assert_eq!(SpeedProfile::parse(" , ").unwrap_err(), ProfileError::Empty);

    let e = err("0-60:117,70-100:117");
    assert!(
        e.contains("segment 2") && e.contains("gap") && e.contains("60"),
        "{e}"
    );

    let e = err("0-60:117,50-100:117");
    assert!(
        e.contains("segment 2") && e.contains("overlap") && e.contains("50"),
        "{e}"
    );

    let e = err("5-60:117");
    assert!(e.contains("segment 1") && e.contains("start at 0"), "{e}");

    let e = err("0-60:117,60-100:137");
    assert!(
        e.contains("segment 2") && e.contains("jumps") && e.contains("117>137"),
        "{e}"
    );

    let e = err("0-60");
    assert!(
        e.contains("segment 1") && e.contains("START-END:SPEED"),
        "{e}"
    );

    let e = err("0-60:fast");
    assert!(
        e.contains("speed `fast`") && e.contains("not a number"),
        "{e}"
    );

    let e = err("60:117");
    assert!(e.contains("START-END"), "{e}");

    let e = err("0-60:117,60-40:117");
    assert!(
        e.contains("segment 2") && e.contains("after start time"),
        "{e}"
    );

    let e = err("0-60:117,,60-70:117");
    assert!(
        e.contains("segment 2") && e.contains("empty segment"),
        "{e}"
    );

    let e = err("0-60:117,");
    assert!(
        e.contains("segment 2") && e.contains("trailing comma"),
        "{e}"
    );

    let e = err("0-60:500");
    assert!(e.contains("above 400"), "{e}");

    let e = err("0-60:-5");
    assert!(e.contains("segment 1"), "{e}");

    let e = err("0-inf:117");
    assert!(e.contains("finite"), "{e}");

    let e = err("0-60:117>");
    assert!(e.contains("speed ``"), "{e}");
}

proptest! {
    /// Any well-formed schedule parses, prints back to itself and has the integral of its
    /// speed as its length.
    #[test]
    fn well_formed_schedules_round_trip(
        steps in prop::collection::vec((1u32..200, 0u32..300, any::<bool>()), 1..8)
    ) {
        let mut spec = String::new();
        let mut t = 0u32;
        let mut v = steps[0].1;
        let mut expected_m = 0.0;
        for (i, &(dt, v_next, ramp)) in steps.iter().enumerate() {
            if i > 0 {
                spec.push(',');
            }
            let v1 = if ramp { v_next } else { v };
            if v1 == v {
                spec.push_str(&format!("{}-{}:{}", t, t + dt, v));
            } else {
                spec.push_str(&format!("{}-{}:{}>{}", t, t + dt, v, v1));
            }
            expected_m += 0.5 * (v + v1) as f64 * dt as f64 / 3.6;
            t += dt;
            v = v1;
        }
        let p = SpeedProfile::parse(&spec).unwrap();
        prop_assert_eq!(p.to_string(), spec);
        prop_assert!((p.length_m() - expected_m).abs() < 1e-6 * (1.0 + expected_m));
        prop_assert_eq!(p.duration_s(), t as f64);
        // Position never decreases.
        let xs = p.positions_m(4.0, (t * 4) as usize + 1);
        prop_assert!(xs.windows(2).all(|w| w[1] >= w[0]));
    }
}
