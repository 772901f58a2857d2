//! Editing a controller by its roots: where its zeros and poles are, which of them a drag may
//! move, and the parameters that put a moved root where it was dropped.
//!
//! The forms (DOMAIN.md): P has no roots; PI = K(z + b)/(z − 1) and PD = K(z + b)/z have one
//! movable zero at −b (the pole at 1 or 0 is the form's); lead = K(z + b)/(z + a) has the zero
//! −b and the pole −a; PID = K(z² + b1 z + b2)/(z(z − 1)) has two zeros, a real pair or a complex
//! pair; PIDlead adds the movable pole −a. A first-order root is real: the imaginary part of
//! where it is dropped is ignored. A zero of a pair dropped within [`PAIR_SNAP`] of the real
//! axis is real and keeps its partner where it is (a complex pair becomes a double real zero);
//! dropped farther off the axis, the pair becomes z and its conjugate.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use servolab::controller::Controller;

/// How far from the real axis a dropped zero of a pair still counts as real.
pub const PAIR_SNAP: f64 = 0.01;

/// Zeros or poles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootKind {
    /// A zero of D(z).
    Zero,
    /// A pole of D(z).
    Pole,
}

/// One root of D(z) and whether a drag may move it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Root {
    /// Zero or pole.
    pub kind: RootKind,
    /// Its index among the movable roots of its kind (`None`: fixed by the form).
    pub index: Option<usize>,
    /// Where it is.
    pub z: [f64; 2],
}

/// The roots of `c`, movable and fixed.
pub fn roots(c: &Controller) -> Vec<Root> {
    let movable = |kind, index, z: Complex64| Root {
        kind,
        index: Some(index),
        z: [z.re, z.im],
    };
    let fixed = |kind, re: f64| Root {
        kind,
        index: None,
        z: [re, 0.0],
    };
    let real = |v: f64| Complex64::new(v, 0.0);
    let (zero, pole) = (RootKind::Zero, RootKind::Pole);
    match *c {
        Controller::P { .. } => vec![],
        Controller::Pi { b, .. } => vec![movable(zero, 0, real(-b)), fixed(pole, 1.0)],
        Controller::Pd { b, .. } => vec![movable(zero, 0, real(-b)), fixed(pole, 0.0)],
        Controller::Lead { a, b, .. } => {
            vec![movable(zero, 0, real(-b)), movable(pole, 0, real(-a))]
        }
        Controller::Pid { b1, b2, .. } => {
            let [z0, z1] = quadratic_roots(b1, b2);
            vec![
                movable(zero, 0, z0),
                movable(zero, 1, z1),
                fixed(pole, 0.0),
                fixed(pole, 1.0),
            ]
        }
        Controller::PidLead { a, b1, b2, .. } => {
            let [z0, z1] = quadratic_roots(b1, b2);
            vec![
                movable(zero, 0, z0),
                movable(zero, 1, z1),
                movable(pole, 0, real(-a)),
                fixed(pole, 1.0),
            ]
        }
    }
}

/// The roots of z² + b1 z + b2 (the upper one of a complex pair first).
fn quadratic_roots(b1: f64, b2: f64) -> [Complex64; 2] {
    let disc = Complex64::new(b1 * b1 - 4.0 * b2, 0.0).sqrt();
    let (r0, r1) = ((-b1 + disc) / 2.0, (-b1 - disc) / 2.0);
    if r0.im >= r1.im { [r0, r1] } else { [r1, r0] }
}

/// `c` with its movable root `index` of `kind` moved to `to` (module doc); `None` if the form
/// has no such movable root.
pub fn move_root(c: &Controller, kind: RootKind, index: usize, to: [f64; 2]) -> Option<Controller> {
    let x = to[0];
    let pair = |b1: f64, b2: f64| -> Option<(f64, f64)> {
        if index > 1 {
            return None;
        }
        if to[1].abs() > PAIR_SNAP {
            return Some((-2.0 * x, x * x + to[1] * to[1]));
        }
        let other = quadratic_roots(b1, b2)[1 - index];
        let other = if other.im.abs() > 0.0 { x } else { other.re };
        Some((-(x + other), x * other))
    };
    let mut out = *c;
    match (&mut out, kind, index) {
        (Controller::Pi { b, .. } | Controller::Pd { b, .. }, RootKind::Zero, 0) => *b = -x,
        (Controller::Lead { b, .. }, RootKind::Zero, 0) => *b = -x,
        (Controller::Lead { a, .. } | Controller::PidLead { a, .. }, RootKind::Pole, 0) => *a = -x,
        (
            Controller::Pid { b1, b2, .. } | Controller::PidLead { b1, b2, .. },
            RootKind::Zero,
            _,
        ) => {
            (*b1, *b2) = pair(*b1, *b2)?;
        }
        _ => return None,
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every root reported is a root of D(z)'s numerator or denominator (by the core's own
    /// transfer function), and a move lands the root where it was dropped.
    #[test]
    fn roots_are_those_of_the_transfer_function_and_moves_land() {
        let pid = Controller::Pid {
            b1: -1.6,
            b2: 0.7,
            k: 0.01,
        };
        let tf = pid.transfer_function(0.04).unwrap();
        for r in roots(&pid) {
            let z = Complex64::new(r.z[0], r.z[1]);
            let poly = match r.kind {
                RootKind::Zero => tf.numerator(),
                RootKind::Pole => tf.denominator(),
            };
            assert!(poly.eval_complex(z).norm() < 1e-12, "{r:?} is not a root");
        }
        let moved = move_root(&pid, RootKind::Zero, 0, [0.8, 0.3]).unwrap();
        let zeros = moved.transfer_function(0.04).unwrap().zeros().unwrap();
        assert!(
            zeros
                .iter()
                .any(|z| (z - Complex64::new(0.8, 0.3)).norm() < 1e-12)
        );
        let real = move_root(&moved, RootKind::Zero, 0, [0.5, 0.001]).unwrap();
        let zeros = real.transfer_function(0.04).unwrap().zeros().unwrap();
        // the partner of a complex pair stays at the dropped real value: a double zero
        assert!(
            zeros
                .iter()
                .all(|z| (z - Complex64::new(0.5, 0.0)).norm() < 1e-6)
        );
        let lead = servolab::brief::default_lead();
        let moved = move_root(&lead, RootKind::Zero, 0, [0.9, 0.2]).unwrap();
        let zeros = moved.transfer_function(0.04).unwrap().zeros().unwrap();
        assert!((zeros[0] - Complex64::new(0.9, 0.0)).norm() < 1e-12);
        assert_eq!(move_root(&lead, RootKind::Zero, 1, [0.1, 0.0]), None);
        assert_eq!(
            move_root(&Controller::P { k: 1.0 }, RootKind::Pole, 0, [0.1, 0.0]),
            None
        );
    }
}
