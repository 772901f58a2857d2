//! Root locus of a discrete loop over gain, its critical gain and the gains meeting a target.
//!
//! For the loop shape L(z) = D(z)G(z)/K = N(z)/P(z) (controller with unit gain, times plant),
//! the closed-loop poles at gain K are the roots of P(z) + K N(z). [`root_locus`] (MATLAB
//! `rlocus`, python-control `root_locus_map`) computes them on an *adaptive* gain grid:
//!
//! - a geometric grid from 10⁻⁶ K_max to K_max (K_max defaults to three times the critical gain,
//!   or 10³ over the loop's high-frequency gain if the locus never leaves the unit circle),
//!   refined by bisection wherever a pole moves more than `max_step` in the z-plane between two
//!   gains, so fast moves near breakaway points and asymptotes are resolved;
//! - the gains of the breakaway and break-in points, found exactly as the real roots of
//!   N P′ − P N′ with K = −P/N > 0 (breakaway: K has a local maximum along the real axis there,
//!   the poles leave it; break-in: a local minimum, they join it);
//! - every unit-circle crossing: the gains 1/|L(e^{jθ})| at the phase crossovers of L, which
//!   [`crate::lti::margins::margins`] finds exactly (polished to machine precision). The
//!   **critical gain** is the first of them at which the closed loop goes from stable to unstable.
//!
//! Branches are followed by matching each gain's poles to the previous gain's nearest ones.
//!
//! **Target gains.** [`gains_for_damping`] and [`gains_for_frequency`] return *every* gain at
//! which a complex pole pair has the asked-for ζ or ωn (found by bisection on the exact roots
//! between grid points where the branch crosses the target), because ζ need not be monotone in K
//! along a branch: the lead a = −0.6, b = −0.92 on ZOH(G1) has three gains with ζ = 0.7.
//! [`pick_solution`] states and applies the rule that picks one: among the solutions whose closed
//! loop is stable and whose pair is dominant (no other pole of larger magnitude), the one with
//! the natural frequency nearest the asked-for ωn if one is given, otherwise the largest ωn (the
//! fastest response at that damping). [`gain_for_point`] is the magnitude condition at a z-plane
//! point, with the angle condition's error (zero when the point is on the locus).
//!
//! ```
//! use servolab::controller::Controller;
//! use servolab::design::root_locus::{root_locus, RootLocusOptions};
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let lead = Controller::Lead { a: -0.6, b: -0.92, k: 1.0 };
//! let shape = lead.unit_gain_transfer_function(0.04).unwrap().series(&plant).unwrap();
//! let locus = root_locus(&shape, &RootLocusOptions::default()).unwrap();
//! let kc = locus.critical_gain.unwrap().gain;
//! assert!((kc - 0.0696).abs() < 1e-3);
//! ```

use num_complex::Complex64;
use serde::Serialize;

use crate::design::targets::damping_and_frequency;
use crate::error::{Error, Result};
use crate::lti::margins::margins;
use crate::lti::{Discrete, TransferFunction};
use crate::poly::Polynomial;

/// Options of [`root_locus`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RootLocusOptions {
    /// The largest gain; `None` chooses it (module doc).
    pub max_gain: Option<f64>,
    /// Gains of the initial geometric grid.
    pub initial_points: usize,
    /// The most gains after refinement.
    pub max_points: usize,
    /// The largest pole movement between neighbouring gains, in z-plane units.
    pub max_step: f64,
}

impl Default for RootLocusOptions {
    fn default() -> Self {
        RootLocusOptions {
            max_gain: None,
            initial_points: 200,
            max_points: 4000,
            max_step: 0.01,
        }
    }
}

/// Whether the poles leave or join the real axis at a break point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BreakKind {
    /// The poles meet and leave the real axis (K has a local maximum along it).
    Breakaway,
    /// The poles arrive on the real axis and part along it (K has a local minimum).
    BreakIn,
}

