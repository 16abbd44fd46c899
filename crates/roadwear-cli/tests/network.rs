//! `roadwear network` and the geometry along the road of `simulate` (MODEL.md 7.2):
//! a broken section is reported and skipped, thread counts give the same bytes, the
//! network's segments are `simulate --segment`'s, the fleet's ESALs add up, the
//! GeoJSON follows the geometry, and a constant geometry file is `--crossfall`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::util::{Csv, run, stderr};

/// A generated road `name.csv` (IRI `iri`, 600 m after 100 m, 0.1 m) in `dir`.
fn road(dir: &Path, name: &str, iri: &str, seed: &str) -> PathBuf {
    let path = dir.join(format!("{name}.csv"));
    let o = run(&[
        "road",
        "generate",
        "--iri",
        iri,
        "--length",
        "600",
        "--dx",
        "0.1",
        "--seed",
        seed,
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    path
}

const GEOMETRY: &str = "distance_m,crossfall_pct,curvature_1_per_m,latitude_deg,longitude_deg\n\
0,3,0,-25.70,28.20\n\
250,3,0,-25.6978,28.2\n\
310,-2,0.0025,-25.6972,28.2001\n\
710,-2,0.0025,-25.6937,28.2020\n";

/// A network of three sections (the middle one's profile broken) and a fleet of two.
fn network(dir: &Path) -> PathBuf {
    road(dir, "a", "2", "3");
    road(dir, "c", "3", "4");
    fs::write(dir.join("a-geometry.csv"), GEOMETRY).unwrap();
    // The sample at 1 m with its left elevation unreadable.
    let broken: String = fs::read_to_string(dir.join("c.csv"))
        .unwrap()
        .lines()
        .map(|l| match l.strip_prefix("1,") {
            Some(rest) => format!("1,not-a-number,{}\n", rest.split_once(',').unwrap().1),
            None => format!("{l}\n"),
        })
        .collect();
    fs::write(dir.join("b.csv"), broken).unwrap();
    let text = "segment_m = 100\n\
[[sections]]\nid = \"A\"\nprofile = \"a.csv\"\ngeometry = \"a-geometry.csv\"\ndirection = \"north\"\nlane = \"1\"\n\
[[sections]]\nid = \"B\"\nprofile = \"b.csv\"\ncrossfall_pct = 2\n\
[[sections]]\nid = \"C\"\nprofile = \"c.csv\"\ncrossfall_pct = 2.5\nspeed_kmh = 60\n\
[[fleet]]\nvehicle = \"paper-4x2\"\ntrucks_per_day = 300\nspeed_kmh = 80\n\
[[fleet]]\nvehicle = \"rigid-6x4\"\ntrucks_per_day = 120\nspeed_kmh = 70\n";
    let path = dir.join("network.toml");
    fs::write(&path, text).unwrap();
    path
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn a_broken_section_is_skipped_and_thread_counts_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let net = network(dir.path());
    let out1 = dir.path().join("out1");
    let out2 = dir.path().join("out2");
    let o1 = run(&[
        "network",
        net.to_str().unwrap(),
        "--out",
        out1.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    let o2 = run(&[
        "network",
        net.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    // The broken section fails the command (exit 1), names itself and its file's line.
    assert_eq!(o1.status.code(), Some(1), "{}", stderr(&o1));
    assert_eq!(o2.status.code(), Some(1), "{}", stderr(&o2));
    let err = stderr(&o1);
    assert!(err.contains("section `B` failed"), "{err}");
    assert!(err.contains("b.csv:"), "{err}");
    assert!(err.contains("1 of 3 sections failed"), "{err}");
    // The other two are written, identically for both thread counts.
    let (f1, f2) = (files(&out1), files(&out2));
    assert_eq!(f1, f2);
    let names: Vec<&str> = f1.iter().map(|(n, _)| n.as_str()).collect();
    for want in [
        "segments.csv",
        "fleet.csv",
        "summary.json",
        "network.geojson",
        "map-A.svg",
        "map-C.png",
    ] {
        assert!(names.contains(&want), "{names:?}");
    }
    assert!(!names.contains(&"map-B.svg"));
    let summary: serde_json::Value =
        serde_json::from_slice(&fs::read(out1.join("summary.json")).unwrap()).unwrap();
    let status: Vec<&str> = summary["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["done", "failed", "done"]);
    assert!(
        summary["sections"][1]["error"]
            .as_str()
            .unwrap()
            .contains("not-a-number")
    );
}

#[test]
fn network_segments_are_simulate_segments_and_the_fleet_adds_up() {
    let dir = tempfile::tempdir().unwrap();
    let net = network(dir.path());
    let out = dir.path().join("out");
    let o = run(&[
        "network",
        net.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let segs = Csv::read(&out.join("segments.csv"));
    let fleet = Csv::read(&out.join("fleet.csv"));
    // Section A with the 6x4 against `simulate --segment 100` over the same stations
    // (the fleet's common section ends where the longer vehicle's last station is).
    let summary: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("summary.json")).unwrap()).unwrap();
    let sec = &summary["sections"][0]["section_m"];
    let (from, to) = (sec[0].as_f64().unwrap(), sec[1].as_f64().unwrap());
    let sim = dir.path().join("sim");
    let a = dir.path().join("a.csv");
    let geometry = dir.path().join("a-geometry.csv");
    let o = run(&[
        "simulate",
        "--road",
        a.to_str().unwrap(),
        "--geometry",
        geometry.to_str().unwrap(),
        "--vehicle",
        "rigid-6x4",
        "--speed",
        "70",
        "--section",
        &format!("{from}:{to}"),
        "--segment",
        "100",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let single = Csv::read(&sim.join("segments.csv"));
    let rows: Vec<&Vec<String>> = segs
        .rows
        .iter()
        .filter(|r| r[segs.col("section_id")] == "A" && r[segs.col("vehicle")] == "rigid-6x4")
        .collect();
    assert_eq!(rows.len(), single.rows.len());
    for name in [
        "p95_norm_left",
        "p95_norm_right",
        "dafc_left",
        "esal_right",
        "crossfall_pct_mean",
    ] {
        let want = single.f64s(name);
        for (r, w) in rows.iter().zip(&want) {
            let got: f64 = r[segs.col(name)].parse().unwrap();
            assert!(
                (got - w).abs() <= 1e-12 * w.abs().max(1.0),
                "{name}: {got} vs {w}"
            );
        }
    }
    // fleet ESALs per day = Σ trucks per day × ESALs per pass, per segment and path.
    for (i, row) in fleet.rows.iter().enumerate() {
        let (id, from_m) = (&row[fleet.col("section_id")], &row[fleet.col("from_m")]);
        for (side, col) in [
            ("left", "esal_per_day_left"),
            ("right", "esal_per_day_right"),
        ] {
            let mut want = 0.0;
            for (veh, trucks) in [("paper-4x2", 300.0), ("rigid-6x4", 120.0)] {
                let r = segs
                    .rows
                    .iter()
                    .find(|r| {
                        &r[segs.col("section_id")] == id
                            && &r[segs.col("from_m")] == from_m
                            && r[segs.col("vehicle")] == veh
                    })
                    .unwrap();
                want += trucks * r[segs.col(&format!("esal_{side}"))].parse::<f64>().unwrap();
            }
            let got: f64 = fleet.rows[i][fleet.col(col)].parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{id} {from_m} {side}: {got} vs {want}"
            );
        }
    }
    // The GeoJSON: one LineString per segment of A (the one section with
    // coordinates), starting where the geometry puts its first station.
    let layer: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("network.geojson")).unwrap()).unwrap();
    let features = layer["features"].as_array().unwrap();
    let a_segments = fleet.rows.iter().filter(|r| r[0] == "A").count();
    assert_eq!(features.len(), a_segments);
    let first = &features[0]["geometry"]["coordinates"][0];
    // from = 100 m: 100/250 of the way from the first point to the second.
    let lat = -25.70 + 0.4 * (-25.6978 + 25.70);
    assert!((first[1].as_f64().unwrap() - lat).abs() < 1e-12, "{first}");
    assert!((first[0].as_f64().unwrap() - 28.2).abs() < 1e-12, "{first}");
    assert_eq!(features[0]["properties"]["section_id"], "A");
}

#[test]
fn a_constant_geometry_file_is_the_crossfall_flag() {
    let dir = tempfile::tempdir().unwrap();
    let a = road(dir.path(), "a", "3", "9");
    let g = dir.path().join("g.csv");
    fs::write(&g, "distance_m,crossfall_pct\n0,2.5\n800,2.5\n").unwrap();
    let forces = |flag: &str, value: &str, out: &str| {
        let out = dir.path().join(out);
        let o = run(&[
            "simulate",
            "--road",
            a.to_str().unwrap(),
            flag,
            value,
            "--vehicle",
            "b-double",
            "--speed",
            "80",
            "--segment",
            "100",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let f = Csv::read(&out.join("forces.csv"));
        let s = Csv::read(&out.join("segments.csv"));
        (f.rows, s.rows)
    };
    assert_eq!(
        forces("--crossfall", "2.5", "o1"),
        forces("--geometry", g.to_str().unwrap(), "o2")
    );
}

#[test]
fn geometry_columns_in_the_profile_are_a_geometry_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = road(dir.path(), "a", "2", "5");
    let geometry = dir.path().join("g.csv");
    // The same geometry as columns of the profile: interpolated at every sample.
    let text = fs::read_to_string(&a).unwrap();
    let cross = |x: f64| {
        if x <= 250.0 {
            3.0
        } else if x >= 310.0 {
            -2.0
        } else {
            3.0 - 5.0 * (x - 250.0) / 60.0
        }
    };
    let mut with = String::new();
    for line in text.lines() {
        if line.starts_with('#') {
            continue;
        }
        if line.starts_with("distance_m") {
            with.push_str("distance_m,left_m,right_m,crossfall_pct\n");
            continue;
        }
        let x: f64 = line.split(',').next().unwrap().parse().unwrap();
        with.push_str(&format!("{line},{}\n", cross(x)));
    }
    let b = dir.path().join("b.csv");
    fs::write(&b, with).unwrap();
    fs::write(
        &geometry,
        "distance_m,crossfall_pct\n0,3\n250,3\n310,-2\n710,-2\n",
    )
    .unwrap();
    let run_on = |args: &[&str], out: &str| {
        let out = dir.path().join(out);
        let mut all = vec!["simulate", "--speed", "80", "--out", out.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = run(&all);
        assert!(o.status.success(), "{}", stderr(&o));
        Csv::read(&out.join("forces.csv"))
    };
    let from_file = run_on(
        &[
            "--road",
            a.to_str().unwrap(),
            "--geometry",
            geometry.to_str().unwrap(),
        ],
        "o1",
    );
    let from_columns = run_on(&["--road", b.to_str().unwrap()], "o2");
    for name in ["front_left_n", "rear_right_n"] {
        let (x, y) = (from_file.f64s(name), from_columns.f64s(name));
        let worst = x
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs() / q)
            .fold(0.0, f64::max);
        // The columns sample the same piecewise-linear crossfall at 0.1 m (every knot
        // is on a sample): the same geometry, by two routes that round differently.
        assert!(worst < 1e-9, "{name}: {worst:e}");
    }
    // Neither crossfall nor geometry: a clear error.
    let o = run(&[
        "simulate",
        "--road",
        a.to_str().unwrap(),
        "--speed",
        "80",
        "--out",
        dir.path().join("o3").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--crossfall PCT or --geometry FILE"),
        "{}",
        stderr(&o)
    );
}

/// `roadwear network NET --stream MODE` into `DIR/out-MODE`, which must exit 1
/// (a section failed, the others written); the output folder.
fn streamed_or_whole(net: &Path, dir: &Path, mode: &str) -> PathBuf {
    let out = dir.join(format!("out-{mode}"));
    let o = run(&[
        "network",
        net.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--stream",
        mode,
    ]);
    assert_eq!(o.status.code(), Some(1), "{mode}: {}", stderr(&o));
    out
}

#[test]
fn streamed_sections_give_the_bytes_of_sections_held_whole() {
    let dir = tempfile::tempdir().unwrap();
    let net = network(dir.path());
    let out = |mode: &str| streamed_or_whole(&net, dir.path(), mode);
    let (whole, streamed) = (out("never"), out("always"));
    // The summary too: the whole sections' p95s and every warning.
    for f in [
        "segments.csv",
        "fleet.csv",
        "network.geojson",
        "summary.json",
    ] {
        assert_eq!(
            fs::read(whole.join(f)).unwrap(),
            fs::read(streamed.join(f)).unwrap(),
            "{f}"
        );
    }
    // The broken file fails the same way, with its line, when streamed.
    let summary: serde_json::Value =
        serde_json::from_slice(&fs::read(streamed.join("summary.json")).unwrap()).unwrap();
    let why = summary["sections"][1]["error"].as_str().unwrap();
    assert!(
        why.contains("b.csv:") && why.contains("not-a-number"),
        "{why}"
    );
}

/// A one-track profile is refused as a network section whether it is streamed or
/// held whole (streamed, it had run with one track as both wheel paths).
#[test]
fn a_one_track_section_is_refused_streamed_or_whole() {
    let dir = tempfile::tempdir().unwrap();
    let two = fs::read_to_string(road(dir.path(), "a", "2", "3")).unwrap();
    let one: String = two
        .lines()
        .map(|l| match l.rsplit_once(',') {
            Some((first, _)) if !l.starts_with('#') => format!("{first}\n"),
            _ => format!("{l}\n"),
        })
        .collect();
    fs::write(dir.path().join("one.csv"), one).unwrap();
    let net = dir.path().join("one.toml");
    let text = "[[sections]]\nid = \"ONE\"\nprofile = \"one.csv\"\ncrossfall_pct = 2\n\
[[fleet]]\nvehicle = \"paper-4x2\"\ntrucks_per_day = 100\nspeed_kmh = 80\n";
    fs::write(&net, text).unwrap();
    for mode in ["never", "always"] {
        let out = streamed_or_whole(&net, dir.path(), mode);
        let summary: serde_json::Value =
            serde_json::from_slice(&fs::read(out.join("summary.json")).unwrap()).unwrap();
        let why = summary["sections"][0]["error"].as_str().unwrap();
        assert!(why.contains("one track"), "{mode}: {why}");
    }
}
