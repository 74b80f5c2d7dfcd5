//! The Dormand–Prince 5(4) pair (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving
//! ODEs I*, II.5): one step with its error estimate, the 4th-order continuous extension, the
//! error norm over the state groups (the step-size controller is `controller`). Model-free: the right-hand
//! side comes in as a closure, so the integrator decides what a stage sees (the discrete state is
//! constant within a step).

use super::controller::PI_BETA;
use super::params::Params;
use super::real::*;
use super::state::*;

/// Stage abscissae and coefficients (c_i, a_ij), the 5th-order weights (b_i = a_7i: FSAL) and
/// the error weights e_i = b_i − b̂_i.
pub const A21: f64 = 1.0 / 5.0;
pub const A31: f64 = 3.0 / 40.0;
pub const A32: f64 = 9.0 / 40.0;
pub const A41: f64 = 44.0 / 45.0;
pub const A42: f64 = -56.0 / 15.0;
pub const A43: f64 = 32.0 / 9.0;
pub const A51: f64 = 19372.0 / 6561.0;
pub const A52: f64 = -25360.0 / 2187.0;
pub const A53: f64 = 64448.0 / 6561.0;
pub const A54: f64 = -212.0 / 729.0;
pub const A61: f64 = 9017.0 / 3168.0;
pub const A62: f64 = -355.0 / 33.0;
pub const A63: f64 = 46732.0 / 5247.0;
pub const A64: f64 = 49.0 / 176.0;
pub const A65: f64 = -5103.0 / 18656.0;
pub const B1: f64 = 35.0 / 384.0;
pub const B3: f64 = 500.0 / 1113.0;
pub const B4: f64 = 125.0 / 192.0;
pub const B5: f64 = -2187.0 / 6784.0;
pub const B6: f64 = 11.0 / 84.0;
pub const E1: f64 = 71.0 / 57600.0;
pub const E3: f64 = -71.0 / 16695.0;
pub const E4: f64 = 71.0 / 1920.0;
pub const E5: f64 = -17253.0 / 339200.0;
pub const E6: f64 = 22.0 / 525.0;
pub const E7: f64 = -1.0 / 40.0;
/// Dense output (Hairer's `contd5`).
pub const D1: f64 = -12715105075.0 / 11282082432.0;
pub const D3: f64 = 87487479700.0 / 32700410799.0;
pub const D4: f64 = -10690763975.0 / 1880347072.0;
pub const D5: f64 = 701980252875.0 / 199316789632.0;
pub const D6: f64 = -1453857185.0 / 822651844.0;
pub const D7: f64 = 69997945.0 / 29380423.0;

/// The PI controller's exponent on the current error, 1/k − 0.75 β for a pair whose error
/// estimate is O(h^k): here k = 5.
pub const DP5_PI_ALPHA: f64 = 1.0 / 5.0 - 0.75 * PI_BETA;

/// Right-hand sides a step (k1 is the previous step's k7, FSAL).
pub const DP5_RHS_PER_STEP: u32 = 6;

#[inline]
/// A tableau coefficient (f64) in the float type T.
fn coef<T: Real>(v: f64) -> T {
    T::of_f64(v)
}

/// One trial step of an embedded pair from (y0, k1 = f(y0)) over h: the higher-order solution
/// (5th here, 3rd in `bs3_step`), f at it (the next step's k1 when the step is accepted; `k7`
/// after Dormand–Prince's seventh stage), what the right-hand side observed there, the error
/// norm and the continuous extension's coefficients.
pub struct TrialStep<T, A> {
    pub y1: State<T>,
    pub k7: State<T>,
    pub aux7: A,
    pub err: T,
    pub dense: Dense<T>,
}

/// The continuous extension y(θ), θ ∈ [0, 1] over the step: y0 + θ(r2 + (1−θ)(r3 + θ(r4 +
/// (1−θ) r5))), 4th order, matching y0, y1 and their derivatives at both ends.
#[derive(Clone, Copy, Debug)]
pub struct Dense<T> {
    pub r1: State<T>,
    pub r2: State<T>,
    pub r3: State<T>,
    pub r4: State<T>,
    pub r5: State<T>,
}

