//! `servolab statespace`: a Part II state-space design (pole placement or LQR, estimator,
//! integral action, reference input), its figures on the reference trajectory, and the lab file.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;
use servolab::design::specs::MissedSpec;
use servolab::lti::TransferFunction;
use servolab::pipeline::state_space::StateSpaceStructure;
use servolab::simulate::LoopMetrics;
use servolab::statespace::analysis::RankReport;
use servolab::statespace::controller::StateSpaceController;
use servolab::statespace::design::{
    AntiWindup, Design, DesignSpec, EstimatorSpec, FeedbackSpec, Feedforward, design,
};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource, GainForm};
use servolab::statespace::place::{PlacementMethod, PoleSpec};
use servolab::statespace::realize::{
    observer_canonical, physical_from_continuous, position_velocity, position_velocity_mode,
    zero_order_hold,
};
use servolab::statespace::riccati::{KalmanNoise, bryson_weights};
use servolab::statespace::simulate::{SimulationOptions, simulate};
use servolab::statespace::{ComplexValue, StateSpace, matrix_rows, mfile};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use crate::args::PlantArgs;
use crate::commands::show;
use crate::parse;

/// Arguments of `servolab statespace`.
#[derive(Debug, Args)]
pub struct StatespaceArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Closed-loop poles (repeat): zeta=Z,wn=W (a pair, rad/s), s=RE[+IMj] or z=RE[+IMj] (a
    /// complex point brings its conjugate). n are needed, n + 1 with --integral.
    #[arg(long = "poles", value_parser = pole_spec, allow_hyphen_values = true)]
    pub poles: Vec<PoleSpec>,
    /// Design the gain by dlqr instead of pole placement.
    #[arg(long, conflicts_with = "poles")]
    pub lqr: bool,
    /// Bryson's rule: the largest acceptable value of each state (counts, counts/s, …; one more
    /// for the integrator with --integral).
    #[arg(long, value_parser = parse::number_list, requires = "lqr", conflicts_with = "q")]
    pub state_max: Option<parse::NumberList>,
    /// Bryson's rule: the largest acceptable command, volts.
    #[arg(long, default_value_t = 4.0)]
    pub command_max_v: f64,
    /// LQR state weights given directly: the diagonal of Q.
    #[arg(long, value_parser = parse::number_list, requires = "lqr")]
    pub q: Option<parse::NumberList>,
    /// LQR command weight R, 1/V² (with --q).
    #[arg(long, requires = "q")]
    pub r: Option<f64>,
    /// The state estimator; `none` feeds back the plant state itself (simulation only).
    #[arg(long, value_enum, default_value_t = EstimatorArg::None)]
    pub estimator: EstimatorArg,
    /// Estimator-error poles (repeat; as --poles; n − 1 for the reduced-order estimator).
    #[arg(long = "estimator-poles", value_parser = pole_spec, allow_hyphen_values = true)]
    pub estimator_poles: Vec<PoleSpec>,
    /// Estimator gain from the steady-state Kalman filter instead of poles.
    #[arg(long, conflicts_with = "estimator_poles")]
    pub kalman: bool,
    /// Kalman: standard deviation of the input disturbance (through Γ), volts.
    #[arg(long, default_value_t = 0.15)]
    pub process_std_v: f64,
    /// Kalman: measurement noise variance, counts² (the ±½-count quantization: 1/12).
    #[arg(long, default_value_t = 1.0 / 12.0)]
    pub measurement_variance_counts2: f64,
    /// Add integral action (the integrator of y − r is the last state).
    #[arg(long)]
    pub integral: bool,
    /// Anti-windup of the integrator.
    #[arg(long, value_enum, default_value_t = AntiWindupArg::Conditional)]
    pub anti_windup: AntiWindupArg,
    /// How the reference enters.
    #[arg(long, value_enum, default_value_t = FeedforwardArg::Trajectory)]
    pub feedforward: FeedforwardArg,
    /// Friction feed-forward: the Coulomb level as a command, volts (e.g. 0.15).
    #[arg(long)]
    pub friction_v: Option<f64>,
    /// The placement algorithm.
    #[arg(long, value_enum, default_value_t = MethodArg::Robust)]
    pub method: MethodArg,
    /// Command limit in volts (±).
    #[arg(long, default_value_t = 4.0)]
    pub limit_v: f64,
    /// Your initials (lower case) for the file name <initials>ss[q][i][t].m.
    #[arg(long, default_value = "sl")]
    pub initials: String,
    /// Folder to write the .m file to (created if missing); no file without it.
    #[arg(short = 'o', long = "output-dir")]
    pub output_dir: Option<PathBuf>,
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `--estimator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// Full-state feedback.
    None,
    /// Prediction estimator.
    Prediction,
    /// Current estimator.
    Current,
    /// Reduced-order estimator.
    Reduced,
}

/// `--anti-windup`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AntiWindupArg {
    /// Conditional integration: hold the integrator while the command is clipped.
    Conditional,
    /// None.
    None,
}

/// `--feedforward`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FeedforwardArg {
    /// u = N̄ r − K x̂.
    Nbar,
    /// u = u_ff − K (x̂ − x_r) with the reference's states.
    Trajectory,
}

/// `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Orthogonal controller-Hessenberg form (handles repeated poles).
    Robust,
    /// Ackermann's formula.
    Ackermann,
}

