//! Per-segment results of one run (MODEL.md 7.3): the stations of the evaluated
//! section in consecutive segments of length `S`, and per segment and wheel path
//! the criteria of section 4, the dynamic ESALs per pass and the IRI.
//!
//! Segments: segment `s` starts at `from + s·S` (the section's first station
//! plus whole segments); a station on a boundary belongs to the segment that
//! starts there, the section's last station to the last segment (so a section of
//! exactly `m·S` has `m` segments, not `m` and a one-station one). The last
//! segment may be shorter than `S`: it is flagged [`Segment::short`] when it
//! spans less than `S − dx/2`. Stations are assigned by
//! `floor(k·dx/S + 10⁻⁹)`, the rule of [`crate::road::iri::iri_report`], so
//! the segment IRIs are that function's wherever their boundaries meet.
//!
//! The vehicle runs continuously across segments (one run, cut afterwards) and
//! the segment IRIs come from one continuous golden-car filter over the whole
//! section ([`crate::road::iri::iri_segments`]).

use std::ops::Range;

use serde::Serialize;

use crate::damage::{aggregate, load_equivalency};
use crate::road::{Geometry, Profile, iri};
use crate::sim::{Run, RunConfig};
use crate::stats::{LaneSum, mean_std, percentile_with_moments};
use crate::vehicle::Model;
use crate::{Error, Result};

/// Default segment length, m (MODEL.md 7.3).
pub const SEGMENT_M: f64 = 100.0;
/// Default standard wheel load of the ESALs, N (40 kN per wheel: an 80 kN
/// standard axle; MODEL.md 7.3).
pub const P_STD_N: f64 = 40_000.0;

/// How a section is cut and what the ESALs are counted against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentSpec {
    /// Segment length `S`, m (default [`SEGMENT_M`]); at least the station spacing.
    pub segment_m: f64,
    /// Standard wheel load `P_std` of the ESALs, N (default [`P_STD_N`]).
    pub p_std_n: f64,
}

impl Default for SegmentSpec {
    fn default() -> Self {
        SegmentSpec {
            segment_m: SEGMENT_M,
            p_std_n: P_STD_N,
        }
    }
}

/// The results of one segment. Pairs are `[left, right]` wheel paths.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segment {
    /// Start of the segment, m (chainage): the section's start plus whole segments.
    pub from_m: f64,
    /// End of the segment, m: the next one's start, or the section's last station.
    pub to_m: f64,
    /// The last segment, shorter than `S` (by more than half a station spacing).
    pub short: bool,
    /// The stations it holds (indices into the run's station series).
    #[serde(skip)]
    pub stations: Range<usize>,
    /// IRI of the left and right tracks over the segment from one continuous filter
    /// over the section, m/km (`None`: the segment holds no IRI step, the last
    /// 0.25 m of the section, or the section is too short for the filter).
    pub iri_m_per_km: [Option<f64>; 2],
    /// Mean crossfall over the segment's stations, %.
    pub crossfall_pct_mean: f64,
    /// Mean horizontal curvature over the segment's stations, 1/m (positive: to the left).
    pub curvature_1_per_m_mean: f64,
    /// 95th percentile of `A_k` over the segment's stations / the path's static
    /// aggregate at zero crossfall.
    pub p95_norm: [f64; 2],
    /// Mean of `A_k` over the segment's stations / the path's static aggregate at
    /// zero crossfall.
    pub mean_norm: [f64; 2],
    /// `100·(A95_L − A95_R)/((A95_L + A95_R)/2)`, % (MODEL.md 4).
    pub lr_difference_pct: f64,
    /// `A95_L / A95_R`.
    pub lr_ratio: f64,
    /// DAFC `1 + 1.65·σ_A/m_A` over the segment, `m_A` the path's static aggregate
    /// at the run's crossfall (where the geometry varies: at the mean `g_n`, `g_l`
    /// over the segment's stations, MODEL.md 7.2).
    pub dafc: [f64; 2],
    /// Dynamic ESALs per pass, `mean_k Σ_j (P_jk/P_std)^n`.
    pub esal: [f64; 2],
}

