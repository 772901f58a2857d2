//! Controller design: root locus, pole targets, analytic designs, bandwidth, automatic tuning,
//! the batch evaluator behind it (controller files are in [`crate::export`]).
//!
//! Design sees only models (a [`TransferFunction<Discrete>`](crate::lti::TransferFunction) or a
//! set of them), never the virtual rig. The stages, each with one entry point:
//!
//! | stage | module | entry point |
//! | --- | --- | --- |
//! | root locus, critical gain, gains for a target | [`root_locus`] | [`root_locus::root_locus`] |
//! | (ζ, ωn) → z and the z-plane grid | [`targets`] | [`targets::PoleTarget`] |
//! | analytic designs of the six forms | [`analytic`] | [`analytic::design`] |
//! | the reference's bandwidth | [`bandwidth`] | [`bandwidth::trajectory_bandwidth`] |
//! | evaluation of one design | [`evaluate`] | [`evaluate::evaluate_design`] |
//! | many candidates at once | [`batch`] | [`batch::BatchEvaluator`] |
//! | automatic tuning | [`tune`] | [`tune::tune`] |

pub mod analytic;
pub mod bandwidth;
pub mod batch;
pub mod evaluate;
/// Controller files now live in the export stage ([`crate::export::controller_files`]); this
/// path stays for existing callers.
pub use crate::export::controller_files as files;
pub mod root_locus;
pub mod targets;
pub mod tune;
