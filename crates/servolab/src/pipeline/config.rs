//! The configuration of `servolab run`: every option, with defaults, from TOML.
//!
//! Every key is optional; unknown keys are errors (a typo must not be silently ignored).
//! [`EXAMPLE_CONFIG`] is the commented example that `servolab config init` writes and that the
//! repository keeps as `servolab.example.toml`; tests check that it parses to the defaults and
//! that the committed file is the same text, so none of the three can drift apart.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::controller::ControllerKind;
use crate::data::{ExperimentSet, VariableMap};
use crate::design::tune::{Constraints, Robustness};
use crate::error::{Error, Result};
use crate::lab::ensemble::EnsembleSpec;
use crate::trajectory::TrajectorySpec;

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Output folder (relative paths are taken from the working directory).
    pub output_dir: PathBuf,
    /// Lower-case initials for the controller files: `<initials><type>.m`.
    pub initials: String,
    /// Where the identification data comes from.
    pub data: DataConfig,
    /// Identification and order selection.
    pub identify: IdentifyConfig,
    /// The reference trajectory (the brief's reference by default), sampled at the data's
    /// sample time; either key may be left out (the brief's is used).
    #[serde(deserialize_with = "trajectory_section")]
    pub trajectory: TrajectorySpec,
    /// Controller design.
    pub design: DesignConfig,
    /// Evaluation on the virtual rig.
    pub lab: LabConfig,
    /// Part II, the state-space designs.
    pub statespace: StateSpaceConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            output_dir: PathBuf::from("servolab-out"),
            initials: "sl".into(),
            data: DataConfig::default(),
            identify: IdentifyConfig::default(),
            trajectory: TrajectorySpec::brief(),
            design: DesignConfig::default(),
            lab: LabConfig::default(),
            statespace: StateSpaceConfig::default(),
        }
    }
}

/// Where the data comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DataConfig {
    /// The user's own data (MAT or CSV). Without it, the virtual rig runs the experiments.
    pub file: Option<PathBuf>,
    /// Seed of the rig's experiment signals (and of its variation).
    pub seed: u64,
    /// Perturb the rig's parameters by up to ± this fraction (0 … 0.5).
    pub vary: f64,
    /// A rig file (TOML) overriding the default rig's parameters.
    pub rig: Option<PathBuf>,
    /// A MAT-file's own names for the seed's variables (`[data.variables]`, e.g. `ub = "u1"`;
    /// [`crate::data::variables`]). Empty: the seed's names.
    pub variables: VariableMap,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            file: None,
            seed: 0,
            vary: 0.0,
            rig: None,
            variables: VariableMap::default(),
        }
    }
}

impl DataConfig {
    /// Checks `[data.variables]` ([`VariableMap::new`]'s rules), naming the table in the error.
    pub fn check_variables(&self) -> Result<()> {
        self.variables
            .clone()
            .validated()
            .map(|_| ())
            .map_err(|e| Error::InvalidConfig {
                key: "data.variables".into(),
                reason: e.to_string(),
            })
    }
}

/// Identification options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifyConfig {
    /// Lowest model order.
    pub min_order: usize,
    /// Highest model order.
    pub max_order: usize,
    /// The experiment the models are fitted on (the others validate them).
    pub estimation: String,
    /// Tolerance of the recommendation rule, fit points.
    pub tolerance_pct: f64,
    /// Use this model instead of the recommended one (a label of the table, e.g. `arx4i`).
    pub choose: Option<String>,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        IdentifyConfig {
            min_order: 1,
            max_order: 6,
            estimation: "binary".into(),
            tolerance_pct: 2.0,
            choose: None,
        }
    }
}

