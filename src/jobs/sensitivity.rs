//! The `sensitivity` job: run (a shard of) a Sobol, Morris or grid design (`analysis`) on
//! the backend and write the tidy files (or, for a shard, the mergeable partial.json that
//! `merge` combines bit for bit).

use super::outcome::{report_rejected, JobOutcome, ProgressOptions};
use super::resume::{load_checked, resumed_base, CheckpointBody, Resume};
use crate::analysis::run::{ChunkEnd, DesignEvaluator, DesignStart, Tally};
use crate::analysis::state::*;
use crate::analysis::{shard_pieces, shard_units, unit_names};
use crate::backend::Runner;
use crate::error::AppError;
use crate::io::checkpoint::{CheckpointInfo, Checkpointer, Loaded, RunIdentity, CHECKPOINT_DIR};
use crate::io::csv::{continue_streamed, DocState};
use crate::io::output_dir::OutputDir;
use crate::io::progress::Progress;
use crate::io::sensitivity_files::{DesignCsv, DesignFailuresCsv};
use crate::io::sweep_files::{envelope_json, to_json, RunInfo, FAILURES_CSV};
use crate::sensitivity::config::LoadedSensitivity;
use crate::sweep::run::Shard;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The design units of a shard (see `analysis::shard_units`). Refused, before anything runs,
/// when there are more shards than pieces.
pub fn unit_range(
    study: &LoadedSensitivity,
    shard: Shard,
) -> Result<std::ops::Range<u64>, AppError> {
    let units = study.units();
    let pieces = shard_pieces(study.method(), units);
    if shard.count > pieces {
        return Err(AppError::Refused(format!(
            "--shard {}/{}: this design has {pieces} {}, so at most {pieces} shards",
            shard.index,
            shard.count,
            unit_names(study.method()).pieces
        )));
    }
    Ok(shard_units(study.method(), units, shard))
}

/// File format tag of a sensitivity study's checkpoint.
pub const SENSITIVITY_CHECKPOINT_FORMAT: &str = "crashsweep-sensitivity-checkpoint-1";

/// A study's (or shard's) state at the end of a chunk (`S`: the estimates, borrowed when
/// written, owned when read back).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SensitivityCheckpoint<S = DesignState> {
    pub run: RunIdentity,
    pub config: crate::sensitivity::config::SensitivityFile,
    pub base: Option<crate::config::Config>,
    /// The shard's design units [first, end); those before `next_unit` are folded in.
    pub first: u64,
    pub end: u64,
    pub next_unit: u64,
    /// The estimates before `finalise` (a Sobol bootstrap's open block included).
    pub estimates: S,
    pub failures: DocState,
    pub tally: Tally,
    /// design.csv's length at the checkpoint (None: the study writes none).
    pub design_csv_bytes: Option<u64>,
    pub wall_time_s: f64,
    pub checkpoints: CheckpointInfo,
}

impl CheckpointBody for SensitivityCheckpoint {
    fn run(&self) -> &RunIdentity {
        &self.run
    }
    fn configs(&self) -> serde_json::Value {
        json!({"config": self.config, "base": self.base})
    }
    fn done_of(&self) -> (u64, u64) {
        (self.next_unit - self.first, self.end - self.first)
    }
    fn unit(&self) -> &'static str {
        "design unit"
    }
}

/// What this run is, as a checkpoint records it.
fn run_identity(study: &LoadedSensitivity, shard: Shard, runner: Option<&Runner>) -> RunIdentity {
    let (backend, precision) = match runner {
        Some(r) => (r.kind(), r.precision().name()),
        None => ("analytic", "f64"),
    };
    RunIdentity::current(study.identity(), shard, backend, precision)
}

/// The checks a study's checkpoint passes before `--resume` takes it over (`OutputDir::
/// prepare_resuming`'s `load`).
pub fn sensitivity_checkpoint(
    study: &LoadedSensitivity,
    shard: Shard,
    runner: Option<&Runner>,
    staging: &Path,
) -> Result<Option<Loaded<SensitivityCheckpoint>>, AppError> {
    let now = run_identity(study, shard, runner);
    let configs = json!({
        "config": study.file,
        "base": study.sweep.as_ref().map(|s| &s.base.config),
    });
    let loaded = load_checked::<SensitivityCheckpoint>(
        staging,
        SENSITIVITY_CHECKPOINT_FORMAT,
        &now,
        &configs,
    )?;
    if let Some(l) = &loaded {
        let range = unit_range(study, shard)?;
        let b = &l.body;
        if (b.first, b.end) != (range.start, range.end)
            || !(b.first..=b.end).contains(&b.next_unit)
            || b.estimates.method() != study.method()
        {
            return Err(AppError::Refused(format!(
                "--resume: {}: design units {}..{} (next {}) of a {:?} design do not fit this \
                 shard's {}..{} of a {:?} design",
                l.path.display(),
                b.first,
                b.end,
                b.next_unit,
                b.estimates.method(),
                range.start,
                range.end,
                study.method()
            )));
        }
    }
    Ok(loaded)
}

