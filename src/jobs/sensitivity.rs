//! The `sensitivity` job: run (a shard of) a Sobol, Morris or grid design through the batch
//! engine, fold every run into the streaming estimators as it comes, and write the tidy files
//! (or, for a shard, the mergeable partial.json that `merge` combines bit for bit).

use super::outcome::{report_rejected, JobOutcome, ProgressOptions};
use crate::backend::Runner;
use crate::error::AppError;
use crate::eval::pipeline::{drive, Stopped};
use crate::io::output_dir::OutputDir;
use crate::io::progress::Progress;
use crate::io::sensitivity_files::*;
use crate::io::sweep_files::{envelope_json, to_json, RunInfo};
use crate::sensitivity::config::{LoadedSensitivity, Method, Settings};
use crate::sensitivity::runs::*;
use crate::stats::design_failures::{DesignFailures, RunValues};
use crate::stats::morris_effects::MorrisGroup;
use crate::stats::sobol_analysis::SobolGroup;
use crate::stats::sobol_indices::TermLayout;
use crate::sweep::run::{RunReport, Shard};
use serde_json::json;
use std::path::PathBuf;

/// Runs integrated per engine call (the GPU engine cuts them into device-sized batches).
pub const CHUNK_RUNS: u64 = 16_384;

/// The design units of a shard: Sobol base rows cut at bootstrap blocks (a block is never
/// split, see stats::bootstrap), trajectories or grid runs evenly. Refused, before anything
/// runs, when there are more shards than pieces.
pub fn unit_range(
    study: &LoadedSensitivity,
    shard: Shard,
) -> Result<std::ops::Range<u64>, AppError> {
    let units = study.units();
    let (pieces, what) = match study.method {
        Method::Sobol => (
            units.div_ceil(crate::stats::bootstrap::BLOCK_ROWS),
            "blocks of base rows",
        ),
        Method::Morris => (units, "trajectories"),
        Method::Grid => (units, "grid runs"),
    };
    if shard.count > pieces {
        return Err(AppError::Refused(format!(
            "--shard {}/{}: this design has {pieces} {what}, so at most {pieces} shards",
            shard.index, shard.count
        )));
    }
    Ok(design_range(study.method, units, shard))
}

/// A shard's design units (see `unit_range`).
pub fn design_range(method: Method, units: u64, shard: Shard) -> std::ops::Range<u64> {
    match method {
        Method::Sobol => crate::stats::bootstrap::block_range(units, shard.index, shard.count),
        _ => shard.range(units),
    }
}

fn meta(study: &LoadedSensitivity) -> DesignMeta {
    let (resamples, confidence_level) = match study.settings {
        Settings::Sobol {
            resamples,
            confidence_level,
            ..
        }
        | Settings::Morris {
            resamples,
            confidence_level,
            ..
        } => (resamples, confidence_level),
        Settings::Grid { .. } => (0, 0.0),
    };
    DesignMeta {
        method: study.method,
        model: study.model,
        parameters: varied_names(study),
        outputs: output_names(study),
        groups: study.groups.iter().map(|g| g.name.clone()).collect(),
        units: study.units(),
        runs_per_unit: study.runs_per_unit(),
        seed: study.seed,
        resamples,
        confidence_level,
        cases: match &study.settings {
            Settings::Grid { cases, .. } => cases.len(),
            _ => 1,
        },
    }
}

fn run_values<'a>(evals: &'a [Evaluated]) -> Vec<RunValues<'a>> {
    evals
        .iter()
        .map(|e| RunValues {
            status: e.status,
            values: &e.values,
        })
        .collect()
}

/// Integrates a design's chunks of runs; what folds them into the estimators runs on its own
/// thread (`run_chunks`).
struct DesignEvaluator<'a> {
    study: &'a LoadedSensitivity,
    runner: Option<&'a mut Runner>,
    bar: Progress,
    done: u64,
    report: RunReport,
}

impl DesignEvaluator<'_> {
    fn evaluate(&mut self, runs: &[DesignRun]) -> Result<Vec<Evaluated>, AppError> {
        let before = self.done as f64;
        let bar = &mut self.bar;
        let evals = evaluate(
            self.study,
            self.runner.as_deref_mut(),
            runs,
            &mut self.report,
            &mut |k| bar.update(before + k),
        )?;
        self.done += runs.len() as u64;
        self.bar.update(self.done as f64);
        Ok(evals)
    }
}

type DesignWriter = DesignCsv<std::io::BufWriter<std::fs::File>>;

/// What folds a chunk's runs and their results into a method's state.
type Fold<'a> = dyn FnMut(&[DesignRun], &[Evaluated]) + Send + 'a;

