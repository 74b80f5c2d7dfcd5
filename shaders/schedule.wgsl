// Mirror of src/model/schedule.rs: the phases, the initial-speed solve, contact, the sampled
// controllers and the ticks a step must end on.

// PHASE_*: constants.wgsl (generated).

fn never_s() -> f32 {
    return bitcast<f32>(0x7f800000u);
}

fn solve_iterations() -> u32 {
    return select(1u, max(p.v0_iterations, 1u), p.abs_on != 0u);
}

fn time_at(tick: u32) -> f32 {
    return (f32(tick) - f32(p.precrash_ticks)) * p.tick_s;
}

fn sim_new(sim: ptr<function, Sim>) {
    let braking = -p.t0_s * p.v0_guess_decel_mps2;
    let v0 = p.impact_speed_mps + select(0.0, braking, p.abs_on != 0u);
    (*sim).y = state_zero();
    (*sim).d = discrete_new();
    var out: Outputs;
    (*sim).out = out;
    (*sim).tick = 0u;
    (*sim).phase = PHASE_PRECRASH;
    (*sim).iteration = 0u;
    (*sim).v0_mps = v0;
    (*sim).v0_prev_mps = v0;
    (*sim).err_prev_mps = 0.0;
    (*sim).err_before_mps = 0.0;
    (*sim).v0_lo_mps = p.impact_speed_mps;
    (*sim).v0_hi_mps = p.v0_upper_mps;
    (*sim).energy_initial_j = 0.0;
    (*sim).cr = criteria_new();
    (*sim).final_run = 0u;
    (*sim).h_ticks = 0.0;
    (*sim).err_prev = 0.0;
    (*sim).k1 = state_zero();
    (*sim).fsal = 0u;
    (*sim).fresh = 1u;
    (*sim).land_tick = 0u;
    (*sim).cross_tick = 0u;
    (*sim).observed_tick = 0xffffffffu;
    precrash_start(sim);
}

fn precrash_start(sim: ptr<function, Sim>) {
    let steps = (*sim).out.steps;
    let rejected = (*sim).out.steps_rejected;
    let evals = (*sim).out.rhs_evals;
    (*sim).y = state_zero();
    (*sim).y.vx = (*sim).v0_mps;
    let spinning = p.abs_on != 0u && p.abs_model == ABS_MODEL_SLIP;
    let omega = select(0.0, (*sim).v0_mps / p.wheel_radius_m, spinning);
    (*sim).y.wf = omega;
    (*sim).y.wr = omega;
    (*sim).d = discrete_new();
    (*sim).final_run = select(0u, 1u, final_run_next(sim));
    (*sim).d.occupant_on = select(0u, 1u, is_final_iteration(sim));
    (*sim).cr = criteria_new();
    var out: Outputs;
    (*sim).out = out;
    (*sim).out.steps = steps;
    (*sim).out.steps_rejected = rejected;
    (*sim).out.rhs_evals = evals;
    (*sim).out.t_zero_velocity_s = never_s();
    (*sim).out.t_rails_off_s = never_s();
    (*sim).out.bumper_bottom_time_s = never_s();
    (*sim).out.t_front_wheels_barrier_s = never_s();
    (*sim).out.v0_mps = (*sim).v0_mps;
    (*sim).energy_initial_j = kinetic_energy((*sim).d, (*sim).y);
    (*sim).tick = 0u;
    (*sim).phase = PHASE_PRECRASH;
    adaptive_restart(sim);
}

fn adaptive_restart(sim: ptr<function, Sim>) {
    (*sim).h_ticks = f32(p.dt_initial_ticks);
    (*sim).err_prev = ERR_FLOOR;
    (*sim).fsal = 0u;
    (*sim).fresh = 1u;
    (*sim).land_tick = 0u;
    (*sim).cross_tick = 0u;
    (*sim).observed_tick = 0xffffffffu;
}

fn final_run_next(sim: ptr<function, Sim>) -> bool {
    let fixed = (*sim).iteration + 1u >= solve_iterations();
    if (p.method == METHOD_RK4) {
        return fixed;
    }
    let fixed_point = abs((*sim).err_prev_mps) * p.v0_slope_deviation;
    let after_one = (*sim).iteration == 1u && fixed_point <= p.v0_tolerance_mps;
    let predicted = (*sim).err_prev_mps * (*sim).err_prev_mps / abs((*sim).err_before_mps);
    let close = (*sim).iteration >= 2u && predicted <= p.v0_tolerance_mps;
    return fixed || after_one || close || (*sim).final_run != 0u;
}

fn v0_next(sim: ptr<function, Sim>, err: f32) -> f32 {
    let below = err < 0.0;
    (*sim).v0_lo_mps = select((*sim).v0_lo_mps, max((*sim).v0_lo_mps, (*sim).v0_mps), below);
    (*sim).v0_hi_mps = select(min((*sim).v0_hi_mps, (*sim).v0_mps), (*sim).v0_hi_mps, below);
    let denom = err - (*sim).err_prev_mps;
    let secant = (*sim).v0_mps - err * ((*sim).v0_mps - (*sim).v0_prev_mps) / denom;
    let use_secant = (*sim).iteration > 1u && denom != 0.0;
    let newton = (*sim).v0_mps - err / p.v0_slope;
    let step = select(newton, secant, use_secant);
    let inside = step >= (*sim).v0_lo_mps && step <= (*sim).v0_hi_mps;
    let mid = ((*sim).v0_lo_mps + (*sim).v0_hi_mps) * 0.5;
    return select(mid, step, inside);
}

