//! The road under every wheel along a run, each track referenced to its own
//! level (MODEL.md 7.1), and the road's rate under the tyres at the start.

use std::cell::RefCell;

use crate::road::Profile;
use crate::{Error, Result};

/// Road samples read a piece at a time (a profile file too long to hold): the
/// two wheel paths, sample by sample, at a known spacing from a known start.
pub trait TrackSource {
    /// Append up to `max` further samples of each track to `left`, `right`;
    /// returns how many (0: the end).
    fn read(&mut self, max: usize, left: &mut Vec<f64>, right: &mut Vec<f64>) -> Result<usize>;
}

/// Samples read per refill of a window, and the most kept behind the vehicle.
const WINDOW_CHUNK: usize = 1 << 16;

/// The samples of a [`TrackSource`] the vehicle is over now.
struct Window<'s> {
    source: &'s mut dyn TrackSource,
    left: Vec<f64>,
    right: Vec<f64>,
    /// Global index of `left[0]`.
    offset: usize,
    /// Samples in the whole stream.
    total: usize,
    error: Option<Error>,
}

impl Window<'_> {
    /// Make samples up to global index `upto` available, dropping those before `keep_from`.
    fn ensure(&mut self, upto: usize, keep_from: usize) {
        if keep_from >= self.offset + WINDOW_CHUNK {
            let drop = keep_from - self.offset;
            self.left.drain(..drop);
            self.right.drain(..drop);
            self.offset = keep_from;
        }
        let upto = upto.min(self.total - 1);
        while self.offset + self.left.len() <= upto && self.error.is_none() {
            let want = (self.total - self.offset - self.left.len()).min(WINDOW_CHUNK);
            match self.source.read(want, &mut self.left, &mut self.right) {
                Ok(0) => {
                    self.error = Some(Error::profile(format!(
                        "the road stream ended after {} of its {} samples",
                        self.offset + self.left.len(),
                        self.total
                    )));
                }
                Ok(_) if self.left.len() != self.right.len() => {
                    self.error = Some(Error::profile("the road stream's tracks differ in length"));
                }
                Ok(_) => {}
                Err(e) => self.error = Some(e),
            }
        }
        if self.error.is_some() {
            // Keep the run going on a level road; the error is reported at its end.
            let n = upto + 1 - self.offset;
            self.left.resize(n.max(self.left.len()), 0.0);
            self.right.resize(n.max(self.right.len()), 0.0);
        }
    }
}

/// Where a run's road comes from: a profile in memory, or a window over a stream.
enum Tracks<'a> {
    Slices { left: &'a [f64], right: &'a [f64] },
    Window(RefCell<Window<'a>>),
}

/// Length of road ahead of each tyre whose fitted slope sets the road's rate under
/// it at the start, m (shortened on a shorter road). Long enough that roughness
/// barely moves the fit (against the shared golden case, which starts with zero
/// velocities on a level road, forces agree to 1e-4 RMS with 100 m, 2e-3 with 11 m),
/// short enough to follow a vertical curve; a constant grade is exact at any length.
pub const START_SLOPE_BASE_M: f64 = 100.0;

/// Linear interpolation of a track at distance `x_m` (m in the profile frame);
/// `track[0]` is global sample `base` of `total`.
#[inline]
fn interp(track: &[f64], base: usize, total: usize, start_m: f64, dx_m: f64, x_m: f64) -> f64 {
    let u = (x_m - start_m) / dx_m;
    let i = u.floor();
    let frac = u - i;
    let i = i as isize;
    let last = total as isize - 1;
    if i >= last {
        return track[last as usize - base];
    }
    if i < 0 {
        return track[0];
    }
    let i = i as usize - base;
    if frac < 1e-12 {
        track[i]
    } else {
        track[i] + frac * (track[i + 1] - track[i])
    }
}

/// Mean of a track's samples, m: the level each track is referenced to (MODEL.md 7.1).
/// Two passes (the mean of the departures corrects the first), so a profile stored
/// at 583 m above sea level loses no more than a few ulps of 583 m.
/// Both sums are [`LaneSum`](crate::stats::LaneSum)s: a stream read block by block
/// gets the same bits.
pub fn track_level_m(track: &[f64]) -> f64 {
    if track.is_empty() {
        return 0.0;
    }
    let n = track.len() as f64;
    let mut sum = crate::stats::LaneSum::default();
    sum.extend(track);
    let first = sum.total() / n;
    let mut dev = crate::stats::LaneSum::default();
    dev.extend_map(track, |z| z - first);
    first + dev.total() / n
}

