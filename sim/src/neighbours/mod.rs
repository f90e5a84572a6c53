//! Neighbour search: every pair closer than a radius, in O(N) at fixed density.
//!
//! Points are binned in a uniform grid with cells at least as wide as the radius,
//! keyed by their linearised cell coordinates and sorted; each occupied cell is then
//! paired with itself and with the half of its neighbouring cells that come later in
//! lexicographic order, so each pair is seen once. The output order depends only on
//! the positions, never on the thread count.
//!
//! The files: `frame` (the grid over a bounding box: cells, keys, half offsets,
//! the rank of a pair in the search's order), `cell_search` (the points sorted
//! into cells and the cells paired, in parallel), `crowded_pair` (the refusal of
//! an overcrowded start); this file holds [`NeighbourGrid`], the search of a few
//! points by all pairs, and the brute-force reference.

mod cell_search;
mod crowded_pair;
mod frame;

use crate::{Real, Vector};
use cell_search::GridScratch;
pub(crate) use crowded_pair::crowded_pair;
pub use frame::Pair;
pub(crate) use frame::{Frame, bounds, include};
use frame::{Layout, NO_CELL};

/// Reusable buffers of the grid search.
#[derive(Debug, Default, Clone)]
pub struct NeighbourGrid {
    scratch: GridScratch,
    /// The previous call's sorted order: points move little between calls, so keying
    /// them in this order leaves an almost sorted array, which is finished in about
    /// linear time.
    order: Vec<u32>,
}

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fills `out` with every pair `(i, j)`, `i < j`, with `‖x_i − x_j‖ < radius`
    /// (`radius` in the points' unit, m in the engine; none for a radius that is
    /// not positive).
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

/// The reference: every pair closer than `radius` (in the points' unit, m in the
/// engine) by brute force, in (i, j) order; O(N²), for tests and benches.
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
    use super::frame::half_offsets;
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
}