impl IdentifyConfig {
    /// Checks that the estimation experiment is in `set`; the error names the key to set and
    /// the experiments there are (a CSV file's own experiment names, say).
    ///
    /// ```
    /// use servolab::data::{Experiment, ExperimentSet};
    /// use servolab::pipeline::config::IdentifyConfig;
    /// let k: Vec<f64> = (0..20).map(f64::from).collect();
    /// let t: Vec<f64> = k.iter().map(|k| k * 0.04).collect();
    /// let e = Experiment::new("run1", k, t, vec![1.0; 20], vec![0.0; 20], 0.04).unwrap();
    /// let set = ExperimentSet::new(0.04, vec![e]).unwrap();
    /// let err = IdentifyConfig::default().check_estimation(&set).unwrap_err().to_string();
    /// assert!(err.contains("estimation = \"run1\""), "{err}");
    /// ```
    pub fn check_estimation(&self, set: &ExperimentSet) -> Result<()> {
        if set.get(&self.estimation).is_some() {
            return Ok(());
        }
        let names: Vec<&str> = set.experiments().iter().map(|e| e.name()).collect();
        Err(Error::InvalidConfig {
            key: "identify.estimation".into(),
            reason: format!(
                "'{}' is not an experiment of the data (it has: {}); name the experiment to fit \
                 on in the configuration's [identify] table, e.g. estimation = \"{}\"",
                self.estimation,
                names.join(", "),
                names[0]
            ),
        })
    }
}

/// Design options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignConfig {
    /// The forms designed by pole placement (P and PI are the brief's counter-examples).
    pub forms: Vec<ControllerKind>,
    /// The forms also tuned automatically.
    pub tuned_forms: Vec<ControllerKind>,
    /// Damping ratio ζ of the pole-placement target.
    pub damping_ratio: f64,
    /// Natural frequency ωn of the target, rad/s; default: the reference's suggested ωn.
    pub natural_frequency_rad_s: Option<f64>,
    /// Candidates of each tuner's global stage (default 2¹⁶: with the warm starts from the
    /// smaller forms the run reaches the designs of 2²⁰ in a fraction of the time).
    pub candidates: usize,
    /// Seed of the tuners' sampling.
    pub seed: u64,
    /// Worst case or mean over the model set.
    pub robustness: Robustness,
    /// Which identified models the tuners must satisfy.
    pub model_set: ModelSetChoice,
    /// The tuners' constraints.
    pub constraints: Constraints,
    /// The command limit in the loop, ± volts.
    pub command_limit_v: f64,
    /// The tuners' objective counts per count of error that a load step of the identified
    /// Coulomb size leaves at the end of the hold ([`crate::design::tune::Score::objective`]).
    pub hold_error_weight: f64,
}

impl Default for DesignConfig {
    fn default() -> Self {
        DesignConfig {
            forms: ControllerKind::ALL.to_vec(),
            tuned_forms: vec![
                ControllerKind::Lead,
                ControllerKind::Pd,
                ControllerKind::Pid,
                ControllerKind::PidLead,
            ],
            damping_ratio: 0.7,
            natural_frequency_rad_s: None,
            candidates: 1 << 16,
            seed: 6,
            robustness: Robustness::WorstCase,
            model_set: ModelSetChoice::Validated,
            constraints: Constraints::default(),
            command_limit_v: crate::brief::COMMAND_LIMIT_V,
            hold_error_weight: crate::design::tune::DEFAULT_HOLD_ERROR_WEIGHT,
        }
    }
}

/// The model set the tuners design for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelSetChoice {
    /// Only the chosen model.
    Chosen,
    /// The chosen model and every other identified model that passes validation: physically
    /// sensible and within the recommendation's tolerance (at most four in all).
    Validated,
}

/// Evaluation on the virtual rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LabConfig {
    /// Whether to evaluate the designs on the rig.
    pub evaluate: LabEvaluation,
    /// Travel limit of the bumpers, ± counts.
    pub travel_limit_counts: f64,
    /// The rigs besides the lab rig that the submitted design of each form is chosen on
    /// (`[lab.ensemble]`, [`crate::lab::ensemble`]).
    pub ensemble: EnsembleSpec,
}

impl Default for LabConfig {
    fn default() -> Self {
        LabConfig {
            evaluate: LabEvaluation::Auto,
            travel_limit_counts: crate::brief::TRAVEL_LIMIT_COUNTS,
            ensemble: EnsembleSpec::default(),
        }
    }
}

/// The most varied rigs `[lab.ensemble] count` accepts.
pub const MAX_ENSEMBLE_RIGS: usize = 64;

