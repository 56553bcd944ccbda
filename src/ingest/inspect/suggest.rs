//! A suggested `[channels]` map for a file, from its signal names and unit metadata.
//!
//! Certain: a signal the reader finds anyway under the config (its `[channels.<q>]` table, or
//! a default name such as `/accel/axle1`, `axle1`, `speed_kmh`). Guessed: a signal whose name
//! reads as the quantity. Names are cut into words (at non-letters, letter/digit changes and
//! camel case: `AB1_Z` -> `ab 1 z`, `/bogie/axlebox1/imu` + `linear_acceleration.z` ->
//! `bogie axlebox 1 imu linear acceleration z`) and scored:
//!
//! - an acceleration needs a place word (axle-box: `axle`, `axlebox`, `ab`, `achslager`,
//!   `wheelset`/`ws`, `radsatz`/`rs`, `journal`; frame: `frame`/`fr`, `bf`, `rahmen`,
//!   `drehgestell`/`dg`, or `bogie` without an axle-box word) and its number (`1`/`2`, `front`/`rear`, `lead`/`trail`); a
//!   vertical word (`z`, `vert`) or an acceleration unit counts for it, a horizontal word (`x`,
//!   `y`, `lat`) against it;
//! - the speed needs a speed word (`speed`, `velocity`, `geschwindigkeit`, `kmh`, `sog`) or a
//!   speed unit; a GNSS word (`gps`, `gnss`) counts for it, negative values against it;
//! - rotations, orientations, covariances, temperatures and the like never count.
//!
//! A guess is made only when one signal scores highest; otherwise the table is left out, with
//! the tied names in a comment. A signal is used for one quantity at most.

use super::SignalSummary;
use crate::channel::Channel;
use crate::config::{Config, Quantity};
use crate::ingest::assemble::map::lookup;
use crate::ingest::source::SignalInfo;
use crate::units;
use serde::Serialize;
use std::fmt::Write as _;

/// The suggestion for one quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Suggested {
    /// `axle1` ... `frame2`, `speed`.
    pub quantity: &'static str,
    /// Index of the signal in the inspection's list, if one was found.
    pub signal: Option<usize>,
    /// Its `source` and `field`.
    pub source: Option<String>,
    pub field: Option<String>,
    /// True when the reader finds this signal anyway (a default name or the config's table);
    /// false for a guess from the name.
    pub certain: bool,
    /// Why: the default name, or the words that matched.
    pub reason: String,
    /// The file gives a unit bogieval does not know: the table must say the values' unit.
    pub unit_unknown: Option<String>,
    /// The names that tied for it when no single one could be chosen.
    pub tied: Vec<String>,
}

