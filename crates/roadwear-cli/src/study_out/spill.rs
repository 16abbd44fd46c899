//! [`SpillStore`]: a study's runs on disk while it runs.

use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write as _};
use std::path::{Path, PathBuf};

use roadwear::study::{self, RunOutcome, RunStore};

use crate::CliError;
use crate::output::OutputSet;

/// A [`RunStore`] in two scratch files of an [`OutputSet`]: one fixed-size slot
/// per run (status, IRIs, the criteria of every exponent as raw `f64` bits, so
/// values read back are exactly those computed) and the failure reasons. Disk
/// instead of memory: a study of 100 000 realizations keeps nothing per
/// realization in memory.
#[derive(Debug)]
pub struct SpillStore {
    slots_path: PathBuf,
    reasons_path: PathBuf,
    writer: Option<BufWriter<File>>,
    reasons: Option<BufWriter<File>>,
    reader: Option<(File, File)>,
    reasons_len: u64,
    powers: usize,
    /// Numbers per exponent in a slot: [`study::criteria_len`] of the most wheels.
    slot_criteria: usize,
    pushed: usize,
    /// The slot of the first outcome kept (a shard's first slot; 0 for a whole study).
    first_slot: usize,
    /// Keep the files when dropped (a shard's output, not scratch).
    keep: bool,
    buf: Vec<u8>,
}

/// Bytes before a slot's criteria: tag, two IRIs, the nonlinear flag, the warnings,
/// the run's number of wheels.
const SLOT_HEADER: usize = 21;

impl SpillStore {
    /// A store for a study with `powers` exponents and vehicles of up to
    /// `max_wheels` wheels, in `set`'s temporary folder.
    pub fn create(
        set: &OutputSet,
        powers: usize,
        max_wheels: usize,
    ) -> Result<SpillStore, CliError> {
        SpillStore::create_at(
            set.scratch("runs.spill"),
            set.scratch("reasons.spill"),
            powers,
            max_wheels,
        )
    }

    /// A store writing the files `slots_path` and `reasons_path` (removed when
    /// dropped unless [`SpillStore::keep`]).
    pub fn create_at(
        slots_path: PathBuf,
        reasons_path: PathBuf,
        powers: usize,
        max_wheels: usize,
    ) -> Result<SpillStore, CliError> {
        let open = |p: &Path| {
            File::create(p)
                .map(BufWriter::new)
                .map_err(|e| CliError::run(format!("{}: cannot write: {e}", p.display())))
        };
        Ok(SpillStore {
            writer: Some(open(&slots_path)?),
            reasons: Some(open(&reasons_path)?),
            slots_path,
            reasons_path,
            reader: None,
            reasons_len: 0,
            powers,
            slot_criteria: study::criteria_len(max_wheels),
            pushed: 0,
            first_slot: 0,
            keep: false,
            buf: Vec::new(),
        })
    }

    /// The store of a shard: its first push is `slot` (not 0).
    pub fn starting_at(mut self, slot: usize) -> SpillStore {
        self.first_slot = slot;
        self
    }

    /// Keep the files when dropped (they are outputs).
    pub fn keep(mut self) -> SpillStore {
        self.keep = true;
        self
    }

