//! The in-contact step of a vehicle that is its own mirror image left to right, as
//! two products of half the size.
//!
//! Nothing in a vehicle file differs between the sides but a unit's lateral
//! offset `E_u`, which enters only the constant forces (MODEL.md 3.4), so the
//! linear system commutes with the mirror `S` that keeps `z`, `φ` and reverses
//! `θ`, `y` and the lateral lags, and swaps the left and right wheels and tyres.
//! In the mirror's own coordinates (what it keeps, and the half-sums and
//! half-differences of left and right) the step matrix `G` falls into two blocks:
//! bounce and pitch driven by `r_L + r_R`, and roll and lateral motion driven by
//! `r_L − r_R`. Crossfall and eccentricity enter only through the constant column,
//! which feeds both. Two blocks of about half the rows and columns are about half
//! the work of one product (a step of `tractor-semitrailer-3s3`: 48 × 79 against
//! 20 × 37 and 24 × 43).
//!
//! The blocks are taken from the dense `G` itself, and the step is used only when
//! the parts between the blocks are round-off (≤ 1e-10 of each row's largest
//! entry); otherwise the dense product stays. So the split is exact up to
//! rounding for any vehicle, and is checked, not assumed.

use super::discrete::{
    Aligned, Kernel, Layout, blocked, matvec_block_rows, pack_block, pick_block_kernel,
};
use super::dynamics::Dynamics;
use super::integrate::copy_short;
use nalgebra::DMatrix;

/// Largest part between the blocks, relative to its row's largest entry, taken as
/// round-off.
const CROSS_TOLERANCE: f64 = 1e-10;

/// Fewest vector multiply–adds (four rows each) the blocks must save per step over
/// the dense product to be used: the cost of splitting the input and joining the
/// output, measured (2026-12-23, Zen 3): a `rigid-6x4` step, which would save 95,
/// ran 12 % slower by the blocks; a `tractor-semitrailer-3s3` step, saving 373,
/// 13 % faster.
const MIN_SAVED_FMAS: usize = 200;

/// Where the mirror's halves lie in a step's input and output.
#[derive(Debug, Clone)]
pub(super) struct Mirror {
    /// Coordinates the mirror keeps: the first `kept` of `n`.
    kept: usize,
    n: usize,
    nx: usize,
    nw: usize,
    /// Tyre pairs (left, right), the right one the left one's mirror image.
    tyres: Vec<(usize, usize)>,
    force_row: usize,
    /// First deflection row, when the step has them.
    deflection_row: Option<usize>,
}

/// One step matrix as its two blocks.
#[derive(Debug, Clone)]
pub(super) struct MirrorStep {
    s: Aligned,
    d: Aligned,
    s_rows: usize,
    d_rows: usize,
    s_cols: usize,
    d_cols: usize,
    ks: Kernel,
    kd: Kernel,
    /// Whether the blocks give the tyre rows too (else only the state rows).
    outputs: bool,
    /// Pairs of kink columns after the base columns.
    kink_pairs: usize,
    /// Whether the blocks are laid out for AVX2 ([`Mirror::apply`] then runs as AVX2
    /// code throughout, the kernels inline).
    avx2: bool,
}

impl MirrorStep {
    /// Whether the blocks save enough over a dense product of `rows` × `cols`
    /// ([`MIN_SAVED_FMAS`]).
    pub(super) fn pays_over(&self, rows: usize, cols: usize) -> bool {
        let fmas = |r: usize, c: usize| r.div_ceil(4) * c;
        let blocks = fmas(self.s_rows, self.s_cols) + fmas(self.d_rows, self.d_cols);
        fmas(rows, cols) >= blocks + MIN_SAVED_FMAS
    }
}

/// A row or column of the mirror's coordinates as a combination of the step's.
type Combo = Vec<(usize, f64)>;

impl Mirror {
    /// The mirror of `d`'s step laid out as `lay`, if the model numbers its kept
    /// coordinates first, has no nonlinear elements (their rates are rows of the
    /// step) and pairs every left wheel's tyres with its right wheel's.
    pub(super) fn new(d: &Dynamics, lay: &Layout) -> Option<Mirror> {
        let kept = d.mirror_kept?;
        if lay.ne > 0 || !lay.nw.is_multiple_of(2) {
            return None;
        }
        let mut tyres = Vec::new();
        for p in 0..lay.nw / 2 {
            let (left, right) = (&d.wheel_tyres[2 * p], &d.wheel_tyres[2 * p + 1]);
            if left.len() != right.len() {
                return None;
            }
            tyres.extend(left.iter().copied().zip(right.iter().copied()));
        }
        if tyres.len() * 2 != lay.nt {
            return None;
        }
        Some(Mirror {
            kept,
            n: lay.n,
            nx: lay.nx,
            nw: lay.nw,
            tyres,
            force_row: lay.force_row(),
            deflection_row: (lay.nd > 0).then(|| lay.deflection_row()),
        })
    }

