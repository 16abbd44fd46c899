//! International Roughness Index, ASTM E1926 (MODEL.md 2.4).
//!
//! Sayers' algorithm: the golden quarter car is run on the slope of the
//! 250 mm moving-average-smoothed profile with its exact state-transition
//! matrix for `dt = dx/V`; the states are then slopes (m/m) and the IRI is
//! the mean rectified slope `|x1 − x3|`, reported in m/km.

use nalgebra::{Matrix4, Vector4};

use crate::{Error, Result};

/// Golden car tyre stiffness per unit sprung mass, s⁻².
pub const K1_PER_S2: f64 = 653.0;
/// Golden car suspension stiffness per unit sprung mass, s⁻².
pub const K2_PER_S2: f64 = 63.3;
/// Golden car damping per unit sprung mass, s⁻¹.
pub const C_PER_S: f64 = 6.0;
/// Golden car unsprung-to-sprung mass ratio.
pub const MU: f64 = 0.15;
/// Golden car speed, m/s (80 km/h).
pub const SPEED_M_S: f64 = 80.0 / 3.6;
/// Moving-average base length, m.
pub const BASE_M: f64 = 0.25;
/// Distance over which the initial slope is taken, m.
pub const INIT_M: f64 = 11.0;
/// Largest sample spacing the algorithm accepts, m ([`crate::limits::MAX_IRI_DX_M`],
/// which says why).
pub const MAX_DX_M: f64 = crate::limits::MAX_IRI_DX_M;
/// Smallest sample spacing accepted, m ([`crate::limits::MIN_IRI_DX_M`]).
pub const MIN_DX_M: f64 = crate::limits::MIN_IRI_DX_M;

/// Continuous golden-car matrices `(A, B)` for states `[zs, żs, zu, żu]`
/// and the road (or, equivalently, road slope) as input.
pub fn golden_car_continuous() -> (Matrix4<f64>, Vector4<f64>) {
    let (k1, k2, c, mu) = (K1_PER_S2, K2_PER_S2, C_PER_S, MU);
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -k2, -c, k2, c,
        0.0, 0.0, 0.0, 1.0,
        k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu,
    );
    (a, Vector4::new(0.0, 0.0, 0.0, k1 / mu))
}

/// Exact discretization for spacing `dx_m`: `ST = e^{A·dt}`, `PR = A⁻¹(ST − I)B`, row-major.
struct Discrete {
    st: [[f64; 4]; 4],
    pr: [f64; 4],
}

impl Discrete {
    fn new(dx_m: f64) -> Result<Self> {
        let (a, b) = golden_car_continuous();
        let st = (a * (dx_m / SPEED_M_S)).exp();
        let a_inv = a.try_inverse().ok_or_else(|| Error::Numerical {
            reason: "golden car matrix is singular".into(),
        })?;
        let pr = a_inv * (st - Matrix4::identity()) * b;
        let mut out = Discrete {
            st: [[0.0; 4]; 4],
            pr: [0.0; 4],
        };
        for r in 0..4 {
            for c in 0..4 {
                out.st[r][c] = st[(r, c)];
            }
            out.pr[r] = pr[r];
        }
        Ok(out)
    }
}

/// Checks, then runs the golden car over the whole profile, calling
/// `visit(step, |x1 − x3|)` once per step; returns the number of steps `N − K`.
fn run(elevation_m: &[f64], dx_m: f64, mut visit: impl FnMut(usize, f64)) -> Result<usize> {
    run_tracks([elevation_m], dx_m, |i, [v]| visit(i, v))
}

