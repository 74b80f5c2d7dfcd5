// Mirror of src/model/rails.rs: rail attachment geometry and rail forces.

// l (cos th - 1) as -l sin^2 th / (1 + cos th): no cancellation near th = 0.
fn chord_drop(l: f32, a: vec2<f32>) -> f32 {
    return -l * a.x * a.x / (1.0 + a.y);
}

fn moment_arm_upper(a: vec2<f32>) -> f32 {
    let e1 = p.e1_m * a.y;
    let lf = p.l_f_m * a.x;
    return select(e1 - lf, e1 + lf, p.d1_mode == D1_MODE_PAPER);
}

fn moment_arm_lower(a: vec2<f32>) -> f32 {
    return p.e2_m * a.y + p.l_f_m * a.x;
}

fn upper_rail_deflection(x: f32, a: vec2<f32>, gap: f32) -> f32 {
    return x + p.e1_m * a.x + chord_drop(p.l_f_m, a) - gap;
}

fn lower_rail_deflection(x: f32, x_cl: f32, a: vec2<f32>) -> f32 {
    return x - x_cl - p.e2_m * a.x + chord_drop(p.l_f_m, a);
}

fn upper_rail_gap() -> f32 {
    return p.upper_gap_m + select(0.0, p.bumper_stroke_m, p.eb_on != 0u);
}

fn upper_rail_force(d: f32, d_max: f32) -> f32 {
    return curve_force(p.rail_upper_force0_n, p.rail_upper_defl_m, p.rail_upper_slope_npm, p.rail_unload_npm, d, d_max);
}

fn lower_rail_force(d: f32, d_max: f32) -> f32 {
    return curve_force(p.rail_lower_force0_n, p.rail_lower_defl_m, p.rail_lower_slope_npm, p.rail_unload_npm, d, d_max);
}
