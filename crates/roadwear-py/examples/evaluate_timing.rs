//! The Rust side of the Python-overhead benchmark (BENCHMARKS.md): the median
//! time of `roadwear::evaluate` on the inputs of `benches/python_overhead.py`
//! (the paper's truck, ISO 8608 IRI 2 road of seed 1, 1 km after 100 m, 80 km/h,
//! 2 % crossfall), printed in seconds with the fastest.
//!
//! `cargo run --release --example evaluate_timing --manifest-path crates/roadwear-py/Cargo.toml -- [REPEATS]`

use std::time::Instant;

use roadwear::road::iso8608::{RoadSpec, Roughness, generate};
use roadwear::{Scenario, Stations, evaluate};

fn main() -> Result<(), roadwear::Error> {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let road = generate(&RoadSpec {
        roughness: Roughness::Iri(2.0),
        seed: 1,
        ..RoadSpec::default()
    })?;
    let vehicle = roadwear_io::presets::get("paper-4x2").expect("the preset parses");
    // The stations `roadwear.evaluate` picks on a generated road: its section.
    let scenario = Scenario {
        crossfall_pct: 2.0,
        stations: Stations::Section {
            from_m: 100.0,
            to_m: 1100.0,
            lead_in_m: 100.0,
        },
        ..Scenario::default()
    };
    let mut times: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            let r = evaluate(&vehicle, &road, &scenario).expect("the run");
            std::hint::black_box(&r);
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!("{} {}", times[times.len() / 2], times[0]);
    Ok(())
}
