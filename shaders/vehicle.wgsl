// Mirror of src/model/vehicle.rs: the vehicle's right-hand side and the energy-balance powers.

// AXLE_*: constants.wgsl (generated).

struct AxleOut {
    force_n: f32,
    omega_dot: f32,
    power_w: f32,
    slip: f32,
}

fn axle_regime(d: Discrete, front: bool) -> u32 {
    let locked = select(d.locked_rear, d.locked_front, front) != 0u;
    if (p.abs_on == 0u || (front && d.front_at_barrier != 0u)) {
        return AXLE_FREE;
    } else if (locked || p.abs_model == ABS_MODEL_IDEAL) {
        return AXLE_SLIDE;
    }
    return AXLE_WHEEL;
}

fn axle_tyre(regime: u32, locked: bool, vx: f32, v_contact: f32, omega: f32, torque_nm: f32, normal_n: f32) -> AxleOut {
    var out = AxleOut(0.0, 0.0, 0.0, 0.0);
    if (regime == AXLE_SLIDE) {
        let mu = select(p.mu_abs_ideal, p.mu_slide, locked);
        out.force_n = sliding_force(mu, normal_n, vx);
        out.power_w = out.force_n * v_contact;
        out.slip = select(0.0, 1.0, locked);
    } else if (regime == AXLE_WHEEL) {
        out.slip = wheel_slip(vx, omega);
        out.force_n = burckhardt_mu(out.slip) * normal_n;
        let t_eff = effective_brake_torque(torque_nm, omega);
        out.omega_dot = wheel_spin_acc(out.force_n, t_eff);
        out.power_w = out.force_n * (v_contact - omega * p.wheel_radius_m) + t_eff * omega;
    }
    return out;
}

fn cross_member_free(d: Discrete) -> bool {
    return p.eb_on != 0u && d.crash != 0u && d.bottomed == 0u;
}

fn kinetic_energy(d: Discrete, y: State) -> f32 {
    let body = p.mass_kg * (y.vx * y.vx + y.vz * y.vz) + p.iyy_kgm2 * y.om * y.om;
    let wheels = p.wheel_inertia_kgm2 * (y.wf * y.wf + y.wr * y.wr);
    let cl = select(0.0, p.cross_member_mass_kg * y.vcl * y.vcl, cross_member_free(d));
    return 0.5 * (body + wheels + cl);
}

// The actuators' lags towards the held controller outputs (the terms a controller sample
// changes), written into dy.
fn actuator_rates(d: Discrete, y: State, dy_in: State) -> State {
    var dy = dy_in;
    let front = axle_regime(d, true) == AXLE_WHEEL;
    let rear = axle_regime(d, false) == AXLE_WHEEL;
    dy.tbf = select(0.0, (d.abs_front.torque_cmd_nm - y.tbf) / p.brake_lag_s, front);
    dy.tbr = select(0.0, (d.abs_rear.torque_cmd_nm - y.tbr) / p.brake_lag_s, rear);
    dy.uf = (d.upc_demand_front_n - y.uf) / p.upc_lag_s;
    dy.ur = (d.upc_demand_rear_n - y.ur) / p.upc_lag_s;
    return dy;
}

fn vehicle_rhs(d: Discrete, y: State, pitch: vec2<f32>) -> Deriv {
    let x = y.x;
    let vx = y.vx;
    let z = y.z;
    let vz = y.vz;
    let om = y.om;
    var dy = state_zero();
    var aux: Aux;

    // Front-end rails: only after contact, and until they are switched off.
    let crash = pass_contact() && d.crash != 0u;
    if (crash) {
        aux.defl_upper_m = upper_rail_deflection(x, pitch, upper_rail_gap());
        aux.defl_lower_m = lower_rail_deflection(x, y.xcl, pitch);
    }
    if (crash && d.rails_on != 0u) {
        aux.rail_upper_n = upper_rail_force(aux.defl_upper_m, d.max_defl_upper_m);
        aux.rail_lower_n = lower_rail_force(aux.defl_lower_m, d.max_defl_lower_m);
    }
    let fu = aux.rail_upper_n;
    let fl = aux.rail_lower_n;
    let d1 = moment_arm_upper(pitch);
    let d2 = moment_arm_lower(pitch);

    // Extendable bumper.
    let free_cl = cross_member_free(d);
    let vcl = select(0.0, y.vcl, free_cl);
    let damper = p.bumper_damping_nspm * vcl;

    // Suspension and tyre loads.
    let fs = suspension_forces(z, vz, pitch, om, y.uf, y.ur);
    let fsf = fs.x;
    let fsr = fs.y;
    aux.susp_front_n = fsf;
    aux.susp_rear_n = fsr;
    aux.normal_front_n = p.static_load_front_n - fsf;
    aux.normal_rear_n = p.static_load_rear_n - fsr;

    // Tyres, wheels, brakes.
    let arm = p.cg_height_m + z;
    let v_contact = vx - arm * om;
    let front = axle_tyre(axle_regime(d, true), d.locked_front != 0u, vx, v_contact, y.wf, y.tbf, aux.normal_front_n);
    let rear = axle_tyre(axle_regime(d, false), d.locked_rear != 0u, vx, v_contact, y.wr, y.tbr, aux.normal_rear_n);
    aux.tyre_front_n = front.force_n;
    aux.tyre_rear_n = rear.force_n;
    aux.slip_front = front.slip;
    aux.slip_rear = rear.slip;
    let fb = front.force_n + rear.force_n;

    // Equations of motion.
    let lf = p.l_f_m;
    let lr = p.l_r_m;
    let ax = -(fu + fl + fb) / p.mass_kg;
    let az = -(fsf + fsr) / p.mass_kg;
    let ath = (fsf * lf - fsr * lr - fu * d1 + fl * d2 + fb * arm) / p.iyy_kgm2;
    aux.decel_mps2 = -ax;
    aux.pitch_acc_radps2 = ath;
    dy.x = vx;
    dy.vx = ax;
    dy.z = vz;
    dy.vz = az;
    dy.th = om;
    dy.om = ath;
    dy.xcl = vcl;
    dy.vcl = select(0.0, (fl - damper) / p.cross_member_mass_kg, free_cl);
    dy.wf = front.omega_dot;
    dy.wr = rear.omega_dot;
    dy = actuator_rates(d, y, dy);

    // Powers absorbed.
    let vf = vz - lf * om;
    let vr = vz + lr * om;
    dy.e_rail_u = fu * (vx + d1 * om);
    dy.e_rail_l = fl * (vx - vcl - d2 * om);
    dy.e_bumper = damper * vcl;
    dy.e_tyre_f = front.power_w;
    dy.e_tyre_r = rear.power_w;
    dy.e_susp = fsf * vf + fsr * vr;
    dy.e_active = y.uf * vf + y.ur * vr;
    return Deriv(dy, aux);
}
