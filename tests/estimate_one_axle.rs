//! `estimate-track` on a recording that carries one axle-box only: the one-axle inverse gives
//! the track the two-axle estimate gives, axle 1's or axle 2's alike.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn run(args: &[&str], dir: &Path) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The estimate's (chainage, level) rows.
fn rows(p: &Path) -> Vec<(f64, f64)> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("chainage"))
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

#[test]
fn one_axle_box_estimates_the_track_both_give() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(
        &[
            "fixture",
            "--out",
            "f.csv",
            "--seed",
            "31",
            "--profile",
            "0-120:117",
        ],
        d,
    );
    std::fs::write(
        d.join("one.toml"),
        "[channels]\nnot_recorded = [\"axle2\", \"frame2\"]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("two.toml"),
        "[channels]\nnot_recorded = [\"axle1\", \"frame1\"]\n",
    )
    .unwrap();
    run(&["estimate-track", "f.csv", "--out", "both.csv"], d);
    run(
        &[
            "estimate-track",
            "f.csv",
            "--config",
            "one.toml",
            "--out",
            "one.csv",
        ],
        d,
    );
    run(
        &[
            "estimate-track",
            "f.csv",
            "--config",
            "two.toml",
            "--out",
            "two.csv",
        ],
        d,
    );
    let both: std::collections::HashMap<u64, f64> = rows(&d.join("both.csv"))
        .into_iter()
        .map(|(x, y)| (x.to_bits(), y))
        .collect();
    for file in ["one.csv", "two.csv"] {
        let pairs: Vec<(f64, f64)> = rows(&d.join(file))
            .into_iter()
            .filter_map(|(x, y)| both.get(&x.to_bits()).map(|&b| (b, y)))
            .collect();
        assert!(
            pairs.len() > 10_000,
            "{file}: {} common points",
            pairs.len()
        );
        let n = pairs.len() as f64;
        let (ma, mb) = (
            pairs.iter().map(|p| p.0).sum::<f64>() / n,
            pairs.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let cov: f64 = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum();
        let va: f64 = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum();
        let vb: f64 = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum();
        let r = cov / (va * vb).sqrt();
        let ratio = (vb / va).sqrt();
        assert!(r > 0.999, "{file}: correlation {r}");
        assert!((ratio - 1.0).abs() < 0.01, "{file}: RMS ratio {ratio}");
    }
    // No axle-box at all: refused with what the recording carries.
    std::fs::write(
        d.join("none.toml"),
        "[channels]\nnot_recorded = [\"axle1\", \"axle2\"]\n",
    )
    .unwrap();
    let o = Command::new(BIN)
        .args([
            "estimate-track",
            "f.csv",
            "--config",
            "none.toml",
            "--out",
            "none.csv",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs an axle-box channel"));
}