/// The road under every wheel along a run (left and right of each axle, axle by
/// axle), each track referenced to its own level (MODEL.md 7.1): the last axle is at
/// the road's start at step 0 and moves `step_m` per step; axle `j` reads the road
/// `D_last − D_j` ahead of it (MODEL.md 6.4).
pub(super) struct RoadInput<'a> {
    tracks: Tracks<'a>,
    /// Samples per track.
    total: usize,
    /// Samples the first axle is ahead of the last, rounded up (a window's reach).
    reach: usize,
    /// Levels subtracted from the left and right tracks, m.
    level_m: [f64; 2],
    start_m: f64,
    dx_m: f64,
    step_m: f64,
    /// How far ahead of the last axle each axle is, m.
    ahead_m: Vec<f64>,
    /// The same in samples, when every wheel reads a sample at every step (step =
    /// spacing, every axle a whole number of samples ahead: the usual case).
    grid_ahead: Option<Vec<usize>>,
    /// When the step is the spacing but some axle is between samples: per axle, the
    /// sample at or before it at step 0 and its fraction of the way to the next (both
    /// the same at every step, so no search per step), and the sample after it.
    step_ahead: Option<Vec<Ahead>>,
}

/// Where an axle is on the sample grid when the step is the spacing (see
/// [`RoadInput::step_ahead`](RoadInput)): at step `k` it is `frac` of the way from
/// sample `k + before` to the next, and `k + next` is the first sample ahead of it.
#[derive(Debug, Clone, Copy)]
struct Ahead {
    before: usize,
    frac: f64,
    next: usize,
}

/// [`Ahead`] for axles `ahead_m` ahead of the last when the step `step_m` is the
/// spacing `dx_m` and not every axle is on a sample (`None` otherwise).
fn step_ahead(ahead_m: &[f64], step_m: f64, dx_m: f64, on_grid: bool) -> Option<Vec<Ahead>> {
    if on_grid || (step_m - dx_m).abs() > 1e-12 * dx_m {
        return None;
    }
    Some(
        ahead_m
            .iter()
            .map(|a| {
                let u = a / dx_m;
                let i = u.floor();
                let frac = u - i;
                Ahead {
                    before: i as usize,
                    // As `interp`: a fraction this small is the sample itself.
                    frac: if frac < 1e-12 { 0.0 } else { frac },
                    // As `next_sample`.
                    next: (u + 1e-9).floor() as usize + 1,
                }
            })
            .collect(),
    )
}

