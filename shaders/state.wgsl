// Mirror of src/model/state.rs. The continuous state is a struct of named members (the Rust
// SVector's indices X, VX, ... are the members x, vx, ...), combined member by member so that no
// loop is needed per RK4 stage.

struct State {
    x: f32,  // body travel since contact (m)
    vx: f32,
    z: f32,  // heave from static equilibrium (m)
    vz: f32,
    th: f32,  // pitch, nose-down positive (rad)
    om: f32,
    xcl: f32,  // lower cross member travel = bumper stroke (m)
    vcl: f32,
    wf: f32,  // wheel spin (rad/s)
    wr: f32,
    tbf: f32,  // brake torque, actuator output (N m)
    tbr: f32,
    uf: f32,  // active suspension force, actuator output (N)
    ur: f32,
    e_rail_u: f32,  // work absorbed (J)
    e_rail_l: f32,
    e_bumper: f32,
    e_tyre_f: f32,
    e_tyre_r: f32,
    e_susp: f32,
    e_active: f32,
    xi: f32,  // occupant: pelvis travel relative to the body (m)
    th2: f32,  // chest angle from vertical (rad)
    th3: f32,  // head angle from vertical (rad)
    vxi: f32,
    om2: f32,
    om3: f32,
}

fn state_zero() -> State {
    return State(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
}

// y + k h
fn state_axpy(y: State, k: State, h: f32) -> State {
    return State(
        y.x + k.x * h,
        y.vx + k.vx * h,
        y.z + k.z * h,
        y.vz + k.vz * h,
        y.th + k.th * h,
        y.om + k.om * h,
        y.xcl + k.xcl * h,
        y.vcl + k.vcl * h,
        y.wf + k.wf * h,
        y.wr + k.wr * h,
        y.tbf + k.tbf * h,
        y.tbr + k.tbr * h,
        y.uf + k.uf * h,
        y.ur + k.ur * h,
        y.e_rail_u + k.e_rail_u * h,
        y.e_rail_l + k.e_rail_l * h,
        y.e_bumper + k.e_bumper * h,
        y.e_tyre_f + k.e_tyre_f * h,
        y.e_tyre_r + k.e_tyre_r * h,
        y.e_susp + k.e_susp * h,
        y.e_active + k.e_active * h,
        y.xi + k.xi * h,
        y.th2 + k.th2 * h,
        y.th3 + k.th3 * h,
        y.vxi + k.vxi * h,
        y.om2 + k.om2 * h,
        y.om3 + k.om3 * h
    );
}

// y + (k1 + 2 (k2 + k3) + k4) h / 6, in the Rust expression's order.
fn state_rk4(y: State, k1: State, k2: State, k3: State, k4: State, h: f32) -> State {
    let w = h / 6.0;
    return State(
        y.x + (k1.x + (k2.x + k3.x) * 2.0 + k4.x) * w,
        y.vx + (k1.vx + (k2.vx + k3.vx) * 2.0 + k4.vx) * w,
        y.z + (k1.z + (k2.z + k3.z) * 2.0 + k4.z) * w,
        y.vz + (k1.vz + (k2.vz + k3.vz) * 2.0 + k4.vz) * w,
        y.th + (k1.th + (k2.th + k3.th) * 2.0 + k4.th) * w,
        y.om + (k1.om + (k2.om + k3.om) * 2.0 + k4.om) * w,
        y.xcl + (k1.xcl + (k2.xcl + k3.xcl) * 2.0 + k4.xcl) * w,
        y.vcl + (k1.vcl + (k2.vcl + k3.vcl) * 2.0 + k4.vcl) * w,
        y.wf + (k1.wf + (k2.wf + k3.wf) * 2.0 + k4.wf) * w,
        y.wr + (k1.wr + (k2.wr + k3.wr) * 2.0 + k4.wr) * w,
        y.tbf + (k1.tbf + (k2.tbf + k3.tbf) * 2.0 + k4.tbf) * w,
        y.tbr + (k1.tbr + (k2.tbr + k3.tbr) * 2.0 + k4.tbr) * w,
        y.uf + (k1.uf + (k2.uf + k3.uf) * 2.0 + k4.uf) * w,
        y.ur + (k1.ur + (k2.ur + k3.ur) * 2.0 + k4.ur) * w,
        y.e_rail_u + (k1.e_rail_u + (k2.e_rail_u + k3.e_rail_u) * 2.0 + k4.e_rail_u) * w,
        y.e_rail_l + (k1.e_rail_l + (k2.e_rail_l + k3.e_rail_l) * 2.0 + k4.e_rail_l) * w,
        y.e_bumper + (k1.e_bumper + (k2.e_bumper + k3.e_bumper) * 2.0 + k4.e_bumper) * w,
        y.e_tyre_f + (k1.e_tyre_f + (k2.e_tyre_f + k3.e_tyre_f) * 2.0 + k4.e_tyre_f) * w,
        y.e_tyre_r + (k1.e_tyre_r + (k2.e_tyre_r + k3.e_tyre_r) * 2.0 + k4.e_tyre_r) * w,
        y.e_susp + (k1.e_susp + (k2.e_susp + k3.e_susp) * 2.0 + k4.e_susp) * w,
        y.e_active + (k1.e_active + (k2.e_active + k3.e_active) * 2.0 + k4.e_active) * w,
        y.xi + (k1.xi + (k2.xi + k3.xi) * 2.0 + k4.xi) * w,
        y.th2 + (k1.th2 + (k2.th2 + k3.th2) * 2.0 + k4.th2) * w,
        y.th3 + (k1.th3 + (k2.th3 + k3.th3) * 2.0 + k4.th3) * w,
        y.vxi + (k1.vxi + (k2.vxi + k3.vxi) * 2.0 + k4.vxi) * w,
        y.om2 + (k1.om2 + (k2.om2 + k3.om2) * 2.0 + k4.om2) * w,
        y.om3 + (k1.om3 + (k2.om3 + k3.om3) * 2.0 + k4.om3) * w
    );
}

// `&`, not `&&`: no short-circuit branches (naga 30's SPIR-V writer mishandles calls in them).
fn state_is_finite(y: State) -> bool {
    var ok = true;
    ok = ok & is_finite_f32(y.x);
    ok = ok & is_finite_f32(y.vx);
    ok = ok & is_finite_f32(y.z);
    ok = ok & is_finite_f32(y.vz);
    ok = ok & is_finite_f32(y.th);
    ok = ok & is_finite_f32(y.om);
    ok = ok & is_finite_f32(y.xcl);
    ok = ok & is_finite_f32(y.vcl);
    ok = ok & is_finite_f32(y.wf);
    ok = ok & is_finite_f32(y.wr);
    ok = ok & is_finite_f32(y.tbf);
    ok = ok & is_finite_f32(y.tbr);
    ok = ok & is_finite_f32(y.uf);
    ok = ok & is_finite_f32(y.ur);
    ok = ok & is_finite_f32(y.e_rail_u);
    ok = ok & is_finite_f32(y.e_rail_l);
    ok = ok & is_finite_f32(y.e_bumper);
    ok = ok & is_finite_f32(y.e_tyre_f);
    ok = ok & is_finite_f32(y.e_tyre_r);
    ok = ok & is_finite_f32(y.e_susp);
    ok = ok & is_finite_f32(y.e_active);
    ok = ok & is_finite_f32(y.xi);
    ok = ok & is_finite_f32(y.th2);
    ok = ok & is_finite_f32(y.th3);
    ok = ok & is_finite_f32(y.vxi);
    ok = ok & is_finite_f32(y.om2);
    ok = ok & is_finite_f32(y.om3);
    return ok;
}

// a == b component by component (the Rust twin in state.rs).
fn state_equal(a: State, b: State) -> bool {
    var same = true;
    same = same & (a.x == b.x);
    same = same & (a.vx == b.vx);
    same = same & (a.z == b.z);
    same = same & (a.vz == b.vz);
    same = same & (a.th == b.th);
    same = same & (a.om == b.om);
    same = same & (a.xcl == b.xcl);
    same = same & (a.vcl == b.vcl);
    same = same & (a.wf == b.wf);
    same = same & (a.wr == b.wr);
    same = same & (a.tbf == b.tbf);
    same = same & (a.tbr == b.tbr);
    same = same & (a.uf == b.uf);
    same = same & (a.ur == b.ur);
    same = same & (a.e_rail_u == b.e_rail_u);
    same = same & (a.e_rail_l == b.e_rail_l);
    same = same & (a.e_bumper == b.e_bumper);
    same = same & (a.e_tyre_f == b.e_tyre_f);
    same = same & (a.e_tyre_r == b.e_tyre_r);
    same = same & (a.e_susp == b.e_susp);
    same = same & (a.e_active == b.e_active);
    same = same & (a.xi == b.xi);
    same = same & (a.th2 == b.th2);
    same = same & (a.th3 == b.th3);
    same = same & (a.vxi == b.vxi);
    same = same & (a.om2 == b.om2);
    same = same & (a.om3 == b.om3);
    return same;
}

// Finite without relying on NaN comparisons (WGSL lets compilers assume finite floats).
fn is_finite_f32(v: f32) -> bool {
    return (bitcast<u32>(v) & 0x7f800000u) != 0x7f800000u;
}

struct Discrete {
    crash: u32,
    occupant_on: u32,
    rails_on: u32,
    stopped: u32,
    stop_tick: u32,
    rails_off_tick: u32,
    bottomed: u32,
    front_at_barrier: u32,
    locked_front: u32,
    locked_rear: u32,
    max_defl_upper_m: f32,
    max_defl_lower_m: f32,
    abs_front: AbsChannel,
    abs_rear: AbsChannel,
    upc_demand_front_n: f32,
    upc_demand_rear_n: f32,
    energy_bottoming_j: f32,
    energy_released_j: f32,
}

fn discrete_new() -> Discrete {
    return Discrete(0u, 0u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0.0, 0.0, AbsChannel(0.0, 0.0), AbsChannel(0.0, 0.0), 0.0, 0.0, 0.0, 0.0);
}

struct Aux {
    decel_mps2: f32,
    pitch_acc_radps2: f32,
    rail_upper_n: f32,
    rail_lower_n: f32,
    defl_upper_m: f32,
    defl_lower_m: f32,
    susp_front_n: f32,
    susp_rear_n: f32,
    normal_front_n: f32,
    normal_rear_n: f32,
    tyre_front_n: f32,
    tyre_rear_n: f32,
    slip_front: f32,
    slip_rear: f32,
    occ: OccupantAux,
}

// dy/dt with the observables of the same evaluation.
struct Deriv {
    dy: State,
    aux: Aux,
}
