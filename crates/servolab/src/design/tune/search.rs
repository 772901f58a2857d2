//! The global stage: the batch evaluator over every model, the cheap ranking, the screening of
//! the ranked candidates by the full [`super::judge::Score`], and the RMS-versus-peak front.

use rayon::prelude::*;

use super::judge::{Judge, Score};
use super::sampling::SampleStream;
use super::space::controller_from;
use super::{ParetoPoint, Progress, Stage};
use crate::controller::Controller;
use crate::error::Result;
use crate::simulate::batch::{BatchEvaluator, CandidateScore, Figures};

/// Candidates verified in parallel at a time for the Pareto front.
const PARETO_BLOCK: usize = 64;

/// Ranked candidates checked in parallel at a time by the screening.
const SCREENING_BLOCK: usize = 32;

/// Candidates drawn and evaluated at a time.
pub(crate) const CHUNK: usize = 65_536;

/// Most global candidates kept for the screening and the Pareto front: those of lowest cheap
/// objective among the ones that pass the cheap checks (ties by index). With the chunks, it
/// bounds the global stage's memory whatever the candidate count (module doc of
/// [`super::MAX_CANDIDATES`]); a search of at most this many candidates keeps them all.
pub(crate) const KEPT: usize = 1 << 18;

/// The cheap figures of one global candidate that completed on every model within the chatter
/// bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cheap {
    /// Worst-case or mean RMS over the models, counts.
    pub(crate) objective: f64,
    pub(crate) peak_v: f64,
}

/// A global candidate kept: its index in the sequence, its parameters and cheap figures.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kept {
    index: usize,
    row: [f64; 4],
    cheap: Cheap,
}

/// What the global stage leaves for the screening and the front.
#[derive(Debug, Clone)]
pub(crate) struct GlobalStage {
    /// Candidates evaluated.
    pub(crate) evaluated: usize,
    /// Of those, how many pass the cheap checks within the peak limit.
    pub(crate) passing: usize,
    /// The candidates kept ([`KEPT`]), in no particular order.
    pub(crate) kept: Vec<Kept>,
}

/// Keeps the [`KEPT`] candidates of lowest cheap objective (ties by index).
fn keep_best(kept: &mut Vec<Kept>) {
    if kept.len() > KEPT {
        kept.select_nth_unstable_by(KEPT, by_objective);
        kept.truncate(KEPT);
    }
}

fn by_objective(a: &Kept, b: &Kept) -> std::cmp::Ordering {
    a.cheap
        .objective
        .total_cmp(&b.cheap.objective)
        .then(a.index.cmp(&b.index))
}

/// The global stage's candidates of one chunk that are still in the running, model after model:
/// a candidate that diverges or chatters on one model is out, so the next models simulate only
/// the others (about half of the candidates are out after the first model). Each candidate's
/// figures do not depend on the others in its batch, so the kept figures are those of
/// simulating every candidate on every model.
#[derive(Debug, Default)]
struct Cascade {
    /// Chunk indices still in the running, in order.
    alive: Vec<usize>,
    /// RMS per candidate and model (`models` to a candidate).
    rms: Vec<f64>,
    /// Largest peak command so far per candidate.
    peak: Vec<f64>,
    /// The rows of the alive candidates when some are out.
    rows: Vec<f64>,
    models: usize,
    count: usize,
}

impl Cascade {
    fn start(&mut self, count: usize, models: usize) {
        self.alive.clear();
        self.alive.extend(0..count);
        self.rms.clear();
        self.rms.resize(count * models, 0.0);
        self.peak.clear();
        self.peak.resize(count, 0.0);
        (self.models, self.count) = (models, count);
    }

    /// The candidate rows to simulate on the next model.
    fn rows<'a>(&'a mut self, chunk: &'a [f64], p: usize) -> &'a [f64] {
        if self.alive.len() == self.count {
            return chunk;
        }
        self.rows.clear();
        for &i in &self.alive {
            self.rows.extend_from_slice(&chunk[i * p..(i + 1) * p]);
        }
        &self.rows
    }

    /// Keeps the candidates whose run on `model` completed within the chatter limit.
    fn keep(&mut self, model: usize, out: &[CandidateScore], max_chatter: f64) {
        let mut kept = 0;
        for j in 0..self.alive.len() {
            let i = self.alive[j];
            let Some(m) = out[j].metrics.filter(|m| m.chatter_v <= max_chatter) else {
                continue;
            };
            self.rms[i * self.models + model] = m.rms_error_counts;
            self.peak[i] = self.peak[i].max(m.peak_command_v);
            self.alive[kept] = i;
            kept += 1;
        }
        self.alive.truncate(kept);
    }

    fn rms_of(&self, i: usize) -> &[f64] {
        &self.rms[i * self.models..(i + 1) * self.models]
    }
}

