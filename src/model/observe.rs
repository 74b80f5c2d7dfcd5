//! The observers: the summary folded from the states of the final run (peaks, first times,
//! flags, the criteria's samples, the recorder's rows), at step points, on the output grids and,
//! through the dense output, inside adaptive steps.

use super::criteria::{asi_sample, clip_sample, hic_sample};
use super::dopri::Dense;
use super::events::bisect;
use super::params::Params;
use super::real::*;
use super::schedule::{is_final_iteration, time_at};
use super::sim::{Recorder, Sim};
use super::state::*;

/// Fold the state y at `tick` into the summary (final iteration only): at the start of every
/// RK4 step; at every adaptive step point and, through the dense output, every grid tick.
pub fn observe<T: Real, R: Recorder<T>>(
    sim: &mut Sim<T>,
    p: &Params,
    tick: u32,
    y: &State<T>,
    aux: &Aux<T>,
    rec: &mut R,
) {
    if !is_final_iteration(sim, p) {
        return;
    }
    observe_peaks(sim, p, tick, y, aux);
    if tick.is_multiple_of(p.criteria_ticks) {
        let decel_g = aux.decel_mps2 / to_real::<T>(p.gravity_unit_mps2);
        asi_sample(p, &mut sim.cr, decel_g);
        if in_occupant_window(sim, p, tick) {
            hic_sample(
                p,
                &mut sim.cr,
                aux.occ.head_acc_mps2 / to_real::<T>(p.gravity_unit_mps2),
            );
            clip_sample(
                p,
                &mut sim.cr,
                aux.occ.chest_acc_mps2 / to_real::<T>(p.gravity_unit_mps2),
            );
        }
    }
    if tick.is_multiple_of(p.output_ticks) {
        rec.record(time_at::<T>(p, tick), y, aux);
    }
}

/// The peaks, first times and flags of `observe`: also taken a second time at an adaptive step
/// point whose discrete update changed what the right-hand side gives (bumper bottoming: the
/// deceleration jumps there), where the grid samples are not repeated.
pub fn observe_peaks<T: Real>(sim: &mut Sim<T>, p: &Params, tick: u32, y: &State<T>, aux: &Aux<T>) {
    let t = time_at::<T>(p, tick);
    let o = &mut sim.out;
    let th = y[TH].to_f32();
    if th > o.max_pitch_rad {
        o.max_pitch_rad = th;
        o.t_max_pitch_s = t.to_f32();
    }
    o.min_pitch_rad = o.min_pitch_rad.min(th);
    if aux.normal_rear_n <= T::zero() {
        o.rear_wheel_lifted = 1;
    }
    if sim.d.crash {
        let decel = aux.decel_mps2.to_f32();
        if decel > o.peak_decel_mps2 {
            o.peak_decel_mps2 = decel;
            o.t_peak_decel_s = t.to_f32();
        }
        let x = y[X].to_f32();
        if x > o.max_deformation_m {
            o.max_deformation_m = x;
            o.t_max_deformation_s = t.to_f32();
        }
        if sim.d.rails_on {
            o.max_rail_upper_defl_m = o.max_rail_upper_defl_m.max(aux.defl_upper_m.to_f32());
            o.max_rail_lower_defl_m = o.max_rail_lower_defl_m.max(aux.defl_lower_m.to_f32());
        }
        o.max_bumper_stroke_m = o.max_bumper_stroke_m.max(y[XCL].to_f32());
        o.peak_rail_upper_force_n = o.peak_rail_upper_force_n.max(aux.rail_upper_n.to_f32());
        o.peak_rail_lower_force_n = o.peak_rail_lower_force_n.max(aux.rail_lower_n.to_f32());
        o.peak_pitch_acc_radps2 = o
            .peak_pitch_acc_radps2
            .max(abs(aux.pitch_acc_radps2).to_f32());
        if sim.d.stopped {
            o.rebound_speed_mps = o.rebound_speed_mps.max(-y[VX].to_f32());
        }
    }
    observe_occupant(sim, p, tick, y, aux);
}

