//! The comparison of a suite of runs: a plain-text (markdown) table for the
//! terminal and the docs, and a static `index.html` with the table and, for each
//! run, its figures and links to its log and summary.
//!
//! The index expects the layout the CLI writes: `out_dir/<run name>/` holding
//! `image.svg`, `errors.svg`, `depth.svg` (from [`crate::figures::write_figures`]),
//! `log.csv` and `summary.json`.

use crate::error::SimError;
use crate::record::log::RunSummary;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The columns of [`comparison_table`].
pub const TABLE_COLUMNS: [&str; 9] = [
    "name", "scheme", "outcome", "expected", "frames", "error", "pose m", "pred px", "pred fr",
];

/// The first columns of [`TABLE_COLUMNS`] are text (left-aligned), the rest right-aligned.
const TEXT_COLUMNS: usize = 4;

/// The terminal's width the table fits in.
pub const TABLE_WIDTH: usize = 100;

/// Spaces between two columns.
const GAP: usize = 2;

/// A float in scientific notation with 3 decimals (`1.234e-5`); non-finite
/// values as `-` (a missing value, as `null` in the JSON).
fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "-".to_string()
    }
}

/// A float in scientific notation with 1 decimal (`1.2e-5`), `-` when not finite.
fn short(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1e}")
    } else {
        "-".to_string()
    }
}

fn opt_sci(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), sci)
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// `prediction/correction` in short words: `pose/pose` is the pose prediction
/// (8) with the pose correction (11), `pose/image` the same prediction with the
/// image correction (9), `image/...` the image prediction (4)(5), `euler/...`
/// the Euler pose integration.
pub fn scheme_label(r: &RunSummary) -> String {
    let p = match r.prediction.as_str() {
        "pose_exact" => "pose",
        "pose_euler" => "euler",
        other => other,
    };
    let c = match r.correction.as_str() {
        "image_pose" => "pose",
        other => other,
    };
    format!("{p}/{c}")
}

/// The cells of one row of [`comparison_table`].
fn table_row(r: &RunSummary) -> [String; 9] {
    [
        r.name.clone(),
        scheme_label(r),
        r.outcome.label().to_string(),
        yes_no(r.as_expected()).to_string(),
        r.frames.to_string(),
        short(r.final_error),
        short(r.final_pose_error_m),
        r.max_prediction_error_px
            .map_or_else(|| "-".to_string(), short),
        r.predicted_frames.to_string(),
    ]
}

/// `s` cut to `w` characters, the last one an ellipsis when cut.
fn fit(s: &str, w: usize) -> String {
    if s.chars().count() <= w {
        s.to_string()
    } else {
        let mut out: String = s.chars().take(w.saturating_sub(1)).collect();
        out.push('…');
        out
    }
}

/// Words of `text` on lines of at most `width` characters, each line after the
/// first indented by `indent` spaces (a word longer than a line stays whole).
pub(crate) fn wrap(text: &str, width: usize, indent: usize) -> String {
    let mut out = String::new();
    let mut col = 0;
    for word in text.split_whitespace() {
        let len = word.chars().count();
        if col > 0 && col + 1 + len > width {
            out.push('\n');
            out.push_str(&" ".repeat(indent));
            col = indent;
        } else if col > 0 {
            out.push(' ');
            col += 1;
        }
        out.push_str(word);
        col += len;
    }
    out
}

