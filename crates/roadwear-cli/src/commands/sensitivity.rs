//! `roadwear sensitivity FILE.toml`: which vehicle keys matter, one at a time
//! (elasticities, a tornado) and globally (Morris μ*, μ, σ with their convergence).
//!
//! The file's schema, defaults and checks are [`roadwear_io::sensitivity_file`]
//! (documented in `examples/sensitivity.toml`); the designs and estimators are
//! [`roadwear::sensitivity`]. Every design point is one vehicle run through
//! [`roadwear::evaluate`] on the same roads (the mean over `realizations` seeds),
//! in parallel; results are collected in the design's order, so the files are
//! byte-identical for any `--threads`.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use rayon::prelude::*;
use roadwear::evaluate::{Scenario, Stations};
use roadwear::figures::tornado::{self, TornadoBar};
use roadwear::road::Profile;
use roadwear::road::iso8608::{self, RoadSpec, Roughness};
use roadwear::sensitivity::{
    self, MorrisDesign, convergence_counts, morris_indices, oat_effect, oat_points,
    rank_by_magnitude,
};
use roadwear::vehicle::Vehicle;
use roadwear_io::sensitivity_file::{
    SensRoad, SensitivityFile, key_unit, load_sensitivity, perturb,
};
use roadwear_io::table::{Column, Table, Value};
use serde::Serialize;

use super::print_stdout;
use crate::formats::fmt_f64;
use crate::study_out::{self, threads_arg};
use crate::{CliError, output, plot};

/// `roadwear sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// Sensitivity file (TOML; see examples/sensitivity.toml).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// Output directory (created if missing; must be empty unless --force); its
    /// files appear together at the end, or not at all after an error.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads (default: one per core); the output is the same for any count.
    #[arg(long, value_name = "N", value_parser = threads_arg)]
    pub threads: Option<usize>,
    /// Write into a non-empty output directory (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
    /// Table formats (`--format`, `--csv-comments`).
    #[command(flatten)]
    pub tables: crate::tables::TableArgs,
}

/// The files `roadwear sensitivity` may write.
pub const SENSITIVITY_FILES: [&str; 9] = [
    "points.csv",
    "oat.csv",
    "tornado.svg",
    "tornado.png",
    "morris.csv",
    "morris_convergence.csv",
    "morris.svg",
    "morris.png",
    "summary.json",
];

/// Bars in a tornado.
const TORNADO_TOP: usize = 15;
/// Lines in a convergence chart.
const CONVERGENCE_TOP: usize = 8;

/// An output's axis label, with its unit.
fn output_label(name: &str) -> String {
    match name {
        "lr_difference_pct" => "L–R difference of the p95 aggregates (%)".into(),
        "p95_norm_left" => "left p95 aggregate / static (-)".into(),
        "p95_norm_right" => "right p95 aggregate / static (-)".into(),
        "dafc_left" => "left DAFC (-)".into(),
        "dafc_right" => "right DAFC (-)".into(),
        n => n.to_string(),
    }
}

#[derive(Debug, Serialize)]
struct Ranked {
    key: String,
    value: f64,
}

#[derive(Debug, Serialize)]
struct OutputSummary {
    output: String,
    baseline: Option<f64>,
    /// OAT keys by |Δy| (top 10), Δy = y(high) − y(low).
    oat_top_delta: Vec<Ranked>,
    /// Morris keys by μ* (top 10).
    morris_top_mu_star: Vec<Ranked>,
    /// Whether the top 5 by μ* at half the trajectories are those at all of them.
    morris_top5_stable_from_half: Option<bool>,
}

#[derive(Debug, Serialize)]
struct Summary {
    command: String,
    file: String,
    vehicle: String,
    speed_kmh: f64,
    crossfall_pct: f64,
    power: f64,
    road: String,
    seed: u64,
    realizations: usize,
    length_m: f64,
    lead_in_m: f64,
    keys: Vec<String>,
    oat_points: usize,
    morris_trajectories: Option<usize>,
    morris_levels: Option<usize>,
    morris_delta: Option<f64>,
    morris_seed: Option<u64>,
    runs: usize,
    threads: usize,
    elapsed_s: f64,
    outputs: Vec<OutputSummary>,
    files: Vec<String>,
}