    /// Read back the files a kept store wrote: `count` slots from `first_slot`,
    /// for a study of `powers` exponents and up to `max_wheels` wheels. Refuses
    /// files of another size than that gives.
    pub fn open(
        slots_path: PathBuf,
        reasons_path: PathBuf,
        powers: usize,
        max_wheels: usize,
        first_slot: usize,
        count: usize,
    ) -> Result<SpillStore, CliError> {
        let open = |p: &Path| {
            File::open(p).map_err(|e| CliError::input(format!("{}: cannot read: {e}", p.display())))
        };
        let (slots, reasons) = (open(&slots_path)?, open(&reasons_path)?);
        let mut store = SpillStore {
            slots_path,
            reasons_path,
            writer: None,
            reasons: None,
            reader: None,
            reasons_len: 0,
            powers,
            slot_criteria: study::criteria_len(max_wheels),
            pushed: count,
            first_slot,
            keep: true,
            buf: Vec::new(),
        };
        let want = (count * store.slot_size()) as u64;
        let len = |f: &File, p: &Path| {
            f.metadata()
                .map(|m| m.len())
                .map_err(|e| CliError::input(format!("{}: cannot read: {e}", p.display())))
        };
        let got = len(&slots, &store.slots_path)?;
        if got != want {
            return Err(CliError::input(format!(
                "{}: {got} bytes, expected {want} ({count} runs of {} bytes): a damaged or \
                 truncated shard",
                store.slots_path.display(),
                store.slot_size()
            )));
        }
        store.reasons_len = len(&reasons, &store.reasons_path)?;
        store.reader = Some((slots, reasons));
        Ok(store)
    }

    /// Runs pushed (or held, for a store [`SpillStore::open`]ed).
    pub fn len(&self) -> usize {
        self.pushed
    }

    /// Whether no run is held.
    pub fn is_empty(&self) -> bool {
        self.pushed == 0
    }

    /// Flush and sync what was pushed (a kept store before its files are committed).
    pub fn finish(&mut self) -> Result<(), CliError> {
        for w in [self.writer.take(), self.reasons.take()]
            .into_iter()
            .flatten()
        {
            w.into_inner()
                .map_err(|e| CliError::run(e.to_string()))?
                .sync_data()
                .map_err(|e| self.io(e))?;
        }
        Ok(())
    }

    fn slot_size(&self) -> usize {
        SLOT_HEADER + self.powers * self.slot_criteria * 8
    }

    fn io(&self, e: std::io::Error) -> CliError {
        CliError::run(format!(
            "{}: cannot write the study's scratch file: {e}",
            self.slots_path.display()
        ))
    }
}

impl RunStore for SpillStore {
    type Error = CliError;

    fn push(&mut self, outcomes: Vec<Option<RunOutcome>>) -> Result<(), CliError> {
        let size = self.slot_size();
        for o in &outcomes {
            self.buf.clear();
            self.buf.resize(size, 0);
            match o {
                None => {}
                Some(RunOutcome::Done {
                    iri_left_m_per_km,
                    iri_right_m_per_km,
                    nonlinear_run,
                    criteria,
                    warnings,
                }) => {
                    self.buf[0] = 1;
                    self.buf[1..9].copy_from_slice(&iri_left_m_per_km.to_le_bytes());
                    self.buf[9..17].copy_from_slice(&iri_right_m_per_km.to_le_bytes());
                    self.buf[17] = u8::from(*nonlinear_run);
                    self.buf[18..20].copy_from_slice(&warnings.0.to_le_bytes());
                    // Wheels ≤ 2 × axles, and a vehicle file has far under 128 axles.
                    self.buf[20] = criteria.first().map_or(0, |c| c.dlc.len()) as u8;
                    for (p, c) in criteria.iter().take(self.powers).enumerate() {
                        for (k, x) in study::criteria_to_array(c).iter().enumerate() {
                            let at = SLOT_HEADER + (p * self.slot_criteria + k) * 8;
                            self.buf[at..at + 8].copy_from_slice(&x.to_le_bytes());
                        }
                    }
                }
                Some(RunOutcome::Failed { reason }) => {
                    let bytes = reason.as_bytes();
                    self.buf[0] = 2;
                    self.buf[1..9].copy_from_slice(&self.reasons_len.to_le_bytes());
                    self.buf[9..17].copy_from_slice(&(bytes.len() as u64).to_le_bytes());
                    let r = self
                        .reasons
                        .as_mut()
                        .ok_or_else(|| CliError::run("spill closed"))?;
                    r.write_all(bytes)
                        .map_err(|e| CliError::run(e.to_string()))?;
                    self.reasons_len += bytes.len() as u64;
                }
            }
            let w = self
                .writer
                .as_mut()
                .ok_or_else(|| CliError::run("spill closed"))?;
            if let Err(e) = w.write_all(&self.buf) {
                return Err(self.io(e));
            }
        }
        self.pushed += outcomes.len();
        Ok(())
    }