    /// Buffer length [`Mirror::apply`] needs for a step of `lay` with up to
    /// `kinks` kink columns.
    pub(super) fn buffer_len(&self, lay: &Layout, kinks: usize) -> usize {
        2 * (lay.cols + kinks + lay.rows + 8)
    }

    /// The inputs of each half: `(sum half, difference half)`, each column a
    /// combination of the step's columns (`cols` base columns, then `kinks`).
    fn inputs(&self, cols: usize, kinks: usize) -> (Vec<Combo>, Vec<Combo>) {
        let (k, n, nx, nw) = (self.kept, self.n, self.nx, self.nw);
        let one = |i: usize| vec![(i, 1.0)];
        let mut s: Vec<Combo> = (0..k).chain(n..n + k).map(one).collect();
        let mut d: Vec<Combo> = (k..n).chain(n + k..nx).map(one).collect();
        // The road at the start and the end, wheel pairs (2q, 2q + 1) in a row.
        for q in 0..nw {
            let (l, r) = (nx + 2 * q, nx + 2 * q + 1);
            s.push(vec![(l, 0.5), (r, 0.5)]);
            d.push(vec![(l, 0.5), (r, -0.5)]);
        }
        // The constant column feeds both halves.
        s.push(one(nx + 2 * nw));
        d.push(one(nx + 2 * nw));
        for c in 0..kinks / 2 {
            let (l, r) = (cols + 2 * c, cols + 2 * c + 1);
            s.push(vec![(l, 0.5), (r, 0.5)]);
            d.push(vec![(l, 0.5), (r, -0.5)]);
        }
        (s, d)
    }

    /// The outputs of each half as combinations of the step's rows.
    fn outputs(&self, with_tyres: bool) -> (Vec<Combo>, Vec<Combo>) {
        let (k, n, nx) = (self.kept, self.n, self.nx);
        let one = |i: usize| vec![(i, 1.0)];
        let mut s: Vec<Combo> = (0..k).chain(n..n + k).map(one).collect();
        let mut d: Vec<Combo> = (k..n).chain(n + k..nx).map(one).collect();
        if with_tyres {
            let rows = std::iter::once(self.force_row).chain(self.deflection_row);
            for first in rows {
                for &(l, r) in &self.tyres {
                    s.push(vec![(first + l, 0.5), (first + r, 0.5)]);
                    d.push(vec![(first + l, 0.5), (first + r, -0.5)]);
                }
            }
        }
        (s, d)
    }

    /// The blocks of the step matrix `m` (its first `lay.cols` columns the base
    /// ones, then `kink_wheels.len()`-padded kink columns of the wheels
    /// `kink_wheels`), with the tyre rows when `with_tyres` (else the state rows
    /// only); `None` if the kinks do not come in left/right pairs or the parts
    /// between the blocks are not round-off.
    pub(super) fn step(
        &self,
        m: &DMatrix<f64>,
        lay: &Layout,
        kink_wheels: &[usize],
        with_tyres: bool,
    ) -> Option<MirrorStep> {
        let kinks = m.ncols() - lay.cols;
        let paired = kink_wheels
            .chunks(2)
            .all(|p| p.len() == 2 && p[0].is_multiple_of(2) && p[1] == p[0] + 1);
        if !kinks.is_multiple_of(2) || !paired {
            return None;
        }
        let (in_s, in_d) = self.inputs(lay.cols, kinks);
        let (out_s, out_d) = self.outputs(with_tyres);
        let row_max: Vec<f64> = (0..m.nrows())
            .map(|i| m.row(i).iter().fold(0.0_f64, |a, v| a.max(v.abs())))
            .collect();
        let entry = |row: &Combo, col: &Combo| {
            let mut v = 0.0;
            for &(i, a) in row {
                for &(j, b) in col {
                    v += a * b * m[(i, j)];
                }
            }
            v
        };
        let scale = |row: &Combo| row.iter().fold(0.0_f64, |a, &(i, _)| a.max(row_max[i]));
        let constant = lay.nx + 2 * lay.nw;
        let is_constant = |col: &Combo| col.len() == 1 && col[0].0 == constant;
        // Inputs of one half must not reach the other's outputs (but the constant).
        for (rows, cols) in [(&out_d, &in_s), (&out_s, &in_d)] {
            for row in rows {
                let tol = CROSS_TOLERANCE * scale(row);
                for col in cols.iter().filter(|c| !is_constant(c)) {
                    if entry(row, col).abs() > tol {
                        return None;
                    }
                }
            }
        }
        let block = |rows: &[Combo], cols: &[Combo]| {
            let padded = rows.len().div_ceil(4) * 4;
            let b = DMatrix::from_fn(padded, cols.len(), |i, j| {
                rows.get(i).map_or(0.0, |r| entry(r, &cols[j]))
            });
            (pack_block(&b, padded), padded)
        };
        let (s, s_rows) = block(&out_s, &in_s);
        let (d, d_rows) = block(&out_d, &in_d);
        Some(MirrorStep {
            s,
            d,
            s_rows,
            d_rows,
            s_cols: in_s.len(),
            d_cols: in_d.len(),
            ks: pick_block_kernel(s_rows),
            kd: pick_block_kernel(d_rows),
            outputs: with_tyres,
            kink_pairs: kinks / 2,
            avx2: blocked(),
        })
    }

