//! The time plots (Figs 1c, 2b, 2c, 3b, 3c, 4c): per feature, in the colour
//! of the feature, solid while measured and dashed while predicted; the task
//! switches as dashed vertical lines; the frames with fewer than 3 measured
//! features (where (10)(11) cannot correct the pose) shaded; with the pose
//! filter, a solid vertical line at the first frame with all 6 directions of
//! the pose known.

use super::clip::{Piece, decade_range, finite, finite_range, pieces, time_range};
use super::legend::{Mark, draw_legend, feature_rows, rows_that_fit, titled};
use super::options::{FigureOptions, LEGEND_WIDTH, MARGIN, X_LABEL_AREA, Y_LABEL_AREA};
use super::{DEPTH_ERROR_FLOOR, FONT, Figure, STYLE_SWATCH, TASK_SWITCH, feature_color};
use crate::record::log::RunLog;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

pub(crate) struct TimeFigure<'a> {
    log: &'a RunLog,
    options: FigureOptions,
    title: &'static str,
    y_desc: &'static str,
    log_scale: bool,
    /// Per feature, the pieces of the curve `(t, value)`.
    curves: Vec<Vec<Piece>>,
    /// Times at which the task changes.
    switches: Vec<f64>,
    /// The spans `[t_start, t_end)` of the frames with fewer than 3 measured
    /// features.
    below_3: Vec<(f64, f64)>,
    /// With the pose filter: the time of the first frame after which the
    /// pose was known in all 6 directions.
    observable_at: Option<f64>,
}

/// The shade of the frames with fewer than 3 measured features.
const BELOW_3_SHADE: RGBColor = RGBColor(232, 232, 240);
/// The line at the frame the pose became observable.
const OBSERVABLE: RGBColor = RGBColor(40, 140, 60);

/// The spans of consecutive frames with fewer than 3 measured features, each
/// from its first frame's time to the next frame's (one period on).
pub(crate) fn below_3_spans(log: &RunLog) -> Vec<(f64, f64)> {
    let mut spans: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<f64> = None;
    for f in log.frames.iter().filter(|f| f.t.is_finite()) {
        let few = f.measured.iter().filter(|&&m| m).count() < 3;
        match (few, open) {
            (true, None) => open = Some(f.t),
            (false, Some(t0)) => {
                spans.push((t0, f.t));
                open = None;
            }
            _ => {}
        }
    }
    if let (Some(t0), Some(last)) = (open, log.frames.last()) {
        spans.push((t0, last.t + log.period));
    }
    spans
}

/// The time of the first frame whose filter knew all 6 directions.
pub(crate) fn observable_at(log: &RunLog) -> Option<f64> {
    log.frames
        .iter()
        .find(|f| f.filter.is_some_and(|ff| ff.known == 6))
        .map(|f| f.t)
}

impl<'a> TimeFigure<'a> {
    /// Per feature, the pieces of `(t, value(frame, i))`, predicted where not measured.
    fn curves(
        log: &RunLog,
        value: impl Fn(&crate::record::log::FrameRecord, usize) -> f64,
    ) -> Vec<Vec<Piece>> {
        (0..log.n_features())
            .map(|i| {
                pieces(log.frames.iter().map(|f| {
                    let p = if f.t.is_finite() {
                        finite((f.t, value(f, i)))
                    } else {
                        None
                    };
                    (p, !f.measured[i])
                }))
            })
            .collect()
    }

    fn switches(log: &RunLog) -> Vec<f64> {
        log.frames
            .windows(2)
            .filter(|w| w[0].task != w[1].task && w[1].t.is_finite())
            .map(|w| w[1].t)
            .collect()
    }

