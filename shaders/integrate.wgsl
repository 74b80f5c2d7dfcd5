// Mirror of src/model/integrate.rs: RK4 over the step schedule, the initial-speed solve, the
// discrete updates and the on-the-fly summary, as a resumable state machine (`Sim` lives in a
// storage buffer between dispatches). `simulate` has no mirror: the host loops dispatches.

// PHASE_*: constants.wgsl (generated).

struct Sim {
    y: State,
    d: Discrete,
    out: Outputs,
    tick: u32,
    phase: u32,
    iteration: u32,
    v0_mps: f32,
    v0_prev_mps: f32,
    err_prev_mps: f32,
    energy_initial_j: f32,
    cr: Criteria,
}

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
    (*sim).energy_initial_j = 0.0;
    (*sim).cr = criteria_new();
    precrash_start(sim);
}

fn precrash_start(sim: ptr<function, Sim>) {
    let steps = (*sim).out.steps;
    (*sim).y = state_zero();
    (*sim).y.vx = (*sim).v0_mps;
    let spinning = p.abs_on != 0u && p.abs_model == ABS_MODEL_SLIP;
    let omega = select(0.0, (*sim).v0_mps / p.wheel_radius_m, spinning);
    (*sim).y.wf = omega;
    (*sim).y.wr = omega;
    (*sim).d = discrete_new();
    (*sim).d.occupant_on = select(0u, 1u, is_final_iteration(sim));
    (*sim).cr = criteria_new();
    var out: Outputs;
    (*sim).out = out;
    (*sim).out.steps = steps;
    (*sim).out.t_zero_velocity_s = never_s();
    (*sim).out.t_rails_off_s = never_s();
    (*sim).out.bumper_bottom_time_s = never_s();
    (*sim).out.t_front_wheels_barrier_s = never_s();
    (*sim).out.v0_mps = (*sim).v0_mps;
    (*sim).energy_initial_j = kinetic_energy((*sim).d, (*sim).y);
    (*sim).tick = 0u;
    (*sim).phase = PHASE_PRECRASH;
}

