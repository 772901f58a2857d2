//! The linear plant G(z) and the six controller forms as the loop kernel runs them: difference
//! equations with fixed-size state (plant orders 1 to 4, controllers of order 0 to 2, so the
//! state lives in registers) or heap state (any order), both through the same sums.
//!
//! Each sum runs from the oldest lag to the newest and starts from −0 (the identity of addition,
//! so the first term enters unchanged):
//!
//! ```text
//! y(k) = ((Σᵢ₌ₙ…₂ (bᵢ u(k−i) − aᵢ y(k−i))) − a₁ y(k−1)) + b₁ u(k−1)
//! v(k) = (Σᵢ₌ₚ…₁ (cᵢ e(k−i) − fᵢ v(k−i))) + c₀ e(k)
//! ```
//!
//! with A = 1 + a₁q⁻¹ + … + aₙq⁻ⁿ, B = b₁q⁻¹ + … + bₙq⁻ⁿ the plant and F = 1 + f₁q⁻¹ + …,
//! C = c₀ + c₁q⁻¹ + … the controller ([`crate::controller::Controller::difference_equation`]).
//! The newest terms, the ones the previous sample has just produced, enter last, which keeps the
//! dependency chain from u(k−1) to u(k) short. The controller runs on its own *unclipped* past
//! (the brief's limit block sits after D(z)), so it ignores the applied command.

use crate::simulate::kernel::{LoopController, LoopPlant};
use crate::simulate::lane::Lane;

/// Calls macro `$fixed!(NP, NC)` for the (plant order, controller length) pairs that have a
/// fixed-size kernel, or evaluates `$other` for the rest.
macro_rules! with_fixed_orders {
    ($np:expr, $nc:expr, $fixed:ident, $other:expr) => {
        match ($np, $nc) {
            (1, 1) => $fixed!(1, 1),
            (1, 2) => $fixed!(1, 2),
            (1, 3) => $fixed!(1, 3),
            (2, 1) => $fixed!(2, 1),
            (2, 2) => $fixed!(2, 2),
            (2, 3) => $fixed!(2, 3),
            (3, 1) => $fixed!(3, 1),
            (3, 2) => $fixed!(3, 2),
            (3, 3) => $fixed!(3, 3),
            (4, 1) => $fixed!(4, 1),
            (4, 2) => $fixed!(4, 2),
            (4, 3) => $fixed!(4, 3),
            _ => $other,
        }
    };
}
pub(crate) use with_fixed_orders;

/// y(k) from the plant's a₁…aₙ, b₁…bₙ and the histories y(k−1)…, u(k−1)… (most recent first).
#[inline(always)]
fn plant_output<L: Lane>(a: &[f64], b: &[f64], yh: &[L], uh: &[L]) -> L {
    let mut y = L::splat(-0.0);
    for i in (1..a.len()).rev() {
        let (ai, bi) = (L::splat(a[i]), L::splat(b[i]));
        y = y.add(bi.mul(uh[i]).sub(ai.mul(yh[i])));
    }
    if !a.is_empty() {
        let (a0, b0) = (L::splat(a[0]), L::splat(b[0]));
        y = y.sub(a0.mul(yh[0])).add(b0.mul(uh[0]));
    }
    y
}

/// v(k) from C = c₀…cₚ, F = 1, f₁…fₚ and the histories e(k−1)…, v(k−1)… (most recent first).
#[inline(always)]
fn controller_output<L: Lane>(c: &[L], f: &[L], eh: &[L], vh: &[L], e: L) -> L {
    let mut v = L::splat(-0.0);
    for i in (1..c.len()).rev() {
        v = v.add(c[i].mul(eh[i - 1]).sub(f[i].mul(vh[i - 1])));
    }
    if !c.is_empty() {
        v = v.add(c[0].mul(e));
    }
    v
}

/// Shifts a most-recent-first history by one and puts `x` in front.
#[inline(always)]
pub(crate) fn shift_in<L: Copy>(history: &mut [L], x: L) {
    for i in (1..history.len()).rev() {
        history[i] = history[i - 1];
    }
    if let Some(first) = history.first_mut() {
        *first = x;
    }
}