impl LabConfig {
    /// Checks the bumpers' travel and the ensemble's count and variation.
    fn check(&self) -> Result<()> {
        let bad = |name: &str, value: f64, expected: &str| {
            Err(Error::OutOfRange {
                name: name.into(),
                value,
                expected: expected.into(),
            })
        };
        if !(self.travel_limit_counts.is_finite() && self.travel_limit_counts > 0.0) {
            return bad(
                "lab.travel_limit_counts",
                self.travel_limit_counts,
                "a finite number of counts above 0",
            );
        }
        let e = &self.ensemble;
        if !(0.0..=crate::lab::rig::MAX_VARIATION).contains(&e.variation_fraction) {
            return bad(
                "lab.ensemble.variation_fraction",
                e.variation_fraction,
                "a fraction from 0 to 0.5",
            );
        }
        if e.count > MAX_ENSEMBLE_RIGS {
            return bad(
                "lab.ensemble.count",
                e.count as f64,
                "at most 64 varied rigs (each adds one rig run per lab design)",
            );
        }
        Ok(())
    }
}

/// When the designs are evaluated on the virtual rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LabEvaluation {
    /// On the rig that produced the data, when the rig produced it; skipped for the user's own
    /// data (servolab does not know the user's hardware).
    Auto,
    /// Always; with the user's own data this is a *generic* rig (the default one, or
    /// `data.rig`), and every lab figure is labelled so.
    Always,
    /// Never.
    Never,
}

/// A Part II design ([`crate::pipeline::state_space`]): the name of its `[statespace] designs`
/// entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateSpaceDesign {
    /// Pole placement, the reference through N̄ (`<initials>ss.m`).
    Nbar,
    /// Pole placement with trajectory and friction feed-forward (`<initials>sst.m`).
    Feedforward,
    /// As `feedforward`, with integral action (`<initials>ssit.m`).
    Integral,
    /// LQR by Bryson's rule with trajectory and friction feed-forward (`<initials>ssqt.m`).
    Lqr,
}

/// Part II, the state-space designs (`[statespace]`; what each key does:
/// [`crate::pipeline::state_space`]). Every key is optional; the defaults are those of
/// [`EXAMPLE_CONFIG`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StateSpaceConfig {
    /// The designs to make, each once (default: all four, in the order of [`StateSpaceDesign`]).
    pub designs: Vec<StateSpaceDesign>,
    /// ζ of the dominant closed-loop pair; default `design.damping_ratio` (Part I's target).
    pub damping_ratio: Option<f64>,
    /// ωn of the dominant pair, rad/s; default Part I's target ωn.
    pub natural_frequency_rad_s: Option<f64>,
    /// The beam-mode pair keeps its identified frequency with its damping raised to at least
    /// this (default 0.1).
    pub mode_damping_ratio: f64,
    /// A model without a mode: every pole beyond the dominant pair at s = −this × ωn (default 3).
    pub extra_pole_factor: f64,
    /// The integrator's pole at s = −this × ωn (default 1).
    pub integrator_pole_factor: f64,
    /// Bryson's largest position error, counts (default 50).
    pub bryson_position_counts: f64,
    /// Bryson's largest velocity, counts/s; default the reference's peak velocity.
    pub bryson_velocity_counts_per_s: Option<f64>,
    /// Bryson's largest beam-mode deflection, counts, and that times ωr of its rate (default 20).
    pub bryson_mode_counts: f64,
    /// Bryson's largest command, volts; default `design.command_limit_v`.
    pub bryson_command_v: Option<f64>,
    /// The Kalman filter's input disturbance (entering through Γ), standard deviation in volts
    /// (default 0.15, about the brush friction).
    pub kalman_input_noise_v: f64,
    /// The Kalman filter's measurement noise: the encoder's quantization step, counts; the
    /// variance is step²/12 (default 1).
    pub kalman_quantization_counts: f64,
}

impl Default for StateSpaceConfig {
    fn default() -> Self {
        use super::state_space as ss;
        StateSpaceConfig {
            designs: vec![
                StateSpaceDesign::Nbar,
                StateSpaceDesign::Feedforward,
                StateSpaceDesign::Integral,
                StateSpaceDesign::Lqr,
            ],
            damping_ratio: None,
            natural_frequency_rad_s: None,
            mode_damping_ratio: ss::MODE_DAMPING,
            extra_pole_factor: ss::EXTRA_POLE_FACTOR,
            integrator_pole_factor: ss::INTEGRATOR_POLE_FACTOR,
            bryson_position_counts: ss::BRYSON_POSITION_COUNTS,
            bryson_velocity_counts_per_s: None,
            bryson_mode_counts: ss::BRYSON_MODE_COUNTS,
            bryson_command_v: None,
            kalman_input_noise_v: ss::KALMAN_INPUT_NOISE_V,
            kalman_quantization_counts: ss::KALMAN_QUANTIZATION_COUNTS,
        }
    }
}

