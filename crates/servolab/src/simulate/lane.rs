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

/// [`clip`] written as two selects, which vectorize (LLVM turns each into one min or max
/// instruction), where `clip`'s branches do not. The same value for every input, given
/// limit > 0 (`LoopOptions` validates it): v > limit gives limit, which is not below −limit;
/// v < −limit gives v and then −limit; otherwise v twice; NaN fails both tests and stays NaN,
/// as in `clip` (a test checks the special values).
#[inline(always)]
pub(crate) fn clip_select(v: f64, limit: f64) -> f64 {
    let high = if v > limit { limit } else { v };
    if high < -limit { -limit } else { high }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_select_is_clip() {
        let limit = 4.0;
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            4.0,
            -4.0,
            4.000000000000001,
            -4.000000000000001,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            3.999999999999999,
        ];
        for v in values {
            assert_eq!(
                clip_select(v, limit).to_bits(),
                clip(v, limit).to_bits(),
                "{v}"
            );
        }
        assert!(clip_select(f64::NAN, limit).is_nan() && clip(f64::NAN, limit).is_nan());
    }
}
