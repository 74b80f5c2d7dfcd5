//! The `sweep` job: run (a shard of) a sweep into an output directory.

use super::manifest::Manifest;
use super::outcome::{report_rejected, JobOutcome, ProgressOptions};
use super::resume::{load_checked, resumed_base, CheckpointBody, Resume};
use crate::backend::Runner;
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::io::checkpoint::{CheckpointInfo, Checkpointer, Loaded, RunIdentity, CHECKPOINT_DIR};
use crate::io::csv::{continue_streamed, DocState};
use crate::io::output_dir::OutputDir;
use crate::io::progress::Progress;
use crate::io::sweep_files::*;
use crate::stats::SweepAgg;
use crate::sweep::config::LoadedSweep;
use crate::sweep::run::{run_sweep, RunReport, Shard};
use std::path::Path;

/// The shard from `--shard I/N`, else from a job array's index, else the whole sweep:
/// Slurm's SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT (so
/// `--array=0-15` and `--array=1-16` both give shards 0…15), or Kubernetes'
/// JOB_COMPLETION_INDEX of CRASHSWEEP_SHARDS.
pub fn shard_from(arg: Option<&str>) -> Result<Shard, AppError> {
    let env = |k: &str| std::env::var(k).ok();
    shard_from_env(arg, &env)
}

/// `shard_from` with the environment given (tests).
pub fn shard_from_env(
    arg: Option<&str>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Shard, AppError> {
    if let Some(s) = arg {
        return Shard::parse(s).map_err(AppError::Refused);
    }
    let number = |key: &str| -> Result<Option<u64>, AppError> {
        match env(key) {
            None => Ok(None),
            Some(v) => v.trim().parse().map(Some).map_err(|_| {
                AppError::Refused(format!(
                    "{key}={}: not a whole number",
                    crate::error::excerpt(&v, 40)
                ))
            }),
        }
    };
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let count = number("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
            AppError::Refused(
                "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not: the shard count \
                 is unknown (pass --shard I/N)"
                    .into(),
            )
        })?;
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        let index = id.checked_sub(min).map(|d| d / step);
        return match index {
            Some(i) if i < count && (id - min) % step == 0 => Ok(Shard { index: i, count }),
            _ => Err(AppError::Refused(format!(
                "SLURM_ARRAY_TASK_ID={id} with SLURM_ARRAY_TASK_MIN={min}, \
                 SLURM_ARRAY_TASK_STEP={step}, SLURM_ARRAY_TASK_COUNT={count}: not one of the \
                 array's {count} tasks (give the array as a contiguous range, or pass --shard I/N)"
            ))),
        };
    }
    if let Some(index) = number("JOB_COMPLETION_INDEX")? {
        let count = number("CRASHSWEEP_SHARDS")?.ok_or_else(|| {
            AppError::Refused(
                "JOB_COMPLETION_INDEX is set but CRASHSWEEP_SHARDS is not: set it to the Job's \
                 completions (or pass --shard I/N)"
                    .into(),
            )
        })?;
        if count == 0 || index >= count {
            return Err(AppError::Refused(format!(
                "JOB_COMPLETION_INDEX={index} with CRASHSWEEP_SHARDS={count}: need 0 <= index < \
                 shards"
            )));
        }
        return Ok(Shard { index, count });
    }
    Ok(Shard::WHOLE)
}

pub(super) fn write_final(
    dir: &OutputDir,
    agg: &SweepAgg,
    base: &LoadedConfig,
    bins: u32,
) -> Result<(), AppError> {
    let cols = base.columns();
    dir.write("summary.csv", &summary_csv(agg, &cols))?;
    dir.write("exceedance.csv", &exceedance_csv(agg, base))?;
    dir.write("risk.csv", &risk_csv(agg, base))?;
    dir.write("histograms.csv", &histograms_csv(agg, bins))
}

/// File format tag of a sweep's checkpoint.
pub const SWEEP_CHECKPOINT_FORMAT: &str = "crashsweep-sweep-checkpoint-1";

