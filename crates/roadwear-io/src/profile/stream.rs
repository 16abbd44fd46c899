//! A profile CSV too long to hold (`roadwear network` on a long survey file),
//! read a block of rows at a time: [`open_csv`] parses the file once, for its
//! shape, the sums of its tracks' levels (MODEL.md 7.1: their means over the whole
//! road, by the same two passes as in memory) and a [`Spool`] of its samples; the
//! levels' second pass and every run then read the spool. Each block is parsed
//! by the very parser [`super::csv::parse_with`] (so every check and error is the
//! same, with the file's own line numbers), joined to the previous block by one
//! shared row so the spacing is checked across blocks too.
//!
//! The blocks must share one spacing: the parser snaps the mean spacing of a block
//! to the printed grid, which for a surveyed file is the file's nominal spacing; a
//! file whose blocks disagree is refused (read it whole instead). Geometry columns
//! in the profile are not streamed (use a geometry file beside it).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use roadwear::sim::{RoadShape, TrackSource};

use super::{ChannelChoice, ParseError, csv};
use crate::FileError;

/// Data rows per parsed block.
const BLOCK_ROWS: usize = 1 << 15;

/// The lines before the first data row (comments, header, a units row), and the
/// line number of the first data row.
fn head(path: &Path) -> Result<(String, usize), FileError> {
    let mut r = reader(path)?;
    let mut text = String::new();
    let mut line = String::new();
    let mut n = 0;
    let mut header_seen = false;
    loop {
        line.clear();
        let got = r
            .read_line(&mut line)
            .map_err(|e| FileError::read(path, e.to_string()))?;
        if got == 0 {
            return Ok((text, n + 1));
        }
        let t = line.trim();
        let data = header_seen
            && !t.is_empty()
            && !t.starts_with('#')
            && t.split(',')
                .next()
                .is_some_and(|f| f.trim().parse::<f64>().is_ok());
        if data {
            return Ok((text, n + 1));
        }
        if !t.is_empty() && !t.starts_with('#') {
            header_seen = true;
        }
        text.push_str(&line);
        if !line.ends_with('\n') {
            text.push('\n');
        }
        n += 1;
    }
}

fn reader(path: &Path) -> Result<BufReader<File>, FileError> {
    File::open(path)
        .map(|f| BufReader::with_capacity(1 << 20, f))
        .map_err(|e| FileError::read(path, e.to_string()))
}

/// A profile CSV's samples, block by block (the one parse of [`open_csv`]).
struct CsvStream {
    path: PathBuf,
    choice: ChannelChoice,
    head: String,
    lines: std::io::Lines<BufReader<File>>,
    /// The file line of the next line `lines` gives.
    next_line: usize,
    /// The last row of the previous block (its line number and text), repeated
    /// as the first row of the next one.
    carry: Option<(usize, String)>,
    shape: RoadShape,
    /// Samples given so far.
    given: usize,
    /// Samples parsed so far (given, or waiting in `left`, `right`).
    parsed: usize,
    /// Samples parsed but not yet given.
    left: Vec<f64>,
    right: Vec<f64>,
}

