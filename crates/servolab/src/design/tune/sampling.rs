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

/// `count` points of the unit cube in `dims` dimensions, row-major (for [`Sampling::Grid`], the
/// largest full grid of at most `count` points).
pub fn sample_unit_cube(sampling: Sampling, count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut stream = SampleStream::new(sampling, count, dims, seed);
    let total = stream.total();
    stream.next_chunk(total).unwrap_or_default()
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
#[cfg(test)]
fn sobol_bits(count: usize, dims: usize) -> Vec<u32> {
    let mut walk = SobolWalk::new(dims);
    let mut out = Vec::with_capacity(count * walk.x.len());
    for _ in 0..count {
        out.extend_from_slice(walk.next_point());
    }
    out
}

/// The Sobol sequence point by point in Gray-code order: each point is the previous one with
/// one direction number per dimension xor-ed in (at most 6 dimensions).
#[derive(Debug, Clone)]
struct SobolWalk {
    v: Vec<[u32; 32]>,
    x: Vec<u32>,
    n: usize,
}

impl SobolWalk {
    fn new(dims: usize) -> Self {
        let dims = dims.min(6);
        SobolWalk {
            v: (0..dims).map(direction_numbers).collect(),
            x: vec![0; dims],
            n: 0,
        }
    }

    /// The next point (the first is the origin).
    fn next_point(&mut self) -> &[u32] {
        if self.n > 0 {
            let c = (self.n - 1).trailing_ones() as usize; // rightmost zero bit of n − 1
            for (x, v) in self.x.iter_mut().zip(&self.v) {
                *x ^= v[c.min(31)];
            }
        }
        self.n += 1;
        &self.x
    }
}

#[cfg(test)]
fn sobol(count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut stream = SampleStream::new(Sampling::Sobol, count, dims, seed);
    stream.next_chunk(count).unwrap_or_default()
}

/// The points of [`sample_unit_cube`] chunk by chunk, so that a search over many candidates
/// holds one chunk at a time. Sobol points follow from the previous point and grid points from
/// their index, so a chunk costs only its own memory; a Latin hypercube's strata are one
/// permutation of all the points per dimension, so it is drawn whole at the start
/// (8 bytes per candidate and parameter).
#[derive(Debug, Clone)]
pub(crate) struct SampleStream {
    dims: usize,
    total: usize,
    next: usize,
    source: Source,
}

#[derive(Debug, Clone)]
enum Source {
    Sobol { walk: SobolWalk, shifts: Vec<u32> },
    Drawn(Vec<f64>),
    Grid { levels: usize },
}

impl SampleStream {
    /// The stream of `sample_unit_cube(sampling, count, dims, seed)`.
    pub(crate) fn new(sampling: Sampling, count: usize, dims: usize, seed: u64) -> Self {
        let (total, source) = match sampling {
            Sampling::Sobol => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let shifts: Vec<u32> = (0..dims).map(|_| rng.next_u32()).collect();
                let walk = SobolWalk::new(dims);
                (count, Source::Sobol { walk, shifts })
            }
            Sampling::LatinHypercube => (count, Source::Drawn(latin_hypercube(count, dims, seed))),
            Sampling::Grid => {
                let levels = grid_levels(count, dims);
                (levels.pow(dims as u32), Source::Grid { levels })
            }
        };
        SampleStream {
            dims,
            total,
            next: 0,
            source,
        }
    }

    /// How many points the stream gives in all (for a grid, the largest full grid within the
    /// count asked for).
    pub(crate) fn total(&self) -> usize {
        self.total
    }

    /// The next `max` points or fewer, row-major; `None` when all are given.
    pub(crate) fn next_chunk(&mut self, max: usize) -> Option<Vec<f64>> {
        let len = max.min(self.total - self.next);
        if len == 0 {
            return None;
        }
        let (start, dims) = (self.next, self.dims);
        self.next += len;
        let mut out = Vec::with_capacity(len * dims);
        match &mut self.source {
            Source::Sobol { walk, shifts } => {
                let scale = 1.0 / 4_294_967_296.0;
                for _ in 0..len {
                    let p = walk.next_point();
                    out.extend(
                        p.iter()
                            .zip(shifts.iter())
                            .map(|(&x, &s)| (f64::from(x ^ s) + 0.5) * scale),
                    );
                }
            }
            Source::Drawn(all) => out.extend_from_slice(&all[start * dims..(start + len) * dims]),
            Source::Grid { levels } => {
                let levels = *levels;
                let at = |i: usize| {
                    if levels == 1 {
                        0.5
                    } else {
                        i as f64 / (levels - 1) as f64
                    }
                };
                for n in start..start + len {
                    let mut rest = n;
                    for _ in 0..dims {
                        out.push(at(rest % levels));
                        rest /= levels;
                    }
                }
            }
        }
        Some(out)
    }
}

/// A Latin hypercube of `count` points: per dimension a seeded shuffle of the strata, then one
/// uniform point in each.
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

/// Levels per parameter of the largest full grid of at most `count` points (at least 1).
fn grid_levels(count: usize, dims: usize) -> usize {
    let mut levels = (count as f64).powf(1.0 / dims as f64).floor() as usize;
    while (levels + 1)
        .checked_pow(dims as u32)
        .is_some_and(|n| n <= count)
    {
        levels += 1;
    }
    levels.max(1)
}

#[cfg(test)]
fn grid(count: usize, dims: usize) -> Vec<f64> {
    let mut stream = SampleStream::new(Sampling::Grid, count, dims, 0);
    let total = stream.total();
    stream.next_chunk(total).unwrap_or_default()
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
