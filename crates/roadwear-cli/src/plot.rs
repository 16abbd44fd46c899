//! Plots: the figure data of [`roadwear::figures`] rendered to SVG or PNG.
//!
//! A small layer over plotters so every command draws the same way:
//! build each [`Panel`] (in the core crate) (axes, log scales, [`Series`], [`Band`]s,
//! [`Annotation`]s) and call [`render`] with a grid layout. The format
//! follows the file extension (`.svg` or `.png`); the file is written
//! atomically. The font (DejaVu Sans) is embedded in the binary, so plots
//! render on a machine without fonts or fontconfig.
//!
//! ```no_run
//! use roadwear_cli::plot::{Panel, Series, render, PALETTE};
//! let panel = Panel {
//!     title: "PSD".into(),
//!     x_label: "spatial frequency n (cycles/m)".into(),
//!     y_label: "G_d(n) (m³)".into(),
//!     x_log: true,
//!     y_log: true,
//!     series: vec![Series::line("left", vec![0.1, 1.0], vec![1e-5, 1e-7], PALETTE[0])],
//!     ..Panel::default()
//! };
//! render(std::path::Path::new("psd.svg"), &[panel], (1, 1), (900, 600)).unwrap();
//! ```

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::FontStyle;

pub use roadwear::figures::{
    Annotation, BLACK, Band, GREY, LegendPos, LineKind, PALETTE, Panel, Rgb, Series, Style,
};

use crate::CliError;
use crate::output;

/// The plotters colour of `c`.
fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The plotters legend position of `p`.
fn legend_position(p: LegendPos) -> SeriesLabelPosition {
    match p {
        LegendPos::UpperRight => SeriesLabelPosition::UpperRight,
        LegendPos::UpperLeft => SeriesLabelPosition::UpperLeft,
        LegendPos::LowerRight => SeriesLabelPosition::LowerRight,
        LegendPos::LowerLeft => SeriesLabelPosition::LowerLeft,
    }
}

static FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
static FONT_INIT: Once = Once::new();

/// Register the embedded font as `sans-serif` (once per process).
pub fn register_embedded_font() {
    FONT_INIT.call_once(|| {
        // The font is a fixed asset checked by the tests; failing to parse it is a build defect.
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            eprintln!(
                "roadwear: warning: the embedded font could not be loaded; plot text may be missing"
            );
        }
    });
}

/// Whether `v` can be placed on an axis (finite, and > 0 on a log axis).
fn usable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// Range of `values` padded by 5 % (a factor on log axes); a fallback when empty or flat.
fn auto_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| usable(*v, log)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        if hi <= lo {
            return (lo / 10.0, hi * 10.0);
        }
        let pad = (hi / lo).powf(0.05);
        (lo / pad, hi * pad)
    } else {
        if hi <= lo {
            let w = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            return (lo - w, hi + w);
        }
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

/// The panel's x and y ranges.
fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let x = p
        .x_range
        .unwrap_or_else(|| auto_range(p.series.iter().flat_map(|s| s.xs.iter().copied()), p.x_log));
    let y = p.y_range.unwrap_or_else(|| {
        auto_range(
            p.series.iter().flat_map(|s| {
                s.xs.iter()
                    .zip(&s.ys)
                    .filter(|(sx, _)| usable(**sx, p.x_log) && **sx >= x.0 && **sx <= x.1)
                    .map(|(_, sy)| *sy)
            }),
            p.y_log,
        )
    });
    (x, y)
}

/// Tick label: plain decimals for ordinary magnitudes, `1e-6` style otherwise.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

type DrawResult = Result<(), String>;

fn derr<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Render `panels` on a `layout = (rows, cols)` grid of a `size = (width,
/// height)` pixel image to `path`: SVG for `.svg`, PNG for `.png`. The file
/// is written atomically and replaced if it exists (check with
/// [`output::check_writable`] first to honour `--force`).
pub fn render(
    path: &Path,
    panels: &[Panel],
    layout: (usize, usize),
    size: (u32, u32),
) -> Result<(), CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => {
            let svg = render_svg(panels, layout, size)?;
            output::write_atomic(path, svg.as_bytes())
        }
        "png" => {
            register_embedded_font();
            output::check_writable(path, true)?;
            let tmp = output::temp_file_for(path, ".png")?;
            {
                let backend = BitMapBackend::new(tmp.path(), size);
                draw_all(backend.into_drawing_area(), panels, layout).map_err(|e| {
                    CliError::run(format!("{}: cannot draw the plot: {e}", path.display()))
                })?;
            }
            output::persist(tmp, path, true)
        }
        _ => Err(CliError::input(format!(
            "{}: unknown plot format, expected a file name ending in .svg or .png",
            path.display()
        ))),
    }
}

