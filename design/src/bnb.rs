//! Interval branch-and-bound: prove `f(x) ≤ 0` (or `< 0`) for every `x` in a box.
//!
//! The domain is a box of coordinates. A cell is certified when the upper end of
//! an enclosure of `f` over it meets the goal. Otherwise its centre is evaluated as
//! a point interval: an enclosure whose lower end already breaks the goal proves
//! the obligation false there (a witness, itself an interval computation). Failing
//! both, the cell is bisected along its widest coordinate, widths measured
//! relative to the domain's, until the budget of cells runs out. Cells with the
//! largest upper end are examined first, so a violation is found early and the
//! reported least margin is the true least over the partition.
//!
//! Enclosures come from an [`Objective`]: its natural interval extension, refined,
//! where it supplies one, by the monotonicity test (a coordinate along which `f` is
//! monotone on the cell is fixed at the end that maximises `f`).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::enclosure::point;
use inari::Interval;

/// A function to bound over boxes.
pub trait Objective {
    /// An enclosure of `f` over the box `x` (one interval per coordinate).
    fn enclose(&self, x: &[Interval]) -> Interval;

    /// An enclosure of the gradient of `f` over `x`, if the objective has one: used
    /// by the monotonicity test. `None` (the default) skips the test.
    fn gradient(&self, _x: &[Interval]) -> Option<Vec<Interval>> {
        None
    }
}

/// An objective given by its enclosure alone (no gradient).
pub struct Enclosure<F: Fn(&[Interval]) -> Interval>(pub F);

impl<F: Fn(&[Interval]) -> Interval> Objective for Enclosure<F> {
    fn enclose(&self, x: &[Interval]) -> Interval {
        (self.0)(x)
    }
}

/// What must hold over the whole domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Goal {
    /// `f ≤ 0`.
    NonPositive,
    /// `f < 0`.
    Negative,
}

impl Goal {
    fn met_by(self, upper: f64) -> bool {
        match self {
            Self::NonPositive => upper <= 0.0,
            Self::Negative => upper < 0.0,
        }
    }

    fn broken_by(self, lower: f64) -> bool {
        match self {
            Self::NonPositive => lower > 0.0,
            Self::Negative => lower >= 0.0,
        }
    }
}

/// The outcome of a search.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The goal holds on every cell of a partition of the domain.
    Certified {
        /// The largest upper end of `f` over the partition's cells: `−worst` is the
        /// least margin proven.
        worst: f64,
        /// The cell where it was found.
        at: Vec<Interval>,
        /// Cells examined.
        cells: u64,
    },
    /// The goal fails at a point.
    Violated {
        /// The point.
        witness: Vec<f64>,
        /// The enclosure of `f` at the witness (its lower end breaks the goal).
        value: Interval,
        /// Cells examined.
        cells: u64,
    },
    /// The budget ran out first.
    Inconclusive {
        /// The cells left undecided.
        undecided: Vec<Vec<Interval>>,
        /// The fraction of the domain's measure they cover (coordinates of zero
        /// width do not count), in [0, 1].
        fraction: f64,
        /// The largest upper end of `f` seen over the undecided cells.
        worst: f64,
        /// Cells examined.
        cells: u64,
    },
}

/// A cell keyed by the bound that orders the search: a max-heap on `key`
/// (`std::cmp::Reverse` makes it a min-heap).
pub struct Keyed<T> {
    /// The bound the search orders by.
    pub key: f64,
    /// The cell.
    pub item: T,
}

impl<T> PartialEq for Keyed<T> {
    fn eq(&self, other: &Self) -> bool {
        self.key.total_cmp(&other.key) == Ordering::Equal
    }
}
impl<T> Eq for Keyed<T> {}
impl<T> PartialOrd for Keyed<T> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<T> Ord for Keyed<T> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key.total_cmp(&other.key)
    }
}

