//! `--report`: one self-contained `report.html` of a study (`paper`, `sweep`,
//! `network`), to open in any browser or print, with no network.
//!
//! A [`Report`] is a small typed document: a title, the [`Provenance`]
//! (roadwear's version, the exact command line, the seeds, the input files),
//! the warnings and [`Section`]s of [`Block`]s (paragraphs, facts, tables from
//! [`roadwear_io::table::Table`], figures drawn by [`crate::plot::render_svg`]
//! from the same [`roadwear::figures`] panels as the commands' SVG/PNG files).
//! [`Report::to_html`] renders it as one HTML5 file: inline CSS, inline SVG,
//! no script, no external URL, no date, so the same inputs give the same bytes.
//! Numbers are written as in the CSV files ([`roadwear_io::fmt_f64`]); all text
//! is escaped. The builders of the three commands' reports are [`paper`],
//! [`sweep`] and [`network`].

pub mod network;
pub mod paper;
pub mod sweep;

use std::fmt::Write as _;

use roadwear_io::table::{Table, Value};

use crate::CliError;
use crate::plot::{self, Panel};

/// The report's file name in a command's output set.
pub const REPORT_FILE: &str = "report.html";

/// Rows of a long table shown in the report (the rest are in its CSV).
pub const MAX_ROWS: usize = 200;

/// A study report.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// The page's title and heading.
    pub title: String,
    /// Where the numbers come from.
    pub provenance: Provenance,
    /// Warnings, one sentence each (an empty list says "none").
    pub warnings: Vec<String>,
    /// The body.
    pub sections: Vec<Section>,
}

/// Version, command line, seeds and inputs of a report.
#[derive(Debug, Clone, Default)]
pub struct Provenance {
    /// roadwear's version.
    pub version: String,
    /// The command line, as a shell would take it back ([`command_line`]).
    pub command: String,
    /// The road seeds, in words (`seeds 1..=2 (…)`, or why there are none).
    pub seeds: String,
    /// Further facts: inputs and settings, `(label, value)`.
    pub facts: Vec<(String, String)>,
}

/// A headed section of the body.
#[derive(Debug, Clone, Default)]
pub struct Section {
    /// Its heading.
    pub heading: String,
    /// Its content, in order.
    pub blocks: Vec<Block>,
}

/// One piece of a section.
#[derive(Debug, Clone)]
pub enum Block {
    /// A paragraph of text.
    Paragraph(String),
    /// Labelled values (a definition list).
    Facts(Vec<(String, String)>),
    /// A table.
    Table(TableBlock),
    /// A figure (inline SVG).
    Figure(FigureBlock),
    /// Text shown verbatim (an input file).
    Verbatim {
        /// What it is (a file name).
        caption: String,
        /// The text.
        text: String,
    },
}

/// A table of the report.
#[derive(Debug, Clone)]
pub struct TableBlock {
    /// Its element id (`table-…`), unique in the report.
    pub id: String,
    /// Its caption.
    pub caption: String,
    /// The table (columns with units, typed rows; its preamble lines become notes).
    pub table: Table,
    /// Show at most this many rows (`None`: all).
    pub max_rows: Option<usize>,
    /// The file holding every row, named in the note on a cut table.
    pub file: Option<String>,
}

/// A figure of the report.
#[derive(Debug, Clone)]
pub struct FigureBlock {
    /// Its element id (`figure-…`), unique in the report.
    pub id: String,
    /// Its caption.
    pub caption: String,
    /// The `<svg …>…</svg>` element, without the XML namespace (HTML5 needs none).
    pub svg: String,
}

impl Block {
    /// A paragraph.
    pub fn text(s: impl Into<String>) -> Block {
        Block::Paragraph(s.into())
    }

    /// A table showing every row.
    pub fn table(id: &str, caption: impl Into<String>, table: Table) -> Block {
        Block::Table(TableBlock {
            id: format!("table-{id}"),
            caption: caption.into(),
            table,
            max_rows: None,
            file: None,
        })
    }

