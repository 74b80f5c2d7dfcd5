//! The Poisson bootstrap, streamed and mergeable: resample r gives base row i the weight
//! w ~ Poisson(1) drawn from (seed, i, r) alone, so every shard draws the same weights, and a
//! resample's weighted sums are kept like the point estimate's: memory is resamples × terms,
//! whatever N is, and shards merge to the single run's sums bit for bit.
//!
//! Cost: rows are folded into f64 sums over aligned blocks of `BLOCK_ROWS` rows, in row order,
//! and only each block's sums go into the exact (order-free) accumulators. A block is therefore
//! never split between shards: sharded designs cut at block boundaries (`block_range`).

use super::compact_sum::CompactSum;
use crate::sweep::rng::uniform01;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Base rows per f64 block (a power of two: Sobol designs have N = 2^k rows).
pub const BLOCK_ROWS: u64 = 64;

/// Stream of the weights' uniforms (apart from every design draw).
const WEIGHT_STREAM: u64 = 0xb007_57a9;

/// P(K ≤ k) for K ~ Poisson(1), k = 0..: e^-1 Σ 1/j!, from IEEE operations only (the same
/// bits on every machine; a libm `exp` could differ in the last place).
fn poisson1_cdf() -> [f64; 20] {
    const E_INV: f64 = 0.367_879_441_171_442_33;
    let mut cdf = [0.0; 20];
    let (mut p, mut acc) = (E_INV, 0.0);
    for (k, c) in cdf.iter_mut().enumerate() {
        if k > 0 {
            p /= k as f64;
        }
        acc += p;
        *c = acc;
    }
    cdf
}

/// The Poisson(1) weight of base row `row` in resample `resample`.
pub fn poisson1_weight(seed: u64, row: u64, resample: u64) -> u32 {
    poisson1_weight_in(&poisson1_cdf(), seed, row, resample)
}

fn poisson1_weight_in(cdf: &[f64; 20], seed: u64, row: u64, resample: u64) -> u32 {
    let u = uniform01(seed ^ WEIGHT_STREAM, row, resample);
    cdf.iter().position(|c| u < *c).unwrap_or(cdf.len()) as u32
}

/// Base rows `[lo, hi)` of shard `index` of `count` of an `n`-row design cut at blocks.
pub fn block_range(n: u64, index: u64, count: u64) -> std::ops::Range<u64> {
    let blocks = n.div_ceil(BLOCK_ROWS);
    let b = |i: u64| (blocks as u128 * i as u128 / count as u128) as u64;
    (b(index) * BLOCK_ROWS).min(n)..(b(index + 1) * BLOCK_ROWS).min(n)
}

/// Weighted sums of `width` terms per base row, for each of `resamples` resamples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BootstrapSums {
    pub seed: u64,
    pub resamples: usize,
    pub width: usize,
    /// The block the f64 sums hold: flushed before a shard's partial.json is written, open
    /// (and kept, bit for bit) in a checkpoint taken in the middle of a block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    block: Option<u64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    acc: Vec<f64>,
    /// resamples × width, resample-major.
    sums: Vec<CompactSum>,
}

impl BootstrapSums {
    pub fn new(seed: u64, resamples: usize, width: usize) -> Self {
        Self {
            seed,
            resamples,
            width,
            block: None,
            acc: Vec::new(),
            sums: vec![CompactSum::default(); resamples * width],
        }
    }

    /// Add base row `row`'s terms; rows of a block must come in increasing order.
    pub fn add_row(&mut self, row: u64, terms: &[f64]) {
        assert_eq!(terms.len(), self.width, "one term per column");
        let block = row / BLOCK_ROWS;
        if self.block != Some(block) {
            self.flush();
            self.block = Some(block);
            self.acc = vec![0.0; self.resamples * self.width];
        }
        let cdf = poisson1_cdf();
        let seed = self.seed;
        self.acc
            .par_chunks_mut(self.width)
            .enumerate()
            .for_each(|(r, acc)| {
                let w = poisson1_weight_in(&cdf, seed, row, r as u64);
                if w == 0 {
                    return;
                }
                let w = w as f64;
                for (a, t) in acc.iter_mut().zip(terms) {
                    *a += w * t;
                }
            });
    }

