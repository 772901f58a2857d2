//! Identification experiments: the validated data type every data source loads into.
//!
//! An [`ExperimentSet`] holds named [`Experiment`]s (the seed's `binary`, `normal` and `step`
//! sets, or any other) sharing one sample period. Each experiment has sample indices k, times t
//! (s), the input u (V) and the output y (counts). Construction validates everything a later
//! stage relies on and names the variable and sample when something is wrong:
//!
//! - all four vectors have the same length, at least [`MIN_SAMPLES`] and at most
//!   [`MAX_SAMPLES`] (100 000: the brief's data have 501; longer data are refused with a clear
//!   message rather than fitted for minutes);
//! - every value is finite (and, for a user's file, plausible as volts and counts:
//!   [`ExperimentSet::check_plausible_scale`], applied by [`load_experiment_file`]);
//! - the indices are whole numbers increasing by one;
//! - the times equal k·T to within 1e-6·T (MATLAB's `t = k*T` and `t = (0:N)*T` both pass);
//! - T is finite and positive, and the same for every experiment.
//!
//! The seed's file stores the sets as `ub, yb, kb, tb` (binary), `un, yn, kn, tn` (normal) and
//! `us, ys, ks, ts` (step) with the scalar `T`; [`SEED_SETS`] lists that naming.
//!
//! Files: [`load_experiment_file`] loads a MAT-file ([`mat`]: MATLAB, Octave or scipy, Level 5)
//! or servolab's long-format CSV ([`csv`]), deciding by content and extension
//! ([`detect_data_format`]). [`mat::write_seed_mat`] and [`csv::write_csv`] write them back.
//!
//! ```
//! use servolab::data::{Experiment, ExperimentSet};
//! let t = 0.04;
//! let k: Vec<f64> = (0..20).map(f64::from).collect();
//! let time: Vec<f64> = k.iter().map(|k| k * t).collect();
//! let e = Experiment::new("step", k, time, vec![1.5; 20], vec![0.0; 20], t).unwrap();
//! let set = ExperimentSet::new(t, vec![e]).unwrap();
//! assert_eq!(set.get("step").unwrap().len(), 20);
//! ```

pub mod csv;
mod file;
pub mod mat;
pub mod variables;

pub use file::{
    DataFormat, ValueSummary, detect_data_format, load_experiment_file, load_experiment_file_with,
    read_experiments, read_experiments_with, read_file,
};
pub use variables::VariableMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The fewest samples an experiment may have.
pub const MIN_SAMPLES: usize = 10;

/// The seed's experiment names and their variable names: (name, input, output, index, time).
pub const SEED_SETS: [SeedSet; 3] = [
    SeedSet {
        name: "binary",
        input: "ub",
        output: "yb",
        index: "kb",
        time: "tb",
    },
    SeedSet {
        name: "normal",
        input: "un",
        output: "yn",
        index: "kn",
        time: "tn",
    },
    SeedSet {
        name: "step",
        input: "us",
        output: "ys",
        index: "ks",
        time: "ts",
    },
];

/// The seed's variable names for one experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeedSet {
    /// Experiment name (`binary`, `normal`, `step`).
    pub name: &'static str,
    /// Input variable (V).
    pub input: &'static str,
    /// Output variable (counts).
    pub output: &'static str,
    /// Sample-index variable.
    pub index: &'static str,
    /// Time variable (s).
    pub time: &'static str,
}

/// One input/output experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    name: String,
    sample_index: Vec<f64>,
    time_s: Vec<f64>,
    input_v: Vec<f64>,
    output_counts: Vec<f64>,
}

impl Experiment {
    /// Builds and validates an experiment sampled at `sample_time_s`.
    pub fn new(
        name: impl Into<String>,
        sample_index: Vec<f64>,
        time_s: Vec<f64>,
        input_v: Vec<f64>,
        output_counts: Vec<f64>,
        sample_time_s: f64,
    ) -> Result<Self> {
        let name = name.into();
        check_sample_time(&name, sample_time_s)?;
        check_lengths(&name, &sample_index, &time_s, &input_v, &output_counts)?;
        for (variable, values) in [
            ("sample index", &sample_index),
            ("time", &time_s),
            ("input", &input_v),
            ("output", &output_counts),
        ] {
            check_finite(&name, variable, values)?;
        }
        check_instants(&name, &sample_index, &time_s, sample_time_s)?;
        Ok(Experiment {
            name,
            sample_index,
            time_s,
            input_v,
            output_counts,
        })
    }

