//! The exact in-contact step (first-order hold on the road) as one matrix–vector
//! product, and its SIMD kernels, bit-identical to the baseline one.

use super::NX;
use super::dynamics::Dynamics;
use crate::vehicle::rigid4x2::NQ;
use nalgebra::DMatrix;

/// Rows of the augmented step matrix: the state, then the four in-contact tyre
/// forces and the four tyre deflections at the end of the step, padded to 32 (a whole
/// number of 2-, 4- and 8-wide SIMD registers).
pub(super) const ROWS: usize = 32;
/// Columns: the state at the start, the road at the start and at the end, and 1.
pub(super) const COLS: usize = NX + 9;

/// Exact in-contact discretization for one time step `h_s` (first-order hold on the road).
///
/// One step is one matrix–vector product `[x₁; P₁; δ₁] = G·[x₀; r₀; r₁; 1]`, with `G`
/// stored by columns so the product is a sum of independent column updates (it
/// vectorizes; a row-by-row dot product would be bound by the latency of its additions).
#[derive(Debug, Clone)]
pub struct Discrete {
    /// `G` by columns: `g[j][i]`.
    pub(super) g: Box<[[f64; ROWS]; COLS]>,
    /// The matrix–vector kernel for this CPU.
    pub(super) kernel: Kernel,
    /// Time step, s.
    pub h_s: f64,
}

impl Discrete {
    /// Discretize `dyn_` for a time step of `h_s` seconds.
    pub fn new(dyn_: &Dynamics, h_s: f64) -> Discrete {
        let (a, br, brd, g) = dyn_.linear_system();
        // exp([[A, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ0, Γ2], …] with
        // Γ0 = ∫₀ʰ e^{Aτ} dτ and Γ2 = ∫₀ʰ e^{Aτ}(h − τ) dτ = h·Γ1; then for r linear
        // over the step, x₁ = Φx₀ + Γ0(B_r r₀ + B_rd ṙ + g) + Γ1 B_r (r₁ − r₀).
        let n = NX;
        let mut big = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for i in 0..n {
            for j in 0..n {
                big[(i, j)] = a[(i, j)] * h_s;
            }
            big[(i, n + i)] = h_s;
            big[(n + i, 2 * n + i)] = h_s;
        }
        let e = big.exp();
        let phi_m = e.view((0, 0), (n, n)).into_owned();
        let gam0 = e.view((0, n), (n, n)).into_owned();
        let gam1 = e.view((0, 2 * n), (n, n)).into_owned() / h_s;
        let e0m = &gam0 * &br - &gam1 * &br - &gam0 * &brd / h_s;
        let e1m = &gam1 * &br + &gam0 * &brd / h_s;
        let gv = &gam0 * nalgebra::DVector::from_vec(g);
        // State rows: [Φ | E0 | E1 | γ].
        let mut m = DMatrix::<f64>::zeros(ROWS, COLS);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = phi_m[(i, j)];
            }
            for t in 0..4 {
                m[(i, n + t)] = e0m[(i, t)];
                m[(i, n + 4 + t)] = e1m[(i, t)];
            }
            m[(i, n + 8)] = gv[i];
        }
        // Force and deflection rows at the end of the step, from the state rows:
        // P = k_t(r₁ − J q₁) + c_t((r₁ − r₀)/h − J q̇₁), δ = r₁ − J q₁.
        let state = m.rows(0, n).into_owned();
        for t in 0..4 {
            let jac = &dyn_.tyre_jac[t];
            let (kt, ct) = (dyn_.tyre_k[t], dyn_.tyre_c[t]);
            for j in 0..COLS {
                let mut w = 0.0;
                let mut wd = 0.0;
                for q in 0..NQ {
                    w += jac[q] * state[(q, j)];
                    wd += jac[q] * state[(NQ + q, j)];
                }
                m[(n + t, j)] = -kt * w - ct * wd;
                m[(n + 4 + t, j)] = -w;
            }
            m[(n + t, n + 4 + t)] += kt + ct / h_s;
            m[(n + t, n + t)] -= ct / h_s;
            m[(n + 4 + t, n + 4 + t)] += 1.0;
        }
        let mut g = Box::new([[0.0; ROWS]; COLS]);
        for (j, col) in g.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Discrete {
            g,
            kernel: pick_kernel(),
            h_s,
        }
    }
}

/// `out = G·z`, column by column. Every lane does the same multiplications and
/// additions in the same order whatever the vector width, and no FMA is ever
/// enabled, so the wide variants give bit-identical results to the baseline one.
/// Even and odd columns go to two accumulators (two independent addition chains, so
/// the loop is not bound by the latency of one), summed at the end.
#[inline(always)]
fn matvec_generic(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    let mut even = [0.0; ROWS];
    let mut odd = [0.0; ROWS];
    for j in (0..COLS - 1).step_by(2) {
        let (ze, zo) = (z[j], z[j + 1]);
        let (ce, co) = (&g[j], &g[j + 1]);
        for i in 0..ROWS {
            even[i] += ce[i] * ze;
            odd[i] += co[i] * zo;
        }
    }
    if COLS % 2 == 1 {
        let zl = z[COLS - 1];
        let cl = &g[COLS - 1];
        for i in 0..ROWS {
            even[i] += cl[i] * zl;
        }
    }
    for i in 0..ROWS {
        out[i] = even[i] + odd[i];
    }
}

pub(super) type Kernel = fn(&[[f64; ROWS]; COLS], &[f64; COLS], &mut [f64; ROWS]);

fn matvec_baseline(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn matvec_avx(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_avx512(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

/// The widest step kernel this CPU runs (checked once per discretization).
fn pick_kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::env::var_os("ROADWEAR_BASELINE_SIMD").is_none() {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the feature was detected on this CPU.
                return |g, z, o| unsafe { matvec_avx512(g, z, o) };
            }
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the feature was detected on this CPU.
                return |g, z, o| unsafe { matvec_avx(g, z, o) };
            }
        }
    }
    matvec_baseline
}

#[cfg(test)]
mod tests {
    use super::super::dynamics::Dynamics;
    use super::*;
    use crate::vehicle::VehicleParams;
    use crate::vehicle::rigid4x2::Model;

    #[test]
    fn simd_kernels_are_bit_identical_to_the_baseline() {
        // Determinism across machines: the AVX/AVX-512 variants must not change a bit.
        let m = Model::new(&VehicleParams::default(), 2.0).unwrap();
        let d = Discrete::new(&Dynamics::new(&m, 22.2).unwrap(), 0.05 / 22.2);
        let mut z = [0.0; COLS];
        for (i, v) in z.iter_mut().enumerate() {
            *v = ((i as f64) * 1.37).sin() * 10f64.powi(i as i32 % 5 - 2);
        }
        let mut base = [0.0; ROWS];
        matvec_baseline(&d.g, &z, &mut base);
        let mut picked = [0.0; ROWS];
        (d.kernel)(&d.g, &z, &mut picked);
        for i in 0..ROWS {
            assert_eq!(base[i].to_bits(), picked[i].to_bits(), "row {i}");
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            let mut avx = [0.0; ROWS];
            // SAFETY: AVX was detected.
            unsafe { matvec_avx(&d.g, &z, &mut avx) };
            assert!(
                base.iter()
                    .zip(&avx)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}
