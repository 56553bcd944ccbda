//! Measuring a recording: segment it, band-pass every sequence with the band of its own speed,
//! and reduce each channel to an RMS (and a PSD).
//!
//! Per sequence: the `context` (the window plus up to `filter.margin_s` of clean data each
//! side) is converted from f32 to f64, filtered with [`BandPass`] designed at the recording's
//! sample rate for `Band::for_speed(speed, filter.wavelength_min_m, filter.wavelength_max_m)`,
//! and cut to the window; the RMS is taken over the window (m/s^2). The PSD is the Welch
//! estimate of the *unfiltered* window (one-sided, (m/s^2)^2/Hz, see [`bogieval_signal::psd`])
//! with segments of [`PSD_SEGMENT_S`] (rounded to a power of two: 8192 samples at 2048 Hz, bins
//! of 0.25 Hz) overlapping by half, kept up to [`PSD_MAX_HZ`] so reports stay small; every
//! sequence of a recording has the same grid, so a group's spectra can be averaged
//! ([`group_stats`] does). Sequences are independent and measured in parallel (rayon).

use crate::segment::{self, RejectKind, Rejected, SpeedTrack};
use bogieval_core::channel::{CHANNELS, Channel, ChannelSet, PerChannel};
use bogieval_core::config::{Config, FilterConfig};
use bogieval_core::recording::Recording;
use bogieval_ingest::grid::{damage_warning, says_damage};
use bogieval_signal::{Band, BandPass, Psd, SignalError, psd, rms_lanes, welch};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod stream;

pub use stream::{Streamer, measure_path, measure_path_with};

/// Length of the Welch segments of the sequence PSDs, s (rounded to a power of two samples).
pub const PSD_SEGMENT_S: f64 = 4.0;
/// Highest frequency kept in the sequence PSDs, Hz (5 times the band top at 137 km/h).
pub const PSD_MAX_HZ: f64 = 64.0;
/// Most points in [`Measurement::speed_profile`] (plus the ends of each speed piece).
pub const PROFILE_MAX_POINTS: usize = 2000;

/// The measurement of one sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceResult {
    /// The sequence's 1-based number from the segmentation (time order).
    pub index: usize,
    /// Start of the window, s.
    pub t_start_s: f64,
    /// End of the window, s.
    pub t_end_s: f64,
    /// Time-weighted mean speed, km/h.
    pub speed_kmh: f64,
    /// Max - min of the speed over the window, km/h.
    pub speed_spread_kmh: f64,
    /// The band the sequence was filtered to, Hz.
    pub band: Band,
    /// RMS of the band-passed acceleration over the window, m/s^2; NaN for a channel the
    /// recording does not carry ([`Measurement::not_recorded`]).
    pub rms: PerChannel<f64>,
    /// Welch PSD of the unfiltered window, (m/s^2)^2/Hz, up to [`PSD_MAX_HZ`]; `None` when the
    /// window is too short for one segment. A channel not recorded has a PSD of zeros.
    pub psd: Option<PerChannel<Psd>>,
}

/// The measurement of a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// The recording's source, as the user named it.
    pub source: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Duration of the acceleration data, s.
    pub duration_s: f64,
    /// The filter settings used.
    pub filter: FilterConfig,
    /// The channels the recording does not carry (its channel map left them out): not
    /// measured, not judged; empty for a recording of all four.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
    /// One result per usable sequence, in time order.
    pub sequences: Vec<SequenceResult>,
    /// Everything not used, in time order, with the reason.
    pub rejected: Vec<Rejected>,
    /// The recording's own warnings (where a damaged file was cut among them, said once),
    /// then the segmentation's.
    pub warnings: Vec<String>,
    /// What became of the GPS samples, and the pieces of continuous speed.
    pub speed_track: SpeedTrack,
    /// `(t_s, speed_kmh)` of the kept GPS samples, decimated to about
    /// [`PROFILE_MAX_POINTS`] for plots; a line should break between points of different
    /// `speed_track.pieces` (a GPS gap).
    pub speed_profile: Vec<(f64, f64)>,
}

