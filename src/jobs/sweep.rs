//! The `sweep` job: run (a shard of) a sweep into an output directory.

use super::manifest::Manifest;
use super::outcome::{report_rejected, JobOutcome, ProgressOptions};
use crate::backend::Runner;
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::progress::Progress;
use crate::io::sweep_files::*;
use crate::stats::SweepAgg;
use crate::sweep::config::LoadedSweep;
use crate::sweep::run::{run_sweep, Shard};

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

/// Run a sweep (or one shard of it) into `dir`, which the caller prepared (and locked) before
/// opening the backend.
pub fn sweep_job(
    sweep: &LoadedSweep,
    runner: &mut Runner,
    shard: Shard,
    dir: OutputDir,
    progress: ProgressOptions,
) -> Result<JobOutcome, AppError> {
    let cols = sweep.base.columns();
    let mut agg = SweepAgg::new(&cols);
    let range = shard.range(sweep.file.sweep.n);
    let count = range.end - range.start;
    let input_names: Vec<String> = sweep.file.inputs.keys().cloned().collect();
    let mut csv = if sweep.file.sweep.scenarios_csv {
        let f = std::fs::File::create(dir.staging_path("scenarios.csv"))?;
        Some(ScenarioCsv::new(
            std::io::BufWriter::new(f),
            &input_names,
            &cols,
        )?)
    } else {
        None
    };
    let mut failures = FailuresCsv::new(&input_names);
    let mut bar = Progress::new(progress.mode, count, progress.interval);
    let report = run_sweep(
        sweep,
        runner,
        shard,
        &mut |draws, outputs| {
            agg.merge(&crate::stats::aggregate::chunk_aggregate(
                &cols, draws, outputs,
            ));
            failures.rows(draws, outputs);
            if let Some(c) = csv.as_mut() {
                c.rows(draws, outputs)?;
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
    let wall = bar.elapsed_s();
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
    report_rejected(report.rejected, &report.rejected_examples);
    Ok(JobOutcome {
        path,
        unit: "scenario",
        scenarios: count,
        failed: all.failed,
    })
}
