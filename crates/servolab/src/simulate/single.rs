//! One closed-loop run with its signals ([`Simulation`], [`simulate_closed_loop`]).

use serde::Serialize;
use smallvec::SmallVec;

use crate::brief;
use crate::controller::{Controller, SampledController};
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};
use crate::simulate::kernel::{LoopController, LoopPlant, Parts, Sink, run_from_rest, run_loop};
use crate::simulate::linear::{
    DynamicForm, DynamicPlant, FixedForm, FixedPlant, with_fixed_orders,
};
use crate::simulate::metrics::{Accumulators, AllMetrics, LoopMetrics};

/// Options of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopOptions {
    /// The command limit, volts (±). The brief's limit is [`brief::COMMAND_LIMIT_V`].
    pub command_limit_v: f64,
    /// |y| beyond which the loop is declared diverged, counts.
    pub divergence_bound_counts: f64,
    /// |v| beyond which the controller is declared diverged, volts.
    pub divergence_bound_v: f64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            command_limit_v: brief::COMMAND_LIMIT_V,
            divergence_bound_counts: 1e9,
            divergence_bound_v: 1e6,
        }
    }
}

impl LoopOptions {
    /// Checks that the limit and the bounds are finite and above zero.
    ///
    /// # Errors
    /// [`Error::InvalidLoopOptions`] naming the bad value.
    pub fn validate(&self) -> Result<()> {
        if !(self.command_limit_v.is_finite() && self.command_limit_v > 0.0) {
            return Err(Error::InvalidLoopOptions {
                reason: format!(
                    "the command limit must be a finite number of volts above zero (got {:.6e})",
                    self.command_limit_v
                ),
            });
        }
        for (name, bound) in [
            ("divergence_bound_counts", self.divergence_bound_counts),
            ("divergence_bound_v", self.divergence_bound_v),
        ] {
            if !(bound.is_finite() && bound > 0.0) {
                return Err(Error::InvalidLoopOptions {
                    reason: format!("{name} must be finite and above zero (got {bound:.6e})"),
                });
            }
        }
        Ok(())
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Outcome {
    /// All samples were simulated.
    Completed,
    /// The output left the divergence bound at this sample.
    Diverged {
        /// The first sample outside the bound.
        at_sample: usize,
    },
}

/// Per-sample signals of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct LoopSamples {
    /// k·T, seconds.
    pub time_s: Vec<f64>,
    /// Reference r, counts.
    pub reference_counts: Vec<f64>,
    /// Plant output y, counts.
    pub output_counts: Vec<f64>,
    /// Error e = r − y, counts.
    pub error_counts: Vec<f64>,
    /// Unclipped controller output v, volts.
    pub unclipped_command_v: Vec<f64>,
    /// Applied (clipped) command u, volts.
    pub command_v: Vec<f64>,
}

impl LoopSamples {
    /// Zeroed signals for `n` samples (times and reference left empty).
    pub(crate) fn zeroed(n: usize) -> Self {
        LoopSamples {
            output_counts: zeros(n),
            error_counts: zeros(n),
            unclipped_command_v: zeros(n),
            command_v: zeros(n),
            ..LoopSamples::default()
        }
    }

    /// Keeps the first `kept` samples of `reference` and the signals, with their times.
    pub(crate) fn finish(&mut self, reference: &[f64], kept: usize, time_base: Discrete) {
        self.output_counts.truncate(kept);
        self.error_counts.truncate(kept);
        self.unclipped_command_v.truncate(kept);
        self.command_v.truncate(kept);
        self.time_s = sample_times(kept, time_base.sample_time_s());
        self.reference_counts = reference[..kept].to_vec();
    }
}

/// `n` zeros, allocated and then written: `vec![0.0; n]` asks the allocator for zeroed memory
/// (`calloc`), which glibc serves without its per-thread cache of small blocks; for the
/// kilobyte signals of a run that made the allocator about a fifth of the run's instructions.
fn zeros(n: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(n);
    v.resize(n, 0.0);
    v
}

/// A closed-loop run: how it ended, its figures and its samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedLoopRun {
    /// Completed or diverged.
    pub outcome: Outcome,
    /// The figures, for a completed run only.
    pub metrics: Option<LoopMetrics>,
    /// The signals (up to and including the divergence sample for a diverged run).
    pub samples: LoopSamples,
}

