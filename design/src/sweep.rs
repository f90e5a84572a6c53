//! Sweeps of the optimal design over the acceleration bound: ε*(μ) and the least
//! certified sensing radius, the Prop. 3 line of the paper's Fig. 5, and the peak
//! certificate's line below it.
//!
//! # The scaling law
//!
//! Both optimal designs depend on μ only through the scale μ/ω and the ratio Δ/μ:
//! `(μ, Δ) → k(μ, Δ)` maps the optimal gains `(α, β, λ) → (kα, k²β, λ)` and the
//! bounds `ε → ε/k` exactly (the book's design chapter). With Δ = 0 the ratio is the same at
//! every point, so a sweep designs once, at its first point, and scales: each
//! point's scaled gains are then checked with outward rounding at that point
//! ([`analyse`], [`analyse_peak`]), and a point where the check falls short (by
//! rounding) is designed from scratch. The scaled design equals the point's own
//! optimum up to the optimiser's tolerance (a relative 1e-9 in ε here); the sweep
//! costs one design and a check per point instead of a design per point.
//!
//! # A moving start
//!
//! A sweep for vehicles that start no faster than v₀ > 0 ([`sweep`]) designs
//! the peak line for v₀ ([`optimise_peak`]). The law holds with v₀ unchanged:
//! v₀ is a speed, and `(μ, Δ) → k(μ, Δ)` leaves speeds alone (`sup|h_ed|` scales as
//! `1/k` like ε̄ and the other terms of ε_pp; `sup W`, v₀ and v̄ do not change), so
//! at fixed v₀ the peak-optimal gains still scale as `(kα, k²β)`, each checked at
//! its point for v₀. Prop. 3's gains do not depend on v₀, but its ε bounds a start
//! only where `v₀ ≤ v̄` (Prop. 1); with Δ = 0, v̄ is the same at every point.

use rayon::prelude::*;
use serde::Serialize;

use crate::Real;
use crate::analysis::{Analysis, analyse};
use crate::optimise::{Design, DesignOptions, NoDesign, optimise};
use crate::optimise_peak::optimise_peak;
use crate::params::Gains;
use crate::params::{Variant, VehicleClass};
use crate::peak::{PeakAnalysis, analyse_peak_sharp};
use crate::printing::{Rounding, Shown, directed};

/// One design of each kind at a reference μ, for the scaling law (Δ = 0).
struct Reference {
    accel_bound: Real,
    prop3: Option<Design>,
    peak: Option<PeakAnalysis>,
}

impl Reference {
    /// At the first point of `axis` that is a valid class with Δ = 0.
    fn of(
        class: &VehicleClass,
        axis: &SweepAxis,
        opts: &DesignOptions,
        initial_speed: Real,
    ) -> Option<Self> {
        if class.disturbance_bound() != 0.0 {
            return None;
        }
        let (mu, c) = axis
            .points()
            .into_iter()
            .find_map(|(_, mu)| class.with_accel_bound(mu).ok().map(|c| (mu, c)))?;
        Some(Self {
            accel_bound: mu,
            prop3: optimise(&c, opts).ok(),
            peak: optimise_peak(&c, opts, initial_speed)
                .ok()
                .map(|d| d.analysis),
        })
    }

    /// Prop. 3's design at `c` (μ = `mu`) by scaling, when its check certifies it.
    fn prop3_at(&self, c: &VehicleClass, mu: Real) -> Option<Analysis> {
        let g = self.prop3.as_ref()?.analysis.gains;
        let k = mu / self.accel_bound;
        let gains = Gains::new(k * g.alpha, k * k * g.beta, g.lambda).ok()?;
        Some(analyse(c, gains)).filter(|a| a.verdict.is_certified())
    }

