//! Geometry CSV and the geometry columns of a profile CSV: values read,
//! radius as signed 1/curvature, bit-exact round trip, line-numbered errors.

use roadwear::road::Geometry;
use roadwear_io::geometry;
use roadwear_io::profile::{self, ChannelChoice, CrgOptions, ParseError};

fn err(text: &str) -> ParseError {
    let e = geometry::parse(text).expect_err("should be refused");
    assert!(!e.to_string().contains('\n'), "{e}");
    e
}

#[test]
fn reads_crossfall_curvature_radius_and_coordinates() {
    let g = geometry::parse(
        "# survey 2026\n\ndistance_m, crossfall_pct ,curvature_1_per_m,latitude_deg,longitude_deg\n\
         0,2.5,0,59.33,18.06\n# a comment\n100,-2,0.004,59.331,18.062\n250.5,0,-0.002,59.332,18.064\n",
    )
    .unwrap();
    assert_eq!(g.distance_m, [0.0, 100.0, 250.5]);
    assert_eq!(g.crossfall_pct, [2.5, -2.0, 0.0]);
    assert_eq!(g.curvature_1_per_m, [0.0, 0.004, -0.002]);
    assert_eq!(
        g.coordinates_deg.as_deref(),
        Some(&[(59.33, 18.06), (59.331, 18.062), (59.332, 18.064)][..])
    );
    // Linear interpolation between the rows (Geometry::at).
    let (c, k) = g.at(50.0);
    assert!((c - 0.25).abs() < 1e-15 && (k - 0.002).abs() < 1e-15);

    // Radius, signed (positive to the left): curvature 1/R; empty or inf is a
    // straight; columns in any order; a units row is checked and skipped.
    let g = geometry::parse(
        "distance_m,radius_m,crossfall_pct\nm,[m],%\n0,,3\n10,inf,3\n20,250,3\n30,-400,1\n40,-Infinity,1\n",
    )
    .unwrap();
    assert_eq!(
        g.curvature_1_per_m,
        [0.0, 0.0, 1.0 / 250.0, -1.0 / 400.0, 0.0]
    );
    assert_eq!(g.crossfall_pct, [3.0, 3.0, 3.0, 1.0, 1.0]);
    assert!(g.coordinates_deg.is_none());
    // Names without units and their units in the row under them: the same
    // geometry as the names with units, and said so.
    let named = "Chainage (m);Radius (m);Crossfall (%)\n0;;3\n10;inf;3\n20;250;3\n30;-400;1,5\n";
    let under = "Chainage;Radius;Crossfall\nm;[m];%\n0;;3\n10;inf;3\n20;250;3\n30;-400;1,5\n";
    let (a, notes) = geometry::parse_noted(under).unwrap();
    assert_eq!(a, geometry::parse(named).unwrap());
    assert!(
        notes.iter().any(|n| n.contains("units from line 2")),
        "{notes:?}"
    );
    // A row under them that is not one of units: the header's own error.
    let e = err("Chainage,Crossfall\n0,1\n");
    assert_eq!((e.line, e.field.as_str()), (1, "header"));
    // Crossfall alone: a straight road; one row is a constant geometry.
    let g = geometry::parse("distance_m,crossfall_pct\n12,-1.5\n").unwrap();
    assert_eq!((g.at(0.0), g.at(99.0)), ((-1.5, 0.0), (-1.5, 0.0)));
}

