//! The comparison of a suite of runs: a plain-text (markdown) table for the
//! terminal and the docs, and a static `index.html` with the table and, for each
//! run, its figures and links to its log and summary.
//!
//! The index expects the layout the CLI writes: `out_dir/<run name>/` holding
//! `image.svg`, `errors.svg`, `depth.svg` (from [`crate::figures::write_figures`]),
//! `log.csv` and `summary.json`.

use crate::{RunSummary, SimError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The columns of [`comparison_table`].
pub const TABLE_COLUMNS: [&str; 12] = [
    "name",
    "prediction",
    "correction",
    "converged",
    "frames",
    "final error",
    "pose error (m)",
    "pose error (rad)",
    "max prediction error (px)",
    "prediction RMSE (px)",
    "final depth error (m)",
    "predicted frames",
];

/// The first columns of [`TABLE_COLUMNS`] are text (left-aligned), the rest right-aligned.
const TEXT_COLUMNS: usize = 3;

/// A float in scientific notation with 3 decimals (`1.234e-5`); non-finite
/// values as Rust prints them (`NaN`, `inf`).
fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        format!("{v}")
    }
}

fn opt_sci(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), sci)
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The cells of one row of [`comparison_table`].
fn table_row(r: &RunSummary) -> [String; 12] {
    [
        r.name.clone(),
        r.prediction.clone(),
        r.correction.clone(),
        yes_no(r.converged).to_string(),
        r.frames.to_string(),
        sci(r.final_error),
        sci(r.final_pose_error_m),
        sci(r.final_pose_error_rad),
        opt_sci(r.max_prediction_error_px),
        opt_sci(r.prediction_rmse_px),
        sci(r.final_depth_error_m),
        r.predicted_frames.to_string(),
    ]
}

