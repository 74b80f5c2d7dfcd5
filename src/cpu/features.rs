//! The instruction-set extensions this build was compiled for (`.cargo/config.toml`: x86-64-v3
//! on x86-64) against those of the CPU it runs on.

/// Extensions the build may use that this CPU lacks. Started on such a CPU, a build for
/// x86-64-v3 would otherwise die of an illegal instruction at its first vector operation.
pub fn missing_cpu_features() -> Vec<&'static str> {
    #[allow(unused_mut)]
    let mut missing = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! check {
            ($($f:tt),*) => {$(
                if cfg!(target_feature = $f) && !std::arch::is_x86_feature_detected!($f) {
                    missing.push($f);
                }
            )*};
        }
        check!("avx", "avx2", "fma", "bmi1", "bmi2", "f16c", "lzcnt", "movbe");
    }
    missing
}
