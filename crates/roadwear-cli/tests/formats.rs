//! Profile files through the public API: reading the test data, lossless
//! round trips (fixed cases and property tests), parsers that never panic.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use roadwear::road::{Profile, Track};
use roadwear_cli::formats::{self, Format, csv, erd};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(a: &Profile, b: &Profile) {
    assert_eq!(a.start_m.to_bits(), b.start_m.to_bits(), "start");
    assert_eq!(a.dx_m.to_bits(), b.dx_m.to_bits(), "dx");
    assert_eq!(
        a.section_m.map(|s| (s.0.to_bits(), s.1.to_bits())),
        b.section_m.map(|s| (s.0.to_bits(), s.1.to_bits()))
    );
    assert_eq!(a.title, b.title);
    assert_eq!(a.tracks.len(), b.tracks.len());
    for (x, y) in a.tracks.iter().zip(&b.tracks) {
        assert_eq!(x.name, y.name);
        assert_eq!(
            bits(&x.elevation_m),
            bits(&y.elevation_m),
            "track {}",
            x.name
        );
    }
}

fn dual(start: f64, dx: f64, n: usize) -> Profile {
    let mut p = Profile::new(
        start,
        dx,
        vec![
            Track {
                name: "left".into(),
                elevation_m: (0..n)
                    .map(|i| (i as f64 * 0.731).sin() * 2.7e-3 + 1e-9 / 3.0)
                    .collect(),
            },
            Track {
                name: "right".into(),
                elevation_m: (0..n).map(|i| (i as f64 * 0.377).cos() * -1.3e-3).collect(),
            },
        ],
    )
    .unwrap();
    p.section_m = Some((start + 100.0 * dx, start + (n - 50) as f64 * dx));
    p.title = "test road, seed 7".into();
    p
}

#[test]
fn ltpp_erd_reads_with_spacing_and_units() {
    let p = formats::read_profile(&data("ltpp_3ch.erd")).unwrap();
    // line 2 field 6: 0.0250 in XUNITS m
    assert_eq!(p.dx_m, 0.025);
    assert_eq!(p.start_m, 0.0);
    assert_eq!(p.len(), 20);
    assert_eq!(
        p.tracks.len(),
        2,
        "channels 1 and 2 are the left and right tracks"
    );
    assert_eq!(p.title, "LTPP SPS Section 06B410SF: Run 1");
    // UNITSNAM mm: the first row's 0.0000 and 1.2000 mm
    assert_eq!(p.left()[0], 0.0);
    assert_eq!(p.right()[0], 1.2 / 1000.0);
    assert_eq!(p.left()[1], 0.2433 / 1000.0);
    assert!(
        p.left().iter().chain(p.right()).all(|v| v.abs() < 5e-3),
        "mm converted to m"
    );
}

#[test]
fn golden_style_csv_with_17_digit_distances_reads() {
    let p = formats::read_profile(&data("golden_head.csv")).unwrap();
    assert_eq!(p.len(), 29);
    assert!((p.dx_m - 0.05).abs() < 1e-15);
    assert_eq!(p.left()[0], -0.002635084790134526);
    assert_eq!(p.right()[28], -0.0025606490032367563);
    assert_eq!(p.section_m, None);
}

#[test]
fn file_round_trips_are_lossless() {
    let dir = tempfile::tempdir().unwrap();
    let p = dual(0.0, 0.05, 22201);
    for name in ["road.csv", "road.erd", "ROAD.CSV", "Road.Erd"] {
        let path = dir.path().join(name);
        formats::write_profile(&path, &p, &["generator: test".into()], false).unwrap();
        let q = formats::read_profile(&path).unwrap();
        assert_same(&p, &q);
        // writing the read profile again gives the same bytes
        let again = dir.path().join(format!("again-{name}"));
        formats::write_profile(&again, &q, &["generator: test".into()], false).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&again).unwrap()
        );
    }
}

#[test]
fn format_is_sniffed_without_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = dual(5.0, 0.1, 500);
    let erd_text = erd::write(&p, &[]).unwrap();
    let csv_text = csv::write(&p, &[]).unwrap();
    std::fs::write(dir.path().join("a.profile"), erd_text).unwrap();
    std::fs::write(dir.path().join("b"), csv_text).unwrap();
    assert_same(
        &formats::read_profile(&dir.path().join("a.profile")).unwrap(),
        &p,
    );
    assert_same(&formats::read_profile(&dir.path().join("b")).unwrap(), &p);
    let e = formats::write_profile(&dir.path().join("c.txt"), &p, &[], false).unwrap_err();
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn errors_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "# c\ndistance_m,left_m,right_m\n0,1,2\n0.05,1,nan\n").unwrap();
    let e = formats::read_profile(&path).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!(
            "{}:4: field `right_m`: found `nan`, expected",
            path.display()
        )),
        "{msg}"
    );
    assert_eq!(e.exit_code(), 2);
    let e = formats::read_profile(dir.path()).unwrap_err();
    assert!(e.to_string().contains("is a directory"));
    let e = formats::read_profile(&dir.path().join("missing.csv")).unwrap_err();
    assert!(e.to_string().contains("missing.csv"));
    assert_eq!(e.exit_code(), 2);
}

