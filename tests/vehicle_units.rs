//! Unit tests of the vehicle subsystems, each against a hand calculation.

use crashsweep::model::curve::{curve_force, curve_load};
use crashsweep::model::fuzzy::{
    fuzzy_membership, fuzzy_output, travel_cut, upc_sample, FUZZY_SETS,
};
use crashsweep::model::params::{Params, CURVE_POINTS, D1_MODE_PAPER};
use crashsweep::model::rails::*;
use crashsweep::model::real::sincos;
use crashsweep::model::suspension::{axle_force, static_loads, suspension_forces};
use crashsweep::model::tyre::burckhardt_mu;

use crate::common;

fn paper_params(case: u32) -> Params {
    common::paper_config(&[]).resolve(case).unwrap()
}

/// The paper config's lower rail: (0,0) (0.1,115) (0.5,170) (0.6,215) (0.7,700) kN.
fn lower(p: &Params, d: f64) -> f64 {
    curve_load(
        p.rail_lower_force0_n,
        &p.rail_lower_defl_m,
        &p.rail_lower_slope_npm,
        d,
    )
}

#[test]
fn curve_interpolates_between_breakpoints() {
    let p = paper_params(1);
    assert!((lower(&p, 0.0)).abs() < 1e-9);
    assert!((lower(&p, 0.05) - 57_500.0).abs() < 0.5);
    assert!((lower(&p, 0.10) - 115_000.0).abs() < 0.5);
    assert!((lower(&p, 0.30) - 142_500.0).abs() < 0.5);
    assert!((lower(&p, 0.65) - 457_500.0).abs() < 1.0);
    assert!((lower(&p, 0.70) - 700_000.0).abs() < 1.0);
}

#[test]
fn curve_extrapolates_with_the_last_slope() {
    let p = paper_params(1);
    // Last slope (700 - 215) kN / 0.1 m = 4.85 MN/m.
    assert!((lower(&p, 0.80) - 1_185_000.0).abs() < 2.0);
    assert_eq!(
        p.rail_lower_slope_npm[CURVE_POINTS - 1],
        p.rail_lower_slope_npm[3]
    );
}

#[test]
fn curve_unloads_along_the_unloading_line_and_never_pulls() {
    let p = paper_params(1);
    let f = |d: f64, dmax: f64| {
        curve_force(
            p.rail_lower_force0_n,
            &p.rail_lower_defl_m,
            &p.rail_lower_slope_npm,
            p.rail_unload_npm,
            d,
            dmax,
        )
    };
    // Loading at a new maximum follows the curve.
    assert!((f(0.3, 0.2) - 142_500.0).abs() < 0.5);
    // 5 mm back from a 0.3 m maximum: 142.5 kN - 1.2e7 N/m * 0.005 m = 82.5 kN.
    assert!((f(0.295, 0.3) - 82_500.0).abs() < 1.0);
    // 20 mm back: the line would be negative; no tension.
    assert_eq!(f(0.28, 0.3), 0.0);
    // No force before contact.
    assert_eq!(f(-0.01, 0.0), 0.0);
    assert_eq!(f(0.0, 0.0), 0.0);
}

#[test]
fn moment_arms_and_deflections_follow_the_rotated_attachment_points() {
    let mut p = paper_params(1);
    let th: f64 = 0.2;
    let (e1, e2, lf) = (p.e1_m as f64, p.e2_m as f64, p.l_f_m as f64);
    assert!((e1 - 0.12).abs() < 1e-6 && (e2 - 0.28).abs() < 1e-6);
    assert!((moment_arm_upper(&p, sincos(th)) - (e1 * th.cos() - lf * th.sin())).abs() < 1e-12);
    assert!((moment_arm_lower(&p, sincos(th)) - (e2 * th.cos() + lf * th.sin())).abs() < 1e-12);
    // Upper point (lf, e1) rotated nose-down by th moves forward by e1 sin th + lf (cos th - 1).
    let du = upper_rail_deflection(&p, 0.3, sincos(th), 0.05);
    assert!((du - (0.3 + e1 * th.sin() + lf * (th.cos() - 1.0) - 0.05)).abs() < 1e-12);
    let dl = lower_rail_deflection(&p, 0.3, 0.1, sincos(th));
    assert!((dl - (0.3 - 0.1 - e2 * th.sin() + lf * (th.cos() - 1.0))).abs() < 1e-12);
    // f32 keeps the small-angle chord drop precise (no cos - 1 cancellation).
    let drop32 = chord_drop(1.185f32, sincos(1e-3f32)) as f64;
    assert!((drop32 - 1.185 * ((1e-3f64).cos() - 1.0)).abs() < 1e-12);
    p.d1_mode = D1_MODE_PAPER;
    assert!((moment_arm_upper(&p, sincos(th)) - (e1 * th.cos() + lf * th.sin())).abs() < 1e-12);
    // With the EB the upper rails start loading only after the stroke.
    let eb = paper_params(4);
    assert!((upper_rail_gap::<f64>(&eb) - 0.4).abs() < 1e-7);
    assert_eq!(upper_rail_gap::<f64>(&p), 0.0);
}

