//! What the verify tests share: a small deterministic generator (xorshift), so
//! that random points are the same on every run. Each test binary uses part of it.
#![allow(dead_code)]

/// xorshift64 on a fixed seed.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−1, 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }

    /// n components uniform in [−scale, scale).
    pub fn vector(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * self.signed()).collect()
    }

    /// A uniformly random unit vector of the plane.
    pub fn unit(&mut self) -> [f64; 2] {
        let a = std::f64::consts::TAU * self.next();
        [a.cos(), a.sin()]
    }
}