/// Plant coefficients, in place up to the orders with a fixed-size kernel.
type PlantCoefficients = SmallVec<[f64; 4]>;

/// A plant and a controller of one of the six forms, prepared for repeated runs. Preparing one
/// allocates nothing for plants up to order 4 (the coefficients are kept in place): the
/// small allocations it made before were about a fifth of the time of a one-off run.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// Plant a₁ … aₙ (monic A without its 1).
    plant_a: PlantCoefficients,
    /// Plant b₁ … bₙ.
    plant_b: PlantCoefficients,
    /// Controller C = c₀ … cₚ (the first `controller_len` entries).
    controller_c: [f64; 3],
    /// Controller F = 1, f₁ … fₚ (the first `controller_len` entries).
    controller_f: [f64; 3],
    controller_len: usize,
    time_base: Discrete,
    options: LoopOptions,
}

impl Simulation {
    /// Prepares `controller` around the strictly proper `plant`; the controller runs at the
    /// plant's sample time.
    ///
    /// # Errors
    /// Bad options ([`Error::InvalidLoopOptions`]) or a plant that is not strictly proper
    /// ([`Error::NotStrictlyProper`]).
    pub fn new(
        plant: &TransferFunction<Discrete>,
        controller: &Controller,
        options: &LoopOptions,
    ) -> Result<Self> {
        options.validate()?;
        if !plant.is_strictly_proper() {
            return Err(Error::NotStrictlyProper {
                what: "the plant G(z)".into(),
            });
        }
        let (plant_a, plant_b) = plant_coefficients(plant);
        let (controller_f, controller_c, controller_len) = controller.lag_form();
        Ok(Simulation {
            plant_a,
            plant_b,
            controller_c,
            controller_f,
            controller_len,
            time_base: plant.time_base(),
            options: *options,
        })
    }

    /// The time base of the loop (the plant's).
    pub fn time_base(&self) -> Discrete {
        self.time_base
    }

    /// The options it runs with.
    pub fn options(&self) -> &LoopOptions {
        &self.options
    }

    /// Runs the loop on `reference` (counts), keeping every signal.
    ///
    /// # Errors
    /// An empty or non-finite reference ([`Error::InvalidTrajectory`], [`Error::NonFinite`]).
    pub fn run(&self, reference: &[f64]) -> Result<ClosedLoopRun> {
        check_reference(reference)?;
        let n = reference.len();
        let mut samples = LoopSamples::zeroed(n);
        let mut sink = StoringSink::new(&mut samples, &self.options);
        // Every figure in the sample loop: the loop waits on its one dependency chain, and
        // the peaks and the count fill its idle slots (measured faster than separate passes
        // over the stored signals afterwards).
        let (running, diverged_at) = self.dispatch::<AllMetrics, _>(reference, &mut sink);
        let kept = diverged_at.map_or(n, |k| k + 1);
        samples.finish(reference, kept, self.time_base);
        Ok(ClosedLoopRun {
            outcome: diverged_at.map_or(Outcome::Completed, |at_sample| Outcome::Diverged {
                at_sample,
            }),
            metrics: diverged_at.is_none().then(|| running.metrics(kept)),
            samples,
        })
    }

    /// The outcome and figures of a run on `reference` without storing the signals: the same
    /// numbers as [`Simulation::run`], bit for bit.
    ///
    /// # Errors
    /// As [`Simulation::run`].
    pub fn figures(&self, reference: &[f64]) -> Result<(Outcome, Option<LoopMetrics>)> {
        check_reference(reference)?;
        Ok(self.figures_unchecked(reference))
    }

    /// [`Simulation::figures`] for a reference already known to be non-empty and finite.
    pub(crate) fn figures_unchecked(&self, reference: &[f64]) -> (Outcome, Option<LoopMetrics>) {
        let mut sink = BoundSink::new(&self.options);
        match self.dispatch::<AllMetrics, _>(reference, &mut sink) {
            (running, None) => (Outcome::Completed, Some(running.metrics(reference.len()))),
            (_, Some(at_sample)) => (Outcome::Diverged { at_sample }, None),
        }
    }

