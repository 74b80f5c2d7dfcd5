// Mirror of src/model/rk4.rs: the classical RK4 step of the fixed schedule.

// The last three RK4 stages, given the first (whose observables are used, and dropped, before
// these run: keeping them alive across three right-hand sides costs registers).
fn rk4_rest(d: Discrete, y: State, k1: State, h: f32) -> State {
    let half = h * 0.5;
    let k2 = scenario_rhs(d, state_axpy(y, k1, half));
    let k3 = scenario_rhs(d, state_axpy(y, k2.dy, half));
    let k4 = scenario_rhs(d, state_axpy(y, k3.dy, h));
    return state_rk4(y, k1, k2.dy, k3.dy, k4.dy, h);
}
