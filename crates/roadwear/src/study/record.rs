//! A run's numbers as a flat array (for checks and compact storage), and the
//! check that none of them is infinite or NaN.

use crate::damage::Criteria;

/// Names of the numbers of a [`Criteria`], in the order of [`criteria_to_array`].
pub const CRITERIA_FIELDS: [&str; 21] = [
    "power",
    "static_aggregate_zero_crossfall",
    "static_aggregate_left",
    "static_aggregate_right",
    "p95_left",
    "p95_right",
    "p95_norm_left",
    "p95_norm_right",
    "lr_difference_pct",
    "dafc_left",
    "dafc_right",
    "dlc_front_left",
    "dlc_front_right",
    "dlc_rear_left",
    "dlc_rear_right",
    "mean_force_front_left_n",
    "mean_force_front_right_n",
    "mean_force_rear_left_n",
    "mean_force_rear_right_n",
    "static_lef_left",
    "static_lef_right",
];

/// Every number of `c`, in the order of [`CRITERIA_FIELDS`] (plus the lift-off
/// fraction last), for checks and compact storage.
pub fn criteria_to_array(c: &Criteria) -> [f64; 22] {
    let d = c.dlc.to_array();
    let m = c.mean_force_n.to_array();
    [
        c.power,
        c.static_aggregate_zero_crossfall,
        c.static_aggregate_left,
        c.static_aggregate_right,
        c.p95_left,
        c.p95_right,
        c.p95_norm_left,
        c.p95_norm_right,
        c.lr_difference_pct,
        c.dafc_left,
        c.dafc_right,
        d[0],
        d[1],
        d[2],
        d[3],
        m[0],
        m[1],
        m[2],
        m[3],
        c.static_lef_left,
        c.static_lef_right,
        c.liftoff_fraction,
    ]
}

/// The inverse of [`criteria_to_array`].
pub fn criteria_from_array(a: &[f64; 22]) -> Criteria {
    Criteria {
        power: a[0],
        static_aggregate_zero_crossfall: a[1],
        static_aggregate_left: a[2],
        static_aggregate_right: a[3],
        p95_left: a[4],
        p95_right: a[5],
        p95_norm_left: a[6],
        p95_norm_right: a[7],
        lr_difference_pct: a[8],
        dafc_left: a[9],
        dafc_right: a[10],
        dlc: [a[11], a[12], a[13], a[14]].into(),
        mean_force_n: [a[15], a[16], a[17], a[18]].into(),
        static_lef_left: a[19],
        static_lef_right: a[20],
        liftoff_fraction: a[21],
    }
}

/// The first non-finite number of a record, by name: a run that produced one
/// blew up, and is a failure rather than a row.
pub fn non_finite(iri: (f64, f64), criteria: &[Criteria]) -> Option<(&'static str, f64)> {
    if !iri.0.is_finite() {
        return Some(("iri_left_m_per_km", iri.0));
    }
    if !iri.1.is_finite() {
        return Some(("iri_right_m_per_km", iri.1));
    }
    for c in criteria {
        let a = criteria_to_array(c);
        for (k, &x) in a.iter().enumerate() {
            if !x.is_finite() {
                return Some((
                    CRITERIA_FIELDS
                        .get(k)
                        .copied()
                        .unwrap_or("liftoff_fraction"),
                    x,
                ));
            }
        }
    }
    None
}

/// Words for a non-finite number, so no `inf`/`NaN` text reaches an output.
pub fn non_finite_word(x: f64) -> &'static str {
    if x.is_nan() {
        "not a number"
    } else if x > 0.0 {
        "overflowed to +infinity"
    } else {
        "overflowed to -infinity"
    }
}