    /// Runs the kernel specialized for the plant order and controller length (the state in
    /// registers), or with heap state for the other orders: the same sums either way.
    fn dispatch<M: crate::simulate::metrics::MetricSet, S: Sink<f64>>(
        &self,
        reference: &[f64],
        sink: &mut S,
    ) -> (Accumulators<f64>, Option<usize>) {
        let limit = self.options.command_limit_v;
        let (c, f) = self.controller_coefficients();
        macro_rules! fixed {
            ($np:literal, $nc:literal) => {{
                let plant = FixedPlant::<$np>::from_slices(&self.plant_a, &self.plant_b);
                let form = FixedForm::<f64, $nc> {
                    c: std::array::from_fn(|i| c[i]),
                    f: std::array::from_fn(|i| f[i]),
                };
                run_from_rest::<f64, _, _, M, S>(&plant, &form, reference, limit, sink)
            }};
        }
        with_fixed_orders!(
            self.plant_a.len(),
            c.len(),
            fixed,
            self.run_dynamic::<M, S>(reference, sink)
        )
    }

    /// The kernel with heap state (any orders).
    pub(crate) fn run_dynamic<M: crate::simulate::metrics::MetricSet, S: Sink<f64>>(
        &self,
        reference: &[f64],
        sink: &mut S,
    ) -> (Accumulators<f64>, Option<usize>) {
        let (c, f) = self.controller_coefficients();
        let plant = DynamicPlant {
            a: self.plant_a.to_vec(),
            b: self.plant_b.to_vec(),
        };
        let form = DynamicForm {
            c: c.to_vec(),
            f: f.to_vec(),
        };
        let limit = self.options.command_limit_v;
        run_from_rest::<f64, _, _, M, S>(&plant, &form, reference, limit, sink)
    }

    /// The plant's a₁ … aₙ and b₁ … bₙ.
    pub(crate) fn plant_coefficients(&self) -> (&[f64], &[f64]) {
        (&self.plant_a, &self.plant_b)
    }

    /// The controller's C = c₀ … cₚ and F = 1, f₁ … fₚ.
    fn controller_coefficients(&self) -> (&[f64], &[f64]) {
        let len = self.controller_len;
        (&self.controller_c[..len], &self.controller_f[..len])
    }
}

/// Runs `controller` (with its time base) around `plant` on `reference` (counts) with `options`.
///
/// # Errors
/// [`Error::TimeBaseMismatch`] when the controller's sample time is not the plant's, and the
/// errors of [`Simulation::new`] and [`Simulation::run`].
pub fn simulate_closed_loop(
    plant: &TransferFunction<Discrete>,
    controller: &SampledController,
    reference: &[f64],
    options: &LoopOptions,
) -> Result<ClosedLoopRun> {
    controller.time_base().require_same(
        &plant.time_base(),
        "the controller",
        "the plant G(z)",
        "design the controller at the plant's sample time, or resample the plant",
    )?;
    Simulation::new(plant, controller.controller(), options)?.run(reference)
}

/// An empty or non-finite reference is an error.
pub(crate) fn check_reference(reference: &[f64]) -> Result<()> {
    if reference.is_empty() {
        return Err(Error::InvalidTrajectory {
            reason: "the reference is empty".into(),
        });
    }
    Error::check_finite("reference", reference)
}

/// The plant's a₁ … aₙ (monic denominator without its 1) and b₁ … bₙ, in the lag order:
/// aᵢ and bᵢ are the coefficients of zⁿ⁻ⁱ.
fn plant_coefficients(
    plant: &TransferFunction<Discrete>,
) -> (PlantCoefficients, PlantCoefficients) {
    let n = plant.order();
    let lag = |p: &crate::poly::Polynomial| (1..=n).map(|i| p.coefficient(n - i)).collect();
    (lag(plant.denominator()), lag(plant.numerator()))
}

/// k·T for k = 0…n−1 (u32 → f64 converts in one instruction; u64 does not).
pub(crate) fn sample_times(n: usize, sample_time_s: f64) -> Vec<f64> {
    match u32::try_from(n) {
        Ok(n) => (0..n).map(|k| f64::from(k) * sample_time_s).collect(),
        Err(_) => (0..n).map(|k| k as f64 * sample_time_s).collect(),
    }
}

/// The divergence test of the module doc: |y| within its bound and |v| within its bound (NaN
/// fails both).
#[inline(always)]
pub(crate) fn within(y: f64, v: f64, bound: f64, bound_v: f64) -> bool {
    y.abs() <= bound && v.abs() <= bound_v
}

