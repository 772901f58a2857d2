//! The brief's closed loop, sample by sample, and its figures of merit.
//!
//! Per sample k (DOMAIN.md, "The loop"): the plant output y(k) is read; e(k) = r(k) − y(k);
//! the controller computes its unclipped output v(k) from e(k), e(k−1), … and its own past
//! *unclipped* outputs (the limit block sits after D(z) in the brief's diagram, so D(z) never sees
//! the clipping); u(k) = clip(v(k), ±limit) drives the plant through the zero-order hold. The
//! plant is a strictly proper G(z) (y(k) depends on u(k−1), u(k−2), … only) and starts at rest.
//!
//! Figures ([`LoopMetrics`]):
//! - `rms_error_counts` = sqrt(Σ e(k)² / N) over all N samples;
//! - `peak_command_v` = max |v(k)|, the command the controller asks for (above the limit means
//!   the loop saturated); `peak_applied_command_v` = max |u(k)|;
//! - `saturated_fraction`: the share of samples with |v(k)| > limit;
//! - `chatter_v`: the RMS of the second difference of the applied command divided by four,
//!   sqrt(mean(((u(k) − 2u(k−1) + u(k−2))/4)²)) over k = 2…N−1. A command alternating ±A at the
//!   Nyquist rate gives A; a smooth command gives nearly 0, so the figure isolates the
//!   sample-to-sample chatter the brief warns about.
//!
//! A loop whose output leaves ±`divergence_bound_counts` (default 10⁹ counts, 250 000 turns), or
//! whose unclipped command leaves ±`divergence_bound_v` (default 10⁶ V: an internally unstable
//! controller winding up behind the limit), or which becomes non-finite, is
//! [`Outcome::Diverged`]: its samples up to that point are kept for plots, and there are no
//! metrics, so no RMS can be printed for it.
//!
//! ```
//! use servolab::closed_loop::{simulate_closed_loop, LoopOptions};
//! use servolab::controller::Controller;
//! use servolab::lti::TransferFunction;
//! use servolab::trajectory::{build_trajectory, TrajectorySpec};
//! let g = TransferFunction::discrete(&[5.1326, 5.1053], &[1.0, -1.984127, 0.984127], 0.04).unwrap();
//! let r = build_trajectory(&TrajectorySpec::seed_reference()).unwrap();
//! let lead = Controller::Lead { a: -0.6, b: -0.92, k: 0.004 };
//! let run = simulate_closed_loop(&g, &lead, &r.position_counts, &LoopOptions::default()).unwrap();
//! let m = run.metrics.unwrap();
//! assert!(m.rms_error_counts > 300.0 && m.peak_command_v < 4.0);
//! ```

use serde::Serialize;

use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};

/// Calls macro `$m` with the (plant order, loop order, controller numerator length) triples that
/// have a fixed-size kernel: plant orders 1 to 4 with controllers of denominator degree 0 to 2.
macro_rules! with_fixed_orders {
    ($m:ident) => {
        $m!(
            (1, 1, 1),
            (1, 2, 2),
            (1, 3, 3),
            (2, 2, 1),
            (2, 3, 2),
            (2, 4, 3),
            (3, 3, 1),
            (3, 4, 2),
            (3, 5, 3),
            (4, 4, 1),
            (4, 5, 2),
            (4, 6, 3)
        )
    };
}
pub(crate) use with_fixed_orders;

/// Options of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopOptions {
    /// The command limit, volts (±). The brief's limit is 4 V.
    pub command_limit_v: f64,
    /// |y| beyond which the loop is declared diverged, counts.
    pub divergence_bound_counts: f64,
    /// |v| beyond which the controller is declared diverged, volts.
    pub divergence_bound_v: f64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            command_limit_v: 4.0,
            divergence_bound_counts: 1e9,
            divergence_bound_v: 1e6,
        }
    }
}

