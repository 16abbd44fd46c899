//! `roadwear network NETWORK.toml --shard I/N` and `roadwear merge` of its shards.
//!
//! A network shard is a contiguous block of the network file's sections (in
//! file order: [`Shard::tasks`] over the section count); a section's results do
//! not depend on the shard. Its folder holds
//!
//! | file | what |
//! | --- | --- |
//! | `shard.json` | the manifest ([`NetworkShardManifest`]): the network's SHA-256, roadwear's version, `I/N`, the section range, whether it finished, the table flags |
//! | `sections.json` | each of its sections' [`SectionPart`]: summary entry, table rows (numbers exactly), GeoJSON features |
//! | `map-<id>.svg`, `.png` | the strip maps of its finished sections, drawn as the unsharded run draws them |
//!
//! [`merge`] checks the shards (every `1/N` … `N/N` once, one network, one
//! version, all finished, the same table flags), copies the maps and writes the
//! rest with [`network::write_outputs`], so every file is the unsharded run's byte
//! for byte. The tables are written with the shards' `--format` and
//! `--csv-comments` (merge has no table flags of its own).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use roadwear::study::Shard;
use roadwear_io::network_file::{NetworkFile, load_network};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::merge::MergeArgs;
use super::network::{self, NetworkArgs, SectionPart};
use super::print_stdout;
use crate::CliError;
use crate::output;
use crate::study_out::shard::Alike;
use crate::study_out::shard::{MANIFEST, ShardTables};

/// The manifest's `format`.
pub const NETWORK_SHARD_FORMAT: &str = "roadwear network shard 1";
/// The sections' parts.
pub const SECTIONS: &str = "sections.json";

/// A network shard's `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkShardManifest {
    /// [`NETWORK_SHARD_FORMAT`].
    pub format: String,
    /// The roadwear version that ran it (shards of other versions are refused).
    pub roadwear: String,
    /// `network`.
    pub command: String,
    /// The network file as given on the command line (as `summary.json` names it).
    pub network_file: String,
    /// Its absolute path when the shard ran (where merge reads it).
    pub network_path: String,
    /// SHA-256 of the network file's bytes with its resolved fleet and settings ([`identity`]).
    pub network_sha256: String,
    /// `I/N`.
    pub shard: String,
    /// I, 1-based.
    pub index: usize,
    /// N.
    pub count: usize,
    /// Sections of the whole network.
    pub sections: usize,
    /// The shard's sections, `[first, end)` in file order.
    pub section_range: [usize; 2],
    /// Whether every section of the shard was run (false: interrupted).
    pub complete: bool,
    /// Its sections done.
    pub sections_done: usize,
    /// Its sections failed.
    pub sections_failed: usize,
    /// Worker threads.
    pub threads: usize,
    /// Wall time, s.
    pub elapsed_s: f64,
    /// The table flags it ran with; merge writes the tables with them.
    pub tables: ShardTables,
}

