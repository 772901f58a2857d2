//! Command-line arguments.

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::parse;

/// servolab: identify, design and evaluate digital controllers for the DC-motor servo
/// (encoder counts, volts, seconds; 25 Hz).
#[derive(Debug, Parser)]
#[command(name = "servolab", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole job: the rig's identification experiments (or your --data), identification and
    /// order selection, the trajectory and its spectrum, designs of every form (pole placement and
    /// tuned), predicted RMS, evaluation on the virtual rig, the .m controller files,
    /// summary.json and report.html in the output folder.
    #[command(long_about = RUN_LONG_ABOUT)]
    Run(RunArgs),
    /// Configuration files of `servolab run`.
    #[command(subcommand)]
    Config(ConfigCommand),
    /// Grade a folder of controller files (<initials><type>.m) on the virtual rig, as the
    /// instructor does: predicted RMS from each file against the lab RMS, peak |v|, a verdict
    /// and every specification missed on the rig.
    Grade(GradeArgs),
    /// Print the reference trajectory (the brief's 126-point cubic reference by default).
    Trajectory(TrajectoryArgs),
    /// Simulate a controller in the brief's closed loop and report RMS error, peak |v|,
    /// saturation, chatter, GM, PM and Ms, each missed specification flagged. With no arguments: the nominal model G1 = 6450/(s(s+0.4)) by ZOH at 25 Hz and
    /// a default lead.
    Simulate(SimulateArgs),
    /// Part II: a state-space design (pole placement or LQR, prediction / current / reduced
    /// estimator from poles or a Kalman filter, integral action, N̄ or trajectory feed-forward),
    /// its RMS on the reference, and with -o the lab file <initials>ss[q][i][t].m.
    Statespace(crate::commands::statespace::StatespaceArgs),
    /// Design a controller of one form: by pole placement for a damping ratio and natural
    /// frequency (default: ζ = 0.7 and the reference's suggested ωn), or tuned automatically
    /// (--tune). Writes <initials><type>.m and <initials><type>.json.
    Design(DesignArgs),
    /// Root locus of D(z)G(z) over the gain: critical gain, break points, and the gains that give
    /// a damping ratio or natural frequency.
    Rlocus(RlocusArgs),
    /// Bode data of the loop D(z)G(z) with its margins.
    ///
    /// The phase is unwrapped (continuous over frequency, as MATLAB's `bode` draws it): on a
    /// model with the beam mode it carries on below −360° past the mode (down to about −430°
    /// near the Nyquist frequency for the default lead) rather than jumping back by 360°. The
    /// report's and the studio's Bode figures draw the same phase.
    Bode(BodeArgs),
    /// Gain and phase margins of the loop D(z)G(z) (every crossover) and closed-loop stability.
    Margins(MarginsArgs),
    /// Inspect identification data files (MAT or CSV) and convert between the formats.
    #[command(long_about = DATA_LONG_ABOUT)]
    Data(DataArgs),
    /// Identify the plant G(z) from experiment data: ARX of orders 1..6, free and with the
    /// integrator imposed, each refined by output error; print the selection table and the
    /// recommended model, and write it as a model file with -o (accepted by `simulate --model`).
    Identify(IdentifyArgs),
    /// The virtual rig: run the identification experiments on it, or evaluate a controller on
    /// it (a simulation more realistic than the linear model: stick-slip friction, beam mode,
    /// D/A and encoder quantization, amplifier limits).
    #[command(subcommand)]
    Lab(LabCommand),
    /// The interactive designer in the browser (127.0.0.1 only): drag the controller's zeros and
    /// poles on the root locus, set the gain, and see every panel and figure on the model and on
    /// the virtual rig at once; save the lab's .m and the design JSON. Part II: a state-space
    /// design (pole placement or LQR, estimator, integral action, feed-forward), its poles, the
    /// Bode diagram of the loop broken at the plant input with its margins and Ms, and its
    /// panels on the model and the rig, saved as <initials>ss….m.
    Studio(crate::commands::studio::StudioArgs),
}