    /// Whether no block is open (what a shard's sums must be to merge).
    pub fn is_flushed(&self) -> bool {
        self.block.is_none() && self.acc.is_empty()
    }

    /// Move the current block's f64 sums into the exact sums.
    pub fn flush(&mut self) {
        if self.block.take().is_none() {
            return;
        }
        let acc = std::mem::take(&mut self.acc);
        self.sums
            .par_iter_mut()
            .zip(acc.par_iter())
            .for_each(|(s, a)| s.add(*a));
    }

    /// Fold in another shard's sums (both flushed) of the same design.
    pub fn merge(&mut self, o: &BootstrapSums) {
        assert_eq!(
            (self.seed, self.resamples, self.width),
            (o.seed, o.resamples, o.width)
        );
        assert!(
            self.block.is_none() && o.block.is_none(),
            "flush before merging"
        );
        self.sums
            .par_iter_mut()
            .zip(o.sums.par_iter())
            .for_each(|(a, b)| a.merge(b));
    }

    /// Whether the sums are those of `resamples` resamples of `width` terms under `seed`,
    /// flushed (a shard file's, before it merges).
    pub fn is_shaped(&self, seed: u64, resamples: usize, width: usize) -> bool {
        (self.seed, self.resamples, self.width) == (seed, resamples, width)
            && self.sums.len() == resamples * width
            && self.block.is_none()
    }

    /// Resample `r`'s sums of columns `cols` (flushed).
    pub fn resample(&self, r: usize, cols: std::ops::Range<usize>) -> Vec<f64> {
        assert!(self.block.is_none(), "flush before reading");
        self.sums[r * self.width + cols.start..r * self.width + cols.end]
            .iter()
            .map(CompactSum::value)
            .collect()
    }
}

/// The normal quantile z with P(|Z| < z) = `level`: a bootstrap interval's half-width is z
/// times the resamples' standard deviation (SALib's `conf`).
pub fn z_for(level: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::new(0.0, 1.0)
        .expect("standard normal")
        .inverse_cdf(0.5 + level / 2.0)
}

/// Sample standard deviation (ddof 1); NaN with fewer than two values or with any value not
/// finite (a resample whose estimate is undefined makes the interval undefined, as in SALib,
/// rather than narrower).
pub fn sample_sd(xs: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = xs.collect();
    if v.len() < 2 || v.iter().any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_poisson_one() {
        let n = 200_000u64;
        let w: Vec<u32> = (0..n).map(|i| poisson1_weight(3, i, 7)).collect();
        let mean = w.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
        let zero = w.iter().filter(|&&x| x == 0).count() as f64 / n as f64;
        assert!((mean - 1.0).abs() < 0.01, "mean {mean}");
        assert!((zero - (-1f64).exp()).abs() < 0.005, "P(0) {zero}");
    }

    #[test]
    fn blocks_cover_the_design_once() {
        for (n, count) in [(1024, 3), (1000, 7), (256, 1), (4096, 16)] {
            let mut next = 0;
            for i in 0..count {
                let r = block_range(n, i, count);
                assert_eq!(r.start, next);
                assert!(r.start.is_multiple_of(BLOCK_ROWS));
                next = r.end;
            }
            assert_eq!(next, n);
        }
    }

    #[test]
    fn shards_merge_to_the_single_run() {
        let width = 3;
        let terms = |i: u64| -> Vec<f64> {
            (0..width)
                .map(|k| uniform01(1, i, k as u64) * 10f64.powi(k as i32 * 3))
                .collect()
        };
        let n = 1000;
        let mut whole = BootstrapSums::new(9, 50, width);
        (0..n).for_each(|i| whole.add_row(i, &terms(i)));
        whole.flush();
        let mut merged: Option<BootstrapSums> = None;
        for s in [2, 0, 1] {
            let mut part = BootstrapSums::new(9, 50, width);
            block_range(n, s, 3).for_each(|i| part.add_row(i, &terms(i)));
            part.flush();
            match merged.as_mut() {
                None => merged = Some(part),
                Some(m) => m.merge(&part),
            }
        }
        let merged = merged.unwrap();
        for r in 0..50 {
            let (a, b) = (whole.resample(r, 0..width), merged.resample(r, 0..width));
            assert_eq!(
                a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
    }
}
