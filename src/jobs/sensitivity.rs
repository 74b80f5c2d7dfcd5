//! The `sensitivity` job: run (a shard of) a Sobol, Morris or grid design (`analysis`) on
//! the backend and write the tidy files (or, for a shard, the mergeable partial.json that
//! `merge` combines bit for bit).

use super::outcome::{report_rejected, JobOutcome, ProgressOptions};
use crate::analysis::run::DesignEvaluator;
use crate::analysis::state::*;
use crate::analysis::{shard_pieces, shard_units, unit_names};
use crate::backend::Runner;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::progress::Progress;
use crate::io::sensitivity_files::{DesignCsv, DesignFailuresCsv};
use crate::io::sweep_files::{envelope_json, to_json, RunInfo, FAILURES_CSV};
use crate::sensitivity::config::LoadedSensitivity;
use crate::sweep::run::{RunReport, Shard};
use serde_json::json;
use std::path::PathBuf;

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

/// Run a sensitivity design (or one shard of it) into `dir`, prepared (and locked) by the
/// caller; `runner` is the backend for the crash model (none for the analytic models).
pub fn sensitivity_job(
    study: &LoadedSensitivity,
    runner: Option<&mut Runner>,
    shard: Shard,
    dir: OutputDir,
    progress: ProgressOptions,
) -> Result<JobOutcome, AppError> {
    let range = unit_range(study, shard)?;
    let meta = DesignMeta::of(study);
    let runs_total = meta.runs_of(range.end - range.start);
    let mut design = if study.design_csv {
        let f = std::fs::File::create(dir.staging_path("design.csv"))?;
        Some(DesignCsv::new(
            std::io::BufWriter::new(f),
            unit_names(study.method()).column,
            study.sweep.is_some(),
            meta.groups.clone(),
            &meta.parameters,
            &meta.outputs,
        )?)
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
    let mut evaluator = DesignEvaluator {
        study,
        runner,
        bar: std::sync::Arc::new(std::sync::Mutex::new(
            Progress::new(progress.mode, runs_total, progress.interval).counting_estimators(),
        )),
        done: 0,
        report: RunReport::default(),
    };
    let mut failures = DesignFailuresCsv::new(
        unit_names(study.method()).column,
        study.sweep.is_some(),
        meta.groups.clone(),
        &meta.parameters,
        &meta.outputs,
    );
    let state = DesignState::run(
        study,
        &meta,
        &mut evaluator,
        &mut design,
        &mut failures,
        range.clone(),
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
    let wall = evaluator.bar().elapsed_s();
    let run = RunInfo {
        backend,
        adapter,
        precision,
        description: description.unwrap_or_else(|| "analytic model (no integration)".into()),
        wall_time_s: wall,
        scenarios_per_s: evaluator.done as f64 / wall.max(1e-9),
        rejected: evaluator.report.rejected,
        rejected_examples: evaluator.report.rejected_examples.clone(),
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
        evaluator.done,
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
    report_rejected(
        evaluator.report.rejected,
        &evaluator.report.rejected_examples,
    );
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