#[test]
fn burckhardt_peak_is_about_1_17_at_slip_0_17() {
    let p = paper_params(2);
    let (mut best, mut at) = (0.0f64, 0.0f64);
    for i in 1..=10_000 {
        let s = i as f64 * 1e-4;
        let mu = burckhardt_mu(&p, s);
        if mu > best {
            best = mu;
            at = s;
        }
    }
    assert!((best - 1.17).abs() < 0.01, "peak mu {best}");
    assert!((at - 0.17).abs() < 0.01, "peak at slip {at}");
    assert!((burckhardt_mu(&p, -0.1f64) + burckhardt_mu(&p, 0.1f64)).abs() < 1e-12);
    assert!((p.mu_slide as f64 - (1.2801 * (1.0 - (-23.99f64).exp()) - 0.52)).abs() < 1e-6);
}

#[test]
fn fuzzy_controller_is_odd_in_its_inputs() {
    for i in -10..=10 {
        for j in -10..=10 {
            let (e, r) = (i as f64 * 0.13, j as f64 * 0.11);
            let u = fuzzy_output(e, r, 101);
            let v = fuzzy_output(-e, -r, 101);
            assert!((u + v).abs() < 1e-12, "U({e},{r}) = {u}, U(-e,-r) = {v}");
            assert!(u.abs() <= 1.0);
        }
    }
    assert!(fuzzy_output(0.0f64, 0.0, 101).abs() < 1e-15);
    // Pitch too far nose-down pushes the nose up.
    assert!(fuzzy_output(0.6f64, 0.0, 101) > 0.2);
}

