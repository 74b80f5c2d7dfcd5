//! Whether the CPU this runs on has the instruction-set extensions the build was compiled for
//! (`.cargo/config.toml`: x86-64-v3 on x86-64).

/// The x86-64-v3 extensions (beyond v2) that this CPU and its OS lack, by name; empty on a
/// build for another level or architecture. Read from cpuid and XCR0 directly:
/// `is_x86_feature_detected!` is constant `true` for an extension the build enables, and a
/// build for x86-64-v3 started on an older CPU would otherwise die of an illegal instruction.
/// Integer code only, so that it runs on any x86-64 (checked with `qemu-x86_64 -cpu Nehalem`).
pub fn missing_cpu_features() -> &'static [&'static str] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};
        // SAFETY: cpuid exists on every x86-64 CPU; xgetbv is read only when cpuid reports
        // OSXSAVE, which is when the OS enables it.
        let ok = unsafe {
            let l1 = __cpuid(1).ecx;
            let l7 = __cpuid_count(7, 0).ebx;
            let ext = __cpuid(0x8000_0001).ecx;
            let bit = |word: u32, b: u32| word & (1 << b) != 0;
            let cpu = bit(l1, 12) // FMA
                && bit(l1, 22) // MOVBE
                && bit(l1, 27) // OSXSAVE
                && bit(l1, 28) // AVX
                && bit(l1, 29) // F16C
                && bit(l7, 3) // BMI1
                && bit(l7, 5) // AVX2
                && bit(l7, 8) // BMI2
                && bit(ext, 5); // LZCNT
                                // The OS saves the SSE and AVX registers (XCR0 bits 1 and 2).
            cpu && _xgetbv(0) & 0b110 == 0b110
        };
        if !ok {
            return &[
                "avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "lzcnt", "movbe",
            ];
        }
    }
    &[]
}
