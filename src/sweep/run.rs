//! Running a sweep: draw scenario i's inputs from (seed, i) alone, resolve them into
//! parameters, integrate in chunks through the evaluation seam (`eval`), and fold the outputs
//! into the streaming aggregate on the pipeline's consumer thread. Memory holds one chunk at a
//! time, whatever N is.

use super::config::LoadedSweep;
use super::dist::Dist;
use crate::backend::Runner;
use crate::error::InputError;
use crate::eval::model::EvalError;
use crate::eval::pipeline::{drive, Stopped};
use crate::eval::{Histories, Model, RowResult};
use crate::model::{Outputs, Params};
use rayon::prelude::*;

/// Scenarios integrated per chunk by default (`--chunk`; the GPU engine cuts chunks into
/// device-sized batches). The aggregate's sums are exact, so the chunking never changes a
/// result's bits.
pub const CHUNK: u64 = 16_384;

/// Shard `index` of `count`: a contiguous range of scenario indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn range(&self, n: u64) -> std::ops::Range<u64> {
        let lo = (n as u128 * self.index as u128 / self.count as u128) as u64;
        let hi = (n as u128 * (self.index + 1) as u128 / self.count as u128) as u64;
        lo..hi
    }

    /// `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard `{s}`: expected I/N"))?;
        let (index, count): (u64, u64) = (
            i.trim()
                .parse()
                .map_err(|_| format!("--shard `{s}`: I is not a number"))?,
            n.trim()
                .parse()
                .map_err(|_| format!("--shard `{s}`: N is not a number"))?,
        );
        if count == 0 || index >= count {
            return Err(format!(
                "--shard `{s}`: need 0 <= I < N (shards count from 0: 0/N to (N-1)/N)"
            ));
        }
        Ok(Shard { index, count })
    }
}

/// One scenario's drawn inputs, in the sweep file's input order: a row of the crash model.
pub use crate::eval::Row as Draw;

/// Scenario i's inputs: dimension d of the plan feeds the d-th input (sorted by name).
pub fn draw(sweep: &LoadedSweep, i: u64) -> Draw {
    let s = &sweep.file.sweep;
    let values: Vec<f64> = sweep
        .file
        .inputs
        .values()
        .enumerate()
        .map(|(d, dist)| dist.quantile(s.plan.unit(s.seed, s.n, i, d)))
        .collect();
    let case = match sweep.file.inputs.keys().position(|k| k == "case") {
        Some(d) => values[d] as u32,
        None => {
            let ids: Vec<u32> = sweep.base.config.cases.iter().map(|c| c.id).collect();
            ids[(i % ids.len() as u64) as usize]
        }
    };
    Draw {
        index: i,
        case,
        values,
    }
}

/// The flat parameters of one drawn scenario.
pub fn resolve(sweep: &LoadedSweep, d: &Draw) -> Result<Params, InputError> {
    sweep.model().resolve(d)
}

/// Resolve a chunk's draws, in parallel (see `CrashModel::resolve_rows`).
pub fn resolve_chunk(sweep: &LoadedSweep, draws: &[Draw]) -> Vec<Result<Params, InputError>> {
    sweep.model().resolve_rows(draws)
}

/// Integrate a chunk's draws through the seam, in one batch: per draw its outputs, or the
/// error that refused it (it was not integrated).
pub fn integrate_chunk(
    runner: &mut Runner,
    sweep: &LoadedSweep,
    draws: &[Draw],
    progress: &mut dyn FnMut(f64),
) -> Result<Vec<Result<Outputs, InputError>>, SweepError> {
    let evaluation = sweep
        .model()
        .evaluate(Some(runner), draws, &Histories::NONE, progress)?;
    Ok(evaluation
        .results
        .into_iter()
        .map(RowResult::outputs)
        .collect())
}

/// What stops a running sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The backend failed (the seam's error carries the GPU's).
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The consumer of the outputs (scenarios.csv) failed to write.
    #[error("scenarios.csv: {0}")]
    Consume(#[source] std::io::Error),
}

impl From<SweepError> for crate::error::AppError {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::Eval(e) => e.into(),
            SweepError::Consume(source) => crate::error::AppError::Io {
                what: "scenarios.csv".into(),
                source,
            },
        }
    }
}

/// How many rejected scenarios' reasons a run keeps for its report.
pub const REJECTED_EXAMPLES: usize = 5;

/// What a run reports besides the outputs it hands on.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunReport {
    /// Scenarios whose drawn inputs were refused (flagged `input_rejected`, never integrated).
    pub rejected: u64,
    /// The first few reasons, `scenario i: ...`.
    pub rejected_examples: Vec<String>,
}

impl RunReport {
    /// Count one refused scenario, keeping its reason among the first `REJECTED_EXAMPLES`.
    pub fn reject(&mut self, reason: impl FnOnce() -> String) {
        self.rejected += 1;
        if self.rejected_examples.len() < REJECTED_EXAMPLES {
            self.rejected_examples.push(reason());
        }
    }

