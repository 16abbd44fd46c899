//! Profile files through the public API: reading the test data, lossless
//! round trips (fixed cases and property tests), parsers that never panic.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use roadwear::road::{Profile, Track};
use roadwear_io::profile::{self as formats, Format, csv, erd};

/// Write a profile file as the CLI does (format by extension), minus the atomic rename.
fn write_profile(path: &Path, p: &Profile, notes: &[String]) {
    let text = formats::render(p, Format::of_output(path).unwrap(), notes).unwrap();
    std::fs::write(path, text).unwrap();
}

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
        write_profile(&path, &p, &["generator: test".into()]);
        let q = formats::read_profile(&path).unwrap();
        assert_same(&p, &q);
        // writing the read profile again gives the same bytes
        let again = dir.path().join(format!("again-{name}"));
        write_profile(&again, &q, &["generator: test".into()]);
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
    let e = Format::of_output(&dir.path().join("c.txt")).unwrap_err();
    assert!(
        e.to_string().ends_with(
            "c.txt: unknown profile format, expected a file name ending in .csv or .erd"
        ),
        "{e}"
    );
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
    let e = formats::read_profile(dir.path()).unwrap_err();
    assert!(e.to_string().contains("is a directory"));
    let e = formats::read_profile(&dir.path().join("missing.csv")).unwrap_err();
    assert!(e.to_string().contains("missing.csv"));
    assert!(e.is_read_failure());
}

/// Finite f64 of every kind: normal, subnormal, zero of either sign, tiny and huge.
fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1.0f64..1.0,
        // Elevations beyond ±10 km are refused by the readers (`formats` bounds).
        prop::num::f64::NORMAL.prop_filter("within ±1e4", |v| v.abs() <= 1e4),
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
    let p = formats::csv::parse(&text).unwrap();
    assert_eq!(p.dx_m, 0.05);
    // A genuinely uneven file is still refused: steps of 5 then 8 hundredths.
    // (0, 0.05, 0.11 is not: it is a 0.055 m grid printed to two decimals, and
    // reads with that spacing; `rounded_inch_distances_…` below.)
    assert!(formats::csv::parse("distance_m,elevation_m\n0,0\n0.05,0\n0.13,0\n").is_err());
    // A typo of one printed digit on an exact grid is refused (0.16 for 0.15).
    assert!(
        formats::csv::parse("distance_m,elevation_m\n0,0\n0.05,0\n0.1,0\n0.16,0\n0.2,0\n0.25,0\n")
            .is_err()
    );
}

// ---------------------------------------------------------------------------
// Issue 9: channels, rounded distances, bounds
// ---------------------------------------------------------------------------

use formats::{Channel, ChannelChoice};

/// An ERD with `names` as SHORTNAM (or LONGNAME), 3 rows; channel `c` holds
/// `c + 1` mm in every row, so the track tells which channel it came from.
fn erd_named(key: &str, names: &str, nchan: usize) -> String {
    let units = vec!["mm      "; nchan].concat();
    let row: Vec<String> = (1..=nchan).map(|c| c.to_string()).collect();
    let row = row.join(", ");
    format!(
        "ERDFILEV2.00\n{nchan}, 3, -1, 1, 4, 0.025, -1,\n{key:<8}{names}\nUNITSNAM{units}\nEND\n{row}\n{row}\n{row}\n"
    )
}

fn channel_of(track: &[f64]) -> f64 {
    (track[0] * 1000.0).round()
}

fn choice(left: Option<&str>, right: Option<&str>) -> ChannelChoice {
    ChannelChoice {
        left: left.map(|s| s.parse::<Channel>().unwrap()),
        right: right.map(|s| s.parse::<Channel>().unwrap()),
    }
}

#[test]
fn erd_channel_names_right_left_are_honoured() {
    for (key, names) in [
        ("SHORTNAM", "Right   Left"),
        ("SHORTNAM", "right left"),
        ("SHORTNAM", "RWP     LWP"),
        ("SHORTNAM", "R       L"),
        ("LONGNAME", "Right Elevation  Left Elevation"),
        ("LONGNAME", "right wheel path  left wheel path"),
    ] {
        let p = erd::parse(&erd_named(key, names, 2)).unwrap();
        assert_eq!(channel_of(p.left()), 2.0, "{key} {names}");
        assert_eq!(channel_of(p.right()), 1.0, "{key} {names}");
        let r = erd::parse_with(&erd_named(key, names, 2), &ChannelChoice::auto()).unwrap();
        assert!(
            r.notes.iter().any(|n| n.contains("left = 2")),
            "{:?}",
            r.notes
        );
    }
}

