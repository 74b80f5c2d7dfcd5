//! The evaluation seam: what a model declares, rows evaluated through it, and time histories
//! of any rows within a memory budget.

use crate::common::{scratch_dir, short_sweep};
use crashsweep::backend::Runner;
use crashsweep::cpu::{self, Precision};
use crashsweep::eval::analytic::{formulas, Analytic};
use crashsweep::eval::model::Evaluation;
use crashsweep::eval::{CrashModel, Histories, Model, Row, RowResult};
use crashsweep::model::Outputs;
use crashsweep::sweep::config::load_sweep;
use crashsweep::sweep::run::draw;

fn outputs(e: &Evaluation) -> Vec<Outputs> {
    e.results
        .iter()
        .map(|r| match r {
            RowResult::Outputs(o) => *o,
            other => panic!("not integrated: {other:?}"),
        })
        .collect()
}

fn bits(o: &Outputs) -> &[u8] {
    bytemuck::bytes_of(o)
}

#[test]
fn the_crash_model_declares_its_inputs_and_outputs_and_refuses_unknown_ones() {
    let dir = scratch_dir("eval-declares");
    let sweep = load_sweep(&short_sweep(&dir, 4, "random", "")).unwrap();
    let m = sweep.model();
    let inputs = m.inputs();
    let names: Vec<&str> = inputs.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(
        names,
        sweep
            .file
            .inputs
            .keys()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    let speed = inputs
        .iter()
        .find(|i| i.name == "impact_speed_kmh")
        .unwrap();
    assert_eq!(speed.unit, "km/h");
    assert!(speed.lo < 40.0 && speed.hi > 64.0, "{speed:?}");
    let outs = m.outputs();
    assert!(outs.iter().any(|o| o.name == "hic15"));
    assert_eq!(outs.len(), sweep.base.columns().len());
    // A dotted key is an input when it names a number of the base config; anything else is
    // refused naming the key.
    let ok = CrashModel::new(
        "t.toml",
        &sweep.base,
        Some(&sweep.base_table),
        vec!["rails.force_scale"],
    );
    assert!(ok.is_ok());
    let err = CrashModel::new(
        "t.toml",
        &sweep.base,
        Some(&sweep.base_table),
        vec!["rails.nope"],
    )
    .err()
    .expect("refused");
    let text = err.to_string();
    assert!(
        text.contains("t.toml") && text.contains("inputs.rails.nope"),
        "{text}"
    );
    // Without the base table only first-class inputs are known.
    assert!(CrashModel::new("t.toml", &sweep.base, None, vec!["rails.force_scale"]).is_err());
}

#[test]
fn histories_come_for_any_row_within_the_budget_and_leave_the_other_rows_alone() {
    let dir = scratch_dir("eval-histories");
    let sweep = load_sweep(&short_sweep(&dir, 12, "random", "")).unwrap();
    let m = sweep.model();
    let rows: Vec<Row> = (0..12).map(|i| draw(&sweep, i)).collect();
    let mut runner = Runner::Cpu(Precision::F64);
    let plain = m
        .evaluate(Some(&mut runner), &rows, &Histories::NONE, &mut |_| {})
        .unwrap();
    assert!(plain.histories.is_empty());
    let asked = [10, 3, 9];
    let big = m
        .evaluate(Some(&mut runner), &rows, &Histories::of(asked), &mut |_| {})
        .unwrap();
    // One history per backend call: the same results in more calls.
    let small = m
        .evaluate(
            Some(&mut runner),
            &rows,
            &Histories::of(asked).within(1),
            &mut |_| {},
        )
        .unwrap();
    let got: Vec<usize> = big.histories.iter().map(|(i, _)| *i).collect();
    assert_eq!(got, [3, 9, 10], "the rows asked for, in row order");
    let params = m.resolve_rows(&rows);
    for (i, h) in &big.histories {
        let p = params[*i].as_ref().unwrap();
        assert_eq!(h.rows.len() as u32, p.total_ticks / p.output_ticks + 1);
        // What the CPU's recorder gives for the same row, outputs and rows to the bit.
        let (o, reference) = cpu::run_with_history(p, Precision::F64);
        assert_eq!(bits(&o), bits(&outputs(&big)[*i]), "row {i}");
        assert_eq!(h, &reference, "row {i}");
    }
    assert_eq!(big.histories, small.histories);
    let (a, b, c) = (outputs(&plain), outputs(&big), outputs(&small));
    for i in 0..rows.len() {
        assert_eq!(
            bits(&b[i]),
            bits(&c[i]),
            "row {i}: the budget changes nothing"
        );
        if !asked.contains(&i) {
            assert_eq!(bits(&a[i]), bits(&b[i]), "row {i} was not asked for");
        }
    }
}

#[test]
fn analytic_models_evaluate_rows_of_the_unit_cube() {
    let rows: Vec<Row> = [[0.1, 0.5, 0.9], [0.3, 0.2, 0.7]]
        .iter()
        .enumerate()
        .map(|(i, v)| Row {
            index: i as u64,
            case: 0,
            values: v.to_vec(),
        })
        .collect();
    let m = Analytic::Ishigami;
    assert_eq!(m.inputs().len(), 3);
    assert_eq!(m.outputs()[0].name, "y");
    let e = m
        .evaluate(None, &rows, &Histories::NONE, &mut |_| {})
        .unwrap();
    for (r, res) in rows.iter().zip(&e.results) {
        assert_eq!(res.status(), 0);
        assert_eq!(m.values(res), [formulas::ishigami(&r.values)]);
    }
    // The crash model needs a backend.
    let dir = scratch_dir("eval-nobackend");
    let sweep = load_sweep(&short_sweep(&dir, 2, "random", "")).unwrap();
    let rows: Vec<Row> = (0..2).map(|i| draw(&sweep, i)).collect();
    assert!(sweep
        .model()
        .evaluate(None, &rows, &Histories::NONE, &mut |_| {})
        .is_err());
}

#[test]
fn a_stop_flag_ends_an_evaluation_and_an_unset_one_changes_nothing() {
    use crashsweep::backend::StopFlag;
    use crashsweep::eval::model::EvalError;
    use crashsweep::gpu::GpuError;
    use std::sync::atomic::Ordering;
    let dir = scratch_dir("eval-stop");
    let sweep = load_sweep(&short_sweep(&dir, 24, "random", "")).unwrap();
    let rows: Vec<Row> = (0..24).map(|i| draw(&sweep, i)).collect();
    let mut runner = Runner::Cpu(Precision::F64);
    let plain = sweep
        .model()
        .evaluate(Some(&mut runner), &rows, &Histories::NONE, &mut |_| {})
        .unwrap();
    let flag = StopFlag::default();
    let unset = sweep
        .model()
        .with_stop(flag.clone())
        .evaluate(Some(&mut runner), &rows, &Histories::NONE, &mut |_| {})
        .unwrap();
    for (a, b) in outputs(&plain).iter().zip(&outputs(&unset)) {
        assert_eq!(bits(a), bits(b));
    }
    flag.store(true, Ordering::Relaxed);
    let mut reported = Vec::new();
    let stopped = sweep.model().with_stop(flag).evaluate(
        Some(&mut runner),
        &rows,
        &Histories::NONE,
        &mut |d| reported.push(d),
    );
    assert!(matches!(
        stopped,
        Err(EvalError::Backend(GpuError::Stopped))
    ));
    // No scenario ran: nothing was reported done.
    assert!(reported.iter().all(|&d| d == 0.0), "{reported:?}");
}