impl LoopOptions {
    fn validate(&self) -> Result<()> {
        if !(self.command_limit_v.is_finite() && self.command_limit_v > 0.0) {
            return Err(Error::InvalidLoopOptions {
                reason: format!(
                    "the command limit must be a finite number of volts above zero (got {})",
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
                    reason: format!("{name} must be finite and above zero (got {bound})"),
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

/// Figures of merit of a completed run (definitions in the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopMetrics {
    /// RMS tracking error, counts.
    pub rms_error_counts: f64,
    /// Largest |e|, counts.
    pub max_abs_error_counts: f64,
    /// Largest unclipped command |v|, volts.
    pub peak_command_v: f64,
    /// Largest applied command |u|, volts.
    pub peak_applied_command_v: f64,
    /// Share of samples with |v| above the limit.
    pub saturated_fraction: f64,
    /// Chatter in the applied command, volts.
    pub chatter_v: f64,
}

impl LoopMetrics {
    /// The figures of the module doc for the signals of a completed run: errors e (counts),
    /// unclipped commands v and applied commands u (volts), all of one length N ≥ 1, against
    /// the limit `command_limit_v`. Every loop in servolab (the virtual rig's too) reports its
    /// figures through the same sums, so the definitions live in one place.
    ///
    /// ```
    /// use servolab::closed_loop::LoopMetrics;
    /// let m = LoopMetrics::from_signals(&[3.0, -4.0], &[5.0, 1.0], &[4.0, 1.0], 4.0);
    /// assert_eq!(m.rms_error_counts, (12.5f64).sqrt());
    /// assert_eq!((m.peak_command_v, m.saturated_fraction), (5.0, 0.5));
    /// ```
    pub fn from_signals(
        error_counts: &[f64],
        unclipped_command_v: &[f64],
        command_v: &[f64],
        command_limit_v: f64,
    ) -> LoopMetrics {
        let mut running = Running::default();
        let n = error_counts
            .len()
            .min(unclipped_command_v.len())
            .min(command_v.len());
        for k in 0..n {
            let lag = |i: usize| if k >= i { command_v[k - i] } else { 0.0 };
            running.add_all(
                k,
                error_counts[k],
                unclipped_command_v[k],
                command_v[k],
                lag(1),
                lag(2),
                command_limit_v,
            );
        }
        running.metrics(n.max(1))
    }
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

/// A plant and controller prepared for repeated runs.
///
/// The loop is evaluated in an algebraically identical form with a shorter dependency chain.
/// With the plant A(q⁻¹) y = B(q⁻¹) u and the controller F(q⁻¹) v = C(q⁻¹) e (q⁻¹ the one-sample
/// delay, A and F monic), e = r − y gives A e = A r − B u, hence
///
/// ```text
/// (A F) v = (C A) r − (C B) u
/// ```
///
/// so v(k) needs only past v, past *applied* u and the filtered reference (C A) r, and the
/// plant output y(k) (for e, the metrics and the divergence check) is computed beside it from
/// its own recurrence. The newest terms enter each sum last. The plain per-sample form of
/// DOMAIN.md is kept as [`simulate_direct`], and the two agree to rounding (a test).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopKernel {
    /// Plant coefficients of u(k−1), u(k−2), … (length n).
    plant_b: Vec<f64>,
    /// Plant coefficients of y(k−1), y(k−2), … (monic A without its 1; length n).
    plant_a: Vec<f64>,
    /// (A F) without its leading 1: coefficients of v(k−1), v(k−2), … (length n + p).
    loop_m: Vec<f64>,
    /// (C B): coefficients of u(k−1), u(k−2), … (length n + p).
    loop_w: Vec<f64>,
    /// (C A): coefficients of r(k), r(k−1), … (length n + p + 1).
    loop_n: Vec<f64>,
    /// C: the controller's coefficients of e(k), e(k−1), … (length p + 1).
    loop_c: Vec<f64>,
    /// The controller's own difference equation, for [`simulate_direct`].
    controller: crate::controller::DifferenceEquation,
    sample_time_s: f64,
    options: LoopOptions,
}

impl LoopKernel {
    /// Prepares `controller` around the strictly proper `plant`.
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
        let (a_q, b_q) = plant_lag_polynomials(plant);
        let de = controller.difference_equation();
        let mut f_q = vec![1.0];
        f_q.extend_from_slice(&de.a);
        let LoopPolynomials { m, n: nn, w } = loop_polynomials(&a_q, &b_q, &f_q, &de.b);
        Ok(LoopKernel {
            plant_b: b_q[1..].to_vec(),
            plant_a: a_q[1..].to_vec(),
            loop_m: m,
            loop_w: w,
            loop_c: de.b.clone(),
            loop_n: nn,
            controller: de,
            sample_time_s: plant.sample_time_s(),
            options: *options,
        })
    }

    /// The sample period of the plant, seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// The options it runs with.
    pub fn options(&self) -> &LoopOptions {
        &self.options
    }

    /// Runs the loop on `reference` (counts).
    pub fn run(&self, reference: &[f64]) -> Result<ClosedLoopRun> {
        if reference.is_empty() {
            return Err(Error::InvalidTrajectory {
                reason: "the reference is empty".into(),
            });
        }
        Error::check_finite("reference", reference)?;
        let n = reference.len();
        let mut samples = LoopSamples {
            output_counts: vec![0.0; n],
            error_counts: vec![0.0; n],
            unclipped_command_v: vec![0.0; n],
            command_v: vec![0.0; n],
            ..LoopSamples::default()
        };
        let (mut running, diverged_at) = self.simulate_into(reference, &mut samples);
        if diverged_at.is_none() {
            // The order-free figures, from the stored signals in wide passes rather than in
            // the sample loop (which `SampleMetrics` keeps short).
            running.max_abs_error = peak_abs(&samples.error_counts);
            running.max_abs_u = peak_abs(&samples.command_v);
            let limit = self.options.command_limit_v;
            let saturated = samples
                .unclipped_command_v
                .iter()
                .filter(|v| v.abs() > limit)
                .count();
            running.saturated = saturated as f64;
        }
        Ok(self.finish(reference, samples, running, diverged_at))
    }

    fn finish(
        &self,
        reference: &[f64],
        mut samples: LoopSamples,
        running: Running,
        diverged_at: Option<usize>,
    ) -> ClosedLoopRun {
        let kept = diverged_at.map_or(reference.len(), |k| k + 1);
        samples.output_counts.truncate(kept);
        samples.error_counts.truncate(kept);
        samples.unclipped_command_v.truncate(kept);
        samples.command_v.truncate(kept);
        samples.time_s = sample_times(kept, self.sample_time_s);
        samples.reference_counts = reference[..kept].to_vec();
        match diverged_at {
            Some(at_sample) => ClosedLoopRun {
                outcome: Outcome::Diverged { at_sample },
                metrics: None,
                samples,
            },
            None => ClosedLoopRun {
                outcome: Outcome::Completed,
                metrics: Some(running.metrics(kept)),
                samples,
            },
        }
    }

    /// Dispatches to a kernel specialized for the plant order and the loop order, so the loop
    /// state lives in registers; other orders use the same arithmetic with heap state.
    fn simulate_into(&self, reference: &[f64], out: &mut LoopSamples) -> (Running, Option<usize>) {
        macro_rules! dispatch {
            ($(($np:literal, $nv:literal, $nc:literal)),*) => {
                match (self.plant_a.len(), self.loop_m.len(), self.loop_c.len()) {
                    $(($np, $nv, $nc) => self.simulate_fixed::<$np, $nv>(reference, out),)*
                    _ => self.simulate_dynamic(reference, out),
                }
            };
        }
        with_fixed_orders!(dispatch)
    }

    fn simulate_fixed<const NP: usize, const NV: usize>(
        &self,
        reference: &[f64],
        out: &mut LoopSamples,
    ) -> (Running, Option<usize>) {
        let coefficients = FixedCoefficients::<f64, NP, NV>::from_slices(
            &self.plant_a,
            &self.plant_b,
            &self.loop_m,
            &self.loop_n,
            &self.loop_w,
        );
        let slots = out
            .output_counts
            .iter_mut()
            .zip(out.error_counts.iter_mut())
            .zip(out.unclipped_command_v.iter_mut())
            .zip(out.command_v.iter_mut());
        let mut sink = SampleSink {
            slots,
            bound: self.options.divergence_bound_counts,
            bound_v: self.options.divergence_bound_v,
        };
        run_fixed::<f64, SampleMetrics, _, NP, NV>(
            &coefficients,
            reference,
            self.options.command_limit_v,
            &mut sink,
        )
    }

    fn simulate_dynamic(
        &self,
        reference: &[f64],
        out: &mut LoopSamples,
    ) -> (Running, Option<usize>) {
        let (np, nv) = (self.plant_a.len(), self.loop_m.len());
        let (mut vh, mut uh) = (vec![0.0; nv], vec![0.0; nv]);
        let mut yh = vec![0.0; np];
        let limit = self.options.command_limit_v;
        let (bound, bound_v) = (
            self.options.divergence_bound_counts,
            self.options.divergence_bound_v,
        );
        let mut running = Running::default();
        for (k, &r) in reference.iter().enumerate() {
            let mut s = lagged_sum(&self.loop_n, reference, k);
            for i in (1..nv).rev() {
                s -= self.loop_m[i] * vh[i];
                s -= self.loop_w[i] * uh[i];
            }
            let v = if nv > 0 {
                (s - self.loop_m[0] * vh[0]) - self.loop_w[0] * uh[0]
            } else {
                s
            };
            let u = clip(v, limit);
            let mut y = 0.0;
            for j in (0..np).rev() {
                y -= self.plant_a[j] * yh[j];
                y += self.plant_b[j] * uh[j];
            }
            let e = r - y;
            out.set(k, y, e, v, u);
            let (u1, u2) = (out.command_at(k, 1), out.command_at(k, 2));
            running.add_all(k, e, v, u, u1, u2, limit);
            if !(y.abs() <= bound && v.abs() <= bound_v) {
                return (running, Some(k));
            }
            shift_in(&mut vh, v);
            shift_in(&mut uh, u);
            shift_in(&mut yh, y);
        }
        (running, None)
    }
}

/// Running sums and maxima of a run (or of several runs side by side, one per lane), in the
/// same sequential order in every kernel, so all give identical figures.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Accumulators<L> {
    pub(crate) sum_sq_error: L,
    pub(crate) max_abs_error: L,
    pub(crate) max_abs_v: L,
    pub(crate) max_abs_u: L,
    /// A count kept in floating point (exact far beyond any run length).
    pub(crate) saturated: L,
    pub(crate) chatter_sum_sq: L,
}

/// The accumulators of one run.
type Running = Accumulators<f64>;

impl Default for Running {
    fn default() -> Self {
        Accumulators::splat(0.0)
    }
}

impl<L: Lane> Accumulators<L> {
    /// All accumulators at `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> Self {
        let x = L::splat(x);
        Accumulators {
            sum_sq_error: x,
            max_abs_error: x,
            max_abs_v: x,
            max_abs_u: x,
            saturated: x,
            chatter_sum_sq: x,
        }
    }

    /// Adds sample `k` with the applied commands u(k−1), u(k−2) (zero before the start);
    /// `M` says which figures are kept (the others stay at zero).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add<M: MetricSet>(
        &mut self,
        k: usize,
        e: L,
        v: L,
        u: L,
        u1: L,
        u2: L,
        limit: f64,
    ) {
        self.sum_sq_error = self.sum_sq_error.add(e.mul(e));
        let abs_v = v.abs();
        self.max_abs_v = self.max_abs_v.max(abs_v);
        if M::ERROR_PEAK {
            self.max_abs_error = self.max_abs_error.max(e.abs());
        }
        if M::APPLIED_PEAK {
            self.max_abs_u = self.max_abs_u.max(u.abs());
        }
        if M::SATURATION {
            self.saturated = self.saturated.add(abs_v.above(limit));
        }
        if M::CHATTER && k >= 2 {
            let d = u.sub(L::splat(2.0).mul(u1)).add(u2).mul(L::splat(0.25));
            self.chatter_sum_sq = self.chatter_sum_sq.add(d.mul(d));
        }
    }
}

impl Running {
    #[allow(clippy::too_many_arguments)]
    fn add_all(&mut self, k: usize, e: f64, v: f64, u: f64, u1: f64, u2: f64, limit: f64) {
        self.add::<AllMetrics>(k, e, v, u, u1, u2, limit);
    }

