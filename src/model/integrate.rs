//! The scenario integrator: fixed-step RK4 over the step schedule of MODEL.md section 4, the
//! initial-speed solve, the discrete updates between steps and the on-the-fly summary.
//!
//! It is a resumable state machine (`Sim` + `sim_advance(max_steps)`): the GPU runs the same
//! machine in bounded dispatches with `Sim` kept in a buffer, the CPU runs it to the end.

use super::abs::abs_sample;
use super::criteria::{asi_sample, clip_sample, hic_sample, Criteria};
use super::fuzzy::upc_sample;
use super::outputs::*;
use super::params::{Params, ABS_MODEL_SLIP};
use super::rails::*;
use super::real::*;
use super::risk::evaluate_risks;
use super::scenario::scenario_rhs;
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
    pub energy_initial_j: T,
    pub cr: Criteria<T>,
}

/// Receives the state at output ticks of the final pre-crash iteration and the crash.
pub trait Recorder<T> {
    fn record(&mut self, t_s: T, y: &State<T>, aux: &Aux<T>);
}

/// Records nothing.
pub struct NoRecord;
impl<T> Recorder<T> for NoRecord {
    #[inline(always)]
    fn record(&mut self, _t_s: T, _y: &State<T>, _aux: &Aux<T>) {}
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
        energy_initial_j: T::zero(),
        cr: Criteria::new(),
    };
    precrash_start(&mut sim, p);
    sim
}

/// (Re)start the pre-crash phase at t0 with speed `sim.v0_mps`, the body at rest in pitch and
/// heave, wheels rolling without slip.
fn precrash_start<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let steps = sim.out.steps;
    sim.y = State::zeros();
    sim.y[VX] = sim.v0_mps;
    let spinning = p.abs_on != 0 && p.abs_model == ABS_MODEL_SLIP;
    let omega = select(T::zero(), sim.v0_mps / c::<T>(p.wheel_radius_m), spinning);
    sim.y[WF] = omega;
    sim.y[WR] = omega;
    sim.d = Discrete::new();
    sim.d.occupant_on = is_final_iteration(sim, p);
    sim.cr = Criteria::new();
    sim.out = bytemuck::Zeroable::zeroed();
    sim.out.steps = steps;
    sim.out.t_zero_velocity_s = NEVER_S;
    sim.out.t_rails_off_s = NEVER_S;
    sim.out.bumper_bottom_time_s = NEVER_S;
    sim.out.t_front_wheels_barrier_s = NEVER_S;
    sim.out.v0_mps = sim.v0_mps.to_f32();
    sim.energy_initial_j = kinetic_energy(p, &sim.d, &sim.y);
    sim.tick = 0;
    sim.phase = PHASE_PRECRASH;
}

/// End of a pre-crash integration at t = 0: next secant guess, or contact.
fn precrash_end<T: Real>(sim: &mut Sim<T>, p: &Params) {
    let err = sim.y[VX] - c::<T>(p.impact_speed_mps);
    sim.iteration += 1;
    if sim.iteration < solve_iterations(p) {
        // ẋ(0) depends on v0 with a slope near 1: a first fixed-point step, then secant.
        let denom = err - sim.err_prev_mps;
        let secant = sim.v0_mps - err * (sim.v0_mps - sim.v0_prev_mps) / denom;
        let use_secant = sim.iteration > 1 && denom != T::zero();
        let next = select(sim.v0_mps - err, secant, use_secant);
        sim.v0_prev_mps = sim.v0_mps;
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

fn is_final_iteration<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    sim.iteration + 1 >= solve_iterations(p)
}

/// Fold the state at the start of a step into the summary (final iteration only).
fn observe<T: Real, R: Recorder<T>>(sim: &mut Sim<T>, p: &Params, t: T, aux: &Aux<T>, rec: &mut R) {
    if !is_final_iteration(sim, p) {
        return;
    }
    let y = &sim.y;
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
    observe_occupant(sim, p, aux);
    if sim.tick.is_multiple_of(p.criteria_ticks) {
        let decel_g = aux.decel_mps2 / c::<T>(p.gravity_unit_mps2);
        asi_sample(p, &mut sim.cr, decel_g);
        if in_occupant_window(sim, p) {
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
    if sim.tick.is_multiple_of(p.output_ticks) {
        rec.record(t, &sim.y, aux);
    }
}

/// Contact (t = 0) to the end of the occupant window: primary and secondary impact.
fn in_occupant_window<T: Real>(sim: &Sim<T>, p: &Params) -> bool {
    sim.d.crash && sim.tick <= p.occupant_window_end_tick
}

/// Occupant peaks: kinematics over the occupant window, staying in the seat over the run.
fn observe_occupant<T: Real>(sim: &mut Sim<T>, p: &Params, aux: &Aux<T>) {
    let window = in_occupant_window(sim, p);
    let y = &sim.y;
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

/// End of the run: last observation, energy balance, numerical health.
fn finish<T: Real, R: Recorder<T>>(sim: &mut Sim<T>, p: &Params, rec: &mut R) {
    let t = time_at::<T>(p, sim.tick);
    let (_, aux) = scenario_rhs(p, &sim.d, &sim.y);
    observe(sim, p, t, &aux, rec);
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

/// Advance by at most `max_steps` RK4 steps; true once the scenario is complete.
pub fn sim_advance<T: Real, R: Recorder<T>>(
    sim: &mut Sim<T>,
    p: &Params,
    max_steps: u32,
    rec: &mut R,
) -> bool {
    let mut taken = 0;
    while taken < max_steps && sim.phase != PHASE_DONE && sim.tick < p.total_ticks {
        if sim.phase == PHASE_PRECRASH && sim.tick == p.precrash_ticks {
            precrash_end(sim, p);
            continue;
        }
        if sim.tick.is_multiple_of(p.controller_ticks) {
            controllers_sample(sim, p);
        }
        let n = step_ticks(sim, p);
        let t = time_at::<T>(p, sim.tick);
        let h = T::of_u32(n) * c::<T>(p.tick_s);
        let (k1, aux) = scenario_rhs(p, &sim.d, &sim.y);
        observe(sim, p, t, &aux, rec);
        let y_new = rk4_rest(p, &sim.d, &sim.y, &k1, h);
        let vx_before = sim.y[VX];
        sim.y = y_new;
        sim.tick += n;
        sim.out.steps += 1;
        taken += 1;
        after_step(sim, p, t, vx_before);
    }
    if sim.phase != PHASE_DONE && sim.tick >= p.total_ticks {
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
