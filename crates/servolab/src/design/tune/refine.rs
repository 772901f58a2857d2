//! The local stage: COBYLA from a start in the unit cube of the box, every constraint of the
//! [`Constraints`] an inequality constraint, the objective [`Score::objective`].

use std::cell::RefCell;

use super::Progress;
use super::judge::{Judge, Score, slacks};
use super::space::controller_from;
use crate::controller::Controller;
use crate::error::Result;

impl Judge<'_> {
    /// COBYLA from `start` in the unit cube of the box; returns the best feasible point seen
    /// and the evaluations made.
    pub(crate) fn refine(
        &self,
        start: &Controller,
        step: f64,
        progress: &dyn Progress,
    ) -> Result<(Option<(Controller, Score)>, usize)> {
        let pbox = &self.options.parameter_box;
        let kind = pbox.kind;
        let values: Vec<f64> = start.parameters().iter().map(|(_, v)| *v).collect();
        let x0 = pbox.unmap(&values);
        let best: RefCell<Option<(Controller, Score)>> = RefCell::new(None);
        let memo: RefCell<Option<(Vec<f64>, Option<Score>)>> = RefCell::new(None);
        let evaluations = RefCell::new(0usize);
        let evaluate = |x: &[f64]| -> Option<Score> {
            if let Some((mx, s)) = memo.borrow().as_ref()
                && mx.as_slice() == x
            {
                return s.clone();
            }
            *evaluations.borrow_mut() += 1;
            progress.advance(1);
            // A probe the optimizer makes that cannot be evaluated (non-finite coordinates, a
            // numerical failure) is an infeasible point, not an error of the tuning.
            let score = controller_from(kind, &pbox.map(x))
                .and_then(|c| Ok((c, self.score(&c)?)))
                .ok()
                .map(|(c, s)| {
                    let mut b = best.borrow_mut();
                    if s.feasible && b.as_ref().is_none_or(|(_, bs)| s.objective < bs.objective) {
                        *b = Some((c, s.clone()));
                    }
                    s
                });
            *memo.borrow_mut() = Some((x.to_vec(), score.clone()));
            score
        };
        let c = self.options.constraints;
        let objective = |x: &[f64], _: &mut ()| evaluate(x).map_or(1e12, |s| s.objective.min(1e12));
        type Constraint<'f> = Box<dyn Fn(&[f64], &mut ()) -> f64 + 'f>;
        let boxed: Vec<Constraint<'_>> = (0..8)
            .map(|i| {
                let evaluate = &evaluate;
                Box::new(move |x: &[f64], _: &mut ()| {
                    evaluate(x).map_or(-1.0, |s| slacks(&s, &c)[i])
                }) as Constraint<'_>
            })
            .collect();
        let constraints: Vec<&dyn cobyla::Func<()>> =
            boxed.iter().map(|f| f as &dyn cobyla::Func<()>).collect();
        let bounds = vec![(0.0, 1.0); x0.len()];
        // Either outcome leaves the best feasible point seen in `best`.
        let _ = cobyla::minimize(
            objective,
            &x0,
            &bounds,
            &constraints,
            (),
            self.options.local_evaluations,
            cobyla::RhoBeg::All(step),
            Some(cobyla::StopTols {
                ftol_rel: 1e-10,
                ..cobyla::StopTols::default()
            }),
        );
        drop(constraints);
        drop(boxed);
        let used = *evaluations.borrow();
        Ok((best.take(), used))
    }
}
