//! The per-episode rows of `episodes.csv`: one row per episode and strategy,
//! the episode's draws and the run's summary numbers.

use crate::campaign::sample::{Episode, Side};
use crate::campaign::spec::SuccessSpec;
use crate::campaign::strategy::Strategy;
use crate::error::{SimError, shorten};
use crate::record::log::RunSummary;
use crate::record::log::{FrameRecord, RunLog};
use crate::record::outcome::RunOutcome;
use crate::record::sink::FrameSink;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Fewer measured points than this in a frame leave the six degrees of
/// freedom unconstrained by the measurements alone.
pub const MIN_CONSTRAINING_POINTS: usize = 3;

/// One episode run with one strategy (a row of `episodes.csv`). Empty CSV
/// fields are `None`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeRow {
    /// Episode index, from 0.
    pub episode: usize,
    /// Strategy name.
    pub strategy: String,
    /// Seed of the run's own draws.
    pub run_seed: u64,
    /// True initial pose `x(t0)`: tx, m.
    pub tx: f64,
    /// ty, m.
    pub ty: f64,
    /// tz, m.
    pub tz: f64,
    /// theta ux, rad.
    pub tux: f64,
    /// theta uy, rad.
    pub tuy: f64,
    /// theta uz, rad.
    pub tuz: f64,
    /// Translation of the initial model error, m.
    pub model_translation_error: f64,
    /// Rotation of the initial model error, rad.
    pub model_rotation_error: f64,
    /// Half-size of the reduced window, normalized (empty: whole image).
    pub window_half: Option<f64>,
    /// The window holds every desired feature `s*` where the servo puts it
    /// ([`crate::campaign::window_holds_goal`]); `false`: an infeasible
    /// episode, left out of the aggregate's success rates and counted apart.
    /// (A file without the column reads as `true`.)
    #[serde(default = "feasible")]
    pub window_holds_goal: bool,
    /// `none`, `full`, `left`, `right`, `top`, `bottom`.
    pub occlusion_side: String,
    /// Occluder start, s (empty: no occluder).
    pub occlusion_start: Option<f64>,
    /// Occluder duration, s (0 without an occluder).
    pub occlusion_duration: f64,
    /// Pixel noise, px.
    pub pixel_sigma: f64,
    /// Velocity noise, m/s and rad/s.
    pub velocity_sigma: f64,
    /// Relative focal error of the estimator.
    pub focal_relative: f64,
    /// Principal-point error of the estimator, px.
    pub principal_point_px: f64,
    /// How the run ended: [`crate::record::outcome::RunOutcome::label`] (`converged`,
    /// `converged_off_target`, `iteration_limit`, `diverged`,
    /// `too_few_features`), with the message for `joint_limit: ...` and
    /// `failed: ...`.
    pub outcome: String,
    /// The run converged with the real camera on target
    /// ([`crate::record::outcome::RunOutcome::is_converged`]).
    pub converged: bool,
    /// The campaign's success rule ([`SuccessSpec`]).
    pub success: bool,
    /// Frames simulated.
    pub frames: usize,
    /// Frames to convergence (empty when it did not converge).
    pub frames_to_converge: Option<usize>,
    /// Final `||s - s*||` as used by the law, normalized.
    pub final_error: f64,
    /// Final `||s_true - s*||` against the truth, normalized (empty when a
    /// true point ended behind the camera).
    pub final_true_error: Option<f64>,
    /// Final camera pose error, m.
    pub final_pose_error_m: f64,
    /// Final camera pose error, rad.
    pub final_pose_error_rad: f64,
    /// Largest final `|Z_m - Z|`, m.
    pub final_depth_error_m: f64,
    /// Prediction RMSE over every predicted feature, px.
    pub prediction_rmse_px: Option<f64>,
    /// Prediction RMSE over the predicted features of the frames with fewer
    /// than 3 measured points, px.
    pub outage_rmse_px: Option<f64>,
    /// Largest prediction error, px.
    pub max_prediction_error_px: Option<f64>,
    /// Frames with at least one predicted feature.
    pub predicted_frames: usize,
    /// Frames in which (10)(11) corrected the pose.
    pub pose_corrected_frames: usize,
    /// Frames with fewer than 3 measured points.
    pub frames_below_3: usize,
    /// Longest run of consecutive frames with fewer than 3 measured points.
    pub longest_below_3: usize,
    /// Fewest measured points in a frame.
    pub min_measured: usize,
    /// Points measured at t0 (inside the window: no occluder is up yet).
    #[serde(default)]
    pub visible_t0: usize,
    /// Distinct points measured at least once over the run.
    #[serde(default)]
    pub features_seen: usize,
    /// With the pose filter: the first frame after which all 6 directions of
    /// the pose were known (empty: never, or no filter).
    #[serde(default)]
    pub observable_at: Option<usize>,
    /// With the pose filter: the fraction of frames whose true pose was
    /// inside the filter's 99 % ellipsoid (NEES; empty without a filter).
    #[serde(default)]
    pub nees_inside_99: Option<f64>,
}

