//! The report's figures for one Part II (state-space) design, as [`crate::single`] gives them
//! for a Part I controller: the z-plane with the closed-loop poles of the state feedback (the
//! integrator's included), the estimator-error poles and the plant's poles on the labelled ζ/ωn
//! grid; the Bode diagram of the loop broken at the plant input, with its margins and Ms; the
//! closed loop's unit step on the model; tracking, error and command v with the ±4 V band,
//! predicted on the model and measured on the rig; the figures table and every missed
//! specification.
//!
//! Every number comes from the `servolab` core: the loop on the design model is
//! [`servolab::statespace::simulate::simulate`], the rig run is
//! [`servolab::pipeline::state_space::evaluate_state_space_on_rig`] (the run's own Part II lab
//! stage) and the missed specifications are those of the design's `summary.json` row
//! ([`servolab::pipeline::state_space::summary_row`]). The margins and Ms are those of the loop
//! broken at the plant input ([`servolab::statespace::loop_gain`]), and its Bode diagram
//! ([`StateSpaceAnalysis::bode_figure`]) is Part I's ([`crate::single::bode_figure`]'s panels)
//! drawn from that L(z): the core's Bode grid and data
//! ([`servolab::design::evaluate::bode_data`]) and the core's margins
//! ([`servolab::lti::margins::margins`], the function `plant_input_loop` takes its GM and PM
//! from), so the figure's margins are the headline's.
//!
//! ```
//! use servolab::pipeline::state_space::GainChoice;
//! use servolab::statespace::design::{DesignSpec, design};
//! use servolab::statespace::realize::{motor_physical, zero_order_hold};
//! use servolab_report::single::AnalysisOptions;
//! use servolab_report::single_state_space::analyze_state_space;
//! let plant = zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), 0.04).unwrap();
//! let spec = DesignSpec::default(); // ζ 0.7, ωn 10 rad/s, full-state feedback
//! let gain = GainChoice::PolePlacement { poles: vec![] };
//! let options = AnalysisOptions { rig: None, ..AnalysisOptions::default() };
//! let a = analyze_state_space("N̄", gain, &design(&plant, &spec).unwrap(), &options).unwrap();
//! assert!(a.pole_figure().render().unwrap().csv.contains("closed-loop poles"));
//! let bode = a.bode_figure().unwrap().unwrap().render().unwrap();
//! assert!(bode.svg.contains("broken at the plant input") && bode.csv.contains("∠L"));
//! ```

use serde::Serialize;
use servolab::design::evaluate::{BodeData, bode_data};
use servolab::design::specs::SpecLimits;
use servolab::design::targets::{ZPlaneGrid, default_z_plane_grid};
use servolab::design::tune::Constraints;
use servolab::design::verdict::hold_error_counts;
use servolab::lab::evaluate::EvaluationOptions;
use servolab::lti::Discrete;
use servolab::lti::margins::{StabilityMargins, margins};
use servolab::pipeline::state_space::{
    GainChoice, StateSpaceOutcome, StateSpaceStructure, evaluate_state_space_on_rig, summary_row,
};
use servolab::simulate::LoopSamples;
use servolab::statespace::controller::StateSpaceController;
use servolab::statespace::design::Design;
use servolab::statespace::estimator::EstimatorKind;
use servolab::statespace::simulate::{SimulationOptions, SimulationRun, simulate};
use servolab::statespace::{ComplexValue, eigenvalues, mfile};
use servolab::trajectory::{Trajectory, TrajectorySpec, build_trajectory};

use crate::format;
use crate::plot::{Axis, Marker, Plot, Series, Style};
use crate::run::design::{RootLocusView, bode_plots_titled, step_samples_plot, with_grid};
use crate::single::{AnalysisOptions, Figure, Miss, bode_panels_figure, run_figure};
use crate::specs::{AdviceSetting, MissContext, in_words};

/// The command limit of the unit-step run, volts: far above any command of a unit step, so the
/// step is the linear closed loop's.
const STEP_COMMAND_LIMIT_V: f64 = 1.0e9;

/// One state-space design on its design model and, when asked, on the rig.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceAnalysis {
    /// The design with its structure, poles, predicted run and rig run, as `servolab run`
    /// holds a Part II design (its `file_name` is `<initials>ss….m`, the initials unknown here).
    pub outcome: StateSpaceOutcome,
    /// The closed loop's unit step on the design model (no limit: the linear loop).
    pub step: SimulationRun,
    /// The plant's poles (the eigenvalues of Φ).
    pub open_loop_poles: Vec<ComplexValue>,
    /// The reference.
    pub reference: Trajectory,
    /// The z-plane's ζ/ωn grid.
    #[serde(skip)]
    pub grid: ZPlaneGrid,
    /// The rig's name, or why it did not run.
    pub rig_name: String,
    /// The constraints the misses are judged by.
    pub constraints: Constraints,
    /// The command limit, ± volts.
    pub command_limit_v: f64,
}

