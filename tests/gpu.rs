//! The GPU path against the CPU reference, on whatever adapter wgpu finds (lavapipe in CI).
//! Without an adapter every test prints SKIP and why; with CRASHSWEEP_REQUIRE_GPU=1 it fails.

use crashsweep::backend::Runner;
use crashsweep::cpu::Precision;
use crashsweep::gpu::{GpuContext, GpuEngine, GpuError, RunOptions};
use crashsweep::model::outputs::STATUS_STEP_CAP;
use crashsweep::model::Params;
use crashsweep::stats::agreement::{compare, compare_at, floor_for, Tolerance};
use crashsweep::sweep::verify_inputs;
use std::sync::Mutex;

use crate::common;
use common::*;

/// One engine per test binary: pipeline creation (shader compile) is the slow part on lavapipe.
static ENGINE: Mutex<Option<Result<Option<GpuEngine>, String>>> = Mutex::new(None);

fn with_engine(test: &str, f: impl FnOnce(&mut Option<GpuEngine>)) {
    let mut guard = ENGINE.lock().unwrap_or_else(|e| e.into_inner());
    let slot = guard.get_or_insert_with(|| {
        GpuContext::open(std::env::var("CRASHSWEEP_ADAPTER").ok().as_deref())
            .and_then(GpuEngine::new)
            .map(Some)
            .map_err(|e| e.to_string())
    });
    match slot {
        Ok(engine) => {
            eprintln!(
                "{test}: adapter {}",
                engine
                    .as_ref()
                    .map(|e| e.adapter_name())
                    .unwrap_or("(lent out)")
            );
            f(engine)
        }
        Err(why) => {
            if std::env::var("CRASHSWEEP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("{test}: CRASHSWEEP_REQUIRE_GPU=1 but no GPU path: {why}");
            }
            // Straight to stderr: libtest captures print!/eprint! of passing tests, and a skip
            // must be seen.
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "SKIP {test}: no GPU adapter ({why})");
        }
    }
}

/// Random scenarios on RK4's schedule, whose step counts must match between the paths.
fn random_params(n: usize, seed: u64) -> Vec<Params> {
    let cfg = paper_config(&["schedule.method=rk4"]);
    verify_inputs(seed, n, &[1, 2, 3, 4, 5, 6])
        .iter()
        .map(|s| s.resolve(&cfg).unwrap())
        .collect()
}

#[test]
fn gpu_agrees_with_cpu_f32_and_f64_on_random_scenarios_of_all_six_cases() {
    with_engine("random scenarios", |slot| {
        let engine = slot.as_mut().expect("engine");
        let params = random_params(516, 11);
        let gpu = engine
            .run(&params, &RunOptions::default(), &mut |_| {})
            .expect("gpu run");
        let columns = paper_config(&[]).columns();
        for precision in [Precision::F64, Precision::F32] {
            let cpu = crashsweep::cpu::run_batch(&params, precision);
            let report = compare(&columns, &cpu, &gpu.outputs);
            println!("GPU vs CPU {precision:?}:\n{}", report.table());
            assert_eq!(
                report.step_mismatches, 0,
                "every scenario took the CPU's step count (no loop cut short)"
            );
            assert!(
                report.ok(),
                "GPU vs CPU {precision:?} outside tolerance:\n{}",
                report.table()
            );
        }
        assert!(
            gpu.outputs.iter().all(|o| o.status == 0),
            "all scenarios healthy"
        );
    });
}

#[test]
fn paper_cases_on_gpu_give_the_cpu_summary_and_histories() {
    // The adaptive solver as shipped (Bogacki–Shampine before contact) and with Dormand–Prince
    // throughout: each is its own set of GPU pipelines.
    for (method, pair) in [("rk4", "bs3"), ("dp5", "bs3"), ("dp5", "dp5")] {
        paper_cases_on_gpu_with(method, pair);
    }
}