    /// `e_i(t) = ||s_i(t) - s_i*||` against the desired feature of the running
    /// task, in pixels (`px dx`, `py dy`) unless the options ask for normalized units.
    pub(crate) fn errors(log: &'a RunLog, options: &FigureOptions) -> Self {
        let cam = log.camera;
        let normalized = options.normalized;
        let curves = Self::curves(log, |f, i| {
            let d = &log.s_star[f.task][i];
            let (dx, dy) = (f.s[i].x - d.x, f.s[i].y - d.y);
            if normalized {
                dx.hypot(dy)
            } else {
                (cam.px * dx).hypot(cam.py * dy)
            }
        });
        Self {
            log,
            options: *options,
            title: "feature errors e_i(t) = ||s_i - s_i*||",
            y_desc: if normalized {
                "e_i (normalized)"
            } else {
                "e_i (px)"
            },
            log_scale: false,
            curves,
            switches: Self::switches(log),
            below_3: below_3_spans(log),
            observable_at: observable_at(log),
        }
    }

    /// `|Z_m,i(t) - Z_i(t)|` on a log axis that follows the data: an error
    /// of exactly zero (or below [`DEPTH_ERROR_FLOOR`]) is drawn at the
    /// bottom of the axis, the decade below the smallest positive error.
    pub(crate) fn depth(log: &'a RunLog, options: &FigureOptions) -> Self {
        let mut curves = Self::curves(log, |f, i| (f.z_model[i] - f.z_true[i]).abs());
        let smallest = curves
            .iter()
            .flatten()
            .flat_map(|p| p.points.iter().map(|q| q.1))
            .filter(|v| *v >= DEPTH_ERROR_FLOOR)
            .fold(f64::INFINITY, f64::min);
        let bottom = if smallest.is_finite() {
            10f64.powf(smallest.log10().floor()).max(DEPTH_ERROR_FLOOR)
        } else {
            DEPTH_ERROR_FLOOR
        };
        for p in curves
            .iter_mut()
            .flatten()
            .flat_map(|p| p.points.iter_mut())
        {
            p.1 = p.1.max(bottom);
        }
        Self {
            log,
            options: *options,
            title: "depth errors |Z_m,i - Z_i|",
            y_desc: "|Z_m,i - Z_i| (m)",
            log_scale: true,
            curves,
            switches: Self::switches(log),
            below_3: below_3_spans(log),
            observable_at: observable_at(log),
        }
    }

    fn y_range(&self) -> (f64, f64) {
        let values = self
            .curves
            .iter()
            .flatten()
            .flat_map(|p| p.points.iter().map(|q| q.1));
        let range = finite_range(values);
        if self.log_scale {
            match range {
                Some((lo, hi)) => decade_range(lo.max(DEPTH_ERROR_FLOOR), hi),
                None => (DEPTH_ERROR_FLOOR, 1.0),
            }
        } else {
            match range {
                Some((_, hi)) if hi > 0.0 => (0.0, hi * 1.05),
                _ => (0.0, 1.0),
            }
        }
    }

    fn any_predicted(&self) -> bool {
        self.curves.iter().flatten().any(|p| p.predicted)
    }

    fn draw_curves<DB: DrawingBackend, X, Y>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
        y_range: (f64, f64),
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let k = self.options.scale();
        chart.draw_series(self.below_3.iter().map(|&(a, b)| {
            Rectangle::new([(a, y_range.0), (b, y_range.1)], BELOW_3_SHADE.filled())
        }))?;
        if let Some(t) = self.observable_at {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(t, y_range.0), (t, y_range.1)],
                OBSERVABLE.stroke_width(k.px(1)),
            )))?;
        }
        for t in &self.switches {
            chart.draw_series(std::iter::once(DashedPathElement::new(
                vec![(*t, y_range.0), (*t, y_range.1)],
                k.px(6),
                k.px(5),
                TASK_SWITCH.stroke_width(k.px(1)),
            )))?;
        }
        // measured pieces, then predicted ones: an occlusion phase stays
        // visible where curves overlap
        for predicted in [false, true] {
            for (i, feature) in self.curves.iter().enumerate() {
                let c = feature_color(i);
                for piece in feature.iter().filter(|p| p.predicted == predicted) {
                    if let [p] = piece.points.as_slice() {
                        chart.draw_series(std::iter::once(Circle::new(*p, k.px(3), c.filled())))?;
                    } else if predicted {
                        chart.draw_series(std::iter::once(DashedPathElement::new(
                            piece.points.clone(),
                            k.px(7),
                            k.px(5),
                            c.stroke_width(k.px(2)),
                        )))?;
                    } else {
                        chart.draw_series(std::iter::once(PathElement::new(
                            piece.points.clone(),
                            c.stroke_width(k.px(2)),
                        )))?;
                    }
                }
            }
        }
        Ok(())
    }
}

