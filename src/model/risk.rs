//! Risk curves as data: each maps one criterion to a probability by a curve kind and two
//! coefficients from the config; limits turn a criterion into an exceedance flag.

use super::outputs::Outputs;
use super::params::{Params, RISK_SLOTS};
use super::real::*;

crate::shared_consts! {
    /// Risk-curve kinds.
    pub RISK_KINDS {
        /// Φ((ln x − a) / b)
        RISK_LOGNORMAL = 0,
        /// 1 / (1 + exp(a − b x))
        RISK_LOGISTIC = 1,
        /// 1 − exp(−(x / a)^b)
        RISK_WEIBULL = 2,
        /// x > a
        RISK_THRESHOLD = 3,
    }
}

crate::shared_consts! {
    /// Criterion indices of risks and limits.
    pub CRITERIA {
        CRITERION_HIC15 = 0,
        CRITERION_BRIC = 1,
        CRITERION_HEAD_ANG_ACC = 2,
        CRITERION_CHEST_CLIP = 3,
        CRITERION_ASI = 4,
    }
}

/// Config names of the criteria, by index.
pub const CRITERION_NAMES: [&str; 5] = [
    "hic15",
    "bric",
    "head_ang_acc_radps2",
    "chest_clip3ms_g",
    "asi",
];

/// Standard normal CDF via erfc (Numerical Recipes' erfcc, relative error < 1.2e-7), written
/// out so the WGSL mirror computes the same thing (WGSL has no erf).
#[allow(clippy::excessive_precision)] // the published coefficients, as printed
#[inline]
pub fn normal_cdf<T: Real>(z: T) -> T {
    let x = -z * to_real(std::f32::consts::FRAC_1_SQRT_2);
    let t = T::one() / (T::one() + to_real::<T>(0.5) * abs(x));
    let poly = to_real::<T>(-1.265_512_2)
        + t * (to_real::<T>(1.000_023_7)
            + t * (to_real::<T>(0.374_091_96)
                + t * (to_real::<T>(0.096_784_18)
                    + t * (to_real::<T>(-0.186_288_06)
                        + t * (to_real::<T>(0.278_868_07)
                            + t * (to_real::<T>(-1.135_203_98)
                                + t * (to_real::<T>(1.488_515_87)
                                    + t * (to_real::<T>(-0.822_152_23)
                                        + t * to_real::<T>(0.170_872_77)))))))));
    let erfc_abs = t * exp(-x * x + poly);
    to_real::<T>(0.5) * select(to_real::<T>(2.0) - erfc_abs, erfc_abs, x >= T::zero())
}

/// Probability of one curve at criterion value x.
#[inline]
pub fn risk_curve<T: Real>(kind: u32, a: T, b: T, x: T) -> T {
    let positive = x > T::zero();
    let xs = max(x, to_real(1e-30));
    if kind == RISK_LOGNORMAL {
        select(T::zero(), normal_cdf((xs.ln() - a) / b), positive)
    } else if kind == RISK_LOGISTIC {
        T::one() / (T::one() + exp(a - b * x))
    } else if kind == RISK_WEIBULL {
        select(T::zero(), T::one() - exp(-(xs / a).powf(b)), positive)
    } else {
        select(T::zero(), T::one(), x > a)
    }
}

/// The criterion a risk or limit refers to, read off the finished summary.
#[inline]
pub fn criterion_value(o: &Outputs, index: u32) -> f32 {
    match index {
        CRITERION_HIC15 => o.hic15,
        CRITERION_BRIC => o.bric,
        CRITERION_HEAD_ANG_ACC => o.peak_head_acc_radps2,
        CRITERION_CHEST_CLIP => o.chest_clip3ms_g,
        _ => o.asi,
    }
}

/// Fill every configured risk and limit flag of a finished scenario.
pub fn evaluate_risks(p: &Params, o: &mut Outputs) {
    for i in 0..RISK_SLOTS {
        let x = criterion_value(o, p.risk_criterion[i]);
        let r: f32 = risk_curve(p.risk_kind[i], p.risk_a[i], p.risk_b[i], x);
        o.risk[i] = select(0.0, r, (i as u32) < p.risk_count);
        let over = (i as u32) < p.limit_count
            && criterion_value(o, p.limit_criterion[i]) > p.limit_value[i];
        o.exceeds[i] = over as u32;
    }
}
