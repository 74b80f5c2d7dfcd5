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

/// Runs integrated per engine call by default (`--chunk`; the GPU engine cuts them into
/// device-sized batches). Every estimator folds its runs in design order, whatever the
/// chunking, so it never changes a result's bits.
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

/// Evaluates a design's chunks of runs on the study's model and backend, counting progress.
pub struct DesignEvaluator<'a> {
    pub study: &'a LoadedSensitivity,
    /// The crash model's backend (none for the analytic models).
    pub runner: Option<&'a mut Runner>,
    /// Shared with the pipeline's consumer thread, which counts the runs it folds.
    pub bar: Arc<Mutex<Progress>>,
    /// Runs evaluated by this process.
    pub done: u64,
}

impl DesignEvaluator<'_> {
    /// The progress (a panic elsewhere does not stop it from reporting).
    pub fn bar(&self) -> MutexGuard<'_, Progress> {
        self.bar.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A chunk's results, and its refused inputs.
    fn evaluate(&mut self, runs: &[DesignRun]) -> Result<(Vec<Evaluated>, RunReport), AppError> {
        let before = self.done as f64;
        let bar = self.bar.clone();
        let mut report = RunReport::default();
        let evals = evaluate(
            self.study,
            self.runner.as_deref_mut(),
            runs,
            &mut report,
            &mut |k| lock(&bar).update(before + k),
        )?;
        self.done += runs.len() as u64;
        self.bar().update(self.done as f64);
        Ok((evals, report))
    }

    /// Runs outside the design's count (`Analysis::start_units`'s): no progress, no tally.
    fn evaluate_aside(&mut self, runs: &[DesignRun]) -> Result<Vec<Evaluated>, AppError> {
        if runs.is_empty() {
            return Ok(Vec::new());
        }
        let mut report = RunReport::default();
        Ok(evaluate(
            self.study,
            self.runner.as_deref_mut(),
            runs,
            &mut report,
            &mut |_| {},
        )?)
    }
}

fn lock(bar: &Mutex<Progress>) -> MutexGuard<'_, Progress> {
    bar.lock().unwrap_or_else(|e| e.into_inner())
}

/// A chunk of runs, what they gave and the inputs it refused.
type Chunk = (Vec<DesignRun>, Vec<Evaluated>, RunReport);

/// What a run's chunks have added up to, in chunk order (a checkpoint keeps it).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tally {
    /// Runs folded in.
    pub runs: u64,
    pub report: RunReport,
}

/// A design's state at the end of a chunk, on the consumer thread: what a checkpoint holds.
pub struct ChunkEnd<'a> {
    /// The units before it are folded in.
    pub next_unit: u64,
    pub estimates: super::state::DesignStateRef<'a>,
    pub design: &'a mut Option<DesignWriter>,
    pub failures: &'a mut DesignFailuresCsv,
    pub tally: &'a Tally,
}

/// Called at the end of each chunk but the last (it checkpoints when one is due).
pub type AtChunkEnd<'a> = dyn FnMut(ChunkEnd<'_>) -> std::io::Result<()> + Send + 'a;

/// Where a run of a design begins: its first unit and the estimates so far (a resumed run's,
/// from its checkpoint), and the runs per chunk.
pub struct DesignStart<E> {
    pub units: Range<u64>,
    pub estimates: Option<E>,
    pub chunk_runs: u64,
}

/// Run the design units `start.units` of `analysis` on `evaluator`: the finalised estimates
/// (the failed runs are `failures`'s rows, the runs and refused inputs `tally`'s).
pub fn run_design<A: Analysis>(
    analysis: &A,
    evaluator: &mut DesignEvaluator,
    design: &mut Option<DesignWriter>,
    failures: &mut DesignFailuresCsv,
    tally: &mut Tally,
    start: DesignStart<A::Estimates>,
    at_chunk_end: &mut AtChunkEnd,
) -> Result<A::Estimates, AppError> {
    let units = start.units;
    let per_chunk = analysis.units_per_chunk(start.chunk_runs.max(1)).max(1);
    let mut chunks = units.clone().step_by(per_chunk as usize).map(|first| {
        (
            first,
            analysis.runs(first..(first + per_chunk).min(units.end)),
        )
    });
    let mut estimates = match start.estimates {
        Some(e) => e,
        None => {
            let first = analysis.runs(analysis.start_units());
            analysis.start(&evaluator.evaluate_aside(&first)?)
        }
    };
    let bar = evaluator.bar.clone();
    let mut folded_before = 0;
    let mut produce = || -> Result<Option<(u64, Chunk)>, AppError> {
        let Some((first, runs)) = chunks.next() else {
            return Ok(None);
        };
        let (evals, report) = evaluator.evaluate(&runs)?;
        Ok(Some((first, (runs, evals, report))))
    };
    drive(&mut produce, &mut |(first, (runs, evals, report)): (
        u64,
        Chunk,
    )| {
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
        tally.runs += runs.len() as u64;
        tally.report.absorb(&report);
        let next_unit = (first + per_chunk).min(units.end);
        if next_unit < units.end {
            at_chunk_end(ChunkEnd {
                next_unit,
                estimates: estimates.as_state(),
                design,
                failures,
                tally,
            })?;
        }
        Ok(())
    })
    .map_err(|e| match e {
        Stopped::Produce(e) => e,
        Stopped::Consume(e) => AppError::from(e),
    })?;
    // The intervals' resamples take a while on large designs: say so, not a still bar.
    lock(&bar).stage(&format!(
        "{} runs evaluated; computing the estimates and their intervals",
        tally.runs
    ));
    estimates.finalise();
    Ok(estimates)
}
