//! Which signal of a file is which quantity, and how its raw values become m/s^2 (km/h).
//!
//! Name: a `[channels.<q>]` table's `source` (and `field`, where signals have fields) names the
//! signal. Without a table, the quantity's shorthand keys are tried (`axle1_topic`,
//! `axle1_column`, by default `/accel/axle1` and `axle1`), then the quantity's own name
//! (`axle1` ... `frame2`, `speed`). A name matches a signal's name exactly, else without
//! regard to case, else (a name without `/`) the last `/`-part of a grouped name, so
//! `AB1_Z` finds the TDMS channel `Measurement/AB1_Z` when no other group has one. A name that
//! matches several signals (a message with several numeric fields and no `field`) is an
//! error listing them. A mapped signal that is not found is an error listing the nearest
//! names and what the file holds; without a table a missing speed is not an error (it may come
//! from `--gps`), a missing acceleration is.
//!
//! Unit: the table's `unit`, else the file's own unit metadata (an unknown spelling is an error
//! naming the signal: the table's `unit` overrides it), else `channels.accel_unit` (m/s^2 by
//! default) for accelerations and km/h for speed. Sign: the table's `sign` (accelerations).

use crate::IngestError;
use crate::source::SignalInfo;
use bogieval_core::channel::{CHANNELS, ChannelSet, PerChannel};
use bogieval_core::config::{ChannelMap, ChannelsConfig, Quantity, edit_distance};
use bogieval_core::units;

/// Where a quantity's unit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitFrom {
    /// The `[channels.<q>] unit` key.
    Map,
    /// The file's own unit metadata.
    File,
    /// Nothing said: `channels.accel_unit` (m/s^2 by default) or km/h.
    Default,
}

/// One quantity, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// Index into the file's [`crate::source::SignalFile::signals`].
    pub signal: usize,
    /// The unit's canonical spelling (`g`, `m/s^2`, `km/h`).
    pub unit: &'static str,
    pub unit_from: UnitFrom,
    /// Raw value x `factor` = m/s^2 (accelerations, the sign included) or km/h.
    pub factor: f64,
}

/// The whole map, resolved against one file.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Each acceleration's signal. A channel not in `recorded` is fed from the first recorded
    /// channel's signal times 0, so the assembler's four lanes keep one grid without a case
    /// of their own; its samples are zeroed and its flags and warnings dropped.
    pub accel: PerChannel<Resolved>,
    /// `None` when the file has no speed signal and no table asked for one.
    pub speed: Option<Resolved>,
    /// The accelerations the file carries (all four unless `channels.not_recorded` or a
    /// custom map leaves some out).
    pub recorded: ChannelSet,
    /// What the user should know about the channels left out (custom map only).
    pub notes: Vec<String>,
}

/// How a signal is named in messages: `` `name` `` or `` `name` field `path` ``.
pub fn describe(s: &SignalInfo) -> String {
    match &s.field {
        Some(f) => format!("`{}` field `{f}`", s.name),
        None => format!("`{}`", s.name),
    }
}

/// The result of looking a name up.
enum Found {
    One(usize),
    None,
    Many(Vec<usize>),
}

fn last_part(name: &str) -> &str {
    name.rsplit('/').next().unwrap_or(name)
}

/// The signals named `source` (and with field `field`, when given); see the module docs.
fn find(signals: &[SignalInfo], source: &str, field: Option<&str>) -> Found {
    let source = source.trim();
    let tiers: [&dyn Fn(&SignalInfo) -> bool; 3] = [
        &|s| s.name == source,
        &|s| s.name.eq_ignore_ascii_case(source),
        &|s| !source.contains('/') && last_part(&s.name).eq_ignore_ascii_case(source),
    ];
    for by_name in tiers {
        let named: Vec<usize> = (0..signals.len())
            .filter(|&i| by_name(&signals[i]))
            .collect();
        if named.is_empty() {
            continue;
        }
        let chosen: Vec<usize> = match field {
            Some(f) => {
                let f = f.trim();
                let exact: Vec<usize> = named
                    .iter()
                    .copied()
                    .filter(|&i| signals[i].field.as_deref() == Some(f))
                    .collect();
                if exact.is_empty() {
                    named
                        .iter()
                        .copied()
                        .filter(|&i| {
                            signals[i]
                                .field
                                .as_deref()
                                .is_some_and(|g| g.eq_ignore_ascii_case(f))
                        })
                        .collect()
                } else {
                    exact
                }
            }
            None => named,
        };
        return match chosen.len() {
            0 => Found::None,
            1 => Found::One(chosen[0]),
            _ => Found::Many(chosen),
        };
    }
    Found::None
}

