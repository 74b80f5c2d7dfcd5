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

/// Complete blocks folded together: a resample's exact sums are read and written once per
/// group rather than once per block (they are resamples × width × 32 bytes, far beyond cache).
const GROUP_BLOCKS: usize = 8;

/// Columns folded at a time: one resample's f64 sums of a tile stay in registers.
const TILE: usize = 32;

/// Resamples one task folds: its exact sums stay in cache across a group's blocks.
const RESAMPLE_CHUNK: usize = 25;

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
///
/// The rows of the open block wait in `pending` and are folded resample by resample when the
/// block closes (or its sums are read): each resample's `width` sums then stay in cache while
/// the block's rows stream past, instead of every row passing over all `resamples × width`
/// sums. The f64 additions into each sum are the same, in the same (row) order, so the bits
/// are those of a row-by-row fold.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(into = "SumsRepr", from = "SumsRepr")]
pub struct BootstrapSums {
    pub seed: u64,
    pub resamples: usize,
    pub width: usize,
    /// The block the f64 sums hold: flushed before a shard's partial.json is written, open
    /// (and kept, bit for bit) in a checkpoint taken in the middle of a block.
    block: Option<u64>,
    acc: Vec<f64>,
    /// resamples × width, resample-major.
    sums: Vec<CompactSum>,
    /// The open block's rows not yet in `acc`: their numbers, and their terms row-major.
    pending_rows: Vec<u64>,
    pending: Vec<f64>,
}

/// What a checkpoint holds: the sums with the open block's rows folded in (the layout of the
/// files written before rows were deferred, so those checkpoints still resume).
#[derive(Serialize, Deserialize)]
struct SumsRepr {
    seed: u64,
    resamples: usize,
    width: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    block: Option<u64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    acc: Vec<f64>,
    sums: Vec<CompactSum>,
}

impl From<BootstrapSums> for SumsRepr {
    fn from(mut b: BootstrapSums) -> Self {
        b.settle(false);
        SumsRepr {
            seed: b.seed,
            resamples: b.resamples,
            width: b.width,
            block: b.block,
            acc: b.acc,
            sums: b.sums,
        }
    }
}

impl From<SumsRepr> for BootstrapSums {
    fn from(r: SumsRepr) -> Self {
        BootstrapSums {
            seed: r.seed,
            resamples: r.resamples,
            width: r.width,
            block: r.block,
            acc: r.acc,
            sums: r.sums,
            pending_rows: Vec::new(),
            pending: Vec::new(),
        }
    }
}