/// [`run`] over `T` profiles of one length at once, `visit(step, [|x1 − x3|; T])`:
/// the same arithmetic per profile, the filters interleaved (each step waits on
/// the one before: two independent filters take the time of one).
fn run_tracks<const T: usize>(
    elevation_m: [&[f64]; T],
    dx_m: f64,
    mut visit: impl FnMut(usize, [f64; T]),
) -> Result<usize> {
    // Below 0.1 mm the 250 mm average would span millions of samples (and its
    // sample count could overflow): no profiler samples that finely.
    if !(MIN_DX_M..=MAX_DX_M).contains(&dx_m) {
        return Err(Error::param(
            "dx_m",
            dx_m,
            "a spacing in [0.0001, 0.5] m (ASTM E1926 needs the 0.25 m average and the golden car's wheel hop at 2 m wavelength resolved)",
        ));
    }
    for y in elevation_m {
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(Error::profile(format!(
                "elevation sample {i} is not a finite number"
            )));
        }
    }
    let len = elevation_m[0].len();
    if elevation_m.iter().any(|y| y.len() != len) {
        return Err(Error::profile("the profiles differ in length"));
    }
    let k = ((BASE_M / dx_m).round() as usize).max(1);
    if len < k + 2 {
        return Err(Error::profile(format!(
            "{len} samples at {dx_m} m give fewer than 2 IRI steps (need at least {})",
            k + 2
        )));
    }
    let steps = len - k;
    // Initial slope over 11 m of the raw profile (ASTM E1926: the slope
    // between the first sample and the one 11 m on, 0.5 s at 80 km/h, so the
    // car starts as if it had driven a constant grade onto the profile).
    // A profile shorter than 11 m (WTP-46 test sections are 5–30 m) has no
    // sample 11 m on: the slope between its first and last samples is used,
    // the average grade of the available first part. That keeps the property
    // that matters — a constant grade, whatever its length, gives exactly 0 —
    // and it is what the 11 m rule gives a profile that continues at the same
    // average grade. What the filter itself needs is K + 2 samples (the 250 mm
    // average and two steps); a profile that short gives a number dominated
    // by the start-up, which is the measurement's own limit, not an error.
    let i11 = ((INIT_M / dx_m).round() as usize).clamp(1, len - 1);
    let s0 = elevation_m.map(|y| (y[i11] - y[0]) / (i11 as f64 * dx_m));
    let d = Discrete::new(dx_m)?;
    let (st, pr) = (d.st, d.pr);
    // The filter starts at the steady state [s0, 0, s0, 0] of the initial slope. By
    // linearity it is run on the departure `s − s0` from the zero state instead: the
    // same in exact arithmetic, and a constant slope (a plane) then gives exactly 0,
    // where the rounded ST and PR would leave a residue ∝ s0 at every step.
    let mut x = [[0.0; 4]; T];
    let inv_base = 1.0 / (k as f64 * dx_m);
    for i in 0..steps {
        let mut v = [0.0; T];
        for t in 0..T {
            let y = elevation_m[t];
            let s = (y[i + k] - y[i]) * inv_base - s0[t];
            let x0 = x[t];
            let mut xn = [0.0; 4];
            for r in 0..4 {
                xn[r] = st[r][0] * x0[0]
                    + st[r][1] * x0[1]
                    + st[r][2] * x0[2]
                    + st[r][3] * x0[3]
                    + pr[r] * s;
            }
            x[t] = xn;
            v[t] = (xn[0] - xn[2]).abs();
        }
        visit(i, v);
    }
    Ok(steps)
}

/// An IRI, or an error if the profile's magnitudes overflowed it.
fn finite(iri_m_per_km: f64) -> Result<f64> {
    if iri_m_per_km.is_finite() {
        Ok(iri_m_per_km)
    } else {
        Err(Error::Numerical {
            reason: format!("IRI overflowed ({iri_m_per_km}): elevations too large"),
        })
    }
}

/// IRI of a whole profile (all samples), m/km.
///
/// `dx_m` must be in [0.1 mm, 0.5 m] and the profile long enough for 2
/// steps (`K + 2` samples, `K = round(0.25 m / dx)`, at least 1); a profile
/// shorter than 11 m is initialised with its end-to-end slope.
pub fn iri_m_per_km(elevation_m: &[f64], dx_m: f64) -> Result<f64> {
    let mut sum = 0.0;
    let steps = run(elevation_m, dx_m, |_, v| sum += v)?;
    finite(1000.0 * sum / steps as f64)
}

/// [`iri_m_per_km`] of two profiles of one length (a road's two wheel paths) in
/// one interleaved pass: the same numbers, about twice as fast. Each profile's
/// own result (an error for one leaves the other's).
pub fn iri_m_per_km_pair(a: &[f64], b: &[f64], dx_m: f64) -> [Result<f64>; 2] {
    let mut sum = [0.0; 2];
    match run_tracks([a, b], dx_m, |_, [va, vb]| {
        sum[0] += va;
        sum[1] += vb;
    }) {
        Ok(steps) => sum.map(|s| finite(1000.0 * s / steps as f64)),
        Err(_) => [iri_m_per_km(a, dx_m), iri_m_per_km(b, dx_m)],
    }
}

