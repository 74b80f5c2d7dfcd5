//! The scenario integrator: fixed-step RK4 over the step schedule of MODEL.md section 4 or the
//! error-controlled Dormand–Prince 5(4) pair (`dopri`), the initial-speed solve, the events
//! and discrete updates between steps and the on-the-fly summary.
//!
//! It is a resumable state machine (`Sim` + `sim_advance(max_steps)`): the GPU runs the same
//! machine in bounded dispatches with `Sim` kept in a buffer, the CPU runs it to the end.

use super::abs::abs_sample;
use super::bs3::{bs3_step, BS3_PI_ALPHA, BS3_RHS_PER_STEP};
use super::criteria::{asi_sample, clip_sample, hic_sample, Criteria};
use super::dopri::{
    dp5_step, pi_grow, pi_shrink, Dense, TrialStep, DP5_PI_ALPHA, DP5_RHS_PER_STEP, ERR_FLOOR,
};
use super::fuzzy::upc_sample;
use super::occupant::{contact_penetrations, CONTACTS};
use super::outputs::*;
use super::params::{
    Params, ABS_MODEL_SLIP, CURVE_POINTS, METHOD_DP5, METHOD_RK4, PRECRASH_PAIR_BS3,
};
use super::rails::*;
use super::real::*;
use super::risk::evaluate_risks;
use super::scenario::scenario_rhs;
use super::state::*;
use super::suspension::{lift_margins, suspension_forces};
use super::vehicle::{actuator_rates, axle_regime, cross_member_free, kinetic_energy, AXLE_WHEEL};
use nalgebra::Vector3;

crate::shared_consts! {
    /// Schedule phases.
    pub PHASES {
        PHASE_PRECRASH = 0,
        PHASE_CRASH = 1,
        PHASE_POST = 2,
        PHASE_DONE = 3,
    }
}

/// Everything one scenario carries between steps.
#[derive(Clone, Copy, Debug)]
pub struct Sim<T> {
    pub y: State<T>,
    pub d: Discrete<T>,
    pub out: Outputs,
    pub tick: u32,
    pub phase: u32,
    /// Pre-crash solve iteration under way (the last one continues into the crash).
    pub iteration: u32,
    pub v0_mps: T,
    pub v0_prev_mps: T,
    pub err_prev_mps: T,
    /// The error of the trial before the last (DP5's convergence estimate).
    pub err_before_mps: T,
    pub energy_initial_j: T,
    pub cr: Criteria<T>,
    /// This integration is the last of the speed solve (the occupant is on, the summary kept).
    pub final_run: bool,
    // --- the adaptive solver's memory ------------------------------------------------------
    /// The controller's proposed step, in ticks (before clipping to events).
    pub h_ticks: T,
    /// The last accepted step's error norm (PI control).
    pub err_prev: T,
    /// f(y) at the current point, valid while `fsal` (first same as last).
    pub k1: State<T>,
    pub fsal: bool,
    /// At a new point: controllers still to sample, k1 and the observation still to take.
    pub fresh: bool,
    /// A state event located inside a trial step: the step is re-taken to end at `land_tick`,
    /// the last tick before it, then one short step to `cross_tick`, the first after it (0:
    /// none).
    pub land_tick: u32,
    pub cross_tick: u32,
    /// The last tick whose state was observed (each point once).
    pub observed_tick: u32,
}

/// Receives the state at output ticks of the final pre-crash iteration and the crash.
pub trait Recorder<T> {
    fn record(&mut self, t_s: T, y: &State<T>, aux: &Aux<T>);
    /// Whether it keeps anything: the adaptive solver evaluates the dense output at output
    /// ticks only for a recorder that does.
    fn wants(&self) -> bool {
        true
    }
}

/// Records nothing.
pub struct NoRecord;
impl<T> Recorder<T> for NoRecord {
    #[inline(always)]
    fn record(&mut self, _t_s: T, _y: &State<T>, _aux: &Aux<T>) {}
    fn wants(&self) -> bool {
        false
    }
}

/// Pre-crash integrations: a braking car needs the initial-speed solve, a rolling one keeps its
/// speed exactly (no longitudinal force before contact).
pub fn solve_iterations(p: &Params) -> u32 {
    select(1, p.v0_iterations.max(1), p.abs_on != 0)
}

/// Time of a tick, counted from contact in whole ticks: exactly 0 at contact in any float type
/// (t0 + tick · dt is not, and the sign of t decides which history rows precede contact).
#[inline]
pub fn time_at<T: Real>(p: &Params, tick: u32) -> T {
    (T::of_u32(tick) - T::of_u32(p.precrash_ticks)) * c::<T>(p.tick_s)
}

pub fn sim_new<T: Real>(p: &Params) -> Sim<T> {
    let braking = -c::<T>(p.t0_s) * c::<T>(p.v0_guess_decel_mps2);
    let v0 = c::<T>(p.impact_speed_mps) + select(T::zero(), braking, p.abs_on != 0);
    let mut sim = Sim {
        y: State::zeros(),
        d: Discrete::new(),
        out: bytemuck::Zeroable::zeroed(),
        tick: 0,
        phase: PHASE_PRECRASH,
        iteration: 0,
        v0_mps: v0,
        v0_prev_mps: v0,
        err_prev_mps: T::zero(),
        err_before_mps: T::zero(),
        energy_initial_j: T::zero(),
        cr: Criteria::new(),
        final_run: false,
        h_ticks: T::zero(),
        err_prev: T::zero(),
        k1: State::zeros(),
        fsal: false,
        fresh: true,
        land_tick: 0,
        cross_tick: 0,
        observed_tick: u32::MAX,
    };
    precrash_start(&mut sim, p);
    sim
}

