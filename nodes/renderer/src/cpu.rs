//! The renderer's hot paths are compiled twice: for any x86-64, and for AVX2 with FMA (vector
//! loops twice as wide), picked at run time where the CPU has them. A `#[target_feature]`
//! function passes its features only to what it inlines, so the paths it runs are
//! `#[inline(always)]`. A closure keeps the features of the function it is written in: the ones
//! that did not inline there (iterator folds, `array::from_fn`, `is_some_and` around a whole
//! row; `perf` shows them as symbols of their own) were rewritten as plain loops and matches.

/// Whether this CPU runs the AVX2 builds.
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    false
}
