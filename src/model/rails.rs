//! Front-end rails: attachment geometry (paper Eqs. 5–6, Eq. 5 corrected) and rail forces.
//! Angles arrive as (sin θ, cos θ), computed once per right-hand side.

use super::curve::curve_force;
use super::params::{Params, D1_MODE_PAPER};
use super::real::*;

/// l (cosθ − 1) written as −l sin²θ / (1 + cosθ): no cancellation near θ = 0, which matters
/// in f32.
#[inline]
pub fn chord_drop<T: Real>(l: T, a: SinCos<T>) -> T {
    -l * a.s * a.s / (T::one() + a.c)
}

/// Vertical offset d1 of the upper rail force from the CG. The consistent form has −l_f sinθ
/// (the paper's Eq. 5 prints +, kept as `d1_mode = "paper"`).
#[inline]
pub fn moment_arm_upper<T: Real>(p: &Params, a: SinCos<T>) -> T {
    let e1 = to_real::<T>(p.e1_m) * a.c;
    let lf = to_real::<T>(p.l_f_m) * a.s;
    select(e1 - lf, e1 + lf, p.d1_mode == D1_MODE_PAPER)
}

/// Vertical offset d2 of the lower rail force from the CG (paper Eq. 6).
#[inline]
pub fn moment_arm_lower<T: Real>(p: &Params, a: SinCos<T>) -> T {
    to_real::<T>(p.e2_m) * a.c + to_real::<T>(p.l_f_m) * a.s
}

/// δ_u: the upper attachment point (l_f, +e1) rotated with θ, minus the gap to the barrier.
#[inline]
pub fn upper_rail_deflection<T: Real>(p: &Params, x: T, a: SinCos<T>, gap: T) -> T {
    x + to_real::<T>(p.e1_m) * a.s + chord_drop(to_real(p.l_f_m), a) - gap
}

/// δ_l: the lower attachment point (l_f, −e2) rotated with θ, against the lower cross member.
#[inline]
pub fn lower_rail_deflection<T: Real>(p: &Params, x: T, x_cl: T, a: SinCos<T>) -> T {
    x - x_cl - to_real::<T>(p.e2_m) * a.s + chord_drop(to_real(p.l_f_m), a)
}

/// Gap the upper rails close before they load: the bumper stroke comes first with the EB.
#[inline]
pub fn upper_rail_gap<T: Real>(p: &Params) -> T {
    to_real::<T>(p.upper_gap_m) + select(T::zero(), to_real(p.bumper_stroke_m), p.eb_on != 0)
}

#[inline]
pub fn upper_rail_force<T: Real>(p: &Params, d: T, d_max: T) -> T {
    curve_force(
        p.rail_upper_force0_n,
        &p.rail_upper_defl_m,
        &p.rail_upper_slope_npm,
        p.rail_unload_npm,
        d,
        d_max,
    )
}

#[inline]
pub fn lower_rail_force<T: Real>(p: &Params, d: T, d_max: T) -> T {
    curve_force(
        p.rail_lower_force0_n,
        &p.rail_lower_defl_m,
        &p.rail_lower_slope_npm,
        p.rail_unload_npm,
        d,
        d_max,
    )
}
