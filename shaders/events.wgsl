// Mirror of src/model/events.rs: the discrete updates at a step's end and the state events an
// adaptive step lands on (detected at its end, located on its dense output).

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