impl CsvStream {
    /// The next block's samples into `self.left`, `self.right` (false at the end).
    fn block(&mut self) -> Result<bool, FileError> {
        let mut text = self.head.clone();
        let mut rows: Vec<usize> = Vec::new();
        if let Some((no, l)) = &self.carry {
            text.push_str(l);
            text.push('\n');
            rows.push(*no);
        }
        let mut last = None;
        while rows.len() < BLOCK_ROWS {
            let Some(line) = self.lines.next() else { break };
            let line = line.map_err(|e| FileError::read(&self.path, e.to_string()))?;
            let no = self.next_line;
            self.next_line += 1;
            let t = line.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            text.push_str(&line);
            text.push('\n');
            rows.push(no);
            last = Some((no, line));
        }
        let fresh = rows.len() - usize::from(self.carry.is_some());
        if fresh == 0 {
            return Ok(false);
        }
        let head_lines = self.head.lines().count();
        let to_file_line = |e: ParseError| -> FileError {
            let mut e = e;
            if e.line > head_lines {
                e.line = rows.get(e.line - head_lines - 1).copied().unwrap_or(e.line);
            }
            e.in_file(&self.path)
        };
        let read = if rows.len() >= 2 {
            csv::parse_with(&text, &self.choice).map_err(to_file_line)?
        } else {
            // A last block of one row: parse it with the row before it.
            return Err(FileError::refused(
                Some(&self.path),
                "a streamed profile needs at least two rows",
            ));
        };
        let p = read.profile;
        let tol = 1e-6 * self.shape.dx_m;
        let expect_start = self.shape.start_m
            + (self.parsed - usize::from(self.carry.is_some())) as f64 * self.shape.dx_m;
        if (p.dx_m - self.shape.dx_m).abs() > tol || (p.start_m - expect_start).abs() > tol {
            return Err(FileError::refused(
                Some(&self.path),
                format!(
                    "line {}: the spacing or position of this block of rows ({} m from {} m) differs from the file's first block ({} m): read it whole",
                    rows[0], p.dx_m, p.start_m, self.shape.dx_m
                ),
            ));
        }
        let skip = usize::from(self.carry.is_some());
        self.left.extend_from_slice(&p.left()[skip..]);
        self.right.extend_from_slice(&p.right()[skip..]);
        self.parsed += p.len() - skip;
        if let Some(l) = last {
            self.carry = Some(l);
        }
        Ok(true)
    }
}

/// Open `path` for streaming with the wheel paths `choice` names: its shape and
/// levels, and its samples spooled (see [`Spool`]). The text is parsed once: the
/// levels' sums come from that read (block by block, the bits of `track_level_m`
/// in memory), their departures from the spool.
pub fn open_csv(path: &Path, choice: &ChannelChoice) -> Result<(RoadShape, Spool), FileError> {
    let (head_text, first_data_line) = head(path)?;
    let (start_m, dx_m) = first_block_grid(path, &head_text, first_data_line, choice)?;
    let mut shape = RoadShape {
        start_m,
        dx_m,
        samples: 0,
        level_m: [0.0; 2],
    };
    let spool_error = |e: std::io::Error| {
        FileError::refused(
            Some(path),
            format!(
                "could not spool its samples to a temporary file ({e}): free space in the temporary directory (TMPDIR), or read it whole (`--stream never`)"
            ),
        )
    };
    let mut out =
        std::io::BufWriter::with_capacity(1 << 20, tempfile::tempfile().map_err(spool_error)?);
    // The in-memory level's sums (`roadwear::sim::track_level_m`), block by
    // block: the same bits.
    let mut sum = [roadwear::stats::LaneSum::default(); 2];
    let mut stream = text_stream(path, choice, shape)?;
    let mut bytes = Vec::new();
    while stream.block()? {
        let (l, r) = (&stream.left, &stream.right);
        sum[0].extend(l);
        sum[1].extend(r);
        bytes.clear();
        for (a, b) in l.iter().zip(r) {
            bytes.extend_from_slice(&a.to_le_bytes());
            bytes.extend_from_slice(&b.to_le_bytes());
        }
        std::io::Write::write_all(&mut out, &bytes).map_err(spool_error)?;
        stream.given += l.len();
        stream.left.clear();
        stream.right.clear();
    }
    let count = stream.given;
    if count < 2 {
        return Err(FileError::refused(
            Some(path),
            "a profile needs at least 2 data rows",
        ));
    }
    let file = out.into_inner().map_err(|e| spool_error(e.into_error()))?;
    let spool = Spool {
        file: std::sync::Arc::new(std::sync::Mutex::new(file)),
        samples: count,
        path: path.to_path_buf(),
    };
    let n = count as f64;
    let mean = [sum[0].total() / n, sum[1].total() / n];
    let mut dev = [roadwear::stats::LaneSum::default(); 2];
    let mut again = spool.stream();
    let (mut l, mut r) = (Vec::new(), Vec::new());
    loop {
        l.clear();
        r.clear();
        let got = again
            .read(BLOCK_ROWS, &mut l, &mut r)
            .map_err(|e| FileError::read(path, e.to_string()))?;
        if got == 0 {
            break;
        }
        dev[0].extend_map(&l, |v| v - mean[0]);
        dev[1].extend_map(&r, |v| v - mean[1]);
    }
    shape.samples = count;
    shape.level_m = [mean[0] + dev[0].total() / n, mean[1] + dev[1].total() / n];
    Ok((shape, spool))
}

