//! Judging a design: its [`Score`] over the model set against the [`Constraints`], and which
//! constraint binds ([`Score::bindings`]).

use serde::{Deserialize, Serialize};

use super::TuneOptions;
use super::loop_figures::{LoopFigures, ModelGrid};
use crate::controller::Controller;
use crate::error::Result;
use crate::lti::{Discrete, TransferFunction};
use crate::simulate::{LoopOptions, Simulation};

/// Worst case or mean over the model set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robustness {
    /// The largest RMS over the models (and every constraint on every model).
    WorstCase,
    /// The mean RMS (constraints still on every model).
    Mean,
}

/// The constraints of the module doc, each on every model of the set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Constraints {
    /// Peak unclipped command, volts.
    pub max_peak_command_v: f64,
    /// Minimum |gain margin|, dB.
    pub min_gain_margin_db: f64,
    /// Minimum phase margin, degrees.
    pub min_phase_margin_deg: f64,
    /// Maximum chatter, volts.
    pub max_chatter_v: f64,
    /// Maximum sensitivity peak Ms = max |1/(1 + L)| on the frequency grid.
    pub max_sensitivity_peak: f64,
    /// Maximum complementary sensitivity peak Mt = max |L/(1 + L)| on the frequency grid.
    pub max_complementary_sensitivity_peak: f64,
    /// Maximum RMS of the command caused by ±½-count encoder quantization, volts.
    pub max_noise_command_v: f64,
}

impl Default for Constraints {
    /// The defaults and why: the ±4 V limit of the brief;
    /// Ms ≤ 2 (6 dB), the usual robustness bound, which implies |GM| ≥ 6 dB and PM ≥ 29° at
    /// every crossover; GM ≥ 6 dB and PM ≥ 30° stated beside it (the 40° of earlier versions
    /// bound at the crossovers the beam mode adds, where Ms is the better judge); Mt ≤ 2 (the
    /// closed loop amplifies no frequency more than 6 dB); chatter ≤ 0.05 V; quantization noise
    /// ≤ 0.05 V RMS (20 of the D/A's 2.4 mV steps).
    fn default() -> Self {
        Constraints {
            max_peak_command_v: crate::brief::COMMAND_LIMIT_V,
            min_gain_margin_db: 6.0,
            min_phase_margin_deg: 30.0,
            max_chatter_v: 0.05,
            max_sensitivity_peak: 2.0,
            max_complementary_sensitivity_peak: 2.0,
            max_noise_command_v: 0.05,
        }
    }
}

/// A design's figures over the model set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// The objective: [`Score::rms_error_counts`] plus the hold-error weight times
    /// [`Score::hold_error_counts`], counts.
    pub objective: f64,
    /// Worst-case or mean RMS over the models, counts.
    pub rms_error_counts: f64,
    /// RMS on each model, counts.
    pub rms_per_model_counts: Vec<f64>,
    /// Largest peak |v| over the models, volts.
    pub peak_command_v: f64,
    /// Largest chatter over the models, volts.
    pub chatter_v: f64,
    /// Smallest |gain margin| over the models, dB (`None`: infinite).
    pub gain_margin_db: Option<f64>,
    /// Smallest phase margin over the models, degrees (`None`: no crossover).
    pub phase_margin_deg: Option<f64>,
    /// Largest sensitivity peak Ms over the models.
    pub sensitivity_peak: f64,
    /// Largest complementary sensitivity peak Mt over the models.
    pub complementary_sensitivity_peak: f64,
    /// Largest command noise from encoder quantization over the models, volts RMS.
    pub noise_command_v: f64,
    /// Largest |error| a load step of the identified Coulomb size leaves at the end of the hold,
    /// over the models, counts (0 without a load step).
    pub hold_error_counts: f64,
    /// Largest closed-loop pole magnitude over the models.
    pub spectral_radius: f64,
    /// Whether every constraint holds.
    pub feasible: bool,
}

/// A constraint's name and how close a design is to its limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Binding {
    /// The constraint, e.g. `"Ms ≤ 2"`.
    pub constraint: String,
    /// The design's figure against the limit, e.g. `"Ms 1.998 (limit 2)"`.
    pub figure: String,
    /// Slack as a fraction of the limit (negative: missed).
    pub slack_fraction: f64,
}

