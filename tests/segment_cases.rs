//! Segmentation on synthetic recordings with known answers: a two-speed run with a ramp, a GPS
//! gap, a NaN stretch and clipping; low speed; GPS glitches; no GPS; flags and flat lines.

mod segment_support;

use bogieval::Config;
use bogieval::channel::Channel;
use bogieval::recording::{Flag, SpeedSample};
use bogieval::segment::{RejectKind, segment};
use segment_support::{busy, covered, profile, recording};

const FS: f64 = 256.0;

fn at(t: f64) -> usize {
    (t * FS).round() as usize
}

#[test]
fn two_speeds_gap_nan_and_clipping() {
    let knots = [(0.0, 117.0), (60.0, 117.0), (90.0, 137.0), (200.0, 137.0)];
    let mut rec = recording(FS, 200.0, profile(&knots), 1.0, &[(150.0, 156.0)], busy);
    rec.accel.axle2[at(100.0)..at(100.5)].fill(f32::NAN);
    rec.accel.frame1[43520..43523].fill(600.0);
    let cfg = Config::default();
    let seg = segment(&rec, &cfg);

    let starts: Vec<usize> = seg.sequences.iter().map(|s| s.window.start).collect();
    assert_eq!(
        starts,
        vec![0, at(20.0), at(40.0), at(100.5), at(120.5), 43523],
        "{:#?}",
        seg.rejected
    );
    for (k, s) in seg.sequences.iter().enumerate() {
        assert_eq!(s.index, k + 1);
        assert_eq!(s.window.len(), at(20.0));
        let want = if k < 3 { 117.0 } else { 137.0 };
        assert!(
            (s.speed_kmh - want).abs() < 1e-9 && s.speed_spread_kmh < 1e-9,
            "{s:?}"
        );
        assert!((s.t_end_s - s.t_start_s - 20.0).abs() < 1e-9);
    }
    // Contexts: 5 s each side, clipped by the recording's start and by the bad stretches.
    let ctx: Vec<_> = seg.sequences.iter().map(|s| s.context.clone()).collect();
    assert_eq!(ctx[0], 0..at(25.0));
    assert_eq!(ctx[1], at(15.0)..at(45.0));
    assert_eq!(ctx[3], at(100.5)..at(125.5));
    assert_eq!(ctx[5], 43523..43523 + at(25.0));

    let kinds: Vec<(RejectKind, f64, f64)> = seg
        .rejected
        .iter()
        .map(|r| (r.kind, r.t_start_s, r.t_end_s))
        .collect();
    let step_s = (0.1 * FS).round() / FS; // the scan's step in samples, as time
    // The first window to pass starts where the ramp is within 2 km/h of its end: t >= 87 s.
    let ramp_end = 60.0 + ((27.0 / step_s).ceil()) * step_s;
    let expected = [
        (RejectKind::Speed, 60.0, ramp_end),
        (RejectKind::Data, ramp_end, ramp_end + 20.0),
        (RejectKind::TooShort, 140.5, 150.0),
        (RejectKind::NoSpeed, 150.0, 156.0),
        (RejectKind::Data, 156.0, 176.0),
        (RejectKind::TooShort, 43523.0 / FS + 20.0, 200.0),
    ];
    assert_eq!(kinds.len(), expected.len(), "{:#?}", seg.rejected);
    for (got, want) in kinds.iter().zip(&expected) {
        assert_eq!(got.0, want.0);
        assert!(
            (got.1 - want.1).abs() < 1e-9 && (got.2 - want.2).abs() < 1e-9,
            "{got:?} vs {want:?}"
        );
    }
    let r = &seg.rejected;
    assert!(r[0].reason.contains("speed not constant") && r[0].reason.contains("117.0-137.0 km/h"));
    assert!(
        r[0].reason
            .contains("`segmentation.speed_band_kmh` = 2 km/h"),
        "{}",
        r[0].reason
    );
    assert!(
        r[1].reason.contains("window at t = 87.0 s")
            && r[1].reason.contains("axle2: 0.500 s of NaN")
    );
    assert!(
        r[3].reason.contains("GPS gap of 6.0 s")
            && r[3].reason.contains("`segmentation.max_gps_gap_s` = 3 s")
    );
    assert!(
        r[4].reason.contains("frame1: clipping") && r[4].reason.contains("600.0 m/s^2"),
        "{}",
        r[4].reason
    );
    assert!(r[2].reason.contains("9.5 s left"), "{}", r[2].reason);
    assert_eq!(covered(&seg, 200.0, 0.05, 1.0 / FS), None);
    assert!(seg.warnings.is_empty(), "{:?}", seg.warnings);
    assert_eq!(seg.speed_track.pieces.len(), 2);
}