/// Finite f64 of every kind: normal, subnormal, zero of either sign, tiny and huge.
fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1.0f64..1.0,
        prop::num::f64::NORMAL,
        prop::num::f64::SUBNORMAL,
        prop::num::f64::ZERO,
        (-1e-2f64..1e-2),
    ]
}

fn profile_strategy() -> impl Strategy<Value = Profile> {
    (
        -1e4f64..1e4,
        1e-3f64..10.0,
        2usize..60,
        1usize..=2,
        any::<bool>(),
        "[ -~]{0,40}",
    )
        .prop_flat_map(|(start, dx, n, ntracks, with_section, title)| {
            (
                Just((start, dx, n, with_section, title)),
                prop::collection::vec(prop::collection::vec(any_finite(), n), ntracks),
            )
        })
        .prop_map(|((start, dx, n, with_section, title), tracks)| {
            let names = ["left", "right"];
            let tracks = tracks
                .into_iter()
                .enumerate()
                .map(|(k, elevation_m)| Track {
                    name: names[k].into(),
                    elevation_m,
                })
                .collect();
            let mut p = Profile::new(start, dx, tracks).unwrap();
            if with_section {
                p.section_m = Some((start, start + (n - 1) as f64 * dx));
            }
            p.title = title.trim().to_string();
            p
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn csv_round_trip_is_bit_exact(p in profile_strategy()) {
        let q = csv::parse(&csv::write(&p, &["note".into()]).unwrap()).unwrap();
        prop_assert_eq!(q.start_m.to_bits(), p.start_m.to_bits());
        prop_assert_eq!(q.dx_m.to_bits(), p.dx_m.to_bits());
        prop_assert_eq!(q.section_m, p.section_m);
        prop_assert_eq!(&q.title, &p.title);
        for (a, b) in q.tracks.iter().zip(&p.tracks) {
            prop_assert_eq!(bits(&a.elevation_m), bits(&b.elevation_m));
        }
    }

    #[test]
    fn erd_round_trip_is_bit_exact(p in profile_strategy()) {
        let q = erd::parse(&erd::write(&p, &["note".into()]).unwrap()).unwrap();
        prop_assert_eq!(q.start_m.to_bits(), p.start_m.to_bits());
        prop_assert_eq!(q.dx_m.to_bits(), p.dx_m.to_bits());
        prop_assert_eq!(q.section_m, p.section_m);
        prop_assert_eq!(&q.title, &p.title);
        prop_assert_eq!(q.tracks.len(), p.tracks.len());
        for (a, b) in q.tracks.iter().zip(&p.tracks) {
            prop_assert_eq!(bits(&a.elevation_m), bits(&b.elevation_m));
        }
    }

    #[test]
    fn parsers_never_panic_on_arbitrary_text(s in "(?s).{0,400}") {
        let _ = csv::parse(&s);
        let _ = erd::parse(&s);
        let _ = formats::parse(&s, Format::sniff(&s));
    }

    #[test]
    fn parsers_never_panic_on_damaged_files(
        p in profile_strategy(),
        cut in 0usize..4000,
        junk in "[0-9a-zA-Z ,.#:+\\-\n]{0,12}",
    ) {
        for text in [csv::write(&p, &[]).unwrap(), erd::write(&p, &[]).unwrap()] {
            let mut at = cut.min(text.len());
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let damaged = format!("{}{}{}", &text[..at], junk, &text[at..]);
            if let Err(e) = formats::parse(&damaged, Format::sniff(&damaged)) {
                // one line, with a line number inside the text
                let msg = e.to_string();
                prop_assert!(!msg.contains('\n'));
                prop_assert!(e.line >= 1 && e.line <= damaged.lines().count().max(1) + 1, "{} for {} lines", msg, damaged.lines().count());
            }
        }
    }
}

#[test]
fn distances_printed_to_two_decimals_give_the_spacing_meant() {
    // 3000 rows 0.00 … 149.95: the mean spacing 149.95/2999 is 0.049999999999999996 in
    // floating point; the reader snaps it to 0.05, so a 3.5 m wheelbase is 70 samples.
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..3000 {
        text.push_str(&format!("{:.2},0\n", i as f64 * 0.05));
    }
    let p = roadwear_cli::formats::csv::parse(&text).unwrap();
    assert_eq!(p.dx_m, 0.05);
    // A genuinely uneven file is still refused.
    assert!(
        roadwear_cli::formats::csv::parse("distance_m,elevation_m\n0,0\n0.05,0\n0.11,0\n").is_err()
    );
}
