//! The exact in-contact step (first-order hold on the road and on the corrections)
//! as one matrix–vector product, and its SIMD kernels, bit-identical to the baseline.

use super::dynamics::Dynamics;
use super::mirror::{Mirror, MirrorStep};
use nalgebra::{DMatrix, DVector};

/// Where things are in a step's input `z` and output `G·z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Coordinates.
    pub n: usize,
    /// State size.
    pub nx: usize,
    /// Tyres.
    pub nt: usize,
    /// Wheels (road inputs).
    pub nw: usize,
    /// Nonlinear suspension elements.
    pub ne: usize,
    /// Deflection rows: one per tyre if some tyre has damping, else none (then
    /// `δ = P/k_t` exactly, and the step is `nt` rows shorter).
    pub nd: usize,
    /// Output rows, padded to a multiple of 8 (whole SIMD registers):
    /// `[x₁ (nx); P_lin (nt); δ (nt); ė (ne)]`.
    pub rows: usize,
    /// Input columns: `[x₀ (nx); r₀ (nw); r₁ (nw); 1]`.
    pub cols: usize,
    /// The state rows padded to a multiple of 8: the rows the in-contact step
    /// computes by its matrix ([`Discrete::outputs_from_state`] does the rest).
    pub srows: usize,
}

impl Layout {
    fn of(d: &Dynamics) -> Layout {
        let (nx, nt, nw, ne) = (d.nx(), d.n_tyres(), d.n_wheels(), d.elem_law.len());
        let nd = if d.tyre_c.iter().any(|&c| c != 0.0) {
            nt
        } else {
            0
        };
        Layout {
            n: d.n,
            nx,
            nt,
            nw,
            ne,
            nd,
            rows: (nx + nt + nd + ne).div_ceil(8) * 8,
            cols: nx + 2 * nw + 1,
            srows: nx.div_ceil(8) * 8,
        }
    }
    /// First row of the tyres' linear forces.
    pub fn force_row(&self) -> usize {
        self.nx
    }
    /// First row of the tyres' deflections (when [`Layout::nd`] > 0).
    pub fn deflection_row(&self) -> usize {
        self.nx + self.nt
    }
    /// First row of the nonlinear elements' extension rates.
    pub fn rate_row(&self) -> usize {
        self.nx + self.nt + self.nd
    }
    /// Tyre `t`'s deflection at the step's end from the output `out`: its row, or
    /// `P/k_t` when no tyre has damping.
    #[inline]
    pub fn deflection(&self, out: &[f64], t: usize, k_t: f64) -> f64 {
        if self.nd > 0 {
            out[self.deflection_row() + t]
        } else {
            out[self.force_row() + t] / k_t
        }
    }
    /// Number of corrections (tyres, then elements).
    pub fn nu(&self) -> usize {
        self.nt + self.ne
    }
}

/// One tyre's `w = v₀·q[i₀] + v₁·q[i₁]` (a second `v` of 0 when it sees one
/// coordinate), its wheel and `k_t`.
#[derive(Debug, Clone, Copy)]
struct TyreRow {
    i: [usize; 2],
    v: [f64; 2],
    wheel: usize,
    k: f64,
}

impl TyreRow {
    fn all(d: &Dynamics) -> Option<Vec<TyreRow>> {
        (0..d.n_tyres())
            .map(|t| {
                let nz = &d.tyre_nz[t];
                (nz.len() <= 2).then(|| {
                    let at = |k: usize| nz.get(k).copied().unwrap_or((0, 0.0));
                    TyreRow {
                        i: [at(0).0, at(1).0],
                        v: [at(0).1, at(1).1],
                        wheel: d.tyre_wheel[t],
                        k: d.tyre_k[t],
                    }
                })
            })
            .collect()
    }
}

/// Exact discretization for one time step `h_s`.
///
/// One in-contact step is `y = G·[x₀; r₀; r₁; 1]`; corrections `u` held linear over
/// the step (first-order hold) add `H₀·u₀ + H₁·u₁`. Matrices are stored by columns so
/// the product is a sum of independent column updates (it vectorizes).
#[derive(Debug, Clone)]
pub struct Discrete {
    /// Sizes and offsets.
    pub layout: Layout,
    /// `G` as this CPU's kernel reads it ([`pack`]).
    pub(super) g: Aligned,
    /// The state rows of `G` (`srows`, packed): the in-contact step's
    /// matrix. Its output rows are sparse in the state (a tyre sees one axle), so
    /// they are computed from the new state instead of as dense rows (a third of
    /// a semitrailer's step).
    pub(super) gs: Aligned,
    /// The kernel for `srows` rows.
    pub(super) skernel: Kernel,
    /// Whether a step computes only the state rows by the matrix (when that saves
    /// at least two registers' worth of rows: for a 4x2 it saves one, and loading
    /// the state straight after the kernel's wide stores costs more than that).
    pub(super) split: bool,
    /// Each tyre's row in one flat record when no tyre sees more than two
    /// coordinates (an axle's `z` and `θ`: every layout so far), for
    /// [`Discrete::outputs_from_state`]; `None`: the general rows.
    tyre_rows: Option<Vec<TyreRow>>,
    /// `H₀`, `H₁` by columns (`rows` each).
    pub(super) h0: Vec<f64>,
    pub(super) h1: Vec<f64>,
    /// `H₁`'s rows of the nonlinear elements' rates in their own columns, row by
    /// row: the part of `H₁` Newton's method reads (laid out once, not strided
    /// through `H₁` each iteration).
    pub(super) h1_rates: Vec<f64>,
    /// The same for the geometry inputs ([`super::dynamics::GeoInputs`]).
    pub(super) hg1: Vec<f64>,
    /// `[H_g0 | H_g1]` packed, for one kernel call per step.
    pub(super) hg: Aligned,
    /// The matrix–vector kernel for this CPU.
    pub(super) kernel: Kernel,
    /// The vehicle's left/right mirror, and the step as its two blocks
    /// ([`super::mirror`]); `None`: the dense product.
    pub(super) mirror: Option<Mirror>,
    pub(super) mirror_step: Option<MirrorStep>,
    /// The step's state rows as the mirror's halves, for the runs of usual steps
    /// taken by blocks ([`super::blocks`]: no copies between the halves and the
    /// state there, so they pay where the step loop's would not).
    pub(super) block_halves: Option<MirrorStep>,
    /// Time step, s.
    pub h_s: f64,
}

