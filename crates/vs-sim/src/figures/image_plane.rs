//! The image-plane figure (Figs 1a, 1b, 2a, 3a, 4a, 4b): the path of every
//! feature in the colour of the feature, solid while measured and dashed while
//! predicted, the true path of a predicted feature as a thin line of a lighter
//! tint, the field-of-view window, occluders and sheets, the desired features
//! of each task, the initial and final positions, every feature labelled, and
//! the predictive controller's planned trajectories when the log holds them.

use super::clip::{Piece, Rect, clip_polygon, clip_polyline, finite, pieces, split_jumps};
use super::legend::{Mark, draw_legend, feature_rows, rows_that_fit, titled};
use super::options::{FigureOptions, LEGEND_WIDTH, MARGIN, Scale, X_LABEL_AREA, Y_LABEL_AREA};
use super::{
    AREA_ALPHA, FINAL, FONT, Figure, OCCLUDER, SHEET, STYLE_SWATCH, TASK_COLORS, WINDOW,
    feature_color, true_path_color,
};
use crate::record::log::OverlayKind;
use crate::record::log::RunLog;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// A step longer than this fraction of the image's diagonal between two
/// frames is a jump of a diverging prediction, not a path: no line is drawn
/// across it. A servo moves a feature by a few pixels per frame; a quarter of
/// the diagonal (200 px for 640 x 480) is two orders of magnitude above.
const JUMP: f64 = 0.25;

/// Dash and gap of the predicted parts, px at 100 dpi.
const DASH: (u32, u32) = (7, 5);

/// The figure's chart: `x` (or `u`) right, `y` (or `v`) down.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What drawing on `DB` returns.
type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

pub(crate) struct ImageFigure<'a> {
    log: &'a RunLog,
    options: FigureOptions,
    /// The image, `[0, width] x [0, height]` in pixels (or its normalized
    /// coordinates).
    bounds: Rect,
    /// Per feature, the pieces of the path the control law used.
    paths: Vec<Vec<Piece>>,
    /// Per feature, the true path during predicted phases.
    true_paths: Vec<Vec<Vec<(f64, f64)>>>,
    /// Per task, the desired features (finite ones).
    desired: Vec<Vec<(f64, f64)>>,
    /// Per feature, its initial position (when finite).
    initial: Vec<Option<(f64, f64)>>,
    /// Per feature, where its label goes: the initial position when it is in
    /// the image, else the first point of its path in the image.
    labels: Vec<Option<(f64, f64)>>,
    last: Vec<(f64, f64)>,
    /// Occluders and sheets.
    overlays: Vec<Area>,
    /// Per planned horizon, per feature, the planned trajectory (from the
    /// feature's position at that frame).
    horizons: Vec<Vec<Vec<(f64, f64)>>>,
}

/// An occluder or a sheet as drawn.
struct Area {
    kind: OverlayKind,
    /// Its legend row.
    label: String,
    /// Its outline clipped to the image.
    outline: Vec<(f64, f64)>,
}

/// `1.5` as `1.5`, `9.0` as `9`: times in legend labels.
fn secs(t: f64) -> String {
    format!("{}", (t * 1000.0).round() / 1000.0)
}

