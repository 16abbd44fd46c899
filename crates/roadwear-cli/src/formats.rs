//! Profile files for the commands: the formats are [`roadwear_io::profile`]
//! (re-exported here whole, so `crate::formats::…` names them); writing a
//! profile file atomically is the CLI's ([`output::write_output`]).

pub use roadwear_io::profile::*;

use std::path::Path;

use roadwear::road::Profile;

use crate::{CliError, output};

/// Write `profile` to `path` (format by extension, `.csv` or `.erd`)
/// atomically; an existing file is replaced only if `force`.
pub fn write_profile(
    path: &Path,
    profile: &Profile,
    notes: &[String],
    force: bool,
) -> Result<(), CliError> {
    let format = Format::of_output(path)?;
    let text = render(profile, format, notes)?;
    output::write_output(path, text.as_bytes(), force)
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn profile_file_errors_are_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let p = csv::parse("distance_m,elevation_m\n0,1\n0.05,2\n").unwrap();
        let e = write_profile(&dir.path().join("c.txt"), &p, &[], false).unwrap_err();
        assert_eq!(e.exit_code(), crate::EXIT_INPUT);
        assert!(
            e.to_string().ends_with(
                "c.txt: unknown profile format, expected a file name ending in .csv or .erd"
            ),
            "{e}"
        );
        for path in [dir.path().join("missing.csv"), dir.path().to_path_buf()] {
            let e = CliError::from(read_profile(&path).unwrap_err());
            assert_eq!(e.exit_code(), crate::EXIT_INPUT, "{e}");
            let e = anyhow::Error::new(read_profile(&path).unwrap_err());
            assert_eq!(crate::exit_code(&e), crate::EXIT_INPUT, "{e}");
        }
    }
}