/// The terminal report of a suite: one row per run, columns `TABLE_COLUMNS`
/// (name, `prediction/correction` (`scheme_label`), outcome, whether it is
/// one its scenario expects (`expect`), frames, final
/// `||s - s*||`, final pose error in m, largest prediction error in px, frames
/// with a predicted feature), padded to fit 100 columns (`TABLE_WIDTH`) (a long
/// name is cut with an ellipsis), then one line per run that did not converge
/// or not as expected, with its outcome's message and the expected labels,
/// wrapped to the same width, and the suite's verdict (a line). Missing values are `-`.
///
/// # Example
///
/// ```
/// use vs_sim::{RunOutcome, RunSummary};
/// let run = RunSummary {
///     name: "fig3".into(), scheme: "pose_pred_pose_corr".into(), prediction: "pose_exact".into(), correction: "image_pose".into(),
///     rig: "free_flying".into(), converged: false, outcome: RunOutcome::IterationLimit,
///     expected: vec!["converged".into()],
///     frames: 412, final_error: 3.2e-5, final_true_error: Some(3.2e-5), final_pose_error_m: 1.1e-5,
///     final_pose_error_rad: 2.0e-5, max_prediction_error_px: Some(0.8),
///     prediction_rmse_px: Some(0.3), frames_to_converge: None,
///     final_depth_error_m: 1e-7, predicted_frames: 120, pose_corrected_frames: 290,
///     tasks_completed: 0, features_seen: 4, filter: None,
///     vision: None,
/// };
/// let table = vs_sim::comparison_table(&[run]);
/// let lines: Vec<&str> = table.lines().collect();
/// assert_eq!(lines.len(), 4); // header, one run, its outcome's message, the verdict
/// assert!(lines[0].starts_with("name"));
/// assert!(lines[1].contains("pose/pose") && lines[1].contains("iteration_limit"));
/// assert!(lines[2].starts_with("fig3: iteration_limit: "));
/// assert!(lines[2].ends_with("(expected: converged)"));
/// assert!(lines[3].starts_with("NOT as expected: 1 of 1 run(s): fig3"));
/// assert!(lines.iter().all(|l| l.chars().count() <= 100)); // the table's width
/// ```
pub fn comparison_table(runs: &[RunSummary]) -> String {
    let rows: Vec<[String; 9]> = runs.iter().map(table_row).collect();
    let mut widths = TABLE_COLUMNS.map(|h| h.chars().count());
    for row in &rows {
        for (w, c) in widths.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let total = widths.iter().sum::<usize>() + GAP * (widths.len() - 1);
    if total > TABLE_WIDTH {
        // the name gives way first: every other column is short and needed whole
        widths[0] = widths[0]
            .saturating_sub(total - TABLE_WIDTH)
            .max(TABLE_COLUMNS[0].len());
    }
    let mut out = String::new();
    let line = |out: &mut String, cells: &[String]| {
        let mut l = String::new();
        for (k, (c, w)) in cells.iter().zip(widths).enumerate() {
            if k > 0 {
                l.push_str(&" ".repeat(GAP));
            }
            let c = fit(c, w);
            if k < TEXT_COLUMNS {
                let _ = write!(l, "{c:<w$}");
            } else {
                let _ = write!(l, "{c:>w$}");
            }
        }
        out.push_str(l.trim_end());
        out.push('\n');
    };
    line(&mut out, &TABLE_COLUMNS.map(str::to_string));
    for row in &rows {
        line(&mut out, row);
    }
    for r in runs
        .iter()
        .filter(|r| !r.outcome.is_converged() || !r.as_expected())
    {
        let text = format!(
            "{}: {} (expected: {})",
            r.name,
            r.outcome,
            r.expected.join(" or ")
        );
        out.push_str(&wrap(&text, TABLE_WIDTH, 4));
        out.push('\n');
    }
    out.push_str(&wrap(&verdict(runs), TABLE_WIDTH, 4));
    out.push('\n');
    out
}

/// The suite's verdict, the table's last line: every run ended as its
/// scenario expects, or which did not.
pub fn verdict(runs: &[RunSummary]) -> String {
    let unexpected: Vec<&str> = runs
        .iter()
        .filter(|r| !r.as_expected())
        .map(|r| r.name.as_str())
        .collect();
    if unexpected.is_empty() {
        format!(
            "as expected: all {} run(s) ended as their scenarios expect",
            runs.len()
        )
    } else {
        format!(
            "NOT as expected: {} of {} run(s): {}",
            unexpected.len(),
            runs.len(),
            unexpected.join(", ")
        )
    }
}

/// The legend printed under [`comparison_table`].
pub const TABLE_LEGEND: &str = "scheme: prediction/correction; expected: the outcome is one \
its scenario expects (`expect`, default converged); error: final ||s - s*|| \
(normalized); pose m: final true pose error; pred px: largest prediction error; pred fr: \
frames with a predicted feature";

/// Escapes text for HTML element content and attribute values.
fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Percent-encodes one path segment of a relative URL (RFC 3986 unreserved
/// characters stay as they are), so that a run name with spaces, `#`, `?` or
/// `/` still links to its directory.
fn url_segment(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~') {
            out.push(char::from(b));
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// The figures linked from each run's section, when the run's directory holds
/// them: file name and caption.
pub const FIGURES: [(&str, &str); 4] = [
    ("image.svg", "image-plane paths"),
    ("errors.svg", "feature errors e_i(t)"),
    ("depth.svg", "depth errors |Z_m,i - Z_i|"),
    (
        "sample.png",
        "rendered frame with detections and predictions",
    ),
];

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222;max-width:1360px}\
table{border-collapse:collapse;font-size:13px}\
th,td{border:1px solid #bbb;padding:3px 6px}\
th{background:#eee;font-weight:normal}td.num{text-align:right;font-family:monospace}\
td.yes{color:#060}td.no{color:#a00}\
figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}\
figure img{width:420px;border:1px solid #ddd}\
pre{background:#f6f6f6;padding:0.6em;font-size:12px;overflow-x:auto}\
dl{display:grid;grid-template-columns:max-content auto;gap:2px 12px;font-size:14px}\
dt{color:#555}dd{margin:0;font-family:monospace}\
section{margin-top:2em}";

/// The columns of the index's table (the rest of each summary is in the run's
/// section): header and tooltip.
const INDEX_COLUMNS: [(&str, &str); 14] = [
    ("name", "run name"),
    ("scheme", "prediction/correction"),
    ("rig", "free_flying, eye_in_hand or eye_to_hand"),
    ("outcome", "how the run ended"),
    (
        "expected",
        "the outcome is one its scenario expects (expect; default converged)",
    ),
    ("frames", "frames simulated"),
    (
        "error",
        "final ||s - s*|| of the values the law used, normalized",
    ),
    ("true error", "final ||s_true - s*||, normalized"),
    ("pose (m)", "final true pose error, m"),
    ("pose (rad)", "final true pose error, rad"),
    (
        "pred max (px)",
        "largest prediction error against the truth, px",
    ),
    (
        "pred RMSE (px)",
        "RMS prediction error against the truth, px",
    ),
    ("depth (m)", "largest final |Z_m - Z|, m"),
    ("predicted", "frames with a predicted feature"),
];

/// Writes `out_dir/index.html` (creating `out_dir` if needed): a table of the
/// runs (14 columns that fit a 1400 px window; missing values are `-`), then
/// for each run every field of its [`RunSummary`], the outcome's message, its
/// figures (those present in `out_dir/<run>/`, each linked),
/// links to `<run>/log.csv`, `<run>/summary.json` and `<run>/scenario.toml`, and
/// the scenario's text when `<run>/scenario.toml` exists. Links are relative,
/// so the directory can be moved or served as it is. Returns the path written.
///
/// # Errors
///
/// [`SimError::Output`] naming `out_dir` or `index.html` when either cannot be written.
///
/// # Example
///
/// ```
/// # fn main() -> Result<(), vs_sim::SimError> {
/// let dir = std::env::temp_dir().join(format!("vs-sim-doc-index-{}", std::process::id()));
/// let index = vs_sim::write_index(&dir, &[])?;
/// assert!(std::fs::read_to_string(&index).map_or(false, |s| s.contains("<table")));
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok(()) }
/// ```
pub fn write_index(out_dir: &Path, runs: &[RunSummary]) -> Result<PathBuf, SimError> {
    std::fs::create_dir_all(out_dir).map_err(|e| SimError::Output {
        path: out_dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let path = out_dir.join("index.html");
    let runs: Vec<RunPage> = runs
        .iter()
        .map(|r| {
            let dir = out_dir.join(&r.name);
            RunPage {
                summary: r,
                figures: FIGURES
                    .iter()
                    .filter(|(f, _)| dir.join(f).is_file())
                    .copied()
                    .collect(),
                scenario: std::fs::read_to_string(dir.join("scenario.toml")).ok(),
            }
        })
        .collect();
    crate::report::atomic::write_file_atomic(&path, index_html(&runs).as_bytes())?;
    Ok(path)
}

/// What the index shows of one run.
struct RunPage<'a> {
    summary: &'a RunSummary,
    /// The figures found in the run's directory.
    figures: Vec<(&'static str, &'static str)>,
    /// The scenario's text, when the run's directory holds it.
    scenario: Option<String>,
}

/// The page [`write_index`] writes.
fn index_html(runs: &[RunPage]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>Visual servoing with missing features: runs</title>\n");
    let _ = writeln!(h, "<style>{STYLE}</style>\n</head>\n<body>");
    h.push_str("<h1>Visual servoing with missing features: runs</h1>\n");
    let _ = writeln!(
        h,
        "<p>{} run(s). Errors in normalized image units unless stated; the pose error is \
         the distance between the final true pose and the desired one. A dash is a value \
         that does not exist (nothing predicted, a point behind the camera).</p>",
        runs.len()
    );

    h.push_str("<table>\n<thead><tr>");
    for (head, tip) in INDEX_COLUMNS {
        let _ = write!(h, "<th title=\"{}\">{}</th>", html(tip), html(head));
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    for page in runs {
        let r = page.summary;
        let text = |h: &mut String, s: &str| {
            let _ = write!(h, "<td>{}</td>", html(s));
        };
        let num = |h: &mut String, s: String| {
            let _ = write!(h, "<td class=\"num\">{}</td>", html(&s));
        };
        h.push_str("<tr>");
        let _ = write!(
            h,
            "<td><a href=\"#run-{}\">{}</a></td>",
            html(&url_segment(&r.name)),
            html(&r.name)
        );
        text(&mut h, &scheme_label(r));
        text(&mut h, &r.rig);
        let class = yes_no(r.outcome.is_converged());
        let _ = write!(h, "<td class=\"{class}\">{}</td>", html(r.outcome.label()));
        let class = yes_no(r.as_expected());
        let _ = write!(
            h,
            "<td class=\"{class}\" title=\"{}\">{class}</td>",
            html(&r.expected.join(" or "))
        );
        num(&mut h, r.frames.to_string());
        num(&mut h, sci(r.final_error));
        num(&mut h, opt_sci(r.final_true_error));
        num(&mut h, sci(r.final_pose_error_m));
        num(&mut h, sci(r.final_pose_error_rad));
        num(&mut h, opt_sci(r.max_prediction_error_px));
        num(&mut h, opt_sci(r.prediction_rmse_px));
        num(&mut h, sci(r.final_depth_error_m));
        num(&mut h, r.predicted_frames.to_string());
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n");

    for page in runs {
        run_section(&mut h, page);
    }
    h.push_str("</body>\n</html>\n");
    h
}

/// One run's section: every summary field, the outcome's message, the figures,
/// the links and the scenario.
fn run_section(h: &mut String, page: &RunPage) {
    let r = page.summary;
    let dir = html(&url_segment(&r.name));
    let name = html(&r.name);
    let _ = writeln!(h, "<section id=\"run-{dir}\">\n<h2>{name}</h2>");
    let _ = writeln!(
        h,
        "<p><b>{}</b>{}</p>",
        html(r.outcome.label()),
        r.outcome
            .message()
            .map_or_else(String::new, |m| format!(": {}", html(&m)))
    );
    h.push_str("<dl>\n");
    let field = |h: &mut String, k: &str, v: String| {
        let _ = writeln!(h, "<dt>{}</dt><dd>{}</dd>", html(k), html(&v));
    };
    field(h, "scheme", r.scheme.clone());
    field(h, "prediction", r.prediction.clone());
    field(h, "correction", r.correction.clone());
    field(h, "rig", r.rig.clone());
    field(
        h,
        "expected",
        format!(
            "{} ({})",
            r.expected.join(" or "),
            if r.as_expected() {
                "as expected"
            } else {
                "not as expected"
            }
        ),
    );
    field(
        h,
        "converged (real camera on target)",
        yes_no(r.converged).to_string(),
    );
    field(h, "frames", r.frames.to_string());
    field(
        h,
        "frames to converge",
        r.frames_to_converge
            .map_or_else(|| "-".to_string(), |k| k.to_string()),
    );
    field(h, "final error", sci(r.final_error));
    field(h, "final true error", opt_sci(r.final_true_error));
    field(h, "final pose error (m)", sci(r.final_pose_error_m));
    field(h, "final pose error (rad)", sci(r.final_pose_error_rad));
    field(
        h,
        "max prediction error (px)",
        opt_sci(r.max_prediction_error_px),
    );
    field(h, "prediction RMSE (px)", opt_sci(r.prediction_rmse_px));
    field(h, "final depth error (m)", sci(r.final_depth_error_m));
    field(h, "predicted frames", r.predicted_frames.to_string());
    field(
        h,
        "pose corrected frames",
        r.pose_corrected_frames.to_string(),
    );
    field(h, "tasks completed", r.tasks_completed.to_string());
    field(h, "features seen", r.features_seen.to_string());
    if let Some(f) = &r.filter {
        field(
            h,
            "filter",
            format!(
                "observable from frame {}; true pose inside the 99 % ellipsoid in {:.1} % of \
                 the frames (mean NEES {}); {} re-initialisations",
                f.observable_at
                    .map_or_else(|| "- (never)".to_string(), |k| k.to_string()),
                100.0 * f.nees_inside_99,
                sci(f.nees_mean),
                f.reinitialised_frames
            ),
        );
    }
    h.push_str("</dl>\n");
    let _ = writeln!(
        h,
        "<p><a href=\"{dir}/log.csv\">log.csv</a> · <a href=\"{dir}/summary.json\">summary.json</a>{}</p>",
        if page.scenario.is_some() {
            format!(" · <a href=\"{dir}/scenario.toml\">scenario.toml</a>")
        } else {
            String::new()
        }
    );
    for (file, caption) in &page.figures {
        let _ = writeln!(
            h,
            "<figure><a href=\"{dir}/{file}\"><img src=\"{dir}/{file}\" alt=\"{name}: {cap}\"></a>\
             <figcaption>{name}: {cap}</figcaption></figure>",
            cap = html(caption)
        );
    }
    if let Some(text) = &page.scenario {
        let _ = writeln!(
            h,
            "<details><summary>scenario</summary><pre>{}</pre></details>",
            html(text)
        );
    }
    h.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::outcome::RunOutcome;

    fn run(name: &str, pred_err: Option<f64>) -> RunSummary {
        RunSummary {
            name: name.into(),
            scheme: "image_pred_image_corr".into(),
            prediction: "image".into(),
            correction: "image".into(),
            rig: "eye_in_hand".into(),
            converged: false,
            outcome: RunOutcome::Diverged,
            expected: vec!["converged".into()],
            frames: 7,
            final_error: 0.25,
            final_true_error: None,
            final_pose_error_m: 1.5e-3,
            final_pose_error_rad: 2.0,
            max_prediction_error_px: pred_err,
            prediction_rmse_px: pred_err.map(|e| e / 2.0),
            frames_to_converge: None,
            final_depth_error_m: f64::NAN,
            predicted_frames: 3,
            pose_corrected_frames: 0,
            tasks_completed: 0,
            features_seen: 0,
            filter: None,
            vision: None,
        }
    }

    fn page(r: &RunSummary) -> RunPage<'_> {
        RunPage {
            summary: r,
            figures: FIGURES.to_vec(),
            scenario: Some("[target]\npoints = [[0, 0, 0]] # <b>".to_string()),
        }
    }

    #[test]
    fn escapes_html_and_urls() {
        assert_eq!(
            html("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
        assert_eq!(url_segment("fig 2#a/b"), "fig%202%23a%2Fb");
        assert_eq!(url_segment("fig2_eye-in-hand.v1~"), "fig2_eye-in-hand.v1~");
        // multi-byte characters are encoded byte by byte
        assert_eq!(url_segment("é"), "%C3%A9");
    }

    #[test]
    fn table_fits_100_columns_with_outcome_and_messages() {
        let mut long = run(&"a-very-long-run-name-".repeat(4), Some(12.5));
        long.outcome = RunOutcome::ConvergedOffTarget {
            true_error: Some(0.4),
            pose_error_m: 2.3,
            pose_error_rad: 1.0,
        };
        let mut ok = run("ok", None);
        ok.outcome = RunOutcome::Converged;
        ok.converged = true;
        let t = comparison_table(&[run("diverging", None), long, ok]);
        let lines: Vec<&str> = t.lines().collect();
        assert!(
            lines.iter().all(|l| l.chars().count() <= TABLE_WIDTH),
            "{t}"
        );
        // header, three rows, then a message per run that did not converge
        assert!(lines[1].starts_with("diverging ") && lines[1].contains("diverged"));
        assert!(lines[1].contains("image/image"));
        assert!(lines[2].contains('…') && lines[2].contains("converged_off_target"));
        assert!(lines[2].contains("1.2e1"), "prediction error: {t}");
        assert!(
            lines[3].starts_with("ok ") && lines[3].contains(" - "),
            "{t}"
        );
        assert!(lines[4].starts_with("diverging: diverged: "), "{t}");
        assert!(t.contains("pose error 2.300e0 m"), "{t}");
        assert!(lines[4].ends_with("(expected: converged)"), "{t}");
        assert!(!t.contains("ok: "), "no message for a convergence: {t}");
        // the expected column and the verdict: two runs not as expected
        assert!(
            lines[1].contains(" no ") && lines[3].contains(" yes "),
            "{t}"
        );
        assert!(
            t.contains("\nNOT as expected: 2 of 3 run(s): diverging,\n    a-very"),
            "{t}"
        );
        // a failure its scenario expects: as expected, its message says so
        let mut expected_failure = run("fails", None);
        expected_failure.expected = vec!["iteration_limit".into(), "diverged".into()];
        let t = comparison_table(&[expected_failure]);
        assert!(t.contains("(expected: iteration_limit or diverged)"), "{t}");
        assert!(
            t.lines()
                .last()
                .is_some_and(|l| l.starts_with("as expected: all 1 run(s)"))
        );
        assert_eq!(comparison_table(&[]).lines().count(), 2);
    }

    #[test]
    fn index_escapes_names_dashes_missing_values_and_shows_every_field() {
        let bad = run("<script>", Some(1.0));
        let page_html = index_html(&[page(&bad)]);
        assert!(!page_html.contains("<script>"));
        assert!(page_html.contains("&lt;script&gt;"));
        assert!(page_html.contains("%3Cscript%3E/image.svg"));
        assert!(page_html.contains("%3Cscript%3E/sample.png"));
        // the scenario's text, escaped
        assert!(page_html.contains("# &lt;b&gt;"));
        // NaN is a dash, never printed
        assert!(!page_html.contains("NaN") && !page_html.contains("inf<"));
        assert!(page_html.contains("<td class=\"num\">-</td>"));
        // every RunSummary field is shown: counted from its serialized form, so
        // that a field added to RunSummary without a line here fails
        let r = run("x", None);
        let fields = serde_json::to_value(&r)
            .ok()
            .and_then(|v| v.as_object().map(|o| o.len()))
            .unwrap_or(0);
        assert!(fields > 10, "RunSummary serializes to an object");
        let one = index_html(&[page(&r)]);
        // the name is the heading, the outcome the paragraph under it
        assert_eq!(one.matches("<dt>").count(), fields - 2);
        assert_eq!(one.matches("<th ").count(), INDEX_COLUMNS.len());
        assert_eq!(one.matches("<td").count(), INDEX_COLUMNS.len());
    }
}