/// IRI of a profile overall and over consecutive segments of `segment_m`
/// (the last one may be shorter), from one continuous run of the golden car.
#[derive(Debug, Clone, PartialEq)]
pub struct IriReport {
    /// Whole-profile IRI, m/km.
    pub overall_m_per_km: f64,
    /// `(from_m, to_m, iri_m_per_km)` per segment, distances from the first sample.
    pub segments: Vec<(f64, f64, f64)>,
}

/// Whole and per-segment IRI.
///
/// Step `i` (input slope over samples `i..i+K`) sits at `i·dx` from the first
/// sample; segment `k` averages the steps in `[k·seg, (k+1)·seg)`. Segments
/// run up to the last step, so the last `K·dx` (0.25 m) of the profile only
/// extends the last segment's `to_m`, capped at the profile's end.
/// `segment_m` must be finite and at least `dx_m`.
pub fn iri_report(elevation_m: &[f64], dx_m: f64, segment_m: f64) -> Result<IriReport> {
    if !(segment_m.is_finite() && segment_m >= dx_m && segment_m > 0.0) {
        return Err(Error::param(
            "segment_m",
            segment_m,
            &format!("a finite segment length of at least dx = {dx_m} m"),
        ));
    }
    let ratio = dx_m / segment_m;
    let seg_of = |i: usize| (i as f64 * ratio + 1e-9).floor() as usize;
    let n_seg = match elevation_m
        .len()
        .checked_sub(((BASE_M / dx_m).round() as usize).max(1))
    {
        Some(steps) if steps >= 1 && dx_m.is_finite() && dx_m > 0.0 => seg_of(steps - 1) + 1,
        _ => 1, // `run` reports the actual problem
    };
    let mut sums = vec![0.0; n_seg];
    let mut counts = vec![0usize; n_seg];
    let mut total = 0.0;
    let steps = run(elevation_m, dx_m, |i, v| {
        let k = seg_of(i);
        sums[k] += v;
        counts[k] += 1;
        total += v;
    })?;
    let profile_m = (elevation_m.len() - 1) as f64 * dx_m;
    let segments = (0..n_seg)
        .map(|k| {
            let from = k as f64 * segment_m;
            let to = ((k + 1) as f64 * segment_m).min(profile_m);
            (from, to, 1000.0 * sums[k] / counts[k] as f64)
        })
        .collect();
    Ok(IriReport {
        overall_m_per_km: finite(1000.0 * total / steps as f64)?,
        segments,
    })
}

/// [`iri_segments`] of two profiles of one length in one interleaved pass (the
/// same numbers); each profile's own result.
pub fn iri_segments_pair(
    a: &[f64],
    b: &[f64],
    dx_m: f64,
    first_sample: &[usize],
) -> [Result<Vec<Option<f64>>>; 2] {
    iri_whole_and_segments_pair(a, b, dx_m, first_sample).1
}

/// One profile's segment IRIs ([`iri_segments`]).
pub type SegmentsIri = Result<Vec<Option<f64>>>;

/// [`iri_m_per_km_pair`] and [`iri_segments_pair`] from one pass: the whole
/// profiles' IRIs are the sums of every step in order, so their bits are
/// [`iri_m_per_km_pair`]'s (a network section needs both; one pass saves a third
/// of its road work).
pub fn iri_whole_and_segments_pair(
    a: &[f64],
    b: &[f64],
    dx_m: f64,
    first_sample: &[usize],
) -> ([Result<f64>; 2], [SegmentsIri; 2]) {
    let n_seg = first_sample.len();
    let apart = || {
        (
            iri_m_per_km_pair(a, b, dx_m),
            [
                iri_segments(a, dx_m, first_sample),
                iri_segments(b, dx_m, first_sample),
            ],
        )
    };
    if first_sample.first() != Some(&0) || first_sample.windows(2).any(|w| w[1] <= w[0]) {
        return apart();
    }
    let mut sums = vec![[0.0; 2]; n_seg];
    let mut counts = vec![0usize; n_seg];
    let mut total = [0.0; 2];
    let mut s = 0;
    let ran = run_tracks([a, b], dx_m, |i, v| {
        while s + 1 < n_seg && i >= first_sample[s + 1] {
            s += 1;
        }
        sums[s][0] += v[0];
        sums[s][1] += v[1];
        counts[s] += 1;
        total[0] += v[0];
        total[1] += v[1];
    });
    let Ok(steps) = ran else {
        return apart();
    };
    let segments = [0, 1].map(|t| {
        sums.iter()
            .zip(&counts)
            .map(|(sum, &c)| {
                if c == 0 {
                    Ok(None)
                } else {
                    finite(1000.0 * sum[t] / c as f64).map(Some)
                }
            })
            .collect()
    });
    (total.map(|s| finite(1000.0 * s / steps as f64)), segments)
}

