//! The renderer's hot paths are compiled twice: for any x86-64, and for AVX2 with FMA (vector
//! loops twice as wide), picked at run time where the CPU has them. A `#[target_feature]`
//! function passes its features only to what it inlines, so the paths it runs are
//! `#[inline(always)]` and written without closures, which keep the features of the function
//! they are written in.

/// Whether this CPU runs the AVX2 builds.
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    false
}
