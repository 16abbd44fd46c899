//! Figure data: panels of line series, shaded bands and texts, with their
//! axes (labels with units), ranges and styles, and no plotting dependency.
//! The figures roadwear draws are built here, from the results: the tyre
//! forces of a run ([`forces`]), the paper's Figures 4-4 and 5-1 ([`paper`]),
//! a profile's analysis ([`road`]), a run's segments ([`segments`]), a sweep's cells ([`sweep`]), a sensitivity study's tornado and Morris charts ([`tornado`]) and the Annex II
//! drop tests of a vehicle's axle groups ([`check`]). A renderer
//! (the command line's `plot` module: SVG and PNG) draws them.
//!
//! ```
//! use roadwear::figures::{PALETTE, Panel, Series};
//! let panel = Panel {
//!     title: "PSD".into(),
//!     x_label: "spatial frequency n (cycles/m)".into(),
//!     y_label: "G_d(n) (m³)".into(),
//!     x_log: true,
//!     y_log: true,
//!     series: vec![Series::line("left", vec![0.1, 1.0], vec![1e-5, 1e-7], PALETTE[0])],
//!     ..Panel::default()
//! };
//! assert_eq!(panel.series[0].xs.len(), 2);
//! ```

pub mod check;
pub mod forces;
pub mod paper;
pub mod road;
pub mod segments;
pub mod sweep;
pub mod tornado;

mod crossfall;

pub use crossfall::{crossfall_color, crossfall_label, crossfall_series};

/// A colour: red, green, blue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Black.
pub const BLACK: Rgb = Rgb(0, 0, 0);

/// Ten distinguishable colours (matplotlib's "tab10").
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// Neutral grey for reference lines.
pub const GREY: Rgb = Rgb(120, 120, 120);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// Markers only.
    Points,
}

/// Line or marker style of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Colour.
    pub color: Rgb,
    /// Stroke width (or marker radius), pixels.
    pub width: u32,
    /// Solid, dashed, points.
    pub kind: LineKind,
}

impl Style {
    /// A solid line of width 2.
    pub fn solid(color: Rgb) -> Self {
        Style {
            color,
            width: 2,
            kind: LineKind::Solid,
        }
    }

    /// A dashed line of width 2.
    pub fn dashed(color: Rgb) -> Self {
        Style {
            color,
            width: 2,
            kind: LineKind::Dashed,
        }
    }

    /// Markers of radius 2.
    pub fn points(color: Rgb) -> Self {
        Style {
            color,
            width: 2,
            kind: LineKind::Points,
        }
    }
}

/// One curve: `(xs[i], ys[i])`. Non-finite points (and non-positive ones
/// on a log axis) are skipped, breaking the line there.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates.
    pub ys: Vec<f64>,
    /// How it is drawn.
    pub style: Style,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>, color: Rgb) -> Self {
        Series {
            label: label.into(),
            xs,
            ys,
            style: Style::solid(color),
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>, color: Rgb) -> Self {
        Series {
            label: label.into(),
            xs,
            ys,
            style: Style::dashed(color),
        }
    }
}

/// A shaded region between `lo` and `hi` over `xs` (clipped to the panel).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Lower edge.
    pub lo: Vec<f64>,
    /// Upper edge.
    pub hi: Vec<f64>,
    /// Fill colour.
    pub color: Rgb,
    /// Fill opacity, 0–1.
    pub opacity: f64,
}

/// A text placed at data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// Position, data coordinates.
    pub x: f64,
    /// Position, data coordinates.
    pub y: f64,
    /// The text.
    pub text: String,
}

/// Where the legend box goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// Top right corner (default).
    #[default]
    UpperRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom right corner.
    LowerRight,
    /// Bottom left corner.
    LowerLeft,
}

/// One chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// X-axis description, with units.
    pub x_label: String,
    /// Y-axis description, with units.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// Fixed x range (default: the series' extent).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the series' extent, padded).
    pub y_range: Option<(f64, f64)>,
    /// Curves, drawn over the bands in order.
    pub series: Vec<Series>,
    /// Shaded regions, drawn first.
    pub bands: Vec<Band>,
    /// Texts, drawn last.
    pub annotations: Vec<Annotation>,
    /// Legend placement (shown when a series or band has a label).
    pub legend: LegendPos,
    /// Names of the y ticks at 0, 1, 2, … (a category axis, as a tornado's
    /// bars); empty: a numeric y axis.
    pub y_categories: Vec<String>,
}

/// The range of `values` (finite ones) padded by `below` and `above` of its
/// width: room for a legend above the lines.
pub fn padded_range(
    values: impl Iterator<Item = f64>,
    below: f64,
    above: f64,
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    let w = if hi > lo {
        hi - lo
    } else {
        lo.abs().max(1.0) * 0.1
    };
    Some((lo - below * w, hi + above * w))
}

/// At most about `2·buckets` points of `(xs, ys)` with each bucket's minimum and
/// maximum kept in order, so a long series plots with its peaks.
pub fn envelope(xs: &[f64], ys: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len().min(ys.len());
    if buckets == 0 || n <= 2 * buckets {
        return (xs[..n].to_vec(), ys[..n].to_vec());
    }
    let (mut ox, mut oy) = (
        Vec::with_capacity(2 * buckets + 2),
        Vec::with_capacity(2 * buckets + 2),
    );
    for b in 0..buckets {
        let (i0, i1) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if i0 >= i1 {
            continue;
        }
        let (mut lo, mut hi) = (i0, i0);
        for i in i0..i1 {
            if ys[i] < ys[lo] {
                lo = i;
            }
            if ys[i] > ys[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            if ox.last() != Some(&xs[i]) {
                ox.push(xs[i]);
                oy.push(ys[i]);
            }
        }
    }
    (ox, oy)
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes_in_order() {
        let xs: Vec<f64> = (0..1000).map(f64::from).collect();
        let ys: Vec<f64> = xs.iter().map(|x| (x * 0.37).sin()).collect();
        let (ex, ey) = envelope(&xs, &ys, 50);
        assert!(ex.len() <= 100 && ex.len() >= 50);
        assert!(ex.windows(2).all(|w| w[0] < w[1]));
        let max = ys.iter().copied().fold(f64::MIN, f64::max);
        let min = ys.iter().copied().fold(f64::MAX, f64::min);
        assert_eq!(ey.iter().copied().fold(f64::MIN, f64::max), max);
        assert_eq!(ey.iter().copied().fold(f64::MAX, f64::min), min);
        let (sx, _) = envelope(&xs[..10], &ys[..10], 50);
        assert_eq!(sx.len(), 10);
    }

    #[test]
    fn ranges_leave_room() {
        assert_eq!(
            padded_range([1.0, 2.0].into_iter(), 0.1, 0.5),
            Some((0.9, 2.5))
        );
        assert_eq!(padded_range([f64::NAN].into_iter(), 0.1, 0.5), None);
    }
}
