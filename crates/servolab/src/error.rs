//! The one error type of the core library.
//!
//! Every fallible call in `servolab` returns [`enum@Error`]. Each variant carries the data needed to say
//! what is wrong and, in its message, what to do about it, so a binary can print the message as is.
//! User data never panics; a panic is a bug.

use thiserror::Error;

/// Shorthand for results of the core library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in the core library.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    // ---- Polynomials and transfer functions -------------------------------------------------
    /// A coefficient, gain, pole or zero is NaN or infinite.
    #[error("{what} contains a non-finite value ({}); give finite numbers", compact(*value))]
    NonFinite {
        /// What was being built, e.g. "plant denominator".
        what: String,
        /// The offending value.
        value: f64,
    },

    /// A denominator with no non-zero coefficient.
    #[error("{what} is zero or empty; a transfer function needs a non-zero denominator")]
    ZeroDenominator {
        /// Which denominator.
        what: String,
    },

    /// The numerator degree exceeds the denominator degree (non-causal in discrete time).
    #[error(
        "{what} is improper: numerator degree {numerator_degree} exceeds denominator degree \
         {denominator_degree}; servolab needs proper transfer functions (in discrete time an \
         improper one would need future inputs)"
    )]
    Improper {
        /// Which transfer function.
        what: String,
        /// Degree of the numerator.
        numerator_degree: usize,
        /// Degree of the denominator.
        denominator_degree: usize,
    },

    /// A transfer function that must be strictly proper (a plant in the loop) is only biproper.
    #[error(
        "{what} must be strictly proper (numerator degree below denominator degree) so that y(k) \
         does not depend on u(k); the sampled plant of a ZOH always is"
    )]
    NotStrictlyProper {
        /// Which transfer function.
        what: String,
    },

    /// The sample time is zero, negative or not finite.
    #[error(
        "sample time {} s is invalid; it must be a finite number above zero",
        compact(*sample_time_s)
    )]
    InvalidSampleTime {
        /// The rejected value.
        sample_time_s: f64,
    },

    /// Two discrete systems with different sample times were combined.
    #[error(
        "cannot combine discrete systems with sample times {} s and {} s; resample one of \
         them first",
        compact(*left_s), compact(*right_s)
    )]
    SampleTimeMismatch {
        /// Sample time of the left operand.
        left_s: f64,
        /// Sample time of the right operand.
        right_s: f64,
    },

    /// Two things that must run on one time base do not (a controller and a plant or rig, a
    /// reference and a loop).
    #[error("{this} runs at T = {this_s} s but {that} at T = {that_s} s; {advice}")]
    TimeBaseMismatch {
        /// The first thing.
        this: String,
        /// Its sample time, seconds.
        this_s: f64,
        /// The second thing.
        that: String,
        /// Its sample time, seconds.
        that_s: f64,
        /// What to do.
        advice: String,
    },

    /// A frequency response was asked for exactly at a pole.
    #[error(
        "the frequency response is infinite at {omega_rad_s} rad/s (a pole lies on the \
         imaginary axis or the unit circle there); leave that frequency out of the grid"
    )]
    FrequencyAtPole {
        /// The frequency that hits a pole.
        omega_rad_s: f64,
    },

    /// A frequency grid that is empty, unsorted or not positive.
    #[error("invalid frequency grid: {reason}")]
    InvalidFrequencyGrid {
        /// What is wrong with it.
        reason: String,
    },

    /// The numerical routine (eigenvalues, matrix exponential, root polishing) did not converge.
    #[error("numerical failure in {operation}: {reason}")]
    Numerical {
        /// The routine that failed.
        operation: String,
        /// Why.
        reason: String,
    },

    /// A discrete model has no continuous equivalent under the requested method.
    #[error("no continuous-time equivalent: {reason}")]
    NoContinuousEquivalent {
        /// Why, e.g. a pole on the negative real axis.
        reason: String,
    },

    /// A kernel was asked to run with an instruction set this processor does not have.
    #[error(
        "this processor has no {requested} instructions (it has {available}); pick one of those"
    )]
    InstructionSetUnavailable {
        /// The set asked for.
        requested: String,
        /// The sets the processor has.
        available: String,
    },

    /// A parameter outside its valid range (a generic range check).
    #[error("{name} = {} is out of range: {expected}", compact(*value))]
    OutOfRange {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// What is accepted.
        expected: String,
    },

    // ---- Trajectories --------------------------------------------------------------------------
    /// A trajectory specification that cannot be sampled.
    #[error("invalid trajectory: {reason}")]
    InvalidTrajectory {
        /// What is wrong.
        reason: String,
    },

    // ---- Controllers ---------------------------------------------------------------------------
    /// A parameter name the controller form does not have.
    #[error("controller {kind} has no parameter '{name}'; its parameters are {expected}")]
    UnknownParameter {
        /// The controller form.
        kind: String,
        /// The unknown name.
        name: String,
        /// The names it does have.
        expected: String,
    },

    /// A parameter the controller form needs was not given.
    #[error("controller {kind} needs parameter '{name}'; give all of {expected}")]
    MissingParameter {
        /// The controller form.
        kind: String,
        /// The missing name.
        name: String,
        /// All names it needs.
        expected: String,
    },

    /// The same parameter was given twice.
    #[error("controller parameter '{name}' is given twice; give it once")]
    DuplicateParameter {
        /// The repeated name.
        name: String,
    },

    /// A controller form name that servolab does not know.
    #[error("unknown controller form '{name}'; use one of p, pi, lead, pd, pid, pidlead")]
    UnknownControllerKind {
        /// The rejected name.
        name: String,
    },

    // ---- Identification data -------------------------------------------------------------
    /// An experiment or data set that fails validation.
    #[error("experiment '{experiment}': {variable}{} {reason}", sample.map(|s| format!(" at sample {s}")).unwrap_or_default())]
    InvalidData {
        /// The experiment (or "the data set").
        experiment: String,
        /// The offending variable.
        variable: String,
        /// The offending sample, if one.
        sample: Option<usize>,
        /// What is wrong and what to do.
        reason: String,
    },

    /// An experiment asked for by name is not in the set.
    #[error("there is no experiment '{name}'; the data has: {available}")]
    MissingExperiment {
        /// The requested name.
        name: String,
        /// The names there are.
        available: String,
    },

    // ---- System identification -----------------------------------------------------------------
    /// The regression matrix has (numerically) dependent columns, so the estimate is not unique.
    #[error(
        "the ARX regression for {model} on {data} is rank-deficient (condition number \
         {condition_number:.3e}): {columns} are linearly dependent. {hint}"
    )]
    RankDeficientRegression {
        /// The model structure, e.g. "arx3 (order 3, free)".
        model: String,
        /// The estimation data, e.g. "binary (samples 0..501)".
        data: String,
        /// The dependent columns, e.g. "u(k-1), u(k-2)".
        columns: String,
        /// Largest over smallest singular value of the column-scaled regression (infinite for an
        /// identically zero column).
        condition_number: f64,
        /// What the user can do.
        hint: String,
    },

    /// Too few regression rows for the number of parameters.
    #[error(
        "{model} has {parameters} parameters but {data} gives only {rows} regression rows; at \
         least {needed} are needed: use a lower order or more samples"
    )]
    TooFewSamples {
        /// The model structure.
        model: String,
        /// The estimation data.
        data: String,
        /// Parameters to estimate.
        parameters: usize,
        /// Regression rows available.
        rows: usize,
        /// Rows required.
        needed: usize,
    },

    /// A model structure that cannot be estimated (order 0, absurdly large, bad delay).
    #[error("invalid model structure: {reason}")]
    InvalidModelStructure {
        /// What is wrong and what to do.
        reason: String,
    },

    /// A model asked for by label is not in the identification's table.
    #[error("there is no model '{label}' in the table; the table has: {available}")]
    UnknownModel {
        /// The requested label.
        label: String,
        /// The labels there are.
        available: String,
    },

    // ---- Files ---------------------------------------------------------------------------------
    /// Reading or writing a file failed.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's message.
        message: String,
    },

    /// Something is wrong with the contents of a named file.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong with it.
        source: Box<Error>,
    },

    /// An output file exists and replacing it was not asked for.
    #[error("{} exists; servolab will not overwrite it unless told to replace it", path.display())]
    OutputExists {
        /// The file.
        path: std::path::PathBuf,
    },

    /// Another run is writing into the same output folder.
    #[error(
        "another servolab run is writing into {} (it holds {}); wait for it to finish, or \
         choose another output folder",
        target.display(), lock.display()
    )]
    OutputLocked {
        /// The output folder.
        target: std::path::PathBuf,
        /// The lock file beside it.
        lock: std::path::PathBuf,
    },

    /// An output's place in the folder is taken by something servolab must not replace.
    #[error("{} {reason}; nothing was written", path.display())]
    OutputConflict {
        /// The place.
        path: std::path::PathBuf,
        /// What is in the way and what to do.
        reason: String,
    },

    /// A text value (a name, initials) that is not accepted.
    #[error("{name} '{value}' is not accepted: {expected}")]
    InvalidText {
        /// What the value is for.
        name: String,
        /// The value.
        value: String,
        /// What is accepted.
        expected: String,
    },

    /// A count (candidates, points, orders, samples) above the limit servolab works within.
    #[error(
        "{name} = {value} is over the limit of {limit}{}; give at most {limit}",
        memory_note(*bytes_per_item, *limit)
    )]
    TooMany {
        /// What is counted (the option's name).
        name: String,
        /// The count asked for.
        value: u64,
        /// The largest count accepted.
        limit: u64,
        /// The memory one item needs, bytes (0 when memory is not what limits it).
        bytes_per_item: u64,
    },

    /// A file of another kind was given (e.g. a design file where a model file is needed).
    #[error("expected a {expected} file but found {found}; check which file you passed")]
    WrongFileKind {
        /// The expected `format`.
        expected: String,
        /// What the file says it is.
        found: String,
    },

    /// A file that cannot be parsed.
    #[error("malformed {kind}: {reason}")]
    MalformedFile {
        /// What kind of file.
        kind: String,
        /// Why it cannot be read.
        reason: String,
    },

    // ---- MAT-files and CSV data files ----------------------------------------------------------
    /// A file that is not a MAT Level-5 file at all (no endian indicator in its header).
    #[error(
        "not a MAT Level-5 file: {reason}; servolab reads MAT-files saved by MATLAB or Octave \
         with save -v7 or -v6, or by scipy.io.savemat (format 5)"
    )]
    NotMatLevel5 {
        /// What the header lacks.
        reason: String,
    },

    /// A MATLAB v7.3 MAT-file (HDF5 inside).
    #[error(
        "this is a MATLAB v7.3 MAT-file (HDF5), which servolab does not read; re-save it as a \
         Level-5 MAT-file: in MATLAB load it and run save('data.mat', '-v7') (or '-v6')"
    )]
    MatVersion73,

    /// A MAT Level-5 file whose structure is broken (truncated or corrupt).
    #[error(
        "malformed MAT-file at byte {offset}: {reason}; the file is truncated or damaged: copy \
         it again or re-save it from MATLAB or Octave"
    )]
    MalformedMat {
        /// Byte offset in the file (of the variable's element, for compressed variables).
        offset: usize,
        /// What is wrong.
        reason: String,
    },

    /// A declared or decompressed size above the reader's cap.
    #[error(
        "{what} needs {size} bytes, over the cap of {limit} bytes; the file is corrupt or far \
         larger than identification data (raise the limit with mat::ReadLimits if it is real)"
    )]
    MatLimitExceeded {
        /// What would have been allocated.
        what: String,
        /// The size it needs, bytes.
        size: u64,
        /// The cap, bytes.
        limit: u64,
    },

    /// Identification variables missing from a data file.
    #[error(
        "the data file has no variable {}{}; identification data needs T (or a time vector) and \
         the input and output of one to three of the seed's experiments (ub yb binary, un yn \
         normal, us ys step; kb tb, … optional). The file has: {available}. If your names \
         differ, map them to the seed's with a variable map (ub=u1, yb=y1, …)",
        names.join(", "),
        mapped.as_ref().map_or(String::new(), |m| format!(" (with the map {m})"))
    )]
    MissingVariable {
        /// The missing names.
        names: Vec<String>,
        /// The usable variables the file does have.
        available: String,
        /// The variable map in use, in words (`None`: the seed's names).
        mapped: Option<String>,
    },

    /// A variable map (seed name → the file's name) that cannot be used.
    #[error("variable map: {reason}")]
    InvalidVariableMap {
        /// What is wrong and what to do.
        reason: String,
    },

    /// A variable that is there but cannot be used for what it is needed for.
    #[error("variable '{name}' {reason}")]
    UnusableVariable {
        /// The variable.
        name: String,
        /// What is wrong and what is needed.
        reason: String,
    },

    /// An experiment the MAT writer has no variable names for.
    #[error(
        "cannot write experiment '{name}' to a MAT-file: its variables are named by the \
         experiment (binary: kb tb ub yb; normal: kn tn un yn; step: ks ts us ys), so it must be \
         called binary, normal or step; rename it in the CSV's experiment column (the data has: \
         {available})"
    )]
    MatExperimentName {
        /// The experiment.
        name: String,
        /// The experiments of the set.
        available: String,
    },

    /// A variable the MAT writer cannot write.
    #[error("cannot write variable '{name}' to a MAT-file: {reason}")]
    InvalidMatVariable {
        /// The variable.
        name: String,
        /// Why.
        reason: String,
    },

    /// A CSV data file that cannot be read.
    #[error("CSV line {line}: {reason}")]
    MalformedCsv {
        /// 1-based line number.
        line: u64,
        /// What is wrong and what to do.
        reason: String,
    },

    /// A data file that is neither a MAT-file nor CSV.
    #[error(
        "{} is neither a MAT-file nor CSV text ({reason}); give a .mat file or a .csv file in \
         servolab's long format (see `servolab data --help`)",
        path.display()
    )]
    UnknownDataFormat {
        /// The file.
        path: std::path::PathBuf,
        /// What was seen.
        reason: String,
    },

    /// A configuration value that is not acceptable.
    #[error("invalid configuration {key}: {reason}")]
    InvalidConfig {
        /// The key, as in the TOML file.
        key: String,
        /// What is wrong and what to write instead.
        reason: String,
    },

    // ---- Simulation ----------------------------------------------------------------------------
    /// Invalid options for a closed-loop run.
    #[error("invalid loop option: {reason}")]
    InvalidLoopOptions {
        /// What is wrong.
        reason: String,
    },

    // ---- Virtual rig (lab) ---------------------------------------------------------------------
    /// A rig parameter outside its valid range.
    #[error(
        "rig parameter {name} = {value} is invalid: it must be {expected}; fix it in the rig file"
    )]
    InvalidRigParameter {
        /// The key, as in the rig file (`motor.inertia_kg_m2`).
        name: String,
        /// The rejected value.
        value: f64,
        /// What is accepted.
        expected: String,
    },

    // ---- Controller design -------------------------------------------------------------------
    /// Candidate parameters for the batch evaluator that do not form whole rows.
    #[error("invalid candidates: {reason}")]
    InvalidCandidates {
        /// What is wrong.
        reason: String,
    },

    /// A search box with a bound that is not finite or a minimum above its maximum.
    #[error(
        "invalid bounds for {parameter}: [{}, {}]; give finite bounds with min ≤ max",
        compact(*min), compact(*max)
    )]
    InvalidBounds {
        /// The parameter.
        parameter: String,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
    },

    /// A design request that cannot be met or is not meaningful.
    #[error("cannot design a {kind} controller: {reason}")]
    DesignFailed {
        /// The controller form.
        kind: String,
        /// Why, and what to change.
        reason: String,
    },

    /// A starting design whose closed loop is unstable.
    #[error(
        "the starting design {controller} gives an unstable closed loop (largest pole magnitude \
         {spectral_radius:.4}); start from a stable design, e.g. the analytic one"
    )]
    UnstableStart {
        /// The design, as text.
        controller: String,
        /// Its largest closed-loop pole magnitude.
        spectral_radius: f64,
    },

    /// No candidate of a search met the constraints.
    #[error("no {kind} design in the search box meets the constraints ({constraints}); {advice}")]
    NoFeasibleDesign {
        /// The controller form.
        kind: String,
        /// The constraints, as text.
        constraints: String,
        /// What to try.
        advice: String,
    },

    // ---- State-space design ------------------------------------------------------------------
    /// A state-space design request that cannot be carried out.
    #[error("cannot do the state-space design: {reason}")]
    StateSpaceDesign {
        /// What is wrong and what to change.
        reason: String,
    },

    /// Placement refused: a mode cannot be moved (controllability) or seen (observability).
    #[error(
        "the {matrix} matrix has rank {rank} < {order}: the mode at z = {mode} is {property}, so \
         no gain can move it; {advice}"
    )]
    RankDeficient {
        /// "controllability" or "observability".
        matrix: String,
        /// The numerical rank.
        rank: usize,
        /// The state dimension.
        order: usize,
        /// The offending eigenvalue of Φ, as text.
        mode: String,
        /// "unreachable" or "unobservable".
        property: String,
        /// What to do.
        advice: String,
    },
}