impl Discrete {
    /// Discretize `d` for a time step of `h_s` seconds.
    pub fn new(d: &Dynamics, h_s: f64) -> Discrete {
        let lay = Layout::of(d);
        let sys = d.linear_system();
        // exp([[A, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ0, Γ2], …] with
        // Γ0 = ∫₀ʰ e^{Aτ} dτ and Γ2 = ∫₀ʰ e^{Aτ}(h − τ) dτ = h·Γ1; then for an input v
        // linear over the step, x₁ = Φx₀ + Γ0·B·v₀ + Γ1·B·(v₁ − v₀).
        let n = lay.nx;
        let (phi_m, gam0, gam1) = exponentials(&sys.a, h_s);
        let e0m = &gam0 * &sys.br - &gam1 * &sys.br - &gam0 * &sys.brd / h_s;
        let e1m = &gam1 * &sys.br + &gam0 * &sys.brd / h_s;
        let gv: DVector<f64> = &gam0 * &sys.g;
        let u0m = &gam0 * &sys.bu - &gam1 * &sys.bu;
        let u1m = &gam1 * &sys.bu;
        // State rows: [Φ | E0 | E1 | γ].
        let mut m = DMatrix::<f64>::zeros(lay.rows, lay.cols);
        let nw = lay.nw;
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = phi_m[(i, j)];
            }
            for w in 0..nw {
                m[(i, n + w)] = e0m[(i, w)];
                m[(i, n + nw + w)] = e1m[(i, w)];
            }
            m[(i, n + 2 * nw)] = gv[i];
        }
        let mut h0 = DMatrix::<f64>::zeros(lay.rows, lay.nu());
        let mut h1 = DMatrix::<f64>::zeros(lay.rows, lay.nu());
        h0.rows_mut(0, n).copy_from(&u0m);
        h1.rows_mut(0, n).copy_from(&u1m);
        // The geometry inputs (MODEL.md 7.2), held linear over the step like `u`.
        let ng = sys.bg.ncols();
        let mut hg0 = DMatrix::<f64>::zeros(lay.rows, ng);
        let mut hg1 = DMatrix::<f64>::zeros(lay.rows, ng);
        hg0.rows_mut(0, n)
            .copy_from(&(&gam0 * &sys.bg - &gam1 * &sys.bg));
        hg1.rows_mut(0, n).copy_from(&(&gam1 * &sys.bg));
        // Output rows at the end of the step, from the state rows:
        // P = k_t(r₁ − J q₁) + c_t((r₁ − r₀)/h − J q̇₁), δ = r₁ − J q₁, ė = J_e q̇₁.
        for mat in [&mut m, &mut h0, &mut h1, &mut hg0, &mut hg1] {
            let cols = 0..mat.ncols();
            fill_outputs(d, &lay, mat, cols);
        }
        // The road's direct part of P and δ.
        for w in 0..lay.nw {
            super::kinks::direct_terms(d, &lay, &mut m, w, None, h_s);
        }
        let split = lay.rows >= lay.srows + 16;
        let mirror = Mirror::new(d, &lay);
        let dense_rows = if split { lay.srows } else { lay.rows };
        let mirror_step = mirror
            .as_ref()
            .and_then(|mi| mi.step(&m, &lay, &[], !split))
            .filter(|st| st.pays_over(dense_rows, lay.cols));
        let block_halves = state_halves(mirror.as_ref(), mirror_step.as_ref(), &m, &lay, &[]);
        Discrete {
            mirror,
            mirror_step,
            block_halves,
            layout: lay,
            gs: pack(&m, lay.srows),
            skernel: pick_kernel(lay.srows),
            split,
            tyre_rows: TyreRow::all(d),
            g: pack(&m, lay.rows),
            h0: h0.as_slice().to_vec(),
            h1_rates: (0..lay.ne * lay.ne)
                .map(|i| h1[(lay.rate_row() + i / lay.ne, lay.nt + i % lay.ne)])
                .collect(),
            h1: h1.as_slice().to_vec(),
            hg: pack(
                &DMatrix::from_column_slice(
                    lay.rows,
                    2 * ng,
                    &[hg0.as_slice(), hg1.as_slice()].concat(),
                ),
                lay.rows,
            ),
            hg1: hg1.as_slice().to_vec(),
            kernel: pick_kernel(lay.rows),
            h_s,
        }
    }

    /// The working buffer a step needs ([`super::integrate`]'s `scratch`): the
    /// mirror's halves, with a kink on every wheel at most.
    pub(super) fn scratch_len(&self) -> usize {
        let lay = &self.layout;
        let halves = self
            .mirror
            .as_ref()
            .map_or(0, |m| m.buffer_len(lay, lay.nw));
        lay.rows.max(halves)
    }

    /// The output rows of `out` (tyre forces `P`, deflections `δ`, element rates
    /// `ė`) from its state rows and the step's road (`r₀`, `r₁` per wheel, and where
    /// a wheel's road had a kink: `tau` a fraction of the step, NaN if none, and the
    /// sample's height `kink`), as the step matrix's output rows define them:
    /// `P = k_t(r₁ − w) + c_t(ṙ − ẇ)` with `ṙ` the last road segment's slope,
    /// `δ = r₁ − w`, `ė = J_e q̇`. Each tyre's `w`, `ẇ` go to `motion` (`w` then `ẇ`).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn outputs_from_state(
        &self,
        d: &Dynamics,
        out: &mut [f64],
        r0: &[f64],
        r1: &[f64],
        tau: &[f64],
        kink: &[f64],
        motion: &mut [f64],
    ) {
        let lay = &self.layout;
        let (nt, fr) = (lay.nt, lay.force_row());
        if let Some(rows) = &self.tyre_rows
            && lay.nd == 0
        {
            // No tyre damping (`c_t = 0` everywhere): `P = k_t·δ`.
            let (state, outputs) = out.split_at_mut(fr);
            let (q, qd) = state.split_at(lay.n);
            for (t, r) in rows.iter().enumerate() {
                let w = r.v[0] * q[r.i[0]] + r.v[1] * q[r.i[1]];
                let wd = r.v[0] * qd[r.i[0]] + r.v[1] * qd[r.i[1]];
                motion[t] = w;
                motion[nt + t] = wd;
                outputs[t] = r.k * (r1[r.wheel] - w);
            }
        } else {
            for t in 0..nt {
                let (w, wd) = d.tyre_motion(t, out);
                motion[t] = w;
                motion[nt + t] = wd;
                let wheel = d.tyre_wheel[t];
                let delta = r1[wheel] - w;
                let (k, c) = (d.tyre_k[t], d.tyre_c[t]);
                out[fr + t] = if c == 0.0 {
                    k * delta
                } else {
                    let rd = if tau[wheel].is_nan() {
                        (r1[wheel] - r0[wheel]) / self.h_s
                    } else {
                        (r1[wheel] - kink[wheel]) / ((1.0 - tau[wheel]) * self.h_s)
                    };
                    k * delta + c * (rd - wd)
                };
                if lay.nd > 0 {
                    out[lay.deflection_row() + t] = delta;
                }
            }
        }
        let (state, rates) = out.split_at_mut(lay.rate_row());
        Discrete::elem_rates(d, state, &mut rates[..lay.ne]);
    }

    /// Each nonlinear element's rate `ė = J_e q̇` from the state `x` into `rate`.
    #[inline]
    pub(super) fn elem_rates(d: &Dynamics, x: &[f64], rate: &mut [f64]) {
        let n = d.n;
        for (r, jac) in rate.iter_mut().zip(&d.elem_jac) {
            let mut sum = 0.0;
            for q in 0..n {
                sum += jac[q] * x[n + q];
            }
            *r = sum;
        }
    }

    /// Each undamped tyre's force `P = k_t·(r₁ − w)` from the state `x` and the
    /// road `r1` at the step's end, into `force`, as
    /// [`Discrete::outputs_from_state`] has it (the flat tyre rows).
    #[inline]
    pub(super) fn undamped_tyre_forces(&self, x: &[f64], r1: &[f64], force: &mut [f64]) {
        let rows = self.tyre_rows.as_ref().expect("flat tyre rows");
        let q = &x[..self.layout.n];
        for (f, r) in force.iter_mut().zip(rows) {
            let w = r.v[0] * q[r.i[0]] + r.v[1] * q[r.i[1]];
            *f = r.k * (r1[r.wheel] - w);
        }
    }

    /// Whether each tyre's row is in the flat form [`Discrete::outputs_from_state`]
    /// reads (no tyre sees more than two coordinates).
    pub(super) fn has_tyre_rows(&self) -> bool {
        self.tyre_rows.is_some()
    }

    /// Each tyre's flat row `(i, v)`: `w = v₀·q[i₀] + v₁·q[i₁]`, if every tyre has one.
    pub(super) fn tyre_rows_flat(&self) -> Option<Vec<([usize; 2], [f64; 2])>> {
        let rows = self.tyre_rows.as_ref()?;
        Some(rows.iter().map(|r| (r.i, r.v)).collect())
    }

    /// `out += H·u` over the columns `cols` of `H` (one of [`Discrete::h0`], [`Discrete::h1`]).
    #[inline]
    pub(super) fn add_correction(
        h: &[f64],
        rows: usize,
        cols: &[usize],
        u: &[f64],
        out: &mut [f64],
    ) {
        for &c in cols {
            let uc = u[c];
            if uc == 0.0 {
                continue;
            }
            let col = &h[c * rows..(c + 1) * rows];
            for (o, v) in out.iter_mut().zip(col) {
                *o += v * uc;
            }
        }
    }
}

