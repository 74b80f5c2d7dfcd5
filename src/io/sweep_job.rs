//! The `sweep` and `merge` jobs: run (a shard of) a sweep into an output directory, or combine
//! shards into the files of a single run.

use super::output_dir::OutputDir;
use super::progress::Progress;
use super::sweep_files::*;
use crate::backend::{precision_name, Runner};
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::stats::SweepAgg;
use crate::sweep::config::LoadedSweep;
use crate::sweep::run::{run_sweep, Shard};
use serde_json::json;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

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
        return Shard::parse(s).map_err(|e| AppError::Refused(format!("--shard: {e}")));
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

fn write_final(
    dir: &OutputDir,
    agg: &SweepAgg,
    base: &LoadedConfig,
    bins: u32,
) -> Result<(), AppError> {
    let cols = base.columns();
    dir.write("summary.csv", &summary_csv(agg, &cols))?;
    dir.write("risk.csv", &risk_csv(agg, base))?;
    dir.write("histograms.csv", &histograms_csv(agg, bins))
}

/// How a sweep shows its progress.
#[derive(Debug, Clone, Copy)]
pub struct ProgressOptions {
    pub mode: super::progress::ProgressMode,
    pub interval: std::time::Duration,
}

/// What a finished sweep or merge reports to the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOutcome {
    pub path: PathBuf,
    pub scenarios: u64,
    pub failed: u64,
}

impl JobOutcome {
    /// Every scenario failed: the files are written and flagged, but the run did not work.
    pub fn all_failed(&self) -> bool {
        self.scenarios > 0 && self.failed == self.scenarios
    }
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
    let mut bar = Progress::new(progress.mode, count, progress.interval);
    let report = run_sweep(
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
        &mut |done| bar.update(done),
    )
    .map_err(AppError::Runtime)?;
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
        precision: precision_name(runner.precision()).into(),
        description: runner.describe(),
        wall_time_s: wall,
        scenarios_per_s: count as f64 / wall.max(1e-9),
        rejected: report.rejected,
        rejected_examples: report.rejected_examples.clone(),
    };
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
        super::progress::fmt_duration(wall),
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
        scenarios: count,
        failed: all.failed,
    })
}

fn report_rejected(rejected: u64, examples: &[String]) {
    if rejected > 0 {
        eprintln!(
            "warning: {rejected} scenario(s) drawn outside their inputs' valid ranges were not \
             integrated (status input_rejected, counted as failed); first: {}",
            examples.first().map(String::as_str).unwrap_or("")
        );
    }
}

/// manifest.json, the same for a sweep, a shard and a merge.
struct Manifest<'a> {
    identity: String,
    version: String,
    sweep: &'a crate::sweep::config::SweepFile,
    base: &'a crate::config::Config,
    /// The shard and its range, for a sweep run.
    shard: Option<(Shard, u64, u64)>,
    agg: &'a SweepAgg,
    /// One per run: the sweep's own, or every merged shard's.
    runs: &'a [RunInfo],
    merged_from: &'a [(PathBuf, u64)],
    complete: bool,
}