    /// `out = G·z` by the blocks of `st`: the state rows, and the tyre rows when the
    /// blocks have them. `buf` holds the halves' inputs and outputs
    /// ([`Mirror::buffer_len`]).
    #[inline(always)]
    pub(super) fn apply(&self, st: &MirrorStep, z: &[f64], out: &mut [f64], buf: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if st.avx2 {
            // SAFETY: `avx2` is set only where this CPU has AVX2 and FMA (`blocked`).
            unsafe { self.apply_avx2(st, z, out, buf) };
            return;
        }
        self.apply_by::<ByPointer>(st, z, out, buf);
    }

    /// [`Mirror::apply`] compiled for AVX2, with its kernels inline.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    fn apply_avx2(&self, st: &MirrorStep, z: &[f64], out: &mut [f64], buf: &mut [f64]) {
        self.apply_by::<Inline>(st, z, out, buf);
    }

    /// [`Mirror::apply`] with the halves' products by `P`.
    #[inline(always)]
    fn apply_by<P: Product>(&self, st: &MirrorStep, z: &[f64], out: &mut [f64], buf: &mut [f64]) {
        let (k, n, nx, nw) = (self.kept, self.n, self.nx, self.nw);
        let (zs, rest) = buf.split_at_mut(st.s_cols);
        let (zd, rest) = rest.split_at_mut(st.d_cols);
        let (ys, rest) = rest.split_at_mut(st.s_rows);
        let yd = &mut rest[..st.d_rows];
        // The state: what the mirror keeps, then what it reverses.
        let (ns, nd) = (2 * k, nx - 2 * k);
        copy_short(&mut zs[..k], &z[..k]);
        copy_short(&mut zs[k..ns], &z[n..n + k]);
        copy_short(&mut zd[..n - k], &z[k..n]);
        copy_short(&mut zd[n - k..nd], &z[n + k..nx]);
        // The road's sums and differences (r₀ and r₁ together: wheel pairs in a row),
        // the constant and the kinks'.
        for (q, lr) in z[nx..nx + 2 * nw].chunks_exact(2).enumerate() {
            zs[ns + q] = lr[0] + lr[1];
            zd[nd + q] = lr[0] - lr[1];
        }
        let one = nx + 2 * nw;
        zs[ns + nw] = z[one];
        zd[nd + nw] = z[one];
        let kz = &z[one + 1..];
        for c in 0..st.kink_pairs {
            zs[ns + nw + 1 + c] = kz[2 * c] + kz[2 * c + 1];
            zd[nd + nw + 1 + c] = kz[2 * c] - kz[2 * c + 1];
        }
        P::product(st.ks, &st.s, st.s_rows, zs, ys);
        P::product(st.kd, &st.d, st.d_rows, zd, yd);
        copy_short(&mut out[..k], &ys[..k]);
        copy_short(&mut out[n..n + k], &ys[k..ns]);
        copy_short(&mut out[k..n], &yd[..n - k]);
        copy_short(&mut out[n + k..nx], &yd[n - k..nd]);
        if st.outputs {
            let rows = std::iter::once(self.force_row).chain(self.deflection_row);
            let nt2 = self.tyres.len();
            for (part, first) in rows.enumerate() {
                let (hs, hd) = (&ys[ns + part * nt2..], &yd[nd + part * nt2..]);
                for (i, &(l, r)) in self.tyres.iter().enumerate() {
                    out[first + l] = hs[i] + hd[i];
                    out[first + r] = hs[i] - hd[i];
                }
            }
        }
    }
}

