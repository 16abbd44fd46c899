//! The road-friendliness check of EU Directive 96/53/EC, Annex II ("equivalence of
//! certain non-air suspensions to air suspension"), simulated for every axle group.
//!
//! The Annex calls a suspension road-friendly when, in a free transient vertical
//! vibration of the sprung mass over the axle or axle group at its maximum load,
//! - its frequency is at most [`MAX_FREQUENCY_HZ`] (2.0 Hz),
//! - its mean damping ratio `D` is more than [`MIN_DAMPING_RATIO`] (20 % of critical),
//! - with all hydraulic dampers removed, its damping ratio is at most
//!   [`MAX_DAMPER_FREE_SHARE`] (half) of `D`.
//!
//! # The test simulated: the drop test
//! Of the Annex's procedures (driving off an 80 mm step at creep speed, or pulling
//! the chassis down and releasing it) this module simulates the **drop test**: the
//! vehicle at [`CREEP_SPEED_KMH`] (5 km/h) rolls off a step of [`STEP_HEIGHT_M`]
//! (80 mm). It is the first of the Annex's procedures, it needs no choice of pull-down
//! force, and it starts the vibration the way a road does: through the tyres, with
//! the axles' own motion (and, for a large step, their lift-off) in it. The road
//! under every wheel of the group falls 80 mm together, smoothly (half a cosine)
//! over the time the vehicle takes to cover [`STEP_RUN_OFF_M`] (the contact length
//! of a loaded truck tyre, which envelops the step's edge): 0.144 s at 5 km/h. The
//! wheels of a real tandem leave the step one after the other; the Annex analyses
//! the vibration *after* they have all left it, which is what is analysed here.
//!
//! # The rig
//! The sprung mass over a group is the load its springs carry in the static state
//! of the whole vehicle (its share of its unit's weight and of any coupling load),
//! divided by `g`. The rig is a vehicle of its own, simulated with the full
//! nonlinear [`Dynamics`] (lift-off, asymmetric dampers, Coulomb friction): one unit
//! of that mass over the group's axles with their tyres, springs, dampers, friction
//! and load sharing. A unit on one axle, or on one load-sharing group, has no
//! stiffness in pitch, so the rig carries **two mirror-image half copies** of the
//! group, one ahead of the CG and one behind it (each axle with half its mass,
//! inertia, tyre stiffness and damping, spring, dampers, friction and bar). With the
//! unit's pitch at rest, each copy moves as the group would under half the mass, so
//! the bounce is that of the group; and since the rig is symmetric left–right and
//! fore–aft and the step is under every wheel at once, the step excites neither
//! roll nor pitch: they stay at zero (to round-off), whatever their inertias. Those
//! are set to the sprung mass as point masses over the springs (`m·S̄²` in roll,
//! `m·L²` in pitch, `L` the copies' distance from the CG), which keeps the
//! unexcited modes near the bounce and away from the time step; the CG is
//! [`RIG_CG_ABOVE_ROLL_AXIS_M`] above the roll axis, so the rig is stable in roll on
//! the group's springs alone.
//!
//! # Identification
//! From the sprung mass's displacement after the step (about its new static
//! position, 80 mm lower, which is also the centre of a friction-damped decay),
//! the extrema ([`identify`]): the frequency from the time between successive
//! extrema (half periods), the damping ratio from the logarithmic decrement
//! `δ = ln(A_i/A_{i+2})` of successive peaks in the same direction,
//! `ζ = δ/sqrt(4π² + δ²)`, averaged over the first cycle's two pairs (upward and
//! downward peaks) as the Annex's mean damping ratio `D`. A transient with a single
//! extremum (no overshoot) has `ζ ≥ 1`, reported as `1` with `overdamped = true`.
//! The frequency reported is the one measured, the damped one; the undamped
//! estimate `f/sqrt(1 − ζ²)` is given beside it.

use super::model::Law;
use super::{Axle, Model, Unit, Vehicle};
use crate::sim::Dynamics;
use crate::{Error, G_M_S2, Result};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::f64::consts::PI;

