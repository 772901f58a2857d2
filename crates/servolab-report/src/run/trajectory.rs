//! The reference trajectory, its Fourier content (the brief's Figure 4) and the simulated loop
//! (Figure 5).

use servolab::pipeline::{LabRig, RunResult};
use servolab::trajectory::Trajectory;

use super::Figures;
use crate::diagram::{LoopDiagram, render_loop_diagram};
use crate::error::Result;
use crate::format;
use crate::html::{Block, Section};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style};

/// The reference, its spectrum with the suggested ωn, and the loop it is tracked in.
pub(super) fn section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let tr = &r.trajectory;
    let b = &r.bandwidth;
    let [position, velocity] = reference_plots(tr);
    let hz = |w: f64| w / std::f64::consts::TAU;
    let (lo, hi) = (b.suggested_range_rad_s[0], b.suggested_range_rad_s[1]);
    let text = format!(
        "{} samples over {} s, peak velocity {} counts/s. The suggested natural frequency range covers the trajectory's harmonic content from {} % to {} % of its cumulative magnitude: {}–{} rad/s ({}–{} Hz). Pole-placement target: ζ = {}, ωn = {} rad/s.",
        tr.len(),
        format::number(tr.time_s.last().copied().unwrap_or(0.0), 3),
        format::number(tr.peak_velocity_counts_per_s(), 4),
        format::number(100.0 * b.fractions.low, 3),
        format::number(100.0 * b.fractions.high, 3),
        format::number(lo, 4),
        format::number(hi, 4),
        format::number(hz(lo), 3),
        format::number(hz(hi), 3),
        format::number(r.target.damping_ratio, 3),
        format::number(r.target.natural_frequency_rad_s, 4)
    );
    let mut blocks = vec![
        Block::Paragraph(text),
        figures.plot(
            "reference",
            2,
            &[position, velocity],
            "The reference: three cubic moves with zero end velocities and a hold (the brief's Figure 4a).",
        )?,
        figures.plot(
            "reference spectrum",
            1,
            &[spectrum(r)],
            &format!(
                "Fourier magnitude |R(f)| of the reference on log axes, from the decade below its resolution 1/(NT) = {} Hz to the Nyquist frequency {} Hz (values more than {} decades below the largest are not drawn), with the suggested ωn range and the target ωn (the brief's Figure 4b).",
                format::number(1.0 / (tr.len() as f64 * tr.sample_time_s()), 3),
                format::number(0.5 / tr.sample_time_s(), 3),
                crate::plot::DEFAULT_LOG_DECADES
            ),
        )?,
    ];
    blocks.extend(loop_blocks(r, figures));
    Ok(Section::new(
        "trajectory",
        "Reference trajectory and the simulated loop",
        blocks,
    ))
}

/// The reference's position and velocity.
pub(crate) fn reference_plots(tr: &Trajectory) -> [Plot; 2] {
    let position = Plot::new(Axis::linear("t (s)"), Axis::linear("r (counts)"))
        .titled("Position")
        .with_series(Series::line(
            "position r",
            tr.time_s.clone(),
            tr.position_counts.clone(),
        ))
        .sized(470, 240);
    let velocity = Plot::new(Axis::linear("t (s)"), Axis::linear("ṙ (counts/s)"))
        .titled("Velocity")
        .with_series(
            Series::line(
                "velocity ṙ",
                tr.time_s.clone(),
                tr.velocity_counts_per_s.clone(),
            )
            .colored(1),
        )
        .sized(470, 240);
    [position, velocity]
}

/// The frequencies the spectrum means something at, Hz: from the decade at or below the
/// resolution 1/(N T) of the N-sample reference (below it the zero-padded transform only
/// interpolates towards the mean) to the Nyquist frequency.
fn spectrum_range_hz(r: &RunResult) -> (f64, f64) {
    let duration_s = r.trajectory.len() as f64 * r.trajectory.sample_time_s();
    let low = 10f64.powf((1.0 / duration_s).log10().floor());
    let nyquist = 0.5 / r.trajectory.sample_time_s();
    (low, nyquist)
}

/// The spectrum with the suggested range and the target as vertical lines. The three lines are
/// labelled at the top, one below the other where they are close (the series needs no legend:
/// the axis names it).
fn spectrum(r: &RunResult) -> Plot {
    let b = &r.bandwidth;
    let hz = |w: f64| w / std::f64::consts::TAU;
    let (lo, hi) = (b.suggested_range_rad_s[0], b.suggested_range_rad_s[1]);
    let (f_low, f_high) = spectrum_range_hz(r);
    let (x, y): (Vec<f64>, Vec<f64>) = b
        .frequency_hz
        .iter()
        .zip(&b.magnitude_counts_s)
        .filter(|&(&f, _)| f >= f_low && f <= f_high)
        .map(|(&f, &m)| (f, m))
        .unzip();
    let target = r.target.natural_frequency_rad_s;
    let mut plot = Plot::new(
        Axis::log("f (Hz)").with_range(f_low * (1.0 - 1e-9), f_high),
        Axis::log("|R(f)| (counts·s)"),
    )
    .titled("Fourier magnitude of the position")
    .with_series(Series::line("|R(f)|", x, y).styled(Style::Points(Marker::Dot)))
    .without_legend()
    .with_guide(
        Orientation::Vertical,
        hz(lo),
        &format!("low {} rad/s", format::number(lo, 3)),
    )
    .sized(940, 320);
    if (hi / lo - 1.0).abs() > 1e-6 {
        plot = plot.with_guide(
            Orientation::Vertical,
            hz(hi),
            &format!("high {} rad/s", format::number(hi, 3)),
        );
    }
    if (target / lo - 1.0).abs() > 1e-6 {
        plot = plot.with_guide(
            Orientation::Vertical,
            hz(target),
            &format!("target ωn {} rad/s", format::number(target, 3)),
        );
    } else {
        plot.guides[0].label = format!("suggested = target ωn {} rad/s", format::number(lo, 3));
    }
    plot
}

fn loop_blocks(r: &RunResult, figures: &mut Figures) -> Vec<Block> {
    let diagram = render_loop_diagram(&LoopDiagram {
        controller: "D(z)".into(),
        plant: "G(z)".into(),
        limit_v: r.config.design.command_limit_v,
        sample_time_s: r.data.sample_time_s(),
    });
    let lab = match r.lab_rig {
        Some(LabRig::DataRig) => {
            " The lab run uses the virtual rig that made the data (stick-slip friction, D/A and encoder quantization, amplifier limits, the beam mode)."
        }
        Some(LabRig::Generic) => {
            " The lab run uses a generic virtual rig at the data's sample time, not the hardware of your data (stick-slip friction, D/A and encoder quantization, amplifier limits, a beam mode)."
        }
        None => " No lab run: the designs were not run on a rig.",
    };
    vec![
        Block::Heading("The simulated loop".into()),
        Block::Paragraph(format!(
            "Per sample: y(k) is read, e(k) = r(k) − y(k), D(z) computes v(k) on its own unclipped history, u(k) = clip(v(k), ±{} V) drives the plant through a zero-order hold. The prediction uses the chosen model G(z).{lab} RMS error = sqrt(Σe²/N) over the N = {} samples.",
            format::number(r.config.design.command_limit_v, 3),
            r.trajectory.len()
        )),
        figures.drawing(
            "loop diagram",
            diagram,
            "Block diagram of the loop (the brief's Figure 5).",
        ),
    ]
}
