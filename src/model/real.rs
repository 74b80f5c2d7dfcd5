//! The float type the reference model is generic over, and the scalar helpers the model uses.
//!
//! The helpers are free functions named like WGSL's builtins (`abs`, `clamp`, `select`, ...) so
//! that `src/model/*.rs` and `shaders/*.wgsl` read line by line alike.

use nalgebra::{ComplexField, RealField};

/// f32 or f64. Parameters arrive as f32 (the flat `Params` struct); `of` lifts them.
pub trait Real: RealField + Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    fn of(v: f32) -> Self;
    fn of_f64(v: f64) -> Self;
    fn to_f32(self) -> f32;
    fn to_f64(self) -> f64;
    /// The type's machine epsilon (the adaptive solver's tolerance floor).
    fn epsilon() -> Self;
    fn of_u32(v: u32) -> Self {
        Self::of_f64(v as f64)
    }
    /// ceil without a libm call: on baseline x86-64 (no SSE4.1 `roundsd`) the type's own ceil
    /// is one, and the fuzzy centroid takes up to 32 per UPC sample. Exact for every finite x.
    #[inline(always)]
    fn ceil_fast(self) -> Self {
        let x = self.to_f64();
        // |x| ≥ 2^52: already an integer (or not finite); below, truncation through i64 is exact.
        if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
            return self;
        }
        let t = x as i64 as f64;
        let up = if t < x { t + 1.0 } else { t };
        // -0.0 for (-1, 0] with the sign bit, as ceil gives.
        Self::of_f64(if up == 0.0 && x.is_sign_negative() {
            -0.0
        } else {
            up
        })
    }
}

impl Real for f32 {
    fn epsilon() -> Self {
        f32::EPSILON
    }
    #[inline(always)]
    fn of(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn of_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    fn epsilon() -> Self {
        f64::EPSILON
    }
    #[inline(always)]
    fn of(v: f32) -> Self {
        v as f64
    }
    #[inline(always)]
    fn of_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}

#[inline(always)]
pub fn c<T: Real>(v: f32) -> T {
    T::of(v)
}
#[inline(always)]
pub fn abs<T: Real>(x: T) -> T {
    ComplexField::abs(x)
}
#[inline(always)]
pub fn sin<T: Real>(x: T) -> T {
    ComplexField::sin(x)
}
#[inline(always)]
pub fn cos<T: Real>(x: T) -> T {
    ComplexField::cos(x)
}
#[inline(always)]
pub fn exp<T: Real>(x: T) -> T {
    ComplexField::exp(x)
}
#[inline(always)]
pub fn sqrt<T: Real>(x: T) -> T {
    ComplexField::sqrt(x)
}
/// WGSL's `ceil` (see `Real::ceil_fast`).
#[inline(always)]
pub fn ceil<T: Real>(x: T) -> T {
    T::ceil_fast(x)
}
#[inline(always)]
pub fn tanh<T: Real>(x: T) -> T {
    ComplexField::tanh(x)
}
#[inline(always)]
pub fn max<T: Real>(a: T, b: T) -> T {
    if a > b {
        a
    } else {
        b
    }
}
#[inline(always)]
pub fn min<T: Real>(a: T, b: T) -> T {
    if a < b {
        a
    } else {
        b
    }
}
#[inline(always)]
pub fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    min(max(x, lo), hi)
}
/// WGSL's `select(f, t, cond)`.
#[inline(always)]
pub fn select<T: Copy>(f: T, t: T, cond: bool) -> T {
    if cond {
        t
    } else {
        f
    }
}
/// Sign with sign(0) = 0, as WGSL's `sign`.
#[inline(always)]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// sin and cos of one angle, computed once and shared: trigonometry dominates the right-hand
/// side's cost, on lavapipe most of all. (WGSL: a vec2, x = sin, y = cos.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinCos<T> {
    pub s: T,
    pub c: T,
}

#[inline(always)]
pub fn sincos<T: Real>(th: T) -> SinCos<T> {
    SinCos {
        s: sin(th),
        c: cos(th),
    }
}

/// sin and cos of (a − b) from those of a and b.
#[inline(always)]
pub fn angle_sub<T: Real>(a: SinCos<T>, b: SinCos<T>) -> SinCos<T> {
    SinCos {
        s: a.s * b.c - a.c * b.s,
        c: a.c * b.c + a.s * b.s,
    }
}

/// sin and cos of (a + b) from those of a and b.
#[inline(always)]
pub fn angle_add<T: Real>(a: SinCos<T>, b: SinCos<T>) -> SinCos<T> {
    SinCos {
        s: a.s * b.c + a.c * b.s,
        c: a.c * b.c - a.s * b.s,
    }
}

/// The float type a path integrates in (the CPU path runs either; the GPU path is f32).
/// Command-line value and name (`f32`, `f64`) by clap's `ValueEnum`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Precision {
    F32,
    #[default]
    F64,
}

impl Precision {
    /// `f32` or `f64`, as manifests and reports write it.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ceil_fast_is_ceil() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.0f64.powi(52) - 0.5,
            2.0f64.powi(53),
            -2.0f64.powi(60),
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            4.999_999_999_999_999,
        ];
        xs.extend((0..2000).map(|i| (i as f64 - 1000.0) * 0.0371));
        for x in xs {
            let (a, b) = (ceil(x), x.ceil());
            assert!(a.to_bits() == b.to_bits(), "f64 ceil({x}) = {a}, not {b}");
            let x32 = x as f32;
            let (a, b) = (ceil(x32), x32.ceil());
            assert!(a.to_bits() == b.to_bits(), "f32 ceil({x32}) = {a}, not {b}");
        }
        assert!(ceil(f64::NAN).is_nan() && ceil(f32::NAN).is_nan());
    }
}