/// The Annex's upper limit of the bounce frequency, Hz.
pub const MAX_FREQUENCY_HZ: f64 = 2.0;
/// The Annex's lower limit (exclusive) of the mean damping ratio `D`, of critical.
pub const MIN_DAMPING_RATIO: f64 = 0.20;
/// The Annex's largest damping ratio without hydraulic dampers, as a share of `D`.
pub const MAX_DAMPER_FREE_SHARE: f64 = 0.5;
/// Height of the Annex's step, m.
pub const STEP_HEIGHT_M: f64 = 0.08;
/// The Annex's creep speed over the step, km/h.
pub const CREEP_SPEED_KMH: f64 = 5.0;
/// Distance over which the road under a tyre falls the step's height, m: about the
/// contact length of a loaded truck tyre, which envelops the edge as it rolls off.
pub const STEP_RUN_OFF_M: f64 = 0.2;
/// Sampling interval of the recorded transient, s (500 Hz: extrema of a bounce
/// below 5 Hz are located to well under 0.1 % with parabolic interpolation).
pub const OUTPUT_INTERVAL_S: f64 = 0.002;
/// Height of the rig's CG above its roll axis, m: any positive value gives the same
/// bounce (roll is not excited); a small one keeps the rig stable in roll on the
/// group's springs.
pub const RIG_CG_ABOVE_ROLL_AXIS_M: f64 = 0.1;
/// Simulated time after the step: at least this, s …
pub const MIN_DURATION_S: f64 = 3.0;
/// … and at least this many periods of the rig's in-contact bounce mode.
pub const DURATION_PERIODS: f64 = 6.0;
/// Extrema smaller than this share of the largest are ripple (axle hop seen
/// through the springs) or the end of a friction decay, and are not peaks.
pub const PEAK_THRESHOLD: f64 = 0.01;

/// A recorded transient: the sprung mass's vertical displacement from its static
/// position before the step (negative down), against time from the start of the step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transient {
    /// Time from the start of the step, s, every [`OUTPUT_INTERVAL_S`].
    pub time_s: Vec<f64>,
    /// Sprung mass displacement, m (ends near `−STEP_HEIGHT_M`).
    pub displacement_m: Vec<f64>,
}

/// An extremum of a transient used in the identification, located by parabolic
/// interpolation between samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Its time, s.
    pub time_s: f64,
    /// Its displacement, m, in the transient's frame (not about the reference).
    pub displacement_m: f64,
}

/// What [`identify`] finds in a decaying transient.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decay {
    /// Frequency from the time between successive extrema (the damped one), Hz;
    /// `None` without a second extremum.
    pub frequency_hz: Option<f64>,
    /// The undamped estimate `frequency_hz/sqrt(1 − ζ²)`, Hz.
    pub undamped_frequency_hz: Option<f64>,
    /// Mean damping ratio `ζ` of the first peaks, of critical; `1` when overdamped.
    pub damping_ratio: f64,
    /// No overshoot (a single extremum): the damping ratio is only known to be ≥ 1.
    pub overdamped: bool,
    /// The extrema used, alternating in sign about the reference.
    pub peaks: Vec<Peak>,
}

/// The Annex II check of one axle group (a load-sharing group, or a single axle).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupCheck {
    /// Names of the group's axles, front to back.
    pub axles: Vec<String>,
    /// Name of their unit.
    pub unit: String,
    /// The steer axle (the first axle of the first unit): the Annex's requirement is
    /// for drive axles and others, so this group's verdict is for information.
    pub steer: bool,
    /// Sprung mass over the group: the static load of its springs divided by `g`, kg.
    pub sprung_mass_kg: f64,
    /// Bounce frequency measured in the transient with the dampers (damped), Hz;
    /// `None` when the transient does not oscillate.
    pub frequency_hz: Option<f64>,
    /// Undamped estimate `frequency_hz/sqrt(1 − D²)`, Hz.
    pub undamped_frequency_hz: Option<f64>,
    /// Mean damping ratio `D` with the dampers, of critical (`1` when overdamped).
    pub damping_ratio: f64,
    /// The transient with the dampers does not overshoot: `D ≥ 1`.
    pub overdamped: bool,
    /// Damping ratio with the group's dampers removed (friction and tyre damping
    /// kept), of critical (`1` when overdamped).
    pub damping_ratio_without_dampers: f64,
    /// The transient without dampers does not overshoot (friction holds it).
    pub overdamped_without_dampers: bool,
    /// Bounce frequency without the dampers, Hz (for information).
    pub frequency_without_dampers_hz: Option<f64>,
    /// `damping_ratio_without_dampers / damping_ratio` (the Annex allows ≤ 0.5).
    pub damper_free_share: f64,
    /// All three limits hold.
    pub passes: bool,
    /// Why it fails, one sentence per limit missed (empty when it passes).
    pub reasons: Vec<String>,
    /// The sprung mass's transient with the dampers.
    pub transient: Transient,
    /// Its extrema used in the identification (for marking a plot).
    pub peaks: Vec<Peak>,
    /// The transient with the dampers removed.
    pub transient_without_dampers: Transient,
    /// Its extrema used in the identification.
    pub peaks_without_dampers: Vec<Peak>,
}