/// IRI over consecutive runs of steps, from one continuous run of the golden car
/// over the whole profile (MODEL.md 2.4, 7.3).
///
/// `first_sample[s]` is the first sample of segment `s` (increasing, the first
/// one 0); step `i` (input slope over samples `i..i+K`, at sample `i`, as in
/// [`iri_report`]) belongs to the last segment starting at or before it. The
/// profile's last `K` samples start no step, so a segment that begins in them
/// (a last segment shorter than 0.25 m) has no IRI: `None`. With the boundaries
/// of [`iri_report`] the numbers are its segments' exactly.
pub fn iri_segments(
    elevation_m: &[f64],
    dx_m: f64,
    first_sample: &[usize],
) -> Result<Vec<Option<f64>>> {
    if first_sample.first() != Some(&0) || first_sample.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::param(
            "first_sample",
            format!("{first_sample:?}"),
            "increasing segment starts, the first at sample 0",
        ));
    }
    let n_seg = first_sample.len();
    let mut sums = vec![0.0; n_seg];
    let mut counts = vec![0usize; n_seg];
    let mut s = 0;
    run(elevation_m, dx_m, |i, v| {
        while s + 1 < n_seg && i >= first_sample[s + 1] {
            s += 1;
        }
        sums[s] += v;
        counts[s] += 1;
    })?;
    sums.iter()
        .zip(&counts)
        .map(|(&sum, &c)| {
            if c == 0 {
                Ok(None)
            } else {
                finite(1000.0 * sum / c as f64).map(Some)
            }
        })
        .collect()
}

/// [`iri_segments`] of a track fed one sample at a time (a streamed section): the
/// same filter and arithmetic in the same order, so the same numbers, holding only
/// the few metres of samples the filter looks ahead.
#[derive(Debug, Clone)]
pub struct IriStream {
    total: usize,
    dx_m: f64,
    k: usize,
    i11: usize,
    inv_base: f64,
    filter: Option<([[f64; 4]; 4], [f64; 4])>,
    s0: Option<f64>,
    x: [f64; 4],
    /// Samples from `y[i]` on.
    buf: std::collections::VecDeque<f64>,
    first: Option<f64>,
    i: usize,
    pushed: usize,
    first_sample: Vec<usize>,
    seg: usize,
    sums: Vec<f64>,
    counts: Vec<usize>,
    /// The whole run's sum of rectified slopes (the segments' in one, in order).
    total_sum: f64,
    bad: bool,
}

impl IriStream {
    /// A filter over `total` samples `dx_m` apart, cut into segments starting at
    /// the samples `first_sample` (the first at 0).
    pub fn new(total: usize, dx_m: f64, first_sample: Vec<usize>) -> IriStream {
        let k = ((BASE_M / dx_m).round() as usize).max(1);
        let filter = Discrete::new(dx_m).ok().map(|d| (d.st, d.pr));
        let bad = !(MIN_DX_M..=MAX_DX_M).contains(&dx_m)
            || total < k + 2
            || filter.is_none()
            || first_sample.first() != Some(&0)
            || first_sample.windows(2).any(|w| w[1] <= w[0]);
        let n_seg = first_sample.len();
        IriStream {
            total,
            dx_m,
            k,
            i11: ((INIT_M / dx_m).round() as usize).clamp(1, total.max(2) - 1),
            inv_base: 1.0 / (k as f64 * dx_m),
            filter,
            s0: None,
            x: [0.0; 4],
            buf: std::collections::VecDeque::new(),
            first: None,
            i: 0,
            pushed: 0,
            first_sample,
            seg: 0,
            sums: vec![0.0; n_seg],
            counts: vec![0; n_seg],
            total_sum: 0.0,
            bad,
        }
    }

