//! Descriptive statistics shared by the simulator, the criteria and the studies.
//!
//! Conventions (checked against the independent implementation in `shared/golden`):
//! [`mean_std`] gives the *population* standard deviation (divide by N); [`percentile`]
//! is numpy's default (linear interpolation between order statistics at rank
//! `p·(N−1)`); a [`Spread`] over realizations uses the *sample* standard deviation
//! (N − 1) and a Student-t interval ([`t95`]).

/// Mean and population standard deviation.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let mean = sum_of(values, |v| v) / values.len() as f64;
    (mean, std_about(values, mean))
}

/// The population standard deviation of `values` about their known `mean` (the
/// second pass of [`mean_std`]: the same bits).
pub fn std_about(values: &[f64], mean: f64) -> f64 {
    let var = sum_of(values, |v| (v - mean) * (v - mean)) / values.len() as f64;
    var.sqrt()
}

/// `Σ f(v)` over `values` as a [`LaneSum`] (vectorized; the same bits on every
/// machine and however the values arrive).
#[inline]
fn sum_of(values: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut s = LaneSum::default();
    s.extend_map(values, f);
    s.total()
}

/// A sum in eight interleaved partial sums, value `i` (counting from the first
/// ever added) into lane `i mod 8`, the lanes added in a fixed order at the end:
/// it vectorizes (a single running sum waits on each addition), and its bits
/// depend only on the values in order — not on the machine, nor on how they are
/// split into pieces (a file read block by block gives the in-memory bits).
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneSum {
    acc: [f64; 8],
    n: usize,
}

impl LaneSum {
    /// Add `values` in order.
    pub fn extend(&mut self, values: &[f64]) {
        self.extend_map(values, |v| v);
    }

    /// Add `f(v)` for each of `values` in order.
    #[inline]
    pub fn extend_map(&mut self, values: &[f64], f: impl Fn(f64) -> f64) {
        let mut rest = values;
        while !self.n.is_multiple_of(8) {
            let Some((&v, tail)) = rest.split_first() else {
                return;
            };
            self.acc[self.n % 8] += f(v);
            self.n += 1;
            rest = tail;
        }
        let mut chunks = rest.chunks_exact(8);
        for c in chunks.by_ref() {
            for i in 0..8 {
                self.acc[i] += f(c[i]);
            }
        }
        for (a, &v) in self.acc.iter_mut().zip(chunks.remainder()) {
            *a += f(v);
        }
        self.n += rest.len();
    }

    /// A fresh sum of `values` (the bits of [`LaneSum::extend`]) that, in the same
    /// pass, sets each `out[i] = f(out[i], values[i])` and sums the new `out` too:
    /// `(Σ values, Σ out)`. Two series read once instead of three times.
    pub fn zip_update(
        values: &[f64],
        out: &mut [f64],
        f: impl Fn(f64, f64) -> f64,
    ) -> (LaneSum, LaneSum) {
        assert_eq!(values.len(), out.len());
        let (mut sv, mut so) = (LaneSum::default(), LaneSum::default());
        let mut vs = values.chunks_exact(8);
        let mut os = out.chunks_exact_mut(8);
        for (v, o) in vs.by_ref().zip(os.by_ref()) {
            for i in 0..8 {
                o[i] = f(o[i], v[i]);
                sv.acc[i] += v[i];
                so.acc[i] += o[i];
            }
        }
        for (i, (v, o)) in vs.remainder().iter().zip(os.into_remainder()).enumerate() {
            *o = f(*o, *v);
            sv.acc[i] += v;
            so.acc[i] += *o;
        }
        (sv.n, so.n) = (values.len(), values.len());
        (sv, so)
    }

    /// The sum so far.
    pub fn total(&self) -> f64 {
        let a = &self.acc;
        ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    }
}

/// Percentile `q` (0–100) by linear interpolation between order statistics (numpy's default).
/// Returns NaN for an empty slice.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    percentile_in_place(&mut values.to_vec(), q)
}

/// [`percentile`] reordering `v` in place (no copy).
///
/// For high percentiles of long series the order statistics needed lie in the
/// top few per cent: the values above a threshold are gathered and the selection
/// runs on them alone, with their rank offset by the count below (exact; falls back
/// to a selection over everything when too few values lie above the threshold).
pub fn percentile_in_place(v: &mut [f64], q: f64) -> f64 {
    let (mean, sd) = if v.len() > 1000 {
        mean_std(v)
    } else {
        (0.0, 0.0)
    };
    percentile_with_moments(v, q, mean, sd)
}

/// [`percentile_in_place`] with the mean and standard deviation of `v` already known.
pub(crate) fn percentile_with_moments(v: &mut [f64], q: f64, mean: f64, sd: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    let rank = q / 100.0 * (n - 1) as f64;
    let lo = rank.floor() as usize;
    let frac = rank - lo as f64;
    let need_hi = frac > 0.0 && lo + 1 < n;
    if n > 1000 && q >= 80.0 && mean.is_finite() && sd.is_finite() {
        // Above mean + σ lie 16 % of a normal sample and more of a right-skewed one
        // (force aggregates); if fewer than the rank needs, the whole sample is used.
        let threshold = mean + sd;
        let picked = TOP.with(|cell| {
            let mut top = cell.borrow_mut();
            top.clear();
            top.extend(v.iter().copied().filter(|&x| x > threshold));
            let below = n - top.len();
            (below <= lo && !top.is_empty())
                .then(|| select_pair(&mut top, lo - below, frac, need_hi))
        });
        if let Some(p) = picked {
            return p;
        }
    }
    select_pair(v, lo, frac, need_hi)
}

