//! Errors of the terrain crate: each names the file (or the input) and the problem.

use atmo_core::error::InvalidField;

/// Any error of the terrain crate.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// A file that cannot be read from the disk.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A file whose contents are not a valid heightmap, image or mesh of its format.
    #[error("{path}: {problem}")]
    Format {
        /// The file (or `<memory>` for data given directly).
        path: String,
        /// What is wrong, in words.
        problem: String,
    },
    /// A parameter outside its allowed range.
    #[error(transparent)]
    Invalid(#[from] InvalidField),
}

impl TerrainError {
    /// A format error for `path`.
    pub fn format(path: impl Into<String>, problem: impl Into<String>) -> Self {
        TerrainError::Format { path: path.into(), problem: problem.into() }
    }
}