/// Parses `zeta=0.7,wn=10`, `s=-10`, `s=-2+3j`, `z=0.8`, `z=0.5-0.2j`.
fn pole_spec(text: &str) -> Result<PoleSpec, String> {
    let t = text.replace(' ', "");
    if let Some(rest) = t.strip_prefix("zeta=") {
        let (zeta, wn) = rest
            .split_once(",wn=")
            .ok_or_else(|| format!("'{text}': write zeta=Z,wn=W (e.g. zeta=0.7,wn=10)"))?;
        let number = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| format!("'{s}' is not a number"))
        };
        return Ok(PoleSpec::DampingFrequency {
            zeta: number(zeta)?,
            wn_rad_s: number(wn)?,
        });
    }
    let (plane, value) = t
        .split_once('=')
        .ok_or_else(|| format!("'{text}': write zeta=Z,wn=W, s=RE[+IMj] or z=RE[+IMj]"))?;
    let (re, im) =
        complex(value).ok_or_else(|| format!("'{value}' is not a number like -2 or -2+3j"))?;
    match plane {
        "s" => Ok(PoleSpec::SPlane { re, im }),
        "z" => Ok(PoleSpec::ZPlane { re, im }),
        _ => Err(format!("'{text}': the plane must be s or z")),
    }
}

fn complex(text: &str) -> Option<(f64, f64)> {
    let Some(body) = text.strip_suffix('j') else {
        return text
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .map(|v| (v, 0.0));
    };
    let split = body
        .rfind(['+', '-'])
        .filter(|&i| i > 0 && !body[..i].ends_with(['e', 'E']))?;
    let re: f64 = body[..split].parse().ok()?;
    let im: f64 = body[split..].parse().ok()?;
    (re.is_finite() && im.is_finite()).then_some((re, im))
}

pub fn run(args: &StatespaceArgs) -> Result<()> {
    let plant = plant_realization(&args.plant)?;
    let spec = design_spec(args, plant.order())?;
    let d = design(&plant, &spec).context("cannot design the state-space controller")?;
    let reference = build_trajectory(
        &TrajectorySpec::brief(),
        servolab::lti::Discrete::new(plant.sample_time_s)?,
    )
    .context("cannot build the reference trajectory")?;
    let controller = StateSpaceController::new(&d, &reference)?;
    let options = SimulationOptions {
        command_limit_v: args.limit_v,
        ..SimulationOptions::default()
    };
    let run = simulate(&plant, &controller, &reference.position_counts, &options)
        .context("cannot simulate the loop on the design model")?;
    let written = match &args.output_dir {
        Some(dir) => Some(write_file(args, dir, &d, run.metrics.rms_error_counts)?),
        None => None,
    };
    let gain = if args.lqr { "LQR" } else { "pole placement" };
    let mut report = Report::new(&d, &run.metrics, args.limit_v, written);
    report.design = design_name(&d, Some(gain));
    let missed = show::run_specs(
        &run.metrics,
        None,
        &reference.position_counts,
        &show::limits_for(args.limit_v),
    );
    report.missed_specs = show::flags(&missed);
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &report, &missed)?;
    }
    out.flush()?;
    Ok(())
}

/// Which Part II design this is, in the words of the report's Part II section and of
/// `summary.json`'s `structure`: the gain (`gain`, when known: a lab file does not say), how
/// the reference enters, integral action and the estimator.
pub(crate) fn design_name(d: &Design, gain: Option<&str>) -> String {
    let estimator = d.estimator.as_ref().map(|e| (e.kind, e.kalman.is_some()));
    structure_words(
        gain,
        d.feedforward,
        d.friction_feedforward_v,
        d.integral.map(|(_, aw)| aw),
        estimator,
    )
}

