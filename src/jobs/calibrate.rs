//! The `calibrate` job: search the parameters (calibrate::search), evaluate the base and the
//! fit once more with every history, and write candidates.csv, fit.csv, calibrated.toml,
//! profiles.csv, correlations.csv, identifiability.csv, curves.csv and manifest.json into the
//! output directory, whole or not at all.

use super::outcome::JobOutcome;
use crate::backend::Runner;
use crate::calibrate::files::*;
use crate::calibrate::search::{run_search, Candidate, CandidateStatus, Evaluator, SearchProgress};
use crate::calibrate::LoadedCalibration;
use crate::error::AppError;
use crate::eval::Row;
use crate::io::output_dir::OutputDir;
use serde_json::json;
use std::time::{Duration, Instant};

/// Least time between two progress lines.
const PROGRESS_INTERVAL: Duration = Duration::from_secs(2);

/// The worst targets of a candidate, as progress names them.
fn worst_targets(cal: &LoadedCalibration, c: &Candidate, n: usize) -> String {
    let mut by: Vec<(usize, f64)> = c
        .targets
        .iter()
        .enumerate()
        .map(|(i, v)| (i, v.cost(cal.targets[i].weight)))
        .collect();
    by.sort_by(|a, b| b.1.total_cmp(&a.1));
    by.iter()
        .take(n)
        .map(|(i, _)| format!("{} {:.3}", cal.targets[*i].name, c.targets[*i].residual))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Run the calibration `cal` on `runner` into `dir`.
pub fn calibrate_job(
    cal: &LoadedCalibration,
    runner: &mut Runner,
    dir: OutputDir,
) -> Result<JobOutcome, AppError> {
    let started = Instant::now();
    let ev = Evaluator::new(cal)?;
    let mut last = Instant::now() - PROGRESS_INTERVAL;
    let mut show = |p: &SearchProgress| {
        if last.elapsed() < PROGRESS_INTERVAL && p.evaluations < p.budget {
            return;
        }
        last = Instant::now();
        eprintln!(
            "calibrate: {}/{} evaluations ({}), best objective {} (candidate {}); worst \
             residuals: {}",
            p.evaluations,
            p.budget,
            p.stage.name(),
            crate::io::csv::fmt_f64(p.best.objective),
            p.best.index,
            worst_targets(cal, p.best, 3)
        );
    };
    let searched = run_search(&ev, runner, &mut show)?;
    let search_s = started.elapsed().as_secs_f64();
    let base = &searched.candidates[0];
    let best = &searched.candidates[searched.best];
    // The base and the fit again, every case's history recorded as `paper` records them: for
    // curves.csv and for fit.csv, which so holds what `paper --config calibrated.toml` gives
    // (a recorded run also samples its peaks at the output ticks, so a peak may differ from
    // the search's unrecorded run of the same candidate in its last digits).
    let again = ev.evaluate(runner, 0, &[base.values.clone(), best.values.clone()], true)?;
    let curve_of = |runs: &crate::calibrate::search::CaseRuns| -> Vec<Option<Vec<f64>>> {
        cal.targets
            .iter()
            .filter_map(|t| {
                let c = t.curve.as_ref()?;
                let j = cal.cases.iter().position(|k| t.spec.cases() == [*k])?;
                Some(runs.histories[j].as_ref().and_then(|h| c.model_curve(h)))
            })
            .collect()
    };
    let (base_curves, fit_curves) = (curve_of(&again[0].1), curve_of(&again[1].1));
    let fitted = ev.model.config(&Row {
        index: best.index,
        case: cal.cases[0],
        values: best.values.clone(),
    })?;
    dir.write("candidates.csv", &candidates_csv(cal, &searched))?;
    let (base_run, fit_run) = (&again[0].0, &again[1].0);
    dir.write("fit.csv", &fit_csv(cal, base_run, fit_run))?;
    // The command that reproduces the fit: the backend and float type it ran on.
    let command = if runner.is_gpu() {
        "--backend gpu".to_string()
    } else {
        format!("--backend cpu --precision {}", runner.precision().name())
    };
    dir.write(
        "calibrated.toml",
        &calibrated_toml(cal, &fitted, best, base.objective, &command)?,
    )?;
    dir.write("profiles.csv", &profiles_csv(cal, &searched))?;
    dir.write("correlations.csv", &correlations_csv(cal, &searched))?;
    dir.write("identifiability.csv", &identifiability_csv(cal, &searched))?;
    if cal.targets.iter().any(|t| t.curve.is_some()) {
        dir.write("curves.csv", &curves_csv(cal, &base_curves, &fit_curves))?;
    }
    let candidates = searched.candidates.len() as u64;
    let failed = searched
        .candidates
        .iter()
        .filter(|c| c.status != CandidateStatus::Ok)
        .count() as u64;
    let scenarios = candidates * cal.cases.len() as u64;
    let wall = started.elapsed().as_secs_f64();
    let manifest = json!({
        "command": "calibrate",
        "calibration": cal.source,
        "base": cal.base.source,
        "identity": format!("{:016x}", crate::sweep::config::fnv1a64(
            format!("{}{}", cal.text, env!("CARGO_PKG_VERSION")).as_bytes())),
        "version": env!("CARGO_PKG_VERSION"),
        "seed": cal.file.calibration.seed,
        "budget": cal.file.calibration.budget,
        "global": cal.global,
        "cases": cal.cases,
        "parameters": cal.space.names(),
        "targets": cal.targets.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
        "candidates": candidates,
        "failed": failed,
        "scenarios": scenarios,
        "ipop_runs": searched.runs,
        "best": {
            "index": best.index,
            "stage": best.stage.name(),
            "objective": best.objective,
        },
        "base_objective": base.objective,
        "backend": runner.kind(),
        "adapter": runner.adapter(),
        "precision": runner.precision().name(),
        "search_wall_time_s": search_s,
        "wall_time_s": wall,
        "candidates_per_s": candidates as f64 / search_s.max(1e-9),
        "scenarios_per_s": scenarios as f64 / search_s.max(1e-9),
    });
    dir.write(
        "manifest.json",
        &serde_json::to_string_pretty(&manifest).expect("JSON"),
    )?;
    let path = dir.commit()?;
    eprintln!(
        "wrote {} ({candidates} candidates, {failed} failed; objective {} from the base's {}; \
         {:.1} candidates/s)",
        path.display(),
        crate::io::csv::fmt_f64(best.objective),
        crate::io::csv::fmt_f64(base.objective),
        candidates as f64 / search_s.max(1e-9)
    );
    Ok(JobOutcome {
        path,
        unit: "candidate",
        scenarios: candidates,
        failed,
    })
}
