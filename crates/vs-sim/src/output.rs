//! Writing a run's outputs: `OUT/<run-name>/{log.csv, summary.json, figures}`,
//! and the suite's `OUT/summary.json` and `OUT/index.html`.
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
use crate::log::RunSummary;
use crate::run::RunOutput;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The file every output directory written by vs-sim holds: an older run
/// directory is replaced only when it holds this file.
pub const MARKER: &str = ".vs-sim-output";

/// Longest run or campaign name, bytes.
pub const MAX_NAME_BYTES: usize = 128;

/// Checks that `name` can name a directory inside `--out` and nothing else:
/// not empty, at most [`MAX_NAME_BYTES`] bytes, not starting with `.` (so not
/// `.`, `..` nor a hidden name, which the temporary directories use), without
/// `/`, `\`, `:` or control characters (so not an absolute path nor a path of
/// several components). Returns why not.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("the name is empty".to_string());
    }
    if name.len() > MAX_NAME_BYTES {
        return Err(format!(
            "the name has {} bytes (at most {MAX_NAME_BYTES})",
            name.len()
        ));
    }
    if name.starts_with('.') {
        return Err(format!(
            "`{name}` starts with `.` (`.`, `..` and hidden names are refused)"
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\' | ':') || c.is_control())
    {
        return Err(format!(
            "`{}` contains {c:?} (a name is one path component: no `/`, `\\`, `:` or control character)",
            name.escape_debug()
        ));
    }
    let mut parts = Path::new(name).components();
    match (parts.next(), parts.next()) {
        (Some(std::path::Component::Normal(_)), None) => Ok(()),
        _ => Err(format!("`{name}` is not a single path component")),
    }
}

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
        std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
        let dir = out.join(format!(".{name}.tmp-{}", unique()));
        // create_dir (not _all): fails rather than reuse anything that exists
        std::fs::create_dir(&dir).map_err(|e| SimError::io(&dir, e))?;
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
        check_replaceable(&self.target)?;
        let parent = self.target.parent().unwrap_or_else(|| Path::new("."));
        let name = self
            .target
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let old = parent.join(format!(".{name}.old-{}", unique()));
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(|e| SimError::io(&self.target, e))?;
        }
        if let Err(e) = std::fs::rename(&self.dir, &self.target) {
            if had_old {
                // put the older output back
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(SimError::io(&self.target, e));
        }
        self.committed = true;
        if had_old {
            // `old` is the checked, marked directory this program wrote before
            std::fs::remove_dir_all(&old).map_err(|e| SimError::io(&old, e))?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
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
        return Err(SimError::io(path, e));
    }
    Ok(())
}

/// Writes one run into `out/<name>/`: `log.csv`, `summary.json`, `scenario.toml` and the
/// figures, built in a staging directory and moved into place at the end,
/// so that a failure leaves the older output of that name intact.
///
/// # Errors
///
/// [`SimError::Output`] when the run's name is not one plain path component
/// or `out/<name>` exists and is not an earlier output of vs-sim;
/// [`SimError::Io`] and write errors naming the file.
pub fn write_run(
    out: &Path,
    run: &RunOutput,
    scenario: &Scenario,
    figures: Option<&crate::figures::FigureOptions>,
) -> Result<PathBuf, SimError> {
    let staging = Staging::new(out, &run.summary.name)?;
    run.log.write_csv_file(staging.path())?;
    write_run_extras(staging.path(), run, scenario, figures)?;
    staging.commit()
}

/// Runs `sim` and writes its outputs into `out/<name>/` as it runs:
/// `log.csv` is streamed into the [`Staging`] directory frame by frame (memory
/// does not grow with the run), the figures are drawn from at most
/// [`crate::limits::MAX_FIGURE_FRAMES`] frames spread evenly over the run
/// ([`crate::sink::Decimated`]); the directory replaces the older output of
/// that name only when everything is written. Returns the run's output (its
/// log holding the figures' frames) and the directory.
///
/// # Errors
///
/// As [`write_run`], and the run's own errors.
pub fn stream_run(
    out: &Path,
    sim: &crate::Simulation,
    figures: Option<&crate::figures::FigureOptions>,
) -> Result<(RunOutput, PathBuf), SimError> {
    use crate::sink::{CsvSink, Decimated, FrameSink, Tee};
    let staging = Staging::new(out, &sim.name)?;
    let csv_path = staging.path().join("log.csv");
    let mut csv = CsvSink::create(
        &csv_path,
        sim.scenario().target.points.len(),
        sim.joint_names().len(),
    )?;
    let mut kept = Decimated::new(crate::limits::MAX_FIGURE_FRAMES);
    let mut run = {
        let mut tee = Tee(&mut csv as &mut dyn FrameSink, &mut kept);
        sim.run_with(&mut tee)?
    };
    csv.finish()?
        .into_inner()
        .map_err(|e| SimError::io(&csv_path, e.into_error()))?
        .sync_all()
        .map_err(|e| SimError::io(&csv_path, e))?;
    run.log.frames = kept.into_frames();
    write_run_extras(staging.path(), &run, sim.scenario(), figures)?;
    let dir = staging.commit()?;
    Ok((run, dir))
}

/// `summary.json`, `scenario.toml` (the scenario as it ran, every default
/// written out), the sample image and the figures of a run, into `dir`.
pub(crate) fn write_run_extras(
    dir: &Path,
    run: &RunOutput,
    scenario: &Scenario,
    figures: Option<&crate::figures::FigureOptions>,
) -> Result<(), SimError> {
    write_json(&dir.join("summary.json"), &run.summary)?;
    let toml_path = dir.join("scenario.toml");
    let text = toml::to_string(scenario).map_err(|e| SimError::Output {
        path: toml_path.clone(),
        reason: e.to_string(),
    })?;
    write_file_atomic(&toml_path, text.as_bytes())?;
    if let Some(img) = &run.sample_image {
        crate::vision::write_sample_image(dir, img)?;
    }
    if let Some(options) = figures {
        crate::figures::write_figures_with(&run.log, dir, options)?;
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

/// Writes `out/summary.json` (every run) and `out/index.html`.
pub fn write_suite(out: &Path, runs: &[RunSummary]) -> Result<(), SimError> {
    write_json(&out.join("summary.json"), &runs)?;
    crate::report::write_index(out, runs)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_one_plain_component() {
        assert!(check_name("paper-a reference_2").is_ok());
        for bad in [
            "",
            ".",
            "..",
            "../escaped",
            "/tmp/x",
            "a/b",
            ".hidden",
            "a\\b",
            "c:x",
        ] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
        assert!(check_name(&"a".repeat(MAX_NAME_BYTES)).is_ok());
        assert!(check_name(&"a".repeat(MAX_NAME_BYTES + 1)).is_err());
    }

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