#[test]
fn slow_running_is_one_entry_with_the_limit() {
    // 0-100 s at 20 km/h, then 100-140 s at 80.
    let knots = [(0.0, 20.0), (100.0, 20.0), (100.5, 80.0), (140.0, 80.0)];
    let rec = recording(FS, 140.0, profile(&knots), 2.0, &[], busy);
    let seg = segment(&rec, &Config::default());
    // Speed changes 60 km/h in 0.5 s: 33 m/s^2, so the GPS samples inside the step are
    // impossible jumps; the step itself is sampled at 100.0 and 100.5 (one interval).
    assert_eq!(seg.sequences.len(), 1, "{:#?}", seg.rejected);
    assert!((seg.sequences[0].speed_kmh - 80.0).abs() < 1e-9);
    let speed: Vec<_> = seg
        .rejected
        .iter()
        .filter(|r| r.kind == RejectKind::Speed)
        .collect();
    assert_eq!(speed.len(), 1, "{:#?}", seg.rejected);
    assert!(
        speed[0]
            .reason
            .contains("below `segmentation.min_speed_kmh` = 30 km/h"),
        "{}",
        speed[0].reason
    );
    assert_eq!(speed[0].t_start_s, 0.0);
    assert_eq!(covered(&seg, 140.0, 0.05, 1.0 / FS), None);
}

#[test]
fn gps_glitches_are_dropped_and_counted() {
    let mut rec = recording(FS, 60.0, |_| 100.0, 1.0, &[], busy);
    rec.speed[10].speed_kmh = 180.0;
    rec.speed[33].speed_kmh = 0.0;
    rec.speed.push(SpeedSample {
        t_s: 61.0,
        speed_kmh: f64::NAN,
    });
    let seg = segment(&rec, &Config::default());
    assert_eq!(seg.sequences.len(), 3);
    assert!(
        seg.sequences
            .iter()
            .all(|s| (s.speed_kmh - 100.0).abs() < 1e-9)
    );
    assert_eq!(seg.speed_track.dropped_jumps, 2);
    assert_eq!(seg.speed_track.dropped_invalid, 1);
    let w = seg.warnings.join("\n");
    assert!(
        w.contains("2 GPS speed sample(s) as impossible jumps") && w.contains("t = 10.0 s"),
        "{w}"
    );
    assert!(w.contains("`segmentation.max_speed_jump_mps2`"));
}

#[test]
fn no_gps_means_no_sequences_and_says_so() {
    let mut rec = recording(FS, 30.0, |_| 100.0, 1.0, &[], busy);
    rec.speed.clear();
    let seg = segment(&rec, &Config::default());
    assert!(seg.sequences.is_empty());
    assert_eq!(seg.rejected.len(), 1);
    assert_eq!(seg.rejected[0].kind, RejectKind::NoSpeed);
    assert!(seg.rejected[0].reason.contains("--gps"));
    assert_eq!(
        (seg.rejected[0].t_start_s, seg.rejected[0].t_end_s),
        (0.0, 30.0)
    );
}

