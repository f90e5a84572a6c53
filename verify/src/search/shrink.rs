//! Drawing case k of a search, and shrinking a failing case with proptest's own
//! `ValueTree::simplify` / `complicate` towards the smallest case that still breaks
//! the same property.
//!
//! Case k's value tree comes from proptest's ChaCha generator seeded with 32 bytes
//! of splitmix64 of (search seed, k): the same tree, the same case and the same
//! shrinking steps on every machine and thread count.

use proptest::strategy::{SBoxedStrategy, Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use tether_sim::campaign::splitmix64;

use super::case::Case;

/// The seed of case `index` of a search seeded `seed`.
pub fn case_seed(seed: u64, index: u64) -> u64 {
    splitmix64(seed ^ splitmix64(index))
}

/// The value tree of case `index`.
pub(super) fn tree(
    strategy: &SBoxedStrategy<Case>,
    seed: u64,
    index: u64,
) -> Box<dyn ValueTree<Value = Case>> {
    let key = case_seed(seed, index);
    let mut bytes = [0u8; 32];
    for (k, chunk) in bytes.chunks_exact_mut(8).enumerate() {
        chunk.copy_from_slice(&splitmix64(key ^ splitmix64(k as u64 + 1)).to_le_bytes());
    }
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &bytes);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    // The case strategies filter nothing, so a tree always comes.
    strategy
        .new_tree(&mut runner)
        .expect("the case strategy rejects no value")
}

/// Case `index` of a search seeded `seed`.
pub fn draw(strategy: &SBoxedStrategy<Case>, seed: u64, index: u64) -> Case {
    tree(strategy, seed, index).current()
}

/// The result of shrinking.
#[derive(Debug, Clone)]
pub struct Shrunk {
    /// The smallest failing case found.
    pub case: Case,
    /// How many candidate cases were run.
    pub runs: u64,
    /// Whether the budget ran out before proptest had nothing simpler to try.
    pub exhausted: bool,
}

/// Shrinks case `index` (which `fails`) while `fails` still holds, running at
/// most `budget` candidates: proptest's loop (simplify after each failure,
/// complicate after each pass), carried on to the next member of the case when a
/// pass cannot be complicated. The result always fails.
pub fn shrink(
    strategy: &SBoxedStrategy<Case>,
    seed: u64,
    index: u64,
    budget: u64,
    mut fails: impl FnMut(&Case) -> bool,
) -> Shrunk {
    let mut tree = tree(strategy, seed, index);
    let mut best = tree.current();
    let mut runs = 0;
    let mut exhausted = false;
    if tree.simplify() {
        loop {
            if runs >= budget {
                exhausted = true;
                break;
            }
            let candidate = tree.current();
            runs += 1;
            if fails(&candidate) {
                best = candidate;
                if !tree.simplify() {
                    break;
                }
            } else if !tree.complicate() && !tree.simplify() {
                // proptest's runner stops once a pass cannot be complicated; a
                // tuple's later members (the duration, the disturbance) would then
                // never shrink, so simplify on from there until nothing is left.
                break;
            }
        }
    }
    Shrunk {
        case: best,
        runs,
        exhausted,
    }
}
