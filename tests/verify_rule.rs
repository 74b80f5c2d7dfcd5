//! verify's rule (issue 23, points 2 and 3): f32 holds every metric to its tolerance where the
//! dense output used to lose it, and the time of an extremum is judged by what it means (the
//! reference signal is at its extremum there), not by which of two near-equal peaks won. The
//! CI-sized share of the verify matrix on the GPU: tests/gpu.rs.

use crashsweep::backend::Runner;
use crashsweep::catalogue::history::{History, HISTORY_COLUMNS};
use crashsweep::catalogue::G0_MPS2;
use crashsweep::cpu::Precision;
use crashsweep::eval::{Histories, Model};
use crashsweep::jobs::verify::{verify_model, verify_rows};
use crashsweep::model::history::HISTORY_CHANNELS;
use crashsweep::model::Outputs;
use crashsweep::stats::agreement::{
    compare_at, compare_with, peak_time_outliers, ReferenceHistories, Tolerance, REL_TOL,
};
use crashsweep::sweep::verify_inputs;

use crate::common::*;

/// Scenario 89 of `verify --seed 20261213` (case 6, 57.6 km/h, 1,486 kg): its pitch
/// acceleration peaks at a 1 µs step re-taken to land on t = 96 ms, where y1 − y0 in f32 lost
/// the step's increment to cancellation and the dense output's derivative read 2,211 °/s²
/// against f64's 2,182 (1.3 %; the report).
#[test]
fn f32_holds_the_pitch_acceleration_over_a_step_re_taken_to_land_on_an_event() {
    let cfg = paper_config(&[]);
    let inputs = verify_inputs(20261213, 90, &[1, 2, 3, 4, 5, 6]);
    let model = verify_model(&cfg).unwrap();
    let row = verify_rows(&inputs).swap_remove(89);
    let on = |precision| {
        let e = model
            .evaluate(
                Some(&mut Runner::Cpu(precision)),
                std::slice::from_ref(&row),
                &Histories::NONE,
                &mut |_| {},
            )
            .unwrap();
        e.outputs().unwrap().0
    };
    let (f64s, f32s) = (on(Precision::F64), on(Precision::F32));
    let (a, b) = (
        num(&f64s[0], "peak_pitch_acc_degps2"),
        num(&f32s[0], "peak_pitch_acc_degps2"),
    );
    assert!(
        rel_diff(a, b, 20.0) < 1e-4,
        "peak pitch acceleration: f64 {a} °/s², f32 {b} °/s²"
    );
    let tolerance = Tolerance {
        steps: false,
        ..Tolerance::VERIFY
    };
    let report = compare_at(&cfg.columns(), &f64s, &f32s, tolerance);
    assert!(report.ok(), "f32 against f64:\n{}", report.table());
}

/// Outputs with a deceleration peak of `peak_g` at `t_s`, every other metric 0.
fn peaking(peak_g: f64, t_s: f32) -> Outputs {
    let mut o: Outputs = bytemuck::Zeroable::zeroed();
    o.peak_decel_mps2 = (peak_g * G0_MPS2) as f32;
    o.t_peak_decel_s = t_s;
    o
}

/// A deceleration history (in g) with two near-equal peaks: 30.0 at 30 ms, 29.98 at 50 ms,
/// next to nothing between them, sampled every 0.1 ms.
fn two_peaks() -> History {
    let decel = HISTORY_COLUMNS
        .iter()
        .position(|c| c.0 == "decel_g")
        .unwrap();
    let bump = |t: f64, at: f64, height: f64| height * (-((t - at) / 0.004).powi(2)).exp();
    let rows = (0..=800)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let mut r = [0.0; HISTORY_CHANNELS];
            r[0] = t;
            r[decel] = bump(t, 0.030, 30.0).max(bump(t, 0.050, 29.98));
            r
        })
        .collect();
    History {
        rows,
        ..Default::default()
    }
}

#[test]
fn the_time_of_two_near_equal_peaks_is_judged_by_the_signal_there() {
    let columns = paper_config(&[]).columns();
    let reference = vec![peaking(30.0, 0.030)];
    let tolerance = Tolerance {
        steps: false,
        ..Tolerance::VERIFY
    };
    let histories = ReferenceHistories::from([(0, two_peaks())]);
    let verdict = |other_t: f32| {
        let other = vec![peaking(30.0, other_t)];
        let report = compare_with(&columns, &reference, &other, tolerance, &histories);
        let m = report
            .metrics
            .iter()
            .find(|m| m.name == "t_peak_decel_s")
            .unwrap()
            .clone();
        (
            peak_time_outliers(&columns, &reference, &other, tolerance),
            m,
        )
    };
    // The other peak (29.98 against 30.0: 7e-4 apart): the same extremum, to the tolerance.
    let (outliers, m) = verdict(0.050);
    assert_eq!(
        outliers,
        vec![0],
        "20 ms apart is past the time's tolerance"
    );
    assert!(m.ok && m.judged_by_value == 1, "{m:?}");
    assert!(m.p999_rel < REL_TOL, "{m:?}");
    // Between them the signal has fallen to next to nothing: no extremum there.
    let (_, m) = verdict(0.040);
    assert!(!m.ok && m.judged_by_value == 1, "{m:?}");
    // Without the reference's history the times alone decide, and they differ.
    let other = vec![peaking(30.0, 0.050)];
    let plain = compare_at(&columns, &reference, &other, tolerance);
    assert!(!plain.ok(), "{}", plain.table());
    // Times within tolerance are not looked at again.
    let (outliers, m) = verdict(0.030_05);
    assert!(
        outliers.is_empty() && m.ok && m.judged_by_value == 0,
        "{m:?}"
    );
}

#[test]
fn a_history_is_read_between_its_rows() {
    let h = two_peaks();
    let decel = |t| h.value_at("decel_g", t).unwrap();
    assert_eq!(decel(0.030), 30.0);
    let (a, b) = (decel(0.0301), decel(0.0302));
    assert!((decel(0.030_15) - (a + b) / 2.0).abs() < 1e-12);
    assert_eq!(h.value_at("decel_g", -1e-3), None, "before the first row");
    assert_eq!(h.value_at("decel_g", 0.081), None, "after the last row");
    assert_eq!(h.value_at("no_such_channel", 0.03), None);
}