/// Run a sensitivity design (or one shard of it) into `dir`, prepared (and locked) by the
/// caller; `runner` is the backend for the crash model (none for the analytic models).
/// Checkpoints as `resume` says, and continues from its checkpoint.
pub fn sensitivity_job(
    study: &LoadedSensitivity,
    runner: Option<&mut Runner>,
    shard: Shard,
    dir: OutputDir,
    progress: ProgressOptions,
    resume: Resume<SensitivityCheckpoint>,
) -> Result<JobOutcome, AppError> {
    let range = unit_range(study, shard)?;
    let meta = DesignMeta::of(study);
    let run_id = run_identity(study, shard, runner.as_deref());
    let mut failures = DesignFailuresCsv::new(
        unit_names(study.method()).column,
        study.sweep.is_some(),
        meta.groups.clone(),
        &meta.parameters,
        &meta.outputs,
    );
    let (mut next, mut tally, mut wall_before) = (range.start, Tally::default(), 0.0);
    let (mut estimates, mut csv_bytes, mut counts) = (None, None, CheckpointInfo::default());
    let after = resume.from.as_ref().map_or(0, |l| l.number);
    if let Some(l) = resume.from {
        let b = l.body;
        next = b.next_unit;
        tally = b.tally;
        wall_before = b.wall_time_s;
        estimates = Some(b.estimates);
        csv_bytes = b.design_csv_bytes;
        failures.restore(b.failures);
        counts = resumed_base(Some((&b.checkpoints, next)));
    }
    let csv_path = dir.staging_path("design.csv");
    let mut design = if study.design_csv {
        Some(match csv_bytes {
            Some(len) => DesignCsv::continuing(
                continue_streamed(&csv_path, len)
                    .map_err(|e| AppError::io(&csv_path, "cannot continue", e))?,
                study.sweep.is_some(),
                meta.groups.clone(),
            ),
            None => DesignCsv::new(
                std::io::BufWriter::new(std::fs::File::create(&csv_path)?),
                unit_names(study.method()).column,
                study.sweep.is_some(),
                meta.groups.clone(),
                &meta.parameters,
                &meta.outputs,
            )?,
        })
    } else {
        None
    };
    let description = runner.as_ref().map(|r| r.describe());
    let (backend, adapter, precision) = match &runner {
        Some(r) => (
            r.kind().to_string(),
            r.adapter(),
            r.precision().name().to_string(),
        ),
        None => ("analytic".into(), None, "f64".into()),
    };
    let runs_left = meta.runs_of(range.end - next);
    let mut evaluator = DesignEvaluator {
        study,
        runner,
        bar: std::sync::Arc::new(std::sync::Mutex::new(
            Progress::new(progress.mode, runs_left, progress.interval).counting_estimators(),
        )),
        done: 0,
    };
    let mut checkpointer = Checkpointer::new(dir.staging(), resume.policy, after);
    let t0 = std::time::Instant::now();
    let state = DesignState::run(
        study,
        &meta,
        &mut evaluator,
        &mut design,
        &mut failures,
        &mut tally,
        DesignStart {
            units: next..range.end,
            estimates,
            chunk_runs: resume.chunk,
        },
        &mut |end: ChunkEnd| {
            if !checkpointer.due() {
                return Ok(());
            }
            let body = SensitivityCheckpoint {
                run: run_id.clone(),
                config: study.file.clone(),
                base: study.sweep.as_ref().map(|s| s.base.config.clone()),
                first: range.start,
                end: range.end,
                next_unit: end.next_unit,
                estimates: end.estimates,
                failures: end.failures.state(),
                tally: end.tally.clone(),
                design_csv_bytes: end.design.as_mut().map(|c| c.synced_len()).transpose()?,
                wall_time_s: wall_before + t0.elapsed().as_secs_f64(),
                checkpoints: counts.plus(&checkpointer),
            };
            checkpointer
                .write(SENSITIVITY_CHECKPOINT_FORMAT, &body)
                .map_err(std::io::Error::other)
        },
    )?;
    let failed_runs = failures.rows;
    evaluator.bar().finish();
    if let Some(text) = failures.finish() {
        dir.write(FAILURES_CSV, &text)?;
    }
    if let Some(c) = design.take() {
        c.finish()?
            .into_inner()
            .map_err(|e| e.into_error())?
            .sync_all()?;
    }
    // The checkpoints are of no use once the files are written.
    let _ = std::fs::remove_dir_all(dir.staging_path(CHECKPOINT_DIR));
    let wall = wall_before + t0.elapsed().as_secs_f64();
    let run = RunInfo {
        backend,
        adapter,
        precision,
        description: description.unwrap_or_else(|| "analytic model (no integration)".into()),
        wall_time_s: wall,
        scenarios_per_s: tally.runs as f64 / wall.max(1e-9),
        rejected: tally.report.rejected,
        rejected_examples: tally.report.rejected_examples.clone(),
        checkpoints: counts.plus(&checkpointer).of(wall),
    };
    let whole = shard.count == 1;
    if whole {
        write_final(&dir, &meta, &state)?;
    } else {
        let partial = SensitivityPartial {
            identity: study.identity(),
            version: env!("CARGO_PKG_VERSION").into(),
            shard_index: shard.index,
            shard_count: shard.count,
            first: range.start,
            end: range.end,
            design_csv: study.design_csv,
            failed_runs,
            run: run.clone(),
            config: study.file.clone(),
            base: study.sweep.as_ref().map(|s| s.base.config.clone()),
            meta: meta.clone(),
            state: state.clone(),
        };
        dir.write(
            "partial.json",
            &envelope_json(SENSITIVITY_PARTIAL_FORMAT, &partial)?,
        )?;
    }
    let manifest = manifest_json(
        &study.identity(),
        &study.file,
        study.sweep.as_ref().map(|s| &s.base.config),
        &meta,
        &state,
        std::slice::from_ref(&run),
        (!whole).then_some((shard, range.start, range.end)),
        &[],
    );
    dir.write("manifest.json", &to_json(&manifest)?)?;
    let path = dir.commit()?;
    eprintln!(
        "sensitivity ({}): {} runs ({} failed) in {}, {:.1} runs/s on {}{} -> {}",
        format!("{:?}", study.method()).to_lowercase(),
        tally.runs,
        failed_runs,
        crate::io::progress::fmt_duration(wall),
        run.scenarios_per_s,
        run.description,
        if whole {
            String::new()
        } else {
            format!(", shard {}/{}", shard.index, shard.count)
        },
        path.display()
    );
    report_rejected(run.rejected, &run.rejected_examples);
    Ok(unit_outcome(path, &meta, &state))
}