/// Percentile `q` of a series read a piece at a time ([`percentile`]'s value, the
/// same bits): of its `n` values only the largest `n − lo` can hold the order
/// statistics `lo` and `lo + 1` that the percentile interpolates, so only those are
/// kept (a 95th percentile keeps 5 %: 16 MB for 1 000 km of stations at 0.05 m).
#[derive(Debug, Clone)]
pub struct TailPercentile {
    n: usize,
    seen: usize,
    lo: usize,
    frac: f64,
    /// How many of the largest values are kept (`n − lo`).
    keep: usize,
    /// The candidates; every value not kept is at most `floor`.
    top: Vec<f64>,
    floor: f64,
}

impl TailPercentile {
    /// For percentile `q` (0–100) of a series of `n` values.
    pub fn new(n: usize, q: f64) -> TailPercentile {
        let rank = q / 100.0 * n.saturating_sub(1) as f64;
        let lo = rank.floor() as usize;
        TailPercentile {
            n,
            seen: 0,
            lo,
            frac: rank - lo as f64,
            keep: n - lo.min(n),
            top: Vec::new(),
            floor: f64::NEG_INFINITY,
        }
    }

    /// The next values of the series.
    pub fn extend(&mut self, values: &[f64]) {
        self.seen += values.len();
        let floor = self.floor;
        self.top
            .extend(values.iter().copied().filter(|&x| x > floor));
        if self.top.len() >= 2 * self.keep.max(4096) {
            self.compact();
        }
    }

    /// Keep the `keep` largest candidates; the floor rises to the least of them.
    fn compact(&mut self) {
        if self.top.len() > self.keep && self.keep > 0 {
            let cut = self.top.len() - self.keep;
            self.top.select_nth_unstable_by(cut, f64::total_cmp);
            self.top.drain(..cut);
            self.floor = self.top.iter().copied().fold(f64::INFINITY, f64::min);
        }
    }

    /// The percentile (NaN for an empty series, or one of another length than `n`).
    pub fn finish(mut self) -> f64 {
        if self.n == 0 || self.seen != self.n {
            return f64::NAN;
        }
        self.compact();
        let need_hi = self.frac > 0.0 && self.lo + 1 < self.n;
        // Rank `lo` of the series is rank 0 of its `n − lo` largest values.
        let offset = self.n - self.top.len();
        select_pair(&mut self.top, self.lo - offset, self.frac, need_hi)
    }
}

thread_local! {
    /// Per-thread buffer of the values above the threshold (a study takes tens of
    /// thousands of percentiles).
    static TOP: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The `lo`-th order statistic of `v`, interpolated by `frac` towards the next one.
fn select_pair(v: &mut [f64], lo: usize, frac: f64, need_hi: bool) -> f64 {
    let (_, &mut a, upper) = v.select_nth_unstable_by(lo, f64::total_cmp);
    if !need_hi || upper.is_empty() {
        return a;
    }
    let b = upper.iter().copied().fold(f64::INFINITY, f64::min);
    a + frac * (b - a)
}

/// Two-sided 95 % Student-t quantile for `dof` degrees of freedom.
pub fn t95(dof: usize) -> f64 {
    let nu = dof as f64;
    // P(|T| > t) = I_{ν/(ν+t²)}(ν/2, 1/2) = 0.05.
    let x = puruspe::invbetai(0.05, nu / 2.0, 0.5);
    (nu * (1.0 - x) / x).sqrt()
}

/// Mean, 95 % confidence interval of the mean (Student t) and the 2.5–97.5 % spread of
/// single realizations, of a set of values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (N − 1).
    pub std: f64,
    /// 95 % confidence interval of the mean (Student t), lower and upper bound;
    /// `None` for n = 1 (one value has no interval).
    pub ci95: Option<(f64, f64)>,
    /// 2.5th percentile of the values (where one realization may fall).
    pub p2_5: f64,
    /// 97.5th percentile of the values.
    pub p97_5: f64,
}

