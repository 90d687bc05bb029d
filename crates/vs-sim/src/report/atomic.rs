//! Writing without leaving anything half-written, and removing only what this
//! program wrote; the run directories ([`crate::report::run_dir`]), the
//! suite's index ([`crate::report::suite`]) and the campaigns write through
//! it.
//!
//! The promises (`docs/limits.md`):
//! - nothing outside `OUT` is written, renamed or removed: a run name is one
//!   safe path component ([`check_name`]);
//! - nothing is left half-written: a run directory is built in a fresh
//!   temporary sibling inside `OUT` ([`Staging`]) and moved into place by a
//!   rename; single files are written beside their target and renamed
//!   ([`write_file_atomic`]);
//! - the only directories ever removed are ones this program created: its own
//!   temporary directories, and an older run directory that holds the
//!   [`MARKER`] file this program writes into every directory it creates. A
//!   directory of the run's name without the marker is refused, not replaced.

use crate::error::SimError;
use crate::scenario::limits::check_name;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The file every output directory written by vs-sim holds: an older run
/// directory is replaced only when it holds this file.
pub const MARKER: &str = ".vs-sim-output";

/// The file a suite's `--out` holds once vs-sim wrote its `summary.json` and
/// `index.html` there: those two may then be replaced by a later suite. Not
/// [`MARKER`], which would make the whole directory replaceable as a run.
pub const SUITE_MARKER: &str = ".vs-sim-suite";

/// A unique suffix for temporary names: the process id and a counter.
fn unique() -> String {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    format!(
        "{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

/// Whether `dir` may be replaced by a new output of the same name: it does not
/// exist, or it is a real directory (not a link) holding [`MARKER`].
///
/// # Errors
///
/// [`SimError::Output`] naming `dir` when it exists and was not written by
/// this program.
pub fn check_replaceable(dir: &Path) -> Result<(), SimError> {
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(SimError::io(dir, e)),
        Ok(m) if m.is_dir() && dir.join(MARKER).is_file() => Ok(()),
        Ok(_) => Err(SimError::Output {
            path: dir.to_path_buf(),
            reason: format!(
                "exists and was not written by vs-sim (no `{MARKER}` file in it): \
                 not replacing it; move it away or choose another --out"
            ),
        }),
    }
}

/// Refuses an output directory `dir` that exists and is not a directory (a
/// file given as `--out`), before anything is written.
///
/// # Errors
///
/// [`SimError::Output`] naming `dir`.
pub fn check_out_dir(dir: &Path) -> Result<(), SimError> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => Err(SimError::Output {
            path: dir.to_path_buf(),
            reason: "exists and is not a directory".to_string(),
        }),
        _ => Ok(()),
    }
}

/// Whether the files `names` may be written into the output directory `dir`:
/// it does not exist, it holds [`MARKER`] or [`SUITE_MARKER`] (vs-sim wrote
/// it), or none of
/// `names` is in it (an empty directory, or one whose files keep their own
/// names). Called before anything runs, so that a command onto a directory
/// of the user's is refused before it writes.
///
/// # Errors
///
/// [`SimError::Output`] naming the first of `names` that exists in a
/// directory vs-sim did not write.
pub fn check_files_replaceable<'a>(
    dir: &Path,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), SimError> {
    check_out_dir(dir)?;
    if !dir.exists() || dir.join(MARKER).is_file() || dir.join(SUITE_MARKER).is_file() {
        return Ok(());
    }
    for name in names {
        let path = dir.join(name);
        if std::fs::symlink_metadata(&path).is_ok() {
            return Err(SimError::Output {
                path,
                reason: format!(
                    "exists in a directory not written by vs-sim (no `{MARKER}` file \
                     beside it): not replacing it; move it away or choose another --out"
                ),
            });
        }
    }
    Ok(())
}

/// A fresh temporary directory `OUT/.<name>.tmp-<pid>-<n>` that becomes
/// `OUT/<name>` on [`Staging::commit`]; dropped uncommitted, it is removed
/// (it is this program's own).
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates the temporary directory (and `out` if missing) for `out/<name>`.
    ///
    /// # Errors
    ///
    /// [`SimError::Output`] when `name` is not a safe name ([`check_name`]) or
    /// `out/<name>` exists without the marker ([`check_replaceable`]);
    /// [`SimError::Io`] when a directory cannot be created.
    pub fn new(out: &Path, name: &str) -> Result<Self, SimError> {
        check_name(name).map_err(|reason| SimError::Output {
            path: out.to_path_buf(),
            reason,
        })?;
        let target = out.join(name);
        check_replaceable(&target)?;
        std::fs::create_dir_all(out).map_err(|e| SimError::write_io(out, e))?;
        remove_stale(out, name);
        let dir = out.join(format!(".{name}.tmp-{}", unique()));
        // create_dir (not _all): fails rather than reuse anything that exists
        std::fs::create_dir(&dir).map_err(|e| SimError::write_io(&dir, e))?;
        crate::report::interrupt::staging_created();
        let staging = Self {
            dir,
            target,
            committed: false,
        };
        write_file_atomic(&staging.dir.join(MARKER), b"written by vs-sim\n")?;
        Ok(staging)
    }

    /// The temporary directory to write into.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Moves the temporary directory to `out/<name>`, replacing an older
    /// output of that name (checked again: it must hold the marker). The older
    /// one is first renamed aside, then removed.
    ///
    /// # Errors
    ///
    /// As [`check_replaceable`]; [`SimError::Io`] when a rename fails (the
    /// older output is then left in place or under its temporary name).
    pub fn commit(mut self) -> Result<PathBuf, SimError> {
        crate::report::interrupt::check()?;
        check_replaceable(&self.target)?;
        let parent = self.target.parent().unwrap_or_else(|| Path::new("."));
        let name = self
            .target
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let old = parent.join(format!(".{name}.old-{}", unique()));
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(|e| SimError::write_io(&self.target, e))?;
        }
        if let Err(e) = std::fs::rename(&self.dir, &self.target) {
            if had_old {
                // put the older output back
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(SimError::write_io(&self.target, e));
        }
        self.committed = true;
        if had_old {
            // `old` is the checked, marked directory this program wrote before
            std::fs::remove_dir_all(&old).map_err(|e| SimError::write_io(&old, e))?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
        crate::report::interrupt::staging_gone();
    }
}

