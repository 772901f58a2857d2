//! The loop of a state-space design broken at the plant input: L(z), its margins and Ms, so a
//! Part II design is judged by the same loop figures as Part I's D(z)G(z).
//!
//! Cut the loop where the command enters the plant, drive the plant with u(k), and read the
//! command v(k) the controller computes from the plant's output (the reference and every
//! feed-forward at zero, nothing clipped, so conditional integration never stops the
//! integrator). The controller's estimator is fed the command the controller computed, v, as
//! on the rig, where it knows the command it sent and not the torque the plant turns it into:
//! a gain or phase error at the plant input is then outside the estimator, which is what the
//! margins must measure (MATLAB's `reg` forms the same observer-based regulator from y to u).
//! Fed the plant's u instead, the estimator would see the perturbation and L would be the
//! full-state loop K(zI − Φ)⁻¹Γ whatever the estimator, by construction. Then v = −L(z) u, with
//! the same sign as Part I's L = D G under u = −D y. The states are ξ = [x; m; x_I]: the
//! plant's x, the estimator's memory m and the integrator x_I, with y = Hx and, from
//! [`crate::statespace::estimator`] and [`crate::statespace::controller`]:
//!
//! - prediction: m(k+1) = (Φ − L_p H) m + Γv + L_p H x, x̂ = m;
//! - current: m(k+1) = (I − L_c H)(Φ m + Γv) + L_c y(k+1), y(k+1) = H(Φx + Γu), x̂ = m;
//! - reduced: m(k+1) = (Φ'_bb − L_r Φ'_ab) m + (Φ'_ba − L_r Φ'_aa) y + (Γ'_b − L_r Γ'_a) v +
//!   L_r y(k+1), x̂ = T⁻¹ [y; m];
//! - no estimator: x̂ = x (the state measured);
//! - integral action: x_I(k+1) = x_I + y(k) (the integrator adds the last error);
//!
//! and v = −K x̂ − K_i x_I. L(z) = −C (zI − A)⁻¹ B of that realization, by
//! [`crate::statespace::realize::transfer_function`]. By the separation principle the zeros of
//! 1 + L are the closed-loop poles with the estimator poles: a test checks it, and that the
//! controller as it runs, fed its own command, gives v = −L u.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::lti::frequency::log_grid;
use crate::lti::margins::margins;
use crate::lti::{Discrete, TransferFunction};
use crate::statespace::StateSpace;
use crate::statespace::design::Design;
use crate::statespace::estimator::GainForm;
use crate::statespace::realize::transfer_function;

/// Points of the log grid Ms is taken on (below the Nyquist frequency).
const MS_POINTS: usize = 4000;
/// The grid's lowest frequency, rad/s.
const MS_LOWEST_RAD_S: f64 = 0.01;

/// The loop figures of a state-space design at the plant input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantInputLoop {
    /// L(z), the loop broken at the plant input (module doc).
    pub loop_gain: TransferFunction<Discrete>,
    /// The minimum |gain margin| in dB (`None`: no phase crossover).
    pub gain_margin_db: Option<f64>,
    /// The phase margin of smallest magnitude, degrees (`None`: no gain crossover).
    pub phase_margin_deg: Option<f64>,
    /// Ms = max |1/(1 + L)| on a log grid up to the Nyquist frequency.
    pub sensitivity_peak: f64,
}

