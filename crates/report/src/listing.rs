//! The `sequences` listing of one recording: its sequences, rejected windows and speed groups,
//! as a table for people, JSON for scripts or CSV for spreadsheets.
//!
//! CSV: the columns of a report's `sequences.csv` (`index, file, t_start_s, t_end_s,
//! speed_kmh, speed_spread_kmh, band_lo_hz, band_hi_hz, axle1_rms_mps2, .., frame2_rms_mps2,
//! group`), written by the same code; `file` is the recording, `group` the label of the
//! sequence's speed group ("117 km/h"), empty when it is in none.
//!
//! JSON shape (keys are stable; more may be added):
//! `{"recording", "sample_rate_hz", "duration_s", "sequences": [{"index", "t_start_s",
//! "t_end_s", "speed_kmh", "speed_spread_kmh", "band_hz": [lo, hi], "rms": {"axle1", ..}}],
//! "rejected": [{"t_start_s", "t_end_s", "reason"}], "groups": [{"speed_kmh", "speed_min_kmh",
//! "speed_max_kmh", "n", "rms": {"axle1": {"mean", "min", "max", "sd"}, ..}}], "warnings"}`,
//! and `"not_recorded": ["axle2", ..]` for a recording without all four channels (their RMS
//! are then `null`).
//! Times in s from the recording's first sample, speeds in km/h, RMS in m/s^2 (band-passed to
//! the band of each sequence's own speed), sequence indices 1-based in time order.

use super::SequenceRow;
use bogieval_core::channel::PerChannel;
use bogieval_measure::pipeline::{GroupStats, Measurement, Stats};
use serde::Serialize;
use std::fmt::Write as _;

#[derive(Serialize)]
struct SeqOut {
    index: usize,
    t_start_s: f64,
    t_end_s: f64,
    speed_kmh: f64,
    speed_spread_kmh: f64,
    band_hz: [f64; 2],
    rms: PerChannel<f64>,
}

#[derive(Serialize)]
struct RejOut<'a> {
    t_start_s: f64,
    t_end_s: f64,
    reason: &'a str,
}

#[derive(Serialize)]
struct GroupOut {
    speed_kmh: f64,
    speed_min_kmh: f64,
    speed_max_kmh: f64,
    n: usize,
    rms: PerChannel<Stats>,
}

#[derive(Serialize)]
struct ListingOut<'a> {
    recording: &'a str,
    sample_rate_hz: f64,
    duration_s: f64,
    sequences: Vec<SeqOut>,
    rejected: Vec<RejOut<'a>>,
    groups: Vec<GroupOut>,
    warnings: &'a [String],
    /// The channels the recording does not carry (their RMS are null).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    not_recorded: &'a [bogieval_core::Channel],
}

/// The listing as pretty JSON.
pub fn json(m: &Measurement, groups: &[GroupStats]) -> String {
    let out = ListingOut {
        recording: &m.source,
        sample_rate_hz: m.sample_rate_hz,
        duration_s: m.duration_s,
        sequences: m
            .sequences
            .iter()
            .map(|s| SeqOut {
                index: s.index,
                t_start_s: s.t_start_s,
                t_end_s: s.t_end_s,
                speed_kmh: s.speed_kmh,
                speed_spread_kmh: s.speed_spread_kmh,
                band_hz: [s.band.lo_hz, s.band.hi_hz],
                rms: s.rms,
            })
            .collect(),
        rejected: m
            .rejected
            .iter()
            .map(|r| RejOut {
                t_start_s: r.t_start_s,
                t_end_s: r.t_end_s,
                reason: &r.reason,
            })
            .collect(),
        groups: groups
            .iter()
            .map(|g| GroupOut {
                speed_kmh: g.speed_mean_kmh,
                speed_min_kmh: g.speed_min_kmh,
                speed_max_kmh: g.speed_max_kmh,
                n: g.n,
                rms: g.rms,
            })
            .collect(),
        warnings: &m.warnings,
        not_recorded: &m.not_recorded,
    };
    serde_json::to_string_pretty(&out).expect("listing serialises") + "\n"
}

/// The sequences as CSV, one row per sequence: the columns of a report's `sequences.csv`
/// (written by the same code), with `file` the recording and `group` the label of the speed
/// group the sequence is in ("117 km/h"), empty when it is in none.
pub fn csv(m: &Measurement, groups: &[GroupStats]) -> Result<String, csv::Error> {
    let labels = group_labels(groups);
    // `members` holds sequence indices, not positions.
    let group_of = |index: usize| {
        groups
            .iter()
            .zip(&labels)
            .find(|(g, _)| g.members.contains(&index))
            .map(|(_, l)| l.clone())
    };
    let rows: Vec<SequenceRow> = m
        .sequences
        .iter()
        .map(|s| SequenceRow {
            index: s.index,
            file: m.source.clone(),
            t_start_s: s.t_start_s,
            t_end_s: s.t_end_s,
            speed_kmh: s.speed_kmh,
            speed_spread_kmh: s.speed_spread_kmh,
            band_lo_hz: s.band.lo_hz,
            band_hi_hz: s.band.hi_hz,
            rms_mps2: s.rms,
            group: group_of(s.index),
        })
        .collect();
    let bytes = super::csv_out::write_sequences(&rows)?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 strings and numbers is UTF-8"))
}

