//! The stations: station forces picked out of the per-step forces as the steps go
//! by, or interpolated from the kept history when stations fall between steps.

use super::Simulator;

/// Collects the station forces from the per-step forces. When every station lies on
/// the time grid for both axles (the usual case) they are picked out as the steps go
/// by, with no per-step history; otherwise the history is kept and interpolated.
pub(super) enum Sampler {
    OnGrid {
        /// Step at which the rear axle passes its next station.
        next_rear: usize,
        /// Step at which the front axle passes its next station (a wheelbase earlier).
        next_front: usize,
        /// Steps per station.
        ratio: usize,
        n_stations: usize,
        step: usize,
        section_m: (f64, f64),
        station_dx_m: f64,
        force_n: [Vec<f64>; 4],
    },
    Interpolate {
        history: Vec<[f64; 4]>,
        section_m: (f64, f64),
        station_dx_m: f64,
    },
}

impl Sampler {
    pub(super) fn new(
        sim: &Simulator,
        start_m: f64,
        section_m: (f64, f64),
        station_dx_m: f64,
        steps: usize,
    ) -> Sampler {
        let h = sim.step_m;
        let (from, to) = section_m;
        let n_stations = ((to - from) / station_dx_m + 1e-6).floor() as usize + 1;
        let u_rear = (from - start_m) / h;
        let lag = sim.model.params.wheelbase_m() / h;
        let ratio = station_dx_m / h;
        let whole = |v: f64| (v - v.round()).abs() < 1e-9 && v.round() >= 0.0;
        if whole(u_rear) && whole(u_rear - lag) && whole(ratio) && ratio.round() >= 1.0 {
            let (i0, lag) = (u_rear.round() as usize, lag.round() as usize);
            Sampler::OnGrid {
                next_rear: i0,
                next_front: i0 - lag,
                ratio: ratio.round() as usize,
                n_stations,
                step: 0,
                section_m,
                station_dx_m,
                force_n: std::array::from_fn(|_| Vec::with_capacity(n_stations)),
            }
        } else {
            Sampler::Interpolate {
                history: Vec::with_capacity(steps + 1),
                section_m,
                station_dx_m,
            }
        }
    }

    /// The forces of the next time step.
    #[inline]
    pub(super) fn push(&mut self, f: [f64; 4]) {
        match self {
            Sampler::OnGrid {
                next_rear,
                next_front,
                ratio,
                n_stations,
                step,
                force_n,
                ..
            } => {
                let k = *step;
                *step += 1;
                // Rear tyres pass station s at step i0 + s·ratio, front ones `lag` steps earlier.
                if k == *next_rear && force_n[2].len() < *n_stations {
                    force_n[2].push(f[2]);
                    force_n[3].push(f[3]);
                    *next_rear += *ratio;
                }
                if k == *next_front && force_n[0].len() < *n_stations {
                    force_n[0].push(f[0]);
                    force_n[1].push(f[1]);
                    *next_front += *ratio;
                }
            }
            Sampler::Interpolate { history, .. } => history.push(f),
        }
    }

    /// Station distances and forces.
    pub(super) fn finish(self, sim: &Simulator, start_m: f64) -> (Vec<f64>, [Vec<f64>; 4]) {
        match self {
            Sampler::OnGrid {
                n_stations,
                section_m,
                station_dx_m,
                force_n,
                ..
            } => {
                let distance_m = (0..n_stations)
                    .map(|s| section_m.0 + s as f64 * station_dx_m)
                    .collect();
                (distance_m, force_n)
            }
            Sampler::Interpolate {
                history,
                section_m,
                station_dx_m,
            } => sim.sample_stations(&history, start_m, section_m, station_dx_m),
        }
    }
}

impl Simulator {
    /// Sample a per-step force history at the stations: the rear axle passes
    /// station `x` at step `(x − start)/h`, the front one `W/h` steps earlier.
    fn sample_stations(
        &self,
        history: &[[f64; 4]],
        start_m: f64,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> (Vec<f64>, [Vec<f64>; 4]) {
        let w = self.model.params.wheelbase_m();
        let h = self.step_m;
        let (from, to) = section_m;
        let n_stations = ((to - from) / station_dx_m + 1e-6).floor() as usize + 1;
        let mut distance_m = Vec::with_capacity(n_stations);
        let mut force_n: [Vec<f64>; 4] = std::array::from_fn(|_| Vec::with_capacity(n_stations));
        for s in 0..n_stations {
            let x = from + s as f64 * station_dx_m;
            distance_m.push(x);
            for (axle, offset) in [(0usize, w), (1usize, 0.0)] {
                let u = (x - start_m - offset) / h;
                let i = (u + 1e-9).floor() as usize;
                let frac = (u - i as f64).max(0.0);
                for side in 0..2 {
                    let t = 2 * axle + side;
                    let f0 = history[i][t];
                    let f = if frac < 1e-9 || i + 1 >= history.len() {
                        f0
                    } else {
                        f0 + frac * (history[i + 1][t] - f0)
                    };
                    force_n[t].push(f);
                }
            }
        }
        (distance_m, force_n)
    }
}
