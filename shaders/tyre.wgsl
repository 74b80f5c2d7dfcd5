// Mirror of src/model/tyre.rs (burckhardt_mu_f64 is the host's, for resolving mu_slide).

fn burckhardt_mu(slip: f32) -> f32 {
    let s = abs(slip);
    let mu = p.burckhardt_c1 * (1.0 - exp(-p.burckhardt_c2 * s)) - p.burckhardt_c3 * s;
    return sign(slip) * mu;
}

fn wheel_slip(vx: f32, omega: f32) -> f32 {
    return (vx - omega * p.wheel_radius_m) / max(abs(vx), p.slip_speed_floor_mps);
}

fn sliding_force(mu: f32, normal_n: f32, vx: f32) -> f32 {
    return mu * normal_n * tanh(vx / p.slide_speed_mps);
}

fn effective_brake_torque(torque_nm: f32, omega: f32) -> f32 {
    return torque_nm * clamp(omega * p.wheel_radius_m / p.slip_speed_floor_mps, 0.0, 1.0);
}

fn wheel_spin_acc(force_n: f32, torque_nm: f32) -> f32 {
    return (p.wheel_radius_m * force_n - torque_nm) / p.wheel_inertia_kgm2;
}