/// Escapes a markdown table cell: `|` would end the cell, a newline the row.
fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A markdown table comparing the runs, one row per run, columns
/// [`TABLE_COLUMNS`] (name, prediction, correction, converged, frames, final
/// `||s - s*||`, final pose error in m and rad, largest and RMS prediction error
/// in px, final depth error in m, frames with a predicted feature). Columns are padded
/// so that the table also reads as plain text; floats are in scientific notation
/// with 3 decimals, a missing prediction error is `-`.
///
/// # Example
///
/// ```
/// use vs_sim::RunSummary;
/// let run = RunSummary {
///     name: "fig3".into(), prediction: "pose_exact".into(), correction: "image_pose".into(),
///     rig: "free_flying".into(), converged: true, outcome: "converged".into(), frames: 412,
///     final_error: 3.2e-5, final_true_error: 3.2e-5, final_pose_error_m: 1.1e-5,
///     final_pose_error_rad: 2.0e-5, max_prediction_error_px: Some(0.8),
///     prediction_rmse_px: Some(0.3), frames_to_converge: Some(412),
///     final_depth_error_m: 1e-7, predicted_frames: 120, pose_corrected_frames: 290,
///     tasks_completed: 1,
///     vision: None,
/// };
/// let table = vs_sim::report::comparison_table(&[run]);
/// let lines: Vec<&str> = table.lines().collect();
/// assert_eq!(lines.len(), 3); // header, separator, one run
/// assert!(lines[0].starts_with("| name"));
/// assert!(lines[2].contains("| fig3 ") && lines[2].contains("8.000e-1"));
/// ```
pub fn comparison_table(runs: &[RunSummary]) -> String {
    let rows: Vec<[String; 12]> = runs
        .iter()
        .map(|r| table_row(r).map(|c| md_cell(&c)))
        .collect();
    let mut widths = TABLE_COLUMNS.map(|h| h.chars().count().max(3));
    for row in &rows {
        for (w, c) in widths.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    // text left (name, prediction, correction), the rest right (numbers, yes/no)
    let line = |out: &mut String, cells: &mut dyn Iterator<Item = String>| {
        for (k, (c, w)) in cells.zip(widths).enumerate() {
            if k < TEXT_COLUMNS {
                let _ = write!(out, "| {c:<w$} ");
            } else {
                let _ = write!(out, "| {c:>w$} ");
            }
        }
        out.push_str("|\n");
    };
    line(&mut out, &mut TABLE_COLUMNS.iter().map(|h| h.to_string()));
    line(
        &mut out,
        &mut widths.iter().enumerate().map(|(k, w)| {
            if k < TEXT_COLUMNS {
                "-".repeat(*w)
            } else {
                // markdown right alignment
                format!("{}:", "-".repeat(w - 1))
            }
        }),
    );
    for row in rows {
        line(&mut out, &mut row.into_iter());
    }
    out
}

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

/// The figures linked from each run's section: file name and caption.
const FIGURES: [(&str, &str); 3] = [
    ("image.svg", "image-plane paths"),
    ("errors.svg", "feature errors e_i(t)"),
    ("depth.svg", "depth errors |Z_m,i - Z_i|"),
];

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222}\
table{border-collapse:collapse;font-size:14px}\
th,td{border:1px solid #bbb;padding:4px 8px}\
th{background:#eee}td.num{text-align:right;font-family:monospace}\
td.yes{color:#060}td.no{color:#a00}\
figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}\
figure img{max-width:100%;border:1px solid #ddd}\
section{margin-top:2em}";

/// Writes `out_dir/index.html` (creating `out_dir` if needed): a table of the runs
/// with every [`RunSummary`] field, then for each run its three figures
/// (`<run>/image.svg`, `<run>/errors.svg`, `<run>/depth.svg`, as `<img>`) and
/// links to `<run>/log.csv` and `<run>/summary.json`. Links are relative, so the
/// directory can be moved or served as it is. Returns the path written.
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
/// let index = vs_sim::report::write_index(&dir, &[])?;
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
    crate::output::write_file_atomic(&path, index_html(runs).as_bytes())?;
    Ok(path)
}

/// The page [`write_index`] writes.
fn index_html(runs: &[RunSummary]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>Visual servoing with missing features: runs</title>\n");
    let _ = writeln!(h, "<style>{STYLE}</style>\n</head>\n<body>");
    h.push_str("<h1>Visual servoing with missing features: runs</h1>\n");
    let _ = writeln!(
        h,
        "<p>{} run(s). Errors in normalized image units unless stated; \
         the pose error is the distance between the final and the desired pose.</p>",
        runs.len()
    );

    // the table: every field of RunSummary
    h.push_str("<table>\n<thead><tr>");
    for head in [
        "name",
        "prediction",
        "correction",
        "rig",
        "converged",
        "outcome",
        "frames",
        "final error",
        "final true error",
        "final pose error (m)",
        "final pose error (rad)",
        "max prediction error (px)",
        "prediction RMSE (px)",
        "frames to converge",
        "final depth error (m)",
        "predicted frames",
        "pose corrected frames",
        "tasks completed",
    ] {
        let _ = write!(h, "<th>{}</th>", html(head));
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    for r in runs {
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
        text(&mut h, &r.prediction);
        text(&mut h, &r.correction);
        text(&mut h, &r.rig);
        let yes = yes_no(r.converged);
        let _ = write!(h, "<td class=\"{yes}\">{yes}</td>");
        text(&mut h, &r.outcome);
        num(&mut h, r.frames.to_string());
        num(&mut h, sci(r.final_error));
        num(&mut h, sci(r.final_true_error));
        num(&mut h, sci(r.final_pose_error_m));
        num(&mut h, sci(r.final_pose_error_rad));
        num(&mut h, opt_sci(r.max_prediction_error_px));
        num(&mut h, opt_sci(r.prediction_rmse_px));
        num(
            &mut h,
            r.frames_to_converge
                .map_or_else(|| "-".to_string(), |k| k.to_string()),
        );
        num(&mut h, sci(r.final_depth_error_m));
        num(&mut h, r.predicted_frames.to_string());
        num(&mut h, r.pose_corrected_frames.to_string());
        num(&mut h, r.tasks_completed.to_string());
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n");

    // one section per run
    for r in runs {
        let dir = html(&url_segment(&r.name));
        let name = html(&r.name);
        let _ = writeln!(h, "<section id=\"run-{dir}\">\n<h2>{name}</h2>");
        let _ = writeln!(
            h,
            "<p>prediction <b>{}</b>, correction <b>{}</b>, rig <b>{}</b>: {} after {} frames \
             ({} predicted). <a href=\"{dir}/log.csv\">log.csv</a> · \
             <a href=\"{dir}/summary.json\">summary.json</a></p>",
            html(&r.prediction),
            html(&r.correction),
            html(&r.rig),
            html(&r.outcome),
            r.frames,
            r.predicted_frames
        );
        for (file, caption) in FIGURES {
            let _ = writeln!(
                h,
                "<figure><a href=\"{dir}/{file}\"><img src=\"{dir}/{file}\" alt=\"{name}: {cap}\" \
                 width=\"640\"></a><figcaption>{cap}</figcaption></figure>",
                cap = html(caption)
            );
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, pred_err: Option<f64>) -> RunSummary {
        RunSummary {
            name: name.into(),
            prediction: "image".into(),
            correction: "image".into(),
            rig: "eye_in_hand".into(),
            converged: false,
            outcome: "diverged".into(),
            frames: 7,
            final_error: 0.25,
            final_true_error: f64::NAN,
            final_pose_error_m: 1.5e-3,
            final_pose_error_rad: 2.0,
            max_prediction_error_px: pred_err,
            prediction_rmse_px: pred_err.map(|e| e / 2.0),
            frames_to_converge: None,
            final_depth_error_m: 0.0,
            predicted_frames: 3,
            pose_corrected_frames: 0,
            tasks_completed: 0,
            vision: None,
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
    fn table_has_one_aligned_row_per_run() {
        let t = comparison_table(&[run("a|b", None), run("long-run-name", Some(12.5))]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4);
        // every line has the same width: columns are padded
        let w = lines[0].chars().count();
        assert!(lines.iter().all(|l| l.chars().count() == w), "{t}");
        assert!(lines[2].starts_with("| a\\|b "));
        assert!(
            lines[2].contains(" - "),
            "missing prediction error is `-`: {t}"
        );
        assert!(lines[3].contains("1.250e1"));
        assert!(lines[2].contains(" no |"), "converged column: {t}");
        // 12 columns: 13 separators per line, the escaped `|` aside
        assert_eq!(lines[3].matches('|').count(), 13);
        // empty suite: header and separator only
        assert_eq!(comparison_table(&[]).lines().count(), 2);
    }

    #[test]
    fn index_escapes_names_and_shows_every_field() {
        let page = index_html(&[run("<script>", Some(1.0))]);
        assert!(!page.contains("<script>"));
        assert!(page.contains("&lt;script&gt;"));
        assert!(page.contains("%3Cscript%3E/image.svg"));
        // NaN is printed, not hidden
        assert!(page.contains("<td class=\"num\">NaN</td>"));
        // one column per RunSummary field: counted from its serialized form, so
        // that a field added to RunSummary without a column fails here
        let run = run("x", None);
        let fields = serde_json::to_value(&run)
            .ok()
            .and_then(|v| v.as_object().map(|o| o.len()))
            .unwrap_or(0);
        assert!(fields > 10, "RunSummary serializes to an object");
        assert_eq!(page.matches("<th>").count(), fields);
        assert_eq!(page.matches("<td").count(), fields);
    }
}
