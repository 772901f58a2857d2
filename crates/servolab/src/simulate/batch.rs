//! The batch evaluator: many candidate controllers of one form through the brief's loop at once.
//!
//! [`BatchEvaluator::evaluate`] runs every candidate (a row of parameter values in the order of
//! [`ControllerKind::parameter_names`]) around one plant on one reference and returns its
//! figures. It is the engine of the tuner's global stage (10⁶ candidates and more).
//!
//! **Identical to the single run, by construction.** The candidates are laid out as a structure
//! of arrays, `LANES` candidates per lane group, and pushed through the *same* generic kernel as
//! the single run [`Simulation`] (`simulate::kernel::run_loop`, written once over a lane type,
//! with the same plant and controller difference equations). The controller's coefficients come
//! from the same expressions as [`Controller::difference_equation`] (`controller::lag_coefficients`,
//! written once over a lane type), and every lane operation is the IEEE operation of the scalar
//! code (no fused multiply-add: Rust never contracts). So each lane's figures are bit for bit
//! those of the single run (a test checks every figure with `==` on every form).
//!
//! The single-run kernel stops at the first sample where |y| leaves the divergence bound or v is
//! not finite. The lanes cannot stop one by one, so the batch kernel runs all samples and keeps
//! the last v. A v that is not finite before the last sample makes u, hence the next y and e,
//! NaN (NaN is kept by the clip) or is ±∞ (then peak |v| is ∞). A lane whose last v is not
//! finite, whose peak |v| passes the bound, or whose Σe² is not below ((bound − max|r|)/2)²,
//! *may* have been stopped by the single-run kernel (if no sample had |e| ≥ (bound − max|r|)/2
//! then every |y| ≤ |r| + |e| < bound). Such suspects are gathered into lane groups of their own
//! and run again with a sink that notes, lane by lane, the first sample where the single run's
//! stop test (|y| beyond the bound or |v| beyond its bound, NaN included) holds: a lane that
//! stops there gets the single run's divergence at that sample, one that never stops the figures
//! of every kind, as the single run gives them. Stable candidates never take that path. (Re-running
//! each suspect alone by the single-run simulator gave the same answers at about five times the
//! cost: in the tuner's box about one candidate in eleven diverges.)
//!
//! **Speed.** The plant order and the controller's length are compile-time constants (plant
//! orders 1 to 4, controllers of order 0 to 2); other orders fall back to the single run per
//! candidate. Per sample and candidate the lead on a second-order plant costs 19 vector
//! operations (the loop form would cost 34); the plant's coefficients are broadcast from scalars
//! so the lane states stay in registers. The kernel is plain Rust over `[f64; LANES]` arrays,
//! which LLVM vectorizes for whatever instruction set the enclosing function is compiled for.
//! The build itself is portable x86-64 (SSE2); on x86-64 the evaluator picks at run time, once,
//! the widest of AVX-512F, AVX2 or the SSE2 baseline that the processor has (*runtime CPU-feature
//! dispatch*, `is_x86_feature_detected!`): the same source is compiled three times with
//! `#[target_feature]`, and the one `unsafe` call into the chosen copy is justified in
//! `run_dispatched`. Wider vectors change how many lanes one instruction does, never what a lane
//! computes, so all three give identical numbers (a test runs every one the processor has;
//! [`BatchEvaluator::with_instruction_set`] picks one). [`BatchEvaluator::evaluate`] spreads lane
//! groups over cores with `rayon`; [`BatchEvaluator::evaluate_serial`] stays on one; the `_into`
//! variants reuse the caller's output vector.
//!
//! ```
//! use servolab::simulate::LoopOptions;
//! use servolab::controller::ControllerKind;
//! use servolab::simulate::batch::{BatchEvaluator, Figures};
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let r = servolab::trajectory::build_trajectory(
//!     &servolab::trajectory::TrajectorySpec::brief(), servolab::brief::time_base()).unwrap().position_counts;
//! let batch = BatchEvaluator::new(&plant, ControllerKind::Lead, &r, &LoopOptions::default()).unwrap();
//! // two leads: (a, b, K) rows
//! let scores = batch.evaluate(&[-0.6, -0.92, 0.004, -0.5, -0.984, 0.02], Figures::Search).unwrap();
//! assert_eq!(scores.len(), 2);
//! assert!(scores[1].rms_error_counts().unwrap() < scores[0].rms_error_counts().unwrap());
//! ```

use rayon::prelude::*;
use serde::Serialize;

use crate::controller::{Controller, ControllerKind, lag_coefficients};
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};
pub use crate::simd::{InstructionSet, available_instruction_sets, instruction_set};
use crate::simulate::kernel::{Sink, run_from_rest};
use crate::simulate::lane::{Lane, clip_select, max};
use crate::simulate::linear::{FixedForm, FixedPlant, with_fixed_orders};
use crate::simulate::metrics::{
    Accumulators, AllMetrics, LoopMetrics, MetricSet, RmsAndPeak, SearchMetrics, chatter_from_sum,
};
use crate::simulate::single::within;
use crate::simulate::{LoopOptions, Outcome, Simulation};

