// Mirror of src/model/integrate.rs: the loop, RK4 steps or the adaptive pair's attempts under
// the step-size controller (controller.wgsl). `simulate` has no mirror: the host loops
// dispatches.

fn rk4_attempt(sim: ptr<function, Sim>) {
    if ((*sim).tick % p.controller_ticks == 0u) {
        controllers_sample(sim);
    }
    let n = step_ticks(sim);
    let t = time_at((*sim).tick);
    let h = f32(n) * p.tick_s;
    let k1 = scenario_rhs((*sim).d, (*sim).y);
    observe(sim, (*sim).tick, (*sim).y, k1.aux);
    let y_new = rk4_rest((*sim).d, (*sim).y, k1.dy, h);
    let vx_before = (*sim).y.vx;
    (*sim).y = y_new;
    (*sim).tick += n;
    (*sim).out.steps += 1u;
    (*sim).out.rhs_evals += 4u;
    after_step(sim, t, vx_before);
}

// BS3 before contact (see integrate.rs). Which pair a pass can reach is decided at pipeline
// creation: the contact pass carries no BS3, the pre-crash passes no DP5 when the batch's pair
// is BS3 (lavapipe would run both under a lane mask).
fn uses_bs3(sim: ptr<function, Sim>) -> bool {
    return PRECRASH_BS3 && pass_precrash() && (!dp5_reachable() || (*sim).phase == PHASE_PRECRASH);
}

fn trial_step(sim: ptr<function, Sim>, h: f32, bs3: bool) -> TrialStep {
    if (bs3) {
        return bs3_step((*sim).d, (*sim).y, (*sim).k1, h, (*sim).d.crash != 0u);
    }
    return dp5_step((*sim).d, (*sim).y, (*sim).k1, h, (*sim).d.crash != 0u);
}

fn adaptive_attempt(sim: ptr<function, Sim>) {
    if ((*sim).fresh != 0u) {
        (*sim).fresh = 0u;
        if ((*sim).tick % p.controller_ticks == 0u && controllers_active(sim)) {
            controllers_sample(sim);
            (*sim).k1 = actuator_rates((*sim).d, (*sim).y, (*sim).k1);
        }
        if ((*sim).fsal == 0u) {
            let r = scenario_rhs((*sim).d, (*sim).y);
            (*sim).out.rhs_evals += 1u;
            (*sim).k1 = r.dy;
            (*sim).fsal = 1u;
            if ((*sim).observed_tick != (*sim).tick) {
                observe(sim, (*sim).tick, (*sim).y, r.aux);
                (*sim).observed_tick = (*sim).tick;
            } else if (pass_final_iteration() && is_final_iteration(sim)) {
                observe_peaks(sim, (*sim).tick, (*sim).y, r.aux);
            }
        }
    }
    let tick = (*sim).tick;
    let wanted = wanted_ticks((*sim).h_ticks);
    var n = min(wanted, next_time_event(sim) - tick);
    let goal = select((*sim).cross_tick, (*sim).land_tick, (*sim).land_tick > tick);
    if (goal > tick) {
        n = min(n, goal - tick);
    }
    let crossing = goal > tick && (*sim).land_tick <= tick && tick + n == (*sim).cross_tick;
    let clipped = n < wanted;
    let h = f32(n) * p.tick_s;
    let bs3 = uses_bs3(sim);
    let step = trial_step(sim, h, bs3);
    (*sim).out.rhs_evals += select(DP5_RHS_PER_STEP, BS3_RHS_PER_STEP, bs3);
    let alpha = select(DP5_PI_ALPHA, BS3_PI_ALPHA, bs3);
    let err = step.err;
    var crossing_here = crossing;
    let at = event_start(sim);
    if (!crossing && is_finite_f32(err) && state_event(sim, at, step.y1) >= 0.0) {
        let b = locate_event(sim, at, step.dense);
        let last_before = u32(floor(b.x * f32(n)));
        let first_after = clamp(u32(ceil(b.y * f32(n))), last_before + 1u, n);
        if (last_before >= 1u || first_after < n) {
            (*sim).out.steps_rejected += 1u;
            (*sim).land_tick = select(0u, tick + last_before, last_before >= 1u);
            (*sim).cross_tick = tick + first_after;
            return;
        }
        crossing_here = true;
    }
    let forced = forced_accept(crossing_here, n);
    if (!(err <= 1.0) && !forced) {
        (*sim).out.steps_rejected += 1u;
        (*sim).h_ticks = rejected_ticks(n, err, alpha);
        return;
    }
    if (tick + n >= (*sim).cross_tick) {
        (*sim).land_tick = 0u;
        (*sim).cross_tick = 0u;
    }
    if (pass_final_iteration() && is_final_iteration(sim)) {
        let record = RECORD_HISTORY && scenario < ctl.record_count;
        var g = next_grid_tick(tick, record);
        while (g < tick + n) {
            let theta = f32(g - tick) / f32(n);
            if (in_occupant_window(sim, g) || (record && g % p.output_ticks == 0u)) {
                let y = dense_at(step.dense, theta);
                let r = scenario_rhs((*sim).d, y);
                (*sim).out.rhs_evals += 1u;
                observe(sim, g, y, r.aux);
            } else {
                let decel = -dense_rate(step.dense, theta).vx / h;
                var cr = (*sim).cr;
                asi_sample(&cr, decel / p.gravity_unit_mps2);
                (*sim).cr = cr;
            }
            g = next_grid_tick(g, record);
        }
    }
    let t = time_at(tick);
    if (pass_final_iteration() && is_final_iteration(sim)) {
        observe_extrema(sim, tick + n, step.k7, step.dense, t, h, !crossing_here);
    }
    let vx_before = (*sim).y.vx;
    let was_stopped = (*sim).d.stopped;
    (*sim).y = step.y1;
    (*sim).tick = tick + n;
    (*sim).out.steps += 1u;
    (*sim).k1 = step.k7;
    if (!((*sim).phase == PHASE_PRECRASH && (*sim).tick == p.precrash_ticks)) {
        observe(sim, (*sim).tick, (*sim).y, step.aux7);
        (*sim).observed_tick = (*sim).tick;
    }
    (*sim).h_ticks = accepted_ticks(n, err, (*sim).err_prev, (*sim).h_ticks, clipped, alpha);
    (*sim).err_prev = err_memory(err);
    let y_before = (*sim).y;
    let d_before = (*sim).d;
    after_step(sim, t, vx_before);
    if (was_stopped == 0u && (*sim).d.stopped != 0u) {
        let theta = locate_stop(step.dense);
        (*sim).out.t_zero_velocity_s = t + theta * h;
        (*sim).d.stop_tick = tick + max(u32(ceil(theta * f32(n))), 1u);
    }
    (*sim).fsal = select(0u, 1u, rhs_unchanged(d_before, (*sim).d) && state_equal(y_before, (*sim).y));
    (*sim).fresh = 1u;
}