fn feasible() -> bool {
    true
}

/// What the per-frame log adds to the summary: the frames with fewer than 3
/// measured points and the prediction error during them.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct OutageStats {
    /// Frames with fewer than 3 measured points.
    pub frames_below_3: usize,
    /// Longest run of such frames.
    pub longest_below_3: usize,
    /// Fewest measured points in a frame.
    pub min_measured: usize,
    /// Prediction RMSE over the predicted features of those frames, px.
    pub outage_rmse_px: Option<f64>,
    /// Points measured in the first frame.
    pub measured_t0: usize,
}

impl OutageStats {
    /// Counts from a recorded log (as [`OutageCounter`] over its frames).
    pub fn from_log(log: &RunLog) -> Self {
        let mut c = OutageCounter::new(log.camera);
        for f in &log.frames {
            c.push(f);
        }
        c.finish()
    }
}

/// Counts [`OutageStats`] frame by frame (a [`FrameSink`]: a campaign keeps no
/// frame). The prediction error of a feature is the pixel distance between
/// the value the law used and the true projection (features behind the
/// camera have no true projection and are skipped).
#[derive(Clone, Debug)]
pub struct OutageCounter {
    cam: vs_geom::CameraIntrinsics,
    st: OutageStats,
    run: usize,
    sum_sq: f64,
    count: usize,
    frames: usize,
}

impl OutageCounter {
    /// Nothing counted yet; errors in pixels of `cam`.
    pub fn new(cam: vs_geom::CameraIntrinsics) -> Self {
        Self {
            cam,
            st: OutageStats {
                min_measured: usize::MAX,
                ..OutageStats::default()
            },
            run: 0,
            sum_sq: 0.0,
            count: 0,
            frames: 0,
        }
    }

    /// Counts one frame.
    pub fn push(&mut self, f: &FrameRecord) {
        let (cam, st) = (&self.cam, &mut self.st);
        let m = f.measured.iter().filter(|b| **b).count();
        if self.frames == 0 {
            st.measured_t0 = m;
        }
        self.frames += 1;
        st.min_measured = st.min_measured.min(m);
        if m < MIN_CONSTRAINING_POINTS {
            st.frames_below_3 += 1;
            self.run += 1;
            st.longest_below_3 = st.longest_below_3.max(self.run);
            for i in 0..f.s.len() {
                if !f.measured[i] && f.s_true[i].is_finite() {
                    let du = cam.px * (f.s[i].x - f.s_true[i].x);
                    let dv = cam.py * (f.s[i].y - f.s_true[i].y);
                    self.sum_sq += du * du + dv * dv;
                    self.count += 1;
                }
            }
        } else {
            self.run = 0;
        }
    }

    /// The counts.
    pub fn finish(self) -> OutageStats {
        let mut st = self.st;
        if self.frames == 0 {
            st.min_measured = 0;
        }
        st.outage_rmse_px = (self.count > 0).then(|| (self.sum_sq / self.count as f64).sqrt());
        st
    }
}

impl FrameSink for OutageCounter {
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError> {
        self.push(frame);
        Ok(())
    }
}

