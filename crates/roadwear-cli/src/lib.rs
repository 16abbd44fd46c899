//! The `roadwear` command line: arguments, profile files, plots, outputs.

pub mod formats;
pub mod output;
pub mod plot;
