//! An exact, order-independent sum like `ExactSum` in 32 bytes: while the terms' bits span
//! fewer than 127 (as the bootstrap's block sums of one output do), the sum is one 128-bit
//! integer times a power of two; a term that does not fit promotes it to the full long
//! accumulator. Either way the value is the exact sum rounded once, so a sum built in any order
//! or merged from any split has the same value to the bit, whichever form each part ended in.

use super::exact_sum::ExactSum;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "Repr", try_from = "Repr")]
pub enum CompactSum {
    /// `m` × 2^`lsb`.
    Small {
        m: i128,
        lsb: i32,
    },
    Big(Box<ExactSum>),
}

/// As JSON: the small form as the text `M*2^L` (JSON numbers cannot carry 128 bits), the
/// long accumulator as itself.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Small(String),
    Big(Box<ExactSum>),
}

impl From<CompactSum> for Repr {
    fn from(c: CompactSum) -> Self {
        match c {
            CompactSum::Small { m, lsb } => Repr::Small(format!("{m}*2^{lsb}")),
            CompactSum::Big(b) => Repr::Big(b),
        }
    }
}

impl TryFrom<Repr> for CompactSum {
    type Error = String;
    fn try_from(r: Repr) -> Result<Self, String> {
        match r {
            Repr::Big(b) => Ok(CompactSum::Big(b)),
            Repr::Small(s) => {
                let bad = || format!("`{s}` is not an exact sum M*2^L");
                let (m, l) = s.split_once("*2^").ok_or_else(bad)?;
                let lsb: i32 = l.parse().map_err(|_| bad())?;
                // Every sum of doubles is a multiple of 2^-1074, and no term's lsb exceeds 971.
                if !(-1074..=971).contains(&lsb) {
                    return Err(bad());
                }
                Ok(CompactSum::Small {
                    m: m.parse().map_err(|_| bad())?,
                    lsb,
                })
            }
        }
    }
}

impl Default for CompactSum {
    fn default() -> Self {
        CompactSum::Small { m: 0, lsb: 0 }
    }
}

/// x = m × 2^e with |m| < 2^53 and e ≥ −1074.
fn decompose(x: f64) -> (i128, i32) {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = (bits & ((1u64 << 52) - 1)) as i128;
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1i128 << 52), exp - 1075)
    };
    (if x < 0.0 { -m } else { m }, e)
}

/// m1 × 2^l1 + m2 × 2^l2 as one 128-bit integer times a power of two, if it fits.
fn add_small(m1: i128, l1: i32, m2: i128, l2: i32) -> Option<(i128, i32)> {
    if m1 == 0 {
        return Some((m2, l2));
    }
    if m2 == 0 {
        return Some((m1, l1));
    }
    let (hi_m, hi_l, lo_m, lo_l) = if l1 >= l2 {
        (m1, l1, m2, l2)
    } else {
        (m2, l2, m1, l1)
    };
    // Shift the one with the higher lsb left onto the lower lsb, if it stays in range.
    let sh = (hi_l - lo_l) as u32;
    if hi_m.unsigned_abs().leading_zeros() <= sh {
        return None;
    }
    (hi_m << sh).checked_add(lo_m).map(|m| (m, lo_l))
}

/// `m` × 2^`lsb` plus the finite nonzero `xs` as `add_small` in sequence would leave it, where
/// that is one exact sum on the scale of the smallest lsb: every shifted part below 2^120
/// (so no partial sum can reach i128's range, and no step of the sequence would have promoted)
/// and no partial sum but the last exactly zero (a zero sum takes the next value's lsb in the
/// sequence). `None` where those do not hold. Two passes over the bits (the smallest and
/// largest exponent, then the shifted mantissas), no per-value decision but the zero test.
fn fixed_point_sum(m: i128, lsb: i32, xs: &[f64]) -> Option<(i128, i32)> {
    const ROOM: i32 = 120;
    // (exponent of the lsb, whether the value counts) of a double's bits.
    let part = |x: f64| {
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let counts = exp != 0x7ff && (bits << 1) != 0;
        (if exp == 0 { -1074 } else { exp - 1075 }, counts)
    };
    let (mut low, mut high) = (i32::MAX, i32::MIN);
    for &x in xs {
        let (e, counts) = part(x);
        low = if counts { low.min(e) } else { low };
        high = if counts { high.max(e) } else { high };
    }
    if high == i32::MIN {
        return Some((m, lsb));
    }
    let mut sum = 0i128;
    if m != 0 {
        low = low.min(lsb);
        let bits = 128 - m.unsigned_abs().leading_zeros() as i32;
        if bits + (lsb - low) > ROOM {
            return None;
        }
        sum = m << (lsb - low);
    }
    if high - low + 53 > ROOM {
        return None;
    }
    let mut first = true;
    for &x in xs {
        let (e, counts) = part(x);
        if !counts {
            continue;
        }
        // A zero sum before this part: the sequence would restart its lsb here.
        if !first && sum == 0 {
            return None;
        }
        first = false;
        let (pm, _) = decompose(x);
        sum += pm << (e - low);
    }
    Some((sum, low))
}

impl CompactSum {
    pub fn add(&mut self, x: f64) {
        if x == 0.0 || !x.is_finite() {
            return;
        }
        let (m, e) = decompose(x);
        self.add_parts(m, e);
    }

