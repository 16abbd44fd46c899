//! A study's tables: `runs.csv`, `cells.csv`, `failures.csv`, with the
//! columns of [`roadwear::study::columns`].

use std::fmt::Write as _;

use roadwear::study::columns::{self as cols, FAILURE_COLUMNS};
use roadwear::study::{Cell, RunFailure, RunRecord, Spread, road_iri};

use super::{Column, Kind, Table, Value};
use crate::{fmt_f64, one_line};

/// The kind of the study tables' column `name` (runs, cells, failures, Table 5-1):
/// labels and reasons are text, seeds, realizations and counts whole numbers,
/// `nonlinear_run` a flag, the rest numbers.
pub fn kind_of(name: &str) -> Kind {
    match name {
        "vehicle" | "road" | "warnings" | "reason" => Kind::Text,
        "seed" | "realization" | "n" => Kind::U64,
        "nonlinear_run" => Kind::Bool,
        _ => Kind::F64,
    }
}

/// `(name, unit)` pairs as [`Column`]s of the kinds of [`kind_of`].
pub fn typed_columns<N: Into<String> + AsRef<str>>(
    spec: impl IntoIterator<Item = (N, &'static str)>,
) -> Vec<Column> {
    spec.into_iter()
        .map(|(n, u)| {
            let k = kind_of(n.as_ref());
            Column::new(n, u).of(k)
        })
        .collect()
}

/// The `runs.csv` columns for the study's `wheels`; see [`cols::run_columns`].
pub fn run_columns(labels: bool, wheels: &[String]) -> Vec<Column> {
    typed_columns(cols::run_columns(labels, wheels))
}

/// One `runs.csv` row, in the order of [`run_columns`]: the study's `wheels`, of
/// which the run's vehicle has `own_wheels` (its DLCs in that order).
pub fn run_row(
    r: &RunRecord,
    labels: bool,
    wheels: &[String],
    own_wheels: &[String],
) -> Vec<Value> {
    let c = &r.criteria;
    let mut f = Vec::with_capacity(cols::RUN_COLUMNS.len() + wheels.len() + 6);
    if labels {
        f.push(Value::text(&r.vehicle));
        f.push(Value::text(&r.road));
        f.push(Value::Num(c.power));
    }
    f.extend([
        Value::Num(r.speed_kmh),
        Value::Num(r.crossfall_pct),
        Value::opt_num(r.iri_target_m_per_km),
        Value::opt_int(r.seed),
        Value::Int(r.realization as u64),
        Value::Num(r.iri_left_m_per_km),
        Value::Num(r.iri_right_m_per_km),
        Value::Num(c.p95_norm_left),
        Value::Num(c.p95_norm_right),
        Value::Num(c.lr_difference_pct),
        Value::Num(c.dafc_left),
        Value::Num(c.dafc_right),
    ]);
    if !labels {
        f.push(Value::Num(c.power));
    }
    f.extend(wheels.iter().map(|w| {
        own_wheels
            .iter()
            .position(|o| o == w)
            .and_then(|i| c.dlc.get(i))
            .map_or(Value::Empty, |&d| Value::Num(d))
    }));
    f.push(Value::Num(c.liftoff_fraction));
    f.push(Value::Bool(r.nonlinear_run));
    f.push(Value::Text(
        r.warnings.kinds().collect::<Vec<_>>().join(";"),
    ));
    f
}

fn spread_values(s: &Spread) -> [Value; 6] {
    let (lo, hi) = s.ci95.unzip();
    [
        Value::Num(s.mean),
        Value::Num(s.std),
        Value::opt_num(lo),
        Value::opt_num(hi),
        Value::Num(s.p2_5),
        Value::Num(s.p97_5),
    ]
}

/// `cells.csv`: one row per (vehicle, road, speed, crossfall, exponent) over
/// the realizations: `n`, then mean, standard deviation, 95 % t-interval of
/// the mean and 2.5/97.5 percentiles of single realizations of the
/// normalized p95s and the left–right difference; `iri` holds each road's
/// mean IRIs (see [`road_iri`]), `comments` go into the preamble.
pub fn cells_table(cells: &[Cell], iri: &[(String, f64, f64)], comments: &[String]) -> Table {
    let mut t = Table::new(typed_columns(cols::cell_columns()));
    t.preamble = comments.to_vec();
    for c in cells {
        let (il, ir) = road_iri(iri, &c.road);
        let mut f = vec![
            Value::text(&c.vehicle),
            Value::text(&c.road),
            Value::opt_num(c.iri_target_m_per_km),
            Value::Num(il),
            Value::Num(ir),
            Value::Num(c.speed_kmh),
            Value::Num(c.crossfall_pct),
            Value::Num(c.power),
            Value::Int(c.p95_norm_left.n as u64),
        ];
        for sp in [&c.p95_norm_left, &c.p95_norm_right, &c.lr_difference_pct] {
            f.extend(spread_values(sp));
        }
        t.rows.push(f);
    }
    t
}

/// The `failures.csv` columns.
pub fn failure_columns() -> Vec<Column> {
    typed_columns(FAILURE_COLUMNS)
}

/// One failure: a run (every exponent; `power` empty) or a cell whose
/// statistics are not finite (`realization` and `seed` empty).
#[derive(Debug, Clone, PartialEq)]
pub struct FailureRow {
    /// Vehicle label.
    pub vehicle: String,
    /// Road label.
    pub road: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %.
    pub crossfall_pct: f64,
    /// Realization (runs only).
    pub realization: Option<usize>,
    /// Seed of the synthetic road (runs on synthetic roads only).
    pub seed: Option<u64>,
    /// Exponent (cells only).
    pub power: Option<f64>,
    /// Why.
    pub reason: String,
}

impl FailureRow {
    /// The row of a failed run (its reason on one line).
    pub fn of_run(f: &RunFailure) -> FailureRow {
        FailureRow {
            vehicle: f.vehicle.clone(),
            road: f.road.clone(),
            speed_kmh: f.speed_kmh,
            crossfall_pct: f.crossfall_pct,
            realization: Some(f.realization),
            seed: f.seed,
            power: None,
            reason: one_line(&f.reason),
        }
    }

    /// The `failures.csv` row, in the order of [`failure_columns`].
    pub fn values(&self) -> Vec<Value> {
        vec![
            Value::text(&self.vehicle),
            Value::text(&self.road),
            Value::Num(self.speed_kmh),
            Value::Num(self.crossfall_pct),
            Value::opt_int(self.realization.map(|r| r as u64)),
            Value::opt_int(self.seed),
            Value::opt_num(self.power),
            Value::text(&self.reason),
        ]
    }

    /// `vehicle `…`, road `…`, 80 km/h, 2 % crossfall, realization 3 (seed 4): reason`.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "vehicle `{}`, road `{}`, {} km/h, {} % crossfall",
            self.vehicle,
            self.road,
            fmt_f64(self.speed_kmh),
            fmt_f64(self.crossfall_pct)
        );
        if let Some(r) = self.realization {
            let _ = write!(s, ", realization {r}");
            if let Some(seed) = self.seed {
                let _ = write!(s, " (seed {seed})");
            }
        }
        if let Some(p) = self.power {
            let _ = write!(s, ", n = {}", fmt_f64(p));
        }
        format!("{s}: {}", self.reason)
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use roadwear::damage::Criteria;
    use roadwear::study::criteria_from_array;
    use roadwear::warnings::WarningSet;

    fn record() -> RunRecord {
        let dlc = vec![0.1, 0.2, 0.3, 0.4];
        RunRecord {
            vehicle: "truck, 2 axles".into(),
            road: "iri 2".into(),
            speed_kmh: 80.0,
            crossfall_pct: 2.0,
            iri_target_m_per_km: Some(2.0),
            seed: Some(3),
            realization: 0,
            iri_left_m_per_km: 2.01,
            iri_right_m_per_km: 1.99,
            nonlinear_run: false,
            warnings: WarningSet(0),
            criteria: Criteria {
                power: 4.0,
                dlc,
                ..criteria_from_array(&[0.0; 23])
            },
        }
    }

    #[test]
    fn rows_match_their_columns() {
        let own: Vec<String> = ["front_left", "front_right", "rear_left", "rear_right"]
            .map(String::from)
            .to_vec();
        // A study that mixes in a vehicle with a third axle: its wheels add columns,
        // which this run leaves empty.
        let mut wheels = own.clone();
        wheels.extend(["tag_left".to_string(), "tag_right".to_string()]);
        for labels in [false, true] {
            assert_eq!(
                run_row(&record(), labels, &wheels, &own).len(),
                run_columns(labels, &wheels).len()
            );
        }
        let row = run_row(&record(), true, &wheels, &own);
        assert_eq!(row[0], Value::text("truck, 2 axles"));
        assert_eq!(row[2], Value::Num(4.0));
        let at = |name: &str| {
            run_columns(true, &wheels)
                .iter()
                .position(|c| c.name == name)
                .unwrap()
        };
        assert_eq!(row[at("dlc_rear_right")], Value::Num(0.4));
        assert_eq!(row[at("dlc_tag_left")], Value::Empty);
        assert_eq!(failure_columns().len(), 8);
        // Every value is of its column's kind (what Parquet and the sidecar declare).
        crate::table::meta::check_row(&run_columns(true, &wheels), &row).unwrap();
        crate::table::meta::check_row(
            &run_columns(false, &wheels),
            &run_row(&record(), false, &wheels, &own),
        )
        .unwrap();
    }
}