impl<T: Real> Dense<T> {
    /// The extension of a step from (y0, f0 = k1) over h by `increment` (y1 − y0, summed apart
    /// from y0: h Σ b_i k_i) to (y1, f1): the cubic Hermite interpolant of its ends plus r5's
    /// quartic correction (0 for a pair without one). Not y1 − y0 itself: that difference loses
    /// ε·|y| to cancellation, and the derivative inside a 1 µs step re-taken to land on an event
    /// is then noise of ε|y|/h; in f32 that put the pitch acceleration 1.3 % off (2,211 °/s²
    /// against 2,182, issue 23). Summed apart, every coefficient carries ε of itself.
    #[inline]
    pub fn of_step(
        y0: &State<T>,
        increment: &State<T>,
        k1: &State<T>,
        f1: &State<T>,
        h: T,
        r5: State<T>,
    ) -> Self {
        let r2 = *increment;
        let r3 = k1 * h - r2;
        let r4 = r2 - f1 * h - r3;
        Dense {
            r1: *y0,
            r2,
            r3,
            r4,
            r5,
        }
    }

    #[inline]
    pub fn at(&self, theta: T) -> State<T> {
        let one_m = T::one() - theta;
        let inner = self.r4 + self.r5 * one_m;
        let mid = self.r3 + inner * theta;
        self.r1 + (self.r2 + mid * one_m) * theta
    }

    /// dy/dθ of `at` (divide by h for dy/dt): r2 + (u − θ) r3 + θ(2u − θ) r4 + 2θu(u − θ) r5,
    /// u = 1 − θ.
    #[inline]
    pub fn rate(&self, theta: T) -> State<T> {
        let u = T::one() - theta;
        let two = to_real::<T>(2.0);
        self.r2
            + self.r3 * (u - theta)
            + self.r4 * (theta * (two * u - theta))
            + self.r5 * (two * theta * u * (u - theta))
    }

    /// `rate` of the states `which` only, the others left 0: the searches inside a step read
    /// one or two states of it at a time, and the other 25 cost as much again for nothing. The
    /// same sums in the same order as `rate`, so each component is bit for bit the same. (The
    /// WGSL twin takes a field of `dense_rate`; the shader compiler drops the others.)
    #[inline]
    pub fn rate_of(&self, theta: T, which: &[usize]) -> State<T> {
        let u = T::one() - theta;
        let two = to_real::<T>(2.0);
        let (a, b, d) = (
            u - theta,
            theta * (two * u - theta),
            two * theta * u * (u - theta),
        );
        let mut r = State::<T>::zeros();
        for &i in which {
            r[i] = self.r2[i] + self.r3[i] * a + self.r4[i] * b + self.r5[i] * d;
        }
        r
    }

    /// d²y/dθ² of `at`: −2 r3 + 2(u − 2θ) r4 + 2(u² − 4θu + θ²) r5.
    #[inline]
    pub fn curvature(&self, theta: T) -> State<T> {
        let u = T::one() - theta;
        let two = to_real::<T>(2.0);
        let four = to_real::<T>(4.0);
        -(self.r3 * two)
            + self.r4 * (two * (u - two * theta))
            + self.r5 * (two * (u * u - four * theta * u + theta * theta))
    }
}

/// y + h Σ a_i k_i, the sum taken in index order (the WGSL twin chains `state_axpy` the same way).
#[inline]
pub(super) fn stage<T: Real>(y: &State<T>, h: T, terms: &[(f64, &State<T>)]) -> State<T> {
    let mut s = *y;
    for (a, kk) in terms {
        s += *kk * (h * coef::<T>(*a));
    }
    s
}

