//! `sweep --shard I/N` and `roadwear merge`: the merged shards are the unsharded
//! run's files byte for byte, whatever N; bad shards are refused.

use std::fs;
use std::path::{Path, PathBuf};

use crate::util::{bin, run, stderr};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A short study with a given profile among synthetic roads, over two batches
/// of realizations (17 > 16), so shards cut across every kind of task.
fn study(dir: &Path, seed: u64) -> PathBuf {
    let road = dir.join("road.csv");
    let o = run(&[
        "road",
        "generate",
        "--iri",
        "3",
        "--seed",
        "5",
        "--length",
        "300",
        "--out",
        s(&road),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = dir.join("study.toml");
    fs::write(
        &p,
        format!(
            "speeds_kmh = [80]\ncrossfalls_pct = [0, 3]\nrealizations = 17\nseed = {seed}\n\
             [roads]\niri_m_per_km = [2, 6]\nfiles = [\"road.csv\"]\n[road]\nlength_m = 150\nlead_in_m = 20\n"
        ),
    )
    .unwrap();
    p
}

/// Run `roadwear` in `dir` (so the study's path is the same text in every run).
fn run_in(dir: &Path, args: &[&str]) -> std::process::Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// Every file of `dir`, sorted by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb));
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Run the `n` shards of `study.toml` in `dir` into `shards-n/i`, merge them
/// into `merged-n`; the shard folders.
fn shard_and_merge(dir: &Path, n: usize) -> Vec<String> {
    shard_and_merge_with(dir, n, &[], "")
}

/// [`shard_and_merge`] with `flags` on each shard, into `shards-n{tag}/i` and
/// `merged-n{tag}`.
fn shard_and_merge_with(dir: &Path, n: usize, flags: &[&str], tag: &str) -> Vec<String> {
    let dirs: Vec<String> = (1..=n).map(|i| format!("shards-{n}{tag}/{i}")).collect();
    for (i, d) in dirs.iter().enumerate() {
        let shard = format!("{}/{n}", i + 1);
        let mut args = vec!["sweep", "study.toml", "--shard", &shard, "--out", d];
        args.extend_from_slice(flags);
        ok(&run_in(dir, &args));
    }
    let mut args = vec!["merge".to_string()];
    // In reverse: merge orders the shards itself.
    args.extend(dirs.iter().rev().cloned());
    args.extend(["--out".into(), format!("merged-{n}{tag}")]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&run_in(dir, &args));
    dirs
}

#[test]
fn merged_shards_are_the_unsharded_run_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    study(dir, 1);
    ok(&run_in(dir, &["sweep", "study.toml", "--out", "whole"]));
    let whole = files(&dir.join("whole"));
    let names: Vec<&str> = whole.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "cells.csv",
            "cells.csv.meta.json",
            "figure.png",
            "figure.svg",
            "runs.csv",
            "runs.csv.meta.json",
            "summary.json"
        ]
    );
    // 2 groups × (1 profile + 17 realizations) tasks; 2 × (1 + 2 × 17) rows.
    let runs = String::from_utf8(whole[4].1.clone()).unwrap();
    assert_eq!(runs.lines().filter(|l| !l.starts_with('#')).count(), 1 + 70);
    for n in [3, 2, 5] {
        let shards = shard_and_merge(dir, n);
        assert_same_files(&dir.join("whole"), &dir.join(format!("merged-{n}")));
        // Each shard's runs.csv holds its own rows in the unsharded order; together,
        // every row once.
        let want: Vec<&str> = runs
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .collect();
        let mut all: Vec<String> = Vec::new();
        for d in &shards {
            let text = fs::read_to_string(dir.join(d).join("runs.csv")).unwrap();
            let mine: Vec<&str> = text
                .lines()
                .filter(|l| !l.starts_with('#'))
                .skip(1)
                .collect();
            let mut at = want.iter();
            assert!(
                mine.iter().all(|row| at.any(|w| w == row)),
                "{d}: rows out of the unsharded order"
            );
            all.extend(mine.iter().map(|r| r.to_string()));
        }
        all.sort();
        let mut sorted: Vec<String> = want.iter().map(|r| r.to_string()).collect();
        sorted.sort();
        assert_eq!(all, sorted, "N = {n}");
    }
    // The summary carries no timing (it would differ run to run).
    let sum = fs::read_to_string(dir.join("whole/summary.json")).unwrap();
    assert!(
        !sum.contains("elapsed") && !sum.contains("threads"),
        "{sum}"
    );
    // A shard's manifest: its place in the study.
    let m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("shards-3/2/shard.json")).unwrap())
            .unwrap();
    assert_eq!(m["shard"], "2/3");
    assert_eq!(m["tasks"], 36);
    assert_eq!(m["task_range"], serde_json::json!([12, 24]));
    assert_eq!(m["complete"], true);
}

