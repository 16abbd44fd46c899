//! `roadwear road generate`: an ISO 8608 road (MODEL.md 2.1–2.3) into a profile
//! file, with given statistics or (`--like`) those fitted to a measured pair.

use std::path::PathBuf;
use std::sync::Arc;

use clap::{ArgGroup, Args, ValueEnum};
use roadwear::fmt::{human_m, human_sig};
use roadwear::road::fit::{LikeFit, fit_like};
use roadwear::road::iri::iri_m_per_km;
use roadwear::road::iso8608::{ISO_BAND_CYCLES_PER_M, generate};
use roadwear::road::{Coherence, CoherenceTable, IsoClass, RoadSpec, Roughness};

use super::*;
use crate::CliError;
use crate::commands::{non_negative_f64, positive_f64, print_stdout};
use crate::formats::{self, Channel, ChannelChoice, Format};
use crate::output;

/// `--coherence`: a model's name or a table file.
#[derive(Debug, Clone, PartialEq)]
pub enum CoherenceChoice {
    /// One of the models.
    Model(CoherenceArg),
    /// A `n_cycles_per_m,coherence` CSV of γ².
    Table(PathBuf),
}

fn parse_coherence(s: &str) -> Result<CoherenceChoice, String> {
    match CoherenceArg::from_str(s, true) {
        Ok(m) => Ok(CoherenceChoice::Model(m)),
        Err(_) if s.to_ascii_lowercase().ends_with(".csv") => {
            Ok(CoherenceChoice::Table(PathBuf::from(s)))
        }
        Err(_) => Err(
            "expected isotropic, independent, identical or a coherence table FILE.csv".to_string(),
        ),
    }
}

/// `roadwear road generate`: exactly one of `--iri`, `--class`, `--gd0`, `--like`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("roughness").required(true).args(["iri", "class", "gd0", "like"])))]
pub struct GenerateArgs {
    /// Target IRI of the left track over the evaluated section, m/km (the right track gets the same scale).
    #[arg(long, value_name = "M_PER_KM", value_parser = positive_f64, allow_negative_numbers = true)]
    pub iri: Option<f64>,
    /// ISO 8608 class A..H (its geometric-mean G_d(n0)).
    #[arg(long, value_name = "A..H", value_parser = parse_class)]
    pub class: Option<IsoClass>,
    /// G_d(n0) at n0 = 0.1 cycles/m, m³.
    #[arg(long, value_name = "M3", value_parser = positive_f64, allow_negative_numbers = true)]
    pub gd0: Option<f64>,
    /// A road like this measured profile (any file `road analyze` reads): its
    /// G_d(n0) and w (least squares on the log Welch PSD of both tracks over the ISO
    /// band the file resolves, each track detrended) and its coherence γ² (binned ten
    /// to a decade, bias-corrected); its section's length and spacing unless
    /// --length/--dx are given. The fitted numbers go to stderr and the file's notes.
    #[arg(long, value_name = "FILE")]
    pub like: Option<PathBuf>,
    /// With --like: the file's channel to use as the left wheel path (as `road analyze`).
    #[arg(long = "left-channel", value_name = "NAME|INDEX", requires = "like")]
    pub left_channel: Option<Channel>,
    /// With --like: the file's channel to use as the right wheel path.
    #[arg(long = "right-channel", value_name = "NAME|INDEX", requires = "like")]
    pub right_channel: Option<Channel>,
    /// ISO 8608 waviness w; with --like, the fitted one [default: 2].
    #[arg(long, value_name = "W", value_parser = positive_f64, allow_negative_numbers = true,
          conflicts_with = "like")]
    pub waviness: Option<f64>,
    /// Length of the evaluated section, m; with --like, the measured section's [default: 1000].
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub length: Option<f64>,
    /// Road before the evaluated section, m.
    #[arg(long = "lead-in", value_name = "M", default_value_t = RoadSpec::default().lead_in_m,
          value_parser = non_negative_f64, allow_negative_numbers = true)]
    pub lead_in: f64,
    /// Sample spacing, m; with --like, the measured one [default: 0.05].
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub dx: Option<f64>,
    /// Distance between the two tracks, m.
    #[arg(long = "track-width", value_name = "M", default_value_t = RoadSpec::default().track_width_m,
          value_parser = positive_f64, allow_negative_numbers = true)]
    pub track_width: f64,
    /// Coherence between the tracks: isotropic, independent, identical, or a table
    /// FILE.csv with columns n_cycles_per_m,coherence holding the magnitude-squared
    /// coherence γ² = |G_LR|²/(G_LL·G_RR) (as `road analyze` reports it), linear in
    /// ln n between rows, held beyond them; with --like, the fitted one [default: isotropic].
    #[arg(long, value_name = "MODEL|FILE.csv", value_parser = parse_coherence)]
    pub coherence: Option<CoherenceChoice>,
    /// Random seed: the same seed gives the same road on every machine.
    #[arg(long, value_name = "N", default_value_t = RoadSpec::default().seed)]
    pub seed: u64,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Output profile: .csv or .erd.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub out: PathBuf,
}

