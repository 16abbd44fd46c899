//! The road exactly as MODEL.md 3.4 defines it (linear between samples) under an
//! axle that is not a whole number of samples behind the first: inside each step
//! its road has a kink at a sample, at the same fraction of the step every
//! `dx/h` steps. The step's exact discretization then gets a column per kink: the
//! response to a "hat" input (the sample's height above the chord of the step),
//! so the road input stays exact instead of being cut to the chord.
//!
//! Why: the chord smooths the road at the scale of the step, so a run at half the
//! step saw a rougher road: a semitrailer's p95 moved by 0.1–0.2 % per halving (a
//! 4x2 with its wheelbase on the grid never has kinks inside a step).

use super::discrete::{Discrete, Layout, exponentials, fill_outputs};
use super::dynamics::Dynamics;
use nalgebra::{DMatrix, DVector};

/// `Φ`, `Γ0`, `Γ1` over the two parts of a step split at a kink.
struct Ramps {
    g0a_over_h1: DMatrix<f64>,
    g1a: DMatrix<f64>,
    phb: DMatrix<f64>,
    g0b: DMatrix<f64>,
    g1b: DMatrix<f64>,
}

/// One phase of the pattern (`k mod m`): its kinks and its step matrix.
#[derive(Debug, Clone)]
pub(super) struct Phase {
    /// Wheels whose road has a kink inside the step.
    pub(super) wheels: Vec<usize>,
    /// For each, where the kink is: a fraction of the step (the first sample after
    /// the axle's position at the step's start).
    pub(super) tau: Vec<f64>,
    /// `G` with a column per kink after the base columns, by columns.
    pub(super) g: super::discrete::Aligned,
    /// Its state rows (`srows` per column), as [`Discrete`]'s `gs`.
    pub(super) gs: super::discrete::Aligned,
    /// Its columns.
    pub(super) cols: usize,
    /// Its two blocks when the vehicle is its own mirror image ([`super::mirror`]).
    pub(super) mirror: Option<super::mirror::MirrorStep>,
    /// Its state rows as the two blocks ([`super::discrete::Discrete::block_halves`]).
    pub(super) block_halves: Option<super::mirror::MirrorStep>,
}

/// The kinks of a run: steps per sample spacing and one [`Phase`] per residue.
#[derive(Debug, Clone)]
pub(super) struct KinkPlan {
    /// `dx/h`, a whole number.
    pub(super) m: usize,
    /// Per `k mod m`.
    pub(super) phases: Vec<Phase>,
    /// The most kinks in a phase.
    pub(super) max_kinks: usize,
}