/// Upper enclosure of `f` over `x` with the monotonicity test applied.
fn bound(f: &dyn Objective, x: &[Interval]) -> Interval {
    // An empty enclosure (a division by [0, 0], a square root of a negative) says
    // nothing about f: treat it as the whole line, never as a certificate.
    let natural = match f.enclose(x) {
        e if e.is_empty() => Interval::ENTIRE,
        e => e,
    };
    let Some(grad) = f.gradient(x) else {
        return natural;
    };
    let mut fixed = x.to_vec();
    let mut any = false;
    for (xi, g) in fixed.iter_mut().zip(&grad) {
        if xi.is_singleton() || g.is_empty() {
            continue;
        }
        if g.inf() >= 0.0 {
            *xi = point(xi.sup());
            any = true;
        } else if g.sup() <= 0.0 {
            *xi = point(xi.inf());
            any = true;
        }
    }
    if !any {
        return natural;
    }
    // The maximum over x is f at the fixed ends: an upper end from the reduced box.
    let up = f.enclose(&fixed).sup().min(natural.sup());
    Interval::try_from((natural.inf(), up)).unwrap_or(natural)
}

/// The midpoint of an interval, finite even for unbounded ones.
pub fn centre_of(x: Interval) -> f64 {
    centre(x)
}

fn centre(x: Interval) -> f64 {
    let (lo, hi) = (x.inf(), x.sup());
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => x.mid(),
        (true, false) => lo.abs().max(1.0) * 2.0 + lo,
        (false, true) => hi - hi.abs().max(1.0) * 2.0,
        (false, false) => 0.0,
    }
}

/// Bisects `x` along its widest coordinate relative to `scale` (the domain's
/// widths; unbounded coordinates split at a finite point).
fn bisect(x: &[Interval], scale: &[f64]) -> Option<(Vec<Interval>, Vec<Interval>)> {
    let mut best = None;
    let mut widest = 0.0;
    for (i, (xi, s)) in x.iter().zip(scale).enumerate() {
        let w = xi.wid();
        let rel = if w.is_infinite() {
            f64::INFINITY
        } else if *s > 0.0 {
            w / s
        } else {
            0.0
        };
        if rel > widest {
            widest = rel;
            best = Some(i);
        }
    }
    let i = best?;
    let m = centre(x[i]);
    if !(m > x[i].inf() && m < x[i].sup()) {
        return None; // no float strictly inside: the cell cannot shrink further
    }
    let mut lo = x.to_vec();
    let mut hi = x.to_vec();
    lo[i] = Interval::try_from((x[i].inf(), m)).ok()?;
    hi[i] = Interval::try_from((m, x[i].sup())).ok()?;
    Some((lo, hi))
}

fn measure(x: &[Interval], scale: &[f64]) -> f64 {
    x.iter()
        .zip(scale)
        .filter(|(_, s)| **s > 0.0)
        .map(|(xi, s)| {
            if s.is_infinite() {
                1.0
            } else {
                (xi.wid() / s).min(1.0)
            }
        })
        .product()
}

