//! The `verify` job: N random scenarios through the evaluation seam on the GPU and on the CPU
//! reference, every metric compared against its tolerance; a failure names the tolerance and the scenario.

use crate::backend::Runner;
use crate::config::schema::Method;
use crate::config::LoadedConfig;
use crate::cpu::Precision;
use crate::error::AppError;
use crate::eval::inputs::ScenarioInputs;
use crate::eval::{CrashModel, Histories, Model, Row};
use crate::model::Outputs;
use crate::stats::agreement::{compare_with, peak_time_outliers, ReferenceHistories, Tolerance};
use crate::sweep::verify_inputs;

/// The crash model of the seam with the four first-class inputs verify (and the accuracy
/// gate) draws.
pub fn verify_model(cfg: &LoadedConfig) -> Result<CrashModel<'_>, AppError> {
    Ok(CrashModel::new(
        &cfg.source,
        cfg,
        None,
        vec![
            "impact_speed_kmh",
            "mass_kg",
            "cg_height_m",
            "belt_total_stiffness_npm",
        ],
    )?)
}

/// Rows of verify's drawn scenarios for `verify_model`.
pub fn verify_rows(inputs: &[ScenarioInputs]) -> Vec<Row> {
    inputs
        .iter()
        .enumerate()
        .map(|(i, s)| Row {
            index: i as u64,
            case: s.case,
            values: vec![
                s.impact_speed_kmh,
                s.mass_kg,
                s.cg_height_m,
                s.belt_total_stiffness_npm,
            ],
        })
        .collect()
}

/// Whether every tolerance holds. `gpu` is the opened GPU runner, `reference` the CPU float
/// type.
pub fn verify_job(
    n: usize,
    seed: u64,
    cfg: &LoadedConfig,
    gpu: &mut Runner,
    reference: Precision,
) -> Result<bool, AppError> {
    let report = verify_report(n, seed, cfg, gpu, reference)?;
    print!("{}", report.text);
    Ok(report.passed)
}

/// What `verify` found: the table, the speeds and the verdict as it prints them.
#[derive(Debug, Clone)]
pub struct VerifyReport {
    pub text: String,
    pub passed: bool,
}

/// `verify_job`'s comparison, its report returned rather than printed (the Python package's
/// `crashsweep.verify`).
pub fn verify_report(
    n: usize,
    seed: u64,
    cfg: &LoadedConfig,
    gpu: &mut Runner,
    reference: Precision,
) -> Result<VerifyReport, AppError> {
    use std::fmt::Write as _;
    if !gpu.is_gpu() {
        return Err(AppError::Runtime(
            "verify needs a GPU adapter and --backend auto found none that works (see \
             `crashsweep devices`)"
                .into(),
        ));
    }
    let cases: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let inputs = verify_inputs(seed, n, &cases);
    let model = verify_model(cfg)?;
    let rows = verify_rows(&inputs);
    let outputs_on = |runner: &mut Runner| -> Result<(Vec<Outputs>, f64), AppError> {
        let t = std::time::Instant::now();
        let e = model.evaluate(Some(runner), &rows, &Histories::NONE, &mut |_| {})?;
        let seconds = t.elapsed().as_secs_f64();
        Ok((e.outputs()?.0, seconds))
    };
    let (g, gpu_s) = outputs_on(gpu)?;
    let mut cpu = Runner::Cpu(reference);
    let (c, cpu_s) = outputs_on(&mut cpu)?;
    // The adaptive solver's step counts differ between f32 and f64 by design (each float type
    // estimates its own error): they are reported, not judged.
    let tolerance = Tolerance {
        steps: cfg.config.schedule.method == Method::Rk4,
        ..Tolerance::VERIFY
    };
    let columns = cfg.columns();
    let fine = finest_histories(cfg);
    let histories = reference_histories(
        &verify_model(&fine)?,
        &rows,
        &peak_time_outliers(&columns, &c, &g, tolerance),
        &mut cpu,
    )?;
    let report = compare_with(&columns, &c, &g, tolerance, &histories);
    let mut text = report.table();
    let _ = writeln!(
        text,
        "reference {}: {:.1} s ({:.1} scenarios/s); {}: {:.1} s ({:.1} scenarios/s)",
        cpu.describe(),
        cpu_s,
        n as f64 / cpu_s,
        gpu.describe(),
        gpu_s,
        n as f64 / gpu_s
    );
    if report.ok() {
        let _ = writeln!(text, "verify: PASS");
    } else {
        let describe = |i: usize| {
            let s = &inputs[i];
            format!(
                "case {}, {:.2} km/h, {:.1} kg, CG {:.3} m, belts {:.0} N/m; seed {seed}",
                s.case, s.impact_speed_kmh, s.mass_kg, s.cg_height_m, s.belt_total_stiffness_npm
            )
        };
        let _ = writeln!(text, "verify: FAIL");
        for line in report.failures(&describe) {
            let _ = writeln!(text, "  {line}");
        }
    }
    Ok(VerifyReport {
        text,
        passed: report.ok(),
    })
}

/// `cfg` recording its histories at the finest period its schedule allows (one of the RK4
/// steps, which both must divide): the signal between samples is read linearly, and at the
/// shipped 0.5 ms a peak's top was read 0.5 % low. The recorder reads the dense output: the
/// steps are the same at any period.
fn finest_histories(cfg: &LoadedConfig) -> LoadedConfig {
    let mut fine = cfg.clone();
    let s = &mut fine.config.schedule;
    s.output_period_s = s.dt_precrash_s.max(s.dt_post_s);
    match crate::config::validate(&fine.source, &fine.config) {
        Ok(()) => fine,
        Err(_) => cfg.clone(),
    }
}

/// The reference path's histories of the scenarios `which` (indices into `rows`), integrated
/// again with a recorder: the few whose times of extrema are judged by the signal's value.
fn reference_histories(
    model: &CrashModel<'_>,
    rows: &[Row],
    which: &[usize],
    reference: &mut Runner,
) -> Result<ReferenceHistories, AppError> {
    if which.is_empty() {
        return Ok(ReferenceHistories::new());
    }
    let picked: Vec<Row> = which.iter().map(|&i| rows[i].clone()).collect();
    let e = model.evaluate(
        Some(reference),
        &picked,
        &Histories::of(0..picked.len()),
        &mut |_| {},
    )?;
    let (_, recorded) = e.outputs()?;
    Ok(recorded
        .into_iter()
        .map(|(k, history)| (which[k], history))
        .collect())
}
