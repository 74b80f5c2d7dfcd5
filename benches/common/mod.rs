//! What the benchmarks share.

/// A comma-separated list from the environment (CRASHSWEEP_BENCH_SIZES, ..._BACKENDS), or the
/// default.
pub fn env_list(key: &str, default: &str) -> Vec<String> {
    std::env::var(key)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}
