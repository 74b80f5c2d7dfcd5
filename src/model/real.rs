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
    /// (sin x, cos x). The default is the type's own pair; f64 overrides it (`sin_cos_f64`).
    #[inline(always)]
    fn sincos_fast(self) -> (Self, Self) {
        (ComplexField::sin(self), ComplexField::cos(self))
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
    fn sincos_fast(self) -> (Self, Self) {
        sin_cos_f64(self)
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
/// A config value or literal (f32, as Params holds them) in the float type T.
pub fn to_real<T: Real>(v: f32) -> T {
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
#[inline(always)]
pub fn ceil<T: Real>(x: T) -> T {
    ComplexField::ceil(x)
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
    let (s, c) = th.sincos_fast();
    SinCos { s, c }
}

/// sin and cos in f64 with fdlibm's kernels (FreeBSD msun k_sin.c, k_cos.c, e_rem_pio2.c,
/// their constants by bit pattern; errors under 1 ulp) and one shared reduction by π/2. glibc's `sincos` saves and restores
/// the floating-point environment around each call: with three angles per right-hand side
/// that was a tenth of the CPU reference's instructions; this takes 30 % fewer (callgrind).
/// Angles past 2^19·π/2 (none in the model) go to the libm pair.
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
    const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
    const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
    const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
    const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
    let ax = x.abs();
    if ax < 7.450_580_596_923_828e-9 {
        // |x| < 2^-27: sin x rounds to x (keeping -0's sign), cos x to 1.
        return (x, 1.0);
    }
    if ax <= std::f64::consts::FRAC_PI_4 {
        return (kernel_sin(x, 0.0, false), kernel_cos(x, 0.0));
    }
    if ax.is_nan() || ax >= 823_549.6 {
        return (x.sin(), x.cos());
    }
    // n = nearest integer to x·2/π (|n| < 2^20), r + rr = x − n·π/2 to about 85 bits, and to
    // 118 when the first pass cancels more than 16 bits (x near a multiple of π/2).
    let f = (x * INV_PIO2).round_ties_even();
    let n = f as i64;
    let mut r = x - f * PIO2_1;
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    if exponent(x) - exponent(y0) > 16 {
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
    }
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1, true), kernel_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// sin(x + y) for |x + y| ≤ π/4, y the tail of a reduced argument (fdlibm __kernel_sin).
#[inline(always)]
fn kernel_sin(x: f64, y: f64, tail: bool) -> f64 {
    const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
    const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
    const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
    const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
    const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if !tail {
        x + v * (S1 + z * r)
    } else {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    }
}

/// cos(x + y) for |x + y| ≤ π/4 (fdlibm __kernel_cos).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
    const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
    const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
    const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
    const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
    const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    F32,
    #[default]
    F64,
}

impl Precision {
    /// Both, by name.
    pub const ALL: [Precision; 2] = [Precision::F64, Precision::F32];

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

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |v: f64| {
            let i = v.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        };
        key(a).abs_diff(key(b))
    }

    #[test]
    fn sin_cos_f64_is_within_an_ulp_of_libm() {
        // Dense over the angles the model meets, near the multiples of π/4 and π/2 where the
        // kernels switch and the reduction cancels, and out to the libm fallback.
        let mut xs: Vec<f64> = (0..200_001)
            .map(|i| (i as f64 - 100_000.0) * 1.0e-4)
            .collect();
        for k in -40..=40 {
            let m = k as f64 * std::f64::consts::FRAC_PI_4;
            for d in -50..=50 {
                xs.push(m + d as f64 * 1e-15 * m.abs().max(1.0));
                xs.push(f64::from_bits(m.to_bits().wrapping_add(d as u64)));
            }
        }
        xs.extend((0..5000).map(|i| (i as f64 * 0.618_034).fract() * 2.0e6 - 1.0e6));
        xs.extend([
            0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, 823_549.5, 823_549.7, 1e300,
        ]);
        let mut worst = 0;
        for x in xs {
            let (s, c) = sin_cos_f64(x);
            let (es, ec) = (x.sin(), x.cos());
            let e = ulps(s, es).max(ulps(c, ec));
            worst = worst.max(e);
            assert!(
                e <= 1,
                "x = {x:e}: ({s:e}, {c:e}) against libm ({es:e}, {ec:e})"
            );
        }
        assert!(sin_cos_f64(f64::NAN).0.is_nan() && sin_cos_f64(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos_f64(-0.0).0.to_bits(), (-0.0f64).to_bits());
        eprintln!("sin_cos_f64: worst {worst} ulp from libm");
    }
}
