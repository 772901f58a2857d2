//! # servolab-studio
//!
//! `servolab studio`: the interactive controller designer, served to a browser on this machine.
//! Pick a form, drag the controller's zeros and poles on the z-plane root locus, set the gain
//! (by a slider or for a ζ or ωn), and every panel — root locus with the closed-loop poles,
//! Bode with the margins and Ms, step response, tracking, error and command v with the ±4 V
//! band — is redrawn on the model *and* on the virtual rig, with the figures table and every
//! missed specification. The page's script does no control math: the server computes every
//! number with the `servolab` core and draws every panel with the report's figure code
//! ([`servolab_report::single`]), so the studio, the report and the CLI cannot disagree.
//!
//! Part II ([`state_space`]): a state-space design (pole placement or LQR by Bryson's rule, the
//! estimator and its gain, integral action, N̄ or trajectory feed-forward) with its closed-loop
//! and estimator poles on the z-plane, the Bode diagram of the loop broken at the plant input
//! with its margins and Ms, the step, tracking, error and command panels and the figures table
//! on the model and the rig ([`servolab_report::single_state_space`]), saved as
//! the lab file `<initials>ss….m`.
//!
//! - [`session`]: where it starts (a model file, data, a run folder's model and designs);
//! - [`api`]: the JSON requests and their answers, independent of HTTP;
//! - [`edit`]: a controller's roots and moving one;
//! - [`state_space`]: Part II: a state-space design as the page edits it, the designs it
//!   starts from, its evaluation and its lab file;
//! - `http`: the routes, the Host/Origin guard, the size cap, superseded requests, the embedded
//!   page.
//!
//! **Safety.** The server listens on 127.0.0.1 only; a request whose Host is not
//! `127.0.0.1:PORT` or `localhost:PORT`, or whose Origin is another site, is refused (403: no
//! DNS rebinding, no cross-site use); bodies over [`api::MAX_BODY_BYTES`] are refused (413);
//! values are bounded ([`api::MAX_ABS_VALUE`], [`api::MAX_VARY`]) and one computation runs at a
//! time; bad JSON gets 400 with a message. Files are written only by a save, into the folder
//! the user names, never over an input file, and over an existing file only when asked.
//!
//! ```no_run
//! use servolab_studio::{Studio, session::StudioConfig};
//! let studio = Studio::bind(&StudioConfig { port: 0, ..StudioConfig::default() }).unwrap();
//! println!("{}", studio.url());
//! studio.run().unwrap();
//! ```

#![warn(missing_docs)]

pub mod api;
pub mod edit;
pub mod error;
mod http;
pub mod session;
pub mod state_space;

use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::sync::Arc;

pub use error::{Result, StudioError};

use crate::session::{Session, StudioConfig};

/// The default port (25 Hz servo: 8025).
pub const DEFAULT_PORT: u16 = 8025;

/// A studio bound to its port, ready to serve.
#[derive(Debug)]
pub struct Studio {
    listener: TcpListener,
    session: Session,
}

impl Studio {
    /// Reads the starting point and binds 127.0.0.1:`config.port` (0: any free port).
    ///
    /// # Errors
    /// [`StudioError::PortInUse`] for a busy port; an unreadable starting point.
    pub fn bind(config: &StudioConfig) -> Result<Studio> {
        let session = Session::start(config)?;
        let listener = TcpListener::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, config.port)))
            .map_err(|source| match source.kind() {
                std::io::ErrorKind::AddrInUse => StudioError::PortInUse { port: config.port },
                _ => StudioError::Serve {
                    port: config.port,
                    source,
                },
            })?;
        Ok(Studio { listener, session })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.listener
            .local_addr()
            .unwrap_or_else(|_| SocketAddr::from((Ipv4Addr::LOCALHOST, 0)))
    }

    /// The page's address, `http://127.0.0.1:PORT/`.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.local_addr().port())
    }

    /// Where the model came from, in words.
    pub fn plant_source(&self) -> &str {
        &self.session.plant_source
    }

    /// The rig designs run on, in words.
    pub fn rig_words(&self) -> &str {
        &self.session.rig.words
    }

    /// Serves until the process ends.
    ///
    /// # Errors
    /// [`StudioError::Serve`] when the runtime or the listener fails.
    pub fn run(self) -> Result<()> {
        let port = self.local_addr().port();
        let fail = |source| StudioError::Serve { port, source };
        self.listener.set_nonblocking(true).map_err(fail)?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_io()
            .build()
            .map_err(fail)?;
        let state = Arc::new(http::AppState::new(self.session, port));
        let listener = self.listener;
        runtime.block_on(async move {
            let listener = tokio::net::TcpListener::from_std(listener).map_err(fail)?;
            axum::serve(listener, http::router(state))
                .await
                .map_err(fail)
        })
    }
}