impl Score {
    /// Every constraint with its slack, tightest first.
    pub fn bindings(&self, c: &Constraints) -> Vec<Binding> {
        let upper = |name: &str, value: f64, limit: f64, unit: &str| Binding {
            constraint: format!("{name} ≤ {limit}{unit}"),
            figure: format!("{name} {value:.4}{unit} (limit {limit}{unit})"),
            slack_fraction: (limit - value) / limit.abs().max(f64::MIN_POSITIVE),
        };
        let lower = |name: &str, value: Option<f64>, limit: f64, unit: &str| {
            value.map(|v| Binding {
                constraint: format!("{name} ≥ {limit}{unit}"),
                figure: format!("{name} {v:.4}{unit} (limit {limit}{unit})"),
                slack_fraction: (v - limit) / limit.abs().max(f64::MIN_POSITIVE),
            })
        };
        let mut all = vec![
            upper("peak |v|", self.peak_command_v, c.max_peak_command_v, " V"),
            upper("chatter", self.chatter_v, c.max_chatter_v, " V"),
            upper("Ms", self.sensitivity_peak, c.max_sensitivity_peak, ""),
            upper(
                "Mt",
                self.complementary_sensitivity_peak,
                c.max_complementary_sensitivity_peak,
                "",
            ),
            upper("noise", self.noise_command_v, c.max_noise_command_v, " V"),
        ];
        all.extend(lower(
            "|GM|",
            self.gain_margin_db,
            c.min_gain_margin_db,
            " dB",
        ));
        all.extend(lower(
            "PM",
            self.phase_margin_deg,
            c.min_phase_margin_deg,
            "°",
        ));
        all.sort_by(|a, b| a.slack_fraction.total_cmp(&b.slack_fraction));
        all
    }
}

/// The constraints' slacks in one fixed order (≥ 0: met): stability, peak, chatter, |GM|, PM,
/// Ms, Mt, noise.
pub(crate) fn slacks(s: &Score, c: &Constraints) -> [f64; 8] {
    [
        1.0 - 1e-9 - s.spectral_radius,
        (c.max_peak_command_v - s.peak_command_v).max(-1e6),
        c.max_chatter_v - s.chatter_v,
        s.gain_margin_db.map_or(1.0, |g| g - c.min_gain_margin_db),
        s.phase_margin_deg
            .map_or(1.0, |p| p - c.min_phase_margin_deg),
        c.max_sensitivity_peak - s.sensitivity_peak,
        c.max_complementary_sensitivity_peak - s.complementary_sensitivity_peak,
        c.max_noise_command_v - s.noise_command_v,
    ]
}

/// Gain factors tried, in order, on a given start that misses a constraint.
const GAIN_BACK_OFF: [f64; 6] = [0.9999, 0.999, 0.995, 0.99, 0.98, 0.95];

/// Scores designs over the model set: the trajectory run by the single-run simulator and the
/// loop figures on each model's frequency grid ([`super::loop_figures`]).
pub(crate) struct Judge<'a> {
    pub(crate) models: &'a [TransferFunction<Discrete>],
    grids: Vec<ModelGrid>,
    pub(crate) reference: &'a [f64],
    pub(crate) loop_options: &'a LoopOptions,
    pub(crate) options: &'a TuneOptions,
    /// Samples of the reference's final hold (where the load step acts).
    hold_samples: usize,
}

impl<'a> Judge<'a> {
    pub(crate) fn new(
        models: &'a [TransferFunction<Discrete>],
        reference: &'a [f64],
        loop_options: &'a LoopOptions,
        options: &'a TuneOptions,
    ) -> Result<Self> {
        let grids = models.iter().map(ModelGrid::new).collect::<Result<_>>()?;
        let last = reference.last().copied().unwrap_or(0.0);
        let hold_samples = reference.iter().rev().take_while(|&&r| r == last).count();
        Ok(Judge {
            models,
            grids,
            reference,
            loop_options,
            options,
            hold_samples,
        })
    }

    pub(crate) fn constraints_text(&self) -> String {
        let c = &self.options.constraints;
        format!(
            "stable, peak |v| ≤ {} V, GM ≥ {} dB, PM ≥ {}°, Ms ≤ {}, Mt ≤ {}, chatter ≤ {} V, \
             quantization noise ≤ {} V",
            c.max_peak_command_v,
            c.min_gain_margin_db,
            c.min_phase_margin_deg,
            c.max_sensitivity_peak,
            c.max_complementary_sensitivity_peak,
            c.max_chatter_v,
            c.max_noise_command_v
        )
    }

    pub(crate) fn combine(&self, values: impl Iterator<Item = f64>) -> f64 {
        let values: Vec<f64> = values.collect();
        match self.options.robustness {
            Robustness::WorstCase => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Robustness::Mean => values.iter().sum::<f64>() / values.len() as f64,
        }
    }

    /// Every figure of one design over the model set.
    pub(crate) fn score(&self, controller: &Controller) -> Result<Score> {
        self.score_given(controller, None)
    }

