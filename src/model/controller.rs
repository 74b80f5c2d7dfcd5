//! The adaptive solver's step-size controller, apart from the pairs it drives (as diffrax keeps
//! its `PIDController` apart from its solvers): the PI formula (Hairer's dopri5 defaults) and
//! the policy around it, in whole ticks: the proposal clipped to [1, dt_max] ticks, the shrink
//! after a rejection, the steps taken whatever their estimate, and the growth after an
//! accepted step (a step clipped short to an event does not shrink the proposal).

use super::params::Params;
use super::real::*;

/// PI control: err^−α · err_prev^β with β = 0.04, α = 1/k − 0.75β for a pair whose error
/// estimate is O(h^k) (each pair declares its α), safety 0.9, growth at most 10×, shrink at
/// most 5× per step.
pub const PI_BETA: f64 = 0.04;
pub const SAFETY: f64 = 0.9;
pub const GROW_MAX: f64 = 10.0;
pub const SHRINK_MAX: f64 = 5.0;
/// Floor of the remembered error, so a near-exact step does not make the next one explode.
pub const ERR_FLOOR: f64 = 1e-4;

/// The step factor after an accepted step of error `err` (≤ 1), given the last accepted one's.
#[inline]
pub fn pi_grow<T: Real>(err: T, err_prev: T, alpha: f64) -> T {
    let e = max(err, T::of_f64(1e-12));
    let fac = e.powf(T::of_f64(alpha)) / err_prev.powf(T::of_f64(PI_BETA)) / T::of_f64(SAFETY);
    T::one() / clamp(fac, T::of_f64(1.0 / GROW_MAX), T::of_f64(SHRINK_MAX))
}

/// The step factor after a rejected step of error `err` (> 1): no PI memory, shrink only.
#[inline]
pub fn pi_shrink<T: Real>(err: T, alpha: f64) -> T {
    let fac = err.powf(T::of_f64(alpha)) / T::of_f64(SAFETY);
    T::one() / min(fac, T::of_f64(SHRINK_MAX))
}

/// The controller's proposal `h_ticks` as a whole number of ticks in [1, dt_max].
#[inline]
pub fn wanted_ticks<T: Real>(p: &Params, h_ticks: T) -> u32 {
    let wanted = clamp(h_ticks.floor(), T::one(), T::of_u32(p.dt_max_ticks));
    wanted.to_f64() as u32
}

/// A step taken whatever its estimate: the short step across a located event (the estimate
/// measures the jump, not the solution), or a one-tick step (the resolution of time).
#[inline]
pub fn forced_accept(crossing: bool, n: u32) -> bool {
    crossing || n == 1
}

/// The next proposal, in ticks, after an n-tick step was rejected with error `err` (a
/// non-finite error shrinks 5×).
#[inline]
pub fn rejected_ticks<T: Real>(n: u32, err: T, alpha: f64) -> T {
    let shrink = select(pi_shrink(err, alpha), to_real(0.2), !err.is_finite());
    max(T::of_u32(n) * shrink, T::one())
}

/// The next proposal, in ticks, after an n-tick step was accepted with error `err`: PI
/// control, except that a step `clipped` short of the proposal `h_ticks` (to an event or a
/// sample) keeps the larger proposal when the error would let it grow.
#[inline]
pub fn accepted_ticks<T: Real>(
    n: u32,
    err: T,
    err_prev: T,
    h_ticks: T,
    clipped: bool,
    alpha: f64,
) -> T {
    let grow = pi_grow(err, err_prev, alpha);
    let proposal = T::of_u32(n) * grow;
    select(
        proposal,
        max(proposal, h_ticks),
        clipped && grow >= T::one(),
    )
}

/// The error the PI formula remembers of an accepted step.
#[inline]
pub fn err_memory<T: Real>(err: T) -> T {
    max(err, to_real(ERR_FLOOR as f32))
}
