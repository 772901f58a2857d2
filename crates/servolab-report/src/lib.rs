//! # servolab-report
//!
//! The servolab HTML report: SVG plots drawn with `plotters` and one self-contained HTML page,
//! and every figure again as a file of its own. This crate renders result structs of the
//! `servolab` library; it recomputes nothing.
//!
//! - [`plot`]: declarative plots (axes with units, series, guides) → SVG text, and their data
//!   as CSV;
//! - [`format`](mod@format): the one number format of tables, captions and axes;
//! - [`html`]: the page model (sections, tables, figures, collapsible parts) → HTML text;
//! - [`diagram`]: the block diagram of the brief's loop as SVG;
//! - [`run`]: the report of `servolab run` ([`render_run`]);
//! - [`specs`]: the missed specifications (the core's one check) in words, with what to try;
//! - [`single`]: the report's figures for one controller (the CLI's `--svg`, the studio);
//! - [`single_state_space`]: the same for one Part II state-space design (the studio).

#![warn(missing_docs)]

pub mod diagram;
pub mod error;
pub mod format;
pub mod html;
pub mod plot;
pub mod run;
pub mod single;
pub mod single_state_space;
pub mod specs;

pub use error::{ReportError, Result};
pub use run::{RunReport, render_run};
