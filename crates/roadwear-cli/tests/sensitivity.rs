//! `roadwear sensitivity`: the perturbed vehicles are the vehicles a user would
//! write by hand, every layout runs, the numbers do not depend on threads, the
//! Morris indices are the elementary effects of the points, bad keys are named.

use std::fs;
use std::path::Path;

use crate::util::{Csv, run, stderr};

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// Run `sensitivity` on `text` (written as `dir/sens.toml`) into `dir/<out>`.
fn sensitivity(dir: &Path, text: &str, out: &str, threads: &str) -> std::path::PathBuf {
    let file = dir.join("sens.toml");
    fs::write(&file, text).unwrap();
    let o = dir.join(out);
    let r = run(&[
        "sensitivity",
        file.to_str().unwrap(),
        "--out",
        o.to_str().unwrap(),
        "--threads",
        threads,
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    o
}

fn simulate_lr(dir: &Path, vehicle: &str, out: &str) -> f64 {
    let o = dir.join(out);
    let r = run(&[
        "simulate",
        "--iri",
        "2",
        "--seed",
        "1",
        "--speed",
        "80",
        "--crossfall",
        "3",
        "--length",
        "300",
        "--vehicle",
        vehicle,
        "--out",
        o.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    json(&o.join("summary.json"))["lr_difference_pct"]
        .as_f64()
        .unwrap()
}

#[test]
fn a_group_spring_step_is_the_hand_written_vehicle_with_both_springs_changed() {
    let dir = tempfile::tempdir().unwrap();
    let base = roadwear_io::presets::get("rigid-6x4").unwrap();
    let k = base.units[0].axles[1].spring_n_per_m;
    let text = format!(
        "vehicle = \"rigid-6x4\"\ncrossfall_pct = 3\niri_m_per_km = 2\nlength_m = 300\nmethod = \"oat\"\n\
         outputs = [\"lr_difference_pct\"]\n[vary]\n\"units[0].axles[1].spring_n_per_m\" = {{ range = [{}, {}] }}\n",
        0.8 * k,
        1.2 * k
    );
    let out = sensitivity(dir.path(), &text, "s", "2");
    let pts = Csv::read(&out.join("points.csv"));
    let lr = pts.f64s("lr_difference_pct");
    assert_eq!(pts.rows.len(), 3);
    // By hand: both drive axles' springs at 0.8 k (a load-sharing group has one spring).
    let mut v = base.clone();
    v.units[0].axles[1].spring_n_per_m = 0.8 * k;
    v.units[0].axles[2].spring_n_per_m = 0.8 * k;
    let file = dir.path().join("soft.toml");
    fs::write(&file, toml::to_string(&v).unwrap()).unwrap();
    assert_eq!(lr[0], simulate_lr(dir.path(), "rigid-6x4", "base"));
    assert_eq!(
        lr[1],
        simulate_lr(dir.path(), file.to_str().unwrap(), "soft")
    );
    let oat = Csv::read(&out.join("oat.csv"));
    let d = oat.f64s("delta_y")[0];
    assert_eq!(d, lr[2] - lr[1]);
    for f in ["oat.csv", "tornado.svg", "tornado.png", "summary.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert!(!out.join("morris.csv").exists());
}

#[test]
fn a_semitrailer_runs_morris_and_its_indices_are_the_points_effects() {
    let dir = tempfile::tempdir().unwrap();
    let text = "vehicle = \"tractor-semitrailer-3s3\"\ncrossfall_pct = 3\niri_m_per_km = 2\nlength_m = 200\n\
                trajectories = 4\nlevels = 4\noutputs = [\"p95_norm_left\", \"lr_difference_pct\"]\n[vary]\n\
                \"units[1].mass_kg\" = \"±10%\"\n\"couplings[0].roll_stiffness_n_m_per_rad\" = \"±20%\"\n\
                \"units[0].axles[0].tyre_stiffness_n_per_m\" = { step = 100000 }\n";
    let a = sensitivity(dir.path(), text, "a", "1");
    let b = sensitivity(dir.path(), text, "b", "2");
    for f in [
        "points.csv",
        "oat.csv",
        "morris.csv",
        "morris_convergence.csv",
        "tornado.svg",
        "morris.svg",
    ] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs by threads"
        );
    }
    // μ* from the points by hand: consecutive points of a trajectory differ in one key;
    // EE = Δy / (Δx / (high − low)).
    let pts = Csv::read(&a.join("points.csv"));
    let keys = [
        "units[1].mass_kg",
        "couplings[0].roll_stiffness_n_m_per_rad",
        "units[0].axles[0].tyre_stiffness_n_per_m",
    ];
    let m = pts.col("method");
    let rows: Vec<&Vec<String>> = pts.rows.iter().filter(|r| r[m] == "morris").collect();
    assert_eq!(rows.len(), 4 * 4);
    let morris = Csv::read(&a.join("morris.csv"));
    let (ko, kk, kl, kh, km) = (
        morris.col("output"),
        morris.col("key"),
        morris.col("low"),
        morris.col("high"),
        morris.col("mu_star"),
    );
    for out in ["p95_norm_left", "lr_difference_pct"] {
        let y = pts.col(out);
        for (i, key) in keys.iter().enumerate() {
            let c = pts.col(key);
            let row = morris
                .rows
                .iter()
                .find(|r| r[ko] == out && r[kk] == *key)
                .unwrap();
            let range: f64 = row[kh].parse::<f64>().unwrap() - row[kl].parse::<f64>().unwrap();
            let mut sum = 0.0;
            for t in 0..4 {
                for s in 0..3 {
                    let (p, q) = (rows[t * 4 + s], rows[t * 4 + s + 1]);
                    let dx: f64 = q[c].parse::<f64>().unwrap() - p[c].parse::<f64>().unwrap();
                    if dx != 0.0 {
                        let dy: f64 = q[y].parse::<f64>().unwrap() - p[y].parse::<f64>().unwrap();
                        sum += (dy / (dx / range)).abs();
                    }
                }
            }
            let mu_star: f64 = row[km].parse().unwrap();
            assert!(
                (mu_star - sum / 4.0).abs() <= 1e-9 * mu_star.abs().max(1e-12),
                "{out} {key}: {mu_star} vs {}",
                sum / 4.0
            );
            let _ = i;
        }
    }
    let s = json(&a.join("summary.json"));
    assert_eq!(s["runs"].as_u64(), Some(7 + 16));
    assert_eq!(s["morris_delta"].as_f64(), Some(4.0 / 6.0));
}

#[test]
fn on_a_level_road_file_only_the_statics_matter() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("distance_m,left_m,right_m\n");
    for i in 0..=12_000 {
        csv.push_str(&format!("{},0,0\n", i as f64 * 0.1 / 2.0));
    }
    fs::write(dir.path().join("flat.csv"), csv).unwrap();
    let text = "crossfall_pct = 3\nroad_file = \"flat.csv\"\nlength_m = 300\nmethod = \"oat\"\n[vary]\n\
                i_sr = \"±10%\"\nc_r = \"±10%\"\n\"units[0].axles[1].roll_inertia_kg_m2\" = \"±10%\"\nh = \"±10%\"\n";
    let out = sensitivity(dir.path(), text, "s", "2");
    let oat = Csv::read(&out.join("oat.csv"));
    let (o, k, e) = (oat.col("output"), oat.col("key"), oat.col("elasticity"));
    for r in oat.rows.iter().filter(|r| r[o] == "lr_difference_pct") {
        let el: f64 = r[e].parse().unwrap();
        if r[k] == "h" {
            assert!(el > 0.5, "h: {el}");
        } else {
            assert!(el.abs() < 1e-9, "{}: {el}", r[k]);
        }
    }
    // Ranked: h first.
    assert_eq!(oat.rows[0][k], "h");
}

#[test]
fn bad_keys_are_named_with_their_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    let cases = [
        (
            "iri_m_per_km = 2\n[vary]\nm_x = \"±10%\"\n",
            "bad.toml:3: field `vary.m_x`: found an unknown key",
            "(did you mean `m_s`?)",
        ),
        (
            "vehicle = \"rigid-6x4\"\niri_m_per_km = 2\n[vary]\n\"units[0].axles[3].mass_kg\" = \"±10%\"\n",
            "bad.toml:4: field `vary.units[0].axles[3].mass_kg`",
            "did you mean",
        ),
        (
            "iri_m_per_km = 2\n[vary]\nh = { range = [0.1, 2] }\n",
            "bad.toml:3: field `vary.h`",
            "a step that keeps the vehicle valid",
        ),
        (
            "iri_m_per_km = 2\nvary_all = \"10 %\"\n",
            "bad.toml:2: field `vary_all`",
            "a relative step",
        ),
    ];
    for (text, want, also) in cases {
        fs::write(&file, text).unwrap();
        let o = run(&[
            "sensitivity",
            file.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let e = stderr(&o);
        assert!(e.contains(want) && e.contains(also), "{text:?}\n{e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(!dir.path().join("o").exists());
    }
}
