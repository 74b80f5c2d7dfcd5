//! `verify --accuracy`: the integrators against a converged reference, on the CPU in f64. The
//! reference is RK4 at a quarter of the configured fixed steps; the adaptive solver (with the
//! config's tolerances) must hold every continuous metric within `ACCURACY_REL_TOL` at the
//! 99.9th percentile (the floors of `floor_for`), booleans and statuses in 99.9 % of
//! scenarios, on the config's cases as given and on N random scenarios over the default sweep
//! ranges. RK4 on the configured steps is measured against the same reference beside it.

use super::verify::{verify_model, verify_rows};
use crate::backend::Runner;
use crate::config::schema::Method;
use crate::config::LoadedConfig;
use crate::cpu::Precision;
use crate::error::AppError;
use crate::eval::{CrashModel, Histories, Model};
use crate::model::Outputs;
use crate::stats::agreement::{compare_at, Report, Tolerance, ACCURACY_REL_TOL};
use crate::sweep::verify_inputs;

/// The reference's steps, as a fraction of the configured ones.
pub const REFERENCE_STEP_FRACTION: f64 = 0.25;

/// One integrator's run over the scenario set.
struct Solved {
    label: &'static str,
    outputs: Vec<Outputs>,
    seconds: f64,
}

impl Solved {
    fn mean(&self, f: impl Fn(&Outputs) -> u32) -> f64 {
        self.outputs.iter().map(|o| f(o) as f64).sum::<f64>() / self.outputs.len().max(1) as f64
    }
}

/// The config with another integrator: `method`, and the fixed steps scaled by `step_scale`.
fn variant(cfg: &LoadedConfig, method: Method, step_scale: f64) -> LoadedConfig {
    let mut c = cfg.clone();
    let s = &mut c.config.schedule;
    s.method = method;
    s.dt_precrash_s *= step_scale;
    s.dt_crash_s *= step_scale;
    s.dt_post_s *= step_scale;
    c
}

