//! Under-pitch control: a Mamdani fuzzy controller (paper: "fuzzy logic"; rules assumed).
//!
//! Inputs: pitch error e = (θ − θ_ref)/scale and pitch rate θ̇/scale, clamped to [−1, 1]. Five
//! triangular sets per variable (NB NS ZE PS PB at −1, −0.5, 0, 0.5, 1; the outer two shoulders).
//! Rule: output set = clamp(i_e + i_ė, −2, 2). Min for AND, max aggregation, centroid on a fixed
//! grid. Positive output pushes the nose up (front actuator up, rear down).

use super::params::Params;
use super::real::*;
use super::suspension::{front_travel, rear_travel};

pub const FUZZY_SETS: usize = 5;

/// Membership of x in set i (0 = NB … 4 = PB); half-width 0.5, shoulders outside [−1, 1].
#[inline]
pub fn fuzzy_membership<T: Real>(i: usize, x: T) -> T {
    let centre = to_real::<T>(-1.0) + to_real::<T>(0.5) * T::of_u32(i as u32);
    let tri = max(T::one() - abs(x - centre) * to_real(2.0), T::zero());
    let left_shoulder = i == 0 && x <= to_real(-1.0);
    let right_shoulder = i == FUZZY_SETS - 1 && x >= T::one();
    select(tri, T::one(), left_shoulder || right_shoulder)
}

/// Controller output U ∈ [−1, 1] for normalised inputs (odd: U(−e, −ė) = −U(e, ė)).
pub fn fuzzy_output<T: Real>(e_norm: T, rate_norm: T, grid_points: u32) -> T {
    let e = clamp(e_norm, -T::one(), T::one());
    let r = clamp(rate_norm, -T::one(), T::one());
    let mut strength = [T::zero(); FUZZY_SETS];
    for i in 0..FUZZY_SETS {
        let me = fuzzy_membership(i, e);
        for j in 0..FUZZY_SETS {
            let k = (i + j).clamp(2, 6) - 2;
            strength[k] = max(strength[k], min(me, fuzzy_membership(j, r)));
        }
    }
    // The centroid over the grid y_g = (2g − (n−1))/(n−1), g = 0 … n−1, summed in closed form:
    // with u = 2(y + 1) ∈ [0, 4], set k's membership is max(1 − |u − k|, 0), so on u ∈ [j, j+1]
    // only sets j and j+1 can be nonzero and the aggregate is piecewise linear with at most
    // four pieces. Summing each piece's grid points as arithmetic series gives the grid sums
    // (to rounding) in a few dozen operations where the grid loop took n × 5 memberships: the
    // loop was most of a UPC sample's cost, on lavapipe in every lane of a UPC workgroup.
    let span = T::of_u32(grid_points - 1);
    let quarter = span * to_real(0.25);
    let mut num = T::zero();
    let mut den = T::zero();
    for j in 0..FUZZY_SETS - 1 {
        let (a, b) = (strength[j], strength[j + 1]);
        // Neither set fired: μ is 0 on the whole segment and adds exactly nothing. (The WGSL
        // twin sums it: a lane mask would save nothing there.)
        if a <= T::zero() && b <= T::zero() {
            continue;
        }
        let k = segment_kinks(a, b);
        let edges = [T::zero(), k[0], k[1], k[2], T::one()];
        for piece in 0..4 {
            let last = j == FUZZY_SETS - 2 && piece == 3;
            let (t0, t1) = (edges[piece], edges[piece + 1]);
            let (d, n) = centroid_piece(T::of_u32(j as u32), t0, t1, a, b, span, quarter, last);
            den += d;
            num += n;
        }
    }
    select(T::zero(), num / den, den > T::zero())
}

