// Mirror of src/model/integrate.rs: RK4 over the step schedule or the adaptive Dormand–Prince
// pair (dopri.wgsl) with its events, the initial-speed solve, the discrete updates and the
// on-the-fly summary, as a resumable state machine (`Sim` lives in a storage buffer between
// dispatches). `simulate` has no mirror: the host loops dispatches. Rust's closures become
// functions with a `which` selector here (WHICH_*).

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
    err_before_mps: f32,
    energy_initial_j: f32,
    cr: Criteria,
    final_run: u32,
    h_ticks: f32,
    err_prev: f32,
    k1: State,
    fsal: u32,
    fresh: u32,
    land_tick: u32,
    cross_tick: u32,
    observed_tick: u32,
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
    (*sim).err_before_mps = 0.0;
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
    let predicted = (*sim).err_prev_mps * (*sim).err_prev_mps / abs((*sim).err_before_mps);
    let close = (*sim).iteration >= 2u && predicted <= p.v0_tolerance_mps;
    return fixed || close || (*sim).final_run != 0u;
}

fn precrash_end(sim: ptr<function, Sim>) {
    let err = (*sim).y.vx - p.impact_speed_mps;
    (*sim).iteration += 1u;
    // RK4: the fixed count, in the solve pass. DP5: the trials (solve pass) and a final run
    // that missed the tolerance (pre-crash pass: it runs with the occupant).
    var again = pass_solve() && (*sim).iteration < solve_iterations();
    if (p.method == METHOD_DP5) {
        let missed = abs(err) > p.v0_tolerance_mps && (*sim).iteration < max(p.v0_iterations, 1u);
        again = pass_precrash() && ((*sim).final_run == 0u || missed);
    }
    if (again) {
        let denom = err - (*sim).err_prev_mps;
        let secant = (*sim).v0_mps - err * ((*sim).v0_mps - (*sim).v0_prev_mps) / denom;
        let use_secant = (*sim).iteration > 1u && denom != 0.0;
        let next = select((*sim).v0_mps - err, secant, use_secant);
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
    return (*sim).final_run != 0u;
}

fn observe(sim: ptr<function, Sim>, tick: u32, y: State, aux: Aux) {
    if (!pass_final_iteration() || !is_final_iteration(sim)) {
        return;
    }
    observe_peaks(sim, tick, y, aux);
    if (tick % p.criteria_ticks == 0u) {
        // Through a local copy: naga 30's SPIR-V writer fails on a pointer to a member of a
        // pointer argument passed on to another function.
        var cr = (*sim).cr;
        let decel_g = aux.decel_mps2 / p.gravity_unit_mps2;
        asi_sample(&cr, decel_g);
        if (in_occupant_window(sim, tick)) {
            hic_sample(&cr, aux.occ.head_acc_mps2 / p.gravity_unit_mps2);
            clip_sample(&cr, aux.occ.chest_acc_mps2 / p.gravity_unit_mps2);
        }
        (*sim).cr = cr;
    }
    if (tick % p.output_ticks == 0u) {
        record(tick / p.output_ticks, time_at(tick), y, aux);
    }
}

fn observe_peaks(sim: ptr<function, Sim>, tick: u32, y: State, aux: Aux) {
    let t = time_at(tick);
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
    observe_occupant(sim, tick, y, aux);
}

fn in_occupant_window(sim: ptr<function, Sim>, tick: u32) -> bool {
    return pass_contact() && (*sim).d.crash != 0u && tick <= p.occupant_window_end_tick;
}

fn observe_occupant(sim: ptr<function, Sim>, tick: u32, y: State, aux: Aux) {
    let window = in_occupant_window(sim, tick);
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

fn state_event(sim: ptr<function, Sim>, at: EventStart, y: State) -> f32 {
    let d = (*sim).d;
    let never = -1.0;
    let bottom = select(never, y.xcl - p.bumper_stroke_m, d.crash != 0u && p.eb_on != 0u && d.bottomed == 0u);
    let reach = p.wheel_reach_m + select(0.0, p.bumper_stroke_m, p.eb_on != 0u);
    let wheels = select(never, y.x - reach, d.crash != 0u && d.front_at_barrier == 0u);
    let lock = select(never, p.low_speed_mps - abs(y.vx), p.abs_on != 0u && !(d.locked_front != 0u && d.locked_rear != 0u));
    let pitch = sincos(y.th);
    // The rails' events: in the crash with the rails on (compiled out of the pre-crash passes).
    var rails = array<f32, 6>(never, never, never, never, never, never);
    if (pass_contact() && d.crash != 0u && d.rails_on != 0u) {
        rails = rail_events(d, at, y, pitch);
    }
    var g = max(max(bottom, max(wheels, lock)), max(rails[0], rails[1]));
    g = max(g, max(max(rails[2], rails[3]), max(rails[4], rails[5])));
    let m0 = at.lift;
    let m = lift_margins(y.z, y.vz, pitch, y.om, y.uf, y.ur);
    let lift_f = select(select(m.x, -m.x, m0.x > 0.0), never, m0.x == 0.0);
    let lift_r = select(select(m.y, -m.y, m0.y > 0.0), never, m0.y == 0.0);
    g = max(g, max(lift_f, lift_r));
    if (d.occupant_on != 0u) {
        let shut = at.contacts;
        let pen = contact_penetrations(y.th, vec3<f32>(y.xi, y.th2, y.th3), d.crash != 0u);
        for (var i = 0u; i < CONTACTS; i++) {
            g = max(g, select(never, pen[i], shut[i] < 0.0));
        }
    }
    return g;
}

// (turn upper, turn lower, kink upper, kink lower, unload, onset).
fn rail_events(d: Discrete, at: EventStart, y: State, pitch: vec2<f32>) -> array<f32, 6> {
    let never = -1.0;
    let loading = at.loading;
    let rates = rail_rates(d, y, pitch);
    let turn_u = select(never, -rates.x, loading.x);
    let turn_l = select(never, -rates.y, loading.y);
    let defl = rail_deflections(y, pitch);
    let du = defl.x;
    let dl = defl.y;
    let next = at.next_breakpoints;
    let kink_u = select(never, du - next.x, loading.x && is_finite_f32(next.x));
    let kink_l = select(never, dl - next.y, loading.y && is_finite_f32(next.y));
    let open = at.open;
    let onset = max(select(never, du, open.x), select(never, dl, open.y));
    let force = max(upper_rail_force(du, d.max_defl_upper_m), lower_rail_force(dl, d.max_defl_lower_m));
    let unload = select(never, -force, at.loaded_after_stop);
    return array<f32, 6>(turn_u, turn_l, kink_u, kink_l, unload, onset);
}

// What the state events need of the current point, taken once per attempt.
struct EventStart {
    loading: vec2<bool>,
    next_breakpoints: vec2<f32>,
    open: vec2<bool>,
    loaded_after_stop: bool,
    lift: vec2<f32>,
    contacts: array<f32, CONTACTS>,
}

fn event_start(sim: ptr<function, Sim>) -> EventStart {
    let y0 = (*sim).y;
    let pitch = sincos(y0.th);
    var contacts: array<f32, CONTACTS>;
    if ((*sim).d.occupant_on != 0u) {
        contacts = contact_penetrations(y0.th, vec3<f32>(y0.xi, y0.th2, y0.th3), (*sim).d.crash != 0u);
    }
    let inf = bitcast<f32>(0x7f800000u);
    var loading = vec2<bool>(false, false);
    var next = vec2<f32>(inf, inf);
    var open = vec2<bool>(false, false);
    var loaded_after_stop = false;
    if (pass_contact() && (*sim).d.crash != 0u && (*sim).d.rails_on != 0u) {
        let defl = rail_deflections(y0, pitch);
        loading = rails_loading(sim, defl, pitch);
        next = next_breakpoints(defl);
        open = rails_open(defl);
        loaded_after_stop = rails_loaded_after_stop(sim, defl);
    }
    return EventStart(
        loading,
        next,
        open,
        loaded_after_stop,
        lift_margins(y0.z, y0.vz, pitch, y0.om, y0.uf, y0.ur),
        contacts,
    );
}

// (upper, lower) as booleans, in the crash with the rails on.
fn rails_loading(sim: ptr<function, Sim>, defl: vec2<f32>, pitch: vec2<f32>) -> vec2<bool> {
    let d = (*sim).d;
    let du = defl.x;
    let dl = defl.y;
    let rates = rail_rates(d, (*sim).y, pitch);
    return vec2<bool>(
        du > 0.0 && du >= d.max_defl_upper_m && rates.x > 0.0,
        dl > 0.0 && dl >= d.max_defl_lower_m && rates.y > 0.0,
    );
}

fn next_breakpoints(defl: vec2<f32>) -> vec2<f32> {
    let du = defl.x;
    let dl = defl.y;
    let inf = bitcast<f32>(0x7f800000u);
    var next_u = inf;
    var next_l = inf;
    for (var i = 0u; i < CURVE_POINTS; i++) {
        let bu = p.rail_upper_defl_m[i];
        let bl = p.rail_lower_defl_m[i];
        next_u = select(next_u, min(next_u, bu), bu > du);
        next_l = select(next_l, min(next_l, bl), bl > dl);
    }
    return vec2<f32>(next_u, next_l);
}

fn rails_open(defl: vec2<f32>) -> vec2<bool> {
    return vec2<bool>(defl.x < 0.0, defl.y < 0.0);
}

fn rails_loaded_after_stop(sim: ptr<function, Sim>, defl: vec2<f32>) -> bool {
    let d = (*sim).d;
    if (d.stopped == 0u) {
        return false;
    }
    return upper_rail_force(defl.x, d.max_defl_upper_m) > 0.0 || lower_rail_force(defl.y, d.max_defl_lower_m) > 0.0;
}

fn rail_deflections(y: State, pitch: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(upper_rail_deflection(y.x, pitch, upper_rail_gap()), lower_rail_deflection(y.x, y.xcl, pitch));
}

fn rail_rates(d: Discrete, y: State, a: vec2<f32>) -> vec2<f32> {
    let vcl = select(0.0, y.vcl, cross_member_free(d));
    let up = y.vx + y.om * (p.e1_m * a.y - p.l_f_m * a.x);
    let low = y.vx - vcl - y.om * (p.e2_m * a.y + p.l_f_m * a.x);
    return vec2<f32>(up, low);
}

// EVENT_BISECTIONS: constants.wgsl (generated). `locate` of the state events: (lo, hi).
fn locate_event(sim: ptr<function, Sim>, at: EventStart, dn: Dense) -> vec2<f32> {
    var lo = 0.0;
    var hi = 1.0;
    for (var i = 0u; i < EVENT_BISECTIONS; i++) {
        let mid = (lo + hi) * 0.5;
        let crossed = state_event(sim, at, dense_at(dn, mid)) >= 0.0;
        hi = select(hi, mid, crossed);
        lo = select(mid, lo, crossed);
    }
    return vec2<f32>(lo, hi);
}

// `locate` of ẋ = 0 (falling): hi.
fn locate_stop(dn: Dense) -> f32 {
    var lo = 0.0;
    var hi = 1.0;
    for (var i = 0u; i < EVENT_BISECTIONS; i++) {
        let mid = (lo + hi) * 0.5;
        let crossed = -dense_at(dn, mid).vx >= 0.0;
        hi = select(hi, mid, crossed);
        lo = select(mid, lo, crossed);
    }
    return hi;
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
    let wanted = clamp(floor((*sim).h_ticks), 1.0, f32(p.dt_max_ticks));
    let wanted_ticks = u32(wanted);
    var n = min(wanted_ticks, next_time_event(sim) - tick);
    let goal = select((*sim).cross_tick, (*sim).land_tick, (*sim).land_tick > tick);
    if (goal > tick) {
        n = min(n, goal - tick);
    }
    let crossing = goal > tick && (*sim).land_tick <= tick && tick + n == (*sim).cross_tick;
    let clipped = n < wanted_ticks;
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
    let forced = crossing_here || n == 1u;
    if (!(err <= 1.0) && !forced) {
        (*sim).out.steps_rejected += 1u;
        let shrink = select(pi_shrink(err, alpha), 0.2, !is_finite_f32(err));
        (*sim).h_ticks = max(f32(n) * shrink, 1.0);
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
    let grow = pi_grow(err, (*sim).err_prev, alpha);
    let proposal = f32(n) * grow;
    (*sim).h_ticks = select(proposal, max(proposal, (*sim).h_ticks), clipped && grow >= 1.0);
    (*sim).err_prev = max(err, ERR_FLOOR);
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

// The extrema `observe_extrema` locates (WHICH_*: local to this file).
const WHICH_X: u32 = 0u;
const WHICH_TH: u32 = 1u;
const WHICH_XI: u32 = 2u;
const WHICH_CHEST: u32 = 3u;
const WHICH_HEAD: u32 = 4u;
const WHICH_OM3: u32 = 5u;
const WHICH_REBOUND: u32 = 6u;

fn turn_value(y: State, which: u32) -> f32 {
    switch which {
        case 0u: { return y.x; }
        case 1u: { return y.th; }
        case 2u: { return y.xi; }
        case 3u: { return y.th2 - y.th; }
        case 4u: { return y.th3 - y.th2; }
        case 5u: { return y.om3; }
        default: { return -y.vx; }
    }
}

fn turn_rate(dy: State, which: u32) -> f32 {
    switch which {
        case 0u: { return dy.x; }
        case 1u: { return dy.th; }
        case 2u: { return dy.xi; }
        case 3u: { return dy.th2 - dy.th; }
        case 4u: { return dy.th3 - dy.th2; }
        case 5u: { return dy.om3; }
        default: { return -dy.vx; }
    }
}

// The turning point inside the step: (found, θ, value).
fn turn(k1: State, k7: State, dn: Dense, which: u32) -> vec3<f32> {
    let r0 = turn_rate(k1, which);
    let r1 = turn_rate(k7, which);
    if (r0 == 0.0 || (r0 > 0.0) == (r1 > 0.0)) {
        return vec3<f32>(0.0, 0.0, 0.0);
    }
    let sign = select(1.0, -1.0, r0 > 0.0);
    var lo = 0.0;
    var hi = 1.0;
    for (var i = 0u; i < EVENT_BISECTIONS; i++) {
        let mid = (lo + hi) * 0.5;
        let crossed = sign * turn_rate(dense_rate(dn, mid), which) >= 0.0;
        hi = select(hi, mid, crossed);
        lo = select(mid, lo, crossed);
    }
    return vec3<f32>(1.0, hi, turn_value(dense_at(dn, hi), which));
}

fn observe_extrema(sim: ptr<function, Sim>, end_tick: u32, k7: State, dn: Dense, t: f32, h: f32, smooth_step: bool) {
    let k1 = (*sim).k1;
    let window = in_occupant_window(sim, end_tick);
    if (pass_contact() && (*sim).d.crash != 0u && smooth_step) {
        let dec = step_peak_located(dn);
        if (dec.y / h > (*sim).out.peak_decel_mps2) {
            (*sim).out.peak_decel_mps2 = dec.y / h;
            (*sim).out.t_peak_decel_s = t + dec.x * h;
        }
        let pa = step_peak(dn, PEAK_PITCH);
        (*sim).out.peak_pitch_acc_radps2 = max((*sim).out.peak_pitch_acc_radps2, pa.y / h);
    }
    if (pass_contact() && (*sim).d.crash != 0u && (*sim).d.stopped != 0u) {
        let rb = turn(k1, k7, dn, WHICH_REBOUND);
        if (rb.x != 0.0) {
            (*sim).out.rebound_speed_mps = max((*sim).out.rebound_speed_mps, rb.z);
        }
    }
    if (pass_contact() && (*sim).d.crash != 0u) {
        let x = turn(k1, k7, dn, WHICH_X);
        if (x.x != 0.0 && x.z > (*sim).out.max_deformation_m) {
            (*sim).out.max_deformation_m = x.z;
            (*sim).out.t_max_deformation_s = t + x.y * h;
        }
    }
    let th = turn(k1, k7, dn, WHICH_TH);
    if (th.x != 0.0) {
        if (th.z > (*sim).out.max_pitch_rad) {
            (*sim).out.max_pitch_rad = th.z;
            (*sim).out.t_max_pitch_s = t + th.y * h;
        }
        (*sim).out.min_pitch_rad = min((*sim).out.min_pitch_rad, th.z);
    }
    if (!window) {
        return;
    }
    let xi = turn(k1, k7, dn, WHICH_XI);
    if (xi.x != 0.0) {
        (*sim).out.max_pelvis_disp_m = max((*sim).out.max_pelvis_disp_m, xi.z);
    }
    let chest = turn(k1, k7, dn, WHICH_CHEST);
    if (chest.x != 0.0) {
        (*sim).out.max_chest_angle_rad = max((*sim).out.max_chest_angle_rad, chest.z);
    }
    let head = turn(k1, k7, dn, WHICH_HEAD);
    if (head.x != 0.0) {
        (*sim).out.max_head_angle_rad = max((*sim).out.max_head_angle_rad, head.z);
    }
    let om3 = turn(k1, k7, dn, WHICH_OM3);
    if (om3.x != 0.0) {
        (*sim).out.peak_head_omega_radps = max((*sim).out.peak_head_omega_radps, abs(om3.z));
    }
    if (!smooth_step) {
        return;
    }
    (*sim).out.peak_head_acc_radps2 = max((*sim).out.peak_head_acc_radps2, step_peak(dn, PEAK_HEAD).y / h);
    (*sim).out.peak_head_rel_acc_radps2 = max((*sim).out.peak_head_rel_acc_radps2, step_peak(dn, PEAK_HEAD_REL).y / h);
    (*sim).out.peak_chest_acc_radps2 = max((*sim).out.peak_chest_acc_radps2, step_peak(dn, PEAK_CHEST_HI).y / h);
    (*sim).out.min_chest_acc_radps2 = min((*sim).out.min_chest_acc_radps2, -step_peak(dn, PEAK_CHEST_LO).y / h);
}

// The quantities `step_peak` searches (PEAK_*: local to this file).
const PEAK_DECEL: u32 = 0u;
const PEAK_PITCH: u32 = 1u;
const PEAK_HEAD: u32 = 2u;
const PEAK_HEAD_REL: u32 = 3u;
const PEAK_CHEST_HI: u32 = 4u;
const PEAK_CHEST_LO: u32 = 5u;

fn peak_of(r: State, which: u32) -> f32 {
    switch which {
        case 0u: { return -r.vx; }
        case 1u: { return abs(r.om); }
        case 2u: { return abs(r.om3); }
        case 3u: { return abs(r.om3 - r.om2); }
        case 4u: { return r.om2 - r.om; }
        default: { return r.om - r.om2; }
    }
}

// PEAK_SAMPLES, PEAK_GOLDEN_STEPS: constants.wgsl (generated). (θ, value).
fn step_peak(dn: Dense, which: u32) -> vec2<f32> {
    let dt = 1.0 / f32(PEAK_SAMPLES);
    var best_k = 0u;
    var best = peak_of(dense_rate(dn, 0.0), which);
    var before = best;
    var after = best;
    var prev = best;
    for (var k = 1u; k <= PEAK_SAMPLES; k++) {
        let v = peak_of(dense_rate(dn, f32(k) * dt), which);
        if (v > best) {
            best_k = k;
            best = v;
            before = prev;
            after = v;
        } else if (best_k == k - 1u) {
            after = v;
        }
        prev = v;
    }
    let theta = f32(best_k) * dt;
    if (best_k == 0u || best_k == PEAK_SAMPLES) {
        return vec2<f32>(theta, best);
    }
    let curve = before - 2.0 * best + after;
    if (curve >= 0.0) {
        return vec2<f32>(theta, best);
    }
    let delta = (before - after) / (2.0 * curve);
    return vec2<f32>(theta + delta * dt, best - 0.25 * (before - after) * delta);
}

// The deceleration's peak, its time by golden section around the largest sample.
fn step_peak_located(dn: Dense) -> vec2<f32> {
    let first = step_peak(dn, PEAK_DECEL);
    let dt = 1.0 / f32(PEAK_SAMPLES);
    var a = max(first.x - dt, 0.0);
    var b = min(first.x + dt, 1.0);
    let g = 0.38196602;
    var x1 = a + g * (b - a);
    var x2 = b - g * (b - a);
    var f1 = -dense_rate(dn, x1).vx;
    var f2 = -dense_rate(dn, x2).vx;
    for (var i = 0u; i < PEAK_GOLDEN_STEPS; i++) {
        if (f1 >= f2) {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = a + g * (b - a);
            f1 = -dense_rate(dn, x1).vx;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = b - g * (b - a);
            f2 = -dense_rate(dn, x2).vx;
        }
    }
    let at = select(x2, x1, f1 >= f2);
    let v = select(f2, f1, f1 >= f2);
    return select(first, vec2<f32>(at, v), v > first.y);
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
        taken += 1u;
        after_step(sim, t, vx_before);
    }
    let capped = ((*sim).out.status & STATUS_STEP_CAP) != 0u;
    if (pass_contact() && (*sim).phase != PHASE_DONE && ((*sim).tick >= p.total_ticks || capped)) {
        finish(sim);
    }
    return (*sim).phase == PHASE_DONE;
}
