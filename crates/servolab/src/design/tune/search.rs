//! The global stage: the batch evaluator over every model, the cheap ranking, the screening of
//! the ranked candidates by the full [`super::judge::Score`], and the RMS-versus-peak front.

use rayon::prelude::*;

use super::judge::{Judge, Score};
use super::space::controller_from;
use super::{ParetoPoint, Progress, Stage};
use crate::controller::Controller;
use crate::error::Result;
use crate::simulate::batch::{BatchEvaluator, Figures};

/// Candidates verified in parallel at a time for the Pareto front.
const PARETO_BLOCK: usize = 64;

/// Ranked candidates checked in parallel at a time by the screening.
const SCREENING_BLOCK: usize = 32;

/// Candidates the batch evaluator takes at a time.
pub(crate) const CHUNK: usize = 65_536;

/// The cheap figures of one global candidate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cheap {
    /// Worst-case or mean RMS over the models, counts.
    pub(crate) objective: f64,
    pub(crate) peak_v: f64,
    /// Completed on every model within the chatter bound.
    pub(crate) passes: bool,
}

impl Judge<'_> {
    /// The batch evaluator over every model, in chunks (for progress).
    pub(crate) fn global_stage(&self, rows: &[f64], progress: &dyn Progress) -> Result<Vec<Cheap>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let batches = self
            .models
            .iter()
            .map(|m| BatchEvaluator::new(m, kind, self.reference, self.loop_options))
            .collect::<Result<Vec<_>>>()?;
        let count = rows.len() / p;
        let mut out = Vec::with_capacity(count);
        progress.begin(Stage::Global, count as u64);
        // One output vector per model, reused from chunk to chunk.
        let mut scores = vec![Vec::new(); batches.len()];
        let max_chatter = self.options.constraints.max_chatter_v;
        for chunk in rows.chunks(p * CHUNK) {
            for (batch, out) in batches.iter().zip(scores.iter_mut()) {
                batch.evaluate_into(chunk, Figures::Search, out)?;
            }
            for i in 0..chunk.len() / p {
                let metrics: Option<Vec<_>> = scores.iter().map(|s| s[i].metrics).collect();
                out.push(match metrics {
                    Some(m) => Cheap {
                        objective: self.combine(m.iter().map(|m| m.rms_error_counts)),
                        peak_v: m.iter().map(|m| m.peak_command_v).fold(0.0, f64::max),
                        passes: m.iter().all(|m| m.chatter_v <= max_chatter),
                    },
                    None => Cheap {
                        objective: f64::INFINITY,
                        peak_v: f64::INFINITY,
                        passes: false,
                    },
                });
            }
            progress.advance((chunk.len() / p) as u64);
        }
        progress.end();
        Ok(out)
    }

    /// The candidates that pass the cheap checks within the peak limit, by cheap objective
    /// (ties by index), and the first `wanted` of them that are feasible by the full score.
    /// Blocks are checked in parallel and taken in order: the result is that of the serial loop.
    pub(crate) fn screen(
        &self,
        cheap: &[Cheap],
        rows: &[f64],
        wanted: usize,
        progress: &dyn Progress,
    ) -> Result<(usize, Vec<(Controller, Score)>)> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let limit = self.options.constraints.max_peak_command_v;
        let mut ranked: Vec<usize> = (0..cheap.len())
            .filter(|&i| cheap[i].passes && cheap[i].peak_v <= limit)
            .collect();
        ranked.sort_by(|&i, &j| {
            cheap[i]
                .objective
                .total_cmp(&cheap[j].objective)
                .then(i.cmp(&j))
        });
        progress.begin(Stage::Screening, ranked.len() as u64);
        let mut found = Vec::new();
        'screen: for block in ranked.chunks(SCREENING_BLOCK) {
            let scored = block
                .par_iter()
                .map(|&i| {
                    let c = controller_from(kind, &rows[i * p..(i + 1) * p])?;
                    progress.advance(1);
                    if self.misses_in_frequency(&c)? {
                        return Ok(None);
                    }
                    Ok(Some((c, self.score(&c)?)))
                })
                .collect::<Result<Vec<_>>>()?;
            for (c, s) in scored.into_iter().flatten() {
                if s.feasible {
                    found.push((c, s));
                    if found.len() == wanted {
                        break 'screen;
                    }
                }
            }
        }
        progress.end();
        Ok((ranked.len(), found))
    }

    /// The RMS-versus-peak front of the candidates that pass every check but the peak limit,
    /// each point verified by the full score.
    pub(crate) fn pareto(&self, cheap: &[Cheap], rows: &[f64]) -> Result<Vec<ParetoPoint>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let mut order: Vec<usize> = (0..cheap.len()).filter(|&i| cheap[i].passes).collect();
        order.sort_by(|&i, &j| {
            cheap[i]
                .peak_v
                .total_cmp(&cheap[j].peak_v)
                .then(cheap[i].objective.total_cmp(&cheap[j].objective))
        });
        // In order of increasing peak, a candidate is on the verified front exactly when its RMS
        // is below that of every verified candidate with a lower peak: one pass, verifying only
        // the candidates that would improve the front. Blocks are verified in parallel (those
        // that could improve the front as it stood at the block's start), then taken in order:
        // the result is that of the serial pass.
        let mut points: Vec<ParetoPoint> = Vec::new();
        let mut best_rms = f64::INFINITY;
        for block in order.chunks(PARETO_BLOCK) {
            let verified = block
                .par_iter()
                .map(|&i| {
                    if cheap[i].objective >= best_rms {
                        return Ok(None);
                    }
                    let c = controller_from(kind, &rows[i * p..(i + 1) * p])?;
                    if self.misses_in_frequency(&c)? {
                        return Ok(None);
                    }
                    let s = self.score(&c)?;
                    let ok = s.spectral_radius < 1.0 && self.bindings_hold(&s, false);
                    Ok(ok.then_some(c))
                })
                .collect::<Result<Vec<_>>>()?;
            for (&i, c) in block.iter().zip(verified) {
                if let Some(c) = c
                    && cheap[i].objective < best_rms
                {
                    best_rms = cheap[i].objective;
                    points.push(ParetoPoint {
                        controller: c,
                        rms_error_counts: cheap[i].objective,
                        peak_command_v: cheap[i].peak_v,
                    });
                }
            }
        }
        Ok(points)
    }
}