/// A sweep's (or shard's) state at the end of a chunk: all a killed run needs to go on and
/// write the files an uninterrupted run writes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SweepCheckpoint {
    pub run: RunIdentity,
    pub sweep: crate::sweep::config::SweepFile,
    pub base: crate::config::Config,
    /// The shard's scenarios [first, end); those before `next` are in the state below.
    pub first: u64,
    pub end: u64,
    pub next: u64,
    pub aggregate: SweepAgg,
    pub failures: DocState,
    pub report: RunReport,
    /// scenarios.csv's length at the checkpoint (None: the sweep writes none).
    pub scenarios_csv_bytes: Option<u64>,
    /// The run's wall time so far, over every process that worked on it.
    pub wall_time_s: f64,
    pub checkpoints: CheckpointInfo,
}

impl CheckpointBody for SweepCheckpoint {
    fn run(&self) -> &RunIdentity {
        &self.run
    }
    fn configs(&self) -> serde_json::Value {
        serde_json::json!({"sweep": self.sweep, "base": self.base})
    }
    fn done_of(&self) -> (u64, u64) {
        (self.next - self.first, self.end - self.first)
    }
    fn unit(&self) -> &'static str {
        "scenario"
    }
}

/// What this run is, as a checkpoint records it (and a resume checks).
fn run_identity(sweep: &LoadedSweep, shard: Shard, runner: &Runner) -> RunIdentity {
    RunIdentity::current(
        sweep.identity(),
        shard,
        runner.kind(),
        runner.precision().name(),
    )
}

/// The checks a sweep's checkpoint passes before `--resume` takes it over (`OutputDir::
/// prepare_resuming`'s `load`): this binary, config, shard, backend and precision.
pub fn sweep_checkpoint(
    sweep: &LoadedSweep,
    shard: Shard,
    runner: &Runner,
    staging: &Path,
) -> Result<Option<Loaded<SweepCheckpoint>>, AppError> {
    let now = run_identity(sweep, shard, runner);
    let configs = serde_json::json!({"sweep": sweep.file, "base": sweep.base.config});
    let loaded = load_checked::<SweepCheckpoint>(staging, SWEEP_CHECKPOINT_FORMAT, &now, &configs)?;
    if let Some(l) = &loaded {
        let range = shard.range(sweep.file.sweep.n);
        let b = &l.body;
        if (b.first, b.end) != (range.start, range.end) || !(b.first..=b.end).contains(&b.next) {
            return Err(AppError::Refused(format!(
                "--resume: {}: scenarios {}..{} (next {}) do not fit this shard's {}..{}",
                l.path.display(),
                b.first,
                b.end,
                b.next,
                range.start,
                range.end
            )));
        }
    }
    Ok(loaded)
}

