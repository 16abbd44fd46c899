//! Valid but doubtful input, as data: what every front end (simulate, sweep,
//! paper, Python) reports alongside a run's results.
//!
//! A warning never changes a number; it says why a number may deserve less
//! trust. Errors (a run that cannot be computed) are [`crate::Error`]s instead.

use std::fmt;

use crate::road::Profile;
use crate::sim::track_level_m;
use crate::vehicle::Mode;

/// IRI above which a road is flagged as beyond the paper's range, m/km.
pub const IRI_WARN_M_PER_KM: f64 = 10.0;
/// IRI below which a track is flagged as smoother than any paved road (new
/// pavements measure about 0.5–1 m/km), m/km: a unit error (metres read as
/// millimetres are 1000× too small), a dead channel, or a synthetic road.
pub const SMOOTH_IRI_WARN_M_PER_KM: f64 = 0.2;
/// A sample standing this far off both its neighbours (on the same side) is
/// flagged, m: a dropout, a no-data value such as −9999, not a road (a kerb is
/// 0.15 m, and a pothole spans several samples).
pub const SPIKE_WARN_M: f64 = 0.1;
/// Speeds outside this range are flagged, km/h.
pub const SPEED_WARN_KMH: (f64, f64) = (20.0, 150.0);
/// Samples per period of the vehicle's highest in-contact mode below which the
/// spacing is flagged (20 samples resolve a sinusoid's peak to about 1 %).
pub const SAMPLES_PER_PERIOD: f64 = 20.0;
/// Length over which the level difference of two tracks is smoothed before it is
/// compared with [`CROSS_SLOPE_WARN`], m (MODEL.md 7.1).
pub const CROSS_SLOPE_SMOOTHING_M: f64 = 50.0;
/// Smoothed level difference over the tyre track above which a profile is flagged
/// as carrying a cross-slope (MODEL.md 7.1: 0.5 %), as a fraction.
pub const CROSS_SLOPE_WARN: f64 = 0.005;
/// The lead-in of MODEL.md 4, m: shorter ones get a note of the settling distance.
pub const USUAL_LEAD_IN_M: f64 = crate::limits::LEAD_IN_M;
/// Decay of the slowest mode's start transient that counts as settled (to 1 %).
const SETTLED_FRACTION: f64 = 0.01;

/// One doubtful thing about a run, with the numbers that make it doubtful.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// The road is rougher than [`IRI_WARN_M_PER_KM`].
    RoughRoad {
        /// The rougher track's IRI over the evaluated section, m/km.
        iri_m_per_km: f64,
    },
    /// A track is smoother than [`SMOOTH_IRI_WARN_M_PER_KM`].
    SmoothRoad {
        /// The smoother track's IRI over the evaluated section, m/km.
        iri_m_per_km: f64,
    },
    /// A sample stands more than [`SPIKE_WARN_M`] off both its neighbours.
    Spike {
        /// The track.
        track: String,
        /// Where, m in the profile's frame.
        at_m: f64,
        /// How far it stands off the nearer of its neighbours, m (signed: up +).
        size_m: f64,
    },
    /// The speed is outside [`SPEED_WARN_KMH`].
    UnusualSpeed {
        /// The run's speed, km/h.
        speed_kmh: f64,
    },
    /// Some tyre left the road at some stations (its force there is 0 N).
    Liftoff {
        /// Stations with a tyre off the ground.
        stations: usize,
        /// All stations.
        of: usize,
    },
    /// The spacing resolves the vehicle's highest in-contact mode coarsely.
    CoarseSpacing {
        /// Station and integration spacing, m.
        dx_m: f64,
        /// The vehicle's highest in-contact natural frequency, Hz.
        mode_hz: f64,
        /// That mode's name.
        mode: String,
        /// Speed, km/h.
        speed_kmh: f64,
        /// Samples per period of that mode at this speed.
        samples_per_period: f64,
        /// The largest spacing with [`SAMPLES_PER_PERIOD`] samples per period, m.
        dx_max_m: f64,
    },
    /// The two tracks' level difference implies a cross-slope, which is not
    /// crossfall input (MODEL.md 7.1).
    CrossSlope {
        /// Largest smoothed level difference over the tyre track, %.
        slope_pct: f64,
        /// Where (centre of the smoothing window), m in the profile's frame.
        at_m: f64,
    },
    /// A one-track profile drives both wheel paths.
    OneTrack {
        /// The track's name.
        track: String,
    },
    /// The section asked for runs past the last station both axles reach.
    SectionShortened {
        /// The section asked for, m.
        asked_m: (f64, f64),
        /// The section evaluated, m.
        got_m: (f64, f64),
        /// The road's last sample, m.
        road_end_m: f64,
    },
    /// The section is too short for the IRI filter: no IRI is reported.
    NoIri {
        /// The evaluated section, m.
        section_m: (f64, f64),
    },
    /// The geometry (crossfall and curvature along the road) ends more than
    /// [`GEOMETRY_OVERHANG_M`] before the evaluated section does, or starts after it:
    /// there its end values are held.
    GeometryShort {
        /// The chainages the geometry gives, m.
        covers_m: (f64, f64),
        /// The evaluated section, m.
        section_m: (f64, f64),
    },
    /// The lead-in is shorter than the distance the start transient needs to settle.
    ShortLeadIn {
        /// The lead-in, m.
        lead_in_m: f64,
        /// Distance in which the slowest mode's start transient decays to 1 %, m.
        settle_m: f64,
        /// That mode's name.
        mode: String,
    },
}