impl<'a> RoadInput<'a> {
    /// The road of `profile` (its tracks' levels `level_m`, [`track_level_m`]) under
    /// axles `axle_distances_m` (`D_j`) behind the first.
    pub(super) fn new(
        profile: &'a Profile,
        level_m: [f64; 2],
        step_m: f64,
        axle_distances_m: &[f64],
    ) -> RoadInput<'a> {
        let (left, right) = (profile.left(), profile.right());
        let dx = profile.dx_m;
        let last = axle_distances_m.last().copied().unwrap_or(0.0);
        let ahead_m: Vec<f64> = axle_distances_m.iter().map(|d| last - d).collect();
        let whole = |v: f64| (v / dx - (v / dx).round()).abs() < 1e-9;
        let on_grid = (step_m - dx).abs() <= 1e-12 * dx && ahead_m.iter().all(|&a| whole(a));
        RoadInput {
            tracks: Tracks::Slices { left, right },
            total: left.len(),
            reach: (ahead_m.first().copied().unwrap_or(0.0) / dx).ceil() as usize + 2,
            level_m,
            start_m: profile.start_m,
            dx_m: dx,
            step_m,
            grid_ahead: on_grid
                .then(|| ahead_m.iter().map(|a| (a / dx).round() as usize).collect()),
            step_ahead: step_ahead(&ahead_m, step_m, dx, on_grid),
            ahead_m,
        }
    }

    /// The road of `source` (`total` samples `dx_m` apart from `start_m`, each track
    /// referenced to `level_m`) under axles `axle_distances_m` behind the first, read
    /// as the vehicle reaches it (MODEL.md 7.1's levels are the stream's own, given).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn streamed(
        source: &'a mut dyn TrackSource,
        total: usize,
        start_m: f64,
        dx_m: f64,
        level_m: [f64; 2],
        step_m: f64,
        axle_distances_m: &[f64],
    ) -> RoadInput<'a> {
        let dx = dx_m;
        let last = axle_distances_m.last().copied().unwrap_or(0.0);
        let ahead_m: Vec<f64> = axle_distances_m.iter().map(|d| last - d).collect();
        let whole = |v: f64| (v / dx - (v / dx).round()).abs() < 1e-9;
        let on_grid = (step_m - dx).abs() <= 1e-12 * dx && ahead_m.iter().all(|&a| whole(a));
        RoadInput {
            tracks: Tracks::Window(RefCell::new(Window {
                source,
                left: Vec::new(),
                right: Vec::new(),
                offset: 0,
                total,
                error: None,
            })),
            total,
            reach: (ahead_m.first().copied().unwrap_or(0.0) / dx).ceil() as usize + 2,
            level_m,
            start_m,
            dx_m: dx,
            step_m,
            grid_ahead: on_grid
                .then(|| ahead_m.iter().map(|a| (a / dx).round() as usize).collect()),
            step_ahead: step_ahead(&ahead_m, step_m, dx, on_grid),
            ahead_m,
        }
    }

    /// The stream's error, if reading it failed (the run then went on over a level road).
    pub(super) fn take_error(&self) -> Option<Error> {
        match &self.tracks {
            Tracks::Slices { .. } => None,
            Tracks::Window(w) => w.borrow_mut().error.take(),
        }
    }

    /// Run `f` on the tracks holding global samples `from..=upto` (as `(left, right,
    /// index of their first sample)`).
    #[inline(always)]
    fn with<R>(&self, from: usize, upto: usize, f: impl FnOnce(&[f64], &[f64], usize) -> R) -> R {
        match &self.tracks {
            Tracks::Slices { left, right } => f(left, right, 0),
            Tracks::Window(w) => {
                let mut w = w.borrow_mut();
                w.ensure(upto, from);
                f(&w.left, &w.right, w.offset)
            }
        }
    }

    /// Number of wheels.
    pub(super) fn n_wheels(&self) -> usize {
        2 * self.ahead_m.len()
    }

    /// The road under the wheels at time step `k`, into `out` (one value per wheel).
    #[inline(always)]
    pub(super) fn at(&self, k: usize, out: &mut [f64]) {
        // A profile in memory with every wheel on a sample: the usual case, no
        // closure or window between the step and its samples, inline in the step.
        if let Tracks::Slices { left, right } = &self.tracks {
            if let Some(ahead) = &self.grid_ahead
                && k + ahead[0] < self.total
            {
                self.on_grid(ahead, k, left, right, 0, out);
                return;
            }
            if let Some(ahead) = &self.step_ahead
                && k + ahead[0].before + 1 < self.total
            {
                self.between_samples(ahead, k, left, right, 0, out);
                return;
            }
        }
        self.at_any(k, out);
    }

    /// [`RoadInput::at`] in every case.
    #[inline(never)]
    fn at_any(&self, k: usize, out: &mut [f64]) {
        let [l0, r0] = self.level_m;
        // Samples from a step behind the last axle to past the first one (a window's
        // reach; a profile in memory holds them all).
        let (from, upto) = match self.tracks {
            Tracks::Slices { .. } => (0, 0),
            Tracks::Window(_) => {
                let step_samples = (self.step_m / self.dx_m).ceil() as usize;
                let at = k * step_samples;
                (at.saturating_sub(2), at + self.reach + step_samples)
            }
        };
        self.with(from, upto, |left, right, base| {
            if let Some(ahead) = &self.grid_ahead
                && k + ahead[0] < self.total
            {
                self.on_grid(ahead, k, left, right, base, out);
                return;
            }
            if let Some(ahead) = &self.step_ahead
                && k + ahead[0].before + 1 < self.total
            {
                self.between_samples(ahead, k, left, right, base, out);
                return;
            }
            let x_last = self.start_m + k as f64 * self.step_m;
            let (s, dx, n) = (self.start_m, self.dx_m, self.total);
            for (j, a) in self.ahead_m.iter().enumerate() {
                let x = x_last + a;
                out[2 * j] = interp(left, base, n, s, dx, x) - l0;
                out[2 * j + 1] = interp(right, base, n, s, dx, x) - r0;
            }
        })
    }

    /// [`RoadInput::at`] when the wheels' places are a fixed number of samples and
    /// a fraction ahead of the last axle (`ahead`; the tracks hold samples from `base`).
    #[inline(always)]
    fn between_samples(
        &self,
        ahead: &[Ahead],
        k: usize,
        left: &[f64],
        right: &[f64],
        base: usize,
        out: &mut [f64],
    ) {
        let [l0, r0] = self.level_m;
        for (j, a) in ahead.iter().enumerate() {
            let i = k + a.before - base;
            let (l, r) = if a.frac == 0.0 {
                (left[i], right[i])
            } else {
                (
                    left[i] + a.frac * (left[i + 1] - left[i]),
                    right[i] + a.frac * (right[i + 1] - right[i]),
                )
            };
            out[2 * j] = l - l0;
            out[2 * j + 1] = r - r0;
        }
    }

    /// [`RoadInput::at`] when every wheel is on a sample (`ahead`: samples ahead of
    /// the last axle; the tracks hold samples from `base`).
    #[inline(always)]
    fn on_grid(
        &self,
        ahead: &[usize],
        k: usize,
        left: &[f64],
        right: &[f64],
        base: usize,
        out: &mut [f64],
    ) {
        let [l0, r0] = self.level_m;
        for (j, &a) in ahead.iter().enumerate() {
            out[2 * j] = left[k + a - base] - l0;
            out[2 * j + 1] = right[k + a - base] - r0;
        }
    }

    /// The height (referenced to its track's level) of the first sample after wheel
    /// `wheel`'s position at step `k`: where its road has a kink inside the step.
    #[inline(always)]
    pub(super) fn next_sample(&self, k: usize, wheel: usize) -> f64 {
        let i = match &self.step_ahead {
            Some(ahead) => k + ahead[wheel / 2].next,
            None => {
                let x = k as f64 * self.step_m + self.ahead_m[wheel / 2];
                (x / self.dx_m + 1e-9).floor() as usize + 1
            }
        }
        .min(self.total - 1);
        if let Tracks::Slices { left, right } = &self.tracks {
            let (track, level) = if wheel.is_multiple_of(2) {
                (left, self.level_m[0])
            } else {
                (right, self.level_m[1])
            };
            return track[i] - level;
        }
        self.with(
            i.saturating_sub(2 * self.reach + 2),
            i,
            |left, right, base| {
                if wheel.is_multiple_of(2) {
                    left[i - base] - self.level_m[0]
                } else {
                    right[i - base] - self.level_m[1]
                }
            },
        )
    }

    /// [`RoadInput::at`] for the steps `k..k + len` (`out`: one step's wheels after
    /// another): the same values, with one look at the window for the block.
    pub(super) fn block(&self, k: usize, len: usize, out: &mut [f64]) {
        let nw = self.n_wheels();
        let Some(last) = (k + len).checked_sub(1) else {
            return;
        };
        let inside = |left: &[f64], right: &[f64], base: usize, out: &mut [f64]| {
            let steps = out.chunks_exact_mut(nw).take(len).enumerate();
            if let Some(ahead) = &self.grid_ahead
                && last + ahead[0] < self.total
            {
                for (b, o) in steps {
                    self.on_grid(ahead, k + b, left, right, base, o);
                }
                return true;
            }
            if let Some(ahead) = &self.step_ahead
                && last + ahead[0].before + 1 < self.total
            {
                for (b, o) in steps {
                    self.between_samples(ahead, k + b, left, right, base, o);
                }
                return true;
            }
            false
        };
        let done = match self.tracks {
            Tracks::Slices { left, right } => inside(left, right, 0, out),
            Tracks::Window(_) => {
                // The samples of every step's `at_any` window.
                let step_samples = (self.step_m / self.dx_m).ceil() as usize;
                let from = (k * step_samples).saturating_sub(2);
                let upto = last * step_samples + self.reach + step_samples;
                self.with(from, upto, |left, right, base| {
                    inside(left, right, base, out)
                })
            }
        };
        if !done {
            for (b, o) in out.chunks_exact_mut(nw).take(len).enumerate() {
                self.at(k + b, o);
            }
        }
    }

    /// [`RoadInput::next_sample`] of `wheel` at the steps `k..k + len`, into `out`.
    pub(super) fn next_samples(&self, k: usize, len: usize, wheel: usize, out: &mut [f64]) {
        let out = &mut out[..len];
        if let Some(ahead) = &self.step_ahead
            && len > 0
            && k + len - 1 + ahead[wheel / 2].next < self.total
        {
            let first = k + ahead[wheel / 2].next;
            let level = self.level_m[wheel % 2];
            let from = first.saturating_sub(2 * self.reach + 2);
            self.with(from, first + len - 1, |left, right, base| {
                let track = if wheel.is_multiple_of(2) { left } else { right };
                for (o, &y) in out.iter_mut().zip(&track[first - base..first - base + len]) {
                    *o = y - level;
                }
            });
            return;
        }
        for (b, o) in out.iter_mut().enumerate() {
            *o = self.next_sample(k + b, wheel);
        }
    }

    /// The road under the wheels at time step `k`, as a new vector.
    pub(super) fn at_vec(&self, k: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.n_wheels()];
        self.at(k, &mut out);
        out
    }

    /// The rate of the road under each wheel at the start, m/s: the speed times the
    /// slope at the wheel of the least-squares parabola through that track over the
    /// next [`START_SLOPE_BASE_M`] (a fit, not two samples, so texture or a spike does
    /// not set the start).
    pub(super) fn start_rate(&self, speed_mps: f64) -> Vec<f64> {
        let end = self.start_m + (self.total - 1) as f64 * self.dx_m;
        let first = self.ahead_m.first().copied().unwrap_or(0.0);
        let base = START_SLOPE_BASE_M.min(end - self.start_m - first);
        let upto = (((first + base) / self.dx_m).ceil() as usize + 2).min(self.total - 1);
        self.with(0, upto, |left, right, _| {
            let slope = |track: &[f64], from_m: f64| -> f64 {
                let len = self.total.min(track.len());
                let i0 = ((from_m - self.start_m) / self.dx_m).round().max(0.0) as usize;
                let n = ((base / self.dx_m).floor() as usize + 1).min(len - i0.min(len));
                if n < 3 {
                    return 0.0;
                }
                start_slope(&track[i0..i0 + n], self.dx_m)
            };
            self.ahead_m
                .iter()
                .flat_map(|a| {
                    let x = self.start_m + a;
                    [slope(left, x), slope(right, x)]
                })
                .map(|s| speed_mps * s)
                .collect()
        })
    }
}