/// A breakaway or break-in point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BreakPoint {
    /// Its place on the real axis.
    pub z: f64,
    /// The gain at which the poles meet there.
    pub gain: f64,
    /// Breakaway or break-in.
    pub kind: BreakKind,
}

/// A gain at which a closed-loop pole lies on the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CircleCrossing {
    /// The gain.
    pub gain: f64,
    /// The pole on the circle (upper half).
    pub pole: Complex64,
    /// Its frequency θ/T, rad/s.
    pub frequency_rad_s: f64,
    /// True when the closed loop is stable just below this gain and unstable just above.
    pub destabilizing: bool,
}

/// The root locus: gains, poles by branch, break points and circle crossings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RootLocus {
    /// Sample time, seconds.
    pub sample_time_s: f64,
    /// Open-loop poles (K = 0 end of every branch).
    pub open_loop_poles: Vec<Complex64>,
    /// Open-loop finite zeros (where branches end as K → ∞).
    pub open_loop_zeros: Vec<Complex64>,
    /// The gains, increasing (the first is 0).
    pub gains: Vec<f64>,
    /// `poles[i][j]`: pole of branch j at `gains[i]`.
    pub poles: Vec<Vec<Complex64>>,
    /// Breakaway and break-in points with positive gain.
    pub break_points: Vec<BreakPoint>,
    /// Every unit-circle crossing with positive gain, by increasing gain.
    pub circle_crossings: Vec<CircleCrossing>,
    /// The first destabilizing crossing; `None` if the loop never becomes unstable.
    pub critical_gain: Option<CircleCrossing>,
    /// Gain intervals [from, to] over which the closed loop is stable (`to` may be the grid's end).
    pub stable_gain_ranges: Vec<[f64; 2]>,
}

/// The closed-loop poles at gain `gain`: the roots of P + K N.
pub fn closed_loop_poles(
    loop_shape: &TransferFunction<Discrete>,
    gain: f64,
) -> Result<Vec<Complex64>> {
    characteristic(loop_shape, gain).roots()
}

fn characteristic(loop_shape: &TransferFunction<Discrete>, gain: f64) -> Polynomial {
    loop_shape.denominator() + &loop_shape.numerator().scale(gain)
}

fn spectral_radius(loop_shape: &TransferFunction<Discrete>, gain: f64) -> Result<f64> {
    Ok(
        crate::feedback::Stability::of_characteristic(&characteristic(loop_shape, gain))?
            .spectral_radius,
    )
}

/// Computes the root locus of the loop shape L = D G / K (module doc).
///
/// # Errors
/// A zero loop shape, or roots that cannot be computed.
pub fn root_locus(
    loop_shape: &TransferFunction<Discrete>,
    options: &RootLocusOptions,
) -> Result<RootLocus> {
    if loop_shape.numerator().is_zero() {
        return Err(Error::DesignFailed {
            kind: "root locus".into(),
            reason: "the loop shape D(z)G(z) is zero; check the plant and controller".into(),
        });
    }
    let t = loop_shape.sample_time_s();
    let circle_crossings = circle_crossings(loop_shape)?;
    let critical = circle_crossings.iter().copied().find(|c| c.destabilizing);
    let max_gain = match options.max_gain {
        Some(k) if k.is_finite() && k > 0.0 => k,
        Some(k) => {
            return Err(Error::OutOfRange {
                name: "root-locus maximum gain".into(),
                value: k,
                expected: "a finite gain above 0".into(),
            });
        }
        None => match critical {
            Some(c) => 3.0 * c.gain,
            None => 1e3 / loop_shape.zpk_gain().abs(),
        },
    };
    let break_points = break_points(loop_shape)?;
    let mut gains: Vec<f64> = geometric(max_gain * 1e-6, max_gain, options.initial_points.max(2));
    gains.insert(0, 0.0);
    gains.extend(
        break_points
            .iter()
            .map(|b| b.gain)
            .filter(|&g| g < max_gain),
    );
    gains.extend(
        circle_crossings
            .iter()
            .map(|c| c.gain)
            .filter(|&g| g < max_gain),
    );
    gains.sort_by(f64::total_cmp);
    gains.dedup();
    let (gains, poles) = refine(loop_shape, gains, options)?;
    let stable_gain_ranges = stable_ranges(loop_shape, &circle_crossings, max_gain)?;
    Ok(RootLocus {
        sample_time_s: t,
        open_loop_poles: loop_shape.poles()?,
        open_loop_zeros: loop_shape.zeros()?,
        gains,
        poles,
        break_points,
        circle_crossings,
        critical_gain: critical,
        stable_gain_ranges,
    })
}

