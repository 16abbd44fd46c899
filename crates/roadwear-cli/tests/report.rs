//! `--report`: the `report.html` of `sweep` and `network` holds every table's
//! rows (the CSV's numbers, digit for digit), every figure as inline SVG, the
//! warnings and the provenance; it refers to nothing outside itself; the same
//! inputs give the same bytes; names are HTML-escaped.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::util::{Csv, bin, stderr};

/// Run `roadwear ARGS` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the roadwear binary runs")
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Text of an element's content with the report's five escapes undone.
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// The HTML of the element `<tag id="id" …>…</tag>` (panics if absent).
fn element<'a>(html: &'a str, tag: &str, id: &str) -> &'a str {
    let open = format!("<{tag} id=\"{id}\"");
    let start = html
        .find(&open)
        .unwrap_or_else(|| panic!("no {open} in the report"));
    let close = format!("</{tag}>");
    let end = html[start..].find(&close).expect("the element closes") + start;
    &html[start..end + close.len()]
}

/// A report table: its header cells (name and unit) and its body rows, unescaped.
struct HtmlTable {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    total_rows: usize,
}

fn cells_of(row: &str, tag: &str) -> Vec<String> {
    // `<th ` and `<td>`/`<td class…`, not `<thead>`.
    let open = if tag == "th" { "<th " } else { "<td" };
    let close = format!("</{tag}>");
    row.split(open)
        .skip(1)
        .map(|c| {
            let body = &c[c.find('>').unwrap() + 1..c.find(&close).unwrap()];
            // A header's unit is a span after its name.
            let name = body.split("<span").next().unwrap();
            unescape(name)
        })
        .collect()
}