/// Words of a name (see the module docs), lower case.
pub fn words(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev: Option<char> = None;
    for ch in s.chars() {
        if !ch.is_alphanumeric() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            prev = None;
            continue;
        }
        if let Some(p) = prev {
            let split = p.is_ascii_digit() != ch.is_ascii_digit()
                || (p.is_lowercase() && ch.is_uppercase());
            if split && !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
        }
        cur.extend(ch.to_lowercase());
        prev = Some(ch);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// `name` without the bracketed units exporters put in column names (`axle box 1 (m/s^2)`,
/// `FR1_Z [g]`), whose digits and letters would otherwise read as words (the `2` of `m/s^2`
/// as a second axle). A bracket that does not hold a known unit stays.
pub fn without_units(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut rest = name;
    while let Some(open) = rest.find(['(', '[']) {
        let close_ch = if rest[open..].starts_with('(') {
            ')'
        } else {
            ']'
        };
        let Some(len) = rest[open + 1..].find(close_ch) else {
            break;
        };
        let inner = rest[open + 1..open + 1 + len].trim();
        let is_unit =
            units::parse_accel_unit(inner).is_some() || units::parse_speed_unit(inner).is_some();
        out.push_str(&rest[..open]);
        if !is_unit {
            out.push_str(&rest[open..open + len + 2]);
        }
        rest = &rest[open + len + 2..];
    }
    out.push_str(rest);
    out
}

const AXLE: &[&str] = &[
    "axle",
    "axlebox",
    "ab",
    "achse",
    "achslager",
    "wheelset",
    "ws",
    "radsatz",
    "rs",
    "journal",
    "jb",
];
const FRAME: &[&str] = &[
    "frame",
    "fr",
    "bf",
    "bogieframe",
    "rahmen",
    "drehgestell",
    "drehgestellrahmen",
    "dg",
];
const FIRST: &[&str] = &["1", "front", "lead", "leading", "vorne"];
const SECOND: &[&str] = &["2", "rear", "trail", "trailing", "hinten"];
const VERTICAL: &[&str] = &["z", "vert", "vertical", "up"];
const HORIZONTAL: &[&str] = &["x", "y", "lat", "lateral", "long", "longitudinal"];
const SPEED: &[&str] = &[
    "speed",
    "velocity",
    "geschwindigkeit",
    "kmh",
    "sog",
    "groundspeed",
];
const GNSS: &[&str] = &["gps", "gnss", "nav", "fix"];
const NEVER: &[&str] = &[
    "angular",
    "gyro",
    "orientation",
    "quaternion",
    "covariance",
    "temperature",
    "temp",
    "voltage",
    "status",
    "stamp",
    "sec",
    "nanosec",
    "seq",
    "heading",
    "latitude",
    "longitude",
    "altitude",
];

fn any(w: &[String], set: &[&str]) -> Option<String> {
    w.iter().find(|x| set.contains(&x.as_str())).cloned()
}

/// The score of signal `s` (words `w`) as quantity `q`, with the words that matched; `None`
/// when it cannot be it.
fn score(q: Quantity, w: &[String], s: &SignalSummary) -> Option<(i32, String)> {
    if any(w, NEVER).is_some() {
        return None;
    }
    let unit = s.unit.as_deref();
    let accel_unit = unit.and_then(units::parse_accel_unit);
    let speed_unit = unit.and_then(units::parse_speed_unit);
    let mut why = Vec::new();
    let mut pts = 0;
    match q {
        Quantity::Accel(c) => {
            if speed_unit.is_some() {
                return None;
            }
            let axle = any(w, AXLE);
            let place = if c.is_axle() {
                axle
            } else {
                any(w, FRAME).or_else(|| {
                    axle.is_none()
                        .then(|| any(w, &["bogie", "drehgestell"]))
                        .flatten()
                })
            };
            let place = place?;
            let (mine, other) = match c {
                Channel::Axle1 | Channel::Frame1 => (FIRST, SECOND),
                Channel::Axle2 | Channel::Frame2 => (SECOND, FIRST),
            };
            let n = any(w, mine)?;
            if any(w, other).is_some() {
                return None;
            }
            let what = if c.is_axle() { "axle-box" } else { "frame" };
            why.push(format!("{what} `{place}`, number `{n}`"));
            pts += 4;
            if let Some(v) = any(w, VERTICAL) {
                why.push(format!("vertical `{v}`"));
                pts += 2;
            } else if let Some(h) = any(w, HORIZONTAL) {
                why.push(format!("horizontal `{h}`"));
                pts -= 3;
            }
            if let Some(u) = accel_unit {
                why.push(format!("unit {}", u.name));
                pts += 1;
            }
        }
        Quantity::Speed => {
            if accel_unit.is_some() {
                return None;
            }
            if let Some(k) = any(w, SPEED) {
                why.push(format!("speed `{k}`"));
                pts += 4;
            }
            if let Some(u) = speed_unit {
                why.push(format!("unit {}", u.name));
                pts += 4;
            }
            if pts == 0 {
                return None;
            }
            // A velocity vector's forward component (ROS: x ahead) is the speed; its other
            // components are not.
            if let Some(h) = any(w, &["y", "z", "lat", "lateral", "vert", "vertical", "up"]) {
                why.push(format!("not forward `{h}`"));
                pts -= 2;
            }
            if let Some(g) = any(w, GNSS) {
                why.push(format!("GNSS `{g}`"));
                pts += 1;
            }
            if s.min.is_some_and(|m| m < -1.0) {
                why.push("negative values".into());
                pts -= 3;
            }
        }
    }
    Some((pts, why.join(", ")))
}

/// The name a signal is listed by in comments.
fn label(i: &SignalInfo) -> String {
    match &i.field {
        Some(f) => format!("{} {f}", i.name),
        None => i.name.clone(),
    }
}

/// The suggestion for every quantity (see the module docs).
pub fn suggest(infos: &[SignalInfo], sums: &[SignalSummary], cfg: &Config) -> Vec<Suggested> {
    let mut out: Vec<Suggested> = Quantity::ALL
        .iter()
        .map(|&q| Suggested {
            quantity: q.name(),
            signal: None,
            source: None,
            field: None,
            certain: false,
            reason: String::new(),
            unit_unknown: None,
            tied: Vec::new(),
        })
        .collect();
    let mut used = vec![false; infos.len()];
    // What the reader finds anyway.
    for (k, &q) in Quantity::ALL.iter().enumerate() {
        if let Ok(Some(i)) = lookup(infos, &cfg.channels, q, "") {
            out[k].signal = Some(i);
            out[k].certain = true;
            out[k].reason = match cfg.channels.map(q) {
                Some(_) => format!("from the config's [channels.{}] table", q.name()),
                None => "found by its default name".to_string(),
            };
            used[i] = true;
        }
    }
    let word_lists: Vec<Vec<String>> = infos
        .iter()
        .map(|i| {
            let mut w = words(&without_units(&i.name));
            if let Some(f) = &i.field {
                w.extend(words(f));
            }
            w
        })
        .collect();
    // Guesses, best first, so a signal goes to the quantity it fits best.
    let mut cands: Vec<(i32, usize, usize, String)> = Vec::new();
    for (k, &q) in Quantity::ALL.iter().enumerate() {
        if out[k].signal.is_some() {
            continue;
        }
        for (i, w) in word_lists.iter().enumerate() {
            if used[i] {
                continue;
            }
            if let Some((pts, why)) = score(q, w, &sums[i]) {
                cands.push((pts, k, i, why));
            }
        }
    }
    cands.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    for (k, _) in Quantity::ALL.iter().enumerate() {
        if out[k].signal.is_some() {
            continue;
        }
        let mine: Vec<&(i32, usize, usize, String)> =
            cands.iter().filter(|c| c.1 == k && !used[c.2]).collect();
        let Some(best) = mine.first() else { continue };
        let tied: Vec<usize> = mine.iter().filter(|c| c.0 == best.0).map(|c| c.2).collect();
        if tied.len() > 1 {
            out[k].tied = tied.iter().map(|&i| label(&infos[i])).collect();
            continue;
        }
        out[k].signal = Some(best.2);
        out[k].reason = format!("guess: {}", best.3);
        used[best.2] = true;
    }
    for s in &mut out {
        let Some(i) = s.signal else { continue };
        s.source = Some(infos[i].name.clone());
        s.field = infos[i].field.clone();
        let q = Quantity::ALL
            .into_iter()
            .find(|q| q.name() == s.quantity)
            .expect("a quantity");
        let has_table_unit = cfg.channels.map(q).is_some_and(|m| m.unit.is_some());
        if let Some(u) = infos[i].unit.as_deref().filter(|u| !u.trim().is_empty())
            && !has_table_unit
        {
            let known = match q {
                Quantity::Speed => units::parse_speed_unit(u).is_some(),
                Quantity::Accel(_) => units::parse_accel_unit(u).is_some(),
            };
            if !known {
                s.unit_unknown = Some(u.to_string());
            }
        }
    }
    out
}

/// A TOML string literal.
fn quoted(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The suggestion as a `[channels]` config section for file `source`, every guess marked.
pub fn to_toml(source: &str, sugg: &[Suggested], infos: &[SignalInfo]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Suggested channel map for {source} (bogieval inspect). Put it in a config file"
    );
    let _ = writeln!(
        s,
        "# (--config FILE); check every table marked \"guess\": it was matched by name."
    );
    for g in sugg {
        let _ = writeln!(s);
        let Some(i) = g.signal else {
            let why = if g.tied.is_empty() {
                "no signal reads as it by name".to_string()
            } else {
                format!("several signals read as it: {}", g.tied.join(", "))
            };
            let what = if g.quantity == "speed" {
                " (or give a GPS log with --gps)"
            } else {
                ""
            };
            let _ = writeln!(s, "# {}: {why}; fill in and uncomment{what}:", g.quantity);
            let _ = writeln!(s, "# [channels.{}]", g.quantity);
            let _ = writeln!(s, "# source = \"...\"");
            continue;
        };
        let info = &infos[i];
        let mut note = g.reason.clone();
        if let Some(u) = info.unit.as_deref().filter(|u| !u.trim().is_empty())
            && g.unit_unknown.is_none()
        {
            let _ = write!(note, "; unit from the file: {u}");
        }
        let _ = writeln!(s, "# {}: {note}", g.quantity);
        let _ = writeln!(s, "[channels.{}]", g.quantity);
        let _ = writeln!(s, "source = {}", quoted(&info.name));
        if let Some(f) = &info.field {
            let _ = writeln!(s, "field = {}", quoted(f));
        }
        if let Some(u) = &g.unit_unknown {
            let _ = writeln!(
                s,
                "# unit = \"...\"   # the file says {}, a unit bogieval does not know: give the values' unit",
                quoted(u)
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_fall_into_words() {
        assert_eq!(words("AB1_Z"), ["ab", "1", "z"]);
        assert_eq!(
            words("/bogie/axlebox1/imu"),
            ["bogie", "axlebox", "1", "imu"]
        );
        assert_eq!(words("AxleBox2Vert"), ["axle", "box", "2", "vert"]);
        assert_eq!(
            words("linear_acceleration.z"),
            ["linear", "acceleration", "z"]
        );
        assert_eq!(words("GPS/Speed"), ["gps", "speed"]);
    }

    #[test]
    fn bracketed_units_are_not_words() {
        assert_eq!(without_units("axle box 1 (m/s^2)"), "axle box 1 ");
        assert_eq!(without_units("FR2_Z [g]"), "FR2_Z ");
        assert_eq!(without_units("speed (km/h) [m/s]"), "speed  ");
        // Not a unit, or not closed: kept.
        assert_eq!(without_units("frame (rear) 2"), "frame (rear) 2");
        assert_eq!(without_units("axle (2"), "axle (2");
        assert_eq!(without_units("a [g) b"), "a [g) b");
    }
}
