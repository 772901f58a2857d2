//! sin/cos, ln and atan2 written to vectorize: straight-line code (selects, no branches, no
//! table look-ups, no calls) that LLVM turns into SIMD when it is called in a loop over a
//! fixed-size lane array, for whatever instruction set the enclosing function is compiled for.
//!
//! Written here because no crate does this on stable Rust: `wide` picks its SIMD width when it is
//! compiled (SSE2 in a portable build, so runtime AVX2/AVX-512 dispatch cannot widen it), and
//! libm's scalar functions do not vectorize. Every step is an IEEE operation without fused
//! multiply-add (Rust never contracts), so the results are the same bits on every machine and in
//! every instruction-set copy.
//!
//! Each function has a *domain* where it is accurate to a few units in the last place (the tests
//! check against libm over the domain and its edges); outside it the result is meaningless and
//! the caller must use libm instead ([`sin_cos_in_domain`], [`ln_in_domain`],
//! [`atan2_in_domain`] say which). The methods are textbook ones:
//! - **sin/cos**: Cody–Waite reduction by π/2 with π/2 split in three parts (the first two of 33
//!   bits, so n·part is exact for |n| < 2²⁰), then Taylor polynomials on |r| ≤ π/4 up to r¹⁷ (sin)
//!   and r¹⁸ (cos), whose truncation errors are below 10⁻¹⁹; the quadrant picks and signs them.
//! - **ln**: x = 2ᵉ·m with m ∈ [√½, √2), ln m = 2 atanh(s), s = (m − 1)/(m + 1), |s| ≤ 0.172,
//!   by its series to s²¹ (truncation below 10⁻¹⁸ relative), plus e·ln 2 with ln 2 split so that
//!   e·ln2_hi is exact.
//! - **atan2**: reduced to t = min/max ∈ [0, 1], then for t > tan(π/12) to
//!   t' = (t − c)/(1 + c·t) with c = 1/√3 (|t'| ≤ tan(π/12)), whose series to t'³¹ has a
//!   truncation error below 10⁻¹⁸; octant and signs as libm's atan2.
//!
//! The Horner chains are spelled out term by term: a generic Horner helper (a loop or a fold over
//! the constant coefficients) computes the same operations but made the frequency response 10 %
//! slower, because LLVM then vectorized the lane loops less well.
//!
//! The constants were computed with mpmath at 300 bits (π/2 and ln 2 split into exactly
//! representable parts; atan of the rounded 1/√3).

/// Integer part of the first 33 bits of π/2 (exact).
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
/// The next 33 bits of π/2 (exact).
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
/// π/2 − PIO2_1 − PIO2_2, rounded.
const PIO2_3: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
/// 2/π.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// 1.5·2⁵²: adding and subtracting it rounds to the nearest integer (|x| < 2⁵¹), and the sum's
/// low mantissa bits hold that integer.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// Reductions are exact for |x| below this (n < 2²⁰).
const SIN_COS_DOMAIN: f64 = 1.0e6;

/// ln 2 to 42 bits (e·LN2_HI is exact for every exponent e).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fefa_3800);
/// ln 2 − LN2_HI, rounded.
const LN2_LO: f64 = f64::from_bits(0x3d2e_f357_93c7_6730);

/// 1/√3 rounded, and atan of that rounded value (so the reduction is consistent).
const ATAN_C: f64 = f64::from_bits(0x3fe2_79a7_4590_331c);
const ATAN_OF_C: f64 = f64::from_bits(0x3fe0_c152_382d_7365);
/// tan(π/12) = 2 − √3: above it the argument is reduced.
const TAN_PI_12: f64 = 0.267_949_192_431_122_7;

/// Whether [`sin_cos`] is accurate at `x` (finite, |x| ≤ 10⁶).
#[inline(always)]
pub(crate) fn sin_cos_in_domain(x: f64) -> bool {
    x.abs() <= SIN_COS_DOMAIN
}