impl Mirror {
    /// The coordinates the mirror keeps (the first of the model's).
    pub(super) fn kept(&self) -> usize {
        self.kept
    }

    /// The inputs of a step after the state, in the halves' coordinates, as
    /// [`Mirror::apply`] builds them from `z` (the same sums and differences): the
    /// road `r0`, `r1` under the wheels at the step's ends, the constant, and the
    /// first `2·st.kink_pairs` kink heights of `kinks`. `zs`, `zd` are the halves'
    /// whole inputs; their state parts are left alone.
    #[inline(always)]
    pub(super) fn fill_inputs(
        &self,
        st: &MirrorStep,
        r0: &[f64],
        r1: &[f64],
        kinks: &[f64],
        zs: &mut [f64],
        zd: &mut [f64],
    ) {
        let (ns, nd, nw) = (2 * self.kept, self.nx - 2 * self.kept, self.nw);
        let kp = st.kink_pairs;
        // (Zipped slices: no index to check per value.)
        let (s, d) = (&mut zs[ns..ns + nw + 1 + kp], &mut zd[nd..nd + nw + 1 + kp]);
        let (s_road, s_rest) = s.split_at_mut(nw);
        let (d_road, d_rest) = d.split_at_mut(nw);
        let pairs = r0.chunks_exact(2).chain(r1.chunks_exact(2));
        for ((s, d), lr) in s_road.iter_mut().zip(d_road.iter_mut()).zip(pairs) {
            *s = lr[0] + lr[1];
            *d = lr[0] - lr[1];
        }
        s_rest[0] = 1.0;
        d_rest[0] = 1.0;
        let pairs = kinks[..2 * kp].chunks_exact(2);
        for ((s, d), lr) in s_rest[1..]
            .iter_mut()
            .zip(d_rest[1..].iter_mut())
            .zip(pairs)
        {
            *s = lr[0] + lr[1];
            *d = lr[0] - lr[1];
        }
    }

    /// The halves' products on inputs already in their coordinates
    /// ([`Mirror::fill_inputs`]; the state parts the previous products' outputs):
    /// `ys = S·zs`, `yd = D·zd`, the same operations as [`Mirror::apply`]'s.
    #[inline(always)]
    pub(super) fn apply_halves(
        &self,
        st: &MirrorStep,
        zs: &[f64],
        zd: &[f64],
        ys: &mut [f64],
        yd: &mut [f64],
    ) {
        #[cfg(target_arch = "x86_64")]
        if st.avx2 {
            // SAFETY: `avx2` is set only where this CPU has AVX2 and FMA (`blocked`).
            unsafe { halves_avx2(st, zs, zd, ys, yd) };
            return;
        }
        halves_by::<ByPointer>(st, zs, zd, ys, yd);
    }

    /// Columns of each half's input, and rows of its output.
    pub(super) fn half_sizes(st: &MirrorStep) -> [(usize, usize); 2] {
        [(st.s_cols, st.s_rows), (st.d_cols, st.d_rows)]
    }

    /// Whether the blocks give the tyre rows too.
    pub(super) fn has_outputs(st: &MirrorStep) -> bool {
        st.outputs
    }
}

/// [`Mirror::apply_halves`] compiled for AVX2, its kernels inline.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
fn halves_avx2(st: &MirrorStep, zs: &[f64], zd: &[f64], ys: &mut [f64], yd: &mut [f64]) {
    halves_by::<Inline>(st, zs, zd, ys, yd)
}

#[inline(always)]
fn halves_by<P: Product>(st: &MirrorStep, zs: &[f64], zd: &[f64], ys: &mut [f64], yd: &mut [f64]) {
    P::product(
        st.ks,
        &st.s,
        st.s_rows,
        &zs[..st.s_cols],
        &mut ys[..st.s_rows],
    );
    P::product(
        st.kd,
        &st.d,
        st.d_rows,
        &zd[..st.d_cols],
        &mut yd[..st.d_rows],
    );
}

/// How a half's product is taken: a trait, not a closure, so that inside
/// [`Mirror::apply_avx2`] the kernel is inline and compiled for AVX2 (a function
/// passed as a closure ran through a shim without FMA: `mul_add` became a call).
trait Product {
    fn product(kernel: Kernel, g: &[f64], rows: usize, z: &[f64], out: &mut [f64]);
}

/// The CPU's kernel through its pointer.
struct ByPointer;

impl Product for ByPointer {
    #[inline(always)]
    fn product(kernel: Kernel, g: &[f64], rows: usize, z: &[f64], out: &mut [f64]) {
        kernel(g, rows, z, out, &mut [])
    }
}

/// The AVX2 layout's kernel, inline.
struct Inline;