fn paper_cases_on_gpu_with(method: &str, pair: &str) {
    with_engine("paper cases", |slot| {
        let (set, set_pair) = (
            format!("schedule.method={method}"),
            format!("schedule.precrash_pair={pair}"),
        );
        let cfg = paper_config(&[set.as_str(), set_pair.as_str()]);
        let params: Vec<Params> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
        let opts = RunOptions {
            record: 6,
            ..Default::default()
        };
        let gpu = as_runner(slot, opts, |r| {
            r.run(&params, 6, &mut |_| {}).expect("gpu run")
        });
        let mut cpu = Runner::Cpu(Precision::F64);
        let reference = cpu.run(&params, 6, &mut |_| {}).unwrap();
        let tolerance = Tolerance {
            steps: method == "rk4",
            ..Tolerance::VERIFY
        };
        let report = compare_at(&cfg.columns(), &reference.outputs, &gpu.outputs, tolerance);
        assert!(
            report.ok(),
            "{method} ({pair} before contact) paper summary:\n{}",
            report.table()
        );
        for (case, (h_gpu, h_cpu)) in gpu.histories.iter().zip(&reference.histories).enumerate() {
            assert_eq!(
                h_gpu.rows.len(),
                h_cpu.rows.len(),
                "case {}: history length",
                case + 1
            );
            for (ci, (name, _)) in crashsweep::catalogue::history::HISTORY_COLUMNS
                .iter()
                .enumerate()
            {
                // Each channel against its own scale (the largest |value| of the CPU's channel),
                // sample by sample, at the 99.9th percentile as `verify` does: accelerations jump
                // where a contact engages, and a contact engaging one step apart in f32 and f64
                // differs there by a fraction of the jump, for a sample or two.
                let scale = h_cpu
                    .rows
                    .iter()
                    .map(|r| r[ci].abs())
                    .fold(0.0, f64::max)
                    .max(floor_for(name, crashsweep::catalogue::Unit::Dimensionless));
                let mut d: Vec<f64> = h_gpu
                    .rows
                    .iter()
                    .zip(&h_cpu.rows)
                    .map(|(a, b)| (a[ci] - b[ci]).abs() / scale)
                    .collect();
                d.sort_by(f64::total_cmp);
                let p999 = d[(d.len() as f64 * 0.999) as usize - 1];
                assert!(
                    p999 < 0.005,
                    "case {}: history {name} differs by {p999} of its scale {scale}",
                    case + 1
                );
            }
            let (tg, tc) = (h_gpu.column("t_s").unwrap(), h_cpu.column("t_s").unwrap());
            assert!(
                tg.iter().zip(&tc).all(|(a, b)| (a - b).abs() < 1e-6),
                "same sample times"
            );
        }
    });
}

/// Lend the shared engine to a `Runner` for `f`, and take it back (a test that panics inside
/// leaves the slot empty; the others then fail loudly instead of reusing a broken engine).
fn as_runner<R>(
    slot: &mut Option<GpuEngine>,
    opts: RunOptions,
    f: impl FnOnce(&mut Runner) -> R,
) -> R {
    let mut runner = Runner::Gpu(Box::new(slot.take().expect("engine lent out")), opts);
    let out = f(&mut runner);
    if let Runner::Gpu(e, _) = runner {
        *slot = Some(*e);
    }
    out
}

#[test]
fn the_speed_solve_converges_on_the_gpu_where_it_used_to_stop_short() {
    use crate::speed_solve::{assert_converged, default_sweep, solve, FORMER_FAILURES};
    with_engine("speed solve", |slot| {
        let sweep = default_sweep();
        let rows: Vec<_> = FORMER_FAILURES
            .iter()
            .copied()
            .chain((0..200).map(|k| k * 331 + 7))
            .map(|i| crashsweep::sweep::run::draw(&sweep, i))
            .collect();
        let (outputs, tol) = as_runner(slot, RunOptions::default(), |r| solve(r, &sweep, &rows));
        assert_converged("gpu", &rows, &outputs, tol);
    });
}