/// `f64`s starting on a 64-byte boundary: a step matrix whose columns are whole
/// cache lines (rows are a multiple of 8), so the wide kernels' loads never straddle
/// two lines.
#[derive(Debug, Clone)]
pub(super) struct Aligned {
    blocks: Vec<Block>,
    len: usize,
}

#[repr(C, align(64))]
#[derive(Debug, Clone, Copy)]
struct Block([f64; 8]);

impl Aligned {
    pub(super) fn from_slice(values: &[f64]) -> Aligned {
        let mut blocks = vec![Block([0.0; 8]); values.len().div_ceil(8)];
        for (i, v) in values.iter().enumerate() {
            blocks[i / 8].0[i % 8] = *v;
        }
        Aligned {
            blocks,
            len: values.len(),
        }
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        // SAFETY: `Block` is `repr(C)` around `[f64; 8]` with no padding (64 bytes,
        // align 64), so the blocks are `8 × blocks.len() ≥ len` contiguous `f64`s.
        unsafe { std::slice::from_raw_parts(self.blocks.as_ptr().cast::<f64>(), self.len) }
    }
}

/// `(Φ, Γ0, Γ1)` of `ẋ = A·x + input` over `h_s`: `exp([[A, I, 0], [0, 0, I], [0, 0,
/// 0]]·h) = [[Φ, Γ0, Γ2], …]` with `Γ0 = ∫₀ʰ e^{Aτ} dτ`, `Γ1 = Γ2/h`, so that an input
/// `B·v` linear over the step gives `x₁ = Φx₀ + Γ0·B·v₀ + Γ1·B·(v₁ − v₀)`.
pub(super) fn exponentials(
    a: &DMatrix<f64>,
    h_s: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut big = DMatrix::<f64>::zeros(3 * n, 3 * n);
    for i in 0..n {
        for j in 0..n {
            big[(i, j)] = a[(i, j)] * h_s;
        }
        big[(i, n + i)] = h_s;
        big[(n + i, 2 * n + i)] = h_s;
    }
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, n)).into_owned(),
        e.view((0, 2 * n), (n, n)).into_owned() / h_s,
    )
}