/// A streamed file's samples after their one parse, as raw little-endian `f64`
/// pairs (left, right) in an unnamed temporary file, which the system deletes
/// when the last handle closes (also when the run is interrupted). The levels'
/// second pass and every fleet vehicle's run read them back at disk speed: a
/// 100 km section at 0.05 m takes about half a second per parse of its text, and
/// three vehicles made five. 16 bytes per sample: 320 MB of temporary space for a
/// 1 000 km section at 0.05 m. The bits are the text's (a binary `f64` is exact).
#[derive(Debug, Clone)]
pub struct Spool {
    file: std::sync::Arc<std::sync::Mutex<File>>,
    samples: usize,
    path: PathBuf,
}

impl Spool {
    /// The samples from the first.
    pub fn stream(&self) -> SpoolStream {
        SpoolStream {
            spool: self.clone(),
            at: 0,
            bytes: Vec::new(),
        }
    }
}

/// A [`Spool`] read from its start ([`TrackSource`]).
pub struct SpoolStream {
    spool: Spool,
    /// The next sample.
    at: usize,
    bytes: Vec<u8>,
}

impl TrackSource for SpoolStream {
    fn read(
        &mut self,
        max: usize,
        left: &mut Vec<f64>,
        right: &mut Vec<f64>,
    ) -> roadwear::Result<usize> {
        use std::io::{Read, Seek, SeekFrom};
        let n = max.min(self.spool.samples - self.at);
        if n == 0 {
            return Ok(0);
        }
        self.bytes.resize(16 * n, 0);
        {
            // One handle for every stream of the spool: each seeks to its own place.
            let mut f = self
                .spool
                .file
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            f.seek(SeekFrom::Start(16 * self.at as u64))
                .and_then(|_| f.read_exact(&mut self.bytes))
                .map_err(|e| {
                    roadwear::Error::profile(format!(
                        "{}: reading its spooled samples back: {e}",
                        self.spool.path.display()
                    ))
                })?;
        }
        let value = |b: &[u8]| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
        for pair in self.bytes.chunks_exact(16) {
            left.push(value(&pair[..8]));
            right.push(value(&pair[8..]));
        }
        self.at += n;
        Ok(n)
    }
}

/// The text stream of `path`, its `shape` known (the grid of its first block).
fn text_stream(
    path: &Path,
    choice: &ChannelChoice,
    shape: RoadShape,
) -> Result<CsvStream, FileError> {
    let (head_text, first_data_line) = head(path)?;
    let mut lines = reader(path)?.lines();
    for _ in 1..first_data_line {
        lines.next();
    }
    Ok(CsvStream {
        path: path.to_path_buf(),
        choice: choice.clone(),
        head: head_text,
        lines,
        next_line: first_data_line,
        carry: None,
        shape,
        given: 0,
        parsed: 0,
        left: Vec::new(),
        right: Vec::new(),
    })
}

/// Whether `path` can be streamed: a CSV profile without geometry columns
/// (those are read with the profile, whole), its distances in metres.
pub fn streamable_csv(path: &Path) -> bool {
    let Ok((head_text, _)) = head(path) else {
        return false;
    };
    let header = head_text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    csv::streamable_header(header)
}

/// The start and spacing of the file's first block of rows, as the parser reads them.
fn first_block_grid(
    path: &Path,
    head_text: &str,
    first_data_line: usize,
    choice: &ChannelChoice,
) -> Result<(f64, f64), FileError> {
    let mut text = head_text.to_string();
    let mut rows = 0;
    for l in reader(path)?.lines().skip(first_data_line - 1) {
        let l = l.map_err(|e| FileError::read(path, e.to_string()))?;
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        text.push_str(&l);
        text.push('\n');
        rows += 1;
        if rows == BLOCK_ROWS {
            break;
        }
    }
    let p = csv::parse_with(&text, choice)
        .map_err(|e| e.in_file(path))?
        .profile;
    // The stream gives left and right samples: one track is refused here as
    // when the file is read whole (a network section needs both wheel paths).
    if p.tracks.len() < 2 {
        return Err(FileError::refused(
            Some(path),
            "one track; a network section needs both wheel paths",
        ));
    }
    Ok((p.start_m, p.dx_m))
}