impl Segment {
    /// Every number with its name, in the order of `segments.csv` (the IRIs are
    /// left out: they may be absent).
    pub fn values(&self) -> [(&'static str, f64); 14] {
        [
            ("from_m", self.from_m),
            ("to_m", self.to_m),
            ("crossfall_pct_mean", self.crossfall_pct_mean),
            ("curvature_1_per_m_mean", self.curvature_1_per_m_mean),
            ("p95_norm_left", self.p95_norm[0]),
            ("p95_norm_right", self.p95_norm[1]),
            ("mean_norm_left", self.mean_norm[0]),
            ("mean_norm_right", self.mean_norm[1]),
            ("lr_difference_pct", self.lr_difference_pct),
            ("lr_ratio", self.lr_ratio),
            ("dafc_left", self.dafc[0]),
            ("dafc_right", self.dafc[1]),
            ("esal_left", self.esal[0]),
            ("esal_right", self.esal[1]),
        ]
    }
}

/// The station ranges of consecutive segments of `segment_m` over `n_stations`
/// stations `dx_m` apart (MODEL.md 7.3; see the module docs for the rule).
pub fn station_segments(n_stations: usize, dx_m: f64, segment_m: f64) -> Result<Vec<Range<usize>>> {
    if !(dx_m.is_finite() && dx_m > 0.0) {
        return Err(Error::param("dx_m", dx_m, "a station spacing > 0 m"));
    }
    if !(segment_m.is_finite() && segment_m >= dx_m) {
        return Err(Error::param(
            "segment_m",
            segment_m,
            &format!("a finite segment length of at least the station spacing, {dx_m} m"),
        ));
    }
    if n_stations < 2 {
        return Err(Error::param("section", n_stations, "at least two stations"));
    }
    let ratio = dx_m / segment_m;
    let seg_of = |k: usize| (k as f64 * ratio + 1e-9).floor() as usize;
    let mut out: Vec<Range<usize>> = Vec::new();
    let mut start = 0;
    // Segment by segment: `seg_of` never decreases, so the next segment's first
    // station is found from its estimate by a few steps of the rule itself (the
    // same ranges as testing every station, in time per segment).
    while start + 1 < n_stations {
        let cur = seg_of(start);
        let guess = (((cur + 1) as f64 - 1e-9) / ratio).ceil().max(0.0) as usize;
        let mut k = guess.clamp(start + 1, n_stations);
        while k > start + 1 && seg_of(k - 1) != cur {
            k -= 1;
        }
        while k < n_stations && seg_of(k) == cur {
            k += 1;
        }
        if k >= n_stations {
            break;
        }
        out.push(start..k);
        start = k;
    }
    if start == n_stations - 1 && !out.is_empty() {
        // The last station alone on a boundary: it belongs to the last segment.
        if let Some(last) = out.last_mut() {
            last.end = n_stations;
        }
    } else {
        out.push(start..n_stations);
    }
    Ok(out)
}

/// The segments of `run` (stations of `config` on `road`, the profile driven or
/// the one it was cut from: the same chainage) at constant crossfall
/// `crossfall_pct`, force exponent `power`, normalized by the static wheel loads at
/// zero crossfall `static_zero_n` (FL, FR, RL, RR, …).
///
/// Any non-finite number is an error, never a value.
pub fn segments(
    run: &Run,
    road: &Profile,
    config: &RunConfig,
    crossfall_pct: f64,
    static_zero_n: &[f64],
    power: f64,
    spec: &SegmentSpec,
) -> Result<Vec<Segment>> {
    let along = Along::Constant {
        crossfall_pct,
        curvature_1_per_m: 0.0,
    };
    segments_on(run, road, config, &along, static_zero_n, power, spec)
}

/// The road's geometry as the segments see it (MODEL.md 7.2).
#[derive(Debug, Clone, Copy)]
pub enum Along<'a> {
    /// One crossfall and curvature everywhere: the run's static loads hold throughout.
    Constant {
        /// Crossfall, %.
        crossfall_pct: f64,
        /// Curvature, 1/m.
        curvature_1_per_m: f64,
    },
    /// Geometry varying along the road; each segment's DAFC takes the static loads
    /// of `model`'s vehicle at the mean specific force over its stations.
    Varying {
        /// The geometry, in the road's chainage.
        geometry: &'a Geometry,
        /// The run's model (its vehicle and zero-crossfall loads).
        model: &'a Model,
        /// Speed, m/s (the curves' `V²κ`).
        speed_mps: f64,
    },
}

