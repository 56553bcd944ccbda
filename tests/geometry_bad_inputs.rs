//! Track geometry files that are broken, odd or coarse, through the real binary
//! (`simulate --track-geometry`, which needs no recording): each bad file ends with exit 2 and
//! a message naming the file, the line and what was expected (see
//! `tests/bad_inputs/README.md`, "Track geometry"); odd but usable ones run with a warning.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad_inputs")
        .join(name)
}

/// Run `simulate --track-geometry FILE` with `extra`; exit code and stdout + stderr.
fn simulate(file: &Path, extra: &[&str]) -> (i32, String) {
    let out = Command::new(BIN)
        .args(["simulate", "--speed", "100", "--track-geometry"])
        .arg(file)
        .args(extra)
        .output()
        .expect("binary runs");
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!text.contains("panicked"), "{text}");
    (out.status.code().unwrap_or(-1), text)
}

#[test]
fn bad_geometry_files_are_refused_with_the_line_and_the_fix() {
    let cases: [(&str, &[&str]); 7] = [
        (
            "geometry-no-header.csv",
            &["line 1", "header", "chainage_m", "level_mm"],
        ),
        (
            "geometry-wrong-columns.csv",
            &["line 1", "`km,height`", "level_left_mm"],
        ),
        (
            "geometry-non-numeric.csv",
            &[
                "line 4",
                "column 2 (`level_mm`)",
                "`abc` is not a finite number",
            ],
        ),
        (
            "geometry-duplicate.csv",
            &["1 duplicate chainage(s)", "0.25 m on lines 3 and 5"],
        ),
        (
            "geometry-not-mm.csv",
            &["line 3", "level 1520.5 mm", "set geometry.unit"],
        ),
        (
            "geometry-cells.csv",
            &["line 3", "2 cells", "3 cells as in the header"],
        ),
        (
            "geometry-one-point.csv",
            &["1 point(s) with a level", "at least 2"],
        ),
    ];
    let mut wrong = Vec::new();
    for (name, words) in cases {
        let (code, text) = simulate(&corpus(name), &[]);
        let lc = text.to_lowercase();
        let missing: Vec<&&str> = std::iter::once(&name)
            .chain(words.iter())
            .filter(|w| !lc.contains(&w.to_lowercase()))
            .collect();
        if code != 2 || !missing.is_empty() {
            wrong.push(format!("{name}: exit {code}, lacks {missing:?}: {text}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // Rows out of chainage order are read, sorted (recording cars running towards lower
    // kilometres write them descending).
    let g =
        bogieval::ingest::geometry::read_geometry_file(&corpus("geometry-backwards.csv")).unwrap();
    assert_eq!(g.chainage_m, vec![0.0, 0.25, 0.4, 0.5]);
    assert!(g.columns.contains("out of chainage order"), "{}", g.columns);
}

#[test]
fn gaps_and_coarse_spacing_run_with_warnings() {
    let dir = tempfile::tempdir().unwrap();
    // 1 km at 0.25 m with a 20 m hole at 500 m and one missing point at 100 m.
    let mut text = String::from("chainage_m,level_mm\n");
    for i in 0..4000 {
        let x = i as f64 * 0.25;
        if (500.0..520.0).contains(&x) || i == 400 {
            continue;
        }
        text.push_str(&format!(
            "{x},{}\n",
            (0.3 * x).sin() + 2.0 * (0.05 * x).cos()
        ));
    }
    let f = dir.path().join("gappy.csv");
    std::fs::write(&f, &text).unwrap();
    // Over the hole: refused, naming it.
    let (code, out) = simulate(&f, &[]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("gap from 499.75 m to 520.00 m"), "{out}");
    // Before it: runs, with the gaps listed as a warning.
    let (code, out) = simulate(&f, &["--from", "20", "--to", "450"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("2 gap(s) in the geometry, 1 bridged"), "{out}");
    // A 1 m spacing: runs, with the resolution warning.
    let coarse: String = std::iter::once("chainage_m,level_mm\n".to_string())
        .chain((0..1000).map(|i| format!("{i},{}\n", (0.3 * i as f64).sin())))
        .collect();
    let f = dir.path().join("coarse.csv");
    std::fs::write(&f, coarse).unwrap();
    let (code, out) = simulate(&f, &[]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("resolves wavelengths down to about 6.0 m only"),
        "{out}"
    );
}
