//! A section too long to hold, run as it is read (issue 12's scale): the road
//! comes from a [`TrackSource`] a piece at a time, the stations' forces leave the
//! simulator as every axle has passed them, and each segment (MODEL.md 7.3) is
//! summarized as soon as its last station is in, so memory does not grow with
//! the section's length. The numbers are those of [`crate::evaluate_on`] and
//! [`crate::segments::segments_on`] on the same road held whole: the same model,
//! start, steps, stations and per-segment arithmetic.

use crate::evaluate::{Stations, resolve_stations_on};
use crate::road::Geometry;
use crate::road::iri::IriStream;
use crate::segments::{Along, Cut, Segment, SegmentSpec, static_path, station_segments};
use crate::sim::{RoadShape, Run, RunConfig, Simulator, TrackSource};
use crate::stats::TailPercentile;
use crate::vehicle::{Model, Vehicle};
use crate::warnings::{CrossSlopeScan, SpikeScan, Warning};
use crate::{Error, Result};

/// A streamed section's results.
#[derive(Debug, Clone)]
pub struct Streamed {
    /// The stations and grids that were run.
    pub config: RunConfig,
    /// The run without its forces (static loads, lift-off counts, steps).
    pub run: Run,
    /// The segments.
    pub segments: Vec<Segment>,
    /// The whole section's 95th percentiles of the left and right aggregates,
    /// normalized ([`crate::damage::p95_norm`]'s, the same bits).
    pub p95_norm: [f64; 2],
    /// Static wheel loads at zero crossfall, N.
    pub static_zero_crossfall_n: Vec<f64>,
    /// The warnings of the same run held whole ([`crate::evaluate_on`]'s, in its
    /// order; a one-track profile is refused streamed).
    pub warnings: Vec<Warning>,
}

/// Feeds the section's raw samples to the IRI filters, and the whole profile's
/// to the cross-slope and spike scans, as the window reads them.
struct Tap<'s> {
    inner: &'s mut dyn TrackSource,
    next: usize,
    range: (usize, usize),
    iri: [IriStream; 2],
    cross_slope: CrossSlopeScan,
    spike: SpikeScan,
}

impl TrackSource for Tap<'_> {
    fn read(&mut self, max: usize, left: &mut Vec<f64>, right: &mut Vec<f64>) -> Result<usize> {
        let (l0, r0) = (left.len(), right.len());
        let n = self.inner.read(max, left, right)?;
        let got = n.min(left.len() - l0).min(right.len() - r0);
        self.cross_slope
            .extend(&left[l0..l0 + got], &right[r0..r0 + got]);
        self.spike.extend(&left[l0..l0 + got], &right[r0..r0 + got]);
        for i in 0..got {
            let g = self.next + i;
            if g >= self.range.0 && g <= self.range.1 {
                self.iri[0].push(left[l0 + i]);
                self.iri[1].push(right[r0 + i]);
            }
        }
        self.next += n;
        Ok(n)
    }
}

