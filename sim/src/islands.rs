//! Islands: the connected groups of virtual agents that may interact within a step.
//!
//! Only an island's own members constrain its step size, so one stiff pair refines
//! its island alone (as rapier refines its islands of touching bodies).

use crate::neighbours::Pair;

/// Agents grouped into islands, each with the pairs inside it, in a deterministic
/// order (islands by their least member; members ascending; pairs as given).
#[derive(Debug, Default, Clone)]
pub struct Islands {
    /// For island k, its members are `members[starts[k]..starts[k+1]]`.
    pub starts: Vec<u32>,
    /// Member indices, island by island.
    pub members: Vec<u32>,
    /// For island k, its pairs (as local member positions) are
    /// `pairs[pair_starts[k]..pair_starts[k+1]]`.
    pub pair_starts: Vec<u32>,
    /// Pairs in local indices.
    pub pairs: Vec<(u32, u32)>,
    /// Union-find parents, then each member's position in its island.
    parent: Vec<u32>,
    /// Each agent's island (`u32::MAX`: none); meaningful only while there are pairs.
    island_of: Vec<u32>,
    /// Scratch, kept between builds: the islands' sizes, then their pair counts
    /// and fill points.
    sizes: Vec<u32>,
    fill: Vec<u32>,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

impl Islands {
    /// Groups `n` agents by the `pairs` that link them; agents in no pair are left
    /// out (they move alone). Returns whether agent `i` is in an island via
    /// [`Islands::is_linked`]. Without pairs this touches no per-agent buffer.
    pub fn build(&mut self, n: usize, pairs: &[Pair]) {
        self.starts.clear();
        self.starts.push(0);
        self.members.clear();
        self.pair_starts.clear();
        self.pair_starts.push(0);
        self.pairs.clear();
        if pairs.is_empty() {
            return;
        }
        self.parent.clear();
        self.parent.extend(0..n as u32);
        for &(i, j) in pairs {
            let (a, b) = (find(&mut self.parent, i), find(&mut self.parent, j));
            if a != b {
                // The smaller index becomes the root: deterministic.
                let (lo, hi) = (a.min(b), a.max(b));
                self.parent[hi as usize] = lo;
            }
        }
        // Linked agents first get their root (the least member of their island).
        let island_of = &mut self.island_of;
        island_of.clear();
        island_of.resize(n, u32::MAX);
        for &(i, j) in pairs {
            island_of[i as usize] = 0;
            island_of[j as usize] = 0;
        }
        for (i, root) in island_of.iter_mut().enumerate() {
            if *root != u32::MAX {
                *root = find(&mut self.parent, i as u32);
            }
        }
        // Then, in ascending order (so each root comes before its island's other
        // members), their island (numbered by root) and their position in it.
        let sizes = &mut self.sizes;
        sizes.clear();
        for i in 0..n {
            let root = island_of[i];
            if root == u32::MAX {
                continue;
            }
            let k = if root as usize == i {
                sizes.push(0);
                sizes.len() as u32 - 1
            } else {
                island_of[root as usize]
            };
            island_of[i] = k;
            self.parent[i] = sizes[k as usize];
            sizes[k as usize] += 1;
        }
        let local = &self.parent;
        for s in sizes.iter() {
            let last = *self.starts.last().expect("non-empty");
            self.starts.push(last + s);
        }
        self.members
            .resize(*self.starts.last().expect("non-empty") as usize, 0);
        for (i, &k) in island_of.iter().enumerate() {
            if k != u32::MAX {
                self.members[(self.starts[k as usize] + local[i]) as usize] = i as u32;
            }
        }
        let fill = &mut self.fill;
        fill.clear();
        fill.resize(sizes.len(), 0); // the pair counts
        for &(i, _) in pairs {
            fill[island_of[i as usize] as usize] += 1;
        }
        for c in fill.iter() {
            let last = *self.pair_starts.last().expect("non-empty");
            self.pair_starts.push(last + c);
        }
        self.pairs.resize(pairs.len(), (0, 0));
        fill.clear();
        fill.extend_from_slice(&self.pair_starts); // where each island's pairs go
        for &(i, j) in pairs {
            let k = island_of[i as usize] as usize;
            self.pairs[fill[k] as usize] = (local[i as usize], local[j as usize]);
            fill[k] += 1;
        }
    }

    /// How many islands.
    pub fn len(&self) -> usize {
        self.starts.len() - 1
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether agent `i` belongs to an island (has a partner).
    pub fn is_linked(&self, i: usize) -> bool {
        !self.pairs.is_empty() && self.island_of[i] != u32::MAX
    }

    /// Island k: (members, local pairs).
    pub fn island(&self, k: usize) -> (&[u32], &[(u32, u32)]) {
        let m = &self.members[self.starts[k] as usize..self.starts[k + 1] as usize];
        let p = &self.pairs[self.pair_starts[k] as usize..self.pair_starts[k + 1] as usize];
        (m, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_form_one_island_and_loners_none() {
        let mut isl = Islands::default();
        isl.build(7, &[(0, 3), (3, 5), (1, 2)]);
        assert_eq!(isl.len(), 2);
        assert_eq!(isl.island(0).0, &[0, 3, 5]);
        assert_eq!(isl.island(0).1, &[(0, 1), (1, 2)]);
        assert_eq!(isl.island(1).0, &[1, 2]);
        assert_eq!(isl.island(1).1, &[(0, 1)]);
        assert!(!isl.is_linked(4) && !isl.is_linked(6));
    }
}
