//! The `verify` job: N random scenarios on the GPU and on the CPU reference, every metric
//! compared against its tolerance; a failure names the tolerance and the scenario.

use crate::backend::Runner;
use crate::config::schema::Method;
use crate::config::LoadedConfig;
use crate::cpu::Precision;
use crate::error::AppError;
use crate::stats::consistency::{compare_at, Tolerance};
use crate::sweep::verify_inputs;

/// Whether every tolerance holds. `gpu` is the opened GPU runner, `reference` the CPU float
/// type.
pub fn verify_job(
    n: usize,
    seed: u64,
    cfg: &LoadedConfig,
    gpu: &mut Runner,
    reference: Precision,
) -> Result<bool, AppError> {
    if !gpu.is_gpu() {
        return Err(AppError::Runtime(
            "verify needs a GPU adapter and --backend auto found none that works (see \
             `crashsweep devices`)"
                .into(),
        ));
    }
    let cases: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let inputs = verify_inputs(seed, n, &cases);
    let params = inputs
        .iter()
        .map(|s| s.resolve(cfg))
        .collect::<Result<Vec<_>, _>>()?;
    let t = std::time::Instant::now();
    let g = gpu.run(&params, 0, &mut |_| {})?;
    let gpu_s = t.elapsed().as_secs_f64();
    let mut cpu = Runner::Cpu(reference);
    let t = std::time::Instant::now();
    let c = cpu.run(&params, 0, &mut |_| {})?;
    let cpu_s = t.elapsed().as_secs_f64();
    // The adaptive solver's step counts differ between f32 and f64 by design (each float type
    // estimates its own error): they are reported, not judged.
    let tolerance = Tolerance {
        steps: cfg.config.schedule.method == Method::Rk4,
        ..Tolerance::VERIFY
    };
    let report = compare_at(&cfg.columns(), &c.outputs, &g.outputs, tolerance);
    print!("{}", report.table());
    println!(
        "reference {}: {:.1} s ({:.1} scenarios/s); {}: {:.1} s ({:.1} scenarios/s)",
        cpu.describe(),
        cpu_s,
        n as f64 / cpu_s,
        gpu.describe(),
        gpu_s,
        n as f64 / gpu_s
    );
    if report.ok() {
        println!("verify: PASS");
    } else {
        let describe = |i: usize| {
            let s = &inputs[i];
            format!(
                "case {}, {:.2} km/h, {:.1} kg, CG {:.3} m, belts {:.0} N/m; seed {seed}",
                s.case, s.impact_speed_kmh, s.mass_kg, s.cg_height_m, s.belt_total_stiffness_npm
            )
        };
        println!("verify: FAIL");
        for line in report.failures(&describe) {
            println!("  {line}");
        }
    }
    Ok(report.ok())
}