/// Candidates per lane group: 24 doubles are three AVX-512 registers (six AVX2, twelve SSE2),
/// three independent dependency chains per sample, enough to hide the latency of one sample's
/// chain (about 28 cycles) without spilling the lane states (measured best of 16, 24, 32, 40).
pub const LANES: usize = 24;

/// Which figures a batch run keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Figures {
    /// RMS error and peak |v| only (the cheapest run: saturation and RMS).
    RmsAndPeak,
    /// RMS error, peak |v| and chatter: what the tuner's constraints need.
    Search,
    /// Every figure of [`LoopMetrics`].
    All,
}

/// The result of one candidate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CandidateScore {
    /// Completed or diverged (as the single run reports it).
    pub outcome: Outcome,
    /// The figures of a completed run; with [`Figures::RmsAndPeak`] and [`Figures::Search`] the
    /// figures not kept are zero.
    pub metrics: Option<LoopMetrics>,
}

impl CandidateScore {
    /// The RMS error of a completed run, counts.
    pub fn rms_error_counts(&self) -> Option<f64> {
        self.metrics.map(|m| m.rms_error_counts)
    }
}

/// One plant and reference, prepared for many candidates of one controller form.
#[derive(Debug, Clone)]
pub struct BatchEvaluator {
    kind: ControllerKind,
    plant: TransferFunction<Discrete>,
    /// The plant's a₁ … aₙ and b₁ … bₙ.
    plant_a: Vec<f64>,
    plant_b: Vec<f64>,
    reference: Vec<f64>,
    options: LoopOptions,
    /// Σe² at or above this may mean a divergence (module doc).
    suspect_sum_sq: f64,
    /// The instruction set the kernel runs with.
    instruction_set: InstructionSet,
}

impl BatchEvaluator {
    /// Prepares `plant` (strictly proper), controller form `kind`, `reference` (counts) and
    /// `options`, checked as [`Simulation::new`] and [`Simulation::run`] check them.
    ///
    /// # Errors
    /// The errors of [`Simulation::new`] and [`Simulation::run`].
    pub fn new(
        plant: &TransferFunction<Discrete>,
        kind: ControllerKind,
        reference: &[f64],
        options: &LoopOptions,
    ) -> Result<Self> {
        // Validates plant, options and reference exactly as a single run would.
        let probe = Controller::from_parameters(
            kind,
            &kind
                .parameter_names()
                .iter()
                .map(|n| (*n, 0.0))
                .collect::<Vec<_>>(),
        )?;
        let probe = Simulation::new(plant, &probe, options)?;
        probe.figures(reference)?;
        let (plant_a, plant_b) = probe.plant_coefficients();
        let peak_r = reference.iter().fold(0.0, |m: f64, r| m.max(r.abs()));
        let margin = 0.5 * (options.divergence_bound_counts - peak_r);
        Ok(BatchEvaluator {
            kind,
            plant: plant.clone(),
            plant_a: plant_a.to_vec(),
            plant_b: plant_b.to_vec(),
            reference: reference.to_vec(),
            options: *options,
            suspect_sum_sq: if margin > 0.0 { margin * margin } else { 0.0 },
            instruction_set: instruction_set(),
        })
    }

    /// The same evaluator running its kernel with `set` instead of the widest one detected
    /// (to compare them: all give identical numbers); a set the processor lacks is an error.
    pub fn with_instruction_set(mut self, set: InstructionSet) -> Result<Self> {
        crate::simd::require(set)?;
        self.instruction_set = set;
        Ok(self)
    }

