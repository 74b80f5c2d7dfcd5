//! The schedule: the phases (pre-crash, crash, post), the initial-speed solve over repeated
//! pre-crash integrations, contact, the sampled controllers, and the ticks a step must end on.

use super::abs::abs_sample;
use super::controller::ERR_FLOOR;
use super::criteria::Criteria;
use super::fuzzy::upc_sample;
use super::method::Method;
use super::outputs::*;
use super::params::{Params, ABS_MODEL_SLIP};
use super::real::*;
use super::sim::Sim;
use super::state::*;
use super::suspension::suspension_forces;
use super::vehicle::{axle_regime, kinetic_energy, AXLE_WHEEL};

crate::shared_consts! {
    /// Schedule phases.
    pub PHASES {
        PHASE_PRECRASH = 0,
        PHASE_CRASH = 1,
        PHASE_POST = 2,
        PHASE_DONE = 3,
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
    (T::of_u32(tick) - T::of_u32(p.precrash_ticks)) * to_real::<T>(p.tick_s)
}

pub fn sim_new<T: Real>(p: &Params) -> Sim<T> {
    let braking = -to_real::<T>(p.t0_s) * to_real::<T>(p.v0_guess_decel_mps2);
    let v0 = to_real::<T>(p.impact_speed_mps) + select(T::zero(), braking, p.abs_on != 0);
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
        v0_lo_mps: to_real(p.impact_speed_mps),
        v0_hi_mps: to_real(p.v0_upper_mps),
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
pub fn precrash_start<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let (steps, rejected, evals) = (sim.out.steps, sim.out.steps_rejected, sim.out.rhs_evals);
    sim.y = State::zeros();
    sim.y[VX] = sim.v0_mps;
    let spinning = p.abs_on != 0 && p.abs_model == ABS_MODEL_SLIP;
    let omega = select(
        T::zero(),
        sim.v0_mps / to_real::<T>(p.wheel_radius_m),
        spinning,
    );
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
pub fn adaptive_restart<T: Real>(sim: &mut Sim<T>, p: &Params) {
    sim.h_ticks = T::of_u32(p.dt_initial_ticks);
    sim.err_prev = to_real(ERR_FLOOR as f32);
    sim.fsal = false;
    sim.fresh = true;
    sim.land_tick = 0;
    sim.cross_tick = 0;
    sim.observed_tick = u32::MAX;
}

/// Whether the integration about to start is the speed solve's last. RK4: the fixed count.
/// DP5: a rolling car needs one; a braking one runs vehicle-only trials until the next step's
/// error is predicted within the tolerance, at most `v0_iterations` in all: after the first
/// trial, the Newton step's, |e_1| · `v0_slope_deviation` (the contact speed moves with v0 at
/// a slope within that of `v0_slope`); after more, the secant's, |e_k|² / |e_(k−1)| (what both a
/// linear and a superlinear convergence give; on the paper cases it overestimates 10–100×).
/// A final run that misses the tolerance after all is followed by another (see
/// `precrash_end`).
pub fn final_run_next<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    let fixed = sim.iteration + 1 >= solve_iterations(p);
    if !Method::of(p).adaptive() {
        return fixed;
    }
    let tolerance = to_real::<T>(p.v0_tolerance_mps);
    let fixed_point = abs(sim.err_prev_mps) * to_real::<T>(p.v0_slope_deviation);
    let after_one = sim.iteration == 1 && fixed_point <= tolerance;
    let predicted = sim.err_prev_mps * sim.err_prev_mps / abs(sim.err_before_mps);
    let close = sim.iteration >= 2 && predicted <= tolerance;
    fixed || after_one || close || sim.final_run
}

/// The speed solve's next initial speed after an integration from `sim.v0_mps` that reached
/// the barrier `err` too fast: the bracket narrowed by the sign of `err` (the speed at contact
/// rises with v0), then the secant step (first a Newton step on the slope `v0_slope`: ẋ(0)
/// depends on v0 with a slope just above 1), or the bracket's midpoint where that step leaves
/// the bracket (its ends included). A safeguarded secant: superlinear where the secant
/// behaves, never outside the bracket, so it converges on any continuous speed curve.
pub fn v0_next<T: Real>(sim: &mut Sim<T>, p: &Params, err: T) -> T {
    let below = err < T::zero();
    sim.v0_lo_mps = select(sim.v0_lo_mps, max(sim.v0_lo_mps, sim.v0_mps), below);
    sim.v0_hi_mps = select(min(sim.v0_hi_mps, sim.v0_mps), sim.v0_hi_mps, below);
    let denom = err - sim.err_prev_mps;
    let secant = sim.v0_mps - err * (sim.v0_mps - sim.v0_prev_mps) / denom;
    let use_secant = sim.iteration > 1 && denom != T::zero();
    let newton = sim.v0_mps - err / to_real::<T>(p.v0_slope);
    let step = select(newton, secant, use_secant);
    // Closed: a secant step that has converged to within rounding lands on the end it came
    // from (in f32 often), and must not be sent to the midpoint.
    let inside = step >= sim.v0_lo_mps && step <= sim.v0_hi_mps;
    let mid = (sim.v0_lo_mps + sim.v0_hi_mps) * to_real::<T>(0.5);
    select(mid, step, inside)
}

/// End of a pre-crash integration at t = 0: the next initial speed (`v0_next`), or contact.
pub fn precrash_end<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let err = sim.y[VX] - to_real::<T>(p.impact_speed_mps);
    sim.iteration += 1;
    let again = if !Method::of(p).adaptive() {
        sim.iteration < solve_iterations(p)
    } else {
        // A trial always leads on; a final run that missed the tolerance is run again (with
        // the occupant), while the iteration cap allows.
        let missed =
            abs(err) > to_real(p.v0_tolerance_mps) && sim.iteration < p.v0_max_iterations.max(1);
        !sim.final_run || missed
    };
    if again {
        let next = v0_next(sim, p, err);
        sim.v0_prev_mps = sim.v0_mps;
        sim.err_before_mps = sim.err_prev_mps;
        sim.err_prev_mps = err;
        sim.v0_mps = next;
        precrash_start(sim, p);
        return;
    }
    sim.out.v0_error_mps = abs(err).to_f32();
    if abs(err) > to_real(p.v0_tolerance_mps) {
        sim.out.status |= STATUS_V0_NOT_CONVERGED;
    }
    impact_start(sim, p);
}