impl StateSpaceConfig {
    /// The Kalman filter's noise from the two keys.
    pub fn kalman_noise(&self) -> crate::statespace::riccati::KalmanNoise {
        crate::statespace::riccati::KalmanNoise {
            process_variance_v2: self.kalman_input_noise_v.powi(2),
            measurement_variance_counts2: self.kalman_quantization_counts.powi(2) / 12.0,
        }
    }

    /// Checks every key: positive finite numbers, ζ in (0, 1), each design listed once.
    ///
    /// ```
    /// use servolab::pipeline::config::RunConfig;
    /// let e = RunConfig::from_toml_str("[statespace]\nbryson_position_counts = 0").unwrap_err();
    /// assert!(e.to_string().contains("statespace.bryson_position_counts"), "{e}");
    /// ```
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("extra_pole_factor", Some(self.extra_pole_factor)),
            ("integrator_pole_factor", Some(self.integrator_pole_factor)),
            ("natural_frequency_rad_s", self.natural_frequency_rad_s),
            ("bryson_position_counts", Some(self.bryson_position_counts)),
            (
                "bryson_velocity_counts_per_s",
                self.bryson_velocity_counts_per_s,
            ),
            ("bryson_mode_counts", Some(self.bryson_mode_counts)),
            ("bryson_command_v", self.bryson_command_v),
            ("kalman_input_noise_v", Some(self.kalman_input_noise_v)),
            (
                "kalman_quantization_counts",
                Some(self.kalman_quantization_counts),
            ),
        ];
        for (key, value) in positive {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return Err(Error::OutOfRange {
                    name: format!("statespace.{key}"),
                    value: v,
                    expected: "a finite number above 0 (or leave the key out for its default)"
                        .into(),
                });
            }
        }
        for (key, value) in [
            ("damping_ratio", self.damping_ratio),
            ("mode_damping_ratio", Some(self.mode_damping_ratio)),
        ] {
            if let Some(z) = value
                && !(z > 0.0 && z < 1.0)
            {
                return Err(Error::OutOfRange {
                    name: format!("statespace.{key}"),
                    value: z,
                    expected: "0 < ζ < 1".into(),
                });
            }
        }
        let twice = self
            .designs
            .iter()
            .enumerate()
            .find(|(i, d)| self.designs[..*i].contains(d));
        if let Some((_, d)) = twice {
            return Err(Error::InvalidConfig {
                key: "statespace.designs".into(),
                reason: format!(
                    "lists {} twice; name each design once (nbar, feedforward, integral, lqr), \
                     or [] for no Part II designs",
                    serde_json::to_string(d).unwrap_or_default()
                ),
            });
        }
        Ok(())
    }
}

/// The `[trajectory]` section: every key optional; `sample_time_s`, which earlier versions
/// accepted, is refused with the reason (the reference is sampled on the loop's time base).
fn trajectory_section<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> std::result::Result<TrajectorySpec, D::Error> {
    use serde::de::Error as _;
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Section {
        start_counts: Option<f64>,
        segments: Option<Vec<crate::trajectory::Segment>>,
        sample_time_s: Option<toml::Value>,
    }
    let section = Section::deserialize(deserializer)?;
    if section.sample_time_s.is_some() {
        return Err(D::Error::custom(
            "[trajectory] sample_time_s is not an option: the reference is sampled at the \
             data's sample time (the T of the data file), so the designs, the prediction and \
             the rig run on one time base; remove the key",
        ));
    }
    let brief = TrajectorySpec::brief();
    Ok(TrajectorySpec {
        start_counts: section.start_counts.unwrap_or(brief.start_counts),
        segments: section.segments.unwrap_or(brief.segments),
    })
}

