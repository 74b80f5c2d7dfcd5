//! The order in which a batch's scenarios are laid out over invocations. Two costs decide it:
//! - lanes of one workgroup (SIMD lanes on lavapipe, a warp on a GPU) run every branch any of
//!   them takes, and a workgroup runs until its slowest lane is done: so a workgroup should hold
//!   scenarios of one control-flow class and of similar length (impact speed sets the length of
//!   the fine-step crash phase);
//! - lavapipe hands each of its threads one contiguous range of workgroups per dispatch (Mesa's
//!   `lp_cs_tpool`: `iter_per_thread = n / threads`): a class-sorted batch gives one thread all
//!   the short free-rolling cases and the other all the long ABS cases (measured here: 152
//!   scenarios/s mixed against 196/s case by case). So the class blocks are spread evenly over
//!   the batch, each class at its own stride, and every contiguous range gets the same mix.

use crate::model::Params;

fn control_class(p: &Params) -> (u32, u32, u32, u32, u32) {
    (p.abs_on, p.upc_on, p.eb_on, p.abs_model, p.restraint_mode)
}

/// A permutation of `0..params.len()`: position k of the dispatch runs scenario `order[k]`.
/// Blocks of `block` scenarios (the workgroup size) hold one class, sorted by impact speed;
/// the blocks of each class sit at evenly spaced positions of the whole sequence.
pub fn lane_order(params: &[Params], block: usize) -> Vec<usize> {
    let block = block.max(1);
    let mut sorted: Vec<usize> = (0..params.len()).collect();
    sorted.sort_by(|&a, &b| {
        let (pa, pb) = (&params[a], &params[b]);
        control_class(pa)
            .cmp(&control_class(pb))
            .then(pa.impact_speed_mps.total_cmp(&pb.impact_speed_mps))
            .then(a.cmp(&b))
    });
    // Cut each class's run into blocks; key each block by its fractional position within its
    // class, (j + 0.5) / blocks, as an exact rational compared by cross-multiplication. A class's
    // last, partial block goes to the end (key 1): placed inside, it would shift every later
    // block off the workgroup boundaries.
    let mut blocks: Vec<(usize, usize, &[usize])> = Vec::new();
    for run in sorted.chunk_by(|&a, &b| control_class(&params[a]) == control_class(&params[b])) {
        let count = run.len().div_ceil(block);
        for (j, chunk) in run.chunks(block).enumerate() {
            let key = if chunk.len() == block {
                (2 * j + 1, 2 * count)
            } else {
                (1, 1)
            };
            blocks.push((key.0, key.1, chunk));
        }
    }
    blocks.sort_by(|a, b| (a.0 * b.1).cmp(&(b.0 * a.1)));
    blocks
        .into_iter()
        .flat_map(|b| b.2.iter().copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(abs: u32, speed: f32) -> Params {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.abs_on = abs;
        p.impact_speed_mps = speed;
        p
    }

    #[test]
    fn is_a_permutation_with_uniform_blocks_spread_over_the_batch() {
        // 64 of class 0 and 32 of class 1, blocks of 16: 4 and 2 blocks.
        let ps: Vec<Params> = (0..96)
            .map(|i| params((i % 3 == 0) as u32, (i * 37 % 96) as f32))
            .collect();
        let order = lane_order(&ps, 16);
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..96).collect::<Vec<_>>());
        let classes: Vec<u32> = order.chunks(16).map(|c| ps[c[0]].abs_on).collect();
        for c in order.chunks(16) {
            assert!(c.iter().all(|&i| ps[i].abs_on == ps[c[0]].abs_on));
            assert!(c
                .windows(2)
                .all(|w| ps[w[0]].impact_speed_mps <= ps[w[1]].impact_speed_mps));
        }
        // Each half of the batch (one lavapipe thread's range) holds half of each class.
        assert_eq!(classes, vec![0, 1, 0, 0, 1, 0]);
    }

    #[test]
    fn handles_empty_and_partial_blocks() {
        assert!(lane_order(&[], 16).is_empty());
        // Class 0: 0, 2, 4, 6, 8 (one full block, one partial); class 1: 1, 3, 5, 7 (one block).
        let ps: Vec<Params> = (0..9).map(|i| params(i % 2, i as f32)).collect();
        let o = lane_order(&ps, 4);
        assert_eq!(o, vec![0, 2, 4, 6, 1, 3, 5, 7, 8]);
    }
}
