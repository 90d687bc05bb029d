//! The title above a figure and the legend panel on its right (drawn by hand:
//! it never hides a curve, and the plotting area keeps an exact size).

use super::FONT;
use super::options::{CAPTION, MARGIN, Scale};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Draws `title` centred in the top [`CAPTION`] pixels of `area` and returns the
/// rest. Done by hand rather than with plotters' caption so that the plotting
/// area has an exact size (the image keeps its aspect ratio).
pub(crate) fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    k: Scale,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (top, rest) = area.split_vertically(k.px(CAPTION));
    let (w, h) = top.dim_in_pixel();
    let style = (FONT, k.px(22))
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    top.draw(&Text::new(
        title.to_string(),
        ((w / 2) as i32, (h / 2 + k.px(MARGIN) / 2) as i32),
        style,
    ))?;
    Ok(rest)
}

/// The swatch of a legend row.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mark {
    /// Text only, no swatch.
    Note,
    /// A solid line of the colour and width (px at 100 dpi).
    Line(RGBColor, u32),
    /// A dashed line of the colour and width.
    Dashed(RGBColor, u32),
    /// A cross (a desired feature).
    Cross(RGBColor),
    /// A circle, filled or not.
    Circle(RGBColor, bool),
    /// An open box (the field of view).
    Box(RGBColor),
    /// A translucent filled box with its outline (occluders, sheets).
    Area(RGBColor),
}

/// Height of a legend row, px at 100 dpi.
const ROW: i32 = 26;
/// Top of the first row, px at 100 dpi.
const TOP: u32 = CAPTION + MARGIN + 10;

/// How many rows fit in a legend panel `height` px high.
pub(crate) fn rows_that_fit(height: u32, k: Scale) -> usize {
    let free = height.saturating_sub(k.px(TOP + MARGIN));
    (free / k.px(ROW as u32).max(1)) as usize
}

/// One legend row per feature, `point {i}` in its colour, at most `room`
/// rows: when the features do not fit, the first `room - 1` and a note of how
/// many more.
pub(crate) fn feature_rows(n: usize, room: usize) -> Vec<(Mark, String)> {
    let shown = if n <= room { n } else { room.saturating_sub(1) };
    let mut rows: Vec<(Mark, String)> = (0..shown)
        .map(|i| (Mark::Line(super::feature_color(i), 3), format!("point {i}")))
        .collect();
    if shown < n {
        rows.push((Mark::Note, format!("+ {} more points", n - shown)));
    }
    rows
}

/// Draws the rows `entries` top-down in `area`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Mark, String)],
    k: Scale,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text = (FONT, k.px(15))
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let top = k.px(TOP) as i32;
    for (row, (mark, label)) in entries.iter().enumerate() {
        let y = top + k.i(ROW) * row as i32;
        let (x0, x1, xc) = (k.i(8), k.i(40), k.i(24));
        match *mark {
            Mark::Note => {}
            Mark::Line(c, w) => {
                area.draw(&PathElement::new(
                    vec![(x0, y), (x1, y)],
                    c.stroke_width(k.px(w)),
                ))?;
            }
            Mark::Dashed(c, w) => {
                area.draw(&DashedPathElement::new(
                    vec![(x0, y), (x1, y)],
                    k.px(6),
                    k.px(4),
                    c.stroke_width(k.px(w)),
                ))?;
            }
            Mark::Cross(c) => area.draw(&Cross::new((xc, y), k.px(6), c.stroke_width(k.px(2))))?,
            Mark::Circle(c, filled) => {
                let style = if filled {
                    c.filled()
                } else {
                    c.stroke_width(k.px(2))
                };
                area.draw(&Circle::new((xc, y), k.px(5), style))?;
            }
            Mark::Box(c) => area.draw(&PathElement::new(
                vec![
                    (x0 + k.i(4), y - k.i(8)),
                    (x1 - k.i(4), y - k.i(8)),
                    (x1 - k.i(4), y + k.i(8)),
                    (x0 + k.i(4), y + k.i(8)),
                    (x0 + k.i(4), y - k.i(8)),
                ],
                c.stroke_width(k.px(2)),
            ))?,
            Mark::Area(c) => {
                let corners = [(x0 + k.i(4), y - k.i(8)), (x1 - k.i(4), y + k.i(8))];
                area.draw(&Rectangle::new(corners, c.mix(super::AREA_ALPHA).filled()))?;
                area.draw(&Rectangle::new(corners, c.stroke_width(k.px(1))))?;
            }
        }
        area.draw(&Text::new(label.clone(), (x1 + k.i(10), y), text.clone()))?;
    }
    Ok(())
}