/// The success rule: the run ended by a convergence of the estimate, by the
/// frame limit or unconfirmed (the camera stands where it stopped) (not by divergence, too few features, a joint limit or a
/// failure) with the final true camera pose within `success.pose_m` and
/// `success.pose_rad` of the desired one. The campaign's own tolerances decide,
/// not the `[stop]` ones: a `converged_off_target` run within them succeeds.
pub fn is_success(summary: &RunSummary, success: &SuccessSpec) -> bool {
    matches!(
        summary.outcome,
        RunOutcome::Converged
            | RunOutcome::ConvergedOffTarget { .. }
            | RunOutcome::Unconfirmed { .. }
            | RunOutcome::IterationLimit
    ) && summary.final_pose_error_m <= success.pose_m
        && summary.final_pose_error_rad <= success.pose_rad
}

/// The `outcome` column: the label, with the message where the row's other
/// columns do not already tell it (a joint limit, a failure).
fn row_outcome(outcome: &RunOutcome) -> String {
    match outcome {
        RunOutcome::JointLimit { .. } | RunOutcome::Failed { .. } => outcome.to_string(),
        _ => outcome.label().to_string(),
    }
}

impl EpisodeRow {
    /// The row of `episode` run with `strategy`.
    pub fn new(
        episode: &Episode,
        strategy: Strategy,
        summary: &RunSummary,
        outage: &OutageStats,
        success: &SuccessSpec,
    ) -> Self {
        let x = episode.c_m_o;
        EpisodeRow {
            episode: episode.index,
            strategy: strategy.name().to_string(),
            run_seed: episode.run_seed,
            tx: x[0],
            ty: x[1],
            tz: x[2],
            tux: x[3],
            tuy: x[4],
            tuz: x[5],
            model_translation_error: episode.model_translation_error,
            model_rotation_error: episode.model_rotation_error,
            window_half: episode.window_half,
            window_holds_goal: episode.window_holds_goal,
            occlusion_side: episode
                .occlusion
                .map_or("none", |o| o.side.name())
                .to_string(),
            occlusion_start: episode.occlusion.map(|o| o.start),
            occlusion_duration: episode.occlusion_duration(),
            pixel_sigma: episode.pixel_sigma,
            velocity_sigma: episode.velocity_sigma,
            focal_relative: episode.focal_relative,
            principal_point_px: episode.principal_point_px,
            outcome: row_outcome(&summary.outcome),
            converged: summary.converged,
            success: is_success(summary, success),
            frames: summary.frames,
            frames_to_converge: summary.frames_to_converge,
            final_error: summary.final_error,
            final_true_error: summary.final_true_error,
            final_pose_error_m: summary.final_pose_error_m,
            final_pose_error_rad: summary.final_pose_error_rad,
            final_depth_error_m: summary.final_depth_error_m,
            prediction_rmse_px: summary.prediction_rmse_px,
            outage_rmse_px: outage.outage_rmse_px,
            max_prediction_error_px: summary.max_prediction_error_px,
            predicted_frames: summary.predicted_frames,
            pose_corrected_frames: summary.pose_corrected_frames,
            frames_below_3: outage.frames_below_3,
            longest_below_3: outage.longest_below_3,
            min_measured: outage.min_measured,
            visible_t0: outage.measured_t0,
            features_seen: summary.features_seen,
            observable_at: summary.filter.and_then(|f| f.observable_at),
            nees_inside_99: summary.filter.map(|f| f.nees_inside_99),
        }
    }
}

/// Writes the rows as CSV (header first; floats in Rust's shortest round-trip
/// form, so reading them back gives the same bits).
pub fn write_rows<W: std::io::Write>(w: W, rows: &[EpisodeRow]) -> Result<(), csv::Error> {
    let mut out = csv::Writer::from_writer(w);
    for r in rows {
        out.serialize(r)?;
    }
    out.flush()?;
    Ok(())
}

/// The rows as CSV text.
pub fn rows_to_csv(rows: &[EpisodeRow]) -> Result<String, SimError> {
    let mut buf = Vec::new();
    write_rows(&mut buf, rows).map_err(|e| SimError::Output {
        path: "episodes.csv".into(),
        reason: e.to_string(),
    })?;
    String::from_utf8(buf).map_err(|e| SimError::Output {
        path: "episodes.csv".into(),
        reason: e.to_string(),
    })
}

