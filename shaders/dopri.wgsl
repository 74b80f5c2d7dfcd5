// Mirror of src/model/dopri.rs: the Dormand–Prince 5(4) pair, its error norm and continuous
// extension (the step-size controller: controller.wgsl). The stages call scenario_rhs (the discrete state d is
// constant within a step); combinations chain state_axpy in the Rust sums' order. The tableau
// and RTOL_FLOOR: tableaux.wgsl (generated from the Rust constants).

struct Dense {
    r1: State,
    r2: State,
    r3: State,
    r4: State,
    r5: State,
}

struct TrialStep {
    y1: State,
    k7: State,
    aux7: Aux,
    err: f32,
    dense: Dense,
}

// Dense::of_step: the Hermite cubic of the step's ends plus r5's correction; `increment` is
// y1 - y0 summed apart from y0 (the difference itself loses eps |y| to cancellation).
fn dense_of_step(y0: State, increment: State, k1: State, f1: State, h: f32, r5: State) -> Dense {
    let r2 = increment;
    let r3 = state_axpy(state_axpy(state_zero(), k1, h), r2, -1.0);
    let r4 = state_axpy(state_axpy(r2, f1, -h), r3, -1.0);
    return Dense(y0, r2, r3, r4, r5);
}

fn dense_at(dn: Dense, theta: f32) -> State {
    let one_m = 1.0 - theta;
    let inner = state_axpy(dn.r4, dn.r5, one_m);
    let mid = state_axpy(dn.r3, inner, theta);
    return state_axpy(dn.r1, state_axpy(dn.r2, mid, one_m), theta);
}

fn dense_rate(dn: Dense, theta: f32) -> State {
    let u = 1.0 - theta;
    var r = state_axpy(dn.r2, dn.r3, u - theta);
    r = state_axpy(r, dn.r4, theta * (2.0 * u - theta));
    return state_axpy(r, dn.r5, 2.0 * theta * u * (u - theta));
}

fn dense_curvature(dn: Dense, theta: f32) -> State {
    let u = 1.0 - theta;
    var r = state_axpy(state_zero(), dn.r3, -2.0);
    r = state_axpy(r, dn.r4, 2.0 * (u - 2.0 * theta));
    return state_axpy(r, dn.r5, 2.0 * (u * u - 4.0 * theta * u + theta * theta));
}

fn dp5_step(d: Discrete, y0: State, k1: State, h: f32, occupant: bool) -> TrialStep {
    let k2 = scenario_rhs(d, state_axpy(y0, k1, h * A21)).dy;
    let k3 = scenario_rhs(d, state_axpy(state_axpy(y0, k1, h * A31), k2, h * A32)).dy;
    var s = state_axpy(y0, k1, h * A41);
    s = state_axpy(s, k2, h * A42);
    let k4 = scenario_rhs(d, state_axpy(s, k3, h * A43)).dy;
    s = state_axpy(y0, k1, h * A51);
    s = state_axpy(s, k2, h * A52);
    s = state_axpy(s, k3, h * A53);
    let k5 = scenario_rhs(d, state_axpy(s, k4, h * A54)).dy;
    s = state_axpy(y0, k1, h * A61);
    s = state_axpy(s, k2, h * A62);
    s = state_axpy(s, k3, h * A63);
    s = state_axpy(s, k4, h * A64);
    let k6 = scenario_rhs(d, state_axpy(s, k5, h * A65)).dy;
    s = state_axpy(y0, k1, h * B1);
    s = state_axpy(s, k3, h * B3);
    s = state_axpy(s, k4, h * B4);
    s = state_axpy(s, k5, h * B5);
    let y1 = state_axpy(s, k6, h * B6);
    let last = scenario_rhs(d, y1);
    let k7 = last.dy;
    var increment = state_axpy(state_zero(), k1, h * B1);
    increment = state_axpy(increment, k3, h * B3);
    increment = state_axpy(increment, k4, h * B4);
    increment = state_axpy(increment, k5, h * B5);
    increment = state_axpy(increment, k6, h * B6);
    var e = state_axpy(state_zero(), k1, h * E1);
    e = state_axpy(e, k3, h * E3);
    e = state_axpy(e, k4, h * E4);
    e = state_axpy(e, k5, h * E5);
    e = state_axpy(e, k6, h * E6);
    e = state_axpy(e, k7, h * E7);
    let err = error_norm(y0, y1, e, occupant);
    var r5 = state_axpy(state_zero(), k1, h * D1);
    r5 = state_axpy(r5, k3, h * D3);
    r5 = state_axpy(r5, k4, h * D4);
    r5 = state_axpy(r5, k5, h * D5);
    r5 = state_axpy(r5, k6, h * D6);
    r5 = state_axpy(r5, k7, h * D7);
    return TrialStep(y1, k7, last.aux, err, dense_of_step(y0, increment, k1, k7, h, r5));
}

