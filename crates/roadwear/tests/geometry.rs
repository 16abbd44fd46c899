//! Crossfall and curvature along the road (MODEL.md 7.2): a constant geometry is
//! the constant-crossfall run, a geometry other than the model's own reproduces the
//! model built there, a balanced curve has no static lateral load transfer,
//! mirrored roads give mirrored forces, and step halving holds on a transition.

use roadwear::road::iso8608::{self, RoadSpec, Roughness};
use roadwear::road::{Geometry, Profile, Track};
use roadwear::sim::Simulator;
use roadwear::vehicle::{Model, Vehicle};
use roadwear::{G_M_S2, Scenario, evaluate, evaluate_on};

fn rough_road(seed: u64) -> Profile {
    iso8608::generate(&RoadSpec {
        roughness: Roughness::Iri(3.0),
        seed,
        ..RoadSpec::default()
    })
    .unwrap()
}

fn flat_road() -> Profile {
    let n = 22_201;
    Profile::new(
        0.0,
        0.05,
        vec![
            Track {
                name: "left".into(),
                elevation_m: vec![0.0; n],
            },
            Track {
                name: "right".into(),
                elevation_m: vec![0.0; n],
            },
        ],
    )
    .unwrap()
}

fn preset(name: &str) -> Vehicle {
    let path = format!("{}/../../vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap()
}

/// A transition from +3 % to −2 % over 300–360 m, then a curve to the left
/// (radius 400 m) with 5 % superelevation from 600 to 800 m, on straight run-ins.
fn transition_and_curve() -> Geometry {
    Geometry::new(
        vec![0.0, 300.0, 360.0, 560.0, 600.0, 800.0, 840.0, 1200.0],
        vec![3.0, 3.0, -2.0, -2.0, 5.0, 5.0, 2.0, 2.0],
        vec![0.0, 0.0, 0.0, 0.0, 1.0 / 400.0, 1.0 / 400.0, 0.0, 0.0],
        None,
    )
    .unwrap()
}

fn max_rel(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        for (p, q) in x.iter().zip(y) {
            worst = worst.max((p - q).abs() / q.abs().max(1.0));
        }
    }
    worst
}

#[test]
fn a_constant_geometry_is_the_constant_crossfall_run_bit_for_bit() {
    let road = rough_road(3);
    let scenario = Scenario {
        crossfall_pct: 3.0,
        ..Scenario::default()
    };
    let truck = Vehicle::default();
    let plain = evaluate(&truck, &road, &scenario).unwrap();
    let g = Geometry::constant(3.0).unwrap();
    let on = evaluate_on(&truck, &road, Some(&g), &scenario).unwrap();
    assert_eq!(plain.run.force_n, on.run.force_n);
    assert_eq!(plain.criteria, on.criteria);
}

/// The geometry inputs against the model assembled directly at that geometry: a
/// simulator built at 1 % on a straight road, driven on a constant 4 % curve of
/// radius 250 m, gives the forces of the model built at 4 % on that curve.
#[test]
fn another_geometry_reproduces_the_model_built_there() {
    for name in ["paper-4x2", "tractor-semitrailer-3s3"] {
        let vehicle = preset(name);
        let road = rough_road(7);
        let speed_kmh = 70.0;
        let v = speed_kmh / 3.6;
        let kappa = 1.0 / 250.0;
        let there = Model::on_curve(&vehicle, 4.0, v * v * kappa).unwrap();
        let here = Model::new(&vehicle, 1.0).unwrap();
        let section = (100.0, 600.0);
        let want = Simulator::new(&there, speed_kmh, 0.05)
            .unwrap()
            .run(&road, section, 0.05)
            .unwrap();
        let g = Geometry::new(vec![0.0], vec![4.0], vec![kappa], None).unwrap();
        let got = Simulator::new(&here, speed_kmh, 0.05)
            .unwrap()
            .run_on(&road, Some(&g), section, 0.05)
            .unwrap();
        let worst = max_rel(&got.force_n, &want.force_n);
        // The products Δn·(row·x) (3 % of the overturning and lag terms here) are held
        // linear over a step: second order, so halving the step quarters the error.
        let half = {
            let want = Simulator::new(&there, speed_kmh, 0.025)
                .unwrap()
                .run(&road, section, 0.05);
            let got = Simulator::new(&here, speed_kmh, 0.025).unwrap().run_on(
                &road,
                Some(&g),
                section,
                0.05,
            );
            max_rel(&got.unwrap().force_n, &want.unwrap().force_n)
        };
        assert!(
            worst < 1e-5,
            "{name}: worst relative force difference {worst:e}"
        );
        assert!(
            half < worst / 3.0,
            "{name}: {worst:e} at the step, {half:e} at half of it"
        );
        for (a, b) in got.static_loads_n.iter().zip(&want.static_loads_n) {
            assert!((a - b).abs() < 1e-6 * b, "{name}: static {a} vs {b}");
        }
    }
}

