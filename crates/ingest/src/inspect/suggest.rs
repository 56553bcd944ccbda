//! A suggested `[channels]` map for a file, from its signal names and unit metadata.
//!
//! Certain: a signal the reader finds anyway under the config (its `[channels.<q>]` table, or
//! a default name such as `/accel/axle1`, `axle1`, `speed_kmh`). Guessed: a signal whose name
//! reads as the quantity. A unit in brackets (`AB1_Z [g]`) and a unit the name's last word
//! spells (see below) are taken off; the rest is cut into words (at non-letters, letter/digit
//! changes and camel case: `AB1_Z` -> `ab 1 z`, `/bogie/axlebox1/imu` + `linear_acceleration.z`
//! -> `bogie axlebox 1 imu linear acceleration z`) and scored:
//!
//! - an acceleration needs a place word (axle-box: `axle`, `axlebox`, `ab`, `achslager`,
//!   `wheelset`/`ws`, `radsatz`/`rs`, `journal`; frame: `frame`/`fr`, `bf`, `rahmen`,
//!   `drehgestell`/`dg`, or `bogie` without an axle-box word) and its number (`1`/`2`,
//!   `front`/`rear`, `lead`/`trail`), and not the other number; a vertical word (`z`, `vert`)
//!   or an acceleration unit counts for it, a horizontal word (`x`, `y`, `lat`) against it; a
//!   speed unit rules it out;
//! - the speed needs a speed word (`speed`, `velocity`, `geschwindigkeit`, `kmh`, `sog`) or a
//!   speed unit; a GNSS word (`gps`, `gnss`, `nav`, `fix`) counts for it, a word that is not
//!   forward (`y`, `z`, `lat`, `vert`) and negative values against it; an acceleration unit
//!   rules it out;
//! - rotations, orientations, covariances, temperatures and the like never count.
//!
//! A guess is made only when one signal scores highest; otherwise the table is left out, with
//! the tied names in a comment. A signal is used for one quantity at most.
//!
//! Units: the file's unit metadata, else the unit the name's last word spells (the field's,
//! for an MCAP signal): `ground.speed_knots`, `speed_kmh`, `v_mps`, `AB1_Z_ms2`, `FR1_Z_g`,
//! `_mg`, `speedKnots`, read by [`units::parse_accel_unit`] and [`units::parse_speed_unit`],
//! so the spellings are the ones a `unit` key takes. It counts for a quantity as a file's unit
//! does, and when the file gives none it is written as the table's `unit` (certain tables
//! too: a default name says nothing of the unit), its comment marking it a guess from the
//! name. A unit the file gives that bogieval does not know leaves `unit` to the user, with the
//! reason; a config table that gives `unit` is left as it is.

use super::SignalSummary;
use crate::assemble::map::lookup;
use crate::source::SignalInfo;
use bogieval_core::channel::Channel;
use bogieval_core::config::{Config, Quantity};
use bogieval_core::units;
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
    /// The file gives no unit but the name's last word is one (`ground.speed_knots`,
    /// `AB1_Z_g`): its canonical spelling, written as the table's `unit` and marked a guess.
    pub unit_from_name: Option<&'static str>,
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

/// A unit a signal's name carries in its last word.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NameUnit {
    Accel(units::AccelUnit),
    Speed(units::SpeedUnit),
}

impl NameUnit {
    fn of(word: &str) -> Option<NameUnit> {
        units::parse_accel_unit(word)
            .map(NameUnit::Accel)
            .or_else(|| units::parse_speed_unit(word).map(NameUnit::Speed))
    }

    /// The canonical spelling (`g`, `km/h`).
    pub fn name(self) -> &'static str {
        match self {
            NameUnit::Accel(u) => u.name,
            NameUnit::Speed(u) => u.name,
        }
    }
}