/// [`design_name`] of a Part II design of `servolab run`, from its `structure`.
pub(crate) fn structure_name(s: &StateSpaceStructure) -> String {
    let estimator = (s.estimator != EstimatorKind::None)
        .then(|| (s.estimator, s.estimator_source.contains("Kalman")));
    structure_words(
        Some(s.method().name()),
        s.feedforward,
        s.friction_feedforward_v,
        s.integral,
        estimator,
    )
}

/// `pole placement; trajectory + friction feed-forward (0.15 V); integral action (conditional
/// integration); current estimator (Kalman)`.
fn structure_words(
    gain: Option<&str>,
    feedforward: Feedforward,
    friction_v: Option<f64>,
    integral: Option<AntiWindup>,
    estimator: Option<(EstimatorKind, bool)>,
) -> String {
    let mut words: Vec<String> = gain.map(str::to_string).into_iter().collect();
    words.push(match (feedforward, friction_v) {
        (Feedforward::Nbar, _) => "N̄ (u = N̄ r − K x̂)".into(),
        (Feedforward::Trajectory, None) => "trajectory feed-forward".into(),
        (Feedforward::Trajectory, Some(f)) => format!(
            "trajectory + friction feed-forward ({} V)",
            show::number(f, 3)
        ),
    });
    words.extend(integral.map(|aw| match aw {
        AntiWindup::ConditionalIntegration => {
            "integral action (conditional integration)".to_string()
        }
        AntiWindup::None => "integral action (no anti-windup)".to_string(),
    }));
    words.push(match estimator {
        None => "full-state feedback (no estimator)".into(),
        Some((kind, kalman)) => format!(
            "{} estimator ({})",
            estimator_name(kind),
            if kalman { "Kalman" } else { "placed poles" }
        ),
    });
    words.join("; ")
}

fn estimator_name(kind: EstimatorKind) -> &'static str {
    match kind {
        EstimatorKind::None => "no",
        EstimatorKind::Prediction => "prediction",
        EstimatorKind::Current => "current",
        EstimatorKind::Reduced => "reduced-order",
    }
}

/// The plant in physical states [y, ẏ, …] (from a constant-numerator G(s)), in position/velocity
/// coordinates (a 2-state G(z)), with the beam mode's deflection and rate (a 4-state G(z) with a
/// complex pair), or in observer canonical form (any other G(z)).
fn plant_realization(args: &PlantArgs) -> Result<StateSpace> {
    let t = args.sample_time_s;
    if let (Some(num), Some(den), true) = (&args.plant_num, &args.plant_den, args.continuous) {
        let g = TransferFunction::continuous(&num.0, &den.0).context("invalid continuous plant")?;
        if g.numerator().degree() == Some(0) {
            let physical = physical_from_continuous(&g)?;
            return zero_order_hold(&physical, t).context("cannot sample the plant");
        }
    }
    if args.model.is_none() && args.plant_num.is_none() {
        let physical = servolab::statespace::realize::motor_physical(
            servolab::brief::G1_GAIN,
            servolab::brief::G1_POLE_RAD_S,
        )?;
        return zero_order_hold(&physical, t).context("cannot sample the nominal plant");
    }
    let g = super::simulate::plant_from_args(args)?;
    let canonical = observer_canonical(&g)?;
    if canonical.order() == 2 {
        return position_velocity(&canonical).context("cannot find position/velocity coordinates");
    }
    // A 4-state model with the beam mode: [position, velocity, mode deflection, mode rate].
    Ok(position_velocity_mode(&canonical).unwrap_or(canonical))
}

fn design_spec(args: &StatespaceArgs, n: usize) -> Result<DesignSpec> {
    let feedback = if args.lqr {
        let (weights, r) = match (&args.state_max, &args.q) {
            (Some(max), None) => {
                let (q, r) = bryson_weights(&max.0, args.command_max_v)?;
                (q.diagonal().iter().copied().collect(), r)
            }
            (None, Some(q)) => (
                q.0.clone(),
                args.r.context("--q needs --r (the command weight, 1/V²)")?,
            ),
            _ => bail!("--lqr needs --state-max (Bryson's rule) or --q and --r"),
        };
        FeedbackSpec::Lqr {
            state_weights: weights,
            command_weight: r,
        }
    } else if args.poles.is_empty() {
        bail!(
            "give the closed-loop poles ({} of them{}, e.g. --poles zeta=0.7,wn=10) or --lqr",
            n + usize::from(args.integral),
            if args.integral {
                " with the integrator"
            } else {
                ""
            }
        )
    } else {
        FeedbackSpec::Poles(args.poles.clone())
    };
    Ok(DesignSpec {
        feedback,
        method: match args.method {
            MethodArg::Robust => PlacementMethod::OrthogonalHessenberg,
            MethodArg::Ackermann => PlacementMethod::Ackermann,
        },
        estimator: estimator_spec(args)?,
        integral: args.integral.then_some(match args.anti_windup {
            AntiWindupArg::Conditional => AntiWindup::ConditionalIntegration,
            AntiWindupArg::None => AntiWindup::None,
        }),
        feedforward: match args.feedforward {
            FeedforwardArg::Nbar => Feedforward::Nbar,
            FeedforwardArg::Trajectory => Feedforward::Trajectory,
        },
        friction_feedforward_v: args.friction_v,
    })
}