/// An axle group of a vehicle: one load-sharing group, or one axle in none.
#[derive(Debug, Clone, PartialEq)]
pub struct AxleGroup {
    /// Index of its unit.
    pub unit: usize,
    /// Indices of its axles within the unit, front to back.
    pub axles: Vec<usize>,
    /// Indices of its axles along the whole vehicle (the order of [`Vehicle::axles`]).
    pub vehicle_axles: Vec<usize>,
}

/// The axle groups of `vehicle`, unit by unit, each at its first axle (the order
/// in which the model assembles the group springs).
pub fn axle_groups(vehicle: &Vehicle) -> Vec<AxleGroup> {
    let mut groups = Vec::new();
    let mut offset = 0;
    for (u, unit) in vehicle.units.iter().enumerate() {
        let mut seen: Vec<&str> = Vec::new();
        for (i, a) in unit.axles.iter().enumerate() {
            let name = a.load_sharing_group.as_str();
            let axles: Vec<usize> = if name.is_empty() {
                vec![i]
            } else if seen.contains(&name) {
                continue;
            } else {
                seen.push(name);
                (0..unit.axles.len())
                    .filter(|&m| unit.axles[m].load_sharing_group == name)
                    .collect()
            };
            groups.push(AxleGroup {
                unit: u,
                vehicle_axles: axles.iter().map(|m| offset + m).collect(),
                axles,
            });
        }
        offset += unit.axles.len();
    }
    groups
}

/// The Annex II check of every axle group of `vehicle` (steer axle included and
/// marked), front to back. Errors when the vehicle is invalid (as [`Model::new`]) or
/// a rig cannot be simulated.
pub fn check(vehicle: &Vehicle) -> Result<Vec<GroupCheck>> {
    let model = Model::new(vehicle, 0.0)?;
    let state = model.static_state()?;
    let q = DVector::from_column_slice(&state.q);
    let springs: Vec<_> = model
        .elements
        .iter()
        .filter(|e| e.name.starts_with("spring_"))
        .collect();
    let axle_names = vehicle.axle_names();
    let unit_names = vehicle.unit_names();
    let groups = axle_groups(vehicle);
    debug_assert_eq!(springs.len(), 2 * groups.len());
    let mut out = Vec::with_capacity(groups.len());
    for (g, group) in groups.iter().enumerate() {
        // Both sides' springs of the group (left, right): compression carries load.
        let load_n: f64 = springs[2 * g..2 * g + 2]
            .iter()
            .map(|e| -e.k * e.jac.dot(&q))
            .sum();
        let names: Vec<String> = group
            .vehicle_axles
            .iter()
            .map(|&j| axle_names[j].clone())
            .collect();
        if load_n.is_nan() || load_n <= 0.0 {
            return Err(Error::run_failed(format!(
                "the springs of axle group {} carry {load_n:.1} N at rest: no sprung mass to test",
                names.join("+")
            )));
        }
        let sprung_mass_kg = load_n / G_M_S2;
        let with = drop_test(&rig(vehicle, group, sprung_mass_kg, true))?;
        let without = drop_test(&rig(vehicle, group, sprung_mass_kg, false))?;
        let (reasons, share) = verdict(&with.1, &without.1);
        out.push(GroupCheck {
            axles: names,
            unit: unit_names[group.unit].clone(),
            steer: group.unit == 0 && group.axles.contains(&0),
            sprung_mass_kg,
            frequency_hz: with.1.frequency_hz,
            undamped_frequency_hz: with.1.undamped_frequency_hz,
            damping_ratio: with.1.damping_ratio,
            overdamped: with.1.overdamped,
            damping_ratio_without_dampers: without.1.damping_ratio,
            overdamped_without_dampers: without.1.overdamped,
            frequency_without_dampers_hz: without.1.frequency_hz,
            damper_free_share: share,
            passes: reasons.is_empty(),
            reasons,
            transient: with.0,
            peaks: with.1.peaks,
            transient_without_dampers: without.0,
            peaks_without_dampers: without.1.peaks,
        });
    }
    Ok(out)
}