/// The subcommands of `servolab lab`.
#[derive(Debug, Subcommand)]
pub enum LabCommand {
    /// Run the seed's identification experiments on the rig (random binary, random normal, a
    /// 1.5 V step; 501 samples each; or --input zero-mean / closed-loop) and write them as a
    /// MAT-file, with the rig's parameters and the travel used in a sidecar JSON file beside
    /// it (data.mat -> data.rig.json), never in the data.
    Experiment(LabExperimentArgs),
    /// Evaluate a controller on the rig over the reference trajectory: lab RMS, peak |v|,
    /// saturation, chatter, whether the beam hit the bumpers, each missed specification flagged.
    Evaluate(LabEvaluateArgs),
    /// Print the rig's parameters as a TOML rig file (the defaults, or the rig that --rig,
    /// --vary and --seed give): every key with its unit in its name, ready to edit.
    Rig(RigArgs),
}

/// Which rig: the default, a rig file or a sidecar, optionally varied.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// A rig file: TOML overriding any of the default rig's parameters (sections timing, motor,
    /// friction, structural_mode, amplifier, dac, encoder), or the sidecar JSON written by
    /// `lab experiment` (its rig is used).
    #[arg(long)]
    pub rig: Option<std::path::PathBuf>,
    /// Perturb the rig's physical parameters by up to ±F (0 to 0.5), seeded by --seed, so that
    /// every student gets their own rig.
    #[arg(long, default_value_t = 0.0)]
    pub vary: f64,
    /// Seed of the experiment signals and of the variation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Arguments of `servolab lab experiment`.
#[derive(Debug, Args)]
pub struct LabExperimentArgs {
    #[command(flatten)]
    pub rig: RigArgs,
    /// The MAT-file to write (the sidecar JSON goes beside it: data.mat -> data.rig.json).
    #[arg(short = 'o', long)]
    pub output: std::path::PathBuf,
    /// Replace the output files if they exist.
    #[arg(long)]
    pub force: bool,
    /// The experiments' inputs: the brief's biased signals (one-way rotation), zero-mean
    /// signals around a slow bias (the velocity reverses), or closed loop (a low-gain PD holds
    /// the beam; the test signals are added to its command).
    #[arg(long, value_enum, default_value = "brief")]
    pub input: ExperimentInputArg,
}

/// The inputs of `servolab lab experiment`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExperimentInputArg {
    /// Random binary 0.5/3.5 V, random normal around 2 V, a 1.5 V step.
    Brief,
    /// ±1 V random binary and 0.5 V normal around 0.6 V·sin(2πt/10 s), the 1.5 V step.
    ZeroMean,
    /// A PD makes the beam follow legs between ±1000 counts at four speeds, the zero-mean
    /// signals ×0.5 (no bias) added to its command; the step: a 1.5 V step added while it holds
    /// the beam at 0 (identify these data with the --feedback the command prints).
    ClosedLoop,
}

/// Arguments of `servolab lab evaluate`.
#[derive(Debug, Args)]
pub struct LabEvaluateArgs {
    /// A controller file in the brief's format (<initials><type>.m); or give the controller
    /// with --controller and --param (or --controller-file).
    #[arg(value_name = "FILE.m", conflicts_with_all = ["controller", "params", "controller_file"])]
    pub file: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub rig: RigArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// The controller's command limit in volts (±).
    #[arg(long, default_value_t = servolab::brief::COMMAND_LIMIT_V)]
    pub limit_v: f64,
    /// Travel from the start, in counts (±), beyond which the beam hits the bumpers.
    #[arg(long, default_value_t = servolab::brief::TRAVEL_LIMIT_COUNTS)]
    pub travel_limit_counts: f64,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Include the per-sample arrays (t, r, y, e, v, u) in the output.
    #[arg(long)]
    pub samples: bool,
}

/// Output format of tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableFormat {
    /// Aligned text.
    Text,
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object.
    Json,
}