impl Manifest<'_> {
    fn json(&self) -> serde_json::Value {
        let all = self
            .agg
            .groups
            .get(crate::stats::ALL)
            .cloned()
            .unwrap_or_default();
        let same = |f: &dyn Fn(&RunInfo) -> String| {
            let first = self.runs.first().map(f).unwrap_or_default();
            if self.runs.iter().all(|r| f(r) == first) {
                first
            } else {
                "mixed".into()
            }
        };
        let wall: f64 = self.runs.iter().map(|r| r.wall_time_s).sum();
        let rejected: u64 = self.runs.iter().map(|r| r.rejected).sum();
        let mut m = json!({
            "crate": "crashsweep",
            "version": self.version,
            "identity": self.identity,
            "sweep_config": self.sweep,
            "base_config": self.base,
            "seed": self.sweep.sweep.seed,
            "n": self.sweep.sweep.n,
            "scenarios": all.scenarios,
            "failed": all.failed,
            "input_rejected": rejected,
            "groups": group_counts(self.agg),
            "backend": same(&|r| r.backend.clone()),
            "adapter": same(&|r| r.adapter.clone().unwrap_or_default()),
            "precision": same(&|r| r.precision.clone()),
            "description": same(&|r| r.description.clone()),
            "wall_time_s": wall,
            "scenarios_per_s": all.scenarios as f64 / wall.max(1e-9),
            "complete": self.complete,
        });
        if let Some((shard, first, end)) = self.shard {
            m["shard"] =
                json!({ "index": shard.index, "count": shard.count, "first": first, "end": end });
            m["rejected_examples"] = json!(self.runs[0].rejected_examples);
        } else {
            m["mixed"] = json!(self
                .runs
                .windows(2)
                .any(|w| { (&w[0].backend, &w[0].precision) != (&w[1].backend, &w[1].precision) }));
            m["wall_time_note"] = json!(
                "wall_time_s is the shards' wall times added up; scenarios_per_s is per worker"
            );
            m["shards"] = json!(self
                .merged_from
                .iter()
                .zip(self.runs)
                .map(|((dir, index), r)| json!({
                    "dir": dir.display().to_string(),
                    "index": index,
                    "backend": r.backend,
                    "adapter": r.adapter,
                    "precision": r.precision,
                    "description": r.description,
                    "wall_time_s": r.wall_time_s,
                    "scenarios_per_s": r.scenarios_per_s,
                    "rejected": r.rejected,
                }))
                .collect::<Vec<_>>());
        }
        m
    }
}

/// Read and check every shard before anything is written: each one's checksum and invariants,
/// then the set (same sweep and version, every index once, no mix unless allowed).
fn read_shards(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, Partial)>, AppError> {
    if shard_dirs.is_empty() {
        return Err(AppError::Refused(
            "merge: name at least one shard directory".into(),
        ));
    }
    let mut parts = Vec::new();
    for d in shard_dirs {
        let p = read_partial(d)?;
        check_shard(d, &p)?;
        parts.push((d.clone(), p));
    }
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
        if p.scenarios_csv != first.scenarios_csv {
            return Err(AppError::Refused(format!(
                "{}: scenarios.csv {} but {} in {}",
                d.display(),
                if p.scenarios_csv {
                    "written"
                } else {
                    "not written"
                },
                if first.scenarios_csv {
                    "written"
                } else {
                    "not written"
                },
                first_dir.display()
            )));
        }
    }
    let mut seen: Vec<Vec<&PathBuf>> = vec![Vec::new(); first.shard_count as usize];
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
    parts.sort_by_key(|(_, p)| p.shard_index);
    let kinds: Vec<String> = parts
        .iter()
        .map(|(_, p)| format!("{} {}", p.run.backend, p.run.precision))
        .collect();
    if kinds.iter().any(|k| *k != kinds[0]) {
        let list: Vec<String> = parts
            .iter()
            .zip(&kinds)
            .map(|((d, _), k)| format!("{} ({k})", d.display()))
            .collect();
        if !allow_mixed {
            return Err(AppError::Refused(format!(
                "merge: the shards ran on different backends or precisions: {}; pass \
                 --allow-mixed to merge them anyway (the manifest records the mix)",
                list.join(", ")
            )));
        }
        eprintln!(
            "warning: merging shards of different backends or precisions: {}",
            list.join(", ")
        );
    }
    Ok(parts)
}

/// One shard's invariants: its index, its range, its n, its counts.
fn check_shard(d: &Path, p: &Partial) -> Result<(), AppError> {
    let bad = |what: String| {
        AppError::Refused(format!(
            "{}: inconsistent partial.json: {what}",
            d.join("partial.json").display()
        ))
    };
    if p.shard_count == 0 || p.shard_index >= p.shard_count {
        return Err(bad(format!(
            "shard index {} is not below its count {}",
            p.shard_index, p.shard_count
        )));
    }
    if p.n != p.sweep.sweep.n {
        return Err(bad(format!(
            "n = {} but its sweep config says n = {}",
            p.n, p.sweep.sweep.n
        )));
    }
    let range = Shard {
        index: p.shard_index,
        count: p.shard_count,
    }
    .range(p.n);
    if (p.first, p.end) != (range.start, range.end) {
        return Err(bad(format!(
            "it holds scenarios {}..{}, but shard {}/{} of n = {} is {}..{}",
            p.first, p.end, p.shard_index, p.shard_count, p.n, range.start, range.end
        )));
    }
    let base = LoadedConfig {
        source: "merged".into(),
        config: p.base.clone(),
    };
    let cases: Vec<u32> = p.base.cases.iter().map(|c| c.id).collect();
    p.aggregate
        .check(&base.columns(), &cases, p.end - p.first)
        .map_err(bad)
}

