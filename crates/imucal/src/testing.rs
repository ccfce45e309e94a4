//! Helpers shared by the unit tests of several modules (compiled for tests only).

/// The unit tests' one deterministic random generator: a 64-bit LCG (Knuth's MMIX
/// constants), seeded by its field, so every run draws the same data. Each test maps the
/// states to the values it needs.
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    /// The next 64-bit state.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// A uniform number in [0, 1) (the high 53 bits).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` unit directions on a Fibonacci spiral over the whole sphere (evenly spread: equal
/// steps in `z`, the golden angle between neighbours in azimuth), from near +z to near −z.
pub(crate) fn spiral(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}
