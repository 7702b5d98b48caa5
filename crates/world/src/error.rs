//! Errors of scenario loading and validation; every one names where the problem is.

use std::path::PathBuf;

/// A scenario that could not be read, parsed or accepted.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A file (the scenario, a map YAML or its image) could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file that failed.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The JSON is malformed or does not fit the schema (unknown field, wrong type).
    #[error("{field}: {message} (line {line}, column {column})")]
    Syntax {
        /// Path of the field being read, e.g. `regions[3].polygon` (`.` for the top level).
        field: String,
        /// 1-based line in the JSON text.
        line: usize,
        /// 1-based column in the JSON text.
        column: usize,
        /// What serde reported.
        message: String,
    },
    /// A value was read but is not acceptable (NaN, negative noise, polygon outside bounds...).
    #[error("{field}: {message}")]
    Invalid {
        /// Path of the offending field, e.g. `robot.radius` or `regions[3].polygon`.
        field: String,
        /// Why the value is refused.
        message: String,
    },
    /// The occupancy map (YAML or PGM image) is malformed.
    #[error("{}: {message}", path.display())]
    Map {
        /// The map file that is malformed.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An error inside a named file; wraps any of the others.
    #[error("{}: {inner}", file.display())]
    InFile {
        /// The scenario file.
        file: PathBuf,
        /// What went wrong in it.
        inner: Box<ScenarioError>,
    },
}

impl ScenarioError {
    /// An `Invalid` error for `field`.
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The field path this error is about, if it is about one field.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Syntax { field, .. } | ScenarioError::Invalid { field, .. } => {
                Some(field)
            }
            ScenarioError::InFile { inner, .. } => inner.field(),
            _ => None,
        }
    }
}