impl Product for Inline {
    #[inline(always)]
    fn product(_: Kernel, g: &[f64], rows: usize, z: &[f64], out: &mut [f64]) {
        matvec_block_rows(g, rows, z, out)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::discrete::{Discrete, unpack};
    use super::super::{Dynamics, Simulator};
    use super::*;
    use crate::vehicle::{Model, Vehicle};

    fn preset(name: &str) -> Vehicle {
        let path = format!("{}/../../vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// The presets without friction (a friction element's rate is a row of the
    /// step, which the mirror does not split).
    pub(in crate::sim) fn linear_presets() -> Vec<Vehicle> {
        let mut six = preset("rigid-6x4");
        for a in &mut six.units[0].axles {
            a.friction_n = 0.0;
        }
        let mut damped = preset("paper-4x2");
        for a in &mut damped.units[0].axles {
            a.tyre_damping_n_s_per_m = 2000.0;
        }
        vec![
            preset("paper-4x2"),
            damped,
            six,
            preset("tractor-semitrailer-3s3"),
            preset("b-double"),
        ]
    }

    /// `out = m·z` by the halves against the dense product, on the rows the
    /// halves give.
    fn check(mirror: &Mirror, m: &DMatrix<f64>, lay: &Layout, wheels: &[usize], tyres: bool) {
        let st = mirror.step(m, lay, wheels, tyres).expect("the step splits");
        let z: Vec<f64> = (0..m.ncols())
            .map(|j| (j as f64 * 0.913).sin() * 10f64.powi(j as i32 % 3 - 1))
            .collect();
        let dense = m * nalgebra::DVector::from_column_slice(&z);
        let mut out = vec![f64::NAN; m.nrows()];
        let mut buf = vec![0.0; mirror.buffer_len(lay, lay.nw)];
        mirror.apply(&st, &z, &mut out, &mut buf);
        let rows = if tyres {
            lay.nx + lay.nt + lay.nd
        } else {
            lay.nx
        };
        for i in 0..rows {
            let scale: f64 = (0..m.ncols()).map(|j| (m[(i, j)] * z[j]).abs()).sum();
            assert!(
                (out[i] - dense[i]).abs() <= 1e-13 * scale.max(1e-300),
                "row {i}: {} vs {}",
                out[i],
                dense[i]
            );
        }
    }

    #[test]
    fn the_halves_give_the_dense_step_for_every_preset() {
        for v in linear_presets() {
            // Crossfall makes the constant column asymmetric: it feeds both halves.
            let model = Model::new(&v, 3.0).unwrap();
            let sim = Simulator::new(&model, 80.0, 0.05).unwrap();
            let (d, disc) = (&sim.dynamics, &sim.discrete);
            let lay = disc.layout;
            let mirror = Mirror::new(d, &lay).expect("every preset is its own mirror image");
            let m = unpack(&disc.g, lay.rows, lay.cols);
            for tyres in [false, true] {
                check(&mirror, &m, &lay, &[], tyres);
            }
            // The phases of a road whose samples the axles do not sit on.
            if let Some(plan) = sim.kink_plan(0.15) {
                for phase in &plan.phases {
                    let g = unpack(&phase.g, lay.rows, phase.cols);
                    check(&mirror, &g, &lay, &phase.wheels, !disc.split);
                }
            }
        }
    }

    #[test]
    fn an_asymmetric_step_stays_dense() {
        let model = Model::new(&preset("tractor-semitrailer-3s3"), 2.0).unwrap();
        let d = Dynamics::new(&model, 22.0).unwrap();
        let disc = Discrete::new(&d, 0.05 / 22.0);
        let lay = disc.layout;
        let mirror = Mirror::new(&d, &lay).unwrap();
        let m = unpack(&disc.g, lay.rows, lay.cols);
        assert!(mirror.step(&m, &lay, &[], false).is_some());
        // The first wheel's road reaching the first coordinate's rate alone (a
        // left-only coupling), at a thousandth of that row's largest entry.
        let n = lay.n;
        let mut bent = m.clone();
        let row_max = m.row(n).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        bent[(n, lay.nx)] += 1e-3 * row_max;
        assert!(mirror.step(&bent, &lay, &[], false).is_none());
        // Kinks not in left/right pairs.
        assert!(mirror.step(&m, &lay, &[0, 2], false).is_none());
        // The large layouts take the halves; the 4x2, where they would not pay, not.
        assert!(disc.mirror_step.is_some());
        let small = Simulator::new(&Model::new(&preset("paper-4x2"), 2.0).unwrap(), 80.0, 0.05);
        assert!(small.unwrap().discrete.mirror_step.is_none());
    }
}