/// The output rows of columns `cols` of a step matrix from its state rows (the
/// road's direct terms are the caller's): `P = −k_t·J·q₁ − c_t·J·q̇₁`, `δ = −J·q₁`,
/// `ė = J_e·q̇₁`.
pub(super) fn fill_outputs(
    d: &Dynamics,
    lay: &Layout,
    mat: &mut DMatrix<f64>,
    cols: std::ops::Range<usize>,
) {
    let (n, nq) = (lay.nx, lay.n);
    let state = mat.rows(0, n).into_owned();
    for t in 0..lay.nt {
        let jac = &d.tyre_jac[t];
        let (kt, ct) = (d.tyre_k[t], d.tyre_c[t]);
        for j in cols.clone() {
            let mut w = 0.0;
            let mut wd = 0.0;
            for q in 0..nq {
                w += jac[q] * state[(q, j)];
                wd += jac[q] * state[(nq + q, j)];
            }
            mat[(lay.force_row() + t, j)] = -kt * w - ct * wd;
            if lay.nd > 0 {
                mat[(lay.deflection_row() + t, j)] = -w;
            }
        }
    }
    for (el, jac) in d.elem_jac.iter().enumerate() {
        for j in cols.clone() {
            let mut wd = 0.0;
            for q in 0..nq {
                wd += jac[q] * state[(nq + q, j)];
            }
            mat[(lay.rate_row() + el, j)] = wd;
        }
    }
}

/// The state rows of `m` (a step of `lay` with kinks at `kink_wheels`) as the
/// mirror's halves: `used`'s, if it gives the state rows only (the same blocks, so
/// the same bits), else made anew; `None` without a mirror, if the step does not
/// split, or where blocks are not taken (damped tyres, nonlinear elements).
pub(super) fn state_halves(
    mirror: Option<&Mirror>,
    used: Option<&MirrorStep>,
    m: &DMatrix<f64>,
    lay: &Layout,
    kink_wheels: &[usize],
) -> Option<MirrorStep> {
    // (Blocks take no step with damped tyres or nonlinear elements: none made.)
    if lay.ne > 0 || lay.nd > 0 {
        return None;
    }
    match used {
        Some(st) if !Mirror::has_outputs(st) => Some(st.clone()),
        _ => mirror?.step(m, lay, kink_wheels, false),
    }
}