    pub(crate) fn metrics(&self, n: usize) -> LoopMetrics {
        let count = n as f64;
        LoopMetrics {
            rms_error_counts: (self.sum_sq_error / count).sqrt(),
            max_abs_error_counts: self.max_abs_error,
            peak_command_v: self.max_abs_v,
            peak_applied_command_v: self.max_abs_u,
            saturated_fraction: self.saturated / count,
            chatter_v: chatter_from_sum(self.chatter_sum_sq, n),
        }
    }
}

/// sqrt(Σ d² / (n − 2)), 0 for fewer than three samples.
pub(crate) fn chatter_from_sum(chatter_sum_sq: f64, n: usize) -> f64 {
    if n >= 3 {
        (chatter_sum_sq / (n - 2) as f64).sqrt()
    } else {
        0.0
    }
}

/// Which figures a kernel accumulates. The sum of squared errors and the peak |v| are always
/// kept (the batch evaluator's divergence test rests on them).
pub(crate) trait MetricSet {
    /// Keep max |e|.
    const ERROR_PEAK: bool;
    /// Keep max |u|.
    const APPLIED_PEAK: bool;
    /// Count the saturated samples.
    const SATURATION: bool;
    /// Keep the chatter sum.
    const CHATTER: bool;
}

/// The figures a single run accumulates sample by sample: the sums (whose value depends on their
/// order) and peak |v|; the order-free peaks and the saturation count are taken afterwards from
/// the stored signals, in passes that vectorize.
struct SampleMetrics;

impl MetricSet for SampleMetrics {
    const ERROR_PEAK: bool = false;
    const APPLIED_PEAK: bool = false;
    const SATURATION: bool = false;
    const CHATTER: bool = true;
}

/// max |x| over finite `x` in eight running maxima (for finite values the maximum in any order
/// is the same number as one sequential [`max`]), 0 for an empty slice.
fn peak_abs(x: &[f64]) -> f64 {
    const N: usize = 8;
    let mut peaks = [0.0f64; N];
    let chunks = x.chunks_exact(N);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..N {
            peaks[i] = max(peaks[i], c[i].abs());
        }
    }
    rest.iter()
        .chain(&peaks)
        .fold(0.0, |peak, v| max(peak, v.abs()))
}

