//! `pipeline::measure` and `group_stats` on a synthetic recording with known RMS: two speeds,
//! a ramp, a GPS gap, a NaN stretch and clipping; tones in and out of each sequence's band.

mod segment_support;

use bogieval::Config;
use bogieval::channel::{CHANNELS, Channel};
use bogieval::config::FilterKind;
use bogieval::pipeline::{PSD_MAX_HZ, group_stats, measure};
use bogieval::recording::Damage;
use bogieval::segment::RejectKind;
use bogieval::signal::{Band, BandFilter, BandPass, SignalError};
use segment_support::{profile, recording};
use std::f64::consts::PI;

const FS: f64 = 512.0;

/// In-band tones (Hz, m/s^2) per channel; out of band there are 0.04 Hz and 90 Hz tones too.
fn tones(c: Channel) -> [(f64, f64); 3] {
    let k = c.index() as f64;
    [
        (1.0 + 0.1 * k, 0.6 + 0.1 * k),
        (3.0, 0.4),
        (6.0 - 0.5 * k, 0.3 + 0.05 * k),
    ]
}

fn accel(c: Channel, t: f64) -> f64 {
    let mut a: f64 = tones(c)
        .iter()
        .enumerate()
        .map(|(j, (f, amp))| amp * (2.0 * PI * f * t + j as f64).sin())
        .sum();
    a += 2.0 * (2.0 * PI * 0.04 * t).sin() + 1.5 * (2.0 * PI * 90.0 * t + 0.3).sin() + 0.3;
    a
}

fn expected_rms(c: Channel, speed_kmh: f64, cfg: &Config) -> f64 {
    let band = Band::for_speed(speed_kmh, 3.0, 120.0);
    let f = BandPass::with_design_rate(band, &cfg.filter, FS).unwrap();
    tones(c)
        .iter()
        .map(|(fr, a)| a * a / 2.0 * f.power_gain(*fr))
        .sum::<f64>()
        .sqrt()
}

fn scenario() -> bogieval::Recording {
    let knots = [(0.0, 117.0), (60.0, 117.0), (90.0, 137.0), (200.0, 137.0)];
    let mut rec = recording(FS, 200.0, profile(&knots), 1.0, &[(150.0, 156.0)], accel);
    rec.accel.axle2[(100.0 * FS) as usize..(100.5 * FS) as usize].fill(f32::NAN);
    rec.accel.frame1[(170.0 * FS) as usize..(170.01 * FS) as usize].fill(600.0);
    rec.warnings.push("reader: 1 block re-ordered".into());
    rec
}

#[test]
fn measures_the_in_band_rms_of_every_sequence() {
    let cfg = Config::default();
    let rec = scenario();
    let m = measure(&rec, &cfg).unwrap();
    assert_eq!(m.sequences.len(), 6);
    let margin = (cfg.filter.margin_s * FS) as usize;
    let full_margin: Vec<bool> = bogieval::segment::segment(&rec, &cfg)
        .sequences
        .iter()
        .map(|s| {
            s.window.start - s.context.start == margin && s.context.end - s.window.end == margin
        })
        .collect();
    assert_eq!(full_margin, vec![false, true, true, false, true, false]);
    assert_eq!((m.sample_rate_hz, m.duration_s), (FS, 200.0));
    let mut worst: f64 = 0.0;
    for s in &m.sequences {
        let want_band = Band::for_speed(s.speed_kmh, 3.0, 120.0);
        assert_eq!(s.band, want_band);
        for c in CHANNELS {
            let want = expected_rms(c, s.speed_kmh, &cfg);
            let got = *s.rms.get(c);
            let err = (got / want - 1.0).abs();
            worst = worst.max(err);
            // Full margins: start-up stays out (errors ~1e-4). Where a side has no data
            // (recording start, after a NaN or clipped stretch) the edge costs up to ~0.6%.
            let tol = if full_margin[s.index - 1] { 1e-3 } else { 0.02 };
            assert!(err < tol, "sequence {} {c}: rms {got} vs {want}", s.index);
        }
        let psd = s.psd.as_ref().expect("20 s windows have a PSD");
        let p = psd.get(Channel::Axle1);
        assert_eq!(p.df_hz(), FS / 2048.0);
        assert!(*p.freqs_hz.last().unwrap() <= PSD_MAX_HZ);
        // The unfiltered PSD holds the 3 Hz tone's power (0.4^2 / 2) around 3 Hz.
        let near = p.band_power(2.5, 3.5);
        assert!((near / 0.08 - 1.0).abs() < 0.05, "{near}");
    }
    println!("worst relative RMS error over 6 sequences x 4 channels: {worst:.2e}");
    let speeds: Vec<f64> = m.sequences.iter().map(|s| s.speed_kmh.round()).collect();
    assert_eq!(speeds, vec![117.0, 117.0, 117.0, 137.0, 137.0, 137.0]);
    assert!(m.rejected.iter().any(|r| r.kind == RejectKind::NoSpeed));
    assert_eq!(
        m.rejected
            .iter()
            .filter(|r| r.kind == RejectKind::Data)
            .count(),
        2
    );
    assert_eq!(m.warnings[0], "reader: 1 block re-ordered");
    // The profile: 1 Hz GPS over 200 s, fewer than the cap, both pieces' ends kept.
    assert_eq!(m.speed_profile.len(), m.speed_track.samples_used);
    assert_eq!(m.speed_profile[0], (0.0, 117.0));
    let json = serde_json::to_string(&m).unwrap();
    assert!(json.contains("\"rms\"") && json.contains("\"axle1\""));
}