/// (Re)start the pre-crash phase at t0 with speed `sim.v0_mps`, the body at rest in pitch and
/// heave, wheels rolling without slip.
fn precrash_start<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let (steps, rejected, evals) = (sim.out.steps, sim.out.steps_rejected, sim.out.rhs_evals);
    sim.y = State::zeros();
    sim.y[VX] = sim.v0_mps;
    let spinning = p.abs_on != 0 && p.abs_model == ABS_MODEL_SLIP;
    let omega = select(T::zero(), sim.v0_mps / c::<T>(p.wheel_radius_m), spinning);
    sim.y[WF] = omega;
    sim.y[WR] = omega;
    sim.d = Discrete::new();
    sim.final_run = final_run_next(sim, p);
    sim.d.occupant_on = is_final_iteration(sim, p);
    sim.cr = Criteria::new();
    sim.out = bytemuck::Zeroable::zeroed();
    sim.out.steps = steps;
    sim.out.steps_rejected = rejected;
    sim.out.rhs_evals = evals;
    sim.out.t_zero_velocity_s = NEVER_S;
    sim.out.t_rails_off_s = NEVER_S;
    sim.out.bumper_bottom_time_s = NEVER_S;
    sim.out.t_front_wheels_barrier_s = NEVER_S;
    sim.out.v0_mps = sim.v0_mps.to_f32();
    sim.energy_initial_j = kinetic_energy(p, &sim.d, &sim.y);
    sim.tick = 0;
    sim.phase = PHASE_PRECRASH;
    adaptive_restart(sim, p);
}

/// A new integration (or contact, where the rails load at once): the first step is
/// `dt_initial_s`, no PI memory, no k1.
fn adaptive_restart<T: Real>(sim: &mut Sim<T>, p: &Params) {
    sim.h_ticks = T::of_u32(p.dt_initial_ticks);
    sim.err_prev = c(ERR_FLOOR as f32);
    sim.fsal = false;
    sim.fresh = true;
    sim.land_tick = 0;
    sim.cross_tick = 0;
    sim.observed_tick = u32::MAX;
}

/// Whether the integration about to start is the speed solve's last. RK4: the fixed count.
/// DP5: a rolling car needs one; a braking one runs vehicle-only trials until the secant's
/// next error, estimated as |e_k|² / |e_(k−1)| (what both a linear and a superlinear
/// convergence give; on the paper cases it overestimates 10–100×), is within the tolerance, at
/// most `v0_iterations` in all; a final run that misses the tolerance after all is followed by
/// another (see `precrash_end`).
fn final_run_next<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    let fixed = sim.iteration + 1 >= solve_iterations(p);
    if p.method == METHOD_RK4 {
        return fixed;
    }
    let predicted = sim.err_prev_mps * sim.err_prev_mps / abs(sim.err_before_mps);
    let close = sim.iteration >= 2 && predicted <= c::<T>(p.v0_tolerance_mps);
    fixed || close || sim.final_run
}

/// End of a pre-crash integration at t = 0: next secant guess, or contact.
fn precrash_end<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let err = sim.y[VX] - c::<T>(p.impact_speed_mps);
    sim.iteration += 1;
    let again = if p.method == METHOD_RK4 {
        sim.iteration < solve_iterations(p)
    } else {
        // A trial always leads on; a final run that missed the tolerance is run again (with
        // the occupant), while the iteration cap allows.
        let missed = abs(err) > c(p.v0_tolerance_mps) && sim.iteration < p.v0_iterations.max(1);
        !sim.final_run || missed
    };
    if again {
        // ẋ(0) depends on v0 with a slope near 1: a first fixed-point step, then secant.
        let denom = err - sim.err_prev_mps;
        let secant = sim.v0_mps - err * (sim.v0_mps - sim.v0_prev_mps) / denom;
        let use_secant = sim.iteration > 1 && denom != T::zero();
        let next = select(sim.v0_mps - err, secant, use_secant);
        sim.v0_prev_mps = sim.v0_mps;
        sim.err_before_mps = sim.err_prev_mps;
        sim.err_prev_mps = err;
        sim.v0_mps = next;
        precrash_start(sim, p);
        return;
    }
    sim.out.v0_error_mps = abs(err).to_f32();
    if abs(err) > c(p.v0_tolerance_mps) {
        sim.out.status |= STATUS_V0_NOT_CONVERGED;
    }
    impact_start(sim, p);
}

/// t = 0: the front touches the barrier; x is measured from here; with the EB the lower cross
/// member is released at the body's speed.
fn impact_start<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let vx = sim.y[VX];
    sim.out.precrash_travel_m = sim.y[X].to_f32();
    sim.d.crash = true;
    sim.y[X] = T::zero();
    sim.y[XCL] = T::zero();
    let eb = p.eb_on != 0;
    sim.y[VCL] = select(T::zero(), vx, eb);
    let released = c::<T>(0.5) * c::<T>(p.cross_member_mass_kg) * vx * vx;
    sim.d.energy_released_j = select(T::zero(), released, eb);
    sim.out.impact_speed_mps = vx.to_f32();
    sim.out.pitch_at_impact_rad = sim.y[TH].to_f32();
    sim.out.energy_impact_j = kinetic_energy(p, &sim.d, &sim.y).to_f32();
    sim.phase = PHASE_CRASH;
    adaptive_restart(sim, p);
}

/// Sampled controllers (ABS, UPC): evaluated between steps, outputs held until the next sample.
fn controllers_sample<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let y = &sim.y;
    let d = &mut sim.d;
    if p.abs_on != 0 && p.abs_model == ABS_MODEL_SLIP {
        let (fsf, fsr) = suspension_forces(p, y[Z], y[VZ], sincos(y[TH]), y[OM], y[UF], y[UR]);
        if axle_regime(p, d, true) == AXLE_WHEEL {
            let nf = c::<T>(p.static_load_front_n) - fsf;
            d.abs_front = abs_sample(
                p,
                d.abs_front,
                y[VX],
                y[WF],
                nf,
                c(p.brake_torque_max_front_nm),
            );
        }
        if axle_regime(p, d, false) == AXLE_WHEEL {
            let nr = c::<T>(p.static_load_rear_n) - fsr;
            d.abs_rear = abs_sample(
                p,
                d.abs_rear,
                y[VX],
                y[WR],
                nr,
                c(p.brake_torque_max_rear_nm),
            );
        }
    }
    if p.upc_on != 0 {
        let (uf, ur) = upc_sample(p, y[Z], y[TH], y[OM]);
        d.upc_demand_front_n = uf;
        d.upc_demand_rear_n = ur;
    }
}