/// The identity of a network: SHA-256 (hex) of its file's bytes and of its
/// resolved settings and fleet (the vehicle files' numbers). The profiles are
/// not hashed (they may be gigabytes); the shards keep their results.
pub fn identity(path: &Path, net: &NetworkFile) -> Result<String, CliError> {
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::input(format!("{}: cannot read: {e}", path.display())))?;
    let mut h = Sha256::new();
    h.update(&bytes);
    h.update(format!("\n{:?}\n{:?}", net.spec, net.fleet).as_bytes());
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// `roadwear network --shard I/N`: run the shard's sections and write its folder.
pub fn run_shard(args: &NetworkArgs, net: &NetworkFile, shard: Shard) -> anyhow::Result<()> {
    let label = args.network.display().to_string();
    let all_names = network::network_files(net, &label)?;
    let range = shard.tasks(net.sections.len());
    let sections = &net.sections[range.clone()];
    let mut names: Vec<String> = [MANIFEST, SECTIONS].map(String::from).to_vec();
    for s in sections {
        names.extend(network::map_names(&s.id));
    }
    drop(all_names);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &refs)?;
    let started = std::time::Instant::now();
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    let (parts, interrupted) =
        network::run_sections(net, sections, args.stream, Some(threads), &mut set)?;
    let elapsed_s = started.elapsed().as_secs_f64();
    let count = |status: &str| parts.iter().filter(|p| p.status() == status).count();
    let done = count("done");
    let failed: Vec<String> = parts
        .iter()
        .filter(|p| p.status() == "failed")
        .map(|p| p.id().to_string())
        .collect();
    let complete = !interrupted && count("not run") == 0;
    let path =
        std::path::absolute(&args.network).map_err(|e| CliError::input(format!("{label}: {e}")))?;
    let manifest = NetworkShardManifest {
        format: NETWORK_SHARD_FORMAT.into(),
        roadwear: env!("CARGO_PKG_VERSION").into(),
        command: "network".into(),
        network_file: label.clone(),
        network_path: path.display().to_string(),
        network_sha256: identity(&args.network, net)?,
        shard: shard.to_string(),
        index: shard.index,
        count: shard.count,
        sections: net.sections.len(),
        section_range: [range.start, range.end],
        complete,
        sections_done: done,
        sections_failed: failed.len(),
        threads,
        elapsed_s,
        tables: ShardTables::of(&args.tables),
    };
    let text = serde_json::to_string(&parts)
        .map_err(|e| CliError::run(format!("cannot encode the sections: {e}")))?;
    set.write(SECTIONS, (text + "\n").as_bytes())?;
    set.write(MANIFEST, crate::study_out::json_text(&manifest)?.as_bytes())?;
    set.commit()?;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "network shard {shard}{}: sections {}..{} of {} ({done} done, {} failed) in {elapsed_s:.2} s on {threads} thread(s)",
        if interrupted { " (interrupted)" } else { "" },
        range.start,
        range.end,
        net.sections.len(),
        failed.len(),
    );
    let _ = writeln!(
        o,
        "wrote {}: {}; join the {} shards with `roadwear merge DIR... --out DIR`",
        args.out.display(),
        names.join(" "),
        shard.count
    );
    print_stdout(&o)?;
    if interrupted {
        crate::study_out::exit_interrupted(done, sections.len(), &args.out);
    }
    if !failed.is_empty() {
        return Err(CliError::run(format!(
            "{} of the shard's {} sections failed (their failure is kept; merge writes it as the unsharded run): {}",
            failed.len(),
            sections.len(),
            failed.join(", ")
        ))
        .into());
    }
    Ok(())
}

/// Whether shard folder `dir`'s manifest is a network shard's.
pub fn is_network_shard(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join(MANIFEST))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["format"] == NETWORK_SHARD_FORMAT)
}

fn read_manifest(dir: &Path) -> Result<NetworkShardManifest, CliError> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read: {e} (is {} a shard folder, written by `--shard I/N`?)",
            path.display(),
            dir.display()
        ))
    })?;
    let m: NetworkShardManifest = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!(
            "{}: not a network shard manifest: {e} (shards of different commands?)",
            path.display()
        ))
    })?;
    if m.format != NETWORK_SHARD_FORMAT {
        return Err(CliError::input(format!(
            "{}: format {:?}, expected {NETWORK_SHARD_FORMAT:?}: shards of different commands",
            path.display(),
            m.format
        )));
    }
    Ok(m)
}