/// Reads `episodes.csv`.
///
/// # Errors
///
/// [`SimError::Io`] when the file cannot be read, [`SimError::Parse`] naming
/// the file, the line and the field when a row does not match the columns.
pub fn read_rows(path: &Path) -> Result<Vec<EpisodeRow>, SimError> {
    let mut rows = Vec::new();
    for_each_row(path, |r| {
        rows.push(r);
        Ok(())
    })?;
    Ok(rows)
}

/// The longest line of `episodes.csv` read, bytes. A row has about 40
/// fields: numbers at most 24 bytes each in Rust's shortest round-trip form
/// (`-2.2250738585072014e-308`; integers at most 20 digits), a strategy name
/// of a few tens of bytes, and the `outcome`, whose `failed: ` message is an
/// error's text that may quote a path or two (up to 4096 bytes each on
/// Linux). 64 KiB is over ten times that; the header is shorter than a row.
pub const MAX_ROW_BYTES: u64 = 64 * 1024;

/// A reader failing once a line exceeds [`MAX_ROW_BYTES`]: the csv reader
/// grows a record until its end, and a file of NUL bytes was one record
/// growing without bound. (A quoted newline ends a line here too: the bound
/// is only ever looser than a row's.)
struct LineBound<R> {
    inner: R,
    line: u64,
}

impl<R: std::io::Read> std::io::Read for LineBound<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for b in &buf[..n] {
            self.line = if *b == b'\n' { 0 } else { self.line + 1 };
            if self.line > MAX_ROW_BYTES {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("a line longer than {MAX_ROW_BYTES} bytes: not a row vs-sim writes"),
                ));
            }
        }
        Ok(n)
    }
}

/// Reads `episodes.csv` one row at a time, handing each to `f` (which may
/// refuse it): memory holds one row (of at most [`MAX_ROW_BYTES`]), whatever
/// the file's length. Each row is checked as vs-sim writes it
/// ([`check_record`], [`check_texts`]).
///
/// # Errors
///
/// As [`read_rows`]; [`SimError::Parse`] naming the file when its first line
/// is not vs-sim's header; [`SimError::Invalid`] naming the file, the line
/// and the column of a number that is not finite or an unknown text; and
/// `f`'s error.
pub fn for_each_row(
    path: &Path,
    mut f: impl FnMut(EpisodeRow) -> Result<(), SimError>,
) -> Result<(), SimError> {
    crate::scenario::limits::check_regular_file(path)?;
    let file = std::fs::File::open(path).map_err(|e| SimError::io(path, e))?;
    let mut rdr = csv::Reader::from_reader(LineBound {
        inner: std::io::BufReader::new(file),
        line: 0,
    });
    let parse = |message: String| SimError::Parse {
        path: path.to_path_buf(),
        message,
    };
    let headers = rdr.headers().map_err(|e| parse(e.to_string()))?.clone();
    // the first two columns of every version of the file
    if headers.get(0) != Some("episode") || headers.get(1) != Some("strategy") {
        return Err(parse(
            "no episodes.csv header (its first line begins `episode,strategy`): \
             empty, truncated or not a file vs-sim wrote"
                .to_string(),
        ));
    }
    let outcome_col = headers.iter().position(|h| h == "outcome");
    let mut record = csv::StringRecord::new();
    while rdr
        .read_record(&mut record)
        .map_err(|e| parse(e.to_string()))?
    {
        let line = record.position().map_or(0, csv::Position::line);
        check_record(path, line, &headers, &record, outcome_col)?;
        let row: EpisodeRow = record
            .deserialize(Some(&headers))
            .map_err(|e| parse(format!("line {line}: {e}")))?;
        check_texts(path, line, &row)?;
        f(row)?;
    }
    Ok(())
}

