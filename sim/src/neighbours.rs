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

/// The buffers of one search that need not survive it: shared by searches of
/// different point sets one after the other (each keeps its own `order`).
#[derive(Debug, Default, Clone)]
struct GridScratch {
    /// (cell key, point), sorted.
    keyed: Vec<(u64, u32)>,
    /// Where each occupied cell (run of equal keys) starts in `keyed`, ascending,
    /// and the end.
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

/// The bounding box of the finite points among `point(0..n)`: `(lo, hi)`, with
/// `lo[0] > hi[0]` if there is none.
pub(crate) fn bounds<const D: usize>(
    n: usize,
    point: impl Fn(usize) -> Vector<D>,
) -> ([Real; D], [Real; D]) {
    let mut b = ([Real::INFINITY; D], [Real::NEG_INFINITY; D]);
    for i in 0..n {
        include(&mut b, &point(i));
    }
    b
}

/// Grows the box `b` to hold `p`, if `p` is finite.
pub(crate) fn include<const D: usize>(b: &mut ([Real; D], [Real; D]), p: &Vector<D>) {
    if p.iter().all(|x| x.is_finite()) {
        for k in 0..D {
            b.0[k] = b.0[k].min(p[k]);
            b.1[k] = b.1[k].max(p[k]);
        }
    }
}

/// The grid laid over a bounding box for a radius: cells of width ≥ radius, keyed
/// linearly (`key = Σ c_k · stride_k`, with a one-cell border so that no neighbour
/// of an occupied cell wraps around).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame<const D: usize> {
    lo: [Real; D],
    inv: Real,
    dims: [u64; 3],
    strides: [i64; 3],
}

/// What a search can do on a bounding box.
enum Layout<const D: usize> {
    /// No finite point.
    Empty,
    /// Coordinates near ±f64::MAX: no grid spans them.
    BruteForce,
    Grid(Frame<D>),
}

impl<const D: usize> Frame<D> {
    fn layout(b: &([Real; D], [Real; D]), radius: Real) -> Layout<D> {
        let (lo, hi) = b;
        if lo[0] > hi[0] {
            return Layout::Empty;
        }
        if (0..D).any(|k| !(hi[k] - lo[k]).is_finite()) {
            return Layout::BruteForce;
        }
        // Cells of width ≥ radius; widen them if the grid would not fit a u64 key.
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
        Layout::Grid(Self {
            lo: *lo,
            inv: 1.0 / cell,
            dims,
            strides,
        })
    }

    /// The grid for `radius` over the box `b`, if a grid spans it.
    pub(crate) fn new(b: &([Real; D], [Real; D]), radius: Real) -> Option<Self> {
        match Self::layout(b, radius) {
            Layout::Grid(f) => Some(f),
            Layout::Empty | Layout::BruteForce => None,
        }
    }

    /// The key of the cell of `p` ([`NO_CELL`] if `p` is not finite).
    fn key(&self, p: &Vector<D>) -> u64 {
        if !p.iter().all(|x| x.is_finite()) {
            return NO_CELL;
        }
        let mut key = 0u64;
        for k in 0..D {
            let c = (((p[k] - self.lo[k]) * self.inv).floor() as u64)
                .saturating_add(1)
                .min(self.dims[k] - 2);
            key += c * self.strides[k] as u64;
        }
        key
    }

    /// The linear key step of an offset in cells.
    fn delta(&self, off: &[i64; 3]) -> u64 {
        (0..D).map(|k| off[k] * self.strides[k]).sum::<i64>() as u64
    }

    /// Where the search of this grid (see [`NeighbourGrid::pairs_within`]) lists the
    /// pair of points `i` at `pi` and `j` at `pj`, if they are within the radius:
    /// pairs sort in the search's order by this key.
    pub(crate) fn pair_rank(
        &self,
        (i, pi): (u32, &Vector<D>),
        (j, pj): (u32, &Vector<D>),
    ) -> (u64, usize, u32, u32) {
        self.rank_of_keys((i, self.key(pi)), (j, self.key(pj)))
    }

