//! An exact, order-independent sum of f64 values (a Kulisch-style long accumulator): every
//! finite double is a multiple of 2^-1074, so sums of them are integers in that unit, kept in
//! 64-bit limbs. Adding in any order, or merging partial sums, gives bit-identical totals, which
//! is what makes a sharded sweep's moments exactly equal to a single run's.

use serde::{Deserialize, Serialize};

const LIMBS: usize = 36; // 2304 bits: 2^-1074 .. 2^1230, headroom for 2^200 additions

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "ExactSumFields")]
pub struct ExactSum {
    /// Magnitudes of the positive and of the negative terms, little-endian limbs.
    pos: Vec<u64>,
    neg: Vec<u64>,
}

/// What a file holds, checked before it becomes a sum: every limb there, so that a damaged
/// or crafted partial.json is refused rather than read short.
#[derive(Deserialize)]
struct ExactSumFields {
    pos: Vec<u64>,
    neg: Vec<u64>,
}

impl TryFrom<ExactSumFields> for ExactSum {
    type Error = String;
    fn try_from(f: ExactSumFields) -> Result<Self, String> {
        if f.pos.len() != LIMBS || f.neg.len() != LIMBS {
            return Err(format!(
                "an exact sum has {LIMBS} limbs per sign (got {} and {})",
                f.pos.len(),
                f.neg.len()
            ));
        }
        Ok(ExactSum {
            pos: f.pos,
            neg: f.neg,
        })
    }
}

impl Default for ExactSum {
    fn default() -> Self {
        Self {
            pos: vec![0; LIMBS],
            neg: vec![0; LIMBS],
        }
    }
}

fn add_shifted(limbs: &mut [u64], mantissa: u64, bit: usize) {
    let (i, s) = (bit / 64, bit % 64);
    let wide = (mantissa as u128) << s;
    let mut carry = 0u128;
    for (k, part) in [wide as u64, (wide >> 64) as u64].into_iter().enumerate() {
        let v = limbs[i + k] as u128 + part as u128 + carry;
        limbs[i + k] = v as u64;
        carry = v >> 64;
    }
    let mut j = i + 2;
    while carry != 0 && j < limbs.len() {
        let v = limbs[j] as u128 + carry;
        limbs[j] = v as u64;
        carry = v >> 64;
        j += 1;
    }
}

fn add_limbs(a: &mut [u64], b: &[u64]) {
    let mut carry = 0u128;
    for (x, y) in a.iter_mut().zip(b) {
        let v = *x as u128 + *y as u128 + carry;
        *x = v as u64;
        carry = v >> 64;
    }
}

/// a − b for a ≥ b.
fn sub_limbs(a: &[u64], b: &[u64]) -> Vec<u64> {
    let mut out = vec![0; a.len()];
    let mut borrow = 0i128;
    for i in 0..a.len() {
        let v = a[i] as i128 - b[i] as i128 - borrow;
        if v < 0 {
            out[i] = (v + (1i128 << 64)) as u64;
            borrow = 1;
        } else {
            out[i] = v as u64;
            borrow = 0;
        }
    }
    out
}

fn greater_eq(a: &[u64], b: &[u64]) -> bool {
    for i in (0..a.len()).rev() {
        if a[i] != b[i] {
            return a[i] > b[i];
        }
    }
    true
}

/// The f64 nearest to an integer in units of 2^-1074: the top 128 bits plus a sticky bit.
fn to_f64(limbs: &[u64]) -> f64 {
    let Some(top) = limbs.iter().rposition(|&l| l != 0) else {
        return 0.0;
    };
    // Take 128 bits from the top nonzero limb down; fold the rest into a sticky bit.
    let (bits, base) = if top == 0 {
        (limbs[0] as u128, 0)
    } else {
        let mut bits = ((limbs[top] as u128) << 64) | limbs[top - 1] as u128;
        if limbs[..top - 1].iter().any(|&l| l != 0) {
            bits |= 1;
        }
        (bits, (top as i32 - 1) * 64)
    };
    // bits × 2^(base − 1074): u128 → f64 rounds once (the sticky bit keeps ties honest); the
    // scaling is exact: below 2^53 units the integer is exact and the product a subnormal (or
    // the smallest normals), above it the product is normal.
    (bits as f64) * pow2(base - 1074)
}

/// 2^e exactly, for e in [−1074, 1023] (`powi` would go through 1/2^1074 = 1/∞ = 0).
fn pow2(e: i32) -> f64 {
    if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (e + 1074))
    }
}

impl ExactSum {
    pub fn add(&mut self, x: f64) {
        if x == 0.0 || !x.is_finite() {
            return;
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (mantissa, e) = if exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), exp - 1075)
        };
        let bit = (e + 1074) as usize;
        add_shifted(
            if x > 0.0 {
                &mut self.pos
            } else {
                &mut self.neg
            },
            mantissa,
            bit,
        );
    }

    /// Add the integer `m` × 2^`lsb` exactly (`lsb` ≥ −1074, as for any sum of doubles).
    pub fn add_scaled_int(&mut self, m: i128, lsb: i32) {
        if m == 0 {
            return;
        }
        let bit = (lsb + 1074) as usize;
        let mag = m.unsigned_abs();
        let limbs = if m > 0 { &mut self.pos } else { &mut self.neg };
        add_shifted(limbs, mag as u64, bit);
        add_shifted(limbs, (mag >> 64) as u64, bit + 64);
    }

    pub fn merge(&mut self, other: &ExactSum) {
        add_limbs(&mut self.pos, &other.pos);
        add_limbs(&mut self.neg, &other.neg);
    }

    pub fn value(&self) -> f64 {
        if greater_eq(&self.pos, &self.neg) {
            to_f64(&sub_limbs(&self.pos, &self.neg))
        } else {
            -to_f64(&sub_limbs(&self.neg, &self.pos))
        }
    }
}