#[test]
fn a_balanced_curve_has_no_static_lateral_load_transfer() {
    // tanΨ = V²κ/g: 5 % superelevation at 80 km/h.
    let speed_kmh = 80.0;
    let v: f64 = speed_kmh / 3.6;
    let kappa = 0.05 * G_M_S2 / (v * v);
    let g = Geometry::new(vec![0.0], vec![5.0], vec![kappa], None).unwrap();
    for name in [
        "paper-4x2",
        "rigid-6x4",
        "tractor-semitrailer-3s3",
        "b-double",
    ] {
        let vehicle = preset(name);
        let scenario = Scenario {
            speed_kmh,
            ..Scenario::default()
        };
        let r = evaluate_on(&vehicle, &flat_road(), Some(&g), &scenario).unwrap();
        for pair in r.run.static_loads_n.chunks(2) {
            assert!(
                (pair[0] - pair[1]).abs() < 1e-9 * pair[0],
                "{name}: left {} right {}",
                pair[0],
                pair[1]
            );
        }
        // And the forces on the flat road stay there: left = right at every station.
        for w in 0..r.run.force_n.len() / 2 {
            let (l, rt) = (&r.run.force_n[2 * w], &r.run.force_n[2 * w + 1]);
            let worst = l
                .iter()
                .zip(rt)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-6 * l[0], "{name}: wheel {w} L−R up to {worst} N");
        }
    }
}

#[test]
fn mirrored_geometry_and_tracks_give_mirrored_forces() {
    let road = rough_road(11);
    let mirrored = Profile::new(
        road.start_m,
        road.dx_m,
        vec![road.tracks[1].clone(), road.tracks[0].clone()],
    )
    .unwrap();
    let g = transition_and_curve();
    let mut gm = g.clone();
    for c in &mut gm.crossfall_pct {
        *c = -*c;
    }
    for k in &mut gm.curvature_1_per_m {
        *k = -*k;
    }
    let vehicle = preset("tractor-semitrailer-3s3");
    let scenario = Scenario::default();
    let a = evaluate_on(&vehicle, &road, Some(&g), &scenario).unwrap();
    let b = evaluate_on(&vehicle, &mirrored, Some(&gm), &scenario).unwrap();
    let swapped: Vec<Vec<f64>> = (0..a.run.force_n.len())
        .map(|w| b.run.force_n[w ^ 1].clone())
        .collect();
    let worst = max_rel(&a.run.force_n, &swapped);
    assert!(worst < 1e-9, "worst relative difference {worst:e}");
    assert!((a.criteria.p95_norm_left - b.criteria.p95_norm_right).abs() < 1e-9);
}

#[test]
fn step_halving_holds_on_a_transition_and_a_curve() {
    let road = rough_road(5);
    let g = transition_and_curve();
    for name in ["paper-4x2", "rigid-6x4"] {
        let vehicle = preset(name);
        let model = {
            let xs: Vec<f64> = (0..=20_000).map(|i| 100.0 + i as f64 * 0.05).collect();
            let (c, k) = g.mean_at(&xs);
            let v: f64 = 80.0 / 3.6;
            Model::on_curve(&vehicle, c, v * v * k).unwrap()
        };
        let p95 = |step_m: f64| {
            let run = Simulator::new(&model, 80.0, step_m)
                .unwrap()
                .run_on(&road, Some(&g), (100.0, 1100.0), 0.05)
                .unwrap();
            let zero = model.zero_crossfall_wheel_loads_n.clone();
            let c = roadwear::damage::criteria(&run, &zero, 4.0).unwrap();
            [c.p95_norm_left, c.p95_norm_right]
        };
        let (full, half) = (p95(0.05), p95(0.025));
        for s in 0..2 {
            let change = (full[s] - half[s]).abs() / half[s];
            assert!(change < 1e-3, "{name}: p95 moved {change:e} on halving");
        }
    }
}

