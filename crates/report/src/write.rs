//! Writing a report folder atomically.
//!
//! Every format is rendered into a temporary sibling folder `.<name>.tmp-<pid>`, each file is
//! fsynced, then the folder replaces the target: an existing target is renamed aside to
//! `.<name>.old-<pid>`, the new folder is renamed in, the old one removed. Any error before the
//! swap removes the temporary folder and leaves the old report as it was; a failed swap puts
//! the old report back. A target that exists and is not a report folder bogieval wrote (no
//! `report.json` with `"generator": "bogieval"` and a `schema_version`) is refused, unless it
//! is an empty folder. The JUnit copy (`--junit F`) is written to `.<F>.tmp-<pid>` beside F,
//! fsynced and renamed over F.

use super::json::is_bogieval_report_json;
use super::{ReportError, ReportFormat, ValidationReport, standard_formats};
use rayon::prelude::*;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenReport {
    /// The report folder.
    pub dir: PathBuf,
    /// Every file in it, as full paths, in the order rendered.
    pub files: Vec<PathBuf>,
    /// The JUnit copy, if asked for.
    pub junit_copy: Option<PathBuf>,
}

fn io_err(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> ReportError {
    let path = path.to_path_buf();
    move |os_error| ReportError::Io {
        action,
        path,
        os_error,
    }
}

/// Write the standard formats (and a copy of `junit.xml` to `extra_junit`) into `dir`.
pub fn write_reports(
    dir: &Path,
    r: &ValidationReport,
    extra_junit: Option<&Path>,
) -> Result<WrittenReport, ReportError> {
    write_reports_with(dir, r, &standard_formats(), extra_junit)
}

/// Write the given formats into `dir` atomically. `extra_junit` needs a format that renders
/// `junit.xml` among `formats`.
pub fn write_reports_with(
    dir: &Path,
    r: &ValidationReport,
    formats: &[Box<dyn ReportFormat>],
    extra_junit: Option<&Path>,
) -> Result<WrittenReport, ReportError> {
    check_target(dir)?;
    if let Some(j) = extra_junit
        && j.is_dir()
    {
        return Err(ReportError::JunitTargetIsDir {
            path: j.to_path_buf(),
        });
    }
    let name = dir
        .file_name()
        .ok_or_else(|| ReportError::Io {
            action: "use as a report folder",
            path: dir.to_path_buf(),
            os_error: std::io::Error::new(std::io::ErrorKind::InvalidInput, "no folder name"),
        })?
        .to_string_lossy()
        .into_owned();
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&parent).map_err(io_err("create folder", &parent))?;
    let pid = std::process::id();
    let tmp = parent.join(format!(".{name}.tmp-{pid}"));
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(io_err("remove stale temporary folder", &tmp))?;
    }
    fs::create_dir(&tmp).map_err(io_err("create temporary folder", &tmp))?;

    let built = build(&tmp, r, formats, extra_junit, &name, pid);
    let (rel_files, junit_tmp) = match built {
        Ok(x) => x,
        Err(e) => {
            let _ = fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    let cleanup_junit = |junit_tmp: &Option<(PathBuf, PathBuf)>| {
        if let Some((t, _)) = junit_tmp {
            let _ = fs::remove_file(t);
        }
    };

    // Swap the folder in.
    if dir.exists() {
        let aside = parent.join(format!(".{name}.old-{pid}"));
        if aside.exists() {
            let _ = fs::remove_dir_all(&aside);
        }
        if let Err(e) = fs::rename(dir, &aside) {
            let _ = fs::remove_dir_all(&tmp);
            cleanup_junit(&junit_tmp);
            return Err(io_err("move the old report aside", dir)(e));
        }
        if let Err(e) = fs::rename(&tmp, dir) {
            let _ = fs::rename(&aside, dir);
            let _ = fs::remove_dir_all(&tmp);
            cleanup_junit(&junit_tmp);
            return Err(io_err("move the new report into place", dir)(e));
        }
        // The new report is in place; failing to delete the old one loses nothing.
        let _ = fs::remove_dir_all(&aside);
    } else if let Err(e) = fs::rename(&tmp, dir) {
        let _ = fs::remove_dir_all(&tmp);
        cleanup_junit(&junit_tmp);
        return Err(io_err("move the new report into place", dir)(e));
    }
    sync_dir(&parent);

    let junit_copy = match junit_tmp {
        Some((t, target)) => {
            if let Err(e) = fs::rename(&t, &target) {
                let _ = fs::remove_file(&t);
                return Err(io_err("write the JUnit copy", &target)(e));
            }
            if let Some(p) = target.parent() {
                sync_dir(p);
            }
            Some(target)
        }
        None => None,
    };
    Ok(WrittenReport {
        dir: dir.to_path_buf(),
        files: rel_files.iter().map(|f| dir.join(f)).collect(),
        junit_copy,
    })
}

/// Refuse a target that exists and is not ours.
fn check_target(dir: &Path) -> Result<(), ReportError> {
    let meta = match fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err("inspect", dir)(e)),
    };
    let not_ours = || ReportError::NotAReportFolder {
        path: dir.to_path_buf(),
    };
    if !meta.is_dir() {
        return Err(not_ours());
    }
    let json = dir.join("report.json");
    match fs::read_to_string(&json) {
        Ok(text) if is_bogieval_report_json(&text) => Ok(()),
        Ok(_) => Err(not_ours()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let empty = fs::read_dir(dir)
                .map_err(io_err("list", dir))?
                .next()
                .is_none();
            if empty { Ok(()) } else { Err(not_ours()) }
        }
        Err(_) => Err(not_ours()),
    }
}

