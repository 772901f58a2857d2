//! The figures of merit of a run, accumulated sample by sample in one order by every loop.
//!
//! - `rms_error_counts` = sqrt(Σ e(k)² / N) over all N samples;
//! - `max_abs_error_counts` = max |e(k)|;
//! - `peak_command_v` = max |v(k)|, the command the controller asks for (above the limit means
//!   the loop saturated); `peak_applied_command_v` = max |u(k)|;
//! - `saturated_fraction`: the share of samples with |v(k)| > limit;
//! - `chatter_v`: the RMS of the second difference of the applied command divided by four,
//!   sqrt(mean(((u(k) − 2u(k−1) + u(k−2))/4)²)) over k = 2…N−1. A command alternating ±A at the
//!   Nyquist rate gives A; a smooth command gives nearly 0, so the figure isolates the
//!   sample-to-sample chatter the brief warns about.

use serde::Serialize;

use crate::simulate::lane::Lane;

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
    /// unclipped commands v and applied commands u (volts), of one length N ≥ 1 (the shortest
    /// is used), against the limit `command_limit_v`: the same sums, in the same order, as the
    /// loop kernel accumulates.
    ///
    /// ```
    /// use servolab::simulate::LoopMetrics;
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
        let mut running = Accumulators::<f64>::splat(0.0);
        let n = error_counts
            .len()
            .min(unclipped_command_v.len())
            .min(command_v.len());
        for k in 0..n {
            let lag = |i: usize| if k >= i { command_v[k - i] } else { 0.0 };
            let (e, v, u) = (error_counts[k], unclipped_command_v[k], command_v[k]);
            running.add::<AllMetrics>(k, e, v, [u, lag(1), lag(2)], command_limit_v);
        }
        running.metrics(n.max(1))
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

    /// Adds sample `k` with the applied commands `[u(k), u(k−1), u(k−2)]` (zero before the
    /// start); `M` says which figures are kept (the others stay at zero).
    #[inline(always)]
    pub(crate) fn add<M: MetricSet>(&mut self, k: usize, e: L, v: L, u: [L; 3], limit: f64) {
        let [u, u1, u2] = u;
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

impl Accumulators<f64> {
    /// The figures of `n` samples.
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

macro_rules! metric_set {
    ($(#[$doc:meta])* $name:ident: $error:literal, $applied:literal, $saturation:literal, $chatter:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy)]
        pub(crate) struct $name;
        impl MetricSet for $name {
            const ERROR_PEAK: bool = $error;
            const APPLIED_PEAK: bool = $applied;
            const SATURATION: bool = $saturation;
            const CHATTER: bool = $chatter;
        }
    };
}

metric_set!(
    /// Every figure of [`LoopMetrics`].
    AllMetrics: true, true, true, true
);
metric_set!(
    /// RMS and peak |v| (the batch's cheapest set).
    RmsAndPeak: false, false, false, false
);
metric_set!(
    /// RMS, peak |v| and chatter: what the tuner's constraints need.
    SearchMetrics: false, false, false, true
);

/// sqrt(mean(((u(k) − 2u(k−1) + u(k−2))/4)²)) of a command sequence, 0 for fewer than three
/// samples (the module doc's chatter, for any signal).
///
/// ```
/// let u: Vec<f64> = (0..100).map(|k| if k % 2 == 0 { 0.3 } else { -0.3 }).collect();
/// assert!((servolab::simulate::chatter(&u) - 0.3).abs() < 1e-15);
/// ```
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

    #[test]
    fn chatter_of_alternation_is_its_amplitude() {
        let u: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        assert!((chatter(&u) - 0.3).abs() < 1e-15);
        let ramp: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        assert!(chatter(&ramp) < 1e-15);
    }

    /// The chatter accumulated sample by sample equals the whole-signal `chatter` (another
    /// summation order: rounding only).
    #[test]
    fn accumulated_chatter_equals_the_whole_signal_figure() {
        let u: Vec<f64> = (0..126).map(|k| (f64::from(k) * 0.37).sin()).collect();
        let zeros = vec![0.0; u.len()];
        let m = LoopMetrics::from_signals(&zeros, &u, &u, 4.0);
        assert!((m.chatter_v - chatter(&u)).abs() < 1e-15);
    }
}
