//! The Bogacki–Shampine 3(2) pair (FSAL): three new right-hand sides a step against
//! Dormand–Prince's six. Before contact the controllers' 1 kHz samples hold every step to 1 ms
//! whatever the pair, and there Dormand–Prince's error estimate is 1e-7 to 1e-3 of the
//! tolerance: the lower order holds it on the same steps at half the cost. Its continuous
//! extension is the cubic Hermite interpolant of (y0, f0, y1, f1), Dormand–Prince's `Dense`
//! with r5 = 0, so every search and observer reads it unchanged.

use super::controller::PI_BETA;
use super::dopri::{error_norm, stage, Dense, TrialStep};
use super::params::Params;
use super::real::Real;
use super::state::State;

pub const A21: f64 = 1.0 / 2.0;
pub const A32: f64 = 3.0 / 4.0;
pub const B1: f64 = 2.0 / 9.0;
pub const B2: f64 = 1.0 / 3.0;
pub const B3: f64 = 4.0 / 9.0;
// The 3rd-order solution minus the embedded 2nd-order one (7/24, 1/4, 1/3, 1/8).
pub const E1: f64 = 2.0 / 9.0 - 7.0 / 24.0;
pub const E2: f64 = 1.0 / 3.0 - 1.0 / 4.0;
pub const E3: f64 = 4.0 / 9.0 - 1.0 / 3.0;
pub const E4: f64 = -1.0 / 8.0;

/// The PI controller's exponent on the current error (see `DP5_PI_ALPHA`): the error estimate
/// is O(h³).
pub const BS3_PI_ALPHA: f64 = 1.0 / 3.0 - 0.75 * PI_BETA;

/// Right-hand sides a step (k1 is the previous step's last, FSAL).
pub const BS3_RHS_PER_STEP: u32 = 3;

/// One Bogacki–Shampine step from (y0, k1 = f(y0)) over h, in `dp5_step`'s form.
pub fn bs3_step<T: Real, A, F: FnMut(&State<T>) -> (State<T>, A)>(
    p: &Params,
    y0: &State<T>,
    k1: &State<T>,
    h: T,
    occupant: bool,
    mut rhs: F,
) -> TrialStep<T, A> {
    let (k2, _) = rhs(&stage(y0, h, &[(A21, k1)]));
    let (k3, _) = rhs(&stage(y0, h, &[(A32, &k2)]));
    let solution = [(B1, k1), (B2, &k2), (B3, &k3)];
    let y1 = stage(y0, h, &solution);
    let (k4, aux4) = rhs(&y1);
    let zero = State::<T>::zeros();
    let increment = stage(&zero, h, &solution);
    let e = stage(&zero, h, &[(E1, k1), (E2, &k2), (E3, &k3), (E4, &k4)]);
    let err = error_norm(p, y0, &y1, &e, occupant);
    TrialStep {
        y1,
        k7: k4,
        aux7: aux4,
        err,
        dense: Dense::of_step(y0, &increment, k1, &k4, h, zero),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dopri::dp5_step;

    /// y' = λ ∘ y with one rate per component (decaying, growing, fast and slow), from y = 1.
    fn rates() -> State<f64> {
        State::<f64>::from_fn(|i, _| -3.0 + 0.25 * i as f64)
    }

    fn params() -> Params {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.atol = [1.0; 5];
        p
    }

    /// (|y1 − exact|∞, the error estimate) of one step of length h.
    fn one_step(h: f64) -> (f64, f64) {
        let (lam, y0) = (rates(), State::<f64>::repeat(1.0));
        let f = |y: &State<f64>| (y.component_mul(&lam), ());
        let s = bs3_step(&params(), &y0, &f(&y0).0, h, true, f);
        let exact = State::<f64>::from_fn(|i, _| (lam[i] * h).exp());
        ((s.y1 - exact).amax(), s.err)
    }

    #[test]
    fn the_solution_is_third_order_and_the_estimate_second() {
        // Halving h divides a local error of order p + 1 by 2^(p+1): 16 for the 3rd-order
        // solution, 8 for the 2nd-order estimate.
        for h in [0.02, 0.01, 0.005] {
            let (e1, est1) = one_step(h);
            let (e2, est2) = one_step(h / 2.0);
            let (r, q) = (e1 / e2, est1 / est2);
            assert!((14.0..18.0).contains(&r), "h = {h}: error ratio {r}");
            assert!((7.0..9.0).contains(&q), "h = {h}: estimate ratio {q}");
        }
    }

    #[test]
    fn the_dense_output_is_the_hermite_cubic_of_the_step() {
        let (lam, y0) = (rates(), State::<f64>::repeat(1.0));
        let f = |y: &State<f64>| (y.component_mul(&lam), ());
        let h = 0.01;
        let s = bs3_step(&params(), &y0, &f(&y0).0, h, true, f);
        let d = &s.dense;
        assert_eq!(d.at(0.0), y0);
        // Its end is y0 plus the step's increment, summed apart from y0 (in f32, y1 − y0
        // loses eps|y| to cancellation): y1 to rounding, not bit for bit.
        assert!((d.at(1.0) - s.y1).amax() <= 2.0 * f64::EPSILON * s.y1.amax());
        assert!((d.rate(0.0) - f(&y0).0 * h).amax() < 1e-15);
        assert!((d.rate(1.0) - s.k7 * h).amax() < 1e-15);
        // A cubic: its second derivative is linear in θ.
        let mid = d.curvature(0.5) * 2.0 - d.curvature(0.0) - d.curvature(1.0);
        assert!(mid.amax() < 1e-12);
        // And within the step it is as close to the solution as a cubic through the ends can be.
        let y = d.at(0.5);
        let exact = State::<f64>::from_fn(|i, _| (lam[i] * h * 0.5).exp());
        assert!((y - exact).amax() < 1e-7, "{}", (y - exact).amax());
    }

    #[test]
    fn takes_half_the_right_hand_sides_of_dormand_prince() {
        let (lam, y0) = (rates(), State::<f64>::repeat(1.0));
        let mut calls = 0;
        let k1 = y0.component_mul(&lam);
        bs3_step(&params(), &y0, &k1, 0.01, true, |y: &State<f64>| {
            calls += 1;
            (y.component_mul(&lam), ())
        });
        assert_eq!(calls, BS3_RHS_PER_STEP);
        let mut dp = 0;
        dp5_step(&params(), &y0, &k1, 0.01, true, |y: &State<f64>| {
            dp += 1;
            (y.component_mul(&lam), ())
        });
        assert_eq!(dp, crate::model::dopri::DP5_RHS_PER_STEP);
    }
}