/// The config's cases as given, then `n` random scenarios, through the seam on the CPU in f64.
fn solve(label: &'static str, cfg: &LoadedConfig, n: usize, seed: u64) -> Result<Solved, AppError> {
    let cases: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let nominal = CrashModel::nominal(cfg);
    let drawn = verify_model(cfg)?;
    let case_rows = CrashModel::case_rows(&cases);
    let drawn_rows = verify_rows(&verify_inputs(seed, n, &cases));
    let mut cpu = Runner::Cpu(Precision::F64);
    let t = std::time::Instant::now();
    let mut outputs = Vec::with_capacity(case_rows.len() + drawn_rows.len());
    for (model, rows) in [(&nominal, &case_rows), (&drawn, &drawn_rows)] {
        let e = model.evaluate(Some(&mut cpu), rows, &Histories::NONE, &mut |_| {})?;
        outputs.extend(e.outputs()?.0);
    }
    Ok(Solved {
        label,
        outputs,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The gate's verdict and the tables behind it.
pub struct AccuracyReport {
    /// Per scenario set (the config's cases, the random ones): adaptive and RK4 against the
    /// reference.
    pub sets: Vec<(String, Report, Report)>,
    /// Mean right-hand sides per scenario over all of them: (RK4, adaptive).
    pub rhs_per_scenario: (f64, f64),
    /// Scenarios the adaptive solver flagged failed, and the reference did not.
    pub adaptive_failed_alone: usize,
    pub text: String,
}

impl AccuracyReport {
    pub fn ok(&self) -> bool {
        self.sets.iter().all(|(_, adaptive, _)| adaptive.ok())
    }
}

/// Run the three integrators and compare; `n` random scenarios besides the config's cases.
pub fn accuracy_report(
    cfg: &LoadedConfig,
    n: usize,
    seed: u64,
) -> Result<AccuracyReport, AppError> {
    let reference = solve(
        "reference (RK4, 1/4 steps)",
        &variant(cfg, Method::Rk4, REFERENCE_STEP_FRACTION),
        n,
        seed,
    )?;
    let [rk4, dp5] = [Method::Rk4, Method::Dp5].map(|m| {
        let v = variant(cfg, m, 1.0);
        solve(v.config.schedule.method_descriptor().name(), &v, n, seed)
    });
    let (rk4, dp5) = (rk4?, dp5?);
    let cases = cfg.config.cases.len();
    let tol = Tolerance {
        rel: ACCURACY_REL_TOL,
        steps: false,
    };
    let columns = cfg.columns();
    let mut text = String::new();
    let mut sets = Vec::new();
    for (name, range) in [
        (format!("the config's {cases} cases"), 0..cases),
        (
            format!("{n} random scenarios (seed {seed})"),
            cases..cases + n,
        ),
    ] {
        if range.is_empty() {
            continue;
        }
        let r = &reference.outputs[range.clone()];
        let a = compare_at(&columns, r, &dp5.outputs[range.clone()], tol);
        let b = compare_at(&columns, r, &rk4.outputs[range.clone()], tol);
        text.push_str(&side_by_side(&name, &a, &b));
        sets.push((name, a, b));
    }
    text.push_str(&format!(
        "\n{:<28} {:>10} {:>10} {:>12} {:>9} {:>12}\n",
        "integrator", "steps", "rejected", "rhs evals", "wall s", "scenarios/s"
    ));
    let total = reference.outputs.len() as f64;
    for s in [&reference, &rk4, &dp5] {
        text.push_str(&format!(
            "{:<28} {:>10.0} {:>10.1} {:>12.0} {:>9.2} {:>12.1}\n",
            s.label,
            s.mean(|o| o.steps),
            s.mean(|o| o.steps_rejected),
            s.mean(|o| o.rhs_evals),
            s.seconds,
            total / s.seconds
        ));
    }
    text.push_str(&format!(
        "right-hand sides per scenario: rk4 / dp5 = {:.1}x (means over all {} scenarios, CPU f64)\n",
        rk4.mean(|o| o.rhs_evals) / dp5.mean(|o| o.rhs_evals).max(1.0),
        reference.outputs.len()
    ));
    let adaptive_failed_alone = dp5
        .outputs
        .iter()
        .zip(&reference.outputs)
        .filter(|(a, r)| a.failed() && !r.failed())
        .count();
    Ok(AccuracyReport {
        sets,
        rhs_per_scenario: (rk4.mean(|o| o.rhs_evals), dp5.mean(|o| o.rhs_evals)),
        adaptive_failed_alone,
        text,
    })
}

fn side_by_side(name: &str, a: &Report, b: &Report) -> String {
    let mut s = format!(
        "\n{name}: against the reference, tolerance {:.1e} at the 99.9th percentile\n{:<30} {:>9} {:>11} {:>11}  {:<4} {:>11} {:>11}  {}\n",
        ACCURACY_REL_TOL, "metric", "floor", "dp5 max", "dp5 p99.9", "", "rk4 max", "rk4 p99.9", ""
    );
    for (m, r) in a.metrics.iter().zip(&b.metrics) {
        let mark = |ok: bool| if ok { "ok" } else { "FAIL" };
        s.push_str(&format!(
            "{:<30} {:>9.2e} {:>11.3e} {:>11.3e}  {:<4} {:>11.3e} {:>11.3e}  {}\n",
            m.name,
            m.floor,
            m.max_rel,
            m.p999_rel,
            mark(m.ok),
            r.max_rel,
            r.p999_rel,
            mark(r.ok)
        ));
    }
    for (f, g) in a.flags.iter().zip(&b.flags) {
        s.push_str(&format!(
            "{:<30} {:>9} {:>11} {:>11.4}  {:<4} {:>11} {:>11.4}  {}\n",
            f.name,
            "agree",
            "",
            f.agreement,
            if f.ok { "ok" } else { "FAIL" },
            "",
            g.agreement,
            if g.ok { "ok" } else { "FAIL" }
        ));
    }
    s.push_str(&format!(
        "statuses differ: dp5 {} , rk4 {} of {} scenarios\n",
        a.status_mismatches, b.status_mismatches, a.n
    ));
    s
}

/// `verify --accuracy`: print the tables; whether the adaptive solver passes.
pub fn accuracy_job(cfg: &LoadedConfig, n: usize, seed: u64) -> Result<bool, AppError> {
    let report = accuracy_report(cfg, n, seed)?;
    print!("{}", report.text);
    for (name, a, _) in &report.sets {
        if !a.ok() {
            println!("accuracy ({name}): FAIL");
            for line in a.failures(&|i| format!("scenario {i}")) {
                println!("  {line}");
            }
        }
    }
    println!("accuracy: {}", if report.ok() { "PASS" } else { "FAIL" });
    Ok(report.ok())
}