/// `name` split before its last word when that word is a unit bogieval knows (as
/// [`units::parse_accel_unit`] and [`units::parse_speed_unit`] read it): `speed_knots` ->
/// (`speed_`, knots), `AB1_Z_mps2` -> (`AB1_Z_`, m/s^2), `vKmh` -> (`v`, km/h). The last word is
/// the run of letters and digits at the end (digits kept with it, so `ms2` is one word), else
/// its last camel-case part. The rest is the name's words without the unit's, whose letters
/// and digits would otherwise read as words (the `2` of `ms2` as a second axle).
pub fn unit_word(name: &str) -> (&str, Option<NameUnit>) {
    let body = name.trim_end_matches(|c: char| !c.is_alphanumeric());
    let start = body
        .char_indices()
        .rev()
        .find(|&(_, c)| !c.is_alphanumeric())
        .map_or(0, |(i, c)| i + c.len_utf8());
    let last = &body[start..];
    if let Some(u) = NameUnit::of(last) {
        return (&name[..start], Some(u));
    }
    // camelCase: the part from the last lower-to-upper change (`speedKmh` -> `Kmh`).
    let camel = last
        .char_indices()
        .zip(last.chars().skip(1))
        .filter(|&((_, a), b)| a.is_lowercase() && b.is_uppercase())
        .map(|((i, a), _)| i + a.len_utf8())
        .last();
    if let Some(k) = camel
        && let Some(u) = NameUnit::of(&last[k..])
    {
        return (&name[..start + k], Some(u));
    }
    (name, None)
}

