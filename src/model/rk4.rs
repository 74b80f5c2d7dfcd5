//! The classical fourth-order Runge–Kutta step of the fixed schedule (`schedule.method = "rk4"`).

use super::params::Params;
use super::real::*;
use super::scenario::scenario_rhs;
use super::state::*;

/// The last three stages of a classical RK4 step of length h, given the first, k1, whose
/// observables the caller has already used: observing costs no extra right-hand-side call.
#[inline]
pub fn rk4_rest<T: Real>(
    p: &Params,
    d: &Discrete<T>,
    y: &State<T>,
    k1: &State<T>,
    h: T,
) -> State<T> {
    let half = h * to_real(0.5);
    let (k2, _) = scenario_rhs(p, d, &(y + k1 * half));
    let (k3, _) = scenario_rhs(p, d, &(y + k2 * half));
    let (k4, _) = scenario_rhs(p, d, &(y + k3 * h));
    y + (k1 + (k2 + k3) * to_real::<T>(2.0) + k4) * (h / to_real(6.0))
}