/// Run `vehicle` at `speed_kmh` over the road of `source` (its `shape` read
/// beforehand) with `geometry`, evaluating `stations` cut into segments by `spec`
/// with force exponent `power`.
#[allow(clippy::too_many_arguments)]
pub fn segments_streamed(
    vehicle: &Vehicle,
    source: &mut dyn TrackSource,
    shape: &RoadShape,
    geometry: &Geometry,
    speed_kmh: f64,
    power: f64,
    spec: &SegmentSpec,
    stations: &Stations,
) -> Result<Streamed> {
    let mut warnings = Vec::new();
    let (first_sample, config) = resolve_stations_on(
        shape,
        vehicle.length_m(),
        speed_kmh,
        stations,
        &mut warnings,
    )?;
    if first_sample.is_some_and(|i| i > 0) {
        return Err(Error::param(
            "section_m",
            format!("{}:{}", config.section_m.0, config.section_m.1),
            "a streamed section whose run starts at the road's first sample (a lead-in of the section's start)",
        ));
    }
    warnings.extend(crate::warnings::geometry_coverage(
        geometry,
        config.section_m,
    )?);
    let n = config.station_count();
    let dx = config.station_dx_m;
    let speed_mps = speed_kmh / 3.6;
    // The model as `evaluate_on` builds it: at the geometry's mean over the stations.
    let (c, k) = if geometry.is_constant() {
        (geometry.crossfall_pct[0], geometry.curvature_1_per_m[0])
    } else {
        let xs: Vec<f64> = (0..n).map(|i| config.section_m.0 + i as f64 * dx).collect();
        geometry.mean_at(&xs)
    };
    let model = Model::on_curve(vehicle, c, speed_mps * speed_mps * k)?;
    let sim = Simulator::new(&model, config.speed_kmh, config.step_m)?;
    let zero_n = model.zero_crossfall_wheel_loads_n.clone();
    // The level model only where the segments need static loads per geometry.
    let level = if geometry.is_constant() {
        None
    } else {
        Some(Model::new(vehicle, 0.0)?)
    };
    let along = if let Some(level) = &level {
        Along::Varying {
            geometry,
            model: level,
            speed_mps,
        }
    } else {
        Along::Constant {
            crossfall_pct: c,
            curvature_1_per_m: k,
        }
    };
    let ranges = station_segments(n, dx, spec.segment_m)?;
    // The section's samples (the stations are samples of the road).
    let i0 = ((config.section_m.0 - shape.start_m) / shape.dx_m).round() as usize;
    let firsts: Vec<usize> = ranges.iter().map(|r| r.start).collect();
    let mut tap = Tap {
        inner: source,
        next: 0,
        range: (i0, i0 + n - 1),
        iri: [
            IriStream::new(n, dx, firsts.clone()),
            IriStream::new(n, dx, firsts.clone()),
        ],
        cross_slope: CrossSlopeScan::new(
            shape.dx_m,
            shape.samples,
            shape.level_m,
            2.0 * vehicle.mean_half_track_m(),
        ),
        spike: SpikeScan::default(),
    };
    // The whole section's aggregates pass through the tails of their 95th
    // percentiles (only the top 5 % is kept).
    let mut tails = [TailPercentile::new(n, 95.0), TailPercentile::new(n, 95.0)];
    // Forces of the segment being filled, per wheel. The IRIs of the finished
    // segments are known only at the section's end and filled in then.
    let nw = model.n_wheels();
    let mut pending: Vec<Vec<f64>> = vec![Vec::new(); nw];
    let static_loads_at_reference = sim.statics.wheel_loads_n.clone();
    let cut = Cut {
        from0_m: config.section_m.0,
        last_m: config.section_m.0 + (n - 1) as f64 * dx,
        count: ranges.len(),
        dx_m: dx,
        power,
        spec: *spec,
        zero: [
            static_path(&zero_n, 0, power),
            static_path(&zero_n, 1, power),
        ],
        at_crossfall: [
            static_path(&static_loads_at_reference, 0, power),
            static_path(&static_loads_at_reference, 1, power),
        ],
    };
    let mut segment_results: Vec<(usize, Result<Segment>)> = Vec::new();
    let mut seg = 0usize;
    let mut sink = |first: usize, forces: &[Vec<f64>]| {
        let count = forces.first().map_or(0, Vec::len);
        let mut at = 0;
        while at < count && seg < ranges.len() {
            let r = &ranges[seg];
            let station = first + at;
            let take = (r.end - station).min(count - at);
            for (p, f) in pending.iter_mut().zip(forces) {
                p.extend_from_slice(&f[at..at + take]);
            }
            at += take;
            if pending[0].len() == r.len() {
                let xs: Vec<f64> = r.clone().map(|i| cut.from0_m + i as f64 * dx).collect();
                let slices: Vec<&[f64]> = pending.iter().map(Vec::as_slice).collect();
                // The IRIs come at the end: compute with none, fill them in then.
                segment_results.push((
                    seg,
                    cut.segment(
                        seg,
                        r.clone(),
                        &slices,
                        &xs,
                        [None; 2],
                        &along,
                        Some(&mut tails),
                    ),
                ));
                for p in &mut pending {
                    p.clear();
                }
                seg += 1;
            }
        }
    };
    let run = sim.run_streamed(
        &mut tap,
        shape,
        Some(geometry),
        config.section_m,
        config.station_dx_m,
        &mut sink,
    )?;
    // The rest of the profile for the cross-slope scan (the run held whole scans
    // every sample; the stream stops a vehicle length after the last station).
    let (mut rest_l, mut rest_r) = (Vec::new(), Vec::new());
    while tap.read(1 << 16, &mut rest_l, &mut rest_r)? > 0 {
        rest_l.clear();
        rest_r.clear();
    }
    let iri_whole = tap.iri.each_ref().map(IriStream::whole_m_per_km);
    let [iri_l, iri_r] = tap.iri;
    let (iri_l, iri_r) = (iri_l.finish(), iri_r.finish());
    let p95_norm = {
        let [l, r] = tails.map(TailPercentile::finish);
        [l / cut.zero[0], r / cut.zero[1]]
    };
    if let Some(side) = p95_norm.iter().position(|v| !v.is_finite()) {
        return Err(Error::run_failed(format!(
            "criterion `p95_norm_{}` came out as {} (forces too large for the power {power}, or every tyre off the road)",
            ["left", "right"][side],
            p95_norm[side]
        )));
    }
    let mut segments = Vec::with_capacity(segment_results.len());
    for (s, r) in segment_results {
        let mut segment = r?;
        segment.iri_m_per_km = [
            iri_l.get(s).copied().flatten(),
            iri_r.get(s).copied().flatten(),
        ];
        segments.push(segment);
    }
    if segments.len() != ranges.len() {
        return Err(Error::Numerical {
            reason: format!(
                "the streamed run summarized {} of its {} segments",
                segments.len(),
                ranges.len()
            ),
        });
    }
    // The in-memory path's warnings, in `evaluate`'s order (a one-track profile
    // is refused when streamed, so never that one).
    let modes = model.modes().unwrap_or_default();
    let lead_in_m = config.section_m.0 - shape.start_m;
    let iri_max: Vec<f64> = iri_whole.iter().flatten().copied().collect();
    warnings.extend(
        [
            crate::warnings::rough_road(&iri_max),
            crate::warnings::smooth_road(&iri_max),
            tap.spike
                .finish(shape.start_m, shape.dx_m, ["left", "right"]),
            crate::warnings::unusual_speed(speed_kmh),
            crate::warnings::coarse_spacing(&modes, speed_kmh, dx),
            crate::warnings::cross_slope_of(tap.cross_slope.finish(shape.start_m)),
            crate::warnings::short_lead_in(&modes, speed_kmh, lead_in_m),
            crate::warnings::liftoff(run.liftoff_stations, n),
        ]
        .into_iter()
        .flatten(),
    );
    if iri_whole.iter().any(Option::is_none) {
        warnings.push(Warning::NoIri {
            section_m: config.section_m,
        });
    }
    Ok(Streamed {
        config,
        run,
        segments,
        p95_norm,
        static_zero_crossfall_n: zero_n,
        warnings,
    })
}
