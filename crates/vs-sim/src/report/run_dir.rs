//! Writing a run's outputs: `OUT/<run-name>/{log.csv, summary.json, figures}`,
//! and the suite's `OUT/summary.json` and `OUT/index.html`.
//!
//! Every file and directory is written through [`crate::report::atomic`],
//! which keeps the promises of `docs/limits.md`.

use crate::error::SimError;
use crate::record::log::RunSummary;
use crate::report::atomic::{Staging, write_file_atomic, write_json};
use crate::scenario::Scenario;
use crate::sim::RunOutput;
use std::path::{Path, PathBuf};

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
/// [`crate::scenario::limits::MAX_FIGURE_FRAMES`] frames spread evenly over the run
/// ([`crate::record::sink::Decimated`]); the directory replaces the older output of
/// that name only when everything is written. Returns the run's output (its
/// log holding the figures' frames) and the directory.
///
/// # Errors
///
/// As [`write_run`], and the run's own errors.
pub fn stream_run(
    out: &Path,
    sim: &crate::sim::Simulation,
    figures: Option<&crate::figures::FigureOptions>,
) -> Result<(RunOutput, PathBuf), SimError> {
    use crate::record::sink::{CsvSink, Decimated, FrameSink, Tee};
    let staging = Staging::new(out, &sim.name)?;
    let csv_path = staging.path().join("log.csv");
    let mut csv = CsvSink::create(
        &csv_path,
        sim.scenario().target.points.len(),
        sim.joint_names().len(),
        sim.scenario().scheme.correction == vs_predict::Correction::Filter,
    )?;
    let mut kept = Decimated::new(crate::scenario::limits::MAX_FIGURE_FRAMES);
    let mut run = {
        let mut tee = Tee(&mut csv as &mut dyn FrameSink, &mut kept);
        let mut watched = Interruptible(&mut tee);
        sim.run_with(&mut watched)?
    };
    csv.finish()?
        .into_inner()
        .map_err(|e| SimError::write_io(&csv_path, e.into_error()))?
        .sync_all()
        .map_err(|e| SimError::write_io(&csv_path, e))?;
    run.log.frames = kept.into_frames();
    write_run_extras(staging.path(), &run, sim.scenario(), figures)?;
    let dir = staging.commit()?;
    Ok((run, dir))
}

/// A frame sink that ends the run once a signal asked the program to stop
/// ([`crate::report::interrupt`]): one relaxed atomic load a frame.
struct Interruptible<'a>(&'a mut dyn crate::record::sink::FrameSink);

impl crate::record::sink::FrameSink for Interruptible<'_> {
    fn frame(&mut self, frame: &crate::record::log::FrameRecord) -> Result<(), SimError> {
        crate::report::interrupt::check()?;
        self.0.frame(frame)
    }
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
        crate::sim::sensor::rendered::write_sample_image(dir, img)?;
    }
    if let Some(options) = figures {
        crate::figures::write_figures_with(&run.log, dir, options)?;
    }
    Ok(())
}

/// Writes `out/summary.json` (every run) and `out/index.html`, and the
/// [`crate::report::atomic::SUITE_MARKER`] that lets a later suite replace
/// them.
pub fn write_suite(out: &Path, runs: &[RunSummary]) -> Result<(), SimError> {
    write_file_atomic(
        &out.join(crate::report::atomic::SUITE_MARKER),
        b"written by vs-sim\n",
    )?;
    write_json(&out.join("summary.json"), &runs)?;
    crate::report::suite::write_index(out, runs)?;
    Ok(())
}
