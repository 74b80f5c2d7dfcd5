// GENERATED from the Rust definitions by src/gpu/vocabulary.rs: do not edit.
// tests/wgsl_vocabulary.rs proves this file current; `CRASHSWEEP_BLESS=1 cargo test --release --test integration wgsl_vocabulary` rewrites it.

// schedule phases (src/model/schedule.rs)
const PHASE_PRECRASH: u32 = 0u;
const PHASE_CRASH: u32 = 1u;
const PHASE_POST: u32 = 2u;
const PHASE_DONE: u32 = 3u;

// the adaptive solver's event and peak searches (src/model/events.rs, observe.rs)
const EVENT_BISECTIONS: u32 = 12u;
const PEAK_SAMPLES: u32 = 8u;
const PEAK_GOLDEN_STEPS: u32 = 20u;

// error-control groups of the state (src/model/state.rs)
const GROUP_VEHICLE: u32 = 0u;
const GROUP_WHEELS: u32 = 1u;
const GROUP_ACTUATORS: u32 = 2u;
const GROUP_ENERGY: u32 = 3u;
const GROUP_OCCUPANT: u32 = 4u;

// one-sided occupant contacts (src/model/occupant.rs)
const CONTACTS: u32 = 6u;

// how an axle meets the road (src/model/vehicle.rs)
const AXLE_FREE: u32 = 0u;
const AXLE_SLIDE: u32 = 1u;
const AXLE_WHEEL: u32 = 2u;

// risk-curve kinds (src/model/risk.rs)
const RISK_LOGNORMAL: u32 = 0u;
const RISK_LOGISTIC: u32 = 1u;
const RISK_WEIBULL: u32 = 2u;
const RISK_THRESHOLD: u32 = 3u;

// criterion indices of risks and limits (src/model/risk.rs)
const CRITERION_HIC15: u32 = 0u;
const CRITERION_BRIC: u32 = 1u;
const CRITERION_HEAD_ANG_ACC: u32 = 2u;
const CRITERION_CHEST_CLIP: u32 = 3u;
const CRITERION_ASI: u32 = 4u;

// criteria ring buffers, in samples (src/model/criteria.rs)
const HIC_RING: u32 = 64u;
const CLIP_RING: u32 = 16u;
const ASI_RING: u32 = 128u;

// fuzzy sets per UPC input (src/model/fuzzy.rs)
const FUZZY_SETS: u32 = 5u;

// time-history channels (src/model/history.rs)
const HISTORY_CHANNELS: u32 = 40u;

// Which part of the schedule a pipeline runs (`override PASS`, src/gpu/batch.rs).
// the whole schedule in one kernel (the reference)
const PASS_ALL: u32 = 0u;

// the speed solve's non-final pre-crash iterations: the vehicle alone, nothing observed
const PASS_SOLVE: u32 = 1u;

// the final iteration's pre-crash phase: occupant and observation, no contact
const PASS_PRECRASH: u32 = 2u;

// from contact to the end
const PASS_CONTACT: u32 = 3u;

// The flat struct of src/gpu/batch.rs, member for member.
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

// The batch kernel's bindings (src/gpu/bindings.rs: the host's layout and bind group
// come from the same table).
@group(0) @binding(0) var<storage, read> params_in: array<Params>;
@group(0) @binding(1) var<storage, read_write> sims: array<Sim>;
@group(0) @binding(2) var<storage, read_write> outputs: array<Outputs>;
@group(0) @binding(3) var<storage, read_write> history: array<f32>;
@group(0) @binding(4) var<storage, read_write> unfinished: atomic<u32>;
@group(0) @binding(5) var<uniform> ctl: Control;
@group(0) @binding(6) var<storage, read_write> rings: array<Rings>;
