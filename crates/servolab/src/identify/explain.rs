//! The identification in sentences a student could put in the semester report: the chosen
//! model and its physical reading, the friction found, the mode found, and why the others were
//! rejected. Built from the numbers of [`Identification`], so a report only prints them.

use crate::identify::structure::FrictionTerm;
use crate::identify::{Identification, IdentifiedModel, Method};

/// The sentences, in report order (see the module doc).
pub fn explain(id: &Identification) -> Vec<String> {
    let m = id.recommended();
    let mut out = vec![
        chosen_sentence(id, m),
        format!("Data and method: {}.", id.method),
    ];
    out.extend(reading_sentence(m));
    out.push(friction_sentence(id));
    out.push(mode_sentence(id));
    out.push(format!(
        "Its residual tests on the validation data: {}.",
        table_words(id, &m.label)
    ));
    out.extend(rejected_sentence(id));
    out.push(format!("Selection: {}.", id.recommendation.explanation));
    out
}

fn chosen_sentence(id: &Identification, m: &IdentifiedModel) -> String {
    let method = match m.fit.method {
        Method::Arx => "ARX (least squares)",
        Method::OutputError => "output error",
    };
    let validation = if id.validation_experiments.is_empty() {
        "no independent experiment (the score is on the estimation data)".to_string()
    } else {
        id.validation_experiments.join(", ")
    };
    format!(
        "The recommended model is {} ({method}; {}), fitted on {} and validated on {validation}.",
        m.label,
        m.fit.structure.describe(),
        id.estimation
    )
}

fn reading_sentence(m: &IdentifiedModel) -> Option<String> {
    let r = &m.reading;
    let k = r.velocity_gain_counts_per_s_per_v?;
    let sentence = match r.time_constant_s {
        Some(tau) => format!(
            "It reads G(s) = K/(s(s + p)) with K = {:.0} counts/s² per V and p = {:.3} rad/s \
             (mechanical time constant {tau:.2} s, velocity gain {k:.0} counts/s per V)",
            k / tau,
            1.0 / tau
        ),
        None => format!("It reads G(s) = K/s with K = {k:.0} counts/s per V (no viscous lag)"),
    };
    let zeros: Vec<String> = m
        .zeros_z
        .iter()
        .map(|z| crate::identify::format_complex(*z))
        .collect();
    let zeros = if zeros.is_empty() {
        "no finite zero".to_string()
    } else {
        format!("zeros at z = {}", zeros.join(", "))
    };
    Some(format!("{sentence}; {zeros}."))
}

fn friction_sentence(id: &Identification) -> String {
    let f = &id.friction;
    let mut s = format!("Friction: {}.", f.reason);
    match (f.term, f.coulomb_v, f.coulomb_std_dev_v) {
        (FrictionTerm::None, _, _) => s.push_str(" The models carry no friction term."),
        (_, Some(v), Some(sd)) => {
            let verdict = if f.significant == Some(true) {
                "significant at 99 %"
            } else {
                "not distinguishable from zero at 99 %: the data show no friction"
            };
            s.push_str(&format!(
                " The estimated Coulomb friction is {v:.3} V ± {sd:.1e} V of equivalent input \
                 ({verdict})."
            ));
        }
        _ => s.push_str(" The recommended model has no friction estimate."),
    }
    match f.static_v {
        Some(v) => s.push_str(&format!(
            " The shaft stayed at rest under commands up to {v:.3} V and broke away above: \
             static friction is at least {v:.3} V."
        )),
        None => s.push_str(
            " The data show no breakaway from rest, so static friction cannot be estimated.",
        ),
    }
    s
}

fn mode_sentence(id: &Identification) -> String {
    // The mode model is chosen for such a mode (`select`); finding none here is read as no mode.
    let found = id.mode_model().and_then(|m| {
        m.reading
            .modes
            .iter()
            .find(|md| md.damping_ratio <= crate::identify::MODE_DAMPING_LIMIT)
            .map(|mode| (m, mode))
    });
    match found {
        Some((m, mode)) => format!(
            "The data show a structural mode: {} finds it at {:.2} Hz with damping ratio \
             {:.3}; a controller must not excite it, so designs are checked on that model \
             too.",
            m.label, mode.natural_frequency_hz, mode.damping_ratio
        ),
        None => "No physically sensible model finds a lightly damped mode (ζ ≤ 0.2): the data \
                 do not show a structural resonance."
            .into(),
    }
}

fn table_words<'a>(id: &'a Identification, label: &str) -> &'a str {
    id.table
        .iter()
        .find(|r| r.label == label)
        .map_or("none", |r| r.residuals_in_words.as_str())
}

fn rejected_sentence(id: &Identification) -> Option<String> {
    let rejected: Vec<String> = id
        .models
        .iter()
        .filter(|m| !m.physical.sensible)
        .map(|m| {
            format!(
                "{} ({})",
                m.label,
                m.physical.reasons.first().map_or("", String::as_str)
            )
        })
        .collect();
    (!rejected.is_empty()).then(|| {
        format!(
            "Rejected as not physically sensible ({} of {}): {}.",
            rejected.len(),
            id.models.len(),
            rejected.join("; ")
        )
    })
}
