// Mirror of src/model/observe.rs: the summary folded from the final run's states. Rust's
// closures become functions with a `which` selector here (WHICH_*, PEAK_*).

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
