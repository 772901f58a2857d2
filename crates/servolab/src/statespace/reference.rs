//! Reference input: N̄ from (Nx, Nu), the reference's states for trajectory feed-forward, and the
//! optional friction feed-forward.
//!
//! - (Nx, Nu) solve [[Φ − I, Γ], [H, 0]] [Nx; Nu] = [0; 1]: the steady state and command that hold
//!   y = r = 1. With u = −K x̂ + N̄ r, N̄ = Nu + K Nx (Franklin, Powell & Workman §8.4).
//! - The ramp states: a steady ramp r(k) = r₀ + v·kT with a constant command u = Nu r + Nc v is the
//!   state x = Nx r + Nv v, where [[I − Φ, −Γ], [H, 0]] [Nv; Nc] = [−Nx T; 0] (the same matrix).
//!   So the reference's states are x_r(k) = Nx r(k) + Nv ṙ(k) in any coordinates; in the physical
//!   [θ, ω] coordinates Nx = [1, 0] and Nv = [0, 1], i.e. x_r = [r, ṙ] (`docs/domain.md`).
//! - Trajectory feed-forward (`docs/domain.md`): u_ff(k) = Γ⁺ (x_r(k+1) − Φ x_r(k)) with Γ⁺ = (ΓᵀΓ)⁻¹Γᵀ,
//!   the least-squares command that moves the model from x_r(k) to x_r(k+1), and
//!   u = u_ff − K (x̂ − x_r). After the last sample the reference holds (ṙ = 0).
//! - Friction feed-forward: + F·sign(ṙ(k)) volts, F the identified Coulomb level expressed as
//!   a command (0.15 V on the default rig); zero where ṙ = 0.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::statespace::StateSpace;

/// The steady-state maps of a system: position, velocity and the commands that hold them.
#[derive(Debug, Clone, PartialEq)]
pub struct RampStates {
    /// Nx: the state per count of constant output.
    pub nx: DVector<f64>,
    /// Nu: the command per count of constant output, V/count.
    pub nu: f64,
    /// Nv: the state per count/s of a steady ramp (with H Nv = 0).
    pub nv: DVector<f64>,
    /// Nc: the extra command per count/s of a steady ramp, V·s/count.
    pub nc: f64,
}

/// Solves for (Nx, Nu) and (Nv, Nc).
pub fn ramp_states(system: &StateSpace) -> Result<RampStates> {
    let n = system.order();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n))
        .copy_from(&(&system.phi - DMatrix::identity(n, n)));
    m.view_mut((0, n), (n, 1)).copy_from(&system.gamma);
    m.view_mut((n, 0), (1, n)).copy_from(&system.h.transpose());
    let lu = m.lu();
    let mut rhs = DVector::zeros(n + 1);
    rhs[n] = 1.0;
    let position = lu.solve(&rhs).ok_or_else(zero_at_one)?;
    let nx = position.rows(0, n).into_owned();
    // The ramp equations, negated: (Φ − I) Nv + Γ Nc = Nx T, H Nv = 0.
    let mut rhs_v = DVector::zeros(n + 1);
    rhs_v
        .rows_mut(0, n)
        .copy_from(&(&nx * system.sample_time_s));
    let velocity = lu.solve(&rhs_v).ok_or_else(zero_at_one)?;
    if position
        .iter()
        .chain(velocity.iter())
        .any(|v| !v.is_finite())
    {
        return Err(zero_at_one());
    }
    Ok(RampStates {
        nu: position[n],
        nv: velocity.rows(0, n).into_owned(),
        nc: velocity[n],
        nx,
    })
}

fn zero_at_one() -> Error {
    Error::StateSpaceDesign {
        reason: "the plant has a zero at z = 1 (no static gain to reach), so no N̄ or reference \
                 state exists; check the model"
            .into(),
    }
}

/// N̄ = Nu + K Nx.
pub fn nbar(ramp: &RampStates, gain: &DVector<f64>) -> f64 {
    ramp.nu + gain.dot(&ramp.nx)
}

/// The reference's states x_r(k) = Nx r(k) + Nv ṙ(k), one per sample, plus the hold after the end.
pub fn reference_states(
    ramp: &RampStates,
    position_counts: &[f64],
    velocity_counts_per_s: &[f64],
) -> Result<Vec<DVector<f64>>> {
    if position_counts.len() != velocity_counts_per_s.len() || position_counts.is_empty() {
        return Err(Error::InvalidTrajectory {
            reason: "the reference needs as many velocities as positions, at least one".into(),
        });
    }
    Error::check_finite("reference position", position_counts)?;
    Error::check_finite("reference velocity", velocity_counts_per_s)?;
    let mut out: Vec<DVector<f64>> = position_counts
        .iter()
        .zip(velocity_counts_per_s)
        .map(|(&r, &v)| &ramp.nx * r + &ramp.nv * v)
        .collect();
    let last = position_counts[position_counts.len() - 1];
    out.push(&ramp.nx * last);
    Ok(out)
}

/// u_ff(k) = Γ⁺ (x_r(k+1) − Φ x_r(k)) for k = 0 … N − 1 (`states` has N + 1 entries).
pub fn trajectory_feedforward(system: &StateSpace, states: &[DVector<f64>]) -> Vec<f64> {
    let gg = system.gamma.norm_squared();
    states
        .windows(2)
        .map(|w| system.gamma.dot(&(&w[1] - &system.phi * &w[0])) / gg)
        .collect()
}

/// F·sign(ṙ) per sample, volts.
pub fn friction_feedforward(level_v: f64, velocity_counts_per_s: &[f64]) -> Vec<f64> {
    velocity_counts_per_s
        .iter()
        .map(|&v| {
            if v > 0.0 {
                level_v
            } else if v < 0.0 {
                -level_v
            } else {
                0.0
            }
        })
        .collect()
}