/// Up to `n` signals whose names are nearest `want` (edit distance, ignoring case, on the
/// whole name and on its last `/`-part, and last part against last part: a map written for
/// `Accelerations/AB1_Z` finds the `AB1_Z` of a file without groups), within a distance that
/// still looks like a typo of what is compared.
pub fn nearest(signals: &[SignalInfo], want: &str, n: usize) -> Vec<usize> {
    let w = want.trim().to_lowercase();
    let w_last = last_part(&w);
    let typo = |s: &str| (s.chars().count() / 2).max(3);
    let (limit, limit_last) = (typo(&w), typo(w_last));
    let mut scored: Vec<(usize, usize)> = signals
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let name = s.name.to_lowercase();
            let full = match &s.field {
                Some(f) => format!("{name}.{}", f.to_lowercase()),
                None => name.clone(),
            };
            let d = edit_distance(&w, &name)
                .min(edit_distance(&w, last_part(&name)))
                .min(edit_distance(&w, &full));
            let d_last = edit_distance(w_last, last_part(&name));
            match (d <= limit, d_last <= limit_last) {
                (false, false) => None,
                (true, false) => Some((d, i)),
                (false, true) => Some((d_last, i)),
                (true, true) => Some((d.min(d_last), i)),
            }
        })
        .collect();
    scored.sort();
    let mut out: Vec<usize> = Vec::new();
    for (_, i) in scored {
        if out.len() == n {
            break;
        }
        out.push(i);
    }
    out
}

/// What the file holds, for an error message: every signal with its unit and rate, at most
/// `max` of them.
pub fn holdings(signals: &[SignalInfo], max: usize) -> String {
    if signals.is_empty() {
        return "no numeric signals".to_string();
    }
    let mut parts: Vec<String> = signals
        .iter()
        .take(max)
        .map(|s| {
            let mut d = describe(s);
            let mut extra = Vec::new();
            if let Some(u) = s.unit.as_deref().filter(|u| !u.trim().is_empty()) {
                extra.push(u.to_string());
            }
            if let Some(r) = s.rate_hz {
                extra.push(format!("{} Hz", trim_rate(r)));
            }
            if !extra.is_empty() {
                d = format!("{d} ({})", extra.join(", "));
            }
            d
        })
        .collect();
    if signals.len() > max {
        parts.push(format!("and {} more", signals.len() - max));
    }
    format!("{} signal(s): {}", signals.len(), parts.join(", "))
}