impl RunConfig {
    /// Parses a TOML configuration, refusing unknown keys.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let config: RunConfig = toml::from_str(text).map_err(|e| Error::MalformedFile {
            kind: "run configuration (TOML)".into(),
            reason: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads a TOML configuration file. Relative paths inside it (data, rig, output folder) are
    /// taken relative to the file's folder.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut config = Self::from_toml_str(&text).map_err(|e| match e {
            Error::MalformedFile { kind, reason } => Error::MalformedFile {
                kind: format!("{kind} {}", path.display()),
                reason,
            },
            other => other,
        })?;
        let base = path.parent().unwrap_or(Path::new(""));
        let rebase = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        rebase(&mut config.output_dir);
        if let Some(p) = config.data.file.as_mut() {
            rebase(p);
        }
        if let Some(p) = config.data.rig.as_mut() {
            rebase(p);
        }
        Ok(config)
    }

    /// Checks values serde cannot: ranges, non-empty lists, initials.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: f64, expected: &str| {
            Err(Error::OutOfRange {
                name: name.into(),
                value,
                expected: expected.into(),
            })
        };
        if self.initials.is_empty() || !self.initials.chars().all(|c| c.is_ascii_lowercase()) {
            return Err(Error::InvalidConfig {
                key: "initials".into(),
                reason: format!(
                    "'{}' must be one or more lower-case letters, e.g. \"gps\"",
                    self.initials
                ),
            });
        }
        if !(0.0..=0.5).contains(&self.data.vary) {
            return bad("data.vary", self.data.vary, "a fraction from 0 to 0.5");
        }
        self.data.check_variables()?;
        let id = &self.identify;
        if id.min_order == 0 || id.min_order > id.max_order || id.max_order > 20 {
            return Err(Error::InvalidConfig {
                key: "identify.min_order / identify.max_order".into(),
                reason: format!(
                    "{}..{} is not a valid order range; use 1 ≤ min_order ≤ max_order ≤ 20",
                    id.min_order, id.max_order
                ),
            });
        }
        if !(id.tolerance_pct.is_finite() && id.tolerance_pct >= 0.0) {
            return bad(
                "identify.tolerance_pct",
                id.tolerance_pct,
                "a finite number of fit points ≥ 0",
            );
        }
        let d = &self.design;
        if d.forms.is_empty() {
            return Err(Error::InvalidConfig {
                key: "design.forms".into(),
                reason: "is empty; list at least one form (p, pi, lead, pd, pid, pidlead)".into(),
            });
        }
        if !(d.damping_ratio > 0.0 && d.damping_ratio < 1.0) {
            return bad("design.damping_ratio", d.damping_ratio, "0 < ζ < 1");
        }
        if let Some(w) = d.natural_frequency_rad_s
            && !(w.is_finite() && w > 0.0)
        {
            return bad(
                "design.natural_frequency_rad_s",
                w,
                "a finite frequency above 0 rad/s",
            );
        }
        if d.candidates == 0 {
            return bad("design.candidates", 0.0, "at least 1");
        }
        crate::design::tune::check_candidates(d.candidates).map_err(|e| Error::InvalidConfig {
            key: "design.candidates".into(),
            reason: e.to_string(),
        })?;
        if !(d.command_limit_v.is_finite() && d.command_limit_v > 0.0) {
            return bad(
                "design.command_limit_v",
                d.command_limit_v,
                "a finite voltage above 0",
            );
        }
        self.lab.check()?;
        self.statespace.validate()
    }
}

/// The commented example configuration (`servolab config init` writes it).
pub const EXAMPLE_CONFIG: &str = r#"# servolab run configuration. Every key is optional: the values below are the defaults.
# Unknown keys are errors. Relative paths are taken from this file's folder.

output_dir = "servolab-out"   # where report.html, summary.json and the files go
initials = "sl"               # controller files are <initials><type>.m (lower case)

[data]
# file = "data.mat"           # your own data (MAT-file or servolab CSV); without it the
                              # virtual rig runs the identification experiments
seed = 0                      # seed of the rig's experiment signals and variation
vary = 0.0                    # perturb the rig's parameters by up to ± this fraction (0 … 0.5)
# rig = "rig.toml"            # override the default rig (see `servolab lab rig`)
# [data.variables]            # a MAT-file's own names for the seed's variables, e.g. the
# ub = "u1"                   # binary experiment's input and output in u1 and y1; unnamed
# yb = "y1"                   # ones keep the seed's names (T kb kn ks tb tn ts ub … ys)