/// A signal's words (name, then field) and the unit its last word names, that word left out.
fn name_words(i: &SignalInfo) -> (Vec<String>, Option<NameUnit>) {
    let name = without_units(&i.name);
    match &i.field {
        Some(f) => {
            let (stem, u) = unit_word(f);
            let mut w = words(&name);
            w.extend(words(stem));
            (w, u)
        }
        None => {
            let (stem, u) = unit_word(&name);
            (words(stem), u)
        }
    }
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

/// The score of signal `s` (words `w`, unit in its name `named`) as quantity `q`, with the
/// words that matched; `None` when it cannot be it.
fn score(
    q: Quantity,
    w: &[String],
    named: Option<NameUnit>,
    s: &SignalSummary,
) -> Option<(i32, String)> {
    if any(w, NEVER).is_some() {
        return None;
    }
    // The file's unit, else the name's (the table's comment says which).
    let (accel_unit, speed_unit) = match s.unit.as_deref() {
        Some(u) => (units::parse_accel_unit(u), units::parse_speed_unit(u)),
        None => match named {
            Some(NameUnit::Accel(u)) => (Some(u), None),
            Some(NameUnit::Speed(u)) => (None, Some(u)),
            None => (None, None),
        },
    };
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
            unit_from_name: None,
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
    let (word_lists, name_units): (Vec<Vec<String>>, Vec<Option<NameUnit>>) =
        infos.iter().map(name_words).unzip();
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
            if let Some((pts, why)) = score(q, w, name_units[i], &sums[i]) {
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
        if cfg.channels.map(q).is_some_and(|m| m.unit.is_some()) {
            continue;
        }
        match infos[i].unit.as_deref().filter(|u| !u.trim().is_empty()) {
            Some(u) => {
                let known = match q {
                    Quantity::Speed => units::parse_speed_unit(u).is_some(),
                    Quantity::Accel(_) => units::parse_accel_unit(u).is_some(),
                };
                if !known {
                    s.unit_unknown = Some(u.to_string());
                }
            }
            // The file says nothing: the name's unit, when it is one of this quantity's.
            None => {
                s.unit_from_name = match (q, name_units[i]) {
                    (Quantity::Speed, Some(u @ NameUnit::Speed(_)))
                    | (Quantity::Accel(_), Some(u @ NameUnit::Accel(_))) => Some(u.name()),
                    _ => None,
                }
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
        if let Some(u) = g.unit_from_name {
            let _ = write!(
                note,
                "; unit from the name: {u} (a guess; the file gives none)"
            );
        }
        let _ = writeln!(s, "# {}: {note}", g.quantity);
        let _ = writeln!(s, "[channels.{}]", g.quantity);
        let _ = writeln!(s, "source = {}", quoted(&info.name));
        if let Some(f) = &info.field {
            let _ = writeln!(s, "field = {}", quoted(f));
        }
        if let Some(u) = g.unit_from_name {
            let _ = writeln!(s, "unit = {}", quoted(u));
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
    fn a_last_word_that_is_a_unit_is_the_names_unit() {
        let unit = |n: &str| unit_word(n).1.map(NameUnit::name);
        for (name, want) in [
            ("ground.speed_knots", Some("knots")),
            ("speed_kmh", Some("km/h")),
            ("GPS_Speed_KMH", Some("km/h")),
            ("v_mps", Some("m/s")),
            ("AB1_Z_ms2", Some("m/s^2")),
            ("axle2_mps2", Some("m/s^2")),
            ("FR1_Z_g", Some("g")),
            ("frame/2/mg", Some("mg")),
            ("groundSpeedKnots", Some("knots")),
            ("accelZ_g ", Some("g")),
            // Not a unit, or not the last word, or case that says another thing.
            ("AB1_Z", None),
            ("speed", None),
            ("g_AB1_Z", None),
            ("frame_Mg", None),
            ("speedkmh", None),
            ("data", None),
            ("orientation_covariance[0]", None),
            ("", None),
        ] {
            assert_eq!(unit(name), want, "{name}");
        }
        assert_eq!(unit_word("AB1_Z_ms2").0, "AB1_Z_");
        assert_eq!(unit_word("groundSpeedKnots").0, "groundSpeed");
        assert_eq!(unit_word("AB1_Z").0, "AB1_Z");
    }

    fn info(name: &str, field: Option<&str>, unit: Option<&str>) -> SignalInfo {
        SignalInfo {
            name: name.into(),
            field: field.map(String::from),
            unit: unit.map(String::from),
            rate_hz: Some(2048.0),
            ..SignalInfo::default()
        }
    }

    fn summary(i: &SignalInfo) -> SignalSummary {
        SignalSummary {
            name: i.name.clone(),
            field: i.field.clone(),
            unit: i.unit.clone(),
            rate_hz: i.rate_hz,
            timing: "uniform",
            samples: 10,
            start_s: Some(0.0),
            no_start_time: false,
            duration_s: Some(1.0),
            min: Some(0.0),
            max: Some(1.0),
            non_finite: 0,
            properties: Vec::new(),
        }
    }

    #[test]
    fn a_unit_in_the_name_goes_into_the_table_when_the_file_gives_none() {
        let infos = [
            info("AB1_Z_ms2", None, None),
            info("AB2_Z_mg", None, None),
            // The file's own unit wins over the name's.
            info("BF1_Z_g", None, Some("m/s^2")),
            info("BF2_Z", None, None),
            info("/gnss", Some("ground.speed_knots"), None),
        ];
        let sums: Vec<SignalSummary> = infos.iter().map(summary).collect();
        let sugg = suggest(&infos, &sums, &Config::default());
        let got: Vec<(&str, Option<usize>, Option<&str>)> = sugg
            .iter()
            .map(|s| (s.quantity, s.signal, s.unit_from_name))
            .collect();
        // `ms2` is no second axle-box: AB1 is axle1 and nothing else.
        assert_eq!(
            got,
            [
                ("axle1", Some(0), Some("m/s^2")),
                ("axle2", Some(1), Some("mg")),
                ("frame1", Some(2), None),
                ("frame2", Some(3), None),
                ("speed", Some(4), Some("knots")),
            ]
        );
        let toml = to_toml("f", &sugg, &infos);
        assert!(
            toml.contains("unit from the name: knots (a guess; the file gives none)\n[channels.speed]\nsource = \"/gnss\"\nfield = \"ground.speed_knots\"\nunit = \"knots\"\n"),
            "{toml}"
        );
        assert!(
            toml.contains("unit from the file: m/s^2\n[channels.frame1]\nsource = \"BF1_Z_g\"\n\n"),
            "{toml}"
        );
        let cfg = Config::from_toml_str(&toml, "suggested.toml").unwrap();
        let speed = cfg.channels.map(Quantity::Speed).unwrap();
        assert_eq!(speed.unit.as_deref(), Some("knots"));

        // A table of the config that gives the unit is left alone.
        let cfg = Config::from_toml_str(
            "[channels.speed]\nsource = \"/gnss\"\nfield = \"ground.speed_knots\"\nunit = \"km/h\"\n",
            "c.toml",
        )
        .unwrap();
        let sugg = suggest(&infos, &sums, &cfg);
        assert!(sugg[4].certain && sugg[4].unit_from_name.is_none());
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