/// The realization of the loop from the plant input u to the controller's command v (module
/// doc), with v = C ξ.
///
/// It is over 80 lines for a reason: the three estimator forms fill the same blocks of one
/// realization (A's estimator rows, B's, and the estimator's own command column), and read side
/// by side they are the check against the module doc's equations.
fn plant_input_realization(design: &Design) -> Result<StateSpace> {
    let p = &design.plant;
    let n = p.order();
    let (phi, gamma, h) = (&p.phi, &p.gamma, &p.h);
    let ht = h.transpose();
    let estimator = design.estimator.as_ref();
    let m = estimator.map_or(0, |e| e.gain.len());
    let integral = design.integral.map(|(ki, _)| ki);
    let size = n + m + usize::from(integral.is_some());
    let mut a = DMatrix::zeros(size, size);
    let mut b = DVector::zeros(size);
    let mut c = DVector::zeros(size);
    a.view_mut((0, 0), (n, n)).copy_from(phi);
    b.rows_mut(0, n).copy_from(gamma);
    // x̂ = E_x x + E_m m: the estimate as a map of the states.
    let (mut ex, mut em) = (DMatrix::identity(n, n), DMatrix::zeros(n, m));
    // The part of the estimator's input column that is its model's own command (it is fed the
    // command the controller computed, v); the rest comes through the measured y(k + 1).
    let mut own = DVector::zeros(m);
    if let Some(e) = estimator {
        let l = &e.gain;
        let (amm, amx, bm): (DMatrix<f64>, DMatrix<f64>, DVector<f64>) = match (&e.reduced, e.form)
        {
            (Some(r), _) => {
                let phi_bb = r.phi.view((1, 1), (m, m));
                let phi_ab = r.phi.view((0, 1), (1, m));
                let phi_ba = r.phi.view((1, 0), (m, 1)).column(0).into_owned();
                let (phi_aa, gamma_a) = (r.phi[(0, 0)], r.gamma[0]);
                let by = phi_ba - l * phi_aa;
                let bu = r.gamma.rows(1, m) - l * gamma_a;
                let amm = phi_bb - l * phi_ab;
                let amx = &by * &ht + l * (&ht * phi);
                let bm = &bu + l * h.dot(gamma);
                let t_inv = &r.t_inverse;
                ex = t_inv.columns(0, 1) * &ht;
                em = t_inv.columns(1, m).into_owned();
                own = bu;
                (amm, amx, bm)
            }
            (None, GainForm::Prediction) => {
                own = gamma.clone();
                (phi - l * &ht, l * &ht, gamma.clone())
            }
            (None, _) => {
                let i_lh = DMatrix::identity(n, n) - l * &ht;
                own = &i_lh * gamma;
                (&i_lh * phi, l * (&ht * phi), gamma.clone())
            }
        };
        a.view_mut((n, n), (m, m)).copy_from(&amm);
        a.view_mut((n, 0), (m, n)).copy_from(&amx);
        b.rows_mut(n, m).copy_from(&bm);
        if e.reduced.is_none() {
            ex = DMatrix::zeros(n, n);
            em = DMatrix::identity(n, n);
        }
    }
    // v = −K x̂ − K_i x_I.
    let k = &design.gain;
    c.rows_mut(0, n).copy_from(&(-(ex.transpose() * k)));
    if m > 0 {
        c.rows_mut(n, m).copy_from(&(-(em.transpose() * k)));
    }
    if let Some(ki) = integral {
        let i = n + m;
        a[(i, i)] = 1.0;
        a.view_mut((i, 0), (1, n)).copy_from(&ht);
        c[i] = -ki;
    }
    // The estimator's own command is v = c·ξ, not the plant's u: its column moves from B into A.
    if m > 0 {
        let moved = &own * c.transpose();
        let mut rows = a.rows_mut(n, m);
        rows += moved;
        let mut bm = b.rows_mut(n, m);
        bm -= &own;
    }
    Ok(StateSpace {
        phi: a,
        gamma: b,
        h: c,
        sample_time_s: p.sample_time_s,
        state_names: Vec::new(),
    })
}

/// L(z) of `design` broken at the plant input, with its margins and Ms (module doc).
///
/// # Errors
/// A loop gain that cannot be formed or whose margins cannot be computed.
pub fn plant_input_loop(design: &Design) -> Result<PlantInputLoop> {
    let realization = plant_input_realization(design)?;
    let v_of_u = transfer_function(&realization)?;
    let loop_gain = v_of_u.scale(-1.0)?;
    let found = margins(&loop_gain)?;
    let t = design.plant.sample_time_s;
    let grid = log_grid(MS_LOWEST_RAD_S, std::f64::consts::PI / t, MS_POINTS)?;
    let sensitivity_peak = grid
        .iter()
        .map(|w| {
            let l = loop_gain.evaluate(Complex64::from_polar(1.0, w * t));
            1.0 / (1.0 + l).norm()
        })
        .fold(0.0, f64::max);
    Ok(PlantInputLoop {
        gain_margin_db: found.gain_margin.map(|g| g.gain_margin_db),
        phase_margin_deg: found.phase_margin.map(|p| p.phase_margin_deg),
        loop_gain,
        sensitivity_peak,
    })
}