/// The slope at the first sample of `seg` (spacing `dx_m`) of the least-squares
/// parabola through it: exact for a grade and for a parabolic vertical curve (the
/// shape of road design), and insensitive to texture and spikes.
fn start_slope(seg: &[f64], dx_m: f64) -> f64 {
    // Fit z = c0 + c1·u + c2·u² in u = i/(n−1) ∈ [0, 1], by the normal equations
    // centred on the mean of u for conditioning; slope at u = 0 is c1 (per unit u).
    let n = seg.len();
    let len = (n - 1) as f64;
    let um = 0.5;
    let zm = seg.iter().sum::<f64>() / n as f64;
    let (mut s2, mut s3, mut s4, mut sz1, mut sz2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // Central moments of v = u − ½ and of v² − mean(v²).
    let v2m = (0..n).map(|i| (i as f64 / len - um).powi(2)).sum::<f64>() / n as f64;
    for (i, z) in seg.iter().enumerate() {
        let v = i as f64 / len - um;
        let w = v * v - v2m;
        let dz = z - zm;
        s2 += v * v;
        s3 += v * w;
        s4 += w * w;
        sz1 += v * dz;
        sz2 += w * dz;
    }
    let det = s2 * s4 - s3 * s3;
    if det.is_nan() || det == 0.0 {
        return 0.0;
    }
    // z ≈ zm + b1·v + b2·(v² − v2m); dz/dv at v = −½ is b1 − b2.
    let b1 = (sz1 * s4 - sz2 * s3) / det;
    let b2 = (s2 * sz2 - s3 * sz1) / det;
    (b1 - b2) / (len * dx_m)
}