/// Contact (t = 0) to the end of the occupant window: primary and secondary impact.
pub fn in_occupant_window<T: Real>(sim: &Sim<T>, p: &Params, tick: u32) -> bool {
    sim.d.crash && tick <= p.occupant_window_end_tick
}

/// Occupant peaks: kinematics over the occupant window, staying in the seat over the run.
pub fn observe_occupant<T: Real>(
    sim: &mut Sim<T>,
    p: &Params,
    tick: u32,
    y: &State<T>,
    aux: &Aux<T>,
) {
    let window = in_occupant_window(sim, p, tick);
    let o = &mut sim.out;
    let f = |v: T| v.to_f32();
    o.min_pelvis_disp_m = o.min_pelvis_disp_m.min(f(y[XI]));
    o.max_abs_body_angle_rad = o
        .max_abs_body_angle_rad
        .max(f(abs(y[TH2])))
        .max(f(abs(y[TH3])));
    if !window {
        return;
    }
    let a = &aux.occ;
    let chest_rel_acc = f(a.chest_ang_acc_radps2 - aux.pitch_acc_radps2);
    o.max_pelvis_disp_m = o.max_pelvis_disp_m.max(f(y[XI]));
    o.peak_pelvis_decel_mps2 = o.peak_pelvis_decel_mps2.max(f(-a.pelvis_acc_x_mps2));
    o.max_chest_angle_rad = o.max_chest_angle_rad.max(f(y[TH2] - y[TH]));
    o.peak_chest_acc_radps2 = o.peak_chest_acc_radps2.max(chest_rel_acc);
    o.min_chest_acc_radps2 = o.min_chest_acc_radps2.min(chest_rel_acc);
    o.max_head_angle_rad = o.max_head_angle_rad.max(f(y[TH3] - y[TH2]));
    o.peak_head_acc_radps2 = o.peak_head_acc_radps2.max(f(abs(a.head_ang_acc_radps2)));
    o.peak_head_rel_acc_radps2 = o
        .peak_head_rel_acc_radps2
        .max(f(abs(a.head_ang_acc_radps2 - a.chest_ang_acc_radps2)));
    o.peak_head_omega_radps = o.peak_head_omega_radps.max(f(abs(y[OM3])));
    o.peak_head_accel_mps2 = o.peak_head_accel_mps2.max(f(a.head_acc_mps2));
    o.peak_chest_accel_mps2 = o.peak_chest_accel_mps2.max(f(a.chest_acc_mps2));
    o.peak_lap_belt_n = o.peak_lap_belt_n.max(f(a.lap_belt_n));
    o.peak_shoulder_belt_n = o.peak_shoulder_belt_n.max(f(a.shoulder_belt_n));
    o.peak_airbag_n = o.peak_airbag_n.max(f(a.airbag_n));
}