/// The roads every point runs on.
fn roads(f: &SensitivityFile, max_length_m: f64) -> Result<Vec<Profile>, CliError> {
    match &f.road {
        SensRoad::File(p) => Ok(vec![roadwear_io::profile::read_profile(p)?]),
        SensRoad::Iri(iri) => (0..f.realizations)
            .map(|i| {
                let spec = RoadSpec {
                    roughness: Roughness::Iri(*iri),
                    length_m: f.length_m,
                    lead_in_m: f.lead_in_m,
                    tail_m: roadwear::limits::road_tail_m(RoadSpec::default().tail_m, max_length_m),
                    seed: f.seed.checked_add(i as u64).ok_or_else(|| {
                        CliError::input(format!(
                            "seed {} with {} realizations passes u64::MAX",
                            f.seed, f.realizations
                        ))
                    })?,
                    ..RoadSpec::default()
                };
                iso8608::generate(&spec).map_err(|e| CliError::input(format!("road: {e}")))
            })
            .collect(),
    }
}

/// The vehicle of each point, checked like a vehicle file.
fn vehicles(
    file: &std::path::Path,
    f: &SensitivityFile,
    points: &[Vec<f64>],
    what: &str,
) -> Result<Vec<Vehicle>, CliError> {
    points
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let v = perturb(&f.vehicle, &f.keys, x).map_err(CliError::input)?;
            v.validate()
                .map_err(|e| e.to_string())
                .and_then(|()| {
                    roadwear_io::vehicle_file::check_statics(&v).map_err(|e| e.to_string())
                })
                .map_err(|why| {
                    let set: Vec<String> = f
                        .keys
                        .iter()
                        .zip(x)
                        .zip(&f.factors)
                        .filter(|((_, xv), fa)| **xv != fa.base)
                        .map(|((k, xv), _)| format!("{} = {}", k.name(), fmt_f64(*xv)))
                        .collect();
                    CliError::input(format!(
                        "{}: field `vary`: found {what} point {i} ({}), expected a valid vehicle at every design point ({why}); narrow the ranges",
                        file.display(),
                        set.join(", ")
                    ))
                })?;
            Ok(v)
        })
        .collect()
}

/// The mean of each output over the roads, per vehicle, in order.
fn run_points(
    f: &SensitivityFile,
    vehicles: &[Vehicle],
    roads: &[Profile],
    pool: &rayon::ThreadPool,
) -> Result<Vec<Vec<f64>>, CliError> {
    let scenario = Scenario {
        speed_kmh: f.speed_kmh,
        crossfall_pct: f.crossfall_pct,
        power: f.power,
        stations: Stations::LeadIn {
            lead_in_m: f.lead_in_m,
            length_m: Some(f.length_m),
        },
    };
    let jobs: Vec<(usize, usize)> = (0..vehicles.len())
        .flat_map(|p| (0..roads.len()).map(move |r| (p, r)))
        .collect();
    let bar = study_out::progress_bar_of(jobs.len() as u64, "runs");
    let results: Vec<Result<Vec<f64>, String>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(p, r)| {
                let v = &vehicles[p];
                let out = roadwear::evaluate(v, &roads[r], &scenario)
                    .map_err(|e| format!("point {p}, road {r}: {e}"))
                    .and_then(|rep| {
                        let all = rep.criteria.values(&v.wheel_names());
                        f.outputs
                            .iter()
                            .map(|o| {
                                all.iter()
                                    .find(|(k, _)| k == o)
                                    .map(|(_, x)| *x)
                                    .filter(|x| x.is_finite())
                                    .ok_or_else(|| {
                                        format!("point {p}, road {r}: {o} is not finite")
                                    })
                            })
                            .collect()
                    });
                bar.inc(1);
                out
            })
            .collect()
    });
    bar.finish_and_clear();
    let failed: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    if !failed.is_empty() {
        let list: Vec<String> = failed.iter().take(5).map(|s| s.to_string()).collect();
        return Err(CliError::run(format!(
            "{} of {} runs failed ({}); nothing was written",
            failed.len(),
            results.len(),
            list.join("; ")
        )));
    }
    let n = roads.len();
    let ys: Vec<Vec<f64>> = results.into_iter().map(|r| r.unwrap_or_default()).collect();
    Ok(ys
        .chunks(n)
        .map(|c| {
            (0..f.outputs.len())
                .map(|o| c.iter().map(|y| y[o]).sum::<f64>() / n as f64)
                .collect()
        })
        .collect())
}