fn table(html: &str, id: &str) -> HtmlTable {
    let t = element(html, "table", id);
    let total_rows: usize = t
        .split("data-rows=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .and_then(|n| n.parse().ok())
        .expect("data-rows");
    let head = &t[t.find("<thead>").unwrap()..t.find("</thead>").unwrap()];
    let body = &t[t.find("<tbody>").unwrap()..t.find("</tbody>").unwrap()];
    HtmlTable {
        header: cells_of(head, "th"),
        rows: body
            .split("<tr>")
            .skip(1)
            .map(|r| cells_of(r, "td"))
            .collect(),
        total_rows,
    }
}

/// No reference to anything outside the file: no URL, no script, no external
/// style or image; links only to its own anchors.
fn assert_self_contained(html: &str) {
    let lower = html.to_ascii_lowercase();
    for bad in [
        "http://",
        "https://",
        "<script",
        "src=",
        "url(",
        "@import",
        "<iframe",
        "<object",
        "<embed",
        "xlink:href",
        "//cdn",
    ] {
        assert!(!lower.contains(bad), "the report contains `{bad}`");
    }
    for href in lower.split("href=\"").skip(1) {
        let target = href.split('"').next().unwrap();
        assert!(
            target.starts_with('#') || target == "data:,",
            "a link out of the report: {target}"
        );
    }
    assert!(html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"));
    assert!(html.trim_end().ends_with("</html>"));
}

/// A sweep over a vehicle file and a road file whose names hold `<&>`, with a
/// 20 m lead-in (every row warns of a short lead-in): written into `dir`.
fn sweep_study(dir: &Path) {
    fs::copy(
        data_dir().join("studies/heavy_truck.toml"),
        dir.join("truck <&> 'x'.toml"),
    )
    .unwrap();
    assert_ok(&run_in(
        dir,
        &[
            "road",
            "generate",
            "--iri",
            "3",
            "--length",
            "300",
            "--lead-in",
            "50",
            "--seed",
            "7",
            "--out",
            "road<&>.csv",
        ],
    ));
    fs::write(
        dir.join("study.toml"),
        "speeds_kmh = [60, 80]\ncrossfalls_pct = [0, 3]\nrealizations = 2\nseed = 5\n\
         vehicles = [\"truck <&> 'x'.toml\"]\n\
         [roads]\niri_m_per_km = [2]\nfiles = [\"road<&>.csv\"]\n[road]\nlength_m = 200\nlead_in_m = 20\n",
    )
    .unwrap();
}

#[test]
fn sweep_report_holds_the_tables_figure_warnings_and_provenance() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    sweep_study(dir);
    let o = run_in(dir, &["sweep", "study.toml", "--out", "out", "--report"]);
    assert_ok(&o);
    let out = dir.join("out");
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert_self_contained(&html);

    // Provenance: the version and the exact command line (quoted as a shell takes it).
    assert!(html.contains(&format!(
        "<dt>roadwear version</dt><dd>{}</dd>",
        env!("CARGO_PKG_VERSION")
    )));
    assert!(
        html.contains(
            "<dt>command</dt><dd><code>roadwear sweep study.toml --out out --report</code></dd>"
        ),
        "{html}"
    );
    assert!(html.contains("seeds 5..=6 (realization r uses seed 5 + r)"));

    // The cells table is cells.csv, cell for cell (numbers in the same digits).
    let csv = Csv::read(&out.join("cells.csv"));
    let t = table(&html, "table-cells");
    assert_eq!(t.header, csv.header);
    assert_eq!(t.total_rows, csv.rows.len());
    assert_eq!(t.rows, csv.rows);
    // 1 vehicle × 2 roads × 2 speeds × 2 crossfalls.
    assert_eq!(t.rows.len(), 8);
    // Units under the names.
    assert!(html.contains("<th scope=\"col\">speed_kmh<span class=\"unit\">km/h</span></th>"));

    // Each road's IRI: the cells' own.
    let iri = table(&html, "table-road-iri");
    assert_eq!(iri.rows.len(), 2);
    for r in &iri.rows {
        let c = csv
            .rows
            .iter()
            .find(|c| c[csv.col("road")] == r[0])
            .expect("the road is in cells.csv");
        assert_eq!(r[1], c[csv.col("iri_left_m_per_km")]);
        assert_eq!(r[2], c[csv.col("iri_right_m_per_km")]);
    }

    // The figure, inline and non-empty, with the same drawing as figure.svg.
    let fig = element(&html, "figure", "figure-sweep");
    assert!(fig.contains("<svg viewBox=\"0 0 "));
    let svg_file = fs::read_to_string(out.join("figure.svg")).unwrap();
    let body = |s: &str| {
        let start = s.find("<svg").unwrap();
        let open_end = s[start..].find('>').unwrap() + start + 1;
        s[open_end..s.rfind("</svg>").unwrap()].trim().to_string()
    };
    assert_eq!(body(fig), body(&svg_file));
    assert!(fig.matches("<polyline").count() + fig.matches("<path").count() >= 4);

    // The warnings: every row has the short lead-in (runs.csv says so too).
    let runs = Csv::read(&out.join("runs.csv"));
    let n = runs.rows.len();
    assert_eq!(n, 12, "2 speeds × 2 crossfalls × (2 realizations + 1 file)");
    let warned = runs
        .rows
        .iter()
        .filter(|r| r[runs.col("warnings")].contains("short_lead_in"))
        .count();
    assert_eq!(warned, n);
    let w = element(&html, "section", "warnings");
    assert!(
        w.contains(&format!("short_lead_in: {n} of {n} rows")),
        "{w}"
    );

    // Names are escaped: the vehicle and the road, never raw.
    assert!(html.contains("truck &lt;&amp;&gt; &#39;x&#39;.toml"));
    assert!(html.contains("road&lt;&amp;&gt;.csv"));
    assert!(!html.contains("<&>"));
    // The study file is shown as read.
    assert!(html.contains("vehicles = [&quot;truck &lt;&amp;&gt; &#39;x&#39;.toml&quot;]"));

    // summary.json lists the report among the files.
    let summary = fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"report.html\""), "{summary}");
}

#[test]
fn same_inputs_give_the_same_report_bytes_and_no_flag_no_report() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    for d in [a.path(), b.path()] {
        sweep_study(d);
        assert_ok(&run_in(
            d,
            &["sweep", "study.toml", "--out", "out", "--report"],
        ));
    }
    let read = |d: &Path| fs::read(d.join("out/report.html")).unwrap();
    assert_eq!(read(a.path()), read(b.path()));
    // Without --report there is none.
    assert_ok(&run_in(
        a.path(),
        &["sweep", "study.toml", "--out", "plain"],
    ));
    assert!(!a.path().join("plain/report.html").exists());
}

