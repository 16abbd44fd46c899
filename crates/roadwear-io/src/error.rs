//! [`FileError`]: the one shape of error every reader returns.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::profile::ParseError;
use crate::text::one_line;

/// Why a file (or a text meant for one) was refused: where — the path and the
/// 1-based line, each when known — and what.
///
/// It displays on one line as `path:line: what`, `path: what` without a
/// line, `line: what` without a path:
/// `road.csv:12: field `left_m`: found `NaN`, expected a finite number`,
/// `truck.toml: cannot read: no such file`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.render())]
pub struct FileError {
    /// The file (`None`: a text not read from a file, or not yet named).
    pub path: Option<PathBuf>,
    /// 1-based line (`None`: the file as a whole, or a key it does not set).
    pub line: Option<usize>,
    /// What is wrong.
    pub problem: Problem,
}

/// What is wrong with a file, without where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Problem {
    /// A value: `field `f`: found `x`, expected …`.
    Field {
        /// The field (column, channel, header or TOML key, dotted in tables).
        field: String,
        /// What was found.
        found: Found,
        /// What was expected.
        expected: String,
    },
    /// A key the file does not set, whose preset value fails a check in
    /// combination with the file's: `field `f` (not in the file, preset value): found `x`, expected …`.
    Preset {
        /// The key.
        field: String,
        /// Its (preset) value.
        found: String,
        /// What was expected.
        expected: String,
    },
    /// Not TOML: `[field `f`: ]TOML syntax error: …` (the message on one line).
    Syntax {
        /// The key on the error's line, if known.
        field: Option<String>,
        /// The parser's message.
        message: String,
    },
    /// The file could not be read (an I/O failure): `cannot read: no such file`.
    Read {
        /// Why, without the OS error number.
        reason: String,
    },
    /// The file (or profile) as a whole is not acceptable; the message says
    /// what it is and what was expected (`is a directory, expected a profile file (.csv or .erd)`).
    Refused {
        /// The message.
        message: String,
    },
}

/// What was found in a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Found {
    /// Nothing (a missing column or key, an empty file): `found nothing`.
    Nothing,
    /// Text from the file, quoted when printed: ``found `-5` ``.
    Text(String),
    /// A description, printed as is: `found an unknown key`.
    Described(String),
}

impl fmt::Display for Found {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Found::Nothing => write!(f, "nothing"),
            Found::Text(s) => write!(f, "`{s}`"),
            Found::Described(s) => write!(f, "{s}"),
        }
    }
}

impl FileError {
    /// An error about `path` as a whole, with no line.
    pub fn new(path: Option<&Path>, problem: Problem) -> Self {
        FileError {
            path: path.map(Path::to_path_buf),
            line: None,
            problem,
        }
    }

    /// `path: cannot read: reason`.
    pub fn read(path: &Path, reason: impl Into<String>) -> Self {
        FileError::new(
            Some(path),
            Problem::Read {
                reason: reason.into(),
            },
        )
    }

    /// `path: message` (a file refused as a whole).
    pub fn refused(path: Option<&Path>, message: impl Into<String>) -> Self {
        FileError::new(
            path,
            Problem::Refused {
                message: message.into(),
            },
        )
    }

    /// The same error naming `path`.
    pub fn in_file(mut self, path: &Path) -> Self {
        self.path = Some(path.to_path_buf());
        self
    }

    /// Whether the file could not be read at all (an I/O failure) rather than
    /// read and refused.
    pub fn is_read_failure(&self) -> bool {
        matches!(self.problem, Problem::Read { .. })
    }

    fn render(&self) -> String {
        let mut s = String::new();
        match (&self.path, self.line) {
            (Some(p), Some(l)) => s.push_str(&format!("{}:{l}: ", p.display())),
            (Some(p), None) => s.push_str(&format!("{}: ", p.display())),
            (None, Some(l)) => s.push_str(&format!("{l}: ")),
            (None, None) => {}
        }
        match &self.problem {
            Problem::Field {
                field,
                found,
                expected,
            } => s.push_str(&format!("field `{field}`: found {found}, expected {expected}")),
            Problem::Preset {
                field,
                found,
                expected,
            } => s.push_str(&format!(
                "field `{field}` (not in the file, preset value): found `{found}`, expected {expected}"
            )),
            Problem::Syntax { field, message } => {
                if let Some(k) = field {
                    s.push_str(&format!("field `{k}`: "));
                }
                s.push_str(&format!("TOML syntax error: {}", one_line(message)));
            }
            Problem::Read { reason } => s.push_str(&format!("cannot read: {reason}")),
            Problem::Refused { message } => s.push_str(message),
        }
        s
    }
}

impl From<ParseError> for FileError {
    fn from(e: ParseError) -> Self {
        FileError {
            path: None,
            line: Some(e.line),
            problem: Problem::Field {
                field: e.field,
                found: e.found.map_or(Found::Nothing, Found::Text),
                expected: e.expected,
            },
        }
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn shapes() {
        let e = FileError::from(ParseError::new(
            12,
            "left_m",
            Some("NaN"),
            "a finite number",
        ))
        .in_file(Path::new("road.csv"));
        assert_eq!(
            e.to_string(),
            "road.csv:12: field `left_m`: found `NaN`, expected a finite number"
        );
        let e = FileError::read(Path::new("t.toml"), "no such file");
        assert_eq!(e.to_string(), "t.toml: cannot read: no such file");
        assert!(e.is_read_failure());
        let e = FileError {
            path: None,
            line: None,
            problem: Problem::Field {
                field: "roads".into(),
                found: Found::Nothing,
                expected: "a table".into(),
            },
        };
        assert_eq!(
            e.to_string(),
            "field `roads`: found nothing, expected a table"
        );
        let e = FileError {
            path: Some("v.toml".into()),
            line: Some(2),
            problem: Problem::Syntax {
                field: None,
                message: "invalid\n  string".into(),
            },
        };
        assert_eq!(e.to_string(), "v.toml:2: TOML syntax error: invalid string");
        let e = FileError::refused(
            None,
            "a profile CSV holds one or two tracks, this profile has 3",
        );
        assert_eq!(
            e.to_string(),
            "a profile CSV holds one or two tracks, this profile has 3"
        );
    }
}
