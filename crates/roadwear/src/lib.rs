//! # roadwear
//!
//! Dynamic road wear of heavy vehicles of any layout on dual-track roads with
//! crossfall and curves, after Steyn et al. (HVTT16) with the conventions of
//! `shared/spec/MODEL.md`:
//!
//! - [`limits`]: every limit and default (speeds, crossfall, section, spacings), once;
//! - [`road`]: ISO 8608 dual-track synthesis, IRI (ASTM E1926), spectra;
//! - [`vehicle`]: vehicles of any layout (MODEL.md 6), their statics, modes and the road-friendliness check;
//! - [`sim`]: a vehicle driven over a road (crossfall and curvature along it), wheel forces per station;
//! - [`damage`]: aggregate n-th power forces, 95th percentiles, DAFC, DLC;
//! - [`segments`]: the criteria, ESALs and IRI per segment of a section (MODEL.md 7.3);
//! - [`network`]: a network's sections under a fleet, the fleet's ESALs per day per segment;
//! - [`stream`]: a section too long to hold, read, run and summarized a block at a time;
//! - [`stats`]: mean, standard deviation, numpy percentiles, spreads over realizations;
//! - [`sensitivity`]: one-at-a-time and Morris designs and their estimators;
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
pub mod sensitivity;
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
