//! Hand-built validation reports for the report tests, made by running the real comparison on
//! hand-made measured and simulated RMS values and hand-made predictive replicates (so the
//! report is self-consistent), and a snapshot helper.
#![allow(dead_code)]

use bogieval::compare::heterogeneity::{BlockLevel, BlockReplicates, block_spread, sums_by_block};
use bogieval::compare::{
    GroupCase, Growth, MeasuredGroup, MeasuredSequence, PredictedGroup, Predictive, SimulatedLevel,
    compare_with, student_t_quantile,
};
use bogieval::config::{
    ComparisonConfig, FilterKind, Method, Quality, Scaling, SpeedClassRule, TrackConfig,
};
use bogieval::recording::Damage;
use bogieval::report::{
    GroupPsd, InputFile, LevelSpectrum, PlotData, RejectedWindow, RmsCurve, RunInfo, SequenceRow,
    Spectrum, SpeedProfile, ValidationReport,
};
use bogieval::signal::Band;
use bogieval::{CHANNELS, PerChannel};
use std::path::Path;

/// A file name with every character that needs escaping somewhere.
pub const NASTY_FILE: &str = "run_2 <b>&\"x\"|*'.csv";

/// One group's shape: label, speed, first sequence start time in its file, file, measured
/// means and half-ranges per channel, simulated QN2 means (QN1 is 0.6 of QN2).
struct GroupSpec {
    label: &'static str,
    speed_kmh: f64,
    file: &'static str,
    t0_s: f64,
    n: usize,
    mean: [f64; 4],
    half: [f64; 4],
    qn2: [f64; 4],
}

/// A zero-mean spread of n values over [-1, 1], permuted by `prime` (a permutation of the
/// evenly spaced grid when prime and n are coprime, so the mean is exactly the centre).
fn spread(i: usize, n: usize, prime: usize) -> f64 {
    if n == 1 {
        return 0.0;
    }
    let k = (i * prime + 3) % n;
    2.0 * k as f64 / (n - 1) as f64 - 1.0
}

fn specs(n117: usize, n137: usize) -> Vec<GroupSpec> {
    vec![
        GroupSpec {
            label: "117 km/h",
            speed_kmh: 117.0,
            file: "campaign/run 1.mcap",
            t0_s: 100.0,
            n: n117,
            mean: [0.96, 0.96, 1.15, 1.19],
            half: [0.24, 0.22, 0.35, 0.45],
            qn2: [1.00, 1.06, 1.22, 1.25],
        },
        GroupSpec {
            label: "137 km/h",
            speed_kmh: 137.0,
            file: "campaign/run 1.mcap",
            t0_s: 700.0,
            n: n137,
            mean: [1.48, 1.53, 1.63, 1.75],
            half: [0.50, 0.53, 0.68, 0.73],
            qn2: [1.60, 1.61, 2.20, 2.00],
        },
        GroupSpec {
            label: "98 km/h",
            speed_kmh: 98.0,
            file: NASTY_FILE,
            t0_s: 40.0,
            n: 2,
            mean: [0.70, 0.72, 0.80, 0.82],
            half: [0.05, 0.05, 0.06, 0.06],
            qn2: [0.75, 0.74, 0.86, 0.90],
        },
    ]
}