#[test]
fn erd_channel_named_right_is_never_the_left_track() {
    // Only one side named: the right channel must stay right (before, channels 1
    // and 2 were taken in order and `Right` landed on the left).
    let p = erd::parse(&erd_named("SHORTNAM", "Right   Other", 2)).unwrap();
    assert_eq!((channel_of(p.left()), channel_of(p.right())), (2.0, 1.0));
    let p = erd::parse(&erd_named("SHORTNAM", "Other   Left", 2)).unwrap();
    assert_eq!((channel_of(p.left()), channel_of(p.right())), (2.0, 1.0));
    // Three channels and only one named by side: refused, not guessed.
    let e = erd::parse(&erd_named("SHORTNAM", "Right   Laser2  Laser3", 3)).unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (3, "--left-channel"));
    assert!(e.expected.contains("2 `Laser2`"), "{e}");
}

#[test]
fn erd_three_channels_say_which_were_used() {
    let text = erd_named("SHORTNAM", "Left    Center  Right", 3);
    let r = erd::parse_with(&text, &ChannelChoice::auto()).unwrap();
    assert_eq!(channel_of(r.profile.left()), 1.0);
    assert_eq!(channel_of(r.profile.right()), 3.0);
    assert_eq!(r.notes.len(), 1, "{:?}", r.notes);
    assert!(
        r.notes[0].contains("left = 1 `Left`") && r.notes[0].contains("right = 3 `Right`"),
        "{:?}",
        r.notes
    );
    // Unnamed channels: 1 and 2, with a note.
    let r = erd::parse_with(&erd_named("COMMENT", "x", 3), &ChannelChoice::auto()).unwrap();
    assert_eq!(
        (channel_of(r.profile.left()), channel_of(r.profile.right())),
        (1.0, 2.0)
    );
    assert!(r.notes[0].contains("the file has 3"), "{:?}", r.notes);
}

#[test]
fn erd_channels_chosen_by_name_or_index() {
    let text = erd_named("SHORTNAM", "Left    Center  Right", 3);
    for (l, r, want) in [
        (Some("center"), Some("3"), (2.0, 3.0)),
        (Some("3"), Some("1"), (3.0, 1.0)),
        (Some("Center"), None, (2.0, 3.0)),
        (None, Some("CENTER"), (1.0, 2.0)),
    ] {
        let p = erd::parse_with(&text, &choice(l, r)).unwrap().profile;
        assert_eq!(
            (channel_of(p.left()), channel_of(p.right())),
            want,
            "{l:?} {r:?}"
        );
    }
}

#[test]
fn erd_unknown_channel_names_the_file_and_lists_the_channels() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("three.erd");
    std::fs::write(&path, erd_named("SHORTNAM", "Left    Center  Right", 3)).unwrap();
    let e = formats::read_profile_with(&path, &choice(Some("Middle"), None)).unwrap_err();
    let msg = e.to_string();
    assert!(!e.is_read_failure());
    assert!(msg.starts_with(&format!("{}:3:", path.display())), "{msg}");
    for want in [
        "--left-channel",
        "`Middle`",
        "1 `Left`",
        "2 `Center`",
        "3 `Right`",
    ] {
        assert!(msg.contains(want), "{want} in {msg}");
    }
    let e = formats::read_profile_with(&path, &choice(None, Some("7"))).unwrap_err();
    assert!(e.to_string().contains("--right-channel"), "{e}");
}

#[test]
fn csv_columns_can_be_swapped_by_channel_choice() {
    let text = "distance_m,left_m,right_m\n0,0.001,0.002\n0.05,0.001,0.002\n";
    let p = csv::parse_with(text, &choice(Some("right_m"), Some("left")))
        .unwrap()
        .profile;
    assert_eq!((p.left()[0], p.right()[0]), (0.002, 0.001));
    let e = csv::parse_with(text, &choice(Some("center"), None)).unwrap_err();
    assert!(e.expected.contains("1 `left_m / left`"), "{e}");
}

