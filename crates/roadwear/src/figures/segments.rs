//! `segments.svg`: a strip chart of a run's segments along the road (MODEL.md
//! 7.3): IRI of both tracks, crossfall, and the normalized 95th percentile of
//! each wheel path, each per segment as steps over chainage.

use super::{PALETTE, Panel, Series, padded_range};
use crate::segments::Segment;

/// `(xs, ys)` of a step line: `value(s)` held over each segment (a NaN, which
/// breaks the line, where it is absent).
fn steps(segments: &[Segment], value: impl Fn(&Segment) -> Option<f64>) -> (Vec<f64>, Vec<f64>) {
    let mut xs = Vec::with_capacity(2 * segments.len());
    let mut ys = Vec::with_capacity(2 * segments.len());
    for s in segments {
        let v = value(s).unwrap_or(f64::NAN);
        xs.extend([s.from_m, s.to_m]);
        ys.extend([v, v]);
    }
    (xs, ys)
}

/// The panels of `segments.svg`/`.png`, top to bottom: IRI left/right, crossfall,
/// p95 left/right, on a shared chainage axis.
pub fn panels(segments: &[Segment]) -> Vec<Panel> {
    let x_range = match (segments.first(), segments.last()) {
        (Some(a), Some(b)) if b.to_m > a.from_m => Some((a.from_m, b.to_m)),
        _ => None,
    };
    let (left, right) = (PALETTE[0], PALETTE[3]);
    let pair = |title: &str,
                y_label: &str,
                l: &dyn Fn(&Segment) -> Option<f64>,
                r: &dyn Fn(&Segment) -> Option<f64>| {
        let (lx, ly) = steps(segments, l);
        let (rx, ry) = steps(segments, r);
        Panel {
            title: title.into(),
            x_label: "chainage (m)".into(),
            y_label: y_label.into(),
            x_range,
            y_range: padded_range(ly.iter().chain(&ry).copied(), 0.1, 0.4),
            series: vec![
                Series::line("left", lx, ly, left),
                Series::line("right", rx, ry, right),
            ],
            ..Panel::default()
        }
    };
    let (cx, cy) = steps(segments, |s| Some(s.crossfall_pct_mean));
    vec![
        pair(
            "IRI per segment",
            "IRI (m/km)",
            &|s| s.iri_m_per_km[0],
            &|s| s.iri_m_per_km[1],
        ),
        Panel {
            title: "Crossfall per segment (positive: falls to the left)".into(),
            x_label: "chainage (m)".into(),
            y_label: "crossfall (%)".into(),
            x_range,
            y_range: padded_range(cy.iter().copied(), 0.1, 0.1),
            series: vec![Series::line("", cx, cy, PALETTE[2])],
            ..Panel::default()
        },
        pair(
            "95th percentile of Σ P^n per wheel path / static at 0 % crossfall",
            "p95 / static (-)",
            &|s| Some(s.p95_norm[0]),
            &|s| Some(s.p95_norm[1]),
        ),
    ]
}

/// The strip map of a network section (`roadwear network`): IRI left/right and
/// crossfall per segment (from `segments`, any one vehicle's: the road is the same),
/// then the fleet's dynamic ESALs per day of each wheel path.
pub fn section_panels(segments: &[Segment], fleet: &[crate::network::FleetSegment]) -> Vec<Panel> {
    let mut panels = panels(segments);
    panels.pop();
    let x_range = panels.first().and_then(|p| p.x_range);
    let mut series = Vec::new();
    let mut all = Vec::new();
    for (side, (name, color)) in [("left", PALETTE[0]), ("right", PALETTE[3])]
        .into_iter()
        .enumerate()
    {
        let mut xs = Vec::with_capacity(2 * fleet.len());
        let mut ys = Vec::with_capacity(2 * fleet.len());
        for f in fleet {
            xs.extend([f.from_m, f.to_m]);
            ys.extend([f.esal_per_day[side]; 2]);
        }
        all.extend(ys.iter().copied());
        series.push(Series::line(name, xs, ys, color));
    }
    panels.push(Panel {
        title: "The fleet's dynamic ESALs per day per wheel path".into(),
        x_label: "chainage (m)".into(),
        y_label: "ESALs per day".into(),
        x_range,
        y_range: padded_range(all.into_iter(), 0.1, 0.4),
        series,
        ..Panel::default()
    });
    panels
}
