// Mirror of src/model/sim.rs: what one scenario carries between steps (`Sim` lives in a storage
// buffer between dispatches). The recorder has no mirror: kernel.wgsl's `record` writes rows.

struct Sim {
    y: State,
    d: Discrete,
    out: Outputs,
    tick: u32,
    phase: u32,
    iteration: u32,
    v0_mps: f32,
    v0_prev_mps: f32,
    err_prev_mps: f32,
    err_before_mps: f32,
    v0_lo_mps: f32,
    v0_hi_mps: f32,
    energy_initial_j: f32,
    cr: Criteria,
    final_run: u32,
    h_ticks: f32,
    err_prev: f32,
    k1: State,
    fsal: u32,
    fresh: u32,
    land_tick: u32,
    cross_tick: u32,
    observed_tick: u32,
}