impl<'a> ImageFigure<'a> {
    pub(crate) fn new(log: &'a RunLog, options: &FigureOptions) -> Self {
        let cam = &log.camera;
        let n = log.n_features();
        let normalized = options.normalized;
        let px = |s: &vs_geom::ImagePoint| {
            if normalized {
                finite((s.x, s.y))
            } else {
                let p = cam.to_pixel(s);
                finite((p.u, p.v))
            }
        };
        let (w, h) = (f64::from(cam.width), f64::from(cam.height));
        let bounds = if normalized {
            Rect {
                x0: -cam.u0 / cam.px,
                x1: (w - cam.u0) / cam.px,
                y0: -cam.v0 / cam.py,
                y1: (h - cam.v0) / cam.py,
            }
        } else {
            Rect {
                x0: 0.0,
                x1: w,
                y0: 0.0,
                y1: h,
            }
        };
        let max_step = JUMP * (bounds.x1 - bounds.x0).hypot(bounds.y1 - bounds.y0);
        let paths: Vec<Vec<Piece>> = (0..n)
            .map(|i| {
                split_jumps(
                    pieces(log.frames.iter().map(|f| (px(&f.s[i]), !f.measured[i]))),
                    max_step,
                )
            })
            .collect();
        // the truth while the feature is predicted; `None` while measured breaks it
        let true_paths = (0..n)
            .map(|i| {
                let truth = pieces(log.frames.iter().map(|f| {
                    let p = if f.measured[i] {
                        None
                    } else {
                        px(&f.s_true[i])
                    };
                    (p, true)
                }));
                split_jumps(truth, max_step)
                    .into_iter()
                    .map(|p| p.points)
                    .collect()
            })
            .collect();
        let desired = log
            .s_star
            .iter()
            .map(|task| task.iter().filter_map(&px).collect())
            .collect();
        let initial: Vec<Option<(f64, f64)>> = match log.frames.first() {
            Some(f) => f.s.iter().map(&px).collect(),
            None => vec![None; n],
        };
        let labels = (0..n)
            .map(|i| {
                initial[i].filter(|p| bounds.contains(*p)).or_else(|| {
                    paths[i]
                        .iter()
                        .flat_map(|p| p.points.iter())
                        .find(|p| bounds.contains(**p))
                        .copied()
                })
            })
            .collect();
        let last = log
            .frames
            .last()
            .map(|f| f.s.iter().filter_map(&px).collect())
            .unwrap_or_default();
        let overlays = overlay_areas(log, &px, &bounds);
        let horizons = horizon_paths(log, &px);
        Self {
            log,
            options: *options,
            bounds,
            paths,
            true_paths,
            desired,
            initial,
            labels,
            last,
            overlays,
            horizons,
        }
    }
    fn any_predicted(&self) -> bool {
        self.paths.iter().flatten().any(|p| p.predicted)
    }