/// Decides `goal` for `f` over `domain` within `budget` cells.
pub fn decide(f: &dyn Objective, domain: &[Interval], goal: Goal, budget: u64) -> Outcome {
    let scale: Vec<f64> = domain.iter().map(|d| d.wid()).collect();
    let mut heap = BinaryHeap::new();
    heap.push(Keyed {
        key: bound(f, domain).sup(),
        item: domain.to_vec(),
    });
    let mut cells = 0u64;
    let mut worst = f64::NEG_INFINITY;
    let mut worst_at = domain.to_vec();
    while let Some(cell) = heap.pop() {
        cells += 1;
        if goal.met_by(cell.key) {
            // Every cell left has a smaller upper end: all are certified.
            if cell.key > worst {
                worst = cell.key;
                worst_at = cell.item.clone();
            }
            continue;
        }
        let mid: Vec<f64> = cell.item.iter().map(|&xi| centre(xi)).collect();
        let at_mid: Vec<Interval> = mid.iter().map(|&m| point(m)).collect();
        let value = f.enclose(&at_mid);
        // An empty enclosure (the formula undefined in binary64 there: ∞/∞, an
        // overflow) has inf = +∞ and would read as broken; it is no witness.
        if !value.is_empty() && goal.broken_by(value.inf()) {
            return Outcome::Violated {
                witness: mid,
                value,
                cells,
            };
        }
        let split = if cells < budget {
            bisect(&cell.item, &scale)
        } else {
            None
        };
        match split {
            Some((a, b)) => {
                for x in [a, b] {
                    heap.push(Keyed {
                        key: bound(f, &x).sup(),
                        item: x,
                    });
                }
            }
            None => {
                let mut undecided = vec![cell];
                undecided.extend(heap.into_iter().filter(|c| !goal.met_by(c.key)));
                let fraction = undecided
                    .iter()
                    .map(|c| measure(&c.item, &scale))
                    .sum::<f64>();
                let worst = undecided
                    .iter()
                    .map(|c| c.key)
                    .fold(f64::NEG_INFINITY, f64::max);
                return Outcome::Inconclusive {
                    undecided: undecided.into_iter().map(|c| c.item).collect(),
                    fraction: fraction.min(1.0),
                    worst,
                    cells,
                };
            }
        }
    }
    Outcome::Certified {
        worst,
        at: worst_at,
        cells,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(lo: f64, hi: f64) -> Interval {
        Interval::try_from((lo, hi)).unwrap()
    }

    #[test]
    fn a_function_below_zero_is_certified_after_subdivision() {
        // x² − x − 1 < 0 on [0, 1.5]: the natural extension over the whole box is
        // [−2.5, 1.25], so it needs splitting; the true maximum is −0.25 at 1.5.
        let f = Enclosure(|x: &[Interval]| x[0].sqr() - x[0] - point(1.0));
        match decide(&f, &[iv(0.0, 1.5)], Goal::Negative, 10_000) {
            Outcome::Certified { worst, cells, .. } => {
                assert!((-0.25 - 1e-12..0.0).contains(&worst), "{worst}");
                assert!(cells > 1);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_positive_point_is_a_witness() {
        // x² − 2 ≤ 0 fails on [0, 2] near 2.
        let f = Enclosure(|x: &[Interval]| x[0].sqr() - point(2.0));
        match decide(&f, &[iv(0.0, 2.0)], Goal::NonPositive, 10_000) {
            Outcome::Violated { witness, value, .. } => {
                assert!(witness[0] * witness[0] > 2.0);
                assert!(value.inf() > 0.0);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_enclosure_that_is_empty_at_the_centre_is_no_witness() {
        // (R_p = 1e308): the barrier's formula is ∞/∞ there, an empty interval,
        // whose lower end +∞ was taken for "10¹² − A ≥ ∞ > 0 at the witness".
        let f = Enclosure(|_: &[Interval]| Interval::EMPTY);
        match decide(&f, &[iv(1.0, 2.0)], Goal::NonPositive, 50) {
            Outcome::Inconclusive { cells, .. } => assert_eq!(cells, 50),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_touching_maximum_is_inconclusive_under_a_strict_goal() {
        // −x² < 0 fails only at 0, which no cell centre hits exactly on [−1, 2].
        let f = Enclosure(|x: &[Interval]| -x[0].sqr());
        match decide(&f, &[iv(-1.0, 2.0)], Goal::Negative, 200) {
            Outcome::Inconclusive {
                fraction, cells, ..
            } => {
                assert!(fraction > 0.0 && fraction < 1e-6, "{fraction}");
                assert_eq!(cells, 200);
            }
            other => panic!("{other:?}"),
        }
    }

    struct Monotone;
    impl Objective for Monotone {
        // f(x, y) = x·y − x − 1 on x ∈ [0, 1], y ∈ [0, 1]: natural sup 0 − 1 + 1 = 0,
        // but f is increasing in y (∂f/∂y = x ≥ 0) and f(x, 1) = −1.
        fn enclose(&self, x: &[Interval]) -> Interval {
            x[0] * x[1] - x[0] - point(1.0)
        }
        fn gradient(&self, x: &[Interval]) -> Option<Vec<Interval>> {
            Some(vec![x[1] - point(1.0), x[0]])
        }
    }

    #[test]
    fn the_monotonicity_test_tightens_the_upper_end() {
        let b = bound(&Monotone, &[iv(0.0, 1.0), iv(0.0, 1.0)]);
        let natural = Monotone.enclose(&[iv(0.0, 1.0), iv(0.0, 1.0)]);
        assert!(natural.sup() >= 0.0);
        assert!(b.sup() <= -1.0 + 1e-15, "{b:?}");
    }
}