/// The closed-loop stability of a Part II design: every pole of the state feedback and of the
/// estimator strictly inside the unit circle (as its `summary.json` row judges it).
fn poles_inside(outcome: &StateSpaceOutcome) -> bool {
    outcome
        .closed_loop_poles
        .iter()
        .chain(&outcome.estimator_poles)
        .all(|z| z.re.hypot(z.im) < 1.0)
}

/// Runs `design` (named `name`, its gain chosen as `gain`) on its design model over the brief's
/// reference, its unit step, and on the options' rig (module doc). A design without an
/// estimator does not run on the rig (the rig does not give its state).
///
/// # Errors
/// A loop that diverges on the model, a rig at another sample time, a failed rig run.
pub fn analyze_state_space(
    name: &str,
    gain: GainChoice,
    design: &Design,
    options: &AnalysisOptions,
) -> std::result::Result<StateSpaceAnalysis, servolab::Error> {
    let plant = &design.plant;
    let time_base = Discrete::new(plant.sample_time_s)?;
    let reference = build_trajectory(&TrajectorySpec::brief(), time_base)?;
    let limit = options.loop_options.command_limit_v;
    let run_options = SimulationOptions {
        command_limit_v: limit,
        initial_state: None,
    };
    let controller = StateSpaceController::new(design, &reference)?;
    let predicted = simulate(plant, &controller, &reference.position_counts, &run_options)?;
    let step = unit_step(design, &reference)?;
    let (lab, rig_name) = match (&options.rig, &design.estimator) {
        (Some((rig, name)), Some(_)) => {
            let evaluation = EvaluationOptions {
                command_limit_v: limit,
                travel_limit_counts: options.travel_limit_counts,
            };
            let lab = evaluate_state_space_on_rig(rig, design, &reference, &evaluation)?;
            (Some(lab), name.clone())
        }
        (Some(_), None) => (
            None,
            "rig (not run: full-state feedback needs the plant's state, which the rig does not \
             give; pick an estimator)"
                .into(),
        ),
        (None, _) => (None, "rig (not run)".into()),
    };
    let outcome = outcome_of(name, gain, design, predicted, lab)?;
    Ok(StateSpaceAnalysis {
        outcome,
        step,
        open_loop_poles: eigenvalues(&plant.phi)?
            .into_iter()
            .map(Into::into)
            .collect(),
        grid: default_z_plane_grid(plant.sample_time_s)?,
        reference,
        rig_name,
        constraints: options.constraints,
        command_limit_v: limit,
    })
}

/// The design with its structure and runs, as `servolab run` holds a Part II design.
fn outcome_of(
    name: &str,
    gain: GainChoice,
    design: &Design,
    predicted: SimulationRun,
    lab: Option<servolab::pipeline::state_space::StateSpaceLab>,
) -> std::result::Result<StateSpaceOutcome, servolab::Error> {
    let estimator = design.estimator.as_ref();
    let file_name = format!("<initials>{}", &mfile::file_name("x", design)?[1..]);
    let structure = StateSpaceStructure {
        name: name.into(),
        file: file_name.clone(),
        gain,
        estimator: estimator.map_or(EstimatorKind::None, |e| e.kind),
        estimator_gain_form: estimator.map(|e| e.form),
        estimator_source: match estimator.map(|e| e.kalman.is_some()) {
            Some(true) => "steady-state Kalman filter".into(),
            Some(false) => "placed estimator poles".into(),
            None => "no estimator".into(),
        },
        integral: design.integral.map(|(_, aw)| aw),
        feedforward: design.feedforward,
        friction_feedforward_v: design.friction_feedforward_v,
        description: mfile::structure_text(design),
    };
    Ok(StateSpaceOutcome {
        name: name.into(),
        file_name,
        structure,
        gain: design.gain.iter().copied().collect(),
        integral_gain: design.integral.map(|(ki, _)| ki),
        nbar: design.nbar,
        estimator_gain: estimator.map_or(Vec::new(), |e| e.gain.iter().copied().collect()),
        closed_loop_poles: design.closed_loop_poles.clone(),
        estimator_poles: estimator.map_or(Vec::new(), |e| e.poles.clone()),
        riccati_relative_residual: design.riccati_relative_residual,
        plant_input_loop: servolab::statespace::loop_gain::plant_input_loop(design).ok(),
        predicted,
        estimator_start_error: Vec::new(),
        lab,
        ensemble: None,
        design: design.clone(),
    })
}