    /// A table cut to [`MAX_ROWS`] rows, the rest being in `file`.
    pub fn long_table(id: &str, caption: impl Into<String>, table: Table, file: &str) -> Block {
        Block::Table(TableBlock {
            id: format!("table-{id}"),
            caption: caption.into(),
            table,
            max_rows: Some(MAX_ROWS),
            file: Some(file.to_string()),
        })
    }

    /// A figure: `panels` on a `layout` grid of a `size` pixel canvas, as the commands draw them.
    pub fn figure(
        id: &str,
        caption: impl Into<String>,
        panels: &[Panel],
        layout: (usize, usize),
        size: (u32, u32),
    ) -> Result<Block, CliError> {
        let svg = plot::render_svg(panels, layout, size)?;
        Ok(Block::Figure(FigureBlock {
            id: format!("figure-{id}"),
            caption: caption.into(),
            svg: inline_svg(&svg, size),
        }))
    }
}

/// The SVG of plotters made an inline HTML element: its opening tag replaced by
/// one scaled by its view box alone (no fixed size, no XML namespace URL).
fn inline_svg(svg: &str, size: (u32, u32)) -> String {
    let body = svg
        .find("<svg")
        .and_then(|start| svg[start..].find('>').map(|end| &svg[start + end + 1..]))
        .unwrap_or(svg);
    format!(
        "<svg viewBox=\"0 0 {} {}\" role=\"img\">{}",
        size.0,
        size.1,
        body.trim_end()
    )
}

