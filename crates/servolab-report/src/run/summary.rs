//! The one-screen summary at the top of the report: the chosen model in words, the submitted
//! controllers with every missed specification flagged, the files to hand in and what to try
//! next. Each sentence is made from the figures of the table beside it.

use servolab::design::specs::SpecLimits;
use servolab::export::controller_files::{DesignMethod, MFile};
use servolab::identify::structure::{Method, Variant};
use servolab::pipeline::{CONTROLLERS_FOLDER, DataSource, DesignOutcome, LabRig, RunResult};

use super::{lab_label, lab_rig_name};
use crate::format;
use crate::html::{Block, Section, Table};
use crate::specs::{AdviceSetting, Miss, MissContext, in_words};

/// The line under the title: where the data came from and what the lab figures are.
pub(super) fn lead(r: &RunResult) -> String {
    let data = match &r.data_source {
        DataSource::Rig { sidecar } if sidecar.variation_fraction == 0.0 => {
            "Data: the identification experiments of the built-in virtual rig (nominal parameters)."
                .to_string()
        }
        DataSource::Rig { sidecar } => format!(
            "Data: the identification experiments of a virtual rig whose parameters differ from nominal by up to ±{} % (rig number {}).",
            format::number(100.0 * sidecar.variation_fraction, 3),
            sidecar.seed
        ),
        DataSource::File { path } => format!("Data: {}.", path.display()),
    };
    let lab = match r.lab_rig {
        Some(LabRig::DataRig) => {
            "Every design is also run on the virtual rig that made the data (friction, quantization, saturation, the beam mode): “lab” figures (lab RMS, lab peak |v|, lab hold error) are that run's, measured against predicted.".to_string()
        }
        Some(LabRig::Generic) => format!(
            "“Lab” figures (lab RMS, lab peak |v|, lab hold error) come from a GENERIC virtual rig sampled at T = {} s (the data's sample time), not from the hardware that produced your data: read them as indicative only.",
            r.lab_sample_time_s.unwrap_or(r.trajectory.sample_time_s())
        ),
        None => {
            "The designs were not run on a rig (your own data: servolab does not know your hardware).".to_string()
        }
    };
    format!("servolab {}. {data} {lab}", r.version)
}

/// Every specification `d` misses ([`DesignOutcome::missed_specs`], the core's one check,
/// with the run's limits), in words with what to try.
pub(super) fn misses(r: &RunResult, d: &DesignOutcome) -> Vec<Miss> {
    let constraints = &r.config.design.constraints;
    let missed = d.missed_specs(
        &SpecLimits::from_constraints(constraints),
        &r.trajectory.position_counts,
    );
    in_words(
        &missed,
        &MissContext {
            constraints,
            lab_name: d.lab.as_ref().map(|_| lab_rig_name(r)),
            setting: if r
                .designs
                .iter()
                .any(|t| t.kind == d.kind && t.method == DesignMethod::Tuned)
            {
                AdviceSetting::RunWithTuned
            } else {
                AdviceSetting::RunWithoutTuned
            },
        },
    )
}

/// The chosen model in words: its structure, G(z) and its physical reading.
fn model_in_words(r: &RunResult) -> String {
    let id = &r.identification;
    let row = id.table.iter().find(|t| t.recommended);
    let structure = row.map_or(String::new(), |t| {
        format!(
            ", {} model of order {}{}",
            match t.method {
                Method::Arx => "a least-squares ARX",
                Method::OutputError => "an output-error",
            },
            t.order,
            match t.variant {
                Variant::Free => "",
                Variant::IntegratorImposed => " with the integrator imposed at z = 1",
            }
        )
    });
    let reading = &id.recommended().reading;
    let physical = match (
        reading.velocity_gain_counts_per_s_per_v,
        reading.time_constant_s,
    ) {
        (Some(k), Some(tau)) => format!(
            ", read as K/(s(τs + 1)) with K = {} counts/s/V and τ = {} s",
            format::number(k, 4),
            format::number(tau, 4)
        ),
        _ => String::new(),
    };
    format!(
        "Chosen model: {}{structure}: G(z) = {}{physical}.",
        id.recommendation.label, r.model.plant
    )
}