/// Equal sums: compared as a checkpoint would hold them (rows still pending folded in).
impl PartialEq for BootstrapSums {
    fn eq(&self, o: &Self) -> bool {
        let (mut a, mut b) = (self.clone(), o.clone());
        a.settle(false);
        b.settle(false);
        (a.seed, a.resamples, a.width, a.block, &a.acc, &a.sums)
            == (b.seed, b.resamples, b.width, b.block, &b.acc, &b.sums)
    }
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
            pending_rows: Vec::new(),
            pending: Vec::new(),
        }
    }

    /// Add base row `row`'s terms; rows of a block must come in increasing order.
    pub fn add_row(&mut self, row: u64, terms: &[f64]) {
        assert_eq!(terms.len(), self.width, "one term per column");
        let block = row / BLOCK_ROWS;
        let last = self
            .pending_rows
            .last()
            .map(|r| r / BLOCK_ROWS)
            .or(self.block);
        if last.is_some_and(|b| b != block) && self.pending_blocks() >= GROUP_BLOCKS {
            self.settle(true);
        }
        self.pending_rows.push(row);
        self.pending.extend_from_slice(terms);
    }

    /// Blocks the open block and the pending rows span.
    fn pending_blocks(&self) -> usize {
        let mut blocks: Vec<u64> = self.block.into_iter().collect();
        for r in &self.pending_rows {
            if blocks.last() != Some(&(r / BLOCK_ROWS)) {
                blocks.push(r / BLOCK_ROWS);
            }
        }
        blocks.len()
    }

    /// Fold the pending rows: each block's f64 sums (`acc[r] += w · terms`, rows in order,
    /// from the open block's sums where the rows continue it), then every block but the last
    /// (the last too with `close_last`) into the exact sums; an unclosed last block stays
    /// open in `acc`. The work is cut into chunks of resamples × tiles of columns: a tile's
    /// f64 sums stay in registers, a chunk's exact sums in cache across the blocks of a group.
    fn settle(&mut self, close_last: bool) {
        // (block, pending rows, whether it continues the open block's sums)
        let mut segments: Vec<(u64, std::ops::Range<usize>, bool)> = Vec::new();
        if let Some(b) = self.block {
            segments.push((b, 0..0, true));
        }
        for (i, r) in self.pending_rows.iter().enumerate() {
            match segments.last_mut() {
                Some((b, rows, _)) if *b == r / BLOCK_ROWS => rows.end = i + 1,
                _ => segments.push((r / BLOCK_ROWS, i..i + 1, false)),
            }
        }
        let Some(&(last_block, ..)) = segments.last() else {
            return;
        };
        let (resamples, width, seed) = (self.resamples, self.width, self.seed);
        let n = self.pending_rows.len();
        let cdf = poisson1_cdf();
        let rows = &self.pending_rows;
        // Resample r's pending rows of nonzero weight, in order, with their weights (a row of
        // weight 0 adds nothing: 37 % of them, skipped without a branch per tile).
        let weighted: Vec<Vec<(usize, f64)>> = (0..resamples)
            .into_par_iter()
            .map(|r| {
                rows.iter()
                    .enumerate()
                    .filter_map(|(i, &row)| {
                        let w = poisson1_weight_in(&cdf, seed, row, r as u64);
                        (w > 0).then_some((i, w as f64))
                    })
                    .collect()
            })
            .collect();
        // The pending terms tile-major, each tile zero-padded to TILE columns: a tile's rows
        // are then one contiguous run (row-major, they lie a whole row apart: a page each).
        let tiles = width.div_ceil(TILE);
        let mut tiled = vec![0.0; tiles * n * TILE];
        tiled
            .par_chunks_mut(n.max(1) * TILE)
            .enumerate()
            .for_each(|(c, tile)| {
                let c0 = c * TILE;
                let cols = TILE.min(width - c0);
                for (i, row) in tile.chunks_exact_mut(TILE).enumerate() {
                    row[..cols].copy_from_slice(&self.pending[i * width + c0..][..cols]);
                }
            });
        let acc_in = std::mem::take(&mut self.acc);
        let mut acc_out = vec![0.0; resamples * width];
        let chunk = RESAMPLE_CHUNK * width;
        self.sums
            .par_chunks_mut(chunk)
            .zip(acc_out.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(k, (sums, out))| {
                let closed = segments.len() - usize::from(!close_last);
                let mut values = [[0.0f64; TILE]; GROUP_BLOCKS + 1];
                for c0 in (0..width).step_by(TILE) {
                    let cols = TILE.min(width - c0);
                    let tile = &tiled[(c0 / TILE) * n * TILE..][..n * TILE];
                    for j in 0..sums.len() / width {
                        let r = k * RESAMPLE_CHUNK + j;
                        let list = &weighted[r];
                        let at = j * width + c0;
                        for (s, (_, seg, continues)) in segments.iter().enumerate() {
                            let a = &mut values[s.min(closed)];
                            *a = [0.0; TILE];
                            if *continues {
                                a[..cols].copy_from_slice(&acc_in[r * width + c0..][..cols]);
                            }
                            let from = list.partition_point(|&(i, _)| i < seg.start);
                            let to = list.partition_point(|&(i, _)| i < seg.end);
                            fold_tile(a, &list[from..to], tile);
                            if s >= closed {
                                out[at..at + cols].copy_from_slice(&a[..cols]);
                            }
                        }
                        // The closed blocks' sums into the exact sums, in block order.
                        for (c, sum) in sums[at..at + cols].iter_mut().enumerate() {
                            let mut column = [0.0f64; GROUP_BLOCKS + 1];
                            for (v, block) in column.iter_mut().zip(&values[..closed]) {
                                *v = block[c];
                            }
                            sum.add_all(&column[..closed]);
                        }
                    }
                }
            });
        self.acc = if close_last { Vec::new() } else { acc_out };
        self.block = (!close_last).then_some(last_block);
        self.pending_rows.clear();
        self.pending.clear();
    }

    /// Whether no block is open (what a shard's sums must be to merge).
    pub fn is_flushed(&self) -> bool {
        self.block.is_none() && self.acc.is_empty() && self.pending_rows.is_empty()
    }

    /// Move every block's f64 sums into the exact sums.
    pub fn flush(&mut self) {
        self.settle(true);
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

    /// Add `increments(sums)` to each resample's sums of columns `cols` (flushed): a change
    /// of what the sums are of, such as another shift of the outputs.
    pub fn add_per_resample(
        &mut self,
        cols: std::ops::Range<usize>,
        increments: impl Fn(&[f64]) -> Vec<f64> + Sync,
    ) {
        assert!(self.block.is_none(), "flush before changing the sums");
        let width = self.width;
        self.sums.par_chunks_mut(width).for_each(|row| {
            let sums = &mut row[cols.clone()];
            let values: Vec<f64> = sums.iter().map(CompactSum::value).collect();
            for (s, x) in sums.iter_mut().zip(increments(&values)) {
                s.add(x);
            }
        });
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

/// `a += w · t_i` over the rows (i, w) of a tile, in row order.
/// Apart from its caller, so that the compiler keeps `a` in vector registers (inlined into
/// the parallel loop it spilled every sum to the stack, scalar).
#[inline(never)]
fn fold_tile(a: &mut [f64; TILE], rows: &[(usize, f64)], tile: &[f64]) {
    let mut acc = *a;
    for &(i, w) in rows {
        let t: &[f64; TILE] = tile[i * TILE..][..TILE].try_into().expect("a whole tile");
        for k in 0..TILE {
            acc[k] += w * t[k];
        }
    }
    *a = acc;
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

    /// The fold as it was written first: every row over every resample's sums, each block's
    /// f64 sums added to the exact sums when the next block starts.
    fn row_by_row(seed: u64, resamples: usize, rows: &[(u64, Vec<f64>)]) -> Vec<CompactSum> {
        let width = rows[0].1.len();
        let mut sums = vec![CompactSum::default(); resamples * width];
        let mut acc = vec![0.0; resamples * width];
        let mut block = None;
        for (row, terms) in rows {
            if block != Some(row / BLOCK_ROWS) {
                sums.iter_mut().zip(&acc).for_each(|(s, a)| s.add(*a));
                acc.iter_mut().for_each(|a| *a = 0.0);
                block = Some(row / BLOCK_ROWS);
            }
            for r in 0..resamples {
                let w = poisson1_weight(seed, *row, r as u64) as f64;
                if w == 0.0 {
                    continue;
                }
                for (a, t) in acc[r * width..(r + 1) * width].iter_mut().zip(terms) {
                    *a += w * t;
                }
            }
        }
        sums.iter_mut().zip(&acc).for_each(|(s, a)| s.add(*a));
        sums
    }

    #[test]
    fn grouped_fold_is_the_row_by_row_fold_to_the_bit() {
        // Widths around the tile, designs of part of a block up to several groups, rows from a
        // shard's start, and a checkpoint (serialised and read back) in the middle of a block.
        for (width, n, start, at) in [(3, 40, 0, 17), (70, 1500, 128, 700), (32, 700, 64, 64)] {
            let rows: Vec<(u64, Vec<f64>)> = (start..start + n)
                .map(|i| {
                    let t = (0..width)
                        .map(|k| (uniform01(5, i, k as u64) - 0.3) * 10f64.powi(k as i32 % 7 - 3))
                        .collect();
                    (i, t)
                })
                .collect();
            let expected = row_by_row(4, 30, &rows);
            let mut whole = BootstrapSums::new(4, 30, width);
            for (i, (row, t)) in rows.iter().enumerate() {
                whole.add_row(*row, t);
                if i as u64 == at {
                    let json = serde_json::to_string(&whole).unwrap();
                    let back: BootstrapSums = serde_json::from_str(&json).unwrap();
                    assert_eq!(back, whole);
                    whole = back;
                }
            }
            whole.flush();
            assert!(whole.is_flushed());
            assert_eq!(whole.sums, expected, "width {width}, {n} rows");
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
