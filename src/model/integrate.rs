//! The scenario integrator's loop: fixed-step RK4 over the step schedule of MODEL.md section 4,
//! or the adaptive solver's attempts (the Dormand–Prince 5(4) pair, `dopri`, or Bogacki–Shampine
//! 3(2) before contact, `bs3`, under the step-size `controller`), with the schedule's phases
//! (`schedule`), the events (`events`) and the observers (`observe`) as parts of their own.
//!
//! It is a resumable state machine (`Sim` + `sim_advance(max_steps)`): the GPU runs the same
//! machine in bounded dispatches with `Sim` kept in a buffer, the CPU runs it to the end.

use super::bs3::{bs3_step, BS3_PI_ALPHA, BS3_RHS_PER_STEP};
use super::controller::*;
use super::criteria::asi_sample;
use super::dopri::{dp5_step, TrialStep, DP5_PI_ALPHA, DP5_RHS_PER_STEP};
use super::events::*;
use super::method::{Method, Pair};
use super::observe::*;
use super::outputs::*;
use super::params::Params;
use super::real::*;
use super::risk::evaluate_risks;
use super::rk4::rk4_rest;
use super::scenario::scenario_rhs;
use super::schedule::*;
use super::sim::{Recorder, Sim};
use super::state::*;
use super::vehicle::{actuator_rates, kinetic_energy};

pub use super::sim::NoRecord;

/// One step of the fixed RK4 schedule: the controllers sampled on their ticks, the state
/// observed at the step's start (k1's observables), the step, the discrete updates at its end.
fn rk4_attempt<T: Real, R: Recorder<T>>(sim: &mut Sim<T>, p: &Params, rec: &mut R) {
    if sim.tick.is_multiple_of(p.controller_ticks) {
        controllers_sample(sim, p);
    }
    let n = step_ticks(sim, p);
    let t = time_at::<T>(p, sim.tick);
    let h = T::of_u32(n) * to_real::<T>(p.tick_s);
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

/// Whether the next attempt takes the Bogacki–Shampine pair: before contact with
/// `precrash_pair = "bs3"`. There, with the controllers acting, their 1 kHz samples cap the
/// steps at 1 ms, where Dormand–Prince's estimate is 1e-7 to 1e-3 of the tolerance: the
/// 3rd-order pair holds it on (mostly) the same steps for half the right-hand sides.
fn uses_bs3<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    sim.phase == PHASE_PRECRASH && Method::of(p).pairs().0 == Pair::Bs3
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
    let wanted_ticks = wanted_ticks(p, sim.h_ticks);
    let mut n = wanted_ticks.min(next_time_event(sim, p) - tick);
    let target = select(sim.cross_tick, sim.land_tick, sim.land_tick > tick);
    if target > tick {
        n = n.min(target - tick);
    }
    let crossing = target > tick && sim.land_tick <= tick && tick + n == sim.cross_tick;
    let clipped = n < wanted_ticks;
    let h = T::of_u32(n) * to_real::<T>(p.tick_s);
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
    let forced = forced_accept(crossing_here, n);
    let within = err <= T::one();
    if !within && !forced {
        // Too large an error (or a non-finite one): shrink, keep k1.
        sim.out.steps_rejected += 1;
        sim.h_ticks = rejected_ticks(n, err, alpha);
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
                asi_sample(p, &mut sim.cr, decel / to_real::<T>(p.gravity_unit_mps2));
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
    sim.h_ticks = accepted_ticks(n, err, sim.err_prev, sim.h_ticks, clipped, alpha);
    sim.err_prev = err_memory(err);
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
        if Method::of(p).adaptive() {
            adaptive_attempt(sim, p, rec);
            if sim.out.steps + sim.out.steps_rejected >= p.max_attempts {
                sim.out.status |= STATUS_STEP_CAP;
                break;
            }
            continue;
        }
        rk4_attempt(sim, p, rec);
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