/// A number as an error message shows it: shortest round-trip digits for ordinary magnitudes,
/// three significant digits in exponent form for absurd ones (`1e308` is not printed as 309
/// digits).
///
/// ```
/// use servolab::error::compact;
/// assert_eq!(compact(0.04), "0.04");
/// assert_eq!(compact(1e308), "1.000e308");
/// assert_eq!(compact(-1e-300), "-1.000e-300");
/// assert_eq!(compact(f64::NAN), "NaN");
/// ```
pub fn compact(value: f64) -> String {
    let magnitude = value.abs();
    if !value.is_finite() || value == 0.0 || (1e-6..1e12).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:.3e}")
    }
}

fn memory_note(bytes_per_item: u64, limit: u64) -> String {
    if bytes_per_item == 0 {
        return String::new();
    }
    let bytes = bytes_per_item.saturating_mul(limit) as f64;
    let (value, unit) = if bytes >= 1e9 {
        (bytes / 1e9, "GB")
    } else {
        (bytes / 1e6, "MB")
    };
    format!(" (about {bytes_per_item} bytes each, {value:.0} {unit} at the limit)")
}

impl Error {
    /// Builds [`Error::NonFinite`] for the first non-finite value of `values`, if any.
    pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<()> {
        // The common case in branch-free blocks, which vectorize (a search checks millions of
        // candidate parameters); only a failing slice is searched for its first bad value.
        let finite = values
            .chunks(256)
            .all(|block| block.iter().fold(true, |ok, v| ok & v.is_finite()));
        if finite {
            return Ok(());
        }
        match values.iter().find(|v| !v.is_finite()) {
            Some(&value) => Err(Error::NonFinite {
                what: what.to_string(),
                value,
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blockwise pass finds a bad value wherever it sits, and reports the first one.
    #[test]
    fn check_finite_reports_the_first_bad_value() {
        let mut values = vec![1.5; 1000];
        assert!(Error::check_finite("x", &values).is_ok());
        assert!(Error::check_finite("x", &[]).is_ok());
        values[999] = f64::NEG_INFINITY;
        values[700] = f64::INFINITY;
        match Error::check_finite("x", &values) {
            Err(Error::NonFinite { value, .. }) => assert_eq!(value, f64::INFINITY),
            other => panic!("{other:?}"),
        }
        values[255] = f64::NAN;
        match Error::check_finite("x", &values) {
            Err(Error::NonFinite { value, .. }) => assert!(value.is_nan()),
            other => panic!("{other:?}"),
        }
    }
}
