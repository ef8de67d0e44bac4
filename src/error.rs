//! The library's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in pathreel, each variant saying where and what to do.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario (file, embedded default or `--set` override) that cannot be used.
    #[error("{origin}: {message}")]
    Scenario { origin: String, message: String },

    /// A* found no path between the two cells.
    #[error(
        "no path from start (row {}, col {}) to goal (row {}, col {}): walls separate them",
        start.0, start.1, goal.0, goal.1
    )]
    NoPath {
        start: (usize, usize),
        goal: (usize, usize),
    },

    /// A file that could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    /// A robot description (URDF) that cannot be turned into a robot.
    #[error("{}: {message}", path.display())]
    Robot { path: PathBuf, message: String },

    /// The physics simulation did something the run cannot recover from.
    #[error("simulation: {0}")]
    Simulation(String),

    /// The renderer could not start or draw.
    #[error("render: {0}")]
    Render(String),

    /// Bad command-line options that clap cannot check on its own.
    #[error("{0}")]
    Usage(String),

    /// Two images that cannot be compared, or an image that cannot be read.
    #[error("{0}")]
    Image(String),
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn scenario(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scenario {
            origin: origin.into(),
            message: message.into(),
        }
    }
}