/// Every [`Warning::kind`], in the order of their bits in a [`WarningSet`].
pub const KINDS: [&str; 12] = [
    "rough_road",
    "unusual_speed",
    "liftoff",
    "coarse_spacing",
    "cross_slope",
    "one_track",
    "short_lead_in",
    "section_shortened",
    "no_iri",
    "geometry_short",
    "smooth_road",
    "spike",
];

/// The kinds of warnings a run raised, as bits (for the rows of a study, where
/// one message per run would be noise): bit `i` is [`KINDS`]`[i]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct WarningSet(pub u16);

impl WarningSet {
    /// The set of `warnings`' kinds.
    pub fn of<'a>(warnings: impl IntoIterator<Item = &'a Warning>) -> WarningSet {
        WarningSet(warnings.into_iter().fold(0, |m, w| m | w.bit()))
    }

    /// The kinds in the set, in [`KINDS`] order.
    pub fn kinds(self) -> impl Iterator<Item = &'static str> {
        KINDS
            .iter()
            .enumerate()
            .filter(move |(i, _)| self.0 & (1 << i) != 0)
            .map(|(_, k)| *k)
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl Warning {
    /// This warning's bit in a [`WarningSet`].
    pub fn bit(&self) -> u16 {
        let i = KINDS
            .iter()
            .position(|k| *k == self.kind())
            .expect("every kind is in KINDS");
        1 << i
    }

    /// A short machine-readable name (`rough_road`, `liftoff`, …).
    pub fn kind(&self) -> &'static str {
        match self {
            Warning::RoughRoad { .. } => "rough_road",
            Warning::UnusualSpeed { .. } => "unusual_speed",
            Warning::Liftoff { .. } => "liftoff",
            Warning::CoarseSpacing { .. } => "coarse_spacing",
            Warning::CrossSlope { .. } => "cross_slope",
            Warning::OneTrack { .. } => "one_track",
            Warning::ShortLeadIn { .. } => "short_lead_in",
            Warning::SectionShortened { .. } => "section_shortened",
            Warning::NoIri { .. } => "no_iri",
            Warning::GeometryShort { .. } => "geometry_short",
            Warning::SmoothRoad { .. } => "smooth_road",
            Warning::Spike { .. } => "spike",
        }
    }
}

