//! The library's one error type, and which exit code each kind of failure maps to.

use std::path::PathBuf;

pub use crate::scenario::ScenarioError;

/// Everything that can go wrong in pathreel, each variant saying where and what to do.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario (file, embedded default or `--set` override) that cannot be used.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),

    /// A* found no path between the two cells.
    #[error(
        "no path from start (row {}, col {}) to goal (row {}, col {}): walls separate them",
        start.0, start.1, goal.0, goal.1
    )]
    NoPath {
        /// The start cell (row, column).
        start: (usize, usize),
        /// The goal cell (row, column).
        goal: (usize, usize),
    },

    /// A file that could not be read or written while working. (The I/O error is part of the
    /// message, not a separate cause, so it is printed once.)
    #[error("{}: {cause}{}", path.display(), full_disk_hint(cause))]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        cause: std::io::Error,
    },

    /// A map file (ROS YAML, its image, a MovingAI map, a PNG) that cannot be read as a map.
    #[error("{}: {message}", path.display())]
    Map {
        /// The map file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },

    /// A robot's log (CSV or ROS 2 bag) that cannot be read as poses: the file, and where in it.
    #[error("{}: {message}", path.display())]
    Log {
        /// The log file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },

    /// A robot description (URDF or its meshes) that cannot be turned into a robot.
    #[error("{}: {message}", path.display())]
    Robot {
        /// The URDF or mesh file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },

    /// The physics simulation did something the run cannot recover from.
    #[error("simulation: {0}")]
    Simulation(String),

    /// The renderer could not start or draw.
    #[error("render: {0}")]
    Render(String),

    /// A file that could not be encoded (a glTF scene, a replay page).
    #[error("export: {0}")]
    Export(String),

    /// Bad options that the command line cannot check on its own.
    #[error("{0}")]
    Usage(String),

    /// Two images that cannot be compared, or an image that cannot be read.
    #[error("{0}")]
    Image(String),

    /// A worker thread panicked: a bug, reported with what it was doing.
    #[error("{task} stopped with a panic: {message}")]
    Panic {
        /// What the worker was doing.
        task: String,
        /// What it panicked with.
        message: String,
    },
}

fn full_disk_hint(cause: &std::io::Error) -> &'static str {
    if cause.kind() == std::io::ErrorKind::StorageFull {
        " — the disk holding it is full: free space there or write elsewhere with --out"
    } else {
        ""
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What the program's exit code says about a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// Exit 2: the input is wrong (command line, scenario, URDF, meshes, images to compare).
    BadInput,
    /// Exit 1: the input was fine but the work failed (I/O, full disk, adapter, simulation).
    Working,
}

impl FailureKind {
    /// The process exit code of this failure: 1 while working, 2 for bad input.
    pub fn exit_code(self) -> u8 {
        match self {
            FailureKind::BadInput => 2,
            FailureKind::Working => 1,
        }
    }
}

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause: source,
        }
    }

    pub(crate) fn scenario(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scenario(ScenarioError::new(origin, message))
    }

    /// A panic payload caught from a worker thread, as an error naming the task.
    pub fn from_panic(task: impl Into<String>, payload: &(dyn std::any::Any + Send)) -> Self {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".into());
        Error::Panic {
            task: task.into(),
            message,
        }
    }

    /// Whether this is the input's fault (exit 2) or a failure while working (exit 1).
    pub fn kind(&self) -> FailureKind {
        match self {
            Error::Scenario(_)
            | Error::NoPath { .. }
            | Error::Robot { .. }
            | Error::Map { .. }
            | Error::Log { .. }
            | Error::Usage(_)
            | Error::Image(_) => FailureKind::BadInput,
            Error::Io { .. }
            | Error::Simulation(_)
            | Error::Render(_)
            | Error::Export(_)
            | Error::Panic { .. } => FailureKind::Working,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_errors_exit_2_and_working_failures_exit_1() {
        let input = [
            Error::scenario("x.toml", "bad"),
            Error::Usage("--width 0".into()),
            Error::Robot {
                path: "r.urdf".into(),
                message: "no wheels".into(),
            },
            Error::NoPath {
                start: (0, 0),
                goal: (1, 1),
            },
            Error::Log {
                path: "run.mcap".into(),
                message: "truncated".into(),
            },
        ];
        for e in input {
            assert_eq!(e.kind().exit_code(), 2, "{e}");
        }
        let working = [
            Error::io("out/x.png", std::io::Error::other("disk full")),
            Error::Render("adapter lost".into()),
            Error::Simulation("tipped over".into()),
        ];
        for e in working {
            assert_eq!(e.kind().exit_code(), 1, "{e}");
        }
    }

    #[test]
    fn panic_payloads_become_messages() {
        let caught = std::panic::catch_unwind(|| panic!("boom {}", 7)).unwrap_err();
        let e = Error::from_panic("run `husky open`", caught.as_ref());
        assert_eq!(
            e.to_string(),
            "run `husky open` stopped with a panic: boom 7"
        );
        assert_eq!(e.kind().exit_code(), 1);
    }
}