    fn get(&mut self, slot: usize) -> Result<Option<RunOutcome>, CliError> {
        let Some(slot) = slot
            .checked_sub(self.first_slot)
            .filter(|&s| s < self.pushed)
        else {
            return Ok(None);
        };
        if self.reader.is_none() {
            self.finish()?;
            let open = |p: &Path| {
                File::open(p)
                    .map_err(|e| CliError::run(format!("{}: cannot read: {e}", p.display())))
            };
            self.reader = Some((open(&self.slots_path)?, open(&self.reasons_path)?));
        }
        let size = self.slot_size();
        let powers = self.powers;
        let Some((slots, reasons)) = self.reader.as_mut() else {
            return Ok(None);
        };
        self.buf.resize(size, 0);
        slots
            .seek(SeekFrom::Start((slot * size) as u64))
            .and_then(|_| slots.read_exact(&mut self.buf))
            .map_err(|e| CliError::run(format!("cannot read the study's scratch file: {e}")))?;
        let f64_at = |b: &[u8], at: usize| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&b[at..at + 8]);
            f64::from_le_bytes(a)
        };
        let u64_at = |b: &[u8], at: usize| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&b[at..at + 8]);
            u64::from_le_bytes(a)
        };
        if self.buf[0] == 1 && study::criteria_len(usize::from(self.buf[20])) > self.slot_criteria {
            return Err(CliError::input(format!(
                "{}: slot {} holds more wheels than the study's vehicles have: a damaged shard",
                self.slots_path.display(),
                slot
            )));
        }
        Ok(match self.buf[0] {
            1 => Some(RunOutcome::Done {
                iri_left_m_per_km: f64_at(&self.buf, 1),
                iri_right_m_per_km: f64_at(&self.buf, 9),
                nonlinear_run: self.buf[17] == 1,
                warnings: roadwear::warnings::WarningSet(u16::from_le_bytes([
                    self.buf[18],
                    self.buf[19],
                ])),
                criteria: (0..powers)
                    .map(|p| {
                        let len = study::criteria_len(usize::from(self.buf[20]));
                        let a: Vec<f64> = (0..len)
                            .map(|k| {
                                f64_at(&self.buf, SLOT_HEADER + (p * self.slot_criteria + k) * 8)
                            })
                            .collect();
                        study::criteria_from_array(&a)
                    })
                    .collect(),
            }),
            2 => {
                let (at, len) = (u64_at(&self.buf, 1), u64_at(&self.buf, 9));
                if at.checked_add(len).is_none_or(|end| end > self.reasons_len) {
                    return Err(CliError::input(format!(
                        "{}: a failure's reason lies past the end of the file: a damaged shard",
                        self.reasons_path.display()
                    )));
                }
                let mut text = vec![0u8; len as usize];
                reasons
                    .seek(SeekFrom::Start(at))
                    .and_then(|_| reasons.read_exact(&mut text))
                    .map_err(|e| {
                        CliError::run(format!("cannot read the study's scratch file: {e}"))
                    })?;
                Some(RunOutcome::Failed {
                    reason: String::from_utf8_lossy(&text).into_owned(),
                })
            }
            _ => None,
        })
    }
}

impl Drop for SpillStore {
    fn drop(&mut self) {
        self.writer.take();
        self.reasons.take();
        self.reader.take();
        if self.keep {
            return;
        }
        let _ = std::fs::remove_file(&self.slots_path);
        let _ = std::fs::remove_file(&self.reasons_path);
    }
}
