//! Reference trajectories: sequences of zero-end-velocity cubic moves and holds.
//!
//! Each move from rᵢ to r_f in t_f seconds is the cubic of `docs/domain.md`,
//! r(t) = a₀ + a₁t + a₂t² + a₃t³ with a₀ = rᵢ, a₁ = 0, a₂ = 3(r_f − rᵢ)/t_f², a₃ = −2(r_f − rᵢ)/t_f³,
//! so velocity is zero at both ends and the peak velocity, at mid-move, is 1.5 (r_f − rᵢ)/t_f.
//! A hold keeps the position. A specification has no sample time of its own: it is sampled on
//! the loop's time base (the data's or the model's T), at k·T including both ends of every
//! segment, and the duplicate sample at each junction is deleted (the junction keeps the earlier
//! segment's values, so its acceleration is the earlier segment's final one). Segment durations
//! must be whole multiples of T.
//!
//! The default, [`TrajectorySpec::brief`], is the brief's reference: 0 → 1000 counts in 1 s,
//! 1000 → −1000 in 2 s, −1000 → 0 in 1 s, hold 1 s; 126 points at T = 0.04 s.
//!
//! ```
//! use servolab::lti::Discrete;
//! use servolab::trajectory::{build_trajectory, TrajectorySpec};
//! let r = build_trajectory(&TrajectorySpec::brief(), Discrete::new(0.04).unwrap()).unwrap();
//! assert_eq!(r.len(), 126);
//! assert_eq!(r.position_counts[25], 1000.0);
//! assert!((r.peak_velocity_counts_per_s() - 1500.0).abs() < 1e-9);
//! ```

use serde::{Deserialize, Serialize};

use crate::brief;
use crate::error::{Error, Result};
use crate::lti::Discrete;

/// One piece of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Segment {
    /// A cubic move to `to_counts` in `duration_s`, starting and ending at rest.
    Move {
        /// Final position, counts.
        to_counts: f64,
        /// Duration, seconds (a multiple of T).
        duration_s: f64,
    },
    /// Stay at the current position for `duration_s`.
    Hold {
        /// Duration, seconds (a multiple of T).
        duration_s: f64,
    },
}

/// A trajectory to build: start position and segments (sampled on a time base by
/// [`build_trajectory`]). Every key is optional in a file: a missing one is the brief's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectorySpec {
    /// Initial position, counts.
    pub start_counts: f64,
    /// The segments, in order.
    pub segments: Vec<Segment>,
}

impl TrajectorySpec {
    /// The brief's reference ([`brief::REFERENCE_START_COUNTS`], [`brief::REFERENCE_MOVES`]):
    /// ±1000-count cubic moves (1 s, 2 s, 1 s) and a 1 s hold.
    pub fn brief() -> Self {
        let segments = brief::REFERENCE_MOVES
            .iter()
            .map(|&(to_counts, duration_s)| match to_counts {
                Some(to_counts) => Segment::Move {
                    to_counts,
                    duration_s,
                },
                None => Segment::Hold { duration_s },
            })
            .collect();
        TrajectorySpec {
            start_counts: brief::REFERENCE_START_COUNTS,
            segments,
        }
    }
}

impl Default for TrajectorySpec {
    fn default() -> Self {
        Self::brief()
    }
}

/// A sampled reference trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The time base it was sampled on.
    pub time_base: Discrete,
    /// Sample instants k·T, seconds.
    pub time_s: Vec<f64>,
    /// Position r(k), counts.
    pub position_counts: Vec<f64>,
    /// Velocity ṙ(k), counts per second.
    pub velocity_counts_per_s: Vec<f64>,
    /// Acceleration r̈(k), counts per second².
    pub acceleration_counts_per_s2: Vec<f64>,
}

