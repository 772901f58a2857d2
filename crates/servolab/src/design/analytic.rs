//! Analytic designs of the six controller forms for a desired dominant pole pair.
//!
//! The target (ζ, ωn) maps to z_d = e^{s_d T} ([`crate::design::targets`]). With the plant
//! phase ∠G(z_d), the angle condition ∠D(z_d) + ∠G(z_d) = ±180° fixes one free real root of
//! D(z), and the magnitude condition |D(z_d) G(z_d)| = 1 fixes K. The rules for the other roots:
//!
//! | form | fixed by the rule | from the angle condition |
//! | --- | --- | --- |
//! | lead K(z + b)/(z + a) | zero on the slow plant pole (b = −p_slow) | pole a |
//! | PD K(z + b)/z | pole at 0 (the form) | zero b |
//! | PI K(z + b)/(z − 1) | zero halfway between the slow plant pole and 1 (further left, the two integrators and the slow pole leave no stable gain), or at e^{−0.1 ωn T} without a slow pole | — (K from the root locus, as P: a PI has no phase lead, so the angle condition has no solution for an underdamped target) |
//! | PID K(z² + b1 z + b2)/(z(z − 1)) | one zero on the slow plant pole | the other zero |
//! | PIDlead K(z² + b1 z + b2)/((z − 1)(z + a)) | one zero on the slow plant pole, the filter pole at e^{−5ωnT} (five times faster than the target) | the other zero |
//! | P K | — | K from the root locus: the gain at which the locus has the asked-for ζ, nearest the asked-for ωn ([`crate::design::root_locus::pick_solution`]); a P loop cannot reach an arbitrary point |
//!
//! When the locus of P or PI never has a stable, dominant pair with the asked-for ζ (PI on an
//! integrating plant: two integrators leave little damping), the design takes the stable gain of
//! the locus grid with the best-damped dominant pair and says so in its rule.
//!
//! The slow plant pole is the plant's largest real pole in (0, 1) that is not the integrator
//! (|p − 1| > 10⁻⁶): for ZOH(G1), z = e^{−0.4 T} ≈ 0.984. Cancelling it leaves the integrator
//! and the ZOH zero, so a single lead pole can place the pair. A plant without such a pole gets
//! the zero at Re z_d instead. P and PI are the brief's counter-examples: P has no phase lead, and
//! PI adds a second integrator whose closed-loop poles make the trajectory response poor.
//!
//! Every form except P and PI puts z_d exactly on the closed loop (a test checks it to 1e-9); whether the
//! pair then dominates is reported by [`crate::design::evaluate`], not assumed.
//!
//! ```
//! use servolab::controller::ControllerKind;
//! use servolab::design::analytic::design;
//! use servolab::design::targets::PoleTarget;
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let d = design(&plant, ControllerKind::Lead, &PoleTarget::new(0.7, 12.0).unwrap()).unwrap();
//! assert!(d.placement_error < 1e-9);
//! ```

use num_complex::Complex64;
use serde::Serialize;

use crate::controller::{Controller, ControllerKind};
use crate::design::root_locus::{
    RootLocus, RootLocusOptions, closed_loop_poles, gains_for_damping, gains_for_frequency,
    pick_solution, root_locus,
};
use crate::design::targets::PoleTarget;
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::lti::{Discrete, TransferFunction};

/// The PI zero's speed as a fraction of ωn (plants without a slow pole).
pub const PI_ZERO_SPEED: f64 = 0.1;

/// How many times faster than ωn the PIDlead filter pole is placed.
pub const PIDLEAD_FILTER_SPEED: f64 = 5.0;

/// An analytic design and how it was reached.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalyticDesign {
    /// The form.
    pub kind: ControllerKind,
    /// The asked-for pair.
    pub target: PoleTarget,
    /// z_d = e^{s_d T} (upper half).
    pub target_pole: Complex64,
    /// The rule that placed the roots not fixed by the angle condition (module doc).
    pub rule: String,
    /// The design.
    pub controller: Controller,
    /// Distance from z_d to the nearest closed-loop pole (0 up to rounding, except for P).
    pub placement_error: f64,
}

