// Mirror of src/model/curve.rs: piecewise-linear loading curves and their unloading.

// F_load(d): the breakpoint table as a fixed sum of clamped segments, unrolled (no loop: every
// loop iteration counts against lavapipe's per-dispatch loop limit).
fn curve_load(force0_n: f32, defl_m: array<f32, 8>, slope_npm: array<f32, 8>, d: f32) -> f32 {
    var f = force0_n;
    f += slope_npm[0] * clamp(d - defl_m[0], 0.0, defl_m[1] - defl_m[0]);
    f += slope_npm[1] * clamp(d - defl_m[1], 0.0, defl_m[2] - defl_m[1]);
    f += slope_npm[2] * clamp(d - defl_m[2], 0.0, defl_m[3] - defl_m[2]);
    f += slope_npm[3] * clamp(d - defl_m[3], 0.0, defl_m[4] - defl_m[3]);
    f += slope_npm[4] * clamp(d - defl_m[4], 0.0, defl_m[5] - defl_m[4]);
    f += slope_npm[5] * clamp(d - defl_m[5], 0.0, defl_m[6] - defl_m[5]);
    f += slope_npm[6] * clamp(d - defl_m[6], 0.0, defl_m[7] - defl_m[6]);
    return f + slope_npm[7] * max(d - defl_m[7], 0.0);
}

// Loading at a new maximum, else down the unloading line; never in tension, none before contact.
fn curve_force(force0_n: f32, defl_m: array<f32, 8>, slope_npm: array<f32, 8>, unload_npm: f32, d: f32, d_max: f32) -> f32 {
    if (d <= 0.0) {
        return 0.0;
    }
    if (d >= d_max) {
        return curve_load(force0_n, defl_m, slope_npm, d);
    }
    let f_top = curve_load(force0_n, defl_m, slope_npm, d_max);
    return max(f_top - unload_npm * (d_max - d), 0.0);
}