/// [`segments`] on a road whose geometry is `along`.
pub fn segments_on(
    run: &Run,
    road: &Profile,
    config: &RunConfig,
    along: &Along<'_>,
    static_zero_n: &[f64],
    power: f64,
    spec: &SegmentSpec,
) -> Result<Vec<Segment>> {
    segments_sharing(
        run,
        road,
        config,
        along,
        static_zero_n,
        power,
        spec,
        &mut None,
    )
}

/// The segments' IRIs, left and right: the road's alone, so one section's
/// vehicles share them ([`segments_sharing`]).
pub(crate) type SegmentIri = [Vec<Option<f64>>; 2];

/// The road's IRIs over the stations of `config`, left and right: the whole
/// section's (the bits of [`crate::evaluate`]'s) and its segments' of `segment_m`
/// (those of [`segments_on`]), from one pass of the golden car.
pub(crate) fn road_iris(
    road: &Profile,
    config: &RunConfig,
    segment_m: f64,
) -> Result<([Option<f64>; 2], SegmentIri)> {
    let dx = config.station_dx_m;
    let ranges = station_segments(config.station_count(), dx, segment_m)?;
    let (i0, i1) = road.index_range(config.section_m.0, config.section_m.1)?;
    let firsts: Vec<usize> = ranges.iter().map(|r| r.start).collect();
    Ok(iris_over(road, (i0, i1), dx, &firsts))
}

/// The IRIs of samples `i0..=i1` of `road`'s two tracks: whole, and per segment
/// starting at `firsts` (relative to `i0`); `None` where the filter cannot run.
fn iris_over(
    road: &Profile,
    (i0, i1): (usize, usize),
    dx_m: f64,
    firsts: &[usize],
) -> ([Option<f64>; 2], SegmentIri) {
    let (whole, segments) = iri::iri_whole_and_segments_pair(
        &road.left()[i0..=i1],
        &road.right()[i0..=i1],
        dx_m,
        firsts,
    );
    (
        whole.map(Result::ok),
        segments.map(|r| r.unwrap_or_else(|_| vec![None; firsts.len()])),
    )
}

/// [`segments_on`] with the segments' IRIs taken from `iri` when it holds them
/// (computed there otherwise): another vehicle's run over the same stations.
#[allow(clippy::too_many_arguments)]
pub(crate) fn segments_sharing(
    run: &Run,
    road: &Profile,
    config: &RunConfig,
    along: &Along<'_>,
    static_zero_n: &[f64],
    power: f64,
    spec: &SegmentSpec,
    iri: &mut Option<SegmentIri>,
) -> Result<Vec<Segment>> {
    if !(power.is_finite() && power > 0.0) {
        return Err(Error::param("power", power, "a force exponent > 0"));
    }
    if !(spec.p_std_n.is_finite() && spec.p_std_n > 0.0) {
        return Err(Error::param(
            "p_std_n",
            spec.p_std_n,
            "a standard wheel load > 0 N",
        ));
    }
    let nw = run.force_n.len();
    if nw < 2 || !nw.is_multiple_of(2) || static_zero_n.len() != nw {
        return Err(Error::param(
            "static_zero_n",
            format!("{} loads for {nw} wheels", static_zero_n.len()),
            "two wheels per axle, a static load for each",
        ));
    }
    let n = run.distance_m.len();
    let dx = config.station_dx_m;
    let ranges = station_segments(n, dx, spec.segment_m)?;
    // The section's samples on the road: the stations are those samples.
    let (i0, i1) = road.index_range(config.section_m.0, config.section_m.1)?;
    if i1 + 1 - i0 != n || (road.dx_m - dx).abs() > 1e-9 * dx {
        return Err(Error::param(
            "road",
            format!("{} samples at {} m", i1 + 1 - i0, road.dx_m),
            &format!("the {n} stations at {dx} m of the run"),
        ));
    }
    let firsts: Vec<usize> = ranges.iter().map(|r| r.start).collect();
    let [iri_left, iri_right] = iri.get_or_insert_with(|| iris_over(road, (i0, i1), dx, &firsts).1);
    if iri_left.len() != ranges.len() {
        return Err(Error::param(
            "iri",
            iri_left.len(),
            &format!("the IRIs of the {} segments", ranges.len()),
        ));
    }

    let zero = [
        static_path(static_zero_n, 0, power),
        static_path(static_zero_n, 1, power),
    ];
    let at_crossfall = [
        static_path(&run.static_loads_n, 0, power),
        static_path(&run.static_loads_n, 1, power),
    ];
    let cut = Cut {
        from0_m: config.section_m.0,
        last_m: run.distance_m[n - 1],
        count: ranges.len(),
        dx_m: dx,
        power,
        spec: *spec,
        zero,
        at_crossfall,
    };
    ranges
        .into_iter()
        .enumerate()
        .map(|(s, r)| {
            let forces: Vec<&[f64]> = run.force_n.iter().map(|f| &f[r.clone()]).collect();
            cut.segment(
                s,
                r.clone(),
                &forces,
                &run.distance_m[r],
                [iri_left[s], iri_right[s]],
                along,
                None,
            )
        })
        .collect()
}

