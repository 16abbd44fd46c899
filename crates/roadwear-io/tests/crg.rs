//! OpenCRG reader: wheel paths, crossfall and curvature recovered from files
//! written from analytic surfaces by `tests/data/crg/make_crg.py` (straight
//! from the ASAM specification, independently of the reader), ASAM's own
//! sample files, and bad files refused with one-line errors naming the line
//! and key.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use roadwear_io::profile::{self, ChannelChoice, CrgOptions, Format, ParseError, RoadRead, crg};

// The analytic surface of make_crg.py.
const U0: f64 = 100.0;
const DU: f64 = 0.25;
const NU: usize = 241;
const A: f64 = 0.01;
const LAMBDA: f64 = 8.0;
const E: f64 = 0.004;
const KAPPA: f64 = 1.0 / 250.0;
const B0: f64 = -0.025;
const B1: f64 = 0.01 / 60.0;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/crg")
        .join(name)
}

fn bytes(name: &str) -> Vec<u8> {
    std::fs::read(data(name)).unwrap()
}

fn read(name: &str, opts: &CrgOptions) -> RoadRead {
    crg::parse(&bytes(name), opts).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn err(text: &[u8]) -> ParseError {
    let e = match crg::parse(text, &CrgOptions::default()) {
        Ok(r) => panic!("should be refused, read {} rows", r.profile.len()),
        Err(e) => e,
    };
    assert!(!e.to_string().contains('\n'), "one line: {e}");
    e
}

fn surface(u: f64, v: f64) -> f64 {
    A * (2.0 * PI * (u - U0) / LAMBDA).sin() + E * v
}

/// Max |track − surface(u, v)| over the profile.
fn worst(r: &RoadRead, track: usize, v: f64) -> f64 {
    let p = &r.profile;
    (0..p.len())
        .map(|i| (p.tracks[track].elevation_m[i] - surface(p.distance_m(i), v)).abs())
        .fold(0.0, f64::max)
}

const FILES: [(&str, f64, f64); 4] = [
    // file, elevation tolerance (m), curvature tolerance (1/m)
    ("analytic_lrfi.crg", 6e-8, 1e-6),
    ("analytic_krbi.crg", 6e-8, 1e-6),
    ("analytic_ldfi.crg", 1e-15, 1e-12),
    ("analytic_kdbi.crg", 1e-15, 1e-12),
];

#[test]
fn analytic_surface_wheel_paths_crossfall_and_curvature() {
    for (name, tol_z, tol_k) in FILES {
        let r = read(name, &CrgOptions::default());
        let p = &r.profile;
        assert_eq!((p.len(), p.start_m, p.dx_m), (NU, U0, DU), "{name}");
        assert_eq!(p.tracks.len(), 2);
        // Wheel paths at v = +1 m (left) and −1 m (right): a·sin(2πu/λ) ± c.
        assert!(
            worst(&r, 0, 1.0) < tol_z,
            "{name}: left {}",
            worst(&r, 0, 1.0)
        );
        assert!(
            worst(&r, 1, -1.0) < tol_z,
            "{name}: right {}",
            worst(&r, 1, -1.0)
        );
        let g = r.geometry.as_ref().unwrap();
        assert_eq!(g.distance_m.len(), NU);
        for i in 0..NU {
            let u = U0 + i as f64 * DU;
            assert_eq!(g.distance_m[i], u);
            // Banking < 0 (the left side lower) is a positive crossfall.
            let want = -100.0 * (B0 + B1 * (u - U0));
            assert!(
                (g.crossfall_pct[i] - want).abs() < 100.0 * tol_z.max(1e-13),
                "{name} row {i}: crossfall {} want {want}",
                g.crossfall_pct[i]
            );
            assert!(
                (g.curvature_1_per_m[i] - KAPPA).abs() < tol_k,
                "{name} row {i}: curvature {} want {KAPPA}",
                g.curvature_1_per_m[i]
            );
        }
        assert!((g.crossfall_pct[0] - 2.5).abs() < 1e-5);
        assert!((g.crossfall_pct[NU - 1] - 1.5).abs() < 1e-5);
        assert!(g.coordinates_deg.is_none());
        assert!(r.notes.iter().any(|n| n.contains("slope")), "{:?}", r.notes);
        assert!(
            r.notes.iter().any(|n| n.contains("banking")),
            "{:?}",
            r.notes
        );
        assert!(p.title.starts_with("analytic surface"), "{}", p.title);
    }
}

#[test]
fn text_and_binary_files_of_the_same_numbers_read_identically() {
    for (text, binary) in [
        ("analytic_lrfi.crg", "analytic_krbi.crg"),
        ("analytic_ldfi.crg", "analytic_kdbi.crg"),
    ] {
        for opts in [
            CrgOptions::default(),
            CrgOptions {
                offset_m: 0.8,
                v_centre_m: 0.3,
            },
        ] {
            let a = read(text, &opts);
            let b = read(binary, &opts);
            for (ta, tb) in a.profile.tracks.iter().zip(&b.profile.tracks) {
                assert!(
                    ta.elevation_m
                        .iter()
                        .zip(&tb.elevation_m)
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{text} vs {binary}"
                );
            }
            assert_eq!(a.geometry, b.geometry, "{text} vs {binary}");
        }
    }
}

#[test]
fn wheel_paths_between_long_sections_and_off_centre() {
    // Between the long sections (v = ±0.75): linear interpolation of a
    // surface linear in v is exact.
    let opts = CrgOptions {
        offset_m: 0.75,
        v_centre_m: 0.0,
    };
    let r = read("analytic_kdbi.crg", &opts);
    assert!(worst(&r, 0, 0.75) < 1e-15);
    assert!(worst(&r, 1, -0.75) < 1e-15);
    // A lane centre 0.5 m left: paths at v = 1.5 and −0.5, the lane's curvature
    // κ/(1 − v·κ) (a radius 0.5 m smaller).
    let opts = CrgOptions {
        offset_m: 1.0,
        v_centre_m: 0.5,
    };
    let r = read("analytic_kdbi.crg", &opts);
    assert!(worst(&r, 0, 1.5) < 1e-15);
    assert!(worst(&r, 1, -0.5) < 1e-15);
    let k = r.geometry.unwrap().curvature_1_per_m[10];
    assert!((k - 1.0 / 249.5).abs() < 1e-12, "{k}");
    // A wheel path beyond the grid is refused, naming where the grid ends.
    let e = crg::parse(
        &bytes("analytic_kdbi.crg"),
        &CrgOptions {
            offset_m: 1.6,
            v_centre_m: 0.0,
        },
    )
    .unwrap_err();
    assert_eq!(e.field, "offset_m");
    assert!(e.expected.contains("-1.5 to 1.5"), "{e}");
    assert!(
        crg::parse(
            &bytes("analytic_kdbi.crg"),
            &CrgOptions {
                offset_m: 0.0,
                v_centre_m: 0.0
            }
        )
        .is_err()
    );
}

#[test]
fn left_side_lower_is_positive_crossfall_and_border_nan_take_the_last_value() {
    let r = read("left_low.crg", &CrgOptions::default());
    let g = r.geometry.as_ref().unwrap();
    // REFERENCE_LINE_START_B = −0.03 (z = grid + v·b: the left, v > 0, lower).
    assert!(
        g.crossfall_pct.iter().all(|&c| c == 3.0),
        "{:?}",
        g.crossfall_pct
    );
    assert!(g.curvature_1_per_m.iter().all(|&k| k == 0.0));
    let p = &r.profile;
    assert_eq!((p.len(), p.start_m, p.dx_m), (11, 0.0, 0.5));
    // Long sections 1..5 from v = −1 every 0.5 m: the paths at ±1 m are the
    // outer ones, missing in rows 1, 4, 7, 10: there the next valid value.
    for i in 0..11 {
        let (l, r) = if i % 3 == 1 {
            (0.001 * i as f64 + 0.006, 0.001 * i as f64 + 0.002)
        } else {
            (0.001 * i as f64 + 0.008, 0.001 * i as f64)
        };
        assert!(
            (p.left()[i] - l).abs() < 1e-9,
            "row {i}: {} vs {l}",
            p.left()[i]
        );
        assert!(
            (p.right()[i] - r).abs() < 1e-9,
            "row {i}: {} vs {r}",
            p.right()[i]
        );
    }
    // With the file's own modifiers saying "keep NaN", the missing value under
    // a wheel path is an error naming its u.
    let text = String::from_utf8(bytes("left_low.crg")).unwrap();
    let keep = text.replace(
        "$KD_Definition",
        "$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n$KD_Definition",
    );
    let e = err(keep.as_bytes());
    assert!(e.expected.contains("u = 0.5 m"), "{e}");
    assert_eq!(e.line, 24, "{e}");
    assert_eq!(e.field, "long section 5,m");
}

#[test]
fn asam_sample_files() {
    let opts = CrgOptions::default();
    let r = crg::parse(&bytes("asam/handmade_curved_banked_sloped.crg"), &opts).unwrap();
    let p = &r.profile;
    assert_eq!((p.len(), p.start_m, p.dx_m), (23, 0.0, 1.0));
    let g = r.geometry.as_ref().unwrap();
    // Banking 0, 0, 0.011, 0.022, … 0.11, 0.11, 0.099, … 0 (the file's second column).
    for i in 1..=11 {
        let want = -1.1 * (i as f64 - 1.0);
        assert!(
            (g.crossfall_pct[i] - want).abs() < 1e-6,
            "row {i}: {}",
            g.crossfall_pct[i]
        );
    }
    assert!((g.crossfall_pct[12] + 11.0).abs() < 1e-6);
    assert!(g.crossfall_pct[22].abs() < 1e-6);
    // Heading 0, 0.011, … 0.11 (rows 1..11), 0.11 (row 12), then back to 0:
    // turning 0.011 rad per metre to the left, then none, then to the right.
    for (i, want) in [
        (0, 0.011),
        (1, 0.011),
        (10, 0.011),
        (11, 0.0),
        (12, -0.011),
        (22, -0.011),
    ] {
        assert!(
            (g.curvature_1_per_m[i] - want).abs() < 1e-8,
            "row {i}: {} want {want}",
            g.curvature_1_per_m[i]
        );
    }
    // Row 3: v = +1.0 and −1.0 are both 0.0111111; row 1: v = +1.0 is 0.
    assert!((p.left()[3] - 0.0111111).abs() < 1e-9);
    assert!((p.right()[3] - 0.0111111).abs() < 1e-9);
    assert_eq!(p.left()[1], 0.0);
    // Row 11's v = −1.5 is `*missing*`: the right path at 1.5 m takes v = −1.25's 0.0111111.
    let r15 = crg::parse(
        &bytes("asam/handmade_curved_banked_sloped.crg"),
        &CrgOptions {
            offset_m: 1.5,
            v_centre_m: 0.0,
        },
    )
    .unwrap();
    assert!((r15.profile.right()[11] - 0.0111111).abs() < 1e-9);

    // Long sections by number with only the increment: centred on the
    // reference line (the file says it equals handmade_straight.crg, whose
    // sections run from −1.5 to 1.5 m).
    let m = crg::parse(&bytes("asam/handmade_straight_minimalist.crg"), &opts).unwrap();
    assert_eq!((m.profile.len(), m.profile.dx_m), (23, 1.0));
    // Row 3: " 0.0000000 0.0111111 0.0111111 0.0111111 0.0111111 0.0111111 0.0000000"
    // (v = −1.5 … 1.5): v = ±1 are 0.0111111; row 1: v = ±1 are 0.
    assert!((m.profile.left()[3] - 0.0111111).abs() < 1e-9);
    assert!((m.profile.right()[3] - 0.0111111).abs() < 1e-9);
    assert_eq!((m.profile.left()[1], m.profile.right()[1]), (0.0, 0.0));
    // Row 7's v = −1.5 and 1.5 are missing: at ±1.5 m the next valid values.
    let w = crg::parse(
        &bytes("asam/handmade_straight_minimalist.crg"),
        &CrgOptions {
            offset_m: 1.5,
            v_centre_m: 0.0,
        },
    )
    .unwrap();
    assert!((w.profile.left()[7] - 0.0222222).abs() < 1e-9);
    assert!((w.profile.right()[7] - 0.0111111).abs() < 1e-9);
}

#[test]
fn files_are_read_by_extension_or_sniffed_binary_included() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("road.dat");
    std::fs::write(&path, bytes("analytic_krbi.crg")).unwrap();
    let r = profile::read_road_with(&path, &ChannelChoice::auto(), &CrgOptions::default()).unwrap();
    assert_eq!(r.profile.len(), NU);
    assert!(r.geometry.is_some());
    let p = profile::read_profile(&data("analytic_kdbi.crg")).unwrap();
    assert_eq!(p.len(), NU);
    assert_eq!(
        Format::from_extension(Path::new("x.CRG")),
        Some(Format::Crg)
    );
    assert_eq!(Format::sniff("$CT\nfoo\n"), Format::Crg);
    assert_eq!(Format::sniff("$ROAD_CRG\n"), Format::Crg);
    assert!(Format::of_output(Path::new("out.crg")).is_err());
    // A bad file names the path and the line.
    let bad = dir.path().join("bad.crg");
    let text = String::from_utf8(bytes("left_low.crg")).unwrap();
    std::fs::write(&bad, text.replace("REFERENCE_LINE_INCREMENT = 0.5\n", "")).unwrap();
    let e =
        profile::read_road_with(&bad, &ChannelChoice::auto(), &CrgOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}:4: field `REFERENCE_LINE_INCREMENT`: found nothing, expected the spacing of the cross sections, m (mandatory in `$ROAD_CRG`)",
            bad.display()
        )
    );
}

