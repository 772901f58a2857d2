//! # servolab
//!
//! Identification, design and evaluation of digital controllers for a DC-motor servo: a motor
//! turning a beam, driven by a PWM current amplifier and read by a 4000-count encoder, sampled at
//! 25 Hz. Everything is in the brief's units: positions and errors in encoder **counts**, commands
//! in **volts**, time in **seconds**.
//!
//! The pipeline is the architecture; each stage is a module with one obvious entry point:
//!
//! | stage | module | entry point |
//! | --- | --- | --- |
//! | polynomials | [`poly`] | [`poly::Polynomial`] |
//! | transfer functions | [`lti`] | [`lti::TransferFunction`] |
//! | c2d / d2c | [`lti::discretize`] | [`lti::discretize::discretize`] |
//! | Bode data | [`lti::frequency`] | [`lti::frequency::frequency_response`] |
//! | margins | [`lti::margins`] | [`lti::margins::margins`] |
//! | step, impulse, lsim | [`lti::time_response`] | [`lti::time_response::step_analysis`] |
//! | reference trajectory | [`trajectory`] | [`trajectory::build_trajectory`] |
//! | controller forms | [`controller`] | [`controller::Controller`] |
//! | the brief's loop | [`closed_loop`] | [`closed_loop::simulate_closed_loop`] |
//! | identification data | [`data`] | [`data::ExperimentSet`] |
//! | system identification | [`identify`] | [`identify::identify`] |
//! | data files (MAT, CSV) | [`data::mat`], [`data::csv`] | [`data::load_experiment_file`] |
//! | model and controller files, atomic output | [`export`] | [`export::model_file::ModelFile`], [`export::transaction::OutputTransaction`] |
//! | the virtual rig (evaluation only) | [`lab`] | [`lab::evaluate::evaluate_on_rig`] |
//! | controller design | [`design`] | [`design::analytic::design`], [`design::tune::tune`] |
//!
//! ```
//! use servolab::{closed_loop, controller::Controller, nominal, trajectory};
//! let plant = nominal::g1_zoh(0.04).unwrap(); // ZOH of 6450/(s(s+0.4))
//! let r = trajectory::build_trajectory(&trajectory::TrajectorySpec::seed_reference()).unwrap();
//! let lead = Controller::Lead { a: -0.6, b: -0.92, k: 0.004 };
//! let run = closed_loop::simulate_closed_loop(&plant, &lead, &r.position_counts,
//!     &closed_loop::LoopOptions::default()).unwrap();
//! println!("RMS error {:.2} counts", run.metrics.unwrap().rms_error_counts);
//! ```
//!
//! Conventions: polynomial coefficient order is always explicit (`from_descending`,
//! `from_ascending`); the ARX sign convention is DOMAIN.md's (`a1 ≈ 2` for a double integrator);
//! a discrete system carries its sample time in its type and cannot be mixed with a continuous
//! one. Errors are [`Error`], whose messages say what to do.

#![warn(missing_docs)]

pub mod closed_loop;
pub mod controller;
pub mod data;
pub mod design;
pub mod error;
pub mod export;
pub mod identify;
pub mod lab;
pub mod lti;
pub mod nominal;
pub mod pipeline;
pub mod poly;
mod simd;
pub mod trajectory;

pub use error::{Error, Result};