    /// The experiment's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.input_v.len()
    }

    /// Always false for a validated experiment (kept for API symmetry).
    pub fn is_empty(&self) -> bool {
        self.input_v.is_empty()
    }

    /// Sample indices k.
    pub fn sample_index(&self) -> &[f64] {
        &self.sample_index
    }

    /// Sample instants, seconds.
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Input u, volts.
    pub fn input_v(&self) -> &[f64] {
        &self.input_v
    }

    /// Output y, counts.
    pub fn output_counts(&self) -> &[f64] {
        &self.output_counts
    }
}

/// Named experiments sharing one sample period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSet {
    sample_time_s: f64,
    experiments: Vec<Experiment>,
}

impl ExperimentSet {
    /// Builds a set; names must be distinct and there must be at least one experiment. (Each
    /// experiment was validated against its sample period when built; pass the same period.)
    pub fn new(sample_time_s: f64, experiments: Vec<Experiment>) -> Result<Self> {
        check_sample_time("the data set", sample_time_s)?;
        if experiments.is_empty() {
            return Err(Error::InvalidData {
                experiment: "the data set".into(),
                variable: "experiments".into(),
                sample: None,
                reason: "is empty; at least one experiment is needed".into(),
            });
        }
        for (i, e) in experiments.iter().enumerate() {
            if experiments[..i].iter().any(|other| other.name == e.name) {
                return Err(invalid(&e.name, "name", None, "appears twice".into()));
            }
            // Re-check the times against this set's period (one T for all sets).
            if let Some(j) = (0..e.len()).find(|&j| {
                (e.time_s[j] - e.sample_index[j] * sample_time_s).abs() > 1e-6 * sample_time_s
            }) {
                return Err(invalid(
                    &e.name,
                    "time",
                    Some(j),
                    format!("does not match the set's sample period T = {sample_time_s} s"),
                ));
            }
        }
        Ok(ExperimentSet {
            sample_time_s,
            experiments,
        })
    }

    /// Refuses magnitudes that cannot be volts and encoder counts: |u| above
    /// [`MAX_ABS_INPUT_V`] or |y| above [`MAX_ABS_OUTPUT_COUNTS`] (wrong units or scaling, e.g. y
    /// × 1e300). [`load_experiment_file`] applies it to every user file; the set type itself
    /// holds any finite values, so files round-trip whatever they contain.
    pub fn check_plausible_scale(&self) -> Result<()> {
        for e in &self.experiments {
            check_scale(&e.name, &e.input_v, &e.output_counts)?;
        }
        Ok(())
    }

    /// The common sample period, seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// All experiments, in order.
    pub fn experiments(&self) -> &[Experiment] {
        &self.experiments
    }

    /// The experiment called `name`.
    pub fn get(&self, name: &str) -> Option<&Experiment> {
        self.experiments.iter().find(|e| e.name == name)
    }