/// Arguments of `servolab trajectory`.
#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// Print CSV (t_s,position_counts,velocity_counts_per_s,acceleration_counts_per_s2).
    #[arg(long, conflicts_with = "json")]
    pub csv: bool,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print one JSON object with the arrays.
    #[arg(long)]
    pub json: bool,
    /// Sample period in seconds.
    #[arg(long, default_value_t = servolab::brief::SAMPLE_TIME_S, allow_negative_numbers = true)]
    pub sample_time_s: f64,
}

/// The plant: a model file, coefficient lists, or the nominal model.
#[derive(Debug, Args)]
pub struct PlantArgs {
    /// A model file written by `servolab identify` (JSON, format "servolab-model").
    #[arg(long, conflicts_with_all = ["plant_num", "plant_den", "continuous"])]
    pub model: Option<std::path::PathBuf>,

    /// Plant numerator, descending powers, comma-separated (z-domain unless --continuous).
    #[arg(long, value_parser = parse::number_list, allow_hyphen_values = true, requires = "plant_den")]
    pub plant_num: Option<parse::NumberList>,
    /// Plant denominator, descending powers, comma-separated.
    #[arg(long, value_parser = parse::number_list, allow_hyphen_values = true, requires = "plant_num")]
    pub plant_den: Option<parse::NumberList>,
    /// The coefficients are of G(s); discretize by zero-order hold at the sample time.
    #[arg(long, requires = "plant_num")]
    pub continuous: bool,
    /// Sample period in seconds.
    #[arg(long, default_value_t = servolab::brief::SAMPLE_TIME_S, allow_negative_numbers = true)]
    pub sample_time_s: f64,
}

/// The controller: form and parameters.
#[derive(Debug, Clone, Args)]
pub struct ControllerArgs {
    /// Controller form: p, pi, lead, pd, pid, pidlead. Without --controller and --param, a
    /// default lead (a=-0.3, b=-0.94, K=0.038) is used.
    #[arg(long)]
    pub controller: Option<String>,
    /// A controller parameter, name=value (repeat: --param a=-0.6 --param b=-0.92 --param K=0.004).
    #[arg(long = "param", value_parser = parse::parameter, allow_hyphen_values = true)]
    pub params: Vec<(String, f64)>,
    /// A controller file in the brief's format (<initials><type>.m).
    #[arg(long, conflicts_with_all = ["controller", "params"])]
    pub controller_file: Option<std::path::PathBuf>,
}

/// How robust a tuned design must be over the model set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RobustnessArg {
    /// Minimize the worst RMS over the models.
    Worst,
    /// Minimize the mean RMS.
    Mean,
}

/// How the tuner fills its box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SamplingArg {
    /// Scrambled Sobol points.
    Sobol,
    /// Latin hypercube.
    Lhs,
    /// Full grid.
    Grid,
}

