//! `roadwear.Road`: a dual-track profile, generated (ISO 8608), read (CSV, ERD)
//! or given as a NumPy array.

use std::path::PathBuf;

use numpy::ndarray::ArrayView1;
use numpy::{IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roadwear::road::iso8608::{self, IsoClass, RoadSpec, Roughness};
use roadwear::road::{Coherence, Profile, Track, iri};
use roadwear_io::profile::{Channel, ChannelChoice, read_profile_with};

use crate::errors;

/// A road profile: uniformly sampled, one or two tracks (left, right), metres.
#[pyclass(frozen, module = "roadwear")]
pub struct Road {
    /// The profile (never changed: the track arrays are read-only views of it).
    pub profile: Profile,
    /// What the reader noted (channels used).
    notes: Vec<String>,
}

/// Coherence model from its name.
fn coherence(name: &str) -> PyResult<Coherence> {
    match name {
        "isotropic" => Ok(Coherence::Isotropic),
        "independent" => Ok(Coherence::Independent),
        "identical" => Ok(Coherence::Identical),
        _ => Err(errors::arg(
            "coherence",
            format!("`{name}`"),
            "`isotropic`, `independent` or `identical`",
        )),
    }
}

/// A channel argument: a 1-based number or a name (case-insensitive).
fn channel(arg: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Channel>> {
    let Some(obj) = obj else { return Ok(None) };
    let text = obj.str()?.to_string();
    text.parse::<Channel>()
        .map(Some)
        .map_err(|e| errors::arg(arg, format!("`{text}`"), &e))
}

/// A read-only NumPy view of `data`, kept alive by `owner` (no copy).
fn view<'py>(owner: &Bound<'py, Road>, data: &[f64]) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let a = ArrayView1::from(data);
    // SAFETY: `data` lies in the frozen `Road`'s profile, which is never mutated
    // and lives as long as `owner`, the array's base object.
    let arr = unsafe { PyArray1::borrow_from_array(&a, owner.clone().into_any()) };
    let kw = PyDict::new(owner.py());
    kw.set_item("write", false)?;
    arr.call_method("setflags", (), Some(&kw))?;
    Ok(arr)
}

#[pymethods]
impl Road {
    /// `Road(elevations_m, dx_m, start_m=0.0, section_m=None)`: from an array of
    /// shape `(n, 2)` (left, right) or `(n,)` (one track), metres.
    #[new]
    #[pyo3(signature = (elevations_m, dx_m, start_m = 0.0, section_m = None))]
    fn new(
        py: Python<'_>,
        elevations_m: &Bound<'_, PyAny>,
        dx_m: f64,
        start_m: f64,
        section_m: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let np = py.import("numpy")?;
        let arr = np.call_method1("ascontiguousarray", (elevations_m, "float64"))?;
        let arr = arr.cast::<PyArrayDyn<f64>>()?;
        let ro = arr.readonly();
        let data = ro.as_slice()?;
        let shape = arr.shape().to_vec();
        let track = |name: &str, elevation_m: Vec<f64>| Track {
            name: name.into(),
            elevation_m,
        };
        let tracks = match shape.as_slice() {
            [_] => vec![track("left", data.to_vec())],
            [n, 2] => {
                let (l, r) = (0..*n).map(|i| (data[2 * i], data[2 * i + 1])).unzip();
                vec![track("left", l), track("right", r)]
            }
            _ => {
                return Err(errors::arg(
                    "elevations_m",
                    format!("an array of shape {shape:?}"),
                    "shape (n, 2) (left, right) or (n,) (one track), metres",
                ));
            }
        };
        let mut profile = Profile::new(start_m, dx_m, tracks).map_err(errors::lib)?;
        if let Some((a, b)) = section_m {
            if !(a.is_finite() && b.is_finite() && a < b && a >= start_m && b <= profile.end_m()) {
                return Err(errors::arg(
                    "section_m",
                    format!("({a}, {b})"),
                    &format!("a section inside the road, {start_m}–{} m", profile.end_m()),
                ));
            }
            profile.section_m = Some((a, b));
        }
        Ok(Road {
            profile,
            notes: Vec::new(),
        })
    }

