//! Finding test files: every `.mcap` below a folder, sorted.

use std::path::{Path, PathBuf};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|x| x == "mcap") {
            out.push(p);
        }
    }
}

/// Every `.mcap` file below `dir` (recursively), sorted.
pub fn mcap_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    walk(dir, &mut out);
    out.sort();
    out
}

/// The files of the MCAP project's conformance suite (`../shared/mcap-conformance`, which CI
/// has beside the repository), or `None`, with a line saying the test is skipped, when the
/// folder is absent.
pub fn conformance_files() -> Option<Vec<PathBuf>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/mcap-conformance");
    if !root.is_dir() {
        println!(
            "skipped: {} not found (the shared MCAP conformance suite, beside the repository in CI)",
            root.display()
        );
        return None;
    }
    let files = mcap_files(&root);
    assert!(
        files.len() >= 400,
        "found only {} files in {}",
        files.len(),
        root.display()
    );
    Some(files)
}