/// The SVG text of `panels` (see [`render`]).
pub fn render_svg(
    panels: &[Panel],
    layout: (usize, usize),
    size: (u32, u32),
) -> Result<String, CliError> {
    register_embedded_font();
    let mut svg = String::new();
    {
        let backend = SVGBackend::with_string(&mut svg, size);
        draw_all(backend.into_drawing_area(), panels, layout)
            .map_err(|e| CliError::run(format!("cannot draw the plot: {e}")))?;
    }
    Ok(svg)
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Panel],
    layout: (usize, usize),
) -> DrawResult {
    let (rows, cols) = (layout.0.max(1), layout.1.max(1));
    if panels.len() > rows * cols {
        return Err(format!(
            "{} panels do not fit a {rows}×{cols} layout",
            panels.len()
        ));
    }
    root.fill(&WHITE).map_err(derr)?;
    for (area, panel) in root.split_evenly((rows, cols)).iter().zip(panels) {
        let ((x0, x1), (y0, y1)) = panel_ranges(panel);
        match (panel.x_log, panel.y_log) {
            (false, false) => draw_panel(area, panel, x0..x1, y0..y1)?,
            (true, false) => draw_panel(area, panel, (x0..x1).log_scale(), y0..y1)?,
            (false, true) => draw_panel(area, panel, x0..x1, (y0..y1).log_scale())?,
            (true, true) => draw_panel(area, panel, (x0..x1).log_scale(), (y0..y1).log_scale())?,
        }
    }
    root.present().map_err(derr)
}