[identify]
min_order = 1                 # ARX orders tried, free and with the integrator imposed,
max_order = 6                 # each refined by output error
estimation = "binary"         # experiment the models are fitted on; the others validate
tolerance_pct = 2.0           # recommendation: lowest sensible order within this many fit
                              # points of the best sensible model
# choose = "arx4i"            # use this model instead of the recommended one

[trajectory]                  # the brief's reference: three cubic moves and a hold
start_counts = 0.0            # sampled at the data's sample time (T of the data file)
segments = [
  { kind = "move", to_counts = 1000.0, duration_s = 1.0 },
  { kind = "move", to_counts = -1000.0, duration_s = 2.0 },
  { kind = "move", to_counts = 0.0, duration_s = 1.0 },
  { kind = "hold", duration_s = 1.0 },
]

[design]
forms = ["p", "pi", "lead", "pd", "pid", "pidlead"]  # pole placement for each
tuned_forms = ["lead", "pd", "pid", "pidlead"]       # also tuned automatically
damping_ratio = 0.7           # ζ of the pole-placement target
# natural_frequency_rad_s = 12.0  # ωn of the target; default: the reference's suggested ωn
candidates = 65536            # global-stage candidates per tuned form (Sobol points); the
                              # smaller forms' tuned designs are refined too (warm starts)
seed = 6                      # seed of the tuners' sampling
robustness = "worst_case"     # or "mean": over the model set
model_set = "validated"       # or "chosen": which identified models the tuners must satisfy
command_limit_v = 4.0         # the loop's command limit, ± V
hold_error_weight = 1.0       # objective counts per count of error a Coulomb-sized load step
                              # leaves at the end of the hold (0: tracking RMS alone)

[design.constraints]
max_peak_command_v = 4.0      # peak unclipped command
min_gain_margin_db = 6.0
min_phase_margin_deg = 30.0   # Ms ≤ 2 alone implies PM ≥ 29° at every crossover
max_chatter_v = 0.05          # RMS of the command's second difference / 4
max_sensitivity_peak = 2.0    # Ms = max |1/(1 + DG)| on the frequency grid (6 dB)
max_complementary_sensitivity_peak = 2.0  # Mt = max |DG/(1 + DG)|
max_noise_command_v = 0.05    # RMS command from ±½-count encoder quantization

[lab]
evaluate = "auto"             # "auto": on the rig that made the data (skipped for your own
                              # data); "always": also with your data, on a generic rig,
                              # labelled so; "never"
travel_limit_counts = 1500.0  # the bumpers, ± counts from the start

[lab.ensemble]                # the submitted design of each form is the one with the lowest
                              # worst-case RMS over the lab rig and these varied rigs, among
                              # those meeting every design constraint (on every rig: ≤ 5 %
                              # saturated, off the bumpers)
count = 4                     # varied rigs besides the lab rig (0: the lab rig alone)
variation_fraction = 0.2      # each physical parameter varied by up to ± this fraction
first_seed = 1000             # seeds of the varied rigs: first_seed, first_seed + 1, …

[statespace]                  # Part II: state-space designs on the chosen model
designs = ["nbar", "feedforward", "integral", "lqr"]  # pole placement with N̄; with
                              # trajectory and friction feed-forward; that with integral
                              # action; LQR (Bryson's rule) with feed-forward
