//! The refusal of an overcrowded start: two points in one small cube, found by
//! sorting, without listing the close pairs.

use super::frame::{Pair, bounds};
use crate::{Real, Vector};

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