/// A small network (two sections, one of them broken) and a fleet of two.
fn network(dir: &Path) {
    for (name, iri, seed) in [("a", "2", "3"), ("c", "3", "4")] {
        assert_ok(&run_in(
            dir,
            &[
                "road",
                "generate",
                "--iri",
                iri,
                "--length",
                "450",
                "--dx",
                "0.1",
                "--seed",
                seed,
                "--out",
                &format!("{name}.csv"),
            ],
        ));
    }
    fs::write(dir.join("b.csv"), "distance_m,left_m,right_m\n0,x,0\n").unwrap();
    fs::write(
        dir.join("network.toml"),
        "segment_m = 100\n\
         [[sections]]\nid = \"A <1>\"\nprofile = \"a.csv\"\ncrossfall_pct = 2\ndirection = \"north\"\nlane = \"1\"\n\
         [[sections]]\nid = \"B\"\nprofile = \"b.csv\"\ncrossfall_pct = 2\n\
         [[sections]]\nid = \"C\"\nprofile = \"c.csv\"\ncrossfall_pct = 3\n\
         [[fleet]]\nvehicle = \"paper-4x2\"\ntrucks_per_day = 300\nspeed_kmh = 80\n\
         [[fleet]]\nvehicle = \"rigid-6x4\"\ntrucks_per_day = 120\nspeed_kmh = 70\n",
    )
    .unwrap();
}

#[test]
fn network_report_holds_the_fleet_the_sections_and_their_maps() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    network(dir);
    let o = run_in(
        dir,
        &["network", "network.toml", "--out", "out", "--report"],
    );
    // Section B is broken: skipped, exit 1, the others written with the report.
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = dir.join("out");
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert_self_contained(&html);
    assert!(html.contains("<code>roadwear network network.toml --out out --report</code>"));

    let fleet = table(&html, "table-fleet");
    assert_eq!(
        fleet.rows,
        [
            ["paper-4x2", "300", "80", "2"],
            ["rigid-6x4", "120", "70", "3"]
        ]
    );
    let sections = table(&html, "table-sections");
    let status: Vec<(&str, &str)> = sections
        .rows
        .iter()
        .map(|r| (r[0].as_str(), r[4].as_str()))
        .collect();
    assert_eq!(status, [("A <1>", "done"), ("B", "failed"), ("C", "done")]);
    assert!(
        sections.rows[1][7].contains("b.csv"),
        "{:?}",
        sections.rows[1]
    );
    // The failure is a warning too.
    let w = element(&html, "section", "warnings");
    assert!(w.contains("Section B failed and is skipped"), "{w}");

    // Each vehicle's whole-section p95: summary.json's.
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let p95 = table(&html, "table-section-p95");
    assert_eq!(p95.rows.len(), 4);
    for r in &p95.rows {
        let sec = summary["sections"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["id"] == r[0].as_str())
            .unwrap();
        let v = sec["vehicles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["vehicle"] == r[1].as_str())
            .unwrap();
        // serde_json's float parser may miss the last bit.
        for (cell, key) in [(&r[3], "p95_norm_left"), (&r[4], "p95_norm_right")] {
            let (a, b) = (cell.parse::<f64>().unwrap(), v[key].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-14 * b.abs(), "{key}: {a} vs {b}");
        }
    }

    // The fleet table is fleet.csv, row for row.
    let csv = Csv::read(&out.join("fleet.csv"));
    let t = table(&html, "table-fleet-esal");
    assert_eq!(t.header, csv.header);
    assert_eq!(t.rows, csv.rows);
    // Two sections of 450 m in 100 m segments.
    assert_eq!(t.rows.len(), 10);

    // A strip map per section run, the same drawing as its map file.
    for id in ["A__1_", "C"] {
        let fig = element(&html, "figure", &format!("figure-map-{id}"));
        assert!(fig.contains("<svg viewBox=\"0 0 1200 "));
        assert!(out.join(format!("map-{id}.svg")).exists());
    }
    assert!(!html.contains("figure-map-B"));
    assert!(html.contains("Section A &lt;1&gt;"));
}