    /// The occluders and sheets, under everything else, and the field of
    /// view.
    fn draw_areas<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>, k: Scale) -> Drawn<DB> {
        let b = self.bounds;
        for Area { kind, outline, .. } in &self.overlays {
            if outline.len() < 3 {
                continue;
            }
            let c = area_color(*kind);
            chart.draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                c.mix(AREA_ALPHA).filled(),
            )))?;
            let mut closed = outline.clone();
            closed.push(outline[0]);
            chart.draw_series(std::iter::once(PathElement::new(
                closed,
                c.stroke_width(k.px(1)),
            )))?;
        }
        if let Some(w) = &self.log.window {
            let cam = &self.log.camera;
            let (wu0, wu1, wv0, wv1) = if self.options.normalized {
                (
                    (w.u_min - cam.u0) / cam.px,
                    (w.u_max - cam.u0) / cam.px,
                    (w.v_min - cam.v0) / cam.py,
                    (w.v_max - cam.v0) / cam.py,
                )
            } else {
                (w.u_min, w.u_max, w.v_min, w.v_max)
            };
            // the part of the window inside the image, in case it overhangs
            let (u0, u1) = (wu0.max(b.x0), wu1.min(b.x1));
            let (v0, v1) = (wv0.max(b.y0), wv1.min(b.y1));
            if u0 < u1 && v0 < v1 {
                // a closed path rather than a rectangle: SVG rectangles drop the stroke width
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(u0, v0), (u1, v0), (u1, v1), (u0, v1), (u0, v0)],
                    WINDOW.stroke_width(k.px(3)),
                )))?;
            }
        }
        Ok(())
    }

    /// The true paths of predicted features first, so that predictions draw
    /// over them, the planned horizons, then the measured pieces and the
    /// predicted ones: an occlusion phase stays visible where curves overlap.
    fn draw_paths<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>, k: Scale) -> Drawn<DB> {
        let b = self.bounds;
        for (i, polylines) in self.true_paths.iter().enumerate() {
            let c = true_path_color(feature_color(i));
            for polyline in polylines {
                for part in clip_polyline(polyline, &b) {
                    chart.draw_series(std::iter::once(PathElement::new(
                        part,
                        c.stroke_width(k.px(1)),
                    )))?;
                }
            }
        }
        // the planned horizons: thin dotted lines from the frame's features
        for horizon in &self.horizons {
            for (i, polyline) in horizon.iter().enumerate() {
                let c = feature_color(i);
                for part in clip_polyline(polyline, &b) {
                    chart.draw_series(std::iter::once(DashedPathElement::new(
                        part.clone(),
                        k.px(2),
                        k.px(3),
                        c.stroke_width(k.px(1)),
                    )))?;
                    if let Some(end) = part.last() {
                        chart.draw_series(std::iter::once(Circle::new(
                            *end,
                            k.px(2),
                            c.filled(),
                        )))?;
                    }
                }
            }
        }
        for predicted in [false, true] {
            for (i, feature) in self.paths.iter().enumerate() {
                let c = feature_color(i);
                for piece in feature.iter().filter(|p| p.predicted == predicted) {
                    for part in clip_polyline(&piece.points, &b) {
                        if let [p] = part.as_slice() {
                            chart.draw_series(std::iter::once(Circle::new(
                                *p,
                                k.px(2),
                                c.filled(),
                            )))?;
                        } else if predicted {
                            chart.draw_series(std::iter::once(DashedPathElement::new(
                                part,
                                k.px(DASH.0),
                                k.px(DASH.1),
                                c.stroke_width(k.px(2)),
                            )))?;
                        } else {
                            chart.draw_series(std::iter::once(PathElement::new(
                                part,
                                c.stroke_width(k.px(2)),
                            )))?;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The desired features of each task, the initial positions, the
    /// features' labels and the final positions.
    fn draw_marks<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>, k: Scale) -> Drawn<DB> {
        let b = self.bounds;
        for (task, desired) in self.desired.iter().enumerate() {
            let color = TASK_COLORS[task % TASK_COLORS.len()];
            chart.draw_series(
                desired
                    .iter()
                    .filter(|p| b.contains(**p))
                    .map(|p| Cross::new(*p, k.px(7), color.stroke_width(k.px(2)))),
            )?;
        }
        for (i, p) in self.initial.iter().enumerate() {
            if let Some(p) = p.filter(|p| b.contains(*p)) {
                chart.draw_series(std::iter::once(Circle::new(
                    p,
                    k.px(6),
                    feature_color(i).stroke_width(k.px(2)),
                )))?;
            }
        }
        for (i, p) in self.labels.iter().enumerate() {
            if let Some(p) = p {
                let style = (FONT, k.px(15)).into_font().color(&feature_color(i));
                chart.draw_series(std::iter::once(
                    EmptyElement::at(*p) + Text::new(format!("{i}"), (k.i(8), k.i(-20)), style),
                ))?;
            }
        }
        chart.draw_series(
            self.last
                .iter()
                .filter(|p| b.contains(**p))
                .map(|p| Circle::new(*p, k.px(4), FINAL.filled())),
        )?;
        Ok(())
    }

    /// The legend's rows: the line styles, the tasks' desired features, the
    /// initial and final marks, the window, the areas, then as many
    /// features as fit in `height`.
    fn legend(&self, height: u32, k: Scale) -> Vec<(Mark, String)> {
        let mut legend = vec![(Mark::Line(STYLE_SWATCH, 2), "measured".to_string())];
        if self.any_predicted() {
            legend.push((Mark::Dashed(STYLE_SWATCH, 2), "predicted".to_string()));
            legend.push((
                Mark::Line(true_path_color(STYLE_SWATCH), 1),
                "true, while predicted".to_string(),
            ));
        }
        if !self.horizons.is_empty() {
            legend.push((Mark::Dashed(STYLE_SWATCH, 1), "MPC plan".to_string()));
        }
        for task in 0..self.desired.len() {
            legend.push((
                Mark::Cross(TASK_COLORS[task % TASK_COLORS.len()]),
                if self.desired.len() > 1 {
                    format!("desired s*, task {}", task + 1)
                } else {
                    "desired s*".to_string()
                },
            ));
        }
        legend.push((Mark::Circle(STYLE_SWATCH, false), "initial".to_string()));
        legend.push((Mark::Circle(FINAL, true), "final".to_string()));
        if self.log.window.is_some() {
            legend.push((Mark::Box(WINDOW), "field of view".to_string()));
        }
        for Area { kind, label, .. } in &self.overlays {
            legend.push((Mark::Area(area_color(*kind)), label.clone()));
        }
        let room = rows_that_fit(height, k).saturating_sub(legend.len());
        legend.extend(feature_rows(self.log.n_features(), room.max(1)));
        legend
    }
}

/// The colour of an occluder or a sheet.
fn area_color(kind: OverlayKind) -> RGBColor {
    match kind {
        OverlayKind::Occluder => OCCLUDER,
        OverlayKind::Sheet => SHEET,
    }
}

impl Figure for ImageFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.options.image_size(&self.log.camera)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let k = self.options.scale();
        let normalized = self.options.normalized;
        root.fill(&WHITE)?;
        let (width, height) = self.size();
        let (left, right) = root.split_horizontally(width - k.px(LEGEND_WIDTH));
        let b = self.bounds;
        let left = titled(&left, "image-plane paths", k)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(k.px(MARGIN))
            .x_label_area_size(k.px(X_LABEL_AREA))
            .y_label_area_size(k.px(Y_LABEL_AREA))
            // v grows downwards, as in an image
            .build_cartesian_2d(b.x0..b.x1, b.y1..b.y0)?;
        let (x_desc, y_desc) = if normalized {
            ("x (normalized)", "y (normalized)")
        } else {
            ("u (px)", "v (px)")
        };
        let fmt = |v: &f64| {
            if normalized {
                format!("{v:.2}")
            } else {
                format!("{v:.0}")
            }
        };
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .max_light_lines(4)
            .label_style((FONT, k.px(14)))
            .axis_desc_style((FONT, k.px(16)))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()?;
        self.draw_areas(&mut chart, k)?;
        self.draw_paths(&mut chart, k)?;
        self.draw_marks(&mut chart, k)?;
        draw_legend(&right, &self.legend(height, k), k)
    }
}

/// The occluders and sheets of the log as drawn: outlines clipped to the
/// image, with their legend rows.
fn overlay_areas(
    log: &RunLog,
    px: &impl Fn(&vs_geom::ImagePoint) -> Option<(f64, f64)>,
    bounds: &Rect,
) -> Vec<Area> {
    log.overlays
        .iter()
        .map(|o| {
            let outline: Vec<(f64, f64)> = o.outline.iter().filter_map(px).collect();
            let when = if o.t_end.is_finite() {
                format!("{}-{} s", secs(o.t_start), secs(o.t_end))
            } else {
                format!("from {} s", secs(o.t_start))
            };
            let label = match o.kind {
                OverlayKind::Occluder => format!("occluder, {when}"),
                OverlayKind::Sheet => format!("sheet, {when}"),
            };
            Area {
                kind: o.kind,
                label,
                outline: clip_polygon(&outline, bounds),
            }
        })
        .collect()
}

/// Per planned horizon of the log, per feature, the planned trajectory from
/// the feature's position at that frame.
fn horizon_paths(
    log: &RunLog,
    px: &impl Fn(&vs_geom::ImagePoint) -> Option<(f64, f64)>,
) -> Vec<Vec<Vec<(f64, f64)>>> {
    let n = log.n_features();
    log.horizons
        .iter()
        .map(|hz| {
            let start = log.frames.iter().find(|f| f.k == hz.k);
            (0..n)
                .map(|i| {
                    start
                        .and_then(|f| px(&f.s[i]))
                        .into_iter()
                        .chain(hz.steps.iter().filter_map(|step| step.get(i).and_then(px)))
                        .collect()
                })
                .collect()
        })
        .collect()
}
