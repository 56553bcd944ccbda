//! Separate GPS files: CSV (`time_s, speed_kmh`, names from `channels.time_column` and
//! `channels.speed_column`) or NMEA 0183 (see [`super::nmea`]), and merging them into a
//! recording.

use super::csv::read::{detect_delimiter, parse_num};
use super::nmea;
use crate::IngestError;
use bogieval_core::config::Config;
use bogieval_core::recording::{Recording, SpeedSample};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Which clock a GPS file's times are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpsClock {
    /// s from the recording's first sample (GPS CSV).
    Recording,
    /// UTC, s since the Unix epoch (NMEA with dates).
    UnixUtc,
    /// s from 00:00 of an unknown day (NMEA without dates).
    TimeOfDay,
}

/// A GPS file's speeds with the clock they are on.
#[derive(Debug, Clone, PartialEq)]
pub struct GpsTrack {
    /// Speed samples; `t_s` on `clock`, `gps_time_offset_s` already added.
    pub samples: Vec<SpeedSample>,
    pub clock: GpsClock,
    pub warnings: Vec<String>,
}

fn is_nmea(path: &Path, head: &[u8]) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if matches!(ext.as_deref(), Some("nmea" | "nma")) {
        return true;
    }
    let text = String::from_utf8_lossy(head);
    text.trim_start_matches('\u{feff}')
        .lines()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| l.trim_start().starts_with('$'))
}

/// Read a GPS file: speeds with `t_s` = the file's time + `channels.gps_time_offset_s` (for
/// NMEA the file's time is UTC, s since the Unix epoch, or s of the day without dates).
pub fn read_gps(path: &Path, cfg: &Config) -> Result<Vec<SpeedSample>, IngestError> {
    read_gps_track(path, cfg).map(|t| t.samples)
}

/// Like [`read_gps`], also saying which clock the times are on.
pub fn read_gps_track(path: &Path, cfg: &Config) -> Result<GpsTrack, IngestError> {
    let source = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| IngestError::io(&source, e))?;
    let off = cfg.channels.gps_time_offset_s;
    if is_nmea(path, &bytes[..bytes.len().min(4096)]) {
        let log = nmea::parse(&bytes[..], &source)?;
        Ok(GpsTrack {
            samples: log
                .samples
                .iter()
                .map(|f| SpeedSample {
                    t_s: f.t_utc_s + off,
                    speed_kmh: f.speed_kmh,
                })
                .collect(),
            clock: if log.has_date {
                GpsClock::UnixUtc
            } else {
                GpsClock::TimeOfDay
            },
            warnings: log.warnings,
        })
    } else {
        let mut samples = read_gps_csv(
            &bytes[..],
            &source,
            &cfg.channels.time_column,
            &cfg.channels.speed_column,
        )?;
        for s in &mut samples {
            s.t_s += off;
        }
        Ok(GpsTrack {
            samples,
            clock: GpsClock::Recording,
            warnings: Vec::new(),
        })
    }
}