/// Round for people: 4 significant digits but at least the millimetres of a
/// distance (1106.45, 0.3048, 9.692), no trailing zeros.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let places = (3 - v.abs().log10().floor() as i32).clamp(3, 12) as usize;
    crate::fmt::human(v, places)
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::RoughRoad { iri_m_per_km } => write!(
                f,
                "IRI {iri_m_per_km:.2} m/km is above {IRI_WARN_M_PER_KM} m/km: a very rough road, beyond the range the model was built for"
            ),
            Warning::SmoothRoad { iri_m_per_km } => write!(
                f,
                "IRI {iri_m_per_km:.3} m/km is below {SMOOTH_IRI_WARN_M_PER_KM} m/km, smoother than any paved road (new pavements measure 0.5–1): are the elevations in the unit the file states (metres read as millimetres are 1000× too small), or is a channel dead?"
            ),
            Warning::Spike {
                track,
                at_m,
                size_m,
            } => write!(
                f,
                "track `{track}` has a sample at {} m {} m {} both its neighbours: a dropout or a no-data value (such as -9999), or elevations in the wrong unit; the results near it are not a road's (remove or interpolate it)",
                short(*at_m),
                short(size_m.abs()),
                if *size_m > 0.0 { "above" } else { "below" }
            ),
            Warning::UnusualSpeed { speed_kmh } => write!(
                f,
                "speed {} km/h is outside {}–{} km/h, the range of ordinary truck speeds the model assumes",
                short(*speed_kmh),
                SPEED_WARN_KMH.0,
                SPEED_WARN_KMH.1
            ),
            Warning::Liftoff { stations, of } => write!(
                f,
                "a tyre left the road at {stations} of {of} stations ({:.2} %): the forces there are 0 N",
                100.0 * *stations as f64 / (*of).max(1) as f64
            ),
            Warning::CoarseSpacing {
                dx_m,
                mode_hz,
                mode,
                speed_kmh,
                samples_per_period,
                dx_max_m,
            } => write!(
                f,
                "dx {} m gives {samples_per_period:.1} samples per period of the vehicle's {mode} mode ({} Hz) at {} km/h, fewer than {SAMPLES_PER_PERIOD}: that response is coarsely resolved (a road sampled at {} m or finer, or a higher speed, avoids this)",
                short(*dx_m),
                short(*mode_hz),
                short(*speed_kmh),
                short(*dx_max_m)
            ),
            Warning::CrossSlope { slope_pct, at_m } => write!(
                f,
                "the two tracks' level difference, smoothed over {CROSS_SLOPE_SMOOTHING_M} m, reaches a cross-slope of {:.2} % at {} m: crossfall comes from the crossfall input only, not from the tracks' levels (MODEL.md 7.1)",
                slope_pct,
                short(*at_m)
            ),
            Warning::OneTrack { track } => write!(
                f,
                "the profile has one track (`{track}`): it drives both wheel paths, so left and right see the same road"
            ),
            Warning::SectionShortened {
                asked_m,
                got_m,
                road_end_m,
            } => write!(
                f,
                "the road ends at {} m: the section {}–{} m is shortened to {}–{} m, the last station both axles reach",
                short(*road_end_m),
                short(asked_m.0),
                short(asked_m.1),
                short(got_m.0),
                short(got_m.1)
            ),
            Warning::NoIri { section_m } => write!(
                f,
                "IRI not computed over the section {}–{} m: too short for the IRI filter",
                short(section_m.0),
                short(section_m.1)
            ),
            Warning::GeometryShort {
                covers_m,
                section_m,
            } => {
                let before = covers_m.0 - section_m.0;
                let after = section_m.1 - covers_m.1;
                let over: Vec<String> = [
                    (before > 0.0)
                        .then(|| format!("{} m before its first chainage", short(before))),
                    (after > 0.0).then(|| format!("{} m after its last chainage", short(after))),
                ]
                .into_iter()
                .flatten()
                .collect();
                write!(
                    f,
                    "the geometry covers {}–{} m, the section {}–{} m: over the {} the geometry's end values of crossfall and curvature are held",
                    short(covers_m.0),
                    short(covers_m.1),
                    short(section_m.0),
                    short(section_m.1),
                    over.join(" and ")
                )
            }
            Warning::ShortLeadIn {
                lead_in_m,
                settle_m,
                mode,
            } => write!(
                f,
                "lead-in {} m is shorter than the {} m in which the start transient of the {mode} mode decays to 1 %: the first stations may still carry it",
                short(*lead_in_m),
                short(*settle_m)
            ),
        }
    }
}

/// How far the evaluated section may reach past a geometry's first or last
/// chainage before [`Warning::GeometryShort`] says so, m (a survey's geometry
/// points lie some metres apart; holding the end value that far is what its
/// interpolation does anyway).
pub const GEOMETRY_OVERHANG_M: f64 = 10.0;

