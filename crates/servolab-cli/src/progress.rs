//! Progress bars on stderr (indicatif) for the tuner and the whole run, or nothing.
//!
//! One bar: `servolab design --tune` shows a bar per tuner stage; `servolab run` shows its stage
//! as the bar's prefix (a spinner between tuner stages).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use servolab::design::tune::{Progress as TuneProgress, Stage};
use servolab::pipeline::Progress as RunProgress;

/// The bar, or nothing when progress is not shown.
pub struct Bars {
    bar: Option<ProgressBar>,
    /// A run's stage line (else one bar per tuner stage).
    run_stages: bool,
}

/// The templates are constants, checked by a test: parsing cannot fail at run time.
fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("a valid template (tested)")
        .progress_chars("=> ")
}

const TUNER: &str = "{msg:>12} [{bar:40}] {pos}/{len} ({eta})";
const RUN_STAGE: &str = "{spinner} {prefix:>36} {wide_msg}";
const RUN_TUNER: &str = "{prefix:>36} [{bar:30}] {pos}/{len} {msg}";

impl Bars {
    /// Shown when `show`; with `run_stages`, a run's stage line that the tuner stages fill.
    pub fn new(show: bool, run_stages: bool) -> Self {
        Bars {
            bar: show.then(|| {
                let bar = ProgressBar::hidden();
                bar.set_style(style(if run_stages { RUN_STAGE } else { TUNER }));
                bar.set_draw_target(ProgressDrawTarget::stderr());
                bar
            }),
            run_stages,
        }
    }

    /// Clears the bar for good.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl TuneProgress for Bars {
    fn begin(&self, stage: Stage, total: u64) {
        if let Some(bar) = &self.bar {
            if self.run_stages {
                bar.set_style(style(RUN_TUNER));
            } else {
                bar.reset();
            }
            bar.set_length(total);
            bar.set_position(0);
            bar.set_message(match stage {
                Stage::Global => "candidates",
                Stage::Screening => "screening",
                Stage::Local => "refining",
            });
        }
    }
    fn advance(&self, steps: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(steps);
        }
    }
    fn end(&self) {
        if let Some(bar) = &self.bar
            && !self.run_stages
        {
            bar.finish_and_clear();
        }
    }
}

impl RunProgress for Bars {
    fn stage(&self, name: &str) {
        if let Some(bar) = &self.bar {
            bar.set_style(style(RUN_STAGE));
            bar.set_prefix(name.to_string());
            bar.tick();
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn templates_parse() {
        for t in [super::TUNER, super::RUN_STAGE, super::RUN_TUNER] {
            assert!(indicatif::ProgressStyle::with_template(t).is_ok(), "{t}");
        }
    }
}
