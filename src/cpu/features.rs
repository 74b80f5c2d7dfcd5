//! Whether the CPU this runs on has the instruction-set extensions the build was compiled for
//! (`.cargo/config.toml`: x86-64-v3 on x86-64).

/// Whether this CPU and its OS run the build's code: on a build for x86-64-v3, whether they
/// have AVX, AVX2, FMA, BMI1, BMI2, F16C, LZCNT and MOVBE (true on any other build). Read from
/// cpuid and XCR0 directly: `is_x86_feature_detected!` is constant `true` for an extension the
/// build enables, and a build for x86-64-v3 started on an older CPU would otherwise die of an
/// illegal instruction. Integer code only, so that it runs on any x86-64 (tests/cpu_features.rs
/// runs the binary under `qemu-x86_64 -cpu Nehalem`).
pub fn cpu_runs_this_build() -> bool {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};
        let bit = |word: u32, b: u32| word & (1 << b) != 0;
        // SAFETY: cpuid exists on every x86-64 CPU (newer Rust declares these intrinsics safe).
        #[allow(unused_unsafe)]
        let (l1, l7, ext) = unsafe {
            (
                __cpuid(1).ecx,
                __cpuid_count(7, 0).ebx,
                __cpuid(0x8000_0001).ecx,
            )
        };
        let fma = bit(l1, 12);
        let movbe = bit(l1, 22);
        let osxsave = bit(l1, 27);
        let avx = bit(l1, 28);
        let f16c = bit(l1, 29);
        let (bmi1, avx2, bmi2) = (bit(l7, 3), bit(l7, 5), bit(l7, 8));
        let lzcnt = bit(ext, 5);
        if !(fma && movbe && osxsave && avx && f16c && bmi1 && avx2 && bmi2 && lzcnt) {
            return false;
        }
        // The OS saves the SSE and AVX registers (XCR0 bits 1 and 2). SAFETY: xgetbv exists
        // where cpuid reports OSXSAVE, checked above.
        #[allow(unused_unsafe)]
        let xcr0 = unsafe { _xgetbv(0) };
        return xcr0 & 0b110 == 0b110;
    }
    #[allow(unreachable_code)]
    true
}