fn geometric(from: f64, to: f64, n: usize) -> Vec<f64> {
    let ratio = (to / from).ln() / (n - 1) as f64;
    (0..n).map(|i| from * (ratio * i as f64).exp()).collect()
}

/// Poles at every gain, matched to branches, with midpoints inserted where poles move too far.
fn refine(
    loop_shape: &TransferFunction<Discrete>,
    mut gains: Vec<f64>,
    options: &RootLocusOptions,
) -> Result<(Vec<f64>, Vec<Vec<Complex64>>)> {
    let mut poles: Vec<Vec<Complex64>> = Vec::with_capacity(gains.len());
    for &g in &gains {
        poles.push(closed_loop_poles(loop_shape, g)?);
    }
    match_branches(&mut poles);
    let mut i = 0;
    while i + 1 < gains.len() {
        let step = max_move(&poles[i], &poles[i + 1]);
        let (a, b) = (gains[i], gains[i + 1]);
        let mid = 0.5 * (a + b);
        if step > options.max_step && gains.len() < options.max_points && mid > a && mid < b {
            let mut p = closed_loop_poles(loop_shape, mid)?;
            assign_to(&poles[i], &mut p);
            gains.insert(i + 1, mid);
            poles.insert(i + 1, p);
            // Rematch the right neighbour to the new point.
            let (left, right) = poles.split_at_mut(i + 2);
            assign_to(&left[i + 1], &mut right[0]);
        } else {
            i += 1;
        }
    }
    Ok((gains, poles))
}