/// Extrema of states inside an adaptive step, where their rate changes sign on the dense
/// output (f at both ends tells whether it does): the deformation's maximum and the pitch's
/// extrema (whose times are outputs), and in the occupant window the pelvis travel, the chest
/// and head angles and the head's angular speed. Elsewhere they would be known only to the
/// nearest step or grid point. Accelerations come from the dense output's derivative, only in
/// a `smooth` step: across a located jump (a damper engaging) it means nothing.
#[allow(clippy::too_many_arguments)]
pub fn observe_extrema<T: Real>(
    sim: &mut Sim<T>,
    p: &Params,
    end_tick: u32,
    k7: &State<T>,
    dense: &Dense<T>,
    t: T,
    h: T,
    smooth: bool,
) {
    let k1 = sim.k1;
    let window = in_occupant_window(sim, p, end_tick);
    // The turning point of value(y), whose rate is rate(dy) (reading the states `of`), inside
    // the step: (θ, value there).
    let turn = |value: &dyn Fn(&State<T>) -> T, rate: &dyn Fn(&State<T>) -> T, of: &[usize]| {
        let (r0, r1) = (rate(&k1), rate(k7));
        if r0 == T::zero() || (r0 > T::zero()) == (r1 > T::zero()) {
            return None;
        }
        let sign = select(T::one(), -T::one(), r0 > T::zero());
        let (_, theta) = bisect(|th| sign * rate(&dense.rate_of(th, of)));
        Some((theta, value(&dense.at(theta))))
    };
    let o = &mut sim.out;
    // The dense output's derivative at the peak searches' sample points, once for all of them,
    // and only in the smooth crash steps that search (the occupant window lies in the crash).
    let samples = (sim.d.crash && smooth).then(|| peak_samples(dense));
    if let Some(samples) = &samples {
        // The deceleration and pitch acceleration are −dẋ/dt and dθ̇/dt: the dense output's
        // derivative gives them inside the step without a right-hand side.
        let (theta, decel) = step_peak_located(dense, samples, VX, -T::one());
        if (decel / h).to_f32() > o.peak_decel_mps2 {
            o.peak_decel_mps2 = (decel / h).to_f32();
            o.t_peak_decel_s = (t + theta * h).to_f32();
        }
        let (_, pitch_acc) = step_peak(samples, &|r| abs(r[OM]));
        o.peak_pitch_acc_radps2 = o.peak_pitch_acc_radps2.max((pitch_acc / h).to_f32());
    }
    if sim.d.crash && sim.d.stopped {
        // The rebound's fastest point, where ẍ turns.
        if let Some((_, v)) = turn(&|y| -y[VX], &|dy| -dy[VX], &[VX]) {
            o.rebound_speed_mps = o.rebound_speed_mps.max(v.to_f32());
        }
    }
    if sim.d.crash {
        if let Some((theta, x)) = turn(&|y| y[X], &|dy| dy[X], &[X]) {
            if x.to_f32() > o.max_deformation_m {
                o.max_deformation_m = x.to_f32();
                o.t_max_deformation_s = (t + theta * h).to_f32();
            }
        }
    }
    if let Some((theta, th)) = turn(&|y| y[TH], &|dy| dy[TH], &[TH]) {
        let th = th.to_f32();
        if th > o.max_pitch_rad {
            o.max_pitch_rad = th;
            o.t_max_pitch_s = (t + theta * h).to_f32();
        }
        o.min_pitch_rad = o.min_pitch_rad.min(th);
    }
    // Occupant extrema inside the window (a step never straddles its end: it is landed on).
    if !window {
        return;
    }
    if let Some((_, v)) = turn(&|y| y[XI], &|dy| dy[XI], &[XI]) {
        o.max_pelvis_disp_m = o.max_pelvis_disp_m.max(v.to_f32());
    }
    if let Some((_, v)) = turn(&|y| y[TH2] - y[TH], &|dy| dy[TH2] - dy[TH], &[TH2, TH]) {
        o.max_chest_angle_rad = o.max_chest_angle_rad.max(v.to_f32());
    }
    if let Some((_, v)) = turn(&|y| y[TH3] - y[TH2], &|dy| dy[TH3] - dy[TH2], &[TH3, TH2]) {
        o.max_head_angle_rad = o.max_head_angle_rad.max(v.to_f32());
    }
    if let Some((_, v)) = turn(&|y| y[OM3], &|dy| dy[OM3], &[OM3]) {
        o.peak_head_omega_radps = o.peak_head_omega_radps.max(abs(v).to_f32());
    }
    let Some(samples) = &samples else {
        return;
    };
    // Angular accelerations are the dense output's derivatives of the rates.
    let per_s = |v: T| (v / h).to_f32();
    let (_, head) = step_peak(samples, &|r| abs(r[OM3]));
    o.peak_head_acc_radps2 = o.peak_head_acc_radps2.max(per_s(head));
    let (_, head_rel) = step_peak(samples, &|r| abs(r[OM3] - r[OM2]));
    o.peak_head_rel_acc_radps2 = o.peak_head_rel_acc_radps2.max(per_s(head_rel));
    let (_, chest_hi) = step_peak(samples, &|r| r[OM2] - r[OM]);
    o.peak_chest_acc_radps2 = o.peak_chest_acc_radps2.max(per_s(chest_hi));
    let (_, chest_lo) = step_peak(samples, &|r| r[OM] - r[OM2]);
    o.min_chest_acc_radps2 = o.min_chest_acc_radps2.min(-per_s(chest_lo));
}

