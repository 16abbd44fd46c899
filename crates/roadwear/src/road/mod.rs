//! Road profiles: ISO 8608 synthesis (single and dual track), IRI, spectra.
//!
//! MODEL.md section 2. A [`Profile`] is a uniformly sampled longitudinal
//! profile with one or more tracks (wheel paths); distances are in metres
//! from the profile's own origin `start_m`.

pub mod analysis;
pub mod coherence;
pub mod fit;
pub mod geometry;
pub mod iri;
pub mod iso8608;
pub mod spectrum;

pub use coherence::{Coherence, CoherenceTable};
pub use geometry::Geometry;
pub use iso8608::{IsoClass, RoadSpec, Roughness};

use crate::{Error, Result};

/// One wheel path of a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Name as written in files: `left`, `right`, or a channel name.
    pub name: String,
    /// Elevation at each sample, m.
    pub elevation_m: Vec<f64>,
}

/// A uniformly sampled road profile with one or more tracks.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Distance of the first sample, m.
    pub start_m: f64,
    /// Sample spacing, m (> 0).
    pub dx_m: f64,
    /// The tracks, all of the same length; the first is the left wheel path,
    /// the second (if any) the right.
    pub tracks: Vec<Track>,
    /// The evaluated section `[from, to]` in m (same frame as `start_m`),
    /// when the profile was generated with a lead-in or a file records one.
    pub section_m: Option<(f64, f64)>,
    /// Free-text description (file title, generator settings).
    pub title: String,
}

impl Profile {
    /// A checked profile: `dx_m > 0`, at least one track, equal lengths
    /// (at least 2 samples), finite elevations.
    pub fn new(start_m: f64, dx_m: f64, tracks: Vec<Track>) -> Result<Self> {
        if !(dx_m.is_finite() && dx_m > 0.0) {
            return Err(Error::param("dx_m", dx_m, "a finite spacing > 0 m"));
        }
        if !start_m.is_finite() {
            return Err(Error::param("start_m", start_m, "a finite distance"));
        }
        let Some(first) = tracks.first() else {
            return Err(Error::profile("no track"));
        };
        let n = first.elevation_m.len();
        if n < 2 {
            return Err(Error::profile(format!(
                "{n} sample(s); at least 2 are needed"
            )));
        }
        for t in &tracks {
            if t.elevation_m.len() != n {
                return Err(Error::profile(format!(
                    "track `{}` has {} samples, track `{}` has {n}",
                    t.name,
                    t.elevation_m.len(),
                    first.name
                )));
            }
            if let Some(i) = t.elevation_m.iter().position(|v| !v.is_finite()) {
                return Err(Error::profile(format!(
                    "track `{}` sample {i} is not a finite number",
                    t.name
                )));
            }
        }
        Ok(Profile {
            start_m,
            dx_m,
            tracks,
            section_m: None,
            title: String::new(),
        })
    }

    /// A checked dual-track profile with tracks named `left` and `right`.
    pub fn dual(start_m: f64, dx_m: f64, left_m: Vec<f64>, right_m: Vec<f64>) -> Result<Self> {
        let track = |name: &str, elevation_m| Track {
            name: name.to_string(),
            elevation_m,
        };
        Profile::new(
            start_m,
            dx_m,
            vec![track("left", left_m), track("right", right_m)],
        )
    }

    /// Number of samples per track.
    pub fn len(&self) -> usize {
        self.tracks[0].elevation_m.len()
    }

    /// Always false for a checked profile (kept for clippy's `len_without_is_empty`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Distance of the last sample, m.
    pub fn end_m(&self) -> f64 {
        self.start_m + (self.len() - 1) as f64 * self.dx_m
    }

    /// Distance of sample `i`, m.
    pub fn distance_m(&self, i: usize) -> f64 {
        self.start_m + i as f64 * self.dx_m
    }

    /// The left wheel path (the first track).
    pub fn left(&self) -> &[f64] {
        &self.tracks[0].elevation_m
    }

    /// The right wheel path (the second track; the first one for a single-track profile).
    pub fn right(&self) -> &[f64] {
        &self.tracks[self.tracks.len().min(2) - 1].elevation_m
    }

    /// Sample index range `[i0, i1]` (inclusive) covering `[from_m, to_m]`,
    /// rounded to the nearest samples; errors if it is outside the profile
    /// or shorter than two samples.
    pub fn index_range(&self, from_m: f64, to_m: f64) -> Result<(usize, usize)> {
        let tol = 1e-6 * self.dx_m;
        if !(from_m.is_finite() && to_m.is_finite()) || to_m <= from_m {
            return Err(Error::param(
                "section",
                format!("{from_m}:{to_m}"),
                "FROM_M:TO_M with FROM_M < TO_M",
            ));
        }
        if from_m < self.start_m - tol || to_m > self.end_m() + tol {
            return Err(Error::param(
                "section",
                format!("{from_m}:{to_m}"),
                &format!("inside the profile [{}, {}] m", self.start_m, self.end_m()),
            ));
        }
        let i0 = ((from_m - self.start_m) / self.dx_m).round() as usize;
        let i1 = (((to_m - self.start_m) / self.dx_m).round() as usize).min(self.len() - 1);
        if i1 <= i0 {
            return Err(Error::param(
                "section",
                format!("{from_m}:{to_m}"),
                "a section of at least two samples",
            ));
        }
        Ok((i0, i1))
    }
}
