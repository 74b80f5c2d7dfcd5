//! The `paper` job (every case of a model config) and the `run` job (one case with overrides):
//! integrate cases with their histories through the evaluation seam and write summary.csv
//! and histories/caseN.csv.

use super::outcome::JobOutcome;
use crate::backend::Runner;
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::eval::{CrashModel, Histories, Model};
use crate::io::output_dir::OutputDir;
use crate::io::paper_table::paper_table;
use crate::io::results::{write_case_results, CaseResult};

/// The cases `ids` of `cfg` as given, with their histories, through the seam.
fn run_cases(
    cfg: &LoadedConfig,
    ids: &[u32],
    runner: &mut Runner,
) -> Result<Vec<CaseResult>, AppError> {
    let model = CrashModel::nominal(cfg);
    let rows = CrashModel::case_rows(ids);
    let evaluation = model.evaluate(
        Some(runner),
        &rows,
        &Histories::of(0..rows.len()),
        &mut |_| {},
    )?;
    let (outputs, histories) = evaluation.outputs()?;
    Ok(ids
        .iter()
        .zip(outputs)
        .zip(histories)
        .map(|((&id, outputs), (_, history))| CaseResult {
            case_id: id,
            name: cfg.case(id).map(|c| c.name.clone()).unwrap_or_default(),
            outputs,
            history,
        })
        .collect())
}

fn write_and_report(
    cfg: &LoadedConfig,
    dir: OutputDir,
    results: &[CaseResult],
) -> Result<JobOutcome, AppError> {
    write_case_results(&dir, &cfg.columns(), results)?;
    let path = dir.commit()?;
    let failed = results.iter().filter(|r| r.outputs.failed()).count();
    eprintln!(
        "wrote {} ({} case(s), {} failed)",
        path.display(),
        results.len(),
        failed
    );
    Ok(JobOutcome {
        path,
        unit: "scenario",
        scenarios: results.len() as u64,
        failed: failed as u64,
    })
}

/// Every case of the config, the table beside the paper's figures on stdout.
pub fn paper_job(
    cfg: &LoadedConfig,
    runner: &mut Runner,
    dir: OutputDir,
) -> Result<JobOutcome, AppError> {
    let ids: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let results = run_cases(cfg, &ids, runner)?;
    print!("{}", paper_table(&results));
    write_and_report(cfg, dir, &results)
}

/// One case.
pub fn run_job(
    cfg: &LoadedConfig,
    case: u32,
    runner: &mut Runner,
    dir: OutputDir,
) -> Result<JobOutcome, AppError> {
    let results = run_cases(cfg, &[case], runner)?;
    write_and_report(cfg, dir, &results)
}