/// The loop's response to r(k) = 1 count from k = 0 over the reference's length, on the design
/// model without a limit.
fn unit_step(
    design: &Design,
    reference: &Trajectory,
) -> std::result::Result<SimulationRun, servolab::Error> {
    let n = reference.len();
    let step = Trajectory {
        time_base: reference.time_base,
        time_s: reference.time_s.clone(),
        position_counts: vec![1.0; n],
        velocity_counts_per_s: vec![0.0; n],
        acceleration_counts_per_s2: vec![0.0; n],
    };
    let controller = StateSpaceController::new(design, &step)?;
    let options = SimulationOptions {
        command_limit_v: STEP_COMMAND_LIMIT_V,
        initial_state: None,
    };
    simulate(&design.plant, &controller, &step.position_counts, &options)
}

fn points(values: &[ComplexValue]) -> (Vec<f64>, Vec<f64>) {
    values.iter().map(|z| (z.re, z.im)).unzip()
}

impl StateSpaceAnalysis {
    fn pole_plot(&self, view: RootLocusView) -> Plot {
        let name = &self.outcome.name;
        let (x, y, title) = match view {
            RootLocusView::Full => {
                let (x, y) = crate::run::identification::z_axes();
                (x, y, format!("{name}: poles"))
            }
            RootLocusView::NearOne => (
                Axis::linear("Re z (dimensionless)").with_range(0.5, 1.1),
                Axis::linear("Im z (dimensionless)").with_range(-0.3, 0.3),
                format!("{name}: poles near z = 1"),
            ),
        };
        // No legend over the poles: the markers are said in the figure's words (pole_figure).
        let plot = Plot::new(x, y)
            .titled(&title)
            .square(310)
            .without_legend()
            .with_series(crate::run::identification::unit_circle());
        let mut plot = with_grid(plot, &self.grid, view);
        let series = [
            ("plant poles", &self.open_loop_poles, Marker::Cross, 7),
            (
                "closed-loop poles",
                &self.outcome.closed_loop_poles,
                Marker::Square,
                1,
            ),
            (
                "estimator poles",
                &self.outcome.estimator_poles,
                Marker::Circle,
                2,
            ),
        ];
        for (label, values, marker, color) in series {
            let (re, im) = points(values);
            plot = plot.with_series(
                Series::line(label, re, im)
                    .styled(Style::Points(marker))
                    .colored(color),
            );
        }
        plot
    }

    /// The z-plane on the unit disk and near z = 1: the plant's poles (×, grey), the
    /// closed-loop poles of the state feedback (■, the integrator's included) and the
    /// estimator-error poles (○) on the ζ/ωn grid; no legend, so say the markers beside it.
    pub fn pole_figure(&self) -> Figure {
        Figure {
            panels: vec![
                self.pole_plot(RootLocusView::Full),
                self.pole_plot(RootLocusView::NearOne),
            ],
            columns: 2,
        }
    }

    /// The Bode data and the margins of L(z), the loop broken at the plant input (the outcome's
    /// `plant_input_loop`): the core's grid and data of L and of T = L/(1 + L), and the core's
    /// margins of that L (module doc). `None` when that loop could not be formed (the
    /// headline's margins are then absent too).
    ///
    /// # Errors
    /// A loop whose closed loop, frequency response or margins cannot be computed.
    pub fn plant_input_bode(
        &self,
    ) -> std::result::Result<Option<(BodeData, StabilityMargins)>, servolab::Error> {
        let Some(at_input) = &self.outcome.plant_input_loop else {
            return Ok(None);
        };
        let l = &at_input.loop_gain;
        Ok(Some((bode_data(l, &l.unity_feedback()?)?, margins(l)?)))
    }

    /// The Bode diagram of [`StateSpaceAnalysis::plant_input_bode`], drawn as Part I draws
    /// D G's: |L| and |T| with the crossovers, and ∠L with the phase margin, the loop's Ms in
    /// the first panel's title. `None` without that loop.
    ///
    /// # Errors
    /// As [`StateSpaceAnalysis::plant_input_bode`].
    pub fn bode_figure(&self) -> std::result::Result<Option<Figure>, servolab::Error> {
        let (Some((bode, m)), Some(at_input)) =
            (self.plant_input_bode()?, &self.outcome.plant_input_loop)
        else {
            return Ok(None);
        };
        let panels = bode_plots_titled(
            &bode,
            &m,
            [
                "loop broken at the plant input: L and T",
                "phase of L (broken at the plant input)",
            ],
        );
        Ok(Some(bode_panels_figure(
            panels,
            Some(at_input.sensitivity_peak),
        )))
    }