/// The Annex's three limits on the decays with and without dampers: the reasons for
/// failing (empty: passes) and the share `D_without/D`.
fn verdict(with: &Decay, without: &Decay) -> (Vec<String>, f64) {
    let mut reasons = Vec::new();
    match with.frequency_hz {
        Some(f) if f <= MAX_FREQUENCY_HZ => {}
        Some(f) => reasons.push(format!(
            "bounce frequency {f:.2} Hz is above the limit of {MAX_FREQUENCY_HZ} Hz"
        )),
        None => reasons.push(format!(
            "no free oscillation with the dampers (damping ratio ≥ 1): no bounce frequency to hold to {MAX_FREQUENCY_HZ} Hz"
        )),
    }
    let d = with.damping_ratio;
    if d.is_nan() || d <= MIN_DAMPING_RATIO {
        reasons.push(format!(
            "mean damping ratio D = {d:.3} is not above {MIN_DAMPING_RATIO}"
        ));
    }
    let share = without.damping_ratio / d;
    if share.is_nan() || share > MAX_DAMPER_FREE_SHARE {
        let at_least = if without.overdamped { "≥ " } else { "" };
        reasons.push(format!(
            "damping ratio without dampers {at_least}{:.3} is more than {MAX_DAMPER_FREE_SHARE} of D = {d:.3} (share {share:.2})",
            without.damping_ratio
        ));
    }
    (reasons, share)
}

/// The rig of `group` (see the module docs): one unit of `sprung_mass_kg` over two
/// mirror-image half copies of the group; `dampers = false` removes its dampers.
pub fn rig(vehicle: &Vehicle, group: &AxleGroup, sprung_mass_kg: f64, dampers: bool) -> Vehicle {
    let unit = &vehicle.units[group.unit];
    let axles: Vec<&Axle> = group.axles.iter().map(|&i| &unit.axles[i]).collect();
    let names: Vec<String> = {
        let all = vehicle.axle_names();
        group
            .vehicle_axles
            .iter()
            .map(|&j| all[j].clone())
            .collect()
    };
    let n = axles.len() as f64;
    let centre_m = axles.iter().map(|a| a.x_m).sum::<f64>() / n;
    let span_m = axles[0].x_m - axles[axles.len() - 1].x_m;
    // The copies' distance from the CG: more than the group's half span, so the
    // copies do not overlap and stay in order front to back.
    let lever_m = span_m + 1.0;
    let shared = |copy: &str| {
        if axles.len() > 1 {
            copy.to_string()
        } else {
            String::new()
        }
    };
    let half = |a: &Axle, name: String, x_m: f64, group: String| {
        let (c_ext, c_comp) = if dampers {
            a.dampers_n_s_per_m()
        } else {
            (0.0, 0.0)
        };
        let symmetric = c_ext == c_comp;
        Axle {
            name,
            x_m,
            mass_kg: 0.5 * a.mass_kg,
            roll_inertia_kg_m2: 0.5 * a.roll_inertia_kg_m2,
            tyre_stiffness_n_per_m: 0.5 * a.tyre_stiffness_n_per_m,
            tyre_damping_n_s_per_m: 0.5 * a.tyre_damping_n_s_per_m,
            spring_n_per_m: 0.5 * a.spring_n_per_m,
            damping_n_s_per_m: symmetric.then_some(0.5 * c_ext),
            damping_extension_n_s_per_m: (!symmetric).then_some(0.5 * c_ext),
            damping_compression_n_s_per_m: (!symmetric).then_some(0.5 * c_comp),
            friction_n: 0.5 * a.friction_n,
            anti_roll_n_m_per_rad: 0.5 * a.anti_roll_n_m_per_rad,
            load_sharing_group: group,
            ..a.clone()
        }
    };
    let mut rig_axles = Vec::with_capacity(2 * axles.len());
    for (a, name) in axles.iter().zip(&names) {
        rig_axles.push(half(
            a,
            name.clone(),
            lever_m + (a.x_m - centre_m),
            shared("front"),
        ));
    }
    for (a, name) in axles.iter().zip(&names).rev() {
        rig_axles.push(half(
            a,
            format!("{name}_mirror"),
            -lever_m - (a.x_m - centre_m),
            shared("rear"),
        ));
    }
    let spring_track_m = axles.iter().map(|a| a.half_spring_track_m).sum::<f64>() / n;
    let roll_axis_m = axles.iter().map(|a| a.roll_centre_height_m).sum::<f64>() / n;
    Vehicle {
        name: format!("Annex II rig of {}", names.join("+")),
        cornering_coefficient_per_rad: vehicle.cornering_coefficient_per_rad,
        units: vec![Unit {
            name: "rig".into(),
            mass_kg: sprung_mass_kg,
            roll_inertia_kg_m2: sprung_mass_kg * spring_track_m * spring_track_m,
            pitch_inertia_kg_m2: sprung_mass_kg * lever_m * lever_m,
            cg_height_m: roll_axis_m + RIG_CG_ABOVE_ROLL_AXIS_M,
            roll_axis_height_m: roll_axis_m,
            roll_axis_slope: 0.0,
            lateral_offset_m: 0.0,
            axles: rig_axles,
        }],
        couplings: Vec::new(),
    }
}