/// Segment (a, b)'s kinks in [0, 1], sorted: on u ∈ [j, j+1], t = u − j, the aggregate is
/// μ(t) = max(min(a, 1 − t), min(b, t)) (a, b: the strengths of sets j and j+1), whose terms
/// bend at 1 − a and b and cross once (the first is non-increasing, the second non-decreasing).
#[inline]
pub fn segment_kinks<T: Real>(a: T, b: T) -> [T; 3] {
    let one = T::one();
    let cross = min(select(a, one, a >= b), max(one - b, to_real(0.5)));
    let k1 = clamp(one - a, T::zero(), one);
    let k2 = clamp(b, T::zero(), one);
    let k3 = clamp(cross, T::zero(), one);
    let lo = min(min(k1, k2), k3);
    let hi = max(max(k1, k2), k3);
    let mid = max(min(k1, k2), min(max(k1, k2), k3));
    [lo, mid, hi]
}

/// (Σ μ, Σ y μ) over the grid points of one linear piece t ∈ [t0, t1) of segment j (`last`:
/// also the grid's end point, u = 4; quarter = span / 4, grid points per unit of u). The line
/// is read off at the piece's middle.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn centroid_piece<T: Real>(
    j: T,
    t0: T,
    t1: T,
    a: T,
    b: T,
    span: T,
    quarter: T,
    last: bool,
) -> (T, T) {
    let one = T::one();
    let m = (t0 + t1) * to_real(0.5);
    let upper = min(a, one - m) >= min(b, m);
    let line_upper = select((one, -one), (a, T::zero()), a <= one - m);
    let line_lower = select((b, T::zero()), (T::zero(), one), m <= b);
    let (alpha, beta) = select(line_lower, line_upper, upper);
    let g0 = ceil((j + t0) * quarter);
    let g1 = ceil((j + t1) * quarter) + select(T::zero(), one, last);
    grid_series(g0, g1, j, alpha, beta, span)
}

/// (Σ μ_g, Σ y_g μ_g) over the grid points g0 ≤ g < g1 for μ = α + β t, t = 4g/span − j,
/// y = (2g − span)/span: both linear in k = g − g0, so the sums are those of k and k².
pub fn grid_series<T: Real>(g0: T, g1: T, j: T, alpha: T, beta: T, span: T) -> (T, T) {
    let n = max(g1 - g0, T::zero());
    let sum_k = n * (n - T::one()) * to_real(0.5);
    let sum_k2 = sum_k * (to_real::<T>(2.0) * n - T::one()) / to_real(3.0);
    let step_t = to_real::<T>(4.0) / span;
    let step_y = to_real::<T>(2.0) / span;
    let mu0 = alpha + beta * (g0 * step_t - j);
    let dmu = beta * step_t;
    let y0 = (to_real::<T>(2.0) * g0 - span) / span;
    let den = n * mu0 + dmu * sum_k;
    let num = n * mu0 * y0 + (mu0 * step_y + dmu * y0) * sum_k + dmu * step_y * sum_k2;
    (den, num)
}

/// Zero a demand that would drive a suspension already at its travel limit further out.
#[inline]
pub fn travel_cut<T: Real>(demand_n: T, travel_m: T, limit_m: T) -> T {
    let past = (travel_m >= limit_m && demand_n > T::zero())
        || (travel_m <= -limit_m && demand_n < T::zero());
    select(demand_n, T::zero(), past)
}

/// One UPC sample: the demanded actuator forces (u_f, u_r), u_r = −u_f before the travel cut.
pub fn upc_sample<T: Real>(p: &Params, z: T, th: T, om: T) -> (T, T) {
    let e = (th - to_real(p.upc_pitch_ref_rad)) / to_real::<T>(p.upc_pitch_scale_rad);
    let r = om / to_real::<T>(p.upc_rate_scale_radps);
    let u = fuzzy_output(e, r, p.upc_grid_points) * to_real::<T>(p.upc_force_max_n);
    let fmax = to_real::<T>(p.upc_force_max_n);
    let uf = clamp(u, -fmax, fmax);
    let limit = to_real::<T>(p.susp_travel_m);
    let a = sincos(th);
    (
        travel_cut(uf, front_travel(p, z, a), limit),
        travel_cut(-uf, rear_travel(p, z, a), limit),
    )
}
