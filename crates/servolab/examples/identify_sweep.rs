//! Identification on the virtual rig, per experiment kind and seed: the recommended model's K and
//! p of K/(s(s + p)) against the rig's, its real zeros above 1 and the travel.
//!
//! `cargo run --release -p servolab --example identify_sweep -- KIND [VARY] [FIRST LAST] [SWITCH…]`
//! KIND: brief | zero-mean | closed-loop; SWITCH: no-dry | no-mode | continuous | table.

use servolab::identify::{Feedback, IdentifyOptions, Traces, identify};
use servolab::lab::experiment::{
    ExperimentDesign, ExperimentKind, closed_loop_feedback, run_experiments_of, travel_counts,
};
use servolab::lab::rig::{DryFriction, EncoderReading, RigParameters, StructuralModeModel};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = match args.first().map(String::as_str) {
        Some("zero-mean") => ExperimentKind::ZeroMean,
        Some("closed-loop") => ExperimentKind::ClosedLoop,
        _ => ExperimentKind::Brief,
    };
    let vary: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let first: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let last: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(first);
    let has = |s: &str| args.iter().any(|a| a == s);
    for seed in first..=last {
        let mut rig = RigParameters::default().vary(vary, seed).unwrap();
        if has("no-dry") {
            rig.friction.dry = DryFriction::None;
        }
        if has("no-mode") {
            rig.structural_mode.model = StructuralModeModel::None;
        }
        if has("continuous") {
            rig.encoder.reading = EncoderReading::Continuous;
        }
        let set = run_experiments_of(kind, &rig, &ExperimentDesign::default(), seed).unwrap();
        let feedback = match kind {
            ExperimentKind::ClosedLoop => closed_loop_feedback(),
            _ => Feedback::OpenLoop,
        };
        let options = IdentifyOptions {
            feedback,
            traces: Traces::Off,
            ..IdentifyOptions::default()
        };
        let id = identify(&set, &options).unwrap();
        let k_true = rig.amplifier.gain_a_per_v * rig.motor.torque_constant_n_m_per_a
            / rig.motor.inertia_kg_m2
            * rig.encoder.counts_per_rad();
        let p_true = rig.friction.viscous_n_m_s_per_rad / rig.motor.inertia_kg_m2;
        let m = id.recommended();
        let r = &m.reading;
        let (k, p) = match (r.velocity_gain_counts_per_s_per_v, r.time_constant_s) {
            (Some(kv), Some(tau)) => (kv / tau, 1.0 / tau),
            _ => (f64::NAN, f64::NAN),
        };
        let zeros: Vec<String> = m
            .zeros_z
            .iter()
            .filter(|z| z.im == 0.0 && z.re > 1.0)
            .map(|z| format!("{:.2}", z.re))
            .collect();
        let travel = travel_counts(&set)
            .iter()
            .map(|t| t.max_abs_counts)
            .fold(0.0, f64::max);
        println!(
            "seed {seed:2} {:8} K {:+6.2} % p {:+7.2} % zeros>1 [{}] travel {travel:.0} coulomb {:.3} motion {}/{}/{} mode {:?}",
            m.label,
            100.0 * (k / k_true - 1.0),
            100.0 * (p / p_true - 1.0),
            zeros.join(" "),
            id.friction.coulomb_v.unwrap_or(f64::NAN),
            id.friction.motion.forward_samples,
            id.friction.motion.backward_samples,
            id.friction.motion.rest_samples,
            id.mode_model_label
        );
        if has("table") {
            for (row, model) in id.table.iter().zip(&id.models) {
                let rr = &model.reading;
                let (k, p) = match (rr.velocity_gain_counts_per_s_per_v, rr.time_constant_s) {
                    (Some(kv), Some(tau)) => (kv / tau, 1.0 / tau),
                    _ => (f64::NAN, f64::NAN),
                };
                let fits: Vec<String> = model
                    .validation
                    .iter()
                    .map(|v| {
                        format!(
                            "{} {:.1}",
                            v.experiment,
                            v.velocity_fit_pct.unwrap_or(f64::NAN)
                        )
                    })
                    .collect();
                println!(
                    "   {:8} score {:>8.2} [{}] sensible {:5} K {:+7.2} % p {:+8.2} % {}",
                    row.label,
                    model.score_pct.unwrap_or(f64::NAN),
                    fits.join(", "),
                    model.physical.sensible,
                    100.0 * (k / k_true - 1.0),
                    100.0 * (p / p_true - 1.0),
                    model.physical.reasons.join("; ")
                );
            }
        }
    }
}
