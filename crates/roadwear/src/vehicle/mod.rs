//! The rigid 4x2 truck: parameters (Table 3-1), equations of motion, statics and modes (MODEL.md 3).

pub mod params;
pub mod rigid4x2;

pub use params::VehicleParams;

pub use rigid4x2::{Mode, Model, StaticState};
