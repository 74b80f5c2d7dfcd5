// The batch kernels (host side: src/gpu/batch.rs): one invocation per scenario. `init` runs
// sim_new; `advance` runs at most ctl.max_steps RK4 steps and keeps the Sim in its buffer, so no
// dispatch runs long and the host can report progress between dispatches.

struct Control {
    count: u32,
    max_steps: u32,
    record_count: u32,
    record_every: u32,
    record_rows: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<storage, read> params_in: array<Params>;
@group(0) @binding(1) var<storage, read_write> sims: array<Sim>;
@group(0) @binding(2) var<storage, read_write> outputs: array<Outputs>;
@group(0) @binding(3) var<storage, read_write> history: array<f32>;
@group(0) @binding(4) var<storage, read_write> unfinished: atomic<u32>;
@group(0) @binding(5) var<uniform> ctl: Control;
@group(0) @binding(6) var<storage, read_write> rings: array<Rings>;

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

// Whether this pipeline is the speed-solve pass: it runs only the non-final pre-crash
// iterations of the initial-speed solve, which integrate the vehicle alone, before contact,
// observing nothing (integrate.rs skips the same work by branching). lavapipe runs both sides of
// every branch under a lane mask, so the general kernel would pay for the occupant, the contact
// and the observation in every one of those steps; this specialisation compiles them out. The
// host runs it first, then the general kernel (src/gpu/batch.rs).
override SOLVE_PASS: bool = false;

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
    if (sim.phase == PHASE_DONE || (SOLVE_PASS && sim.d.occupant_on != 0u)) {
        return;
    }
    scenario = i;
    p = params_in[i];
    let done = sim_advance(&sim, ctl.max_steps);
    sims[i] = sim;
    if (SOLVE_PASS) {
        // Unfinished here means still in the solve's non-final iterations.
        if (sim.d.occupant_on == 0u) {
            atomicAdd(&unfinished, 1u);
        }
    } else if (done) {
        outputs[i] = sim.out;
    } else {
        atomicAdd(&unfinished, 1u);
    }
}
