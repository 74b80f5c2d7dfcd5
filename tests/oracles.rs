//! Analytic oracles through the public config: the model reduced by `--set`-style overrides to
//! systems with closed-form answers.

use crashsweep::cpu::Precision;

use crate::common;
use common::*;

/// Single linear lower rail (k = 1 MN/m), upper rail without force, no brakes (case 1), no
/// suspension, pitch arms zero (lower rail at CG height): a mass on a spring.
#[test]
fn linear_rail_gives_v_sqrt_k_over_m_and_quarter_period_stop() {
    let cfg = paper_config(&[
        "rails.upper.deflection_m=[0.0, 1.0]",
        "rails.upper.force_kn=[0.0, 0.0]",
        "rails.lower.deflection_m=[0.0, 1.0]",
        "rails.lower.force_kn=[0.0, 1000.0]",
        "vehicle.lower_rail_height_m=0.5",
        "suspension.k_front_npm=0.0",
        "suspension.k_rear_npm=0.0",
        "suspension.c_front_nspm=0.0",
        "suspension.c_rear_nspm=0.0",
    ]);
    let o = run(&cfg, 1, Precision::F64);
    let (k, m, v) = (1.0e6f64, 1200.0f64, 55.0 / 3.6);
    let w = (k / m).sqrt();
    let peak = o.peak_decel_mps2 as f64;
    let t_zero = o.t_zero_velocity_s as f64;
    assert!(
        rel_diff(peak, v * w, 0.0) < 0.005,
        "peak decel {peak} vs {}",
        v * w
    );
    assert!(
        rel_diff(t_zero, std::f64::consts::FRAC_PI_2 / w, 0.0) < 0.005,
        "t0 {t_zero}"
    );
    assert!(
        o.max_pitch_rad.abs() < 1e-9 && o.min_pitch_rad.abs() < 1e-9,
        "no pitch without arms"
    );
    assert!(rel_diff(o.max_deformation_m as f64, v / w, 0.0) < 0.005);
}

/// Extendable bumper with a rigid lower rail (100 MN/m) and no upper rail: the body and the
/// cross member move together against the damper, so momentum gives
/// v(s_b) = v0 − c_b s_b / (m + m_cl).
#[test]
fn bumper_damper_against_rigid_rail_slows_by_cb_sb_over_m() {
    let cfg = paper_config(&[
        "rails.upper.deflection_m=[0.0, 1.0]",
        "rails.upper.force_kn=[0.0, 0.0]",
        "rails.lower.deflection_m=[0.0, 1.0]",
        "rails.lower.force_kn=[0.0, 100000.0]",
        "vehicle.lower_rail_height_m=0.5",
        "suspension.k_front_npm=0.0",
        "suspension.k_rear_npm=0.0",
        "suspension.c_front_nspm=0.0",
        "suspension.c_rear_nspm=0.0",
    ]);
    let o = run(&cfg, 4, Precision::F64);
    assert_eq!(o.bumper_bottomed, 1);
    let (v0, cb, sb, m, mcl) = (55.0 / 3.6, 20_000.0, 0.4, 1200.0, 10.0);
    let expected = v0 - cb * sb / (m + mcl);
    let got = o.bumper_bottom_speed_mps as f64;
    assert!(
        rel_diff(got, expected, 0.0) < 0.005,
        "v(s_b) {got} vs {expected}"
    );
    // The body-mass-only estimate of the issue is within 1 % too.
    assert!(rel_diff(got, v0 - cb * sb / m, 0.0) < 0.01);
}

/// Long steady braking with the ideal ABS (F_b = μ_abs N): the pitch settles where the springs
/// balance the braking moment, sin θ = m a h / (k_f l_f² + k_r l_r²) with a = μ_abs g.
#[test]
fn quasi_static_braking_pitch_matches_spring_balance() {
    let cfg = paper_config(&["options.abs_model=ideal", "schedule.t0_s=-8.0"]);
    let o = run(&cfg, 2, Precision::F64);
    assert_eq!(o.status, 0, "impact speed solved");
    let (m, a, h) = (1200.0, 0.9 * 9.81, 0.5);
    let stiffness = 36_500.0 * 1.185f64.powi(2) + 27_500.0 * 1.58f64.powi(2);
    let expected = (m * a * h / stiffness).asin();
    let got = o.pitch_at_impact_rad as f64;
    assert!(
        rel_diff(got, expected, 0.0) < 0.005,
        "pitch {got} vs {expected}"
    );
}

/// The paper's options are selectable and do what they say.
#[test]
fn paper_options_change_the_model_as_documented() {
    let base = paper_config(&[]);
    let per_wheel = paper_config(&["options.suspension_per_wheel=true"]);
    let (a, b) = (base.resolve(2).unwrap(), per_wheel.resolve(2).unwrap());
    assert_eq!(b.k_f_npm, 2.0 * a.k_f_npm);
    assert_eq!(b.c_r_nspm, 2.0 * a.c_r_nspm);
    // Stiffer suspension: less braking pitch at impact.
    let (oa, ob) = (
        run(&base, 2, Precision::F64),
        run(&per_wheel, 2, Precision::F64),
    );
    assert!(ob.pitch_at_impact_rad < 0.7 * oa.pitch_at_impact_rad);
    // The printed d1 moves the upper rail force's line of action: a different pitch response.
    let paper_d1 = paper_config(&["options.d1_mode=paper"]);
    let oc = run(&paper_d1, 1, Precision::F64);
    let o1 = run(&base, 1, Precision::F64);
    assert!((oc.max_pitch_rad - o1.max_pitch_rad).abs() > 0.01);
    // On RK4's schedule the balance closes to round-off, so the booking is exact.
    let paper_d1_rk4 = paper_config(&["options.d1_mode=paper", "schedule.method=rk4"]);
    assert!(
        run(&paper_d1_rk4, 1, Precision::F64).energy_residual_frac < 1e-9,
        "the work booked is the work done, in either mode"
    );
    // The ideal ABS brakes at mu_abs: v0 - v_impact = mu_abs g 1.5 s, nearly.
    let ideal = paper_config(&["options.abs_model=ideal"]);
    let od = run(&ideal, 2, Precision::F64);
    assert_eq!(od.status, 0);
    let dv = (od.v0_mps - od.impact_speed_mps) as f64;
    assert!((dv - 0.9 * 9.81 * 1.5).abs() < 0.2, "dv {dv}");
    // The printed restraint form runs and differs.
    let pr = paper_config(&["occupant.restraint_mode=paper"]);
    let oe = run(&pr, 1, Precision::F64);
    assert!((oe.max_chest_angle_rad - o1.max_chest_angle_rad).abs() > 1e-3);
}