impl Trajectory {
    /// The sample period T, seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.time_base.sample_time_s()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.position_counts.len()
    }

    /// True if there are no samples (never for a built trajectory).
    pub fn is_empty(&self) -> bool {
        self.position_counts.is_empty()
    }

    /// The largest |velocity| at the samples, counts per second.
    pub fn peak_velocity_counts_per_s(&self) -> f64 {
        self.velocity_counts_per_s
            .iter()
            .fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// Samples a trajectory specification on `time_base`.
///
/// # Errors
/// [`Error::InvalidTrajectory`] for a non-finite position, no segments, or a duration that is
/// not a whole multiple of T (the message names the segment).
pub fn build_trajectory(spec: &TrajectorySpec, time_base: Discrete) -> Result<Trajectory> {
    let t = time_base.sample_time_s();
    if !spec.start_counts.is_finite() {
        return Err(invalid("the start position must be finite"));
    }
    if spec.segments.is_empty() {
        return Err(invalid("a trajectory needs at least one move or hold"));
    }
    let mut out = Trajectory {
        time_base,
        time_s: vec![0.0],
        position_counts: vec![spec.start_counts],
        velocity_counts_per_s: vec![0.0],
        acceleration_counts_per_s2: vec![0.0],
    };
    let mut position = spec.start_counts;
    for (index, segment) in spec.segments.iter().enumerate() {
        let (target, duration) = match *segment {
            Segment::Move {
                to_counts,
                duration_s,
            } => (to_counts, duration_s),
            Segment::Hold { duration_s } => (position, duration_s),
        };
        if !target.is_finite() {
            return Err(invalid(&format!(
                "segment {}: the target must be finite",
                index + 1
            )));
        }
        let steps = whole_steps(duration, t).ok_or_else(|| {
            invalid(&format!(
                "segment {}: duration {} s is not a positive whole multiple of T = {} s",
                index + 1,
                crate::error::compact(duration),
                crate::error::compact(t)
            ))
        })?;
        let delta = target - position;
        let tf = duration;
        let (a2, a3) = (3.0 * delta / (tf * tf), -2.0 * delta / (tf * tf * tf));
        if index == 0 {
            out.acceleration_counts_per_s2[0] = 2.0 * a2;
        }
        for j in 1..=steps {
            let tl = j as f64 * t;
            let global = out.time_s.len();
            out.time_s.push(global as f64 * t);
            out.position_counts.push(if j == steps {
                target
            } else {
                position + a2 * tl * tl + a3 * tl * tl * tl
            });
            out.velocity_counts_per_s.push(if j == steps {
                0.0
            } else {
                2.0 * a2 * tl + 3.0 * a3 * tl * tl
            });
            out.acceleration_counts_per_s2
                .push(2.0 * a2 + 6.0 * a3 * tl);
        }
        position = target;
    }
    Ok(out)
}

/// duration / t as a whole number ≥ 1, if it is one (to 1e-9 relative).
fn whole_steps(duration: f64, t: f64) -> Option<usize> {
    if !(duration.is_finite() && duration > 0.0) {
        return None;
    }
    let ratio = duration / t;
    let rounded = ratio.round();
    ((ratio - rounded).abs() <= 1e-9 * rounded.max(1.0) && (1.0..1e7).contains(&rounded))
        .then_some(rounded as usize)
}

fn invalid(reason: &str) -> Error {
    Error::InvalidTrajectory {
        reason: reason.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(sample_time_s: f64) -> Discrete {
        Discrete::new(sample_time_s).unwrap()
    }

    #[test]
    fn brief_reference_shape() {
        let r = build_trajectory(&TrajectorySpec::brief(), t(0.04)).unwrap();
        assert_eq!(r.len(), 126);
        assert_eq!(r.time_s[125], 125.0 * 0.04);
        // Junctions: 1000 at 1 s, -1000 at 3 s, 0 at 4 s and 5 s.
        assert_eq!(r.position_counts[25], 1000.0);
        assert_eq!(r.position_counts[75], -1000.0);
        assert_eq!(r.position_counts[100], 0.0);
        assert!(r.position_counts[100..].iter().all(|&p| p == 0.0));
        // Mid-move of the 2 s segment at t = 2 s: position 0, velocity -1.5·2000/2 = -1500.
        assert!(r.position_counts[50].abs() < 1e-9);
        assert!((r.velocity_counts_per_s[50] + 1500.0).abs() < 1e-9);
        // Velocity is the derivative of position: for a cubic the central difference is exact up
        // to T²·r'''/6 = T²·a3 with a3 = -2Δ/tf³ (1000 counts in 1 s, -2000 in 2 s, 1000 in 1 s).
        let t = 0.04;
        for (range, a3) in [(1..25, -2000.0), (26..75, 500.0), (76..100, -2000.0)] {
            for k in range {
                let fd = (r.position_counts[k + 1] - r.position_counts[k - 1]) / (2.0 * t);
                let expected = r.velocity_counts_per_s[k] + t * t * a3;
                assert!((fd - expected).abs() < 1e-8, "k={k}: {fd} vs {expected}");
            }
        }
    }

    #[test]
    fn cubic_coefficients_match_the_brief() {
        // One move 0 → 1000 in 1 s: r(t) = 3000 t² - 2000 t³.
        let spec = TrajectorySpec {
            start_counts: 0.0,
            segments: vec![Segment::Move {
                to_counts: 1000.0,
                duration_s: 1.0,
            }],
        };
        let r = build_trajectory(&spec, t(0.1)).unwrap();
        for (k, p) in r.position_counts.iter().enumerate() {
            let t = k as f64 * 0.1;
            assert!((p - (3000.0 * t * t - 2000.0 * t * t * t)).abs() < 1e-9);
        }
        assert_eq!(r.acceleration_counts_per_s2[0], 6000.0);
    }

    #[test]
    fn bad_specs_are_explained() {
        let mut spec = TrajectorySpec::brief();
        spec.segments[1] = Segment::Move {
            to_counts: 0.0,
            duration_s: 1.01,
        };
        let e = build_trajectory(&spec, t(0.04)).unwrap_err();
        assert!(e.to_string().contains("segment 2"), "{e}");
        spec.segments.clear();
        assert!(build_trajectory(&spec, t(0.04)).is_err());
        let mut spec = TrajectorySpec::brief();
        spec.start_counts = f64::NAN;
        assert!(build_trajectory(&spec, t(0.04)).is_err());
        // The same specification on another time base: 251 points at 0.02 s.
        let fine = build_trajectory(&TrajectorySpec::brief(), t(0.02)).unwrap();
        assert_eq!(fine.len(), 251);
        assert_eq!(fine.position_counts[50], 1000.0);
    }
}
