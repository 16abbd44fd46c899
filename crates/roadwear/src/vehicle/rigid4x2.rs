//! The 8-DOF rigid 4x2 truck of MODEL.md 3: mass matrix, element Jacobians, statics, modes.