#[test]
fn long_tables_show_200_rows_and_point_to_the_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // 6 speeds × 6 crossfalls × 6 IRI levels = 216 cells.
    fs::write(
        dir.join("study.toml"),
        "speeds_kmh = [40, 50, 60, 70, 80, 90]\ncrossfalls_pct = [0, 1, 2, 3, 4, 5]\n\
         [roads]\niri_m_per_km = [1, 2, 3, 4, 5, 6]\n[road]\nlength_m = 60\nlead_in_m = 20\ndx_m = 0.1\n",
    )
    .unwrap();
    assert_ok(&run_in(
        dir,
        &["sweep", "study.toml", "--out", "out", "--report"],
    ));
    let html = fs::read_to_string(dir.join("out/report.html")).unwrap();
    let csv = Csv::read(&dir.join("out/cells.csv"));
    assert_eq!(csv.rows.len(), 216);
    let t = table(&html, "table-cells");
    assert_eq!(t.total_rows, 216);
    assert_eq!(t.rows[..], csv.rows[..200]);
    assert!(html.contains("The first 200 of 216 rows; every row is in cells.csv."));
}

#[test]
fn paper_report_sets_table_5_1_beside_the_papers_with_both_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    assert_ok(&run_in(dir, &["paper", "--out", "out", "--report"]));
    let out = dir.join("out");
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert_self_contained(&html);
    assert!(html.contains("<code>roadwear paper --out out --report</code>"));
    assert!(html.contains("seed 1; one realization, as in the paper"));

    // table5_1.csv, every row, digit for digit.
    let csv = Csv::read(&out.join("table5_1.csv"));
    let t = table(&html, "table-table5-1");
    assert_eq!(t.header, csv.header);
    assert_eq!(t.rows, csv.rows);
    assert_eq!(t.rows.len(), 5 * 6 * 9);
    // The grids: speed × crossfall rows, one column per IRI; each cell ours (paper)
    // and ours − paper, from the CSV's numbers.
    let grid = table(&html, "table-table5-1-grid");
    let diff = table(&html, "table-table5-1-diff");
    assert_eq!((grid.rows.len(), grid.header.len()), (30, 11));
    assert_eq!(grid.header[10], "IRI 10 m/km");
    let (speeds, crossfalls) = ([40, 60, 80, 100, 120], [0, 1, 2, 3, 4, 5]);
    let iris = ["0.5", "1", "2", "3", "4", "5", "6", "8", "10"];
    for r in &csv.rows {
        let num = |name: &str| r[csv.col(name)].parse::<f64>().unwrap();
        let s = speeds
            .iter()
            .position(|&v| f64::from(v) == num("speed_kmh"))
            .unwrap();
        let c = crossfalls
            .iter()
            .position(|&v| f64::from(v) == num("crossfall_pct"))
            .unwrap();
        let i = iris
            .iter()
            .position(|v| *v == r[csv.col("iri_m_per_km")])
            .unwrap();
        let row = 6 * s + c;
        assert_eq!(
            grid.rows[row][2 + i],
            format!("{:.2} ({:.2})", num("ours_pct"), num("paper_pct"))
        );
        assert_eq!(diff.rows[row][2 + i], format!("{:+.2}", num("diff_pp")));
    }
    // The section-5 values, the band summary, Figures 5-1 and 4-4.
    assert_eq!(table(&html, "table-section5").rows.len(), 4);
    assert_eq!(table(&html, "table-table5-1-bands").rows.len(), 3);
    for id in ["figure-5-1", "figure-4-4"] {
        assert!(element(&html, "figure", id).contains("<svg viewBox="));
    }
    // The warnings count the rows of runs.csv that raise each.
    let runs = Csv::read(&out.join("runs.csv"));
    let rough = runs
        .rows
        .iter()
        .filter(|r| r[runs.col("warnings")].contains("rough_road"))
        .count();
    assert!(rough > 0);
    assert!(
        element(&html, "section", "warnings").contains(&format!("rough_road: {rough} of 270 rows"))
    );
}
