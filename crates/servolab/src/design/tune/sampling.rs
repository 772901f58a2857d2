//! Sampling the unit cube: scrambled Sobol points (Joe–Kuo direction numbers, a seeded
//! digital shift), a Latin hypercube, or a full grid ([`Sampling`]).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// How the global stage fills the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Scrambled Sobol points (the default).
    Sobol,
    /// A Latin hypercube.
    LatinHypercube,
    /// A full grid with ⌊N^(1/p)⌋ levels per parameter.
    Grid,
}

/// `count` points of the unit cube in `dims` dimensions, row-major.
pub fn sample_unit_cube(sampling: Sampling, count: usize, dims: usize, seed: u64) -> Vec<f64> {
    match sampling {
        Sampling::Sobol => sobol(count, dims, seed),
        Sampling::LatinHypercube => latin_hypercube(count, dims, seed),
        Sampling::Grid => grid(count, dims),
    }
}

/// Joe–Kuo (new-joe-kuo-6.21201) primitive polynomials and initial direction numbers for
/// dimensions 2…6: (degree s, coefficients a, m₁…m_s).
const JOE_KUO: [(u32, u32, &[u32]); 5] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
];

/// 32-bit direction numbers of dimension `d` (0-based; at most 6 dimensions).
fn direction_numbers(d: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if d == 0 {
        for (i, x) in v.iter_mut().enumerate() {
            *x = 1 << (31 - i);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for i in 0..32 {
        v[i] = if i < s {
            m[i] << (31 - i)
        } else {
            let mut x = v[i - s] ^ (v[i - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[i - k];
                }
            }
            x
        };
    }
    v
}

/// Unscrambled Sobol points as 32-bit integers (Gray-code order), `dims` ≤ 6.
fn sobol_bits(count: usize, dims: usize) -> Vec<u32> {
    let dims = dims.min(6);
    let v: Vec<[u32; 32]> = (0..dims).map(direction_numbers).collect();
    let mut out = Vec::with_capacity(count * dims);
    let mut x = vec![0u32; dims];
    for n in 0..count {
        if n > 0 {
            let c = (n - 1).trailing_ones() as usize; // rightmost zero bit of n − 1
            for d in 0..dims {
                x[d] ^= v[d][c.min(31)];
            }
        }
        out.extend_from_slice(&x);
    }
    out
}

fn sobol(count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let shifts: Vec<u32> = (0..dims).map(|_| rng.next_u32()).collect();
    let scale = 1.0 / 4_294_967_296.0;
    sobol_bits(count, dims)
        .chunks(dims.min(6))
        .flat_map(|p| {
            p.iter()
                .zip(&shifts)
                .map(|(&x, &s)| (f64::from(x ^ s) + 0.5) * scale)
                .collect::<Vec<_>>()
        })
        .collect()
}

fn latin_hypercube(count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut out = vec![0.0; count * dims];
    for d in 0..dims {
        let mut perm: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            let j = (uniform() * (i + 1) as f64) as usize;
            perm.swap(i, j.min(i));
        }
        for (i, &stratum) in perm.iter().enumerate() {
            out[i * dims + d] = (stratum as f64 + uniform()) / count as f64;
        }
    }
    out
}

fn grid(count: usize, dims: usize) -> Vec<f64> {
    let mut levels = (count as f64).powf(1.0 / dims as f64).floor() as usize;
    while (levels + 1)
        .checked_pow(dims as u32)
        .is_some_and(|n| n <= count)
    {
        levels += 1;
    }
    let levels = levels.max(1);
    let total = levels.pow(dims as u32);
    let at = |i: usize| {
        if levels == 1 {
            0.5
        } else {
            i as f64 / (levels - 1) as f64
        }
    };
    let mut out = Vec::with_capacity(total * dims);
    for n in 0..total {
        let mut rest = n;
        for _ in 0..dims {
            out.push(at(rest % levels));
            rest /= levels;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first 16 unscrambled points in 6 dimensions, ×2³², from scipy 1.17.1
    /// (`scipy.stats.qmc.Sobol(6, scramble=False).random(16) * 2**32`, tools/oracles/sobol_points.py).
    const SCIPY_SOBOL: [[u32; 6]; 16] = [
        [0, 0, 0, 0, 0, 0],
        [
            2147483648, 2147483648, 2147483648, 2147483648, 2147483648, 2147483648,
        ],
        [
            3221225472, 1073741824, 1073741824, 1073741824, 3221225472, 3221225472,
        ],
        [
            1073741824, 3221225472, 3221225472, 3221225472, 1073741824, 1073741824,
        ],
        [
            1610612736, 1610612736, 2684354560, 3758096384, 1610612736, 536870912,
        ],
        [
            3758096384, 3758096384, 536870912, 1610612736, 3758096384, 2684354560,
        ],
        [
            2684354560, 536870912, 3758096384, 2684354560, 2684354560, 3758096384,
        ],
        [
            536870912, 2684354560, 1610612736, 536870912, 536870912, 1610612736,
        ],
        [
            805306368, 1342177280, 4026531840, 1879048192, 2415919104, 1342177280,
        ],
        [
            2952790016, 3489660928, 1879048192, 4026531840, 268435456, 3489660928,
        ],
        [
            4026531840, 268435456, 2952790016, 805306368, 1342177280, 2415919104,
        ],
        [
            1879048192, 2415919104, 805306368, 2952790016, 3489660928, 268435456,
        ],
        [
            1342177280, 805306368, 1342177280, 2415919104, 4026531840, 1879048192,
        ],
        [
            3489660928, 2952790016, 3489660928, 268435456, 1879048192, 4026531840,
        ],
        [
            2415919104, 1879048192, 268435456, 3489660928, 805306368, 2952790016,
        ],
        [
            268435456, 4026531840, 2415919104, 1342177280, 2952790016, 805306368,
        ],
    ];

    #[test]
    fn sobol_matches_scipy() {
        let bits = sobol_bits(16, 6);
        for (i, row) in SCIPY_SOBOL.iter().enumerate() {
            assert_eq!(&bits[i * 6..(i + 1) * 6], row, "point {i}");
        }
    }

    /// A digital shift keeps the (0, m, s)-net property: every dyadic box of volume 1/N holds
    /// exactly one of the first N points; the Latin hypercube has one point per stratum.
    #[test]
    fn samples_are_stratified_and_seeded() {
        let n = 256;
        let x = sobol(n, 2, 11);
        let mut cells = vec![0; n];
        for p in x.chunks(2) {
            let (i, j) = ((p[0] * 16.0) as usize, (p[1] * 16.0) as usize);
            cells[i * 16 + j] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1));
        assert_eq!(sobol(n, 2, 11), x);
        assert_ne!(sobol(n, 2, 12), x);
        let l = latin_hypercube(n, 3, 5);
        for d in 0..3 {
            let mut strata: Vec<usize> = l.chunks(3).map(|p| (p[d] * n as f64) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
        assert_eq!(grid(1000, 3).len(), 3000);
    }
}
