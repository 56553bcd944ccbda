//! Atomic writing of the report folder.

mod report_common;

use bogieval::report::{
    MarkdownReport, OutputFile, ReportError, ReportFormat, ValidationReport, write_reports,
    write_reports_with,
};
use report_common::build_report;
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

/// A format that renders halfway and then fails (after the Markdown has been written).
struct Failing;

impl ReportFormat for Failing {
    fn name(&self) -> &str {
        "failing test format"
    }
    fn render(&self, _r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Err(ReportError::Render {
            format: "failing test format".into(),
            message: "injected failure".into(),
        })
    }
}

/// Every file under `dir` with its bytes.
fn snapshot_tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    fn go(base: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                go(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().display().to_string();
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    go(dir, dir, &mut out);
    out
}

/// Names in `dir` that start with a dot (temporary or set-aside folders).
fn hidden_entries(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn writes_a_new_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("reports/paper");
    let r = build_report(4, 3, 4);
    let w = write_reports(&dir, &r, None).unwrap();
    for f in ["report.md", "report.json", "sequences.csv", "junit.xml"] {
        assert!(dir.join(f).is_file(), "{f} missing");
        assert!(w.files.contains(&dir.join(f)));
    }
    assert!(w.junit_copy.is_none());
    assert!(hidden_entries(&tmp.path().join("reports")).is_empty());
}

#[test]
fn replaces_an_old_report_and_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    write_reports(&dir, &build_report(4, 3, 4), None).unwrap();
    fs::write(dir.join("stale.txt"), "from the old report").unwrap();
    let r2 = build_report(6, 5, 4);
    write_reports(&dir, &r2, None).unwrap();
    assert!(
        !dir.join("stale.txt").exists(),
        "old folder content must be gone"
    );
    let csv = fs::read_to_string(dir.join("sequences.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6 + 5 + 2);
    assert!(hidden_entries(tmp.path()).is_empty());
}

#[test]
fn a_failing_format_keeps_the_old_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    write_reports(&dir, &build_report(4, 3, 4), None).unwrap();
    let before = snapshot_tree(&dir);
    let formats: Vec<Box<dyn ReportFormat>> = vec![Box::new(MarkdownReport), Box::new(Failing)];
    let e = write_reports_with(&dir, &build_report(9, 9, 4), &formats, None).unwrap_err();
    assert!(e.to_string().contains("injected failure"), "{e}");
    assert_eq!(snapshot_tree(&dir), before, "old report changed");
    assert!(
        hidden_entries(tmp.path()).is_empty(),
        "temporary folder left behind"
    );
}

#[test]
fn refuses_a_folder_that_is_not_a_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("thesis");
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("chapter1.tex"), "precious").unwrap();
    let e = write_reports(&dir, &build_report(4, 3, 4), None).unwrap_err();
    assert!(matches!(e, ReportError::NotAReportFolder { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains(&dir.display().to_string()) && msg.contains("not a bogieval report"),
        "{msg}"
    );
    assert_eq!(
        fs::read_to_string(dir.join("chapter1.tex")).unwrap(),
        "precious"
    );
    assert!(hidden_entries(tmp.path()).is_empty());

    // A report.json that is not ours is refused too.
    fs::write(dir.join("report.json"), r#"{"schema_version": 1}"#).unwrap();
    assert!(matches!(
        write_reports(&dir, &build_report(4, 3, 4), None),
        Err(ReportError::NotAReportFolder { .. })
    ));
    // So is a plain file.
    let file = tmp.path().join("plain");
    fs::write(&file, "x").unwrap();
    assert!(matches!(
        write_reports(&file, &build_report(4, 3, 4), None),
        Err(ReportError::NotAReportFolder { .. })
    ));
    // An empty folder is fine.
    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    write_reports(&empty, &build_report(4, 3, 4), None).unwrap();
    assert!(empty.join("report.json").is_file());
}

#[test]
fn junit_copy_is_written_and_matches() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let junit = tmp.path().join("ci/results.xml");
    let w = write_reports(&dir, &build_report(4, 3, 4), Some(&junit)).unwrap();
    assert_eq!(w.junit_copy.as_deref(), Some(junit.as_path()));
    assert_eq!(
        fs::read(&junit).unwrap(),
        fs::read(dir.join("junit.xml")).unwrap()
    );
    assert!(hidden_entries(&tmp.path().join("ci")).is_empty());
    // Overwrites an older copy.
    fs::write(&junit, "old").unwrap();
    write_reports(&dir, &build_report(4, 3, 4), Some(&junit)).unwrap();
    assert!(fs::read_to_string(&junit).unwrap().starts_with("<?xml"));
    // A directory as the target is refused before anything is written.
    let before = snapshot_tree(&dir);
    let e = write_reports(&dir, &build_report(6, 6, 4), Some(tmp.path())).unwrap_err();
    assert!(matches!(e, ReportError::JunitTargetIsDir { .. }), "{e}");
    assert_eq!(snapshot_tree(&dir), before);
}

#[test]
fn unwritable_place_names_the_path_and_the_os_error() {
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("not-a-folder");
    fs::write(&blocker, "x").unwrap();
    // The parent of the report folder is a file: creating it must fail (even as root).
    let dir = blocker.join("out");
    let e = write_reports(&dir, &build_report(4, 3, 4), None).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, ReportError::Io { .. }), "{msg}");
    assert!(msg.contains(&blocker.display().to_string()), "{msg}");
    assert!(
        msg.to_lowercase().contains("not a directory") || msg.contains("os error"),
        "{msg}"
    );
    // The whole chain, as `error: {e:#}` prints it, says the OS error once.
    let mut chain = msg.clone();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        chain = format!("{chain}: {c}");
        cause = c.source();
    }
    assert_eq!(chain.matches("(os error").count(), 1, "{chain}");
}
