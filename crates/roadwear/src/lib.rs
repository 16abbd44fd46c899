//! # roadwear
//!
//! Dynamic road wear of a rigid 4x2 heavy vehicle on a dual-track road with
//! crossfall, after Steyn et al. (HVTT16) with the conventions of
//! `shared/spec/MODEL.md`:
//!
//! - [`limits`]: every limit and default (speeds, crossfall, section, spacings), once;
//! - [`road`]: ISO 8608 dual-track synthesis, IRI (ASTM E1926), spectra;
//! - [`vehicle`]: the 8-DOF pitch–roll truck, its static equilibrium and modes;
//! - [`sim`]: the truck driven over a road, tyre forces per road station;
//! - [`damage`]: aggregate n-th power forces, 95th percentiles, DAFC, DLC;
//! - [`segments`]: the criteria, ESALs and IRI per segment of a section (MODEL.md 7.3);
//! - [`stats`]: mean, standard deviation, numpy percentiles, spreads over realizations;
//! - [`study`]: sweeps over roughness, crossfall and speed (the paper's Table 5-1).
//!
//! The library does no file I/O: the `roadwear` CLI reads and writes files.

// Index loops mirror the matrix algebra of MODEL.md (q[i], M[i][j]); iterator
// chains would hide it.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod damage;
pub mod error;
pub mod evaluate;
pub mod figures;
pub mod fmt;
pub mod limits;
pub mod named;
pub mod network;
pub mod paper;
pub mod reference;
pub mod road;
pub mod segments;
pub mod sim;
pub mod stats;
pub mod stream;
pub mod study;
pub mod vehicle;
pub mod warnings;

pub use damage::Criteria;
pub use error::{Error, Result};
pub use evaluate::{RunReport, Scenario, Stations, evaluate, evaluate_on};
pub use road::Profile;
pub use sim::Run;
pub use vehicle::VehicleParams;
pub use warnings::Warning;

/// Gravitational acceleration, m/s² (MODEL.md 1).
pub const G_M_S2: f64 = 9.81;
