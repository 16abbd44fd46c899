//! The road and the stations of a run, from the flags: a road file (its
//! recorded section, `--section`, `--lead-in`/`--length`) or a synthesized road.

use roadwear::Stations;
use roadwear::road::iso8608::{RoadSpec, Roughness, generate};
use roadwear::road::{Geometry, Profile};
use serde::Serialize;

use super::*;
use crate::CliError;
use crate::formats::{self, ChannelChoice, fmt_f64};

/// Where the road came from, as recorded in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RoadSource {
    /// The `--road` file, as given.
    File(String),
    /// The generator settings of `--iri`.
    Generated(GeneratorSettings),
}

/// The synthesized road's settings (MODEL.md 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneratorSettings {
    /// `iso8608`.
    pub generator: String,
    /// Target IRI of the left track over the section, m/km.
    pub iri_m_per_km: f64,
    /// Random seed.
    pub seed: u64,
    /// Lead-in, m.
    pub lead_in_m: f64,
    /// Evaluated length, m.
    pub length_m: f64,
    /// Road after the section, m.
    pub tail_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// ISO 8608 waviness.
    pub waviness: f64,
    /// Distance between the tracks, m.
    pub track_width_m: f64,
    /// Coherence model of the two tracks.
    pub coherence: String,
}

/// The road, the stations and the warnings found while setting them up.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The profile driven over.
    pub profile: Profile,
    /// Where it came from.
    pub source: RoadSource,
    /// The stations to evaluate.
    pub stations: Stations,
    /// Crossfall and curvature along the road (constant: `--crossfall`).
    pub geometry: Geometry,
    /// Where a varying geometry came from (`None`: `--crossfall`).
    pub geometry_source: Option<String>,
    /// Warnings so far.
    pub warnings: Vec<String>,
}

/// Record a warning and print it on stderr.
pub(super) fn warn(warnings: &mut Vec<String>, msg: String) {
    eprintln!("roadwear: warning: {msg}");
    warnings.push(msg);
}

/// The flag errors that need the vehicle: `--lead-in` at least the wheelbase.
pub(super) fn check_lead_in(lead_in_m: f64, wheelbase_m: f64) -> Result<(), CliError> {
    if lead_in_m < wheelbase_m - 1e-9 {
        return Err(CliError::input(format!(
            "--lead-in {}: expected at least the wheelbase, {} m (the front axle starts that far into the road)",
            fmt_f64(lead_in_m),
            fmt_f64(wheelbase_m)
        )));
    }
    Ok(())
}

/// Road, stations and early warnings for `args` and a truck of `wheelbase_m`.
pub fn setup(args: &SimulateArgs, wheelbase_m: f64) -> anyhow::Result<Setup> {
    let mut warnings = Vec::new();
    if let Some(l) = args.lead_in {
        check_lead_in(l, wheelbase_m)?;
    }
    if let Some(l) = args.length
        && l < RoadSpec::default().dx_m.min(1.0)
        && args.iri.is_some()
    {
        return Err(CliError::input(format!(
            "--length {}: expected at least one sample spacing of the synthesized road, {} m",
            fmt_f64(l),
            RoadSpec::default().dx_m
        ))
        .into());
    }
    let mut file_geometry = None;
    let (profile, source, stations) = match (&args.road, args.iri) {
        (None, Some(iri)) => {
            let lead_in = args.lead_in.unwrap_or(DEFAULT_LEAD_IN_M);
            check_lead_in(lead_in, wheelbase_m)?;
            let length = args.length.unwrap_or(DEFAULT_LENGTH_M);
            let spec = RoadSpec {
                roughness: Roughness::Iri(iri),
                seed: args.seed.unwrap_or(RoadSpec::default().seed),
                length_m: length,
                lead_in_m: lead_in,
                tail_m: roadwear::limits::road_tail_m(roadwear::limits::TAIL_M, wheelbase_m),
                ..RoadSpec::default()
            };
            let profile = generate(&spec)?;
            let stations = Stations::LeadIn {
                lead_in_m: lead_in,
                length_m: Some(length),
            };
            let source = RoadSource::Generated(GeneratorSettings {
                generator: "iso8608".into(),
                iri_m_per_km: iri,
                seed: spec.seed,
                lead_in_m: spec.lead_in_m,
                length_m: spec.length_m,
                tail_m: spec.tail_m,
                dx_m: spec.dx_m,
                waviness: spec.waviness,
                track_width_m: spec.track_width_m,
                coherence: spec.coherence.name().into(),
            });
            (profile, source, stations)
        }
        (Some(path), None) => {
            let choice = ChannelChoice {
                left: args.left_channel.clone(),
                right: args.right_channel.clone(),
            };
            let crg = formats::crg::CrgOptions {
                offset_m: args.crg_offset.unwrap_or(1.0),
                v_centre_m: args.lane_centre.unwrap_or(0.0),
            };
            let read = formats::read_road_with(path, &choice, &crg)?;
            let name = path.display().to_string();
            for note in &read.notes {
                warn(&mut warnings, format!("{name}: {note}"));
            }
            let profile = read.profile;
            file_geometry = read.geometry.map(|g| (g, name.clone()));
            let stations = file_stations(args, &profile, wheelbase_m, &name, &mut warnings)?;
            (profile, RoadSource::File(name), stations)
        }
        // clap's group makes exactly one of them present.
        _ => {
            return Err(
                CliError::input("expected exactly one of --road FILE and --iri M_PER_KM").into(),
            );
        }
    };
    let (geometry, geometry_source) = match (args.crossfall, &args.geometry, file_geometry) {
        (_, Some(path), from_file) => {
            if let Some((_, name)) = from_file {
                warn(
                    &mut warnings,
                    format!(
                        "{name}: its own crossfall/curvature is replaced by --geometry {}",
                        path.display()
                    ),
                );
            }
            let (g, notes) = roadwear_io::geometry::read_geometry_noted(path)?;
            for note in notes {
                warn(&mut warnings, format!("{}: {note}", path.display()));
            }
            (g, Some(path.display().to_string()))
        }
        (Some(c), None, from_file) => {
            if let Some((_, name)) = from_file {
                warn(
                    &mut warnings,
                    format!(
                        "{name}: its own crossfall/curvature is replaced by --crossfall {}",
                        fmt_f64(c)
                    ),
                );
            }
            (Geometry::constant(c)?, None)
        }
        (None, None, Some((g, name))) => (g, Some(name)),
        (None, None, None) => {
            return Err(CliError::input(
                "expected --crossfall PCT or --geometry FILE (or a road file with crossfall_pct columns, or an OpenCRG file)",
            )
            .into());
        }
    };
    Ok(Setup {
        profile,
        source,
        stations,
        geometry,
        geometry_source,
        warnings,
    })
}