/// Every figure of [`LoopMetrics`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct AllMetrics;

impl MetricSet for AllMetrics {
    const ERROR_PEAK: bool = true;
    const APPLIED_PEAK: bool = true;
    const SATURATION: bool = true;
    const CHATTER: bool = true;
}

/// Arithmetic of one run (`f64`) or of several runs side by side (a lane type of the batch
/// evaluator). Every operation is the IEEE operation applied lane by lane, and the direct-form
/// kernel [`run_direct`] is written once over this trait, so a lane computes bit for bit what
/// [`simulate_direct`] computes (Rust never contracts `a * b + c` into a fused multiply-add).
pub(crate) trait Lane: Copy {
    /// Every lane at `x`.
    fn splat(x: f64) -> Self;
    /// Lane-wise `self + other`.
    fn add(self, other: Self) -> Self;
    /// Lane-wise `self − other`.
    fn sub(self, other: Self) -> Self;
    /// Lane-wise `self · other`.
    fn mul(self, other: Self) -> Self;
    /// Lane-wise |self|.
    fn abs(self) -> Self;
    /// Lane-wise [`clip`] to ±`limit`.
    fn clip(self, limit: f64) -> Self;
    /// Lane-wise [`max`] (`other` where `other > self`).
    fn max(self, other: Self) -> Self;
    /// 1 where `self > limit`, else 0.
    fn above(self, limit: f64) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self + other
    }
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        self - other
    }
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        self * other
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn clip(self, limit: f64) -> Self {
        clip(self, limit)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        max(self, other)
    }
    #[inline(always)]
    fn above(self, limit: f64) -> Self {
        if self > limit { 1.0 } else { 0.0 }
    }
}

/// The coefficients of [`LoopKernel`] in fixed-size arrays (plant order `NP`, loop order `NV`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedCoefficients<L, const NP: usize, const NV: usize> {
    pub(crate) plant_a: [L; NP],
    pub(crate) plant_b: [L; NP],
    pub(crate) loop_m: [L; NV],
    /// Coefficients of r(k−1), r(k−2), … (loop_n without its first entry).
    pub(crate) loop_n_lagged: [L; NV],
    /// The coefficient of r(k).
    pub(crate) loop_n0: L,
    pub(crate) loop_w: [L; NV],
}

impl<const NP: usize, const NV: usize> FixedCoefficients<f64, NP, NV> {
    fn from_slices(pa: &[f64], pb: &[f64], m: &[f64], n: &[f64], w: &[f64]) -> Self {
        FixedCoefficients {
            plant_a: std::array::from_fn(|i| pa[i]),
            plant_b: std::array::from_fn(|i| pb[i]),
            loop_m: std::array::from_fn(|i| m[i]),
            loop_n_lagged: std::array::from_fn(|i| n[i + 1]),
            loop_n0: n[0],
            loop_w: std::array::from_fn(|i| w[i]),
        }
    }
}

/// Where a kernel puts each sample, and whether it stops.
pub(crate) trait Sink<L> {
    /// Stores sample `k` (y, e, v, u); returns true to stop the run here (divergence).
    fn record(&mut self, k: usize, y: L, e: L, v: L, u: L) -> bool;
}

/// The single-run sink: stores the signals and stops at the divergence bound.
struct SampleSink<I> {
    /// (y, e, v, u) slots, one per sample, in order.
    slots: I,
    bound: f64,
    bound_v: f64,
}