/// A strictly proper G(z) of order `NP` as a difference equation; its coefficients are the same
/// on every lane, so they are kept once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedPlant<const NP: usize> {
    pub(crate) a: [f64; NP],
    pub(crate) b: [f64; NP],
}

impl<const NP: usize> FixedPlant<NP> {
    pub(crate) fn from_slices(a: &[f64], b: &[f64]) -> Self {
        FixedPlant {
            a: std::array::from_fn(|i| a[i]),
            b: std::array::from_fn(|i| b[i]),
        }
    }
}

/// The histories of a plant: y(k−1)…, u(k−1)… and the output just read.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlantHistory<H, L> {
    yh: H,
    uh: H,
    y: L,
}

impl<L: Lane, const NP: usize> LoopPlant<L> for FixedPlant<NP> {
    type State = PlantHistory<[L; NP], L>;
    #[inline(always)]
    fn start(&self) -> Self::State {
        let zero = L::splat(0.0);
        PlantHistory {
            yh: [zero; NP],
            uh: [zero; NP],
            y: zero,
        }
    }
    #[inline(always)]
    fn output(&self, s: &mut Self::State) -> L {
        s.y = plant_output(&self.a, &self.b, &s.yh, &s.uh);
        s.y
    }
    #[inline(always)]
    fn advance(&self, s: &mut Self::State, u: L) {
        shift_in(&mut s.yh, s.y);
        shift_in(&mut s.uh, u);
    }
}

/// A strictly proper G(z) of any order, with its histories on the heap.
#[derive(Debug, Clone)]
pub(crate) struct DynamicPlant {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
}

impl LoopPlant<f64> for DynamicPlant {
    type State = PlantHistory<Vec<f64>, f64>;
    fn start(&self) -> Self::State {
        PlantHistory {
            yh: vec![0.0; self.a.len()],
            uh: vec![0.0; self.a.len()],
            y: 0.0,
        }
    }
    #[inline(always)]
    fn output(&self, s: &mut Self::State) -> f64 {
        s.y = plant_output(&self.a, &self.b, &s.yh, &s.uh);
        s.y
    }
    #[inline(always)]
    fn advance(&self, s: &mut Self::State, u: f64) {
        shift_in(&mut s.yh, s.y);
        shift_in(&mut s.uh, u);
    }
}

/// A controller of one of the six forms as its difference equation, `NC` coefficients long
/// (`f[0]` is the leading 1 and not used), one value per lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedForm<L, const NC: usize> {
    pub(crate) c: [L; NC],
    pub(crate) f: [L; NC],
}

/// The histories of a controller: e(k−1)…, v(k−1)… (`NC − 1` used).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FormHistory<H> {
    eh: H,
    vh: H,
}

impl<L: Lane, const NC: usize> LoopController<L> for FixedForm<L, NC> {
    type State = FormHistory<[L; NC]>;
    #[inline(always)]
    fn start(&self) -> Self::State {
        let zero = L::splat(0.0);
        FormHistory {
            eh: [zero; NC],
            vh: [zero; NC],
        }
    }
    #[inline(always)]
    fn command(&self, s: &mut Self::State, _k: usize, r: L, y: L, _applied: L) -> L {
        let e = r.sub(y);
        let v = controller_output(&self.c, &self.f, &s.eh, &s.vh, e);
        shift_in(&mut s.eh, e);
        shift_in(&mut s.vh, v);
        v
    }
}

/// A controller difference equation of any length, with its histories on the heap.
#[derive(Debug, Clone)]
pub(crate) struct DynamicForm {
    pub(crate) c: Vec<f64>,
    pub(crate) f: Vec<f64>,
}

impl LoopController<f64> for DynamicForm {
    type State = FormHistory<Vec<f64>>;
    fn start(&self) -> Self::State {
        FormHistory {
            eh: vec![0.0; self.c.len()],
            vh: vec![0.0; self.c.len()],
        }
    }
    #[inline(always)]
    fn command(&self, s: &mut Self::State, _k: usize, r: f64, y: f64, _applied: f64) -> f64 {
        let e = r - y;
        let v = controller_output(&self.c, &self.f, &s.eh, &s.vh, e);
        shift_in(&mut s.eh, e);
        shift_in(&mut s.vh, v);
        v
    }
}