/// Whether a geometry of several chainages covers the evaluated `section_m`: a
/// warning when the section reaches more than [`GEOMETRY_OVERHANG_M`] past its
/// ends, an error when the two do not overlap at all (a geometry for another
/// stretch of road, or chainages in another reference: every point of the run
/// would take one end value). A one-point geometry is a constant and covers all.
pub fn geometry_coverage(
    geometry: &crate::road::Geometry,
    section_m: (f64, f64),
) -> crate::Result<Option<Warning>> {
    let d = &geometry.distance_m;
    if d.len() < 2 {
        return Ok(None);
    }
    let covers_m = (d[0], d[d.len() - 1]);
    if section_m.1 < covers_m.0 || section_m.0 > covers_m.1 {
        return Err(crate::Error::param(
            "geometry",
            format!("chainages {}–{} m", short(covers_m.0), short(covers_m.1)),
            &format!(
                "a geometry that covers some of the evaluated section {}–{} m (this one lies wholly outside it: a geometry of another stretch, or chainages in another reference? a network section's chainage_offset_m shifts both)",
                short(section_m.0),
                short(section_m.1)
            ),
        ));
    }
    Ok((covers_m.0 - section_m.0 > GEOMETRY_OVERHANG_M
        || section_m.1 - covers_m.1 > GEOMETRY_OVERHANG_M)
        .then_some(Warning::GeometryShort {
            covers_m,
            section_m,
        }))
}

/// The roughest track's IRI, if above [`IRI_WARN_M_PER_KM`].
pub fn rough_road(iri_m_per_km: &[f64]) -> Option<Warning> {
    let worst = iri_m_per_km.iter().copied().fold(f64::NAN, f64::max);
    (worst > IRI_WARN_M_PER_KM).then_some(Warning::RoughRoad {
        iri_m_per_km: worst,
    })
}

/// A track smoother than [`SMOOTH_IRI_WARN_M_PER_KM`] (`iri_m_per_km` per track).
pub fn smooth_road(iri_m_per_km: &[f64]) -> Option<Warning> {
    let best = iri_m_per_km.iter().copied().fold(f64::NAN, f64::min);
    (best < SMOOTH_IRI_WARN_M_PER_KM).then_some(Warning::SmoothRoad { iri_m_per_km: best })
}

/// The largest single-sample spike of two tracks read a piece at a time (the
/// same answer streamed or held whole): a sample above (or below) both its
/// neighbours by at least `size`; the first of the largest.
#[derive(Debug, Clone)]
pub struct SpikeScan {
    /// Per track: its last two samples.
    last: [[f64; 2]; 2],
    seen: usize,
    /// Per track, its first largest: (|size|, signed size, sample).
    best: [Option<(f64, f64, usize)>; 2],
}

impl Default for SpikeScan {
    fn default() -> Self {
        SpikeScan {
            last: [[0.0; 2]; 2],
            seen: 0,
            best: [None; 2],
        }
    }
}

impl SpikeScan {
    /// The next samples of the left and right tracks (as many of each; the right
    /// may be empty for a one-track profile).
    pub fn extend(&mut self, left: &[f64], right: &[f64]) {
        let tracks: [&[f64]; 2] = [left, right];
        let seen = self.seen;
        for (t, y) in tracks.iter().enumerate() {
            if y.is_empty() {
                continue;
            }
            // The track's samples from the two before this piece on: sample
            // `seen − 2 + j` is `z(j)` (the first two of a track have none before).
            let [a, b] = self.last[t];
            let z = |j: usize| match j {
                0 => a,
                1 => b,
                _ => y[j - 2],
            };
            let first = 2usize.saturating_sub(seen);
            let best = self.best[t].map_or(0.0, |b| b.0);
            // A middle `j` needs `z(j − 1)` and `z(j + 1)`: `first < j ≤ y.len()`.
            // Those at the piece's start (`j` = 1, 2: their neighbours straddle
            // it) one by one, the rest (`y[1..]`) in the branch-free pass.
            let mut largest = 0.0f64;
            for j in first + 1..=2.min(y.len()) {
                largest = largest.max(spike_size(z(j - 1), z(j), z(j + 1)).abs());
            }
            largest = largest.max(largest_spike(y));
            // Located only where it can matter: above the warning's size and
            // larger than before (a second pass, stopping at it).
            if largest > best && largest > SPIKE_WARN_M {
                let found = (first + 1..=y.len()).find_map(|j| {
                    let s = spike_size(z(j - 1), z(j), z(j + 1));
                    (s.abs() == largest).then(|| (largest, s, seen + j - 2))
                });
                self.best[t] = found;
            } else if largest > best {
                self.best[t] = Some((largest, 0.0, usize::MAX));
            }
            self.last[t] = if y.len() >= 2 {
                [y[y.len() - 2], y[y.len() - 1]]
            } else {
                [b, y[0]]
            };
        }
        self.seen += left.len();
    }

