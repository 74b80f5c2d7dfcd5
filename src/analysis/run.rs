//! Running any analysis' design through the evaluation seam: its chunks of runs are evaluated
//! on the backend while the pipeline's consumer thread (`eval::pipeline`) writes the previous
//! chunk's design.csv rows and folds it into the estimates (in chunk order: the same estimates
//! as folding each after its evaluation, with the host's work off the engine's path).

use super::{Analysis, Estimates};
use crate::backend::Runner;
use crate::error::AppError;
use crate::eval::pipeline::{drive, Stopped};
use crate::io::progress::Progress;
use crate::io::sensitivity_files::{DesignCsv, DesignFailuresCsv};
use crate::sensitivity::config::LoadedSensitivity;
use crate::sensitivity::runs::{evaluate, DesignRun, Evaluated};
use crate::stats::design_failures::RunValues;
use crate::sweep::run::RunReport;
use std::ops::Range;
use std::sync::{Arc, Mutex, MutexGuard};

/// Runs integrated per engine call (the GPU engine cuts them into device-sized batches).
pub const CHUNK_RUNS: u64 = 16_384;

/// design.csv as a run streams it.
pub type DesignWriter = DesignCsv<std::io::BufWriter<std::fs::File>>;

/// The runs' status words and values, as the estimators take them.
pub fn run_values(evals: &[Evaluated]) -> Vec<RunValues<'_>> {
    evals
        .iter()
        .map(|e| RunValues {
            status: e.status,
            values: &e.values,
        })
        .collect()
}

/// Evaluates a design's chunks of runs on the study's model and backend, counting progress
/// and refused inputs.
pub struct DesignEvaluator<'a> {
    pub study: &'a LoadedSensitivity,
    /// The crash model's backend (none for the analytic models).
    pub runner: Option<&'a mut Runner>,
    /// Shared with the pipeline's consumer thread, which counts the runs it folds.
    pub bar: Arc<Mutex<Progress>>,
    /// Runs evaluated.
    pub done: u64,
    pub report: RunReport,
}

impl DesignEvaluator<'_> {
    /// The progress (a panic elsewhere does not stop it from reporting).
    pub fn bar(&self) -> MutexGuard<'_, Progress> {
        self.bar.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn evaluate(&mut self, runs: &[DesignRun]) -> Result<Vec<Evaluated>, AppError> {
        let before = self.done as f64;
        let bar = self.bar.clone();
        let evals = evaluate(
            self.study,
            self.runner.as_deref_mut(),
            runs,
            &mut self.report,
            &mut |k| lock(&bar).update(before + k),
        )?;
        self.done += runs.len() as u64;
        self.bar().update(self.done as f64);
        Ok(evals)
    }
}

fn lock(bar: &Mutex<Progress>) -> MutexGuard<'_, Progress> {
    bar.lock().unwrap_or_else(|e| e.into_inner())
}

/// A chunk of runs and what they gave.
type Chunk = (Vec<DesignRun>, Vec<Evaluated>);

/// Run the design units `units` of `analysis` on `evaluator`: the finalised estimates (the
/// failed runs are `failures`'s rows).
pub fn run_design<A: Analysis>(
    analysis: &A,
    evaluator: &mut DesignEvaluator,
    design: &mut Option<DesignWriter>,
    failures: &mut DesignFailuresCsv,
    units: Range<u64>,
) -> Result<A::Estimates, AppError> {
    let per_chunk = analysis.units_per_chunk().max(1);
    let mut chunks = units
        .clone()
        .step_by(per_chunk as usize)
        .map(|start| analysis.runs(start..(start + per_chunk).min(units.end)));
    let mut estimates = analysis.start();
    let bar = evaluator.bar.clone();
    let mut folded_before = 0;
    let mut produce = || -> Result<Option<Chunk>, AppError> {
        let Some(runs) = chunks.next() else {
            return Ok(None);
        };
        let evals = evaluator.evaluate(&runs)?;
        Ok(Some((runs, evals)))
    };
    drive(&mut produce, &mut |(runs, evals): Chunk| {
        if let Some(csv) = design.as_mut() {
            for (r, e) in runs.iter().zip(&evals) {
                csv.row(r, e)?;
            }
        }
        failures.rows(&runs, &evals);
        analysis.fold(&mut estimates, &runs, &evals, &mut |k| {
            lock(&bar).folded((folded_before + k) as f64)
        });
        folded_before += runs.len();
        Ok(())
    })
    .map_err(|e| match e {
        Stopped::Produce(e) => e,
        Stopped::Consume(e) => AppError::from(e),
    })?;
    // The intervals' resamples take a while on large designs: say so, not a still bar.
    lock(&bar).stage(&format!(
        "{} runs evaluated; computing the estimates and their intervals",
        evaluator.done
    ));
    estimates.finalise();
    Ok(estimates)
}