/// The road under every wheel at time `t_s` of the drop test, m: a half-cosine fall
/// of [`STEP_HEIGHT_M`] over `run_off_s`, then level.
fn step_road_m(t_s: f64, run_off_s: f64) -> f64 {
    if t_s <= 0.0 {
        0.0
    } else if t_s >= run_off_s {
        -STEP_HEIGHT_M
    } else {
        -0.5 * STEP_HEIGHT_M * (1.0 - (PI * t_s / run_off_s).cos())
    }
}

/// Simulate the drop test on `rig` with the full nonlinear [`Dynamics`] (RK4 with
/// substeps a tenth of the fastest mode's period over 2π and half the fastest
/// damping or friction time constant, which makes it exact to far below the
/// identification's needs) and identify the sprung mass's decay.
pub fn drop_test(rig: &Vehicle) -> Result<(Transient, Decay)> {
    let (transient, run_off_s, _) = simulate_drop(rig)?;
    let decay = identify(
        &transient.time_s,
        &transient.displacement_m,
        -STEP_HEIGHT_M,
        run_off_s,
    );
    Ok((transient, decay))
}

/// The drop test's transient, the time the road takes to fall (s), and the largest
/// roll or pitch of the rig's unit during it (rad: zero but for round-off).
fn simulate_drop(rig: &Vehicle) -> Result<(Transient, f64, f64)> {
    let model = Model::new(rig, 0.0)?;
    let state = model.static_state()?;
    let speed_mps = CREEP_SPEED_KMH / 3.6;
    let dynamics = Dynamics::new(&model, speed_mps)?;
    let run_off_s = STEP_RUN_OFF_M / speed_mps;
    let modes = model.modes()?;
    let f_max_hz = modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max);
    let bounce_hz = modes
        .iter()
        .find(|m| m.name == "bounce")
        .or(modes.first())
        .map_or(1.0, |m| m.frequency_hz);
    let rate_per_s = fastest_damping_rate(&model)?;
    let mut h_s = OUTPUT_INTERVAL_S;
    if f_max_hz > 0.0 {
        h_s = h_s.min(0.1 / (2.0 * PI * f_max_hz));
    }
    if rate_per_s > 0.0 {
        h_s = h_s.min(0.5 / rate_per_s);
    }
    let substeps = (OUTPUT_INTERVAL_S / h_s).ceil().max(1.0) as usize;
    let h_s = OUTPUT_INTERVAL_S / substeps as f64;
    let duration_s = run_off_s + MIN_DURATION_S.max(DURATION_PERIODS / bounce_hz.max(0.1));
    let steps = (duration_s / OUTPUT_INTERVAL_S).ceil() as usize;

    let n = model.n_coords();
    let wheels = dynamics.n_wheels();
    let mut x = vec![0.0; dynamics.nx()];
    x[..n].copy_from_slice(&state.q);
    // The rig unit's bounce, roll and pitch coordinates.
    let coord = |motion| model.unit_coord(0, motion).expect("the rig unit is free");
    let (iz, ith, iphi) = (coord("z"), coord("th"), coord("phi"));
    let z0 = state.q[iz];
    let mut time_s = Vec::with_capacity(steps + 1);
    let mut displacement_m = Vec::with_capacity(steps + 1);
    time_s.push(0.0);
    displacement_m.push(0.0);
    let mut t = 0.0;
    let mut rotation_rad: f64 = 0.0;
    for k in 1..=steps {
        for s in 0..substeps {
            let t0 = (k - 1) as f64 * OUTPUT_INTERVAL_S + s as f64 * h_s;
            let r0 = vec![step_road_m(t0, run_off_s); wheels];
            let r1 = vec![step_road_m(t0 + h_s, run_off_s); wheels];
            x = dynamics.rk4_step(&x, &r0, &r1, h_s);
            t = t0 + h_s;
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::Numerical {
                reason: format!("the drop test of {} blew up at t = {t:.3} s", rig.name),
            });
        }
        time_s.push(k as f64 * OUTPUT_INTERVAL_S);
        displacement_m.push(x[iz] - z0);
        rotation_rad = rotation_rad.max(x[ith].abs()).max(x[iphi].abs());
    }
    Ok((
        Transient {
            time_s,
            displacement_m,
        },
        run_off_s,
        rotation_rad,
    ))
}

