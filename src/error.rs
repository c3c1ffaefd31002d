//! Errors that reach the user. Every input problem names the file, the field and the
//! offending value, so a user can fix a scene without reading our code.

use std::path::{Path, PathBuf};

/// A problem with the user's input (scene, URDF, trajectory) or with a query on it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    /// A file is not well-formed (TOML/JSON syntax, unknown or missing field, wrong type).
    #[error("{}: {message}", path.display())]
    Syntax { path: PathBuf, message: String },
    /// A field is well-formed but its value is not acceptable.
    #[error("{}: field `{field}` = {value}: {reason}", path.display())]
    Field {
        path: PathBuf,
        field: String,
        value: String,
        reason: String,
    },
    /// The URDF cannot be used (missing, not a chain, unknown link, bad geometry).
    #[error("{}: URDF: {reason}", path.display())]
    Urdf { path: PathBuf, reason: String },
}

impl Error {
    /// Shorthand for [`Error::Field`]; `value` is formatted with `Debug` so strings get quotes
    /// and NaN shows as `NaN`.
    pub fn field(
        path: &Path,
        field: impl Into<String>,
        value: impl std::fmt::Debug,
        reason: impl Into<String>,
    ) -> Self {
        Error::Field {
            path: path.to_path_buf(),
            field: field.into(),
            value: format!("{value:?}"),
            reason: reason.into(),
        }
    }

    pub fn urdf(path: &Path, reason: impl Into<String>) -> Self {
        Error::Urdf {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }

    pub fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