#[test]
fn rounded_inch_distances_are_accepted_with_nominal_spacing() {
    // 1-inch data printed to 3 decimals: 0, 0.025, 0.051, 0.076, 0.102, …
    for n in [50usize, 2000, 40_000] {
        let mut text = String::from("distance_m,elevation_m\n0,0\n");
        for i in 1..n {
            text.push_str(&format!(
                "{:.3},{}\n",
                i as f64 * 0.0254,
                (i % 7) as f64 * 1e-4
            ));
        }
        let p = csv::parse(&text).unwrap_or_else(|e| panic!("{n} rows: {e}"));
        // The shortest decimal within the mean's uncertainty, 0.001/(n − 1): 1 inch.
        assert_eq!(p.dx_m, 0.0254, "{n} rows");
        assert_eq!(p.start_m, 0.0);
        assert_eq!(p.len(), n);
    }
    // 1 ft printed to 2 decimals (LTPP): 0.3048 m.
    let mut text = String::from("distance_m,left_m,right_m\n");
    for i in 0..1000 {
        text.push_str(&format!("{:.2},0,0\n", 1000.0 + i as f64 * 0.3048));
    }
    let p = csv::parse(&text).unwrap();
    assert_eq!((p.dx_m, p.start_m), (0.3048, 1000.0));
    // Few rows pin the spacing only loosely: the mean is kept, not snapped.
    let p = csv::parse("distance_m,elevation_m\n0,0\n0.05,0\n0.11,0\n").unwrap();
    assert!((p.dx_m - 0.055).abs() < 1e-15, "{}", p.dx_m);
}

#[test]
fn rounded_distances_off_by_more_than_half_a_digit_are_refused() {
    // Row 1000 of the 1-inch file one printed digit off: 25.401 for 25.400.
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..2000 {
        let mut d = format!("{:.3}", i as f64 * 0.0254);
        if i == 1000 {
            d = format!("{:.3}", i as f64 * 0.0254 + 0.001);
        }
        text.push_str(&format!("{d},0\n"));
    }
    let e = csv::parse(&text).unwrap_err();
    assert_eq!(e.field, "distance_m");
    assert_eq!(e.line, 1002, "{e}");
    assert_eq!(e.found.as_deref(), Some("25.401"));
    assert!(e.expected.contains("half a printed digit"), "{e}");
    // An exact 5 cm grid with a steady 2 mm drift is uneven, not rounding.
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{:.3},0\n",
            i as f64 * 0.05 + if i >= 50 { 0.002 } else { 0.0 }
        ));
    }
    let e = csv::parse(&text).unwrap_err();
    assert_eq!(e.field, "distance_m", "{e}");
}

#[test]
fn erd_spacing_of_a_rounded_twelfth_foot_is_one_inch() {
    let text =
        "ERDFILEV2.00\n1, 3, -1, 1, 3, 0.083333, -1,\nUNITSNAMin\nXUNITS  ft\nEND\n1\n2\n3\n";
    let p = erd::parse(text).unwrap();
    assert_eq!(p.dx_m, 0.0254);
    assert_eq!(p.left()[1], 2.0 * 0.0254);
    // An exact spacing stays as printed.
    let p = erd::parse(&text.replace("0.083333", "0.25")).unwrap();
    assert_eq!(p.dx_m, 0.25 * 0.3048);
    let p = erd::parse(&text.replace("0.083333", "1")).unwrap();
    assert_eq!(p.dx_m, 0.3048);
}

