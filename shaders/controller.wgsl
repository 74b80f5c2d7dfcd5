// Mirror of src/model/controller.rs: the adaptive solver's step-size controller, the PI formula
// and its policy in whole ticks. PI_BETA, SAFETY, GROW_MAX, SHRINK_MAX, ERR_FLOOR: tableaux.wgsl
// (generated).

fn pi_grow(err: f32, err_prev: f32, alpha: f32) -> f32 {
    let e = max(err, 1e-12);
    let fac = pow(e, alpha) / pow(err_prev, PI_BETA) / SAFETY;
    return 1.0 / clamp(fac, 1.0 / GROW_MAX, SHRINK_MAX);
}

fn pi_shrink(err: f32, alpha: f32) -> f32 {
    let fac = pow(err, alpha) / SAFETY;
    return 1.0 / min(fac, SHRINK_MAX);
}

fn wanted_ticks(h_ticks: f32) -> u32 {
    let wanted = clamp(floor(h_ticks), 1.0, f32(p.dt_max_ticks));
    return u32(wanted);
}

fn forced_accept(crossing: bool, n: u32) -> bool {
    return crossing || n == 1u;
}

fn rejected_ticks(n: u32, err: f32, alpha: f32) -> f32 {
    let shrink = select(pi_shrink(err, alpha), 0.2, !is_finite_f32(err));
    return max(f32(n) * shrink, 1.0);
}

fn accepted_ticks(n: u32, err: f32, err_prev: f32, h_ticks: f32, clipped: bool, alpha: f32) -> f32 {
    let grow = pi_grow(err, err_prev, alpha);
    let proposal = f32(n) * grow;
    return select(proposal, max(proposal, h_ticks), clipped && grow >= 1.0);
}

fn err_memory(err: f32) -> f32 {
    return max(err, ERR_FLOOR);
}