/// The last three stages of a classical RK4 step of length h, given the first, k1, whose
/// observables the caller has already used: observing costs no extra right-hand-side call.
#[inline]
pub fn rk4_rest<T: Real>(
    p: &Params,
    d: &Discrete<T>,
    y: &State<T>,
    k1: &State<T>,
    h: T,
) -> State<T> {
    let half = h * c(0.5);
    let (k2, _) = scenario_rhs(p, d, &(y + k1 * half));
    let (k3, _) = scenario_rhs(p, d, &(y + k2 * half));
    let (k4, _) = scenario_rhs(p, d, &(y + k3 * h));
    y + (k1 + (k2 + k3) * c::<T>(2.0) + k4) * (h / c(6.0))
}

fn step_ticks<T: Real>(sim: &Sim<T>, p: &Params) -> u32 {
    let n = match sim.phase {
        PHASE_PRECRASH => p.pre_step_ticks,
        PHASE_CRASH => 1,
        _ => p.post_step_ticks,
    };
    n.min(p.total_ticks - sim.tick)
}

fn is_final_iteration<T: Real>(sim: &Sim<T>, _p: &Params) -> bool {
    sim.final_run
}

/// Fold the state y at `tick` into the summary (final iteration only): at the start of every
/// RK4 step; at every adaptive step point and, through the dense output, every grid tick.
fn observe<T: Real, R: Recorder<T>>(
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
        let decel_g = aux.decel_mps2 / c::<T>(p.gravity_unit_mps2);
        asi_sample(p, &mut sim.cr, decel_g);
        if in_occupant_window(sim, p, tick) {
            hic_sample(
                p,
                &mut sim.cr,
                aux.occ.head_acc_mps2 / c::<T>(p.gravity_unit_mps2),
            );
            clip_sample(
                p,
                &mut sim.cr,
                aux.occ.chest_acc_mps2 / c::<T>(p.gravity_unit_mps2),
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
fn observe_peaks<T: Real>(sim: &mut Sim<T>, p: &Params, tick: u32, y: &State<T>, aux: &Aux<T>) {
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
fn in_occupant_window<T: Real>(sim: &Sim<T>, p: &Params, tick: u32) -> bool {
    sim.d.crash && tick <= p.occupant_window_end_tick
}

/// Occupant peaks: kinematics over the occupant window, staying in the seat over the run.
fn observe_occupant<T: Real>(sim: &mut Sim<T>, p: &Params, tick: u32, y: &State<T>, aux: &Aux<T>) {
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

/// Discrete updates at the end of a step (state `sim.y` at tick `sim.tick`).
fn after_step<T: Real>(sim: &mut Sim<T>, p: &Params, t_before: T, vx_before: T) {
    let t = time_at::<T>(p, sim.tick);
    let y = &mut sim.y;
    let d = &mut sim.d;
    let o = &mut sim.out;
    if d.crash {
        if !d.stopped && y[VX] <= T::zero() {
            d.stopped = true;
            d.stop_tick = sim.tick;
            let frac = vx_before / (vx_before - y[VX]);
            o.t_zero_velocity_s = (t_before + (t - t_before) * frac).to_f32();
        }
        let pitch = sincos(y[TH]);
        let du = upper_rail_deflection(p, y[X], pitch, upper_rail_gap(p));
        let dl = lower_rail_deflection(p, y[X], y[XCL], pitch);
        d.max_defl_upper_m = max(d.max_defl_upper_m, du);
        d.max_defl_lower_m = max(d.max_defl_lower_m, dl);
        if d.rails_on && d.stopped {
            let unloaded = upper_rail_force(p, du, d.max_defl_upper_m) <= T::zero()
                && lower_rail_force(p, dl, d.max_defl_lower_m) <= T::zero();
            if sim.tick - d.stop_tick >= p.rebound_ticks || unloaded {
                d.rails_on = false;
                d.rails_off_tick = sim.tick;
                o.rails_switched_off = 1;
                o.t_rails_off_s = t.to_f32();
            }
        }
        if p.eb_on != 0 && !d.bottomed && y[XCL] >= c(p.bumper_stroke_m) {
            // Plastic stop of the cross member on the bottomed cylinders.
            d.bottomed = true;
            d.energy_bottoming_j += c::<T>(0.5) * c::<T>(p.cross_member_mass_kg) * y[VCL] * y[VCL];
            y[XCL] = c(p.bumper_stroke_m);
            y[VCL] = T::zero();
            o.bumper_bottomed = 1;
            o.bumper_bottom_time_s = t.to_f32();
            o.bumper_bottom_speed_mps = y[VX].to_f32();
        }
        let reach = c::<T>(p.wheel_reach_m) + select(T::zero(), c(p.bumper_stroke_m), p.eb_on != 0);
        if !d.front_at_barrier && y[X] >= reach {
            // Front wheels crushed against the barrier: their spin is lost, no more tyre force.
            d.front_at_barrier = true;
            let lost = c::<T>(0.5) * c::<T>(p.wheel_inertia_kgm2) * y[WF] * y[WF];
            y[E_TYRE_F] += lost;
            y[WF] = T::zero();
            y[TBF] = T::zero();
            o.front_wheels_reached_barrier = 1;
            o.t_front_wheels_barrier_s = t.to_f32();
        }
    }
    if p.abs_on != 0 && abs(y[VX]) < c(p.low_speed_mps) {
        // Below the ABS's working speed the braked wheels lock and slide.
        let half_j = c::<T>(0.5) * c::<T>(p.wheel_inertia_kgm2);
        if !d.locked_front {
            d.locked_front = true;
            let lost = half_j * y[WF] * y[WF];
            y[E_TYRE_F] += lost;
            y[WF] = T::zero();
            y[TBF] = T::zero();
        }
        if !d.locked_rear {
            d.locked_rear = true;
            let lost = half_j * y[WR] * y[WR];
            y[E_TYRE_R] += lost;
            y[WR] = T::zero();
            y[TBR] = T::zero();
        }
    }
    // The occupant window is integrated at the fine step too: the head's rebound whip off the
    // seat back (its BrIC peak, ~0.2 s) comes after the rails switch off, and at the coarse
    // step it moved BrIC by 0.2 % in f64 and amplified f32 rounding to 0.4 %.
    if sim.phase == PHASE_CRASH
        && !d.rails_on
        && sim.tick - d.rails_off_tick >= p.fine_hold_ticks
        && sim.tick >= p.occupant_window_end_tick
        && sim.tick.is_multiple_of(p.post_step_ticks)
    {
        sim.phase = PHASE_POST;
    }
}

/// The controllers do something at their next sample: the ABS on an axle that still rolls on
/// its wheel model, or the UPC. Only then are their sample instants landed on.
fn controllers_active<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    let abs_wheel = p.abs_on != 0
        && p.abs_model == ABS_MODEL_SLIP
        && (axle_regime(p, &sim.d, true) == AXLE_WHEEL
            || axle_regime(p, &sim.d, false) == AXLE_WHEEL);
    abs_wheel || p.upc_on != 0
}

/// The next multiple of `period` after `tick`.
#[inline]
fn next_multiple(tick: u32, period: u32) -> u32 {
    (tick / period + 1) * period
}

/// The first tick after the current one that a step must end on: the end of the phase, the
/// next controller sample (while they act), the end of the occupant window, the rails'
/// rebound timer.
fn next_time_event<T: Real>(sim: &Sim<T>, p: &Params) -> u32 {
    let tick = sim.tick;
    let mut next = select(p.total_ticks, p.precrash_ticks, sim.phase == PHASE_PRECRASH);
    if controllers_active(sim, p) {
        next = next.min(next_multiple(tick, p.controller_ticks));
    }
    if sim.d.crash && tick < p.occupant_window_end_tick {
        next = next.min(p.occupant_window_end_tick);
    }
    let timer = sim.d.stop_tick + p.rebound_ticks;
    if sim.d.crash && sim.d.rails_on && sim.d.stopped && timer > tick {
        next = next.min(timer);
    }
    next
}

/// The next tick after `tick` the summary samples: the criteria grid, and the output grid for
/// a recorder that keeps it.
#[inline]
fn next_grid_tick(tick: u32, p: &Params, record: bool) -> u32 {
    let criteria = next_multiple(tick, p.criteria_ticks);
    select(
        criteria,
        criteria.min(next_multiple(tick, p.output_ticks)),
        record,
    )
}

/// The state events as g(y) that turns ≥ 0 inside a trial step: those that change the discrete
/// state at a step's end (bumper bottoming, front wheels at the barrier, wheels locking below
/// the ABS's speed) and the located kinks and jumps of the right-hand side (the rails, lift-off,
/// the occupant's contacts), each armed by the step's start `at`. The largest one (≥ 0 once any
/// has happened).
fn state_event<T: Real>(sim: &Sim<T>, p: &Params, at: &EventStart<T>, y: &State<T>) -> T {
    let d = &sim.d;
    let never = c::<T>(-1.0);
    let bottom = select(
        never,
        y[XCL] - c::<T>(p.bumper_stroke_m),
        d.crash && p.eb_on != 0 && !d.bottomed,
    );
    let reach = c::<T>(p.wheel_reach_m) + select(T::zero(), c(p.bumper_stroke_m), p.eb_on != 0);
    let wheels = select(never, y[X] - reach, d.crash && !d.front_at_barrier);
    let lock = select(
        never,
        c::<T>(p.low_speed_mps) - abs(y[VX]),
        p.abs_on != 0 && !(d.locked_front && d.locked_rear),
    );
    let pitch = sincos(y[TH]);
    // The rails' events can happen only in the crash with the rails on (each is armed by `at`,
    // false otherwise): before contact they are not evaluated at all.
    let rails = if d.crash && d.rails_on {
        rail_events(p, d, at, y, pitch)
    } else {
        [never; 6]
    };
    let [turn_u, turn_l, kink_u, kink_l, unload, onset] = rails;
    let mut g = max(max(bottom, max(wheels, lock)), max(turn_u, turn_l));
    g = max(g, max(max(kink_u, kink_l), max(unload, onset)));
    // An axle lifting off or landing: its suspension force's cap starts or stops acting.
    let m0 = at.lift;
    let m = lift_margins(p, y[Z], y[VZ], pitch, y[OM], y[UF], y[UR]);
    let lift = |now: T, then: T| {
        select(
            select(now, -now, then > T::zero()),
            never,
            then == T::zero(),
        )
    };
    g = max(g, max(lift(m.0, m0.0), lift(m.1, m0.1)));
    if d.occupant_on {
        // Occupant contacts that engage: those open at the current point (a contact at
        // exactly 0, as the seat at t0, starts closed: no damper jump there).
        let open = at.contacts;
        let q = Vector3::new(y[XI], y[TH2], y[TH3]);
        let pen = contact_penetrations(p, y[TH], &q, d.crash);
        for i in 0..CONTACTS {
            g = max(g, select(never, pen[i], open[i] < T::zero()));
        }
    }
    g
}

/// The rails' state events at y (see `state_event`), pitch = sincos(θ): turning, kink (upper,
/// lower), unloading after the stop, first contact.
fn rail_events<T: Real>(
    p: &Params,
    d: &Discrete<T>,
    at: &EventStart<T>,
    y: &State<T>,
    pitch: SinCos<T>,
) -> [T; 6] {
    let never = c::<T>(-1.0);
    // A rail on its loading curve that turns back: its deflection memory must take the peak,
    // or the stages after it would still load it (the unloading line is 40x stiffer).
    let (loading_u, loading_l) = at.loading;
    let (rate_u, rate_l) = rail_rates(p, d, y, pitch);
    let turn_u = select(never, -rate_u, loading_u);
    let turn_l = select(never, -rate_l, loading_l);
    // A rail on its loading curve reaching its next breakpoint: the force's slope changes there
    // (the deceleration's peaks sit on these kinks).
    let (du, dl) = rail_deflections(p, y, pitch);
    let (next_u, next_l) = at.next_breakpoints;
    let kink_u = select(never, du - next_u, loading_u && next_u.is_finite());
    let kink_l = select(never, dl - next_l, loading_l && next_l.is_finite());
    // A rail that first touches: its force jumps to the curve's initial crush force.
    let (open_u, open_l) = at.open;
    let onset = max(select(never, du, open_u), select(never, dl, open_l));
    // Both rails unloaded after the stop: they switch off there.
    let force = max(
        upper_rail_force(p, du, d.max_defl_upper_m),
        lower_rail_force(p, dl, d.max_defl_lower_m),
    );
    let unload = select(never, -force, at.loaded_after_stop);
    [turn_u, turn_l, kink_u, kink_l, unload, onset]
}

/// What the state events need of the current point (the start of the trial step), taken once
/// per attempt rather than in each of the bisection's evaluations.
struct EventStart<T> {
    loading: (bool, bool),
    next_breakpoints: (T, T),
    open: (bool, bool),
    loaded_after_stop: bool,
    lift: (T, T),
    /// The occupant's contact penetrations (with the occupant on).
    contacts: [T; CONTACTS],
}

fn event_start<T: Real>(sim: &Sim<T>, p: &Params) -> EventStart<T> {
    let y0 = &sim.y;
    let pitch = sincos(y0[TH]);
    let contacts = if sim.d.occupant_on {
        let q0 = Vector3::new(y0[XI], y0[TH2], y0[TH3]);
        contact_penetrations(p, y0[TH], &q0, sim.d.crash)
    } else {
        [T::zero(); CONTACTS]
    };
    // The rails' arming, only where their events can happen (as in `state_event`).
    let (loading, next_breakpoints, open, loaded_after_stop) = if sim.d.crash && sim.d.rails_on {
        let defl = rail_deflections(p, y0, pitch);
        (
            rails_loading(sim, p, defl, pitch),
            next_breakpoints(p, defl),
            rails_open(defl),
            rails_loaded_after_stop(sim, p, defl),
        )
    } else {
        let inf = T::one() / T::zero();
        ((false, false), (inf, inf), (false, false), false)
    };
    EventStart {
        loading,
        next_breakpoints,
        open,
        loaded_after_stop,
        lift: lift_margins(p, y0[Z], y0[VZ], pitch, y0[OM], y0[UF], y0[UR]),
        contacts,
    }
}

/// Whether each rail (deflections `defl` at the current point, in the crash with the rails on)
/// is being crushed on its loading curve (deflection at its maximum and growing).
fn rails_loading<T: Real>(
    sim: &Sim<T>,
    p: &Params,
    defl: (T, T),
    pitch: SinCos<T>,
) -> (bool, bool) {
    let d = &sim.d;
    let (du, dl) = defl;
    let (rate_u, rate_l) = rail_rates(p, d, &sim.y, pitch);
    (
        du > T::zero() && du >= d.max_defl_upper_m && rate_u > T::zero(),
        dl > T::zero() && dl >= d.max_defl_lower_m && rate_l > T::zero(),
    )
}

/// The next breakpoint of each rail's loading curve above its deflection `defl` (infinite past
/// the last).
fn next_breakpoints<T: Real>(p: &Params, defl: (T, T)) -> (T, T) {
    let (du, dl) = defl;
    let above = |defl: &[f32; CURVE_POINTS], d: T| {
        let mut next = T::one() / T::zero();
        for b in defl.iter() {
            let b = c::<T>(*b);
            next = select(next, min(next, b), b > d);
        }
        next
    };
    (
        above(&p.rail_upper_defl_m, du),
        above(&p.rail_lower_defl_m, dl),
    )
}

/// Whether each rail (deflections `defl`, in the crash with the rails on) is still short of
/// the barrier (or the cross member).
fn rails_open<T: Real>(defl: (T, T)) -> (bool, bool) {
    (defl.0 < T::zero(), defl.1 < T::zero())
}

/// After the stop, with the rails still on and either loaded (deflections `defl`).
fn rails_loaded_after_stop<T: Real>(sim: &Sim<T>, p: &Params, defl: (T, T)) -> bool {
    let d = &sim.d;
    if !d.stopped {
        return false;
    }
    let (du, dl) = defl;
    upper_rail_force(p, du, d.max_defl_upper_m) > T::zero()
        || lower_rail_force(p, dl, d.max_defl_lower_m) > T::zero()
}

/// Both rails' deflections at y (the after-contact measure: `x` from contact), pitch =
/// sincos(θ).
fn rail_deflections<T: Real>(p: &Params, y: &State<T>, pitch: SinCos<T>) -> (T, T) {
    (
        upper_rail_deflection(p, y[X], pitch, upper_rail_gap(p)),
        lower_rail_deflection(p, y[X], y[XCL], pitch),
    )
}

/// The rails' deflection rates, d/dt of `upper_rail_deflection` and `lower_rail_deflection`
/// (a = sincos(θ)).
fn rail_rates<T: Real>(p: &Params, d: &Discrete<T>, y: &State<T>, a: SinCos<T>) -> (T, T) {
    let vcl = select(T::zero(), y[VCL], cross_member_free(p, d));
    let lf = c::<T>(p.l_f_m);
    let up = y[VX] + y[OM] * (c::<T>(p.e1_m) * a.c - lf * a.s);
    let low = y[VX] - vcl - y[OM] * (c::<T>(p.e2_m) * a.c + lf * a.s);
    (up, low)
}

/// Bisections of the dense output that locate an event: 2^-12 of the step, finer than the
/// one-tick step the landing rounds to for any step up to 4,096 ticks.
pub const EVENT_BISECTIONS: u32 = 12;

/// The first θ ∈ (0, 1] with g(y(θ)) ≥ 0, bracketed to 2^-EVENT_BISECTIONS as (lo, hi) with
/// g(lo) < 0 ≤ g(hi), given g(y(1)) ≥ 0 > g(y(0)).
fn locate<T: Real, G: Fn(&State<T>) -> T>(dense: &Dense<T>, g: G) -> (T, T) {
    bisect(|theta| g(&dense.at(theta)))
}

/// `locate` of a function of θ.
fn bisect<T: Real, G: Fn(T) -> T>(g: G) -> (T, T) {
    let mut lo = T::zero();
    let mut hi = T::one();
    for _ in 0..EVENT_BISECTIONS {
        let mid = (lo + hi) * c(0.5);
        let crossed = g(mid) >= T::zero();
        hi = select(hi, mid, crossed);
        lo = select(mid, lo, crossed);
    }
    (lo, hi)
}

/// Whether the next attempt takes the Bogacki–Shampine pair: before contact with
/// `precrash_pair = "bs3"`. There, with the controllers acting, their 1 kHz samples cap the
/// steps at 1 ms, where Dormand–Prince's estimate is 1e-7 to 1e-3 of the tolerance: the
/// 3rd-order pair holds it on (mostly) the same steps for half the right-hand sides.
fn uses_bs3<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    sim.phase == PHASE_PRECRASH && p.precrash_pair == PRECRASH_PAIR_BS3
}

/// The trial step of length h from the current point with the pair `uses_bs3` chose. Before
/// contact the occupant rides on the vehicle's steps (it is not in the error norm): the speed
/// solve's trials (no occupant) and its final run then integrate the vehicle alike, and the
/// solve converges in f32 too (with the occupant in the norm, f32's step sequences differed
/// between them and 5 % of the scenarios missed v0's tolerance).
fn trial_step<T: Real>(sim: &Sim<T>, p: &Params, h: T, bs3: bool) -> TrialStep<T, Aux<T>> {
    let d = &sim.d;
    let rhs = |y: &State<T>| scenario_rhs(p, d, y);
    if bs3 {
        return bs3_step(p, &sim.y, &sim.k1, h, d.crash, rhs);
    }
    dp5_step(p, &sim.y, &sim.k1, h, d.crash, rhs)
}

/// One attempted step of the adaptive solver from the current point (Bogacki–Shampine before
/// contact with `precrash_pair = "bs3"`, Dormand–Prince otherwise): accepted (the summary sampled on
/// the grid ticks inside it through the dense output, the events and discrete updates applied
/// at its end) or rejected (error above tolerance, or a state event inside it to land on).
fn adaptive_attempt<T: Real, R: Recorder<T>>(sim: &mut Sim<T>, p: &Params, rec: &mut R) {
    if sim.fresh {
        sim.fresh = false;
        if sim.tick.is_multiple_of(p.controller_ticks) && controllers_active(sim, p) {
            controllers_sample(sim, p);
            // Only the actuator lags see the new held outputs.
            actuator_rates(p, &sim.d, &sim.y, &mut sim.k1);
        }
        if !sim.fsal {
            let (k1, aux) = scenario_rhs(p, &sim.d, &sim.y);
            sim.out.rhs_evals += 1;
            sim.k1 = k1;
            sim.fsal = true;
            let y = sim.y;
            if sim.observed_tick != sim.tick {
                observe(sim, p, sim.tick, &y, &aux, rec);
                sim.observed_tick = sim.tick;
            } else if is_final_iteration(sim, p) {
                observe_peaks(sim, p, sim.tick, &y, &aux);
            }
        }
    }
    let tick = sim.tick;
    let wanted = clamp(sim.h_ticks.floor(), T::one(), T::of_u32(p.dt_max_ticks));
    let wanted_ticks = wanted.to_f64() as u32;
    let mut n = wanted_ticks.min(next_time_event(sim, p) - tick);
    let target = select(sim.cross_tick, sim.land_tick, sim.land_tick > tick);
    if target > tick {
        n = n.min(target - tick);
    }
    let crossing = target > tick && sim.land_tick <= tick && tick + n == sim.cross_tick;
    let clipped = n < wanted_ticks;
    let h = T::of_u32(n) * c::<T>(p.tick_s);
    let bs3 = uses_bs3(sim, p);
    let step = trial_step(sim, p, h, bs3);
    sim.out.rhs_evals += select(DP5_RHS_PER_STEP, BS3_RHS_PER_STEP, bs3);
    let alpha = select(DP5_PI_ALPHA, BS3_PI_ALPHA, bs3);
    let err = step.err;
    // Events first: a step across a jump of the right-hand side (a damper engaging) has a large
    // error however short it is, so shrinking on the error alone would creep up to the jump in
    // dozens of rejections; the dense output places it well enough to step up to it and then
    // across it in one short step.
    let mut crossing_here = crossing;
    let at = event_start(sim, p);
    if !crossing && err.is_finite() && state_event(sim, p, &at, &step.y1) >= T::zero() {
        let (lo, hi) = locate(&step.dense, |y| state_event(sim, p, &at, y));
        let last_before = (lo * T::of_u32(n)).to_f64().floor() as u32;
        let first_after = ((hi * T::of_u32(n)).to_f64().ceil() as u32).clamp(last_before + 1, n);
        if last_before >= 1 || first_after < n {
            sim.out.steps_rejected += 1;
            sim.land_tick = select(0, tick + last_before, last_before >= 1);
            sim.cross_tick = tick + first_after;
            return;
        }
        // This step is itself the short one across the event.
        crossing_here = true;
    }
    // The short step across a located event is taken whatever its estimate (which measures the
    // jump, not the solution); so is a one-tick step, the resolution of time.
    let forced = crossing_here || n == 1;
    let within = err <= T::one();
    if !within && !forced {
        // Too large an error (or a non-finite one): shrink, keep k1.
        sim.out.steps_rejected += 1;
        let shrink = select(pi_shrink(err, alpha), c(0.2), !err.is_finite());
        sim.h_ticks = max(T::of_u32(n) * shrink, T::one());
        return;
    }
    if tick + n >= sim.cross_tick {
        sim.land_tick = 0;
        sim.cross_tick = 0;
    }
    // Accepted: the grid ticks inside the step, through the dense output.
    if is_final_iteration(sim, p) {
        let record = rec.wants();
        let mut g = next_grid_tick(tick, p, record);
        while g < tick + n {
            let theta = T::of_u32(g - tick) / T::of_u32(n);
            if in_occupant_window(sim, p, g) || (record && g.is_multiple_of(p.output_ticks)) {
                let y = step.dense.at(theta);
                let (_, aux) = scenario_rhs(p, &sim.d, &y);
                sim.out.rhs_evals += 1;
                observe(sim, p, g, &y, &aux, rec);
            } else {
                // Outside the occupant window the grid feeds only ASI, whose deceleration is
                // −dẋ/dt: the dense output's derivative, no right-hand side.
                let decel = -step.dense.rate_of(theta, &[VX])[VX] / h;
                asi_sample(p, &mut sim.cr, decel / c::<T>(p.gravity_unit_mps2));
            }
            g = next_grid_tick(g, p, record);
        }
    }
    let t = time_at::<T>(p, tick);
    if is_final_iteration(sim, p) {
        observe_extrema(
            sim,
            p,
            tick + n,
            &step.k7,
            &step.dense,
            t,
            h,
            !crossing_here,
        );
    }
    let vx_before = sim.y[VX];
    let was_stopped = sim.d.stopped;
    sim.y = step.y1;
    sim.tick = tick + n;
    sim.out.steps += 1;
    sim.k1 = step.k7;
    // The end point, observed with the step's discrete state (the contact instant is observed
    // after contact, as the crash's first point).
    if !(sim.phase == PHASE_PRECRASH && sim.tick == p.precrash_ticks) {
        let y = sim.y;
        observe(sim, p, sim.tick, &y, &step.aux7, rec);
        sim.observed_tick = sim.tick;
    }
    // PI control; a step clipped short to an event does not shrink the proposal.
    let grow = pi_grow(err, sim.err_prev, alpha);
    let proposal = T::of_u32(n) * grow;
    sim.h_ticks = select(
        proposal,
        max(proposal, sim.h_ticks),
        clipped && grow >= T::one(),
    );
    sim.err_prev = max(err, c(ERR_FLOOR as f32));
    let before = (sim.y, sim.d);
    after_step(sim, p, t, vx_before);
    if !was_stopped && sim.d.stopped {
        // ẋ = 0 located on the dense output, not by linear interpolation over the step.
        let (_, theta) = locate(&step.dense, |y| -y[VX]);
        sim.out.t_zero_velocity_s = (t + theta * h).to_f32();
        sim.d.stop_tick = tick + ((theta * T::of_u32(n)).to_f64().ceil() as u32).max(1);
    }
    // f(y) at the new point is k7 unless a discrete update changed what the right-hand side
    // sees (the rails' deflection memory does not: at y it gives the same force).
    sim.fsal = rhs_unchanged(&before.1, &sim.d) && state_equal(&before.0, &sim.y);
    sim.fresh = true;
}

/// Extrema of states inside an adaptive step, where their rate changes sign on the dense
/// output (f at both ends tells whether it does): the deformation's maximum and the pitch's
/// extrema (whose times are outputs), and in the occupant window the pelvis travel, the chest
/// and head angles and the head's angular speed. Elsewhere they would be known only to the
/// nearest step or grid point. Accelerations come from the dense output's derivative, only in
/// a `smooth` step: across a located jump (a damper engaging) it means nothing.
#[allow(clippy::too_many_arguments)]
fn observe_extrema<T: Real>(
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
const PEAK_STATES: [usize; 4] = [VX, OM, OM2, OM3];

/// The dense output's derivative (of PEAK_STATES) at PEAK_SAMPLES + 1 even points of a step.
fn peak_samples<T: Real>(dense: &Dense<T>) -> [State<T>; PEAK_SAMPLES as usize + 1] {
    let dt = T::one() / T::of_u32(PEAK_SAMPLES);
    std::array::from_fn(|k| dense.rate_of(T::of_u32(k as u32) * dt, &PEAK_STATES))
}

/// The largest value of f(dy/dθ) over an adaptive step: the dense output's derivative at
/// PEAK_SAMPLES + 1 even points (`peak_samples`), the largest refined by the parabola through
/// it and its neighbours (the step is smooth inside: events end steps). (θ, value).
fn step_peak<T: Real>(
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
    let curve = before - c::<T>(2.0) * best + after;
    if curve >= T::zero() {
        return (theta, best);
    }
    let delta = (before - after) / (c::<T>(2.0) * curve);
    (
        theta + delta * dt,
        best - c::<T>(0.25) * (before - after) * delta,
    )
}

/// `step_peak` of s·dy_i/dθ, its time located by a golden-section search of the samples'
/// bracket around the largest one (the deceleration's time is an output): (θ, value).
fn step_peak_located<T: Real>(
    dense: &Dense<T>,
    samples: &[State<T>; PEAK_SAMPLES as usize + 1],
    i: usize,
    s: T,
) -> (T, T) {
    let f = |th: T| s * dense.rate_of(th, &[i])[i];
    let (theta, best) = step_peak(samples, &|r| s * r[i]);
    let dt = T::one() / T::of_u32(PEAK_SAMPLES);
    let (mut a, mut b) = (max(theta - dt, T::zero()), min(theta + dt, T::one()));
    let g = c::<T>(0.381_966_02);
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

/// The discrete state the right-hand side reads, other than the rails' deflection memory, is
/// the same in a and b.
fn rhs_unchanged<T: Real>(a: &Discrete<T>, b: &Discrete<T>) -> bool {
    a.crash == b.crash
        && a.rails_on == b.rails_on
        && a.bottomed == b.bottomed
        && a.front_at_barrier == b.front_at_barrier
        && a.locked_front == b.locked_front
        && a.locked_rear == b.locked_rear
        && a.occupant_on == b.occupant_on
}

/// End of the run: last observation, energy balance, numerical health.
fn finish<T: Real, R: Recorder<T>>(sim: &mut Sim<T>, p: &Params, rec: &mut R) {
    if sim.observed_tick != sim.tick {
        let (_, aux) = scenario_rhs(p, &sim.d, &sim.y);
        let y = sim.y;
        observe(sim, p, sim.tick, &y, &aux, rec);
    }
    let y = &sim.y;
    let ke = kinetic_energy(p, &sim.d, y);
    let e_in = sim.energy_initial_j + sim.d.energy_released_j;
    let bumper = y[E_BUMPER] + sim.d.energy_bottoming_j;
    let brakes = y[E_TYRE_F] + y[E_TYRE_R];
    let absorbed = y[E_RAIL_U] + y[E_RAIL_L] + bumper + brakes + y[E_SUSP];
    let residual = e_in - ke - absorbed;
    let o = &mut sim.out;
    o.energy_initial_j = sim.energy_initial_j.to_f32();
    o.energy_rail_upper_j = y[E_RAIL_U].to_f32();
    o.energy_rail_lower_j = y[E_RAIL_L].to_f32();
    o.energy_bumper_j = bumper.to_f32();
    o.energy_brakes_j = brakes.to_f32();
    o.energy_suspension_j = y[E_SUSP].to_f32();
    o.energy_active_j = y[E_ACTIVE].to_f32();
    o.energy_kinetic_final_j = ke.to_f32();
    o.energy_residual_j = residual.to_f32();
    o.energy_residual_frac = (abs(residual) / e_in).to_f32();
    o.hic15 = sim.cr.hic15.to_f32();
    o.chest_clip3ms_g = sim.cr.clip_g.to_f32();
    o.asi = sim.cr.asi.to_f32();
    o.bric = o.peak_head_omega_radps / p.bric_omega_crit_radps;
    evaluate_risks(p, o);
    let finite = y.iter().all(|v| v.is_finite()) && residual.is_finite() && o.hic15.is_finite();
    if !finite {
        o.status |= STATUS_NAN;
    } else if o.energy_residual_frac > p.energy_residual_tolerance {
        o.status |= STATUS_ENERGY_RESIDUAL;
    }
    sim.phase = PHASE_DONE;
}

/// Advance by at most `max_steps` steps (RK4 steps, or adaptive attempts: accepted or
/// rejected); true once the scenario is complete. A scenario at the step cap is finished as it
/// stands and flagged.
pub fn sim_advance<T: Real, R: Recorder<T>>(
    sim: &mut Sim<T>,
    p: &Params,
    max_steps: u32,
    rec: &mut R,
) -> bool {
    let mut taken = 0;
    let capped = |sim: &Sim<T>| sim.out.status & STATUS_STEP_CAP != 0;
    while taken < max_steps && sim.phase != PHASE_DONE && sim.tick < p.total_ticks && !capped(sim) {
        if sim.phase == PHASE_PRECRASH && sim.tick == p.precrash_ticks {
            precrash_end(sim, p);
            continue;
        }
        taken += 1;
        if p.method == METHOD_DP5 {
            adaptive_attempt(sim, p, rec);
            if sim.out.steps + sim.out.steps_rejected >= p.max_attempts {
                sim.out.status |= STATUS_STEP_CAP;
                break;
            }
            continue;
        }
        if sim.tick.is_multiple_of(p.controller_ticks) {
            controllers_sample(sim, p);
        }
        let n = step_ticks(sim, p);
        let t = time_at::<T>(p, sim.tick);
        let h = T::of_u32(n) * c::<T>(p.tick_s);
        let (k1, aux) = scenario_rhs(p, &sim.d, &sim.y);
        let y = sim.y;
        observe(sim, p, sim.tick, &y, &aux, rec);
        let y_new = rk4_rest(p, &sim.d, &sim.y, &k1, h);
        let vx_before = sim.y[VX];
        sim.y = y_new;
        sim.tick += n;
        sim.out.steps += 1;
        sim.out.rhs_evals += 4;
        after_step(sim, p, t, vx_before);
    }
    let capped = sim.out.status & STATUS_STEP_CAP != 0;
    if sim.phase != PHASE_DONE && (sim.tick >= p.total_ticks || capped) {
        finish(sim, p, rec);
    }
    sim.phase == PHASE_DONE
}

/// Run one scenario to the end.
pub fn simulate<T: Real, R: Recorder<T>>(p: &Params, rec: &mut R) -> Outputs {
    let mut sim = sim_new::<T>(p);
    while !sim_advance(&mut sim, p, u32::MAX, rec) {}
    sim.out
}