    /// The controller form.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// The plant.
    pub fn plant(&self) -> &TransferFunction<Discrete> {
        &self.plant
    }

    /// The reference, counts.
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }

    /// Evaluates the candidates in `parameters` (row-major: one row of
    /// `kind.parameter_names().len()` values per candidate) on all cores (`rayon`).
    pub fn evaluate(&self, parameters: &[f64], figures: Figures) -> Result<Vec<CandidateScore>> {
        let mut out = Vec::new();
        self.evaluate_into(parameters, figures, &mut out)?;
        Ok(out)
    }

    /// As [`BatchEvaluator::evaluate`], into `out` (resized to one score per candidate; its
    /// memory is reused, which spares a large search the page faults of a fresh vector per
    /// call). Lane groups are taken in order, so the scores are those of a serial run.
    pub fn evaluate_into(
        &self,
        parameters: &[f64],
        figures: Figures,
        out: &mut Vec<CandidateScore>,
    ) -> Result<()> {
        let p = self.check_rows(parameters)?;
        resize_for(out, parameters.len() / p);
        let rows_per_task = LANES * 32;
        out.par_chunks_mut(rows_per_task)
            .zip(parameters.par_chunks(rows_per_task * p))
            .for_each(|(scores, rows)| self.evaluate_rows(rows, figures, scores));
        Ok(())
    }

    /// As [`BatchEvaluator::evaluate`], on the calling thread only.
    pub fn evaluate_serial(
        &self,
        parameters: &[f64],
        figures: Figures,
    ) -> Result<Vec<CandidateScore>> {
        let mut out = Vec::new();
        self.evaluate_serial_into(parameters, figures, &mut out)?;
        Ok(out)
    }

    /// As [`BatchEvaluator::evaluate_into`], on the calling thread only.
    pub fn evaluate_serial_into(
        &self,
        parameters: &[f64],
        figures: Figures,
        out: &mut Vec<CandidateScore>,
    ) -> Result<()> {
        let p = self.check_rows(parameters)?;
        resize_for(out, parameters.len() / p);
        self.evaluate_rows(parameters, figures, out);
        Ok(())
    }

    fn check_rows(&self, parameters: &[f64]) -> Result<usize> {
        let p = self.kind.parameter_names().len();
        if !parameters.len().is_multiple_of(p) {
            return Err(Error::InvalidCandidates {
                reason: format!(
                    "{} values do not make whole rows of {p} parameters ({}) of a {} controller",
                    parameters.len(),
                    self.kind.parameter_names().join(", "),
                    self.kind
                ),
            });
        }
        Error::check_finite("candidate parameters", parameters)?;
        Ok(p)
    }

    fn evaluate_rows(&self, rows: &[f64], figures: Figures, out: &mut [CandidateScore]) {
        let p = self.kind.parameter_names().len();
        let mut suspects = Vec::new();
        for (g, (group, scores)) in rows
            .chunks(LANES * p)
            .zip(out.chunks_mut(LANES))
            .enumerate()
        {
            let first = g * LANES;
            match figures {
                Figures::RmsAndPeak => {
                    self.evaluate_group::<RmsAndPeak>(group, first, scores, &mut suspects)
                }
                Figures::Search => {
                    self.evaluate_group::<SearchMetrics>(group, first, scores, &mut suspects)
                }
                Figures::All => {
                    self.evaluate_group::<AllMetrics>(group, first, scores, &mut suspects)
                }
            }
        }
        for group in suspects.chunks(LANES) {
            self.rerun_suspects(rows, group, out);
        }
    }

    /// The lanes of up to `LANES` rows (a short group is padded with its first row).
    fn lane_parameters(
        &self,
        row: impl Fn(usize) -> usize,
        count: usize,
        rows: &[f64],
    ) -> [Lanes; 4] {
        let p = self.kind.parameter_names().len();
        let mut params = [Lanes::splat(0.0); 4];
        for (j, lane) in params.iter_mut().enumerate().take(p) {
            *lane = Lanes(std::array::from_fn(|i| rows[row(i.min(count - 1)) * p + j]));
        }
        params
    }

    /// The lanes' controllers around the plant on the reference, their figures into `acc`;
    /// false for orders without a specialized kernel.
    fn run_lanes<M: MetricSet, S: Sink<Lanes>>(
        &self,
        params: &[Lanes; 4],
        sink: &mut S,
        acc: &mut Accumulators<Lanes>,
    ) -> bool {
        let p = self.kind.parameter_names().len();
        let (f_q, c_q, len) = lag_coefficients(self.kind, &params[..p]);
        run_group::<M, S>(
            self.instruction_set,
            (&self.plant_a, &self.plant_b),
            (&f_q, &c_q, len),
            (&self.reference, self.options.command_limit_v),
            sink,
            acc,
        )
    }

    /// One lane group (up to `LANES` candidates, rows `first`… of the task); the candidates
    /// that may have diverged go to `suspects` (module doc).
    fn evaluate_group<M: MetricSet>(
        &self,
        rows: &[f64],
        first: usize,
        out: &mut [CandidateScore],
        suspects: &mut Vec<usize>,
    ) {
        let p = self.kind.parameter_names().len();
        let count = rows.len() / p;
        let params = self.lane_parameters(|i| i, count, rows);
        let mut sink = LastSink {
            last_v: Lanes::splat(0.0),
        };
        let mut acc = Accumulators::<Lanes>::splat(0.0);
        if !self.run_lanes::<M, _>(&params, &mut sink, &mut acc) {
            for (i, score) in out.iter_mut().enumerate().take(count) {
                *score = self.single_run(&rows[i * p..(i + 1) * p]);
            }
            return;
        }
        let n = self.reference.len();
        let figures = LaneFigures::of::<M>(&acc, n);
        for (i, score) in out.iter_mut().enumerate().take(count) {
            let clean = sink.last_v.0[i].is_finite()
                && acc.max_abs_v.0[i] <= self.options.divergence_bound_v
                && acc.sum_sq_error.0[i] < self.suspect_sum_sq;
            if clean {
                // Written field by field in place: a whole new score staged on the stack and
                // copied costs a store-forwarding stall per candidate.
                score.outcome = Outcome::Completed;
                score.metrics = Some(lane_metrics(&acc, &figures, i));
            } else {
                suspects.push(first + i);
            }
        }
    }

    /// Runs the suspect rows `which` (up to `LANES`, indices into the task's `rows` and `out`)
    /// side by side with the single run's stop test lane by lane, and writes the single run's
    /// answer for each (module doc).
    fn rerun_suspects(&self, rows: &[f64], which: &[usize], out: &mut [CandidateScore]) {
        let p = self.kind.parameter_names().len();
        let params = self.lane_parameters(|i| which[i], which.len(), rows);
        let mut sink = StopLanesSink {
            first_stop: [usize::MAX; LANES],
            bound: self.options.divergence_bound_counts,
            bound_v: self.options.divergence_bound_v,
        };
        let mut acc = Accumulators::<Lanes>::splat(0.0);
        let specialized = self.run_lanes::<AllMetrics, _>(&params, &mut sink, &mut acc);
        let figures = LaneFigures::of::<AllMetrics>(&acc, self.reference.len());
        for (i, &row) in which.iter().enumerate() {
            out[row] = match (specialized, sink.first_stop[i]) {
                (true, usize::MAX) => CandidateScore {
                    outcome: Outcome::Completed,
                    metrics: Some(lane_metrics(&acc, &figures, i)),
                },
                (true, at_sample) => CandidateScore {
                    outcome: Outcome::Diverged { at_sample },
                    metrics: None,
                },
                (false, _) => self.single_run(&rows[row * p..(row + 1) * p]),
            };
        }
    }

    /// The single-run answer of [`Simulation::figures`] for one candidate (used
    /// for suspects and unspecialized orders).
    fn single_run(&self, row: &[f64]) -> CandidateScore {
        let names = self.kind.parameter_names();
        let params: Vec<(&str, f64)> = names.iter().copied().zip(row.iter().copied()).collect();
        let run = Controller::from_parameters(self.kind, &params)
            .and_then(|c| Simulation::new(&self.plant, &c, &self.options))
            .map(|s| s.figures_unchecked(&self.reference));
        match run {
            Ok((outcome, metrics)) => CandidateScore { outcome, metrics },
            // Inputs were validated in `new` and `check_rows`; nothing else can fail.
            Err(_) => EMPTY_SCORE,
        }
    }
}

