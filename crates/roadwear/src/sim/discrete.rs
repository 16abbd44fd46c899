//! The exact in-contact step (first-order hold on the road and on the corrections)
//! as one matrix–vector product, and its SIMD kernels, bit-identical to the baseline.

use super::dynamics::Dynamics;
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

/// Exact discretization for one time step `h_s`.
///
/// One in-contact step is `y = G·[x₀; r₀; r₁; 1]`; corrections `u` held linear over
/// the step (first-order hold) add `H₀·u₀ + H₁·u₁`. Matrices are stored by columns so
/// the product is a sum of independent column updates (it vectorizes).
#[derive(Debug, Clone)]
pub struct Discrete {
    /// Sizes and offsets.
    pub layout: Layout,
    /// `G` by columns: `g[j·rows + i]`, each column on a cache line.
    pub(super) g: Aligned,
    /// `H₀`, `H₁` by columns (`rows` each).
    pub(super) h0: Vec<f64>,
    pub(super) h1: Vec<f64>,
    /// The same for the geometry inputs ([`super::dynamics::GeoInputs`]).
    pub(super) hg0: Vec<f64>,
    pub(super) hg1: Vec<f64>,
    /// The matrix–vector kernel for this CPU.
    pub(super) kernel: Kernel,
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
        Discrete {
            layout: lay,
            g: Aligned::from_slice(m.as_slice()),
            h0: h0.as_slice().to_vec(),
            h1: h1.as_slice().to_vec(),
            hg0: hg0.as_slice().to_vec(),
            hg1: hg1.as_slice().to_vec(),
            kernel: pick_kernel(lay.rows),
            h_s,
        }
    }

    /// `out = G·z` (`scratch`: `rows` values of working space).
    #[inline]
    pub(super) fn step(&self, z: &[f64], out: &mut [f64], scratch: &mut [f64]) {
        (self.kernel)(&self.g, self.layout.rows, z, out, scratch)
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

/// `out = G·z`, column by column. Every lane does the same multiplications and
/// additions in the same order whatever the vector width, and no FMA is ever enabled,
/// so the wide variants give bit-identical results to the baseline one. Even and odd
/// columns go to two accumulators (two independent addition chains), summed at the end.
#[inline(always)]
fn matvec_generic(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    let cols = z.len();
    let even = &mut out[..rows];
    let odd = &mut odd[..rows];
    even.fill(0.0);
    odd.fill(0.0);
    let mut j = 0;
    while j + 1 < cols {
        let (ze, zo) = (z[j], z[j + 1]);
        let ce = &g[j * rows..(j + 1) * rows];
        let co = &g[(j + 1) * rows..(j + 2) * rows];
        for i in 0..rows {
            even[i] += ce[i] * ze;
            odd[i] += co[i] * zo;
        }
        j += 2;
    }
    if j < cols {
        let zl = z[j];
        let cl = &g[j * rows..(j + 1) * rows];
        for i in 0..rows {
            even[i] += cl[i] * zl;
        }
    }
    for i in 0..rows {
        even[i] += odd[i];
    }
}

/// [`matvec_generic`] for a row count known at compile time (the common sizes), so the
/// accumulators live in registers and the inner loop is unrolled; the same operations
/// in the same order, so the same bits.
#[inline(always)]
fn matvec_fixed<const R: usize>(g: &[f64], z: &[f64], out: &mut [f64]) {
    let mut even = [0.0f64; R];
    let mut odd = [0.0f64; R];
    let g = &g[..R * z.len()];
    let mut pairs = g.chunks_exact(2 * R);
    let mut zs = z.chunks_exact(2);
    for (pair, zz) in pairs.by_ref().zip(zs.by_ref()) {
        let (ce, co) = pair.split_at(R);
        let ce: &[f64; R] = ce.try_into().expect("R rows");
        let co: &[f64; R] = co.try_into().expect("R rows");
        let (ze, zo) = (zz[0], zz[1]);
        for i in 0..R {
            even[i] += ce[i] * ze;
            odd[i] += co[i] * zo;
        }
    }
    if let [zl] = zs.remainder() {
        let cl: &[f64; R] = pairs.remainder().try_into().expect("R rows");
        for i in 0..R {
            even[i] += cl[i] * zl;
        }
    }
    // Whole-array stores (a slice would be stored element by element).
    let out: &mut [f64; R] = (&mut out[..R]).try_into().expect("R rows");
    for i in 0..R {
        out[i] = even[i] + odd[i];
    }
}

pub(super) type Kernel = fn(&[f64], usize, &[f64], &mut [f64], &mut [f64]);

fn matvec_baseline(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    matvec_generic(g, rows, z, out, odd)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn matvec_avx(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    matvec_generic(g, rows, z, out, odd)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_avx512(g: &[f64], rows: usize, z: &[f64], out: &mut [f64], odd: &mut [f64]) {
    matvec_generic(g, rows, z, out, odd)
}

/// Fixed-size kernels, baseline / AVX / AVX-512, for each row count in `$r`.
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
                    #[cfg(target_arch = "x86_64")]
                    ($r, Some("avx")) => {
                        #[target_feature(enable = "avx")]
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

/// The widest step kernel this CPU runs for `rows` rows (checked once per discretization).
fn pick_kernel(rows: usize) -> Kernel {
    let mut wide = None;
    #[cfg(target_arch = "x86_64")]
    {
        if std::env::var_os("ROADWEAR_BASELINE_SIMD").is_none() {
            if std::arch::is_x86_feature_detected!("avx512f") {
                wide = Some("avx512f");
            } else if std::arch::is_x86_feature_detected!("avx") {
                wide = Some("avx");
            }
        }
    }
    if let Some(k) = fixed_kernel(rows, wide) {
        return k;
    }
    #[cfg(target_arch = "x86_64")]
    match wide {
        // SAFETY: the feature was detected on this CPU.
        Some("avx512f") => return |g, r, z, o, s| unsafe { matvec_avx512(g, r, z, o, s) },
        // SAFETY: the feature was detected on this CPU.
        Some("avx") => return |g, r, z, o, s| unsafe { matvec_avx(g, r, z, o, s) },
        _ => {}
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
        matvec_baseline(&d.g, rows, &z, &mut base, &mut scratch);
        let mut picked = vec![0.0; rows];
        d.step(&z, &mut picked, &mut scratch);
        for i in 0..rows {
            assert_eq!(base[i].to_bits(), picked[i].to_bits(), "row {i}");
        }
    }
}
