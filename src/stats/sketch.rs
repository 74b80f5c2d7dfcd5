//! A mergeable quantile sketch with a stated error (DDSketch, Masson et al. 2019): values fall in
//! logarithmic buckets of relative width 2α, so every quantile it returns is within α = 0.5 %
//! (relative) of a value of the right rank. Bucket counts add exactly on merge, so a merged
//! sketch is identical to one built from all values. Memory: at most `MAX_BUCKETS` per sign.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Relative accuracy of every quantile.
pub const ALPHA: f64 = 0.005;
/// Magnitudes below this count as zero (a metric that is exactly 0 in most scenarios).
pub const MIN_MAGNITUDE: f64 = 1e-12;
/// Buckets kept per sign; beyond it the smallest magnitudes collapse into one bucket. With
/// α = 0.5 % that is a dynamic range of e^(2 α · 4096) ≈ 10^17.
pub const MAX_BUCKETS: usize = 4096;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Sketch {
    pos: BTreeMap<i32, u64>,
    neg: BTreeMap<i32, u64>,
    zeros: u64,
}

fn gamma() -> f64 {
    (1.0 + ALPHA) / (1.0 - ALPHA)
}

/// ln γ, computed once (every value's bucket divides by it).
static LN_GAMMA: std::sync::LazyLock<f64> = std::sync::LazyLock::new(|| gamma().ln());

fn index(m: f64) -> i32 {
    (m.ln() / *LN_GAMMA).ceil() as i32
}

/// Where a value goes: its bucket, found once and added to as many sketches as take it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SketchKey {
    Zero,
    Pos(i32),
    Neg(i32),
}

/// The representative value of bucket i: within α of every value in it.
fn centre(i: i32) -> f64 {
    2.0 * gamma().powi(i) / (gamma() + 1.0)
}

fn collapse(b: &mut BTreeMap<i32, u64>) {
    while b.len() > MAX_BUCKETS {
        let (&lo, &c) = b.iter().next().expect("nonempty");
        b.remove(&lo);
        *b.entry(lo + 1).or_insert(0) += c;
    }
}

impl Sketch {
    pub fn add(&mut self, x: f64) {
        self.add_key(Self::key(x));
    }

    /// The bucket of `x`.
    pub fn key(x: f64) -> SketchKey {
        if x.abs() < MIN_MAGNITUDE {
            SketchKey::Zero
        } else if x > 0.0 {
            SketchKey::Pos(index(x))
        } else {
            SketchKey::Neg(index(-x))
        }
    }

    /// Count one value of bucket `k`.
    pub fn add_key(&mut self, k: SketchKey) {
        match k {
            SketchKey::Zero => self.zeros += 1,
            SketchKey::Pos(i) => {
                *self.pos.entry(i).or_insert(0) += 1;
                collapse(&mut self.pos);
            }
            SketchKey::Neg(i) => {
                *self.neg.entry(i).or_insert(0) += 1;
                collapse(&mut self.neg);
            }
        }
    }

    pub fn merge(&mut self, o: &Sketch) {
        for (k, v) in &o.pos {
            *self.pos.entry(*k).or_insert(0) += v;
        }
        for (k, v) in &o.neg {
            *self.neg.entry(*k).or_insert(0) += v;
        }
        self.zeros += o.zeros;
        collapse(&mut self.pos);
        collapse(&mut self.neg);
    }

    pub fn count(&self) -> u64 {
        self.zeros + self.pos.values().sum::<u64>() + self.neg.values().sum::<u64>()
    }

    /// Buckets in ascending value order: (low edge, high edge, count).
    pub fn buckets(&self) -> Vec<(f64, f64, u64)> {
        let g = gamma();
        let mut out: Vec<(f64, f64, u64)> = self
            .neg
            .iter()
            .rev()
            .map(|(&i, &c)| (-g.powi(i), -g.powi(i - 1), c))
            .collect();
        if self.zeros > 0 {
            out.push((-MIN_MAGNITUDE, MIN_MAGNITUDE, self.zeros));
        }
        out.extend(
            self.pos
                .iter()
                .map(|(&i, &c)| (g.powi(i - 1), g.powi(i), c)),
        );
        out
    }

    /// The q-quantile (0 ≤ q ≤ 1) of the values added: the value of rank ⌊q (n − 1)⌋.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        let rank = (q.clamp(0.0, 1.0) * (n - 1) as f64).floor() as u64;
        let mut seen = 0u64;
        for (&i, &c) in self.neg.iter().rev() {
            seen += c;
            if seen > rank {
                return Some(-centre(i));
            }
        }
        seen += self.zeros;
        if seen > rank {
            return Some(0.0);
        }
        for (&i, &c) in &self.pos {
            seen += c;
            if seen > rank {
                return Some(centre(i));
            }
        }
        None
    }
}
