//! The streaming segmenter against the one-push segmentation: on random speed profiles with
//! GPS gaps and glitches, NaN stretches, clipping, flat lines and reader flags, pushing the data
//! in random pieces (with an advance after each) gives exactly the segmentation of one push,
//! and no sequence handed out needs a sample from before an earlier `keep_from` (so a reader
//! that drops those samples loses nothing).

mod segment_support;

use bogieval::Config;
use bogieval::channel::{CHANNELS, PerChannel};
use bogieval::recording::{Flag, Recording, SpeedSample};
use bogieval::segment::{Segmenter, segment};
use proptest::prelude::*;
use segment_support::{busy, knots_from, profile, recording};

const FS: f64 = 64.0;

/// Damage of one kind on one channel: 0 NaN, 1 clipping, 2 flat line, 3 a reader flag.
type Damage = (f64, f64, usize, u8);

fn damaged(
    knots: &[(f64, f64)],
    dur: f64,
    gps_hz: f64,
    gaps: &[(f64, f64)],
    damage: &[Damage],
    glitches: &[f64],
) -> Recording {
    let mut rec = recording(FS, dur, profile(knots), gps_hz, gaps, busy);
    let len = rec.len();
    for &(a, l, c, kind) in damage {
        let i0 = ((a * FS) as usize).min(len);
        let i1 = (((a + l) * FS) as usize).min(len);
        let x = &mut rec.accel.get_mut(CHANNELS[c])[i0..i1];
        match kind {
            0 => x.fill(f32::NAN),
            1 => x.fill(600.0),
            2 => x.fill(0.125),
            _ => rec.flags.push(Flag {
                t_start_s: a,
                t_end_s: a + l,
                channel: (c < 3).then_some(CHANNELS[c]),
                reason: "test flag".into(),
            }),
        }
    }
    rec.flags
        .sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
    // GPS glitches: one sample 40 km/h off (an impossible jump, dropped).
    for &t in glitches {
        if let Some(s) = rec.speed.iter_mut().find(|s| s.t_s >= t) {
            s.speed_kmh += 40.0;
        }
    }
    rec
}

/// Push `rec` in pieces of `cuts` samples (cycled), GPS up to `gps_lead_s` past the pushed
/// data, flags before their samples; advance after each piece.
fn streamed(
    rec: &Recording,
    cfg: &Config,
    cuts: &[usize],
    gps_lead_s: f64,
) -> Result<bogieval::segment::Segmentation, TestCaseError> {
    let len = rec.len();
    let mut seg = Segmenter::new(rec.sample_rate_hz, cfg);
    let (mut pos, mut gps_i, mut flag_i, mut k) = (0, 0, 0, 0);
    let mut kept_from = 0;
    while pos < len {
        let end = (pos + cuts[k % cuts.len()].max(1)).min(len);
        k += 1;
        while flag_i < rec.flags.len() && rec.flags[flag_i].t_start_s * FS < end as f64 {
            seg.push_flag(&rec.flags[flag_i]);
            flag_i += 1;
        }
        seg.push_samples(&PerChannel::from_fn(|c| &rec.accel.get(c)[pos..end]));
        let until = end as f64 / FS + gps_lead_s;
        let g0 = gps_i;
        while gps_i < rec.speed.len() && rec.speed[gps_i].t_s <= until {
            gps_i += 1;
        }
        seg.push_speed(&rec.speed[g0..gps_i]);
        for s in seg.advance() {
            prop_assert!(
                s.context.start >= kept_from,
                "sequence {} needs sample {} but samples before {kept_from} were released",
                s.index,
                s.context.start
            );
        }
        kept_from = kept_from.max(seg.keep_from());
        pos = end;
    }
    while flag_i < rec.flags.len() {
        seg.push_flag(&rec.flags[flag_i]);
        flag_i += 1;
    }
    seg.push_speed(&rec.speed[gps_i..]);
    let last: Vec<_> = seg.finish(len).expect("GPS in order").to_vec();
    for s in &last {
        prop_assert!(s.context.start >= kept_from);
    }
    Ok(seg.into_segmentation())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pushing_in_pieces_gives_the_one_push_segmentation(
        v0 in 20.0f64..160.0,
        steps in prop::collection::vec((5.0f64..90.0, 20.0f64..160.0, any::<bool>()), 1..8),
        dur in 60.0f64..400.0,
        gps_hz in prop::sample::select(vec![1.0, 2.0, 10.0]),
        gaps in prop::collection::vec((0.0f64..400.0, 1.0f64..10.0), 0..3),
        damage in prop::collection::vec((0.0f64..400.0, 0.01f64..3.0, 0usize..4, 0u8..4), 0..6),
        glitches in prop::collection::vec(0.0f64..400.0, 0..3),
        cuts in prop::collection::vec(1usize..5000, 1..6),
        gps_lead_s in -3.0f64..3.0,
    ) {
        let knots = knots_from(&steps, v0);
        let gap_list: Vec<(f64, f64)> = gaps.iter().map(|&(a, l)| (a, a + l)).collect();
        let rec = damaged(&knots, dur, gps_hz, &gap_list, &damage, &glitches);
        let cfg = Config::default();
        let whole = segment(&rec, &cfg);
        let pieces = streamed(&rec, &cfg, &cuts, gps_lead_s)?;
        prop_assert_eq!(&pieces.sequences, &whole.sequences);
        prop_assert_eq!(&pieces.rejected, &whole.rejected);
        prop_assert_eq!(&pieces.warnings, &whole.warnings);
        prop_assert_eq!(&pieces.speed_track, &whole.speed_track);
    }
}

#[test]
fn a_long_steady_run_is_decided_as_it_streams() {
    // 20 minutes at 120 km/h: sequences are handed out while data comes in, and what must be
    // kept stays within about two windows plus margins of the newest sample.
    let dur = 1200.0;
    let rec = recording(FS, dur, |_| 120.0, 5.0, &[], busy);
    let cfg = Config::default();
    let mut seg = Segmenter::new(FS, &cfg);
    let step = (10.0 * FS) as usize;
    let mut handed_early = 0;
    let mut worst_lag = 0;
    let mut pos = 0;
    while pos < rec.len() {
        let end = (pos + step).min(rec.len());
        seg.push_samples(&PerChannel::from_fn(|c| &rec.accel.get(c)[pos..end]));
        let speed: Vec<SpeedSample> = rec
            .speed
            .iter()
            .filter(|s| s.t_s >= pos as f64 / FS && (s.t_s < end as f64 / FS || end == rec.len()))
            .copied()
            .collect();
        seg.push_speed(&speed);
        handed_early += seg.advance().len();
        worst_lag = worst_lag.max(end - seg.keep_from());
        pos = end;
    }
    let rest = seg.finish(rec.len()).unwrap().len();
    let whole = segment(&rec, &cfg);
    assert_eq!(handed_early + rest, whole.sequences.len());
    assert!(rest <= 1, "{rest} sequences were left for the end");
    let bound =
        ((2.0 * cfg.segmentation.sequence_s + 3.0 * cfg.filter.margin_s + 10.0) * FS) as usize;
    assert!(
        worst_lag <= bound,
        "kept {worst_lag} samples, bound {bound}"
    );
}
