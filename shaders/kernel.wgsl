// The batch kernels (host side: src/gpu/batch.rs): one invocation per scenario. `init` runs
// sim_new; `advance` runs at most ctl.max_steps RK4 steps and keeps the Sim in its buffer, so no
// dispatch runs long and the host can report progress between dispatches.

// The Control uniform and the bindings (params_in, sims, outputs, history, unfinished, ctl,
// rings): constants.wgsl (generated from src/gpu/batch.rs and src/gpu/bindings.rs).

// The scenario's parameters, read once per dispatch; every model function reads them here.
var<private> p: Params;
var<private> scenario: u32;

// Invocations per workgroup, set by the host per adapter: 64 on GPUs (two warps / one
// wavefront), 16 on lavapipe, whose threads each run a workgroup as 8-wide SIMD (measured 20 %
// faster than 64 there).
override WORKGROUP_SIZE: u32 = 64u;

// Whether this pipeline records histories at all: a pipeline constant, so the batches that record
// nothing run a kernel without the history writes (their mere presence slows lavapipe ~1.6x).
override RECORD_HISTORY: bool = false;

// Which part of the schedule this pipeline runs: a pipeline constant. lavapipe runs both sides of
// every branch under a lane mask (Mesa's gallivm never jumps over an if), so one kernel for the
// whole schedule pays, in every step, for all the work any phase needs. The host runs the three
// specialised passes in turn (src/gpu/batch.rs); each compiles out what its part cannot reach,
// which integrate.rs skips by branching. PASS_ALL is the whole schedule in one kernel; the
// PASS_* values are generated into constants.wgsl.
override PASS: u32 = 0u;

// The solve's non-final iterations can occur in this pass.
fn pass_solve() -> bool {
    return PASS == PASS_ALL || PASS == PASS_SOLVE;
}

// The final iteration's work (occupant, observation) can occur in this pass.
fn pass_final_iteration() -> bool {
    return PASS != PASS_SOLVE;
}

// Contact can occur in this pass.
fn pass_contact() -> bool {
    return PASS == PASS_ALL || PASS == PASS_CONTACT;
}

// The pre-crash phase can occur in this pass.
fn pass_precrash() -> bool {
    return PASS != PASS_CONTACT;
}

// Which integrator this pipeline runs: a pipeline constant (the host builds the pipelines for
// the batch's `Params::method`), so the RK4 kernel carries none of the adaptive solver's work
// and the adaptive one none of RK4's (lavapipe would run both under a lane mask).
override ADAPTIVE: bool = false;

// The batch's `Params::precrash_pair` is PRECRASH_PAIR_BS3: a pipeline constant like ADAPTIVE
// (the host refuses a batch that mixes pairs), so each pass compiles in only the pairs it can
// reach.
override PRECRASH_BS3: bool = true;

// A Dormand–Prince step can occur in this pass: after contact, or before it with the batch's
// pair DP5.
fn dp5_reachable() -> bool {
    return pass_contact() || !PRECRASH_BS3;
}

// The scenario has steps left in this pass. One cut short at the step cap is left to the pass
// that finishes scenarios.
fn pass_wants(sim: ptr<function, Sim>) -> bool {
    if (((*sim).out.status & STATUS_STEP_CAP) != 0u) {
        return pass_contact() && (*sim).phase != PHASE_DONE;
    }
    let precrash = (*sim).phase == PHASE_PRECRASH;
    if (PASS == PASS_SOLVE) {
        return precrash && (*sim).d.occupant_on == 0u;
    } else if (PASS == PASS_PRECRASH) {
        return precrash;
    }
    return (*sim).phase != PHASE_DONE;
}

// Recorder: history rows of the first ctl.record_count scenarios, every record_every-th sample.
fn record(sample: u32, t: f32, y: State, aux: Aux) {
    if (!RECORD_HISTORY) {
        return;
    }
    if (scenario >= ctl.record_count || sample % ctl.record_every != 0u) {
        return;
    }
    let row = sample / ctl.record_every;
    if (row >= ctl.record_rows) {
        return;
    }
    history_channels((scenario * ctl.record_rows + row) * HISTORY_CHANNELS, t, y, aux);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn init(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= ctl.count) {
        return;
    }
    scenario = i;
    p = params_in[i];
    var sim: Sim;
    sim_new(&sim);
    sims[i] = sim;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= ctl.count) {
        return;
    }
    var sim = sims[i];
    if (!pass_wants(&sim)) {
        return;
    }
    scenario = i;
    p = params_in[i];
    let done = sim_advance(&sim, ctl.max_steps);
    sims[i] = sim;
    if (done) {
        outputs[i] = sim.out;
    }
    if (pass_wants(&sim)) {
        atomicAdd(&unfinished, 1u);
    }
}