impl Figure for TimeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.options.time_size()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let k = self.options.scale();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(self.size().0 - k.px(LEGEND_WIDTH));
        let (t0, t1) = time_range(self.log);
        let (y0, y1) = self.y_range();
        let left = titled(&left, self.title, k)?;
        let mut builder = ChartBuilder::on(&left);
        builder
            .margin(k.px(MARGIN))
            .x_label_area_size(k.px(X_LABEL_AREA))
            .y_label_area_size(k.px(Y_LABEL_AREA));
        if self.log_scale {
            let mut chart = builder.build_cartesian_2d(t0..t1, (y0..y1).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_desc)
                .max_light_lines(4)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style((FONT, k.px(14)))
                .axis_desc_style((FONT, k.px(16)))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()?;
            self.draw_curves(&mut chart, (y0, y1))?;
        } else {
            let mut chart = builder.build_cartesian_2d(t0..t1, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_desc)
                .max_light_lines(4)
                .label_style((FONT, k.px(14)))
                .axis_desc_style((FONT, k.px(16)))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()?;
            self.draw_curves(&mut chart, (y0, y1))?;
        }

        let mut legend = vec![(Mark::Line(STYLE_SWATCH, 2), "measured".to_string())];
        if self.any_predicted() {
            legend.push((Mark::Dashed(STYLE_SWATCH, 2), "predicted".to_string()));
        }
        if !self.switches.is_empty() {
            legend.push((Mark::Dashed(TASK_SWITCH, 1), "task switch".to_string()));
        }
        if !self.below_3.is_empty() {
            legend.push((Mark::Line(BELOW_3_SHADE, 10), "< 3 measured".to_string()));
        }
        if self.observable_at.is_some() {
            legend.push((Mark::Line(OBSERVABLE, 1), "pose observable".to_string()));
        }
        let room = rows_that_fit(self.size().1, k).saturating_sub(legend.len());
        legend.extend(feature_rows(self.log.n_features(), room.max(1)));
        draw_legend(&right, &legend, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::log::{FilterFrame, FrameRecord};

    fn log(measured: &[usize], known: &[usize]) -> RunLog {
        let frames = measured
            .iter()
            .zip(known)
            .enumerate()
            .map(|(k, (&m, &kn))| {
                let mut f = FrameRecord::new(4, 0);
                f.k = k;
                f.t = 0.5 * k as f64;
                f.measured = (0..4).map(|i| i < m).collect();
                f.filter = Some(FilterFrame {
                    sigma_t: 0.0,
                    sigma_r: 0.0,
                    known: kn,
                    nees: 0.0,
                });
                f
            })
            .collect();
        RunLog {
            name: "t".into(),
            camera: vs_geom::CameraIntrinsics::default(),
            window: None,
            s_star: vec![vec![vs_geom::ImagePoint::default(); 4]],
            frames,
            period: 0.5,
            joint_names: Vec::new(),
            overlays: Vec::new(),
            horizons: Vec::new(),
        }
    }

    /// Each run of frames with fewer than 3 measured features is one span,
    /// from its first frame to the next frame (the last one to the end of
    /// its period); the pose is observable from the first frame knowing 6.
    #[test]
    fn spans_of_few_points_and_the_observable_frame() {
        let l = log(&[4, 2, 1, 4, 3, 0, 0], &[0, 3, 3, 6, 6, 6, 6]);
        assert_eq!(below_3_spans(&l), [(0.5, 1.5), (2.5, 3.5)]);
        assert_eq!(observable_at(&l), Some(1.5));
        let l = log(&[4, 4], &[5, 5]);
        assert!(below_3_spans(&l).is_empty());
        assert_eq!(observable_at(&l), None);
    }
}