    /// The peak-optimal ε_pp at `c` (μ = `mu`) by scaling, when its check
    /// certifies it, for the v₀ the reference was designed for (unchanged by the law),
    /// with the sharp moving-start bound the class decision uses.
    fn peak_at(&self, c: &VehicleClass, mu: Real) -> Option<Real> {
        let p = self.peak.as_ref()?;
        let k = mu / self.accel_bound;
        analyse_peak_sharp(c, k * p.alpha, k * k * p.beta, p.initial_speed)
            .ok()
            .filter(|a| a.verdict.is_certified())
            .map(|a| a.epsilon_pp)
    }
}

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
    /// for the sweep's initial-speed bound v₀, 0 from rest), m, rounded up; `None`
    /// when it has no design.
    pub peak_epsilon: Option<Real>,
    /// The least sensing radius from ε_pp*, r + 4ε_pp* (r + 5ε_pp* sensed), m,
    /// rounded up.
    pub peak_min_sensing_radius: Option<Real>,
    /// Why there is no design, when there is none.
    pub reason: Option<String>,
}

/// Designs `class` (its μ replaced) at every point of `axis`, in parallel, for
/// vehicles whose initial speed ‖q̇(0)‖ is at most `initial_speed` = v₀ (m/s; finite
/// and not negative, which the caller checks; 0 at rest): the peak line is the
/// peak-optimal design for v₀, and Prop. 3's line is left out (with the reason) at
/// points where v₀ exceeds v̄ of its optimal gains. Rows come back in the order of
/// the axis and do not depend on the thread count.
pub fn sweep(
    class: &VehicleClass,
    axis: &SweepAxis,
    safety_radius: Option<Real>,
    variant: Variant,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Vec<SweepRow> {
    let v0 = initial_speed;
    let reference = Reference::of(class, axis, opts, v0);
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
                safety_radius.map(|r| crate::team::least_sensing_radius(r, variant, eps).sup())
            };
            let scaled = reference.as_ref();
            let peak_epsilon = scaled.and_then(|r| r.peak_at(&c, mu)).or_else(|| {
                let d = optimise_peak(&c, opts, v0).ok()?;
                analyse_peak_sharp(&c, d.analysis.alpha, d.analysis.beta, v0)
                    .ok()
                    .filter(|a| a.verdict.is_certified())
                    .map(|a| a.epsilon_pp)
            });
            let with_peak = |row: SweepRow| SweepRow {
                peak_epsilon,
                peak_min_sensing_radius: peak_epsilon.and_then(least),
                ..row
            };
            let design: Result<Analysis, NoDesign> = match scaled.and_then(|r| r.prop3_at(&c, mu)) {
                Some(a) => Ok(a),
                None => optimise(&c, opts).map(|d| d.analysis),
            };
            with_peak(match design {
                // Prop. 1: Prop. 3's ε bounds only starts with ‖q̇(0)‖ ≤ v̄.
                Ok(a) if a.verdict.is_certified() && v0 > a.speed_bound => SweepRow {
                    gains: Some(a.gains),
                    speed_bound: Some(a.speed_bound),
                    ..empty(format!(
                        "Prop. 1 needs ‖q̇(0)‖ ≤ v̄: v₀ = {} m/s exceeds v̄ = {} m/s of \
                         Prop. 3's optimal gains, so its ε does not bound these starts",
                        Shown(v0),
                        directed(a.speed_bound, 7, Rounding::Up)
                    ))
                },
                Ok(a) if a.verdict.is_certified() => SweepRow {
                    mass,
                    accel_bound: mu,
                    gains: Some(a.gains),
                    epsilon: Some(a.epsilon),
                    speed_bound: Some(a.speed_bound),
                    min_sensing_radius: least(a.epsilon),
                    peak_epsilon: None,
                    peak_min_sensing_radius: None,
                    reason: None,
                },
                Ok(a) => empty(a.verdict.reason().unwrap_or_default().to_owned()),
                Err(no) => empty(no.reason().to_owned()),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimise_peak::optimise_peak;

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
    fn a_scaled_sweep_agrees_with_designing_every_point() {
        // Δ = 0: every point is the first one's design, scaled and checked. Against
        // the optimiser run at each point (independently): ε and ε_pp agree to 1e-9.
        let class = VehicleClass::for_test(1.0, 0.0, 0.0, 0.5);
        let masses = spaced(0.5, 5.0, 7, Spacing::Even);
        let axis = SweepAxis::Mass {
            thrust: 25.0,
            masses: masses.clone(),
        };
        let opts = DesignOptions::default();
        let rows = sweep(&class, &axis, Some(0.3), Variant::Communicated, &opts, 0.0);
        for (row, m) in rows.iter().zip(&masses) {
            let c = class.with_accel_bound(25.0 / m).unwrap();
            let own = optimise(&c, &opts).unwrap().analysis;
            let eps = row.epsilon.unwrap();
            assert!(
                (eps / own.epsilon - 1.0).abs() < 1e-9,
                "{m}: {eps} {}",
                own.epsilon
            );
            let peak = optimise_peak(&c, &opts, 0.0).unwrap().analysis.epsilon_pp;
            let pp = row.peak_epsilon.unwrap();
            assert!((pp / peak - 1.0).abs() < 1e-9, "{m}: {pp} {peak}");
            // And the row's gains are certified at the point itself.
            assert!(analyse(&c, row.gains.unwrap()).verdict.is_certified());
        }
        // With Δ > 0 the ratio Δ/μ changes, and every point is designed.
        let disturbed = VehicleClass::for_test(1.0, 0.5, 0.0, 0.5);
        assert!(Reference::of(&disturbed, &axis, &opts, 0.0).is_none());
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
            0.0,
        );
        assert!(rows[0].epsilon.is_some());
        let why = rows[1].reason.as_deref().unwrap_or("");
        assert!(
            rows[1].epsilon.is_none() && why.contains("supported numeric range"),
            "{why}"
        );
    }

    #[test]
    fn a_scaled_sweep_for_a_moving_start_agrees_with_designing_every_point_for_it() {
        // v₀ is a speed: the μ law leaves it unchanged, so the reference designed for
        // v₀ scales to every point. Against optimise_peak at each point, for
        // the same v₀ (independently): ε_pp* agrees to 1e-9, and is above the line
        // from rest.
        let class = VehicleClass::for_test(1.0, 0.0, 0.0, 0.5);
        let mus = spaced(2.0, 40.0, 6, Spacing::Geometric);
        let axis = SweepAxis::AccelBound(mus.clone());
        let opts = DesignOptions::default();
        for v0 in [0.1, 0.3, 2.0] {
            let rows = sweep(&class, &axis, Some(0.3), Variant::Communicated, &opts, v0);
            let rest = sweep(&class, &axis, Some(0.3), Variant::Communicated, &opts, 0.0);
            for ((row, at_rest), &mu) in rows.iter().zip(&rest).zip(&mus) {
                let c = class.with_accel_bound(mu).unwrap();
                let d = optimise_peak(&c, &opts, v0).unwrap().analysis;
                let own = crate::peak::analyse_peak_sharp(&c, d.alpha, d.beta, v0).unwrap();
                let pp = row.peak_epsilon.unwrap();
                assert!(
                    (pp / own.epsilon_pp - 1.0).abs() < 1e-9,
                    "v₀ = {v0}, μ = {mu}: {pp} {}",
                    own.epsilon_pp
                );
                assert!(pp > at_rest.peak_epsilon.unwrap());
                // Prop. 3's gains do not depend on v₀; its ε is kept only where
                // v₀ ≤ v̄ (with Δ = 0, v̄ is the same at every point).
                let prop3 = optimise(&c, &opts).unwrap().analysis;
                assert_eq!(row.gains, at_rest.gains);
                if v0 <= prop3.speed_bound {
                    assert_eq!(row.epsilon, at_rest.epsilon);
                } else {
                    assert!(row.epsilon.is_none() && row.min_sensing_radius.is_none());
                    let why = row.reason.as_deref().unwrap();
                    assert!(why.contains("Prop. 1 needs"), "{why}");
                }
            }
        }
        // With Δ > 0 each point is designed for v₀ on its own.
        let disturbed = VehicleClass::for_test(1.0, 0.2, 0.0, 0.5);
        let rows = sweep(&disturbed, &axis, None, Variant::Communicated, &opts, 0.3);
        for (row, &mu) in rows.iter().zip(&mus) {
            let c = disturbed.with_accel_bound(mu).unwrap();
            let d = optimise_peak(&c, &opts, 0.3).unwrap().analysis;
            let own = crate::peak::analyse_peak_sharp(&c, d.alpha, d.beta, 0.3).unwrap();
            assert_eq!(row.peak_epsilon, Some(own.epsilon_pp));
        }
    }
}