/// Evaluate every chunk on the evaluator while the pipeline's consumer thread (`eval::pipeline`)
/// writes the previous one's design.csv rows and folds it into the estimators (in chunk
/// order: the same state as folding each after its evaluation, with the host's work off the
/// engine's path). The failed runs.
fn run_chunks(
    evaluator: &mut DesignEvaluator,
    design: &mut Option<DesignWriter>,
    chunks: &mut dyn Iterator<Item = Vec<DesignRun>>,
    fold: &mut Fold,
) -> Result<u64, AppError> {
    let mut failed = 0;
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
        failed += evals.iter().filter(|e| e.status != 0).count() as u64;
        fold(&runs, &evals);
        Ok(())
    })
    .map_err(|e| match e {
        Stopped::Produce(e) => e,
        Stopped::Consume(e) => AppError::from(e),
    })?;
    Ok(failed)
}

/// A chunk of runs and what they gave.
type Chunk = (Vec<DesignRun>, Vec<Evaluated>);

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
    let meta = meta(study);
    let groups = study.groups.len() as u64;
    let runs_total = (range.end - range.start) * study.runs_per_unit() * groups;
    let design = if study.design_csv {
        let f = std::fs::File::create(dir.staging_path("design.csv"))?;
        let unit = match study.method {
            Method::Sobol => "base_row",
            Method::Morris => "trajectory",
            Method::Grid => "run",
        };
        Some(DesignCsv::new(
            std::io::BufWriter::new(f),
            unit,
            study.sweep.is_some(),
            meta.groups.clone(),
            &meta.parameters,
            &meta.outputs,
        )?)
    } else {
        None
    };
    let description = runner.as_ref().map(|r| r.describe());
    let run_info = |r: &Option<&mut Runner>| match r {
        Some(r) => (
            r.kind().to_string(),
            r.adapter(),
            r.precision().name().to_string(),
        ),
        None => ("analytic".into(), None, "f64".into()),
    };
    let (backend, adapter, precision) = run_info(&runner);
    let mut design = design;
    let mut evaluator = DesignEvaluator {
        study,
        runner,
        bar: Progress::new(progress.mode, runs_total, progress.interval),
        done: 0,
        report: RunReport::default(),
    };
    let (state, failed_runs) = match &study.settings {
        Settings::Sobol {
            second_order,
            resamples,
            ..
        } => {
            let layout = TermLayout::new(study.factors.len(), *second_order);
            let mut sobol: Vec<SobolGroup> = study
                .groups
                .iter()
                .map(|g| {
                    SobolGroup::new(
                        &g.name,
                        layout,
                        meta.outputs.len(),
                        study.seed,
                        *resamples as usize,
                    )
                })
                .collect();
            let per_row = study.runs_per_unit() as usize;
            let rows_per_chunk = (CHUNK_RUNS / (per_row as u64 * groups)).max(1);
            let mut chunks = range
                .clone()
                .step_by(rows_per_chunk as usize)
                .map(|start| sobol_runs(study, start..(start + rows_per_chunk).min(range.end)));
            let failed = run_chunks(
                &mut evaluator,
                &mut design,
                &mut chunks,
                &mut |runs, evals| {
                    let values = run_values(evals);
                    let rows = runs.len() / (per_row * sobol.len());
                    let start = runs[0].unit;
                    for (g, group) in sobol.iter_mut().enumerate() {
                        for k in 0..rows {
                            let at = (g * rows + k) * per_row;
                            group.add_row(start + k as u64, &values[at..at + per_row]);
                        }
                    }
                },
            )?;
            sobol.iter_mut().for_each(SobolGroup::finish);
            (DesignState::Sobol(sobol), failed)
        }
        Settings::Morris {
            trajectories,
            levels,
            optimal_from,
            ..
        } => {
            let d = study.factors.len();
            let all = crate::sensitivity::morris::design(
                study.seed,
                *trajectories,
                d,
                *levels,
                *optimal_from,
            );
            let mut morris: Vec<MorrisGroup> = study
                .groups
                .iter()
                .map(|g| MorrisGroup::new(&g.name, d, meta.outputs.len()))
                .collect();
            let per = d + 1;
            let per_chunk = (CHUNK_RUNS / (per as u64 * groups)).max(1);
            let trajectory_chunks = || {
                range.clone().step_by(per_chunk as usize).map(|start| {
                    (start..(start + per_chunk).min(range.end))
                        .map(|t| (t, all[t as usize].clone()))
                        .collect::<Vec<_>>()
                })
            };
            let mut chunks = trajectory_chunks().map(|c| morris_runs(study, &c));
            let all = &all;
            let failed = run_chunks(
                &mut evaluator,
                &mut design,
                &mut chunks,
                &mut |runs, evals| {
                    let values = run_values(evals);
                    let count = runs.len() / (per * morris.len());
                    for (g, group) in morris.iter_mut().enumerate() {
                        for k in 0..count {
                            let at = (g * count + k) * per;
                            let t = runs[at].unit;
                            group.add_trajectory(t, &values[at..at + per], &all[t as usize].steps);
                        }
                    }
                },
            )?;
            (DesignState::Morris(morris), failed)
        }
        Settings::Grid { .. } => {
            let mut rows = Vec::new();
            let mut chunks = range
                .clone()
                .step_by(CHUNK_RUNS as usize)
                .map(|start| grid_runs(study, start..(start + CHUNK_RUNS).min(range.end)));
            let failed = run_chunks(
                &mut evaluator,
                &mut design,
                &mut chunks,
                &mut |runs, evals| {
                    for (r, e) in runs.iter().zip(evals) {
                        rows.push(grid_row(r, e, meta.cases));
                    }
                },
            )?;
            (DesignState::Grid(rows), failed)
        }
    };
    evaluator.bar.finish();
    if let Some(c) = design.take() {
        c.finish()?
            .into_inner()
            .map_err(|e| e.into_error())?
            .sync_all()?;
    }
    let wall = evaluator.bar.elapsed_s();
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
        format!("{:?}", study.method).to_lowercase(),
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
    let (unit, units, failed) = match state {
        DesignState::Sobol(gs) => (
            "base row",
            gs.iter().map(|g| g.rows).sum(),
            gs.iter().map(|g| g.dropped.units).sum(),
        ),
        DesignState::Morris(gs) => (
            "trajectory",
            gs.iter().map(|g| g.trajectories).sum(),
            gs.iter().map(|g| g.dropped.units).sum(),
        ),
        DesignState::Grid(rows) => (
            "grid run",
            rows.len() as u64,
            rows.iter()
                .filter(|r| r.last().is_some_and(|s| s != "ok"))
                .count() as u64,
        ),
    };
    debug_assert!(meta.groups.len() as u64 * meta.units >= units);
    JobOutcome {
        path,
        unit,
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
    match state {
        DesignState::Sobol(groups) => {
            let results: Vec<(String, Vec<_>)> = groups
                .iter()
                .map(|g| (g.name.clone(), g.results(meta.confidence_level)))
                .collect();
            dir.write(
                "sobol.csv",
                &sobol_csv(&results, &meta.outputs, &meta.parameters),
            )?;
            if groups.first().is_some_and(|g| g.layout.second_order) {
                dir.write(
                    "sobol2.csv",
                    &sobol2_csv(&results, &meta.outputs, &meta.parameters),
                )?;
            }
            dir.write(
                "convergence.csv",
                &convergence_csv(groups, meta.units, &meta.outputs, &meta.parameters),
            )
        }
        DesignState::Morris(groups) => {
            let stats: Vec<(String, Vec<_>)> = groups
                .iter()
                .map(|g| {
                    (
                        g.name.clone(),
                        g.results(meta.resamples as usize, meta.confidence_level, meta.seed),
                    )
                })
                .collect();
            dir.write(
                "morris.csv",
                &morris_csv(&stats, &meta.outputs, &meta.parameters),
            )
        }
        DesignState::Grid(rows) => {
            dir.write("grid.csv", &grid_csv(&meta.parameters, &meta.outputs, rows))
        }
    }
}