/// The sink that stores nothing and stops at the divergence bound.
pub(crate) struct BoundSink {
    bound: f64,
    bound_v: f64,
}

impl BoundSink {
    pub(crate) fn new(options: &LoopOptions) -> Self {
        BoundSink {
            bound: options.divergence_bound_counts,
            bound_v: options.divergence_bound_v,
        }
    }
}

impl Sink<f64> for BoundSink {
    #[inline(always)]
    fn record(&mut self, _k: usize, y: f64, _e: f64, v: f64, _u: f64) -> bool {
        !within(y, v, self.bound, self.bound_v)
    }
}

/// The four slots of one stored sample: y, e, v and u.
type Slots<'a> = std::iter::Zip<
    std::iter::Zip<std::slice::IterMut<'a, f64>, std::slice::IterMut<'a, f64>>,
    std::iter::Zip<std::slice::IterMut<'a, f64>, std::slice::IterMut<'a, f64>>,
>;

/// The sink that stores every sample and stops at the divergence bound. It walks the four
/// signals with one zipped iterator (the kernel records samples in order from 0), so a sample
/// costs four stores and one end test; indexing each signal by `k` would cost a bounds test per
/// signal and reloads of the vectors' lengths, which the compiler cannot keep in registers
/// across the stores.
pub(crate) struct StoringSink<'a> {
    slots: Slots<'a>,
    bound: f64,
    bound_v: f64,
}

impl<'a> StoringSink<'a> {
    pub(crate) fn new(samples: &'a mut LoopSamples, options: &LoopOptions) -> Self {
        let LoopSamples {
            output_counts,
            error_counts,
            unclipped_command_v,
            command_v,
            ..
        } = samples;
        let measured = output_counts.iter_mut().zip(error_counts.iter_mut());
        let commands = unclipped_command_v.iter_mut().zip(command_v.iter_mut());
        StoringSink {
            slots: measured.zip(commands),
            bound: options.divergence_bound_counts,
            bound_v: options.divergence_bound_v,
        }
    }
}

impl Sink<f64> for StoringSink<'_> {
    #[inline(always)]
    fn record(&mut self, _k: usize, y: f64, e: f64, v: f64, u: f64) -> bool {
        if let Some(((yo, eo), (vo, uo))) = self.slots.next() {
            (*yo, *eo, *vo, *uo) = (y, e, v, u);
        }
        !within(y, v, self.bound, self.bound_v)
    }
}

/// Runs any plant and controller of the kernel's interface on `reference` from the states in
/// `parts`, storing the signals and stopping when `stop(y, v)` says so (the general entry point
/// beside the six forms' fast path: the rig and the state-space controllers use it). Returns the
/// run with the figures of its completed part.
pub(crate) fn run_storing<P, C>(
    parts: Parts<'_, P, C, f64>,
    reference: &[f64],
    limit: f64,
    time_base: Discrete,
    stop: impl Fn(f64, f64) -> bool,
) -> (ClosedLoopRun, Accumulators<f64>)
where
    P: LoopPlant<f64>,
    C: LoopController<f64>,
{
    let n = reference.len();
    let mut samples = LoopSamples::zeroed(n);
    let mut sink = StopSink {
        inner: StoringSink::new(&mut samples, &LoopOptions::default()),
        stop,
    };
    let (running, diverged_at) =
        run_loop::<f64, _, _, AllMetrics, _>(parts, reference, limit, &mut sink);
    let kept = diverged_at.map_or(n, |k| k + 1);
    samples.finish(reference, kept, time_base);
    let run = ClosedLoopRun {
        outcome: diverged_at.map_or(Outcome::Completed, |at_sample| Outcome::Diverged {
            at_sample,
        }),
        metrics: diverged_at.is_none().then(|| running.metrics(kept)),
        samples,
    };
    (run, running)
}

/// A storing sink with its own stopping rule.
struct StopSink<'a, F> {
    inner: StoringSink<'a>,
    stop: F,
}

impl<F: Fn(f64, f64) -> bool> Sink<f64> for StopSink<'_, F> {
    #[inline(always)]
    fn record(&mut self, k: usize, y: f64, e: f64, v: f64, u: f64) -> bool {
        self.inner.record(k, y, e, v, u);
        (self.stop)(y, v)
    }
}
