//! The studio's error type.

use thiserror::Error;

/// Shorthand for results of the studio crate.
pub type Result<T, E = StudioError> = std::result::Result<T, E>;

/// What can go wrong starting or running the studio.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StudioError {
    /// The port is taken.
    #[error(
        "port {port} on 127.0.0.1 is in use (another studio?): pick another with --port N, or \
         --port 0 for any free port"
    )]
    PortInUse {
        /// The port asked for.
        port: u16,
    },
    /// Binding or serving failed for another reason.
    #[error("cannot serve on 127.0.0.1:{port}: {source}")]
    Serve {
        /// The port.
        port: u16,
        /// The cause.
        source: std::io::Error,
    },
    /// A starting point (model, data, run folder) could not be used.
    #[error("{what}: {source}")]
    Start {
        /// What was being read.
        what: String,
        /// The cause (boxed: the core's error is large).
        source: Box<servolab::Error>,
    },
    /// A run folder without anything the studio can start from.
    #[error("{0}")]
    BadRunFolder(String),
}
