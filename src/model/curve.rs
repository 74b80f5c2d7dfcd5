//! Piecewise-linear loading curves (paper Eq. 7, stored as breakpoints) and their unloading.

use super::params::CURVE_POINTS;
use super::real::*;

/// F_load(d) of a breakpoint table: linear between points, extrapolated past the last point with
/// the last slope. Written as a fixed sum of clamped segments (no data-dependent loop), so the
/// WGSL mirror unrolls it and it costs the same for every scenario.
#[inline]
pub fn curve_load<T: Real>(
    force0_n: f32,
    defl_m: &[f32; CURVE_POINTS],
    slope_npm: &[f32; CURVE_POINTS],
    d: T,
) -> T {
    let mut f = to_real::<T>(force0_n);
    for i in 0..CURVE_POINTS - 1 {
        let lo = to_real::<T>(defl_m[i]);
        let width = to_real::<T>(defl_m[i + 1]) - lo;
        f += to_real::<T>(slope_npm[i]) * clamp(d - lo, T::zero(), width);
    }
    f + to_real::<T>(slope_npm[CURVE_POINTS - 1])
        * max(d - to_real::<T>(defl_m[CURVE_POINTS - 1]), T::zero())
}

/// Force of a crushable member with memory of its largest deflection: on the loading curve at a
/// new maximum, else down the unloading line of stiffness `unload_npm`; never in tension, no
/// force before contact.
#[inline]
pub fn curve_force<T: Real>(
    force0_n: f32,
    defl_m: &[f32; CURVE_POINTS],
    slope_npm: &[f32; CURVE_POINTS],
    unload_npm: f32,
    d: T,
    d_max: T,
) -> T {
    if d <= T::zero() {
        return T::zero();
    }
    if d >= d_max {
        return curve_load(force0_n, defl_m, slope_npm, d);
    }
    let f_top = curve_load(force0_n, defl_m, slope_npm, d_max);
    max(f_top - to_real::<T>(unload_npm) * (d_max - d), T::zero())
}