fn estimator_spec(args: &StatespaceArgs) -> Result<EstimatorSpec> {
    let kind = match args.estimator {
        EstimatorArg::None => EstimatorKind::None,
        EstimatorArg::Prediction => EstimatorKind::Prediction,
        EstimatorArg::Current => EstimatorKind::Current,
        EstimatorArg::Reduced => EstimatorKind::Reduced,
    };
    let source = if args.kalman {
        EstimatorSource::Kalman {
            noise: KalmanNoise {
                process_variance_v2: args.process_std_v * args.process_std_v,
                measurement_variance_counts2: args.measurement_variance_counts2,
            },
        }
    } else {
        if kind != EstimatorKind::None && args.estimator_poles.is_empty() {
            bail!("the estimator needs --estimator-poles (e.g. zeta=0.7,wn=30) or --kalman");
        }
        EstimatorSource::Poles {
            poles: args.estimator_poles.clone(),
        }
    };
    Ok(EstimatorSpec { kind, source })
}

fn write_file(
    args: &StatespaceArgs,
    dir: &std::path::Path,
    d: &Design,
    rms: f64,
) -> Result<PathBuf> {
    // Through the output transaction, as `run` and `design` write: a failure leaves the folder
    // as it was.
    let name = mfile::file_name(&args.initials, d)?;
    let path = dir.join(&name);
    if path.exists() && !args.force {
        anyhow::bail!(
            "{} exists; servolab will not overwrite it (pass --force to replace it)",
            path.display()
        );
    }
    let transaction = servolab::export::transaction::OutputTransaction::begin(dir)
        .with_context(|| format!("cannot prepare the output folder {}", dir.display()))?;
    let text = mfile::to_text(d, rms);
    transaction
        .commit([(std::path::Path::new(&name), text.as_bytes())])
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

#[derive(Debug, Serialize)]
struct EstimatorReport {
    kind: EstimatorKind,
    gain_form: GainForm,
    gain_meaning: &'static str,
    gain: Vec<f64>,
    poles: Vec<ComplexValue>,
}

#[derive(Debug, Serialize)]
struct Report {
    /// Which design this is ([`design_name`]).
    design: String,
    structure: String,
    state_names: Vec<String>,
    phi: Vec<Vec<f64>>,
    gamma: Vec<f64>,
    h: Vec<f64>,
    controllability: RankReport,
    observability: RankReport,
    k: Vec<f64>,
    ki: Option<f64>,
    nbar: f64,
    nx: Vec<f64>,
    nu: f64,
    nv: Vec<f64>,
    closed_loop_poles: Vec<ComplexValue>,
    riccati_relative_residual: Option<f64>,
    estimator: Option<EstimatorReport>,
    trajectory: LoopMetrics,
    command_limit_v: f64,
    /// Every specification missed on the design model (`[]`: none).
    missed_specs: Vec<show::Flag>,
    file: Option<PathBuf>,
}

impl Report {
    fn new(d: &Design, metrics: &LoopMetrics, command_limit_v: f64, file: Option<PathBuf>) -> Self {
        let estimator = d.estimator.as_ref().map(|e| EstimatorReport {
            kind: e.kind,
            gain_form: e.form,
            gain_meaning: match e.form {
                GainForm::Prediction => {
                    "Lp: x̂(k+1) = Φx̂ + Γu + Lp(y − Hx̂) (python-control dlqe's L)"
                }
                GainForm::Current => "Lc: x̂(k) = x̄(k) + Lc(y(k) − Hx̄(k)) (MATLAB dlqe's M)",
                GainForm::Reduced => "Lr: the reduced-order estimator's gain",
            },
            gain: e.gain.iter().copied().collect(),
            poles: e.poles.clone(),
        });
        Report {
            design: String::new(),
            structure: mfile::structure_text(d),
            state_names: d.plant.state_names.clone(),
            phi: matrix_rows(&d.plant.phi),
            gamma: d.plant.gamma.iter().copied().collect(),
            h: d.plant.h.iter().copied().collect(),
            controllability: d.controllability.clone(),
            observability: d.observability.clone(),
            k: d.gain.iter().copied().collect(),
            ki: d.integral.map(|(ki, _)| ki),
            nbar: d.nbar,
            nx: d.ramp.nx.iter().copied().collect(),
            nu: d.ramp.nu,
            nv: d.ramp.nv.iter().copied().collect(),
            closed_loop_poles: d.closed_loop_poles.clone(),
            riccati_relative_residual: d.riccati_relative_residual,
            estimator,
            trajectory: *metrics,
            command_limit_v,
            missed_specs: Vec::new(),
            file,
        }
    }
}

fn poles_text(poles: &[ComplexValue]) -> String {
    let items: Vec<String> = poles
        .iter()
        .map(|p| {
            let re = show::number(p.re, 6);
            if p.im == 0.0 {
                re
            } else {
                let im = show::number(p.im.abs(), 6);
                format!("{re}{}{im}j", if p.im < 0.0 { '−' } else { '+' })
            }
        })
        .collect();
    items.join(", ")
}

/// `[1.2345, −6.789×10⁻³]`: a gain vector in the report's format.
fn vector_text(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&v| show::number(v, 6)).collect();
    format!("[{}]", items.join(", "))
}

