// Mirror of src/model/bs3.rs: the Bogacki–Shampine 3(2) pair (FSAL) the adaptive solver takes
// before contact with `precrash_pair = "bs3"`, in dp5_step's form; its continuous extension is
// the cubic Hermite one, Dormand–Prince's Dense with r5 = 0. The tableau (BS3_*): tableaux.wgsl
// (generated).

fn bs3_step(d: Discrete, y0: State, k1: State, h: f32, occupant: bool) -> TrialStep {
    let k2 = scenario_rhs(d, state_axpy(y0, k1, h * BS3_A21)).dy;
    let k3 = scenario_rhs(d, state_axpy(y0, k2, h * BS3_A32)).dy;
    var s = state_axpy(y0, k1, h * BS3_B1);
    s = state_axpy(s, k2, h * BS3_B2);
    let y1 = state_axpy(s, k3, h * BS3_B3);
    let last = scenario_rhs(d, y1);
    let k4 = last.dy;
    var increment = state_axpy(state_zero(), k1, h * BS3_B1);
    increment = state_axpy(increment, k2, h * BS3_B2);
    increment = state_axpy(increment, k3, h * BS3_B3);
    var e = state_axpy(state_zero(), k1, h * BS3_E1);
    e = state_axpy(e, k2, h * BS3_E2);
    e = state_axpy(e, k3, h * BS3_E3);
    e = state_axpy(e, k4, h * BS3_E4);
    let err = error_norm(y0, y1, e, occupant);
    return TrialStep(y1, k4, last.aux, err, dense_of_step(y0, increment, k1, k4, h, state_zero()));
}
