//! Crossfall and horizontal curvature along the road (MODEL.md 7.2).
//!
//! Given at chainages (the profile's distance frame) and interpolated
//! linearly; before the first and after the last chainage the end values
//! hold (a survey's geometry rarely covers the lead-in exactly, and holding the
//! end value is what a constant `--crossfall` does everywhere).

use crate::limits::MAX_CROSSFALL_PCT;
use crate::{Error, Result};

/// Largest |curvature| accepted, 1/m: a 10 m radius, tighter than any
/// road a heavy vehicle drives at speed; beyond it a number is a unit error.
pub const MAX_ABS_CURVATURE_1_PER_M: f64 = 0.1;

/// Crossfall and curvature at chainages, optionally with coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Chainages, m, strictly increasing (at least one).
    pub distance_m: Vec<f64>,
    /// Crossfall at each chainage, % (signed as MODEL.md 1: positive falls to the left).
    pub crossfall_pct: Vec<f64>,
    /// Horizontal curvature at each chainage, 1/m (positive: a curve to the left).
    pub curvature_1_per_m: Vec<f64>,
    /// Latitude and longitude at each chainage, degrees (WGS 84), when known.
    pub coordinates_deg: Option<Vec<(f64, f64)>>,
}

impl Geometry {
    /// A checked geometry: equal lengths, at least one point, strictly
    /// increasing finite chainages, crossfall within ±[`MAX_CROSSFALL_PCT`],
    /// curvature within ±[`MAX_ABS_CURVATURE_1_PER_M`], coordinates in range.
    pub fn new(
        distance_m: Vec<f64>,
        crossfall_pct: Vec<f64>,
        curvature_1_per_m: Vec<f64>,
        coordinates_deg: Option<Vec<(f64, f64)>>,
    ) -> Result<Self> {
        let n = distance_m.len();
        if n == 0 {
            return Err(Error::profile("a geometry needs at least one point"));
        }
        if crossfall_pct.len() != n
            || curvature_1_per_m.len() != n
            || coordinates_deg.as_ref().is_some_and(|c| c.len() != n)
        {
            return Err(Error::profile(
                "geometry columns of different lengths (distance, crossfall, curvature, coordinates)",
            ));
        }
        for (i, &x) in distance_m.iter().enumerate() {
            if !x.is_finite() {
                return Err(Error::param("distance_m", x, "a finite chainage"));
            }
            if i > 0 && x <= distance_m[i - 1] {
                return Err(Error::param(
                    "distance_m",
                    x,
                    &format!("chainages increasing (after {} m)", distance_m[i - 1]),
                ));
            }
        }
        if let Some(&c) = crossfall_pct
            .iter()
            .find(|c| !(c.is_finite() && c.abs() <= MAX_CROSSFALL_PCT))
        {
            return Err(Error::param(
                "crossfall_pct",
                c,
                &format!("a crossfall within ±{MAX_CROSSFALL_PCT} %"),
            ));
        }
        if let Some(&k) = curvature_1_per_m
            .iter()
            .find(|k| !(k.is_finite() && k.abs() <= MAX_ABS_CURVATURE_1_PER_M))
        {
            return Err(Error::param(
                "curvature_1_per_m",
                k,
                &format!(
                    "a curvature within ±{MAX_ABS_CURVATURE_1_PER_M} 1/m (a radius of 10 m or more)"
                ),
            ));
        }
        if let Some(&(lat, lon)) = coordinates_deg.iter().flatten().find(|(lat, lon)| {
            !(lat.is_finite() && lat.abs() <= 90.0 && lon.is_finite() && lon.abs() <= 180.0)
        }) {
            return Err(Error::param(
                "latitude_deg, longitude_deg",
                format!("{lat}, {lon}"),
                "a latitude within ±90° and a longitude within ±180°",
            ));
        }
        Ok(Geometry {
            distance_m,
            crossfall_pct,
            curvature_1_per_m,
            coordinates_deg,
        })
    }

