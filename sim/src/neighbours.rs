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
    /// The previous call's sorted order: points move little between calls, so keying
    /// them in this order leaves an almost sorted array, which the adaptive sort
    /// finishes in about linear time.
    order: Vec<u32>,
}

/// Runs of occupied cells handled per parallel task.
const RUNS_PER_TASK: usize = 2048;

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fills `out` with every pair `(i, j)`, `i < j`, with `‖x_i − x_j‖ < radius`.
    ///
    /// Cells are keyed linearly (`key = Σ c_k · stride_k`, with a one-cell border so
    /// that no neighbour of an occupied cell wraps around), so the key of a
    /// neighbouring cell is the key plus a constant per offset, and the occupied
    /// cells' neighbours are found by one merge-like sweep per offset over the sorted
    /// keys: O(N log N) for the sort, O(N) after it. Non-finite positions are never
    /// paired (the caller reports them).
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
        let finite = |p: &Vector<D>| p.iter().all(|x| x.is_finite());
        let mut lo = [Real::INFINITY; D];
        let mut hi = [Real::NEG_INFINITY; D];
        for p in points.iter().filter(|p| finite(p)) {
            for k in 0..D {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo[0] > hi[0] {
            return;
        }
        // Cells of width ≥ radius; widen them if the grid would not fit a u64 key.
        if (0..D).any(|k| !(hi[k] - lo[k]).is_finite()) {
            // Coordinates near ±f64::MAX: no grid spans them; pair by brute force.
            out.extend(pairs_within_brute_force(points, radius));
            return;
        }
        let mut cell = radius;
        let dims = loop {
            let mut dims = [1u64; 3];
            for k in 0..D {
                // Saturating: a span beyond 2^64 cells widens the cells instead.
                dims[k] = (((hi[k] - lo[k]) / cell).floor() as u64).saturating_add(3);
            }
            let fits = dims[..D]
                .iter()
                .try_fold(1u64, |acc, &d| acc.checked_mul(d))
                .is_some();
            if fits && dims[..D].iter().all(|&d| d < u64::MAX / 4) {
                break dims;
            }
            cell *= 2.0;
        };
        let mut strides = [0i64; 3];
        let mut stride = 1u64;
        for k in (0..D).rev() {
            strides[k] = stride as i64;
            stride = stride.saturating_mul(dims[k]);
        }
        let inv = 1.0 / cell;
        let key_of = |p: &Vector<D>| {
            let mut key = 0u64;
            for k in 0..D {
                let c = (((p[k] - lo[k]) * inv).floor() as u64)
                    .saturating_add(1)
                    .min(dims[k] - 2);
                key += c * strides[k] as u64;
            }
            key
        };
        if self.order.len() != points.len() {
            self.order.clear();
            self.order.extend(0..points.len() as u32);
        }
        self.keyed.clear();
        self.keyed.extend(
            self.order
                .iter()
                .map(|&i| (i, &points[i as usize]))
                .filter(|(_, p)| finite(p))
                .map(|(i, p)| (key_of(p), i)),
        );
        // (key, index) pairs are distinct, so any correct sort gives the same order.
        if self.keyed.len() > 4 * RUNS_PER_TASK {
            self.keyed.par_sort();
        } else {
            self.keyed.sort();
        }
        if self.keyed.len() == points.len() {
            self.order.clear();
            self.order.extend(self.keyed.iter().map(|&(_, i)| i));
        }
        self.runs.clear();
        let mut start = 0;
        for k in 1..=self.keyed.len() {
            if k == self.keyed.len() || self.keyed[k].0 != self.keyed[start].0 {
                self.runs
                    .push((self.keyed[start].0, start as u32, k as u32));
                start = k;
            }
        }
        let deltas: Vec<u64> = half_offsets(D)
            .iter()
            .map(|off| (0..D).map(|k| off[k] * strides[k]).sum::<i64>() as u64)
            .collect();
        let r2 = radius * radius;
        let (keyed, runs) = (&self.keyed, &self.runs);
        let close = |i: u32, j: u32| (points[i as usize] - points[j as usize]).norm_squared() < r2;
        let chunks: Vec<Vec<Pair>> = runs
            .par_chunks(RUNS_PER_TASK)
            .map(|chunk| {
                let mut local = Vec::new();
                // One cursor per offset into `runs`, advanced monotonically.
                let mut cursors: Vec<usize> = deltas
                    .iter()
                    .map(|&d| runs.partition_point(|r| r.0 < chunk[0].0 + d))
                    .collect();
                for &(key, a0, a1) in chunk {
                    let members = &keyed[a0 as usize..a1 as usize];
                    for (x, &(_, i)) in members.iter().enumerate() {
                        for &(_, j) in &members[x + 1..] {
                            if close(i, j) {
                                local.push((i.min(j), i.max(j)));
                            }
                        }
                    }
                    for (cursor, &delta) in cursors.iter_mut().zip(&deltas) {
                        let target = key + delta;
                        while *cursor < runs.len() && runs[*cursor].0 < target {
                            *cursor += 1;
                        }
                        if *cursor == runs.len() || runs[*cursor].0 != target {
                            continue;
                        }
                        let (_, b0, b1) = runs[*cursor];
                        for &(_, i) in members {
                            for &(_, j) in &keyed[b0 as usize..b1 as usize] {
                                if close(i, j) {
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
    fn extreme_coordinates_do_not_panic() {
        let points = vec![
            Vector::<2>::new(-1.7e308, 0.0),
            Vector::<2>::new(1.7e308, 0.0),
            Vector::<2>::new(1.7e308, 0.5),
        ];
        let mut out = Vec::new();
        NeighbourGrid::new().pairs_within(&points, 1.0, &mut out);
        assert_eq!(out, vec![(1, 2)]);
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
