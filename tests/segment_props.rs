//! Properties of the segmentation on random speed profiles, GPS rates, GPS gaps and NaN
//! stretches: windows never overlap, are `sequence_s` long, lie inside the recording, have
//! their speed within the band (checked against a slow dense evaluation of the GPS track),
//! touch no NaN (nor do their contexts), and everything else is listed as rejected.

mod segment_support;

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::recording::SpeedSample;
use bogieval::segment::segment;
use proptest::prelude::*;
use segment_support::{busy, covered, knots_from, profile, recording};

const FS: f64 = 64.0;

/// Speed at `t` by walking the raw GPS samples; `None` where two neighbours are more than
/// `max_gap` apart (a GPS sample at the end of a gap still has its speed) or `t` is outside
/// the samples.
fn slow_speed(s: &[SpeedSample], t: f64, max_gap: f64) -> Option<f64> {
    for w in s.windows(2) {
        if w[0].t_s <= t && t <= w[1].t_s && w[1].t_s - w[0].t_s <= max_gap {
            let f = (t - w[0].t_s) / (w[1].t_s - w[0].t_s);
            return Some(w[0].speed_kmh + f * (w[1].speed_kmh - w[0].speed_kmh));
        }
    }
    None
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn sequences_are_sound_and_nothing_is_dropped_silently(
        v0 in 0.0f64..160.0,
        steps in prop::collection::vec((5.0f64..60.0, 0.0f64..160.0, any::<bool>()), 1..8),
        dur in 60.0f64..300.0,
        gps_hz in prop::sample::select(vec![1.0, 2.0, 5.0, 10.0]),
        gaps in prop::collection::vec((0.0f64..300.0, 1.0f64..10.0), 0..3),
        nans in prop::collection::vec((0.0f64..300.0, 0.01f64..2.0, 0usize..4), 0..3),
        band in 1.0f64..4.0,
    ) {
        let knots = knots_from(&steps, v0);
        let gap_list: Vec<(f64, f64)> = gaps.iter().map(|&(a, l)| (a, a + l)).collect();
        let mut rec = recording(FS, dur, profile(&knots), gps_hz, &gap_list, busy);
        let len = rec.len();
        for &(a, l, c) in &nans {
            let i0 = ((a * FS) as usize).min(len);
            let i1 = (((a + l) * FS) as usize).min(len);
            rec.accel.get_mut(CHANNELS[c])[i0..i1].fill(f32::NAN);
        }
        let mut cfg = Config::default();
        cfg.segmentation.speed_band_kmh = band;
        let g = cfg.segmentation.clone();
        let seg = segment(&rec, &cfg);
        prop_assert_eq!(seg.speed_track.dropped_jumps, 0);
        let n = (g.sequence_s * FS).round() as usize;
        let margin = (cfg.filter.margin_s * FS).round() as usize;
        for (k, s) in seg.sequences.iter().enumerate() {
            prop_assert_eq!(s.window.len(), n);
            prop_assert!((s.window.len() as f64 / FS - g.sequence_s).abs() <= 1.0 / FS);
            prop_assert!(s.window.end <= len);
            if k > 0 {
                prop_assert!(seg.sequences[k - 1].window.end <= s.window.start);
            }
            prop_assert!(s.context.start <= s.window.start && s.window.end <= s.context.end);
            prop_assert!(s.window.start - s.context.start <= margin);
            prop_assert!(s.context.end - s.window.end <= margin && s.context.end <= len);
            for c in CHANNELS {
                prop_assert!(rec.accel.get(c)[s.context.clone()].iter().all(|v| v.is_finite()));
            }
            // Slow reference: dense evaluation of the GPS track over the window.
            let (t0, t1) = (s.t_start_s, s.t_end_s);
            let m = 2000;
            let mut vals = Vec::with_capacity(m + 1);
            for j in 0..=m {
                let t = t0 + (t1 - t0) * j as f64 / m as f64;
                let v = slow_speed(&rec.speed, t, g.max_gps_gap_s);
                prop_assert!(v.is_some(), "no speed at {} inside sequence {:?}", t, s);
                vals.push(v.unwrap());
            }
            let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(hi - lo <= band + 1e-9, "spread {} > {}", hi - lo, band);
            prop_assert!(s.speed_spread_kmh <= band + 1e-9);
            prop_assert!(s.speed_spread_kmh >= hi - lo - 1e-9);
            let mean = (vals.iter().sum::<f64>() - 0.5 * (vals[0] + vals[m])) / m as f64;
            prop_assert!((mean - s.speed_kmh).abs() < 1e-3 * band.max(1.0), "{} vs {}", mean, s.speed_kmh);
            prop_assert!(s.speed_kmh >= g.min_speed_kmh);
        }
        let hole = covered(&seg, rec.duration_s(), 0.05, 1.0 / FS);
        prop_assert!(hole.is_none(), "t = {:?} neither used nor listed: {:#?}", hole, seg.rejected);
    }
}