/// Makes `out` hold `count` scores. Every one is overwritten by the run, so a vector that already
/// has that length is left as it is.
fn resize_for(out: &mut Vec<CandidateScore>, count: usize) {
    if out.len() != count {
        out.clear();
        out.resize(count, EMPTY_SCORE);
    }
}

const EMPTY_SCORE: CandidateScore = CandidateScore {
    outcome: Outcome::Diverged { at_sample: 0 },
    metrics: None,
};

/// The figures of a lane group that take a division or a square root, each computed for all
/// lanes at once (the loops vectorize; IEEE division and square root round the same in a vector
/// as alone). A figure `M` does not keep is zero, the value its zero sum gives.
struct LaneFigures {
    rms_error_counts: Lanes,
    saturated_fraction: Lanes,
    chatter_v: Lanes,
}

impl LaneFigures {
    #[inline(always)]
    fn of<M: MetricSet>(acc: &Accumulators<Lanes>, n: usize) -> Self {
        let count = n as f64;
        let zero = Lanes::splat(0.0);
        LaneFigures {
            rms_error_counts: acc.sum_sq_error.map(|s| (s / count).sqrt()),
            saturated_fraction: if M::SATURATION {
                acc.saturated.map(|s| s / count)
            } else {
                zero
            },
            chatter_v: if M::CHATTER {
                acc.chatter_sum_sq.map(|s| chatter_from_sum(s, n))
            } else {
                zero
            },
        }
    }
}

