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
