//! Sampling plans: the uniform number of scenario i in input dimension d, a pure function of
//! (seed, N, i, d), so any batch size, thread count or shard split draws the same scenarios.

use super::joe_kuo::JOE_KUO;
use super::rng::uniform01;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Plan {
    /// Independent uniforms.
    Random,
    /// Latin hypercube: each dimension's N strata hit exactly once (a keyed permutation of the
    /// scenario index per dimension, jittered inside the stratum).
    Lhs,
    /// Sobol (Joe–Kuo direction numbers) with Owen scrambling (Burley's hash-based form).
    Sobol,
}

/// Sobol dimensions available: van der Corput's, then Joe and Kuo's 2..=1,024
/// (`joe_kuo.rs`): a Saltelli design of 2D dimensions takes up to 512 inputs.
pub const SOBOL_DIMS: usize = 1024;

fn direction_numbers(dim: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if dim == 0 {
        for (k, x) in v.iter_mut().enumerate() {
            *x = 1 << (31 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[dim - 1];
    let s = s as usize;
    for k in 0..32 {
        v[k] = if k < s {
            m[k] << (31 - k)
        } else {
            let mut x = v[k - s] ^ (v[k - s] >> s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    x ^= v[k - j];
                }
            }
            x
        };
    }
    v
}

/// The unscrambled Sobol coordinate of point i in dimension `dim`, as 32 fraction bits.
pub fn sobol_bits(i: u32, dim: usize) -> u32 {
    let v = direction_numbers(dim);
    let mut x = 0u32;
    let mut i = i;
    let mut k = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v[k];
        }
        i >>= 1;
        k += 1;
    }
    x
}

fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Owen (nested uniform) scrambling of 32 fraction bits.
fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

fn hash32(seed: u64, salt: u64) -> u32 {
    (uniform01(seed, salt, 0x5eed) * 4_294_967_296.0) as u32
}

/// A keyed bijection of [0, n) (4-round Feistel network on the next power of four, cycle-walked).
pub fn permute(i: u64, n: u64, key: u64) -> u64 {
    let bits = (64 - (n.max(2) - 1).leading_zeros()).div_ceil(2).max(1);
    let mask = (1u64 << bits) - 1;
    let mut x = i;
    loop {
        let (mut l, mut r) = (x >> bits, x & mask);
        for round in 0..4u64 {
            let f = (uniform01(key, r, round) * (1u64 << bits) as f64) as u64 & mask;
            (l, r) = (r, l ^ f);
        }
        x = (l << bits) | r;
        if x < n {
            return x;
        }
    }
}

impl Plan {
    /// Scenario i's uniform in dimension `dim` of a plan of `n` scenarios.
    pub fn unit(&self, seed: u64, n: u64, i: u64, dim: usize) -> f64 {
        match self {
            Plan::Random => uniform01(seed, i, dim as u64),
            Plan::Lhs => {
                let stratum = permute(
                    i,
                    n,
                    seed ^ (dim as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
                );
                (stratum as f64 + uniform01(seed, i, 1000 + dim as u64)) / n as f64
            }
            Plan::Sobol => {
                let index = owen_scramble(i as u32, hash32(seed, 7_000_000));
                let bits = owen_scramble(sobol_bits(index, dim), hash32(seed, dim as u64));
                (bits as f64 + uniform01(seed, i, 2000 + dim as u64)) / 4_294_967_296.0
            }
        }
    }
}
