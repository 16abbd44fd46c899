//! Atomic output files.
//!
//! Every file the CLI writes goes through a temporary file in the target's
//! own directory that is renamed over the target only once it is complete,
//! so an interrupted run never leaves a half-written output. Existing files
//! and non-empty output directories are only reused with `--force`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use tempfile::NamedTempFile;

use crate::CliError;

/// Prefix of the temporary files (`.roadwear-XXXXXX…`), so a leftover from a
/// killed process is easy to recognise.
const TEMP_PREFIX: &str = ".roadwear-";

/// Temporary files not yet persisted, removed by [`remove_pending_temp_files`]
/// when the process is interrupted (a normal drop removes them itself).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Delete the temporary files of outputs still being written (for an
/// interrupt handler: the targets themselves are never half-written).
pub fn remove_pending_temp_files() {
    for p in pending().drain(..) {
        let _ = fs::remove_file(p);
    }
}

/// The directory a file is written into (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Check up front that `path` can be written: its directory exists, it is
/// not a directory, and it does not exist yet unless `force`.
/// Call this before long computations so a refused output fails fast.
pub fn check_writable(path: &Path, force: bool) -> Result<(), CliError> {
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "{}: directory `{}` does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(CliError::input(format!(
            "{}: is a directory, expected a file name",
            path.display()
        )));
    }
    if !force && fs::symlink_metadata(path).is_ok() {
        return Err(CliError::input(format!(
            "{}: already exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

/// A temporary file next to `path` whose name ends in `suffix` (e.g. `.png`,
/// for writers that pick a format by extension). Finish it with [`persist`].
pub fn temp_file_for(path: &Path, suffix: &str) -> Result<NamedTempFile, CliError> {
    let dir = parent_dir(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX).suffix(suffix);
    // An output is an ordinary file (0666 less the umask), not the private
    // 0600 of a temporary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(&dir).map_err(|e| {
        CliError::run(format!(
            "{}: cannot create a temporary file in `{}`: {e}",
            path.display(),
            dir.display()
        ))
    })?;
    pending().push(tmp.path().to_path_buf());
    Ok(tmp)
}

/// Flush `tmp` to disk and rename it to `path`; an existing `path` is
/// replaced only if `force` (without it the rename refuses atomically).
pub fn persist(tmp: NamedTempFile, path: &Path, force: bool) -> Result<(), CliError> {
    pending().retain(|p| p != tmp.path());
    tmp.as_file()
        .sync_all()
        .map_err(|e| CliError::run(format!("{}: cannot write: {e}", path.display())))?;
    let result = if force {
        tmp.persist(path).map(|_| ())
    } else {
        tmp.persist_noclobber(path).map(|_| ())
    };
    result.map_err(|e| {
        if e.error.kind() == std::io::ErrorKind::AlreadyExists {
            CliError::input(format!(
                "{}: already exists; pass --force to overwrite it",
                path.display()
            ))
        } else {
            CliError::run(format!("{}: cannot write: {}", path.display(), e.error))
        }
    })
}

/// Write `bytes` to `path` atomically (temporary file in the same directory,
/// then rename), replacing an existing file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    write_output(path, bytes, true)
}

/// Write `bytes` to `path` atomically; an existing `path` is an error unless `force`.
pub fn write_output(path: &Path, bytes: &[u8], force: bool) -> Result<(), CliError> {
    check_writable(path, force)?;
    let mut tmp = temp_file_for(path, ".tmp")?;
    tmp.write_all(bytes)
        .map_err(|e| CliError::run(format!("{}: cannot write: {e}", path.display())))?;
    persist(tmp, path, force)
}

/// Create the output directory `dir` (and its parents). If it exists and is
/// not empty, refuse unless `force` (then files in it may be overwritten;
/// nothing is deleted).
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), CliError> {
    match fs::metadata(dir) {
        Ok(meta) if !meta.is_dir() => Err(CliError::input(format!(
            "{}: exists and is not a directory",
            dir.display()
        ))),
        Ok(_) => {
            let mut entries = fs::read_dir(dir)
                .map_err(|e| CliError::input(format!("{}: cannot read: {e}", dir.display())))?;
            if entries.next().is_some() && !force {
                Err(CliError::input(format!(
                    "{}: output directory is not empty; pass --force to write into it",
                    dir.display()
                )))
            } else {
                Ok(())
            }
        }
        Err(_) => fs::create_dir_all(dir)
            .map_err(|e| CliError::run(format!("{}: cannot create directory: {e}", dir.display()))),
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn refuses_to_overwrite_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_output(&p, b"one", false).unwrap();
        let e = write_output(&p, b"two", false).unwrap_err();
        assert!(
            matches!(e, CliError::Input(ref m) if m.contains("--force")),
            "{e}"
        );
        assert_eq!(fs::read(&p).unwrap(), b"one");
        write_output(&p, b"two", true).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        write_atomic(&p, b"three").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"three");
        // no temporary file is left behind
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn out_dir_must_be_empty_unless_forced() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run/sub");
        prepare_out_dir(&out, false).unwrap();
        assert!(out.is_dir());
        prepare_out_dir(&out, false).unwrap(); // empty: fine
        fs::write(out.join("x"), b"x").unwrap();
        let e = prepare_out_dir(&out, false).unwrap_err();
        assert!(e.to_string().contains("--force"));
        prepare_out_dir(&out, true).unwrap();
        let e = prepare_out_dir(&out.join("x"), true).unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn missing_directory_is_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_output(&dir.path().join("nope/a.csv"), b"x", false).unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }
}