impl<'a, I> Sink<f64> for SampleSink<I>
where
    I: Iterator<Item = (((&'a mut f64, &'a mut f64), &'a mut f64), &'a mut f64)>,
{
    #[inline(always)]
    fn record(&mut self, _k: usize, y: f64, e: f64, v: f64, u: f64) -> bool {
        if let Some((((yo, eo), vo), uo)) = self.slots.next() {
            (*yo, *eo, *vo, *uo) = (y, e, v, u);
        }
        !(y.abs() <= self.bound && v.abs() <= self.bound_v)
    }
}

/// The loop kernel of [`LoopKernel`] for plant order `NP` and loop order `NV`, generic over the
/// lane type like [`run_direct`]: (A F) v = (C A) r − (C B) u with the newest terms
/// entering each sum last, y from the plant recurrence beside it, the figures `M` accumulated in
/// sample order. Returns the accumulators and the sample at which `sink` stopped the run.
#[inline(always)]
pub(crate) fn run_fixed<L: Lane, M: MetricSet, S: Sink<L>, const NP: usize, const NV: usize>(
    c: &FixedCoefficients<L, NP, NV>,
    reference: &[f64],
    limit: f64,
    sink: &mut S,
) -> (Accumulators<L>, Option<usize>) {
    // Sums start from −0, the identity of addition, so their first term enters unchanged (one
    // operation fewer per sum; +0 would turn a −0 term into +0).
    let (zero, start) = (L::splat(0.0), L::splat(-0.0));
    // Histories, most recent first: index 0 holds lag 1.
    let (mut vh, mut uh, mut rh) = ([zero; NV], [zero; NV], [zero; NV]);
    let mut yh = [zero; NP];
    let (mut u1, mut u2) = (zero, zero);
    let mut running = Accumulators::<L>::splat(0.0);
    for (k, &r) in reference.iter().enumerate() {
        let r = L::splat(r);
        let mut s = start;
        for i in (0..NV).rev() {
            s = s.add(c.loop_n_lagged[i].mul(rh[i]));
        }
        s = s.add(c.loop_n0.mul(r));
        for i in (1..NV).rev() {
            s = s.sub(c.loop_m[i].mul(vh[i]));
            s = s.sub(c.loop_w[i].mul(uh[i]));
        }
        let v = s.sub(c.loop_m[0].mul(vh[0])).sub(c.loop_w[0].mul(uh[0]));
        let u = v.clip(limit);
        let mut y = start;
        for j in (0..NP).rev() {
            y = y.sub(c.plant_a[j].mul(yh[j]));
            y = y.add(c.plant_b[j].mul(uh[j]));
        }
        let e = r.sub(y);
        running.add::<M>(k, e, v, u, u1, u2, limit);
        if sink.record(k, y, e, v, u) {
            return (running, Some(k));
        }
        (u2, u1) = (u1, u);
        shift_in(&mut vh, v);
        shift_in(&mut uh, u);
        shift_in(&mut rh, r);
        shift_in(&mut yh, y);
    }
    (running, None)
}

/// The loop exactly as DOMAIN.md words it, sample by sample: y(k) from the plant's difference
/// equation, e(k) = r(k) − y(k), v(k) from the controller's difference equation on e and its own
/// unclipped past, u(k) = clip(v(k)). The reference implementation [`LoopKernel`] is tested
/// against (they agree to rounding), and the arithmetic the batch evaluator
/// ([`crate::design::batch`]) reproduces bit for bit: both run one generic kernel.
///
/// Each sum runs from the oldest lag to the newest and starts from −0 (the identity of addition):
///
/// ```text
/// y(k) = ((Σᵢ₌ₙ…₂ (bᵢ u(k−i) − aᵢ y(k−i))) − a₁ y(k−1)) + b₁ u(k−1)
/// v(k) = (Σᵢ₌ₚ…₁ (cᵢ e(k−i) − fᵢ v(k−i))) + c₀ e(k)
/// ```
///
/// with A = 1 + a₁q⁻¹ + … + aₙq⁻ⁿ, B = b₁q⁻¹ + … + bₙq⁻ⁿ the plant and F = 1 + f₁q⁻¹ + …,
/// C = c₀ + c₁q⁻¹ + … the controller's [`Controller::difference_equation`]. The newest terms, the
/// ones the previous sample has just produced, enter last, which keeps the dependency chain from
/// u(k−1) to u(k) short.
pub fn simulate_direct(kernel: &LoopKernel, reference: &[f64]) -> Result<ClosedLoopRun> {
    if reference.is_empty() {
        return Err(Error::InvalidTrajectory {
            reason: "the reference is empty".into(),
        });
    }
    Error::check_finite("reference", reference)?;
    let n = reference.len();
    let mut samples = LoopSamples {
        output_counts: vec![0.0; n],
        error_counts: vec![0.0; n],
        unclipped_command_v: vec![0.0; n],
        command_v: vec![0.0; n],
        ..LoopSamples::default()
    };
    let slots = samples
        .output_counts
        .iter_mut()
        .zip(samples.error_counts.iter_mut())
        .zip(samples.unclipped_command_v.iter_mut())
        .zip(samples.command_v.iter_mut());
    let mut sink = SampleSink {
        slots,
        bound: kernel.options.divergence_bound_counts,
        bound_v: kernel.options.divergence_bound_v,
    };
    let (running, diverged_at) = direct_figures(kernel, reference, &mut sink);
    Ok(kernel.finish(reference, samples, running, diverged_at))
}

/// The figures of [`simulate_direct`] without storing the signals (the batch evaluator's answer
/// for a candidate its lanes cannot settle). `reference` must be non-empty and finite.
pub(crate) fn simulate_direct_figures(
    kernel: &LoopKernel,
    reference: &[f64],
) -> (Outcome, Option<LoopMetrics>) {
    let mut sink = BoundSink {
        bound: kernel.options.divergence_bound_counts,
        bound_v: kernel.options.divergence_bound_v,
    };
    match direct_figures(kernel, reference, &mut sink) {
        (running, None) => (Outcome::Completed, Some(running.metrics(reference.len()))),
        (_, Some(at_sample)) => (Outcome::Diverged { at_sample }, None),
    }
}

/// [`run_direct`] for the kernel's orders, or the same arithmetic with heap state for orders
/// without a specialization.
fn direct_figures<S: Sink<f64>>(
    kernel: &LoopKernel,
    reference: &[f64],
    sink: &mut S,
) -> (Running, Option<usize>) {
    let (pa, pb) = (&kernel.plant_a, &kernel.plant_b);
    let (c, f) = (&kernel.controller.b, &kernel.controller.a);
    let limit = kernel.options.command_limit_v;
    macro_rules! dispatch {
        ($(($np:literal, $nv:literal, $nc:literal)),*) => {
            match (pa.len(), c.len()) {
                $(($np, $nc) => {
                    let coefficients = DirectCoefficients::<f64, $np, $nc> {
                        plant_a: std::array::from_fn(|i| pa[i]),
                        plant_b: std::array::from_fn(|i| pb[i]),
                        controller_c: std::array::from_fn(|i| c[i]),
                        controller_f: std::array::from_fn(|i| if i == 0 { 1.0 } else { f[i - 1] }),
                    };
                    run_direct::<f64, AllMetrics, S, $np, $nc>(&coefficients, reference, limit, sink)
                })*
                _ => direct_dynamic(kernel, reference, sink),
            }
        };
    }
    with_fixed_orders!(dispatch)
}

/// [`run_direct`]'s arithmetic for any orders, with the histories on the heap.
fn direct_dynamic<S: Sink<f64>>(
    kernel: &LoopKernel,
    reference: &[f64],
    sink: &mut S,
) -> (Running, Option<usize>) {
    let (pa, pb) = (&kernel.plant_a, &kernel.plant_b);
    let (c, f) = (&kernel.controller.b, &kernel.controller.a);
    let (np, nc) = (pa.len(), c.len());
    let limit = kernel.options.command_limit_v;
    // Histories, most recent first: index 0 holds lag 1.
    let (mut yh, mut uh) = (vec![0.0; np], vec![0.0; np]);
    let (mut eh, mut vh) = (vec![0.0; nc], vec![0.0; nc]);
    let (mut u1, mut u2) = (0.0, 0.0);
    let mut running = Running::default();
    for (k, &r) in reference.iter().enumerate() {
        let mut y = -0.0;
        for i in (1..np).rev() {
            y += pb[i] * uh[i] - pa[i] * yh[i];
        }
        if np > 0 {
            y = (y - pa[0] * yh[0]) + pb[0] * uh[0];
        }
        let e = r - y;
        let mut v = -0.0;
        for i in (1..nc).rev() {
            v += c[i] * eh[i - 1] - f[i - 1] * vh[i - 1];
        }
        if nc > 0 {
            v += c[0] * e;
        }
        let u = clip(v, limit);
        running.add_all(k, e, v, u, u1, u2, limit);
        if sink.record(k, y, e, v, u) {
            return (running, Some(k));
        }
        (u2, u1) = (u1, u);
        shift_in(&mut yh, y);
        shift_in(&mut uh, u);
        shift_in(&mut eh, e);
        shift_in(&mut vh, v);
    }
    (running, None)
}

/// The plant and controller coefficients of [`run_direct`] (plant order `NP`, controller
/// numerator length `NC`, its denominator of the same length).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DirectCoefficients<L, const NP: usize, const NC: usize> {
    /// a₁ … aₙ (the same on every lane: kept once, which frees vector registers).
    pub(crate) plant_a: [f64; NP],
    /// b₁ … bₙ.
    pub(crate) plant_b: [f64; NP],
    /// c₀ … cₚ.
    pub(crate) controller_c: [L; NC],
    /// 1, f₁ … fₚ (the leading 1 is not used).
    pub(crate) controller_f: [L; NC],
}

