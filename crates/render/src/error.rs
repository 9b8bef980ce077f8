//! The renderer's typed errors: every message names the file and, where there is one, the line.

use std::path::PathBuf;

/// Everything that can go wrong while loading a scene or checking settings.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written. The message ends with the operating system's
    /// reason, so the reason is deliberately not also given as `source()`: a front end that
    /// prints the chain (`{:#}`) would print it twice.
    #[error("{path}: cannot {action}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What was attempted ("read", "replace").
        action: &'static str,
        /// What the operating system said.
        reason: std::io::Error,
    },
    /// A line of an OBJ or MTL file that does not parse or holds a value that cannot be used.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// A problem with a whole file rather than one line of it.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong, in words.
        message: String,
    },
    /// A render setting or camera parameter outside its meaningful range.
    #[error("invalid setting: {0}")]
    Setting(String),
}

/// The renderer's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A parse error at `path:line`.
    pub(crate) fn parse(path: &std::path::Path, line: usize, message: impl Into<String>) -> Self {
        Self::Parse { path: path.to_path_buf(), line, message: message.into() }
    }

    /// `action` on the file at `path` failed with the operating system's `reason`.
    pub(crate) fn io(path: &std::path::Path, action: &'static str, reason: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), action, reason }
    }

    /// An error about the whole file at `path`.
    pub(crate) fn file(path: &std::path::Path, message: impl Into<String>) -> Self {
        Self::File { path: path.to_path_buf(), message: message.into() }
    }
}