/// `out = G·z`, column by column, as fused multiply–adds (`mul_add`: one rounding
/// each, the same on every machine) into four accumulators, column `j` into
/// accumulator `j mod 4` (four independent chains: a chain of dependent FMAs
/// would wait on each one), summed `(a0 + a1) + (a2 + a3)` at the end. Every lane
/// does the same operations in the same order whatever the vector width, so the
/// wide variants give bit-identical results to the baseline one. Measured against
/// separate multiplications and additions in two chains: a 1 km run 9 % faster
/// (`paper-4x2`) and 10 % (`tractor-semitrailer-3s3`). On a CPU without FMA
/// (before 2013) `mul_add` is a library call: right, but slow.
#[inline(always)]
fn matvec_generic(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], _: &mut [f64]) {
    let cols = z.len();
    for r0 in (0..rows).step_by(8) {
        let w = (rows - r0).min(8);
        let mut acc = [[0.0f64; 8]; 4];
        for (j, &zj) in z.iter().enumerate().take(cols) {
            let c = &g[j * rows + r0..j * rows + r0 + w];
            let a = &mut acc[j % 4];
            for i in 0..w {
                a[i] = c[i].mul_add(zj, a[i]);
            }
        }
        for i in 0..w {
            out[r0 + i] = (acc[0][i] + acc[1][i]) + (acc[2][i] + acc[3][i]);
        }
    }
}

/// [`matvec_generic`] for a row count known at compile time (the common sizes), so the
/// accumulators live in registers and the inner loop is unrolled; the same operations
/// in the same order, so the same bits.
#[inline(always)]
fn matvec_fixed<const R: usize>(g: &[f64], z: &[f64], out: &mut [f64]) {
    let mut acc = [[0.0f64; R]; 4];
    let g = &g[..R * z.len()];
    let mut quads = g.chunks_exact(4 * R);
    let mut zs = z.chunks_exact(4);
    for (quad, zz) in quads.by_ref().zip(zs.by_ref()) {
        for s in 0..4 {
            let c: &[f64; R] = quad[s * R..(s + 1) * R].try_into().expect("R rows");
            let zv = zz[s];
            for i in 0..R {
                acc[s][i] = c[i].mul_add(zv, acc[s][i]);
            }
        }
    }
    let rest = quads.remainder();
    for (s, &zv) in zs.remainder().iter().enumerate() {
        let c: &[f64; R] = rest[s * R..(s + 1) * R].try_into().expect("R rows");
        for i in 0..R {
            acc[s][i] = c[i].mul_add(zv, acc[s][i]);
        }
    }
    // Whole-array stores (a slice would be stored element by element).
    let out: &mut [f64; R] = (&mut out[..R]).try_into().expect("R rows");
    for i in 0..R {
        out[i] = (acc[0][i] + acc[1][i]) + (acc[2][i] + acc[3][i]);
    }
}

/// Rows per block of the AVX2 layout ([`pack`]): blocks of 24 rows
/// ([`matvec_pairs`]), the rest in blocks of eight ([`matvec_fixed`]).
const BLOCK_ROWS: usize = 24;

/// [`matvec_pairs`] on each whole block of [`BLOCK_ROWS`] rows of `G` (`rows`
/// rows by `g.len() / rows` columns, packed in blocks, each by columns); returns
/// the rows after them, of `G` and of `out`, and the columns.
#[inline(always)]
fn wide_blocks<'g, 'o>(
    g: &'g [f64],
    rows: usize,
    z: &[f64],
    out: &'o mut [f64],
) -> (&'g [f64], &'o mut [f64], usize) {
    // The matrix's columns: `z`'s, unless `z` is a prefix of them. (Checked by a
    // multiplication first: a division by a number known only at run time took
    // 20–40 cycles per product, a fifth of a 4x2's step.)
    let cols = if g.len() == rows * z.len() {
        z.len()
    } else {
        g.len() / rows
    };
    let blocks = rows / BLOCK_ROWS;
    let wide = blocks * BLOCK_ROWS;
    let (g_wide, g_rest) = g.split_at(wide * cols);
    let (out_wide, out_rest) = out[..rows].split_at_mut(wide);
    let size = BLOCK_ROWS * cols;
    for i in 0..blocks {
        let o = &mut out_wide[i * BLOCK_ROWS..(i + 1) * BLOCK_ROWS];
        matvec_pairs::<BLOCK_ROWS>(&g_wide[i * size..(i + 1) * size], z, o);
    }
    (g_rest, out_rest, cols)
}

/// `out = G·z` for `G` packed in blocks ([`pack`]): [`matvec_pairs`] on each block
/// of [`BLOCK_ROWS`], [`matvec_fixed`] on each block of eight after them. With
/// AVX2's sixteen 4-wide registers, a block's accumulators stay in registers where
/// a 48-row column would spill, and each block's columns lie one after another, so
/// the matrix is read straight through. The same operations in the same order for
/// every row, so the same bits.
#[inline(always)]
fn matvec_blocks(g: &[f64], rows: usize, z: &[f64], out: &mut [f64]) {
    let (g_rest, out_rest, cols) = wide_blocks(g, rows, z, out);
    let size = 8 * cols;
    for (i, o) in out_rest.chunks_exact_mut(8).enumerate() {
        matvec_fixed::<8>(&g_rest[i * size..(i + 1) * size], z, o);
    }
}