fn print_text(out: &mut impl Write, r: &Report, missed: &[MissedSpec]) -> Result<()> {
    writeln!(out, "design      {}", r.design)?;
    writeln!(out, "structure   {}", r.structure)?;
    writeln!(out, "states      {}", r.state_names.join(", "))?;
    writeln!(out, "K           {}", vector_text(&r.k))?;
    if let Some(ki) = r.ki {
        writeln!(out, "Ki          {}", show::number(ki, 6))?;
    }
    writeln!(
        out,
        "Nbar        {}  (Nx {}, Nu {}, Nv {})",
        show::number(r.nbar, 6),
        vector_text(&r.nx),
        show::number(r.nu, 6),
        vector_text(&r.nv)
    )?;
    writeln!(out, "poles       {}", poles_text(&r.closed_loop_poles))?;
    if let Some(e) = &r.estimator {
        writeln!(
            out,
            "L           {}  ({})",
            vector_text(&e.gain),
            e.gain_meaning
        )?;
        writeln!(out, "est. poles  {}", poles_text(&e.poles))?;
    }
    show::write_run_figures(out, &r.trajectory, r.command_limit_v, "RMS error", missed)?;
    show::write_specs_line(
        out,
        missed,
        "chatter, saturation, peak |v|, the beam moves, on the design model",
    )?;
    if let Some(path) = &r.file {
        writeln!(out, "wrote       {}", path.display())?;
    }
    Ok(())
}

/// A Part II lab file `<initials>ss….m` (a file that assigns `Phi`), read back.
pub(crate) fn read_state_space_file(path: &std::path::Path) -> Result<Option<mfile::ReadBack>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the controller file {}", path.display()))?;
    if !mfile::is_state_space_text(&text) {
        return Ok(None);
    }
    let back = mfile::parse(&text)
        .with_context(|| format!("cannot read the state-space file {}", path.display()))?;
    Ok(Some(back))
}

/// A Part II design run on `rig` over the brief's reference at the design's sample time,
/// which must be the rig's.
pub(crate) fn evaluate_state_space_file(
    path: &std::path::Path,
    d: &Design,
    rig: &servolab::lab::rig::RigParameters,
    options: &servolab::lab::evaluate::EvaluationOptions,
) -> Result<servolab::pipeline::state_space::StateSpaceLab> {
    let time_base = servolab::lti::Discrete::new(d.plant.sample_time_s)?;
    time_base.require_same(
        &servolab::lti::Discrete::new(rig.timing.sample_time_s)?,
        &format!("the controller in {}", path.display()),
        "the rig",
        "redesign the controller at the rig's sample time",
    )?;
    let reference = build_trajectory(&TrajectorySpec::brief(), time_base)
        .context("cannot build the reference trajectory")?;
    servolab::pipeline::state_space::evaluate_state_space_on_rig(rig, d, &reference, options)
        .with_context(|| format!("cannot evaluate {} on the rig", path.display()))
}
