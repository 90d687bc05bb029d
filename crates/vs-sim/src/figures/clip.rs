//! Curves cut into styled pieces, clipped to the plotting area, and the
//! ranges of the axes: pure geometry, unit-tested here.
//!
//! Plotters does not clip to the plotting area, and a diverging prediction
//! can leave the image by orders of magnitude: everything drawn goes through
//! [`clip_polyline`] or [`clip_polygon`] first.

use crate::record::log::RunLog;

/// A polyline drawn in one style: measured or predicted.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Piece {
    pub(crate) predicted: bool,
    pub(crate) points: Vec<(f64, f64)>,
}

/// Splits a sampled curve into pieces of constant style. A `None` sample (a
/// non-finite value) breaks the curve. When the style changes between two finite
/// samples, the new piece starts at the last point of the previous one so that
/// the curve stays connected; the connecting segment takes the new style.
pub(crate) fn pieces(samples: impl IntoIterator<Item = (Option<(f64, f64)>, bool)>) -> Vec<Piece> {
    let mut out = Vec::new();
    let mut current: Option<Piece> = None;
    for (point, predicted) in samples {
        let Some(p) = point else {
            out.extend(current.take());
            continue;
        };
        match current.as_mut() {
            Some(c) if c.predicted == predicted => c.points.push(p),
            Some(c) => {
                let last = c.points.last().copied();
                out.extend(current.take());
                current = Some(Piece {
                    predicted,
                    points: last.into_iter().chain(std::iter::once(p)).collect(),
                });
            }
            None => {
                current = Some(Piece {
                    predicted,
                    points: vec![p],
                })
            }
        }
    }
    out.extend(current);
    out
}