fn precrash_end(sim: ptr<function, Sim>) {
    let err = (*sim).y.vx - p.impact_speed_mps;
    (*sim).iteration += 1u;
    // RK4: the fixed count, in the solve pass. DP5: the trials (solve pass) and a final run
    // that missed the tolerance (pre-crash pass: it runs with the occupant).
    var again = pass_solve() && (*sim).iteration < solve_iterations();
    if (p.method == METHOD_DP5) {
        let missed = abs(err) > p.v0_tolerance_mps && (*sim).iteration < max(p.v0_max_iterations, 1u);
        again = pass_precrash() && ((*sim).final_run == 0u || missed);
    }
    if (again) {
        let next = v0_next(sim, err);
        (*sim).v0_prev_mps = (*sim).v0_mps;
        (*sim).err_before_mps = (*sim).err_prev_mps;
        (*sim).err_prev_mps = err;
        (*sim).v0_mps = next;
        precrash_start(sim);
        return;
    }
    if (!pass_final_iteration()) {
        return;
    }
    (*sim).out.v0_error_mps = abs(err);
    if (abs(err) > p.v0_tolerance_mps) {
        (*sim).out.status |= STATUS_V0_NOT_CONVERGED;
    }
    impact_start(sim);
}

fn impact_start(sim: ptr<function, Sim>) {
    let vx = (*sim).y.vx;
    (*sim).out.precrash_travel_m = (*sim).y.x;
    (*sim).d.crash = 1u;
    (*sim).y.x = 0.0;
    (*sim).y.xcl = 0.0;
    let eb = p.eb_on != 0u;
    (*sim).y.vcl = select(0.0, vx, eb);
    let released = 0.5 * p.cross_member_mass_kg * vx * vx;
    (*sim).d.energy_released_j = select(0.0, released, eb);
    (*sim).out.impact_speed_mps = vx;
    (*sim).out.pitch_at_impact_rad = (*sim).y.th;
    (*sim).out.energy_impact_j = kinetic_energy((*sim).d, (*sim).y);
    (*sim).phase = PHASE_CRASH;
    adaptive_restart(sim);
}

fn controllers_sample(sim: ptr<function, Sim>) {
    let y = (*sim).y;
    if (p.abs_on != 0u && p.abs_model == ABS_MODEL_SLIP) {
        let fs = suspension_forces(y.z, y.vz, sincos(y.th), y.om, y.uf, y.ur);
        if (axle_regime((*sim).d, true) == AXLE_WHEEL) {
            let nf = p.static_load_front_n - fs.x;
            (*sim).d.abs_front = abs_sample((*sim).d.abs_front, y.vx, y.wf, nf, p.brake_torque_max_front_nm);
        }
        if (axle_regime((*sim).d, false) == AXLE_WHEEL) {
            let nr = p.static_load_rear_n - fs.y;
            (*sim).d.abs_rear = abs_sample((*sim).d.abs_rear, y.vx, y.wr, nr, p.brake_torque_max_rear_nm);
        }
    }
    if (p.upc_on != 0u) {
        let u = upc_sample(y.z, y.th, y.om);
        (*sim).d.upc_demand_front_n = u.x;
        (*sim).d.upc_demand_rear_n = u.y;
    }
}

fn step_ticks(sim: ptr<function, Sim>) -> u32 {
    var n = p.post_step_ticks;
    if ((*sim).phase == PHASE_PRECRASH) {
        n = p.pre_step_ticks;
    } else if ((*sim).phase == PHASE_CRASH) {
        n = 1u;
    }
    return min(n, p.total_ticks - (*sim).tick);
}

fn is_final_iteration(sim: ptr<function, Sim>) -> bool {
    return (*sim).final_run != 0u;
}

fn controllers_active(sim: ptr<function, Sim>) -> bool {
    let abs_wheel = p.abs_on != 0u && p.abs_model == ABS_MODEL_SLIP
        && (axle_regime((*sim).d, true) == AXLE_WHEEL || axle_regime((*sim).d, false) == AXLE_WHEEL);
    return abs_wheel || p.upc_on != 0u;
}

fn next_multiple(tick: u32, period: u32) -> u32 {
    return (tick / period + 1u) * period;
}

fn next_time_event(sim: ptr<function, Sim>) -> u32 {
    let tick = (*sim).tick;
    var next = select(p.total_ticks, p.precrash_ticks, (*sim).phase == PHASE_PRECRASH);
    if (controllers_active(sim)) {
        next = min(next, next_multiple(tick, p.controller_ticks));
    }
    let d = (*sim).d;
    if (d.crash != 0u && tick < p.occupant_window_end_tick) {
        next = min(next, p.occupant_window_end_tick);
    }
    let timer = d.stop_tick + p.rebound_ticks;
    if (d.crash != 0u && d.rails_on != 0u && d.stopped != 0u && timer > tick) {
        next = min(next, timer);
    }
    return next;
}

fn next_grid_tick(tick: u32, record: bool) -> u32 {
    let criteria = next_multiple(tick, p.criteria_ticks);
    return select(criteria, min(criteria, next_multiple(tick, p.output_ticks)), record);
}
