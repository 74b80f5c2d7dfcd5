// Mirror of src/model/fuzzy.rs: the Mamdani under-pitch controller. The rule and set loops are
// unrolled (lavapipe counts every loop iteration of a dispatch); the centroid is summed in
// closed form, four segments of at most four linear pieces each.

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
    // The centroid's grid sums in closed form (see fuzzy.rs).
    let span = f32(grid_points - 1u);
    // The 16 pieces (four per segment) as one loop: lavapipe runs straight-line code in every
    // lane of every workgroup, UPC or not, but ends a loop no lane is in after one pass.
    var num = 0.0;
    var den = 0.0;
    let quarter = span * 0.25;
    for (var i = 0u; i < 16u; i++) {
        let j = i / 4u;
        let piece = i % 4u;
        let a = select(select(select(s0, s1, j == 1u), s2, j == 2u), s3, j == 3u);
        let b = select(select(select(s1, s2, j == 1u), s3, j == 2u), s4, j == 3u);
        let k = segment_kinks(a, b);
        let t0 = select(select(select(0.0, k.x, piece == 1u), k.y, piece == 2u), k.z, piece == 3u);
        let t1 = select(select(select(k.x, k.y, piece == 1u), k.z, piece == 2u), 1.0, piece == 3u);
        let part = centroid_piece(f32(j), t0, t1, a, b, span, quarter, i == 15u);
        den += part.x;
        num += part.y;
    }
    return select(0.0, num / den, den > 0.0);
}

// Segment (a, b)'s kinks in [0, 1], sorted: where min(a, 1 − t) and min(b, t) bend and cross.
fn segment_kinks(a: f32, b: f32) -> vec3<f32> {
    let cross = min(select(a, 1.0, a >= b), max(1.0 - b, 0.5));
    let k1 = clamp(1.0 - a, 0.0, 1.0);
    let k2 = clamp(b, 0.0, 1.0);
    let k3 = clamp(cross, 0.0, 1.0);
    let lo = min(min(k1, k2), k3);
    let hi = max(max(k1, k2), k3);
    let mid = max(min(k1, k2), min(max(k1, k2), k3));
    return vec3<f32>(lo, mid, hi);
}

// One linear piece [t0, t1) of segment j; `last` also takes the grid's end point.
fn centroid_piece(jt: f32, t0: f32, t1: f32, a: f32, b: f32, span: f32, quarter: f32, last: bool) -> vec2<f32> {
    let m = (t0 + t1) * 0.5;
    let upper = min(a, 1.0 - m) >= min(b, m);
    let line_upper = select(vec2<f32>(1.0, -1.0), vec2<f32>(a, 0.0), a <= 1.0 - m);
    let line_lower = select(vec2<f32>(b, 0.0), vec2<f32>(0.0, 1.0), m <= b);
    let line = select(line_lower, line_upper, upper);
    let g0 = ceil((jt + t0) * quarter);
    let g1 = ceil((jt + t1) * quarter) + select(0.0, 1.0, last);
    return grid_series(g0, g1, jt, line.x, line.y, span);
}

// (Σ μ_g, Σ y_g μ_g) over g0 ≤ g < g1 for μ = α + β t.
fn grid_series(g0: f32, g1: f32, j: f32, alpha: f32, beta: f32, span: f32) -> vec2<f32> {
    let n = max(g1 - g0, 0.0);
    let sum_k = n * (n - 1.0) * 0.5;
    let sum_k2 = sum_k * (2.0 * n - 1.0) / 3.0;
    let step_t = 4.0 / span;
    let step_y = 2.0 / span;
    let mu0 = alpha + beta * (g0 * step_t - j);
    let dmu = beta * step_t;
    let y0 = (2.0 * g0 - span) / span;
    let den = n * mu0 + dmu * sum_k;
    let num = n * mu0 * y0 + (mu0 * step_y + dmu * y0) * sum_k + dmu * step_y * sum_k2;
    return vec2<f32>(den, num);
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
