//! Track geometry files (DESIGN section 2, "Track geometry"): the vertical longitudinal level
//! of the line, as a track recording car or `bogieval estimate-track` writes it.
//!
//! CSV with a header naming `chainage_m` and either `level_mm` or both `level_left_mm` and
//! `level_right_mm` (then the level is their mean: the model has one rail per axle), matched
//! without regard to case, spaces or quotes; other columns are ignored. Lines starting with `#`
//! and blank lines are skipped; the delimiter and the decimal comma follow the recording CSV's
//! rules (`ingest::csv`: tab, else `;` with decimal commas, else `,`).
//!
//! A `[geometry]` map ([`GeometryMap`]) names other columns: the chainage, an optional km
//! column added as km x 1000 m, one level column or two averaged, their unit (mm or m) and
//! the file's encoding (UTF-8, GBK, Windows-1252, UTF-16); other columns (flags, events) are
//! ignored. A byte the encoding cannot decode is an error naming its line.
//!
//! - Chainage in m along the line, rows in any order (sorted on reading; a chainage on two
//!   rows is refused, naming both lines); any spacing, also irregular. Rows may be missing (a jump in chainage) and a level cell may be
//!   empty (or `NaN`): both are gaps, kept as such (a NaN level) for the user of the file to
//!   bridge or avoid and to report.
//! - Level in mm, positive upwards, as the irregularity eta of the model. A value beyond
//!   +-1000 mm is refused as a unit mix-up.
//! - Comment lines `# bogieval <key>: <value>` carry provenance. `estimated_from` names the
//!   recording whose axle-boxes the profile was estimated from (`bogieval estimate-track`), so
//!   that a validation on it knows the axle-box channels are not an independent check.
//!
//! Errors name the file, the line (1-based) and the column, what was found and what was
//! expected, like every text reader of bogieval.

use super::IngestError;
use super::csv::read::{clean, detect_delimiter, parse_num};
use super::text_decode::decode;
use bogieval_core::config::{GeometryMap, TextEncoding};
use std::io::{Read, Write};
use std::path::Path;

/// Header of the chainage column.
pub const CHAINAGE_COLUMN: &str = "chainage_m";
/// Header of the level column.
pub const LEVEL_COLUMN: &str = "level_mm";
/// Headers of the two rails' level columns (averaged).
pub const LEVEL_SIDE_COLUMNS: [&str; 2] = ["level_left_mm", "level_right_mm"];
/// Largest |level| accepted, mm: more is not a level in mm.
pub const MAX_LEVEL_MM: f64 = 1000.0;
/// Provenance key of a profile estimated from a recording's axle-boxes.
pub const ESTIMATED_FROM_KEY: &str = "estimated_from";

/// A track geometry file as read: points in chainage order.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackGeometry {
    /// The file, as named.
    pub source: String,
    /// Chainage of each point, m, strictly increasing.
    pub chainage_m: Vec<f64>,
    /// Level at each point, m (NaN where the file had no value).
    pub level_m: Vec<f64>,
    /// Whether the level is the mean of a left and a right column.
    pub sides_averaged: bool,
    /// Which columns were read, their unit, the encoding and the row order, in words
    /// (for the report).
    pub columns: String,
    /// `# bogieval key: value` comment lines, in file order.
    pub provenance: Vec<(String, String)>,
    /// Things the user should know that did not stop the read.
    pub warnings: Vec<String>,
}

impl TrackGeometry {
    /// The recording the profile was estimated from, when `bogieval estimate-track` wrote it.
    pub fn estimated_from(&self) -> Option<&str> {
        self.provenance
            .iter()
            .find(|(k, _)| k == ESTIMATED_FROM_KEY)
            .map(|(_, v)| v.as_str())
    }
}

/// Which columns hold the level.
enum LevelColumns {
    One(usize),
    Sides(usize, usize),
}

/// The header as read: names, delimiter, chainage column, km column, level columns.
type Header = (Vec<String>, char, usize, Option<usize>, LevelColumns);

/// Read a track geometry file in the default layout (`chainage_m`, `level_mm`, UTF-8).
pub fn read_geometry_file(path: &Path) -> Result<TrackGeometry, IngestError> {
    read_geometry_file_with(path, None)
}