/// `out = G·z` for a `G` of `R` rows by columns (`R` ≤ 24: three registers' rows
/// fit), all rows at once: the columns of accumulators 0 and 1 in one pass, then
/// those of 2 and 3, so each `z` is broadcast once instead of once per block of
/// eight rows (a fifth of the loads). The same operations in the same order for
/// every row as [`matvec_generic`], so the same bits.
#[inline(always)]
fn matvec_pairs<const R: usize>(g: &[f64], z: &[f64], out: &mut [f64]) {
    let first = pair_pass::<R>(g, z, 0);
    let second = pair_pass::<R>(g, z, 2);
    let out: &mut [f64; R] = (&mut out[..R]).try_into().expect("R rows");
    for i in 0..R {
        out[i] = first[i] + second[i];
    }
}

/// Accumulators `from` and `from + 1` of [`matvec_pairs`], added.
#[inline(always)]
fn pair_pass<const R: usize>(g: &[f64], z: &[f64], from: usize) -> [f64; R] {
    let cols = z.len();
    let mut a = [[0.0f64; R]; 2];
    let mut j = from;
    while j < cols {
        for s in 0..2 {
            if j + s < cols {
                let c: &[f64; R] = g[(j + s) * R..(j + s + 1) * R].try_into().expect("R rows");
                let zj = z[j + s];
                for i in 0..R {
                    a[s][i] = c[i].mul_add(zj, a[s][i]);
                }
            }
        }
        j += 4;
    }
    let mut sum = [0.0f64; R];
    for i in 0..R {
        sum[i] = a[0][i] + a[1][i];
    }
    sum
}

/// `out = G·z` for `G` of `rows` rows (a multiple of 4) packed by [`pack_block`]:
/// [`matvec_pairs`] on each block of [`BLOCK_ROWS`], then the rows left in one
/// block. The same operations in the same order for every row, so the same bits.
#[inline(always)]
pub(super) fn matvec_block_rows(g: &[f64], rows: usize, z: &[f64], out: &mut [f64]) {
    let (g_rest, out_rest, _) = wide_blocks(g, rows, z, out);
    // Up to three registers' rows, all four accumulators in one pass (they fit in
    // registers; a small block's product is mostly its loop); more, in pairs.
    match out_rest.len() {
        0 => {}
        4 => matvec_fixed::<4>(g_rest, z, out_rest),
        8 => matvec_fixed::<8>(g_rest, z, out_rest),
        12 => matvec_fixed::<12>(g_rest, z, out_rest),
        16 => matvec_pairs::<16>(g_rest, z, out_rest),
        20 => matvec_pairs::<20>(g_rest, z, out_rest),
        rest => matvec_generic(g_rest, rest, z, out_rest, &mut []),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn matvec_avx_block_rows(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], _: &mut [f64]) {
    matvec_block_rows(g, rows, z, out)
}

/// The widest kernel this CPU runs for a matrix of `rows` rows (a multiple of 4)
/// laid out by [`pack_block`] (the halves of a mirror-symmetric step).
pub(super) fn pick_block_kernel(rows: usize) -> Kernel {
    // SAFETY (of the AVX2 kernel): `pick_for` returns it only where AVX2 and FMA
    // were detected on this CPU.
    #[cfg(target_arch = "x86_64")]
    let avx2: Option<Kernel> =
        Some(|g, r, z, o, s| unsafe { matvec_avx_block_rows(g, r, z, o, s) });
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = None;
    pick_for(rows, avx2)
}

/// `m` (`rows` rows, a multiple of 4; zeros below its own) as
/// [`pick_block_kernel`]'s kernel reads it: for AVX2 in blocks of [`BLOCK_ROWS`]
/// and one block of the rest, each by columns; else by columns.
pub(super) fn pack_block(m: &DMatrix<f64>, rows: usize) -> Aligned {
    pack_block_as(m, rows, blocked())
}

/// [`pack_block`] in blocks of rows or by columns.
fn pack_block_as(m: &DMatrix<f64>, rows: usize, blocks: bool) -> Aligned {
    assert_eq!(rows % 4, 0, "block rows come in whole AVX2 registers");
    let cols = m.ncols();
    let wide = rows / BLOCK_ROWS * BLOCK_ROWS;
    let at = |i: usize, j: usize| {
        if !blocks {
            j * rows + i
        } else if i < wide {
            (i / BLOCK_ROWS) * cols * BLOCK_ROWS + j * BLOCK_ROWS + i % BLOCK_ROWS
        } else {
            wide * cols + j * (rows - wide) + (i - wide)
        }
    };
    let mut v = vec![0.0; rows * cols];
    for j in 0..cols {
        for i in 0..rows.min(m.nrows()) {
            v[at(i, j)] = m[(i, j)];
        }
    }
    Aligned::from_slice(&v)
}

pub(super) type Kernel = fn(&[f64], usize, &[f64], &mut [f64], &mut [f64]);

fn matvec_baseline(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    matvec_generic(g, rows, z, out, odd)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn matvec_avx(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], _: &mut [f64]) {
    matvec_blocks(g, rows, z, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_avx512(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    matvec_generic(g, rows, z, out, odd)
}

/// Fixed-size kernels, baseline / AVX-512, for each row count in `$r` (AVX2 takes
/// [`matvec_blocks`] for every row count).
macro_rules! fixed_kernels {
    ($($r:literal),*) => {
        /// The fixed-size kernel for `rows` on this CPU, if there is one.
        fn fixed_kernel(rows: usize, wide: Option<&'static str>) -> Option<Kernel> {
            match (rows, wide) {
                $(
                    #[cfg(target_arch = "x86_64")]
                    ($r, Some("avx512f")) => {
                        #[target_feature(enable = "avx512f")]
                        fn k(g: &[f64], _: usize, z: &[f64], o: &mut [f64], _: &mut [f64]) {
                            matvec_fixed::<$r>(g, z, o)
                        }
                        // SAFETY: only picked when the feature was detected on this CPU.
                        Some(|g, r, z, o, s| unsafe { k(g, r, z, o, s) })
                    }
                    ($r, _) => Some(|g, _, z, o, _| matvec_fixed::<$r>(g, z, o)),
                )*
                _ => None,
            }
        }
    };
}
fixed_kernels!(
    8, 16, 24, 32, 40, 48, 56, 64, 72, 80, 88, 96, 104, 112, 120, 128
);

/// The widest kernel family this CPU runs: `"avx512f"`, `"avx2"` (with FMA) or
/// none (detected once; `ROADWEAR_BASELINE_SIMD` forces none).
fn wide() -> Option<&'static str> {
    static WIDE: std::sync::OnceLock<Option<&'static str>> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if std::env::var_os("ROADWEAR_BASELINE_SIMD").is_none() {
                if std::arch::is_x86_feature_detected!("avx512f") {
                    return Some("avx512f");
                } else if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    return Some("avx2");
                }
            }
        }
        None
    })
}

