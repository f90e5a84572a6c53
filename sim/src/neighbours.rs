//! Neighbour search: every pair closer than a radius, in O(N) at fixed density.
//!
//! Points are binned in a uniform grid with cells at least as wide as the radius,
//! keyed by their linearised cell coordinates and sorted; each occupied cell is then
//! paired with itself and with the half of its neighbouring cells that come later in
//! lexicographic order, so each pair is seen once. The output order depends only on
//! the positions, never on the thread count.

use rayon::prelude::*;

use crate::{Real, Vector};

/// A pair of indices `(i, j)` with `i < j`.
pub type Pair = (u32, u32);

/// Reusable buffers of the grid search.
#[derive(Debug, Default, Clone)]
pub struct NeighbourGrid {
    keyed: Vec<(u64, u32)>,
    runs: Vec<(u64, u32, u32)>,
    coords: Vec<[i64; 3]>,
}

/// Runs of occupied cells handled per parallel task.
const RUNS_PER_TASK: usize = 512;

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fills `out` with every pair `(i, j)`, `i < j`, with `‖x_i − x_j‖ < radius`.
    ///
    /// Non-finite positions are never paired (the caller reports them).
    pub fn pairs_within<const D: usize>(
        &mut self,
        points: &[Vector<D>],
        radius: Real,
        out: &mut Vec<Pair>,
    ) {
        out.clear();
        if points.len() < 2 || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let mut lo = [Real::INFINITY; D];
        let mut hi = [Real::NEG_INFINITY; D];
        for p in points.iter().filter(|p| p.iter().all(|x| x.is_finite())) {
            for k in 0..D {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo[0] > hi[0] {
            return;
        }
        // Cells of width ≥ radius; widen them if the grid would not fit a u64 key.
        let mut cell = radius;
        let dims = loop {
            let dims: Vec<u64> = (0..D)
                .map(|k| ((hi[k] - lo[k]) / cell).floor() as u64 + 3)
                .collect();
            let fits = dims
                .iter()
                .try_fold(1u64, |acc, &d| acc.checked_mul(d))
                .is_some();
            if fits {
                break dims;
            }
            cell *= 2.0;
        };
        let key_of = |c: &[i64; 3]| -> Option<u64> {
            let mut key = 0u64;
            for k in 0..D {
                if c[k] < 0 || c[k] as u64 >= dims[k] {
                    return None;
                }
                key = key * dims[k] + c[k] as u64;
            }
            Some(key)
        };
        self.coords.clear();
        self.keyed.clear();
        for (i, p) in points.iter().enumerate() {
            let mut c = [0i64; 3];
            if !p.iter().all(|x| x.is_finite()) {
                self.coords.push(c);
                continue;
            }
            for k in 0..D {
                c[k] = ((p[k] - lo[k]) / cell).floor() as i64 + 1;
            }
            self.coords.push(c);
            self.keyed
                .push((key_of(&c).expect("inside the grid"), i as u32));
        }
        self.keyed.sort_unstable();
        self.runs.clear();
        let mut start = 0;
        for k in 1..=self.keyed.len() {
            if k == self.keyed.len() || self.keyed[k].0 != self.keyed[start].0 {
                self.runs
                    .push((self.keyed[start].0, start as u32, k as u32));
                start = k;
            }
        }
        let offsets = half_offsets(D);
        let r2 = radius * radius;
        let (keyed, runs, coords) = (&self.keyed, &self.runs, &self.coords);
        let chunks: Vec<Vec<Pair>> = runs
            .par_chunks(RUNS_PER_TASK)
            .map(|chunk| {
                let mut local = Vec::new();
                for &(_, a0, a1) in chunk {
                    let members = &keyed[a0 as usize..a1 as usize];
                    let base = coords[members[0].1 as usize];
                    // Within the cell.
                    for (x, &(_, i)) in members.iter().enumerate() {
                        for &(_, j) in &members[x + 1..] {
                            if (points[i as usize] - points[j as usize]).norm_squared() < r2 {
                                local.push((i.min(j), i.max(j)));
                            }
                        }
                    }
                    // With the later half of the neighbouring cells.
                    for off in &offsets {
                        let mut c = base;
                        for k in 0..D {
                            c[k] += off[k];
                        }
                        let Some(key) = key_of(&c) else { continue };
                        let Ok(r) = runs.binary_search_by_key(&key, |run| run.0) else {
                            continue;
                        };
                        let (_, b0, b1) = runs[r];
                        for &(_, i) in members {
                            for &(_, j) in &keyed[b0 as usize..b1 as usize] {
                                if (points[i as usize] - points[j as usize]).norm_squared() < r2 {
                                    local.push((i.min(j), i.max(j)));
                                }
                            }
                        }
                    }
                }
                local
            })
            .collect();
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }
}

/// The offsets in {−1, 0, 1}^D whose first non-zero entry is +1.
fn half_offsets(d: usize) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    let total = 3usize.pow(d as u32);
    for code in 0..total {
        let mut off = [0i64; 3];
        let mut c = code;
        for o in off.iter_mut().take(d) {
            *o = (c % 3) as i64 - 1;
            c /= 3;
        }
        if off[..d].iter().find(|&&x| x != 0) == Some(&1) {
            out.push(off);
        }
    }
    out
}

/// The reference: every pair within `radius` by brute force, in (i, j) order.
pub fn pairs_within_brute_force<const D: usize>(points: &[Vector<D>], radius: Real) -> Vec<Pair> {
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            if (points[i] - points[j]).norm_squared() < radius * radius {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sorted(mut v: Vec<Pair>) -> Vec<Pair> {
        v.sort_unstable();
        v
    }

    proptest! {
        #[test]
        fn the_grid_finds_exactly_the_brute_force_pairs_2d(
            pts in proptest::collection::vec((-20.0f64..20.0, -20.0f64..20.0), 0..300),
            radius in 0.05f64..6.0,
        ) {
            let points: Vec<Vector<2>> = pts.iter().map(|&(x, y)| Vector::<2>::new(x, y)).collect();
            let mut out = Vec::new();
            NeighbourGrid::new().pairs_within(&points, radius, &mut out);
            prop_assert_eq!(sorted(out), pairs_within_brute_force(&points, radius));
        }

        #[test]
        fn the_grid_finds_exactly_the_brute_force_pairs_3d(
            pts in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), 0..300),
            radius in 0.05f64..3.0,
        ) {
            let points: Vec<Vector<3>> = pts.iter().map(|&(x, y, z)| Vector::<3>::new(x, y, z)).collect();
            let mut out = Vec::new();
            NeighbourGrid::new().pairs_within(&points, radius, &mut out);
            prop_assert_eq!(sorted(out), pairs_within_brute_force(&points, radius));
        }
    }

    #[test]
    fn sparse_huge_extents_and_duplicates_work() {
        let points = vec![
            Vector::<2>::new(0.0, 0.0),
            Vector::<2>::new(1e15, -1e15),
            Vector::<2>::new(0.5, 0.0),
            Vector::<2>::new(0.5, 0.0),
            Vector::<2>::new(Real::NAN, 0.0),
        ];
        let mut out = Vec::new();
        NeighbourGrid::new().pairs_within(&points, 1.0, &mut out);
        assert_eq!(sorted(out), vec![(0, 2), (0, 3), (2, 3)]);
    }

    #[test]
    fn there_are_four_and_thirteen_half_offsets() {
        assert_eq!(half_offsets(2).len(), 4);
        assert_eq!(half_offsets(3).len(), 13);
    }
}
