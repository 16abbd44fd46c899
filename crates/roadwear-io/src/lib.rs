//! roadwear's file formats, as a library: road profiles (CSV and ERD),
//! vehicle files and study files (TOML), the vehicle presets; tables (CSV, JSON)
//! with one writer per format ([`table`]); road geometry CSV ([`geometry`]) and
//! OpenCRG road surfaces ([`profile::crg`]).
//!
//! The parsers are pure functions of text (so they can be fuzzed and
//! property-tested); the `read_*`/`load_*` functions are thin file wrappers
//! that bound what they read and add the path to errors. Writing a file
//! (atomically, with `--force`) is the caller's business: the writers here
//! return text.
//!
//! Every reader reports the same shape of error, [`FileError`]: where (path,
//! line) and what (the field, what was found, what was expected), on one
//! line: `road.csv:12: field `left_m`: found `NaN`, expected a finite number`.
//!
//! # Example
//!
//! Read a CSV profile from a string and compute its IRI:
//!
//! ```
//! use roadwear_io::profile::{self, Format};
//!
//! let mut text = String::from("distance_m,elevation_m\n");
//! for i in 0..2001 {
//!     let x = i as f64 * 0.05;
//!     text.push_str(&format!("{x},{}\n", 1e-3 * (x * 0.7).sin()));
//! }
//! let road = profile::parse(&text, Format::Csv).unwrap();
//! assert_eq!(road.dx_m, 0.05);
//! let iri = roadwear::road::iri::iri_m_per_km(road.left(), road.dx_m).unwrap();
//! assert!(iri > 0.0);
//!
//! // A bad value names its line and field.
//! let e = profile::parse("distance_m,elevation_m\n0,1\n0.05,NaN\n", Format::Csv).unwrap_err();
//! assert_eq!(e.to_string(), "3: field `elevation_m`: found `NaN`, expected a finite number");
//! ```

#![warn(missing_docs)]

pub mod coherence_table;
mod error;
pub mod geometry;
pub mod network_file;
pub mod number;
pub mod presets;
pub mod profile;
pub mod study_file;
pub mod table;
mod text;
pub mod vehicle_file;

pub use error::{FileError, Found, Problem};
pub use number::fmt_f64;
pub use text::one_line;
pub use vehicle_file::resolve_vehicle;