/// Per group: units run, kept (N_effective) and dropped with their reasons.
fn group_counts(state: &DesignState) -> serde_json::Value {
    let entry = |units: u64, f: &DesignFailures| {
        json!({
            "units": units,
            "n_effective": units - f.units,
            "dropped": f.units,
            "dropped_non_finite": f.non_finite,
            "dropped_v0_not_converged": f.v0_not_converged,
            "dropped_energy_residual": f.energy_residual,
            "dropped_input_rejected": f.input_rejected,
            "dropped_step_cap": f.step_cap,
        })
    };
    let mut m = serde_json::Map::new();
    match state {
        DesignState::Sobol(gs) => gs.iter().for_each(|g| {
            m.insert(g.name.clone(), entry(g.rows, &g.dropped));
        }),
        DesignState::Morris(gs) => gs.iter().for_each(|g| {
            m.insert(g.name.clone(), entry(g.trajectories, &g.dropped));
        }),
        DesignState::Grid(rows) => {
            let failed = rows
                .iter()
                .filter(|r| r.last().is_some_and(|s| s != "ok"))
                .count();
            m.insert(
                crate::stats::ALL.into(),
                json!({ "runs": rows.len(), "failed": failed }),
            );
        }
    }
    serde_json::Value::Object(m)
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
    let unit_runs: u64 = match shard {
        Some((_, first, end)) => end - first,
        None => meta.units,
    } * meta.runs_per_unit
        * meta.groups.len() as u64;
    let mut m = json!({
        "crate": "crashsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "identity": identity,
        "method": meta.method,
        "model": meta.model,
        "D": meta.parameters.len(),
        "parameters": meta.parameters,
        "N": meta.units,
        "units_meaning": match meta.method {
            Method::Sobol => "base rows",
            Method::Morris => "trajectories",
            Method::Grid => "grid points × cases",
        },
        "runs_per_unit_per_group": meta.runs_per_unit,
        "runs": unit_runs,
        "outputs": meta.outputs.len(),
        "seed": meta.seed,
        "resamples": meta.resamples,
        "confidence_level": meta.confidence_level,
        "groups": group_counts(state),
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
