//! The arithmetic of one run (`f64`) or of several runs side by side (the batch evaluator's
//! lanes), so that the loop kernel is written once for both.
//!
//! Every operation is the IEEE operation applied lane by lane and Rust never contracts
//! `a * b + c` into a fused multiply-add, so a lane computes bit for bit what the single run
//! computes.

/// Arithmetic of one run (`f64`) or of several runs side by side (the batch evaluator's lane
/// type), lane by lane.
pub trait Lane: Copy {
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
    /// Lane-wise maximum (`other` where `other > self`).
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

/// The ±limit clip (branches, which the predictor takes out of the dependency chain); NaN stays
/// NaN.
#[inline(always)]
pub fn clip(v: f64, limit: f64) -> f64 {
    if v > limit {
        limit
    } else if v < -limit {
        -limit
    } else {
        v
    }
}

/// `b` where `b > a`, else `a` (one sequential maximum; NaN in `b` is ignored).
#[inline(always)]
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}