/// (sin x, cos x) for |x| ≤ 10⁶.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    let shifted = x * TWO_OVER_PI + ROUND_MAGIC;
    let n = shifted - ROUND_MAGIC;
    let quadrant = shifted.to_bits() & 3;
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let r2 = r * r;
    // sin r = r + r³ (−1/3! + r² (1/5! − …)), cos r = 1 − r²/2 + r⁴ (1/4! − …).
    let sp = S[7];
    let sp = sp * r2 + S[6];
    let sp = sp * r2 + S[5];
    let sp = sp * r2 + S[4];
    let sp = sp * r2 + S[3];
    let sp = sp * r2 + S[2];
    let sp = sp * r2 + S[1];
    let sp = sp * r2 + S[0];
    let sin_r = r + r * r2 * sp;
    let cp = C[7];
    let cp = cp * r2 + C[6];
    let cp = cp * r2 + C[5];
    let cp = cp * r2 + C[4];
    let cp = cp * r2 + C[3];
    let cp = cp * r2 + C[2];
    let cp = cp * r2 + C[1];
    let cp = cp * r2 + C[0];
    let cos_r = (1.0 - 0.5 * r2) + r2 * r2 * cp;
    let swap = quadrant & 1 == 1;
    let (s, c) = if swap { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let s = if quadrant & 2 == 2 { -s } else { s };
    let c = if (quadrant + 1) & 2 == 2 { -c } else { c };
    (s, c)
}

/// (−1)ᵏ/(2k + 3)!, k = 0…7: the sine series after r.
const S: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// (−1)ᵏ/(2k + 4)!, k = 0…7: the cosine series after 1 − r²/2.
const C: [f64; 8] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// Whether [`ln`] is accurate at `x` (a positive, normal, finite number).
#[inline(always)]
pub(crate) fn ln_in_domain(x: f64) -> bool {
    (f64::MIN_POSITIVE..=f64::MAX).contains(&x)
}

/// ln x for positive normal x.
#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    let bits = x.to_bits();
    // The biased exponent as a double without an integer conversion: 2⁵² + e_biased, minus 2⁵².
    let biased = f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_370_496.0;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let high = m > std::f64::consts::SQRT_2;
    let m = if high { 0.5 * m } else { m };
    let e = if high {
        biased - 1022.0
    } else {
        biased - 1023.0
    };
    // m − 1 is exact for m in [1/2, 2] (Sterbenz).
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let s2 = s * s;
    let p = L[9];
    let p = p * s2 + L[8];
    let p = p * s2 + L[7];
    let p = p * s2 + L[6];
    let p = p * s2 + L[5];
    let p = p * s2 + L[4];
    let p = p * s2 + L[3];
    let p = p * s2 + L[2];
    let p = p * s2 + L[1];
    let p = p * s2 + L[0];
    // ln m = 2s + 2s·s²·p.
    let two_s = 2.0 * s;
    let ln_m = two_s + two_s * s2 * p;
    e * LN2_HI + (e * LN2_LO + ln_m)
}

/// 1/(2k + 3), k = 0…9: the atanh series after s.
const L: [f64; 10] = [
    1.0 / 3.0,
    1.0 / 5.0,
    1.0 / 7.0,
    1.0 / 9.0,
    1.0 / 11.0,
    1.0 / 13.0,
    1.0 / 15.0,
    1.0 / 17.0,
    1.0 / 19.0,
    1.0 / 21.0,
];

/// Whether [`atan2`] is accurate at (y, x): both finite and not both zero, and neither so small
/// or so large that min/max under- or overflows.
#[inline(always)]
pub(crate) fn atan2_in_domain(y: f64, x: f64) -> bool {
    let big = x.abs().max(y.abs());
    x.is_finite() && y.is_finite() && (1e-150..=1e150).contains(&big)
}

/// atan2(y, x) in (−π, π], as libm's for finite (y, x) in [`atan2_in_domain`].
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (small, big) = if swap { (ax, ay) } else { (ay, ax) };
    // t = small/big in [0, 1]; above tan(π/12) reduce by atan(c): (t − c)/(1 + c t).
    let reduce = small > TAN_PI_12 * big;
    let numerator = if reduce { small - ATAN_C * big } else { small };
    let denominator = if reduce { big + ATAN_C * small } else { big };
    let t = numerator / denominator;
    let t2 = t * t;
    let p = A[14];
    let p = p * t2 + A[13];
    let p = p * t2 + A[12];
    let p = p * t2 + A[11];
    let p = p * t2 + A[10];
    let p = p * t2 + A[9];
    let p = p * t2 + A[8];
    let p = p * t2 + A[7];
    let p = p * t2 + A[6];
    let p = p * t2 + A[5];
    let p = p * t2 + A[4];
    let p = p * t2 + A[3];
    let p = p * t2 + A[2];
    let p = p * t2 + A[1];
    let p = p * t2 + A[0];
    let atan_t = t + t * t2 * p;
    let angle = if reduce { ATAN_OF_C + atan_t } else { atan_t };
    let angle = if swap {
        std::f64::consts::FRAC_PI_2 - angle
    } else {
        angle
    };
    let angle = if x.is_sign_negative() {
        std::f64::consts::PI - angle
    } else {
        angle
    };
    if y.is_sign_negative() { -angle } else { angle }
}