impl KinkPlan {
    /// The plan for axles `ahead_m` ahead of the last one on a road of spacing
    /// `dx_m`, stepped by `disc` (step `step_m`); `None` when no road has a kink
    /// inside a step, or when the step does not divide the spacing (then the road
    /// is taken linear between the steps, as before).
    pub(super) fn new(
        d: &Dynamics,
        disc: &Discrete,
        ahead_m: &[f64],
        dx_m: f64,
        step_m: f64,
    ) -> Option<KinkPlan> {
        let ratio = dx_m / step_m;
        let m = ratio.round();
        if !(m >= 1.0 && (ratio - m).abs() < 1e-9 && m <= 64.0) {
            return None;
        }
        let m = m as usize;
        let mut phases = Vec::with_capacity(m);
        let mut any = false;
        for p in 0..m {
            let mut wheels = Vec::new();
            let mut tau = Vec::new();
            for (j, a) in ahead_m.iter().enumerate() {
                // Position at the step's start in samples from the road's start.
                let s = (p as f64 * step_m + a) / dx_m;
                let frac = s - s.floor();
                if !(1e-9..=1.0 - 1e-9).contains(&frac) {
                    continue; // on a sample: the next is a whole spacing on
                }
                let to_next = (1.0 - frac) * dx_m;
                if to_next < step_m * (1.0 - 1e-9) {
                    for side in 0..2 {
                        wheels.push(2 * j + side);
                        tau.push(to_next / step_m);
                    }
                }
            }
            any |= !wheels.is_empty();
            phases.push(Phase {
                wheels,
                tau,
                g: super::discrete::Aligned::from_slice(&[]),
                gs: super::discrete::Aligned::from_slice(&[]),
                cols: 0,
                mirror: None,
                block_halves: None,
            });
        }
        if !any {
            return None;
        }
        let sys = d.linear_system();
        let h = disc.h_s;
        let lay = disc.layout;
        let max_kinks = phases.iter().map(|p| p.wheels.len()).max().unwrap_or(0);
        let g_step = super::discrete::unpack(&disc.g, lay.rows, lay.cols);
        for phase in &mut phases {
            let cols = lay.cols + max_kinks;
            let mut g = DMatrix::<f64>::zeros(lay.rows, cols);
            g.view_mut((0, 0), (lay.rows, lay.cols)).copy_from(&g_step);
            let mut cache: Vec<(f64, Ramps)> = Vec::new();
            for (c, (&w, &t)) in phase.wheels.iter().zip(&phase.tau).enumerate() {
                let (h1, h2) = (t * h, (1.0 - t) * h);
                let i = match cache.iter().position(|e| e.0 == t) {
                    Some(i) => i,
                    None => {
                        let (_, g0a, g1a) = exponentials(&sys.a, h1);
                        let (phb, g0b, g1b) = exponentials(&sys.a, h2);
                        cache.push((
                            t,
                            Ramps {
                                g0a_over_h1: g0a / h1,
                                g1a,
                                phb,
                                g0b,
                                g1b,
                            },
                        ));
                        cache.len() - 1
                    }
                };
                let r = &cache[i].1;
                let br: DVector<f64> = sys.br.column(w).into_owned();
                let brd: DVector<f64> = sys.brd.column(w).into_owned();
                // From rest, the ramp 0 → 1 over h1 (the input B_r·v + B_rd·v̇), then
                // the ramp 1 → 0 over h2: the response to the hat at the step's end.
                let x_tau = &r.g0a_over_h1 * &brd + &r.g1a * &br;
                let k = &r.phb * x_tau + &r.g0b * (&br - &brd / h2) - &r.g1b * &br;
                // The hat's height is r_k − ((1 − τ)·r₀ + τ·r₁).
                let n = lay.nx;
                let col = lay.cols + c;
                for row in 0..n {
                    g[(row, col)] = k[row];
                    g[(row, n + w)] -= (1.0 - t) * k[row];
                    g[(row, n + lay.nw + w)] -= t * k[row];
                }
                // Output rows of the changed columns, then the road's direct terms:
                // the tyre damper sees the last segment's slope (r₁ − r_k)/h2.
                fill_outputs(d, &lay, &mut g, n + w..n + w + 1);
                fill_outputs(d, &lay, &mut g, n + lay.nw + w..n + lay.nw + w + 1);
                fill_outputs(d, &lay, &mut g, col..col + 1);
                direct_terms(d, &lay, &mut g, w, Some((col, h2)), h);
            }
            phase.cols = cols;
            let dense_rows = if disc.split { lay.srows } else { lay.rows };
            phase.mirror = disc
                .mirror
                .as_ref()
                .and_then(|mi| mi.step(&g, &lay, &phase.wheels, !disc.split))
                .filter(|st| st.pays_over(dense_rows, cols));
            phase.block_halves = super::discrete::state_halves(
                disc.mirror.as_ref(),
                phase.mirror.as_ref(),
                &g,
                &lay,
                &phase.wheels,
            );
            phase.gs = super::discrete::pack(&g, lay.srows);
            phase.g = super::discrete::pack(&g, lay.rows);
        }
        Some(KinkPlan {
            m,
            phases,
            max_kinks,
        })
    }
}

/// The road's direct part of wheel `w`'s tyres' `P` and `δ` rows: `δ = r₁ − …`,
/// `P = k_t·r₁ + c_t·ṙ − …` with `ṙ` the slope of the step's last road segment:
/// `(r₁ − r₀)/h`, or `(r₁ − r_k)/h2` after a kink in column `kink`.
pub(super) fn direct_terms(
    d: &Dynamics,
    lay: &Layout,
    g: &mut DMatrix<f64>,
    w: usize,
    kink: Option<(usize, f64)>,
    h_s: f64,
) {
    let n = lay.nx;
    for t in (0..lay.nt).filter(|&t| d.tyre_wheel[t] == w) {
        let (kt, ct) = (d.tyre_k[t], d.tyre_c[t]);
        let fr = lay.force_row() + t;
        match kink {
            None => {
                g[(fr, n + lay.nw + w)] += kt + ct / h_s;
                g[(fr, n + w)] -= ct / h_s;
            }
            Some((col, h2)) => {
                g[(fr, n + lay.nw + w)] += kt + ct / h2;
                g[(fr, col)] -= ct / h2;
            }
        }
        if lay.nd > 0 {
            g[(lay.deflection_row() + t, n + lay.nw + w)] += 1.0;
        }
    }
}