/// Segment `rec` and measure every sequence (see the module docs).
pub fn measure(rec: &Recording, cfg: &Config) -> Result<Measurement, SignalError> {
    let fs = rec.sample_rate_hz;
    let bad = |message: String| SignalError::BadRecording {
        source_name: rec.source.clone(),
        message,
    };
    if !(fs.is_finite() && fs > 0.0) {
        return Err(bad(format!(
            "sample rate {fs} Hz: expected a positive finite number"
        )));
    }
    let lens: Vec<usize> = CHANNELS.iter().map(|c| rec.accel.get(*c).len()).collect();
    if lens.iter().any(|l| *l != lens[0]) {
        let detail: Vec<String> = CHANNELS
            .iter()
            .zip(&lens)
            .map(|(c, l)| format!("{c} {l}"))
            .collect();
        return Err(bad(format!(
            "channels have different lengths ({} samples): expected one common time grid",
            detail.join(", ")
        )));
    }
    let seg = segment::segment(rec, cfg);
    let view = Samples {
        base: 0,
        accel: PerChannel::from_fn(|c| rec.accel.get(c).as_slice()),
        recorded: rec.recorded,
    };
    let outcomes = measure_sequences(&view, &seg.sequences, fs, cfg);
    Ok(finish(
        rec.source.clone(),
        fs,
        rec.len(),
        cfg,
        seg,
        outcomes,
        rec.warnings.clone(),
        rec.damage.as_ref(),
        rec.recorded,
    ))
}

impl Measurement {
    /// The channels the recording carries.
    pub fn recorded(&self) -> ChannelSet {
        let mut s = ChannelSet::ALL;
        for &c in &self.not_recorded {
            s.remove(c);
        }
        s
    }
}

/// Samples `base..base + len` of the four channels, and which of them were recorded.
struct Samples<'a> {
    base: usize,
    accel: PerChannel<&'a [f32]>,
    recorded: ChannelSet,
}

/// Measure `seqs` from `view` (which holds their contexts), in parallel.
fn measure_sequences(
    view: &Samples,
    seqs: &[segment::Sequence],
    fs: f64,
    cfg: &Config,
) -> Vec<Result<SequenceResult, Rejected>> {
    seqs.par_iter()
        .map(|s| measure_sequence(view, s, fs, cfg))
        .collect()
}

/// The measurement from the segmentation, the outcome of each sequence (in order) and the
/// reader's warnings and damage.
#[allow(clippy::too_many_arguments)]
fn finish(
    source: String,
    fs: f64,
    len: usize,
    cfg: &Config,
    seg: segment::Segmentation,
    outcomes: Vec<Result<SequenceResult, Rejected>>,
    mut warnings: Vec<String>,
    damage: Option<&bogieval_core::recording::Damage>,
    recorded: ChannelSet,
) -> Measurement {
    let mut sequences = Vec::with_capacity(outcomes.len());
    let mut rejected = seg.rejected;
    for o in outcomes {
        match o {
            Ok(r) => sequences.push(r),
            Err(r) => rejected.push(r),
        }
    }
    rejected.sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
    // Every reader words its damage among its warnings; say it here only for a recording
    // that does not (one built by hand), so it is said once either way.
    if let Some(d) = damage
        && !warnings.iter().any(|w| says_damage(w, d.byte_offset))
    {
        warnings.push(damage_warning(
            &source,
            d.byte_offset,
            &d.message,
            d.last_good_t_s,
        ));
    }
    warnings.extend(seg.warnings);
    let speed_profile = decimate_profile(&seg.speed_track);
    Measurement {
        source,
        sample_rate_hz: fs,
        duration_s: len as f64 / fs,
        filter: cfg.filter.clone(),
        not_recorded: recorded.missing().collect(),
        sequences,
        rejected,
        warnings,
        speed_track: seg.speed_track,
        speed_profile,
    }
}

