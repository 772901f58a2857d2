//! The one closed-loop kernel: every loop in servolab (a single run, the batch evaluator's lanes,
//! the virtual rig) is this function with another plant, controller and sink.
//!
//! Per sample k: y(k) = the plant's output; v(k) = the controller's unclipped command from
//! k, r(k), y(k) and the applied command u(k−1); e(k) = r(k) − y(k); u(k) = clip(v(k), ±limit);
//! the figures are accumulated; the sink stores the sample (and may stop the run); the plant
//! advances one period under u(k).
//!
//! The controller interface is a two-degree-of-freedom discrete controller: it sees the
//! reference and the measurement separately and the command that was really applied, so the six
//! transfer-function forms (which use only e = r − y and their own unclipped past), feed-forward,
//! and state-space controllers with estimators and anti-windup (which must be fed the clipped
//! command) all run through the same kernel.

use crate::simulate::lane::Lane;
use crate::simulate::metrics::{Accumulators, MetricSet};

/// A plant as the kernel runs it: an output to read at each sample and a period to advance
/// under the applied command.
pub trait LoopPlant<L> {
    /// Its state between samples (from rest at the start).
    type State;
    /// The state at rest.
    fn start(&self) -> Self::State;
    /// The output y(k) at this sample, counts.
    fn output(&self, state: &mut Self::State) -> L;
    /// Advances one sample period under the applied command `u` (volts), the output read last
    /// being y(k).
    fn advance(&self, state: &mut Self::State, u: L);
}

/// A discrete controller as the kernel runs it, with two degrees of freedom.
pub trait LoopController<L> {
    /// Its state between samples (at rest at the start).
    type State;
    /// The state at rest.
    fn start(&self) -> Self::State;
    /// The unclipped command v(k), volts, from the sample index `k`, the reference r(k) and the
    /// measurement y(k) (counts), and the command applied at the previous sample,
    /// `applied_previous` = u(k−1) (0 at k = 0).
    fn command(&self, state: &mut Self::State, k: usize, r: L, y: L, applied_previous: L) -> L;
}

/// Where the kernel puts each sample, and whether it stops.
pub(crate) trait Sink<L> {
    /// Stores sample `k` (y, e, v, u); returns true to stop the run here.
    fn record(&mut self, k: usize, y: L, e: L, v: L, u: L) -> bool;
}

/// A plant and a controller with their states, as [`run_loop`] runs them (the caller keeps the
/// states, so it can read them afterwards: the rig's, for instance).
pub(crate) struct Parts<'a, P: LoopPlant<L>, C: LoopController<L>, L> {
    pub(crate) plant: &'a P,
    pub(crate) plant_state: &'a mut P::State,
    pub(crate) controller: &'a C,
    pub(crate) controller_state: &'a mut C::State,
}

/// Runs the controller around the plant of `parts` on `reference` with the ±`limit` clip,
/// accumulating the figures `M` in sample order. Returns the accumulators and the sample at
/// which `sink` stopped the run (`None` if it ran to the end).
#[inline(always)]
pub(crate) fn run_loop<L, P, C, M, S>(
    parts: Parts<'_, P, C, L>,
    reference: &[f64],
    limit: f64,
    sink: &mut S,
) -> (Accumulators<L>, Option<usize>)
where
    L: Lane,
    P: LoopPlant<L>,
    C: LoopController<L>,
    M: MetricSet,
    S: Sink<L>,
{
    let zero = L::splat(0.0);
    let Parts {
        plant,
        plant_state,
        controller,
        controller_state,
    } = parts;
    let (mut u1, mut u2) = (zero, zero);
    let mut running = Accumulators::<L>::splat(0.0);
    for (k, &r) in reference.iter().enumerate() {
        let r = L::splat(r);
        let y = plant.output(plant_state);
        let v = controller.command(controller_state, k, r, y, u1);
        let e = r.sub(y);
        let u = v.clip(limit);
        running.add::<M>(k, e, v, [u, u1, u2], limit);
        if sink.record(k, y, e, v, u) {
            return (running, Some(k));
        }
        plant.advance(plant_state, u);
        (u2, u1) = (u1, u);
    }
    (running, None)
}

/// [`run_loop`] from rest: both states from their `start`.
#[inline(always)]
pub(crate) fn run_from_rest<L, P, C, M, S>(
    plant: &P,
    controller: &C,
    reference: &[f64],
    limit: f64,
    sink: &mut S,
) -> (Accumulators<L>, Option<usize>)
where
    L: Lane,
    P: LoopPlant<L>,
    C: LoopController<L>,
    M: MetricSet,
    S: Sink<L>,
{
    let (mut plant_state, mut controller_state) = (plant.start(), controller.start());
    let parts = Parts {
        plant,
        plant_state: &mut plant_state,
        controller,
        controller_state: &mut controller_state,
    };
    run_loop::<L, P, C, M, S>(parts, reference, limit, sink)
}