#[inline(always)]
fn lane_metrics(acc: &Accumulators<Lanes>, figures: &LaneFigures, i: usize) -> LoopMetrics {
    LoopMetrics {
        rms_error_counts: figures.rms_error_counts.0[i],
        max_abs_error_counts: acc.max_abs_error.0[i],
        peak_command_v: acc.max_abs_v.0[i],
        peak_applied_command_v: acc.max_abs_u.0[i],
        saturated_fraction: figures.saturated_fraction.0[i],
        chatter_v: figures.chatter_v.0[i],
    }
}

/// `LANES` runs side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lanes(pub(crate) [f64; LANES]);

impl Lanes {
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = [0.0; LANES];
        for i in 0..LANES {
            out[i] = f(self.0[i], other.0[i]);
        }
        Lanes(out)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = [0.0; LANES];
        for i in 0..LANES {
            out[i] = f(self.0[i]);
        }
        Lanes(out)
    }
}

impl Lane for Lanes {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes([x; LANES])
    }
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self.map2(other, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        self.map2(other, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        self.map2(other, |a, b| a * b)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn clip(self, limit: f64) -> Self {
        self.map(|v| clip_select(v, limit))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.map2(other, max)
    }
    #[inline(always)]
    fn above(self, limit: f64) -> Self {
        self.map(|v| if v > limit { 1.0 } else { 0.0 })
    }
}

/// The batch sink: stores nothing, never stops, keeps the last v (module doc: divergence).
struct LastSink {
    last_v: Lanes,
}

impl Sink<Lanes> for LastSink {
    #[inline(always)]
    fn record(&mut self, _k: usize, _y: Lanes, _e: Lanes, v: Lanes, _u: Lanes) -> bool {
        self.last_v = v;
        false
    }
}

/// The suspects' sink: never stops the lanes, but notes for each the first sample at which the
/// single run's stop test holds (`usize::MAX`: none).
struct StopLanesSink {
    first_stop: [usize; LANES],
    bound: f64,
    bound_v: f64,
}

impl Sink<Lanes> for StopLanesSink {
    #[inline(always)]
    fn record(&mut self, k: usize, y: Lanes, _e: Lanes, v: Lanes, _u: Lanes) -> bool {
        // First a branch-free test of every lane (it vectorizes); the lanes are walked one by
        // one only at a sample where a lane stops, at most `LANES` times a run.
        let (bound, bound_v) = (self.bound, self.bound_v);
        let mut stops = false;
        for i in 0..LANES {
            stops |= (self.first_stop[i] == usize::MAX) & !within(y.0[i], v.0[i], bound, bound_v);
        }
        if stops {
            for (i, first) in self.first_stop.iter_mut().enumerate() {
                if *first == usize::MAX && !within(y.0[i], v.0[i], bound, bound_v) {
                    *first = k;
                }
            }
        }
        false
    }
}

/// Runs one lane group through the specialized kernel for (plant order, controller length),
/// its figures into `out`; false for orders without a specialization (the caller then runs each
/// candidate alone). The figures are written in place: returned, the 1 kB of lane accumulators
/// were copied by `memmove` on their way out.
fn run_group<M: MetricSet, S: Sink<Lanes>>(
    set: InstructionSet,
    (plant_a, plant_b): (&[f64], &[f64]),
    (f_q, c_q, len): (&[Lanes], &[Lanes], usize),
    run: (&[f64], f64),
    sink: &mut S,
    out: &mut Accumulators<Lanes>,
) -> bool {
    macro_rules! fixed {
        ($np:literal, $nc:literal) => {{
            let plant = FixedPlant::<$np>::from_slices(plant_a, plant_b);
            let form = FixedForm::<Lanes, $nc> {
                c: std::array::from_fn(|i| c_q[i]),
                f: std::array::from_fn(|i| f_q[i]),
            };
            run_dispatched::<M, S, $np, $nc>(set, (&plant, &form), run, sink, out);
            true
        }};
    }
    with_fixed_orders!(plant_a.len(), len, fixed, false)
}

/// The plant and the lanes' controllers of one group.
type GroupParts<'a, const NP: usize, const NC: usize> =
    (&'a FixedPlant<NP>, &'a FixedForm<Lanes, NC>);

/// The kernel body shared by every instruction set: `run` is the reference and the limit.
#[inline(always)]
fn run_portable<M: MetricSet, S: Sink<Lanes>, const NP: usize, const NC: usize>(
    (plant, form): GroupParts<'_, NP, NC>,
    (reference, limit): (&[f64], f64),
    sink: &mut S,
    out: &mut Accumulators<Lanes>,
) {
    *out = run_from_rest::<Lanes, _, _, M, _>(plant, form, reference, limit, sink).0;
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_avx512<M: MetricSet, S: Sink<Lanes>, const NP: usize, const NC: usize>(
    parts: GroupParts<'_, NP, NC>,
    run: (&[f64], f64),
    sink: &mut S,
    out: &mut Accumulators<Lanes>,
) {
    run_portable::<M, S, NP, NC>(parts, run, sink, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<M: MetricSet, S: Sink<Lanes>, const NP: usize, const NC: usize>(
    parts: GroupParts<'_, NP, NC>,
    run: (&[f64], f64),
    sink: &mut S,
    out: &mut Accumulators<Lanes>,
) {
    run_portable::<M, S, NP, NC>(parts, run, sink, out)
}

/// Calls the copy of the kernel compiled for the detected instruction set.
#[allow(unsafe_code)]
fn run_dispatched<M: MetricSet, S: Sink<Lanes>, const NP: usize, const NC: usize>(
    set: InstructionSet,
    parts: GroupParts<'_, NP, NC>,
    run: (&[f64], f64),
    sink: &mut S,
    out: &mut Accumulators<Lanes>,
) {
    match set {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `run_avx512` is safe code compiled with AVX-512F instructions; calling it is
        // sound exactly when the processor has AVX-512F. `set` is AVX-512 only if
        // `available_instruction_sets` found it with `is_x86_feature_detected!("avx512f")`
        // (`instruction_set` and `with_instruction_set` both go through it).
        InstructionSet::Avx512 => unsafe { run_avx512::<M, S, NP, NC>(parts, run, sink, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, with AVX2 detected by `is_x86_feature_detected!("avx2")`.
        InstructionSet::Avx2 => unsafe { run_avx2::<M, S, NP, NC>(parts, run, sink, out) },
        _ => run_portable::<M, S, NP, NC>(parts, run, sink, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every figure of every candidate equals the single run's ([`Simulation::run`], which
    /// stores the signals, and [`Simulation::figures`]), bit for bit, for all six forms on a
    /// second- and a third-order plant, stable and unstable candidates alike, including a short
    /// last lane group and an order without a specialization; every instruction set gives the
    /// same numbers.
    #[test]
    fn batch_equals_single_runs() {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let g1 = crate::brief::g1_zoh(0.04).unwrap();
        let g3 = g1
            .series(&TransferFunction::discrete(&[0.3], &[1.0, -0.7], 0.04).unwrap())
            .unwrap();
        let g5 = g3.series(&g3.scale(1e-4).unwrap()).unwrap(); // order 6: no specialization
        let reference = crate::trajectory::build_trajectory(
            &crate::trajectory::TrajectorySpec::brief(),
            g1.time_base(),
        )
        .unwrap()
        .position_counts;
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let mut uniform =
            |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut diverged, mut completed) = (0, 0);
        let wide_open = LoopOptions {
            command_limit_v: 1e300,
            divergence_bound_counts: 1e6,
            divergence_bound_v: 1e300,
        };
        for (plant, options) in [
            (&g1, LoopOptions::default()),
            (&g3, LoopOptions::default()),
            (&g5, LoopOptions::default()),
            (&g1, wide_open),
            (&g3, wide_open),
        ] {
            for kind in ControllerKind::ALL {
                let p = kind.parameter_names().len();
                let count = 3 * LANES + 5;
                let rows: Vec<f64> = (0..count * p)
                    .map(|i| {
                        if i % p == p - 1 {
                            uniform(-0.01, 0.08)
                        } else {
                            uniform(-1.9, 1.2)
                        }
                    })
                    .collect();
                let batch = BatchEvaluator::new(plant, kind, &reference, &options).unwrap();
                let scores = batch.evaluate(&rows, Figures::All).unwrap();
                let serial = batch.evaluate_serial(&rows, Figures::All).unwrap();
                assert_eq!(scores, serial);
                for &set in available_instruction_sets() {
                    let other = batch.clone().with_instruction_set(set).unwrap();
                    assert_eq!(
                        other.evaluate_serial(&rows, Figures::All).unwrap(),
                        scores,
                        "{set:?}"
                    );
                }
                for (i, score) in scores.iter().enumerate() {
                    let names = kind.parameter_names();
                    let params: Vec<(&str, f64)> = names
                        .iter()
                        .copied()
                        .zip(rows[i * p..(i + 1) * p].iter().copied())
                        .collect();
                    let c = Controller::from_parameters(kind, &params).unwrap();
                    let single = Simulation::new(plant, &c, &options).unwrap();
                    let run = single.run(&reference).unwrap();
                    assert_eq!(score.outcome, run.outcome, "{c}");
                    assert_eq!(score.metrics, run.metrics, "{c}");
                    let figures = single.figures(&reference).unwrap();
                    assert_eq!((score.outcome, score.metrics), figures, "{c}");
                    diverged += usize::from(run.metrics.is_none());
                    completed += usize::from(run.metrics.is_some());
                }
                // The cheaper figure sets keep the same values of what they keep.
                let search = batch.evaluate_serial(&rows, Figures::Search).unwrap();
                for (s, full) in search.iter().zip(&scores) {
                    assert_eq!(s.outcome, full.outcome);
                    if let (Some(a), Some(b)) = (s.metrics, full.metrics) {
                        assert_eq!(a.rms_error_counts, b.rms_error_counts);
                        assert_eq!(a.peak_command_v, b.peak_command_v);
                        assert_eq!(a.chatter_v, b.chatter_v);
                    }
                }
            }
        }
        assert!(
            diverged > 10 && completed > 10,
            "the test must exercise diverging ({diverged}) and completed ({completed}) candidates"
        );
    }

    /// The lane-wise difference equation equals `Controller::difference_equation` bit for bit.
    #[test]
    fn lane_difference_equation_is_the_controllers() {
        let rows: [(ControllerKind, &[f64]); 6] = [
            (ControllerKind::P, &[0.013]),
            (ControllerKind::Pi, &[-0.97, 0.011]),
            (ControllerKind::Lead, &[-0.6, -0.92, 0.004]),
            (ControllerKind::Pd, &[-0.9, 0.021]),
            (ControllerKind::Pid, &[-1.8, 0.81, 0.02]),
            (ControllerKind::PidLead, &[-0.3, -1.8, 0.81, 0.02]),
        ];
        for (kind, values) in rows {
            let names = kind.parameter_names();
            let params: Vec<(&str, f64)> =
                names.iter().copied().zip(values.iter().copied()).collect();
            let de = Controller::from_parameters(kind, &params)
                .unwrap()
                .difference_equation();
            let (f, c, len) = lag_coefficients::<f64>(kind, values);
            assert_eq!(&c[..len], &de.b[..], "{kind}");
            assert_eq!(&f[1..len], &de.a[..], "{kind}");
            assert_eq!(f[0], 1.0);
        }
    }
}