/// The Welch segment length for windows of `window_len` samples at `fs`: the power of two
/// nearest [`PSD_SEGMENT_S`] * fs, no longer than the window; `None` below 2 samples.
pub fn psd_nfft(fs: f64, window_len: usize) -> Option<usize> {
    let want = (PSD_SEGMENT_S * fs).max(2.0);
    let up = (want.round() as usize).next_power_of_two();
    let nearest = if up as f64 / want > want / (up / 2).max(1) as f64 {
        (up / 2).max(2)
    } else {
        up
    };
    let mut n = nearest;
    while n > window_len {
        n /= 2;
    }
    (n >= 2).then_some(n)
}

fn measure_sequence(
    view: &Samples,
    s: &segment::Sequence,
    fs: f64,
    cfg: &Config,
) -> Result<SequenceResult, Rejected> {
    let f = &cfg.filter;
    let band = Band::for_speed(s.speed_kmh, f.wavelength_min_m, f.wavelength_max_m);
    let filter = BandPass::with_design_rate(band, f, fs).map_err(|e| Rejected {
        t_start_s: s.t_start_s,
        t_end_s: s.t_end_s,
        kind: RejectKind::Data,
        reason: format!(
            "sequence {} at {:.1} km/h cannot be filtered: {e}",
            s.index, s.speed_kmh
        ),
    })?;
    let cut = s.window.start - s.context.start..s.window.end - s.context.start;
    let window = s.window.start - view.base..s.window.end - view.base;
    let context = s.context.start - view.base..s.context.end - view.base;
    // The four PSDs and the filtering are independent: run them side by side, so the few
    // sequences that become final at a time still keep every core busy.
    let (psd, rms_out) = rayon::join(
        || {
            // PSDs of the unfiltered window, channel by channel.
            psd_nfft(fs, s.window.len()).map(|n| {
                let per: Vec<Psd> = CHANNELS
                    .par_iter()
                    .map(|&c| {
                        let lane: Vec<f64> = view.accel.get(c)[window.clone()]
                            .iter()
                            .map(|&v| f64::from(v))
                            .collect();
                        welch(&lane, fs, n, 0.5)
                            .expect("nfft fits the window")
                            .truncated(PSD_MAX_HZ)
                    })
                    .collect();
                let [a, b, c, d]: [Psd; 4] = per.try_into().expect("four channels");
                PerChannel::from_array([a, b, c, d])
            })
        },
        || {
            let buf = filter_lanes(&view.accel, context.clone(), &filter, fs)
                .expect("band checked against fs at design");
            rms_lanes(&buf[cut])
        },
    );
    Ok(SequenceResult {
        index: s.index,
        t_start_s: s.t_start_s,
        t_end_s: s.t_end_s,
        speed_kmh: s.speed_kmh,
        speed_spread_kmh: s.speed_spread_kmh,
        band,
        rms: PerChannel::from_fn(|c| {
            if view.recorded.contains(c) {
                rms_out[c.index()]
            } else {
                f64::NAN
            }
        }),
        psd,
    })
}

/// The four channels over `range` (sample indices into `accel`) interleaved, as f64, and
/// band-passed together by `filter` at `fs`: how every sequence's context is filtered, the
/// simulated ones of the deterministic route included.
pub fn filter_lanes(
    accel: &PerChannel<&[f32]>,
    range: std::ops::Range<usize>,
    filter: &BandPass,
    fs: f64,
) -> Result<Vec<[f64; 4]>, SignalError> {
    let ch = CHANNELS.map(|c| &accel.get(c)[range.clone()]);
    let mut buf: Vec<[f64; 4]> = (0..range.len())
        .map(|i| std::array::from_fn(|k| f64::from(ch[k][i])))
        .collect();
    filter.try_apply_lanes(&mut buf, fs)?;
    Ok(buf)
}

