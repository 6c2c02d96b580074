//! One portable, seeded tree of random streams.
//!
//! `run.seed` and a stage name (`"grading"`, `"polygon"`, `"placement"`, …) select a
//! [`rand_pcg::Pcg64`] state; an index (the particle number, say) selects one of its 2¹²⁷
//! independent streams. Adding a draw in one stage therefore never shifts the draws of another,
//! and a particle's shape does not depend on how many draws the particles before it took.
//! Never used inside parallel code.

use rand_pcg::Pcg64;

/// 64-bit FNV-1a of a stage name: a fixed, platform-independent hash.
fn fnv1a(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The root of all randomness of a run.
#[derive(Clone, Copy, Debug)]
pub struct SeedTree {
    seed: u64,
}

impl SeedTree {
    pub fn new(seed: u64) -> Self {
        SeedTree { seed }
    }
    /// The stream `index` of the named stage.
    pub fn stream(&self, name: &str, index: u64) -> Pcg64 {
        let state = ((self.seed as u128) << 64) | fnv1a(name) as u128;
        Pcg64::new(
            state ^ 0x9e37_79b9_7f4a_7c15_f39c_c060_5ced_c834,
            index as u128,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    #[test]
    fn streams_are_reproducible_and_distinct() {
        let t = SeedTree::new(7);
        let a: f64 = t.stream("polygon", 3).random();
        let b: f64 = t.stream("polygon", 3).random();
        let c: f64 = t.stream("polygon", 4).random();
        let d: f64 = t.stream("placement", 3).random();
        let e: f64 = SeedTree::new(8).stream("polygon", 3).random();
        assert_eq!(a, b);
        assert!(a != c && a != d && a != e);
    }
}