fn precrash_end(sim: ptr<function, Sim>) {
    let err = (*sim).y.vx - p.impact_speed_mps;
    (*sim).iteration += 1u;
    if (pass_solve() && (*sim).iteration < solve_iterations()) {
        let denom = err - (*sim).err_prev_mps;
        let secant = (*sim).v0_mps - err * ((*sim).v0_mps - (*sim).v0_prev_mps) / denom;
        let use_secant = (*sim).iteration > 1u && denom != 0.0;
        let next = select((*sim).v0_mps - err, secant, use_secant);
        (*sim).v0_prev_mps = (*sim).v0_mps;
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

// The last three RK4 stages, given the first (whose observables are used, and dropped, before
// these run: keeping them alive across three right-hand sides costs registers).
fn rk4_rest(d: Discrete, y: State, k1: State, h: f32) -> State {
    let half = h * 0.5;
    let k2 = scenario_rhs(d, state_axpy(y, k1, half));
    let k3 = scenario_rhs(d, state_axpy(y, k2.dy, half));
    let k4 = scenario_rhs(d, state_axpy(y, k3.dy, h));
    return state_rk4(y, k1, k2.dy, k3.dy, k4.dy, h);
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
    return (*sim).iteration + 1u >= solve_iterations();
}

fn observe(sim: ptr<function, Sim>, t: f32, aux: Aux) {
    if (!pass_final_iteration() || !is_final_iteration(sim)) {
        return;
    }
    let y = (*sim).y;
    let th = y.th;
    if (th > (*sim).out.max_pitch_rad) {
        (*sim).out.max_pitch_rad = th;
        (*sim).out.t_max_pitch_s = t;
    }
    (*sim).out.min_pitch_rad = min((*sim).out.min_pitch_rad, th);
    if (aux.normal_rear_n <= 0.0) {
        (*sim).out.rear_wheel_lifted = 1u;
    }
    if (pass_contact() && (*sim).d.crash != 0u) {
        let decel = aux.decel_mps2;
        if (decel > (*sim).out.peak_decel_mps2) {
            (*sim).out.peak_decel_mps2 = decel;
            (*sim).out.t_peak_decel_s = t;
        }
        let x = y.x;
        if (x > (*sim).out.max_deformation_m) {
            (*sim).out.max_deformation_m = x;
            (*sim).out.t_max_deformation_s = t;
        }
        if ((*sim).d.rails_on != 0u) {
            (*sim).out.max_rail_upper_defl_m = max((*sim).out.max_rail_upper_defl_m, aux.defl_upper_m);
            (*sim).out.max_rail_lower_defl_m = max((*sim).out.max_rail_lower_defl_m, aux.defl_lower_m);
        }
        (*sim).out.max_bumper_stroke_m = max((*sim).out.max_bumper_stroke_m, y.xcl);
        (*sim).out.peak_rail_upper_force_n = max((*sim).out.peak_rail_upper_force_n, aux.rail_upper_n);
        (*sim).out.peak_rail_lower_force_n = max((*sim).out.peak_rail_lower_force_n, aux.rail_lower_n);
        (*sim).out.peak_pitch_acc_radps2 = max((*sim).out.peak_pitch_acc_radps2, abs(aux.pitch_acc_radps2));
        if ((*sim).d.stopped != 0u) {
            (*sim).out.rebound_speed_mps = max((*sim).out.rebound_speed_mps, -y.vx);
        }
    }
    observe_occupant(sim, aux);
    if ((*sim).tick % p.criteria_ticks == 0u) {
        // Through a local copy: naga 30's SPIR-V writer fails on a pointer to a member of a
        // pointer argument passed on to another function.
        var cr = (*sim).cr;
        let decel_g = aux.decel_mps2 / p.gravity_unit_mps2;
        asi_sample(&cr, decel_g);
        if (in_occupant_window(sim)) {
            hic_sample(&cr, aux.occ.head_acc_mps2 / p.gravity_unit_mps2);
            clip_sample(&cr, aux.occ.chest_acc_mps2 / p.gravity_unit_mps2);
        }
        (*sim).cr = cr;
    }
    if ((*sim).tick % p.output_ticks == 0u) {
        record((*sim).tick / p.output_ticks, t, (*sim).y, aux);
    }
}

fn in_occupant_window(sim: ptr<function, Sim>) -> bool {
    return pass_contact() && (*sim).d.crash != 0u && (*sim).tick <= p.occupant_window_end_tick;
}

fn observe_occupant(sim: ptr<function, Sim>, aux: Aux) {
    let window = in_occupant_window(sim);
    let y = (*sim).y;
    (*sim).out.min_pelvis_disp_m = min((*sim).out.min_pelvis_disp_m, y.xi);
    (*sim).out.max_abs_body_angle_rad = max(max((*sim).out.max_abs_body_angle_rad, abs(y.th2)), abs(y.th3));
    if (!window) {
        return;
    }
    let a = aux.occ;
    let chest_rel_acc = a.chest_ang_acc_radps2 - aux.pitch_acc_radps2;
    (*sim).out.max_pelvis_disp_m = max((*sim).out.max_pelvis_disp_m, y.xi);
    (*sim).out.peak_pelvis_decel_mps2 = max((*sim).out.peak_pelvis_decel_mps2, -a.pelvis_acc_x_mps2);
    (*sim).out.max_chest_angle_rad = max((*sim).out.max_chest_angle_rad, y.th2 - y.th);
    (*sim).out.peak_chest_acc_radps2 = max((*sim).out.peak_chest_acc_radps2, chest_rel_acc);
    (*sim).out.min_chest_acc_radps2 = min((*sim).out.min_chest_acc_radps2, chest_rel_acc);
    (*sim).out.max_head_angle_rad = max((*sim).out.max_head_angle_rad, y.th3 - y.th2);
    (*sim).out.peak_head_acc_radps2 = max((*sim).out.peak_head_acc_radps2, abs(a.head_ang_acc_radps2));
    (*sim).out.peak_head_rel_acc_radps2 = max((*sim).out.peak_head_rel_acc_radps2, abs(a.head_ang_acc_radps2 - a.chest_ang_acc_radps2));
    (*sim).out.peak_head_omega_radps = max((*sim).out.peak_head_omega_radps, abs(y.om3));
    (*sim).out.peak_head_accel_mps2 = max((*sim).out.peak_head_accel_mps2, a.head_acc_mps2);
    (*sim).out.peak_chest_accel_mps2 = max((*sim).out.peak_chest_accel_mps2, a.chest_acc_mps2);
    (*sim).out.peak_lap_belt_n = max((*sim).out.peak_lap_belt_n, a.lap_belt_n);
    (*sim).out.peak_shoulder_belt_n = max((*sim).out.peak_shoulder_belt_n, a.shoulder_belt_n);
    (*sim).out.peak_airbag_n = max((*sim).out.peak_airbag_n, a.airbag_n);
}

fn after_step(sim: ptr<function, Sim>, t_before: f32, vx_before: f32) {
    let t = time_at((*sim).tick);
    if (pass_contact() && (*sim).d.crash != 0u) {
        if ((*sim).d.stopped == 0u && (*sim).y.vx <= 0.0) {
            (*sim).d.stopped = 1u;
            (*sim).d.stop_tick = (*sim).tick;
            let frac = vx_before / (vx_before - (*sim).y.vx);
            (*sim).out.t_zero_velocity_s = t_before + (t - t_before) * frac;
        }
        let pitch = sincos((*sim).y.th);
        let du = upper_rail_deflection((*sim).y.x, pitch, upper_rail_gap());
        let dl = lower_rail_deflection((*sim).y.x, (*sim).y.xcl, pitch);
        (*sim).d.max_defl_upper_m = max((*sim).d.max_defl_upper_m, du);
        (*sim).d.max_defl_lower_m = max((*sim).d.max_defl_lower_m, dl);
        if ((*sim).d.rails_on != 0u && (*sim).d.stopped != 0u) {
            let unloaded = upper_rail_force(du, (*sim).d.max_defl_upper_m) <= 0.0 && lower_rail_force(dl, (*sim).d.max_defl_lower_m) <= 0.0;
            if ((*sim).tick - (*sim).d.stop_tick >= p.rebound_ticks || unloaded) {
                (*sim).d.rails_on = 0u;
                (*sim).d.rails_off_tick = (*sim).tick;
                (*sim).out.rails_switched_off = 1u;
                (*sim).out.t_rails_off_s = t;
            }
        }
        if (p.eb_on != 0u && (*sim).d.bottomed == 0u && (*sim).y.xcl >= p.bumper_stroke_m) {
            (*sim).d.bottomed = 1u;
            (*sim).d.energy_bottoming_j += 0.5 * p.cross_member_mass_kg * (*sim).y.vcl * (*sim).y.vcl;
            (*sim).y.xcl = p.bumper_stroke_m;
            (*sim).y.vcl = 0.0;
            (*sim).out.bumper_bottomed = 1u;
            (*sim).out.bumper_bottom_time_s = t;
            (*sim).out.bumper_bottom_speed_mps = (*sim).y.vx;
        }
        let reach = p.wheel_reach_m + select(0.0, p.bumper_stroke_m, p.eb_on != 0u);
        if ((*sim).d.front_at_barrier == 0u && (*sim).y.x >= reach) {
            (*sim).d.front_at_barrier = 1u;
            let lost = 0.5 * p.wheel_inertia_kgm2 * (*sim).y.wf * (*sim).y.wf;
            (*sim).y.e_tyre_f += lost;
            (*sim).y.wf = 0.0;
            (*sim).y.tbf = 0.0;
            (*sim).out.front_wheels_reached_barrier = 1u;
            (*sim).out.t_front_wheels_barrier_s = t;
        }
    }
    if (p.abs_on != 0u && abs((*sim).y.vx) < p.low_speed_mps) {
        let half_j = 0.5 * p.wheel_inertia_kgm2;
        if ((*sim).d.locked_front == 0u) {
            (*sim).d.locked_front = 1u;
            let lost = half_j * (*sim).y.wf * (*sim).y.wf;
            (*sim).y.e_tyre_f += lost;
            (*sim).y.wf = 0.0;
            (*sim).y.tbf = 0.0;
        }
        if ((*sim).d.locked_rear == 0u) {
            (*sim).d.locked_rear = 1u;
            let lost = half_j * (*sim).y.wr * (*sim).y.wr;
            (*sim).y.e_tyre_r += lost;
            (*sim).y.wr = 0.0;
            (*sim).y.tbr = 0.0;
        }
    }
    if ((*sim).phase == PHASE_CRASH && (*sim).d.rails_on == 0u && (*sim).tick - (*sim).d.rails_off_tick >= p.fine_hold_ticks
        && (*sim).tick >= p.occupant_window_end_tick && (*sim).tick % p.post_step_ticks == 0u) {
        (*sim).phase = PHASE_POST;
    }
}

fn finish(sim: ptr<function, Sim>) {
    let t = time_at((*sim).tick);
    let r = scenario_rhs((*sim).d, (*sim).y);
    observe(sim, t, r.aux);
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
    while (taken < max_steps && (*sim).phase != PHASE_DONE && (*sim).tick < p.total_ticks) {
        if (!pass_wants(sim)) {
            break;
        }
        if (pass_precrash() && (*sim).phase == PHASE_PRECRASH && (*sim).tick == p.precrash_ticks) {
            precrash_end(sim);
            continue;
        }
        if ((*sim).tick % p.controller_ticks == 0u) {
            controllers_sample(sim);
        }
        let n = step_ticks(sim);
        let t = time_at((*sim).tick);
        let h = f32(n) * p.tick_s;
        let k1 = scenario_rhs((*sim).d, (*sim).y);
        observe(sim, t, k1.aux);
        let y_new = rk4_rest((*sim).d, (*sim).y, k1.dy, h);
        let vx_before = (*sim).y.vx;
        (*sim).y = y_new;
        (*sim).tick += n;
        (*sim).out.steps += 1u;
        taken += 1u;
        after_step(sim, t, vx_before);
    }
    if (pass_contact() && (*sim).phase != PHASE_DONE && (*sim).tick >= p.total_ticks) {
        finish(sim);
    }
    return (*sim).phase == PHASE_DONE;
}
