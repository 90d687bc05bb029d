//! The campaign's plots, each as SVG and PNG: the success rate against the
//! occlusion duration per strategy (with the Wilson 95 % intervals as error
//! bars), and the distribution of the final pose errors (one empirical CDF per
//! strategy, log scale).
//!
//! Text is drawn with the bundled DejaVu Sans through plotters' `ab_glyph`
//! (no system font library), registered under its own family name.

use crate::campaign::aggregate::Aggregate;
use crate::campaign::rows::EpisodeRow;
use crate::campaign::stats::sorted;
use crate::error::SimError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The stems of the plots [`write_plots`] writes (each as `.svg` and `.png`).
pub const PLOT_STEMS: [&str; 2] = ["success_vs_occlusion", "final_error"];

/// Final pose errors below this are drawn at this value on the log axis, m.
pub const ERROR_FLOOR_M: f64 = 1e-9;

const SIZE: (u32, u32) = (1000, 600);
use crate::figures::FONT as FAMILY;

/// One colour per strategy, in table order (cycled beyond seven).
pub const COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(100, 100, 100),
    RGBColor(23, 190, 207),
];

use crate::figures::ensure_font as font;

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_success<DB: DrawingBackend>(
    agg: &Aggregate,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let bins: Vec<_> = agg.by_duration.iter().filter(|b| b.lo.is_some()).collect();
    let x_lo = bins.first().and_then(|b| b.lo).unwrap_or(0.0);
    let mut x_hi = bins.last().and_then(|b| b.hi).unwrap_or(1.0);
    if !(x_hi > x_lo) {
        x_hi = x_lo + 1.0;
    }
    let pad = 0.03 * (x_hi - x_lo);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{}: success rate vs occlusion duration", agg.campaign),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x_lo - pad)..(x_hi + pad), 0.0f64..1.02)?;
    chart
        .configure_mesh()
        .x_desc("occlusion duration (s), bin centre")
        .y_desc("success rate (95 % Wilson interval)")
        .label_style((FAMILY, 15))
        .draw()?;
    let n = agg.strategies.len().max(1);
    for (si, st) in agg.strategies.iter().enumerate() {
        let c = color(si);
        // a small offset per strategy keeps the error bars apart
        let dx = (si as f64 - (n as f64 - 1.0) / 2.0) * 0.012 * (x_hi - x_lo);
        let pts: Vec<(f64, f64, [f64; 2])> = bins
            .iter()
            .filter_map(|b| {
                let r = b.rates.get(si)?;
                (r.n > 0).then(|| (b.centre().unwrap_or(0.0) + dx, r.rate, r.ci95))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|(x, y, _)| (*x, *y)),
                c.stroke_width(2),
            ))?
            .label(st.strategy.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        chart.draw_series(
            pts.iter()
                .map(|(x, y, _)| Circle::new((*x, *y), 4, c.filled())),
        )?;
        chart.draw_series(pts.iter().map(|(x, _, ci)| {
            PathElement::new(vec![(*x, ci[0]), (*x, ci[1])], c.stroke_width(1))
        }))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::MiddleRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()?;
    root.present()
}

fn draw_errors<DB: DrawingBackend>(
    agg: &Aggregate,
    rows: &[EpisodeRow],
    success_m: Option<f64>,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let per: Vec<Vec<f64>> = agg
        .strategies
        .iter()
        .map(|st| {
            sorted(
                rows.iter()
                    .filter(|r| r.strategy == st.strategy)
                    .map(|r| r.final_pose_error_m)
                    .collect(),
            )
        })
        .collect();
    let max = per
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(ERROR_FLOOR_M * 10.0, f64::max);
    let min = per
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(max, f64::min)
        .max(ERROR_FLOOR_M);
    let x_hi = 10f64.powf(max.log10().ceil());
    let x_lo = 10f64.powf(min.log10().floor()).min(x_hi / 10.0);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{}: distribution of the final pose errors", agg.campaign),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x_lo..x_hi).log_scale(), 0.0f64..1.02)?;
    chart
        .configure_mesh()
        .x_desc("final camera pose error (m), log scale")
        .y_desc("fraction of runs with a smaller error")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FAMILY, 15))
        .draw()?;
    if let Some(t) = success_m.filter(|t| *t > x_lo && *t < x_hi) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, 0.0), (t, 1.02)],
                BLACK.stroke_width(2),
            )))?
            .label(format!("success threshold {} mm", t * 1e3))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    for (si, (st, v)) in agg.strategies.iter().zip(&per).enumerate() {
        let c = color(si);
        let n = v.len().max(1) as f64;
        // the empirical CDF as a staircase; NaN (failed runs) never reach it
        let mut pts = Vec::with_capacity(2 * v.len() + 1);
        let mut prev = 0.0;
        for (i, e) in v.iter().enumerate() {
            if !e.is_finite() {
                break;
            }
            let x = e.max(x_lo).min(x_hi);
            pts.push((x, prev));
            prev = (i + 1) as f64 / n;
            pts.push((x, prev));
        }
        pts.push((x_hi, prev));
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
            .label(st.strategy.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()?;
    root.present()
}

fn output(path: &Path, reason: impl ToString) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Writes `success_vs_occlusion.{svg,png}` and `final_error.{svg,png}` into
/// `dir`; returns the paths written. `success_m`, when given, is drawn as the
/// success rule's pose threshold on the error plot.
///
/// # Errors
///
/// [`SimError::Output`] naming the file that could not be drawn or written.
pub fn write_plots(
    agg: &Aggregate,
    rows: &[EpisodeRow],
    success_m: Option<f64>,
    dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    font().map_err(|r| output(dir, r))?;
    let mut written = Vec::with_capacity(4);
    for stem in PLOT_STEMS {
        let svg = dir.join(format!("{stem}.svg"));
        {
            let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            match stem {
                "success_vs_occlusion" => draw_success(agg, &root),
                _ => draw_errors(agg, rows, success_m, &root),
            }
            .map_err(|e| output(&svg, e))?;
        }
        written.push(svg);
        let png = dir.join(format!("{stem}.png"));
        {
            let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
            match stem {
                "success_vs_occlusion" => draw_success(agg, &root),
                _ => draw_errors(agg, rows, success_m, &root),
            }
            .map_err(|e| output(&png, e))?;
        }
        written.push(png);
    }
    Ok(written)
}