/// The loop as [`simulate_direct`] states it, written once for one run (`L = f64`) and for lanes
/// of runs (the batch evaluator): the figures `M` accumulated in sample order. Returns the
/// accumulators and the sample at which `sink` stopped the run.
#[inline(always)]
pub(crate) fn run_direct<L: Lane, M: MetricSet, S: Sink<L>, const NP: usize, const NC: usize>(
    c: &DirectCoefficients<L, NP, NC>,
    reference: &[f64],
    limit: f64,
    sink: &mut S,
) -> (Accumulators<L>, Option<usize>) {
    let (zero, start) = (L::splat(0.0), L::splat(-0.0));
    // Histories, most recent first: index 0 holds lag 1 (the controller's have NC − 1 used).
    let (mut yh, mut uh) = ([zero; NP], [zero; NP]);
    let (mut eh, mut vh) = ([zero; NC], [zero; NC]);
    let (mut u1, mut u2) = (zero, zero);
    let mut running = Accumulators::<L>::splat(0.0);
    for (k, &r) in reference.iter().enumerate() {
        let r = L::splat(r);
        let mut y = start;
        for i in (1..NP).rev() {
            let (a, b) = (L::splat(c.plant_a[i]), L::splat(c.plant_b[i]));
            y = y.add(b.mul(uh[i]).sub(a.mul(yh[i])));
        }
        if NP > 0 {
            let (a, b) = (L::splat(c.plant_a[0]), L::splat(c.plant_b[0]));
            y = y.sub(a.mul(yh[0])).add(b.mul(uh[0]));
        }
        let e = r.sub(y);
        let mut v = start;
        for i in (1..NC).rev() {
            v = v.add(
                c.controller_c[i]
                    .mul(eh[i - 1])
                    .sub(c.controller_f[i].mul(vh[i - 1])),
            );
        }
        if NC > 0 {
            v = v.add(c.controller_c[0].mul(e));
        }
        let u = v.clip(limit);
        running.add::<M>(k, e, v, u, u1, u2, limit);
        if sink.record(k, y, e, v, u) {
            return (running, Some(k));
        }
        (u2, u1) = (u1, u);
        shift_in(&mut yh, y);
        shift_in(&mut uh, u);
        shift_in(&mut eh, e);
        shift_in(&mut vh, v);
    }
    (running, None)
}

/// The single-run sink that stores nothing and stops at the divergence bound.
struct BoundSink {
    bound: f64,
    bound_v: f64,
}