/// Designs a controller of `kind` that puts a closed-loop pole pair at `target` (module doc).
///
/// # Errors
/// A target at or above the Nyquist frequency, at a plant pole or zero, or one the form cannot
/// reach ([`crate::Error::DesignFailed`], saying what to change).
pub fn design(
    plant: &TransferFunction<Discrete>,
    kind: ControllerKind,
    target: &PoleTarget,
) -> Result<AnalyticDesign> {
    let t = plant.sample_time_s();
    target.check_below_nyquist(t)?;
    let zd = target.z_plane_pole(t);
    let g = plant.evaluate(zd);
    if !(g.norm().is_finite() && g.norm() > 0.0) {
        return Err(fail(
            kind,
            "the plant has a pole or zero at the target; move the target",
        ));
    }
    // The angle D/K must have at z_d: ∠D = 180° − ∠G.
    let phi = wrap(std::f64::consts::PI - g.arg());
    let slow = slow_plant_pole(plant)?;
    let (controller_monic, rule) = match kind {
        ControllerKind::P | ControllerKind::Pi => {
            let (shape, rule) = locus_shape(kind, slow, target, t);
            return design_on_locus(plant, target, zd, shape, &rule);
        }
        _ => angle_shape(kind, zd, phi, slow, target, t)?,
    };
    let shape = Loop::unit_gain(&controller_monic, plant)?
        .loop_gain()
        .clone();
    let k = 1.0 / shape.evaluate(zd).norm();
    let controller = controller_monic.with_gain(k);
    let placement_error = nearest_distance(&shape, k, zd)?;
    Ok(AnalyticDesign {
        kind,
        target: *target,
        target_pole: zd,
        rule: format!("{rule}; K from the magnitude condition"),
        controller,
        placement_error,
    })
}

/// The brief's first counter-example: P with the gain at which the closed-loop pair has the
/// target's natural frequency (the smallest such stable gain, else the smallest such gain),
/// whatever its damping; for an integrating plant with a slow pole that damping is tiny
/// (ζ ≈ p/(2ωn)), so the loop rings. Its [`AnalyticDesign::target`] is the pair it reaches.
///
/// ```
/// use servolab::design::analytic::p_at_natural_frequency;
/// let plant = servolab::brief::g1_zoh(0.04).unwrap();
/// let d = p_at_natural_frequency(&plant, 3.0).unwrap();
/// assert!((d.target.natural_frequency_rad_s - 3.0).abs() < 1e-6);
/// // 0.4 / (2 · 3) ≈ 0.067 in continuous time, less the ZOH's half-sample delay
/// assert!(d.target.damping_ratio < 0.067);
/// ```
///
/// # Errors
/// A frequency the P locus never reaches with a complex pair.
pub fn p_at_natural_frequency(
    plant: &TransferFunction<Discrete>,
    natural_frequency_rad_s: f64,
) -> Result<AnalyticDesign> {
    let t = plant.sample_time_s();
    let (shape, loop_shape, locus) = p_locus(plant)?;
    let solutions = gains_for_frequency(&loop_shape, &locus, natural_frequency_rad_s)?;
    let Some(pick) = solutions
        .iter()
        .find(|s| s.stable)
        .or(solutions.first())
        .copied()
    else {
        return Err(fail(
            ControllerKind::P,
            "its root locus has no complex pair at this ωn; lower design.natural_frequency_rad_s",
        ));
    };
    let target = PoleTarget::new(
        pick.damping_ratio.clamp(1e-6, 1.0 - 1e-6),
        natural_frequency_rad_s,
    )?;
    Ok(AnalyticDesign {
        kind: ControllerKind::P,
        target,
        target_pole: target.z_plane_pole(t),
        rule: format!(
            "K from the root locus at the target's ωn = {:.4} rad/s, where P leaves the pair \
             at ζ = {:.4}{}",
            pick.natural_frequency_rad_s,
            pick.damping_ratio,
            if pick.stable {
                ""
            } else {
                " (unstable: no stable gain reaches this ωn)"
            }
        ),
        controller: shape.with_gain(pick.gain),
        placement_error: (pick.pole - target.z_plane_pole(t)).norm(),
    })
}

