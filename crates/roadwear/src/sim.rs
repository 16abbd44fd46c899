//! The truck driven over a road at constant speed: tyre forces per station (MODEL.md 3.4, 4, 5).