    /// [`Self::pair_rank`] of points `i` and `j` in the cells of keys `ki` and `kj`.
    fn rank_of_keys(&self, (i, ki): (u32, u64), (j, kj): (u32, u64)) -> (u64, usize, u32, u32) {
        if ki == kj {
            return (ki, 0, i.min(j), i.max(j));
        }
        // Listed from the cell with the smaller key, the other being a half offset.
        let ((ka, a), (kb, b)) = if ki < kj {
            ((ki, i), (kj, j))
        } else {
            ((kj, j), (ki, i))
        };
        let section = half_offsets(D)
            .iter()
            .position(|off| self.delta(off) == kb - ka)
            .map_or(usize::MAX, |o| o + 1);
        (ka, section, a, b)
    }
}

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fills `out` with every pair `(i, j)`, `i < j`, with `‖x_i − x_j‖ < radius`.
    ///
    /// The occupied cells are found by sorting the points' cell keys. The key of a
    /// neighbouring cell is the key plus a constant per offset, and the offsets form
    /// rows along the last axis (stride 1), so the occupied cells' neighbours are
    /// found by one merge-like sweep per row over the sorted keys: O(N log N) for
    /// the sort at worst, O(N) after it. Each cell lists its own pairs, then those
    /// with each later neighbouring cell in turn. Non-finite positions are never
    /// paired (the caller reports them).
    pub fn pairs_within<const D: usize>(
        &mut self,
        points: &[Vector<D>],
        radius: Real,
        out: &mut Vec<Pair>,
    ) {
        self.pairs_within_by(points.len(), |i| points[i], radius, None, out);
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
        out.clear();
        if n < 2 || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let b = bounds(n, &point);
        let frame = match Frame::layout(&b, radius) {
            Layout::Empty => return,
            Layout::BruteForce => {
                let points: Vec<Vector<D>> = (0..n).map(&point).collect();
                out.extend(pairs_within_brute_force(&points, radius));
                return;
            }
            Layout::Grid(f) => f,
        };
        let r2 = radius * radius;
        let close = |i: u32, j: u32| (point(i as usize) - point(j as usize)).norm_squared() < r2;
        if n <= FEW {
            few_pairs_within(n, &point, &frame, close, out);
        } else {
            let order = order.unwrap_or(&mut self.order);
            self.scratch.sort(n, &point, &frame, order);
            self.scratch.search(&frame, close, out);
        }
    }
}

/// Two points within `radius` of each other, if two of `points` share a cube of
/// side `radius/√D` (the lowest such pair in cell order, its distance checked);
/// `None` says no cube holds two points, so that a search at a radius `c·radius`
/// finds at most `(2c√D + 2)^D` neighbours a point: O(N) pairs however crowded
/// the input (an overcrowded start of a million vehicles is refused in O(N log N)
/// time and O(N) memory, not after listing its 10¹¹ close pairs). Also `None` where
/// the cubes cannot be numbered (a box wider than 9e18 sides).
pub(crate) fn crowded_pair<const D: usize>(points: &[Vector<D>], radius: Real) -> Option<Pair> {
    let side = radius / (D as Real).sqrt();
    if !side.is_finite() || side <= 0.0 {
        return None;
    }
    // Cubes counted from the box's corner, so that only the box's extent, not where
    // it sits, must be numbered (the keys' rounding moves points between cubes,
    // which costs nothing: a pair is checked before it is reported).
    let (lo, _) = bounds(points.len(), |i| points[i]);
    let mut keyed: Vec<([i64; D], u32)> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let mut cell = [0i64; D];
        for ((c, x), lo) in cell.iter_mut().zip(p.iter()).zip(lo) {
            let k = ((x - lo) / side).floor();
            if !k.is_finite() || k.abs() >= 9e18 {
                return None;
            }
            *c = k as i64;
        }
        keyed.push((cell, i as u32));
    }
    keyed.sort_unstable();
    keyed.windows(2).find_map(|w| {
        let ((a, i), (b, j)) = (w[0], w[1]);
        let close = (points[i as usize] - points[j as usize]).norm() <= radius;
        (a == b && close).then_some((i.min(j), i.max(j)))
    })
}