/// (−1)ᵏ⁺¹/(2k + 3), k = 0…14: the arctangent series after t.
const A: [f64; 15] = [
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
    -1.0 / 15.0,
    1.0 / 17.0,
    -1.0 / 19.0,
    1.0 / 21.0,
    -1.0 / 23.0,
    1.0 / 25.0,
    -1.0 / 27.0,
    1.0 / 29.0,
    -1.0 / 31.0,
];

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::{Rng, SeedableRng};

    fn uniform(rng: &mut ChaCha8Rng) -> f64 {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Against libm (the independent value), to 4 ulp of the result (sin/cos: or 2⁻⁵² absolute,
    /// since near a zero crossing the reduced argument's absolute error is what counts).
    #[test]
    fn sin_cos_agree_with_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|i| {
                let u = uniform(&mut rng);
                match i % 3 {
                    0 => (u - 0.5) * 8.0,
                    1 => (u - 0.5) * 2e6,
                    _ => 10f64.powf(-12.0 + 18.0 * u) * if i % 2 == 0 { 1.0 } else { -1.0 },
                }
            })
            .filter(|x| sin_cos_in_domain(*x))
            .collect();
        xs.extend([
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
            1e6,
            -1e6,
        ]);
        for x in xs {
            let (s, c) = sin_cos(x);
            let tol = |v: f64| (4.0 * v.abs() * f64::EPSILON).max(f64::EPSILON);
            assert!(
                (s - x.sin()).abs() <= tol(x.sin()),
                "sin {x}: {s} vs {}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= tol(x.cos()),
                "cos {x}: {c} vs {}",
                x.cos()
            );
        }
        assert!(!sin_cos_in_domain(f64::NAN) && !sin_cos_in_domain(2e6));
    }

    #[test]
    fn ln_agrees_with_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|i| {
                let u = uniform(&mut rng);
                match i % 2 {
                    0 => 0.5 + u,
                    _ => 10f64.powf(-300.0 + 600.0 * u),
                }
            })
            .collect();
        xs.extend([
            1.0,
            f64::MIN_POSITIVE,
            f64::MAX,
            std::f64::consts::SQRT_2,
            1.0 + f64::EPSILON,
            1.0 - f64::EPSILON / 2.0,
        ]);
        for x in xs {
            let want = x.ln();
            let got = ln(x);
            assert!(
                (got - want).abs() <= 4.0 * want.abs() * f64::EPSILON,
                "ln {x}: {got} vs {want}"
            );
        }
        assert_eq!(ln(1.0), 0.0);
        assert!(!ln_in_domain(0.0) && !ln_in_domain(-1.0) && !ln_in_domain(f64::INFINITY));
        assert!(!ln_in_domain(f64::NAN) && !ln_in_domain(f64::MIN_POSITIVE / 2.0));
    }

    #[test]
    fn atan2_agrees_with_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pairs: Vec<(f64, f64)> = (0..200_000)
            .map(|i| {
                let (u, v) = (uniform(&mut rng), uniform(&mut rng));
                match i % 3 {
                    0 => (u - 0.5, v - 0.5),
                    1 => (10f64.powf(-100.0 + 200.0 * u) * (v - 0.5).signum(), v - 0.4),
                    _ => ((u - 0.5) * 1e-3, 1.0 - 2.0 * v),
                }
            })
            .collect();
        for (y, x) in [
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
        ] {
            pairs.push((y, x));
        }
        let c = ATAN_C;
        pairs.extend([
            (c, 1.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (TAN_PI_12, 1.0),
            (1.0, c),
        ]);
        for (y, x) in pairs {
            assert!(atan2_in_domain(y, x), "{y}, {x}");
            let want = y.atan2(x);
            let got = atan2(y, x);
            assert!(
                (got - want).abs() <= (4.0 * want.abs() * f64::EPSILON).max(f64::MIN_POSITIVE),
                "atan2({y}, {x}): {got} vs {want}"
            );
        }
        assert!(!atan2_in_domain(0.0, 0.0) && !atan2_in_domain(f64::NAN, 1.0));
        assert!(!atan2_in_domain(1.0, f64::INFINITY));
    }
}