    /// The next sample.
    pub fn push(&mut self, y: f64) {
        if self.bad {
            return;
        }
        if !y.is_finite() {
            self.bad = true;
            return;
        }
        if self.pushed == 0 {
            self.first = Some(y);
        }
        if self.pushed == self.i11 {
            let y0 = self.first.unwrap_or(y);
            self.s0 = Some((y - y0) / (self.i11 as f64 * self.dx_m));
        }
        self.pushed += 1;
        self.buf.push_back(y);
        let (Some(s0), Some((st, pr))) = (self.s0, self.filter) else {
            return;
        };
        while self.buf.len() > self.k && self.i + self.k < self.total {
            let s = (self.buf[self.k] - self.buf[0]) * self.inv_base - s0;
            let x = self.x;
            let mut xn = [0.0; 4];
            for r in 0..4 {
                xn[r] = st[r][0] * x[0]
                    + st[r][1] * x[1]
                    + st[r][2] * x[2]
                    + st[r][3] * x[3]
                    + pr[r] * s;
            }
            self.x = xn;
            let v = (xn[0] - xn[2]).abs();
            while self.seg + 1 < self.first_sample.len()
                && self.i >= self.first_sample[self.seg + 1]
            {
                self.seg += 1;
            }
            self.sums[self.seg] += v;
            self.counts[self.seg] += 1;
            self.total_sum += v;
            self.buf.pop_front();
            self.i += 1;
        }
    }

    /// The IRI of the whole series, m/km ([`iri_whole_and_segments_pair`]'s, the
    /// same bits), once every sample is in (`None`: no IRI).
    pub fn whole_m_per_km(&self) -> Option<f64> {
        let steps: usize = self.counts.iter().sum();
        if self.bad || self.pushed != self.total || steps == 0 {
            return None;
        }
        finite(1000.0 * self.total_sum / steps as f64).ok()
    }