/// Arguments of `servolab design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Controller form: p, pi, lead, pd, pid, pidlead.
    pub kind: String,
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Desired damping ratio of the dominant pair.
    #[arg(long)]
    pub zeta: Option<f64>,
    /// Desired natural frequency of the dominant pair, rad/s (default: the reference's
    /// suggested ωn: where its cumulative Fourier magnitude reaches 99 %).
    #[arg(long)]
    pub wn: Option<f64>,
    /// Tune automatically (global search + COBYLA) instead of pole placement.
    #[arg(long)]
    pub tune: bool,
    /// Candidates of the tuner's global stage.
    #[arg(long, default_value_t = 1 << 20)]
    pub candidates: usize,
    /// How the tuner fills the box.
    #[arg(long, value_enum, default_value_t = SamplingArg::Sobol)]
    pub sampling: SamplingArg,
    /// Seed of the tuner's sampling.
    #[arg(long, default_value_t = 6)]
    pub seed: u64,
    /// Worst case or mean over the model set.
    #[arg(long, value_enum, default_value_t = RobustnessArg::Worst)]
    pub robustness: RobustnessArg,
    /// More models for robustness (model files); the design must hold on all of them.
    #[arg(long = "robust-model")]
    pub robust_models: Vec<std::path::PathBuf>,
    /// A bound of the tuner's box, name=min:max (repeat; others keep their defaults).
    #[arg(long = "bound", value_parser = parse::bound, allow_hyphen_values = true)]
    pub bounds: Vec<(String, f64, f64)>,
    /// A starting design for the tuner (a .m controller file); it must be stable.
    #[arg(long)]
    pub start: Option<std::path::PathBuf>,
    /// Tuner constraint: the largest peak |v|, volts.
    #[arg(long, default_value_t = servolab::brief::COMMAND_LIMIT_V)]
    pub max_peak_v: f64,
    /// Tuner constraint: the smallest gain margin, dB.
    #[arg(long, default_value_t = 6.0)]
    pub min_gain_margin_db: f64,
    /// Tuner constraint: the smallest phase margin, degrees.
    #[arg(long, default_value_t = 30.0)]
    pub min_phase_margin_deg: f64,
    /// Tuner constraint: the largest chatter, volts.
    #[arg(long, default_value_t = 0.05)]
    pub max_chatter_v: f64,
    /// Tuner constraint: the largest sensitivity peak Ms = max |1/(1 + DG)|.
    #[arg(long, default_value_t = 2.0)]
    pub max_sensitivity_peak: f64,
    /// Tuner constraint: the largest complementary sensitivity peak Mt = max |DG/(1 + DG)|.
    #[arg(long, default_value_t = 2.0)]
    pub max_complementary_peak: f64,
    /// Tuner constraint: the largest RMS command from ±½-count encoder quantization, volts.
    #[arg(long, default_value_t = 0.05)]
    pub max_noise_v: f64,
    /// The tuner's load step at the plant's input during the final hold, volts (`servolab run`
    /// uses the identified Coulomb friction; 0: tracking RMS alone, which is where this command
    /// and `run` differ unless you give it).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub load_step_v: f64,
    /// Your initials (lower case) for the file name <initials><type>.m.
    #[arg(long, default_value = "sl")]
    pub initials: String,
    /// Folder to write the files to (created if missing).
    #[arg(short = 'o', long = "output-dir", default_value = ".")]
    pub output_dir: std::path::PathBuf,
    /// Replace existing files.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object (the design, its evaluation and, when tuned, the search).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `servolab rlocus`.
#[derive(Debug, Args)]
pub struct RlocusArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Report the gains giving this damping ratio.
    #[arg(long)]
    pub zeta: Option<f64>,
    /// Report the gains giving this natural frequency (rad/s); with --zeta, picks the ζ gain
    /// nearest it.
    #[arg(long)]
    pub wn: Option<f64>,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print the whole locus as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `servolab bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Frequencies on the log grid up to the Nyquist frequency.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// Print CSV (omega_rad_s,frequency_hz,magnitude_db,phase_deg).
    #[arg(long, conflicts_with = "json")]
    pub csv: bool,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `servolab margins`.
#[derive(Debug, Args)]
pub struct MarginsArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `servolab simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Command limit in volts (±).
    #[arg(long, default_value_t = servolab::brief::COMMAND_LIMIT_V, allow_negative_numbers = true)]
    pub limit_v: f64,
    #[command(flatten)]
    pub figure: crate::figures::FigureArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Include the per-sample arrays (t, r, y, e, v, u) in the output.
    #[arg(long)]
    pub samples: bool,
}

/// Which models of `servolab identify` keep their per-sample traces in the JSON output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TracesChoice {
    /// Every model.
    All,
    /// The recommended model only.
    Recommended,
    /// None.
    None,
}

/// How many input terms an integrator-imposed model of order n has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InputTermsChoice {
    /// n terms (what the ZOH of K/(s(τs+1)) needs).
    Order,
    /// n − 1 terms.
    OrderMinusOne,
}

/// The friction term of `servolab identify`'s models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrictionArg {
    /// What the data need.
    Auto,
    /// A constant term (one-way rotation).
    Offset,
    /// c·sgn(velocity) (mean of the last two samples' signs; the measured velocity for ARX, the
    /// simulated one for output error), rest within 1 count per sample.
    Coulomb,
    /// No friction term.
    None,
}