/// A GPS CSV: header with the time and speed columns; empty speed cells skipped.
pub fn read_gps_csv(
    reader: impl Read,
    source: &str,
    time_col: &str,
    speed_col: &str,
) -> Result<Vec<SpeedSample>, IngestError> {
    let r = BufReader::new(reader);
    let mut header: Option<(Vec<String>, char, usize, usize)> = None;
    let mut out: Vec<SpeedSample> = Vec::new();
    let mut prev_line = 0;
    for (i, line) in r.lines().enumerate() {
        let lineno = i + 1;
        let line = line.map_err(|e| IngestError::io(source, e))?;
        let l = line.trim_start_matches('\u{feff}').trim_end_matches('\r');
        if l.trim().is_empty() || l.trim_start().starts_with('#') {
            continue;
        }
        let Some((names, d, ti, si)) = &header else {
            let d = detect_delimiter(l) as char;
            let names: Vec<String> = l
                .split(d)
                .map(|c| c.trim().trim_matches('"').to_string())
                .collect();
            let find = |w: &str| names.iter().position(|n| n.eq_ignore_ascii_case(w));
            let (Some(ti), Some(si)) = (find(time_col), find(speed_col)) else {
                return Err(IngestError::Text {
                    file: source.to_string(),
                    line: lineno,
                    column: None,
                    found: format!("header `{l}`"),
                    expected: format!("a header with the columns `{time_col}` and `{speed_col}`"),
                });
            };
            header = Some((names, d, ti, si));
            continue;
        };
        let cells: Vec<&str> = l.split(*d).collect();
        if cells.len() != names.len() {
            return Err(IngestError::Text {
                file: source.to_string(),
                line: lineno,
                column: None,
                found: format!("{} cells", cells.len()),
                expected: format!("{} cells as in the header", names.len()),
            });
        }
        let dc = *d == ';';
        let num = |k: usize| {
            let c = cells[k].trim().trim_matches('"');
            parse_num(c, dc)
                .filter(|v| v.is_finite())
                .ok_or_else(|| IngestError::Text {
                    file: source.to_string(),
                    line: lineno,
                    column: Some(format!("{} (`{}`)", k + 1, names[k])),
                    found: format!("`{c}` is not a finite number"),
                    expected: "a number".into(),
                })
        };
        if cells[*si].trim().is_empty() {
            continue;
        }
        let t = num(*ti)?;
        let v = num(*si)?;
        if let Some(p) = out.last()
            && t <= p.t_s
        {
            return Err(IngestError::Text {
                file: source.to_string(),
                line: lineno,
                column: Some(format!("{} (`{}`)", ti + 1, names[*ti])),
                found: format!("time {t} s not after {} s on line {prev_line}", p.t_s),
                expected: "times increasing from row to row".into(),
            });
        }
        prev_line = lineno;
        out.push(SpeedSample {
            t_s: t,
            speed_kmh: v,
        });
    }
    if header.is_none() {
        return Err(IngestError::format(
            source,
            "empty GPS file: expected a header and rows",
        ));
    }
    if out.is_empty() {
        return Err(IngestError::format(
            source,
            "no speed samples in the GPS file",
        ));
    }
    Ok(out)
}

/// Replace `rec.speed` with a GPS file's speeds, aligned on the recording's time base.
pub fn merge_into(rec: &mut Recording, path: &Path, cfg: &Config) -> Result<(), IngestError> {
    let track = read_gps_track(path, cfg)?;
    let source = path.display().to_string();
    rec.warnings.extend(track.warnings);
    let shift = match track.clock {
        GpsClock::Recording => 0.0,
        GpsClock::UnixUtc if rec.t0_abs_ns > 0 => rec.t0_abs_ns as f64 / 1e9,
        GpsClock::UnixUtc | GpsClock::TimeOfDay => {
            let first = track.samples[0].t_s - cfg.channels.gps_time_offset_s;
            rec.warnings.push(format!(
                "{source}: the recording has no absolute time, so the first GPS fix is taken as its start (plus gps_time_offset_s = {} s); set channels.gps_time_offset_s if the clocks differ",
                cfg.channels.gps_time_offset_s
            ));
            first
        }
    };
    if !rec.speed.is_empty() {
        rec.warnings.push(format!(
            "{source}: its {} speed samples replace the {} in {}",
            track.samples.len(),
            rec.speed.len(),
            rec.source
        ));
    }
    let mut samples: Vec<SpeedSample> = track
        .samples
        .iter()
        .map(|s| SpeedSample {
            t_s: s.t_s - shift,
            speed_kmh: s.speed_kmh,
        })
        .collect();
    samples.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let dur = rec.duration_s();
    let (a, b) = (samples[0].t_s, samples[samples.len() - 1].t_s);
    if b < 0.0 || a > dur {
        rec.warnings.push(format!(
            "{source}: GPS times {a:.3} to {b:.3} s do not overlap the recording (0 to {dur:.3} s); check channels.gps_time_offset_s"
        ));
    }
    rec.speed = samples;
    Ok(())
}
