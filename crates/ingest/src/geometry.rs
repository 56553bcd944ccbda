//! Track geometry files (DESIGN section 2, "Track geometry"): the vertical longitudinal level
//! of the line, as a track recording car or `bogieval estimate-track` writes it.
//!
//! CSV with a header naming `chainage_m` and either `level_mm` or both `level_left_mm` and
//! `level_right_mm` (then the level is their mean: the model has one rail per axle), matched
//! without regard to case, spaces or quotes; other columns are ignored. Lines starting with `#`
//! and blank lines are skipped; the delimiter and the decimal comma follow the recording CSV's
//! rules (`ingest::csv`: tab, else `;` with decimal commas, else `,`).
//!
//! - Chainage in m along the line, strictly increasing in the direction of travel; any
//!   spacing, also irregular. Rows may be missing (a jump in chainage) and a level cell may be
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
use std::io::{BufRead, BufReader, Read, Write};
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

/// Read a track geometry file.
pub fn read_geometry_file(path: &Path) -> Result<TrackGeometry, IngestError> {
    let source = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| IngestError::io(&source, e))?;
    if f.metadata().map(|m| m.is_dir()).unwrap_or(false) {
        return Err(IngestError::io(&source, "is a directory"));
    }
    read_geometry(f, &source)
}

/// Read a track geometry CSV from `reader`; `source` names it in messages.
pub fn read_geometry(reader: impl Read, source: &str) -> Result<TrackGeometry, IngestError> {
    let r = BufReader::new(reader);
    let text_err =
        |line: usize, column: Option<String>, found: String, expected: &str| IngestError::Text {
            file: source.to_string(),
            line,
            column,
            found,
            expected: expected.to_string(),
        };
    let mut header: Option<(Vec<String>, char, usize, LevelColumns)> = None;
    let mut geo = TrackGeometry {
        source: source.to_string(),
        chainage_m: Vec::new(),
        level_m: Vec::new(),
        sides_averaged: false,
        provenance: Vec::new(),
        warnings: Vec::new(),
    };
    let mut prev_line = 0usize;
    let mut one_side_missing = 0usize;
    let mut empty_levels = 0usize;
    for (i, line) in r.lines().enumerate() {
        let lineno = i + 1;
        let line = line.map_err(|e| IngestError::io(source, e))?;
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
        let Some((names, d, ci, levels)) = &header else {
            let d = detect_delimiter(l) as char;
            let names: Vec<String> = l.split(d).map(|c| clean(c).to_string()).collect();
            let find = |w: &str| names.iter().position(|n| n.eq_ignore_ascii_case(w));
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
                    format!("header `{}`", crate::prefix(l, 120)),
                    "a header with the columns `chainage_m` and `level_mm` (or \
                     `level_left_mm` and `level_right_mm`, averaged)",
                ));
            };
            geo.sides_averaged = matches!(levels, LevelColumns::Sides(..));
            header = Some((names, d, ci, levels));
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
        // A level cell: None when empty or NaN (a gap), an error when not a number.
        let level = |k: usize| -> Result<Option<f64>, IngestError> {
            let c = clean(cells[k]);
            if c.is_empty() {
                return Ok(None);
            }
            match parse_num(c, dc) {
                Some(v) if v.is_nan() => Ok(None),
                Some(v) if v.is_finite() && v.abs() <= MAX_LEVEL_MM => Ok(Some(v)),
                Some(v) if v.is_finite() => Err(text_err(
                    lineno,
                    Some(label(k)),
                    format!("level {v} mm"),
                    "a level in mm within +-1000 mm (is the file in m or um?)",
                )),
                _ => Err(text_err(
                    lineno,
                    Some(label(k)),
                    format!("`{}` is not a finite number", crate::prefix(c, 40)),
                    "a level in mm (an empty cell for a missing value)",
                )),
            }
        };
        let cc = clean(cells[*ci]);
        let x = parse_num(cc, dc).filter(|v| v.is_finite()).ok_or_else(|| {
            text_err(
                lineno,
                Some(label(*ci)),
                format!("`{}` is not a finite number", crate::prefix(cc, 40)),
                "a chainage in m",
            )
        })?;
        if let Some(&px) = geo.chainage_m.last()
            && x <= px
        {
            return Err(text_err(
                lineno,
                Some(label(*ci)),
                format!(
                    "chainage {x} m {} {px} m on line {prev_line}",
                    if x == px { "repeats" } else { "is before" }
                ),
                "chainage strictly increasing in the direction of travel (sort the file; if the \
                 train ran against the chainage, negate it)",
            ));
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
        prev_line = lineno;
        geo.chainage_m.push(x);
        geo.level_m.push(v.map_or(f64::NAN, |mm| mm * 1e-3));
    }
    if header.is_none() {
        return Err(IngestError::format(
            source,
            "no header row: expected `chainage_m, level_mm` (or `level_left_mm, \
             level_right_mm`) and rows",
        ));
    }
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
        let e = read("chainage_m,level_mm\n0,1\n0.25,1\n0.2,1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 4") && e.contains("is before 0.25 m on line 3"),
            "{e}"
        );
        let e = read("x,level\n0,1\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("chainage_m"), "{e}");
        let e = read("chainage_m,level_mm\n0,1\n1,2500\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("2500 mm") && e.contains("in m or um"), "{e}");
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
}