impl Sink<f64> for BoundSink {
    #[inline(always)]
    fn record(&mut self, _k: usize, y: f64, _e: f64, v: f64, _u: f64) -> bool {
        !(y.abs() <= self.bound && v.abs() <= self.bound_v)
    }
}

/// (C A) r at sample k: Σᵢ nᵢ r(k − i), summed from the oldest lag to the newest, r < 0 being 0;
/// starts from −0, the identity of addition, so the first term enters unchanged.
#[inline(always)]
fn lagged_sum(c: &[f64], x: &[f64], k: usize) -> f64 {
    let mut s = -0.0;
    for i in (0..c.len()).rev() {
        if k >= i {
            s += c[i] * x[k - i];
        }
    }
    s
}

/// k·T for k = 0…n−1 (u32 → f64 converts in one instruction; u64 does not).
fn sample_times(n: usize, sample_time_s: f64) -> Vec<f64> {
    match u32::try_from(n) {
        Ok(n) => (0..n).map(|k| f64::from(k) * sample_time_s).collect(),
        Err(_) => (0..n).map(|k| k as f64 * sample_time_s).collect(),
    }
}

/// The plant's polynomials in q⁻¹, ascending in the lag: A = [1, a1, …, an] (monic) and
/// B = [0, b1, …, bn].
pub(crate) fn plant_lag_polynomials(plant: &TransferFunction<Discrete>) -> (Vec<f64>, Vec<f64>) {
    let n = plant.order();
    (
        plant.denominator().descending(),
        plant.numerator().descending_padded(n + 1),
    )
}

/// The loop's polynomials in q⁻¹ without the leading 1 of A F, as [`LoopKernel`] stores them.
pub(crate) struct LoopPolynomials<L> {
    /// (A F) without its leading 1: coefficients of v(k−1), v(k−2), …
    pub(crate) m: Vec<L>,
    /// (C A): coefficients of r(k), r(k−1), …
    pub(crate) n: Vec<L>,
    /// (C B): coefficients of u(k−1), u(k−2), …
    pub(crate) w: Vec<L>,
}

/// The loop polynomials from the plant's A, B (lag order, [`plant_lag_polynomials`]) and the
/// controller's F = [1, a1, …] and C = [b0, b1, …] (its difference equation).
pub(crate) fn loop_polynomials(
    a_q: &[f64],
    b_q: &[f64],
    f_q: &[f64],
    c_q: &[f64],
) -> LoopPolynomials<f64> {
    let lags = (a_q.len() - 1) + (f_q.len() - 1);
    let (mut m, mut n, mut w) = (
        vec![0.0; lags + 1],
        vec![0.0; lags + 1],
        vec![0.0; lags + 1],
    );
    loop_polynomials_into(a_q, b_q, f_q, c_q, [&mut m, &mut n, &mut w]);
    LoopPolynomials {
        m: m[1..].to_vec(),
        n,
        w: w[1..].to_vec(),
    }
}

/// A F, C A and C B into `m`, `n`, `w` (each of length lags + 1, leading terms included), for
/// one run or for lanes of runs: the same products summed in the same order.
#[inline(always)]
pub(crate) fn loop_polynomials_into<L: Lane>(
    a_q: &[L],
    b_q: &[L],
    f_q: &[L],
    c_q: &[L],
    [m, n, w]: [&mut [L]; 3],
) {
    convolve_into(a_q, f_q, m);
    convolve_into(c_q, a_q, n);
    convolve_into(c_q, b_q, w);
}

/// The first `out.len()` coefficients of the product of two polynomials in q⁻¹ (ascending lags).
#[inline(always)]
fn convolve_into<L: Lane>(a: &[L], b: &[L], out: &mut [L]) {
    for o in out.iter_mut() {
        *o = L::splat(0.0);
    }
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            if i + j < out.len() {
                out[i + j] = out[i + j].add(x.mul(*y));
            }
        }
    }
}

/// The ±limit clip (branches, which the predictor takes out of the dependency chain).
#[inline(always)]
pub(crate) fn clip(v: f64, limit: f64) -> f64 {
    if v > limit {
        limit
    } else if v < -limit {
        -limit
    } else {
        v
    }
}

/// Shifts a most-recent-first history by one and puts `x` in front.
#[inline(always)]
fn shift_in<L: Copy>(history: &mut [L], x: L) {
    for i in (1..history.len()).rev() {
        history[i] = history[i - 1];
    }
    if let Some(first) = history.first_mut() {
        *first = x;
    }
}