#[test]
fn bad_files_give_one_line_errors_naming_line_and_key() {
    let kdbi = bytes("analytic_kdbi.crg");
    // Truncated binary data: the u range says 241 rows.
    let e = err(&kdbi[..kdbi.len() - 100]);
    assert_eq!((e.field.as_str(), e.line), ("road data", 25));
    assert!(
        e.expected.contains("truncated") && e.expected.contains("241 rows"),
        "{e}"
    );
    // A u range shorter than the data: the rows beyond it are not padding.
    let short = String::from_utf8_lossy(&kdbi).find("= 160.000000").unwrap();
    let mut cut = kdbi.clone();
    cut[short..short + 12].copy_from_slice(b"= 150.000000");
    let e = err(&cut);
    assert_eq!(e.field, "REFERENCE_LINE_END_U");
    assert!(e.expected.contains("201 rows"), "{e}");
    // Not a whole number of values.
    let krbi = bytes("analytic_krbi.crg");
    let text = String::from_utf8_lossy(&krbi).into_owned();
    let no_end: Vec<u8> = {
        let k = text.find("REFERENCE_LINE_END_U").unwrap();
        let end = text[k..].find('\n').unwrap() + k + 1;
        [&krbi[..k], &krbi[end..]].concat()
    };
    assert_eq!(
        crg::parse(&no_end, &CrgOptions::default())
            .unwrap()
            .profile
            .len(),
        NU
    );
    // Without the u range: a trailing partial value is ignored (as ipl_read.m),
    // the NaN padding is dropped.
    let r = crg::parse(&no_end[..no_end.len() - 3], &CrgOptions::default()).unwrap();
    assert_eq!(r.profile.len(), NU);
    // A partial row that is not NaN padding.
    let e = err(&no_end[..no_end.len() - 60]);
    assert!(e.expected.contains("whole rows"), "{e}");

    let lrfi = String::from_utf8(bytes("analytic_lrfi.crg")).unwrap();
    let cases: Vec<(String, usize, &str, &str)> = vec![
        (
            lrfi.replace("REFERENCE_LINE_INCREMENT = 0.250000\n", ""),
            5,
            "REFERENCE_LINE_INCREMENT",
            "mandatory",
        ),
        (
            lrfi.replace(
                "REFERENCE_LINE_END_U     = 160.000000",
                "REFERENCE_LINE_END_U = 170",
            ),
            7,
            "REFERENCE_LINE_END_U",
            "160 m",
        ),
        (
            lrfi.replace(
                "REFERENCE_LINE_INCREMENT = 0.250000",
                "REFERENCE_LINE_INCREMENT = abc",
            ),
            8,
            "REFERENCE_LINE_INCREMENT",
            "a finite number",
        ),
        (
            lrfi.replace("#:LRFI", "#:LXYZ"),
            13,
            "#:",
            "LRFI, LDFI, KRBI or KDBI",
        ),
        (
            lrfi.replace("v = 1.000,m", "v = 1.000,mm"),
            22,
            "D:long section at v = 1.000",
            "the unit `m`",
        ),
        (
            lrfi.replace(
                "LONG_SECTION_V_LEFT      = 1.500000",
                "LONG_SECTION_V_LEFT = 2.0",
            ),
            10,
            "LONG_SECTION_V_LEFT",
            "outermost long section",
        ),
        (
            // A section end missing: the next section starts inside it.
            lrfi.replacen("$\n$ROAD_CRG", "$ROAD_CRG", 1),
            4,
            "$CT",
            "a `$` line ending the section",
        ),
        (
            // The last line of the last row dropped: counts do not add up.
            lrfi[..lrfi.trim_end().rfind('\n').unwrap() + 1].to_string(),
            506,
            "road data",
            "truncated",
        ),
        (
            // A value that is not a number.
            lrfi.replacen(" 0.0040000 0.0060000\n", " 0.0040000 0.00x0000\n", 1),
            27,
            "value 10 of the row",
            "columns 11–20",
        ),
        (
            // A missing value under the left wheel path (v = 1.0, row 1).
            lrfi.replacen(" 0.0059509 0.0079509", "*missing*  0.0079509", 1),
            28,
            "long section at v = 1.000,m",
            "u = 100.25 m",
        ),
    ];
    for (text, line, field, expected) in cases {
        let e = err(text.as_bytes());
        assert_eq!((e.line, e.field.as_str()), (line, field), "{e}");
        assert!(e.to_string().contains(expected), "{e}");
    }
    // No data section, no $KD_Definition.
    assert_eq!(err(b"$CT\nx\n$\n").field, "road data");
    assert_eq!(
        err(b"$CT\n$\n$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1\n$\n$$$$\n").field,
        "$KD_Definition"
    );
    // Both ways of defining long sections at once.
    let mixed = lrfi.replace("D:long section at v = 1.500,m", "D:long section 7,m");
    assert_eq!(err(mixed.as_bytes()).field, "D:long section");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

    /// Damaged files (bytes changed, cut anywhere) are read or refused with a
    /// one-line error, never a panic.
    #[test]
    fn damaged_files_never_panic(
        which in 0usize..3,
        cut in 0.0f64..1.0,
        edits in proptest::collection::vec((0.0f64..1.0, proptest::prelude::any::<u8>()), 0..6),
    ) {
        let name = ["left_low.crg", "analytic_krbi.crg", "asam/handmade_curved_banked_sloped.crg"][which];
        let mut b = bytes(name);
        for (at, byte) in edits {
            let k = ((b.len() - 1) as f64 * at) as usize;
            b[k] = byte;
        }
        b.truncate(((b.len() as f64) * (0.5 + cut / 2.0)) as usize);
        if let Err(e) = crg::parse(&b, &CrgOptions::default()) {
            proptest::prop_assert!(!e.to_string().contains('\n'));
        }
    }
}
