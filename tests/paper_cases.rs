//! The paper's six cases: impact speed, convergence, energy, precision, and the paper's vehicle
//! findings (MODEL.md section 9).

use crashsweep::cpu::Precision;
use crashsweep::model::Outputs;
use std::sync::OnceLock;

use crate::common;
use common::*;

/// The six cases with the default integrator (the adaptive one).
fn six(precision: Precision) -> &'static [Outputs] {
    static CELLS: [OnceLock<Vec<Outputs>>; 2] = [OnceLock::new(), OnceLock::new()];
    cached(&CELLS, precision, &[])
}

/// The six cases on RK4's fixed schedule (`schedule.method = "rk4"`), whose step sequence is
/// the same in every float type and whose energy balance closes to round-off.
fn six_rk4(precision: Precision) -> &'static [Outputs] {
    static CELLS: [OnceLock<Vec<Outputs>>; 2] = [OnceLock::new(), OnceLock::new()];
    cached(&CELLS, precision, &["schedule.method=rk4"])
}

fn cached(
    cells: &'static [OnceLock<Vec<Outputs>>; 2],
    precision: Precision,
    sets: &[&str],
) -> &'static [Outputs] {
    let cell = match precision {
        Precision::F64 => &cells[0],
        Precision::F32 => &cells[1],
    };
    cell.get_or_init(|| run_six(&paper_config(sets), precision))
}

/// Headline metrics and the absolute floor under which a difference counts as relative to it.
const HEADLINE: &[(&str, f64)] = &[
    ("v0_kmh", 1.0),
    ("impact_speed_kmh", 1.0),
    ("pitch_at_impact_deg", 0.1),
    ("max_deformation_m", 0.01),
    ("peak_decel_g", 1.0),
    ("t_zero_velocity_s", 0.001),
    ("max_pitch_deg", 0.1),
    ("min_pitch_deg", 0.1),
    ("peak_pitch_acc_degps2", 10.0),
    ("rebound_speed_mps", 0.05),
    ("energy_rails_j", 100.0),
    // occupant
    ("max_pelvis_disp_m", 0.01),
    ("peak_pelvis_decel_g", 1.0),
    ("max_chest_angle_deg", 0.1),
    ("peak_chest_acc_degps2", 100.0),
    ("min_chest_acc_degps2", 100.0),
    ("max_head_angle_deg", 0.1),
    ("peak_head_acc_radps2", 10.0),
    ("peak_head_omega_radps", 0.1),
    ("peak_head_accel_g", 1.0),
    ("hic15", 1.0),
    ("bric", 0.01),
    ("chest_clip3ms_g", 1.0),
    ("asi", 0.01),
];

fn headline_diffs(a: &Outputs, b: &Outputs) -> Vec<(&'static str, f64, f64, f64)> {
    let mut v: Vec<_> = HEADLINE
        .iter()
        .map(|(name, floor)| {
            let (x, y) = (num(a, name), num(b, name));
            (*name, x, y, rel_diff(x, y, *floor))
        })
        .collect();
    if a.bumper_bottomed != 0 {
        let (x, y) = (
            num(a, "bumper_bottom_time_s"),
            num(b, "bumper_bottom_time_s"),
        );
        v.push(("bumper_bottom_time_s", x, y, rel_diff(x, y, 0.001)));
    }
    v
}

#[test]
fn impact_speed_is_the_configured_speed_in_all_cases() {
    let v = 55.0 / 3.6;
    for precision in [Precision::F64, Precision::F32] {
        for (i, o) in six(precision).iter().enumerate() {
            assert!(
                (o.impact_speed_mps as f64 - v).abs() < 1e-4,
                "{precision:?} case {}: impact speed {} m/s",
                i + 1,
                o.impact_speed_mps
            );
            assert_eq!(o.status, 0, "case {} healthy", i + 1);
        }
    }
    // Braked cases start faster: MODEL.md expects v0 of about 100–115 km/h.
    for o in six(Precision::F64) {
        let v0 = o.v0_mps as f64 * 3.6;
        if (o.v0_mps as f64 - v).abs() > 1e-3 {
            assert!((100.0..115.0).contains(&v0), "v0 {v0} km/h");
        }
    }
}

