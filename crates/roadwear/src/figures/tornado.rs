//! A sensitivity study's charts: the OAT tornado (one horizontal bar pair per
//! factor, the output at its low and at its high value around the baseline,
//! largest effect on top) and the Morris charts (μ* against the number of
//! trajectories, for the convergence; σ against μ*).

use super::{Annotation, Band, GREY, LegendPos, PALETTE, Panel, Series, padded_range};

/// One factor's bar pair: the output at the factor's low and high values.
#[derive(Debug, Clone, PartialEq)]
pub struct TornadoBar {
    /// The factor (a y tick label).
    pub name: String,
    /// Output with the factor at its low value.
    pub y_low: f64,
    /// Output with the factor at its high value.
    pub y_high: f64,
}

/// Half the height of a bar, in category units.
const HALF_BAR: f64 = 0.35;

/// The tornado of `bars` (first = largest effect, drawn on top) around the
/// baseline output `y_base`; `output` is the x-axis label with its unit.
pub fn tornado(title: &str, output: &str, y_base: f64, bars: &[TornadoBar]) -> Panel {
    let n = bars.len();
    let mut bands = Vec::new();
    for (rank, b) in bars.iter().enumerate() {
        let y = (n - 1 - rank) as f64;
        for (k, (value, label)) in [
            (b.y_low, "factor at its low value"),
            (b.y_high, "factor at its high value"),
        ]
        .into_iter()
        .enumerate()
        {
            let (x0, x1) = if value < y_base {
                (value, y_base)
            } else {
                (y_base, value)
            };
            bands.push(Band {
                label: if rank == 0 {
                    label.to_string()
                } else {
                    String::new()
                },
                xs: vec![x0, x1],
                lo: vec![y - HALF_BAR; 2],
                hi: vec![y + HALF_BAR; 2],
                color: PALETTE[k],
                opacity: 0.85,
            });
        }
    }
    let top = n.max(1) as f64 - 0.4;
    let xs = bars
        .iter()
        .flat_map(|b| [b.y_low, b.y_high])
        .chain(std::iter::once(y_base));
    Panel {
        title: title.to_string(),
        x_label: output.to_string(),
        y_label: String::new(),
        x_range: padded_range(xs, 0.08, 0.08),
        y_range: Some((-0.6, top + 0.2)),
        series: vec![Series::dashed(
            format!("baseline {}", crate::fmt::fmt_f64(round4(y_base))),
            vec![y_base, y_base],
            vec![-0.6, top],
            GREY,
        )],
        bands,
        y_categories: bars.iter().rev().map(|b| b.name.clone()).collect(),
        // The smallest bars are at the bottom.
        legend: LegendPos::LowerRight,
        ..Panel::default()
    }
}

/// `x` to 4 significant digits, for a legend.
fn round4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let m = 10f64.powi(3 - x.abs().log10().floor() as i32);
    (x * m).round() / m
}

/// μ* against the number of trajectories `counts`, one line per factor in
/// `names` (`mu_star[c][f]`: count `c`, factor `f`): the convergence of the ranking.
pub fn morris_convergence(
    title: &str,
    output: &str,
    names: &[String],
    counts: &[usize],
    mu_star: &[Vec<f64>],
) -> Panel {
    let xs: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
    let series = names
        .iter()
        .enumerate()
        .flat_map(|(f, name)| {
            let ys: Vec<f64> = mu_star.iter().map(|m| m[f]).collect();
            let color = PALETTE[f % PALETTE.len()];
            [
                Series::line(name.clone(), xs.clone(), ys.clone(), color),
                Series {
                    style: super::Style::points(color),
                    ..Series::line("", xs.clone(), ys, color)
                },
            ]
        })
        .collect();
    Panel {
        title: title.to_string(),
        x_label: "Morris trajectories r".into(),
        y_label: format!("μ* of {output}"),
        series,
        legend: LegendPos::UpperRight,
        ..Panel::default()
    }
}

/// σ against μ* of each factor, labelled: near the origin, negligible; along
/// the diagonal, nonlinear or interacting.
pub fn morris_scatter(
    title: &str,
    output: &str,
    names: &[String],
    mu_star: &[f64],
    sigma: &[f64],
) -> Panel {
    Panel {
        title: title.to_string(),
        x_label: format!("μ* of {output}"),
        y_label: format!("σ of {output}"),
        series: vec![Series {
            style: super::Style::points(PALETTE[0]),
            ..Series::line("", mu_star.to_vec(), sigma.to_vec(), PALETTE[0])
        }],
        x_range: padded_range(mu_star.iter().copied().chain([0.0]), 0.05, 0.3),
        y_range: padded_range(sigma.iter().copied().chain([0.0]), 0.05, 0.1),
        annotations: names
            .iter()
            .zip(mu_star.iter().zip(sigma))
            .map(|(n, (&x, &y))| Annotation {
                x,
                y,
                text: n.clone(),
            })
            .collect(),
        ..Panel::default()
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn bars_run_from_the_baseline_largest_on_top() {
        let bars = [
            TornadoBar {
                name: "big".into(),
                y_low: 5.0,
                y_high: 15.0,
            },
            TornadoBar {
                name: "small".into(),
                y_low: 11.0,
                y_high: 9.0,
            },
        ];
        let p = tornado("t", "y (%)", 10.0, &bars);
        assert_eq!(p.y_categories, ["small", "big"]);
        // big's low bar: from 5 to the baseline at y = 1
        assert_eq!(p.bands[0].xs, [5.0, 10.0]);
        assert_eq!(p.bands[0].lo, [0.65, 0.65]);
        assert_eq!(p.bands[3].xs, [9.0, 10.0]);
        assert_eq!(p.series[0].xs, [10.0, 10.0]);
        assert_eq!(round4(0.123456), 0.1235);
    }
}