/// One Dormand–Prince step. `rhs` returns (dy/dt, observables).
pub fn dp5_step<T: Real, A, F: FnMut(&State<T>) -> (State<T>, A)>(
    p: &Params,
    y0: &State<T>,
    k1: &State<T>,
    h: T,
    occupant: bool,
    mut rhs: F,
) -> TrialStep<T, A> {
    let (k2, _) = rhs(&stage(y0, h, &[(A21, k1)]));
    let (k3, _) = rhs(&stage(y0, h, &[(A31, k1), (A32, &k2)]));
    let (k4, _) = rhs(&stage(y0, h, &[(A41, k1), (A42, &k2), (A43, &k3)]));
    let (k5, _) = rhs(&stage(
        y0,
        h,
        &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)],
    ));
    let (k6, _) = rhs(&stage(
        y0,
        h,
        &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
    ));
    let solution = [(B1, k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)];
    let y1 = stage(y0, h, &solution);
    let (k7, aux7) = rhs(&y1);
    let zero = State::<T>::zeros();
    let increment = stage(&zero, h, &solution);
    let e = stage(
        &zero,
        h,
        &[
            (E1, k1),
            (E3, &k3),
            (E4, &k4),
            (E5, &k5),
            (E6, &k6),
            (E7, &k7),
        ],
    );
    let err = error_norm(p, y0, &y1, &e, occupant);
    let r5 = stage(
        &zero,
        h,
        &[
            (D1, k1),
            (D3, &k3),
            (D4, &k4),
            (D5, &k5),
            (D6, &k6),
            (D7, &k7),
        ],
    );
    TrialStep {
        y1,
        k7,
        aux7,
        err,
        dense: Dense::of_step(y0, &increment, k1, &k7, h, r5),
    }
}

/// The smallest relative tolerance a float type can honour, in its epsilons (f32: 1.9e-6; f64:
/// 3.6e-15, below any config): under it f32's error estimate is rounding noise, the controller
/// shrinks the steps for nothing, and the speed solve's pre-crash integrations, whose step
/// sequences differ with and without the occupant, scatter v0 past its tolerance (measured with
/// 4 epsilons: four of the six paper cases flagged on the GPU).
pub const RTOL_EPSILONS: f64 = 16.0;

/// Max over the components of |e_i| / (atol_g + rtol_g · max(|y0_i|, |y1_i|)), g the
/// component's group, rtol at least RTOL_EPSILONS of the type's epsilon, the occupant's
/// components only with `occupant`. The max norm, not the RMS: a state that does not move
/// must not dilute one that does.
pub fn error_norm<T: Real>(
    p: &Params,
    y0: &State<T>,
    y1: &State<T>,
    e: &State<T>,
    occupant: bool,
) -> T {
    let mut m = T::zero();
    let rtol_floor = coef::<T>(RTOL_EPSILONS) * T::epsilon();
    for i in 0..NS {
        let g = STATE_GROUP[i] as usize;
        if !occupant && STATE_GROUP[i] == GROUP_OCCUPANT {
            continue;
        }
        let rtol = max(to_real::<T>(p.rtol[g]), rtol_floor);
        let scale = to_real::<T>(p.atol[g]) + rtol * max(abs(y0[i]), abs(y1[i]));
        m = max(m, abs(e[i]) / scale);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense<T: Real>() -> Dense<T> {
        // Irregular coefficients over several magnitudes, as a real step's are.
        let mk = |s: f64| {
            State::<T>::from_fn(|i, _| {
                T::of_f64(((i as f64 + 1.0) * s).sin() * 10f64.powi(i as i32 % 7 - 3))
            })
        };
        Dense {
            r1: mk(0.3),
            r2: mk(0.7),
            r3: mk(1.1),
            r4: mk(1.9),
            r5: mk(2.3),
        }
    }

    fn check<T: Real>() {
        let d = dense::<T>();
        let which = [VX, OM, OM2, OM3, TH];
        for k in 0..=40 {
            let theta = T::of_f64(k as f64 / 40.0);
            let (full, part) = (d.rate(theta), d.rate_of(theta, &which));
            for i in 0..NS {
                if which.contains(&i) {
                    assert_eq!(
                        part[i].to_f64().to_bits(),
                        full[i].to_f64().to_bits(),
                        "state {i}, θ = {k}/40"
                    );
                } else {
                    assert!(part[i] == T::zero());
                }
            }
        }
    }

    #[test]
    fn rate_of_is_rate_to_the_bit_in_the_states_it_is_asked_for() {
        check::<f64>();
        check::<f32>();
    }
}