    /// The warning for a profile starting at `start_m`, `dx_m` apart, with
    /// tracks `names`, if its largest spike exceeds [`SPIKE_WARN_M`].
    pub fn finish(&self, start_m: f64, dx_m: f64, names: [&str; 2]) -> Option<Warning> {
        // The larger; of equal ones the first sample, then the left track.
        let (t, (m, size, k)) = match self.best {
            [Some(l), Some(r)] if r.0 > l.0 || (r.0 == l.0 && r.2 < l.2) => (1, r),
            [Some(l), _] => (0, l),
            [None, Some(r)] => (1, r),
            [None, None] => return None,
        };
        (m > SPIKE_WARN_M).then(|| Warning::Spike {
            track: names[t].to_string(),
            at_m: start_m + k as f64 * dx_m,
            size_m: size,
        })
    }
}

/// How far `q` stands off both `p` and `r`, signed (up +), or 0 when it does not
/// stand off both on the same side.
#[inline]
fn spike_size(p: f64, q: f64, r: f64) -> f64 {
    let (up, down) = (q - p, q - r);
    let m = if up.abs() < down.abs() { up } else { down };
    if up * down > 0.0 { m } else { 0.0 }
}

/// The largest `|spike_size|` of the middles `y[1..n−1]`, branch-free in four
/// lanes (the sign test is a coin toss on a rough road; it vectorizes).
fn largest_spike(y: &[f64]) -> f64 {
    if y.len() < 3 {
        return 0.0;
    }
    let n = y.len() - 2;
    let (p, q, r) = (&y[..n], &y[1..n + 1], &y[2..]);
    let mut acc = [0.0f64; 4];
    let size = |i: usize| spike_size(p[i], q[i], r[i]).abs();
    for j in 0..n / 4 {
        for (l, a) in acc.iter_mut().enumerate() {
            let m = size(4 * j + l);
            *a = if m > *a { m } else { *a };
        }
    }
    for i in 4 * (n / 4)..n {
        let m = size(i);
        acc[0] = if m > acc[0] { m } else { acc[0] };
    }
    acc.iter().copied().fold(0.0, f64::max)
}

/// [`SpikeScan`] of a whole profile (its first two tracks).
pub fn spike(profile: &Profile) -> Option<Warning> {
    let mut scan = SpikeScan::default();
    let right: &[f64] = profile.tracks.get(1).map_or(&[], |t| &t.elevation_m);
    scan.extend(profile.left(), right);
    let name = |i: usize| profile.tracks.get(i).map_or("", |t| t.name.as_str());
    scan.finish(profile.start_m, profile.dx_m, [name(0), name(1)])
}

/// A speed outside [`SPEED_WARN_KMH`].
pub fn unusual_speed(speed_kmh: f64) -> Option<Warning> {
    (speed_kmh < SPEED_WARN_KMH.0 || speed_kmh > SPEED_WARN_KMH.1)
        .then_some(Warning::UnusualSpeed { speed_kmh })
}

/// Lift-off at some stations.
pub fn liftoff(stations: usize, of: usize) -> Option<Warning> {
    (stations > 0).then_some(Warning::Liftoff { stations, of })
}

/// The spacing against the vehicle's own highest in-contact mode (axle hop or roll).
/// `modes` are the vehicle's in-contact modes ([`crate::vehicle::Model::modes`], computed once by the caller).
pub fn coarse_spacing(modes: &[Mode], speed_kmh: f64, dx_m: f64) -> Option<Warning> {
    let top = modes
        .iter()
        .max_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz))?;
    let speed_mps = speed_kmh / 3.6;
    let dx_max_m = speed_mps / (SAMPLES_PER_PERIOD * top.frequency_hz);
    (dx_m > dx_max_m * (1.0 + 1e-12)).then(|| Warning::CoarseSpacing {
        dx_m,
        mode_hz: top.frequency_hz,
        mode: top.name.clone(),
        speed_kmh,
        samples_per_period: speed_mps / (top.frequency_hz * dx_m),
        dx_max_m,
    })
}

