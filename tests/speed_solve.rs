//! The initial-speed solve (a secant safeguarded by a bracket from physics) meets its tolerance
//! on every input inside the valid ranges: where the unsafeguarded solve used to stop short,
//! and on a CI-sized share of the default sweep, on the CPU in f64 and f32 (the GPU's twin in
//! tests/gpu.rs).

use crashsweep::backend::Runner;
use crashsweep::cpu::Precision;
use crashsweep::eval::{Histories, Model, Row};
use crashsweep::model::derive::v0_upper_mps;
use crashsweep::model::outputs::STATUS_V0_NOT_CONVERGED;
use crashsweep::model::Outputs;
use crashsweep::sweep::config::{load_sweep, LoadedSweep};
use crashsweep::sweep::run::draw;
use std::path::Path;

pub fn default_sweep() -> LoadedSweep {
    load_sweep(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sweep_default.toml")).unwrap()
}

/// Default-sweep scenarios that ended `v0_not_converged` before the bracketed solve (CPU f64:
/// 622 and 6659; lavapipe: 622 and 2,081's neighbour 2,080, ...), with their errors just above
/// the 1e-4 m/s tolerance after the four integrations the solve then allowed.
pub const FORMER_FAILURES: [u64; 3] = [622, 6659, 2080];

/// Evaluate default-sweep scenarios on `runner`: their outputs, and the tolerance.
pub fn solve(runner: &mut Runner, sweep: &LoadedSweep, rows: &[Row]) -> (Vec<Outputs>, f64) {
    let e = sweep
        .model()
        .evaluate(Some(runner), rows, &Histories::NONE, &mut |_| {})
        .unwrap();
    let tol = sweep.base.config.schedule.v0_tolerance_mps;
    (e.outputs().unwrap().0, tol)
}

/// Every scenario's speed solve converged, and its residual is within the tolerance.
pub fn assert_converged(label: &str, rows: &[Row], outputs: &[Outputs], tol: f64) {
    for (r, o) in rows.iter().zip(outputs) {
        assert_eq!(
            o.status & STATUS_V0_NOT_CONVERGED,
            0,
            "{label}: scenario {} (case {}) did not converge: v0 error {} m/s",
            r.index,
            r.case,
            o.v0_error_mps
        );
        assert!(
            (o.v0_error_mps as f64) <= tol,
            "{label}: scenario {}: v0 error {} m/s above the tolerance {tol}",
            r.index,
            o.v0_error_mps
        );
    }
}

#[test]
fn the_speed_solve_converges_where_it_used_to_stop_short() {
    let sweep = default_sweep();
    let rows: Vec<Row> = FORMER_FAILURES.iter().map(|&i| draw(&sweep, i)).collect();
    for precision in [Precision::F64, Precision::F32] {
        let (outputs, tol) = solve(&mut Runner::Cpu(precision), &sweep, &rows);
        assert_converged(&format!("cpu {precision:?}"), &rows, &outputs, tol);
    }
}

#[test]
fn every_scenario_of_a_share_of_the_default_sweep_converges_in_f64_and_f32() {
    let sweep = default_sweep();
    // Scenarios spread over the whole index range (the sweep's plan is scrambled Sobol).
    let rows: Vec<Row> = (0..300).map(|k| draw(&sweep, k * 331 + 7)).collect();
    for precision in [Precision::F64, Precision::F32] {
        let (outputs, tol) = solve(&mut Runner::Cpu(precision), &sweep, &rows);
        assert_converged(&format!("cpu {precision:?}"), &rows, &outputs, tol);
    }
}

#[test]
fn the_bracket_from_physics_holds_the_root() {
    // One integration from each end of the bracket: from the impact speed the car reaches the
    // barrier no faster than that (braking only slows it), from `v0_upper_mps` faster. Every
    // case, both ABS models, the ends of the speed and mass ranges.
    use crate::common::paper_config;
    use crashsweep::model::derive::V0_BRACKET_HEADROOM;
    for abs_model in ["slip", "ideal"] {
        for (speed_kmh, mass_kg) in [(20.0, 900.0), (64.0, 1700.0), (40.0, 1250.0)] {
            let sets = |decel: f64| {
                paper_config(&[
                    &format!("options.abs_model=\"{abs_model}\""),
                    &format!("scenario.impact_speed_kmh={speed_kmh}"),
                    &format!("vehicle.mass_kg={mass_kg}"),
                    "schedule.v0_solve_iterations=1",
                    "schedule.v0_max_iterations=1",
                    "schedule.v0_guess=\"fixed\"",
                    &format!("schedule.v0_guess_decel_mps2={decel}"),
                ])
            };
            let probe = sets(0.0);
            let c = &probe.config;
            let mu = [c.tyre.burckhardt_c1, c.abs.ideal_mu]
                .into_iter()
                .fold(0.0, f64::max);
            let top_decel = V0_BRACKET_HEADROOM * mu * c.vehicle.gravity_mps2;
            let top = v0_upper_mps(
                speed_kmh / 3.6,
                &[mu],
                c.vehicle.gravity_mps2,
                -c.schedule.t0_s,
            );
            assert!((top - (speed_kmh / 3.6 - top_decel * c.schedule.t0_s)).abs() < 1e-9);
            for (decel, above) in [(0.0, false), (top_decel, true)] {
                let cfg = sets(decel);
                let params: Vec<_> = cfg
                    .config
                    .cases
                    .iter()
                    .filter(|k| k.abs)
                    .map(|k| cfg.resolve(k.id).unwrap())
                    .collect();
                let run = Runner::Cpu(Precision::F64)
                    .run(&params, 0, &mut |_| {})
                    .unwrap();
                for (p, o) in params.iter().zip(&run.outputs) {
                    let reached = o.impact_speed_mps as f64 * 3.6;
                    assert!(
                        if above {
                            reached > speed_kmh
                        } else {
                            reached <= speed_kmh + 1e-3
                        },
                        "{abs_model}, {speed_kmh} km/h, {mass_kg} kg, case {}: from the bracket's \
                         {} end the car reaches the barrier at {reached} km/h",
                        p.case_id,
                        if above { "top" } else { "bottom" }
                    );
                }
            }
        }
    }
}

/// Default-sweep scenarios whose configured impact speed lies inside a step of the contact
/// speed (the solve, bracketed, ended on the step with 1.7e-4 to 2.1e-4 m/s left under the
/// 1e-4 m/s tolerance of then).
pub const ON_A_STEP: [u64; 3] = [54084, 61753, 85762];

#[test]
fn the_contact_speed_steps_where_the_sampled_abs_decides_and_the_tolerance_spans_the_steps() {
    // Single integrations from v0 around the solution: the contact speed rises with slope 1
    // except for one step of about 4e-4 m/s (an ABS valve decision a 1 ms sample earlier or
    // later); no v0 reaches the target closer than half the step, so the tolerance must be
    // above it, and the solve must land within it.
    let sweep = default_sweep();
    let model = sweep.model();
    let rows: Vec<Row> = ON_A_STEP.iter().map(|&i| draw(&sweep, i)).collect();
    let (solved, tol) = solve(&mut Runner::Cpu(Precision::F64), &sweep, &rows);
    assert_converged("cpu F64", &rows, &solved, tol);
    for (row, o) in rows.iter().zip(&solved) {
        let p0 = model.resolve(row).unwrap();
        let target = p0.impact_speed_mps as f64;
        let probes: Vec<_> = (-20..=20)
            .map(|k| {
                let mut p = p0;
                let v = o.v0_mps as f64 + k as f64 * 2e-5;
                p.v0_iterations = 1;
                p.v0_max_iterations = 1;
                p.v0_guess_decel_mps2 = ((v - target) / -(p.t0_s as f64)) as f32;
                p
            })
            .collect();
        let run = Runner::Cpu(Precision::F64)
            .run(&probes, 0, &mut |_| {})
            .unwrap();
        let speeds: Vec<f64> = run
            .outputs
            .iter()
            .map(|o| o.impact_speed_mps as f64)
            .collect();
        let step = speeds
            .windows(2)
            .map(|w| w[1] - w[0] - 2e-5)
            .fold(0.0, f64::max);
        assert!(
            step > 2.0 * 1e-4 && step < 2.0 * tol,
            "scenario {}: the largest step of the contact speed is {step:e} m/s",
            row.index
        );
    }
}
