//! Counter-based random numbers: the draw for scenario i depends only on (seed, i, stream), so
//! results never depend on batch size, thread count or shard split.

/// SplitMix64 finaliser of a 64-bit key.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for scenario `index`, input `stream`, under `seed`.
pub fn uniform01(seed: u64, index: u64, stream: u64) -> f64 {
    let key = mix(seed
        ^ mix(index.wrapping_add(0x9e37_79b9_7f4a_7c15))
        ^ mix(stream.wrapping_mul(0xd1b5_4a32_d192_ed03)));
    (key >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