/// Read a track geometry file through `map` (`[geometry]`), or in the default layout.
pub fn read_geometry_file_with(
    path: &Path,
    map: Option<&GeometryMap>,
) -> Result<TrackGeometry, IngestError> {
    let source = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| IngestError::io(&source, e))?;
    if f.metadata().map(|m| m.is_dir()).unwrap_or(false) {
        return Err(IngestError::io(&source, "is a directory"));
    }
    read_geometry_with(f, &source, map)
}

/// Read a track geometry CSV from `reader` in the default layout; `source` names it.
pub fn read_geometry(reader: impl Read, source: &str) -> Result<TrackGeometry, IngestError> {
    read_geometry_with(reader, source, None)
}

/// A header cell compared with a configured name: trimmed, without quotes, case-insensitive.
fn same_name(cell: &str, want: &str) -> bool {
    cell.to_lowercase() == clean(want).to_lowercase()
}

/// Read a track geometry CSV from `reader` through `map`; `source` names it in messages.
pub fn read_geometry_with(
    mut reader: impl Read,
    source: &str,
    map: Option<&GeometryMap>,
) -> Result<TrackGeometry, IngestError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| IngestError::io(source, e))?;
    let encoding = map.map_or(TextEncoding::Utf8, |m| m.encoding);
    let text = decode(&bytes, encoding, source)?;
    drop(bytes);
    let to_mm = map.map_or(1.0, |m| m.unit.to_mm());
    let unit = map.map_or("mm", |m| m.unit.name());
    let text_err =
        |line: usize, column: Option<String>, found: String, expected: &str| IngestError::Text {
            file: source.to_string(),
            line,
            column,
            found,
            expected: expected.to_string(),
        };
    let mut header: Option<Header> = None;
    let mut geo = TrackGeometry {
        source: source.to_string(),
        chainage_m: Vec::new(),
        level_m: Vec::new(),
        sides_averaged: false,
        columns: String::new(),
        provenance: Vec::new(),
        warnings: Vec::new(),
    };
    // (chainage m, level m or NaN, line)
    let mut rows: Vec<(f64, f64, usize)> = Vec::new();
    let mut one_side_missing = 0usize;
    let mut empty_levels = 0usize;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let l = line.trim_start_matches('\u{feff}').trim_end_matches('\r');
        let t = l.trim_start();
        if let Some(comment) = t.strip_prefix('#') {
            if let Some(kv) = comment.trim().strip_prefix("bogieval ")
                && let Some((k, v)) = kv.split_once(':')
            {
                geo.provenance
                    .push((k.trim().to_string(), v.trim().to_string()));
            }
            continue;
        }
        if t.is_empty() {
            continue;
        }
        let Some((names, d, ci, ki, levels)) = &header else {
            let d = detect_delimiter(l) as char;
            let names: Vec<String> = l.split(d).map(|c| clean(c).to_string()).collect();
            let has = names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ");
            let find = |w: &str| names.iter().position(|n| same_name(n, w));
            let missing = |w: &str, key: &str| {
                text_err(
                    lineno,
                    None,
                    format!("no column `{w}` ({key}) in the header; the file has {has}"),
                    "a header with the columns [geometry] names",
                )
            };
            let (ci, ki, levels) = match map {
                Some(m) => {
                    let ci = find(&m.chainage)
                        .ok_or_else(|| missing(&m.chainage, "geometry.chainage"))?;
                    let ki = match &m.km {
                        Some(k) => Some(find(k).ok_or_else(|| missing(k, "geometry.km"))?),
                        None => None,
                    };
                    let lv = m.level.names();
                    let mut idx = Vec::new();
                    for n in &lv {
                        idx.push(find(n).ok_or_else(|| missing(n, "geometry.level"))?);
                    }
                    let levels = match idx[..] {
                        [a] => LevelColumns::One(a),
                        [a, b] => LevelColumns::Sides(a, b),
                        _ => unreachable!("the config allows one or two level columns"),
                    };
                    (ci, ki, levels)
                }
                None => {
                    let chainage = find(CHAINAGE_COLUMN);
                    let levels = match (
                        find(LEVEL_COLUMN),
                        find(LEVEL_SIDE_COLUMNS[0]),
                        find(LEVEL_SIDE_COLUMNS[1]),
                    ) {
                        (Some(k), ..) => Some(LevelColumns::One(k)),
                        (None, Some(a), Some(b)) => Some(LevelColumns::Sides(a, b)),
                        _ => None,
                    };
                    let (Some(ci), Some(levels)) = (chainage, levels) else {
                        return Err(text_err(
                            lineno,
                            None,
                            format!("header `{}` (the file has {has})", crate::prefix(l, 120)),
                            "a header with the columns `chainage_m` and `level_mm` (or \
                             `level_left_mm` and `level_right_mm`, averaged), or a [geometry] \
                             map in the config naming the file's columns",
                        ));
                    };
                    (ci, None, levels)
                }
            };
            geo.sides_averaged = matches!(levels, LevelColumns::Sides(..));
            let q = |k: usize| format!("`{}`", names[k]);
            geo.columns = format!(
                "chainage {}{}, level {} in {unit}, {}",
                q(ci),
                ki.map(|k| format!(" + 1000 x km {}", q(k)))
                    .unwrap_or_default(),
                match levels {
                    LevelColumns::One(k) => q(k),
                    LevelColumns::Sides(a, b) => format!("mean of {} and {}", q(a), q(b)),
                },
                encoding.name()
            );
            header = Some((names, d, ci, ki, levels));
            continue;
        };
        let cells: Vec<&str> = l.split(*d).collect();
        if cells.len() != names.len() {
            return Err(text_err(
                lineno,
                None,
                format!("{} cells", cells.len()),
                &format!("{} cells as in the header", names.len()),
            ));
        }
        let dc = *d == ';';
        let label = |k: usize| format!("{} (`{}`)", k + 1, names[k]);
        // A level cell in mm: None when empty or NaN (a gap), an error when not a number.
        let level = |k: usize| -> Result<Option<f64>, IngestError> {
            let c = clean(cells[k]);
            if c.is_empty() {
                return Ok(None);
            }
            match parse_num(c, dc).map(|v| v * to_mm) {
                Some(v) if v.is_nan() => Ok(None),
                Some(v) if v.is_finite() && v.abs() <= MAX_LEVEL_MM => Ok(Some(v)),
                Some(v) if v.is_finite() => Err(text_err(
                    lineno,
                    Some(label(k)),
                    format!("level {v} mm"),
                    &format!(
                        "a level within +-1000 mm (is the file's unit not {unit}? set \
                         geometry.unit)"
                    ),
                )),
                _ => Err(text_err(
                    lineno,
                    Some(label(k)),
                    format!("`{}` is not a finite number", crate::prefix(c, 40)),
                    &format!("a level in {unit} (an empty cell for a missing value)"),
                )),
            }
        };
        let number = |k: usize, what: &str| {
            let c = clean(cells[k]);
            parse_num(c, dc).filter(|v| v.is_finite()).ok_or_else(|| {
                text_err(
                    lineno,
                    Some(label(k)),
                    format!("`{}` is not a finite number", crate::prefix(c, 40)),
                    what,
                )
            })
        };
        let mut x = number(*ci, "a chainage in m")?;
        if let Some(k) = ki {
            x += 1000.0 * number(*k, "a chainage in km")?;
        }
        let v = match levels {
            LevelColumns::One(k) => {
                let v = level(*k)?;
                if v.is_none() {
                    empty_levels += 1;
                }
                v
            }
            LevelColumns::Sides(a, b) => match (level(*a)?, level(*b)?) {
                (Some(p), Some(q)) => Some(0.5 * (p + q)),
                (None, None) => {
                    empty_levels += 1;
                    None
                }
                _ => {
                    one_side_missing += 1;
                    None
                }
            },
        };
        rows.push((x, v.map_or(f64::NAN, |mm| mm * 1e-3), lineno));
    }
    if header.is_none() {
        return Err(IngestError::format(
            source,
            "no header row: expected `chainage_m, level_mm` (or `level_left_mm, \
             level_right_mm`) and rows",
        ));
    }
    let ascending = rows.windows(2).all(|w| w[0].0 < w[1].0);
    let descending = rows.len() > 1 && rows.windows(2).all(|w| w[0].0 > w[1].0);
    if !ascending {
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let dups: Vec<String> = rows
            .windows(2)
            .filter(|w| w[0].0 == w[1].0)
            .map(|w| {
                format!(
                    "{} m on lines {} and {}",
                    w[0].0,
                    w[0].2.min(w[1].2),
                    w[0].2.max(w[1].2)
                )
            })
            .collect();
        if !dups.is_empty() {
            let more = if dups.len() > 5 {
                format!(" and {} more", dups.len() - 5)
            } else {
                String::new()
            };
            return Err(IngestError::format(
                source,
                format!(
                    "{} duplicate chainage(s): {}{more}; expected one row per chainage",
                    dups.len(),
                    dups[..dups.len().min(5)].join(", ")
                ),
            ));
        }
        geo.columns.push_str(if descending {
            ", rows in descending chainage (sorted)"
        } else {
            ", rows out of chainage order (sorted)"
        });
    }
    geo.chainage_m = rows.iter().map(|r| r.0).collect();
    geo.level_m = rows.iter().map(|r| r.1).collect();
    let valid = geo.level_m.iter().filter(|v| v.is_finite()).count();
    if valid < 2 {
        return Err(IngestError::format(
            source,
            format!(
                "{valid} point(s) with a level: expected at least 2 rows of `chainage_m, \
                 level_mm`"
            ),
        ));
    }
    if empty_levels > 0 {
        geo.warnings.push(format!(
            "{source}: {empty_levels} row(s) without a level (empty or NaN): treated as gaps"
        ));
    }
    if one_side_missing > 0 {
        geo.warnings.push(format!(
            "{source}: {one_side_missing} row(s) with only one rail's level: treated as gaps \
             (the mean needs both)"
        ));
    }
    Ok(geo)
}

