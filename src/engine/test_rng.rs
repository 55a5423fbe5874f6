//! A small deterministic generator for unit tests whose values only need to differ
//! everywhere (xorshift64): no crate, and the same numbers on every platform.

/// Uniform numbers in [0, 1) from `seed` (not zero).
pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}