/// On a flat road the wheel loads follow the geometry quasi-statically: a slow
/// crossfall ramp moves each wheel's load to the static load at the crossfall under
/// it, and the left path loses to the right as the road tilts the other way.
#[test]
fn a_slow_ramp_on_a_flat_road_moves_the_loads_quasi_statically() {
    let g = Geometry::new(
        vec![0.0, 300.0, 800.0, 2000.0],
        vec![4.0, 4.0, -4.0, -4.0],
        vec![0.0; 4],
        None,
    )
    .unwrap();
    let truck = Vehicle::default();
    let r = evaluate_on(&truck, &flat_road(), Some(&g), &Scenario::default()).unwrap();
    let at = |c: f64| {
        Model::new(&truck, c)
            .unwrap()
            .static_state()
            .unwrap()
            .wheel_loads_n
    };
    let (start, end) = (at(4.0), at(-4.0));
    let n = r.run.distance_m.len();
    for w in 0..4 {
        // 100–300 m: +4 % throughout; the last 200 m: −4 % throughout.
        let first = r.run.force_n[w][1000];
        let last = r.run.force_n[w][n - 1];
        assert!(
            (first - start[w]).abs() < 1e-3 * start[w],
            "wheel {w}: {first} vs {}",
            start[w]
        );
        assert!(
            (last - end[w]).abs() < 1e-3 * end[w],
            "wheel {w}: {last} vs {}",
            end[w]
        );
    }
    assert!(start[0] > start[1] && end[0] < end[1]);
}

/// A road held in memory, handed out a block at a time as a stream would.
struct Blocks<'a> {
    road: &'a roadwear::road::Profile,
    at: usize,
    block: usize,
}