#[test]
fn absurd_elevations_are_refused_on_their_line_and_field() {
    let e = csv::parse("distance_m,left_m,right_m\n0,0,0\n0.05,1e308,0\n").unwrap_err();
    assert_eq!(
        (e.line, e.field.as_str(), e.found.as_deref()),
        (3, "left_m", Some("1e308"))
    );
    assert!(e.expected.contains("±10000 m"), "{e}");
    let e = csv::parse("distance_m,elevation_m\n0,0\n0.05,-10000.5\n").unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (3, "elevation_m"));
    // 10 km is still a road (in metres).
    assert!(csv::parse("distance_m,elevation_m\n0,10000\n0.05,-10000\n").is_ok());
    // In an ERD, after the unit conversion: 20 km written in km.
    let erd = "ERDFILEV2.00\n2, 2, -1, 1, 3, 0.025, -1,\nUNITSNAMkm      mm\nEND\n0, 1\n20, 1\n";
    let e = erd::parse(erd).unwrap_err();
    assert_eq!(
        (e.line, e.field.as_str(), e.found.as_deref()),
        (6, "channel 1", Some("20"))
    );
    // An unused channel may hold anything finite (e.g. a chainage in mm).
    let erd3 = "ERDFILEV2.00\n3, 2, -1, 1, 4, 0.025, -1,\nSHORTNAMLeft    Right   Chain\nUNITSNAMmm      mm      mm\nEND\n0, 1, 1e300\n2, 1, 2e300\n";
    assert!(erd::parse(erd3).is_ok());
}

#[test]
fn absurd_distances_are_refused_on_their_line_and_field() {
    let e = csv::parse("distance_m,elevation_m\n0,0\n1e300,0\n").unwrap_err();
    assert_eq!(
        (e.line, e.field.as_str(), e.found.as_deref()),
        (3, "distance_m", Some("1e300"))
    );
    let e = csv::parse("distance_m,elevation_m\n-2e7,0\n0,0\n").unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (2, "distance_m"));
    let erd = "ERDFILEV2.00\n1, 2, -1, 1, 3, 0.025, -1,\nUNITSNAMmm\nXSTART  1e300\nEND\n1\n2\n";
    let e = erd::parse(erd).unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (4, "XSTART"));
    let erd = "ERDFILEV2.00\n1, 2, -1, 1, 3, 1e300, -1,\nUNITSNAMmm\nEND\n1\n2\n";
    let e = erd::parse(erd).unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (2, "spacing (line 2, field 6)"));
}

#[test]
fn dev_zero_profile_is_refused_without_reading_it_all() {
    let path = Path::new("/dev/zero");
    if !path.exists() {
        return;
    }
    let t = std::time::Instant::now();
    let e = formats::read_profile(path).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("/dev/zero: byte 0: found a NUL byte"),
        "{msg}"
    );
    // One 64 KiB chunk, not the 2 GiB bound.
    assert!(t.elapsed().as_secs_f64() < 5.0);
}

#[test]
fn oversized_profile_file_is_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.csv");
    let f = std::fs::File::create(&path).unwrap();
    // A sparse file: no disk blocks, no reading.
    f.set_len(formats::MAX_PROFILE_BYTES + 1).unwrap();
    let e = formats::read_profile(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("huge.csv: 2147483649 bytes"), "{msg}");
    assert!(msg.contains("at most 2147483648 bytes"), "{msg}");
}

#[test]
fn fifo_profile_is_read_as_a_stream() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pipe.csv");
    let made = std::process::Command::new("mkfifo").arg(&path).status();
    if !made.is_ok_and(|s| s.success()) {
        return;
    }
    let writer_path = path.clone();
    let writer = std::thread::spawn(move || {
        std::fs::write(&writer_path, "distance_m,elevation_m\n0,1\n0.05,2\n0.1,3\n").unwrap();
    });
    let p = formats::read_profile(&path).unwrap();
    writer.join().unwrap();
    assert_eq!(p.left(), &[1.0, 2.0, 3.0]);
}

#[test]
fn file_name_with_a_newline_stays_on_one_preamble_line() {
    let p = dual(0.0, 0.05, 200);
    let dir = tempfile::tempdir().unwrap();
    for name in ["a\nb.csv", "a\nb.erd"] {
        let out = dir.path().join(name);
        let note = format!("source: {}", out.display());
        write_profile(&out, &p, &[note]);
        let text = std::fs::read_to_string(&out).unwrap();
        // The note is one comment line (folded), and the file reads back.
        assert!(
            text.lines()
                .any(|l| l.ends_with("a b.csv") || l.ends_with("a b.erd")),
            "{text:.400}"
        );
        assert_same(&formats::read_profile(&out).unwrap(), &p);
    }
}
