//! Where a case's vehicles start and where they go: the standard layouts, every
//! start pair at least the given spacing apart.

use serde::Serialize;
use tether_sim::campaign::splitmix64;

/// A layout of starts and goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// Random starts and goals in a box (3-D: a cube), each set spaced.
    RandomPairs,
    /// Two facing rows, each vehicle going to its partner's start.
    Swap,
    /// Evenly on a circle, each vehicle going to its antipode.
    Circle,
    /// Two perpendicular streams crossing at the origin.
    CrossingFlows,
    /// A square grid at exactly the spacing, every vehicle going through the centre
    /// to its mirror image.
    DenseCluster,
}

impl Layout {
    /// Its name in reports and results (as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Self::RandomPairs => "random-pairs",
            Self::Swap => "swap",
            Self::Circle => "circle",
            Self::CrossingFlows => "crossing-flows",
            Self::DenseCluster => "dense-cluster",
        }
    }
}

/// A point in 3-D (2-D layouts use the first two coordinates).
pub(super) type Point = [f64; 3];

/// A uniform draw in [0, 1) from (seed, k): splitmix64 of both, top 53 bits.
fn uniform(seed: u64, k: u64) -> f64 {
    (splitmix64(seed ^ splitmix64(k)) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn distance(a: &Point, b: &Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// `n` points in a box, pairwise at least `s` apart, by rejection (the box grows
/// until they fit), from `seed` with draw counter `draws`.
fn spaced_in_box(n: usize, s: f64, dimension: u8, seed: u64, draws: &mut u64) -> Vec<Point> {
    let per_axis = if dimension == 3 {
        (n as f64).cbrt()
    } else {
        (n as f64).sqrt()
    };
    let mut side = 2.0 * s * per_axis.ceil().max(1.0);
    let mut out: Vec<Point> = Vec::with_capacity(n);
    let mut misses = 0;
    while out.len() < n {
        let mut coordinate = || {
            *draws += 1;
            (uniform(seed, *draws) - 0.5) * side
        };
        let p = [
            coordinate(),
            coordinate(),
            if dimension == 3 { coordinate() } else { 0.0 },
        ];
        if out.iter().all(|q| distance(&p, q) >= s) {
            out.push(p);
            misses = 0;
        } else {
            misses += 1;
            if misses > 200 {
                side *= 1.5;
                misses = 0;
            }
        }
    }
    out
}

/// Starts and goals of `n` vehicles (n ≥ 1) for `layout`, every pair of starts at
/// least `s` apart (m), in `dimension` 2 or 3; `seed` draws the random layouts.
pub(super) fn place(
    layout: Layout,
    n: usize,
    s: f64,
    dimension: u8,
    seed: u64,
) -> Vec<(Point, Point)> {
    let centred = |k: usize, m: usize| (k as f64 - (m as f64 - 1.0) / 2.0) * s;
    match layout {
        Layout::RandomPairs => {
            let mut draws = 0;
            let starts = spaced_in_box(n, s, dimension, seed, &mut draws);
            let goals = spaced_in_box(n, s, dimension, seed, &mut draws);
            starts.into_iter().zip(goals).collect()
        }
        Layout::Swap => {
            let columns = n.div_ceil(2);
            (0..n)
                .map(|i| {
                    let x = centred(i / 2, columns);
                    let y = if i % 2 == 0 { -s } else { s };
                    ([x, y, 0.0], [x, -y, 0.0])
                })
                .collect()
        }
        Layout::Circle => {
            if n == 1 {
                return vec![([-s, 0.0, 0.0], [s, 0.0, 0.0])];
            }
            // The chord between neighbours, 2ρ sin(π/n), is s (a little more, for
            // the rounding of sin and cos).
            let radius = s / (2.0 * (std::f64::consts::PI / n as f64).sin()) * (1.0 + 1e-9);
            (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    let p = [radius * a.cos(), radius * a.sin(), 0.0];
                    (p, [-p[0], -p[1], 0.0])
                })
                .collect()
        }
        Layout::CrossingFlows => {
            let first = n.div_ceil(2);
            let second = n - first;
            let reach = s * (first.max(second) as f64 / 2.0 + 1.0);
            (0..n)
                .map(|i| {
                    if i < first {
                        let y = centred(i, first);
                        ([-reach, y, 0.0], [reach, y, 0.0])
                    } else {
                        let x = centred(i - first, second);
                        ([x, -reach, 0.0], [x, reach, 0.0])
                    }
                })
                .collect()
        }
        Layout::DenseCluster => {
            let side = (n as f64).sqrt().ceil() as usize;
            (0..n)
                .map(|i| {
                    let p = [centred(i % side, side), centred(i / side, side), 0.0];
                    (p, [-p[0], -p[1], 0.0])
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layout_keeps_its_starts_spaced() {
        let layouts = [
            Layout::RandomPairs,
            Layout::Swap,
            Layout::Circle,
            Layout::CrossingFlows,
            Layout::DenseCluster,
        ];
        for layout in layouts {
            for n in 1..=9 {
                for dimension in [2, 3] {
                    let placed = place(layout, n, 1.5, dimension, 7);
                    assert_eq!(placed.len(), n);
                    for i in 0..n {
                        for j in 0..i {
                            let d = distance(&placed[i].0, &placed[j].0);
                            assert!(d >= 1.5 * (1.0 - 1e-12), "{layout:?} n={n}: {d}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_dense_cluster_is_at_exactly_the_spacing() {
        let placed = place(Layout::DenseCluster, 4, 2.0, 2, 0);
        assert_eq!(distance(&placed[0].0, &placed[1].0), 2.0);
    }
}