/// Removes the temporary directories `out/.<name>.tmp-<pid>-<n>` and
/// `out/.<name>.old-<pid>-<n>` that a process killed before it could clean up
/// left behind: those of a process that no longer exists (`/proc/<pid>`
/// absent) and that hold [`MARKER`]. Where `/proc` is not there (not Linux)
/// nothing is removed: a live process's directory must never be.
fn remove_stale(out: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(out) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(file_name) = file_name.to_str() else {
            continue;
        };
        let rest = [".tmp-", ".old-"].iter().find_map(|kind| {
            file_name
                .strip_prefix('.')
                .and_then(|s| s.strip_prefix(name))
                .and_then(|s| s.strip_prefix(kind))
        });
        let Some(pid) = rest.and_then(|r| r.split('-').next()) else {
            continue;
        };
        let alive = pid.parse::<u32>().is_ok_and(|p| {
            p == std::process::id() || Path::new("/proc").join(p.to_string()).exists()
        });
        let path = entry.path();
        let ours = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir())
            && path.join(MARKER).is_file();
        if !alive && ours && pid.parse::<u32>().is_ok() {
            let _ = std::fs::remove_dir_all(&path);
        }
    }
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename:
/// `path` holds either its older content or all of the new one.
///
/// # Errors
///
/// [`SimError::Io`] naming the file.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    write_file_atomic_with(path, |w| w.write_all(bytes))
}

/// As [`write_file_atomic`], the content produced by `fill` into a buffered
/// writer.
///
/// # Errors
///
/// [`SimError::Io`] naming the file.
pub fn write_file_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), SimError> {
    use std::io::Write as _;
    let parent = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = parent.join(format!(".{name}.tmp-{}", unique()));
    // held until `tmp` is renamed or removed: a signal meanwhile waits for it
    let _write = crate::report::interrupt::FileWrite::begin()?;
    let result = (|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(SimError::write_io(path, e));
    }
    Ok(())
}

/// Writes a value as pretty JSON (serde_json), through a temporary file and a
/// rename.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    write_file_atomic(path, (text + "\n").as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::limits::MAX_NAME_BYTES;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vs-sim-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{e}"));
        d
    }

    #[test]
    fn unsafe_names_are_refused() {
        for bad in [
            "",
            ".",
            "..",
            "../escaped",
            "/abs",
            "a/b",
            "a\\b",
            "c:",
            ".x",
            "a\nb",
        ] {
            assert!(check_name(bad).is_err(), "{bad:?}");
        }
        assert!(check_name(&"x".repeat(MAX_NAME_BYTES + 1)).is_err());
        for good in ["a", "paper-a-reference", "run 2", "x.y", "élan"] {
            assert!(check_name(good).is_ok(), "{good}");
        }
    }

    /// A directory of the run's name not written by vs-sim is kept; one that
    /// was is replaced; an uncommitted staging directory disappears.
    #[test]
    fn only_marked_directories_are_replaced() {
        let out = scratch("marker");
        let foreign = out.join("r");
        std::fs::create_dir_all(&foreign).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(foreign.join("precious"), "keep").unwrap_or_else(|e| panic!("{e}"));
        assert!(Staging::new(&out, "r").is_err());
        assert!(foreign.join("precious").is_file());

        let s = Staging::new(&out, "s").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(s.path().join("a"), "1").unwrap_or_else(|e| panic!("{e}"));
        let dir = s.commit().unwrap_or_else(|e| panic!("{e}"));
        assert!(dir.join("a").is_file() && dir.join(MARKER).is_file());
        let s = Staging::new(&out, "s").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(s.path().join("b"), "2").unwrap_or_else(|e| panic!("{e}"));
        s.commit().unwrap_or_else(|e| panic!("{e}"));
        assert!(dir.join("b").is_file() && !dir.join("a").exists());

        let s = Staging::new(&out, "t").unwrap_or_else(|e| panic!("{e}"));
        let tmp = s.path().to_path_buf();
        drop(s);
        assert!(!tmp.exists() && !out.join("t").exists());
        let left: Vec<_> = std::fs::read_dir(&out)
            .unwrap_or_else(|e| panic!("{e}"))
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(left.len(), 2, "{left:?}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
