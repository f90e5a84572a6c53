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
    scratch: GridScratch,
    /// The previous call's sorted order: points move little between calls, so keying
    /// them in this order leaves an almost sorted array, which is finished in about
    /// linear time.
    order: Vec<u32>,
}

/// The buffers of one search that need not survive it: shared by grids that search
/// different point sets one after the other (each keeps its own `order`).
#[derive(Debug, Default, Clone)]
pub(crate) struct GridScratch {
    /// (cell key, point), sorted.
    keyed: Vec<(u64, u32)>,
    /// The occupied cells' keys, ascending, and where each starts in `keyed` (one
    /// more start than keys: the end).
    run_keys: Vec<u64>,
    run_starts: Vec<u32>,
    /// Pairs found per parallel task, concatenated in task order.
    chunks: Vec<Vec<Pair>>,
}

/// Occupied cells handled per parallel task.
const RUNS_PER_TASK: usize = 2048;
/// Points keyed per parallel task.
const POINTS_PER_TASK: usize = 8192;
/// The key of a non-finite point: larger than any cell's (a cell key is below the
/// product of the grid's dimensions, which fits a u64), so such points sort last.
const NO_CELL: u64 = u64::MAX;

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
    /// cells' neighbours are found by one merge-like sweep per row of offsets over
    /// the sorted keys: O(N log N) for the sort at worst, O(N) after it. Non-finite
    /// positions are never paired (the caller reports them).
    pub fn pairs_within<const D: usize>(
        &mut self,
        points: &[Vector<D>],
        radius: Real,
        out: &mut Vec<Pair>,
    ) {
        pairs_within_by(
            points.len(),
            |i| points[i],
            radius,
            &mut self.order,
            &mut self.scratch,
            out,
        );
    }

    /// [`Self::pairs_within`] on the points `point(0..n)`, with this grid's buffers
    /// and the sorted order `order` of a (possibly different) point set.
    pub(crate) fn pairs_within_by<const D: usize>(
        &mut self,
        n: usize,
        point: impl Fn(usize) -> Vector<D> + Sync,
        radius: Real,
        order: Option<&mut Vec<u32>>,
        out: &mut Vec<Pair>,
    ) {
        let order = order.unwrap_or(&mut self.order);
        pairs_within_by(n, point, radius, order, &mut self.scratch, out);
    }
}