impl GenerateArgs {
    /// The road these flags ask for, the coherence given (a `--like` fit's
    /// numbers come in through `fit`).
    pub fn spec(&self, coherence: Coherence, fit: Option<&LikeFit>) -> RoadSpec {
        let d = RoadSpec::default();
        let roughness = match (self.iri, self.class, self.gd0, fit) {
            (Some(iri), _, _, _) => Roughness::Iri(iri),
            (_, Some(c), _, _) => Roughness::Class(c),
            (_, _, Some(g), _) => Roughness::Gd0(g),
            (_, _, _, Some(f)) => Roughness::Gd0(f.gd0_m3),
            // clap's required group rules this out; keep the library default otherwise
            _ => d.roughness,
        };
        let dx_m = self.dx.or(fit.map(|f| f.dx_m)).unwrap_or(d.dx_m);
        RoadSpec {
            roughness,
            waviness: self
                .waviness
                .or(fit.map(|f| f.waviness))
                .unwrap_or(d.waviness),
            length_m: self
                .length
                .or(fit.map(|f| f.length_m))
                .unwrap_or(d.length_m),
            lead_in_m: self.lead_in,
            dx_m,
            track_width_m: self.track_width,
            // A measured spacing may not resolve ISO's upper band edge: the band stops at Nyquist.
            band_cycles_per_m: match fit {
                Some(_) => (
                    ISO_BAND_CYCLES_PER_M.0,
                    ISO_BAND_CYCLES_PER_M.1.min(0.5 / dx_m),
                ),
                None => d.band_cycles_per_m,
            },
            coherence,
            seed: self.seed,
            ..d
        }
    }

    /// The flags, as recorded in the file header.
    fn command_line(&self, spec: &RoadSpec) -> String {
        let roughness = match (self.iri, self.class, self.gd0, &self.like) {
            (Some(iri), _, _, _) => format!("--iri {iri}"),
            (_, Some(c), _, _) => format!("--class {}", c.letter()),
            (_, _, Some(g), _) => format!("--gd0 {g}"),
            (_, _, _, Some(f)) => format!("--like {}", crate::one_line(&f.display().to_string())),
            _ => String::new(),
        };
        let coherence = match &self.coherence {
            Some(CoherenceChoice::Table(p)) => crate::one_line(&p.display().to_string()),
            Some(CoherenceChoice::Model(m)) => m
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string()),
            None if self.like.is_some() => String::new(),
            None => "isotropic".to_string(),
        };
        // With --like the waviness is the fit's; length and spacing are recorded as used.
        let waviness = match self.like {
            None => format!(" --waviness {}", spec.waviness),
            Some(_) => String::new(),
        };
        let mut s = format!(
            "roadwear {} road generate {roughness}{waviness} --length {} --lead-in {} --dx {}",
            env!("CARGO_PKG_VERSION"),
            spec.length_m,
            self.lead_in,
            spec.dx_m
        );
        s.push_str(&format!(" --track-width {}", self.track_width));
        if !coherence.is_empty() {
            s.push_str(&format!(" --coherence {coherence}"));
        }
        s.push_str(&format!(" --seed {}", self.seed));
        s
    }
}