    /// The experiment called `name`, or an error listing the names there are.
    pub fn require(&self, name: &str) -> Result<&Experiment> {
        self.get(name).ok_or_else(|| Error::MissingExperiment {
            name: name.to_string(),
            available: self
                .experiments
                .iter()
                .map(|e| e.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// Most samples an experiment may have (module doc: a clear refusal instead of minutes of work).
pub const MAX_SAMPLES: usize = 100_000;
/// Largest |input| accepted, volts: far above any servo amplifier's input (the brief's is ±5 V).
pub const MAX_ABS_INPUT_V: f64 = 1e3;
/// Largest |output| accepted, counts: 250 000 revolutions of a 4000-count encoder.
pub const MAX_ABS_OUTPUT_COUNTS: f64 = 1e9;

/// Refuses data whose magnitudes cannot be volts and encoder counts (wrong units or scaling).
fn check_scale(experiment: &str, input_v: &[f64], output_counts: &[f64]) -> Result<()> {
    for (variable, values, limit, unit) in [
        ("input", input_v, MAX_ABS_INPUT_V, "V"),
        ("output", output_counts, MAX_ABS_OUTPUT_COUNTS, "counts"),
    ] {
        if let Some(i) = values.iter().position(|v| v.abs() > limit) {
            return Err(invalid(
                experiment,
                variable,
                Some(i),
                format!(
                    "is {} {unit}, beyond the plausible ±{} {unit}; check the data's units and \
                     scaling (inputs in volts, outputs in encoder counts)",
                    crate::error::compact(values[i]),
                    crate::error::compact(limit)
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses columns of unequal length, or a length outside [`MIN_SAMPLES`]..=[`MAX_SAMPLES`].
fn check_lengths(
    name: &str,
    sample_index: &[f64],
    time_s: &[f64],
    input_v: &[f64],
    output_counts: &[f64],
) -> Result<()> {
    let n = input_v.len();
    for (variable, len) in [
        ("sample index", sample_index.len()),
        ("time", time_s.len()),
        ("output", output_counts.len()),
    ] {
        if len != n {
            return Err(invalid(
                name,
                variable,
                None,
                format!("has {len} samples but the input has {n}; all four must be equal"),
            ));
        }
    }
    if n > MAX_SAMPLES {
        return Err(invalid(
            name,
            "input",
            None,
            format!(
                "has {n} samples; servolab identifies at most {MAX_SAMPLES} per experiment \
                 (its least squares and output-error fits run in time proportional to the \
                 samples, and the brief's data have 501); cut the data to a part of at \
                 most {MAX_SAMPLES} samples"
            ),
        ));
    }
    if n < MIN_SAMPLES {
        return Err(invalid(
            name,
            "input",
            None,
            format!("has {n} samples; at least {MIN_SAMPLES} are needed"),
        ));
    }
    Ok(())
}

/// Refuses the first value that is NaN or infinite, naming its sample.
fn check_finite(name: &str, variable: &str, values: &[f64]) -> Result<()> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            name,
            variable,
            Some(i),
            format!(
                "is {}; remove or repair that sample",
                crate::error::compact(values[i])
            ),
        ));
    }
    Ok(())
}

/// Refuses indices that are not whole numbers increasing by one, or times that are not k·T.
fn check_instants(
    name: &str,
    sample_index: &[f64],
    time_s: &[f64],
    sample_time_s: f64,
) -> Result<()> {
    for i in 0..sample_index.len() {
        let k = sample_index[i];
        if k.fract() != 0.0 || (i > 0 && k != sample_index[i - 1] + 1.0) {
            return Err(invalid(
                name,
                "sample index",
                Some(i),
                format!("is {k}; indices must be whole numbers increasing by one"),
            ));
        }
        let expected = k * sample_time_s;
        if (time_s[i] - expected).abs() > 1e-6 * sample_time_s {
            return Err(invalid(
                name,
                "time",
                Some(i),
                format!(
                    "is {} s but k·T = {expected} s (k = {k}, T = {sample_time_s} s); the \
                     times must be the sample instants",
                    time_s[i]
                ),
            ));
        }
    }
    Ok(())
}

fn check_sample_time(experiment: &str, sample_time_s: f64) -> Result<()> {
    if sample_time_s.is_finite() && sample_time_s > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            experiment,
            "T",
            None,
            format!(
                "is {}; the sample period must be finite and above zero",
                crate::error::compact(sample_time_s)
            ),
        ))
    }
}

fn invalid(experiment: &str, variable: &str, sample: Option<usize>, reason: String) -> Error {
    Error::InvalidData {
        experiment: experiment.to_string(),
        variable: variable.to_string(),
        sample,
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn columns(n: usize, t: f64) -> (Vec<f64>, Vec<f64>) {
        let k: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let time = k.iter().map(|k| k * t).collect();
        (k, time)
    }

    #[test]
    fn errors_name_the_variable_and_sample() {
        let (k, t) = columns(20, 0.04);
        let mut y = vec![0.0; 20];
        y[7] = f64::NAN;
        let e =
            Experiment::new("normal", k.clone(), t.clone(), vec![0.0; 20], y, 0.04).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("normal") && text.contains("output") && text.contains("sample 7"),
            "{text}"
        );
        let e = Experiment::new(
            "normal",
            k.clone(),
            t.clone(),
            vec![0.0; 19],
            vec![0.0; 20],
            0.04,
        )
        .unwrap_err();
        assert!(e.to_string().contains("sample index"), "{e}");
        let mut bad_t = t.clone();
        bad_t[3] += 0.01;
        assert!(
            Experiment::new("x", k.clone(), bad_t, vec![0.0; 20], vec![0.0; 20], 0.04).is_err()
        );
        let (k5, t5) = columns(5, 0.04);
        assert!(Experiment::new("x", k5, t5, vec![0.0; 5], vec![0.0; 5], 0.04).is_err());
        assert!(Experiment::new("x", k, t, vec![0.0; 20], vec![0.0; 20], 0.0).is_err());
    }

    #[test]
    fn one_period_and_distinct_names() {
        let (k, t) = columns(20, 0.04);
        let a = Experiment::new(
            "a",
            k.clone(),
            t.clone(),
            vec![0.0; 20],
            vec![0.0; 20],
            0.04,
        )
        .unwrap();
        let set = ExperimentSet::new(0.04, vec![a.clone()]).unwrap();
        assert!(set.require("b").unwrap_err().to_string().contains("a"));
        assert!(ExperimentSet::new(0.04, vec![a.clone(), a.clone()]).is_err());
        assert!(ExperimentSet::new(0.05, vec![a]).is_err());
        assert!(ExperimentSet::new(0.04, vec![]).is_err());
    }
}