fn cases(n117: usize, n137: usize) -> (Vec<GroupCase>, Vec<SequenceRow>) {
    let primes = [7usize, 11, 13, 17];
    let mut cases = Vec::new();
    let mut rows = Vec::new();
    let mut index_in_file = std::collections::HashMap::new();
    for s in specs(n117, n137) {
        let band = Band::for_speed(s.speed_kmh, 3.0, 120.0);
        let mut seqs = Vec::new();
        for i in 0..s.n {
            let rms = PerChannel::from_fn(|c| {
                s.mean[c.index()] + s.half[c.index()] * spread(i, s.n, primes[c.index()])
            });
            let idx = index_in_file.entry(s.file).or_insert(0usize);
            let speed = s.speed_kmh + 0.4 * spread(i, s.n, 19);
            let t = s.t0_s + 20.0 * i as f64;
            seqs.push(MeasuredSequence {
                source: s.file.to_string(),
                index: *idx,
                t_start_s: t,
                t_end_s: t + 20.0,
                speed_kmh: speed,
                rms_mps2: rms,
            });
            let seq = MeasuredSequence {
                source: s.file.to_string(),
                index: *idx,
                t_start_s: t,
                t_end_s: t + 20.0,
                speed_kmh: speed,
                rms_mps2: rms,
            };
            rows.push(SequenceRow::new(
                &seq,
                0.5 + 0.25 * spread(i, s.n, 3).abs(),
                band,
                Some(s.label.to_string()),
            ));
            *idx += 1;
        }
        let level = |q: Quality, factor: f64| SimulatedLevel {
            quality: q,
            speed_kmh: s.speed_kmh,
            seed: 0,
            method: Method::Freq,
            scaling: Scaling::Peak,
            sigma_uic_mm: if q == Quality::QN1 { 1.4 } else { 1.7 },
            eta_adm_mm: if q == Quality::QN1 { 6.0 } else { 10.0 },
            class_label: "120-160 km/h".into(),
            per_realization: (0..5)
                .map(|r| {
                    PerChannel::from_fn(|c| {
                        s.qn2[c.index()] * factor * (1.0 + 0.03 * (r as f64 - 2.0))
                    })
                })
                .collect(),
        };
        cases.push(GroupCase {
            measured: MeasuredGroup {
                label: s.label.to_string(),
                speed_kmh: s.speed_kmh,
                speed_min_kmh: s.speed_kmh - 0.4,
                speed_max_kmh: s.speed_kmh + 0.4,
                band,
                sequences: seqs,
                channels: Default::default(),
                not_recorded: Vec::new(),
            },
            simulated: vec![level(Quality::QN1, 0.6), level(Quality::QN2, 1.0)],
        });
    }
    (cases, rows)
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// A bump spectrum peaking at `f0_hz` with peak density `peak`.
fn bump(freq: &[f64], f0_hz: f64, peak: f64) -> Spectrum {
    Spectrum {
        freq_hz: freq.to_vec(),
        density_mps2sq_per_hz: freq
            .iter()
            .map(|f| {
                let x = (f / f0_hz).ln();
                peak * (-x * x / 0.8).exp() + 1e-4
            })
            .collect(),
    }
}

/// Hand-made predictive replicates: group g's relative means are `exp(s z - s^2 / 2)` over
/// a grid of normal quantiles z in a group-specific order (so groups are independent), with
/// `s = 0.09 / sqrt(sections)` for sections = n x 650 m / 2000 m (at least 1), the frame
/// channels 10 % wider; the spread halves with 3 x the sequences.
pub fn predictive_for(cases: &[GroupCase]) -> Predictive {
    let b = 400;
    let groups = cases
        .iter()
        .enumerate()
        .map(|(gi, c)| {
            let n = c.measured.sequences.len();
            let sections = (n as f64 * 650.0 / 2000.0).max(1.0);
            let s = 0.09 / sections.sqrt();
            let width = PerChannel::from_array([s, s, 1.1 * s, 1.1 * s]);
            let prime = [7usize, 11, 13][gi % 3];
            let relative_means = (0..b)
                .map(|i| {
                    let k = (i * prime + gi) % b;
                    let z = student_t_quantile((k as f64 + 0.5) / b as f64, 1e9);
                    width.map(|_, w| (w * z - 0.5 * w * w).exp())
                })
                .collect();
            let growth = [(0usize, 1.0), (n, 0.71), (2 * n, 0.5), (8 * n, 0.25)]
                .into_iter()
                .map(|(extra, f)| Growth {
                    extra_sequences: extra,
                    log_sd: width.map(|_, w| w * f),
                })
                .collect();
            // Sequences in order over ceil(sections) blocks of track; the replicates'
            // between-block spread uniform over 0.2-1.8 x 100 x the measured one, so the
            // track varies less than the model's (ratio about 0.1, no widening).
            let nb = sections.ceil() as usize;
            let block_of: Vec<usize> = (0..n).map(|i| i * nb / n).collect();
            let blocks = if nb >= 2 {
                let (sums, counts) = sums_by_block(
                    c.measured
                        .sequences
                        .iter()
                        .map(|s| CHANNELS.map(|ch| *s.rms_mps2.get(ch))),
                    &block_of,
                    nb,
                );
                let q = 100.0 * block_spread(&sums, &counts).1;
                let spread: Vec<f64> = (0..b)
                    .map(|i| q * (0.2 + 1.6 * (((i * 37 + gi) % b) as f64 + 0.5) / b as f64))
                    .collect();
                vec![BlockReplicates {
                    level: BlockLevel::Sections,
                    n_blocks: nb,
                    block_of,
                    spread: spread
                        .iter()
                        .map(|&q| PerChannel::from_array([q; 4]))
                        .collect(),
                    spread_mean: spread,
                }]
            } else {
                Vec::new()
            };
            PredictedGroup {
                relative_means,
                distance_m: n as f64 * 650.0,
                sections: nb,
                sequence_length_m: 650.0,
                growth,
                blocks,
            }
        })
        .collect();
    Predictive {
        method: "hand-made replicates for the report tests".into(),
        replicates: b,
        pool_tracks: 64,
        seed: 0,
        section_length_m: 2000.0,
        groups,
    }
}

/// The report: `n117` and `n137` sequences in the two main groups (plus an unjudged group of
/// 2), with plot inputs of `plot_points` points each.
pub fn build_report(n117: usize, n137: usize, plot_points: usize) -> ValidationReport {
    let (cases, sequences) = cases(n117, n137);
    let cmp_cfg = ComparisonConfig::default();
    let comparison = compare_with(
        &cases,
        Some(&predictive_for(&cases)),
        &cmp_cfg,
        &TrackConfig::default(),
    )
    .expect("valid input");

    let speeds = log_grid(40.0, 160.0, plot_points.max(2));
    let rms_curves = [(Quality::QN1, 0.6), (Quality::QN2, 1.0)]
        .into_iter()
        .map(|(q, k)| RmsCurve {
            quality: q,
            speed_kmh: speeds.clone(),
            rms_mps2: PerChannel::from_fn(|c| {
                let base = [1.0, 1.0, 1.2, 1.25][c.index()];
                speeds
                    .iter()
                    .map(|v| k * base * (v / 117.0).powf(1.6))
                    .collect()
            }),
        })
        .collect();
    let freq = log_grid(0.25, 15.0, plot_points.max(2));
    let mut psds = Vec::new();
    for g in &comparison.groups[..2] {
        for c in CHANNELS {
            let f0 = if c.is_axle() { 6.0 } else { 1.8 };
            psds.push(GroupPsd {
                group: g.label.clone(),
                channel: c,
                measured: bump(&freq, f0, 0.12),
                simulated: vec![
                    LevelSpectrum {
                        quality: Quality::QN1,
                        spectrum: bump(&freq, f0 * 1.05, 0.12 * 0.36),
                    },
                    LevelSpectrum {
                        quality: Quality::QN2,
                        spectrum: bump(&freq, f0 * 1.05, 0.13),
                    },
                ],
            });
        }
    }
    // Speed over time: accelerate, 117 km/h plateau, accelerate, 137 km/h plateau, brake.
    let profile_t: Vec<f64> = (0..plot_points.max(2))
        .map(|i| 1300.0 * i as f64 / (plot_points.max(2) - 1) as f64)
        .collect();
    let speed_at = |t: f64| -> f64 {
        if t < 90.0 {
            117.0 * t / 90.0
        } else if t < 620.0 {
            117.0 + 0.3 * (t / 37.0).sin()
        } else if t < 690.0 {
            117.0 + 20.0 * (t - 620.0) / 70.0
        } else if t < 1120.0 {
            137.0 + 0.3 * (t / 41.0).sin()
        } else {
            (137.0 * (1300.0 - t) / 180.0).max(0.0)
        }
    };
    let speed_profiles = vec![SpeedProfile {
        file: "campaign/run 1.mcap".into(),
        speed_kmh: profile_t.iter().map(|&t| speed_at(t)).collect(),
        t_s: profile_t,
    }];

    ValidationReport {
        run: RunInfo {
            tool_version: "0.1.0".into(),
            command_line: vec![
                "bogieval".into(),
                "validate".into(),
                "campaign/run 1.mcap".into(),
                NASTY_FILE.into(),
                "--out".into(),
                "reports/paper".into(),
            ],
            timestamp_utc: "2026-12-13T10:00:00Z".into(),
            config_digest: "0f3c9a7e5b21d4c8a6e0f1b2c3d4e5f60718293a4b5c6d7e8f90a1b2c3d4e5f6".into(),
            config_toml: "[comparison]\nreference_quality = \"QN2\"\naxle_threshold_pct = 10.0\nframe_threshold_pct = 20.0\n\n[simulation]\nmethod = \"freq\"\nrealizations = 5\nseed = 0\n".into(),
            seed: 0,
            realizations: 5,
            method: Method::Freq,
            scaling: Scaling::Peak,
            speed_class: SpeedClassRule::Vehicle,
            filter_kind: FilterKind::Butterworth,
            filter_order: 4,
            band_rule: "[V / 120 m, V / 3 m]".into(),
        },
        inputs: vec![
            InputFile {
                path: "campaign/run 1.mcap".into(),
                format: "mcap".into(),
                sample_rate_hz: 2048.0,
                duration_s: 1300.0,
                n_sequences: n117 + n137,
                damage: None,
                warnings: vec![],
                not_recorded: vec![],
            },
            InputFile {
                path: NASTY_FILE.into(),
                format: "csv".into(),
                sample_rate_hz: 2048.0,
                duration_s: 95.5,
                n_sequences: 2,
                damage: Some(Damage {
                    byte_offset: 1_048_576,
                    last_good_t_s: 95.5,
                    message: "file ends inside a row".into(),
                }),
                warnings: vec!["12 GPS speed jumps over 2 m/s² dropped".into()],
                not_recorded: vec![],
            },
        ],
        sequences,
        rejected: vec![
            RejectedWindow {
                file: "campaign/run 1.mcap".into(),
                t_start_s: 600.0,
                t_end_s: 620.0,
                channel: Some(bogieval::Channel::Frame2),
                reason: "clipping: |a| >= 490 m/s² at t = 607.25 s".into(),
            },
            RejectedWindow {
                file: NASTY_FILE.into(),
                t_start_s: 80.0,
                t_end_s: 95.5,
                channel: None,
                reason: "sample gap of 0.500 s at t = 81.0 s".into(),
            },
        ],
        not_recorded: vec![],
        comparison,
        warnings: vec![
            "sequence 3 skipped: GPS gap of 4.2 s at t = 312.0 s (limit 3 s); raise `segmentation.max_gps_gap_s`".into(),
        ],
        plots: PlotData {
            speed_profiles,
            rms_curves,
            psds,
        },
        explanation: None,
        deterministic: None,
        builtin_reference: None,
    }
}

/// Compare `actual` with the committed snapshot `tests/snapshots/<name>`; with
/// `UPDATE_SNAPSHOTS=1` rewrite it instead. On a mismatch, fail with the first differing
/// lines.
pub fn check_snapshot(name: &str, actual: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(name);
    if std::env::var("UPDATE_SNAPSHOTS").as_deref() == Ok("1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, actual).unwrap();
        eprintln!("snapshot {} rewritten", path.display());
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "snapshot {} cannot be read ({e}); run with UPDATE_SNAPSHOTS=1 to create it",
            path.display()
        )
    });
    if expected == actual {
        return;
    }
    let (el, al): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    let first = el
        .iter()
        .zip(&al)
        .position(|(e, a)| e != a)
        .unwrap_or(el.len().min(al.len()));
    let mut msg = format!(
        "snapshot {} differs from the output ({} expected lines, {} actual); first difference at line {}:\n",
        path.display(),
        el.len(),
        al.len(),
        first + 1
    );
    for i in first.saturating_sub(2)..(first + 6).min(el.len().max(al.len())) {
        match (el.get(i), al.get(i)) {
            (Some(e), Some(a)) if e == a => msg.push_str(&format!("  {:>5}   {e}\n", i + 1)),
            (e, a) => {
                if let Some(e) = e {
                    msg.push_str(&format!("- {:>5}   {e}\n", i + 1));
                }
                if let Some(a) = a {
                    msg.push_str(&format!("+ {:>5}   {a}\n", i + 1));
                }
            }
        }
    }
    msg.push_str("If the change is intended, rerun with UPDATE_SNAPSHOTS=1 and commit the file.");
    panic!("{msg}");
}