fn decimate_profile(track: &SpeedTrack) -> Vec<(f64, f64)> {
    let total = track.samples.len();
    let stride = total.div_ceil(PROFILE_MAX_POINTS).max(1);
    let mut out = Vec::with_capacity(total.min(PROFILE_MAX_POINTS) + 2 * track.pieces.len());
    for r in &track.piece_ranges {
        let piece = &track.samples[r.clone()];
        for (k, p) in piece.iter().enumerate() {
            if k % stride == 0 || k + 1 == piece.len() {
                out.push((p.t_s, p.speed_kmh));
            }
        }
    }
    out
}

/// Mean, extremes and sample standard deviation of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Arithmetic mean.
    pub mean: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Sample standard deviation (n - 1 in the denominator); `None` for fewer than 2 values.
    pub sd: Option<f64>,
}

impl Stats {
    /// The statistics of `values` (non-empty).
    pub fn of(values: &[f64]) -> Stats {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.len() >= 2).then(|| {
            (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        });
        Stats {
            mean,
            min: values.iter().cloned().fold(f64::INFINITY, f64::min),
            max: values.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            sd,
        }
    }
}

/// One group of sequences of about the same speed, and its statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupStats {
    /// The members' [`SequenceResult::index`] values, in time order.
    pub members: Vec<usize>,
    /// Number of sequences.
    pub n: usize,
    /// Mean of the members' speeds, km/h (all sequences are equally long).
    pub speed_mean_kmh: f64,
    /// Lowest member speed, km/h.
    pub speed_min_kmh: f64,
    /// Highest member speed, km/h.
    pub speed_max_kmh: f64,
    /// RMS statistics per channel, m/s^2.
    pub rms: PerChannel<Stats>,
    /// Bin-by-bin mean of the members' PSDs, when they all have one.
    pub psd_mean: Option<PerChannel<Psd>>,
}

/// Group `m`'s sequences by speed (all within `width_kmh`, see [`segment::group`]) and give
/// each group's statistics; groups in increasing speed.
pub fn group_stats(m: &Measurement, width_kmh: f64) -> Vec<GroupStats> {
    let speeds: Vec<f64> = m.sequences.iter().map(|s| s.speed_kmh).collect();
    segment::group(&speeds, width_kmh)
        .into_iter()
        .map(|members| {
            let seqs: Vec<&SequenceResult> = members.iter().map(|&i| &m.sequences[i]).collect();
            let sp: Vec<f64> = seqs.iter().map(|s| s.speed_kmh).collect();
            let sp = Stats::of(&sp);
            let rms = PerChannel::from_fn(|c| {
                let v: Vec<f64> = seqs.iter().map(|s| *s.rms.get(c)).collect();
                Stats::of(&v)
            });
            let psd_mean = if seqs.iter().all(|s| s.psd.is_some()) {
                let per: Option<Vec<Psd>> = CHANNELS
                    .iter()
                    .map(|&c| {
                        let ps = seqs
                            .iter()
                            .map(|s| s.psd.as_ref().expect("all some").get(c));
                        psd::average(ps).ok().flatten()
                    })
                    .collect();
                per.map(|v| {
                    let [a, b, c, d]: [Psd; 4] = v.try_into().expect("four channels");
                    PerChannel::from_array([a, b, c, d])
                })
            } else {
                None
            };
            GroupStats {
                members: seqs.iter().map(|s| s.index).collect(),
                n: seqs.len(),
                speed_mean_kmh: sp.mean,
                speed_min_kmh: sp.min,
                speed_max_kmh: sp.max,
                rms,
                psd_mean,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nfft_choice() {
        assert_eq!(psd_nfft(2048.0, 40960), Some(8192));
        assert_eq!(psd_nfft(2048.0, 5000), Some(4096));
        assert_eq!(psd_nfft(512.0, 10240), Some(2048));
        assert_eq!(psd_nfft(1000.0, 20000), Some(4096));
        assert_eq!(psd_nfft(2048.0, 1), None);
    }

    #[test]
    fn stats_use_n_minus_one() {
        let s = Stats::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((s.mean, s.min, s.max), (2.5, 1.0, 4.0));
        assert!((s.sd.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(Stats::of(&[7.0]).sd, None);
    }
}