/// Up to this many points, every pair is tested and the pairs found are put in the
/// grid search's order ([`Frame::pair_rank`]): cheaper than sorting them into cells.
pub(crate) const FEW: usize = 16;

/// [`GridScratch::search`]'s result for `n ≤ FEW` points, from all pairs: the pairs
/// `(i, j)`, `i < j`, for which `close(i, j)` holds, in the search's order on `frame`.
fn few_pairs_within<const D: usize>(
    n: usize,
    point: &impl Fn(usize) -> Vector<D>,
    frame: &Frame<D>,
    close: impl Fn(u32, u32) -> bool,
    out: &mut Vec<Pair>,
) {
    debug_assert!(n <= FEW);
    let mut keys = [0u64; FEW];
    for (i, key) in keys.iter_mut().enumerate().take(n) {
        *key = frame.key(&point(i));
    }
    for i in 0..n as u32 {
        for j in i + 1..n as u32 {
            // A non-finite point has no cell, so the grid never pairs it.
            let finite = keys[i as usize] != NO_CELL && keys[j as usize] != NO_CELL;
            if finite && close(i, j) {
                out.push((i, j));
            }
        }
    }
    let rank = |&(i, j): &Pair| frame.rank_of_keys((i, keys[i as usize]), (j, keys[j as usize]));
    // A pair that rounding put two cells apart (its section is usize::MAX) is one the
    // grid does not see either.
    out.retain(|pair| rank(pair).1 != usize::MAX);
    out.sort_unstable_by_key(rank);
}