/// The shared body of the searches: see [`NeighbourGrid::pairs_within`].
fn pairs_within_by<const D: usize>(
    n: usize,
    point: impl Fn(usize) -> Vector<D> + Sync,
    radius: Real,
    order: &mut Vec<u32>,
    scratch: &mut GridScratch,
    out: &mut Vec<Pair>,
) {
    out.clear();
    if n < 2 || radius.is_nan() || radius <= 0.0 {
        return;
    }
    let finite = |p: &Vector<D>| p.iter().all(|x| x.is_finite());
    let mut lo = [Real::INFINITY; D];
    let mut hi = [Real::NEG_INFINITY; D];
    for i in 0..n {
        let p = point(i);
        if finite(&p) {
            for k in 0..D {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    if lo[0] > hi[0] {
        return;
    }
    // Cells of width ≥ radius; widen them if the grid would not fit a u64 key.
    if (0..D).any(|k| !(hi[k] - lo[k]).is_finite()) {
        // Coordinates near ±f64::MAX: no grid spans them; pair by brute force.
        let points: Vec<Vector<D>> = (0..n).map(&point).collect();
        out.extend(pairs_within_brute_force(&points, radius));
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
        if !finite(p) {
            return NO_CELL;
        }
        let mut key = 0u64;
        for k in 0..D {
            let c = (((p[k] - lo[k]) * inv).floor() as u64)
                .saturating_add(1)
                .min(dims[k] - 2);
            key += c * strides[k] as u64;
        }
        key
    };
    if order.len() != n {
        order.clear();
        order.extend(0..n as u32);
    }
    let keyed = &mut scratch.keyed;
    keyed.clear();
    keyed.resize(n, (0, 0));
    keyed
        .par_chunks_mut(POINTS_PER_TASK)
        .zip(order.par_chunks(POINTS_PER_TASK))
        .for_each(|(keyed, order)| {
            for (slot, &i) in keyed.iter_mut().zip(order) {
                *slot = (key_of(&point(i as usize)), i);
            }
        });
    // (key, index) pairs are distinct, so any correct sort gives the same order.
    sort_almost_sorted(keyed);
    let finite_count = keyed.partition_point(|&(key, _)| key != NO_CELL);
    if finite_count == n {
        order.clear();
        order.extend(keyed.iter().map(|&(_, i)| i));
    }
    keyed.truncate(finite_count);
    let (run_keys, run_starts) = (&mut scratch.run_keys, &mut scratch.run_starts);
    run_keys.clear();
    run_starts.clear();
    let mut previous = NO_CELL;
    for (k, &(key, _)) in keyed.iter().enumerate() {
        if key != previous {
            run_keys.push(key);
            run_starts.push(k as u32);
            previous = key;
        }
    }
    run_starts.push(keyed.len() as u32);
    // The half offsets in order, each as (row, position in the row): a row is three
    // cells consecutive along the last axis (stride 1), so one cursor per row finds
    // them. Row 0 is the cell's own row, where only the next cell (`+1`) is a half
    // offset: it can only be the next occupied cell.
    let offsets = half_offsets(D);
    let mut row_bases = [0u64; 5];
    let mut rows = 1;
    let mut plan = [(0usize, 0u64); 13];
    for (o, off) in offsets.iter().enumerate() {
        let last = off[D - 1];
        let delta = (0..D).map(|k| off[k] * strides[k]).sum::<i64>() as u64;
        let own = off[..D - 1].iter().all(|&x| x == 0);
        let row = if own {
            0
        } else {
            let base = delta.wrapping_sub((last + 1) as u64);
            match row_bases[1..rows].iter().position(|&b| b == base) {
                Some(r) => r + 1,
                None => {
                    row_bases[rows] = base;
                    rows += 1;
                    rows - 1
                }
            }
        };
        plan[o] = (row, delta);
    }
    let plan = &plan[..offsets.len()];
    let r2 = radius * radius;
    let (keyed, run_keys, run_starts) = (&*keyed, &*run_keys, &*run_starts);
    let runs = run_keys.len();
    let close = |i: u32, j: u32| (point(i as usize) - point(j as usize)).norm_squared() < r2;
    let members_of = |r: usize| &keyed[run_starts[r] as usize..run_starts[r + 1] as usize];
    let tasks = runs.div_ceil(RUNS_PER_TASK);
    let chunks = &mut scratch.chunks;
    chunks.resize_with(tasks, Vec::new);
    chunks.par_iter_mut().enumerate().for_each(|(task, local)| {
        local.clear();
        let first = task * RUNS_PER_TASK;
        let last = (first + RUNS_PER_TASK).min(runs);
        // One cursor per row (but the own one) into the runs, advanced monotonically:
        // the first run at or after the row's first cell.
        let mut cursors = [0usize; 5];
        for r in 1..rows {
            let target = run_keys[first].wrapping_add(row_bases[r]);
            cursors[r] = run_keys.partition_point(|&k| k < target);
        }
        for a in first..last {
            let key = run_keys[a];
            let members = members_of(a);
            for (x, &(_, i)) in members.iter().enumerate() {
                for &(_, j) in &members[x + 1..] {
                    if close(i, j) {
                        local.push((i.min(j), i.max(j)));
                    }
                }
            }
            let mut any = a + 1 < runs && run_keys[a + 1] == key.wrapping_add(1);
            for r in 1..rows {
                let target = key.wrapping_add(row_bases[r]);
                let c = &mut cursors[r];
                while *c < runs && run_keys[*c] < target {
                    *c += 1;
                }
                any |= *c < runs && run_keys[*c] <= target.saturating_add(2);
            }
            if !any {
                continue;
            }
            for &(row, delta) in plan {
                let target = key.wrapping_add(delta);
                // The cell, if occupied, is within three runs of its row's cursor.
                let from = if row == 0 { a + 1 } else { cursors[row] };
                let Some(b) = (from..(from + 3).min(runs)).find(|&b| run_keys[b] == target) else {
                    continue;
                };
                let others = members_of(b);
                for &(_, i) in members {
                    for &(_, j) in others {
                        if close(i, j) {
                            local.push((i.min(j), i.max(j)));
                        }
                    }
                }
            }
        }
    });
    let total = chunks.iter().map(Vec::len).sum();
    out.reserve(total);
    for c in chunks.iter() {
        out.extend_from_slice(c);
    }
}

/// Sorts `v`, fast when it is almost sorted (points move little between calls): an
/// insertion sort, abandoned for a merge sort once it has moved more than a few
/// elements per entry. Any correct sort gives the same result on distinct entries.
fn sort_almost_sorted(v: &mut [(u64, u32)]) {
    let budget = 4 * v.len() + 64;
    let mut moved = 0usize;
    for k in 1..v.len() {
        if v[k] >= v[k - 1] {
            continue;
        }
        let x = v[k];
        let mut j = k;
        while j > 0 && v[j - 1] > x {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
        moved += k - j;
        if moved > budget {
            if v.len() > 4 * RUNS_PER_TASK {
                v.par_sort();
            } else {
                v.sort();
            }
            return;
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

    /// The search's order, written plainly: cells by key, and in each cell its own
    /// pairs, then the pairs with each half offset's cell in `half_offsets` order,
    /// members by index. The simulation's sums run in this order.
    fn reference_order<const D: usize>(points: &[Vector<D>], radius: Real) -> Vec<Pair> {
        let mut lo = [Real::INFINITY; D];
        let mut hi = [Real::NEG_INFINITY; D];
        for p in points {
            for k in 0..D {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut dims = [1u64; 3];
        let mut strides = [0u64; 3];
        let mut stride = 1;
        for k in (0..D).rev() {
            dims[k] = ((hi[k] - lo[k]) / radius).floor() as u64 + 3;
            strides[k] = stride;
            stride *= dims[k];
        }
        let key = |p: &Vector<D>| {
            (0..D)
                .map(|k| {
                    (((p[k] - lo[k]) * (1.0 / radius)).floor() as u64 + 1).min(dims[k] - 2)
                        * strides[k]
                })
                .sum::<u64>()
        };
        let mut keyed: Vec<(u64, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p), i as u32))
            .collect();
        keyed.sort();
        let cell = |k: u64| keyed.iter().filter(move |e| e.0 == k).map(|e| e.1);
        let mut keys: Vec<u64> = keyed.iter().map(|e| e.0).collect();
        keys.dedup();
        let close = |i: u32, j: u32| {
            (points[i as usize] - points[j as usize]).norm_squared() < radius * radius
        };
        let mut out = Vec::new();
        for &k in &keys {
            let members: Vec<u32> = cell(k).collect();
            for (x, &i) in members.iter().enumerate() {
                for &j in &members[x + 1..] {
                    if close(i, j) {
                        out.push((i.min(j), i.max(j)));
                    }
                }
            }
            for off in half_offsets(D) {
                let delta: i64 = (0..D).map(|d| off[d] * strides[d] as i64).sum();
                for &i in &members {
                    for j in cell(k + delta as u64) {
                        if close(i, j) {
                            out.push((i.min(j), i.max(j)));
                        }
                    }
                }
            }
        }
        out
    }

    proptest! {
        #[test]
        fn the_grid_keeps_the_reference_order(
            pts in proptest::collection::vec((-8.0f64..8.0, -8.0f64..8.0, -2.0f64..2.0), 0..200),
            radius in 0.3f64..3.0,
        ) {
            let p2: Vec<Vector<2>> = pts.iter().map(|&(x, y, _)| Vector::<2>::new(x, y)).collect();
            let p3: Vec<Vector<3>> = pts.iter().map(|&(x, y, z)| Vector::<3>::new(x, y, z)).collect();
            let mut grid = NeighbourGrid::new();
            let mut out = Vec::new();
            grid.pairs_within(&p2, radius, &mut out);
            prop_assert_eq!(&out, &reference_order(&p2, radius));
            // Again, from the previous call's order.
            grid.pairs_within(&p2, radius, &mut out);
            prop_assert_eq!(&out, &reference_order(&p2, radius));
            NeighbourGrid::new().pairs_within(&p3, radius, &mut out);
            prop_assert_eq!(&out, &reference_order(&p3, radius));
        }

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