/// Arguments of `servolab identify`.
#[derive(Debug, Args)]
#[command(after_long_help = IDENTIFY_HELP)]
pub struct IdentifyArgs {
    /// The identification data: a MAT-file (MATLAB v6/v7, Octave, scipy) with one to three of
    /// the seed's experiments binary, normal and step (other names: --var), or servolab's CSV
    /// (see `servolab data --help`); at most 100 000 samples per experiment.
    pub data: std::path::PathBuf,
    /// Orders to fit: LOW..HIGH, both included, or one order.
    #[arg(long, default_value = "1..6", value_parser = parse::order_range)]
    pub orders: (usize, usize),
    /// Fit only integrator-imposed models (the pole at exactly z = 1).
    #[arg(long, conflicts_with = "free")]
    pub integrator: bool,
    /// Fit only free models (every pole estimated).
    #[arg(long)]
    pub free: bool,
    /// Input terms of the integrator-imposed models.
    #[arg(long, value_enum, default_value = "order")]
    pub imposed_input_terms: InputTermsChoice,
    /// Estimation experiment; repeat to fit on several together. Default: binary (or the first).
    #[arg(long = "experiment")]
    pub experiments: Vec<String>,
    /// Use only samples START..END (END excluded) of each estimation experiment.
    #[arg(long, value_parser = parse::sample_range)]
    pub samples: Option<(usize, usize)>,
    /// Input delay nk in samples (the first input term is u(k-nk)).
    #[arg(long, default_value_t = 1)]
    pub delay: usize,
    /// Skip the output-error refinement (ARX only).
    #[arg(long)]
    pub no_oe: bool,
    /// The friction term every model carries: auto (what the data need: offset when the beam
    /// turns one way, coulomb when the velocity reverses), offset, coulomb or none.
    #[arg(long, value_enum, default_value = "auto")]
    pub friction: FrictionArg,
    /// A MAT-file's own names for the seed's variables, SEED=FILE separated by commas (e.g.
    /// ub=u1,yb=y1,tb=time); unnamed ones keep the seed's names. One to three experiments
    /// (binary ub/yb, normal un/yn, step us/ys) are read, each whose input and output are there;
    /// k, t and T may be absent (k = 0, 1, …; t = k·T; T from the time vector).
    #[arg(long = "var", value_name = "SEED=FILE,...", value_parser = parse::variable_map)]
    pub variables: Option<servolab::data::VariableMap>,
    /// Closed-loop data: the known controller D(z) that held the beam at 0 (e = -y) while the
    /// test signal was added to its command, as FORM:NAME=VALUE,... (e.g. pd:b=-0.88235,K=0.017,
    /// which `servolab lab experiment --input closed-loop` prints). Output error then fits each
    /// model inside that loop, driven by the test signal recovered from u, y and D (the
    /// indirect method); without it the data are treated as open loop.
    #[arg(long, value_name = "FORM:NAME=VALUE,...", allow_hyphen_values = true)]
    pub feedback: Option<String>,
    /// The command limit of the closed-loop experiment, ± V (a clipped command is an error).
    #[arg(long, default_value_t = 4.0, requires = "feedback")]
    pub feedback_limit_v: f64,
    /// The rule's tolerance: how many fit points below the best a candidate may be.
    #[arg(long, default_value_t = 2.0)]
    pub tolerance_pct: f64,
    /// Recommend this model instead of the rule's choice (a label of the table, e.g. oe2i).
    #[arg(long)]
    pub choose: Option<String>,
    /// Print one JSON object (the whole identification) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Which models keep their per-sample validation traces in the JSON.
    #[arg(long, value_enum, default_value = "recommended")]
    pub traces: TracesChoice,
    /// Write the recommended model to this model file (JSON, format "servolab-model").
    #[arg(short = 'o', long = "output")]
    pub output: Option<std::path::PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
}