/// The stations on a road file (see the module docs), with the flag errors named
/// for the flags the user gave (the library checks the rest, by field).
fn file_stations(
    args: &SimulateArgs,
    profile: &Profile,
    wheelbase_m: f64,
    name: &str,
    warnings: &mut Vec<String>,
) -> Result<Stations, CliError> {
    let last_reached = roadwear::sim::last_station_m(profile, wheelbase_m);
    let hm = |x: f64| roadwear::fmt::human_m(x, profile.dx_m);
    let recorded = if args.lead_in.is_none() && args.length.is_none() && args.section.is_none() {
        profile.section_m
    } else {
        None
    };
    let lead_in = args.lead_in.unwrap_or(DEFAULT_LEAD_IN_M);
    if let Some((a, b)) = args.section {
        let inside = |x: f64| x >= profile.start_m + wheelbase_m - 1e-9 && x <= last_reached + 1e-9;
        if !(inside(a) && inside(b) && a < b) {
            return Err(CliError::input(format!(
                "--section {}:{}: expected a section inside {}–{} m, the part of {name} both axles reach after a wheelbase ({} m) of road",
                hm(a),
                hm(b),
                hm(profile.start_m + wheelbase_m),
                hm(last_reached),
                hm(wheelbase_m)
            )));
        }
        return Ok(Stations::Section {
            from_m: a,
            to_m: b,
            lead_in_m: lead_in,
        });
    }
    if let Some((a, b)) = recorded {
        if a - profile.start_m < wheelbase_m - 1e-9 {
            return Err(CliError::input(format!(
                "{name}: its recorded section {}–{} m starts {} m into the road, less than the wheelbase ({} m); pass --section or --lead-in",
                hm(a),
                hm(b),
                hm(a - profile.start_m),
                hm(wheelbase_m)
            )));
        }
        if b > last_reached + 0.5 * profile.dx_m {
            // A vehicle longer than the road's tail after its recorded section.
            let shortened = roadwear::warnings::Warning::SectionShortened {
                asked_m: (a, b),
                got_m: (a, last_reached),
                road_end_m: profile.end_m(),
            };
            warn(warnings, format!("{name}: {shortened}"));
        }
        return Ok(Stations::Section {
            from_m: a,
            to_m: b.min(last_reached),
            lead_in_m: a - profile.start_m,
        });
    }
    check_lead_in(lead_in, wheelbase_m)?;
    if let Some(l) = args.length
        && l < profile.dx_m
    {
        return Err(CliError::input(format!(
            "--length {}: expected at least one sample spacing of {name}, {} m",
            fmt_f64(l),
            hm(profile.dx_m)
        )));
    }
    // The lead-in as the user gave it, or the default, named truthfully.
    if profile.start_m + lead_in + profile.dx_m > last_reached + 1e-9 {
        let which = match args.lead_in {
            Some(l) => format!("--lead-in {}", hm(l)),
            None => format!("the default lead-in of {} m", hm(DEFAULT_LEAD_IN_M)),
        };
        return Err(CliError::input(format!(
            "{which}: {name} runs {}–{} m, so no section both axles reach is left after {} m (the last station is at {} m, a wheelbase before the road's end; a shorter --lead-in of at least {} m may do)",
            hm(profile.start_m),
            hm(profile.end_m()),
            hm(profile.start_m + lead_in),
            hm(last_reached),
            hm(wheelbase_m)
        )));
    }
    // Without --length: the whole road after the lead-in.
    Ok(Stations::LeadIn {
        lead_in_m: lead_in,
        length_m: args.length,
    })
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn lead_in_must_cover_the_wheelbase() {
        assert!(check_lead_in(3.5, 3.5).is_ok());
        let e = check_lead_in(1.0, 3.5).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--lead-in 1: expected at least the wheelbase, 3.5 m"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }
}