#[test]
fn errors_name_line_field_found_and_expected() {
    let cases: [(&str, usize, &str); 13] = [
        (
            "distance_m,crossfall_pct\n0,1\n10,0\nx\n",
            4,
            "crossfall_pct",
        ),
        ("distance_m,crossfall_pct\n0,1\n0,2\n", 3, "distance_m"),
        ("distance_m,crossfall_pct\n5,1\n4,2\n", 3, "distance_m"),
        ("distance_m,crossfall_pct\n0,25\n", 2, "crossfall_pct"),
        ("distance_m,crossfall_pct\n0,NaN\n", 2, "crossfall_pct"),
        ("distance_m,crossfall_pct,radius_m\n0,1,0\n", 2, "radius_m"),
        ("distance_m,crossfall_pct,radius_m\n0,1,5\n", 2, "radius_m"),
        (
            "distance_m,crossfall_pct,curvature_1_per_m\n0,1,0.5\n",
            2,
            "curvature_1_per_m",
        ),
        (
            "distance_m,crossfall_pct,curvature_1_per_m,radius_m\n",
            1,
            "radius_m",
        ),
        (
            "distance_m,crossfall_pct,latitude_deg\n",
            1,
            "longitude_deg",
        ),
        (
            "distance_m,crossfall_pct,latitude_deg,longitude_deg\n0,1,95,10\n",
            2,
            "latitude_deg",
        ),
        ("distance_m,crossfall_pct,banking\n", 1, "header"),
        ("distance_m,crossfall_pct\nm,deg\n", 2, "crossfall_pct"),
    ];
    for (text, line, field) in cases {
        let e = err(text);
        assert_eq!((e.line, e.field.as_str()), (line, field), "{text:?}: {e}");
    }
    let e = err("distance_m,crossfall_pct,radius_m\n0,1,0\n");
    assert_eq!(
        e.to_string(),
        "2: field `radius_m`: found `0`, expected a radius of at least 10 m in magnitude (signed, positive to the left), or empty or `inf` for a straight"
    );
    let e = err("distance_m,crossfall_pct\n0,1,2\n");
    assert_eq!((e.line, e.field.as_str()), (2, "columns"));
    let e = err("distance_m,crossfall_pct\n0\n");
    assert_eq!(
        (e.line, e.field.as_str(), e.found),
        (2, "crossfall_pct", None)
    );
    assert_eq!(err("distance_m,curvature_1_per_m\n").field, "crossfall_pct");
    assert_eq!(err("").field, "header");
    assert_eq!(err("distance_m,crossfall_pct\n").field, "rows");
}

#[test]
fn write_then_parse_is_bit_identical() {
    let n = 500;
    let d: Vec<f64> = (0..n)
        .map(|i| -3.3 + i as f64 * 0.1 + (i as f64 * 0.37).sin() * 1e-3)
        .collect();
    let c: Vec<f64> = (0..n)
        .map(|i| (i as f64 * 0.11).cos() * 7.0 / 3.0)
        .collect();
    let k: Vec<f64> = (0..n).map(|i| (i as f64 * 0.05).sin() / 301.0).collect();
    let ll: Vec<(f64, f64)> = (0..n)
        .map(|i| (48.0 + i as f64 * 1e-5 / 3.0, 9.0 - i as f64 * 1e-5 / 7.0))
        .collect();
    for coords in [None, Some(ll)] {
        let g = Geometry::new(d.clone(), c.clone(), k.clone(), coords).unwrap();
        let text = geometry::write(&g);
        let back = geometry::parse(&text).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.distance_m), bits(&g.distance_m));
        assert_eq!(bits(&back.crossfall_pct), bits(&g.crossfall_pct));
        assert_eq!(bits(&back.curvature_1_per_m), bits(&g.curvature_1_per_m));
        assert_eq!(back.coordinates_deg, g.coordinates_deg);
        assert_eq!(geometry::write(&back), text);
    }
}

#[test]
fn files_name_their_path() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("geo.csv");
    std::fs::write(&p, "distance_m,crossfall_pct\n0,2\n10,abc\n").unwrap();
    let e = geometry::read_geometry(&p).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}:3: field `crossfall_pct`: found `abc`, expected a finite number",
            p.display()
        )
    );
    let e = geometry::read_geometry(&dir.path().join("none.csv")).unwrap_err();
    assert!(e.is_read_failure());
    std::fs::write(&p, "distance_m,crossfall_pct\n0,2\n10,3\n").unwrap();
    assert_eq!(
        geometry::read_geometry(&p).unwrap().crossfall_pct,
        [2.0, 3.0]
    );
}

