//! A campaign's [`ValidationReport`] put together from what the stages below computed: the
//! files and their measurements, the pooled groups, the comparison and the plots' data.
//! Nothing is computed here that a stage owns; this only lays their results side by side.

use crate::{
    InputFile, PlotData, RejectedWindow, RunInfo, SequenceRow, SpeedProfile, ValidationReport,
};
use bogieval_compare::Comparison;
use bogieval_core::channel::ChannelSet;
use bogieval_core::config::Config;
use bogieval_measure::{FileFailure, FileMeasurement, Pool};
use bogieval_simulate::{GroupPsd, RmsCurve};

/// What a campaign's report is made of, besides the config.
pub struct Parts<'a> {
    /// The command line, for the report.
    pub command_line: Vec<String>,
    /// The report's time stamp (UTC, RFC 3339).
    pub timestamp_utc: String,
    /// The files that were read and measured.
    pub measured: &'a [FileMeasurement],
    /// The files that could not be.
    pub failures: &'a [FileFailure],
    /// Their sequences, pooled and grouped.
    pub pool: &'a Pool<'a>,
    /// The comparison and its verdict.
    pub comparison: Comparison,
    /// Measured and simulated PSD per group and channel.
    pub psds: Vec<GroupPsd>,
    /// Simulated RMS against speed per level.
    pub rms_curves: Vec<RmsCurve>,
}

/// The report of a campaign (no explanation of a failure and no deterministic section yet:
/// the campaign adds them when it has them).
pub fn validation_report(cfg: &Config, parts: Parts) -> ValidationReport {
    let Parts {
        command_line,
        timestamp_utc,
        measured,
        failures,
        pool,
        comparison,
        psds,
        rms_curves,
    } = parts;
    let pooled = &pool.sequences;
    let mut group_of = vec![None; pooled.len()];
    for g in &pool.groups {
        for &i in &g.members {
            group_of[i] = Some(g.label.clone());
        }
    }
    let mut warnings: Vec<String> = failures
        .iter()
        .map(|f| format!("{f}; the file was not used, the other files were"))
        .collect();
    if pooled.is_empty() {
        // Name the recordings read, so the message says which files it is about.
        let read: Vec<String> = measured
            .iter()
            .map(|m| {
                format!(
                    "{}: {:.1} s, {} rejected windows",
                    m.path,
                    m.measurement.duration_s,
                    m.measurement.rejected.len()
                )
            })
            .collect();
        let read = if read.is_empty() {
            String::new()
        } else {
            format!(" ({})", read.join("; "))
        };
        warnings.push(format!(
            "no constant-speed sequence was found in any recording{read}: see the rejected \
             windows for the reasons, and `bogieval config` for the segmentation thresholds"
        ));
    }

    let inputs = measured
        .iter()
        .map(|m| InputFile {
            path: m.path.clone(),
            format: m.format.clone(),
            sample_rate_hz: m.measurement.sample_rate_hz,
            duration_s: m.measurement.duration_s,
            n_sequences: m.measurement.sequences.len(),
            damage: m.damage.clone(),
            warnings: m.measurement.warnings.clone(),
            not_recorded: m.measurement.not_recorded.clone(),
        })
        .collect();
    let carried = measured
        .iter()
        .fold(ChannelSet::EMPTY, |a, m| a.union(m.measurement.recorded()));
    let not_recorded = if measured.is_empty() {
        Vec::new()
    } else {
        carried.missing().collect()
    };
    let sequences = pooled
        .iter()
        .zip(&group_of)
        .map(|(p, g)| SequenceRow {
            index: p.seq.index,
            file: p.file.to_string(),
            t_start_s: p.seq.t_start_s,
            t_end_s: p.seq.t_end_s,
            speed_kmh: p.seq.speed_kmh,
            speed_spread_kmh: p.seq.speed_spread_kmh,
            band_lo_hz: p.seq.band.lo_hz,
            band_hi_hz: p.seq.band.hi_hz,
            rms_mps2: p.seq.rms,
            group: g.clone(),
        })
        .collect();
    let rejected = measured
        .iter()
        .flat_map(|m| {
            m.measurement.rejected.iter().map(|r| RejectedWindow {
                file: m.path.clone(),
                t_start_s: r.t_start_s,
                t_end_s: r.t_end_s,
                channel: None,
                reason: r.reason.clone(),
            })
        })
        .collect();
    let speed_profiles = measured
        .iter()
        .map(|m| SpeedProfile {
            file: m.path.clone(),
            t_s: m.measurement.speed_profile.iter().map(|p| p.0).collect(),
            speed_kmh: m.measurement.speed_profile.iter().map(|p| p.1).collect(),
        })
        .collect();

    ValidationReport {
        run: RunInfo::from_config(cfg, command_line, timestamp_utc),
        inputs,
        sequences,
        rejected,
        not_recorded,
        comparison,
        warnings,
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