impl Spread {
    /// The spread of `values` (non-empty).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let ci95 = (n > 1).then(|| {
            let half = t95(n - 1) * std / (n as f64).sqrt();
            (mean - half, mean + half)
        });
        Spread {
            n,
            mean,
            std,
            ci95,
            p2_5: percentile(values, 2.5),
            p97_5: percentile(values, 97.5),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tail_percentile_is_the_percentile_of_the_whole_series() {
        // A skewed series with ties, read in pieces of several sizes (pieces
        // smaller and larger than the kept tail), against the sort by hand.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in [0usize, 1, 2, 7, 1000, 1001, 20_001, 250_000] {
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    let u = next();
                    // Fourth powers (a force aggregate's skew), rounded: ties.
                    (1e3 * (1.0 + 0.3 * u).powi(4)).round()
                })
                .collect();
            for q in [0.0, 50.0, 95.0, 99.9, 100.0] {
                let mut sorted = v.clone();
                sorted.sort_by(f64::total_cmp);
                let expect = if n == 0 {
                    f64::NAN
                } else {
                    let rank = q / 100.0 * (n - 1) as f64;
                    let lo = rank.floor() as usize;
                    let hi = (lo + 1).min(n - 1);
                    sorted[lo] + (rank - lo as f64) * (sorted[hi] - sorted[lo])
                };
                for piece in [1usize, 97, 5000, 1 << 20] {
                    let mut t = TailPercentile::new(n, q);
                    for c in v.chunks(piece) {
                        t.extend(c);
                    }
                    let got = t.finish();
                    assert!(
                        got.to_bits() == expect.to_bits()
                            && got.to_bits() == percentile(&v, q).to_bits(),
                        "n {n}, q {q}, pieces of {piece}: {got} against {expect}"
                    );
                }
            }
        }
        // A series shorter than announced has no percentile.
        let mut t = TailPercentile::new(10, 95.0);
        t.extend(&[1.0; 9]);
        assert!(t.finish().is_nan());
    }

    #[test]
    fn a_lane_sum_has_the_same_bits_however_its_values_arrive() {
        let v: Vec<f64> = (0..1003)
            .map(|i| 583.0 + (i as f64 * 0.37).sin() * 1e-3)
            .collect();
        let mut whole = LaneSum::default();
        whole.extend(&v);
        for piece in [1, 3, 7, 8, 9, 64, 500] {
            let mut s = LaneSum::default();
            for c in v.chunks(piece) {
                s.extend(c);
            }
            assert_eq!(
                s.total().to_bits(),
                whole.total().to_bits(),
                "pieces of {piece}"
            );
        }
        // Reading a second series in the same pass changes neither sum's bits.
        let mut out: Vec<f64> = v.iter().map(|x| x * 0.5).collect();
        let updated: Vec<f64> = out.iter().zip(&v).map(|(o, x)| o + x * x).collect();
        let mut expect_out = LaneSum::default();
        expect_out.extend(&updated);
        let (sv, so) = LaneSum::zip_update(&v, &mut out, |o, x| o + x * x);
        assert_eq!(sv.total().to_bits(), whole.total().to_bits());
        assert_eq!(so.total().to_bits(), expect_out.total().to_bits());
        assert_eq!(out, updated);
        // Exact where every partial sum is: small integers.
        let mut ints = LaneSum::default();
        ints.extend(&(1..=100).map(f64::from).collect::<Vec<_>>());
        assert_eq!(ints.total(), 5050.0);
        // The level of a flat track at 583 m (two passes: the mean of the
        // departures corrects the first) is 583 m to the ulp.
        let level = crate::sim::track_level_m(&vec![583.123; 20_001]);
        assert!((level - 583.123).abs() <= f64::EPSILON * 583.123, "{level}");
    }

    #[test]
    fn percentile_matches_numpy_linear_by_hand() {
        // numpy.percentile([1, 2, 3, 4], 95) = 3 + 0.85·(4 − 3) = 3.85 (rank 0.95·3 = 2.85).
        assert!((percentile(&[4.0, 1.0, 3.0, 2.0], 95.0) - 3.85).abs() < 1e-12);
        // Rank 0.5·4 = 2 exactly: the middle value.
        assert_eq!(percentile(&[5.0, 1.0, 9.0, 3.0, 7.0], 50.0), 5.0);
        assert_eq!(percentile(&[2.0], 95.0), 2.0);
    }

    #[test]
    fn fast_percentile_equals_a_full_sort() {
        // Against the definition on a sorted copy, for skewed and tied data.
        let mut x = 0.123_f64;
        let mut v: Vec<f64> = (0..20_001)
            .map(|i| {
                x = (x * 3.9 * (1.0 - x)).clamp(1e-9, 1.0 - 1e-9);
                if i % 7 == 0 { 0.5 } else { x.powi(3) * 1e18 }
            })
            .collect();
        let mut sorted = v.clone();
        sorted.sort_by(f64::total_cmp);
        for q in [50.0, 80.0, 95.0, 99.0, 100.0] {
            let rank = q / 100.0 * (sorted.len() - 1) as f64;
            let lo = rank.floor() as usize;
            let hi = (lo + 1).min(sorted.len() - 1);
            let expect = sorted[lo] + (rank - lo as f64) * (sorted[hi] - sorted[lo]);
            assert_eq!(percentile_in_place(&mut v, q), expect, "q = {q}");
        }
    }

    #[test]
    fn t_quantiles_match_tables() {
        // Standard t tables: t_{0.975}(1) = 12.706, (9) = 2.262, (30) = 2.042.
        assert!((t95(1) - 12.706).abs() < 1e-3);
        assert!((t95(9) - 2.262).abs() < 1e-3);
        assert!((t95(30) - 2.042).abs() < 1e-3);
    }
}