/// The largest level difference of the first two tracks (each referenced to its own
/// mean), smoothed over [`CROSS_SLOPE_SMOOTHING_M`] (the whole profile if shorter) and
/// divided by `tyre_track_m` (`2·mean(T_j)`): `(|slope| as a fraction, where in m)`.
/// `None` for a one-track profile.
pub fn max_cross_slope(profile: &Profile, tyre_track_m: f64) -> Option<(f64, f64)> {
    if profile.tracks.len() < 2 {
        return None;
    }
    let (l, r) = (profile.left(), profile.right());
    let mut scan = CrossSlopeScan::new(
        profile.dx_m,
        l.len(),
        [track_level_m(l), track_level_m(r)],
        tyre_track_m,
    );
    scan.extend(l, r);
    scan.finish(profile.start_m)
}

/// [`max_cross_slope`] of a profile read a piece at a time (a streamed section):
/// the running sum over a sliding window, with the window's last samples kept.
#[derive(Debug, Clone)]
pub struct CrossSlopeScan {
    dx_m: f64,
    window: usize,
    level_m: [f64; 2],
    tyre_track_m: f64,
    /// The window's level differences, a ring whose oldest is at `oldest`.
    ring: Vec<f64>,
    oldest: usize,
    seen: usize,
    sum: f64,
    /// The largest `|sum|` and the first sample of its window.
    best: Option<(f64, usize)>,
}

impl CrossSlopeScan {
    /// For `samples` samples `dx_m` apart with track levels `level_m` (each track's
    /// mean), under a vehicle of mean tyre track `tyre_track_m`.
    pub fn new(dx_m: f64, samples: usize, level_m: [f64; 2], tyre_track_m: f64) -> CrossSlopeScan {
        let window = ((CROSS_SLOPE_SMOOTHING_M / dx_m).round() as usize).clamp(1, samples.max(1));
        CrossSlopeScan {
            dx_m,
            window,
            level_m,
            tyre_track_m,
            ring: Vec::with_capacity(window),
            oldest: 0,
            seen: 0,
            sum: 0.0,
            best: None,
        }
    }

    /// The next samples of the left and right tracks (as many of each).
    pub fn extend(&mut self, left: &[f64], right: &[f64]) {
        let [ll, lr] = self.level_m;
        let n = left.len().min(right.len());
        let (left, right) = (&left[..n], &right[..n]);
        // Filling the first window.
        let fill = (self.window - self.ring.len()).min(n);
        for i in 0..fill {
            let d = (left[i] - ll) - (right[i] - lr);
            self.ring.push(d);
            self.sum += d;
        }
        self.seen += fill;
        if fill > 0 && self.ring.len() == self.window {
            self.best = Some((self.sum.abs(), 0));
        }
        // Sliding, with the running numbers in locals (a tight loop).
        let (window, ring) = (self.window, &mut self.ring[..]);
        let (mut sum, mut oldest) = (self.sum, self.oldest);
        let (mut best, mut at) = self.best.unwrap_or((0.0, 0));
        for i in fill..n {
            let d = (left[i] - ll) - (right[i] - lr);
            sum += d - std::mem::replace(&mut ring[oldest], d);
            oldest += 1;
            if oldest == window {
                oldest = 0;
            }
            if sum.abs() > best {
                // Its window ends at this sample.
                (best, at) = (sum.abs(), self.seen + i - fill + 1 - window);
            }
        }
        if fill < n {
            self.best = Some((best, at));
        }
        self.seen += n - fill;
        (self.sum, self.oldest) = (sum, oldest);
    }

    /// `(|slope| as a fraction, where in m)` for a profile starting at `start_m`
    /// (`None` before a whole window, or without a tyre track).
    pub fn finish(&self, start_m: f64) -> Option<(f64, f64)> {
        if self.tyre_track_m.is_nan() || self.tyre_track_m <= 0.0 {
            return None;
        }
        let (sum, first) = self.best?;
        let slope = sum / self.window as f64 / self.tyre_track_m;
        let centre =
            start_m + first as f64 * self.dx_m + 0.5 * (self.window - 1) as f64 * self.dx_m;
        Some((slope, centre))
    }
}

/// A cross-slope warning for the scan's slope (MODEL.md 7.1).
pub fn cross_slope_of(slope: Option<(f64, f64)>) -> Option<Warning> {
    let (slope, at_m) = slope?;
    (slope > CROSS_SLOPE_WARN).then_some(Warning::CrossSlope {
        slope_pct: 100.0 * slope,
        at_m,
    })
}