#[test]
fn halving_every_step_changes_headline_metrics_by_under_half_a_percent() {
    let fine = paper_config(&[
        "schedule.method=rk4",
        "schedule.dt_precrash_s=5.0e-5",
        "schedule.dt_crash_s=5.0e-6",
        "schedule.dt_post_s=5.0e-5",
    ]);
    let halved = run_six(&fine, Precision::F64);
    for (i, (a, b)) in six_rk4(Precision::F64).iter().zip(&halved).enumerate() {
        assert!(
            b.steps > a.steps * 19 / 10,
            "halved run took twice the steps"
        );
        for (name, x, y, d) in headline_diffs(a, b) {
            assert!(
                d < 0.005,
                "case {}: {name} {x} vs {y} with halved steps ({:.3} %)",
                i + 1,
                d * 100.0
            );
        }
    }
}

#[test]
fn energy_residual_stays_below_half_a_percent() {
    for precision in [Precision::F64, Precision::F32] {
        for (i, o) in six(precision).iter().enumerate() {
            assert!(
                o.energy_residual_frac < 0.005,
                "{precision:?} case {}: residual {}",
                i + 1,
                o.energy_residual_frac
            );
            // The rails took most of the impact energy.
            assert!(o.energy_rail_upper_j + o.energy_rail_lower_j > 0.5 * o.energy_impact_j);
        }
    }
    // With RK4 in f64 the balance closes to round-off: every force's work is booked (the
    // adaptive solver's residual is its energy integrals' error, rtol_energy).
    for o in six_rk4(Precision::F64) {
        assert!(
            o.energy_residual_frac < 1e-8,
            "f64 residual {}",
            o.energy_residual_frac
        );
    }
}

#[test]
fn f32_and_f64_agree_within_half_a_percent() {
    for (i, (a, b)) in six(Precision::F64)
        .iter()
        .zip(six(Precision::F32))
        .enumerate()
    {
        for (name, x, y, d) in headline_diffs(a, b) {
            assert!(
                d < 0.005,
                "case {}: {name} f64 {x} vs f32 {y} ({:.3} %)",
                i + 1,
                d * 100.0
            );
        }
        for flag in ["front_wheels_reached_barrier", "rear_wheel_lifted"] {
            assert_eq!(num(a, flag), num(b, flag), "case {}: {flag}", i + 1);
        }
    }
    // RK4 walks the same step sequence in both (the adaptive solver's is each type's own).
    for (i, (a, b)) in six_rk4(Precision::F64)
        .iter()
        .zip(six_rk4(Precision::F32))
        .enumerate()
    {
        assert_eq!(a.steps, b.steps, "case {}: same step sequence", i + 1);
    }
}

#[test]
fn paper_findings_on_the_vehicle_hold() {
    let o = six(Precision::F64);
    let decel: Vec<f64> = o.iter().map(|o| num(o, "peak_decel_g")).collect();
    let pitch: Vec<f64> = o.iter().map(|o| num(o, "max_pitch_deg")).collect();
    for i in 0..3 {
        assert!(
            decel[i + 3] < decel[i],
            "bumper lowers peak decel: case {} vs {}",
            i + 4,
            i + 1
        );
        assert!(
            pitch[i + 3] > pitch[i],
            "bumper raises max pitch: case {} vs {}",
            i + 4,
            i + 1
        );
    }
    assert!(
        pitch[1] > pitch[0] && pitch[4] > pitch[3],
        "ABS raises pitch over free rolling"
    );
    assert!(
        pitch[2] < pitch[0] && pitch[2] < pitch[1],
        "ABS + UPC smallest pitch without EB"
    );
    assert!(
        pitch[5] < pitch[3] && pitch[5] < pitch[4],
        "ABS + UPC smallest pitch with EB"
    );
    for (i, o) in o.iter().enumerate() {
        assert_eq!(
            o.front_wheels_reached_barrier != 0,
            i < 3,
            "front wheels reach the barrier in cases 1-3 only (case {})",
            i + 1
        );
        if i >= 3 {
            let t = num(o, "bumper_bottom_time_s");
            assert!(
                (0.05..0.08).contains(&t),
                "case {}: bumper bottoms at {t} s",
                i + 1
            );
        } else {
            assert_eq!(o.bumper_bottomed, 0);
        }
    }
}