/// A field of `path` at `line` under `column`, refused for `reason`.
fn bad_field(path: &Path, line: u64, column: &str, reason: String) -> SimError {
    SimError::Invalid {
        path: path.to_path_buf(),
        key: column.to_string(),
        reason: format!("line {line}: {reason}"),
    }
}

/// Every number of a row is finite: a field that reads as a float (`NaN`,
/// `inf`, `1e400` do) must be finite, whatever its column, so columns added
/// later are checked too. The one exception is the NaN of a row whose
/// `outcome` is `failed: ...`: a run that failed before its first frame has
/// no errors, and its summary holds NaN for them.
fn check_record(
    path: &Path,
    line: u64,
    headers: &csv::StringRecord,
    record: &csv::StringRecord,
    outcome_col: Option<usize>,
) -> Result<(), SimError> {
    let failed = outcome_col
        .and_then(|i| record.get(i))
        .is_some_and(|o| outcome_label(o) == Some(FAILED.label()));
    for (i, field) in record.iter().enumerate() {
        if let Ok(v) = field.parse::<f64>()
            && !v.is_finite()
            && !(failed && v.is_nan())
        {
            let column = headers.get(i).unwrap_or("?");
            return Err(bad_field(
                path,
                line,
                column,
                format!("`{}` is not a finite number", shorten(field, 64)),
            ));
        }
    }
    Ok(())
}

/// A failure (its label only matters).
const FAILED: RunOutcome = RunOutcome::Failed {
    message: String::new(),
};

/// The label of an `outcome` text as [`row_outcome`] writes it: a bare label,
/// or `joint_limit: ` or `failed: ` and the message; `None` for anything else.
fn outcome_label(text: &str) -> Option<&'static str> {
    // every label is written bare but these two, which carry their message
    let with_message = ["joint_limit", "failed"];
    RunOutcome::LABELS
        .iter()
        .copied()
        .find(|l| !with_message.contains(l) && *l == text)
        .or_else(|| {
            with_message.into_iter().find(|l| {
                text.strip_prefix(l)
                    .is_some_and(|rest| rest.starts_with(": "))
            })
        })
}

/// The text columns hold what vs-sim writes: a known `outcome`
/// ([`outcome_label`]) and an `occlusion_side` of `none` or a [`Side`] name.
fn check_texts(path: &Path, line: u64, row: &EpisodeRow) -> Result<(), SimError> {
    if outcome_label(&row.outcome).is_none() {
        return Err(bad_field(
            path,
            line,
            "outcome",
            format!("unknown outcome `{}`", shorten(&row.outcome, 64)),
        ));
    }
    let sides = [Side::Full, Side::Left, Side::Right, Side::Top, Side::Bottom];
    let side = row.occlusion_side.as_str();
    if side != "none" && !sides.iter().any(|s| s.name() == side) {
        return Err(bad_field(
            path,
            line,
            "occlusion_side",
            format!(
                "unknown side `{}` (none, full, left, right, top or bottom)",
                shorten(side, 64)
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `outcome` text `row_outcome` writes reads back as its label.
    #[test]
    fn written_outcomes_read_back() {
        let all = [
            RunOutcome::Converged,
            RunOutcome::ConvergedOffTarget {
                true_error: Some(0.5),
                pose_error_m: 2.0,
                pose_error_rad: 0.1,
            },
            RunOutcome::Unconfirmed {
                unmeasured: 2,
                in_view: 1,
                frame: 40,
            },
            RunOutcome::IterationLimit,
            RunOutcome::Diverged,
            RunOutcome::TooFewFeatures,
            RunOutcome::JointLimit {
                joint: "elbow, joint".to_string(),
                position: 3.5,
                lower: -3.0,
                upper: 3.0,
            },
            RunOutcome::Failed {
                message: String::new(),
            },
            RunOutcome::Failed {
                message: "a: b".to_string(),
            },
        ];
        for o in &all {
            assert_eq!(outcome_label(&row_outcome(o)), Some(o.label()), "{o}");
        }
        for text in [
            "",
            "exploded",
            "failed",
            "failedx",
            "joint_limit:x",
            "Converged",
        ] {
            assert_eq!(outcome_label(text), None, "{text}");
        }
    }
}
