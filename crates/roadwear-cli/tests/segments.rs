//! `roadwear simulate --segment` (MODEL.md 7.3): `segments.csv`'s header and
//! rows, its agreement with `forces.csv` and `summary.json`, the strip chart, and
//! the flag's errors.

use std::path::Path;

use crate::util::{Csv, run, stderr};

const HEADER: &str = "from_m,to_m,iri_left_m_per_km,iri_right_m_per_km,crossfall_pct_mean,curvature_1_per_m_mean,p95_norm_left,p95_norm_right,mean_norm_left,mean_norm_right,lr_difference_pct,lr_ratio,dafc_left,dafc_right,esal_left,esal_right";

/// `simulate` on a synthesized IRI 3 road, 2.5 % crossfall, 1 km after 100 m, with `extra` flags.
fn simulate(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "simulate",
        "--iri",
        "3",
        "--speed",
        "80",
        "--crossfall",
        "2.5",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// numpy's default percentile (linear between order statistics), by sorting.
fn p95(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = 0.95 * (v.len() - 1) as f64;
    let lo = rank.floor() as usize;
    let frac = rank - lo as f64;
    if lo + 1 < v.len() {
        v[lo] + frac * (v[lo + 1] - v[lo])
    } else {
        v[lo]
    }
}

/// A top-level number of `summary.json`, parsed from its text by `str::parse`
/// (exact; serde_json's own float parsing may round the last digit otherwise).
fn summary_number(out: &Path, key: &str) -> f64 {
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let at = text
        .find(&format!("\n  \"{key}\": "))
        .unwrap_or_else(|| panic!("no `{key}`"));
    let rest = &text[at + key.len() + 7..];
    let end = rest.find([',', '\n']).unwrap_or(rest.len());
    rest[..end].trim().parse().unwrap()
}

#[test]
fn segments_csv_has_its_header_and_a_row_per_segment() {
    // 1000 m (100–1100 m) in 300 m: 100–400, 400–700, 700–1000, and 1000–1100 m,
    // the last 100 m long and named short in the `# segments:` line.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = simulate(&out, &["--segment", "300"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("segments.csv")).unwrap();
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    assert_eq!(header, HEADER);
    let csv = Csv::read(&out.join("segments.csv"));
    assert_eq!(csv.rows.len(), 4);
    assert_eq!(csv.f64s("from_m"), vec![100.0, 400.0, 700.0, 1000.0]);
    assert_eq!(csv.f64s("to_m"), vec![400.0, 700.0, 1000.0, 1100.0]);
    assert!(
        csv.comments
            .iter()
            .any(|l| l
                == "segments: 4; short (the last, shorter than segment_m): 1000–1100 m (100 m)"),
        "{:?}",
        csv.comments
    );
    assert!(csv.f64s("crossfall_pct_mean").iter().all(|&c| c == 2.5));
    assert!(csv.f64s("curvature_1_per_m_mean").iter().all(|&c| c == 0.0));
    for f in ["segments.svg", "segments.png"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }

    // Each row's p95 and mean are those of forces.csv's aggregates over the same
    // stations (station at 400 m in the second row, the one at 1100 m in the last),
    // normalized by summary.json's static zero-crossfall aggregate.
    let forces = Csv::read(&out.join("forces.csv"));
    let x = forces.f64s("distance_m");
    let a0 = summary_number(&out, "static_aggregate_zero_crossfall");
    let (from, to) = (csv.f64s("from_m"), csv.f64s("to_m"));
    for (side, name) in ["left", "right"].into_iter().enumerate() {
        let a = forces.f64s(&format!("aggregate_{name}_n4"));
        let p95_col = csv.f64s(&format!("p95_norm_{name}"));
        let mean_col = csv.f64s(&format!("mean_norm_{name}"));
        for s in 0..4 {
            let tol = 1e-6;
            let inside: Vec<f64> = x
                .iter()
                .zip(&a)
                .filter(|&(&x, _)| x >= from[s] - tol && (x < to[s] - tol || s == 3))
                .map(|(_, &a)| a)
                .collect();
            assert_eq!(inside.len(), if s == 3 { 2001 } else { 6000 }, "{side} {s}");
            let want = p95(&inside) / a0;
            assert!((p95_col[s] - want).abs() < 1e-12 * want, "{name} {s}");
            let mean = inside.iter().sum::<f64>() / inside.len() as f64 / a0;
            assert!((mean_col[s] - mean).abs() < 1e-12 * mean, "{name} {s}");
            // DAFC: population σ of A over the segment / the path's static
            // aggregate at 2.5 % crossfall (summary.json).
            let m = mean * a0;
            let sd = (inside.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / inside.len() as f64)
                .sqrt();
            let want = 1.0 + 1.65 * sd / summary_number(&out, &format!("static_aggregate_{name}"));
            let dafc = csv.f64s(&format!("dafc_{name}"))[s];
            assert!((dafc - want).abs() < 1e-12, "{name} {s}: {dafc} vs {want}");
            // ESAL: mean over the stations of Σ_axles (P/40 kN)⁴ from the tyre forces.
            let (f, r) = (
                forces.f64s(&format!("front_{name}_n")),
                forces.f64s(&format!("rear_{name}_n")),
            );
            let e: Vec<f64> = x
                .iter()
                .enumerate()
                .filter(|&(_, &x)| x >= from[s] - tol && (x < to[s] - tol || s == 3))
                .map(|(k, _)| (f[k] / 40_000.0).powi(4) + (r[k] / 40_000.0).powi(4))
                .collect();
            let want = e.iter().sum::<f64>() / e.len() as f64;
            let esal = csv.f64s(&format!("esal_{name}"))[s];
            assert!(
                (esal - want).abs() < 1e-12 * want,
                "{name} {s}: {esal} vs {want}"
            );
        }
    }
    // L–R difference and ratio from the row's own p95s.
    let (l, r) = (csv.f64s("p95_norm_left"), csv.f64s("p95_norm_right"));
    let (d, q) = (csv.f64s("lr_difference_pct"), csv.f64s("lr_ratio"));
    let a0r = summary_number(&out, "static_aggregate_zero_crossfall");
    for s in 0..4 {
        // Both paths share the static zero-crossfall aggregate (a symmetric truck).
        let (al, ar) = (l[s] * a0r, r[s] * a0r);
        let want = 100.0 * (al - ar) / ((al + ar) / 2.0);
        assert!((d[s] - want).abs() < 1e-10, "{s}: {} vs {want}", d[s]);
        assert!((q[s] - al / ar).abs() < 1e-12, "{s}");
    }
}

#[test]
fn one_segment_is_the_summary() {
    // A segment longer than the section: one row whose p95s, DAFCs and L–R
    // difference are summary.json's, and no short flag problem: it is short.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = simulate(&out, &["--segment", "5000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = Csv::read(&out.join("segments.csv"));
    assert_eq!(csv.rows.len(), 1);
    for key in [
        "p95_norm_left",
        "p95_norm_right",
        "dafc_left",
        "dafc_right",
        "lr_difference_pct",
        "iri_left_m_per_km",
        "iri_right_m_per_km",
    ] {
        assert_eq!(csv.f64s(key)[0], summary_number(&out, key), "{key}");
    }
}

#[test]
fn no_segment_flag_no_segment_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = simulate(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["segments.csv", "segments.svg", "segments.png"] {
        assert!(!out.join(f).exists(), "{f}");
    }
}

#[test]
fn bad_segment_is_a_one_line_input_error() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["0", "-5", "inf", "nan", "0.01"] {
        let out = dir.path().join(format!("run{bad}"));
        let o = simulate(&out, &["--segment", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim_end().lines().count(), 1, "{bad}: {e}");
        assert!(e.contains("--segment"), "{bad}: {e}");
        assert!(!out.exists(), "{bad}");
    }
}

#[test]
fn segment_iris_are_road_analyze_segments() {
    // The same section of a road file cut in 300 m: simulate's segment IRIs are
    // `road analyze --segment 300`'s (one continuous filter over the section, the
    // same boundaries), to the last digits JSON parsing keeps.
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("road.csv");
    let o = run(&[
        "road",
        "generate",
        "--iri",
        "2.5",
        "--seed",
        "7",
        "--out",
        road.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("run");
    let o = run(&[
        "simulate",
        "--road",
        road.to_str().unwrap(),
        "--section",
        "100:1100",
        "--speed",
        "80",
        "--crossfall",
        "0",
        "--segment",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = Csv::read(&out.join("segments.csv"));
    let o = run(&[
        "road",
        "analyze",
        road.to_str().unwrap(),
        "--section",
        "100:1100",
        "--segment",
        "300",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (t, name) in ["left", "right"].into_iter().enumerate() {
        let segs = json["tracks"][t]["segments"].as_array().unwrap();
        let ours = csv.f64s(&format!("iri_{name}_m_per_km"));
        assert_eq!(segs.len(), 4);
        assert_eq!(ours.len(), 4);
        for (s, theirs) in ours.iter().zip(segs) {
            let v = theirs["iri_m_per_km"].as_f64().unwrap();
            assert!((s - v).abs() < 1e-14 * v, "{name}: {s} vs {v}");
        }
        let from: Vec<f64> = segs.iter().map(|s| s["from_m"].as_f64().unwrap()).collect();
        assert_eq!(from, csv.f64s("from_m"));
    }
}