/// The outcome by design units: the run did not work when every unit (in every group) was
/// dropped, since no index can then be computed.
pub(super) fn unit_outcome(path: PathBuf, meta: &DesignMeta, state: &DesignState) -> JobOutcome {
    let (units, failed) = state.units_and_failed();
    debug_assert!(meta.groups.len() as u64 * meta.units >= units);
    JobOutcome {
        path,
        unit: unit_names(meta.method).one,
        scenarios: units,
        failed,
    }
}

/// The final files of a whole design (a run or a merge).
pub(super) fn write_final(
    dir: &OutputDir,
    meta: &DesignMeta,
    state: &DesignState,
) -> Result<(), AppError> {
    for (name, contents) in state.files(meta) {
        dir.write(name, &contents)?;
    }
    Ok(())
}

/// manifest.json of a sensitivity run, shard or merge.
#[allow(clippy::too_many_arguments)]
pub(super) fn manifest_json(
    identity: &str,
    config: &crate::sensitivity::config::SensitivityFile,
    base: Option<&crate::config::Config>,
    meta: &DesignMeta,
    state: &DesignState,
    runs: &[RunInfo],
    shard: Option<(Shard, u64, u64)>,
    merged_from: &[(PathBuf, u64)],
) -> serde_json::Value {
    let same = |f: &dyn Fn(&RunInfo) -> String| super::manifest::same_or_mixed(runs, f);
    let wall: f64 = runs.iter().map(|r| r.wall_time_s).sum();
    let unit_runs = meta.runs_of(match shard {
        Some((_, first, end)) => end - first,
        None => meta.units,
    });
    let mut m = json!({
        "crate": "crashsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "identity": identity,
        "method": meta.method,
        "model": meta.model,
        "D": meta.parameters.len(),
        "parameters": meta.parameters,
        "N": meta.units,
        "units_meaning": unit_names(meta.method).meaning,
        "runs_per_unit_per_group": meta.runs_per_unit,
        "runs": unit_runs,
        "outputs": meta.outputs.len(),
        "seed": meta.seed,
        "resamples": meta.resamples,
        "confidence_level": meta.confidence_level,
        "groups": state.group_counts(),
        "backend": same(&|r| r.backend.clone()),
        "adapter": same(&|r| r.adapter.clone().unwrap_or_default()),
        "precision": same(&|r| r.precision.clone()),
        "description": same(&|r| r.description.clone()),
        "wall_time_s": wall,
        "runs_per_s": unit_runs as f64 / wall.max(1e-9),
        "input_rejected": runs.iter().map(|r| r.rejected).sum::<u64>(),
        "complete": shard.is_none(),
        "sensitivity_config": config,
        "base_config": base,
    });
    if let (Some(c), []) = (
        runs.first().and_then(|r| r.checkpoints.as_ref()),
        merged_from,
    ) {
        m["checkpoints"] = json!(c);
    }
    if let Some((s, first, end)) = shard {
        m["shard"] = json!({ "index": s.index, "count": s.count, "first": first, "end": end });
    } else if !merged_from.is_empty() {
        m["wall_time_note"] =
            json!("wall_time_s is the shards' wall times added up; runs_per_s is per worker");
        m["shards"] = json!(merged_from
            .iter()
            .zip(runs)
            .map(|((dir, index), r)| json!({
                "dir": dir.display().to_string(),
                "index": index,
                "backend": r.backend,
                "adapter": r.adapter,
                "precision": r.precision,
                "wall_time_s": r.wall_time_s,
                "runs_per_s": r.scenarios_per_s,
            }))
            .collect::<Vec<_>>());
    }
    m
}