/// The largest eigenvalue of `M⁻¹C` with every tyre's damping, the dampers and the
/// friction's steepest slope `F_c/v_c` (and a damper's asymmetry) in `C`, 1/s: the
/// fastest rate an explicit step must resolve besides the modes.
fn fastest_damping_rate(model: &Model) -> Result<f64> {
    let mut c: DMatrix<f64> = model.contact_damping();
    for e in &model.nonlinear {
        let slope = match e.law {
            Law::Friction {
                force_n,
                velocity_m_per_s,
            } => force_n / velocity_m_per_s,
            Law::DamperAsymmetry {
                difference_n_s_per_m,
            } => 0.5 * difference_n_s_per_m.abs(),
        };
        c.ger(slope, &e.jac, &e.jac, 1.0);
    }
    let linv = model.mass_factor_inverse()?;
    let a = &linv * c * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    Ok(a.symmetric_eigenvalues().iter().fold(0.0, |m, &v| v.max(m)))
}

/// Identify frequency and damping in a decaying transient (see the module docs):
/// the extrema of `displacement_m − reference_m` after `from_s` (each located by
/// a parabola through three samples; those below [`PEAK_THRESHOLD`] of the largest
/// dropped; of consecutive ones on the same side of the reference, the largest
/// kept), then the frequency from up to four half periods between the first
/// five, and the mean of `ζ = δ/sqrt(4π² + δ²)` over the pairs of same-direction
/// peaks of the first cycle (`δ = ln(A_i/A_{i+2})`, `i = 0, 1`; with only two
/// extrema, `δ = 2·ln(A_0/A_1)` from the half cycle).
pub fn identify(time_s: &[f64], displacement_m: &[f64], reference_m: f64, from_s: f64) -> Decay {
    let y: Vec<f64> = displacement_m.iter().map(|d| d - reference_m).collect();
    let mut extrema: Vec<(f64, f64)> = Vec::new(); // (time, y)
    for i in 1..y.len().saturating_sub(1) {
        if time_s[i] <= from_s {
            continue;
        }
        let (a, b) = (y[i] - y[i - 1], y[i + 1] - y[i]);
        if !((a > 0.0 && b <= 0.0) || (a < 0.0 && b >= 0.0)) {
            continue;
        }
        let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
        let curvature = y0 - 2.0 * y1 + y2;
        let (p, v) = if curvature != 0.0 {
            let p = (0.5 * (y0 - y2) / curvature).clamp(-1.0, 1.0);
            (p, y1 - 0.25 * (y0 - y2) * p)
        } else {
            (0.0, y1)
        };
        let dt = if p >= 0.0 {
            time_s[i + 1] - time_s[i]
        } else {
            time_s[i] - time_s[i - 1]
        };
        extrema.push((time_s[i] + p * dt, v));
    }
    let largest = extrema.iter().fold(0.0_f64, |m, e| m.max(e.1.abs()));
    let floor = (PEAK_THRESHOLD * largest).max(1e-9);
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for &(t, v) in extrema.iter().filter(|e| e.1.abs() >= floor) {
        match peaks.last_mut() {
            Some(last) if last.1.signum() == v.signum() => {
                if v.abs() > last.1.abs() {
                    *last = (t, v);
                }
            }
            _ => peaks.push((t, v)),
        }
    }
    let count = peaks.len();
    let frequency_hz = (count >= 2).then(|| {
        let k = (count - 1).min(4);
        k as f64 / (2.0 * (peaks[k].0 - peaks[0].0))
    });
    let zeta = |delta: f64| delta / (4.0 * PI * PI + delta * delta).sqrt();
    let (damping_ratio, overdamped) = match count {
        0 | 1 => (1.0, true),
        2 => (
            zeta(2.0 * (peaks[0].1.abs() / peaks[1].1.abs()).ln()),
            false,
        ),
        _ => {
            let pairs = (count - 2).min(2);
            let sum: f64 = (0..pairs)
                .map(|i| zeta((peaks[i].1.abs() / peaks[i + 2].1.abs()).ln()))
                .sum();
            (sum / pairs as f64, false)
        }
    };
    let undamped_frequency_hz = frequency_hz
        .filter(|_| damping_ratio < 1.0)
        .map(|f| f / (1.0 - damping_ratio * damping_ratio).sqrt());
    Decay {
        frequency_hz,
        undamped_frequency_hz,
        damping_ratio,
        overdamped,
        peaks: peaks
            .iter()
            .map(|&(t, v)| Peak {
                time_s: t,
                displacement_m: v + reference_m,
            })
            .collect(),
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    /// The rig is symmetric left–right and fore–aft and the step is under every
    /// wheel: its roll and pitch stay at zero to round-off (the module docs' claim),
    /// here for a load-sharing pair with duals, friction and unequal axles, and an
    /// asymmetric damper, with and without the dampers.
    #[test]
    fn the_step_excites_neither_roll_nor_pitch_of_the_rig() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/vehicles/small_semi.toml"
        ))
        .unwrap();
        let v: Vehicle = toml::from_str(&text).unwrap();
        for g in axle_groups(&v) {
            for dampers in [true, false] {
                let (transient, _, rotation_rad) =
                    simulate_drop(&rig(&v, &g, 8000.0, dampers)).unwrap();
                let swing = transient
                    .displacement_m
                    .iter()
                    .fold(0.0_f64, |m, d| m.max(d.abs()));
                assert!(swing > STEP_HEIGHT_M);
                assert!(rotation_rad < 1e-9, "{:?}: {rotation_rad}", g.axles);
            }
        }
    }

    /// An exact damped cosine `A·e^{−ζωt}·cos(ω_d·t)` about a reference: the
    /// identification returns its `ω_d/2π` and `ζ` (extrema exactly geometric,
    /// half a damped period apart).
    #[test]
    fn identify_recovers_a_damped_cosine() {
        for &(f_n, zeta) in &[(1.5, 0.25), (1.0, 0.05), (3.0, 0.4)] {
            let w = 2.0 * PI * f_n;
            let wd = w * (1.0f64 - zeta * zeta).sqrt();
            let t: Vec<f64> = (0..4000).map(|i| i as f64 * 0.002).collect();
            let d: Vec<f64> = t
                .iter()
                .map(|&t| -0.08 + 0.05 * (-zeta * w * t).exp() * (wd * t).cos())
                .collect();
            let decay = identify(&t, &d, -0.08, 0.01);
            let f = decay.frequency_hz.unwrap();
            assert!((f / (wd / (2.0 * PI)) - 1.0).abs() < 1e-3, "{f}");
            assert!((decay.damping_ratio / zeta - 1.0).abs() < 1e-3);
            assert!((decay.undamped_frequency_hz.unwrap() / f_n - 1.0).abs() < 1e-3);
            assert!(!decay.overdamped);
        }
    }

    #[test]
    fn identify_reports_no_overshoot_as_overdamped() {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.002).collect();
        // Critically damped from a downward velocity: one extremum, no overshoot.
        let d: Vec<f64> = t.iter().map(|&t| -0.05 * t * (-5.0 * t).exp()).collect();
        let decay = identify(&t, &d, 0.0, 0.0);
        assert!(decay.overdamped);
        assert_eq!(decay.damping_ratio, 1.0);
        assert_eq!(decay.frequency_hz, None);
    }
}
