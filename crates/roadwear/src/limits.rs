//! Every limit and default of the library, once, each with the reason for it.
//!
//! The modules that check a limit use these constants; the old names
//! (`sim::SPEED_RANGE_KMH`, `study::MIN_SPEED_KMH`, `iri::MAX_DX_M`, …) are kept as
//! aliases of them.

// ---- Inputs a run accepts -------------------------------------------------------

/// Largest crossfall magnitude a model is assembled for, %: the rigid 4x2's lateral
/// tyre model is linear in the crossfall angle, and roads are built with at most
/// a few per cent (superelevation in curves up to about 12 %); ±20 % leaves room
/// for studies without pretending the model holds on a hillside.
pub const MAX_CROSSFALL_PCT: f64 = 20.0;

/// Speeds a run accepts, km/h. Below 1 km/h a kilometre takes an hour of simulated
/// time and the lateral tyre lag (`L/V`) becomes meaningless; above 250 km/h no
/// heavy vehicle drives. Anything outside is refused, not simulated.
pub const SPEED_RANGE_KMH: (f64, f64) = (1.0, 250.0);
/// Slowest speed a run or study accepts, km/h ([`SPEED_RANGE_KMH`]): below it a run
/// is a parked truck, and a speed such as 1e-300 km/h would only make the time step
/// degenerate.
pub const MIN_SPEED_KMH: f64 = SPEED_RANGE_KMH.0;
/// Fastest speed a run or study accepts, km/h ([`SPEED_RANGE_KMH`]).
pub const MAX_SPEED_KMH: f64 = SPEED_RANGE_KMH.1;

/// Largest force exponent `n` of the aggregate `Σ P^n` (checked by the CLI): damage
/// laws in use have 2–12; past 20 a 2·10⁵ N load to the n-th power nears `f64`'s
/// range and the aggregate overflows.
pub const MAX_POWER: f64 = 20.0;

/// Most road realizations of a study: enough for any confidence interval, and a
/// bound on how long a mistyped count can run (and on its seeds).
pub const MAX_REALIZATIONS: usize = 100_000;

// ---- The evaluated section (MODEL.md 4) --------------------------------------------

/// Road driven before the first station, m (MODEL.md 4): the start transient of
/// the slowest mode has decayed well before it.
pub const LEAD_IN_M: f64 = 100.0;
/// Evaluated length after the lead-in, m (MODEL.md 4: 1 km, the paper's section).
pub const LENGTH_M: f64 = 1000.0;
/// Road generated after the evaluated section by default, m: the front axle reads
/// the road a wheelbase ahead of the rear one, so the road must go on past the
/// last station.
pub const TAIL_M: f64 = 10.0;
/// Road a generated road has at least beyond a wheelbase past the last station, m
/// (see [`road_tail_m`]).
pub const TAIL_PAST_WHEELBASE_M: f64 = 1.0;

/// The tail a generated road needs for a vehicle of wheelbase `wheelbase_m` when
/// `tail_m` is asked for: at least the wheelbase plus [`TAIL_PAST_WHEELBASE_M`], so
/// the front axle has road under it at the last station (`max(tail, W + 1 m)`).
pub fn road_tail_m(tail_m: f64, wheelbase_m: f64) -> f64 {
    tail_m.max(wheelbase_m + TAIL_PAST_WHEELBASE_M)
}

// ---- Sample spacings -------------------------------------------------------------

/// Largest sample spacing the IRI accepts, m.
///
/// The golden car's wheel hop (√((k1+k2)/μ)/2π ≈ 11 Hz) is at 2 m wavelength
/// at 80 km/h, 0.5 cycles/m; the IRI's response is small beyond about 1
/// cycle/m. A spacing of 0.5 m still samples the wheel-hop wavelength four
/// times (Nyquist 1 cycle/m) — the World Bank's Class 2 profile interval
/// (WTP-46) — and takes the common survey spacings, 0.25 m and LTPP's 1 ft
/// (0.3048 m). Beyond it the Nyquist frequency falls into the band the IRI
/// measures and the index would miss roughness. Above 0.25 m the 250 mm moving
/// average spans one interval (`K = 1`): the input is the slope between
/// consecutive samples. (The vehicle simulation warns about coarse spacings
/// separately.)
pub const MAX_IRI_DX_M: f64 = 0.5;
/// Smallest sample spacing the IRI accepts, m: below 0.1 mm the 250 mm moving
/// average would span millions of samples (and its sample count could overflow);
/// no profiler samples that finely.
pub const MIN_IRI_DX_M: f64 = 1e-4;
/// Most samples a generated road may have: a memory guard (two tracks of 10⁸
/// samples are 1.6 GB), far past 1 km at 0.05 m (22 000 samples).
pub const MAX_SAMPLES: usize = 100_000_000;
/// Largest spacing of a generated road, m: synthesis keeps to the IRI's 250 mm
/// moving-average base (measured profiles may be coarser, up to [`MAX_IRI_DX_M`]).
pub const MAX_GENERATE_DX_M: f64 = 0.25;

// ---- A run that blew up ------------------------------------------------------------

/// A tyre force above this multiple of its static load ends the run as blown up: no
/// road a truck survives gives a hundred times the static load.
pub const MAX_FORCE_RATIO: f64 = 100.0;
/// A tyre compressed by more than this, or a wheel this far above the road, ends the
/// run as blown up, m: the vehicle has left the road (or the numbers have).
pub const MAX_DEFLECTION_M: f64 = 1.0;

// ---- Vehicle parameters ------------------------------------------------------------

/// Largest static tyre deflection accepted, m (real truck tyres: 20–50 mm).
pub const MAX_TYRE_DEFLECTION_M: f64 = 0.25;
/// Largest static suspension deflection accepted, m (soft air springs: up to ~0.3 m).
pub const MAX_SPRING_DEFLECTION_M: f64 = 1.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tail_covers_a_wheelbase_and_a_metre() {
        // A 4.7 m wheelbase keeps the default 10 m; a 12 m one needs 13 m.
        assert_eq!(road_tail_m(TAIL_M, 4.7), 10.0);
        assert_eq!(road_tail_m(TAIL_M, 12.0), 13.0);
        assert_eq!(road_tail_m(0.0, 4.0), 5.0);
    }
}
