//! # servolab
//!
//! Identification, design and evaluation of digital controllers for a DC-motor servo: a motor
//! turning a beam, driven by a PWM current amplifier and read by a 4000-count encoder, sampled at
//! 25 Hz. Everything is in the brief's units: positions and errors in encoder **counts**, commands
//! in **volts**, time in **seconds**.
//!
//! The pipeline is the architecture; each stage is a module with one obvious entry point,
//! re-exported at the crate root in pipeline order:
//!
//! | stage | module | entry point |
//! | --- | --- | --- |
//! | the brief's constants (T, ±4 V, G1, the reference) | [`brief`] | [`brief::time_base`], [`brief::g1`] |
//! | identification data (MAT, CSV) | [`data`] | [`load_experiment_file`] |
//! | system identification | [`identify`](mod@identify) | [`identify()`] |
//! | reference trajectory | [`trajectory`] | [`build_trajectory`] |
//! | controller design (pole placement, tuning) | [`design`](mod@design) | [`design()`], [`tune`] |
//! | the brief's closed loop (one run, many candidates) | [`simulate`] | [`simulate_closed_loop`] |
//! | the virtual rig (evaluation only) | [`lab`] | [`evaluate_on_rig`] |
//! | the whole job | [`pipeline`] | [`run_pipeline`] |
//!
//! and the building blocks they share:
//!
//! | what | module | entry point |
//! | --- | --- | --- |
//! | polynomials | [`poly`] | [`poly::Polynomial`] |
//! | transfer functions with their time base | [`lti`] | [`lti::TransferFunction`] |
//! | c2d / d2c | [`lti::discretize`] | [`lti::discretize::discretize`] |
//! | Bode data, margins, step responses | [`lti`] | [`lti::frequency::frequency_response`], [`lti::margins::margins`] |
//! | the six controller forms, with their time base | [`controller`] | [`controller::Controller`], [`controller::SampledController`] |
//! | the loop D·G, its closed loop and stability | [`feedback`] | [`feedback::Loop`] |
//! | model and controller files, atomic output | [`export`] | [`export::model_file::ModelFile`], [`export::transaction::OutputTransaction`] |
//! | state-space design (Part II): realizations, placement, estimators, LQR, Kalman | [`statespace`] | [`statespace::design::design`] |
//!
//! ```
//! use servolab::controller::{Controller, SampledController};
//! use servolab::{brief, build_trajectory, simulate_closed_loop, trajectory::TrajectorySpec};
//! let plant = brief::g1_zoh(0.04).unwrap(); // ZOH of 6450/(s(s+0.4))
//! let r = build_trajectory(&TrajectorySpec::brief(), plant.time_base()).unwrap();
//! let lead = SampledController::on(Controller::Lead { a: -0.6, b: -0.92, k: 0.004 }, plant.time_base());
//! let run = simulate_closed_loop(&plant, &lead, &r.position_counts,
//!     &servolab::simulate::LoopOptions::default()).unwrap();
//! println!("RMS error {:.2} counts", run.metrics.unwrap().rms_error_counts);
//! ```
//!
//! Conventions (`docs/domain.md` states them): polynomial coefficient order is always explicit
//! (`from_descending`, `from_ascending`); the ARX sign convention has `a1 ≈ 2` for a double
//! integrator; a discrete system carries its sample time in its type and cannot be mixed with a
//! continuous one, and a controller carries the time base it was designed on, so it is never run
//! at another rate. Errors are [`Error`], whose messages say what to do.

#![warn(missing_docs)]

pub mod brief;
pub mod controller;
pub mod data;
pub mod design;
pub mod error;
pub mod export;
pub mod feedback;
pub mod identify;
pub mod lab;
pub mod lti;
pub mod pipeline;
pub mod poly;
mod simd;
pub mod simulate;
pub mod statespace;
pub mod trajectory;

pub use error::{Error, Result};

pub use data::load_experiment_file;
pub use design::analytic::design;
pub use design::tune::tune;
pub use identify::identify;
pub use lab::evaluate::evaluate_on_rig;
pub use pipeline::run_pipeline;
pub use simulate::simulate_closed_loop;
pub use trajectory::build_trajectory;
