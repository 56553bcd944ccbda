//! NMEA 0183 speed logs: RMC and VTG sentences (a hand parser for just these two).
//!
//! Why not the `nmea` crate: it keeps speed as f32 knots and times as chrono values, and its
//! errors do not carry the line; reading two sentence types with exact checksum, status and
//! timing rules takes less code here than adapting it, and every rule is visible and tested.
//!
//! Rules: the checksum (`*hh`, XOR of the bytes between `$` and `*`) must be present and right;
//! a sentence that fails it, is cut short or has unreadable fields is counted in
//! `bad_sentences` and skipped. RMC gives speed (knots x 1.852 -> km/h) and UTC time + date;
//! status `V` or mode `N` (no fix) is skipped and counted. VTG gives speed (the km/h field, or
//! knots x 1.852 when that is empty) at the time of the last RMC or GGA; when that epoch
//! already has an RMC speed the VTG is redundant and skipped; a VTG before any time is skipped
//! and counted. GGA is used only as a time source. An RMC without a date takes the last date,
//! and a time of day that falls by more than 12 h is the next day (midnight rollover); with
//! dates, the date itself carries the rollover.
//!
//! Times are s since 1970-01-01 00:00 UTC when a date was seen, otherwise s from 00:00 of an
//! unknown day 0 (`has_date` false).

use crate::IngestError;
use crate::clock::days_from_civil;
use std::io::{BufRead, BufReader, Read};

/// One GPS speed sample with its absolute time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    /// UTC, s since the Unix epoch (or since 00:00 of day 0 without a date).
    pub t_utc_s: f64,
    /// Ground speed, km/h.
    pub speed_kmh: f64,
    /// Line in the file (1-based).
    pub line: usize,
}

/// What an NMEA file held.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GpsLog {
    /// Speed samples in file order.
    pub samples: Vec<GpsFix>,
    /// Sentences with a bad or missing checksum, cut short or unreadable.
    pub bad_sentences: usize,
    /// Line and reason of the first bad sentence.
    pub first_bad: Option<(usize, String)>,
    /// RMC/VTG sentences without a fix (status V, mode N).
    pub no_fix: usize,
    /// VTG sentences with no time to attach them to.
    pub untimed: usize,
    /// Whether any RMC carried a date (times are then Unix UTC).
    pub has_date: bool,
    /// Things the user should know (counts of skipped sentences).
    pub warnings: Vec<String>,
}

fn parse_tod(s: &str) -> Option<f64> {
    if s.len() < 6 || !s.as_bytes()[..6].iter().all(u8::is_ascii_digit) {
        return None;
    }
    let h: f64 = s[0..2].parse().ok()?;
    let m: f64 = s[2..4].parse().ok()?;
    let sec: f64 = s[4..].parse().ok()?;
    if h >= 24.0 || m >= 60.0 || !(0.0..61.0).contains(&sec) {
        return None;
    }
    Some(h * 3600.0 + m * 60.0 + sec)
}

fn parse_date(s: &str) -> Option<i64> {
    if s.len() != 6 || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let d: i64 = s[0..2].parse().ok()?;
    let m: i64 = s[2..4].parse().ok()?;
    let y: i64 = s[4..6].parse().ok()?;
    if !(1..=31).contains(&d) || !(1..=12).contains(&m) {
        return None;
    }
    let y = if y < 80 { 2000 + y } else { 1900 + y };
    Some(days_from_civil(y, m, d))
}