fn max_move(a: &[Complex64], b: &[Complex64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

fn match_branches(poles: &mut [Vec<Complex64>]) {
    for i in 1..poles.len() {
        let (left, right) = poles.split_at_mut(i);
        assign_to(&left[i - 1], &mut right[0]);
    }
}

/// Reorders `next` so that `next[j]` is the pole nearest `previous[j]` (greedy, nearest pairs first).
fn assign_to(previous: &[Complex64], next: &mut Vec<Complex64>) {
    if previous.len() != next.len() {
        return;
    }
    let n = previous.len();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for (i, p) in previous.iter().enumerate() {
        for (j, q) in next.iter().enumerate() {
            pairs.push(((p - q).norm(), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; n];
    let mut used = vec![false; n];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(next[j]);
            used[j] = true;
        }
    }
    *next = out.into_iter().map(|p| p.unwrap_or_default()).collect();
}

/// Real roots of N P′ − P N′ at which K = −P/N is positive.
fn break_points(loop_shape: &TransferFunction<Discrete>) -> Result<Vec<BreakPoint>> {
    let (n, p) = (loop_shape.numerator(), loop_shape.denominator());
    let q = &(n * &p.derivative()) - &(p * &n.derivative());
    let gain_at = |x: f64| -p.eval(x) / n.eval(x);
    let mut out = Vec::new();
    for r in q.roots()? {
        let scale = r.norm().max(1.0);
        if r.im.abs() > 1e-7 * scale {
            continue;
        }
        let x = r.re;
        let gain = gain_at(x);
        if !(gain.is_finite() && gain > 0.0) {
            continue;
        }
        let h = 1e-5 * scale;
        let kind = if gain_at(x - h).max(gain_at(x + h)) < gain {
            BreakKind::Breakaway
        } else {
            BreakKind::BreakIn
        };
        out.push(BreakPoint { z: x, gain, kind });
    }
    out.sort_by(|a, b| a.gain.total_cmp(&b.gain));
    Ok(out)
}

/// Every positive gain with a pole on the unit circle, from the exact phase crossovers of L.
fn circle_crossings(loop_shape: &TransferFunction<Discrete>) -> Result<Vec<CircleCrossing>> {
    let t = loop_shape.sample_time_s();
    let m = margins(loop_shape)?;
    let mut out = Vec::new();
    for c in &m.phase_crossings {
        let gain = c.gain_margin_ratio;
        if !(gain.is_finite() && gain > 0.0) {
            continue;
        }
        let theta = c.phase_crossover_rad_s * t;
        let below = spectral_radius(loop_shape, gain * (1.0 - 1e-7))?;
        let above = spectral_radius(loop_shape, gain * (1.0 + 1e-7))?;
        out.push(CircleCrossing {
            gain,
            pole: Complex64::from_polar(1.0, theta),
            frequency_rad_s: c.phase_crossover_rad_s,
            destabilizing: below < 1.0 && above >= 1.0,
        });
    }
    out.sort_by(|a, b| a.gain.total_cmp(&b.gain));
    Ok(out)
}

/// The stable intervals between consecutive crossings (and the ends 0 and `max_gain`).
fn stable_ranges(
    loop_shape: &TransferFunction<Discrete>,
    crossings: &[CircleCrossing],
    max_gain: f64,
) -> Result<Vec<[f64; 2]>> {
    let mut edges = vec![0.0];
    edges.extend(crossings.iter().map(|c| c.gain).filter(|&g| g < max_gain));
    edges.push(max_gain);
    let mut out = Vec::new();
    for w in edges.windows(2) {
        let mid = if w[0] == 0.0 {
            w[1] * 1e-3
        } else {
            (w[0] * w[1]).sqrt()
        };
        if spectral_radius(loop_shape, mid)? < 1.0 {
            out.push([w[0], w[1]]);
        }
    }
    Ok(out)
}

/// A gain that puts a closed-loop pole pair at a target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetSolution {
    /// The gain K.
    pub gain: f64,
    /// The pole of the pair in the upper half plane.
    pub pole: Complex64,
    /// Its damping ratio.
    pub damping_ratio: f64,
    /// Its natural frequency, rad/s.
    pub natural_frequency_rad_s: f64,
    /// Whether every closed-loop pole is inside the unit circle at this gain.
    pub stable: bool,
    /// Whether no other closed-loop pole has a larger magnitude (the pair dominates).
    pub dominant: bool,
}

/// Every gain of the locus at which a complex pair has damping ratio `damping_ratio`.
pub fn gains_for_damping(
    loop_shape: &TransferFunction<Discrete>,
    locus: &RootLocus,
    damping_ratio: f64,
) -> Result<Vec<TargetSolution>> {
    let t = locus.sample_time_s;
    solve_along_branches(loop_shape, locus, |p| {
        damping_and_frequency(p, t).0 - damping_ratio
    })
}

/// Every gain of the locus at which a complex pair has natural frequency `natural_frequency_rad_s`.
pub fn gains_for_frequency(
    loop_shape: &TransferFunction<Discrete>,
    locus: &RootLocus,
    natural_frequency_rad_s: f64,
) -> Result<Vec<TargetSolution>> {
    let t = locus.sample_time_s;
    solve_along_branches(loop_shape, locus, |p| {
        damping_and_frequency(p, t).1 - natural_frequency_rad_s
    })
}

fn solve_along_branches(
    loop_shape: &TransferFunction<Discrete>,
    locus: &RootLocus,
    f: impl Fn(Complex64) -> f64,
) -> Result<Vec<TargetSolution>> {
    let complex = |p: Complex64| p.im > 1e-9;
    let mut out = Vec::new();
    let branches = locus.poles.first().map_or(0, Vec::len);
    for j in 0..branches {
        for i in 0..locus.gains.len().saturating_sub(1) {
            let (p0, p1) = (locus.poles[i][j], locus.poles[i + 1][j]);
            if !(complex(p0) && complex(p1)) {
                continue;
            }
            let (f0, f1) = (f(p0), f(p1));
            if f0 == 0.0 || f0.signum() == f1.signum() {
                continue;
            }
            let (gain, pole) = bisect_branch(
                loop_shape,
                (locus.gains[i], p0, f0),
                (locus.gains[i + 1], p1),
                &f,
            )?;
            out.push(solution(loop_shape, gain, pole, locus.sample_time_s)?);
        }
    }
    out.sort_by(|a, b| a.gain.total_cmp(&b.gain));
    Ok(out)
}

/// Bisection in K on the exact roots, following the branch by continuity.
fn bisect_branch(
    loop_shape: &TransferFunction<Discrete>,
    (mut k0, mut p0, mut f0): (f64, Complex64, f64),
    (mut k1, mut p1): (f64, Complex64),
    f: &impl Fn(Complex64) -> f64,
) -> Result<(f64, Complex64)> {
    for _ in 0..200 {
        let k = 0.5 * (k0 + k1);
        if k <= k0 || k >= k1 {
            break;
        }
        let guess = 0.5 * (p0 + p1);
        let p = nearest(&closed_loop_poles(loop_shape, k)?, guess);
        let fk = f(p);
        if fk == 0.0 {
            return Ok((k, p));
        }
        if fk.signum() == f0.signum() {
            (k0, p0, f0) = (k, p, fk);
        } else {
            (k1, p1) = (k, p);
        }
    }
    let k = 0.5 * (k0 + k1);
    let p = nearest(&closed_loop_poles(loop_shape, k)?, 0.5 * (p0 + p1));
    Ok((k, p))
}

fn nearest(poles: &[Complex64], to: Complex64) -> Complex64 {
    poles
        .iter()
        .copied()
        .min_by(|a, b| (a - to).norm().total_cmp(&(b - to).norm()))
        .unwrap_or(to)
}

fn solution(
    loop_shape: &TransferFunction<Discrete>,
    gain: f64,
    pole: Complex64,
    sample_time_s: f64,
) -> Result<TargetSolution> {
    let poles = closed_loop_poles(loop_shape, gain)?;
    let radius = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let (damping_ratio, natural_frequency_rad_s) = damping_and_frequency(pole, sample_time_s);
    Ok(TargetSolution {
        gain,
        pole,
        damping_ratio,
        natural_frequency_rad_s,
        stable: radius < 1.0,
        dominant: pole.norm() >= radius * (1.0 - 1e-9),
    })
}

/// The rule of the module doc: among stable solutions with a dominant pair, the ωn nearest
/// `natural_frequency_rad_s` if given, else the largest ωn; `None` if no solution is stable and
/// dominant.
pub fn pick_solution(
    solutions: &[TargetSolution],
    natural_frequency_rad_s: Option<f64>,
) -> Option<TargetSolution> {
    let eligible = solutions.iter().filter(|s| s.stable && s.dominant).copied();
    match natural_frequency_rad_s {
        Some(wn) => eligible.min_by(|a, b| {
            (a.natural_frequency_rad_s - wn)
                .abs()
                .total_cmp(&(b.natural_frequency_rad_s - wn).abs())
        }),
        None => eligible.max_by(|a, b| {
            a.natural_frequency_rad_s
                .total_cmp(&b.natural_frequency_rad_s)
        }),
    }
}

/// The magnitude condition at a z-plane point: the gain K = 1/|L(z)| and the angle condition's
/// error ∠L(z) − 180° in degrees (wrapped to (−180°, 180°]; 0 when `z` is on the locus).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointGain {
    /// The point.
    pub z: Complex64,
    /// 1/|L(z)|.
    pub gain: f64,
    /// ∠L(z) + 180°, wrapped: how far the point is from satisfying the angle condition.
    pub angle_error_deg: f64,
}

/// The magnitude and angle conditions of the loop shape at `z` (module doc).
pub fn gain_for_point(loop_shape: &TransferFunction<Discrete>, z: Complex64) -> Result<PointGain> {
    let l = loop_shape.evaluate(z);
    if !(l.norm().is_finite() && l.norm() > 0.0) {
        return Err(Error::DesignFailed {
            kind: "root locus".into(),
            reason: format!(
                "the loop shape has a pole or zero at the target z = {z}; move the target"
            ),
        });
    }
    let angle = l.arg().to_degrees() + 180.0;
    let wrapped = angle - 360.0 * ((angle + 180.0) / 360.0).floor();
    Ok(PointGain {
        z,
        gain: 1.0 / l.norm(),
        angle_error_deg: if wrapped <= -180.0 {
            wrapped + 360.0
        } else {
            wrapped
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Controller;

    fn lead_shape() -> TransferFunction<Discrete> {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 1.0,
        }
        .unit_gain_transfer_function(0.04)
        .unwrap()
        .series(&plant)
        .unwrap()
    }

    /// Oracle: every locus point equals the closed-loop poles of the unity-feedback loop at that
    /// gain, computed independently as the poles of K·L/(1 + K·L).
    #[test]
    fn locus_points_are_closed_loop_poles() {
        let shape = lead_shape();
        let locus = root_locus(&shape, &RootLocusOptions::default()).unwrap();
        assert!(locus.gains.len() > 200);
        for (i, &k) in locus.gains.iter().enumerate().step_by(7) {
            let t = shape.scale(k).unwrap().unity_feedback().unwrap();
            let mut expected = t.poles().unwrap();
            for p in &locus.poles[i] {
                let (j, d) = expected
                    .iter()
                    .enumerate()
                    .map(|(j, q)| (j, (p - q).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                assert!(d < 1e-7, "gain {k}: {p} is {d} from the nearest pole");
                expected.remove(j);
            }
        }
        // Branches are continuous: no jump larger than a few steps.
        for i in 1..locus.gains.len() {
            assert!(
                max_move(&locus.poles[i - 1], &locus.poles[i]) < 0.05,
                "jump at {i}"
            );
        }
    }

    /// The critical gain puts a pole exactly on the unit circle; break points have a double root.
    #[test]
    fn critical_gain_and_break_points_are_exact() {
        let shape = lead_shape();
        let locus = root_locus(&shape, &RootLocusOptions::default()).unwrap();
        let kc = locus.critical_gain.unwrap().gain;
        let radius = spectral_radius(&shape, kc).unwrap();
        assert!((radius - 1.0).abs() < 1e-9, "{radius}");
        assert!(spectral_radius(&shape, kc * 0.999).unwrap() < 1.0);
        assert!(spectral_radius(&shape, kc * 1.001).unwrap() > 1.0);
        assert!(!locus.break_points.is_empty());
        for b in &locus.break_points {
            // P + K N and its derivative vanish together at a double root.
            let q = characteristic(&shape, b.gain);
            let scale = q.ascending().iter().map(|c| c.abs()).sum::<f64>();
            assert!(q.eval(b.z).abs() < 1e-12 * scale);
            assert!(q.derivative().eval(b.z).abs() < 1e-7 * scale);
        }
    }

    #[test]
    fn point_gain_on_the_locus_has_no_angle_error() {
        let shape = lead_shape();
        let poles = closed_loop_poles(&shape, 0.005).unwrap();
        let p = poles.iter().copied().find(|p| p.im > 1e-6).unwrap();
        let g = gain_for_point(&shape, p).unwrap();
        assert!((g.gain - 0.005).abs() < 1e-12);
        assert!(g.angle_error_deg.abs() < 1e-8);
    }
}
