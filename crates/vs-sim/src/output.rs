//! Writing a run's outputs: `OUT/<run-name>/{log.csv, summary.json, figures}`,
//! and the suite's `OUT/summary.json` and `OUT/index.html`.

use crate::error::SimError;
use crate::log::RunSummary;
use crate::run::RunOutput;
use std::path::{Path, PathBuf};

/// Writes one run into `out/<name>/`: `log.csv`, `summary.json` and the
/// figures. Files are written to a temporary directory first and moved into
/// place at the end, so that a failure leaves nothing half-written.
pub fn write_run(out: &Path, run: &RunOutput, figures: bool) -> Result<PathBuf, SimError> {
    let dir = out.join(&run.summary.name);
    let tmp = out.join(format!(".{}.partial", run.summary.name));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| SimError::io(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| SimError::io(&tmp, e))?;
    run.log.write_csv_file(&tmp)?;
    write_json(&tmp.join("summary.json"), &run.summary)?;
    if let Some(img) = &run.sample_image {
        crate::vision::write_sample_image(&tmp, img)?;
    }
    if figures {
        crate::figures::write_figures(&run.log, &tmp)?;
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| SimError::io(&dir, e))?;
    }
    std::fs::rename(&tmp, &dir).map_err(|e| SimError::io(&dir, e))?;
    Ok(dir)
}

/// Writes a value as pretty JSON (serde_json).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(|e| SimError::io(path, e))
}

/// Writes `out/summary.json` (every run) and `out/index.html`.
pub fn write_suite(out: &Path, runs: &[RunSummary]) -> Result<(), SimError> {
    write_json(&out.join("summary.json"), &runs)?;
    crate::report::write_index(out, runs)?;
    Ok(())
}