fn rhs_unchanged(a: Discrete, b: Discrete) -> bool {
    return a.crash == b.crash && a.rails_on == b.rails_on && a.bottomed == b.bottomed
        && a.front_at_barrier == b.front_at_barrier && a.locked_front == b.locked_front
        && a.locked_rear == b.locked_rear && a.occupant_on == b.occupant_on;
}

fn finish(sim: ptr<function, Sim>) {
    if ((*sim).observed_tick != (*sim).tick) {
        let r = scenario_rhs((*sim).d, (*sim).y);
        observe(sim, (*sim).tick, (*sim).y, r.aux);
    }
    let y = (*sim).y;
    let ke = kinetic_energy((*sim).d, y);
    let e_in = (*sim).energy_initial_j + (*sim).d.energy_released_j;
    let bumper = y.e_bumper + (*sim).d.energy_bottoming_j;
    let brakes = y.e_tyre_f + y.e_tyre_r;
    let absorbed = y.e_rail_u + y.e_rail_l + bumper + brakes + y.e_susp;
    let residual = e_in - ke - absorbed;
    (*sim).out.energy_initial_j = (*sim).energy_initial_j;
    (*sim).out.energy_rail_upper_j = y.e_rail_u;
    (*sim).out.energy_rail_lower_j = y.e_rail_l;
    (*sim).out.energy_bumper_j = bumper;
    (*sim).out.energy_brakes_j = brakes;
    (*sim).out.energy_suspension_j = y.e_susp;
    (*sim).out.energy_active_j = y.e_active;
    (*sim).out.energy_kinetic_final_j = ke;
    (*sim).out.energy_residual_j = residual;
    (*sim).out.energy_residual_frac = abs(residual) / e_in;
    (*sim).out.hic15 = (*sim).cr.hic15;
    (*sim).out.chest_clip3ms_g = (*sim).cr.clip_g;
    (*sim).out.asi = (*sim).cr.asi;
    (*sim).out.bric = (*sim).out.peak_head_omega_radps / p.bric_omega_crit_radps;
    var out = (*sim).out;
    evaluate_risks(&out);
    (*sim).out = out;
    let finite = state_is_finite(y) && is_finite_f32(residual) && is_finite_f32((*sim).out.hic15);
    if (!finite) {
        (*sim).out.status |= STATUS_NAN;
    } else if ((*sim).out.energy_residual_frac > p.energy_residual_tolerance) {
        (*sim).out.status |= STATUS_ENERGY_RESIDUAL;
    }
    (*sim).phase = PHASE_DONE;
}

// finish() runs after the step loop, not inside it: its extra right-hand side in the loop body
// costs every step (a large loop body is slow on lavapipe).
fn sim_advance(sim: ptr<function, Sim>, max_steps: u32) -> bool {
    var taken = 0u;
    while (taken < max_steps && (*sim).phase != PHASE_DONE && (*sim).tick < p.total_ticks
        && ((*sim).out.status & STATUS_STEP_CAP) == 0u) {
        if (!pass_wants(sim)) {
            break;
        }
        if (pass_precrash() && (*sim).phase == PHASE_PRECRASH && (*sim).tick == p.precrash_ticks) {
            precrash_end(sim);
            continue;
        }
        if (ADAPTIVE) {
            taken += 1u;
            adaptive_attempt(sim);
            if ((*sim).out.steps + (*sim).out.steps_rejected >= p.max_attempts) {
                (*sim).out.status |= STATUS_STEP_CAP;
                break;
            }
            continue;
        }
        taken += 1u;
        rk4_attempt(sim);
    }
    let capped = ((*sim).out.status & STATUS_STEP_CAP) != 0u;
    if (pass_contact() && (*sim).phase != PHASE_DONE && ((*sim).tick >= p.total_ticks || capped)) {
        finish(sim);
    }
    return (*sim).phase == PHASE_DONE;
}
