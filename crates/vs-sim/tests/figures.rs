//! The figures and the HTML index of a run, on synthetic logs: files exist, PNGs
//! have the announced size, SVGs hold the field-of-view box, one colour per
//! feature with predicted phases dashed, occluders and sheets, every feature
//! labelled, the index links every figure; empty, single-frame, NaN and
//! inconsistent logs.

// test helpers outside #[test] fns: a failed read or parse is a failed test
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Twist};
use vs_sim::RunOutcome;
use vs_sim::figures::{
    FIGURE_STEMS, OCCLUDER, SHEET, TIME_PLOT_SIZE, WINDOW, feature_color, image_figure_size,
    true_path_color, write_figures,
};
use vs_sim::{FrameRecord, RunLog, RunSummary, SimError};
use vs_sim::{comparison_table, write_index};

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("vs-sim-figures-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("VS_SIM_KEEP_FIGURES").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Desired square of side `2 h` centred at `(cx, cy)`, normalized units.
fn square(cx: f64, cy: f64, h: f64) -> Vec<ImagePoint> {
    vec![
        ImagePoint::new(cx - h, cy - h),
        ImagePoint::new(cx + h, cy - h),
        ImagePoint::new(cx + h, cy + h),
        ImagePoint::new(cx - h, cy + h),
    ]
}

/// Four features moving along straight lines: towards task 0's square during the
/// first half, then towards task 1's. Features 1 and 2 start outside a centred
/// window of +-0.15 and are predicted until they enter it; the prediction drifts
/// away from the truth by a few pixels. Model depths converge exponentially.
fn synthetic_log(window: bool) -> RunLog {
    let camera = CameraIntrinsics::default();
    let start = vec![
        ImagePoint::new(-0.12, -0.10),
        ImagePoint::new(0.30, -0.12),
        ImagePoint::new(0.28, 0.22),
        ImagePoint::new(-0.10, 0.12),
    ];
    let s_star = vec![square(0.0, 0.0, 0.08), square(0.02, 0.01, 0.05)];
    let n_frames = 120;
    let half = n_frames / 2;
    let period = 0.04;
    let win = ImageWindow::centered_normalized(&camera, 0.15, 0.15)
        .ok()
        .filter(|_| window);
    let mut frames = Vec::with_capacity(n_frames);
    for k in 0..n_frames {
        let (task, from, a) = if k < half {
            (0, start.clone(), k as f64 / half as f64)
        } else {
            (1, s_star[0].clone(), (k - half) as f64 / half as f64)
        };
        // ease in so that the path ends on the desired features
        let a = 1.0 - (1.0 - a).powi(3);
        let goal = &s_star[task];
        let s_true: Vec<ImagePoint> = (0..4)
            .map(|i| {
                ImagePoint::new(
                    from[i].x + a * (goal[i].x - from[i].x),
                    from[i].y + a * (goal[i].y - from[i].y),
                )
            })
            .collect();
        let measured: Vec<bool> = s_true
            .iter()
            .map(|s| win.is_none_or(|w| w.contains(&camera, s)))
            .collect();
        let s: Vec<ImagePoint> = s_true
            .iter()
            .zip(&measured)
            .map(|(p, m)| {
                if *m {
                    *p
                } else {
                    // a prediction drifting by up to ~10 px
                    ImagePoint::new(p.x + 0.0004 * k as f64, p.y - 0.0002 * k as f64)
                }
            })
            .collect();
        let z_true: Vec<f64> = (0..4).map(|i| 1.2 - 0.6 * a + 0.01 * i as f64).collect();
        let z_model: Vec<f64> = z_true
            .iter()
            .map(|z| z + 0.3 * (-(k as f64) / 8.0).exp())
            .collect();
        let err_norm = s
            .iter()
            .zip(goal)
            .map(|(p, d)| (p.x - d.x).powi(2) + (p.y - d.y).powi(2))
            .sum::<f64>()
            .sqrt();
        frames.push(FrameRecord {
            k,
            t: k as f64 * period,
            s,
            measured,
            s_true,
            z_true,
            z_model,
            c_v: Twist::zero(),
            c_m_o: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            err_norm,
            task,
            pose_corrected: false,
            q: Vec::new(),
            q_dot: Vec::new(),
            filter: None,
        });
    }
    RunLog {
        name: "synthetic".into(),
        camera,
        window: win,
        s_star,
        frames,
        period,
        joint_names: Vec::new(),
        overlays: Vec::new(),
        horizons: Vec::new(),
    }
}

/// Width and height from the IHDR chunk of a PNG file, after checking the
/// signature and the chunk type.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert!(bytes.len() > 33, "{}: too short for a PNG", path.display());
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: PNG signature",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR", "{}: first chunk", path.display());
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The `points` of every SVG polyline stroked with `color`.
fn polylines(svg: &str, color: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|el| {
            let el = &el[..el.find("/>").unwrap_or(el.len())];
            el.contains(&format!("stroke=\"{color}\""))
        })
        .map(|el| {
            let p = el.find("points=\"").unwrap() + 8;
            let end = p + el[p..].find('"').unwrap();
            el[p..end]
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

fn assert_written(written: &[PathBuf], dir: &Path, log: &RunLog) {
    let expected: Vec<PathBuf> = FIGURE_STEMS
        .iter()
        .flat_map(|s| [dir.join(format!("{s}.svg")), dir.join(format!("{s}.png"))])
        .collect();
    assert_eq!(written, expected.as_slice());
    for p in written {
        let len = std::fs::metadata(p).unwrap().len();
        assert!(len > 0, "{} is empty", p.display());
    }
    assert_eq!(
        png_size(&dir.join("image.png")),
        image_figure_size(&log.camera)
    );
    assert_eq!(png_size(&dir.join("errors.png")), TIME_PLOT_SIZE);
    assert_eq!(png_size(&dir.join("depth.png")), TIME_PLOT_SIZE);
    // the SVGs have the same sizes
    let (w, h) = image_figure_size(&log.camera);
    let svg = std::fs::read_to_string(dir.join("image.svg")).unwrap();
    assert!(svg.contains(&format!("width=\"{w}\" height=\"{h}\"")));
}

#[test]
fn figures_of_a_run_with_a_predicted_stretch_and_a_window() {
    let log = synthetic_log(true);
    // the synthetic log does what it says: some features predicted, some frames not
    let predicted = log
        .frames
        .iter()
        .filter(|f| f.measured.contains(&false))
        .count();
    assert!(
        predicted > 5 && predicted < log.frames.len() - 5,
        "{predicted}"
    );

    let tmp = TempDir::new("window");
    let written = write_figures(&log, &tmp.0).unwrap();
    assert_written(&written, &tmp.0, &log);

    let image = std::fs::read_to_string(tmp.0.join("image.svg")).unwrap();
    // the title names the quantity, not the run (its name is index.html's caption)
    assert!(image.contains("image-plane paths"));
    assert!(!image.contains("synthetic"), "no run name in the figure");
    // one colour per feature; the predicted features 1 and 2 are dashed (many
    // short polylines) with their true path in the lighter tint of their hue;
    // the always-measured features 0 and 3 are one solid polyline each (and
    // their legend swatch)
    for i in 0..4 {
        let lines = polylines(&image, &hex(feature_color(i)));
        let truth = polylines(&image, &hex(true_path_color(feature_color(i))));
        if i == 1 || i == 2 {
            assert!(
                lines.len() > 10,
                "feature {i}: dashed, {} pieces",
                lines.len()
            );
            assert!(!truth.is_empty(), "feature {i}: its true path");
        } else {
            assert_eq!(
                lines.len(),
                2,
                "feature {i}: one path and its legend swatch"
            );
            assert!(truth.is_empty(), "feature {i} is never predicted");
        }
        // every feature labelled, in its colour
        let label = format!("fill=\"{}\">\n{i}\n</text>", hex(feature_color(i)));
        assert!(image.contains(&label), "feature {i} has no label");
        // and in the legend
        assert!(
            image.contains(&format!(">\npoint {i}\n</text>")),
            "legend of {i}"
        );
    }
    // the window box: one closed axis-aligned rectangle in the plot (the other
    // one is the legend's swatch), with the window's aspect ratio (the plotting
    // area keeps the image's: 640 px for 640 image px at 100 dpi), centred on
    // the principal point
    let boxes = polylines(&image, &hex(WINDOW));
    assert_eq!(boxes.len(), 2, "{boxes:?}");
    let span = |b: &Vec<(f64, f64)>| {
        let (xs, ys): (Vec<f64>, Vec<f64>) = b.iter().copied().unzip();
        (
            xs.iter().cloned().fold(f64::MIN, f64::max)
                - xs.iter().cloned().fold(f64::MAX, f64::min),
            ys.iter().cloned().fold(f64::MIN, f64::max)
                - ys.iter().cloned().fold(f64::MAX, f64::min),
        )
    };
    let b = boxes
        .iter()
        .max_by(|a, b| span(a).0.total_cmp(&span(b).0))
        .unwrap();
    assert_eq!(b.len(), 5);
    assert_eq!(b[0], b[4]);
    let (w, h) = span(b);
    let win = log.window.unwrap();
    // the plot is wider than the image: pixels of the plot per pixel of the image
    let (fw, fh) = image_figure_size(&log.camera);
    let zoom = w / win.width();
    // +-2 px: plotters rounds each corner to whole pixels
    assert!(
        (h - zoom * win.height()).abs() <= 2.0,
        "box {w} x {h} vs {} x {}",
        win.width(),
        win.height()
    );
    assert!(zoom > 1.0 && zoom * 640.0 < f64::from(fw), "{zoom}");

    // every path point lies in the plotting area (paths are clipped to the image)
    for i in 0..4 {
        for p in polylines(&image, &hex(feature_color(i))).iter().flatten() {
            assert!(p.0 >= 0.0 && p.0 <= f64::from(fw) && p.1 >= 0.0 && p.1 <= f64::from(fh));
        }
    }

    // v down: feature 3 starts low in the image (v = 240 + 96), feature 0 high
    // (v = 160); the initial positions are open circles in the feature's colour
    let circle = |i: usize| -> (f64, f64) {
        let el = image
            .split("<circle")
            .skip(1)
            .find(|el| el.contains(&format!("stroke=\"{}\"", hex(feature_color(i)))))
            .unwrap();
        let num = |key: &str| -> f64 {
            let p = el.find(key).unwrap() + key.len();
            let end = p + el[p..].find('"').unwrap();
            el[p..end].parse().unwrap()
        };
        (num("cx=\""), num("cy=\""))
    };
    assert!(
        circle(3).1 > circle(0).1 + 100.0,
        "v must grow downwards: {:?} {:?}",
        circle(0),
        circle(3)
    );

    for stem in ["errors", "depth"] {
        let svg = std::fs::read_to_string(tmp.0.join(format!("{stem}.svg"))).unwrap();
        assert!(!svg.contains("synthetic"), "{stem}: no run name");
        // the features' colours, predicted phases dashed
        for i in 0..4 {
            let n = polylines(&svg, &hex(feature_color(i))).len();
            if i == 1 || i == 2 {
                assert!(n > 10, "{stem}: feature {i} dashed ({n})");
            } else {
                assert!(n >= 2, "{stem}: feature {i} ({n})");
            }
        }
        assert!(
            svg.contains("task switch"),
            "{stem}: the two tasks are marked"
        );
        assert!(!svg.contains("4 features"));
    }
    // the feature errors are in pixels, as the image plane
    let errors = std::fs::read_to_string(tmp.0.join("errors.svg")).unwrap();
    assert!(errors.contains("e_i (px)"));
}

#[test]
fn no_window_no_box_and_no_prediction_no_blue() {
    let log = synthetic_log(false);
    assert!(log.frames.iter().all(|f| f.measured.iter().all(|m| *m)));
    let tmp = TempDir::new("nowindow");
    let written = write_figures(&log, &tmp.0).unwrap();
    assert_written(&written, &tmp.0, &log);
    let image = std::fs::read_to_string(tmp.0.join("image.svg")).unwrap();
    assert!(!image.contains(&hex(WINDOW)));
    assert!(!image.contains("predicted\n</text>"));
    assert!(!image.contains(&hex(true_path_color(feature_color(1)))));
    assert!(!polylines(&image, &hex(feature_color(0))).is_empty());
    let errors = std::fs::read_to_string(tmp.0.join("errors.svg")).unwrap();
    assert!(!errors.contains("predicted\n</text>"));
}

#[test]
fn errors_curve_follows_the_desired_features_of_the_running_task() {
    // one feature, two frames per task, exactly on target at the end of each task:
    // e = 0.1 then 0 (task 0), then 0.05 then 0 (task 1)
    let cam = CameraIntrinsics::default();
    let s_star = vec![
        vec![ImagePoint::new(0.0, 0.0)],
        vec![ImagePoint::new(0.05, 0.0)],
    ];
    let pos = [(0.1, 0.0, 0), (0.0, 0.0, 0), (0.0, 0.0, 1), (0.05, 0.0, 1)];
    let frames = pos
        .iter()
        .enumerate()
        .map(|(k, &(x, y, task))| FrameRecord {
            k,
            t: k as f64,
            s: vec![ImagePoint::new(x, y)],
            measured: vec![true],
            s_true: vec![ImagePoint::new(x, y)],
            z_true: vec![1.0],
            z_model: vec![1.0],
            c_v: Twist::zero(),
            c_m_o: [0.0; 6],
            err_norm: 0.0,
            task,
            pose_corrected: false,
            q: Vec::new(),
            q_dot: Vec::new(),
            filter: None,
        })
        .collect();
    let log = RunLog {
        name: "steps".into(),
        camera: cam,
        window: None,
        s_star,
        frames,
        period: 1.0,
        joint_names: Vec::new(),
        overlays: Vec::new(),
        horizons: Vec::new(),
    };
    let tmp = TempDir::new("steps");
    write_figures(&log, &tmp.0).unwrap();
    let svg = std::fs::read_to_string(tmp.0.join("errors.svg")).unwrap();
    let curves = polylines(&svg, &hex(feature_color(0)));
    // the plot curve (the legend swatch is the 2-point line in the legend panel)
    let curve = curves
        .iter()
        .find(|c| c.len() == 4)
        .expect("a 4-point curve");
    // e = [0.1, 0, 0.05, 0] against the running task: the y axis spans 0..0.105, so
    // frames 1 and 3 are at the bottom and frame 2 half-way up from frame 0
    let (y0, y1, y2, y3) = (curve[0].1, curve[1].1, curve[2].1, curve[3].1);
    assert!((y1 - y3).abs() <= 1.0, "{curve:?}");
    let half = (y1 - y0) / 2.0;
    assert!(((y1 - y2) - half).abs() <= 1.5, "{curve:?}");
    // time runs to the right at a constant rate
    assert!((curve[1].0 - curve[0].0 - (curve[3].0 - curve[2].0)).abs() <= 1.0);
}

#[test]
fn empty_single_frame_and_nan_logs_draw_without_panicking() {
    // empty
    let mut log = synthetic_log(true);
    log.frames.clear();
    let tmp = TempDir::new("empty");
    let written = write_figures(&log, &tmp.0).unwrap();
    assert_written(&written, &tmp.0, &log);

    // nothing at all: no tasks, no features
    log.s_star.clear();
    let tmp = TempDir::new("nothing");
    write_figures(&log, &tmp.0).unwrap();

    // a single frame
    let mut log = synthetic_log(true);
    log.frames.truncate(1);
    let tmp = TempDir::new("single");
    let written = write_figures(&log, &tmp.0).unwrap();
    assert_written(&written, &tmp.0, &log);

    // NaN and infinite values: skipped, the curves break there
    let mut log = synthetic_log(true);
    log.frames[10].s[0].x = f64::NAN;
    log.frames[11].z_model[1] = f64::INFINITY;
    log.frames[12].t = f64::NAN;
    log.frames[13].s_true[2].y = f64::NAN;
    log.s_star[0][3].x = f64::NAN;
    for f in &mut log.frames[40..] {
        f.z_true[3] = f64::NAN;
    }
    let tmp = TempDir::new("nan");
    let written = write_figures(&log, &tmp.0).unwrap();
    assert_written(&written, &tmp.0, &log);
    for stem in FIGURE_STEMS {
        let svg = std::fs::read_to_string(tmp.0.join(format!("{stem}.svg"))).unwrap();
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{stem}");
    }

    // a prediction diverging far outside the image: clipped, no huge coordinates
    let mut log = synthetic_log(true);
    for f in &mut log.frames[20..40] {
        f.s[1] = ImagePoint::new(1e9, -1e9);
        f.measured[1] = false;
    }
    let tmp = TempDir::new("far");
    write_figures(&log, &tmp.0).unwrap();
    let svg = std::fs::read_to_string(tmp.0.join("image.svg")).unwrap();
    let (fw, fh) = image_figure_size(&log.camera);
    for p in polylines(&svg, &hex(feature_color(1))).iter().flatten() {
        assert!(
            p.0.abs() <= f64::from(fw) && p.1.abs() <= f64::from(fh),
            "{p:?}"
        );
    }

    // depth errors at zero: drawn at the floor of the log scale
    let mut log = synthetic_log(false);
    for f in &mut log.frames {
        f.z_model.clone_from(&f.z_true);
    }
    let tmp = TempDir::new("zero-depth");
    write_figures(&log, &tmp.0).unwrap();
    let svg = std::fs::read_to_string(tmp.0.join("depth.svg")).unwrap();
    assert!(!polylines(&svg, &hex(feature_color(0))).is_empty());
}

#[test]
fn inconsistent_logs_are_errors_naming_the_frame() {
    let tmp = TempDir::new("bad");
    let mut log = synthetic_log(true);
    log.frames[7].z_model.pop();
    match write_figures(&log, &tmp.0) {
        Err(SimError::Output { path, reason }) => {
            assert_eq!(path, tmp.0);
            assert!(
                reason.contains("frame 7") && reason.contains("z_model"),
                "{reason}"
            );
        }
        other => panic!("expected an Output error, got {other:?}"),
    }
    let mut log = synthetic_log(true);
    log.frames[3].task = 5;
    let err = write_figures(&log, &tmp.0).unwrap_err().to_string();
    assert!(err.contains("frame 3") && err.contains("task 5"), "{err}");

    let mut log = synthetic_log(true);
    log.s_star[1].pop();
    let err = write_figures(&log, &tmp.0).unwrap_err().to_string();
    assert!(err.contains("s_star[1]"), "{err}");

    let mut log = synthetic_log(true);
    log.camera.px = f64::NAN;
    let err = write_figures(&log, &tmp.0).unwrap_err().to_string();
    assert!(err.contains("camera"), "{err}");

    // nothing written for a bad log
    assert!(!tmp.0.join("image.svg").exists());

    // a directory that cannot be created (a file is in the way)
    let file = TempDir::new("file-in-the-way");
    std::fs::write(&file.0, b"x").unwrap();
    let err = write_figures(&synthetic_log(true), &file.0.join("sub")).unwrap_err();
    assert!(matches!(err, SimError::Output { .. }), "{err:?}");
    let _ = std::fs::remove_file(&file.0);
}

fn summary(name: &str, predicted: bool) -> RunSummary {
    RunSummary {
        name: name.into(),
        scheme: if predicted {
            "pose_pred_pose_corr"
        } else {
            "pose_pred_image_corr"
        }
        .into(),
        prediction: "pose_exact".into(),
        correction: if predicted { "image_pose" } else { "image" }.into(),
        rig: "free_flying".into(),
        converged: predicted,
        outcome: if predicted {
            RunOutcome::Converged
        } else {
            RunOutcome::Diverged
        },
        expected: vec!["converged".into()],
        frames: 120,
        final_error: 1.25e-5,
        final_true_error: Some(1.5e-5),
        final_pose_error_m: 2.5e-4,
        final_pose_error_rad: 3.5e-4,
        max_prediction_error_px: predicted.then_some(4.5),
        prediction_rmse_px: predicted.then_some(1.5),
        frames_to_converge: predicted.then_some(110),
        final_depth_error_m: 1e-8,
        predicted_frames: 30,
        pose_corrected_frames: 90,
        tasks_completed: 2,
        features_seen: 0,
        filter: None,
        vision: None,
    }
}

#[test]
fn index_links_every_figure_log_and_summary() {
    let out = TempDir::new("index");
    let runs = [summary("fig2 & (9)", false), summary("fig3", true)];
    for r in &runs {
        let mut log = synthetic_log(true);
        log.name = r.name.clone();
        let dir = out.0.join(&r.name);
        write_figures(&log, &dir).unwrap();
        std::fs::write(dir.join("log.csv"), "k,t\n").unwrap();
        std::fs::write(dir.join("summary.json"), "{}").unwrap();
    }
    let index = write_index(&out.0, &runs).unwrap();
    assert_eq!(index, out.0.join("index.html"));
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(html.contains("fig2 &amp; (9)"), "names are escaped");
    // every link resolves to a file in out_dir (after percent-decoding)
    let decode = |s: &str| -> String {
        let mut out = Vec::new();
        let b = s.as_bytes();
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'%' {
                out.push(u8::from_str_radix(&s[i + 1..i + 3], 16).unwrap());
                i += 3;
            } else {
                out.push(b[i]);
                i += 1;
            }
        }
        String::from_utf8(out).unwrap()
    };
    let links: Vec<String> = html
        .split(['"'])
        .collect::<Vec<_>>()
        .windows(2)
        .filter(|w| w[0].ends_with("src=") || w[0].ends_with("href="))
        .map(|w| w[1].to_string())
        .filter(|l| !l.starts_with('#'))
        .collect();
    for r in &runs {
        for file in [
            "image.svg",
            "errors.svg",
            "depth.svg",
            "log.csv",
            "summary.json",
        ] {
            let want = format!("{}/{file}", r.name);
            assert!(
                links.iter().any(|l| decode(l) == want),
                "no link to {want} in {links:?}"
            );
        }
        for img in ["image.svg", "errors.svg", "depth.svg"] {
            let src = links
                .iter()
                .find(|l| decode(l) == format!("{}/{img}", r.name))
                .unwrap();
            assert!(
                html.contains(&format!("<img src=\"{src}\"")),
                "{img} shown as <img>"
            );
        }
    }
    for l in &links {
        assert!(out.0.join(decode(l)).exists(), "dangling link {l}");
    }
    // every RunSummary field is shown
    assert!(html.contains("pose corrected frames") && html.contains("tasks completed"));
    assert!(html.contains("4.500e0") && html.contains("1.500e0") && html.contains(">110<"));
    assert!(!html.contains("NaN"), "missing values are dashes");

    // header, two runs, the message of the one that diverged, the verdict
    let table = comparison_table(&runs);
    assert_eq!(table.lines().count(), 5, "{table}");
    assert!(table.contains("fig3") && table.contains("4.5e0"));
}

/// Occluders and sheets are drawn in the image plane as translucent areas
/// with a legend row each; the predictive controller's plans as dotted lines
/// ending on a dot; a jump of a predicted path draws no line across the
/// image; the depth axis follows errors down to 1e-15.
#[test]
fn overlays_plans_jumps_and_small_depth_errors() {
    use vs_sim::{Horizon, Overlay, OverlayKind};
    let mut log = synthetic_log(true);
    let cam = log.camera;
    let n = |u: f64, v: f64| cam.to_normalized(&vs_geom::Pixel::new(u, v));
    log.overlays = vec![
        Overlay {
            kind: OverlayKind::Occluder,
            t_start: 1.0,
            t_end: 2.5,
            seen_at: 1.0,
            outline: vec![
                n(300.0, 200.0),
                n(340.0, 200.0),
                n(340.0, 280.0),
                n(300.0, 280.0),
            ],
        },
        Overlay {
            kind: OverlayKind::Sheet,
            t_start: 3.0,
            t_end: f64::INFINITY,
            seen_at: 3.0,
            // overhangs the image: clipped
            outline: vec![
                n(500.0, 100.0),
                n(900.0, 100.0),
                n(900.0, 300.0),
                n(500.0, 300.0),
            ],
        },
    ];
    let k = 30;
    log.horizons = vec![Horizon {
        k,
        t: log.frames[k].t,
        steps: (1..=5)
            .map(|j| {
                log.frames[k]
                    .s
                    .iter()
                    .map(|s| ImagePoint::new(s.x + 0.01 * j as f64, s.y))
                    .collect()
            })
            .collect(),
    }];
    // feature 1 jumps to the other side of the image for one frame while predicted
    log.frames[5].s[1] = ImagePoint::new(-0.45, 0.3);
    for f in &mut log.frames {
        for (zm, zt) in f.z_model.iter_mut().zip(&f.z_true) {
            *zm = zt + 3e-15;
        }
    }
    let tmp = TempDir::new("overlays");
    write_figures(&log, &tmp.0).unwrap();
    let image = std::fs::read_to_string(tmp.0.join("image.svg")).unwrap();
    let polygons = |c| {
        image
            .split("<polygon")
            .skip(1)
            .filter(|el| {
                el[..el.find("/>").unwrap_or(el.len())].contains(&format!("fill=\"{}\"", hex(c)))
            })
            .count()
    };
    assert_eq!(polygons(OCCLUDER), 1, "the occluder's area");
    assert_eq!(polygons(SHEET), 1, "the sheet's area");
    assert!(image.contains("occluder, 1-2.5 s"), "legend row");
    assert!(image.contains("sheet, from 3 s"), "legend row");
    assert!(image.contains("MPC plan"));
    // the sheet is clipped to the plotting area
    let (fw, _) = image_figure_size(&cam);
    for el in image.split("<polygon").skip(1) {
        let p = el.find("points=\"").unwrap() + 8;
        let end = p + el[p..].find('"').unwrap();
        for xy in el[p..end].split_whitespace() {
            let x: f64 = xy.split_once(',').unwrap().0.parse().unwrap();
            assert!(x <= f64::from(fw), "{xy}");
        }
    }
    // no segment of feature 1's path spans a quarter of the plot
    let (plot_w, _) = {
        let opts = vs_sim::figures::FigureOptions::default();
        opts.image_size(&cam)
    };
    for line in polylines(&image, &hex(feature_color(1))) {
        for w in line.windows(2) {
            let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            assert!(d < 0.25 * f64::from(plot_w), "a line across the jump: {d}");
        }
    }
    // the depth axis reaches the data's decade
    let depth = std::fs::read_to_string(tmp.0.join("depth.svg")).unwrap();
    assert!(depth.contains("1e-15"), "the log axis follows the data");
}