    /// Add a later chunk's report.
    pub fn absorb(&mut self, later: &RunReport) {
        self.rejected += later.rejected;
        let room = REJECTED_EXAMPLES.saturating_sub(self.rejected_examples.len());
        self.rejected_examples
            .extend(later.rejected_examples.iter().take(room).cloned());
    }
}

/// Check, before anything is integrated, that the sweep resolves at the ends of every input's
/// support (the others at their medians): a range rule that ties keys together (a derived
/// inertia, a point that must stay on the torso) is found here, naming the input, not in
/// scenario 12,345.
pub fn preflight(sweep: &LoadedSweep) -> Result<(), InputError> {
    let names: Vec<&String> = sweep.file.inputs.keys().collect();
    let dists: Vec<&Dist> = sweep.file.inputs.values().collect();
    let median: Vec<f64> = dists.iter().map(|d| d.quantile(0.5)).collect();
    let case = match names.iter().position(|n| *n == "case") {
        Some(d) => median[d] as u32,
        None => sweep.base.config.cases[0].id,
    };
    for (d, dist) in dists.iter().enumerate() {
        if names[d] == "case" {
            continue;
        }
        for u in [0.0, 1.0 - 1e-12] {
            let mut values = median.clone();
            values[d] = dist.quantile(u);
            if dist.out_of_range().is_some() {
                // Unbounded: only draws inside the range are integrated, so check those.
                if let Some(r) = super::config::input_range(names[d]) {
                    if !r.contains(values[d]) {
                        continue;
                    }
                }
            }
            let draw = Draw {
                index: 0,
                case,
                values,
            };
            if let Err(e) = resolve(sweep, &draw) {
                return Err(InputError::new(
                    &sweep.source,
                    format!("inputs.{}", names[d]),
                    format!(
                        "at {} = {} (an end of its distribution, the other inputs at their \
                         medians) the model config is invalid: {e}",
                        names[d], draw.values[d]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// What takes a sweep's chunks (draws, outputs and the chunk's refused inputs, in index
/// order), on its own thread.
pub type ChunkConsumer<'a> =
    dyn FnMut(&[Draw], &[Outputs], &RunReport) -> std::io::Result<()> + Send + 'a;

/// Integrate scenarios `scenarios` (a shard of the sweep, or what a resumed shard has left),
/// `chunk` at a time, handing each chunk's draws and outputs to `consume` in index order (the
/// caller aggregates them, writes scenarios.csv if asked, and checkpoints). `consume` runs on
/// its own thread, on chunk k while chunk k + 1 is drawn, resolved and integrated, so the
/// host's work overlaps the backend's (one chunk waits at most). A scenario whose inputs do not
/// resolve (a draw outside its key's range under `out_of_range = "reject"`) is not integrated:
/// it is handed on with `STATUS_INPUT_REJECTED` and counted in its chunk's report. `progress`
/// counts from the range's start.
pub fn run_sweep(
    sweep: &LoadedSweep,
    runner: &mut Runner,
    scenarios: std::ops::Range<u64>,
    chunk: u64,
    consume: &mut ChunkConsumer,
    progress: &mut dyn FnMut(f64),
) -> Result<(), SweepError> {
    let range = scenarios;
    let chunk = chunk.max(1);
    let mut start = range.start;
    type Chunk = (Vec<Draw>, Vec<Outputs>, RunReport);
    let mut produce = || -> Result<Option<Chunk>, SweepError> {
        if start >= range.end {
            return Ok(None);
        }
        let end = start.saturating_add(chunk).min(range.end);
        let draws: Vec<Draw> = (start..end)
            .into_par_iter()
            .map(|i| draw(sweep, i))
            .collect();
        let done_before = (start - range.start) as f64;
        let integrated =
            integrate_chunk(runner, sweep, &draws, &mut |k| progress(done_before + k))?;
        let mut report = RunReport::default();
        let mut outputs = Vec::with_capacity(draws.len());
        for (d, r) in draws.iter().zip(integrated) {
            outputs.push(r.unwrap_or_else(|e| {
                report.reject(|| format!("scenario {}: {e}", d.index));
                Outputs::rejected()
            }));
        }
        progress((end - range.start) as f64);
        start = end;
        Ok(Some((draws, outputs, report)))
    };
    drive(&mut produce, &mut |(draws, outputs, report)| {
        consume(&draws, &outputs, &report)
    })
    .map_err(|e| match e {
        Stopped::Produce(e) => e,
        Stopped::Consume(e) => SweepError::Consume(e),
    })
}

/// The inputs' distributions by name (for the manifest and scenarios.csv header).
pub fn input_names(sweep: &LoadedSweep) -> Vec<(String, Dist)> {
    sweep
        .file
        .inputs
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}