#[test]
fn groups_have_the_statistics_of_their_members() {
    let cfg = Config::default();
    let m = measure(&scenario(), &cfg).unwrap();
    let groups = group_stats(&m, cfg.segmentation.group_width_kmh);
    assert_eq!(groups.len(), 2);
    assert_eq!(groups[0].members, vec![1, 2, 3]);
    assert_eq!(groups[1].members, vec![4, 5, 6]);
    for g in &groups {
        assert_eq!(g.n, 3);
        let v: Vec<f64> = g
            .members
            .iter()
            .map(|i| *m.sequences[i - 1].rms.get(Channel::Frame2))
            .collect();
        let mean = v.iter().sum::<f64>() / 3.0;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
        let s = g.rms.get(Channel::Frame2);
        assert!((s.mean - mean).abs() < 1e-12 && (s.sd.unwrap() - sd).abs() < 1e-12);
        assert!(s.min <= s.mean && s.mean <= s.max);
        assert!(g.speed_max_kmh - g.speed_min_kmh < 1e-9);
        let p = g.psd_mean.as_ref().unwrap().get(Channel::Axle2);
        assert!((p.band_power(2.5, 3.5) / 0.08 - 1.0).abs() < 0.05);
    }
}

#[test]
fn fft_filter_agrees_with_butterworth() {
    let mut cfg = Config::default();
    let rec = scenario();
    let bw = measure(&rec, &cfg).unwrap();
    cfg.filter.kind = FilterKind::Fft;
    let fft = measure(&rec, &cfg).unwrap();
    assert_eq!(bw.sequences.len(), fft.sequences.len());
    for (a, b) in bw.sequences.iter().zip(&fft.sequences) {
        for c in CHANNELS {
            let (x, y) = (*a.rms.get(c), *b.rms.get(c));
            // The brick wall passes the in-band tones whole; Butterworth takes ~1% off at 6 Hz.
            assert!(
                (x / y - 1.0).abs() < 0.02,
                "sequence {} {c}: {x} vs {y}",
                a.index
            );
        }
    }
}

#[test]
fn bad_recordings_are_errors_and_damage_is_a_warning() {
    let cfg = Config::default();
    let mut rec = scenario();
    rec.damage = Some(Damage {
        byte_offset: 1234,
        last_good_t_s: 200.0,
        message: "chunk CRC mismatch".into(),
    });
    let m = measure(&rec, &cfg).unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("byte 1234") && w.contains("CRC"))
    );
    rec.accel.frame2.pop();
    let e = measure(&rec, &cfg).unwrap_err();
    assert!(matches!(e, SignalError::BadRecording { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("synthetic") && msg.contains("frame2 102399"),
        "{msg}"
    );
    rec.sample_rate_hz = f64::NAN;
    assert!(
        measure(&rec, &cfg)
            .unwrap_err()
            .to_string()
            .contains("sample rate NaN")
    );
}

#[test]
fn rms_is_independent_of_thread_count() {
    let cfg = Config::default();
    let rec = scenario();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| measure(&rec, &cfg).unwrap());
    let many = measure(&rec, &cfg).unwrap();
    assert_eq!(one, many);
}