impl GridScratch {
    /// Sorts the points into their cells: `keyed` by (key, index) and the runs of
    /// equal keys. Keys them in `order` (the last sorted order, updated).
    fn sort<const D: usize>(
        &mut self,
        n: usize,
        point: &(impl Fn(usize) -> Vector<D> + Sync),
        frame: &Frame<D>,
        order: &mut Vec<u32>,
    ) {
        if order.len() != n {
            order.clear();
            order.extend(0..n as u32);
        }
        let keyed = &mut self.keyed;
        keyed.clear();
        keyed.resize(n, (0, 0));
        keyed
            .par_chunks_mut(POINTS_PER_TASK)
            .zip(order.par_chunks(POINTS_PER_TASK))
            .for_each(|(keyed, order)| {
                for (slot, &i) in keyed.iter_mut().zip(order) {
                    *slot = (frame.key(&point(i as usize)), i);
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
        let run_starts = &mut self.run_starts;
        run_starts.clear();
        // At most one run a point: an exact, not doubling, capacity.
        run_starts.reserve_exact(keyed.len() + 1);
        let mut previous = NO_CELL;
        for (k, &(key, _)) in keyed.iter().enumerate() {
            if key != previous {
                run_starts.push(k as u32);
                previous = key;
            }
        }
        run_starts.push(keyed.len() as u32);
    }

    /// Every pair of points in the same or neighbouring cells for which `test(i, j)`
    /// holds, each once, in the search's order: per cell, its own pairs, then those
    /// with each half offset in [`half_offsets`] order, members by index.
    fn search<const D: usize>(
        &mut self,
        frame: &Frame<D>,
        test: impl Fn(u32, u32) -> bool + Sync,
        out: &mut Vec<Pair>,
    ) {
        // The half offsets in order: a row is three cells consecutive along the last
        // axis (stride 1), found by one cursor at its first cell. Row 0 is the
        // cell's own row, where the one half offset is the next cell.
        // Fixed-size tables (a search runs every period: no allocation here): 2-D
        // has 4 half offsets in 2 rows, 3-D 13 in 5.
        let offsets = half_offsets(D);
        let mut row_store = [0u64; MAX_ROWS];
        let mut rows = 1; // row 0, the own row, has base 0
        // (row, position in the row) per offset; in the own row, the position is
        // the key step itself.
        let mut plan_store = [(0usize, 0usize); MAX_OFFSETS];
        for (slot, off) in plan_store.iter_mut().zip(offsets) {
            let last = off[D - 1];
            let delta = frame.delta(off);
            if off[..D - 1].iter().all(|&x| x == 0) {
                *slot = (0, last as usize);
                continue;
            }
            let base = delta.wrapping_sub((last + 1) as u64);
            let row = match row_store[1..rows].iter().position(|&b| b == base) {
                Some(r) => r + 1,
                None => {
                    row_store[rows] = base;
                    rows += 1;
                    rows - 1
                }
            };
            *slot = (row, (last + 1) as usize);
        }
        let row_bases = &row_store[..rows];
        let plan = &plan_store[..offsets.len()];
        const SPAN: u64 = 2; // a row's last cell, from its first
        let (keyed, run_starts) = (&self.keyed, &self.run_starts);
        let runs = run_starts.len() - 1;
        let run_key = |r: usize| keyed[run_starts[r] as usize].0;
        let members_of = |r: usize| &keyed[run_starts[r] as usize..run_starts[r + 1] as usize];
        let tasks = runs.div_ceil(RUNS_PER_TASK);
        let chunks = &mut self.chunks;
        chunks.resize_with(tasks, Default::default);
        chunks.par_iter_mut().enumerate().for_each(|(task, local)| {
            local.clear();
            let mut emit = |i: u32, j: u32| {
                if test(i, j) {
                    local.push((i.min(j), i.max(j)));
                }
            };
            let first = task * RUNS_PER_TASK;
            let last = (first + RUNS_PER_TASK).min(runs);
            // One cursor per row (but the own one) into the runs, advanced
            // monotonically: the first run at or after the row's first cell.
            let mut cursor_store = [0usize; MAX_ROWS];
            for (c, &b) in cursor_store.iter_mut().zip(row_bases) {
                let target = run_key(first).wrapping_add(b);
                *c = run_starts[..runs].partition_point(|&st| keyed[st as usize].0 < target);
            }
            let cursors = &mut cursor_store[..row_bases.len()];
            // The occupied cells of each row, by position (NONE if empty).
            const NONE: usize = usize::MAX;
            let mut found_store = [[NONE; 3]; MAX_ROWS];
            let found = &mut found_store[..row_bases.len()];
            for a in first..last {
                let key = run_key(a);
                let members = members_of(a);
                for (x, &(_, i)) in members.iter().enumerate() {
                    for &(_, j) in &members[x + 1..] {
                        emit(i, j);
                    }
                }
                let mut any = a + 1 < runs && run_key(a + 1) == key.wrapping_add(1);
                for (c, &base) in cursors.iter_mut().zip(row_bases).skip(1) {
                    let target = key.wrapping_add(base);
                    while *c < runs && run_key(*c) < target {
                        *c += 1;
                    }
                    any |= *c < runs && run_key(*c) <= target.saturating_add(SPAN);
                }
                if !any {
                    continue;
                }
                for (r, row) in found.iter_mut().enumerate() {
                    *row = [NONE; 3];
                    let (start, mut b) = if r == 0 {
                        (key, a + 1)
                    } else {
                        (key.wrapping_add(row_bases[r]), cursors[r])
                    };
                    while b < runs && run_key(b) - start <= SPAN {
                        row[(run_key(b) - start) as usize] = b;
                        b += 1;
                    }
                }
                for &(row, at) in plan {
                    let b = found[row][at];
                    if b == NONE {
                        continue;
                    }
                    for &(_, i) in members {
                        for &(_, j) in members_of(b) {
                            emit(i, j);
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
}

/// Sorts `v`, fast when it is almost sorted (points move little between calls): an
/// insertion sort, abandoned for a quicksort once it has moved more than a few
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
            // Unstable (in place, no buffer): the entries are distinct.
            if v.len() > 4 * RUNS_PER_TASK {
                v.par_sort_unstable();
            } else {
                v.sort_unstable();
            }
            return;
        }
    }
}

/// The offsets in {−m, …, m}^D whose first non-zero entry is positive, in the
/// order of their codes (the first axis varying fastest).
fn half_offsets_within(d: usize, m: i64) -> Vec<[i64; 3]> {
    let side = (2 * m + 1) as usize;
    let mut out = Vec::new();
    for code in 0..side.pow(d as u32) {
        let mut off = [0i64; 3];
        let mut c = code;
        for o in off.iter_mut().take(d) {
            *o = (c % side) as i64 - m;
            c /= side;
        }
        if off[..d].iter().find(|&&x| x != 0).is_some_and(|&x| x > 0) {
            out.push(off);
        }
    }
    out
}

/// The most half offsets (3-D: 13).
const MAX_OFFSETS: usize = 13;
/// The most rows of half offsets along the last axis (3-D: 5).
const MAX_ROWS: usize = 5;

/// The offsets in {−1, 0, 1}^D whose first non-zero entry is +1 (D = 2 or 3),
/// computed once.
fn half_offsets(d: usize) -> &'static [[i64; 3]] {
    static TABLES: std::sync::OnceLock<[Vec<[i64; 3]>; 2]> = std::sync::OnceLock::new();
    let tables = TABLES.get_or_init(|| [half_offsets_within(2, 1), half_offsets_within(3, 1)]);
    match d {
        2 => &tables[0],
        3 => &tables[1],
        _ => unreachable!("the simulator is 2-D or 3-D"),
    }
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

    /// The pairs of `points` within `radius` by [`few_pairs_within`] if `few`, else
    /// by the grid search, however few the points.
    fn pairs_by<const D: usize>(points: &[Vector<D>], radius: Real, few: bool) -> Vec<Pair> {
        let mut out = Vec::new();
        let point = |i: usize| points[i];
        if let Some(frame) = Frame::new(&bounds(points.len(), point), radius) {
            let close = |i: u32, j: u32| (points[i as usize] - points[j as usize]).norm() < radius;
            if few {
                few_pairs_within(points.len(), &point, &frame, close, &mut out);
            } else {
                let mut scratch = GridScratch::default();
                scratch.sort(points.len(), &point, &frame, &mut Vec::new());
                scratch.search(&frame, close, &mut out);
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
        fn a_few_points_are_paired_as_the_grid_pairs_them(
            pts in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0, -1.0f64..1.0), 0..=FEW),
            radius in 0.3f64..3.0,
            bad in proptest::option::of(0..FEW),
        ) {
            let mut p2: Vec<Vector<2>> = pts.iter().map(|&(x, y, _)| Vector::<2>::new(x, y)).collect();
            let mut p3: Vec<Vector<3>> = pts.iter().map(|&(x, y, z)| Vector::<3>::new(x, y, z)).collect();
            if let Some(b) = bad.filter(|&b| b < p2.len()) {
                p2[b].x = Real::NAN;
                p3[b].z = Real::INFINITY;
            }
            prop_assert_eq!(pairs_by(&p2, radius, true), pairs_by(&p2, radius, false));
            prop_assert_eq!(pairs_by(&p3, radius, true), pairs_by(&p3, radius, false));
        }

        #[test]
        fn pair_ranks_sort_pairs_into_the_search_order(
            pts in proptest::collection::vec((-8.0f64..8.0, -8.0f64..8.0, -2.0f64..2.0), 0..200),
            radius in 0.3f64..3.0,
        ) {
            let p3: Vec<Vector<3>> = pts.iter().map(|&(x, y, z)| Vector::<3>::new(x, y, z)).collect();
            prop_assume!(!p3.is_empty());
            let frame = Frame::new(&bounds(p3.len(), |i| p3[i]), radius).expect("a grid");
            let mut pairs = pairs_within_brute_force(&p3, radius);
            pairs.sort_by_key(|&(i, j)| frame.pair_rank((i, &p3[i as usize]), (j, &p3[j as usize])));
            let mut out = Vec::new();
            NeighbourGrid::new().pairs_within(&p3, radius, &mut out);
            prop_assert_eq!(pairs, out);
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

    /// `n` points uniform in a box of side `side`, from `seed`.
    fn random_points<const D: usize>(n: usize, side: Real, seed: u64) -> Vec<Vector<D>> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        (0..n)
            .map(|_| Vector::<D>::from_fn(|_, _| (rng.r#gen::<Real>() - 0.5) * side))
            .collect()
    }

    fn on_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("a pool")
            .install(f)
    }

    /// Above the parallel thresholds (20,000 points: more than `POINTS_PER_TASK`
    /// keyed per task, more than `RUNS_PER_TASK` occupied cells, so the keying, the
    /// sort and the search all split into tasks), on 1 and 4 threads: exactly the
    /// pairs of all pairs, in the search's order.
    fn check_above_the_parallel_thresholds<const D: usize>(side: Real, radius: Real, seed: u64) {
        let points = random_points::<D>(20_000, side, seed);
        let frame = Frame::new(&bounds(points.len(), |i| points[i]), radius).expect("a grid");
        let mut expected = pairs_within_brute_force(&points, radius);
        assert!(
            expected.len() > 10_000,
            "a dense enough test: {}",
            expected.len()
        );
        expected.sort_by_key(|&(i, j)| {
            frame.pair_rank((i, &points[i as usize]), (j, &points[j as usize]))
        });
        for threads in [1, 4] {
            let mut out = Vec::new();
            on_threads(threads, || {
                NeighbourGrid::new().pairs_within(&points, radius, &mut out)
            });
            assert_eq!(out, expected, "{D}-D on {threads} threads");
        }
    }

    #[test]
    fn the_grid_above_its_parallel_thresholds_finds_all_pairs_in_order() {
        check_above_the_parallel_thresholds::<2>(200.0, 1.0, 1);
        check_above_the_parallel_thresholds::<2>(60.0, 0.6, 2);
        check_above_the_parallel_thresholds::<3>(40.0, 1.5, 3);
    }

    #[test]
    fn a_crowded_cube_holds_a_close_pair_and_a_spaced_lattice_none() {
        // A lattice of spacing 1: no two points share a cube of side 1/√2.
        let lattice: Vec<Vector<2>> = (0..100)
            .map(|k| Vector::<2>::new(Real::from(k % 10), Real::from(k / 10)))
            .collect();
        assert_eq!(crowded_pair(&lattice, 1.0), None);
        // Two points 0.1 apart, in one cube of side 0.7.
        let mut crowded = lattice.clone();
        crowded.push(Vector::<2>::new(3.05, 4.05));
        let (i, j) = crowded_pair(&crowded, 1.0).expect("a crowded cube");
        assert!((crowded[i as usize] - crowded[j as usize]).norm() <= 1.0);
        // A million points on a short segment: found without listing pairs.
        let many: Vec<Vector<2>> = (0..1_000_000)
            .map(|k| Vector::<2>::new(Real::from(k) * 1e-6, 0.0))
            .collect();
        assert!(crowded_pair(&many, 0.3).is_some());
    }

    #[test]
    fn there_are_four_and_thirteen_half_offsets() {
        assert_eq!(half_offsets(2).len(), 4);
        assert_eq!(half_offsets(3).len(), 13);
    }
}