/// Whether this CPU's kernel takes its matrices in blocks of rows
/// ([`matvec_blocks`]) rather than by whole columns (AVX2 with FMA).
pub(super) fn blocked() -> bool {
    wide() == Some("avx2")
}

/// The first `rows` rows of `m` (zeros below its own rows; `rows` a multiple of 8)
/// in the layout this CPU's kernel reads: by columns, or, for AVX2, in blocks of
/// rows each by columns ([`matvec_blocks`]).
pub(super) fn pack(m: &DMatrix<f64>, rows: usize) -> Aligned {
    pack_as(m, rows, blocked())
}

/// `G` (`rows` × `cols`) back from this CPU's layout ([`pack`]).
pub(super) fn unpack(g: &[f64], rows: usize, cols: usize) -> DMatrix<f64> {
    let blocks = blocked();
    DMatrix::from_fn(rows, cols, |i, j| g[packed_at(i, j, rows, cols, blocks)])
}

/// Where entry `(i, j)` of a `rows` × `cols` matrix lies in its packed layout: by
/// columns, or in blocks ([`matvec_blocks`]: of [`BLOCK_ROWS`], then of eight),
/// each block by columns.
fn packed_at(i: usize, j: usize, rows: usize, cols: usize, blocks: bool) -> usize {
    let wide = rows / BLOCK_ROWS * BLOCK_ROWS;
    if !blocks {
        j * rows + i
    } else if i < wide {
        (i / BLOCK_ROWS) * cols * BLOCK_ROWS + j * BLOCK_ROWS + i % BLOCK_ROWS
    } else {
        let r = i - wide;
        wide * cols + (r / 8) * cols * 8 + j * 8 + r % 8
    }
}

/// [`pack`] in blocks of rows or by columns.
fn pack_as(m: &DMatrix<f64>, rows: usize, blocks: bool) -> Aligned {
    assert_eq!(rows % 8, 0, "kernel rows come in whole registers");
    let cols = m.ncols();
    let n = rows.min(m.nrows());
    let mut v = vec![0.0; rows * cols];
    for j in 0..cols {
        for i in 0..n {
            v[packed_at(i, j, rows, cols, blocks)] = m[(i, j)];
        }
    }
    Aligned::from_slice(&v)
}

/// The widest step kernel this CPU runs for `rows` rows (a multiple of 8), on a
/// matrix laid out by [`pack`].
fn pick_kernel(rows: usize) -> Kernel {
    // SAFETY (of the AVX2 kernel): `pick_for` returns it only where AVX2 and FMA
    // were detected on this CPU.
    #[cfg(target_arch = "x86_64")]
    let avx2: Option<Kernel> = Some(|g, r, z, o, s| unsafe { matvec_avx(g, r, z, o, s) });
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = None;
    pick_for(rows, avx2)
}

/// `avx2` (the kernel for AVX2's layout) where this CPU has AVX2 and FMA, else
/// the fixed-size kernel for `rows`, else the AVX-512 or baseline generic one.
fn pick_for(rows: usize, avx2: Option<Kernel>) -> Kernel {
    let wide = wide();
    if wide == Some("avx2")
        && let Some(k) = avx2
    {
        return k;
    }
    if let Some(k) = fixed_kernel(rows, wide) {
        return k;
    }
    #[cfg(target_arch = "x86_64")]
    if wide == Some("avx512f") {
        // SAFETY: the feature was detected on this CPU.
        return |g, r, z, o, s| unsafe { matvec_avx512(g, r, z, o, s) };
    }
    matvec_baseline
}

