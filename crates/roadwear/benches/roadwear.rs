//! Criterion benchmarks of the hot paths (issue: performance). Inputs come from
//! `roadwear::reference`, the same problems the tests verify.

/// The allocator the `roadwear` binary runs with, so the figures are the tool's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use roadwear::damage;
use roadwear::reference::{paper_road, paper_simulator};
use roadwear::road::iri;
use roadwear::study::{self, Study};
use roadwear::vehicle::{Model, VehicleParams};
use std::hint::black_box;

fn simulation(c: &mut Criterion) {
    let road = paper_road(2.0, 1).unwrap();
    for speed in [40.0, 80.0, 120.0] {
        let (sim, cfg) = paper_simulator(&road, speed, 2.0).unwrap();
        c.bench_function(&format!("run_1km_{speed}kmh"), |b| {
            b.iter(|| {
                sim.run(black_box(&road), cfg.section_m, cfg.station_dx_m)
                    .unwrap()
            })
        });
    }
    // Cost linear in length: the same run over 10 km.
    let long = roadwear::road::iso8608::generate(&roadwear::road::iso8608::RoadSpec {
        roughness: roadwear::road::iso8608::Roughness::Iri(2.0),
        seed: 1,
        length_m: 10_000.0,
        ..Default::default()
    })
    .unwrap();
    let (sim10, cfg10) = roadwear::reference::paper_simulator(&long, 80.0, 2.0).unwrap();
    let section10 = (100.0, 10_100.0);
    let _ = cfg10;
    let mut g = c.benchmark_group("long");
    g.sample_size(20);
    g.bench_function("run_10km_80kmh", |b| {
        b.iter(|| sim10.run(black_box(&long), section10, 0.05).unwrap())
    });
    g.finish();
    let (sim, cfg) = paper_simulator(&road, 80.0, 2.0).unwrap();
    c.bench_function("linear_response_1km_80kmh", |b| {
        b.iter(|| {
            sim.linear_response(black_box(&road), cfg.section_m, cfg.station_dx_m)
                .unwrap()
        })
    });
    c.bench_function("simulator_setup_80kmh", |b| {
        b.iter(|| paper_simulator(black_box(&road), 80.0, 2.0).unwrap())
    });
}

/// A preset of `vehicles/` (the repository's preset library).
fn preset(name: &str) -> roadwear::vehicle::Vehicle {
    let path = format!("{}/../../vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// 1 km runs of the presets (issue 11's budgets: 4x2 ≤ 2 ms, 3s3 ≤ 6 ms, the 6x4
/// with friction ≤ 10× without).
fn layouts(c: &mut Criterion) {
    let road = paper_road(2.0, 1).unwrap();
    let mut cases: Vec<(String, roadwear::vehicle::Vehicle)> =
        ["tractor-semitrailer-3s3", "b-double", "rigid-6x4"]
            .iter()
            .map(|n| (n.to_string(), preset(n)))
            .collect();
    let mut no_friction = preset("rigid-6x4");
    for a in &mut no_friction.units[0].axles {
        a.friction_n = 0.0;
    }
    cases.push(("rigid-6x4-no-friction".into(), no_friction));
    for (name, v) in cases {
        let m = Model::new(&v, 2.0).unwrap();
        let cfg =
            roadwear::sim::RunConfig::new(&road, v.length_m(), 80.0, 100.0, Some(1000.0)).unwrap();
        let sim = roadwear::sim::Simulator::new(&m, 80.0, cfg.step_m).unwrap();
        c.bench_function(&format!("run_1km_80kmh_{name}"), |b| {
            b.iter(|| {
                sim.run(black_box(&road), cfg.section_m, cfg.station_dx_m)
                    .unwrap()
            })
        });
    }
}

fn road(c: &mut Criterion) {
    c.bench_function("synthesis_dual_1110m", |b| {
        b.iter(|| paper_road(black_box(2.0), 1).unwrap())
    });
    let road = paper_road(2.0, 1).unwrap();
    let section = &road.left()[2000..=22000];
    c.bench_function("iri_1km", |b| {
        b.iter(|| iri::iri_m_per_km(black_box(section), 0.05).unwrap())
    });
}

fn metrics(c: &mut Criterion) {
    let road = paper_road(2.0, 1).unwrap();
    let (sim, cfg) = paper_simulator(&road, 80.0, 2.0).unwrap();
    let run = sim.run(&road, cfg.section_m, cfg.station_dx_m).unwrap();
    let zero = Model::zero_crossfall_loads_n(&VehicleParams::default()).unwrap();
    c.bench_function("damage_criteria_1run", |b| {
        b.iter(|| damage::criteria(black_box(&run), &zero, 4.0).unwrap())
    });
}

fn paper_study(c: &mut Criterion) {
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("paper_270_runs_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| study::run(&Study::paper(1, 1), &()).unwrap()))
        });
    }
    g.finish();
}

/// A network section (issue 12's throughput): 10 km at 0.05 m with a crossfall that
/// varies every 20 m and a curve, one fleet vehicle, all segments of 100 m.
fn network(c: &mut Criterion) {
    use roadwear::network::{FleetVehicle, NetworkSpec, Section, run_section};
    use roadwear::road::Geometry;
    let road = roadwear::road::iso8608::generate(&roadwear::road::iso8608::RoadSpec {
        roughness: roadwear::road::iso8608::Roughness::Iri(2.5),
        seed: 3,
        length_m: 10_000.0,
        ..Default::default()
    })
    .unwrap();
    let xs: Vec<f64> = (0..=510).map(|i| i as f64 * 20.0).collect();
    let crossfall: Vec<f64> = xs.iter().map(|x| 2.5 + 1.5 * (x / 700.0).sin()).collect();
    let curvature: Vec<f64> = xs
        .iter()
        .map(|&x| {
            if (4000.0..5000.0).contains(&x) {
                1.0 / 500.0
            } else {
                0.0
            }
        })
        .collect();
    let geometry = Geometry::new(xs, crossfall, curvature, None).unwrap();
    let section = Section {
        id: "bench".into(),
        direction: String::new(),
        lane: String::new(),
        profile: road,
        geometry,
        speed_kmh: None,
    };
    let constant = Section {
        geometry: Geometry::constant(2.5).unwrap(),
        ..section.clone()
    };
    let mut g = c.benchmark_group("network");
    g.sample_size(10);
    for name in ["paper-4x2", "tractor-semitrailer-3s3"] {
        let fleet = [FleetVehicle {
            name: name.into(),
            vehicle: preset(name),
            trucks_per_day: 100.0,
            speed_kmh: 80.0,
        }];
        g.bench_function(format!("section_10km_{name}"), |b| {
            b.iter(|| run_section(black_box(&section), &fleet, &NetworkSpec::default()).unwrap())
        });
        g.bench_function(format!("section_10km_constant_crossfall_{name}"), |b| {
            b.iter(|| run_section(black_box(&constant), &fleet, &NetworkSpec::default()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    simulation,
    layouts,
    road,
    metrics,
    paper_study,
    network
);
criterion_main!(benches);