/// The groups' labels as a validation report names them: the mean speed rounded to km/h, or
/// to 0.1 km/h where that name is taken already.
fn group_labels(groups: &[GroupStats]) -> Vec<String> {
    let mut labels: Vec<String> = Vec::with_capacity(groups.len());
    for g in groups {
        let l = bogieval_measure::segment::group_label(g.speed_mean_kmh, &labels);
        labels.push(l);
    }
    labels
}

/// The listing as an aligned text table for a terminal.
pub fn table(m: &Measurement, groups: &[GroupStats]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {:.0} Hz, {:.1} s, {} sequences, {} rejected windows",
        m.source,
        m.sample_rate_hz,
        m.duration_s,
        m.sequences.len(),
        m.rejected.len()
    );
    if !m.not_recorded.is_empty() {
        let names: Vec<&str> = m.not_recorded.iter().map(|c| c.name()).collect();
        let _ = writeln!(
            s,
            "not recorded: {} (the channel map leaves {} out; not measured, not judged)",
            names.join(", "),
            if names.len() == 1 { "it" } else { "them" }
        );
    }
    // "n/r" (not recorded) where a channel has no value.
    let v3 = |v: f64| {
        if v.is_nan() {
            "n/r".to_string()
        } else {
            format!("{v:.3}")
        }
    };
    if !m.sequences.is_empty() {
        let _ = writeln!(
            s,
            "\n{:>4} {:>9} {:>9} {:>8} {:>7} {:>14} {:>7} {:>7} {:>7} {:>7}",
            "#",
            "start s",
            "end s",
            "km/h",
            "spread",
            "band Hz",
            "axle1",
            "axle2",
            "frame1",
            "frame2"
        );
        let _ = writeln!(s, "{:>104}", "RMS m/s^2, band-passed");
        for q in &m.sequences {
            let _ = writeln!(
                s,
                "{:>4} {:>9.2} {:>9.2} {:>8.2} {:>7.2} {:>6.2}-{:<7.2} {:>7} {:>7} {:>7} {:>7}",
                q.index,
                q.t_start_s,
                q.t_end_s,
                q.speed_kmh,
                q.speed_spread_kmh,
                q.band.lo_hz,
                q.band.hi_hz,
                v3(q.rms.axle1),
                v3(q.rms.axle2),
                v3(q.rms.frame1),
                v3(q.rms.frame2)
            );
        }
    }
    if !m.rejected.is_empty() {
        let _ = writeln!(s, "\nRejected windows:");
        for r in &m.rejected {
            let _ = writeln!(
                s,
                "  {:>9.2}-{:<9.2} s  {}",
                r.t_start_s, r.t_end_s, r.reason
            );
        }
    }
    if !groups.is_empty() {
        let _ = writeln!(
            s,
            "\nGroups (RMS m/s^2: mean [min-max]):\n{:>16} {:>3} {:>20} {:>20} {:>20} {:>20}",
            "speed km/h", "n", "axle1", "axle2", "frame1", "frame2"
        );
        for g in groups {
            let cell = |st: &Stats| {
                if st.mean.is_nan() {
                    "not recorded".to_string()
                } else {
                    format!("{:.3} [{:.3}-{:.3}]", st.mean, st.min, st.max)
                }
            };
            let _ = writeln!(
                s,
                "{:>6.1} ({:.1}-{:.1}) {:>3} {:>20} {:>20} {:>20} {:>20}",
                g.speed_mean_kmh,
                g.speed_min_kmh,
                g.speed_max_kmh,
                g.n,
                cell(&g.rms.axle1),
                cell(&g.rms.axle2),
                cell(&g.rms.frame1),
                cell(&g.rms.frame2)
            );
        }
    }
    for w in &m.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(speed_kmh: f64) -> GroupStats {
        let st = Stats::of(&[1.0]);
        GroupStats {
            members: vec![1],
            n: 1,
            speed_mean_kmh: speed_kmh,
            speed_min_kmh: speed_kmh,
            speed_max_kmh: speed_kmh,
            rms: PerChannel::from_fn(|_| st),
            psd_mean: None,
        }
    }

    #[test]
    fn group_labels_follow_the_report_and_stay_unique() {
        let labels = group_labels(&[group(117.2), group(116.8), group(137.0)]);
        assert_eq!(labels, ["117 km/h", "116.8 km/h", "137 km/h"]);
    }
}
