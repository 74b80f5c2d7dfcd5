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
    let centre = c::<T>(-1.0) + c::<T>(0.5) * T::of_u32(i as u32);
    let tri = max(T::one() - abs(x - centre) * c(2.0), T::zero());
    let left_shoulder = i == 0 && x <= c(-1.0);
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
    let mut num = T::zero();
    let mut den = T::zero();
    // y_g = (2g − (n−1)) / (n−1): exactly symmetric about 0, so the output is exactly odd.
    let span = T::of_u32(grid_points - 1);
    let (g_lo, g_hi) = active_grid(&strength, grid_points);
    for g in g_lo..g_hi {
        let y = (T::of_u32(2 * g) - span) / span;
        let mut mu = T::zero();
        for (k, s) in strength.iter().enumerate() {
            // An unfired set adds max(mu, min(0, m)) = mu (m ≥ 0, mu ≥ 0): skipped, no bit
            // changes. (The WGSL twin evaluates it: a lane mask would save nothing there.)
            if *s > T::zero() {
                mu = max(mu, min(*s, fuzzy_membership(k, y)));
            }
        }
        num += y * mu;
        den += mu;
    }
    select(T::zero(), num / den, den > T::zero())
}

/// The grid points [lo, hi) where some fired output set's membership can be above 0: set k is
/// nonzero only on (c_k − ½, c_k + ½), c_k = −1 + k/2, i.e. between grid indices
/// (k − 1)(n − 1)/4 and (k + 1)(n − 1)/4 (k_hi below is one past the highest fired set). Outside them every term of the centroid's sums is
/// zero, so skipping them changes no bit, and the UPC sample (once per adaptive step) costs a
/// fraction of the whole grid. Empty when no set fires.
#[inline]
pub fn active_grid<T: Real>(strength: &[T; FUZZY_SETS], grid_points: u32) -> (u32, u32) {
    let mut k_lo = FUZZY_SETS as u32;
    let mut k_hi = 0u32;
    for (k, s) in strength.iter().enumerate() {
        let fired = *s > T::zero();
        k_lo = select(k_lo, k_lo.min(k as u32), fired);
        k_hi = select(k_hi, k_hi.max(k as u32 + 1), fired);
    }
    let span = grid_points - 1;
    let lo = (k_lo.max(1) - 1) * span / 4;
    let hi = (k_hi * span).div_ceil(4).min(span) + 1;
    select((lo, hi), (0, 0), k_lo >= k_hi)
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
    let e = (th - c(p.upc_pitch_ref_rad)) / c::<T>(p.upc_pitch_scale_rad);
    let r = om / c::<T>(p.upc_rate_scale_radps);
    let u = fuzzy_output(e, r, p.upc_grid_points) * c::<T>(p.upc_force_max_n);
    let fmax = c::<T>(p.upc_force_max_n);
    let uf = clamp(u, -fmax, fmax);
    let limit = c::<T>(p.susp_travel_m);
    let a = sincos(th);
    (
        travel_cut(uf, front_travel(p, z, a), limit),
        travel_cut(-uf, rear_travel(p, z, a), limit),
    )
}