    /// The IRI of each segment, m/km (`None`: no IRI step in it, or no IRI at all).
    pub fn finish(self) -> Vec<Option<f64>> {
        if self.bad || self.pushed != self.total {
            return vec![None; self.first_sample.len().max(1)];
        }
        let out: Result<Vec<Option<f64>>> = self
            .sums
            .iter()
            .zip(&self.counts)
            .map(|(&sum, &c)| {
                if c == 0 {
                    Ok(None)
                } else {
                    finite(1000.0 * sum / c as f64).map(Some)
                }
            })
            .collect();
        out.unwrap_or_else(|_| vec![None; self.first_sample.len()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tracks_at_once_give_each_tracks_own_bits() {
        let track = |seed: f64| -> Vec<f64> {
            (0..4000)
                .map(|i| 0.003 * (i as f64 * 0.0123 * seed).sin() + 1e-4 * (i as f64 * seed).cos())
                .collect()
        };
        let (a, b) = (track(1.0), track(1.7));
        let [pa, pb] = iri_m_per_km_pair(&a, &b, 0.05);
        assert_eq!(
            pa.unwrap().to_bits(),
            iri_m_per_km(&a, 0.05).unwrap().to_bits()
        );
        assert_eq!(
            pb.unwrap().to_bits(),
            iri_m_per_km(&b, 0.05).unwrap().to_bits()
        );
        let firsts = [0, 1000, 2000, 3995];
        let [sa, sb] = iri_segments_pair(&a, &b, 0.05, &firsts);
        assert_eq!(sa.unwrap(), iri_segments(&a, 0.05, &firsts).unwrap());
        assert_eq!(sb.unwrap(), iri_segments(&b, 0.05, &firsts).unwrap());
        // The whole profiles' IRIs from the segments' pass: the same bits.
        let ([wa, wb], [sa, _]) = iri_whole_and_segments_pair(&a, &b, 0.05, &firsts);
        assert_eq!(
            wa.unwrap().to_bits(),
            iri_m_per_km(&a, 0.05).unwrap().to_bits()
        );
        assert_eq!(
            wb.unwrap().to_bits(),
            iri_m_per_km(&b, 0.05).unwrap().to_bits()
        );
        assert_eq!(sa.unwrap(), iri_segments(&a, 0.05, &firsts).unwrap());
        // A bad track spoils only its own result.
        let mut bad = b.clone();
        bad[10] = f64::NAN;
        let [pa, pb] = iri_m_per_km_pair(&a, &bad, 0.05);
        assert_eq!(pa.unwrap(), iri_m_per_km(&a, 0.05).unwrap());
        assert!(pb.is_err());
        let ([wa, wb], [sa, sb]) = iri_whole_and_segments_pair(&a, &bad, 0.05, &firsts);
        assert_eq!(
            wa.unwrap().to_bits(),
            iri_m_per_km(&a, 0.05).unwrap().to_bits()
        );
        assert!(wb.is_err() && sb.is_err());
        assert_eq!(sa.unwrap(), iri_segments(&a, 0.05, &firsts).unwrap());
    }

    #[test]
    fn flat_and_ramp_give_zero() {
        // A flat road and a constant grade excite nothing: the 11 m initial
        // slope equals the grade, the car starts in its steady state.
        let flat = vec![0.0; 1000];
        assert_eq!(iri_m_per_km(&flat, 0.05).unwrap(), 0.0);
        let ramp: Vec<f64> = (0..1000).map(|i| 0.03 * i as f64 * 0.05).collect();
        assert!(iri_m_per_km(&ramp, 0.05).unwrap() < 1e-9);
    }

    #[test]
    fn linear_in_amplitude() {
        let p: Vec<f64> = (0..4000).map(|i| (i as f64 * 0.013).sin() * 1e-3).collect();
        let q: Vec<f64> = p.iter().map(|v| 3.0 * v).collect();
        let (a, b) = (
            iri_m_per_km(&p, 0.05).unwrap(),
            iri_m_per_km(&q, 0.05).unwrap(),
        );
        assert!((b / a - 3.0).abs() < 1e-12);
    }

    #[test]
    fn segments_average_to_overall() {
        // 1000 m at 0.05 m: 19 996 steps, 2000 per 100 m segment except the last (1996).
        let p: Vec<f64> = (0..20001)
            .map(|i| ((i as f64 * 0.05) * 0.7).sin() * 2e-3)
            .collect();
        let r = iri_report(&p, 0.05, 100.0).unwrap();
        assert_eq!(r.segments.len(), 10);
        assert_eq!(r.segments[9].1, 1000.0);
        let r250 = iri_report(&p, 0.05, 250.0).unwrap();
        let overall = iri_m_per_km(&p, 0.05).unwrap();
        assert_eq!(r.overall_m_per_km, overall);
        let m: f64 = r250.segments.iter().map(|s| s.2).sum::<f64>() / 4.0;
        // The 4 segments hold 5000, 5000, 5000, 4996 steps: equal to within 4/20000.
        assert!((m - overall).abs() < 1e-3 * overall, "{m} vs {overall}");
    }

    #[test]
    fn iri_segments_match_iri_report_and_leave_a_stepless_tail_empty() {
        // 100 m at 0.05 m in 30 m segments (starts at samples 0, 600, 1200, 1800):
        // iri_report's numbers exactly.
        let p: Vec<f64> = (0..2001)
            .map(|i| ((i as f64 * 0.05) * 0.9).sin() * 2e-3)
            .collect();
        let rep = iri_report(&p, 0.05, 30.0).unwrap();
        let ours = iri_segments(&p, 0.05, &[0, 600, 1200, 1800]).unwrap();
        let theirs: Vec<Option<f64>> = rep.segments.iter().map(|s| Some(s.2)).collect();
        assert_eq!(ours, theirs);
        // A last segment inside the last K = 5 samples starts no step: no IRI.
        let ours = iri_segments(&p, 0.05, &[0, 1000, 1998]).unwrap();
        assert!(ours[0].is_some() && ours[1].is_some());
        assert_eq!(ours[2], None);
        assert!(iri_segments(&p, 0.05, &[1, 5]).is_err());
        assert!(iri_segments(&p, 0.05, &[0, 5, 5]).is_err());
    }

    #[test]
    fn rejects_bad_input() {
        assert!(iri_m_per_km(&[0.0; 100], 0.6).is_err());
        assert!(iri_m_per_km(&[0.0; 100], 0.3048).is_ok()); // LTPP's 1 ft
        assert!(iri_m_per_km(&[0.0; 100], 0.0).is_err());
        assert!(iri_m_per_km(&[0.0; 100], f64::NAN).is_err());
        assert!(iri_m_per_km(&[0.0; 6], 0.05).is_err()); // K = 5: 1 step
        assert!(iri_m_per_km(&[0.0; 7], 0.05).is_ok());
        let mut p = vec![0.0; 100];
        p[3] = f64::NAN;
        assert!(iri_m_per_km(&p, 0.05).is_err());
        assert!(iri_report(&[0.0; 100], 0.05, 0.01).is_err());
        assert!(iri_report(&[0.0; 100], 0.05, f64::INFINITY).is_err());
        assert!(iri_report(&[0.0; 3], 0.6, 1.0).is_err());
    }
}