#[cfg(test)]
mod tests {
    use super::super::dynamics::Dynamics;
    use super::*;
    use crate::vehicle::{Model, VehicleParams};

    #[test]
    fn simd_kernels_are_bit_identical_to_the_baseline() {
        // Determinism across machines: the AVX/AVX-512 variants must not change a bit.
        let m = Model::from_params(&VehicleParams::default(), 2.0).unwrap();
        let d = Discrete::new(&Dynamics::new(&m, 22.2).unwrap(), 0.05 / 22.2);
        let (rows, cols) = (d.layout.rows, d.layout.cols);
        let z: Vec<f64> = (0..cols)
            .map(|i| ((i as f64) * 1.37).sin() * 10f64.powi(i as i32 % 5 - 2))
            .collect();
        let mut scratch = vec![0.0; rows];
        let mut base = vec![0.0; rows];
        let columns = unpack(&d.g, rows, cols);
        matvec_baseline(columns.as_slice(), rows, &z, &mut base, &mut scratch);
        let mut picked = vec![0.0; rows];
        (d.kernel)(&d.g, rows, &z, &mut picked, &mut scratch);
        for i in 0..rows {
            assert_eq!(base[i].to_bits(), picked[i].to_bits(), "row {i}");
        }
        // The state rows' kernel gives the same bits as the full matrix's rows.
        let srows = d.layout.srows;
        let mut state = vec![0.0; srows];
        (d.skernel)(&d.gs, srows, &z, &mut state, &mut scratch);
        for i in 0..d.layout.nx {
            assert_eq!(base[i].to_bits(), state[i].to_bits(), "state row {i}");
        }
    }

    #[test]
    fn every_kernel_and_layout_gives_the_baseline_s_bits() {
        // Row counts with and without a fixed kernel, all or a prefix of the columns
        // (a step without kinks uses fewer than its phase matrix has).
        for (rows, cols) in [
            (8, 3),
            (16, 9),
            (24, 27),
            (40, 36),
            (48, 77),
            (64, 101),
            (96, 98),
            (136, 150),
        ] {
            let m = DMatrix::from_fn(rows, cols, |i, j| {
                ((i * 31 + j * 7) as f64 * 0.37).sin() * 10f64.powi((i + j) as i32 % 7 - 3)
            });
            let z: Vec<f64> = (0..cols).map(|j| (j as f64 * 1.37).cos()).collect();
            let columns = pack_as(&m, rows, false);
            let blocks = pack_as(&m, rows, true);
            let picked = pack(&m, rows);
            let kernel = pick_kernel(rows);
            for used in [cols, cols - cols / 3] {
                let mut scratch = vec![0.0; rows];
                let mut base = vec![0.0; rows];
                matvec_baseline(&columns, rows, &z[..used], &mut base, &mut scratch);
                let mut by_blocks = vec![0.0; rows];
                matvec_blocks(&blocks, rows, &z[..used], &mut by_blocks);
                let mut by_cpu = vec![0.0; rows];
                kernel(&picked, rows, &z[..used], &mut by_cpu, &mut scratch);
                for i in 0..rows {
                    let exact: f64 = (0..used).map(|j| m[(i, j)] * z[j]).sum();
                    assert!((base[i] - exact).abs() <= 1e-12 * (1.0 + exact.abs()));
                    assert_eq!(base[i].to_bits(), by_blocks[i].to_bits(), "{rows}: row {i}");
                    assert_eq!(base[i].to_bits(), by_cpu[i].to_bits(), "{rows}: row {i}");
                }
            }
        }
    }

    #[test]
    fn block_kernels_give_the_baseline_s_bits() {
        // The mirror's halves: any multiple of 4 rows, below, at and past one block
        // of 24.
        for rows in (4..=56).step_by(4) {
            for cols in [5, 19, 44] {
                let m = DMatrix::from_fn(rows, cols, |i, j| {
                    ((i * 17 + j * 5) as f64 * 0.29).sin() * 10f64.powi((i + 2 * j) as i32 % 5 - 2)
                });
                let z: Vec<f64> = (0..cols).map(|j| (j as f64 * 0.71).sin()).collect();
                let mut base = vec![0.0; rows];
                matvec_baseline(
                    &pack_block_as(&m, rows, false),
                    rows,
                    &z,
                    &mut base,
                    &mut [],
                );
                let mut by_blocks = vec![0.0; rows];
                matvec_block_rows(&pack_block_as(&m, rows, true), rows, &z, &mut by_blocks);
                let mut by_cpu = vec![0.0; rows];
                pick_block_kernel(rows)(&pack_block(&m, rows), rows, &z, &mut by_cpu, &mut []);
                for i in 0..rows {
                    let exact: f64 = (0..cols).map(|j| m[(i, j)] * z[j]).sum();
                    assert!((base[i] - exact).abs() <= 1e-12 * (1.0 + exact.abs()));
                    assert_eq!(base[i].to_bits(), by_blocks[i].to_bits(), "{rows}: row {i}");
                    assert_eq!(base[i].to_bits(), by_cpu[i].to_bits(), "{rows}: row {i}");
                }
            }
        }
    }
}