/// The centroid as defined: every grid point, every output set (the loop the closed form in
/// `fuzzy_output` replaces).
fn centroid_on_the_grid(e: f64, r: f64, grid_points: u32) -> f64 {
    let (e, r) = (e.clamp(-1.0, 1.0), r.clamp(-1.0, 1.0));
    let mut strength = [0.0f64; FUZZY_SETS];
    for i in 0..FUZZY_SETS {
        for j in 0..FUZZY_SETS {
            let k = (i + j).clamp(2, 6) - 2;
            let w = fuzzy_membership(i, e).min(fuzzy_membership(j, r));
            strength[k] = strength[k].max(w);
        }
    }
    let span = (grid_points - 1) as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for g in 0..grid_points {
        let y = (2.0 * g as f64 - span) / span;
        let mu = (0..FUZZY_SETS).fold(0.0f64, |mu, k| {
            mu.max(strength[k].min(fuzzy_membership(k, y)))
        });
        num += y * mu;
        den += mu;
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

#[test]
fn fuzzy_centroid_in_closed_form_equals_the_grid_sum() {
    // Grids whose segment ends fall on grid points (n − 1 divisible by 4) and between them; inputs
    // on a lattice that includes the sets' peaks and crossings (e, ė = 0, ±0.25, ±0.5, ...), and
    // scattered ones.
    let mut worst = 0.0f64;
    for n in [3u32, 4, 5, 6, 7, 21, 22, 101, 102, 103, 257, 1001] {
        let mut inputs: Vec<(f64, f64)> = Vec::new();
        for i in -12..=12 {
            for j in -12..=12 {
                inputs.push((i as f64 / 8.0, j as f64 / 8.0));
            }
        }
        for k in 0..400u32 {
            let e = ((k as f64 * 0.618_034).fract() * 2.6) - 1.3;
            let r = ((k as f64 * 0.414_214 + 0.1).fract() * 2.6) - 1.3;
            inputs.push((e, r));
        }
        for (e, r) in inputs {
            let closed = fuzzy_output(e, r, n);
            let grid = centroid_on_the_grid(e, r, n);
            let err = (closed - grid).abs();
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "n {n}, e {e}, r {r}: closed form {closed}, grid {grid}"
            );
            let closed32 = fuzzy_output(e as f32, r as f32, n) as f64;
            let grid32 = centroid_on_the_grid(e as f32 as f64, r as f32 as f64, n);
            assert!(
                (closed32 - grid32).abs() < 2e-5,
                "f32, n {n}, e {e}, r {r}: {closed32} vs {grid32}"
            );
        }
    }
    // Not vacuous: the inputs reach outputs across the range.
    assert!(fuzzy_output(0.9f64, 0.7, 101) > 0.5 && fuzzy_output(-0.3f64, 0.1, 101) < 0.0);
    eprintln!("closed-form centroid: worst difference from the grid sum {worst:.1e}");
}

#[test]
fn fuzzy_controller_saturates_outside_the_input_range() {
    let top = fuzzy_output(1.0f64, 1.0, 101);
    assert_eq!(fuzzy_output(50.0f64, 7.0, 101), top);
    assert!((fuzzy_output(-50.0f64, -7.0, 101) + top).abs() < 1e-12);
    // PB fires alone: the centroid of its half triangle on [0.5, 1] sampled on the 101-point grid.
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..=25 {
        let y = 0.5 + 0.02 * k as f64;
        num += y * (y - 0.5) * 2.0;
        den += (y - 0.5) * 2.0;
    }
    assert!(
        (top - num / den).abs() < 1e-12,
        "top {top} vs {}",
        num / den
    );
    let p = paper_params(3);
    let (uf, ur) = upc_sample(&p, 0.0f64, 1.0, 0.0);
    assert!(uf <= p.upc_force_max_n as f64 && uf > 3000.0);
    assert_eq!(ur, -uf);
}

#[test]
fn fuzzy_demand_is_cut_at_the_travel_limit() {
    assert_eq!(travel_cut(1000.0f64, 0.10, 0.10), 0.0);
    assert_eq!(travel_cut(-1000.0f64, -0.11, 0.10), 0.0);
    // Demands back toward the working range pass.
    assert_eq!(travel_cut(-1000.0f64, 0.12, 0.10), -1000.0);
    assert_eq!(travel_cut(1000.0f64, 0.05, 0.10), 1000.0);
    // Through the controller: front fully extended (z large) cuts the front push-up only.
    let p = paper_params(3);
    let (uf, ur) = upc_sample(&p, 0.2f64, 0.02, 0.0);
    assert_eq!(uf, 0.0);
    assert!(ur < 0.0);
}

#[test]
fn wheel_lift_off_caps_the_suspension_force_at_the_static_load() {
    assert_eq!(axle_force(1e4f64, 0.0, 0.5, 0.0, 0.0, 3000.0), 3000.0);
    assert_eq!(axle_force(1e4f64, 0.0, 0.1, 0.0, 0.0, 3000.0), 1000.0);
    let p = paper_params(1);
    // Rear extended by 0.5 m (nose-down pitch): the rear wheel hangs, its load is zero.
    let (_, fr) = suspension_forces(&p, 0.0f64, 0.0, sincos(0.32), 0.0, 0.0, 0.0);
    assert_eq!(fr, p.static_load_rear_n as f64);
}

#[test]
fn static_loads_sum_to_m_g() {
    let (f, r) = static_loads(1200.0, 9.81, 1.185, 1.58);
    assert!((f + r - 1200.0 * 9.81).abs() < 1e-9);
    assert!(
        (f * 1.185 - r * 1.58).abs() < 1e-9,
        "moment balance about the CG"
    );
    let p = paper_params(1);
    assert!(((p.static_load_front_n + p.static_load_rear_n) as f64 - 1200.0 * 9.81).abs() < 0.01);
}