/// A rate as people write it: `2048`, `1706.667`.
pub fn trim_rate(r: f64) -> String {
    let s = format!("{r:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The names tried for a quantity without a table, in order.
fn default_names(cfg: &ChannelsConfig, q: Quantity) -> Vec<String> {
    let mut v = vec![
        cfg.topic(q).to_string(),
        cfg.column(q).to_string(),
        q.name().to_string(),
    ];
    v.dedup();
    v
}

/// The names the map looks a quantity up by: the table's `source`, else the defaults (for a
/// CSV reader, which finds its header row by them).
pub(crate) fn names_tried(cfg: &ChannelsConfig, q: Quantity) -> Vec<String> {
    match cfg.map(q) {
        Some(m) => vec![m.source.trim().to_string()],
        None => default_names(cfg, q),
    }
}

pub(crate) fn table(q: Quantity) -> String {
    format!("[channels.{}]", q.name())
}

/// The error for a name that matches no signal.
fn not_found(
    source: &str,
    signals: &[SignalInfo],
    q: Quantity,
    looked_for: &str,
    want: &str,
) -> IngestError {
    let near = nearest(signals, want, 3);
    let near = if near.is_empty() {
        "no name in the file is close".to_string()
    } else {
        format!(
            "nearest: {}",
            near.iter()
                .map(|&i| describe(&signals[i]))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    IngestError::MissingChannel {
        file: source.to_string(),
        channel: q.name().to_string(),
        source_name: looked_for.to_string(),
        problem: format!(
            "not found; {near}; the file holds {}; set `source` (and `field`) in {} (`bogieval inspect {source}` lists the signals and suggests a map)",
            holdings(signals, 24),
            table(q)
        ),
    }
}

fn ambiguous(
    source: &str,
    signals: &[SignalInfo],
    q: Quantity,
    looked_for: &str,
    many: &[usize],
) -> IngestError {
    let list: Vec<String> = many.iter().map(|&i| describe(&signals[i])).collect();
    let fix = if many.iter().any(|&i| signals[i].field.is_some()) {
        format!("set `field` in {} to one of them", table(q))
    } else {
        format!(
            "set `source` in {} to the full name (with its group)",
            table(q)
        )
    };
    IngestError::MissingChannel {
        file: source.to_string(),
        channel: q.name().to_string(),
        source_name: looked_for.to_string(),
        problem: format!(
            "is ambiguous: it matches {} signals, {}; {fix}",
            many.len(),
            list.join(", ")
        ),
    }
}

/// The unit of quantity `q` read from signal `s` under map `m`, as a factor to m/s^2 (km/h).
fn unit_of(
    source: &str,
    q: Quantity,
    s: &SignalInfo,
    m: Option<&ChannelMap>,
    cfg: &ChannelsConfig,
) -> Result<(&'static str, f64, UnitFrom), IngestError> {
    let parse = |u: &str| match q {
        Quantity::Speed => units::parse_speed_unit(u).map(|u| (u.name, u.to_kmh)),
        Quantity::Accel(_) => units::parse_accel_unit(u).map(|u| (u.name, u.to_mps2)),
    };
    let (kind, spellings) = match q {
        Quantity::Speed => ("speed", units::SPEED_SPELLINGS),
        Quantity::Accel(_) => ("acceleration", units::ACCEL_SPELLINGS),
    };
    if let Some(u) = m.and_then(|m| m.unit.as_deref()) {
        // Checked when the config was read; a config built in code may still hold anything.
        return parse(u).map(|(n, f)| (n, f, UnitFrom::Map)).ok_or_else(|| {
            IngestError::format(
                source,
                format!(
                    "{}.unit = {u:?} is not a{} {kind} unit; expected one of {spellings}",
                    table(q),
                    if kind == "acceleration" { "n" } else { "" }
                ),
            )
        });
    }
    if let Some(u) = s.unit.as_deref().filter(|u| !u.trim().is_empty()) {
        return parse(u)
            .map(|(n, f)| (n, f, UnitFrom::File))
            .ok_or_else(|| {
                IngestError::format(
                    source,
                    format!(
                        "signal {} (mapped to {}): the file gives its unit as {u:?}, which is not a{} {kind} unit bogieval knows ({spellings}); if its values are in one of these, say which with `unit = \"...\"` in {}, or map another signal",
                        describe(s),
                        q.name(),
                        if kind == "acceleration" { "n" } else { "" },
                        table(q)
                    ),
                )
            });
    }
    Ok(match q {
        Quantity::Speed => ("km/h", 1.0, UnitFrom::Default),
        Quantity::Accel(_) => {
            let f = cfg.accel_unit.to_mps2();
            let name = if f == 1.0 { "m/s^2" } else { "g" };
            (name, f, UnitFrom::Default)
        }
    })
}

/// The signal of quantity `q` under `cfg`'s map (see the module docs): `None` only for a speed
/// without a table and without a signal of a default name.
pub fn lookup(
    signals: &[SignalInfo],
    cfg: &ChannelsConfig,
    q: Quantity,
    source: &str,
) -> Result<Option<usize>, IngestError> {
    if let Some(m) = cfg.map(q) {
        let looked_for = match &m.field {
            Some(f) => format!(
                "signal `{}` field `{f}`, from {}",
                m.source.trim(),
                table(q)
            ),
            None => format!("signal `{}`, from {}", m.source.trim(), table(q)),
        };
        return match find(signals, &m.source, m.field.as_deref()) {
            Found::One(i) => Ok(Some(i)),
            Found::Many(v) => Err(ambiguous(source, signals, q, &looked_for, &v)),
            Found::None => {
                let want = match &m.field {
                    Some(f) => format!("{}.{f}", m.source.trim()),
                    None => m.source.clone(),
                };
                Err(not_found(source, signals, q, &looked_for, &want))
            }
        };
    }
    let names = default_names(cfg, q);
    for n in &names {
        match find(signals, n, None) {
            Found::One(i) => return Ok(Some(i)),
            Found::Many(v) => {
                let looked_for = format!(
                    "signal `{n}`, the default name without a {} table",
                    table(q)
                );
                return Err(ambiguous(source, signals, q, &looked_for, &v));
            }
            Found::None => {}
        }
    }
    if q == Quantity::Speed {
        return Ok(None);
    }
    let looked_for = format!(
        "no {} table; looked for a signal named {}",
        table(q),
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(" or ")
    );
    Err(not_found(source, signals, q, &looked_for, q.name()))
}

/// One acceleration under `cfg`'s table for it (one `source`): a signal of a mean
/// (`assemble/mean.rs`), resolved as a channel of its own.
pub(crate) fn resolve_one(
    signals: &[SignalInfo],
    cfg: &ChannelsConfig,
    q: Quantity,
    source: &str,
) -> Result<Resolved, IngestError> {
    let i = lookup(signals, cfg, q, source)?
        .ok_or_else(|| IngestError::format(source, format!("no signal for {}", table(q))))?;
    let m = cfg.map(q);
    let (unit, f, unit_from) = unit_of(source, q, &signals[i], m, cfg)?;
    Ok(Resolved {
        signal: i,
        unit,
        unit_from,
        factor: f * m.map_or(1.0, |m| m.sign),
    })
}

/// Resolve the channel map of `cfg` against the signals of file `source`.
pub fn resolve(
    signals: &[SignalInfo],
    cfg: &ChannelsConfig,
    source: &str,
) -> Result<Plan, IngestError> {
    let mut accel: [Option<Resolved>; 4] = Default::default();
    let mut speed = None;
    let mut recorded = ChannelSet::ALL;
    let mut notes = Vec::new();
    let custom = cfg.is_custom_map();
    for q in Quantity::ALL {
        if let Quantity::Accel(c) = q {
            if cfg.is_not_recorded(c) {
                recorded.remove(c);
                continue;
            }
            // Under a custom map a channel without a table is looked for by its default
            // names; absent, it is not recorded (and said so), not an error.
            if custom
                && cfg.map(q).is_none()
                && default_names(cfg, q)
                    .iter()
                    .all(|n| matches!(find(signals, n, None), Found::None))
            {
                recorded.remove(c);
                notes.push(format!(
                    "{source}: `{c}` is not recorded: the channel map has no {} table and the file has no signal named {}; it is not judged (list it in `channels.not_recorded` to say so, or add the table)",
                    table(q),
                    default_names(cfg, q)
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ));
                continue;
            }
        }
        let Some(i) = lookup(signals, cfg, q, source)? else {
            continue;
        };
        let m = cfg.map(q);
        let (unit, f, unit_from) = unit_of(source, q, &signals[i], m, cfg)?;
        let sign = m.map_or(1.0, |m| m.sign);
        let r = Resolved {
            signal: i,
            unit,
            unit_from,
            factor: f * sign,
        };
        match q {
            Quantity::Accel(c) => accel[c.index()] = Some(r),
            Quantity::Speed => speed = Some(r),
        }
    }
    let Some(first) = accel.iter().flatten().next().cloned() else {
        return Err(IngestError::format(
            source,
            "the channel map leaves every acceleration out (`channels.not_recorded`, or a custom map whose channels are not in the file): a recording needs at least one of axle1, axle2, frame1, frame2".to_string(),
        ));
    };
    // The channels not recorded ride on the first recorded one's signal, times 0.
    let [a, b, c, d] = accel.map(|r| {
        r.unwrap_or(Resolved {
            factor: 0.0,
            ..first.clone()
        })
    });
    Ok(Plan {
        accel: PerChannel::from_array([a, b, c, d]),
        speed,
        recorded,
        notes,
    })
}

impl Plan {
    /// The distinct signals to read, and for each the quantities it feeds.
    pub fn wanted(&self) -> (Vec<usize>, Vec<Vec<(Quantity, f64)>>) {
        let mut wanted: Vec<usize> = Vec::new();
        let mut roles: Vec<Vec<(Quantity, f64)>> = Vec::new();
        let mut add =
            |signal: usize, q: Quantity, f: f64| match wanted.iter().position(|&w| w == signal) {
                Some(k) => roles[k].push((q, f)),
                None => {
                    wanted.push(signal);
                    roles.push(vec![(q, f)]);
                }
            };
        for c in CHANNELS {
            let r = self.accel.get(c);
            add(r.signal, Quantity::Accel(c), r.factor);
        }
        if let Some(r) = &self.speed {
            add(r.signal, Quantity::Speed, r.factor);
        }
        (wanted, roles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(names: &[&str]) -> Vec<SignalInfo> {
        names
            .iter()
            .map(|n| SignalInfo {
                name: n.to_string(),
                field: None,
                unit: None,
                rate_hz: None,
                samples: None,
                start_ns: None,
                start_unknown: false,
                properties: Vec::new(),
            })
            .collect()
    }

    #[test]
    fn nearest_names_compare_last_parts_too() {
        let s = named(&["AB1_Z", "AB2_Z", "FR1_Z", "Speed", "Temperature"]);
        // A TDMS-style map against an MDF-style file without groups.
        let near = nearest(&s, "Accelerations/AB1_Z", 3);
        assert_eq!(near.first(), Some(&0), "{near:?}");
        assert!(!near.contains(&4), "{near:?}");
        // A typo of the whole name still finds it; a name like none finds nothing.
        assert_eq!(nearest(&s, "Sped", 1), vec![3]);
        assert!(nearest(&s, "Accelerations/Pantograph_force", 3).is_empty());
        // Groups against groups.
        let g = named(&["Accelerations/AB1_Z", "GPS/Speed"]);
        assert_eq!(nearest(&g, "AB1_Z", 1), vec![0]);
        assert_eq!(nearest(&g, "GNSS/Speed", 1), vec![1]);
    }
}
