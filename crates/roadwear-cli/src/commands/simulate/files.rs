//! `forces.csv` and `segments.csv`: their preambles (the inputs) and their columns.

use roadwear_io::table::{self, TableWriter};

use super::*;
use crate::formats::fmt_f64;

/// Names of the wheel paths in `forces.csv`, in the order of the aggregates.
pub const PATH_NAMES: [&str; 2] = ["left", "right"];

/// Write the `forces` table with `w`, row by row (a 500 km road has 10⁷ rows: no whole-file string).
pub fn write_forces(
    w: &mut dyn TableWriter,
    o: &Outcome,
    args_line: &[String],
) -> std::io::Result<()> {
    let p = fmt_f64(o.criteria.power);
    let run = &o.run;
    let mut preamble = vec![format!(
        "roadwear {} simulate: tyre normal forces at the stations (MODEL.md 4)",
        env!("CARGO_PKG_VERSION")
    )];
    preamble.extend_from_slice(args_line);
    preamble.push(format!(
        "columns: distance_m (m); tyre normal forces (N) {}; aggregate_{{left,right}}_n{p} = sum over the axles of P^{p} per wheel path (N^{p})",
        wheel_words(&run.wheel_names)
    ));
    let forces: Vec<&[f64]> = run.force_n.iter().map(|f| f.as_slice()).collect();
    let aggregates: Vec<&[f64]> = o.aggregate.iter().map(|a| a.as_slice()).collect();
    let names: Vec<&str> = run.wheel_names.iter().map(String::as_str).collect();
    table::forces::write(
        w,
        &preamble,
        (&names, &forces),
        (&PATH_NAMES, &aggregates),
        &run.distance_m,
        o.criteria.power,
    )
}

/// The preamble's words for the force columns: `front/rear left/right` for the
/// paper's truck (as before), else the axles in order (a dual pair is one wheel).
fn wheel_words(wheels: &[String]) -> String {
    let axles: Vec<&str> = wheels
        .iter()
        .step_by(2)
        .map(|w| w.strip_suffix("_left").unwrap_or(w))
        .collect();
    if axles == ["front", "rear"] {
        "front/rear left/right".into()
    } else {
        format!(
            "per wheel, {} left/right (a dual pair together)",
            axles.join("/")
        )
    }
}

/// The inputs as `key: value` lines for the CSV header.
pub(super) fn input_lines(summary: &Summary) -> Vec<String> {
    let i = &summary.inputs;
    let road = match &i.road {
        RoadSource::File(f) => format!("road: {f}"),
        RoadSource::Generated(g) => format!(
            "road: generated ISO 8608 dual track, IRI {} m/km (left track over the section), seed {}, lead-in {} m, length {} m, tail {} m, dx {} m, w {}, tracks {} m apart, {} coherence",
            fmt_f64(g.iri_m_per_km),
            g.seed,
            fmt_f64(g.lead_in_m),
            fmt_f64(g.length_m),
            fmt_f64(g.tail_m),
            fmt_f64(g.dx_m),
            fmt_f64(g.waviness),
            fmt_f64(g.track_width_m),
            g.coherence
        ),
    };
    vec![
        road,
        format!("vehicle: {}", i.vehicle),
        format!("speed_kmh: {}", fmt_f64(i.speed_kmh)),
        match &i.geometry {
            None => format!(
                "crossfall_pct: {} (positive: the road falls to the left)",
                fmt_f64(i.crossfall_pct)
            ),
            Some(g) => format!(
                "crossfall_pct: {} mean over the stations (positive: the road falls to the left); geometry along the road from {g}",
                fmt_f64(i.crossfall_pct)
            ),
        },
        format!("power: {}", fmt_f64(i.power)),
        format!(
            "section_m: {} {}",
            fmt_f64(i.section_m[0]),
            fmt_f64(i.section_m[1])
        ),
        format!("dx_m: {}", fmt_f64(i.dx_m)),
        format!("stations: {}", i.stations),
    ]
}

/// Write the `segments` table with `w` (MODEL.md 7.3): the inputs, the segment
/// length and which segment is short in the preamble, then a row per segment.
pub fn write_segments(
    w: &mut dyn TableWriter,
    o: &Outcome,
    segments: &[roadwear::segments::Segment],
    segment_m: f64,
    args_line: &[String],
) -> std::io::Result<()> {
    let p = fmt_f64(o.criteria.power);
    let dx_m = o.summary.inputs.dx_m;
    let mut preamble = vec![format!(
        "roadwear {} simulate: results per segment of the section (MODEL.md 7.3)",
        env!("CARGO_PKG_VERSION")
    )];
    preamble.extend_from_slice(args_line);
    preamble.push(format!("segment_m: {}", fmt_f64(segment_m)));
    let short: Vec<String> = segments
        .iter()
        .filter(|s| s.short)
        .map(|s| {
            // For people: to the decimals the road's spacing needs (0.3 m data: one).
            let m = |x: f64| roadwear::fmt::human_m(x, dx_m);
            format!(
                "{}–{} m ({} m)",
                m(s.from_m),
                m(s.to_m),
                m(s.to_m - s.from_m)
            )
        })
        .collect();
    preamble.push(format!(
        "segments: {}; short (the last, shorter than segment_m): {}",
        segments.len(),
        if short.is_empty() {
            "none".to_string()
        } else {
            short.join(", ")
        }
    ));
    preamble.push(format!(
        "columns: from_m, to_m (m, chainage; a station on a boundary is in the segment starting there, the last station in the last segment); IRI per track (m/km, one continuous filter over the section; empty where the segment holds no IRI step); mean crossfall (%) and curvature (1/m); p95 and mean of A = sum over the axles of P^{p} per wheel path over the segment's stations / the path's static aggregate at 0 % crossfall; L-R difference of the p95s (%) and their ratio L/R; DAFC; dynamic ESALs per pass, mean of sum (P/{} N)^{p}",
        fmt_f64(roadwear::segments::P_STD_N)
    ));
    table::segments::write(w, &preamble, segments)
}
