//! Controller design: root locus, pole targets, analytic designs, bandwidth, automatic tuning,
//! (the batch evaluator behind the tuner is [`crate::simulate::batch`]; controller files are in
//! [`crate::export`]).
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
//! | automatic tuning | [`tune`] | [`tune::tune`] |
//! | verdicts on a run (beam never moves, hold error) | [`verdict`] | [`verdict::beam_never_moves`] |
//! | the specifications a design misses | [`specs`] | [`specs::missed_specs`] |

pub mod analytic;
pub mod bandwidth;
pub mod evaluate;
pub mod root_locus;
pub mod specs;
pub mod stated_time;
pub mod targets;
pub mod tune;
pub mod verdict;