/// Copy every shard's scenarios.csv, in scenario order, into one file; each must have the same
/// header and exactly its shard's rows.
fn concat_scenarios(dir: &OutputDir, parts: &[(PathBuf, Partial)]) -> Result<(), AppError> {
    let out = std::fs::File::create(dir.staging_path("scenarios.csv"))?;
    let mut out = std::io::BufWriter::new(out);
    let mut header: Option<String> = None;
    for (d, p) in parts {
        let path = d.join("scenarios.csv");
        let f = std::fs::File::open(&path)
            .map_err(|e| AppError::Refused(format!("{}: cannot read: {e}", path.display())))?;
        let mut lines = std::io::BufReader::new(f).lines();
        let h = lines
            .next()
            .transpose()?
            .ok_or_else(|| AppError::Refused(format!("{}: empty file", path.display())))?;
        match &header {
            None => {
                writeln!(out, "{h}")?;
                header = Some(h);
            }
            Some(first) if *first != h => {
                return Err(AppError::Refused(format!(
                    "{}: header differs from the first shard's",
                    path.display()
                )))
            }
            Some(_) => {}
        }
        let mut expect = p.first;
        for line in lines {
            let line = line?;
            let index: Option<u64> = line.split(',').next().and_then(|c| c.parse().ok());
            if index != Some(expect) || expect >= p.end {
                return Err(AppError::Refused(format!(
                    "{}: row {} should be scenario {expect} of the shard's {}..{}",
                    path.display(),
                    expect - p.first + 1,
                    p.first,
                    p.end
                )));
            }
            writeln!(out, "{line}")?;
            expect += 1;
        }
        if expect != p.end {
            return Err(AppError::Refused(format!(
                "{}: {} rows, the shard holds {} scenarios",
                path.display(),
                expect - p.first,
                p.end - p.first
            )));
        }
    }
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    Ok(())
}

/// Check every shard (`read_shards`): the caller does it before it takes the output's lock.
pub fn check_merge(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, Partial)>, AppError> {
    read_shards(shard_dirs, allow_mixed)
}

/// Combine checked shards into the files of a single run.
pub fn merge_job(parts: Vec<(PathBuf, Partial)>, dir: OutputDir) -> Result<JobOutcome, AppError> {
    let first = &parts[0].1;
    let mut agg = first.aggregate.clone();
    for (_, p) in &parts[1..] {
        agg.merge(&p.aggregate);
    }
    let base = LoadedConfig {
        source: "merged".into(),
        config: first.base.clone(),
    };
    write_final(&dir, &agg, &base, first.sweep.sweep.histogram_bins)?;
    if first.scenarios_csv {
        concat_scenarios(&dir, &parts)?;
    }
    let runs: Vec<RunInfo> = parts.iter().map(|(_, p)| p.run.clone()).collect();
    let merged_from: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| (d.clone(), p.shard_index))
        .collect();
    let manifest = Manifest {
        identity: first.identity.clone(),
        version: first.version.clone(),
        sweep: &first.sweep,
        base: &first.base,
        shard: None,
        agg: &agg,
        runs: &runs,
        merged_from: &merged_from,
        complete: true,
    };
    dir.write("manifest.json", &to_json(&manifest.json())?)?;
    let all = agg
        .groups
        .get(crate::stats::ALL)
        .cloned()
        .unwrap_or_default();
    let path = dir.commit()?;
    eprintln!(
        "merge: {} shards, {} scenarios ({} failed) -> {}",
        parts.len(),
        all.scenarios,
        all.failed,
        path.display()
    );
    let rejected: u64 = runs.iter().map(|r| r.rejected).sum();
    let examples: Vec<String> = runs
        .iter()
        .flat_map(|r| r.rejected_examples.clone())
        .collect();
    report_rejected(rejected, &examples);
    Ok(JobOutcome {
        path,
        scenarios: all.scenarios,
        failed: all.failed,
    })
}