const IDENTIFY_HELP: &str = "\
The recommendation rule: each model's score is its mean velocity fit % in the differentiated
comparison on the validation experiments (those not used for estimation). Among the models
whose poles and zeros make physical sense (a real pole within 0.01 of z = 1, every other pole
inside the unit circle, no real pole below -0.1, no pole-zero pair closer than 0.02, a finite
non-zero velocity gain, no spurious real zero above 1, the step's velocity) and whose score is within --tolerance-pct of the best score among
them, the lowest order wins; among equal orders, the highest score. --choose overrides it.

Labels: arx<n> free ARX, arx<n>i integrator imposed, oe<n>/oe<n>i their output-error
refinements (b<m> is appended for m input terms other than n, k<d> for a delay other than 1,
o for an offset term and c for a Coulomb term: oe2io). A real zero above z = 1 disqualifies a
model unless it is above 1 at 99 % confidence, and a model whose final step velocity is more
than 5 % off the measured one is not sensible.

The model file written with -o is JSON (format \"servolab-model\", version 1) and is accepted
by `servolab simulate --model FILE` and wherever a command takes --model.

Data: a MAT Level-5 file (data.mat from MATLAB's save, -v7 or -v6, Octave or scipy) or
servolab's long-format CSV; `servolab data info FILE` shows what a file holds.";

/// The long help of `servolab data`: the formats it reads and writes.
const DATA_LONG_ABOUT: &str = "\
Inspect identification data files and convert between MAT and CSV.

MAT: MAT Level-5 files as MATLAB (save, save -v7, save -v6), Octave (save -v6, -v7) and
scipy.io.savemat write them, compressed or not, either byte order. The experiments are the
seed's variables: T (the sample period, 1x1) and, for the sets binary, normal and step,
kb tb ub yb, kn tn un yn, ks ts us ys (sample index, time in s, input in V, output in counts;
row or column vectors). One to three sets may be there, each with its input and output; k and
t may be absent (k = 0, 1, ...; t = k*T), and T when a time vector is there. Other names are
mapped to these by `identify --var` and `run --var` (e.g. --var ub=u1,yb=y1,tb=time) or the
configuration's [data.variables]. Experiments of more than 100 000 samples are refused (cut
them to a part). Other variables are listed and ignored; char, struct, cell, sparse,
complex and logical arrays are skipped with a note. MATLAB v7.3 (HDF5) files are not read:
re-save them with save('data.mat', '-v7') or '-v6'. servolab writes MAT-files with those
variables (T and the four of each experiment there is, one to three: binary, normal, step) as
double column vectors and T a scalar (uncompressed, readable back to MATLAB v6, or with
--compress as MATLAB v7 does); an experiment with another name must be renamed first.

CSV: one file for all experiments, one row per sample, with the header
    experiment,k,t_s,u_v,y_counts,sample_time_s
(experiment name, sample index, time in s, input in V, output in counts, sample period in s,
the same on every row). Reading also accepts the short names t, u, y and T, any column order,
and no sample_time_s column (T is then inferred from t and k).

Outputs are written atomically and an existing file is never replaced without --force.";

/// Arguments of `servolab data`.
#[derive(Debug, Args)]
pub struct DataArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DataCommand,
}

/// The `servolab data` subcommands.
#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// List a data file's variables (class, shape, storage, min/max/mean), what was skipped,
    /// and the experiments it loads as.
    Info(DataInfoArgs),
    /// Convert a data file (MAT or CSV) to CSV or to a MAT-file of the seed's variables (one to
    /// three experiments: binary, normal, step).
    Convert(DataConvertArgs),
}

/// Arguments of `servolab data info`.
#[derive(Debug, Args)]
pub struct DataInfoArgs {
    /// The data file (.mat or .csv).
    pub file: std::path::PathBuf,
}

/// Output format of `servolab data convert`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DataFileFormat {
    /// servolab's long-format CSV.
    Csv,
    /// A MAT Level-5 file with the seed's variables (T and kb tb ub yb, … per experiment).
    Mat,
}

