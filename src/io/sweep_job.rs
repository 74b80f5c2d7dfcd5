//! The `sweep` and `merge` jobs: run (a shard of) a sweep into an output directory, or combine
//! shards into the files of a single run.

use super::config::LoadedConfig;
use super::error::AppError;
use super::output_dir::OutputDir;
use super::sweep_files::*;
use crate::backend::Runner;
use crate::metrics::Column;
use crate::stats::SweepAgg;
use crate::sweep::config::LoadedSweep;
use crate::sweep::run::{run_sweep, Shard};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::time::Instant;

/// The shard from `--shard I/N`, else from a job array's index (SLURM_ARRAY_TASK_ID with
/// SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX with CRASHSWEEP_SHARDS), else the whole sweep.
pub fn shard_from(arg: Option<&str>) -> Result<Shard, AppError> {
    if let Some(s) = arg {
        return Shard::parse(s).map_err(AppError::Refused);
    }
    let env = |k: &str| std::env::var(k).ok();
    let pair = match (env("SLURM_ARRAY_TASK_ID"), env("JOB_COMPLETION_INDEX")) {
        (Some(i), _) => Some((
            i,
            env("SLURM_ARRAY_TASK_COUNT").or_else(|| env("CRASHSWEEP_SHARDS")),
            "SLURM_ARRAY_TASK_COUNT",
        )),
        (None, Some(i)) => Some((i, env("CRASHSWEEP_SHARDS"), "CRASHSWEEP_SHARDS")),
        (None, None) => None,
    };
    match pair {
        None => Ok(Shard::WHOLE),
        Some((i, Some(n), _)) => Shard::parse(&format!("{i}/{n}")).map_err(AppError::Refused),
        Some((_, None, key)) => Err(AppError::Refused(format!(
            "a job-array index is set but {key} is not: the shard count is unknown"
        ))),
    }
}

fn columns_of(base: &LoadedConfig) -> Vec<Column> {
    base.columns()
}

fn write_final(
    dir: &OutputDir,
    agg: &SweepAgg,
    base: &LoadedConfig,
    bins: u32,
) -> Result<(), AppError> {
    let cols = columns_of(base);
    dir.write("summary.csv", &summary_csv(agg, &cols))?;
    dir.write("risk.csv", &risk_csv(agg, base))?;
    dir.write("histograms.csv", &histograms_csv(agg, bins))
}

fn progress_bar(total: u64) -> (ProgressBar, Instant) {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenarios  {per_sec}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    (bar, Instant::now())
}

/// Run a sweep (or one shard of it) into `out`.
pub fn sweep_job(
    sweep: &LoadedSweep,
    runner: &mut Runner,
    shard: Shard,
    out: &std::path::Path,
    force: bool,
) -> Result<(), AppError> {
    let dir = OutputDir::prepare(out, force)?;
    let cols = columns_of(&sweep.base);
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
    let (bar, t0) = progress_bar(count);
    let mut shown = false;
    run_sweep(
        sweep,
        runner,
        shard,
        &mut |d, o| {
            agg.add(&cols, o, d.case);
            if let Some(c) = csv.as_mut() {
                c.row(d, o).map_err(|e| format!("scenarios.csv: {e}"))?;
            }
            Ok(())
        },
        &mut |done| {
            // The bar appears only for sweeps longer than a second, and only on a terminal.
            if !shown && t0.elapsed().as_secs_f64() > 1.0 {
                bar.set_draw_target(ProgressDrawTarget::stderr());
                shown = true;
            }
            bar.set_position(done);
        },
    )
    .map_err(AppError::Runtime)?;
    bar.finish_and_clear();
    if let Some(c) = csv.take() {
        c.finish()?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let all = agg
        .groups
        .get(crate::stats::ALL)
        .cloned()
        .unwrap_or_default();
    let rate = count as f64 / wall.max(1e-9);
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
            sweep: sweep.file.clone(),
            base: sweep.base.config.clone(),
            aggregate: agg.clone(),
        };
        dir.write("partial.json", &to_json(&partial)?)?;
    }
    let manifest = json!({
        "crate": "crashsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "identity": sweep.identity(),
        "sweep_config": sweep.file,
        "base_config": sweep.base.config,
        "backend": runner.describe(),
        "seed": sweep.file.sweep.seed,
        "n": sweep.file.sweep.n,
        "shard": { "index": shard.index, "count": shard.count, "first": range.start, "end": range.end },
        "scenarios": count,
        "failed": all.failed,
        "groups": group_counts(&agg),
        "wall_time_s": wall,
        "scenarios_per_s": rate,
        "complete": whole,
    });
    dir.write("manifest.json", &to_json(&manifest)?)?;
    let path = dir.commit()?;
    eprintln!(
        "sweep: {count} scenarios ({} failed) in {wall:.1} s, {rate:.1} scenarios/s on {}{} -> {}",
        all.failed,
        runner.describe(),
        if whole {
            String::new()
        } else {
            format!(", shard {}/{}", shard.index, shard.count)
        },
        path.display()
    );
    Ok(())
}