    fn add_parts(&mut self, m2: i128, l2: i32) {
        match self {
            CompactSum::Small { m, lsb } => match add_small(*m, *lsb, m2, l2) {
                Some((m3, l3)) => {
                    *m = m3;
                    *lsb = l3;
                }
                None => {
                    let mut big = self.to_exact();
                    big.add_scaled_int(m2, l2);
                    *self = CompactSum::Big(Box::new(big));
                }
            },
            CompactSum::Big(b) => b.add_scaled_int(m2, l2),
        }
    }

    /// Add `xs` in order: the same value and the same form, to the bit, as `add` on each in
    /// turn. While the sum is small and the values' bits span few places (a group of the
    /// bootstrap's block sums of one output), they are summed on one fixed-point scale
    /// without `add`'s per-value decisions (its exponent comparisons are unpredictable
    /// branches: half the bootstrap's time).
    pub fn add_all(&mut self, xs: &[f64]) {
        debug_assert!(xs.len() <= 64, "a group of block sums");
        if let CompactSum::Small { m, lsb } = self {
            if let Some((m2, l2)) = fixed_point_sum(*m, *lsb, xs) {
                *m = m2;
                *lsb = l2;
                return;
            }
        }
        xs.iter().for_each(|x| self.add(*x));
    }

    pub fn merge(&mut self, other: &CompactSum) {
        match other {
            CompactSum::Small { m, lsb } => self.add_parts(*m, *lsb),
            CompactSum::Big(o) => {
                let mut big = self.to_exact();
                big.merge(o);
                *self = CompactSum::Big(Box::new(big));
            }
        }
    }

    /// The same sum as a long accumulator.
    pub fn to_exact(&self) -> ExactSum {
        match self {
            CompactSum::Small { m, lsb } => {
                let mut e = ExactSum::default();
                e.add_scaled_int(*m, *lsb);
                e
            }
            CompactSum::Big(b) => (**b).clone(),
        }
    }

    /// The exact sum rounded once (through the long accumulator, so both forms agree).
    pub fn value(&self) -> f64 {
        match self {
            CompactSum::Small { m: 0, .. } => 0.0,
            _ => self.to_exact().value(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    fn u(i: u64) -> f64 {
        crate::sweep::rng::uniform01(11, i, 0)
    }

    #[test]
    fn add_all_is_add_in_sequence_to_the_bit() {
        // Sums that start empty, small or promoted; runs of similar magnitudes (the fixed-point
        // path), of wildly different ones (the fallback), zeros, non-finite values, and runs
        // that cancel to exactly zero in the middle (where the sequence restarts its lsb).
        let mut checked = 0;
        for case in 0..4000u64 {
            let len = (case % 12) as usize;
            let scale = [1.0, 1e-3, 1e30, 1e-300][(case / 12 % 4) as usize];
            let mut xs: Vec<f64> = (0..len)
                .map(|k| match (case + k as u64) % 23 {
                    0 => 0.0,
                    1 => f64::INFINITY,
                    2 => 1e200,
                    _ => (u(case * 31 + k as u64) - 0.5) * scale,
                })
                .collect();
            if case % 5 == 0 && len >= 3 {
                xs[1] = -xs[0];
            }
            let mut start = CompactSum::default();
            match case % 3 {
                0 => {}
                1 => start.add((u(case) - 0.5) * 100.0),
                _ => {
                    start.add(1e300);
                    start.add(1e-300);
                }
            }
            let mut one_by_one = start.clone();
            xs.iter().for_each(|x| one_by_one.add(*x));
            let mut all = start;
            all.add_all(&xs);
            assert_eq!(all, one_by_one, "case {case}: {xs:?}");
            checked += 1;
        }
        assert_eq!(checked, 4000);
    }

    #[test]
    fn equals_the_long_accumulator_in_any_order_and_split() {
        // Terms of wildly different magnitudes force promotion in some parts and not others.
        let xs: Vec<f64> = (0..2000u64)
            .map(|i| {
                let v = u(i) - 0.5;
                match i % 7 {
                    0 => v * 1e30,
                    1 => v * 1e-30,
                    2 => v * 1e-300,
                    _ => v * 1e3,
                }
            })
            .collect();
        let mut exact = ExactSum::default();
        xs.iter().for_each(|x| exact.add(*x));
        let mut whole = CompactSum::default();
        xs.iter().for_each(|x| whole.add(*x));
        assert_eq!(whole.value().to_bits(), exact.value().to_bits());
        for split in [1, 3, 700, 1999] {
            let (a, b) = xs.split_at(split);
            let mut pa = CompactSum::default();
            a.iter().rev().for_each(|x| pa.add(*x));
            let mut pb = CompactSum::default();
            b.iter().for_each(|x| pb.add(*x));
            pb.merge(&pa);
            assert_eq!(
                pb.value().to_bits(),
                exact.value().to_bits(),
                "split {split}"
            );
        }
        // Sums far below 1e-285 read back exactly, sign included.
        for x in [1e-300, -5e-324, 3e-310] {
            let mut tiny = CompactSum::default();
            tiny.add(x);
            assert_eq!(tiny.value().to_bits(), x.to_bits());
            let mut e = ExactSum::default();
            e.add(x);
            e.add(x);
            assert_eq!(e.value().to_bits(), (2.0 * x).to_bits());
        }
        // Narrow terms stay small.
        let mut narrow = CompactSum::default();
        (0..1000u64).for_each(|i| narrow.add(u(i) * 100.0));
        assert!(matches!(narrow, CompactSum::Small { .. }));
        for c in [narrow, whole] {
            let json = serde_json::to_string(&c).unwrap();
            let back: CompactSum = serde_json::from_str(&json).unwrap();
            assert_eq!(back, c);
        }
    }
}
