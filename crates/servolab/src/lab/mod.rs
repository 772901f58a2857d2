//! The virtual lab: a rig more realistic than the students' linear model, the identification
//! experiments run on it, and the evaluation of a controller on it.
//!
//! The brief's instructor evaluates every submitted controller on a simulation more realistic
//! than the linear one the students design with, and asks them to explain the difference.
//! servolab ships that rig so the whole job runs on a fresh machine with no data file, and so
//! predicted and "measured" performance can be compared honestly.
//!
//! | module | what | entry point |
//! | --- | --- | --- |
//! | [`rig`] | parameters, defaults (`docs/domain.md`), TOML, validation, `--vary` | [`rig::RigParameters`] |
//! | [`dynamics`] | D/A, ZOH, amplifier, stick-slip motor, beam mode, encoder; RK4 | [`dynamics::Rig`] |
//! | [`experiment`] | the seed's three identification experiments | [`experiment::run_experiments`] |
//! | [`evaluate`] | a controller on the rig over the trajectory | [`evaluate::evaluate_on_rig`] |
//! | [`ensemble`] | the lab rig and seeded variations of it, controllers on all of them in parallel | [`ensemble::evaluate_on_ensemble`] |
//!
//! **The wall.** Identification and design must never read the rig's parameters: they see only
//! experiment data ([`crate::data::ExperimentSet`]), exactly as a student sees only `data.mat`.
//! Everything that knows the rig lives under `lab`, and nothing outside `lab` may name it except
//! the command-line front end; `tests/wall.rs` fails if any file under `src/identify/` or
//! `src/design/` refers to `lab`.
//!
//! ```
//! use servolab::controller::{Controller, SampledController};
//! use servolab::lab::{evaluate, rig::RigParameters};
//! use servolab::trajectory::{build_trajectory, TrajectorySpec};
//! let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
//! let lead = SampledController::on(Controller::Lead { a: -0.6, b: -0.92, k: 0.004 }, r.time_base);
//! let lab = evaluate::evaluate_on_rig(&RigParameters::default(), &lead, &r.position_counts,
//!     &evaluate::EvaluationOptions::default()).unwrap();
//! assert!(lab.metrics.rms_error_counts > 300.0 && !lab.travel.exceeded);
//! ```

pub mod dynamics;
pub mod ensemble;
pub mod evaluate;
pub mod experiment;
pub mod rig;
