// Mirror of src/model/abs.rs: the sampled slip-tracking ABS channel.

struct AbsChannel {
    torque_cmd_nm: f32,
    integral_rad: f32,
}

fn abs_sample(ch: AbsChannel, vx: f32, omega: f32, normal_n: f32, torque_max_nm: f32) -> AbsChannel {
    let r = p.wheel_radius_m;
    let slip_target = p.abs_target_slip;
    let err = omega - (1.0 - slip_target) * vx / r;
    let feed = r * burckhardt_mu(slip_target) * normal_n;
    let integral = ch.integral_rad + err * p.controller_period_s;
    let raw = feed + p.abs_kp_nms * err + p.abs_ki_nm * integral;
    let cmd = clamp(raw, 0.0, torque_max_nm);
    let winding = (raw > torque_max_nm && err > 0.0) || (raw < 0.0 && err < 0.0);
    return AbsChannel(cmd, select(integral, ch.integral_rad, winding));
}
