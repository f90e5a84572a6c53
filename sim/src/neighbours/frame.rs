//! The grid laid over the points' bounding box: cells at least as wide as the
//! radius, their linear keys, the half of the neighbouring cells that each cell is
//! paired with, and the rank of a pair in the search's order.

use crate::{Real, Vector};

/// A pair of indices `(i, j)` with `i < j`.
pub type Pair = (u32, u32);

/// The key of a non-finite point: larger than any cell's (a cell key is below the
/// product of the grid's dimensions, which fits a u64), so such points sort last.
pub(super) const NO_CELL: u64 = u64::MAX;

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
pub(super) enum Layout<const D: usize> {
    /// No finite point.
    Empty,
    /// Coordinates near ±f64::MAX: no grid spans them.
    BruteForce,
    Grid(Frame<D>),
}

impl<const D: usize> Frame<D> {
    pub(super) fn layout(b: &([Real; D], [Real; D]), radius: Real) -> Layout<D> {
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
    pub(super) fn key(&self, p: &Vector<D>) -> u64 {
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
    pub(super) fn delta(&self, off: &[i64; 3]) -> u64 {
        (0..D).map(|k| off[k] * self.strides[k]).sum::<i64>() as u64
    }

    /// Where the search of this grid (see
    /// [`NeighbourGrid::pairs_within`](super::NeighbourGrid::pairs_within)) lists
    /// the pair of points `i` at `pi` and `j` at `pj`, if they are within the
    /// radius: pairs sort in the search's order by this key.
    pub(crate) fn pair_rank(
        &self,
        (i, pi): (u32, &Vector<D>),
        (j, pj): (u32, &Vector<D>),
    ) -> (u64, usize, u32, u32) {
        self.rank_of_keys((i, self.key(pi)), (j, self.key(pj)))
    }

    /// [`Self::pair_rank`] of points `i` and `j` in the cells of keys `ki` and `kj`.
    pub(super) fn rank_of_keys(
        &self,
        (i, ki): (u32, u64),
        (j, kj): (u32, u64),
    ) -> (u64, usize, u32, u32) {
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
pub(super) const MAX_OFFSETS: usize = 13;
/// The most rows of half offsets along the last axis (3-D: 5).
pub(super) const MAX_ROWS: usize = 5;

/// The offsets in {−1, 0, 1}^D whose first non-zero entry is +1 (D = 2 or 3),
/// computed once.
pub(super) fn half_offsets(d: usize) -> &'static [[i64; 3]] {
    static TABLES: std::sync::OnceLock<[Vec<[i64; 3]>; 2]> = std::sync::OnceLock::new();
    let tables = TABLES.get_or_init(|| [half_offsets_within(2, 1), half_offsets_within(3, 1)]);
    match d {
        2 => &tables[0],
        3 => &tables[1],
        _ => unreachable!("the simulator is 2-D or 3-D"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_four_and_thirteen_half_offsets() {
        assert_eq!(half_offsets(2).len(), 4);
        assert_eq!(half_offsets(3).len(), 13);
    }
}