    /// The closed loop's unit step on the design model.
    pub fn step_figure(&self) -> Figure {
        let s = &self.step.samples;
        Figure {
            panels: vec![step_samples_plot(
                &s.time_s,
                &s.output_counts,
                &self.outcome.name,
            )],
            columns: 1,
        }
    }

    /// Tracking, error and command v with the ±limit band: predicted and on the rig.
    pub fn run_figure(&self) -> Figure {
        run_figure(
            &self.outcome.name,
            (&self.reference.time_s, &self.reference.position_counts),
            Some(&self.outcome.predicted.samples),
            self.outcome
                .lab
                .as_ref()
                .map(|l| (self.rig_name.as_str(), &l.samples)),
            self.command_limit_v,
        )
    }

    /// Whether every closed-loop and estimator pole is inside the unit circle.
    pub fn closed_loop_stable(&self) -> bool {
        poles_inside(&self.outcome)
    }

    /// The figures table (figure, predicted, on the rig), the rows of Part I's table that a
    /// state-space design has.
    pub fn figures_table(&self) -> Vec<Vec<String>> {
        let opt = format::optional;
        let p = &self.outcome.predicted.metrics;
        let lab = self.outcome.lab.as_ref();
        let m = lab.map(|l| l.metrics);
        let hold = |s: &LoopSamples| hold_error_counts(s, servolab::pipeline::HOLD_S);
        let yes_no = |b: bool, yes: &str, no: &str| if b { yes } else { no }.to_string();
        let at_input = self.outcome.plant_input_loop.as_ref();
        vec![
            vec![
                "RMS error (counts)".into(),
                format::number(p.rms_error_counts, 4),
                opt(m.map(|m| m.rms_error_counts), 4),
            ],
            vec![
                "max |e| (counts)".into(),
                format::number(p.max_abs_error_counts, 4),
                opt(m.map(|m| m.max_abs_error_counts), 4),
            ],
            vec![
                "peak |v|, unclipped (V)".into(),
                format::number(p.peak_command_v, 4),
                opt(m.map(|m| m.peak_command_v), 4),
            ],
            vec![
                "saturated (% of samples)".into(),
                format::number(100.0 * p.saturated_fraction, 3),
                opt(m.map(|m| 100.0 * m.saturated_fraction), 3),
            ],
            vec![
                "chatter (V)".into(),
                format::number(p.chatter_v, 4),
                opt(m.map(|m| m.chatter_v), 4),
            ],
            vec![
                "closed loop stable (feedback and estimator poles)".into(),
                yes_no(self.closed_loop_stable(), "yes", "NO"),
                "—".into(),
            ],
            vec![
                "|GM| at the plant input (dB)".into(),
                opt(at_input.and_then(|l| l.gain_margin_db).map(f64::abs), 3),
                "—".into(),
            ],
            vec![
                "PM at the plant input (°)".into(),
                opt(at_input.and_then(|l| l.phase_margin_deg), 3),
                "—".into(),
            ],
            vec![
                "Ms at the plant input".into(),
                opt(at_input.map(|l| l.sensitivity_peak), 3),
                "—".into(),
            ],
            vec![
                "beam hit the bumpers".into(),
                "—".into(),
                lab.map_or("—".into(), |l| yes_no(l.travel.exceeded, "YES", "no")),
            ],
            vec![
                "mean |e| over the final hold (counts)".into(),
                opt(hold(&self.outcome.predicted.samples), 4),
                opt(lab.and_then(|l| hold(&l.samples)), 4),
            ],
        ]
    }

    /// Every specification the design misses: those of its `summary.json` row (module doc)
    /// under this analysis's constraints, in words.
    pub fn misses(&self) -> Vec<Miss> {
        let limits = SpecLimits::from_constraints(&self.constraints);
        let row = summary_row(&self.outcome, &limits, &self.reference.position_counts);
        in_words(
            &row.missed_specs,
            &MissContext {
                constraints: &self.constraints,
                lab_name: self.outcome.lab.as_ref().map(|_| self.rig_name.as_str()),
                setting: AdviceSetting::SingleController,
            },
        )
    }
}
