//! `roadwear simulate`'s flags and their value parsers.

use std::path::PathBuf;

use clap::{ArgGroup, Args};

use crate::commands::vehicle::crossfall_pct;
use crate::commands::{non_negative_f64, positive_f64};
use crate::formats::Channel;

/// Default lead-in before the evaluated section, m (MODEL.md 4).
pub const DEFAULT_LEAD_IN_M: f64 = roadwear::limits::LEAD_IN_M;
/// Default evaluated length, m (MODEL.md 4).
pub const DEFAULT_LENGTH_M: f64 = roadwear::limits::LENGTH_M;
/// Largest force exponent accepted (`P^n` of a 40 kN load overflows near n = 67).
pub const MAX_POWER: f64 = roadwear::limits::MAX_POWER;

/// `roadwear simulate`: exactly one of `--road`, `--iri`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("road_source").required(true).args(["road", "iri"])))]
pub struct SimulateArgs {
    /// Road profile file (.csv or .erd); a one-track file drives both wheel paths.
    #[arg(long, value_name = "FILE")]
    pub road: Option<PathBuf>,
    /// Synthesize an ISO 8608 dual-track road whose left track has this IRI over the section, m/km.
    #[arg(long, value_name = "M_PER_KM", value_parser = positive_f64, allow_negative_numbers = true)]
    pub iri: Option<f64>,
    /// Random seed of the synthesized road (with --iri; default 1).
    #[arg(long, value_name = "N", conflicts_with = "road")]
    pub seed: Option<u64>,
    /// Forward speed, km/h (1 to 250).
    #[arg(long, value_name = "KMH", value_parser = speed_arg, allow_negative_numbers = true)]
    pub speed: f64,
    /// Road crossfall, %, positive when the road falls to the left (within ±20); constant along the road.
    #[arg(long, value_name = "PCT", value_parser = crossfall_pct, allow_negative_numbers = true)]
    pub crossfall: Option<f64>,
    /// Crossfall and curvature along the road (MODEL.md 7.2): a CSV `distance_m,crossfall_pct[,curvature_1_per_m|radius_m][,latitude_deg,longitude_deg]` in the road's chainage, interpolated linearly (instead of --crossfall; a road file's own geometry columns or OpenCRG banking are used when neither is given).
    #[arg(long, value_name = "FILE", conflicts_with = "crossfall")]
    pub geometry: Option<PathBuf>,
    /// OpenCRG road files: half the distance between the two wheel paths, m (default 1: the paths 1 m either side of the lane centre).
    #[arg(long = "crg-offset", value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub crg_offset: Option<f64>,
    /// OpenCRG road files: the lane centre's lateral position from the reference line, m, positive to the left (default 0).
    #[arg(long = "lane-centre", value_name = "M", allow_negative_numbers = true)]
    pub lane_centre: Option<f64>,
    /// Vehicle file (TOML, any subset of the keys of `roadwear vehicle template`); default: Table 3-1.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Force exponent n of the aggregate Σ P^n (the fourth-power law by default).
    #[arg(long, value_name = "N", default_value_t = 4.0, value_parser = power_arg, allow_negative_numbers = true)]
    pub power: f64,
    /// Road before the evaluated section, not evaluated, m (default 100; at least the wheelbase).
    #[arg(long = "lead-in", value_name = "M", value_parser = non_negative_f64, allow_negative_numbers = true)]
    pub lead_in: Option<f64>,
    /// Length of the evaluated section, m (default: 1000 on a synthesized road; on a road file its recorded section, else all of it after the lead-in).
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub length: Option<f64>,
    /// Evaluated section of a road file in its own chainage, m (the run starts the lead-in before it, or at the road's start).
    #[arg(long, value_name = "FROM_M:TO_M", value_parser = crate::commands::road::parse_section_arg, allow_hyphen_values = true, conflicts_with_all = ["length", "iri"])]
    pub section: Option<(f64, f64)>,
    /// The road file's channel to use as the left wheel path: a name (case-insensitive) or a 1-based number (default: the channel named left, else the first).
    #[arg(long = "left-channel", value_name = "NAME|INDEX", requires = "road")]
    pub left_channel: Option<Channel>,
    /// The road file's channel to use as the right wheel path (as --left-channel).
    #[arg(long = "right-channel", value_name = "NAME|INDEX", requires = "road")]
    pub right_channel: Option<Channel>,
    /// Also cut the section into segments of this length, m, and write `segments.csv` and `segments.svg`/`.png` (MODEL.md 7.3; the last segment may be shorter).
    #[arg(long, value_name = "METRES", value_parser = positive_f64, allow_negative_numbers = true)]
    pub segment: Option<f64>,
    /// Write into a non-empty output directory (files in it may be replaced).
    #[arg(long)]
    pub force: bool,
    /// Table formats (`--format`, `--csv-comments`).
    #[command(flatten)]
    pub tables: crate::tables::TableArgs,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
}

/// Lowest speed accepted, km/h (the simulator's limit, [`roadwear::sim::SPEED_RANGE_KMH`]).
pub const MIN_SPEED_KMH: f64 = roadwear::sim::SPEED_RANGE_KMH.0;
/// Highest speed accepted, km/h (the simulator's limit).
pub const MAX_SPEED_KMH: f64 = roadwear::sim::SPEED_RANGE_KMH.1;

/// clap value parser: a speed in [[`MIN_SPEED_KMH`], [`MAX_SPEED_KMH`]] km/h.
pub fn speed_arg(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if (MIN_SPEED_KMH..=MAX_SPEED_KMH).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "expected a speed from {MIN_SPEED_KMH} to {MAX_SPEED_KMH} km/h"
        ))
    }
}

/// clap value parser: a force exponent in (0, [`MAX_POWER`]].
pub(super) fn power_arg(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if v <= MAX_POWER {
        Ok(v)
    } else {
        Err(format!("expected an exponent in (0, {MAX_POWER}]"))
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn power_flag() {
        assert_eq!(power_arg("4"), Ok(4.0));
        assert!(power_arg("0").is_err());
        assert!(power_arg("21").unwrap_err().contains("(0, 20]"));
    }
}