    /// An ISO 8608 dual-track road (MODEL.md 2), scaled to one of `iri_m_per_km`,
    /// `iso_class` (`"A"`–`"H"`) or `gd0_m3`; its evaluated section is
    /// `[lead_in_m, lead_in_m + length_m]`.
    #[staticmethod]
    #[pyo3(signature = (iri_m_per_km = None, *, iso_class = None, gd0_m3 = None, seed = 1,
        length_m = 1000.0, lead_in_m = 100.0, tail_m = 10.0, dx_m = 0.05, waviness = 2.0,
        track_width_m = 2.0, coherence = "isotropic"))]
    #[allow(clippy::too_many_arguments)]
    fn generate(
        py: Python<'_>,
        iri_m_per_km: Option<f64>,
        iso_class: Option<&str>,
        gd0_m3: Option<f64>,
        seed: u64,
        length_m: f64,
        lead_in_m: f64,
        tail_m: f64,
        dx_m: f64,
        waviness: f64,
        track_width_m: f64,
        coherence: &str,
    ) -> PyResult<Self> {
        let roughness = match (iri_m_per_km, iso_class, gd0_m3) {
            (Some(x), None, None) => Roughness::Iri(x),
            (None, Some(c), None) => {
                Roughness::Class(IsoClass::from_letter(c).ok_or_else(|| {
                    errors::arg("iso_class", format!("`{c}`"), "an ISO 8608 class A to H")
                })?)
            }
            (None, None, Some(g)) => Roughness::Gd0(g),
            _ => {
                return Err(errors::arg(
                    "iri_m_per_km",
                    "none or several of iri_m_per_km, iso_class, gd0_m3",
                    "exactly one of them",
                ));
            }
        };
        let spec = RoadSpec {
            roughness,
            waviness,
            length_m,
            lead_in_m,
            tail_m,
            dx_m,
            track_width_m,
            coherence: self::coherence(coherence)?,
            seed,
            ..RoadSpec::default()
        };
        let profile = py
            .detach(|| iso8608::generate(&spec))
            .map_err(errors::lib)?;
        Ok(Road {
            profile,
            notes: Vec::new(),
        })
    }

    /// A profile file: CSV (`distance_m,left_m,right_m` or one track) or ERD,
    /// by extension or content; channels picked as `roadwear simulate` picks them.
    #[staticmethod]
    #[pyo3(signature = (path, *, left_channel = None, right_channel = None))]
    fn read(
        py: Python<'_>,
        path: PathBuf,
        left_channel: Option<&Bound<'_, PyAny>>,
        right_channel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let choice = ChannelChoice {
            left: channel("left_channel", left_channel)?,
            right: channel("right_channel", right_channel)?,
        };
        let read = py
            .detach(|| read_profile_with(&path, &choice))
            .map_err(errors::file)?;
        Ok(Road {
            profile: read.profile,
            notes: read.notes,
        })
    }

    /// Left track elevations, m (a read-only view, no copy).
    #[getter]
    fn left_m<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        view(slf, slf.get().profile.left())
    }

    /// Right track elevations, m (the left one for a one-track road; read-only, no copy).
    #[getter]
    fn right_m<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        view(slf, slf.get().profile.right())
    }

    /// Distance of each sample, m (a new array).
    #[getter]
    fn distance_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = &self.profile;
        (0..p.len())
            .map(|i| p.distance_m(i))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// Sample spacing, m.
    #[getter]
    fn dx_m(&self) -> f64 {
        self.profile.dx_m
    }

    /// Distance of the first sample, m.
    #[getter]
    fn start_m(&self) -> f64 {
        self.profile.start_m
    }

    /// Distance of the last sample, m.
    #[getter]
    fn end_m(&self) -> f64 {
        self.profile.end_m()
    }

    /// The recorded (or generated) evaluated section `(from_m, to_m)`, or `None`.
    #[getter]
    fn section_m(&self) -> Option<(f64, f64)> {
        self.profile.section_m
    }

    /// Track names as read.
    #[getter]
    fn track_names(&self) -> Vec<String> {
        self.profile.tracks.iter().map(|t| t.name.clone()).collect()
    }

    /// Title (file title, generator settings).
    #[getter]
    fn title(&self) -> String {
        self.profile.title.clone()
    }

    /// What the reader noted (channels used).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// IRI (ASTM E1926) of the left and right tracks over `[from_m, to_m]`
    /// (default: the section, or the whole road), m/km.
    #[pyo3(signature = (from_m = None, to_m = None))]
    fn iri_m_per_km(&self, from_m: Option<f64>, to_m: Option<f64>) -> PyResult<(f64, f64)> {
        let p = &self.profile;
        let (a, b) = p.section_m.unwrap_or((p.start_m, p.end_m()));
        let (i0, i1) = p
            .index_range(from_m.unwrap_or(a), to_m.unwrap_or(b))
            .map_err(errors::lib)?;
        let of = |t: &[f64]| iri::iri_m_per_km(&t[i0..=i1], p.dx_m).map_err(errors::lib);
        Ok((of(p.left())?, of(p.right())?))
    }

    fn __len__(&self) -> usize {
        self.profile.len()
    }

    fn __repr__(&self) -> String {
        let p = &self.profile;
        format!(
            "Road({} samples at {} m, {}–{} m, tracks {:?})",
            p.len(),
            p.dx_m,
            p.start_m,
            p.end_m(),
            self.track_names()
        )
    }
}