#[test]
fn profile_csv_geometry_columns_are_geometry_not_wheel_paths() {
    let mut text =
        String::from("# title: curve\ndistance_m,left_m,right_m,crossfall_pct,radius_m\n");
    for i in 0..101 {
        let x = i as f64 * 0.5;
        let radius = if i < 50 { String::new() } else { "-300".into() };
        text.push_str(&format!(
            "{x},{},{},{},{radius}\n",
            1e-3 * x.sin(),
            -1e-3 * x.cos(),
            2.0 + 0.01 * x
        ));
    }
    let r = profile::csv::parse_road_with(&text, &ChannelChoice::auto()).unwrap();
    assert_eq!(r.profile.tracks.len(), 2);
    assert_eq!(r.profile.left()[2], 1e-3 * 1f64.sin());
    assert_eq!(r.profile.right()[2], -1e-3 * 1f64.cos());
    let g = r.geometry.unwrap();
    assert_eq!(g.distance_m.len(), 101);
    assert_eq!(g.distance_m[7], r.profile.distance_m(7));
    assert_eq!(g.crossfall_pct[10], 2.0 + 0.01 * 5.0);
    assert_eq!(
        (g.curvature_1_per_m[49], g.curvature_1_per_m[50]),
        (0.0, -1.0 / 300.0)
    );
    // The profile alone, as before, from the same text.
    let p = profile::csv::parse(&text).unwrap();
    assert_eq!(p.tracks.len(), 2);
    assert_eq!(p.left(), r.profile.left());

    // One track with coordinates but no crossfall: no geometry (a 0 % crossfall
    // nobody gave would be a silent wrong answer), with a note; no geometry
    // columns: no geometry.
    let one = "distance_m,elevation_m,latitude_deg,longitude_deg\n0,1,50,8\n1,2,50.00001,8\n";
    let r = profile::csv::parse_road_with(one, &ChannelChoice::auto()).unwrap();
    assert!(r.geometry.is_none());
    assert!(
        r.notes.iter().any(|n| n.contains("maps only")),
        "{:?}",
        r.notes
    );
    assert_eq!(r.map.unwrap().coordinates_deg.unwrap()[1], (50.00001, 8.0));
    let r =
        profile::csv::parse_road_with("distance_m,elevation_m\n0,1\n1,2\n", &ChannelChoice::auto())
            .unwrap();
    assert!(r.geometry.is_none());

    // A bad geometry cell names its line and column.
    let bad = "distance_m,left_m,right_m,crossfall_pct\n0,0,0,1\n0.5,0,0,30\n";
    let e = profile::csv::parse_road_with(bad, &ChannelChoice::auto()).unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (3, "crossfall_pct"));
    let e = profile::csv::parse_road_with(
        "distance_m,left_m,right_m,crossfall_pct,curvature_1_per_m,radius_m\n",
        &ChannelChoice::auto(),
    )
    .unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (1, "radius_m"));
    let e =
        profile::csv::parse_road_with("distance_m,left_m,right_m,bank\n", &ChannelChoice::auto())
            .unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (1, "header"));

    // Through the file reader.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("road.csv");
    std::fs::write(&path, &text).unwrap();
    let r = profile::read_road_with(&path, &ChannelChoice::auto(), &CrgOptions::default()).unwrap();
    assert!(r.geometry.is_some());
    let p = profile::read_profile_with(&path, &ChannelChoice::auto()).unwrap();
    assert_eq!(p.profile.tracks.len(), 2);
}

#[test]
fn other_programs_headers_units_and_decimal_commas_read_as_the_plain_file() {
    let plain = geometry::parse(
        "distance_m,crossfall_pct,curvature_1_per_m\n0,2.5,0\n500,2.5,0\n600,-4,-0.0025\n1000,2.5,0\n",
    )
    .unwrap();
    // A spreadsheet in a decimal-comma locale: semicolons, decimal commas, units
    // in brackets, an empty radius for a straight, a column that is not geometry
    // (a grade), noted and not read.
    let (g, notes) = geometry::parse_noted(
        "Chainage (m);Crossfall (%);Grade (%);Radius (m)\n0;2,5;1,2;\n500;2,5;1;\n600;-4;0,8;-400\n1000;2,5;0;inf\n",
    )
    .unwrap();
    assert_eq!(g, plain);
    assert!(
        notes.len() == 1 && notes[0].contains("`Grade (%)`"),
        "{notes:?}"
    );
    // Feet and curvature per km (an imperial survey): every value in metres.
    let g = geometry::parse(
        "station_ft,superelevation_pct,curvature (1/km)\n0,2.5,0\n1640,2.5,0\n1968,-4,-2.5\n3280,2.5,0\n",
    )
    .unwrap();
    assert_eq!(g.crossfall_pct, plain.crossfall_pct);
    for (got, want) in g.distance_m.iter().zip([0.0, 1640.0, 1968.0, 3280.0]) {
        assert_eq!(*got, want * 0.3048);
    }
    for (got, want) in g.curvature_1_per_m.iter().zip(&plain.curvature_1_per_m) {
        assert!((got - want).abs() <= 1e-18, "{got} {want}");
    }
    // A radius in feet is a curvature per metre of 1/(0.3048·R).
    let g = geometry::parse("distance_m,cross slope [%],radius [ft]\n0,2,1000\n").unwrap();
    assert_eq!(g.curvature_1_per_m, [1.0 / (1000.0 * 0.3048)]);
    // Lat/Lon without a unit are degrees.
    let g = geometry::parse("distance_m,crossfall_pct,Lat,Lon\n0,2,59.3,18.1\n").unwrap();
    assert_eq!(g.coordinates_deg.as_deref(), Some(&[(59.3, 18.1)][..]));
}