/// A speed field that can be a ground speed: finite and not negative (`1e999` parses to
/// infinity, and the checksum does not catch a receiver that wrote it).
fn speed_ok(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// Check the checksum; returns the sentence body between `$` and `*`.
fn body(line: &str) -> Result<&str, String> {
    // NMEA 0183 is ASCII; the byte-position slicing below (and in the field parsers) relies
    // on it, so a line with any other byte (line noise, a binary blob) is a bad sentence.
    if !line.is_ascii() {
        return Err("bytes that are not ASCII in the sentence (line noise?)".into());
    }
    let start = line.find('$').ok_or("no `$` starting a sentence")?;
    let s = &line[start + 1..];
    let star = s
        .find('*')
        .ok_or("no `*hh` checksum (sentence cut short?)")?;
    let (b, rest) = (&s[..star], s[star + 1..].trim_end());
    if rest.len() < 2 {
        return Err("checksum cut short".into());
    }
    let want = u8::from_str_radix(&rest[..2], 16)
        .map_err(|_| format!("checksum `{}` is not hex", &rest[..2]))?;
    let got = b.bytes().fold(0u8, |a, c| a ^ c);
    if got != want {
        return Err(format!(
            "checksum {want:02X} in the sentence, computed {got:02X}"
        ));
    }
    Ok(b)
}

struct Clock {
    day: Option<i64>,
    last_tod: Option<f64>,
    day_index: i64,
}

impl Clock {
    fn at(&mut self, tod: f64, date: Option<i64>) -> f64 {
        match date {
            Some(d) => {
                self.day = Some(d);
            }
            None => {
                if let Some(last) = self.last_tod
                    && tod < last - 43200.0
                {
                    match &mut self.day {
                        Some(d) => *d += 1,
                        None => self.day_index += 1,
                    }
                }
            }
        }
        self.last_tod = Some(tod);
        self.day.unwrap_or(self.day_index) as f64 * 86400.0 + tod
    }
}

/// Parse an NMEA log. Errors only when the file cannot be read or holds no speed at all.
pub fn parse(reader: impl Read, source: &str) -> Result<GpsLog, IngestError> {
    let mut log = GpsLog::default();
    let mut clock = Clock {
        day: None,
        last_tod: None,
        day_index: 0,
    };
    // Time of the current epoch and whether an RMC gave its speed.
    let mut epoch: Option<f64> = None;
    let mut epoch_has_speed = false;
    let mut r = BufReader::new(reader);
    let mut raw = Vec::new();
    let mut lineno = 0usize;
    let bad = |log: &mut GpsLog, line: usize, why: String| {
        log.bad_sentences += 1;
        if log.first_bad.is_none() {
            log.first_bad = Some((line, why));
        }
    };
    loop {
        raw.clear();
        let n = r
            .read_until(b'\n', &mut raw)
            .map_err(|e| IngestError::io(source, e))?;
        if n == 0 {
            break;
        }
        lineno += 1;
        let line = String::from_utf8_lossy(&raw);
        let line = line.trim_start_matches('\u{feff}').trim();
        if line.is_empty() {
            continue;
        }
        let b = match body(line) {
            Ok(b) => b,
            Err(why) => {
                bad(&mut log, lineno, why);
                continue;
            }
        };
        let f: Vec<&str> = b.split(',').collect();
        let kind = f[0].get(2..).unwrap_or("");
        match kind {
            "RMC" => {
                if f.len() < 10 {
                    bad(
                        &mut log,
                        lineno,
                        format!("RMC with {} fields, expected at least 10", f.len()),
                    );
                    continue;
                }
                let Some(tod) = parse_tod(f[1]) else {
                    bad(&mut log, lineno, format!("RMC time `{}`", f[1]));
                    continue;
                };
                let date = if f[9].is_empty() {
                    None
                } else {
                    match parse_date(f[9]) {
                        Some(d) => Some(d),
                        None => {
                            bad(&mut log, lineno, format!("RMC date `{}`", f[9]));
                            continue;
                        }
                    }
                };
                let t = clock.at(tod, date);
                log.has_date |= date.is_some();
                epoch = Some(t);
                epoch_has_speed = false;
                let mode_n = f.get(12).is_some_and(|m| m.starts_with('N'));
                if f[2] != "A" || mode_n {
                    log.no_fix += 1;
                    continue;
                }
                let Some(knots) = f[7].parse::<f64>().ok().filter(|k| speed_ok(*k)) else {
                    bad(&mut log, lineno, format!("RMC speed `{}`", f[7]));
                    continue;
                };
                log.samples.push(GpsFix {
                    t_utc_s: t,
                    speed_kmh: knots * 1.852,
                    line: lineno,
                });
                epoch_has_speed = true;
            }
            "GGA" => {
                if let Some(tod) = f.get(1).and_then(|s| parse_tod(s)) {
                    let t = clock.at(tod, None);
                    if epoch != Some(t) {
                        epoch = Some(t);
                        epoch_has_speed = false;
                    }
                }
            }
            "VTG" => {
                if f.len() < 9 || f[2] != "T" || f[6] != "N" || f[8] != "K" {
                    bad(
                        &mut log,
                        lineno,
                        "VTG fields not in the NMEA 2.x layout".into(),
                    );
                    continue;
                }
                if f.get(9).is_some_and(|m| m.starts_with('N')) {
                    log.no_fix += 1;
                    continue;
                }
                let speed = if !f[7].is_empty() {
                    f[7].parse::<f64>().ok()
                } else {
                    f[5].parse::<f64>().ok().map(|k| k * 1.852)
                }
                .filter(|v| speed_ok(*v));
                let Some(speed) = speed else {
                    if f[5].is_empty() && f[7].is_empty() {
                        log.no_fix += 1;
                    } else {
                        bad(
                            &mut log,
                            lineno,
                            format!("VTG speed `{}` / `{}`", f[5], f[7]),
                        );
                    }
                    continue;
                };
                match epoch {
                    None => log.untimed += 1,
                    Some(_) if epoch_has_speed => {}
                    Some(t) => {
                        log.samples.push(GpsFix {
                            t_utc_s: t,
                            speed_kmh: speed,
                            line: lineno,
                        });
                        epoch_has_speed = true;
                    }
                }
            }
            _ => {}
        }
    }
    if log.bad_sentences > 0 {
        let (l, why) = log.first_bad.clone().unwrap_or_default();
        log.warnings.push(format!(
            "{source}: {} bad NMEA sentence(s) skipped (bad checksum, cut short or unreadable); the first on line {l}: {why}",
            log.bad_sentences
        ));
    }
    if log.no_fix > 0 {
        log.warnings.push(format!(
            "{source}: {} sentence(s) without a GPS fix (RMC status V or mode N) skipped",
            log.no_fix
        ));
    }
    if log.untimed > 0 {
        log.warnings.push(format!(
            "{source}: {} VTG sentence(s) before any RMC/GGA time skipped (no time to attach them to)",
            log.untimed
        ));
    }
    if log.samples.is_empty() {
        return Err(IngestError::format(
            source,
            format!(
                "no GPS speed in the NMEA log ({lineno} lines, {} bad sentences, {} without a fix{}); expected RMC or VTG sentences with a fix",
                log.bad_sentences,
                log.no_fix,
                log.first_bad
                    .as_ref()
                    .map(|(l, why)| format!("; the first bad one on line {l}: {why}"))
                    .unwrap_or_default()
            ),
        ));
    }
    Ok(log)
}