/// HTML-escaped text (element content and attribute values).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A table cell as the CSV writes it (numbers by [`roadwear_io::fmt_f64`]), escaped.
fn cell_text(v: &Value) -> String {
    match v {
        Value::Num(x) => roadwear_io::fmt_f64(*x),
        Value::Int(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Text(s) => escape(s),
        Value::Empty => String::new(),
    }
}

/// The process's command line, `roadwear` then its arguments, each quoted for a
/// POSIX shell where it needs to be (the program's path is left out: it
/// depends on the machine, not on the study).
pub fn command_line() -> String {
    let args: Vec<String> = std::env::args_os()
        .skip(1)
        .map(|a| shell_word(&a.to_string_lossy()))
        .collect();
    let mut line = "roadwear".to_string();
    for a in args {
        line.push(' ');
        line.push_str(&a);
    }
    line
}

/// `s` as one POSIX shell word: bare if it is plain, else in single quotes.
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The stylesheet: readable on screen, sober on paper.
const CSS: &str = "\
:root{color-scheme:light;--ink:#1d2430;--mute:#5b6473;--line:#d5dae1;--band:#f4f6f8;--accent:#1f5fa8;--warn:#8a4b00;--warnbg:#fff6e5}
*{box-sizing:border-box}
body{margin:0 auto;max-width:78rem;padding:1.5rem 2rem 3rem;font:15px/1.5 system-ui,-apple-system,'Segoe UI',Roboto,'DejaVu Sans',sans-serif;color:var(--ink);background:#fff}
h1{font-size:1.7rem;margin:0 0 .25rem}
h2{font-size:1.3rem;margin:2.2rem 0 .6rem;padding-bottom:.2rem;border-bottom:2px solid var(--line)}
.sub{color:var(--mute);margin:0 0 1rem}
nav{background:var(--band);border:1px solid var(--line);border-radius:6px;padding:.5rem 1rem;margin:1rem 0}
nav ol{margin:.2rem 0;padding-left:1.3rem;columns:2}
a{color:var(--accent)}
dl{display:grid;grid-template-columns:max-content 1fr;gap:.25rem 1.2rem;margin:.5rem 0}
dt{font-weight:600;color:var(--mute)}
dd{margin:0;overflow-wrap:anywhere}
code,pre{font-family:'DejaVu Sans Mono',Menlo,Consolas,monospace;font-size:.88em}
pre{background:var(--band);border:1px solid var(--line);border-radius:6px;padding:.7rem 1rem;overflow-x:auto;white-space:pre-wrap}
.warnings{background:var(--warnbg);border-left:4px solid var(--warn);padding:.5rem 1rem .5rem 2rem;margin:.5rem 0}
.warnings li{margin:.2rem 0}
.none{color:var(--mute)}
.tablewrap{overflow-x:auto;margin:.6rem 0 1.4rem}
table{border-collapse:collapse;font-size:.8rem;font-variant-numeric:tabular-nums}
caption{caption-side:top;text-align:left;font-weight:600;padding:.3rem 0;white-space:nowrap}
th,td{border:1px solid var(--line);padding:.2rem .4rem;vertical-align:top}
th{background:var(--band);text-align:left;font-weight:600}
th .unit{display:block;font-weight:400;color:var(--mute)}
td{white-space:nowrap}
td.num{text-align:right}
td.long{white-space:normal;min-width:24rem}
tbody tr:nth-child(even){background:#fafbfc}
.note{color:var(--mute);font-size:.85rem;margin:.2rem 0}
figure{margin:1rem 0 1.8rem}
figure svg{display:block;width:100%;height:auto;border:1px solid var(--line)}
figcaption{color:var(--mute);font-size:.9rem;margin-top:.3rem}
footer{margin-top:3rem;color:var(--mute);font-size:.85rem;border-top:1px solid var(--line);padding-top:.5rem}
@media print{body{max-width:none;padding:0;font-size:11pt}nav{display:none}h2{break-after:avoid}figure{break-inside:avoid}a{color:inherit;text-decoration:none}tbody tr:nth-child(even){background:none}}
";

impl Report {
    /// The report as one HTML5 document (UTF-8), the same bytes for the same report.
    pub fn to_html(&self) -> String {
        let mut o = String::new();
        let title = escape(&self.title);
        let _ = write!(
            o,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta name=\"generator\" content=\"roadwear {}\">\n\
             <link rel=\"icon\" href=\"data:,\">\n<title>{title}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n",
            escape(&self.provenance.version)
        );
        let _ = writeln!(
            o,
            "<header>\n<h1>{title}</h1>\n<p class=\"sub\">roadwear {}: dynamic road wear of heavy vehicles on dual-track roads with crossfall</p>\n</header>",
            escape(&self.provenance.version)
        );
        // Contents.
        o.push_str("<nav aria-label=\"contents\"><strong>Contents</strong>\n<ol>\n");
        o.push_str("<li><a href=\"#provenance\">Provenance</a></li>\n<li><a href=\"#warnings\">Warnings</a></li>\n");
        for (k, s) in self.sections.iter().enumerate() {
            let _ = writeln!(
                o,
                "<li><a href=\"#section-{}\">{}</a></li>",
                k + 1,
                escape(&s.heading)
            );
        }
        o.push_str("</ol>\n</nav>\n");
        // Provenance.
        let p = &self.provenance;
        o.push_str("<section id=\"provenance\">\n<h2>Provenance</h2>\n<dl>\n");
        let mut facts = vec![
            ("roadwear version".to_string(), escape(&p.version)),
            (
                "command".to_string(),
                format!("<code>{}</code>", escape(&p.command)),
            ),
            ("seeds".to_string(), escape(&p.seeds)),
        ];
        facts.extend(p.facts.iter().map(|(k, v)| (k.clone(), escape(v))));
        for (k, v) in facts {
            let _ = writeln!(o, "<dt>{}</dt><dd>{v}</dd>", escape(&k));
        }
        o.push_str("</dl>\n</section>\n");
        // Warnings.
        o.push_str("<section id=\"warnings\">\n<h2>Warnings</h2>\n");
        if self.warnings.is_empty() {
            o.push_str("<p class=\"none\">None.</p>\n");
        } else {
            o.push_str("<ul class=\"warnings\">\n");
            for w in &self.warnings {
                let _ = writeln!(o, "<li>{}</li>", escape(w));
            }
            o.push_str("</ul>\n");
        }
        o.push_str("</section>\n");
        for (k, s) in self.sections.iter().enumerate() {
            let _ = writeln!(
                o,
                "<section id=\"section-{}\">\n<h2>{}</h2>",
                k + 1,
                escape(&s.heading)
            );
            for b in &s.blocks {
                block_html(&mut o, b);
            }
            o.push_str("</section>\n");
        }
        let _ = writeln!(
            o,
            "<footer>Written by roadwear {}. Every number in this report is also in the files beside it; \
             the figures are those of the SVG/PNG files.</footer>\n</body>\n</html>",
            escape(&p.version)
        );
        o
    }
}

fn block_html(o: &mut String, b: &Block) {
    match b {
        Block::Paragraph(t) => {
            let _ = writeln!(o, "<p>{}</p>", escape(t));
        }
        Block::Facts(f) => {
            o.push_str("<dl>\n");
            for (k, v) in f {
                let _ = writeln!(o, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
            }
            o.push_str("</dl>\n");
        }
        Block::Verbatim { caption, text } => {
            let _ = writeln!(
                o,
                "<p class=\"note\">{}</p>\n<pre>{}</pre>",
                escape(caption),
                escape(text.trim_end())
            );
        }
        Block::Figure(f) => {
            let _ = writeln!(
                o,
                "<figure id=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>",
                escape(&f.id),
                f.svg,
                escape(&f.caption)
            );
        }
        Block::Table(t) => table_html(o, t),
    }
}

fn table_html(o: &mut String, t: &TableBlock) {
    let total = t.table.rows.len();
    let shown = t.max_rows.map_or(total, |m| m.min(total));
    let _ = writeln!(
        o,
        "<div class=\"tablewrap\">\n<table id=\"{}\" data-rows=\"{total}\">\n<caption>{}</caption>",
        escape(&t.id),
        escape(&t.caption)
    );
    o.push_str("<thead><tr>");
    for c in &t.table.columns {
        if c.unit.is_empty() {
            let _ = write!(o, "<th scope=\"col\">{}</th>", escape(&c.name));
        } else {
            let _ = write!(
                o,
                "<th scope=\"col\">{}<span class=\"unit\">{}</span></th>",
                escape(&c.name),
                escape(&c.unit)
            );
        }
    }
    o.push_str("</tr></thead>\n<tbody>\n");
    for row in t.table.rows.iter().take(shown) {
        o.push_str("<tr>");
        for v in row {
            let numeric = match v {
                Value::Num(_) | Value::Int(_) => true,
                // Numbers formatted as text (`1.23 (1.20)`, `+0.05`, `–`).
                Value::Text(s) => s.starts_with(|c: char| c.is_ascii_digit() || "+-–".contains(c)),
                _ => false,
            };
            let class = if numeric {
                " class=\"num\""
            } else if matches!(v, Value::Text(s) if s.chars().count() > 40) {
                " class=\"long\""
            } else {
                ""
            };
            let _ = write!(o, "<td{class}>{}</td>", cell_text(v));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</tbody>\n</table>\n");
    if shown < total {
        let file = t.file.as_deref().unwrap_or("the CSV file");
        let _ = writeln!(
            o,
            "<p class=\"note\">The first {shown} of {total} rows; every row is in {}.</p>",
            escape(file)
        );
    }
    for line in &t.table.preamble {
        let _ = writeln!(o, "<p class=\"note\">{}</p>", escape(line));
    }
    o.push_str("</div>\n");
}

/// The report's warnings on the rows of a study: one line per kind raised.
pub fn study_warnings(counts: &[(&str, usize)], rows: usize) -> Vec<String> {
    counts
        .iter()
        .map(|(kind, n)| {
            format!(
                "{kind}: {n} of {rows} rows ({}; the `warnings` column of runs.csv marks them)",
                warning_meaning(kind)
            )
        })
        .collect()
}

/// What a warning kind of [`roadwear::warnings::KINDS`] means, in a few words.
pub fn warning_meaning(kind: &str) -> &'static str {
    match kind {
        "rough_road" => "IRI above 10 m/km, beyond the range the model was built for",
        "unusual_speed" => "a speed outside 20-150 km/h",
        "liftoff" => "a tyre left the road at some station",
        "coarse_spacing" => "fewer than 20 profile samples per period of a vehicle mode",
        "cross_slope" => {
            "the two tracks' level difference implies a cross-slope; crossfall comes from the crossfall input only"
        }
        "one_track" => "one track drives both wheel paths",
        "short_lead_in" => "the lead-in is shorter than the start transient takes to decay",
        "section_shortened" => "the road ends before the section: it is shortened",
        "no_iri" => "the section is too short for the IRI filter",
        "geometry_short" => {
            "the geometry ends before the section does (or starts after it): its end values are held"
        }
        "smooth_road" => {
            "IRI below 0.2 m/km, smoother than any paved road: a unit error, a dead channel, or a synthetic road"
        }
        "spike" => {
            "a sample stands more than 0.1 m off both its neighbours: a dropout or a no-data value"
        }
        _ => "see the roadwear documentation",
    }
}

/// A list of numbers as the CSV files write them, `a, b, c`.
pub fn numbers(xs: &[f64]) -> String {
    xs.iter()
        .map(|x| roadwear_io::fmt_f64(*x))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The synthetic roads' settings as report facts.
pub fn road_facts(r: &crate::study_out::RoadSettings) -> Vec<(String, String)> {
    let f = roadwear_io::fmt_f64;
    [
        ("road length evaluated", format!("{} m", f(r.length_m))),
        ("road lead-in", format!("{} m", f(r.lead_in_m))),
        ("road sample spacing", format!("{} m", f(r.dx_m))),
        ("ISO 8608 waviness", f(r.waviness)),
        ("track width", format!("{} m", f(r.track_width_m))),
        ("track coherence", r.coherence.to_string()),
        (
            "synthesis band",
            format!(
                "{}–{} cycles/m",
                f(r.band_cycles_per_m.0),
                f(r.band_cycles_per_m.1)
            ),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// An input file's text for a [`Block::Verbatim`] (`None` if it cannot be read again).
pub fn input_file(path: &std::path::Path) -> Option<Block> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(Block::Verbatim {
        caption: format!("{}, as read:", path.display()),
        text,
    })
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use roadwear_io::table::Column;

    #[test]
    fn escapes_text_and_quotes_shell_words() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
        );
        assert_eq!(shell_word("--out"), "--out");
        assert_eq!(shell_word("a b"), "'a b'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word(""), "''");
    }

    #[test]
    fn long_tables_are_cut_with_a_note_and_cells_escaped() {
        let mut t = Table::new(vec![Column::new("x_m", "m"), Column::new("name", "")]);
        for k in 0..250u32 {
            t.rows
                .push(vec![Value::Num(f64::from(k) * 0.5), Value::text("<&>")]);
        }
        let r = Report {
            title: "T <1>".into(),
            sections: vec![Section {
                heading: "S".into(),
                blocks: vec![Block::long_table("t", "cap", t, "t.csv")],
            }],
            ..Report::default()
        };
        let html = r.to_html();
        assert_eq!(html.matches("<tr>").count(), 1 + MAX_ROWS);
        assert!(html.contains("The first 200 of 250 rows; every row is in t.csv."));
        assert!(html.contains("<td>&lt;&amp;&gt;</td>") && !html.contains("<&>"));
        assert!(html.contains("<td class=\"num\">99.5</td>"));
        assert!(html.contains("<title>T &lt;1&gt;</title>"));
        assert!(html.contains("<th scope=\"col\">x_m<span class=\"unit\">m</span></th>"));
    }

    #[test]
    fn figures_are_inline_svg_without_urls() {
        let panel = Panel {
            title: "a <b>".into(),
            ..Panel::default()
        };
        let b = Block::figure("f", "cap", &[panel], (1, 1), (400, 300)).unwrap();
        let Block::Figure(f) = b else { panic!() };
        assert!(
            f.svg
                .starts_with("<svg viewBox=\"0 0 400 300\" role=\"img\">")
        );
        assert!(f.svg.ends_with("</svg>"));
        assert!(!f.svg.contains("http"));
        assert!(f.svg.contains("a &lt;b&gt;"));
    }
}