/// t = 0: the front touches the barrier; x is measured from here; with the EB the lower cross
/// member is released at the body's speed.
pub fn impact_start<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let vx = sim.y[VX];
    sim.out.precrash_travel_m = sim.y[X].to_f32();
    sim.d.crash = true;
    sim.y[X] = T::zero();
    sim.y[XCL] = T::zero();
    let eb = p.eb_on != 0;
    sim.y[VCL] = select(T::zero(), vx, eb);
    let released = to_real::<T>(0.5) * to_real::<T>(p.cross_member_mass_kg) * vx * vx;
    sim.d.energy_released_j = select(T::zero(), released, eb);
    sim.out.impact_speed_mps = vx.to_f32();
    sim.out.pitch_at_impact_rad = sim.y[TH].to_f32();
    sim.out.energy_impact_j = kinetic_energy(p, &sim.d, &sim.y).to_f32();
    sim.phase = PHASE_CRASH;
    adaptive_restart(sim, p);
}

/// Sampled controllers (ABS, UPC): evaluated between steps, outputs held until the next sample.
pub fn controllers_sample<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let y = &sim.y;
    let d = &mut sim.d;
    if p.abs_on != 0 && p.abs_model == ABS_MODEL_SLIP {
        let (fsf, fsr) = suspension_forces(p, y[Z], y[VZ], sincos(y[TH]), y[OM], y[UF], y[UR]);
        if axle_regime(p, d, true) == AXLE_WHEEL {
            let nf = to_real::<T>(p.static_load_front_n) - fsf;
            d.abs_front = abs_sample(
                p,
                d.abs_front,
                y[VX],
                y[WF],
                nf,
                to_real(p.brake_torque_max_front_nm),
            );
        }
        if axle_regime(p, d, false) == AXLE_WHEEL {
            let nr = to_real::<T>(p.static_load_rear_n) - fsr;
            d.abs_rear = abs_sample(
                p,
                d.abs_rear,
                y[VX],
                y[WR],
                nr,
                to_real(p.brake_torque_max_rear_nm),
            );
        }
    }
    if p.upc_on != 0 {
        let (uf, ur) = upc_sample(p, y[Z], y[TH], y[OM]);
        d.upc_demand_front_n = uf;
        d.upc_demand_rear_n = ur;
    }
}

pub fn step_ticks<T: Real>(sim: &Sim<T>, p: &Params) -> u32 {
    let n = match sim.phase {
        PHASE_PRECRASH => p.pre_step_ticks,
        PHASE_CRASH => 1,
        _ => p.post_step_ticks,
    };
    n.min(p.total_ticks - sim.tick)
}

pub fn is_final_iteration<T: Real>(sim: &Sim<T>, _p: &Params) -> bool {
    sim.final_run
}

/// The controllers do something at their next sample: the ABS on an axle that still rolls on
/// its wheel model, or the UPC. Only then are their sample instants landed on.
pub fn controllers_active<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    let abs_wheel = p.abs_on != 0
        && p.abs_model == ABS_MODEL_SLIP
        && (axle_regime(p, &sim.d, true) == AXLE_WHEEL
            || axle_regime(p, &sim.d, false) == AXLE_WHEEL);
    abs_wheel || p.upc_on != 0
}

/// The next multiple of `period` after `tick`.
#[inline]
pub fn next_multiple(tick: u32, period: u32) -> u32 {
    (tick / period + 1) * period
}

/// The first tick after the current one that a step must end on: the end of the phase, the
/// next controller sample (while they act), the end of the occupant window, the rails'
/// rebound timer.
pub fn next_time_event<T: Real>(sim: &Sim<T>, p: &Params) -> u32 {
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
pub fn next_grid_tick(tick: u32, p: &Params, record: bool) -> u32 {
    let criteria = next_multiple(tick, p.criteria_ticks);
    select(
        criteria,
        criteria.min(next_multiple(tick, p.output_ticks)),
        record,
    )
}
