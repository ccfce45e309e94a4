//! Shared helpers of the integration tests.

pub mod demo_data;
pub mod live_snapshot;

/// The tests' deterministic random generator: a 64-bit LCG (Knuth's MMIX constants), seeded
/// by its field, so every run draws the same data. (`demo_data` keeps its own xorshift
/// `Noise`: the `plot_demo` example shares that file and draws the same figures.)
pub struct Lcg(pub u64);

impl Lcg {
    /// The next 64-bit state.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// A uniform number in [0, 1) (the high 53 bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
