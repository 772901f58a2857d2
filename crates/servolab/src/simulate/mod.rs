//! Simulation of the brief's closed loop: one run with its signals, or many candidate
//! controllers at once, through one kernel.
//!
//! Per sample k (see `docs/domain.md`, "The loop"): the plant output y(k) is read;
//! e(k) = r(k) − y(k); the controller computes its unclipped output v(k) from e(k), e(k−1), …
//! and its own past *unclipped* outputs (the limit block sits after D(z) in the brief's diagram,
//! so D(z) never sees the clipping); u(k) = clip(v(k), ±limit) drives the plant through the
//! zero-order hold. The plant is a strictly proper G(z) (y(k) depends on u(k−1), u(k−2), …
//! only) and starts at rest.
//!
//! | what | entry point |
//! | --- | --- |
//! | one run, with its signals | [`simulate_closed_loop`], or [`Simulation`] prepared for repeated runs |
//! | many candidates of one form | [`batch::BatchEvaluator`] |
//! | the figures of merit | [`LoopMetrics`] (definitions in [`metrics`]) |
//! | the kernel and its plant/controller interfaces | [`LoopPlant`], [`LoopController`] |
//!
//! **One kernel.** The single run, the batch evaluator's lanes and the virtual rig
//! ([`crate::lab::evaluate`]) are one generic function ([`kernel`]) with another plant, controller
//! and lane type, so the batch's figures equal the single run's bit for bit (a test checks every
//! figure with `==` on every form) and the rig runs a controller through the same recurrence as
//! the model does.
//!
//! A loop whose output leaves ±`divergence_bound_counts` (default 10⁹ counts, 250 000 turns), or
//! whose unclipped command leaves ±`divergence_bound_v` (default 10⁶ V: an internally unstable
//! controller winding up behind the limit), or which becomes non-finite, is
//! [`Outcome::Diverged`]: its samples up to that point are kept for plots, and there are no
//! metrics, so no RMS can be printed for it.
//!
//! ```
//! use servolab::controller::{Controller, SampledController};
//! use servolab::simulate::{simulate_closed_loop, LoopOptions};
//! use servolab::lti::TransferFunction;
//! use servolab::trajectory::{build_trajectory, TrajectorySpec};
//! let g = TransferFunction::discrete(&[5.1326, 5.1053], &[1.0, -1.984127, 0.984127], 0.04).unwrap();
//! let r = build_trajectory(&TrajectorySpec::brief(), g.time_base()).unwrap();
//! let lead = SampledController::new(Controller::Lead { a: -0.6, b: -0.92, k: 0.004 }, 0.04).unwrap();
//! let run = simulate_closed_loop(&g, &lead, &r.position_counts, &LoopOptions::default()).unwrap();
//! let m = run.metrics.unwrap();
//! assert!(m.rms_error_counts > 300.0 && m.peak_command_v < 4.0);
//! ```

pub mod batch;
pub mod kernel;
pub mod lane;
pub(crate) mod linear;
pub mod metrics;
pub(crate) mod single;

pub use kernel::{LoopController, LoopPlant};
pub use lane::{Lane, clip};
pub use metrics::{LoopMetrics, chatter};
pub use single::{
    ClosedLoopRun, LoopOptions, LoopSamples, Outcome, Simulation, simulate_closed_loop,
};