#[test]
fn late_gps_start_is_listed() {
    let rec = recording(FS, 50.0, |_| 100.0, 1.0, &[(-1.0, 7.5)], busy);
    let seg = segment(&rec, &Config::default());
    assert_eq!(seg.rejected[0].kind, RejectKind::NoSpeed);
    assert!(seg.rejected[0].reason.contains("before t = 8.0 s"));
    assert_eq!(seg.sequences[0].window.start, at(8.0));
    // The context reaches back before the GPS starts: the data is there.
    assert_eq!(seg.sequences[0].context.start, at(3.0));
}

#[test]
fn flags_and_flat_lines_are_rejected_with_their_reason() {
    let mut rec = recording(FS, 100.0, |_| 120.0, 1.0, &[], busy);
    rec.flags.push(Flag {
        t_start_s: 10.0,
        t_end_s: 12.0,
        channel: None,
        reason: "block gap of 2.000 s".into(),
    });
    rec.accel.frame2[at(50.0)..at(51.0)].fill(0.0);
    let seg = segment(&rec, &Config::default());
    let data: Vec<_> = seg
        .rejected
        .iter()
        .filter(|r| r.kind == RejectKind::Data)
        .collect();
    assert_eq!(data.len(), 2, "{:#?}", seg.rejected);
    assert!(
        data[0]
            .reason
            .contains("block gap of 2.000 s on all channels")
    );
    assert!(data[1].reason.contains("frame2: flat line") && data[1].reason.contains("1.00 s"));
    assert!(
        data[1]
            .reason
            .contains("`segmentation.flat_line_s` = 0.5 s")
    );
    // No sequence window or context touches either stretch.
    for s in &seg.sequences {
        for bad in [at(10.0)..at(12.0), at(50.0)..at(51.0)] {
            assert!(
                s.context.end <= bad.start || s.context.start >= bad.end,
                "{s:?}"
            );
        }
    }
    assert_eq!(covered(&seg, 100.0, 0.05, 1.0 / FS), None);
    // A quiet but live channel is not a flat line.
    let quiet = recording(FS, 30.0, |_| 120.0, 1.0, &[], |c, t| 1e-3 * busy(c, t));
    assert_eq!(segment(&quiet, &Config::default()).sequences.len(), 1);
    let _ = Channel::Axle1;
}

#[test]
fn thresholds_come_from_the_config() {
    // 117 km/h with a 3 km/h wobble: refused at the default 2 km/h band, accepted at 4.
    let rec = recording(
        FS,
        65.0,
        |t| 117.0 + 1.5 * (2.0 * std::f64::consts::PI * t / 10.0).sin(),
        2.0,
        &[],
        busy,
    );
    let mut cfg = Config::default();
    assert!(segment(&rec, &cfg).sequences.is_empty());
    cfg.segmentation.speed_band_kmh = 4.0;
    let seg = segment(&rec, &cfg);
    assert_eq!(seg.sequences.len(), 3);
    assert!(
        seg.sequences
            .iter()
            .all(|s| s.speed_spread_kmh <= 4.0 && s.speed_spread_kmh > 2.9)
    );
    cfg.segmentation.sequence_s = 30.0;
    cfg.filter.margin_s = 2.0;
    let seg = segment(&rec, &cfg);
    assert_eq!(seg.sequences.len(), 2);
    assert_eq!(seg.sequences[1].context, at(28.0)..at(62.0));
}

#[test]
fn unusable_recordings_do_not_panic() {
    let mut rec = recording(FS, 30.0, |_| 100.0, 1.0, &[], busy);
    rec.accel.frame1.truncate(100);
    let seg = segment(&rec, &Config::default());
    assert!(seg.warnings.iter().any(|w| w.contains("different lengths")));
    assert!(seg.sequences.is_empty());
    rec.sample_rate_hz = 0.0;
    let seg = segment(&rec, &Config::default());
    assert!(seg.warnings.iter().any(|w| w.contains("sample rate 0 Hz")));
}