/// A cross-slope warning (MODEL.md 7.1) for `profile` under a vehicle of mean tyre
/// track `tyre_track_m`.
pub fn cross_slope(profile: &Profile, tyre_track_m: f64) -> Option<Warning> {
    cross_slope_of(max_cross_slope(profile, tyre_track_m))
}

/// A one-track profile.
pub fn one_track(profile: &Profile) -> Option<Warning> {
    (profile.tracks.len() == 1).then(|| Warning::OneTrack {
        track: profile.tracks[0].name.clone(),
    })
}

/// Distance in which the slowest-decaying damped in-contact mode's transient falls
/// to 1 % at `speed_kmh`, m, with that mode's name (`None` if no mode is damped).
pub fn settle_distance_m(modes: &[Mode], speed_kmh: f64) -> Option<(f64, String)> {
    let slowest = modes
        .iter()
        .filter(|m| m.damping_ratio > 0.0 && m.frequency_hz > 0.0)
        .min_by(|a, b| {
            let rate = |m: &crate::vehicle::Mode| {
                m.damping_ratio * 2.0 * std::f64::consts::PI * m.frequency_hz
            };
            rate(a).total_cmp(&rate(b))
        })?;
    let rate = slowest.damping_ratio * 2.0 * std::f64::consts::PI * slowest.frequency_hz;
    Some((
        speed_kmh / 3.6 * (1.0 / SETTLED_FRACTION).ln() / rate,
        slowest.name.clone(),
    ))
}