impl LoopSamples {
    /// The applied command `lag` samples before sample k (zero before the start).
    #[inline(always)]
    fn command_at(&self, k: usize, lag: usize) -> f64 {
        if k >= lag {
            self.command_v[k - lag]
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn set(&mut self, k: usize, y: f64, e: f64, v: f64, u: f64) {
        self.output_counts[k] = y;
        self.error_counts[k] = e;
        self.unclipped_command_v[k] = v;
        self.command_v[k] = u;
    }
}

/// Runs `controller` around `plant` on `reference` (counts) with `options`.
pub fn simulate_closed_loop(
    plant: &TransferFunction<Discrete>,
    controller: &Controller,
    reference: &[f64],
    options: &LoopOptions,
) -> Result<ClosedLoopRun> {
    LoopKernel::new(plant, controller, options)?.run(reference)
}

#[inline(always)]
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// sqrt(mean(((u(k) − 2u(k−1) + u(k−2))/4)²)), 0 for fewer than three samples.
pub fn chatter(u: &[f64]) -> f64 {
    if u.len() < 3 {
        return 0.0;
    }
    let m = u.len() - 2; // number of second differences
    let d = |j: usize| (u[j + 2] - 2.0 * u[j + 1] + u[j]) * 0.25;
    let mut lanes = [0.0; 4];
    let whole = m / 4 * 4;
    for base in (0..whole).step_by(4) {
        for i in 0..4 {
            let x = d(base + i);
            lanes[i] += x * x;
        }
    }
    for j in whole..m {
        let x = d(j);
        lanes[0] += x * x;
    }
    (((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) / m as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::time_response::forced_response;

    fn plant() -> TransferFunction<Discrete> {
        TransferFunction::discrete(&[5.1326, 5.1053], &[1.0, -1.984127, 0.984127], 0.04).unwrap()
    }

    /// Without saturation the loop is linear: y equals the forced response of the closed loop
    /// DG/(1 + DG) to r, a second, independent computation.
    #[test]
    fn unsaturated_loop_equals_closed_loop_transfer_function() {
        let g = plant();
        let c = Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 0.004,
        };
        let r: Vec<f64> = (0..126).map(|k| 1000.0 * (k as f64 * 0.1).sin()).collect();
        let options = LoopOptions {
            command_limit_v: 1e6,
            ..LoopOptions::default()
        };
        let run = simulate_closed_loop(&g, &c, &r, &options).unwrap();
        let t = c
            .transfer_function(0.04)
            .unwrap()
            .series(&g)
            .unwrap()
            .unity_feedback()
            .unwrap();
        let y = forced_response(&t, &r).unwrap().output;
        for (a, b) in run.samples.output_counts.iter().zip(&y) {
            assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn saturation_clips_u_but_not_v() {
        let g = plant();
        let c = Controller::P { k: 0.01 };
        let r = vec![1000.0; 50];
        let options = LoopOptions {
            command_limit_v: 0.5,
            ..LoopOptions::default()
        };
        let run = simulate_closed_loop(&g, &c, &r, &options).unwrap();
        let m = run.metrics.unwrap();
        assert_eq!(run.samples.unclipped_command_v[0], 10.0);
        assert_eq!(run.samples.command_v[0], 0.5);
        assert!(m.saturated_fraction > 0.0);
        assert_eq!(m.peak_applied_command_v, 0.5);
    }

    #[test]
    fn unstable_loop_is_flagged_not_nan() {
        let g = plant();
        let c = Controller::P { k: -5.0 };
        let r = vec![1.0; 2000];
        let options = LoopOptions {
            command_limit_v: 1e300,
            ..LoopOptions::default()
        };
        let run = simulate_closed_loop(&g, &c, &r, &options).unwrap();
        assert!(matches!(run.outcome, Outcome::Diverged { .. }));
        assert!(run.metrics.is_none());
    }

    #[test]
    fn chatter_of_alternation_is_its_amplitude() {
        let u: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        assert!((chatter(&u) - 0.3).abs() < 1e-15);
        let ramp: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        assert!(chatter(&ramp) < 1e-15);
    }

    #[test]
    fn biproper_plant_and_bad_options_are_rejected() {
        let biproper = TransferFunction::discrete(&[1.0, 0.0], &[1.0, -0.5], 0.04).unwrap();
        let c = Controller::P { k: 1.0 };
        assert!(simulate_closed_loop(&biproper, &c, &[1.0], &LoopOptions::default()).is_err());
        let bad = LoopOptions {
            command_limit_v: 0.0,
            ..LoopOptions::default()
        };
        assert!(simulate_closed_loop(&plant(), &c, &[1.0], &bad).is_err());
        assert!(simulate_closed_loop(&plant(), &c, &[], &LoopOptions::default()).is_err());
        assert!(simulate_closed_loop(&plant(), &c, &[f64::NAN], &LoopOptions::default()).is_err());
    }

    /// The heap fallback of the direct form is the fixed-order kernel's arithmetic: on orders that
    /// have a kernel, both give the same figures bit for bit and stop at the same sample (stable,
    /// saturating and diverging loops, every controller form).
    #[test]
    fn direct_fallback_equals_fixed_kernel() {
        let g3 = plant()
            .series(&TransferFunction::discrete(&[0.3], &[1.0, -0.7], 0.04).unwrap())
            .unwrap();
        let reference: Vec<f64> = (0..126)
            .map(|k| 1000.0 * (f64::from(k) * 0.07).sin())
            .collect();
        let controllers = [
            Controller::P { k: 0.004 },
            Controller::Pi { b: -0.97, k: 0.003 },
            Controller::Lead {
                a: -0.6,
                b: -0.92,
                k: 0.004,
            },
            Controller::Lead {
                a: -0.6,
                b: -0.92,
                k: 0.5,
            },
            Controller::Pd { b: -0.9, k: 0.02 },
            Controller::Pid {
                b1: -1.8,
                b2: 0.81,
                k: 0.02,
            },
            Controller::PidLead {
                a: 1.3,
                b1: -1.8,
                b2: 0.81,
                k: 0.02,
            },
        ];
        let mut diverged = 0;
        for g in [plant(), g3] {
            for c in &controllers {
                for limit in [4.0, 1e9] {
                    let options = LoopOptions {
                        command_limit_v: limit,
                        ..LoopOptions::default()
                    };
                    let kernel = LoopKernel::new(&g, c, &options).unwrap();
                    let sink = || BoundSink {
                        bound: options.divergence_bound_counts,
                        bound_v: options.divergence_bound_v,
                    };
                    let (fixed, at_fixed) = direct_figures(&kernel, &reference, &mut sink());
                    let (heap, at_heap) = direct_dynamic(&kernel, &reference, &mut sink());
                    assert_eq!(at_fixed, at_heap, "{c}");
                    let n = at_fixed.map_or(reference.len(), |k| k + 1);
                    assert_eq!(fixed.metrics(n), heap.metrics(n), "{c}");
                    diverged += usize::from(at_fixed.is_some());
                }
            }
        }
        assert!(diverged > 0, "the test must include a diverging loop");
    }
}