    /// [`Judge::score`], with the frequency figures on each model's grid already computed
    /// ([`Judge::frequency_pass`]) when `on_grids` is given.
    pub(crate) fn score_given(
        &self,
        controller: &Controller,
        on_grids: Option<Vec<LoopFigures>>,
    ) -> Result<Score> {
        let mut on_grids = on_grids.map(Vec::into_iter);
        let mut rms = Vec::new();
        let (mut peak, mut chatter, mut completed) = (0.0f64, 0.0f64, true);
        let mut f = Vec::with_capacity(self.models.len());
        for (model, grid) in self.models.iter().zip(&self.grids) {
            let (_, metrics) =
                Simulation::new(model, controller, self.loop_options)?.figures(self.reference)?;
            match metrics {
                Some(m) => {
                    rms.push(m.rms_error_counts);
                    peak = peak.max(m.peak_command_v);
                    chatter = chatter.max(m.chatter_v);
                }
                None => completed = false,
            }
            let on_grid = on_grids.as_mut().and_then(Iterator::next);
            f.push(grid.figures_given(
                controller,
                on_grid,
                self.options.load_step_v,
                self.hold_samples,
            )?);
        }
        let max_of = |g: fn(&LoopFigures) -> f64| f.iter().map(g).fold(0.0, f64::max);
        let min_of = |g: fn(&LoopFigures) -> Option<f64>| f.iter().filter_map(g).reduce(f64::min);
        let rms_combined = if completed {
            self.combine(rms.iter().copied())
        } else {
            f64::INFINITY
        };
        let hold = max_of(|f| f.hold_error_counts);
        let mut score = Score {
            objective: rms_combined + self.options.hold_error_weight * hold,
            rms_error_counts: rms_combined,
            rms_per_model_counts: rms,
            peak_command_v: peak,
            chatter_v: chatter,
            gain_margin_db: min_of(|f| f.gain_margin_db),
            phase_margin_deg: min_of(|f| f.phase_margin_deg),
            sensitivity_peak: max_of(|f| f.sensitivity_peak),
            complementary_sensitivity_peak: max_of(|f| f.complementary_sensitivity_peak),
            noise_command_v: max_of(|f| f.noise_command_v),
            hold_error_counts: hold,
            spectral_radius: max_of(|f| f.spectral_radius),
            feasible: false,
        };
        score.feasible =
            completed && score.spectral_radius < 1.0 && self.bindings_hold(&score, true);
        Ok(score)
    }

    /// The frequency figures on each model's grid, or `None` when they alone already miss a
    /// constraint on some model or the loop is surely unstable on one (the cheap tests the
    /// screening makes before the full [`Judge::score_given`], which then reuses the figures).
    pub(crate) fn frequency_pass(
        &self,
        controller: &Controller,
    ) -> Result<Option<Vec<LoopFigures>>> {
        let c = &self.options.constraints;
        let (ms, mt) = (c.max_sensitivity_peak, c.max_complementary_sensitivity_peak);
        for grid in &self.grids {
            if grid.peaks_exceed(controller, ms, mt)? || grid.surely_unstable(controller)? {
                return Ok(None);
            }
        }
        let mut figures = Vec::with_capacity(self.grids.len());
        for grid in &self.grids {
            let f = grid.frequency_figures(controller)?;
            let misses = f.sensitivity_peak > c.max_sensitivity_peak
                || f.complementary_sensitivity_peak > c.max_complementary_sensitivity_peak
                || f.noise_command_v > c.max_noise_command_v
                || f.gain_margin_db.is_some_and(|g| g < c.min_gain_margin_db)
                || f.phase_margin_deg
                    .is_some_and(|p| p < c.min_phase_margin_deg);
            if misses {
                return Ok(None);
            }
            figures.push(f);
        }
        Ok(Some(figures))
    }

    /// Whether every constraint but stability holds (the peak limit only `with_peak`).
    pub(crate) fn bindings_hold(&self, score: &Score, with_peak: bool) -> bool {
        let s = slacks(score, &self.options.constraints);
        score.objective.is_finite()
            && s[1..]
                .iter()
                .enumerate()
                .all(|(i, &x)| x >= 0.0 || (!with_peak && i == 0))
    }

    /// A given start as it is when feasible, else the first of its gain backed off by
    /// [`GAIN_BACK_OFF`] that is (a smaller form's optimum sits on a margin or peak constraint,
    /// and its embedding in a larger form misses it by a hair), else as it is.
    pub(crate) fn backed_off(&self, start: Controller, s: Score) -> Result<(Controller, Score)> {
        if s.feasible {
            return Ok((start, s));
        }
        for factor in GAIN_BACK_OFF {
            let c = start.with_gain(start.gain() * factor);
            let t = self.score(&c)?;
            if t.feasible {
                return Ok((c, t));
            }
        }
        Ok((start, s))
    }
}