fn parameters(d: &DesignOutcome) -> String {
    d.predicted
        .controller
        .parameters()
        .iter()
        .map(|(n, v)| format!("{n} = {}", format::number(*v, 5)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The summary section (`id="summary"`), shown before the table of contents.
pub(super) fn section(r: &RunResult) -> Section {
    let lab = lab_label(r);
    let submitted: Vec<&DesignOutcome> = r.designs.iter().filter(|d| d.submitted).collect();
    let rows = submitted
        .iter()
        .map(|d| {
            let p = &d.predicted;
            let missed: Vec<String> = misses(r, d).into_iter().map(|m| m.what).collect();
            vec![
                d.label(),
                d.kind.formula().to_string(),
                parameters(d),
                format::optional(p.rms_error_counts, 4),
                format::optional(d.lab.as_ref().map(|l| l.metrics.rms_error_counts), 4),
                format::optional(p.peak_command_v, 3),
                format::optional(p.margins.gain_margin.map(|g| g.gain_margin_db.abs()), 3),
                format::optional(p.margins.phase_margin.map(|g| g.phase_margin_deg), 3),
                if missed.is_empty() {
                    "none".into()
                } else {
                    format!("✗ {}", missed.join("; "))
                },
            ]
        })
        .collect();
    let header = [
        "controller",
        "D(z)",
        "parameters",
        "predicted RMS (counts)",
        &format!("{lab} RMS (counts)"),
        "peak |v| (V)",
        "GM (dB)",
        "PM (°)",
        "missed specifications",
    ];
    let c = &r.config.design.constraints;
    let mut blocks = vec![
        Block::Paragraph(model_in_words(r)),
        Block::Table(Table {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
            caption: format!(
                "The submitted controller of each lab form (predicted on the chosen model; peak |v| is the unclipped command). Specifications: stable, peak |v| ≤ {} V, GM ≥ {} dB, PM ≥ {}° (the tuners are held to {}°), Ms ≤ {}, chatter ≤ {} V, at most 5 % of samples saturated, off the bumpers and the beam moving on the rig.",
                format::number(c.max_peak_command_v, 3),
                format::number(c.min_gain_margin_db, 3),
                format::number(
                    c.min_phase_margin_deg
                        .max(servolab::design::verdict::SPEC_MIN_PHASE_MARGIN_DEG),
                    3
                ),
                format::number(c.min_phase_margin_deg, 3),
                format::number(c.max_sensitivity_peak, 3),
                format::number(c.max_chatter_v, 3)
            ),
        }),
        Block::Paragraph(part_two(r)),
        Block::Paragraph(hand_in(r, &submitted)),
    ];
    blocks.push(Block::Paragraph("Next steps:".into()));
    blocks.push(Block::List(next_steps(r, &submitted)));
    Section::new("summary", "Results", blocks)
}

/// Part II's best design in one sentence: its name, file, lab (or predicted) RMS and peak, and
/// its median on the varied rigs; or why there is none.
fn part_two(r: &RunResult) -> String {
    let ss = &r.state_space;
    let Some(best) = ss.best().map(|i| &ss.designs[i]) else {
        let why: Vec<String> = ss
            .failures
            .iter()
            .map(|f| format!("{}: {}", f.design, f.reason))
            .collect();
        return format!("Part II (state space): no design. {}.", why.join("; "));
    };
    let (source, m) = match &best.lab {
        Some(l) => (lab_label(r), &l.metrics),
        None => ("predicted", &best.predicted.metrics),
    };
    let ensemble = best.ensemble.as_ref().map_or(String::new(), |e| {
        format!(
            "; median {} counts on {} rigs varied by up to ±{} %",
            format::number(e.median_rms_error_counts, 4),
            e.seeds.len(),
            format::number(100.0 * e.variation_fraction, 3)
        )
    });
    format!(
        "Part II (state space), best design: {} ({CONTROLLERS_FOLDER}/{}), {source} RMS {} counts with a peak command of {} V (predicted {} counts){ensemble}; every Part II design is in its section's table.",
        best.name,
        best.file_name,
        format::number(m.rms_error_counts, 4),
        format::number(m.peak_command_v, 3),
        format::number(best.predicted.metrics.rms_error_counts, 4),
    )
}

fn hand_in(r: &RunResult, submitted: &[&DesignOutcome]) -> String {
    let files: Vec<String> = submitted
        .iter()
        .filter_map(|d| MFile::file_name(&r.config.initials, d.kind).ok())
        .chain(r.state_space.designs.iter().map(|d| d.file_name.clone()))
        .map(|name| format!("{CONTROLLERS_FOLDER}/{name}"))
        .collect();
    if files.is_empty() {
        return "No controller file was written: no design could be made.".into();
    }
    format!(
        "Files to hand in: {} (each holds its predicted RMS; the ss files are Part II's); every figure of this report is also in figures/ as SVG with its data as CSV.",
        files.join(", ")
    )
}

/// One item per missed specification, then the designs that could not be made; when nothing is
/// missed, the best design on the rig (or predicted).
fn next_steps(r: &RunResult, submitted: &[&DesignOutcome]) -> Vec<String> {
    // One item per advice, naming every design and figure it is for, in the designs' order.
    let mut grouped: Vec<(String, Vec<String>)> = Vec::new();
    for d in submitted {
        for m in misses(r, d) {
            let who = format!("{}: {}", d.label(), m.what);
            match grouped.iter_mut().find(|(advice, _)| *advice == m.advice) {
                Some((_, whom)) => whom.push(who),
                None => grouped.push((m.advice.to_string(), vec![who])),
            }
        }
    }
    let mut items: Vec<String> = grouped
        .into_iter()
        .map(|(advice, whom)| format!("Next for {} — {}.", whom.join("; "), advice))
        .collect();
    for f in &r.failures {
        items.push(format!(
            "No {} design ({}): {}",
            f.kind,
            f.method.name(),
            f.reason
        ));
    }
    if items.is_empty() {
        let rms = |d: &DesignOutcome| {
            d.lab
                .as_ref()
                .map(|l| l.metrics.rms_error_counts)
                .or(d.predicted.rms_error_counts)
        };
        if let Some((d, best)) = submitted
            .iter()
            .filter_map(|d| Some((*d, rms(d)?)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        {
            items.push(format!(
                "Every submitted design meets every specification; the lowest RMS is {}'s, {} counts.",
                d.kind,
                format::number(best, 4)
            ));
        }
    }
    items
}
