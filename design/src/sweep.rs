//! Sweeps of the optimal design over the acceleration bound: ε*(μ) and the least
//! certified sensing radius, the Prop. 3 line of the paper's Fig. 5.

use rayon::prelude::*;
use serde::Serialize;

use crate::Real;
use crate::analysis::Gains;
use crate::enclosure::point;
use crate::optimise::{DesignOptions, optimise};
use crate::optimise_peak::optimise_peak;
use crate::params::{Variant, VehicleClass};

/// What varies along a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepAxis {
    /// The acceleration bound μ itself, m/s².
    AccelBound(Vec<Real>),
    /// The vehicle mass m, kg, with `μ = thrust / m` (thrust in N, i.e. kg·m/s²).
    Mass {
        /// The force bound c, N: the paper's Sec. VI uses 25.
        thrust: Real,
        /// The masses, kg.
        masses: Vec<Real>,
    },
}

impl SweepAxis {
    /// The (mass, μ) pairs of the sweep.
    fn points(&self) -> Vec<(Option<Real>, Real)> {
        match self {
            Self::AccelBound(mus) => mus.iter().map(|&mu| (None, mu)).collect(),
            Self::Mass { thrust, masses } => {
                masses.iter().map(|&m| (Some(m), thrust / m)).collect()
            }
        }
    }
}

/// How the points of a range are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// Evenly: `from + (to − from) · k/(n − 1)`.
    Even,
    /// Geometrically: `exp(ln from + (ln to − ln from) · k/(n − 1))`; both ends
    /// must be positive.
    Geometric,
}

/// `points` values from `from` to `to` (both included, in that order), spaced by
/// `spacing`: the values of a swept μ (m/s²) or mass (kg) in their unit. Meant for
/// `points ≥ 2` and finite ends (positive ends for [`Spacing::Geometric`]), which
/// the caller checks; one point is `[from]`, none an empty list.
pub fn spaced(from: Real, to: Real, points: usize, spacing: Spacing) -> Vec<Real> {
    if points < 2 {
        return vec![from; points];
    }
    let step = |k: usize| k as Real / (points - 1) as Real;
    (0..points)
        .map(|k| match spacing {
            Spacing::Geometric => (from.ln() + (to.ln() - from.ln()) * step(k)).exp(),
            Spacing::Even => from + (to - from) * step(k),
        })
        .collect()
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// m, kg, for mass sweeps.
    pub mass: Option<Real>,
    /// μ, m/s².
    pub accel_bound: Real,
    /// The optimal gains, when a design exists.
    pub gains: Option<Gains>,
    /// ε*, m (upper bound), when a design exists.
    pub epsilon: Option<Real>,
    /// v̄ at the optimum, m/s.
    pub speed_bound: Option<Real>,
    /// The least certified sensing radius r + 4ε* (or r + 5ε*, sensed), m, rounded
    /// up; present when a safety radius r was given.
    pub min_sensing_radius: Option<Real>,
    /// ε_pp* of the peak-optimal design at the point (the peak certificate's line,
    /// from rest), m, rounded up; `None` when it has no design.
    pub peak_epsilon: Option<Real>,
    /// The least sensing radius from ε_pp*, r + 4ε_pp* (r + 5ε_pp* sensed), m,
    /// rounded up.
    pub peak_min_sensing_radius: Option<Real>,
    /// Why there is no design, when there is none.
    pub reason: Option<String>,
}

/// Designs `class` (its μ replaced) at every point of `axis`, in parallel; rows come
/// back in the order of the axis and do not depend on the thread count.
pub fn sweep(
    class: &VehicleClass,
    axis: &SweepAxis,
    safety_radius: Option<Real>,
    variant: Variant,
    opts: &DesignOptions,
) -> Vec<SweepRow> {
    axis.points()
        .into_par_iter()
        .map(|(mass, mu)| {
            let empty = |reason: String| SweepRow {
                mass,
                accel_bound: mu,
                gains: None,
                epsilon: None,
                speed_bound: None,
                min_sensing_radius: None,
                peak_epsilon: None,
                peak_min_sensing_radius: None,
                reason: Some(reason),
            };
            let c = match class.with_accel_bound(mu) {
                Ok(c) => c,
                Err(e) => return empty(e.to_string()),
            };
            let least = |eps: Real| {
                safety_radius
                    .map(|r| (point(r) + point(variant.sensing_inflation()) * point(eps)).sup())
            };
            let peak_epsilon = optimise_peak(&c, opts).ok().map(|d| d.analysis.epsilon_pp);
            let with_peak = |row: SweepRow| SweepRow {
                peak_epsilon,
                peak_min_sensing_radius: peak_epsilon.and_then(least),
                ..row
            };
            with_peak(match optimise(&c, opts) {
                Ok(d) if d.analysis.verdict.is_certified() => SweepRow {
                    mass,
                    accel_bound: mu,
                    gains: Some(d.analysis.gains),
                    epsilon: Some(d.analysis.epsilon),
                    speed_bound: Some(d.analysis.speed_bound),
                    min_sensing_radius: least(d.analysis.epsilon),
                    peak_epsilon: None,
                    peak_min_sensing_radius: None,
                    reason: None,
                },
                Ok(d) => empty(d.analysis.verdict.reason().unwrap_or_default().to_owned()),
                Err(no) => empty(no.reason().to_owned()),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_both_ends_and_space_as_asked() {
        let even = spaced(1.0, 4.0, 4, Spacing::Even);
        assert_eq!(even, [1.0, 2.0, 3.0, 4.0]);
        let geometric = spaced(1.0, 8.0, 4, Spacing::Geometric);
        assert_eq!(geometric.len(), 4);
        assert_eq!(geometric[0], 1.0);
        for (g, want) in geometric.iter().zip([1.0, 2.0, 4.0, 8.0]) {
            assert!((g - want).abs() <= 1e-12 * want, "{geometric:?}");
        }
        // A descending range runs from its first end.
        assert_eq!(spaced(3.0, 1.0, 3, Spacing::Even), [3.0, 2.0, 1.0]);
        assert_eq!(spaced(2.0, 5.0, 1, Spacing::Even), [2.0]);
        assert!(spaced(2.0, 5.0, 0, Spacing::Geometric).is_empty());
    }

    #[test]
    fn a_point_out_of_range_says_so_and_the_others_are_designed() {
        let class = VehicleClass::for_test(1.0, 0.0, 0.0, 0.5);
        let axis = SweepAxis::AccelBound(vec![12.5, 1e300]);
        let rows = sweep(
            &class,
            &axis,
            Some(0.3),
            Variant::Communicated,
            &DesignOptions::default(),
        );
        assert!(rows[0].epsilon.is_some());
        let why = rows[1].reason.as_deref().unwrap_or("");
        assert!(
            rows[1].epsilon.is_none() && why.contains("supported numeric range"),
            "{why}"
        );
    }
}