/// Run a sweep (or one shard of it) into `dir`, which the caller prepared (and locked) before
/// opening the backend; checkpoints as `resume` says, and continues from its checkpoint.
pub fn sweep_job(
    sweep: &LoadedSweep,
    runner: &mut Runner,
    shard: Shard,
    dir: OutputDir,
    progress: ProgressOptions,
    resume: Resume<SweepCheckpoint>,
) -> Result<JobOutcome, AppError> {
    let cols = sweep.base.columns();
    let mut agg = SweepAgg::new(&cols);
    let range = shard.range(sweep.file.sweep.n);
    let count = range.end - range.start;
    let input_names: Vec<String> = sweep.file.inputs.keys().cloned().collect();
    let mut failures = FailuresCsv::new(&input_names);
    let mut report = RunReport::default();
    let (mut next, mut wall_before, mut counts) = (range.start, 0.0, CheckpointInfo::default());
    let csv_path = dir.staging_path("scenarios.csv");
    let mut csv_bytes = None;
    let after = resume.from.as_ref().map_or(0, |l| l.number);
    if let Some(l) = resume.from {
        let b = l.body;
        agg = b.aggregate;
        failures.restore(b.failures);
        report = b.report;
        next = b.next;
        wall_before = b.wall_time_s;
        counts = resumed_base(Some((&b.checkpoints, next)));
        csv_bytes = b.scenarios_csv_bytes;
    }
    let mut csv = if sweep.file.sweep.scenarios_csv {
        Some(match csv_bytes {
            Some(len) => ScenarioCsv::continuing(
                continue_streamed(&csv_path, len)
                    .map_err(|e| AppError::io(&csv_path, "cannot continue", e))?,
                &input_names,
                &cols,
            ),
            None => ScenarioCsv::new(
                std::io::BufWriter::new(std::fs::File::create(&csv_path)?),
                &input_names,
                &cols,
            )?,
        })
    } else {
        None
    };
    let mut bar = Progress::new(progress.mode, range.end - next, progress.interval);
    let mut checkpointer = Checkpointer::new(dir.staging(), resume.policy, after);
    let run_id = run_identity(sweep, shard, runner);
    let t0 = std::time::Instant::now();
    run_sweep(
        sweep,
        runner,
        next..range.end,
        resume.chunk,
        &mut |draws, outputs, chunk_report| {
            agg.merge(&crate::stats::aggregate::chunk_aggregate(
                &cols, draws, outputs,
            ));
            failures.rows(draws, outputs);
            if let Some(c) = csv.as_mut() {
                c.rows(draws, outputs)?;
            }
            report.absorb(chunk_report);
            next = draws.last().map_or(next, |d| d.index + 1);
            if next < range.end && checkpointer.due() {
                let body = SweepCheckpoint {
                    run: run_id.clone(),
                    sweep: sweep.file.clone(),
                    base: sweep.base.config.clone(),
                    first: range.start,
                    end: range.end,
                    next,
                    aggregate: agg.clone(),
                    failures: failures.state(),
                    report: report.clone(),
                    scenarios_csv_bytes: csv.as_mut().map(|c| c.synced_len()).transpose()?,
                    wall_time_s: wall_before + t0.elapsed().as_secs_f64(),
                    checkpoints: counts.plus(&checkpointer),
                };
                checkpointer
                    .write(SWEEP_CHECKPOINT_FORMAT, &body)
                    .map_err(std::io::Error::other)?;
            }
            Ok(())
        },
        &mut |done| bar.update(done),
    )?;
    bar.finish();
    if let Some(c) = csv.take() {
        c.finish()?
            .into_inner()
            .map_err(|e| e.into_error())?
            .sync_all()?;
    }
    // The checkpoints are of no use once the files are written.
    let _ = std::fs::remove_dir_all(dir.staging_path(CHECKPOINT_DIR));
    let wall = wall_before + t0.elapsed().as_secs_f64();
    let all = agg
        .groups
        .get(crate::stats::ALL)
        .cloned()
        .unwrap_or_default();
    let run = RunInfo {
        backend: runner.kind().into(),
        adapter: runner.adapter(),
        precision: runner.precision().name().into(),
        description: runner.describe(),
        wall_time_s: wall,
        scenarios_per_s: count as f64 / wall.max(1e-9),
        rejected: report.rejected,
        rejected_examples: report.rejected_examples.clone(),
        checkpoints: counts.plus(&checkpointer).of(wall),
    };
    debug_assert_eq!(failures.rows, all.failed);
    if let Some(text) = failures.finish() {
        dir.write(FAILURES_CSV, &text)?;
    }
    let whole = shard.count == 1;
    if whole {
        write_final(&dir, &agg, &sweep.base, sweep.file.sweep.histogram_bins)?;
    } else {
        let partial = Partial {
            identity: sweep.identity(),
            version: env!("CARGO_PKG_VERSION").into(),
            shard_index: shard.index,
            shard_count: shard.count,
            n: sweep.file.sweep.n,
            first: range.start,
            end: range.end,
            scenarios_csv: sweep.file.sweep.scenarios_csv,
            run: run.clone(),
            sweep: sweep.file.clone(),
            base: sweep.base.config.clone(),
            aggregate: agg.clone(),
        };
        dir.write("partial.json", &partial_json(&partial)?)?;
    }
    let manifest = Manifest {
        identity: sweep.identity(),
        version: env!("CARGO_PKG_VERSION").into(),
        sweep: &sweep.file,
        base: &sweep.base.config,
        shard: Some((shard, range.start, range.end)),
        agg: &agg,
        runs: std::slice::from_ref(&run),
        merged_from: &[],
        complete: whole,
    };
    dir.write("manifest.json", &to_json(&manifest.json())?)?;
    let path = dir.commit()?;
    eprintln!(
        "sweep: {count} scenarios ({} failed) in {}, {:.1} scenarios/s on {}{} -> {}",
        all.failed,
        crate::io::progress::fmt_duration(wall),
        run.scenarios_per_s,
        runner.describe(),
        if whole {
            String::new()
        } else {
            format!(", shard {}/{}", shard.index, shard.count)
        },
        path.display()
    );
    report_rejected(run.rejected, &run.rejected_examples);
    Ok(JobOutcome {
        path,
        unit: "scenario",
        scenarios: count,
        failed: all.failed,
    })
}