/// The counter-example a discrete P loop allows when no stable P reaches the target's ωn: P
/// with the gain at which the closed-loop pair has the light damping `damping_ratio` (e.g.
/// 0.02), stable and dominant, the largest such ωn ([`pick_solution`]): the loop rings, as the
/// brief's "P at the target ωn" would, short of the gain at which the locus leaves the unit
/// circle. Its [`AnalyticDesign::target`] is the pair it reaches.
///
/// ```
/// use servolab::design::analytic::p_at_damping;
/// let plant = servolab::brief::g1_zoh(0.04).unwrap();
/// let d = p_at_damping(&plant, 0.02).unwrap();
/// assert!((d.target.damping_ratio - 0.02).abs() < 1e-6);
/// assert!(d.placement_error < 1e-6);
/// ```
///
/// # Errors
/// A damping the P locus never has with a stable, dominant pair.
pub fn p_at_damping(
    plant: &TransferFunction<Discrete>,
    damping_ratio: f64,
) -> Result<AnalyticDesign> {
    let t = plant.sample_time_s();
    let (shape, loop_shape, locus) = p_locus(plant)?;
    let solutions = gains_for_damping(&loop_shape, &locus, damping_ratio)?;
    let Some(pick) = pick_solution(&solutions, None) else {
        return Err(fail(
            ControllerKind::P,
            "its root locus has no stable, dominant pair at this damping ratio",
        ));
    };
    let target = PoleTarget::new(pick.damping_ratio, pick.natural_frequency_rad_s)?;
    Ok(AnalyticDesign {
        kind: ControllerKind::P,
        target,
        target_pole: target.z_plane_pole(t),
        rule: format!(
            "K from the root locus at ζ = {:.4}, where P leaves the pair at ωn = {:.4} rad/s",
            pick.damping_ratio, pick.natural_frequency_rad_s
        ),
        controller: shape.with_gain(pick.gain),
        placement_error: (pick.pole - target.z_plane_pole(t)).norm(),
    })
}

/// The unit-gain P, its loop shape G(z) and the root locus over its gain.
fn p_locus(
    plant: &TransferFunction<Discrete>,
) -> Result<(Controller, TransferFunction<Discrete>, RootLocus)> {
    let shape = Controller::P { k: 1.0 };
    let loop_shape = Loop::unit_gain(&shape, plant)?.loop_gain().clone();
    let locus = root_locus(&loop_shape, &RootLocusOptions::default())?;
    Ok((shape, loop_shape, locus))
}

/// The unit-gain shape of P or PI, whose K the root locus gives: P has no roots to place; PI's
/// zero goes halfway between the slow plant pole and z = 1 (or at e^(−c ωn T) without one).
fn locus_shape(
    kind: ControllerKind,
    slow: Option<f64>,
    target: &PoleTarget,
    t: f64,
) -> (Controller, String) {
    if kind == ControllerKind::P {
        return (Controller::P { k: 1.0 }, "no roots to place".into());
    }
    let (z0, rule) = match slow {
        Some(p) => {
            let z0 = 0.5 * (1.0 + p);
            (
                z0,
                format!("zero halfway between the slow plant pole and z = 1, z = {z0:.6}"),
            )
        }
        None => {
            let z0 = (-PI_ZERO_SPEED * target.natural_frequency_rad_s * t).exp();
            (
                z0,
                format!("zero at z = e^(-{PI_ZERO_SPEED} wn T) = {z0:.6}"),
            )
        }
    };
    (Controller::Pi { b: -z0, k: 1.0 }, rule)
}

