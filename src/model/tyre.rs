//! Tyres and wheels: Burckhardt friction, longitudinal slip, the wheel's spin equation.

use super::params::Params;
use super::real::*;

/// μ(λ) = c1 (1 − e^(−c2 λ)) − c3 λ, extended as an odd function to driving slip.
#[inline]
pub fn burckhardt_mu<T: Real>(p: &Params, slip: T) -> T {
    let s = abs(slip);
    let mu = to_real::<T>(p.burckhardt_c1) * (T::one() - exp(-to_real::<T>(p.burckhardt_c2) * s))
        - to_real::<T>(p.burckhardt_c3) * s;
    sign(slip) * mu
}

/// Same curve in f64, for resolving derived parameters (μ_slide = μ(1)).
pub fn burckhardt_mu_f64(c1: f64, c2: f64, c3: f64, slip: f64) -> f64 {
    c1 * (1.0 - (-c2 * slip).exp()) - c3 * slip
}

/// λ = (ẋ − ω r) / max(|ẋ|, v_ε).
#[inline]
pub fn wheel_slip<T: Real>(p: &Params, vx: T, omega: T) -> T {
    (vx - omega * to_real::<T>(p.wheel_radius_m)) / max(abs(vx), to_real(p.slip_speed_floor_mps))
}

/// Sliding friction of a locked wheel: reverses smoothly with the body's speed.
#[inline]
pub fn sliding_force<T: Real>(p: &Params, mu: T, normal_n: T, vx: T) -> T {
    mu * normal_n * tanh(vx / to_real::<T>(p.slide_speed_mps))
}

/// Brake torque that reaches the wheel: a friction torque fades out as the wheel stops, so the
/// brake can hold a wheel but never spin it backwards.
#[inline]
pub fn effective_brake_torque<T: Real>(p: &Params, torque_nm: T, omega: T) -> T {
    torque_nm
        * clamp(
            omega * to_real::<T>(p.wheel_radius_m) / to_real::<T>(p.slip_speed_floor_mps),
            T::zero(),
            T::one(),
        )
}

/// ω̇ = (r F_x − T_b) / J.
#[inline]
pub fn wheel_spin_acc<T: Real>(p: &Params, force_n: T, torque_nm: T) -> T {
    (to_real::<T>(p.wheel_radius_m) * force_n - torque_nm) / to_real::<T>(p.wheel_inertia_kgm2)
}