/// Every table format: the merge writes the tables as the shards' flags say,
/// the same files as the unsharded run with those flags (sidecars with the
/// whole study's row count, Parquet files byte for byte).
#[test]
fn merged_shards_match_the_unsharded_run_in_every_table_format() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    study(dir, 1);
    let cases: [(&[&str], &str, &[&str]); 3] = [
        (&["--csv-comments"], "comments", &["cells.csv", "runs.csv"]),
        (
            &["--format", "parquet"],
            "parquet",
            &["cells.parquet", "runs.parquet"],
        ),
        (
            &["--format", "both"],
            "both",
            &[
                "cells.csv",
                "cells.csv.meta.json",
                "cells.parquet",
                "runs.csv",
                "runs.csv.meta.json",
                "runs.parquet",
            ],
        ),
    ];
    for (flags, tag, tables) in cases {
        let whole = format!("whole-{tag}");
        let mut args = vec!["sweep", "study.toml", "--out", &whole];
        args.extend_from_slice(flags);
        ok(&run_in(dir, &args));
        let names: Vec<String> = files(&dir.join(&whole)).into_iter().map(|f| f.0).collect();
        let mut want: Vec<&str> = tables.to_vec();
        want.extend(["figure.png", "figure.svg", "summary.json"]);
        want.sort();
        assert_eq!(names, want, "{flags:?}");
        shard_and_merge_with(dir, 2, flags, &format!("-{tag}"));
        assert_same_files(&dir.join(&whole), &dir.join(format!("merged-2-{tag}")));
        let m: serde_json::Value = serde_json::from_str(
            &fs::read_to_string(dir.join(format!("shards-2-{tag}/1/shard.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(
            m["tables"]["csv_comments"],
            flags.contains(&"--csv-comments")
        );
    }
    // The sidecar of the merged runs.csv counts the whole study's 70 rows.
    let meta: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(dir.join("merged-2-both/runs.csv.meta.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(meta["rows"], 70, "{meta}");
    // Shards run with different table flags are not merged.
    let o = run_in(
        dir,
        &[
            "merge",
            "shards-2-both/1",
            "shards-2-parquet/2",
            "--out",
            "m",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shards of different table flags")
            && stderr(&o).contains("--format parquet"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("m").exists());
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    study(dir, 1);
    for i in 1..=3 {
        ok(&run_in(
            dir,
            &[
                "sweep",
                "study.toml",
                "--shard",
                &format!("{i}/3"),
                "--out",
                &format!("a{i}"),
            ],
        ));
    }
    let refused = |args: &[&str], want: &str| {
        let o = run_in(dir, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: want {want:?} in {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.join("m").exists(), "nothing written on a refusal");
    };
    refused(
        &["merge", "a1", "a3", "--out", "m"],
        "missing shard 2/3 of 3",
    );
    refused(
        &["merge", "a1", "a2", "a2", "a3", "--out", "m"],
        "shard 2/3 given twice: a2 and a2",
    );
    refused(
        &["merge", "a1", "a2", "study.toml", "--out", "m"],
        "a shard folder, written by `--shard I/N`",
    );
    // A shard of another study (another seed) among them.
    let other = dir.join("other");
    fs::create_dir(&other).unwrap();
    study(&other, 2);
    ok(&run_in(
        &other,
        &["sweep", "study.toml", "--shard", "2/3", "--out", "b2"],
    ));
    refused(
        &["merge", "a1", "other/b2", "a3", "--out", "m"],
        "is a shard of a different study than a1",
    );
    // Shards of another N.
    ok(&run_in(
        dir,
        &["sweep", "study.toml", "--shard", "2/4", "--out", "c2"],
    ));
    refused(
        &["merge", "a1", "c2", "a3", "--out", "m"],
        "c2 is shard 2/4 but a1 is shard 1/3",
    );
    // The study file changed since the shards ran.
    let text = fs::read_to_string(dir.join("study.toml")).unwrap();
    fs::write(dir.join("study.toml"), text.replace("seed = 1", "seed = 3")).unwrap();
    refused(
        &["merge", "a1", "a2", "a3", "--out", "m"],
        "not the study the shards ran",
    );
    fs::write(dir.join("study.toml"), text).unwrap();
    // A truncated runs file.
    let bin = dir.join("a2/shard-runs.bin");
    let bytes = fs::read(&bin).unwrap();
    fs::write(&bin, &bytes[..bytes.len() - 1]).unwrap();
    refused(
        &["merge", "a1", "a2", "a3", "--out", "m"],
        "truncated shard",
    );
    fs::write(&bin, &bytes).unwrap();
    ok(&run_in(dir, &["merge", "a1", "a2", "a3", "--out", "m"]));
}

#[test]
fn shard_auto_reads_a_slurm_array_task() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    study(dir, 1);
    for id in 0..2 {
        let o = bin()
            .current_dir(dir)
            .args([
                "sweep",
                "study.toml",
                "--shard",
                "auto",
                "--out",
                &format!("auto{id}"),
            ])
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .env_remove("JOB_COMPLETION_INDEX")
            .env_remove("AWS_BATCH_JOB_ARRAY_INDEX")
            .output()
            .unwrap();
        ok(&o);
        ok(&run_in(
            dir,
            &[
                "sweep",
                "study.toml",
                "--shard",
                &format!("{}/2", id + 1),
                "--out",
                &format!("fixed{id}"),
            ],
        ));
        let (a, b) = (
            dir.join(format!("auto{id}")),
            dir.join(format!("fixed{id}")),
        );
        for f in ["runs.csv", "shard-runs.bin", "shard-reasons.bin"] {
            assert!(
                fs::read(a.join(f)).unwrap() == fs::read(b.join(f)).unwrap(),
                "{f}"
            );
        }
        // The manifests differ only in the timing.
        let manifest = |d: &Path| {
            let mut v: serde_json::Value =
                serde_json::from_str(&fs::read_to_string(d.join("shard.json")).unwrap()).unwrap();
            v["elapsed_s"] = 0.into();
            v
        };
        assert_eq!(manifest(&a), manifest(&b));
        assert_eq!(manifest(&a)["shard"], format!("{}/2", id + 1));
    }
    // A Kubernetes Indexed Job needs --shards N.
    let o = bin()
        .current_dir(dir)
        .args(["sweep", "study.toml", "--shard", "auto", "--out", "k"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("AWS_BATCH_JOB_ARRAY_INDEX")
        .env("JOB_COMPLETION_INDEX", "1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("add --shards N"), "{}", stderr(&o));
    // Outside an array task.
    let o = bin()
        .current_dir(dir)
        .args(["sweep", "study.toml", "--shard", "auto", "--out", "k"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("AWS_BATCH_JOB_ARRAY_INDEX")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("none of SLURM_ARRAY_TASK_ID"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_shard_flags_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    study(dir, 1);
    for (flag, want) in [
        ("0/3", "from 1 to 3"),
        ("4/3", "from 1 to 3"),
        ("a/b", "expected I/N"),
        ("3", "expected I/N"),
        ("1/0", "from 1 to"),
    ] {
        let o = run_in(dir, &["sweep", "study.toml", "--shard", flag, "--out", "x"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert!(
            err.contains("--shard") && err.contains(want),
            "{flag}: {err}"
        );
        assert!(!dir.join("x").exists());
    }
    let o = run_in(
        dir,
        &[
            "sweep",
            "study.toml",
            "--shard",
            "1/3",
            "--shards",
            "4",
            "--out",
            "x",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--shards 4 disagrees with --shard 1/3"));
}

#[test]
fn merged_paper_shards_are_the_unsharded_paper_run() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    ok(&run_in(dir, &["paper", "--out", "whole"]));
    for i in 1..=2 {
        ok(&run_in(
            dir,
            &[
                "paper",
                "--shard",
                &format!("{i}/2"),
                "--out",
                &format!("p{i}"),
            ],
        ));
    }
    ok(&run_in(dir, &["merge", "p2", "p1", "--out", "merged"]));
    assert_same_files(&dir.join("whole"), &dir.join("merged"));
    assert_eq!(files(&dir.join("merged")).len(), 10);
    // A paper shard and a sweep shard do not mix.
    study(dir, 1);
    ok(&run_in(
        dir,
        &["sweep", "study.toml", "--shard", "2/2", "--out", "s2"],
    ));
    let o = run_in(dir, &["merge", "p1", "s2", "--out", "m"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("shards of different commands"),
        "{}",
        stderr(&o)
    );
}

/// Three sections (the first with coordinates, the second's profile broken, the
/// third at its own speed) and a fleet of two, as tests/network.rs's network.
fn network(dir: &Path) {
    for (name, iri, seed) in [("a", "2", "3"), ("c", "3", "4")] {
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
            s(&dir.join(format!("{name}.csv"))),
        ]);
        ok(&o);
    }
    fs::write(
        dir.join("a-geometry.csv"),
        "distance_m,crossfall_pct,curvature_1_per_m,latitude_deg,longitude_deg\n\
         0,3,0,-25.70,28.20\n250,3,0,-25.6978,28.2\n310,-2,0.0025,-25.6972,28.2001\n\
         710,-2,0.0025,-25.6937,28.2020\n",
    )
    .unwrap();
    let broken: String = fs::read_to_string(dir.join("c.csv"))
        .unwrap()
        .lines()
        .map(|l| match l.strip_prefix("1,") {
            Some(rest) => format!("1,not-a-number,{}\n", rest.split_once(',').unwrap().1),
            None => format!("{l}\n"),
        })
        .collect();
    fs::write(dir.join("b.csv"), broken).unwrap();
    fs::write(
        dir.join("network.toml"),
        "segment_m = 100\n\
         [[sections]]\nid = \"A\"\nprofile = \"a.csv\"\ngeometry = \"a-geometry.csv\"\ndirection = \"north\"\nlane = \"1\"\n\
         [[sections]]\nid = \"B\"\nprofile = \"b.csv\"\ncrossfall_pct = 2\n\
         [[sections]]\nid = \"C\"\nprofile = \"c.csv\"\ncrossfall_pct = 2.5\nspeed_kmh = 60\n\
         [[fleet]]\nvehicle = \"paper-4x2\"\ntrucks_per_day = 300\nspeed_kmh = 80\n\
         [[fleet]]\nvehicle = \"rigid-6x4\"\ntrucks_per_day = 120\nspeed_kmh = 70\n",
    )
    .unwrap();
}

/// `roadwear network --shard I/N` for every I into `dir/{tag}{I}` (with
/// `flags`); each exits as the unsharded run does for its own sections (1 if the
/// broken section B is among them).
fn network_shards(dir: &Path, n: usize, flags: &[&str], tag: &str) -> Vec<String> {
    (1..=n)
        .map(|i| {
            let out = format!("{tag}{i}");
            let shard = format!("{i}/{n}");
            let mut args = vec!["network", "network.toml", "--shard", &shard, "--out", &out];
            args.extend_from_slice(flags);
            let o = run_in(dir, &args);
            let m: serde_json::Value = serde_json::from_str(
                &fs::read_to_string(dir.join(&out).join("shard.json")).unwrap(),
            )
            .unwrap();
            let [a, b] = [0, 1].map(|k| m["section_range"][k].as_u64().unwrap() as usize);
            // Section B (index 1) fails wherever it runs.
            let has_b = (a..b).contains(&1);
            assert_eq!(
                o.status.code(),
                Some(if has_b { 1 } else { 0 }),
                "{}",
                stderr(&o)
            );
            assert_eq!(m["complete"], true);
            assert_eq!(m["sections"], 3);
            out
        })
        .collect()
}

#[test]
fn merged_network_shards_are_the_unsharded_network_run_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    network(dir);
    for (flags, tag) in [(&[][..], "csv"), (&["--format", "both"][..], "both")] {
        let whole = format!("whole-{tag}");
        let mut args = vec!["network", "network.toml", "--out", &whole];
        args.extend_from_slice(flags);
        let o = run_in(dir, &args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let names: Vec<String> = files(&dir.join(&whole)).into_iter().map(|f| f.0).collect();
        for want in [
            "map-A.png",
            "map-C.svg",
            "network.geojson",
            "segments.csv",
            "summary.json",
        ] {
            assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
        }
        for n in [2, 3] {
            let shards = network_shards(dir, n, flags, &format!("{tag}-{n}-"));
            let merged = format!("merged-{tag}-{n}");
            let mut args = vec!["merge".to_string()];
            args.extend(shards.iter().rev().cloned());
            args.extend(["--out".into(), merged.clone()]);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = run_in(dir, &args);
            // As the unsharded run: B failed, the others are written, exit 1.
            assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
            assert!(
                stderr(&o).contains("section `B` failed") && stderr(&o).contains("b.csv:"),
                "{}",
                stderr(&o)
            );
            assert_same_files(&dir.join(&whole), &dir.join(&merged));
        }
    }
    // The three 1-section shards: 1/3 holds A, 2/3 B, 3/3 C.
    let m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("csv-3-2/shard.json")).unwrap()).unwrap();
    assert_eq!(m["section_range"], serde_json::json!([1, 2]));
    assert_eq!(m["sections_failed"], 1);
    assert_eq!(m["tables"]["format"], "csv");

    let refused = |args: &[&str], want: &str| {
        let o = run_in(dir, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: want {want:?} in {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.join("m").exists(), "nothing written on a refusal");
    };
    refused(
        &["merge", "csv-3-1", "csv-3-3", "--out", "m"],
        "missing shard 2/3 of 3",
    );
    refused(
        &[
            "merge", "csv-3-1", "csv-3-2", "csv-3-2", "csv-3-3", "--out", "m",
        ],
        "shard 2/3 given twice",
    );
    refused(
        &["merge", "csv-2-1", "both-2-2", "--out", "m"],
        "shards of different table flags",
    );
    refused(
        &["merge", "csv-3-1", "csv-2-2", "--out", "m"],
        "shards of different counts N",
    );
    // A sweep shard among network shards.
    fs::copy(dir.join("a.csv"), dir.join("road.csv")).unwrap();
    fs::write(
        dir.join("study.toml"),
        "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\nfiles = [\"road.csv\"]\n",
    )
    .unwrap();
    ok(&run_in(
        dir,
        &["sweep", "study.toml", "--shard", "2/2", "--out", "s2"],
    ));
    refused(
        &["merge", "s2", "csv-2-1", "--out", "m"],
        "csv-2-1 is a shard of `network`, s2 is not: shards of different commands",
    );
    // The network file changed since the shards ran.
    let text = fs::read_to_string(dir.join("network.toml")).unwrap();
    fs::write(
        dir.join("network.toml"),
        text.replace("trucks_per_day = 300", "trucks_per_day = 301"),
    )
    .unwrap();
    refused(
        &["merge", "csv-2-1", "csv-2-2", "--out", "m"],
        "not the network the shards ran",
    );
    fs::write(dir.join("network.toml"), text).unwrap();
}