/// Write a profile as a track geometry CSV (`chainage_m,level_mm`, chainage to the mm and
/// level to the nm), after `# bogieval key: value` provenance lines and free comment lines.
/// Points with a non-finite level are left out (a gap, as a reader sees it).
pub fn write_geometry(
    mut w: impl Write,
    chainage_m: &[f64],
    level_m: &[f64],
    provenance: &[(String, String)],
    comments: &[String],
) -> std::io::Result<()> {
    for (k, v) in provenance {
        writeln!(w, "# bogieval {k}: {v}")?;
    }
    for c in comments {
        writeln!(w, "# {c}")?;
    }
    writeln!(w, "{CHAINAGE_COLUMN},{LEVEL_COLUMN}")?;
    for (x, e) in chainage_m.iter().zip(level_m) {
        if e.is_finite() {
            writeln!(w, "{x:.3},{:.6}", e * 1e3)?;
        }
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<TrackGeometry, IngestError> {
        read_geometry(text.as_bytes(), "g.csv")
    }

    #[test]
    fn reads_levels_sides_gaps_and_provenance() {
        let g = read(
            "# bogieval estimated_from: run.mcap\n# a note\nChainage_m; Level_mm\n0;1,5\n0,25;\n0,5;-2\n",
        )
        .unwrap();
        assert_eq!(g.chainage_m, vec![0.0, 0.25, 0.5]);
        assert_eq!(g.level_m[0], 1.5e-3);
        assert!(g.level_m[1].is_nan());
        assert_eq!(g.estimated_from(), Some("run.mcap"));
        assert!(g.warnings[0].contains("1 row(s) without a level"));
        let s = read("chainage_m,level_left_mm,level_right_mm,other\n1,2,4,x\n2,1,,y\n3,0,0,z\n")
            .unwrap();
        assert!(s.sides_averaged);
        assert_eq!(s.level_m[0], 3e-3);
        assert!(s.level_m[1].is_nan() && s.warnings[0].contains("only one rail"));
    }

    #[test]
    fn errors_name_the_line_and_column() {
        let e = read("chainage_m,level_mm\n0,1\n0.25,abc\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("g.csv: line 3, column 2 (`level_mm`)"), "{e}");
        let e = read("chainage_m,level_mm\n0,1\n0.25,1\n0.2,1\n0.25,3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1 duplicate chainage(s): 0.25 m on lines 3 and 5"),
            "{e}"
        );
        let g = read("chainage_m,level_mm\n2,1\n1,2\n0,3\n").unwrap();
        assert_eq!(g.chainage_m, vec![0.0, 1.0, 2.0]);
        assert_eq!(g.level_m, vec![3e-3, 2e-3, 1e-3]);
        assert!(g.columns.contains("descending"), "{}", g.columns);
        let e = read("x,level\n0,1\n").unwrap_err().to_string();
        assert!(
            e.contains("line 1")
                && e.contains("chainage_m")
                && e.contains("the file has `x`, `level`"),
            "{e}"
        );
        let e = read("chainage_m,level_mm\n0,1\n1,2500\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2500 mm") && e.contains("set geometry.unit"),
            "{e}"
        );
        let e = read("chainage_m,level_mm\n0,1\n1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("1 cells"), "{e}");
        let e = read("chainage_m,level_mm\n0,1\n").unwrap_err().to_string();
        assert!(e.contains("at least 2"), "{e}");
        let e = read("# only a comment\n").unwrap_err().to_string();
        assert!(e.contains("no header"), "{e}");
    }

    #[test]
    fn written_files_read_back() {
        let x = [0.0, 0.25, 0.5, 0.75];
        let e = [1e-3, f64::NAN, -2.5e-3, 4.0e-6];
        let mut buf = Vec::new();
        let prov = vec![(ESTIMATED_FROM_KEY.to_string(), "a.mcap".to_string())];
        write_geometry(&mut buf, &x, &e, &prov, &["made by a test".into()]).unwrap();
        let g = read(std::str::from_utf8(&buf).unwrap()).unwrap();
        assert_eq!(g.chainage_m, vec![0.0, 0.5, 0.75]);
        for (a, b) in g.level_m.iter().zip([1e-3, -2.5e-3, 4.0e-6]) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        assert_eq!(g.estimated_from(), Some("a.mcap"));
    }

    fn car_map() -> GeometryMap {
        GeometryMap {
            chainage: "Meters".into(),
            km: Some("里程".into()),
            level: bogieval_core::config::LevelColumnNames::Many(vec![
                "左高程(mm)".into(),
                "右高程(mm)".into(),
            ]),
            unit: bogieval_core::config::LevelUnit::Mm,
            encoding: TextEncoding::Gbk,
        }
    }

    #[test]
    fn a_recording_car_layout_reads_through_the_map() {
        let text = "里程,Meters,左高程(mm),右高程(mm),标志\n12,500.5,1,3,0\n12,500.25,-1,-1,E\n12,500,4,2,0\n";
        let (gbk, _, _) = encoding_rs::GBK.encode(text);
        let g = read_geometry_with(&gbk[..], "car.csv", Some(&car_map())).unwrap();
        assert_eq!(g.chainage_m, vec![12500.0, 12500.25, 12500.5]);
        assert_eq!(g.level_m, vec![3e-3, -1e-3, 2e-3]);
        assert!(g.sides_averaged);
        assert!(
            g.columns.contains("`Meters` + 1000 x km `里程`")
                && g.columns.contains("mean of `左高程(mm)` and `右高程(mm)`")
                && g.columns.contains("gbk")
                && g.columns.contains("descending"),
            "{}",
            g.columns
        );
        // Level in m; one column; UTF-8.
        let m = GeometryMap {
            chainage: "pos".into(),
            km: None,
            level: bogieval_core::config::LevelColumnNames::One("z".into()),
            unit: bogieval_core::config::LevelUnit::M,
            encoding: TextEncoding::Utf8,
        };
        let g = read_geometry_with(&b"POS;Z\n0;0,001\n1;-0,002\n"[..], "m.csv", Some(&m)).unwrap();
        assert_eq!(g.level_m, vec![1e-3, -2e-3]);
        // A missing column lists what the file has.
        let e = read_geometry_with(
            &b"km,m,left,right\n1,2,3,4\n"[..],
            "x.csv",
            Some(&car_map()),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("no column `Meters` (geometry.chainage)")
                && e.contains("the file has `km`, `m`, `left`, `right`"),
            "{e}"
        );
        // GBK bytes read as UTF-8 (the map left out): the header line is named.
        let e = read_geometry_with(&gbk[..], "car.csv", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("car.csv: line 1") && e.contains("not valid utf-8"),
            "{e}"
        );
    }
}