impl Judge<'_> {
    /// The batch evaluator over every model, chunk by chunk as the candidates are drawn (so the
    /// memory is that of one chunk and the kept candidates, whatever the count).
    pub(crate) fn global_stage(&self, progress: &dyn Progress) -> Result<GlobalStage> {
        let options = self.options;
        let kind = options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let batches = self
            .models
            .iter()
            .map(|m| BatchEvaluator::new(m, kind, self.reference, self.loop_options))
            .collect::<Result<Vec<_>>>()?;
        let mut stream =
            SampleStream::new(options.sampling, options.candidates.max(1), p, options.seed);
        let count = stream.total();
        progress.begin(Stage::Global, count as u64);
        // One output vector, reused from model to model and chunk to chunk.
        let mut out = Vec::new();
        let (max_chatter, limit) = (
            options.constraints.max_chatter_v,
            options.constraints.max_peak_command_v,
        );
        let mut stage = GlobalStage {
            evaluated: count,
            passing: 0,
            kept: Vec::new(),
        };
        let mut first = 0;
        let mut cascade = Cascade::default();
        while let Some(mut chunk) = stream.next_chunk(CHUNK) {
            for u in chunk.chunks_mut(p) {
                options.parameter_box.map_in_place(u);
            }
            cascade.start(chunk.len() / p, batches.len());
            for (model, batch) in batches.iter().enumerate() {
                if cascade.alive.is_empty() {
                    break;
                }
                batch.evaluate_into(cascade.rows(&chunk, p), Figures::Search, &mut out)?;
                cascade.keep(model, &out, max_chatter);
            }
            for &i in &cascade.alive {
                let cheap = Cheap {
                    objective: self.combine(cascade.rms_of(i).iter().copied()),
                    peak_v: cascade.peak[i],
                };
                stage.passing += usize::from(cheap.peak_v <= limit);
                let mut row = [0.0; 4];
                row[..p].copy_from_slice(&chunk[i * p..(i + 1) * p]);
                stage.kept.push(Kept {
                    index: first + i,
                    row,
                    cheap,
                });
            }
            if stage.kept.len() >= 2 * KEPT {
                keep_best(&mut stage.kept);
            }
            first += chunk.len() / p;
            progress.advance((chunk.len() / p) as u64);
        }
        keep_best(&mut stage.kept);
        progress.end();
        Ok(stage)
    }

    /// The kept candidates within the peak limit, by cheap objective (ties by index), and the
    /// first `wanted` of them that are feasible by the full score. Blocks are checked in
    /// parallel and taken in order: the result is that of the serial loop.
    pub(crate) fn screen(
        &self,
        kept: &[Kept],
        wanted: usize,
        progress: &dyn Progress,
    ) -> Result<Vec<(Controller, Score)>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let limit = self.options.constraints.max_peak_command_v;
        let mut ranked: Vec<&Kept> = kept.iter().filter(|k| k.cheap.peak_v <= limit).collect();
        ranked.sort_by(|a, b| by_objective(a, b));
        progress.begin(Stage::Screening, ranked.len() as u64);
        let mut found = Vec::new();
        'screen: for block in ranked.chunks(SCREENING_BLOCK) {
            let scored = block
                .par_iter()
                .map(|k| {
                    let c = controller_from(kind, &k.row[..p])?;
                    progress.advance(1);
                    let Some(on_grids) = self.frequency_pass(&c)? else {
                        return Ok(None);
                    };
                    Ok(Some((c, self.score_given(&c, Some(on_grids))?)))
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
        Ok(found)
    }

    /// The RMS-versus-peak front of the kept candidates (all that pass the cheap checks, up to
    /// [`KEPT`]), each point verified by the full score: every check but the peak limit.
    pub(crate) fn pareto(&self, kept: &[Kept]) -> Result<Vec<ParetoPoint>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let mut order: Vec<&Kept> = kept.iter().collect();
        order.sort_by(|a, b| {
            a.cheap
                .peak_v
                .total_cmp(&b.cheap.peak_v)
                .then(a.cheap.objective.total_cmp(&b.cheap.objective))
                .then(a.index.cmp(&b.index))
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
                .map(|k| {
                    if k.cheap.objective >= best_rms {
                        return Ok(None);
                    }
                    let c = controller_from(kind, &k.row[..p])?;
                    let Some(on_grids) = self.frequency_pass(&c)? else {
                        return Ok(None);
                    };
                    let s = self.score_given(&c, Some(on_grids))?;
                    let ok = s.spectral_radius < 1.0 && self.bindings_hold(&s, false);
                    Ok(ok.then_some(c))
                })
                .collect::<Result<Vec<_>>>()?;
            for (k, c) in block.iter().zip(verified) {
                if let Some(c) = c
                    && k.cheap.objective < best_rms
                {
                    best_rms = k.cheap.objective;
                    points.push(ParetoPoint {
                        controller: c,
                        rms_error_counts: k.cheap.objective,
                        peak_command_v: k.cheap.peak_v,
                    });
                }
            }
        }
        Ok(points)
    }
}