/// A lead-in shorter than MODEL.md 4's 100 m and than the settling distance. (The
/// start is in equilibrium on the road, so what remains of the start is small; the
/// lightly damped roll mode alone needs several hundred metres, so the MODEL.md
/// default itself is not flagged.)
pub fn short_lead_in(modes: &[Mode], speed_kmh: f64, lead_in_m: f64) -> Option<Warning> {
    let (settle_m, mode) = settle_distance_m(modes, speed_kmh)?;
    (lead_in_m < settle_m.min(USUAL_LEAD_IN_M)).then_some(Warning::ShortLeadIn {
        lead_in_m,
        settle_m,
        mode,
    })
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use crate::vehicle::{Model, VehicleParams};

    #[test]
    fn cross_slope_of_a_tilted_pair_is_its_level_difference_over_the_track() {
        // Right track 20 mm below the left over the second half of a 200 m profile at
        // 583 m: referenced to their means the difference is ±10 mm, over a 2 m track
        // a 0.5 % cross-slope.
        let n = 4000;
        let left = vec![583.0; n];
        let right: Vec<f64> = (0..n)
            .map(|i| if i < n / 2 { 583.0 } else { 582.98 })
            .collect();
        let p = Profile::dual(0.0, 0.05, left, right).unwrap();
        let (slope, _) = max_cross_slope(&p, 2.0).unwrap();
        assert!((slope - 0.005).abs() < 1e-6, "{slope}");
        // A constant level difference alone is no cross-slope.
        let q = Profile::dual(0.0, 0.05, vec![583.0; n], vec![582.0; n]).unwrap();
        assert!(max_cross_slope(&q, 2.0).unwrap().0 < 1e-9);
        assert!(cross_slope(&q, 2.0).is_none());
    }

    #[test]
    fn a_spike_is_found_whole_or_in_pieces_and_a_road_has_none() {
        let road = crate::road::iso8608::generate(&crate::road::iso8608::RoadSpec {
            roughness: crate::road::iso8608::Roughness::Iri(6.0),
            seed: 4,
            length_m: 500.0,
            ..Default::default()
        })
        .unwrap();
        // A rough road's samples never stand 0.1 m off both neighbours.
        assert!(spike(&road).is_none());
        // A no-data value in the right track (-9999 mm read as mm: -9.999 m).
        let mut right = road.right().to_vec();
        right[4321] = -9.999;
        let p = Profile::dual(road.start_m, road.dx_m, road.left().to_vec(), right).unwrap();
        let whole = spike(&p).unwrap();
        let Warning::Spike {
            track,
            at_m,
            size_m,
        } = &whole
        else {
            panic!("{whole:?}")
        };
        assert_eq!(track, "right");
        assert!((at_m - p.distance_m(4321)).abs() < 1e-9, "{at_m}");
        assert!(*size_m < -9.9, "{size_m}");
        for piece in [1, 2, 3, 1000] {
            let mut scan = SpikeScan::default();
            for (l, r) in p.left().chunks(piece).zip(p.right().chunks(piece)) {
                scan.extend(l, r);
            }
            assert_eq!(
                scan.finish(p.start_m, p.dx_m, ["left", "right"]),
                Some(whole.clone())
            );
        }
        // At the first and the last middles, in pieces of every small size.
        let n = p.len();
        for at in [1, n - 2] {
            let mut left = road.left().to_vec();
            left[at] += 0.3;
            let q = Profile::dual(road.start_m, road.dx_m, left, road.right().to_vec()).unwrap();
            let Some(Warning::Spike {
                track,
                at_m,
                size_m,
            }) = spike(&q)
            else {
                panic!("no spike at {at}")
            };
            assert!(track == "left" && (at_m - q.distance_m(at)).abs() < 1e-9 && size_m > 0.25);
            for piece in [1, 2, 3, 5] {
                let mut scan = SpikeScan::default();
                for (l, r) in q.left().chunks(piece).zip(q.right().chunks(piece)) {
                    scan.extend(l, r);
                }
                assert_eq!(scan.finish(q.start_m, q.dx_m, ["left", "right"]), spike(&q));
            }
        }
        // A step (a kerb, a joint) is no spike: it stands off one neighbour only.
        let step: Vec<f64> = (0..100).map(|i| if i < 50 { 0.0 } else { 0.3 }).collect();
        let q = Profile::dual(0.0, 0.05, step.clone(), step).unwrap();
        assert!(spike(&q).is_none());
        // IRIs: a flat track is flagged, a road is not.
        assert!(smooth_road(&[0.0, 2.0]).is_some());
        assert!(smooth_road(&[1.0, 2.0]).is_none());
    }

    #[test]
    fn coarse_spacing_uses_the_vehicles_own_top_mode() {
        // The paper's truck: top mode ≈ 9.7 Hz (front axle roll); at 80 km/h 20 samples
        // per period need dx ≤ 22.2/(20·9.69) ≈ 0.115 m.
        let m = Model::new(&VehicleParams::default(), 0.0).unwrap();
        assert!(coarse_spacing(&m.modes().unwrap(), 80.0, 0.05).is_none());
        let Some(Warning::CoarseSpacing { dx_max_m, .. }) =
            coarse_spacing(&m.modes().unwrap(), 80.0, 0.25)
        else {
            panic!("expected a warning")
        };
        assert!(
            (dx_max_m - 80.0 / 3.6 / (20.0 * 9.6923)).abs() < 1e-3,
            "{dx_max_m}"
        );
        // A tyre 10⁴ times stiffer moves the hop mode up ~100×: 0.05 m is then coarse.
        let stiff = Model::new(
            &VehicleParams {
                k_tf: 1e10,
                k_tr: 1e10,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
        assert!(coarse_spacing(&stiff.modes().unwrap(), 80.0, 0.05).is_some());
    }

    #[test]
    fn a_geometry_that_stops_short_is_said_and_one_elsewhere_refused() {
        use crate::road::Geometry;
        let g = |from: f64, to: f64| {
            Geometry::new(vec![from, to], vec![2.0, -3.0], vec![0.0, 0.0], None).unwrap()
        };
        let section = (100.0, 1996.4);
        // A constant covers everything; a geometry over the section, or short of
        // it by at most GEOMETRY_OVERHANG_M at either end, says nothing.
        assert_eq!(
            geometry_coverage(&Geometry::constant(2.0).unwrap(), section),
            Ok(None)
        );
        assert_eq!(geometry_coverage(&g(0.0, 2000.0), section), Ok(None));
        assert_eq!(geometry_coverage(&g(105.0, 1990.0), section), Ok(None));
        // Short at the end by 1496.4 m, or at the start by 20 m: a warning naming both ranges.
        for geometry in [g(0.0, 500.0), g(120.0, 2000.0)] {
            let w = geometry_coverage(&geometry, section).unwrap().unwrap();
            assert_eq!(
                w,
                Warning::GeometryShort {
                    covers_m: (geometry.distance_m[0], geometry.distance_m[1]),
                    section_m: section
                }
            );
            assert!(w.to_string().contains("the section 100–1996.4 m"), "{w}");
        }
        // Wholly outside the section (another chainage reference): refused.
        for geometry in [g(5000.0, 5300.0), g(-300.0, 99.0)] {
            let e = geometry_coverage(&geometry, section).unwrap_err();
            assert!(e.to_string().contains("wholly outside"), "{e}");
        }
    }
}