/// The unit-gain shape of lead, PD, PID or PIDlead whose angle at z_d is `phi` (the angle
/// condition), with its rule in words.
fn angle_shape(
    kind: ControllerKind,
    zd: Complex64,
    phi: f64,
    slow: Option<f64>,
    target: &PoleTarget,
    t: f64,
) -> Result<(Controller, String)> {
    let (z0, zero) = match slow {
        Some(p) => (p, format!("zero on the slow plant pole z = {p:.6}")),
        None => (
            zd.re,
            format!(
                "zero at Re z_d = {:.6} (the plant has no slow real pole)",
                zd.re
            ),
        ),
    };
    Ok(match kind {
        ControllerKind::Lead => {
            let p0 = root_for_angle(kind, zd, wrap(angle(zd, z0) - phi))?;
            let c = Controller::Lead {
                a: -p0,
                b: -z0,
                k: 1.0,
            };
            (c, format!("{zero}; pole from the angle condition"))
        }
        ControllerKind::Pd => {
            let z1 = root_for_angle(kind, zd, wrap(phi + angle(zd, 0.0)))?;
            let c = Controller::Pd { b: -z1, k: 1.0 };
            (c, "zero from the angle condition".to_string())
        }
        ControllerKind::Pid => {
            let theta = wrap(phi + angle(zd, 0.0) + angle(zd, 1.0) - angle(zd, z0));
            let z1 = root_for_angle(kind, zd, theta)?;
            let c = Controller::Pid {
                b1: -(z0 + z1),
                b2: z0 * z1,
                k: 1.0,
            };
            (c, format!("{zero}; other zero from the angle condition"))
        }
        _ => {
            let pf = (-PIDLEAD_FILTER_SPEED * target.natural_frequency_rad_s * t).exp();
            let theta = wrap(phi + angle(zd, 1.0) + angle(zd, pf) - angle(zd, z0));
            let z1 = root_for_angle(kind, zd, theta)?;
            let c = Controller::PidLead {
                a: -pf,
                b1: -(z0 + z1),
                b2: z0 * z1,
                k: 1.0,
            };
            let rule = format!(
                "{zero}; filter pole at z = e^(-{PIDLEAD_FILTER_SPEED} wn T) = {pf:.6}; \
                 other zero from the angle condition"
            );
            (c, rule)
        }
    })
}

/// K from the root locus of `shape` (unit gain): the gain with the asked-for ζ nearest the
/// asked-for ωn ([`pick_solution`]).
fn design_on_locus(
    plant: &TransferFunction<Discrete>,
    target: &PoleTarget,
    zd: Complex64,
    shape: Controller,
    rule: &str,
) -> Result<AnalyticDesign> {
    let kind = shape.kind();
    let loop_shape = Loop::unit_gain(&shape, plant)?.loop_gain().clone();
    let locus = root_locus(&loop_shape, &RootLocusOptions::default())?;
    let solutions = gains_for_damping(&loop_shape, &locus, target.damping_ratio)?;
    let Some(pick) = pick_solution(&solutions, Some(target.natural_frequency_rad_s)) else {
        return best_damped(plant, target, zd, shape, &locus, rule);
    };
    Ok(AnalyticDesign {
        kind,
        target: *target,
        target_pole: zd,
        rule: format!(
            "{rule}; K from the root locus: ζ = {} reached at ωn = {:.4} rad/s (the solution \
             nearest the asked-for ωn); this form cannot place the pair anywhere else",
            target.damping_ratio, pick.natural_frequency_rad_s
        ),
        controller: shape.with_gain(pick.gain),
        placement_error: (pick.pole - zd).norm(),
    })
}

/// The stable gain of the locus grid whose dominant pole is best damped.
fn best_damped(
    plant: &TransferFunction<Discrete>,
    target: &PoleTarget,
    zd: Complex64,
    shape: Controller,
    locus: &crate::design::root_locus::RootLocus,
    rule: &str,
) -> Result<AnalyticDesign> {
    let t = plant.sample_time_s();
    let mut best: Option<(f64, f64, Complex64)> = None;
    for (&k, poles) in locus.gains.iter().zip(&locus.poles).skip(1) {
        let Some(dominant) = poles
            .iter()
            .copied()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        else {
            continue;
        };
        if dominant.norm() >= 1.0 {
            continue;
        }
        let (zeta, _) = crate::design::targets::damping_and_frequency(dominant, t);
        if best.is_none_or(|(z, _, _)| zeta > z) {
            best = Some((zeta, k, dominant));
        }
    }
    let Some((zeta, k, pole)) = best else {
        return Err(fail(
            shape.kind(),
            "no gain of its root locus gives a stable loop; use lead or PD",
        ));
    };
    Ok(AnalyticDesign {
        kind: shape.kind(),
        target: *target,
        target_pole: zd,
        rule: format!(
            "{rule}; ζ = {} is out of this form's reach: K is the stable gain of the root locus \
             with the best-damped dominant pole (ζ = {zeta:.4})",
            target.damping_ratio
        ),
        controller: shape.with_gain(k),
        placement_error: (pole - zd).norm(),
    })
}