/// Points per step at which `step_peak` samples the dense output's derivative.
pub const PEAK_SAMPLES: u32 = 8;

/// The states the peak searches read: the deceleration, and the pitch, chest and head rates.
pub const PEAK_STATES: [usize; 4] = [VX, OM, OM2, OM3];

/// The dense output's derivative (of PEAK_STATES) at PEAK_SAMPLES + 1 even points of a step.
pub fn peak_samples<T: Real>(dense: &Dense<T>) -> [State<T>; PEAK_SAMPLES as usize + 1] {
    let dt = T::one() / T::of_u32(PEAK_SAMPLES);
    std::array::from_fn(|k| dense.rate_of(T::of_u32(k as u32) * dt, &PEAK_STATES))
}

/// The largest value of f(dy/dθ) over an adaptive step: the dense output's derivative at
/// PEAK_SAMPLES + 1 even points (`peak_samples`), the largest refined by the parabola through
/// it and its neighbours (the step is smooth inside: events end steps). (θ, value).
pub fn step_peak<T: Real>(
    samples: &[State<T>; PEAK_SAMPLES as usize + 1],
    f: &dyn Fn(&State<T>) -> T,
) -> (T, T) {
    let dt = T::one() / T::of_u32(PEAK_SAMPLES);
    let at = |k: u32| f(&samples[k as usize]);
    let (mut best_k, mut best) = (0, at(0));
    let (mut before, mut after) = (best, best);
    let mut prev = best;
    for k in 1..=PEAK_SAMPLES {
        let v = at(k);
        if v > best {
            best_k = k;
            best = v;
            before = prev;
            after = v;
        } else if best_k == k - 1 {
            after = v;
        }
        prev = v;
    }
    let theta = T::of_u32(best_k) * dt;
    if best_k == 0 || best_k == PEAK_SAMPLES {
        return (theta, best);
    }
    let curve = before - to_real::<T>(2.0) * best + after;
    if curve >= T::zero() {
        return (theta, best);
    }
    let delta = (before - after) / (to_real::<T>(2.0) * curve);
    (
        theta + delta * dt,
        best - to_real::<T>(0.25) * (before - after) * delta,
    )
}

/// `step_peak` of s·dy_i/dθ, its time located by a golden-section search of the samples'
/// bracket around the largest one (the deceleration's time is an output): (θ, value).
pub fn step_peak_located<T: Real>(
    dense: &Dense<T>,
    samples: &[State<T>; PEAK_SAMPLES as usize + 1],
    i: usize,
    s: T,
) -> (T, T) {
    let f = |th: T| s * dense.rate_of(th, &[i])[i];
    let (theta, best) = step_peak(samples, &|r| s * r[i]);
    let dt = T::one() / T::of_u32(PEAK_SAMPLES);
    let (mut a, mut b) = (max(theta - dt, T::zero()), min(theta + dt, T::one()));
    let g = to_real::<T>(0.381_966_02);
    let (mut x1, mut x2) = (a + g * (b - a), b - g * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..PEAK_GOLDEN_STEPS {
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = a + g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = b - g * (b - a);
            f2 = f(x2);
        }
    }
    let (at, v) = select((x2, f2), (x1, f1), f1 >= f2);
    select((theta, best), (at, v), v > best)
}

/// Golden-section steps of `step_peak_located`: the bracket of 2/PEAK_SAMPLES shrinks 0.618×
/// each, to about 2^-16 of the step after 20.
pub const PEAK_GOLDEN_STEPS: u32 = 20;
