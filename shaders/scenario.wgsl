// Mirror of src/model/scenario.rs: vehicle, then the occupant it drives (one-way coupling).

fn scenario_rhs(d: Discrete, y: State) -> Deriv {
    let pitch = sincos(y.th);
    var r = vehicle_rhs(d, y, pitch);
    if (!pass_final_iteration() || d.occupant_on == 0u) {
        return r;
    }
    let drive = Drive(r.dy.vx, y.th, y.om, r.dy.om, pitch);
    let q = vec3<f32>(y.xi, y.th2, y.th3);
    let qd = vec3<f32>(y.vxi, y.om2, y.om3);
    let occ = occupant_rhs(drive, q, qd, pass_contact() && d.crash != 0u);
    r.dy.xi = qd.x;
    r.dy.th2 = qd.y;
    r.dy.th3 = qd.z;
    r.dy.vxi = occ.qdd.x;
    r.dy.om2 = occ.qdd.y;
    r.dy.om3 = occ.qdd.z;
    r.aux.occ = occ.aux;
    return r;
}