/// The largest real plant pole in (0, 1) other than the integrator.
pub fn slow_plant_pole(plant: &TransferFunction<Discrete>) -> Result<Option<f64>> {
    Ok(plant
        .poles()?
        .into_iter()
        .filter(|p| p.im.abs() < 1e-12 && p.re > 0.0 && p.re < 1.0 && (p.re - 1.0).abs() > 1e-6)
        .map(|p| p.re)
        .fold(None, |best: Option<f64>, p| {
            Some(best.map_or(p, |b| b.max(p)))
        }))
}

/// ∠(z_d − x) for a real x.
fn angle(zd: Complex64, x: f64) -> f64 {
    (zd - x).arg()
}

/// Wraps an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * (a / two_pi).floor();
    if w > std::f64::consts::PI {
        w - two_pi
    } else {
        w
    }
}

/// The real point x with ∠(z_d − x) = `theta`; it exists for 0 < θ < π.
fn root_for_angle(kind: ControllerKind, zd: Complex64, theta: f64) -> Result<f64> {
    if !(theta > 1e-9 && theta < std::f64::consts::PI - 1e-9) {
        return Err(fail(
            kind,
            &format!(
                "the angle condition needs a real root seen from z_d at {:.2}°, which no real root \
                 gives; choose a lower ωn or a different ζ",
                theta.to_degrees()
            ),
        ));
    }
    let x = zd.re - zd.im / theta.tan();
    if x.abs() >= 1.0 {
        return Err(fail(
            kind,
            &format!(
                "the angle condition puts a controller root at z = {x:.4}, outside the unit \
                 circle; choose a lower ωn or a lower ζ"
            ),
        ));
    }
    Ok(x)
}

fn nearest_distance(shape: &TransferFunction<Discrete>, k: f64, zd: Complex64) -> Result<f64> {
    Ok(closed_loop_poles(shape, k)?
        .iter()
        .map(|p| (p - zd).norm())
        .fold(f64::INFINITY, f64::min))
}

fn fail(kind: ControllerKind, reason: &str) -> Error {
    Error::DesignFailed {
        kind: kind.name().into(),
        reason: reason.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: z_d is a root of P + K N, checked on the closed loop built independently with
    /// `unity_feedback` (its characteristic polynomial evaluated at z_d), for every form that
    /// places exactly; P lands on the locus at the asked-for ζ.
    #[test]
    fn designs_put_the_pole_where_asked() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let target = PoleTarget::new(0.7, 12.0).unwrap();
        for kind in ControllerKind::ALL {
            let d = design(&plant, kind, &target).unwrap();
            let closed = d
                .controller
                .transfer_function(0.04)
                .unwrap()
                .series(&plant)
                .unwrap()
                .unity_feedback()
                .unwrap();
            let poles = closed.poles().unwrap();
            let nearest = poles
                .iter()
                .map(|p| (p - d.target_pole).norm())
                .fold(f64::INFINITY, f64::min);
            if kind == ControllerKind::Pi {
                assert!(closed.poles().unwrap().iter().all(|p| p.norm() < 1.0));
                assert!(d.rule.contains("out of this form's reach"), "{}", d.rule);
            } else if kind == ControllerKind::P {
                let (zeta, _) = crate::design::targets::damping_and_frequency(
                    poles.iter().copied().find(|p| p.im > 0.0).unwrap(),
                    0.04,
                );
                assert!((zeta - 0.7).abs() < 1e-9, "P: ζ = {zeta}");
            } else {
                assert!(nearest < 1e-9, "{kind}: {nearest}");
                assert!(d.placement_error < 1e-9);
            }
        }
        let lead = design(&plant, ControllerKind::Lead, &target).unwrap();
        let Controller::Lead { b, .. } = lead.controller else {
            panic!()
        };
        assert!(
            (b + (-0.4f64 * 0.04).exp()).abs() < 1e-12,
            "zero cancels e^(-0.4T): {b}"
        );
    }

    #[test]
    fn unreachable_targets_are_explained() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let beyond_nyquist = PoleTarget::new(0.1, 80.0).unwrap();
        assert!(matches!(
            design(&plant, ControllerKind::Lead, &beyond_nyquist),
            Err(Error::OutOfRange { .. })
        ));
        // A PD zero needs more lead than a real zero gives for a fast, well-damped pair.
        let fast = PoleTarget::new(0.9, 60.0).unwrap();
        assert!(matches!(
            design(&plant, ControllerKind::Pd, &fast),
            Err(Error::DesignFailed { .. })
        ));
    }
}