/// `roadwear merge` of network shards.
pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut shards: Vec<(NetworkShardManifest, PathBuf)> = Vec::new();
    for d in &args.shards {
        shards.push((read_manifest(d)?, d.clone()));
    }
    let (first, first_dir) = shards[0].clone();
    for (m, d) in &shards {
        let at = d.display();
        let fd = first_dir.display();
        crate::study_out::shard::check_alike(
            (
                d,
                Alike::of(&m.roadwear, m.count, &m.shard, &m.tables, m.complete),
            ),
            (
                &first_dir,
                Alike::of(
                    &first.roadwear,
                    first.count,
                    &first.shard,
                    &first.tables,
                    true,
                ),
            ),
            "interrupted",
        )?;
        if m.network_sha256 != first.network_sha256 || m.sections != first.sections {
            return Err(CliError::input(format!(
                "{at} is a shard of a different network than {fd} ({} against {}): merge only \
                 the shards of one network",
                m.network_file, first.network_file
            ))
            .into());
        }
    }
    let n = first.count;
    crate::study_out::shard::check_set(&mut shards, n, |m| (m.index, m.shard.as_str()))?;
    let tables = first.tables.args().ok_or_else(|| {
        CliError::input(format!(
            "{}: tables.format {:?}, expected \"csv\", \"parquet\" or \"both\"",
            first_dir.join(MANIFEST).display(),
            first.tables.format
        ))
    })?;
    let path = args
        .study
        .clone()
        .unwrap_or_else(|| PathBuf::from(&first.network_path));
    let net = load_network(&path).map_err(|e| {
        CliError::input(format!(
            "{e} (the network the shards ran; give --study FILE if it has moved)"
        ))
    })?;
    let id = identity(&path, &net)?;
    if id != first.network_sha256 || net.sections.len() != first.sections {
        return Err(CliError::input(format!(
            "{}: not the network the shards ran (sha256 {}, the shards' {}): the file or a \
             vehicle file changed since",
            path.display(),
            &id[..12],
            &first.network_sha256[..12.min(first.network_sha256.len())]
        ))
        .into());
    }
    let label = first.network_file.clone();
    let names = network::network_files(&net, &label)?;
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &refs)?;
    let mut parts: Vec<SectionPart> = Vec::with_capacity(net.sections.len());
    let mut next = 0;
    for (m, d) in &shards {
        let [a, b] = m.section_range;
        if a != next || b < a || b > net.sections.len() {
            return Err(CliError::input(format!(
                "{}: shard {} holds sections {a}..{b}, expected sections from {next} of {}: a \
                 damaged manifest",
                d.display(),
                m.shard,
                net.sections.len()
            ))
            .into());
        }
        next = b;
        let file = d.join(SECTIONS);
        let text = std::fs::read_to_string(&file)
            .map_err(|e| CliError::input(format!("{}: cannot read: {e}", file.display())))?;
        let mine: Vec<SectionPart> = serde_json::from_str(&text)
            .map_err(|e| CliError::input(format!("{}: damaged: {e}", file.display())))?;
        if mine.len() != b - a
            || mine
                .iter()
                .zip(&net.sections[a..b])
                .any(|(p, e)| p.id() != e.id)
        {
            return Err(CliError::input(format!(
                "{}: not the sections {a}..{b} of {}: a damaged shard",
                file.display(),
                path.display()
            ))
            .into());
        }
        for (p, e) in mine.iter().zip(&net.sections[a..b]) {
            if p.status() == "done" {
                for name in network::map_names(&e.id) {
                    let src = d.join(&name);
                    let bytes = std::fs::read(&src).map_err(|e| {
                        CliError::input(format!(
                            "{}: cannot read: {e} (a damaged shard)",
                            src.display()
                        ))
                    })?;
                    set.write(&name, &bytes)?;
                }
            }
        }
        parts.extend(mine);
    }
    if next != net.sections.len() {
        return Err(CliError::input(format!(
            "the shards hold sections 0..{next} of {}: a damaged manifest",
            net.sections.len()
        ))
        .into());
    }
    let w = network::write_outputs(&net, &label, &tables, parts, false, &mut set)?;
    set.commit()?;
    let elapsed: f64 = shards.iter().map(|(m, _)| m.elapsed_s).sum();
    let slowest = shards.iter().map(|(m, _)| m.elapsed_s).fold(0.0, f64::max);
    print_stdout(&format!(
        "merged {n} shards of {label}: {} of {} sections done; the shards ran {elapsed:.2} s in all, the slowest {slowest:.2} s\n",
        w.done,
        net.sections.len()
    ))?;
    network::finish(&w, net.sections.len(), false, &args.out)
}
