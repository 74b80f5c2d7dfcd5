//! ABS: a sampled slip-tracking controller (PI on wheel speed with feed-forward and
//! conditional-integration anti-windup) commanding brake torque through a lagging actuator.
//!
//! A continuous law rather than threshold cycling: thresholds make the CPU and the GPU diverge at
//! the first sample where a rounding difference flips a comparison.

use super::params::Params;
use super::real::*;
use super::tyre::burckhardt_mu;

/// Held outputs and integrator of one axle's ABS channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbsChannel<T> {
    pub torque_cmd_nm: T,
    pub integral_rad: T,
}

impl<T: Real> AbsChannel<T> {
    pub fn new() -> Self {
        Self {
            torque_cmd_nm: T::zero(),
            integral_rad: T::zero(),
        }
    }
}

impl<T: Real> Default for AbsChannel<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// One controller sample. The wheel-speed target is (1 − λ*) ẋ / r; the feed-forward torque
/// r μ(λ*) N holds the wheel at the target slip in steady state, the PI trims the rest.
#[inline]
pub fn abs_sample<T: Real>(
    p: &Params,
    ch: AbsChannel<T>,
    vx: T,
    omega: T,
    normal_n: T,
    torque_max_nm: T,
) -> AbsChannel<T> {
    let r = to_real::<T>(p.wheel_radius_m);
    let slip_target = to_real::<T>(p.abs_target_slip);
    let err = omega - (T::one() - slip_target) * vx / r;
    let feed = r * burckhardt_mu(p, slip_target) * normal_n;
    let integral = ch.integral_rad + err * to_real::<T>(p.controller_period_s);
    let raw = feed + to_real::<T>(p.abs_kp_nms) * err + to_real::<T>(p.abs_ki_nm) * integral;
    let cmd = clamp(raw, T::zero(), torque_max_nm);
    // Integrate only while the command is not saturated in the error's direction.
    let winding = (raw > torque_max_nm && err > T::zero()) || (raw < T::zero() && err < T::zero());
    AbsChannel {
        torque_cmd_nm: cmd,
        integral_rad: select(integral, ch.integral_rad, winding),
    }
}