// Max over the components of |e_i| / (atol_g + rtol_g max(|y0_i|, |y1_i|)), g the component's
// group (STATE_GROUP in src/model/state.rs), the occupant's only with `occupant`.
fn error_norm(y0: State, y1: State, e: State, occupant: bool) -> f32 {
    var m = 0.0;
    var occ = 0.0;
    m = max(m, abs(e.x) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.x), abs(y1.x))));
    m = max(m, abs(e.vx) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.vx), abs(y1.vx))));
    m = max(m, abs(e.z) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.z), abs(y1.z))));
    m = max(m, abs(e.vz) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.vz), abs(y1.vz))));
    m = max(m, abs(e.th) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.th), abs(y1.th))));
    m = max(m, abs(e.om) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.om), abs(y1.om))));
    m = max(m, abs(e.xcl) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.xcl), abs(y1.xcl))));
    m = max(m, abs(e.vcl) / (p.atol[GROUP_VEHICLE] + max(p.rtol[GROUP_VEHICLE], RTOL_FLOOR) * max(abs(y0.vcl), abs(y1.vcl))));
    m = max(m, abs(e.wf) / (p.atol[GROUP_WHEELS] + max(p.rtol[GROUP_WHEELS], RTOL_FLOOR) * max(abs(y0.wf), abs(y1.wf))));
    m = max(m, abs(e.wr) / (p.atol[GROUP_WHEELS] + max(p.rtol[GROUP_WHEELS], RTOL_FLOOR) * max(abs(y0.wr), abs(y1.wr))));
    m = max(m, abs(e.tbf) / (p.atol[GROUP_WHEELS] + max(p.rtol[GROUP_WHEELS], RTOL_FLOOR) * max(abs(y0.tbf), abs(y1.tbf))));
    m = max(m, abs(e.tbr) / (p.atol[GROUP_WHEELS] + max(p.rtol[GROUP_WHEELS], RTOL_FLOOR) * max(abs(y0.tbr), abs(y1.tbr))));
    m = max(m, abs(e.uf) / (p.atol[GROUP_ACTUATORS] + max(p.rtol[GROUP_ACTUATORS], RTOL_FLOOR) * max(abs(y0.uf), abs(y1.uf))));
    m = max(m, abs(e.ur) / (p.atol[GROUP_ACTUATORS] + max(p.rtol[GROUP_ACTUATORS], RTOL_FLOOR) * max(abs(y0.ur), abs(y1.ur))));
    m = max(m, abs(e.e_rail_u) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_rail_u), abs(y1.e_rail_u))));
    m = max(m, abs(e.e_rail_l) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_rail_l), abs(y1.e_rail_l))));
    m = max(m, abs(e.e_bumper) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_bumper), abs(y1.e_bumper))));
    m = max(m, abs(e.e_tyre_f) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_tyre_f), abs(y1.e_tyre_f))));
    m = max(m, abs(e.e_tyre_r) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_tyre_r), abs(y1.e_tyre_r))));
    m = max(m, abs(e.e_susp) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_susp), abs(y1.e_susp))));
    m = max(m, abs(e.e_active) / (p.atol[GROUP_ENERGY] + max(p.rtol[GROUP_ENERGY], RTOL_FLOOR) * max(abs(y0.e_active), abs(y1.e_active))));
    occ = max(occ, abs(e.xi) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.xi), abs(y1.xi))));
    occ = max(occ, abs(e.th2) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.th2), abs(y1.th2))));
    occ = max(occ, abs(e.th3) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.th3), abs(y1.th3))));
    occ = max(occ, abs(e.vxi) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.vxi), abs(y1.vxi))));
    occ = max(occ, abs(e.om2) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.om2), abs(y1.om2))));
    occ = max(occ, abs(e.om3) / (p.atol[GROUP_OCCUPANT] + max(p.rtol[GROUP_OCCUPANT], RTOL_FLOOR) * max(abs(y0.om3), abs(y1.om3))));
    return select(m, max(m, occ), occupant);
}