# damping_ratio = 0.7         # ζ of the dominant pair; default: [design] damping_ratio
# natural_frequency_rad_s = 10.0  # its ωn; default: Part I's target ωn
mode_damping_ratio = 0.1      # the beam-mode pair keeps its frequency, ζ raised to this
extra_pole_factor = 3.0       # no mode: the other poles at s = −3 ωn
integrator_pole_factor = 1.0  # integral action's pole at s = −1 ωn
bryson_position_counts = 50.0 # LQR, Bryson's rule: largest position error
# bryson_velocity_counts_per_s = 1500.0  # largest velocity; default: the reference's peak
bryson_mode_counts = 20.0     # largest beam-mode deflection (its rate: this × ωr)
# bryson_command_v = 4.0      # largest command; default: [design] command_limit_v
kalman_input_noise_v = 0.15   # Kalman filter: input disturbance through Γ, standard deviation
kalman_quantization_counts = 1.0  # measurement noise: the encoder step (variance step²/12)
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_is_the_defaults() {
        let parsed = RunConfig::from_toml_str(EXAMPLE_CONFIG).unwrap();
        assert_eq!(parsed, RunConfig::default());
    }

    #[test]
    fn committed_example_is_the_example() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../servolab.example.toml");
        let committed = std::fs::read_to_string(&path).unwrap();
        assert!(
            committed == EXAMPLE_CONFIG,
            "{} differs from EXAMPLE_CONFIG; regenerate it with \
             `servolab config init -o servolab.example.toml --force`",
            path.display()
        );
    }

    /// `[trajectory]` may give one key (the other is the brief's); `sample_time_s` is refused
    /// with the reason, whatever its value.
    #[test]
    fn trajectory_keys_are_optional_and_sample_time_is_refused() {
        let c = RunConfig::from_toml_str("[trajectory]\nstart_counts = 5.0\n").unwrap();
        assert_eq!(c.trajectory.start_counts, 5.0);
        assert_eq!(c.trajectory.segments, TrajectorySpec::brief().segments);
        for value in ["0.04", "0", "-1", "1e308", "\"x\""] {
            let text = format!("[trajectory]\nsample_time_s = {value}\n");
            let e = RunConfig::from_toml_str(&text).unwrap_err().to_string();
            assert!(e.contains("sample_time_s is not an option"), "{value}: {e}");
        }
    }

    #[test]
    fn unknown_keys_and_bad_values_are_explained() {
        let e = RunConfig::from_toml_str("colour = 3").unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = RunConfig::from_toml_str("[design]\nzeta = 0.7").unwrap_err();
        assert!(e.to_string().contains("zeta"), "{e}");
        assert!(RunConfig::from_toml_str("initials = \"GPS\"").is_err());
        assert!(RunConfig::from_toml_str("[design]\ndamping_ratio = 1.5").is_err());
        assert!(RunConfig::from_toml_str("[identify]\nmin_order = 0").is_err());
        assert!(RunConfig::from_toml_str("[design]\nforms = []").is_err());
        assert!(RunConfig::from_toml_str("[design]\nforms = [\"lag\"]").is_err());
        assert!(RunConfig::from_toml_str("[data]\nvary = 0.9").is_err());
        let e = RunConfig::from_toml_str("[lab.ensemble]\nvariation_fraction = 0.6").unwrap_err();
        assert!(
            e.to_string().contains("lab.ensemble.variation_fraction"),
            "{e}"
        );
        let e = RunConfig::from_toml_str("[lab.ensemble]\ncount = 65").unwrap_err();
        assert!(e.to_string().contains("lab.ensemble.count"), "{e}");
        let c = RunConfig::from_toml_str("[lab.ensemble]\ncount = 0").unwrap();
        assert_eq!(c.lab.ensemble.count, 0);
        assert_eq!(c.lab.ensemble.variation_fraction, 0.2);
    }

    /// Every `[statespace]` key is optional and checked: the error names the key and what it
    /// must be.
    #[test]
    fn statespace_keys_are_optional_and_checked() {
        let c = RunConfig::from_toml_str("[statespace]\ndesigns = [\"lqr\"]\n").unwrap();
        assert_eq!(c.statespace.designs, [StateSpaceDesign::Lqr]);
        assert_eq!(c.statespace.bryson_position_counts, 50.0);
        let noise = StateSpaceConfig::default().kalman_noise();
        assert_eq!(noise, crate::statespace::riccati::KalmanNoise::default());
        for (text, needle) in [
            ("mode_damping_ratio = 1.0", "statespace.mode_damping_ratio"),
            ("damping_ratio = 0", "statespace.damping_ratio"),
            ("extra_pole_factor = -3", "statespace.extra_pole_factor"),
            (
                "natural_frequency_rad_s = nan",
                "statespace.natural_frequency_rad_s",
            ),
            ("bryson_command_v = inf", "statespace.bryson_command_v"),
            (
                "kalman_input_noise_v = 0",
                "statespace.kalman_input_noise_v",
            ),
            ("designs = [\"lqr\", \"lqr\"]", "lists \"lqr\" twice"),
            ("designs = [\"lag\"]", "nbar"),
            ("poles = 3", "poles"),
        ] {
            let e = RunConfig::from_toml_str(&format!("[statespace]\n{text}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
