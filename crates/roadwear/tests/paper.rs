//! Fidelity to the paper: Table 5-1 and the normalized 95th percentiles of its
//! section 5, from the mean over 10 independent road seeds per cell (so that no
//! seed is picked to fit). Bounds from the road-wear issue: the paper's table is
//! itself one realization (a single seed strays up to 8 points at IRI 8–10); an
//! independent implementation of MODEL.md lands at worst 1.0, 2.1 and 3.8 points
//! and 1.9 % from the paper.

use roadwear::damage;
use roadwear::road::iso8608::{RoadSpec, Roughness, generate};
use roadwear::sim::{RunConfig, simulate};
use roadwear::study::{self, PAPER_TEXT_P95_NORM, Study, paper_table_5_1};
use roadwear::vehicle::{Model, VehicleParams};
use std::sync::atomic::AtomicBool;

#[test]
fn table_5_1_and_section_5_values_from_ten_realizations() {
    let s = Study::paper(1, 10);
    let out = study::run(&s, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.records.len(), 2700);
    assert!(!out.cancelled);
    let cells = study::cells(&out.records);
    assert_eq!(cells.len(), 270);
    let mut worst = [0.0f64; 3];
    for c in &cells {
        let iri = c.iri_target_m_per_km.unwrap();
        let paper = paper_table_5_1(c.speed_kmh, c.crossfall_pct, iri).unwrap();
        let diff = (c.lr_difference_pct.mean - paper).abs();
        let (bound, slot) = if iri <= 1.0 {
            (1.5, 0)
        } else if iri <= 4.0 {
            (2.5, 1)
        } else {
            (5.0, 2)
        };
        worst[slot] = worst[slot].max(diff);
        assert!(
            diff <= bound,
            "{} km/h {} % IRI {iri}: ours {:.2} paper {paper:.2} (±{bound})",
            c.speed_kmh,
            c.crossfall_pct,
            c.lr_difference_pct.mean
        );
    }
    eprintln!(
        "worst |ours − paper| in points: IRI ≤ 1: {:.2}, ≤ 4: {:.2}, all: {:.2}",
        worst[0], worst[1], worst[2]
    );
    for (speed, iri, c, left, right) in PAPER_TEXT_P95_NORM {
        let cell = cells
            .iter()
            .find(|x| {
                x.speed_kmh == speed && x.crossfall_pct == c && x.iri_target_m_per_km == Some(iri)
            })
            .unwrap();
        for (ours, paper) in [
            (cell.p95_norm_left.mean, left),
            (cell.p95_norm_right.mean, right),
        ] {
            let rel = (ours - paper) / paper;
            eprintln!(
                "{speed} km/h IRI {iri} {c} %: ours {ours:.4} paper {paper} ({:+.2} %)",
                100.0 * rel
            );
            assert!(
                rel.abs() <= 0.03,
                "{speed} km/h IRI {iri} {c} %: {ours} vs {paper}"
            );
        }
    }
}

#[test]
fn linear_scaling_shortcut_equals_brute_force_runs() {
    // The study serves every IRI level from one linear run per speed and crossfall;
    // each level must equal a full run on the scaled road to 1e-9 relative, and levels
    // with lift-off must have been run in full.
    let s = Study {
        speeds_kmh: vec![60.0, 120.0],
        crossfalls_pct: vec![0.0, 5.0],
        ..Study::paper(4, 1)
    };
    let out = study::run(&s, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let p = VehicleParams::default();
    let zero = Model::zero_crossfall_loads_n(&p).unwrap();
    let mut nonlinear = 0;
    for r in &out.records {
        let iri = r.iri_target_m_per_km.unwrap();
        let road = generate(&RoadSpec {
            roughness: Roughness::Iri(iri),
            seed: 4,
            ..RoadSpec::default()
        })
        .unwrap();
        let cfg = RunConfig::new(&road, p.wheelbase_m(), r.speed_kmh, 100.0, Some(1000.0)).unwrap();
        let run = simulate(&p, r.crossfall_pct, &road, &cfg).unwrap();
        let c = damage::criteria(&run, zero, 4.0).unwrap();
        nonlinear += usize::from(r.nonlinear_run);
        assert_eq!(r.nonlinear_run, run.liftoff_steps > 0);
        for (a, b) in [
            (r.criteria.p95_left, c.p95_left),
            (r.criteria.p95_right, c.p95_right),
            (r.criteria.dafc_left, c.dafc_left),
            (r.criteria.dlc.rear_right, c.dlc.rear_right),
        ] {
            assert!(
                ((a - b) / b).abs() < 1e-9,
                "{} km/h {} % IRI {iri}: {a} vs {b}",
                r.speed_kmh,
                r.crossfall_pct
            );
        }
        assert!((r.iri_left_m_per_km - iri).abs() < 1e-9 * iri);
    }
    eprintln!(
        "{nonlinear} of {} runs needed the nonlinear path",
        out.records.len()
    );
}