    /// A constant crossfall on a straight road (the simple case).
    pub fn constant(crossfall_pct: f64) -> Result<Self> {
        Geometry::new(vec![0.0], vec![crossfall_pct], vec![0.0], None)
    }

    /// True when crossfall and curvature are the same everywhere.
    pub fn is_constant(&self) -> bool {
        self.crossfall_pct
            .iter()
            .all(|&c| c == self.crossfall_pct[0])
            && self
                .curvature_1_per_m
                .iter()
                .all(|&k| k == self.curvature_1_per_m[0])
    }

    /// Crossfall (%) and curvature (1/m) at chainage `x_m`, interpolated linearly.
    pub fn at(&self, x_m: f64) -> (f64, f64) {
        let (i, t) = self.locate(x_m);
        let lerp = |v: &[f64]| {
            if t == 0.0 {
                v[i]
            } else {
                v[i] + t * (v[i + 1] - v[i])
            }
        };
        (lerp(&self.crossfall_pct), lerp(&self.curvature_1_per_m))
    }

    /// Latitude and longitude (degrees) at `x_m`, interpolated linearly, when known.
    pub fn coordinates_at(&self, x_m: f64) -> Option<(f64, f64)> {
        let c = self.coordinates_deg.as_ref()?;
        let (i, t) = self.locate(x_m);
        if t == 0.0 {
            return Some(c[i]);
        }
        Some((
            c[i].0 + t * (c[i + 1].0 - c[i].0),
            c[i].1 + t * (c[i + 1].1 - c[i].1),
        ))
    }

    /// The interval `i` and fraction `t ∈ [0, 1)` of `x_m` (ends held: `t = 0`).
    fn locate(&self, x_m: f64) -> (usize, f64) {
        let d = &self.distance_m;
        let n = d.len();
        if n == 1 || x_m <= d[0] {
            return (0, 0.0);
        }
        if x_m >= d[n - 1] {
            return (n - 1, 0.0);
        }
        // First index with d[i] > x, so d[i-1] <= x < d[i].
        let i = d.partition_point(|&v| v <= x_m) - 1;
        (i, (x_m - d[i]) / (d[i + 1] - d[i]))
    }

    /// Mean crossfall (%) and curvature (1/m) at the chainages `x_m`.
    pub fn mean_at(&self, x_m: &[f64]) -> (f64, f64) {
        let mut sum = (0.0, 0.0);
        for &x in x_m {
            let (c, k) = self.at(x);
            sum.0 += c;
            sum.1 += k;
        }
        let count = x_m.len().max(1) as f64;
        (sum.0 / count, sum.1 / count)
    }

    /// The same geometry with chainages shifted by `offset_m` (a section's chainage offset).
    pub fn shifted(mut self, offset_m: f64) -> Self {
        for x in &mut self.distance_m {
            *x += offset_m;
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let g = Geometry::new(
            vec![0.0, 10.0, 30.0],
            vec![2.0, -2.0, -2.0],
            vec![0.0, 0.0, 0.01],
            None,
        )
        .unwrap();
        assert_eq!(g.at(-5.0), (2.0, 0.0));
        assert_eq!(g.at(5.0), (0.0, 0.0));
        assert_eq!(g.at(20.0), (-2.0, 0.005));
        assert_eq!(g.at(99.0), (-2.0, 0.01));
        assert!(!g.is_constant());
        assert!(Geometry::constant(3.0).unwrap().is_constant());
    }

    #[test]
    fn refuses_what_is_not_a_geometry() {
        assert!(Geometry::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![0.0, 0.0], None).is_err());
        assert!(Geometry::new(vec![0.0], vec![25.0], vec![0.0], None).is_err());
        assert!(Geometry::new(vec![0.0], vec![1.0], vec![0.5], None).is_err());
        assert!(Geometry::new(vec![0.0], vec![1.0], vec![0.0], Some(vec![(91.0, 0.0)])).is_err());
    }
}