#[test]
fn a_bad_cell_names_the_file_s_own_column() {
    let text = "Chainage (m);Crossfall (%);Radius (ft)\n0;2,5;300\n10;x;300\n";
    let e = err(text);
    assert_eq!((e.line, e.field.as_str()), (3, "Crossfall (%)"));
    let e = err("Chainage (m),Crossfall (%),Radius (ft)\n0,2,300\n10,2,0\n");
    assert_eq!((e.line, e.field.as_str()), (3, "Radius (ft)"));
    let e = err("Chainage (m),Crossfall (%)\n5,2\n4,2\n");
    assert_eq!((e.line, e.field.as_str()), (3, "Chainage (m)"));
}

#[test]
fn a_geometry_name_without_its_unit_or_misspelt_is_refused_not_skipped() {
    // A crossfall without a unit could be % or m/m; a misspelt geometry column
    // skipped would silently drop a curve.
    for (text, found, says) in [
        ("distance_m,crossfall\n0,2\n", "crossfall", "its unit"),
        (
            "distance_m,crossfall (deg)\n0,2\n",
            "crossfall (deg)",
            "its unit",
        ),
        (
            "distance_m,crossfall_pct,crosfall_pct\n0,2,2\n",
            "crosfall_pct",
            "a geometry column",
        ),
        (
            "distance_m,crossfall_pct,radious (m)\n0,2,300\n",
            "radious (m)",
            "a geometry column",
        ),
        (
            "distance_m,crossfall_pct,curvture_1_per_m\n0,2,0\n",
            "curvture_1_per_m",
            "a geometry column",
        ),
    ] {
        let e = err(text);
        assert_eq!(
            (e.line, e.found.as_deref()),
            (1, Some(found)),
            "{text}: {e}"
        );
        assert!(e.expected.contains(says), "{text}: {e}");
    }
}

/// A geometry that reads but may not say what its file meant gets a note: one row
/// (a constant wherever its chainage is), crossfalls that look like fractions.
#[test]
fn a_doubtful_geometry_is_noted() {
    let (g, notes) = geometry::parse_noted("distance_m,crossfall_pct\n5000,2\n").unwrap();
    assert!(g.is_constant() && g.crossfall_pct[0] == 2.0);
    assert!(
        notes.iter().any(|n| n.contains("one data row (at 5000 m)")),
        "{notes:?}"
    );
    let (_, notes) =
        geometry::parse_noted("distance_m,crossfall_pct\n0,0.025\n100,-0.02\n").unwrap();
    assert!(notes.iter().any(|n| n.contains("fractions")), "{notes:?}");
    // A curve to the right (negative radius) with a positive crossfall, falling
    // to the left, away from it: a superelevation given as a magnitude?
    let (_, notes) = geometry::parse_noted(
        "distance_m,crossfall_pct,radius_m\n0,2.5,\n500,5,-400\n600,5,-400\n",
    )
    .unwrap();
    assert!(
        notes.len() == 1 && notes[0].contains("at 500 m") && notes[0].contains("to the right"),
        "{notes:?}"
    );
    let (_, notes) = geometry::parse_noted(
        "distance_m,crossfall_pct,radius_m\n0,2.5,\n500,-5,-400\n600,-5,-400\n",
    )
    .unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    // A GPS logger's names for the coordinates.
    let g = geometry::parse("distance_m,crossfall_pct,GPS Lat,GPS Lon\n0,2,59.3,18.1\n").unwrap();
    assert!(g.coordinates_deg.is_some());
    // Ordinary crossfalls, and none at all, are not.
    for flat in ["0,2.5\n100,-3", "0,0\n100,0"] {
        let (_, notes) =
            geometry::parse_noted(&format!("distance_m,crossfall_pct\n{flat}\n")).unwrap();
        assert!(notes.is_empty(), "{notes:?}");
    }
}