#[test]
fn batch_size_and_dispatch_length_do_not_change_any_result() {
    with_engine("batch independence", |slot| {
        let engine = slot.as_mut().expect("engine");
        let params = random_params(96, 5);
        let a = engine
            .run(&params, &RunOptions::default(), &mut |_| {})
            .unwrap();
        let b = engine
            .run(
                &params,
                &RunOptions {
                    steps_per_dispatch: 337,
                    batch_size: Some(40),
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        assert!(
            b.dispatches > a.dispatches,
            "the second run really was cut differently"
        );
        assert_eq!(
            a.outputs, b.outputs,
            "bit-identical outputs for any batch size and dispatch length"
        );
        // A batch larger than the device allows is cut to fit.
        let c = engine
            .run(
                &params,
                &RunOptions {
                    batch_size: Some(usize::MAX),
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        assert_eq!(a.outputs, c.outputs);
        // An automatic batch follows the memory budget: one workgroup's worth of buffers cuts
        // the 96 scenarios in two batches, with the same results.
        let per = engine.bytes_per_scenario();
        let wg = engine.workgroup_size();
        assert!(
            per > 1000,
            "{per} bytes per scenario: the reflected layouts"
        );
        assert_eq!(engine.batch_within(3 * wg as u64 * per + per - 1), 3 * wg);
        assert_eq!(engine.batch_within(1), wg, "at least one workgroup");
        assert_eq!(engine.batch_within(u64::MAX), engine.max_batch());
        let d = engine
            .run(
                &params,
                &RunOptions {
                    memory_budget_bytes: wg as u64 * per,
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        assert!(d.dispatches > a.dispatches, "two batches within the budget");
        assert_eq!(a.outputs, d.outputs);
    });
}

/// The specialised passes (kernels compiled for one part of the schedule each) change no bit of
/// any result against the one kernel for the whole schedule, and they really ran.
#[test]
fn the_specialised_passes_change_no_result() {
    with_engine("passes", |slot| {
        let engine = slot.as_mut().expect("engine");
        let params = random_params(96, 11);
        assert!(params.iter().any(|p| p.abs_on != 0) && params.iter().any(|p| p.abs_on == 0));
        let with = engine
            .run(&params, &RunOptions::default(), &mut |_| {})
            .unwrap();
        let without = engine
            .run(
                &params,
                &RunOptions {
                    passes: false,
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        assert_eq!(
            with.outputs, without.outputs,
            "bit-identical with and without the pass"
        );
        assert!(with.solve_dispatches > 0, "the pass ran");
        assert_eq!(without.solve_dispatches, 0);
    });
}

/// The lane ordering (gpu::order::lane_order, which the Runner applies before a dispatch) changes
/// no bit of any result and returns each in its scenario's place; on this mix of classes it
/// really does reorder the batch.
#[test]
fn the_lane_order_changes_no_result_and_keeps_each_in_place() {
    with_engine("lane order", |slot| {
        let params = random_params(96, 13);
        let wg = slot.as_ref().expect("engine").workgroup_size();
        let order = crashsweep::gpu::order::lane_order(&params, wg);
        assert!(
            order.iter().enumerate().any(|(k, &i)| k != i),
            "the batch is reordered"
        );
        let (ordered, unordered) = as_runner(slot, RunOptions::default(), |r| {
            let a = r.run(&params, 0, &mut |_| {}).unwrap().outputs;
            r.gpu_options_mut().unwrap().lane_order = false;
            let b = r.run(&params, 0, &mut |_| {}).unwrap().outputs;
            (a, b)
        });
        assert_eq!(ordered, unordered, "bit-identical ordered and as given");
        let alone = as_runner(slot, RunOptions::default(), |r| {
            r.run(&params[40..41], 0, &mut |_| {}).unwrap().outputs
        });
        assert_eq!(alone[0], ordered[40], "scenario 40 in its own place");
    });
}

#[test]
fn a_broken_shader_is_a_clear_error_not_a_panic() {
    with_engine("broken shader", |_| {
        let ctx = GpuContext::open(std::env::var("CRASHSWEEP_ADAPTER").ok().as_deref()).unwrap();
        let src = crashsweep::gpu::shader::kernel_source().replace(
            "let v0 = p.impact_speed_mps",
            "let v0: u32 = p.impact_speed_mps",
        );
        match GpuEngine::from_source(ctx, &src) {
            Err(GpuError::Shader(msg)) => assert!(msg.contains("shaders/schedule.wgsl"), "{msg}"),
            Err(e) => panic!("wrong error kind: {e}"),
            Ok(_) => panic!("a broken shader was accepted"),
        }
    });
}

/// The sweep layer on the GPU: statistics independent of the batch size, and equal to the CPU
/// path's within the consistency tolerance.
#[test]
fn sweep_statistics_on_gpu_match_the_cpu_and_ignore_batch_size() {
    use crashsweep::stats::aggregate::aggregate_sweep;
    use crashsweep::sweep::config::load_sweep;
    use crashsweep::sweep::run::Shard;
    with_engine("sweep on gpu", |slot| {
        let dir = std::env::temp_dir().join(format!("crashsweep-gpu-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = short_sweep(&dir, 120, "sobol", "");
        let sweep = load_sweep(&path).unwrap();
        let cols = sweep.base.columns();
        let run = |runner: &mut Runner| aggregate_sweep(&sweep, runner, Shard::WHOLE).unwrap();
        let a = as_runner(slot, RunOptions::default(), run);
        let small = RunOptions {
            batch_size: Some(17),
            steps_per_dispatch: 611,
            ..Default::default()
        };
        let b = as_runner(slot, small, run);
        assert!(
            a == b,
            "same statistics for any batch size and dispatch length"
        );
        let c = run(&mut Runner::Cpu(Precision::F64));
        let (ga, ca) = (&a.groups["all"], &c.groups["all"]);
        assert_eq!(ga.failed, ca.failed);
        for (i, name) in a.continuous.iter().enumerate() {
            if crashsweep::stats::agreement::PRECISION_DIAGNOSTICS.contains(&name.as_str()) {
                continue;
            }
            let unit = cols
                .iter()
                .find(|c| &c.name == name)
                .map(|c| c.unit)
                .unwrap_or(crashsweep::catalogue::Unit::Dimensionless);
            let floor = floor_for(name, unit);
            let (x, y) = (
                ga.metrics[i].mean().unwrap_or(0.0),
                ca.metrics[i].mean().unwrap_or(0.0),
            );
            assert!(
                (x - y).abs() / x.abs().max(y.abs()).max(floor) < 0.005,
                "mean {name}: gpu {x} cpu {y}"
            );
        }
        for (i, name) in a.flags.iter().enumerate() {
            assert_eq!(ga.flags[i].k, ca.flags[i].k, "{name} exceedance count");
        }
    });
}

fn adaptive_params(n: usize, seed: u64, sets: &[&str]) -> Vec<Params> {
    let mut all = vec!["schedule.method=dp5"];
    all.extend_from_slice(sets);
    let cfg = paper_config(&all);
    let mut params: Vec<Params> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
    params.extend(
        verify_inputs(seed, n, &[1, 2, 3, 4, 5, 6])
            .iter()
            .map(|s| s.resolve(&cfg).unwrap()),
    );
    params
}

/// The adaptive solver on the GPU: within verify's tolerance of the CPU f64 (step counts are
/// each float type's own), and the same bits whatever the dispatch size: with one attempt per
/// dispatch no shader loop can be cut, so equal outputs at the default prove none was.
#[test]
fn gpu_adaptive_agrees_with_cpu_and_does_not_depend_on_the_dispatch_size() {
    with_engine("adaptive", |slot| {
        let engine = slot.as_mut().expect("engine");
        let params = adaptive_params(90, 5, &[]);
        let gpu = engine
            .run(&params, &RunOptions::default(), &mut |_| {})
            .expect("gpu run");
        let one = RunOptions {
            steps_per_dispatch: crashsweep::model::method::ADAPTIVE_ATTEMPT_WEIGHT,
            ..Default::default()
        };
        let slow = engine.run(&params, &one, &mut |_| {}).expect("gpu run");
        assert!(
            slow.dispatches > 3 * gpu.dispatches,
            "{} vs {} dispatches",
            slow.dispatches,
            gpu.dispatches
        );
        assert!(
            bytemuck::cast_slice::<_, u8>(&slow.outputs)
                == bytemuck::cast_slice::<_, u8>(&gpu.outputs),
            "outputs depend on the attempts per dispatch"
        );
        let cpu = crashsweep::cpu::run_batch(&params, Precision::F64);
        let tolerance = Tolerance {
            steps: false,
            ..Tolerance::VERIFY
        };
        let report = compare_at(&paper_config(&[]).columns(), &cpu, &gpu.outputs, tolerance);
        println!("adaptive GPU vs CPU f64:\n{}", report.table());
        assert!(report.ok(), "adaptive GPU vs CPU f64:\n{}", report.table());
        assert!(gpu.outputs.iter().all(|o| o.status == 0), "all healthy");
        for (g, c) in gpu.outputs.iter().zip(&cpu) {
            // At least the cheaper pair's right-hand sides per attempt (Bogacki–Shampine's
            // before contact, Dormand–Prince's after).
            let per_attempt = crashsweep::model::bs3::BS3_RHS_PER_STEP;
            assert!(g.steps > 0 && g.rhs_evals >= per_attempt * (g.steps + g.steps_rejected));
            // f32's tolerance floor (16 epsilons) and its noisier estimates cost the UPC cases
            // up to about 1.5x the f64 right-hand sides (measured on the paper cases). The same
            // floor (1.9e-6 against the vehicle's 1e-7) lets the Bogacki–Shampine pair take a
            // whole 1 ms sample interval in one step in the braking pre-crash where f64 takes two
            // (about 0.7 + 0.3 ms): down to 0.80x here, 0.87x on the paper's ABS case.
            let ratio = g.rhs_evals as f64 / c.rhs_evals as f64;
            assert!((0.7..2.0).contains(&ratio), "f32 against f64 cost: {ratio}");
        }
    });
}

/// A scenario that reaches the attempt cap is finished where it stands, flagged and failed, on
/// both paths.
#[test]
fn the_step_cap_flags_a_scenario_on_both_paths() {
    with_engine("step cap", |slot| {
        let engine = slot.as_mut().expect("engine");
        let params = adaptive_params(3, 2, &["schedule.max_attempts=300"]);
        let gpu = engine
            .run(&params, &RunOptions::default(), &mut |_| {})
            .expect("gpu run");
        let cpu = crashsweep::cpu::run_batch(&params, Precision::F64);
        for o in gpu.outputs.iter().chain(&cpu) {
            assert!(o.status & STATUS_STEP_CAP != 0, "status {}", o.status);
            assert!(o.failed());
            assert_eq!(o.steps + o.steps_rejected, 300);
        }
        assert!(crashsweep::catalogue::status_name(gpu.outputs[0].status).contains("step_cap"));
    });
}

/// The seam records the histories of any rows on the GPU, not only the first batch's first
/// scenarios: rows past the first batch, in groups within the budget.
#[test]
fn gpu_histories_for_any_row_through_the_seam() {
    use crashsweep::eval::{Histories, Model, Row, RowResult};
    with_engine("histories through the seam", |slot| {
        let dir = scratch_dir("gpu-seam-histories");
        let sweep =
            crashsweep::sweep::config::load_sweep(&short_sweep(&dir, 10, "random", "")).unwrap();
        let m = sweep.model();
        let rows: Vec<Row> = (0..10)
            .map(|i| crashsweep::sweep::run::draw(&sweep, i))
            .collect();
        let opts = RunOptions {
            batch_size: Some(4),
            ..Default::default()
        };
        let e = as_runner(slot, opts, |runner| {
            m.evaluate(
                Some(runner),
                &rows,
                &Histories::of([8, 1]).within(1),
                &mut |_| {},
            )
            .expect("gpu evaluation")
        });
        let got: Vec<usize> = e.histories.iter().map(|(i, _)| *i).collect();
        assert_eq!(got, [1, 8]);
        let params = m.resolve_rows(&rows);
        for (i, h) in &e.histories {
            let p = params[*i].as_ref().unwrap();
            let (_, cpu) = crashsweep::cpu::run_with_history(p, Precision::F32);
            assert_eq!(h.rows.len(), cpu.rows.len(), "row {i}");
            assert_eq!(
                h.column("t_s"),
                cpu.column("t_s"),
                "row {i}: the output grid"
            );
            let (g, c) = (
                h.column("speed_mps").unwrap(),
                cpu.column("speed_mps").unwrap(),
            );
            for (a, b) in g.iter().zip(&c) {
                assert!(
                    (a - b).abs() <= 1e-3 * b.abs().max(1.0),
                    "row {i}: {a} vs {b}"
                );
            }
        }
        assert!(e
            .results
            .iter()
            .all(|r| matches!(r, RowResult::Outputs(o) if o.status == 0)));
    });
}

/// The CI-sized share of issue 23's verify matrix (N in {120, 200, 512, 1,000, 4,000} by six
/// seeds, all passing on lavapipe): `verify` itself, through the seam, at the two sizes and
/// seeds that failed before (seed 20261213's scenario 89, f32's pitch acceleration; N = 200,
/// where the 99.9 % rule allows no mismatch).
#[test]
fn verify_passes_on_a_ci_sized_share_of_its_matrix() {
    with_engine("verify matrix", |slot| {
        let cfg = paper_config(&[]);
        for (n, seed) in [(120, 20261213), (200, 7)] {
            let ok = as_runner(slot, RunOptions::default(), |r| {
                crashsweep::jobs::verify::verify_job(n, seed, &cfg, r, Precision::F64)
            })
            .expect("verify runs");
            assert!(
                ok,
                "verify --n {n} --seed {seed} failed (its table is above)"
            );
        }
    });
}

#[test]
fn gpu_runs_end_at_the_stop_flag() {
    use crashsweep::backend::StopFlag;
    use crashsweep::gpu::GpuError;
    use std::sync::atomic::Ordering;
    with_engine("stop flag", |slot| {
        let params = random_params(8, 41);
        let flag = StopFlag::default();
        let opts = RunOptions {
            stop: Some(flag.clone()),
            ..Default::default()
        };
        let engine = slot.as_mut().expect("engine");
        let mut dispatches = 0;
        let r = engine.run(&params, &opts, &mut |_| {
            dispatches += 1;
            flag.store(true, Ordering::Relaxed);
        });
        assert!(matches!(r, Err(GpuError::Stopped)), "{:?}", r.err());
        assert_eq!(dispatches, 1, "stopped after the dispatch that set it");
        flag.store(false, Ordering::Relaxed);
        assert!(engine.run(&params, &opts, &mut |_| {}).is_ok());
    });
}