/// `Some(p)` when both coordinates are finite.
pub(crate) fn finite(p: (f64, f64)) -> Option<(f64, f64)> {
    (p.0.is_finite() && p.1.is_finite()).then_some(p)
}

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]` with `x0 < x1`, `y0 < y1`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rect {
    pub(crate) x0: f64,
    pub(crate) x1: f64,
    pub(crate) y0: f64,
    pub(crate) y1: f64,
}

impl Rect {
    pub(crate) fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang-Barsky: the parameters `0 <= t0 <= t1 <= 1` of the part of the segment
/// `a + t (b - a)` inside `r`, or `None` when it misses `r`.
pub(crate) fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<(f64, f64)> {
    let d = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-d.0, a.0 - r.x0),
        (d.0, r.x1 - a.0),
        (-d.1, a.1 - r.y0),
        (d.1, r.y1 - a.1),
    ] {
        if p.abs() < f64::MIN_POSITIVE {
            // parallel to this edge: inside its half-plane or not at all
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

pub(crate) fn lerp(a: (f64, f64), b: (f64, f64), t: f64) -> (f64, f64) {
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

/// The parts of a polyline inside `r`, as polylines. Plotters does not clip to
/// the plotting area, and a diverging prediction can leave the image by orders of
/// magnitude: clipping keeps the drawing inside the axes and the pixel
/// coordinates small.
pub(crate) fn clip_polyline(points: &[(f64, f64)], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    if let [p] = points {
        if r.contains(*p) {
            out.push(vec![*p]);
        }
        return out;
    }
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, r) {
            Some((t0, t1)) => {
                // continue the current polyline only when this segment starts
                // where the previous one ended, inside the rectangle
                if t0 > 0.0 || current.is_empty() {
                    if current.len() > 1 {
                        out.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(lerp(a, b, t0));
                }
                current.push(lerp(a, b, t1));
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() > 1 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// `[lo, hi]` of the finite values, or `None`.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A log axis from the decade below `lo` to the decade above `hi` (`0 < lo`),
/// spanning at least two decades so that it always has labelled ticks.
pub(crate) fn decade_range(lo: f64, hi: f64) -> (f64, f64) {
    let hi = hi.max(lo);
    let mut lo_d = lo.log10().floor();
    let mut hi_d = hi.log10().ceil();
    while hi_d - lo_d < 2.0 {
        lo_d -= 1.0;
        hi_d += 1.0;
    }
    (10f64.powf(lo_d), 10f64.powf(hi_d))
}

/// The time axis: the finite frame times, widened when they span no time.
pub(crate) fn time_range(log: &RunLog) -> (f64, f64) {
    let pad = if log.period.is_finite() && log.period > 0.0 {
        log.period
    } else {
        1.0
    };
    match finite_range(log.frames.iter().map(|f| f.t)) {
        Some((lo, hi)) if hi - lo > 1e-12 * hi.abs().max(1.0) => (lo, hi),
        Some((lo, hi)) => (lo - pad, hi + pad),
        None => (0.0, 1.0),
    }
}

/// Each piece cut where two consecutive points are farther apart than
/// `max_step` (the parts keep the piece's style; single points stay as dots).
pub(crate) fn split_jumps(pieces: Vec<Piece>, max_step: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        let mut current: Vec<(f64, f64)> = Vec::new();
        for p in piece.points {
            if let Some(q) = current.last()
                && (p.0 - q.0).hypot(p.1 - q.1) > max_step
            {
                out.push(Piece {
                    predicted: piece.predicted,
                    points: std::mem::take(&mut current),
                });
            }
            current.push(p);
        }
        if !current.is_empty() {
            out.push(Piece {
                predicted: piece.predicted,
                points: current,
            });
        }
    }
    out
}

/// Sutherland-Hodgman: the part of the polygon `points` (closed implicitly)
/// inside `r`, as a polygon (empty when it misses `r`). A sheet seen at a
/// grazing angle projects far outside the image: this keeps the filled area
/// inside the axes.
pub(crate) fn clip_polygon(points: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
    // each edge of `r`: the axis (0: u, 1: v), the bound, and whether the
    // inside is above it
    let edges = [
        (0, r.x0, true),
        (0, r.x1, false),
        (1, r.y0, true),
        (1, r.y1, false),
    ];
    let mut poly: Vec<(f64, f64)> = points.iter().copied().filter_map(finite).collect();
    for (axis, c, above) in edges {
        if poly.is_empty() {
            break;
        }
        let coord = |p: (f64, f64)| if axis == 0 { p.0 } else { p.1 };
        let inside = |_: &Rect, p: (f64, f64)| {
            if above { coord(p) >= c } else { coord(p) <= c }
        };
        let cut = |a: (f64, f64), b: (f64, f64)| {
            let (ca, cb) = if axis == 0 { (a.0, b.0) } else { (a.1, b.1) };
            lerp(a, b, (c - ca) / (cb - ca))
        };
        let mut out = Vec::with_capacity(poly.len() + 2);
        for (j, &b) in poly.iter().enumerate() {
            let a = poly[(j + poly.len() - 1) % poly.len()];
            match (inside(r, a), inside(r, b)) {
                (true, true) => out.push(b),
                (true, false) => out.push(cut(a, b)),
                (false, true) => {
                    out.push(cut(a, b));
                    out.push(b);
                }
                (false, false) => {}
            }
        }
        poly = out;
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const R: Rect = Rect {
        x0: 0.0,
        x1: 640.0,
        y0: 0.0,
        y1: 480.0,
    };

    #[test]
    fn pieces_split_on_flag_and_break_on_nan() {
        let s = |x: f64| Some((x, x));
        let got = pieces([
            (s(0.0), false),
            (s(1.0), false),
            (s(2.0), true),
            (s(3.0), true),
            (None, true),
            (s(5.0), true),
            (s(6.0), false),
        ]);
        let want = vec![
            Piece {
                predicted: false,
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            },
            // starts at the last measured point: the curve stays connected
            Piece {
                predicted: true,
                points: vec![(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)],
            },
            Piece {
                predicted: true,
                points: vec![(5.0, 5.0)],
            },
            Piece {
                predicted: false,
                points: vec![(5.0, 5.0), (6.0, 6.0)],
            },
        ];
        assert_eq!(got, want);
        assert!(pieces(std::iter::empty()).is_empty());
        assert!(pieces([(None, false), (None, true)]).is_empty());
    }

    #[test]
    fn clip_keeps_inside_and_cuts_at_the_border() {
        // inside: unchanged
        let inside = [(10.0, 10.0), (20.0, 30.0), (40.0, 5.0)];
        assert_eq!(clip_polyline(&inside, &R), vec![inside.to_vec()]);
        // leaves through u = 640 at v = 100, comes back through the same edge
        let out_and_back = [(600.0, 100.0), (680.0, 100.0), (600.0, 200.0)];
        let parts = clip_polyline(&out_and_back, &R);
        assert_eq!(parts.len(), 2);
        assert!((parts[0][1].0 - 640.0).abs() < 1e-9 && (parts[0][1].1 - 100.0).abs() < 1e-9);
        // (680,100) -> (600,200) crosses u = 640 at t = 0.5, v = 150
        assert!((parts[1][0].0 - 640.0).abs() < 1e-9 && (parts[1][0].1 - 150.0).abs() < 1e-9);
        // a diverging prediction far away: nothing drawn, nothing huge
        assert!(clip_polyline(&[(1e12, 1e12), (2e12, -1e12)], &R).is_empty());
        // crossing the whole image
        let across = clip_polyline(&[(-1e9, 240.0), (1e9, 240.0)], &R);
        assert_eq!(across.len(), 1);
        assert!((across[0][0].0).abs() < 1e-6 && (across[0][1].0 - 640.0).abs() < 1e-6);
        // single points
        assert_eq!(clip_polyline(&[(1.0, 2.0)], &R), vec![vec![(1.0, 2.0)]]);
        assert!(clip_polyline(&[(-1.0, 2.0)], &R).is_empty());
    }

    #[test]
    fn ranges_skip_nan_and_widen_empty_spans() {
        assert_eq!(
            finite_range([f64::NAN, 2.0, -1.0, f64::INFINITY]),
            Some((-1.0, 2.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }

    #[test]
    fn log_axis_spans_whole_decades() {
        // relative tolerance 1e-12: powf of an integer exponent is exact to a few ulps
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        let (lo, hi) = decade_range(
            super::super::DEPTH_ERROR_FLOOR,
            super::super::DEPTH_ERROR_FLOOR,
        );
        assert!(close(lo, 1e-19) && close(hi, 1e-17), "{lo} {hi}");
        let (lo, hi) = decade_range(3e-7, 0.2);
        assert!(close(lo, 1e-7) && close(hi, 1.0), "{lo} {hi}");
        let (lo, hi) = decade_range(0.02, 0.05);
        assert!(close(lo, 1e-3) && close(hi, 1.0), "{lo} {hi}");
    }

    /// A jump of the predicted path (a diverging prediction between two
    /// frames) splits the piece: no segment longer than the limit is drawn,
    /// and every point is kept.
    #[test]
    fn a_jump_splits_a_path() {
        let piece = Piece {
            predicted: true,
            points: vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (500.0, 400.0),
                (501.0, 400.0),
                (2.0, 0.0),
            ],
        };
        let parts = split_jumps(vec![piece], 100.0);
        let got: Vec<Vec<(f64, f64)>> = parts.iter().map(|p| p.points.clone()).collect();
        assert_eq!(
            got,
            vec![
                vec![(0.0, 0.0), (1.0, 0.0)],
                vec![(500.0, 400.0), (501.0, 400.0)],
                vec![(2.0, 0.0)],
            ]
        );
        assert!(parts.iter().all(|p| p.predicted), "the style is kept");
        // no jump: unchanged
        let smooth = Piece {
            predicted: false,
            points: vec![(0.0, 0.0), (50.0, 0.0), (100.0, 0.0)],
        };
        assert_eq!(split_jumps(vec![smooth.clone()], 60.0), vec![smooth]);
    }

    #[test]
    fn polygons_are_clipped_to_the_image() {
        // inside: unchanged
        let tri = [(10.0, 10.0), (100.0, 10.0), (50.0, 80.0)];
        assert_eq!(clip_polygon(&tri, &R), tri.to_vec());
        // a square overhanging the right edge keeps its part left of u = 640
        let sq = [
            (600.0, 100.0),
            (700.0, 100.0),
            (700.0, 200.0),
            (600.0, 200.0),
        ];
        let c = clip_polygon(&sq, &R);
        assert!(c.iter().all(|p| R.contains(*p)), "{c:?}");
        let max_u = c.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        assert!((max_u - 640.0).abs() < 1e-9, "{c:?}");
        // far away: nothing; covering the whole image: the image's corners
        assert!(clip_polygon(&[(1e9, 1e9), (2e9, 1e9), (2e9, 2e9)], &R).is_empty());
        let all = clip_polygon(&[(-1e6, -1e6), (1e6, -1e6), (1e6, 1e6), (-1e6, 1e6)], &R);
        assert_eq!(all.len(), 4, "{all:?}");
        assert!(all.iter().all(|p| R.contains(*p)));
    }

    /// Distance from `p` to the segment `[a, b]`.
    fn dist_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let d = (b.0 - a.0, b.1 - a.1);
        let l2 = d.0 * d.0 + d.1 * d.1;
        let t = if l2 > 0.0 {
            (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = lerp(a, b, t);
        (p.0 - q.0).hypot(p.1 - q.1)
    }

    proptest! {
        /// Every clipped point lies inside the rectangle and on the original
        /// polyline, and every original vertex inside the rectangle is kept.
        /// Tolerance 1e-9 px: coordinates below 2e3 px, so a few ulps of the
        /// interpolation `a + t (b - a)` are below 1e-12.
        #[test]
        fn clipped_polylines_lie_inside_and_on_the_path(
            pts in prop::collection::vec((-1000.0..1640.0f64, -1000.0..1480.0f64), 1..12)
        ) {
            let parts = clip_polyline(&pts, &R);
            for part in &parts {
                for p in part {
                    prop_assert!(p.0 >= -1e-9 && p.0 <= 640.0 + 1e-9);
                    prop_assert!(p.1 >= -1e-9 && p.1 <= 480.0 + 1e-9);
                    let on_path = if pts.len() == 1 {
                        (p.0 - pts[0].0).hypot(p.1 - pts[0].1)
                    } else {
                        pts.windows(2)
                            .map(|w| dist_to_segment(*p, w[0], w[1]))
                            .fold(f64::INFINITY, f64::min)
                    };
                    prop_assert!(on_path < 1e-9, "point {p:?} off the path by {on_path}");
                }
            }
            for v in pts.iter().filter(|v| R.contains(**v)) {
                let kept = parts.iter().flatten().any(|p| (p.0 - v.0).hypot(p.1 - v.1) < 1e-9);
                prop_assert!(kept, "vertex {v:?} inside the image was dropped");
            }
        }
    }
}
