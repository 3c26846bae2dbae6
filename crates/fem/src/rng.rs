//! The deterministic pseudo-random source of the eigen solver's start
//! vectors and of the solve and symmetry checks (the same numbers on every
//! run and machine).

/// Deterministic pseudo-random numbers for start and restart vectors.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    /// Uniform in [−1, 1).
    pub(crate) fn next_signed(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