/// Arguments of `servolab data convert`.
#[derive(Debug, Args)]
pub struct DataConvertArgs {
    /// The data file to convert (.mat or .csv).
    pub file: std::path::PathBuf,
    /// The format to write.
    #[arg(long, value_enum)]
    pub to: DataFileFormat,
    /// Compress each variable with zlib (MATLAB v7 style); only with --to mat.
    #[arg(long)]
    pub compress: bool,
    /// Output file [default: FILE with the extension .csv or .mat].
    #[arg(short, long)]
    pub output: Option<std::path::PathBuf>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The long help of `servolab run`.
const RUN_LONG_ABOUT: &str = "\
The whole job in one command, on the built-in virtual rig unless --data gives your own data.

Stages: the rig's identification experiments (random binary, random normal, a 1.5 V step; the
rig's parameters go to data.rig.json, never into data.mat) -> identification of ARX models of
orders 1..6, free and with the integrator imposed, refined by output error, and the
recommended model -> the reference trajectory and its Fourier content (the suggested natural
frequency) -> pole placement for P, PI, lead, PD, PID and PIDlead, and automatic tuning of lead,
PD, PID and PIDlead -> predicted RMS on the model -> the same controllers on the virtual rig
(the lab RMS) -> files.

With --data FILE the designs are not evaluated on the rig: it is not your hardware. Set
[lab] evaluate = \"always\" in a --config file to evaluate them on a generic rig anyway; the
report then labels every lab figure as coming from a generic rig.

Outputs (the folder, default servolab-out/): report.html with every figure also in
figures/NN-name.svg and .csv, summary.json, model.json, controllers/<initials><type>.m (the
submitted design of each form), designs/<type>-<method>.json (method pole-placement or tuned),
and for rig runs data.mat and data.rig.json. Everything is computed before anything is written;
the folder is written as one transaction; only these files are replaced, and in figures/,
designs/ and controllers/ the files the last run wrote and this one does not are removed (the
list is the folder's .servolab-outputs; a file it does not name is kept, and named); the same seed gives the same
summary.json and .m files byte for byte. Every option can come from a TOML file (--config);
`servolab config init` writes a commented example.";

/// Arguments of `servolab run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A TOML configuration (see `servolab config init`); the options below override it.
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Your own identification data (MAT-file or servolab CSV) instead of the rig's experiments.
    #[arg(long)]
    pub data: Option<std::path::PathBuf>,
    /// A MAT-file's own names for the seed's variables, SEED=FILE,… (e.g. ub=u1,yb=y1); replaces
    /// the configuration's [data.variables] (see `servolab identify --help`).
    #[arg(long = "var", value_name = "SEED=FILE,...", value_parser = parse::variable_map)]
    pub variables: Option<servolab::data::VariableMap>,
    /// The output folder (default: servolab-out).
    #[arg(long, short = 'o')]
    pub out: Option<std::path::PathBuf>,
    /// Seed of the rig's experiments.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Lower-case initials for the controller files (<initials><type>.m).
    #[arg(long)]
    pub initials: Option<String>,
    /// Candidates of each tuner's global stage.
    #[arg(long)]
    pub candidates: Option<usize>,
    /// Print nothing but errors.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Print summary.json on stdout instead of the table (no progress bars).
    #[arg(long)]
    pub json: bool,
}

/// The subcommands of `servolab config`.
#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Write a commented example configuration with every option and its default.
    Init {
        /// Where to write it.
        #[arg(short = 'o', long, default_value = "servolab.toml")]
        output: std::path::PathBuf,
        /// Replace the file if it exists.
        #[arg(long)]
        force: bool,
    },
}

/// Arguments of `servolab grade`.
#[derive(Debug, Args)]
pub struct GradeArgs {
    /// The folder of .m files (not searched recursively).
    pub dir: std::path::PathBuf,
    #[command(flatten)]
    pub rig: RigArgs,
    /// The command limit in volts (±).
    #[arg(long, default_value_t = servolab::brief::COMMAND_LIMIT_V)]
    pub limit_v: f64,
    /// Travel from the start, in counts (±), beyond which the beam hits the bumpers.
    #[arg(long, default_value_t = servolab::brief::TRAVEL_LIMIT_COUNTS)]
    pub travel_limit_counts: f64,
    /// Measured RMS above (1 + this) × predicted is "worse than predicted".
    #[arg(long, default_value_t = 0.25)]
    pub tolerance: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}
