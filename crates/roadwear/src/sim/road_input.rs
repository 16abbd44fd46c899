//! The road under the four tyres along a run, each track referenced to its own
//! level (MODEL.md 7.1), and the road's rate under the tyres at the start.

use crate::road::Profile;

/// Length of road ahead of each tyre whose fitted slope sets the road's rate under
/// it at the start, m (shortened on a shorter road). Long enough that roughness
/// barely moves the fit (against the shared golden case, which starts with zero
/// velocities on a level road, forces agree to 1e-4 RMS with 100 m, 2e-3 with 11 m),
/// short enough to follow a vertical curve; a constant grade is exact at any length.
pub const START_SLOPE_BASE_M: f64 = 100.0;

/// Linear interpolation of a track at distance `x_m` (m in the profile frame).
#[inline]
fn interp(track: &[f64], start_m: f64, dx_m: f64, x_m: f64) -> f64 {
    let u = (x_m - start_m) / dx_m;
    let i = u.floor();
    let frac = u - i;
    let i = i as isize;
    let last = track.len() as isize - 1;
    if i >= last {
        return track[last as usize];
    }
    if i < 0 {
        return track[0];
    }
    let i = i as usize;
    if frac < 1e-12 {
        track[i]
    } else {
        track[i] + frac * (track[i + 1] - track[i])
    }
}

/// Mean of a track's samples, m: the level each track is referenced to (MODEL.md 7.1).
/// Two passes (the mean of the departures corrects the first), so a profile stored
/// at 583 m above sea level loses no more than a few ulps of 583 m.
pub fn track_level_m(track: &[f64]) -> f64 {
    if track.is_empty() {
        return 0.0;
    }
    let n = track.len() as f64;
    let first = track.iter().sum::<f64>() / n;
    first + track.iter().map(|z| z - first).sum::<f64>() / n
}

/// The road under the four tyres (FL, FR, RL, RR) along a run, each track referenced
/// to its own level (MODEL.md 7.1): the rear axle is at the road's start at step 0
/// and moves `step_m` per step, the front axle reads the road a wheelbase ahead.
pub(super) struct RoadInput<'a> {
    left: &'a [f64],
    right: &'a [f64],
    /// Levels subtracted from the left and right tracks, m.
    level_m: [f64; 2],
    start_m: f64,
    dx_m: f64,
    step_m: f64,
    wheelbase_m: f64,
    /// Samples per wheelbase, when every tyre reads a sample at every step (step =
    /// spacing, wheelbase a whole number of samples: the usual case).
    grid_lag: Option<usize>,
}

impl<'a> RoadInput<'a> {
    pub(super) fn new(profile: &'a Profile, step_m: f64, wheelbase_m: f64) -> RoadInput<'a> {
        let (left, right) = (profile.left(), profile.right());
        let dx = profile.dx_m;
        let lag = wheelbase_m / dx;
        let on_grid = (step_m - dx).abs() <= 1e-12 * dx && (lag - lag.round()).abs() < 1e-9;
        RoadInput {
            left,
            right,
            level_m: [track_level_m(left), track_level_m(right)],
            start_m: profile.start_m,
            dx_m: dx,
            step_m,
            wheelbase_m,
            grid_lag: on_grid.then(|| lag.round() as usize),
        }
    }

    /// The road under the tyres at time step `k`.
    #[inline]
    pub(super) fn at(&self, k: usize) -> [f64; 4] {
        let [l0, r0] = self.level_m;
        if let Some(lag) = self.grid_lag
            && k + lag < self.left.len()
        {
            return [
                self.left[k + lag] - l0,
                self.right[k + lag] - r0,
                self.left[k] - l0,
                self.right[k] - r0,
            ];
        }
        self.at_rear_m(self.start_m + k as f64 * self.step_m)
    }

    /// The road under the tyres when the rear axle is at `xr` (m, profile frame).
    fn at_rear_m(&self, xr: f64) -> [f64; 4] {
        let [l0, r0] = self.level_m;
        let xf = xr + self.wheelbase_m;
        let (s, dx) = (self.start_m, self.dx_m);
        [
            interp(self.left, s, dx, xf) - l0,
            interp(self.right, s, dx, xf) - r0,
            interp(self.left, s, dx, xr) - l0,
            interp(self.right, s, dx, xr) - r0,
        ]
    }

    /// The rate of the road under each tyre at the start, m/s: the speed times the
    /// slope at the tyre of the least-squares parabola through that track over the
    /// next [`START_SLOPE_BASE_M`] (a fit, not two samples, so texture or a spike does
    /// not set the start).
    pub(super) fn start_rate(&self, speed_mps: f64) -> [f64; 4] {
        let end = self.start_m + (self.left.len() - 1) as f64 * self.dx_m;
        let base = START_SLOPE_BASE_M.min(end - self.start_m - self.wheelbase_m);
        let slope = |track: &[f64], from_m: f64| -> f64 {
            let i0 = ((from_m - self.start_m) / self.dx_m).round().max(0.0) as usize;
            let n =
                ((base / self.dx_m).floor() as usize + 1).min(track.len() - i0.min(track.len()));
            if n < 3 {
                return 0.0;
            }
            start_slope(&track[i0..i0 + n], self.dx_m)
        };
        let (xr, xf) = (self.start_m, self.start_m + self.wheelbase_m);
        [
            slope(self.left, xf),
            slope(self.right, xf),
            slope(self.left, xr),
            slope(self.right, xr),
        ]
        .map(|s| speed_mps * s)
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