/// Run `roadwear sensitivity`.
pub fn run(args: &SensitivityArgs) -> anyhow::Result<()> {
    let f = load_sensitivity(&args.file)?;
    let mut names: Vec<String> = SENSITIVITY_FILES.iter().map(|s| s.to_string()).collect();
    for stem in ["points", "oat", "morris", "morris_convergence"] {
        names.extend(crate::tables::TableArgs::all_names(stem));
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &names)?;
    let who = roadwear_io::table::meta::Provenance::of("sensitivity");
    let started = std::time::Instant::now();
    let k = f.factors.len();
    let names: Vec<String> = f.keys.iter().map(|k| k.name().to_string()).collect();
    let oat = if f.methods.oat {
        oat_points(&f.factors)
    } else {
        Vec::new()
    };
    let design: Option<MorrisDesign> = if f.methods.morris {
        Some(
            sensitivity::morris_design(k, f.trajectories, f.levels, f.morris_seed)
                .map_err(|e| CliError::input(e.to_string()))?,
        )
    } else {
        None
    };
    let morris_pts = design
        .as_ref()
        .map(|d| d.scaled(&f.factors))
        .unwrap_or_default();
    let mut all_vehicles = vehicles(&args.file, &f, &oat, "OAT")?;
    all_vehicles.extend(vehicles(&args.file, &f, &morris_pts, "Morris")?);
    let longest = all_vehicles
        .iter()
        .map(Vehicle::length_m)
        .fold(0.0, f64::max);
    let roads = roads(&f, longest)?;
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::run(format!("cannot start {threads} worker threads: {e}")))?;
    let ys = run_points(&f, &all_vehicles, &roads, &pool)?;
    let (y_oat, y_morris) = ys.split_at(oat.len());
    let elapsed_s = started.elapsed().as_secs_f64();

    let road_label = match &f.road {
        SensRoad::Iri(x) => format!("IRI {} m/km", fmt_f64(*x)),
        SensRoad::File(p) => p.display().to_string(),
    };
    let scene = format!(
        "{}, {} km/h, {} % crossfall, {}{}",
        f.vehicle_name,
        fmt_f64(f.speed_kmh),
        fmt_f64(f.crossfall_pct),
        road_label,
        if f.realizations > 1 {
            format!(" (mean of {} roads)", f.realizations)
        } else {
            String::new()
        }
    );
    let mut files = Vec::new();

    // points.csv: every design point with its outputs.
    let mut cols = vec![Column::new("method", ""), Column::new("point", "")];
    cols.extend(names.iter().map(|n| Column::new(n.clone(), "")));
    cols.extend(f.outputs.iter().map(|o| Column::new(o.clone(), "")));
    let mut t = Table::new(cols);
    for (method, pts, y) in [("oat", &oat, y_oat), ("morris", &morris_pts, y_morris)] {
        for (i, (x, y)) in pts.iter().zip(y).enumerate() {
            let mut row = vec![Value::text(method), Value::Int(i as u64)];
            row.extend(x.iter().map(|&v| Value::Num(v)));
            row.extend(y.iter().map(|&v| Value::Num(v)));
            t.rows.push(row);
        }
    }
    files.extend(
        args.tables
            .write(&mut set, "points", true, &who, &t.kinds_from_rows())?,
    );

    let mut summaries: Vec<OutputSummary> = f
        .outputs
        .iter()
        .map(|o| OutputSummary {
            output: o.clone(),
            baseline: None,
            oat_top_delta: Vec::new(),
            morris_top_mu_star: Vec::new(),
            morris_top5_stable_from_half: None,
        })
        .collect();

    if f.methods.oat {
        let mut t = Table::new(Column::list(&[
            ("output", ""),
            ("rank", ""),
            ("key", ""),
            ("unit", ""),
            ("base", ""),
            ("low", ""),
            ("high", ""),
            ("y_base", ""),
            ("y_low", ""),
            ("y_high", ""),
            ("delta_y", ""),
            ("elasticity", ""),
        ]));
        let mut panels = Vec::new();
        for (o, out) in f.outputs.iter().enumerate() {
            let y0 = y_oat[0][o];
            let effects: Vec<_> = f
                .factors
                .iter()
                .enumerate()
                .map(|(i, fa)| oat_effect(fa, y0, y_oat[1 + 2 * i][o], y_oat[2 + 2 * i][o]))
                .collect();
            let order = rank_by_magnitude(&effects.iter().map(|e| e.delta_y).collect::<Vec<_>>());
            for (rank, &i) in order.iter().enumerate() {
                let (fa, e) = (&f.factors[i], &effects[i]);
                t.rows.push(vec![
                    Value::text(out),
                    Value::Int(rank as u64 + 1),
                    Value::text(&names[i]),
                    Value::text(key_unit(&names[i])),
                    Value::Num(fa.base),
                    Value::Num(fa.low),
                    Value::Num(fa.high),
                    Value::Num(e.y_base),
                    Value::Num(e.y_low),
                    Value::Num(e.y_high),
                    Value::Num(e.delta_y),
                    Value::opt_num(e.elasticity),
                ]);
            }
            summaries[o].baseline = Some(y0);
            summaries[o].oat_top_delta = order
                .iter()
                .take(10)
                .map(|&i| Ranked {
                    key: names[i].clone(),
                    value: effects[i].delta_y,
                })
                .collect();
            let bars: Vec<TornadoBar> = order
                .iter()
                .take(TORNADO_TOP)
                .map(|&i| TornadoBar {
                    name: names[i].clone(),
                    y_low: effects[i].y_low,
                    y_high: effects[i].y_high,
                })
                .collect();
            panels.push(tornado::tornado(
                &format!("{scene}: one key at a time"),
                &output_label(out),
                y0,
                &bars,
            ));
        }
        files.extend(
            args.tables
                .write(&mut set, "oat", true, &who, &t.kinds_from_rows())?,
        );
        let bars = k.min(TORNADO_TOP) as u32;
        let size = (
            1000,
            ((120 + 34 * bars) * panels.len() as u32).clamp(300, 8000),
        );
        for ext in ["svg", "png"] {
            let name = format!("tornado.{ext}");
            plot::render(&set.file(&name), &panels, (panels.len(), 1), size)?;
            files.push(name);
        }
    }

    if let Some(d) = &design {
        let r = f.trajectories;
        let counts = convergence_counts(r);
        let mut t = Table::new(Column::list(&[
            ("output", ""),
            ("rank", ""),
            ("key", ""),
            ("unit", ""),
            ("low", ""),
            ("high", ""),
            ("mu_star", ""),
            ("mu", ""),
            ("sigma", ""),
        ]));
        let mut tc = Table::new(Column::list(&[
            ("output", ""),
            ("trajectories", ""),
            ("rank", ""),
            ("key", ""),
            ("mu_star", ""),
        ]));
        let mut panels = Vec::new();
        for (o, out) in f.outputs.iter().enumerate() {
            let y: Vec<f64> = y_morris.iter().map(|y| y[o]).collect();
            let full = morris_indices(d, &y, r);
            let mu_star: Vec<f64> = full.iter().map(|m| m.mu_star).collect();
            let order = rank_by_magnitude(&mu_star);
            for (rank, &i) in order.iter().enumerate() {
                let (fa, m) = (&f.factors[i], &full[i]);
                t.rows.push(vec![
                    Value::text(out),
                    Value::Int(rank as u64 + 1),
                    Value::text(&names[i]),
                    Value::text(key_unit(&names[i])),
                    Value::Num(fa.low),
                    Value::Num(fa.high),
                    Value::Num(m.mu_star),
                    Value::Num(m.mu),
                    Value::Num(m.sigma),
                ]);
            }
            let mut by_count = Vec::new();
            let mut top5 = Vec::new();
            for &c in &counts {
                let m: Vec<f64> = morris_indices(d, &y, c).iter().map(|m| m.mu_star).collect();
                let ord = rank_by_magnitude(&m);
                for (rank, &i) in ord.iter().enumerate() {
                    tc.rows.push(vec![
                        Value::text(out),
                        Value::Int(c as u64),
                        Value::Int(rank as u64 + 1),
                        Value::text(&names[i]),
                        Value::Num(m[i]),
                    ]);
                }
                let mut t5: Vec<usize> = ord.iter().take(5).copied().collect();
                t5.sort_unstable();
                top5.push((c, t5));
                by_count.push(m);
            }
            let stable = top5
                .iter()
                .filter(|(c, _)| *c >= r.div_ceil(2))
                .all(|(_, t5)| Some(t5) == top5.last().map(|x| &x.1));
            summaries[o].morris_top5_stable_from_half = Some(stable);
            summaries[o].morris_top_mu_star = order
                .iter()
                .take(10)
                .map(|&i| Ranked {
                    key: names[i].clone(),
                    value: mu_star[i],
                })
                .collect();
            let top: Vec<usize> = order.iter().take(CONVERGENCE_TOP).copied().collect();
            let top_names: Vec<String> = top.iter().map(|&i| names[i].clone()).collect();
            let conv: Vec<Vec<f64>> = by_count
                .iter()
                .map(|m| top.iter().map(|&i| m[i]).collect())
                .collect();
            panels.push(tornado::morris_convergence(
                &format!("Morris μ* against r ({} levels)", f.levels),
                out,
                &top_names,
                &counts,
                &conv,
            ));
            let sig: Vec<f64> = top.iter().map(|&i| full[i].sigma).collect();
            let mus: Vec<f64> = top.iter().map(|&i| full[i].mu_star).collect();
            panels.push(tornado::morris_scatter(
                &format!("Morris σ against μ*, r = {r}"),
                out,
                &top_names,
                &mus,
                &sig,
            ));
        }
        files.extend(
            args.tables
                .write(&mut set, "morris", true, &who, &t.kinds_from_rows())?,
        );
        files.extend(args.tables.write(
            &mut set,
            "morris_convergence",
            true,
            &who,
            &tc.kinds_from_rows(),
        )?);
        let rows = f.outputs.len();
        for ext in ["svg", "png"] {
            let name = format!("morris.{ext}");
            plot::render(
                &set.file(&name),
                &panels,
                (rows, 2),
                (1400, (460 * rows as u32).min(8000)),
            )?;
            files.push(name);
        }
    }

    files.push("summary.json".into());
    let summary = Summary {
        command: format!("roadwear {} sensitivity", env!("CARGO_PKG_VERSION")),
        file: args.file.display().to_string(),
        vehicle: f.vehicle_name.clone(),
        speed_kmh: f.speed_kmh,
        crossfall_pct: f.crossfall_pct,
        power: f.power,
        road: road_label,
        seed: f.seed,
        realizations: roads.len(),
        length_m: f.length_m,
        lead_in_m: f.lead_in_m,
        keys: names.clone(),
        oat_points: oat.len(),
        morris_trajectories: design.as_ref().map(|d| d.trajectories.len()),
        morris_levels: design.as_ref().map(|d| d.levels),
        morris_delta: design.as_ref().map(|d| d.delta),
        morris_seed: design.as_ref().map(|_| f.morris_seed),
        runs: all_vehicles.len() * roads.len(),
        threads,
        elapsed_s,
        outputs: summaries,
        files: files.clone(),
    };
    set.write("summary.json", study_out::json_text(&summary)?.as_bytes())?;
    set.commit()?;

    let mut o = String::new();
    let _ = writeln!(
        o,
        "sensitivity: {} key(s), {} design point(s) x {} road(s) = {} runs in {:.2} s on {} thread(s) ({scene})",
        k,
        all_vehicles.len(),
        roads.len(),
        summary.runs,
        elapsed_s,
        threads
    );
    for s in &summary.outputs {
        if let Some(top) = s.oat_top_delta.first() {
            let _ = writeln!(
                o,
                "{}: baseline {:.4}; largest OAT effect {} (Δ = {:.4})",
                s.output,
                s.baseline.unwrap_or(f64::NAN),
                top.key,
                top.value
            );
        }
        if let Some(top) = s.morris_top_mu_star.first() {
            let _ = writeln!(
                o,
                "{}: largest Morris μ* {} ({:.4})",
                s.output, top.key, top.value
            );
        }
    }
    let _ = writeln!(o, "wrote {}: {}", args.out.display(), files.join(" "));
    print_stdout(&o)?;
    Ok(())
}