/// The `--like` fit, one line each (stderr and the file's notes).
fn fit_lines(file: &str, f: &LikeFit, coherence_given: bool) -> Vec<String> {
    let mut v = vec![
        format!(
            "like {file}: {} track(s), {} m at dx {} m; Welch {}-sample segments ({}, ν = {:.1}), fit band {}–{} cycles/m",
            f.tracks,
            human_m(f.length_m, f.dx_m),
            human_sig(f.dx_m, 6),
            f.welch_segment,
            f.welch_segments,
            f.dof,
            human_sig(f.band_cycles_per_m.0, 4),
            human_sig(f.band_cycles_per_m.1, 4)
        ),
        format!(
            "like fitted: G_d(n0) = {:.4e} m3 (class {}), w = {:.4}",
            f.gd0_m3,
            f.class.letter(),
            f.waviness
        ),
    ];
    if coherence_given {
        v.push("like: coherence from --coherence, not fitted".to_string());
    } else if f.coherence_bins.is_empty() {
        v.push("like: one track, no coherence to fit; the isotropic model is used".to_string());
    } else {
        let pts: Vec<String> = f
            .coherence_bins
            .iter()
            .map(|b| format!("{}:{:.4}", human_sig(b.n_cycles_per_m, 4), b.gamma2))
            .collect();
        v.push(format!(
            "like fitted coherence γ² (n_cycles_per_m:gamma2): {}",
            pts.join(" ")
        ));
    }
    v
}

fn describe(spec: &RoadSpec) -> String {
    let rough = match spec.roughness {
        Roughness::Iri(iri) => format!("IRI {iri} m/km"),
        Roughness::Class(c) => format!("class {}", c.letter()),
        Roughness::Gd0(g) => format!("G_d(n0) {g} m3"),
    };
    format!(
        "ISO 8608 dual-track road, {rough}, w {}, {} coherence, track width {} m, seed {}",
        spec.waviness,
        spec.coherence.name(),
        spec.track_width_m,
        spec.seed
    )
}

pub(super) fn run_generate(args: &GenerateArgs) -> anyhow::Result<()> {
    if Format::from_extension(&args.out).is_none() {
        return Err(CliError::input(format!(
            "--out {}: unknown profile format, expected a file name ending in .csv or .erd",
            args.out.display()
        ))
        .into());
    }
    output::check_writable(&args.out, args.force)?;
    let table = match &args.coherence {
        Some(CoherenceChoice::Table(p)) => Some(roadwear_io::coherence_table::read(p)?),
        _ => None,
    };
    let mut fit_notes = Vec::new();
    let fit = match &args.like {
        Some(path) => {
            let choice = ChannelChoice {
                left: args.left_channel.clone(),
                right: args.right_channel.clone(),
            };
            let read = formats::read_profile_with(path, &choice)?;
            let file = crate::one_line(&path.display().to_string());
            for note in &read.notes {
                eprintln!("roadwear: warning: {file}: {note}");
            }
            let p = read.profile;
            let f = section_range(&p, None)
                .and_then(|range| fit_like(&p, range))
                .map_err(|e| anyhow::Error::new(e).context(file.clone()))?;
            fit_notes = fit_lines(&file, &f, args.coherence.is_some());
            for line in &fit_notes {
                eprintln!("roadwear: {line}");
            }
            Some(f)
        }
        None => None,
    };
    let coherence = match (&args.coherence, table, &fit) {
        (_, Some(t), _) => Coherence::Table(Arc::new(t)),
        (Some(CoherenceChoice::Model(m)), _, _) => Coherence::from(*m),
        (_, _, Some(f)) => f
            .coherence_table()
            .map_or(Coherence::Isotropic, |t: CoherenceTable| {
                Coherence::Table(Arc::new(t))
            }),
        _ => RoadSpec::default().coherence,
    };
    let spec = args.spec(coherence, fit.as_ref());
    let mut profile = generate(&spec)?;
    if profile.title.is_empty() {
        profile.title = describe(&spec);
    }
    let (i0, i1) = section_range(&profile, None)?;
    let iris: Vec<String> = profile
        .tracks
        .iter()
        .map(|t| {
            Ok(format!(
                "{} {:.3} m/km",
                t.name,
                iri_m_per_km(&t.elevation_m[i0..=i1], profile.dx_m)?
            ))
        })
        .collect::<Result<_, roadwear::Error>>()?;
    let mut notes = vec![format!("generator: {}", args.command_line(&spec))];
    notes.extend(fit_notes);
    formats::write_profile(&args.out, &profile, &notes, args.force)?;
    print_stdout(&format!(
        "wrote {}: {} track(s), {}–{} m at dx {} m; IRI over {}–{} m: {}\n",
        crate::one_line(&args.out.display().to_string()),
        profile.tracks.len(),
        human_m(profile.start_m, profile.dx_m),
        human_m(profile.end_m(), profile.dx_m),
        human_sig(profile.dx_m, 6),
        human_m(profile.distance_m(i0), profile.dx_m),
        human_m(profile.distance_m(i1), profile.dx_m),
        iris.join(", ")
    ))
}