impl roadwear::sim::TrackSource for Blocks<'_> {
    fn read(
        &mut self,
        max: usize,
        left: &mut Vec<f64>,
        right: &mut Vec<f64>,
    ) -> roadwear::Result<usize> {
        let n = max.min(self.block).min(self.road.len() - self.at);
        left.extend_from_slice(&self.road.left()[self.at..self.at + n]);
        right.extend_from_slice(&self.road.right()[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// Streamed (`roadwear::stream`, odd block sizes) and held whole give the same
/// segments, bit for bit, on a varying geometry, for a 4x2 and the 3s3.
#[test]
fn a_streamed_run_gives_the_segments_of_the_run_held_whole() {
    use roadwear::evaluate::Stations;
    use roadwear::segments::{Along, SegmentSpec, segments_on};
    let road = iso8608::generate(&RoadSpec {
        roughness: Roughness::Iri(3.0),
        seed: 21,
        length_m: 3000.0,
        ..RoadSpec::default()
    })
    .unwrap();
    let g = transition_and_curve();
    let spec = SegmentSpec::default();
    for name in ["paper-4x2", "tractor-semitrailer-3s3"] {
        let vehicle = preset(name);
        let stations = Stations::Section {
            from_m: 100.0,
            to_m: 3000.0,
            lead_in_m: 100.0,
        };
        let scenario = Scenario {
            stations,
            ..Scenario::default()
        };
        let whole = evaluate_on(&vehicle, &road, Some(&g), &scenario).unwrap();
        let level = Model::new(&vehicle, 0.0).unwrap();
        let along = Along::Varying {
            geometry: &g,
            model: &level,
            speed_mps: 80.0 / 3.6,
        };
        let want = segments_on(
            &whole.run,
            &road,
            &whole.config,
            &along,
            &whole.static_zero_crossfall_n,
            4.0,
            &spec,
        )
        .unwrap();
        let shape = roadwear::sim::RoadShape::of(&road);
        let mut source = Blocks {
            road: &road,
            at: 0,
            block: 7_777,
        };
        let got = roadwear::stream::segments_streamed(
            &vehicle,
            &mut source,
            &shape,
            &g,
            80.0,
            4.0,
            &spec,
            &stations,
        )
        .unwrap();
        assert_eq!(got.segments, want, "{name}");
        // The whole section's p95s from the tails of its aggregates alone.
        let p95 =
            roadwear::damage::p95_norm(&whole.run, &whole.static_zero_crossfall_n, 4.0).unwrap();
        assert_eq!(
            got.p95_norm.map(f64::to_bits),
            p95.map(f64::to_bits),
            "{name}"
        );
        assert_eq!(got.run.static_loads_n, whole.run.static_loads_n);
        assert_eq!(got.run.liftoff_stations, whole.run.liftoff_stations);
    }
}

/// A streamed section gives the warnings of the run held whole: here a rough road
/// (IRI 11), a dropout (a spike), coarse spacing (0.1 m, the 3s3's axle hop at 80 km/h has 19 samples
/// per period), a cross-slope (the right track sinks 0.2 m over 100 m: 10 % of a
/// 2 m tyre track in the whole profile's scan), a short lead-in, and lift-off (at
/// 110 km/h), equal values in the same order.
#[test]
fn a_streamed_run_gives_the_warnings_of_the_run_held_whole() {
    use roadwear::evaluate::Stations;
    use roadwear::segments::SegmentSpec;
    let road = iso8608::generate(&RoadSpec {
        roughness: Roughness::Iri(11.0),
        seed: 5,
        length_m: 1500.0,
        dx_m: 0.1,
        ..RoadSpec::default()
    })
    .unwrap();
    // A cross-slope after the last station: the stream reads on to the end.
    let n = road.len();
    let right: Vec<f64> = road
        .right()
        .iter()
        .enumerate()
        .map(|(i, &y)| y - 0.2 * ((i as f64 - (n - 1000) as f64) / 1000.0).clamp(0.0, 1.0))
        .collect();
    // And a dropout: one sample 0.5 m down.
    let mut left = road.left().to_vec();
    left[7_000] -= 0.5;
    let road = roadwear::road::Profile::dual(road.start_m, road.dx_m, left, right).unwrap();
    let g = Geometry::constant(2.5).unwrap();
    let vehicle = preset("tractor-semitrailer-3s3");
    let stations = Stations::Section {
        from_m: road.start_m + 40.0,
        to_m: road.start_m + 1400.0,
        lead_in_m: 40.0,
    };
    // A one-track profile is refused streamed.
    let whole_only = ["one_track"];
    for speed_kmh in [80.0, 110.0] {
        let scenario = Scenario {
            stations,
            speed_kmh,
            ..Scenario::default()
        };
        let whole = evaluate_on(&vehicle, &road, Some(&g), &scenario).unwrap();
        let shape = roadwear::sim::RoadShape::of(&road);
        let mut source = Blocks {
            road: &road,
            at: 0,
            block: 5_001,
        };
        let got = roadwear::stream::segments_streamed(
            &vehicle,
            &mut source,
            &shape,
            &g,
            speed_kmh,
            4.0,
            &SegmentSpec::default(),
            &stations,
        )
        .unwrap();
        let want: Vec<_> = whole
            .warnings
            .iter()
            .filter(|w| !whole_only.contains(&w.kind()))
            .cloned()
            .collect();
        let kinds: Vec<&str> = want.iter().map(|w| w.kind()).collect();
        for kind in ["rough_road", "cross_slope", "spike"] {
            assert!(kinds.contains(&kind), "{kinds:?}");
        }
        // Faster, more samples per period: no coarse spacing, but lift-off.
        let expected = if speed_kmh < 100.0 {
            "coarse_spacing"
        } else {
            "liftoff"
        };
        assert!(kinds.contains(&expected), "{speed_kmh}: {kinds:?}");
        assert_eq!(got.warnings, want, "{speed_kmh} km/h");
    }
}