/// Split a series into runs of points inside the ranges.
fn visible_runs(
    s: &Series,
    xr: (f64, f64),
    yr: (f64, f64),
    xlog: bool,
    ylog: bool,
) -> Vec<Vec<(f64, f64)>> {
    let inside = |x: f64, y: f64| {
        usable(x, xlog) && usable(y, ylog) && x >= xr.0 && x <= xr.1 && y >= yr.0 && y <= yr.1
    };
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&x, &y) in s.xs.iter().zip(&s.ys) {
        if inside(x, y) {
            run.push((x, y));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// A band's outline with x limited to the range and y clamped into it.
fn band_polygon(b: &Band, xr: (f64, f64), yr: (f64, f64), xlog: bool) -> Vec<(f64, f64)> {
    let clamp = |v: f64| {
        if v.is_nan() {
            yr.0
        } else {
            v.clamp(yr.0, yr.1)
        }
    };
    let pts: Vec<(f64, f64, f64)> =
        b.xs.iter()
            .zip(b.lo.iter().zip(&b.hi))
            .filter(|(x, _)| usable(**x, xlog) && **x >= xr.0 && **x <= xr.1)
            .map(|(x, (lo, hi))| (*x, clamp(*lo), clamp(*hi)))
            .collect();
    let mut poly: Vec<(f64, f64)> = pts.iter().map(|(x, _, hi)| (*x, *hi)).collect();
    poly.extend(pts.iter().rev().map(|(x, lo, _)| (*x, *lo)));
    poly
}

fn draw_panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_spec: X,
    y_spec: Y,
) -> DrawResult
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let ((x0, x1), (y0, y1)) = panel_ranges(panel);
    let (xr, yr) = ((x0, x1), (y0, y1));
    // A category axis (tornado bars): ticks at 0, 1, 2, … named, room for the names.
    let cats = &panel.y_categories;
    let widest = cats.iter().map(|c| c.chars().count()).max().unwrap_or(0) as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(if cats.is_empty() { 76 } else { 16 + 8 * widest })
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(derr)?;
    let fmt = |v: &f64| tick_label(*v);
    let cat_fmt = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            cats.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mut mesh = chart.configure_mesh();
    if !cats.is_empty() {
        mesh.y_labels(cats.len() + 1).y_label_formatter(&cat_fmt);
    } else {
        mesh.y_label_formatter(&fmt);
    }
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&fmt)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(0, 0, 0).mix(0.05))
        .bold_line_style(RGBColor(0, 0, 0).mix(0.15))
        .draw()
        .map_err(derr)?;

    let mut legend = false;
    for b in &panel.bands {
        let poly = band_polygon(b, xr, yr, panel.x_log);
        if poly.len() < 3 {
            continue;
        }
        let fill = rgb(b.color).mix(b.opacity.clamp(0.0, 1.0)).filled();
        let ann = chart
            .draw_series(std::iter::once(Polygon::new(poly, fill)))
            .map_err(derr)?;
        if !b.label.is_empty() {
            legend = true;
            ann.label(b.label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill));
        }
    }

    for s in &panel.series {
        let st = s.style;
        let shape = ShapeStyle::from(rgb(st.color)).stroke_width(st.width);
        let runs = visible_runs(s, xr, yr, panel.x_log, panel.y_log);
        let mut labelled = false;
        for run in runs {
            let ann = match st.kind {
                LineKind::Solid => chart
                    .draw_series(LineSeries::new(run, shape))
                    .map_err(derr)?,
                LineKind::Dashed => chart
                    .draw_series(DashedLineSeries::new(run, 8, 5, shape))
                    .map_err(derr)?,
                LineKind::Points => chart
                    .draw_series(
                        run.into_iter()
                            .map(|p| Circle::new(p, st.width, rgb(st.color).filled())),
                    )
                    .map_err(derr)?,
            };
            if !labelled && !s.label.is_empty() {
                labelled = true;
                legend = true;
                ann.label(s.label.as_str());
                match st.kind {
                    LineKind::Solid => {
                        ann.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], shape)
                        });
                    }
                    LineKind::Dashed => {
                        ann.legend(move |(x, y)| {
                            EmptyElement::at((x, y))
                                + PathElement::new(vec![(0, 0), (8, 0)], shape)
                                + PathElement::new(vec![(12, 0), (20, 0)], shape)
                        });
                    }
                    LineKind::Points => {
                        ann.legend(move |(x, y)| {
                            Circle::new((x + 10, y), st.width + 1, rgb(st.color).filled())
                        });
                    }
                }
            }
        }
    }

    for a in &panel.annotations {
        if usable(a.x, panel.x_log)
            && usable(a.y, panel.y_log)
            && a.x >= x0
            && a.x <= x1
            && a.y >= y0
            && a.y <= y1
        {
            chart
                .draw_series(std::iter::once(Text::new(
                    a.text.clone(),
                    (a.x, a.y),
                    ("sans-serif", 14).into_font().color(&RGBColor(60, 60, 60)),
                )))
                .map_err(derr)?;
        }
    }

    if legend {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0, 0, 0).mix(0.4))
            .position(legend_position(panel.legend))
            .draw()
            .map_err(derr)?;
    }
    Ok(())
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    fn demo() -> Vec<Panel> {
        let xs: Vec<f64> = (1..200).map(|i| i as f64 * 0.01).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 1e-6 / (x * x)).collect();
        let psd = Panel {
            title: "PSD".into(),
            x_label: "n (cycles/m)".into(),
            y_label: "G_d (m³)".into(),
            x_log: true,
            y_log: true,
            series: vec![
                Series::line("left", xs.clone(), ys.clone(), PALETTE[0]),
                Series::dashed(
                    "fit",
                    xs.clone(),
                    ys.iter().map(|y| y * 2.0).collect(),
                    PALETTE[1],
                ),
            ],
            bands: vec![Band {
                label: "class A".into(),
                xs: xs.clone(),
                lo: ys.iter().map(|y| y * 0.5).collect(),
                hi: ys.iter().map(|y| y * 1e9).collect(),
                color: GREY,
                opacity: 0.2,
            }],
            annotations: vec![Annotation {
                x: 0.1,
                y: 1e-4,
                text: "A".into(),
            }],
            ..Panel::default()
        };
        let lin = Panel {
            title: "coherence".into(),
            x_label: "n (cycles/m)".into(),
            y_label: "γ² (-)".into(),
            x_log: true,
            y_range: Some((0.0, 1.05)),
            series: vec![Series {
                label: "points".into(),
                xs: xs.clone(),
                ys: xs.iter().map(|x| (-x).exp()).collect(),
                style: Style::points(PALETTE[2]),
            }],
            ..Panel::default()
        };
        vec![psd, lin]
    }

    #[test]
    fn svg_has_text_and_legend() {
        let svg = render_svg(&demo(), (2, 1), (800, 900)).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("left") && svg.contains("class A") && svg.contains("cycles/m"));
    }

    #[test]
    fn png_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        render(&p, &demo(), (1, 2), (1000, 400)).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn empty_and_degenerate_panels_render() {
        let panels = vec![
            Panel {
                x_log: true,
                y_log: true,
                ..Panel::default()
            },
            Panel {
                series: vec![Series::line(
                    "flat",
                    vec![1.0, 1.0],
                    vec![f64::NAN, 2.0],
                    PALETTE[0],
                )],
                ..Panel::default()
            },
        ];
        render_svg(&panels, (1, 2), (600, 300)).unwrap();
        assert!(render_svg(&panels, (1, 1), (600, 300)).is_err());
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(0.01), "0.01");
        assert_eq!(tick_label(1e-6), "1e-6");
        assert_eq!(tick_label(2.5e-7), "2.5e-7");
        assert_eq!(tick_label(100.0), "100");
        assert_eq!(tick_label(0.0), "0");
    }
}
