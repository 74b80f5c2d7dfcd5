// Mirror of src/model/fuzzy.rs: the Mamdani under-pitch controller. The rule and set loops are
// unrolled (lavapipe counts every loop iteration of a dispatch); the grid loop remains.

// FUZZY_SETS: constants.wgsl (generated).

fn fuzzy_membership(i: u32, x: f32) -> f32 {
    let centre = -1.0 + 0.5 * f32(i);
    let tri = max(1.0 - abs(x - centre) * 2.0, 0.0);
    let left_shoulder = i == 0u && x <= -1.0;
    let right_shoulder = i == FUZZY_SETS - 1u && x >= 1.0;
    return select(tri, 1.0, left_shoulder || right_shoulder);
}

fn fuzzy_output(e_norm: f32, rate_norm: f32, grid_points: u32) -> f32 {
    let e = clamp(e_norm, -1.0, 1.0);
    let r = clamp(rate_norm, -1.0, 1.0);
    let e0 = fuzzy_membership(0u, e);
    let e1 = fuzzy_membership(1u, e);
    let e2 = fuzzy_membership(2u, e);
    let e3 = fuzzy_membership(3u, e);
    let e4 = fuzzy_membership(4u, e);
    let r0 = fuzzy_membership(0u, r);
    let r1 = fuzzy_membership(1u, r);
    let r2 = fuzzy_membership(2u, r);
    let r3 = fuzzy_membership(3u, r);
    let r4 = fuzzy_membership(4u, r);
    // Output set k = clamp(i + j, 2, 6) - 2; max over the rules that fire it.
    let s0 = max(max(max(min(e0, r0), min(e0, r1)), max(min(e0, r2), min(e1, r0))), max(min(e1, r1), min(e2, r0)));
    let s1 = max(max(min(e0, r3), min(e1, r2)), max(min(e2, r1), min(e3, r0)));
    let s2 = max(max(max(min(e0, r4), min(e1, r3)), max(min(e2, r2), min(e3, r1))), min(e4, r0));
    let s3 = max(max(min(e1, r4), min(e2, r3)), max(min(e3, r2), min(e4, r1)));
    let s4 = max(max(max(min(e2, r4), min(e3, r3)), max(min(e4, r2), min(e3, r4))), max(min(e4, r3), min(e4, r4)));
    var num = 0.0;
    var den = 0.0;
    let span = f32(grid_points - 1u);
    let range = active_grid(array<f32, FUZZY_SETS>(s0, s1, s2, s3, s4), grid_points);
    for (var g = range.x; g < range.y; g++) {
        let y = (f32(2u * g) - span) / span;
        var mu = 0.0;
        mu = max(mu, min(s0, fuzzy_membership(0u, y)));
        mu = max(mu, min(s1, fuzzy_membership(1u, y)));
        mu = max(mu, min(s2, fuzzy_membership(2u, y)));
        mu = max(mu, min(s3, fuzzy_membership(3u, y)));
        mu = max(mu, min(s4, fuzzy_membership(4u, y)));
        num += y * mu;
        den += mu;
    }
    return select(0.0, num / den, den > 0.0);
}

// The grid points [x, y) where a fired output set can be above 0 (the rest add zeros).
fn active_grid(strength: array<f32, FUZZY_SETS>, grid_points: u32) -> vec2<u32> {
    var k_lo = FUZZY_SETS;
    var k_hi = 0u;
    for (var k = 0u; k < FUZZY_SETS; k++) {
        let fired = strength[k] > 0.0;
        k_lo = select(k_lo, min(k_lo, k), fired);
        k_hi = select(k_hi, max(k_hi, k + 1u), fired);
    }
    let span = grid_points - 1u;
    let lo = (max(k_lo, 1u) - 1u) * span / 4u;
    let hi = min((k_hi * span + 3u) / 4u, span) + 1u;
    return select(vec2<u32>(lo, hi), vec2<u32>(0u, 0u), k_lo >= k_hi);
}

fn travel_cut(demand_n: f32, travel_m: f32, limit_m: f32) -> f32 {
    let past = (travel_m >= limit_m && demand_n > 0.0) || (travel_m <= -limit_m && demand_n < 0.0);
    return select(demand_n, 0.0, past);
}

// (u_f, u_r) demands.
fn upc_sample(z: f32, th: f32, om: f32) -> vec2<f32> {
    let e = (th - p.upc_pitch_ref_rad) / p.upc_pitch_scale_rad;
    let r = om / p.upc_rate_scale_radps;
    let u = fuzzy_output(e, r, p.upc_grid_points) * p.upc_force_max_n;
    let fmax = p.upc_force_max_n;
    let uf = clamp(u, -fmax, fmax);
    let limit = p.susp_travel_m;
    let a = sincos(th);
    return vec2<f32>(travel_cut(uf, front_travel(z, a), limit), travel_cut(-uf, rear_travel(z, a), limit));
}