type Built = (Vec<String>, Option<(PathBuf, PathBuf)>);

/// Render every format into `tmp`; prepare the JUnit copy's temporary file.
fn build(
    tmp: &Path,
    r: &ValidationReport,
    formats: &[Box<dyn ReportFormat>],
    extra_junit: Option<&Path>,
    name: &str,
    pid: u32,
) -> Result<Built, ReportError> {
    let mut files = Vec::new();
    let mut junit_bytes: Option<Vec<u8>> = None;
    // Rendering is pure, so the formats render side by side; they are written in order, and
    // the first format that failed is the error.
    let rendered: Vec<_> = formats.par_iter().map(|f| f.render(r)).collect();
    for (f, outputs) in formats.iter().zip(rendered) {
        for out in outputs? {
            if out.path.split('/').any(|c| c.is_empty() || c == "..") {
                return Err(ReportError::render(
                    f.name(),
                    format!("unsafe output path `{}`", out.path),
                ));
            }
            let path = tmp.join(&out.path);
            if let Some(p) = path.parent() {
                fs::create_dir_all(p).map_err(io_err("create folder", p))?;
            }
            write_synced(&path, &out.bytes)?;
            if out.path == "junit.xml" {
                junit_bytes = Some(out.bytes);
            }
            files.push(out.path);
        }
    }
    sync_tree(tmp);
    let junit_tmp = match extra_junit {
        None => None,
        Some(target) => {
            let bytes = junit_bytes.ok_or_else(|| {
                ReportError::render(
                    "JUnit copy",
                    format!("no format rendered junit.xml for the copy in `{name}`"),
                )
            })?;
            let file = target.file_name().ok_or_else(|| ReportError::Io {
                action: "write the JUnit copy",
                path: target.to_path_buf(),
                os_error: std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"),
            })?;
            let parent = match target.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            fs::create_dir_all(&parent).map_err(io_err("create folder", &parent))?;
            let t = parent.join(format!(".{}.tmp-{pid}", file.to_string_lossy()));
            write_synced(&t, &bytes)?;
            Some((t, target.to_path_buf()))
        }
    };
    Ok((files, junit_tmp))
}

fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let mut f = fs::File::create(path).map_err(io_err("create", path))?;
    f.write_all(bytes).map_err(io_err("write", path))?;
    f.sync_all().map_err(io_err("sync", path))
}

/// fsync a folder so renames in it are durable (best effort: not every platform allows it).
fn sync_dir(dir: &Path) {
    if let Ok(f) = fs::File::open(dir) {
        let _ = f.sync_all();
    }
}

fn sync_tree(dir: &Path) {
    if let Ok(rd) = fs::read_dir(dir) {
        for e in rd.flatten() {
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                sync_tree(&e.path());
            }
        }
    }
    sync_dir(dir);
}