/// The static aggregate `Σ_j P_j^n` of one wheel path (0 left, 1 right) of wheel loads `loads`.
pub(crate) fn static_path(loads: &[f64], side: usize, power: f64) -> f64 {
    let per_axle: Vec<&[f64]> = loads
        .iter()
        .skip(side)
        .step_by(2)
        .map(std::slice::from_ref)
        .collect();
    aggregate(&per_axle, power)[0]
}

/// How a section is cut, and what every segment is normalized by.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cut {
    /// The section's first station, m.
    pub from0_m: f64,
    /// Its last station, m.
    pub last_m: f64,
    /// Number of segments.
    pub count: usize,
    /// Station spacing, m.
    pub dx_m: f64,
    /// Force exponent.
    pub power: f64,
    /// Segment length and standard load.
    pub spec: SegmentSpec,
    /// Static aggregates at zero crossfall, left and right.
    pub zero: [f64; 2],
    /// Static aggregates of the run's constant geometry, left and right.
    pub at_crossfall: [f64; 2],
}

impl Cut {
    /// Segment `s` of stations `r` from its wheel forces `forces` (per wheel, the
    /// segment's stations only) at distances `xs`, with its IRIs: the same numbers
    /// whether the run was held whole or streamed. `tails` (a streamed section's)
    /// take the segment's left and right aggregates for the whole section's p95s.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn segment(
        &self,
        s: usize,
        r: Range<usize>,
        forces: &[&[f64]],
        xs: &[f64],
        iri_m_per_km: [Option<f64>; 2],
        along: &Along<'_>,
        mut tails: Option<&mut [crate::stats::TailPercentile; 2]>,
    ) -> Result<Segment> {
        let (power, spec) = (self.power, &self.spec);
        let from_m = self.from0_m + s as f64 * spec.segment_m;
        let last = s + 1 == self.count;
        let to_m = if last {
            self.last_m
        } else {
            self.from0_m + (s + 1) as f64 * spec.segment_m
        };
        let sides: [Vec<&[f64]>; 2] =
            std::array::from_fn(|side| forces.iter().skip(side).step_by(2).copied().collect());
        let (crossfall_pct_mean, curvature_1_per_m_mean, statics) = match *along {
            Along::Constant {
                crossfall_pct,
                curvature_1_per_m,
            } => (crossfall_pct, curvature_1_per_m, self.at_crossfall),
            Along::Varying {
                geometry,
                model,
                speed_mps,
            } => {
                let (c, k) = geometry.mean_at(xs);
                let (gn, gl) = crate::sim::mean_specific_force(geometry, speed_mps, xs);
                let loads = model.static_wheel_loads_at_n(gn, gl)?;
                (
                    c,
                    k,
                    [static_path(&loads, 0, power), static_path(&loads, 1, power)],
                )
            }
        };
        let mut p95 = [0.0; 2];
        let mut mean_norm = [0.0; 2];
        let mut dafc = [0.0; 2];
        let mut esal = [0.0; 2];
        // Per station `Σ_j (P_j/P_std)^n`, axle by axle over the segment (it
        // vectorizes; the sums in axle order as a per-station fold would add).
        let mut esal_k = vec![0.0; xs.len()];
        for side in 0..2 {
            let mut a = aggregate(&sides[side], power);
            // A streamed section's whole-section percentile takes them too.
            if let Some(t) = tails.as_deref_mut() {
                t[side].extend(&a);
            }
            let (m, sd) = mean_std(&a);
            p95[side] = percentile_with_moments(&mut a, 95.0, m, sd);
            mean_norm[side] = m / self.zero[side];
            dafc[side] = 1.0 + 1.65 * sd / statics[side];
            esal_k.fill(0.0);
            let p_std = spec.p_std_n;
            for f in &sides[side] {
                if power == 4.0 {
                    for (e, &p) in esal_k.iter_mut().zip(f.iter()) {
                        let r = p / p_std;
                        let r2 = r * r;
                        *e += r2 * r2;
                    }
                } else {
                    for (e, &p) in esal_k.iter_mut().zip(f.iter()) {
                        *e += load_equivalency(p, p_std, power);
                    }
                }
            }
            let mut sum = LaneSum::default();
            sum.extend(&esal_k);
            esal[side] = sum.total() / esal_k.len() as f64;
        }
        let zero = self.zero;
        let seg = Segment {
            from_m,
            to_m,
            short: last && to_m - from_m < spec.segment_m - 0.5 * self.dx_m,
            stations: r,
            iri_m_per_km,
            crossfall_pct_mean,
            curvature_1_per_m_mean,
            p95_norm: [p95[0] / zero[0], p95[1] / zero[1]],
            mean_norm,
            lr_difference_pct: 100.0 * (p95[0] - p95[1]) / (0.5 * (p95[0] + p95[1])),
            lr_ratio: p95[0] / p95[1],
            dafc,
            esal,
        };
        match seg.values().into_iter().find(|(_, v)| !v.is_finite()) {
            None => Ok(seg),
            Some((name, v)) => Err(Error::run_failed(format!(
                "segment {from_m}–{to_m} m: `{name}` came out as {v} (forces too large for the power {power}, or every tyre off the road)"
            ))),
        }
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn boundaries_by_hand() {
        // 11 stations 1 m apart (0..=10 m), S = 3 m: [0,3) [3,6) [6,9) [9,10], the
        // station at 3 m in the second segment, the last segment short.
        let r = station_segments(11, 1.0, 3.0).unwrap();
        assert_eq!(r, vec![0..3, 3..6, 6..9, 9..11]);
        // 10 m in 5 m segments: the station at 10 m joins the second one.
        assert_eq!(station_segments(11, 1.0, 5.0).unwrap(), vec![0..5, 5..11]);
        // Longer than the section: one segment.
        assert_eq!(station_segments(11, 1.0, 50.0).unwrap(), vec![0..11]);
        assert!(station_segments(11, 1.0, 0.5).is_err());
        assert!(station_segments(11, 1.0, f64::NAN).is_err());
    }

    #[test]
    fn boundaries_are_the_rule_applied_at_every_station() {
        // The rule itself, station by station: station k is in segment
        // floor(k·dx/S + 1e-9); a last station alone joins the segment before.
        let brute = |n: usize, dx: f64, seg: f64| {
            let of = |k: usize| (k as f64 * (dx / seg) + 1e-9).floor() as usize;
            let mut out: Vec<Range<usize>> = Vec::new();
            let mut start = 0;
            for k in 1..n {
                if of(k) != of(start) {
                    out.push(start..k);
                    start = k;
                }
            }
            if start == n - 1 && !out.is_empty() {
                out.last_mut().unwrap().end = n;
            } else {
                out.push(start..n);
            }
            out
        };
        for (dx, seg) in [
            (0.05, 100.0),
            (0.1, 10.0),
            (0.25, 0.25),
            (0.3, 1.0),
            (0.05, 0.07),
            (1.0, 3.0),
            (0.01, 25.4),
        ] {
            for n in [2, 3, 7, 100, 2001, 20_001, 20_002] {
                assert_eq!(
                    station_segments(n, dx, seg).unwrap(),
                    brute(n, dx, seg),
                    "n {n} dx {dx} S {seg}"
                );
            }
        }
    }
}
