//! The occupant: conservation, equilibrium, the mass matrix, restraint signs, staying seated,
//! risk-curve anchors, criteria against a brute-force pass over the recorded history, and the
//! paper's occupant findings.

use crashsweep::cpu::{self, Precision};
use crashsweep::model::occupant::{mass_matrix, occupant_energy, occupant_rhs, Drive};
use crashsweep::model::real::sincos;
use crashsweep::model::risk::{
    normal_cdf, risk_curve, RISK_LOGISTIC, RISK_LOGNORMAL, RISK_WEIBULL,
};
use crashsweep::model::Params;
use nalgebra::Vector3;
use statrs::distribution::{ContinuousCDF, Normal};
use std::sync::OnceLock;

use crate::common;
use common::*;

fn six() -> &'static [crashsweep::model::Outputs] {
    static SIX: OnceLock<Vec<crashsweep::model::Outputs>> = OnceLock::new();
    SIX.get_or_init(|| run_six(&paper_config(&[]), Precision::F64))
}

/// One RK4 step of the bare occupant with the vehicle at constant speed, no pitch.
fn rk4(p: &Params, q: &Vector3<f64>, qd: &Vector3<f64>, h: f64) -> (Vector3<f64>, Vector3<f64>) {
    let dr = Drive {
        acc_x: 0.0,
        th: 0.0,
        om: 0.0,
        th_acc: 0.0,
        pitch: crashsweep::model::real::sincos(0.0),
    };
    let f = |q: &Vector3<f64>, qd: &Vector3<f64>| occupant_rhs(p, &dr, q, qd, true).0;
    let a1 = f(q, qd);
    let (q2, v2) = (q + qd * (h / 2.0), qd + a1 * (h / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (q + v2 * (h / 2.0), qd + a2 * (h / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (q + v3 * h, qd + a3 * h);
    let a4 = f(&q4, &v4);
    (
        q + (qd + (v2 + v3) * 2.0 + v4) * (h / 6.0),
        qd + (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0),
    )
}

#[test]
fn without_dissipation_energy_is_conserved_at_constant_vehicle_speed() {
    let cfg = paper_config(&[
        "restraints.belt_zeta=0.0",
        "restraints.airbag_zeta=0.0",
        "seat.pan_zeta=0.0",
        "seat.back_zeta=0.0",
        "seat.headrest_zeta=0.0",
        "occupant.joint_zeta=0.0",
    ]);
    let p = cfg.resolve(1).unwrap();
    // Thrown forward into belts and airbag, then back into the seat: every spring engages.
    let (mut q, mut qd) = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.5, 4.0, 6.0));
    let energy = |q: &Vector3<f64>, qd: &Vector3<f64>| {
        let (e, v) = occupant_energy(&p, 0.0, 0.0, q, qd, true);
        e + v
    };
    let e0 = energy(&q, &qd);
    let (mut worst, mut min_xi, mut max_xi) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100_000 {
        (q, qd) = rk4(&p, &q, &qd, 1e-5);
        worst = worst.max((energy(&q, &qd) - e0).abs() / e0.abs());
        min_xi = min_xi.min(q[0]);
        max_xi = max_xi.max(q[0]);
    }
    assert!(
        max_xi > 0.02 && min_xi < -0.005,
        "the motion engaged belts and seat ({min_xi}, {max_xi})"
    );
    assert!(worst < 1e-6, "E + V drifted by {worst:e} over 1 s");
}

#[test]
fn at_rest_in_a_steady_car_the_occupant_stays_at_rest() {
    // Case 1 before contact: constant speed, no pitch. The initial posture is an equilibrium.
    let cfg = paper_config(&[]);
    let (_, h) = cpu::run_with_history(&cfg.resolve(1).unwrap(), Precision::F64);
    let t = h.column("t_s").unwrap();
    for name in [
        "pelvis_disp_m",
        "chest_angle_deg",
        "head_angle_deg",
        "lap_belt_n",
        "shoulder_belt_n",
        "airbag_n",
    ] {
        let col = h.column(name).unwrap();
        for (ti, v) in t.iter().zip(&col) {
            if *ti < 0.0 {
                assert!(v.abs() < 1e-12, "{name} = {v} at t = {ti} before contact");
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_over_the_angle_range() {
    let p = paper_config(&[]).resolve(1).unwrap();
    for i in -12..=12 {
        for j in -12..=12 {
            let q = Vector3::new(0.1, i as f64 * 0.25, j as f64 * 0.25);
            let m = mass_matrix(&p, sincos(q[1]), sincos(q[2]));
            assert_eq!(m, m.transpose());
            let eig = m.symmetric_eigenvalues();
            assert!(eig.iter().all(|e| *e > 0.0), "eigenvalues {eig:?} at {q:?}");
        }
    }
}

#[test]
fn belts_never_push_airbag_never_pulls_and_the_occupant_stays_seated() {
    let cfg = paper_config(&[]);
    for case in 1..=6 {
        let (o, h) = cpu::run_with_history(&cfg.resolve(case).unwrap(), Precision::F64);
        for name in [
            "lap_belt_n",
            "shoulder_belt_n",
            "airbag_n",
            "seat_pan_n",
            "seat_back_nm",
            "head_restraint_nm",
        ] {
            let min = h
                .column(name)
                .unwrap()
                .into_iter()
                .fold(f64::INFINITY, f64::min);
            assert!(min >= 0.0, "case {case}: {name} reached {min}");
        }
        assert!(
            o.peak_lap_belt_n > 1000.0 && o.peak_airbag_n > 10.0,
            "restraints engaged"
        );
        // In the seat: the cushion takes at most 10 cm, the knees meet the dash within 40 cm.
        let xi = h.column("pelvis_disp_m").unwrap();
        let (lo, hi) = xi
            .iter()
            .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!(
            lo > -0.10 && hi < 0.40,
            "case {case}: pelvis within [{lo}, {hi}] m"
        );
        assert!((o.min_pelvis_disp_m as f64 - lo).abs() < 1e-3);
        assert!(
            (o.max_abs_body_angle_rad as f64).to_degrees() < 90.0,
            "case {case}: no angle beyond 90 deg"
        );
    }
}

#[test]
fn risk_curve_anchors() {
    let anchor = |kind, a: f64, b: f64, x: f64, want: f64| {
        let got = risk_curve(kind, a, b, x);
        assert!((got - want).abs() < 5e-4, "risk at {x}: {got} vs {want}");
    };
    anchor(RISK_LOGNORMAL, 7.45231, 0.73998, 700.0, 0.1116);
    anchor(RISK_WEIBULL, 0.987, 2.84, 1.0, 0.6458);
    anchor(RISK_LOGISTIC, 12.531, 0.0020, 9400.0, 0.9981);
    anchor(RISK_LOGISTIC, 12.531, 0.0020, 6383.0, 0.5585);
    // The same numbers through the shipped config's risk table (f32, as both paths compute it).
    let p = paper_config(&[]).resolve(1).unwrap();
    let through = |i: usize, x: f32| risk_curve(p.risk_kind[i], p.risk_a[i], p.risk_b[i], x) as f64;
    assert!((through(0, 700.0) - 0.1116).abs() < 5e-4);
    assert!((through(1, 1.0) - 0.6458).abs() < 5e-4);
    assert!((through(2, 9400.0) - 0.9981).abs() < 5e-4);
    assert!((through(2, 6383.0) - 0.5585).abs() < 5e-4);
    // Our erfc-based CDF against statrs.
    let n = Normal::standard();
    for i in -600..=600 {
        let z = i as f64 * 0.01;
        assert!((normal_cdf(z) - n.cdf(z)).abs() < 2e-7, "Phi({z})");
    }
}

/// On-the-fly criteria equal a brute-force pass over the full history. With every step equal
/// (1e-4 s) and a history row per step, the history holds exactly what the integrator saw.
#[test]
fn criteria_on_the_fly_equal_brute_force_on_the_history() {
    // RK4, where every criteria sample is a history row (the adaptive solver's ASI outside the
    // occupant window takes the continuous extension's derivative, not a right-hand side).
    let cfg = paper_config(&[
        "schedule.method=rk4",
        "schedule.dt_precrash_s=1.0e-4",
        "schedule.dt_crash_s=1.0e-4",
        "schedule.dt_post_s=1.0e-4",
        "schedule.output_period_s=1.0e-4",
    ]);
    for case in [2, 5] {
        let (o, h) = cpu::run_with_history(&cfg.resolve(case).unwrap(), Precision::F64);
        let col = |n: &str| h.column(n).unwrap();
        let t = col("t_s");
        let every = 5; // criteria grid: 5e-4 s = 5 rows
        let on_grid = |i: usize| i.is_multiple_of(every);
        let in_window = |i: usize| t[i] > -1e-9 && t[i] < 0.3 + 1e-9;
        let (head_g, chest_g, decel_g) =
            (col("head_accel_g"), col("chest_accel_g"), col("decel_g"));
        let dt = 5e-4;
        // HIC15 over window pairs on the grid, trapezoid integral.
        let idx: Vec<usize> = (0..t.len())
            .filter(|&i| on_grid(i) && in_window(i))
            .collect();
        let mut cum = vec![0.0; idx.len()];
        for k in 1..idx.len() {
            cum[k] = cum[k - 1] + 0.5 * (head_g[idx[k - 1]] + head_g[idx[k]]) * dt;
        }
        let mut hic = 0.0f64;
        for j in 0..idx.len() {
            for i in j.saturating_sub(30)..j {
                let w = (j - i) as f64 * dt;
                let avg = (cum[j] - cum[i]) / w;
                if avg > 0.0 {
                    hic = hic.max(w * avg.powf(2.5));
                }
            }
        }
        // 3 ms clip: 7 consecutive grid samples.
        let clip = idx
            .windows(7)
            .map(|w| w.iter().map(|&i| chest_g[i]).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        // ASI over the whole run: 50 ms moving average on the grid.
        let all: Vec<usize> = (0..t.len()).filter(|&i| on_grid(i)).collect();
        let mut acum = vec![0.0; all.len()];
        for k in 1..all.len() {
            acum[k] = acum[k - 1] + 0.5 * (decel_g[all[k - 1]] + decel_g[all[k]]) * dt;
        }
        let asi = (100..all.len())
            .map(|k| ((acum[k] - acum[k - 100]) / 0.05).abs() / 12.0)
            .fold(0.0, f64::max);
        // Peaks over every row in the window.
        let win: Vec<usize> = (0..t.len()).filter(|&i| in_window(i)).collect();
        let omega = col("head_omega_radps");
        let alpha = col("head_abs_acc_radps2");
        let bric = win.iter().map(|&i| omega[i].abs()).fold(0.0, f64::max) / 56.45;
        let head_acc = win.iter().map(|&i| alpha[i].abs()).fold(0.0, f64::max);
        for (name, fly, brute) in [
            ("hic15", o.hic15 as f64, hic),
            ("chest_clip3ms_g", o.chest_clip3ms_g as f64, clip),
            ("asi", o.asi as f64, asi),
            ("bric", o.bric as f64, bric),
            (
                "peak_head_acc_radps2",
                o.peak_head_acc_radps2 as f64,
                head_acc,
            ),
        ] {
            assert!(brute > 0.0);
            assert!(
                rel_diff(fly, brute, 0.0) < 1e-5,
                "case {case}: {name} on the fly {fly} vs brute force {brute}"
            );
        }
    }
}

#[test]
fn paper_findings_on_the_occupant_hold() {
    let o = six();
    let pelvis: Vec<f64> = o.iter().map(|o| num(o, "max_pelvis_disp_m")).collect();
    let chest: Vec<f64> = o.iter().map(|o| num(o, "max_chest_angle_deg")).collect();
    let head: Vec<f64> = o.iter().map(|o| num(o, "max_head_angle_deg")).collect();
    for i in 0..3 {
        assert!(
            pelvis[i + 3] < 0.9 * pelvis[i],
            "pelvis displacement much smaller with EB (case {})",
            i + 4
        );
    }
    for set in [0..3, 3..6] {
        let p = &pelvis[set.clone()];
        let (lo, hi) = (
            p.iter().cloned().fold(f64::INFINITY, f64::min),
            p.iter().cloned().fold(0.0, f64::max),
        );
        assert!(
            hi / lo - 1.0 < 0.05,
            "VDCS changes pelvis displacement little: {p:?}"
        );
        let (free, abs, upc) = (set.start, set.start + 1, set.start + 2);
        for (what, v) in [("chest", &chest), ("head", &head)] {
            assert!(
                v[abs] > v[free] && v[abs] > v[upc],
                "{what} rotation largest with ABS only: {v:?}"
            );
            assert!(
                v[upc] < v[free],
                "{what} rotation smallest with ABS + UPC: {v:?}"
            );
        }
    }
}