/// Combine shard directories into the files of a single run.
pub fn merge_job(
    out: &std::path::Path,
    shard_dirs: &[std::path::PathBuf],
    force: bool,
) -> Result<(), AppError> {
    if shard_dirs.is_empty() {
        return Err(AppError::Refused(
            "merge: name at least one shard directory".into(),
        ));
    }
    let parts = shard_dirs
        .iter()
        .map(|d| read_partial(d).map(|p| (d.clone(), p)))
        .collect::<Result<Vec<_>, _>>()?;
    let (first_dir, first) = &parts[0];
    for (d, p) in &parts[1..] {
        if p.version != first.version {
            return Err(AppError::Refused(format!(
                "{}: crate version {} differs from {} in {}",
                d.display(),
                p.version,
                first.version,
                first_dir.display()
            )));
        }
        if p.identity != first.identity || p.shard_count != first.shard_count || p.n != first.n {
            return Err(AppError::Refused(format!(
                "{}: shard of a different sweep config than {}",
                d.display(),
                first_dir.display()
            )));
        }
    }
    if let Some((d, p)) = parts.iter().find(|(_, p)| p.shard_index >= p.shard_count) {
        return Err(AppError::Refused(format!(
            "{}: shard index {} is not below its count {}",
            d.display(),
            p.shard_index,
            p.shard_count
        )));
    }
    let mut seen: Vec<Vec<&std::path::PathBuf>> = vec![Vec::new(); first.shard_count as usize];
    for (d, p) in &parts {
        seen[p.shard_index as usize].push(d);
    }
    let dup: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.len() > 1)
        .map(|(i, v)| {
            format!(
                "{i} ({})",
                v.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    if !dup.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: duplicated shards: {}",
            dup.join("; ")
        )));
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_empty())
        .map(|(i, _)| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: missing shards {} of {}",
            missing.join(", "),
            first.shard_count
        )));
    }
    let mut sorted: Vec<&Partial> = parts.iter().map(|(_, p)| p).collect();
    sorted.sort_by_key(|p| p.shard_index);
    let mut agg = sorted[0].aggregate.clone();
    for p in &sorted[1..] {
        agg.merge(&p.aggregate);
    }
    let base = LoadedConfig {
        source: "merged".into(),
        config: first.base.clone(),
    };
    let dir = OutputDir::prepare(out, force)?;
    write_final(&dir, &agg, &base, first.sweep.sweep.histogram_bins)?;
    let all = agg
        .groups
        .get(crate::stats::ALL)
        .cloned()
        .unwrap_or_default();
    let manifest = json!({
        "crate": "crashsweep",
        "version": first.version,
        "identity": first.identity,
        "sweep_config": first.sweep,
        "base_config": first.base,
        "merged_from": shard_dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
        "seed": first.sweep.sweep.seed,
        "n": first.n,
        "scenarios": all.scenarios,
        "failed": all.failed,
        "groups": group_counts(&agg),
        "complete": true,
    });
    dir.write("manifest.json", &to_json(&manifest)?)?;
    let path = dir.commit()?;
    eprintln!(
        "merge: {} shards, {} scenarios ({} failed) -> {}",
        sorted.len(),
        all.scenarios,
        all.failed,
        path.display()
    );
    Ok(())
}
