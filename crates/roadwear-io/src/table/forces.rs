//! `forces.csv`: per station the distance, the tyre normal forces and the
//! aggregate `Σ_axles P^n` of each wheel path, for any number of tyres and
//! wheel paths.

use std::io;

use super::{Column, TableWriter, write_numeric_columns};
use crate::fmt_f64;

/// The `forces.csv` columns: `distance_m`, `{tyre}_n` per tyre name, then
/// `aggregate_{path}_n{p}` per wheel path name for exponent `power`.
pub fn columns(tyres: &[&str], paths: &[&str], power: f64) -> Vec<Column> {
    let p = fmt_f64(power);
    let mut cols = vec![Column::new("distance_m", "m").described("chainage of the station")];
    cols.extend(
        tyres.iter().map(|t| {
            Column::new(format!("{t}_n"), "N").described(format!("tyre normal force, {t}"))
        }),
    );
    cols.extend(paths.iter().map(|w| {
        Column::new(format!("aggregate_{w}_n{p}"), format!("N^{p}"))
            .described(format!("sum over the axles of P^{p} on the {w} wheel path"))
    }));
    cols
}

/// Write `forces.csv` with `w`, row by row (a 500 km road has 10⁷ rows: no
/// whole-file string): the `preamble`, the [`columns`] of `tyres` and `paths`,
/// then per station `distance_m[k]`, `forces_n[i][k]` per tyre and
/// `aggregates[j][k]` per wheel path.
pub fn write(
    w: &mut dyn TableWriter,
    preamble: &[String],
    (tyres, forces_n): (&[&str], &[&[f64]]),
    (paths, aggregates): (&[&str], &[&[f64]]),
    distance_m: &[f64],
    power: f64,
) -> io::Result<()> {
    w.begin(preamble, &columns(tyres, paths, power))?;
    let mut cols: Vec<&[f64]> = Vec::with_capacity(1 + forces_n.len() + aggregates.len());
    cols.push(distance_m);
    cols.extend_from_slice(forces_n);
    cols.extend_from_slice(aggregates);
    write_numeric_columns(w, &cols)?;
    w.finish()
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use crate::table::csv::CsvWriter;

    #[test]
    fn any_number_of_tyres_and_paths() {
        let tyres = [
            "a1_left", "a1_right", "a2_left", "a2_right", "a3_left", "a3_right",
        ];
        let f: Vec<Vec<f64>> = (0..6).map(|i| vec![f64::from(i), 0.5]).collect();
        let forces: Vec<&[f64]> = f.iter().map(|v| v.as_slice()).collect();
        let agg = [vec![1e20, 2.0], vec![3.0, 4.0]];
        let aggregates: Vec<&[f64]> = agg.iter().map(|v| v.as_slice()).collect();
        let mut out = Vec::new();
        write(
            &mut CsvWriter::new(&mut out),
            &["inputs".into()],
            (&tyres, &forces),
            (&["left", "right"], &aggregates),
            &[0.0, 0.05],
            4.0,
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "# inputs\n\
             distance_m,a1_left_n,a1_right_n,a2_left_n,a2_right_n,a3_left_n,a3_right_n,aggregate_left_n4,aggregate_right_n4\n\
             0,0,1,2,3,4,5,1e20,3\n\
             0.05,0.5,0.5,0.5,0.5,0.5,0.5,2,4\n"
        );
        assert_eq!(columns(&tyres, &["left"], 2.5)[7].unit, "N^2.5");
    }
}
