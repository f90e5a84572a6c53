//! R_min sweeps, the paper's Fig. 5: for each acceleration bound, the smallest
//! sensing radius R at which a scenario runs collision-free, found by bisection,
//! beside the Prop. 3 line r + 4ε*(μ).
//!
//! Bisection assumes that a larger R never causes a collision (it only widens the
//! barrier's reach); each point reports its final bracket, and a point whose upper
//! end never became collision-free says so instead of guessing.

use rayon::prelude::*;
use serde::Serialize;
use tether_design::{ClassParams, DesignOptions, GuaranteeRadii, Variant, VehicleClass, optimise};

use crate::Real;
use crate::error::ScenarioError;
use crate::metrics::Violation;
use crate::scenario::{ControllerName, EpsilonChoice, EpsilonRule, RadiusChoice, Scenario};

/// Which ε sets r_p and R_p for the two-layer controller at each R.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RminEpsilon {
    /// The paper's rule R = r + 4ε + margin, so ε follows R.
    PaperRule,
    /// The certified ε* of each class's gains: R must exceed r + 4ε*.
    Certified,
    /// A given ε, m.
    Given(Real),
}

/// One point of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RminPoint {
    /// m, kg (μ = thrust/m).
    pub mass: Real,
    /// μ, m/s².
    pub accel_bound: Real,
    /// Which controller.
    pub controller: String,
    /// The smallest collision-free R found (the upper end of the final bracket), m.
    pub r_min: Option<Real>,
    /// The final bracket, m: the run collides at the lower end (or cannot be set up
    /// there) and is collision-free at the upper end; both ends were simulated.
    pub bracket: Option<(Real, Real)>,
    /// r + 4ε*(μ) for the optimal design of continuous-time control (the Prop. 3
    /// line, as in the paper; the runs use the design for their control rate), m.
    pub prop3_line: Option<Real>,
    /// Simulations run.
    pub runs: u32,
    /// Why there is no R_min or no bracket, when there is none.
    pub reason: Option<String>,
}

/// Settings of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RminSettings {
    /// The force bound c in μ = c/m, N.
    pub thrust: Real,
    /// The ε rule for the two-layer controller.
    pub epsilon: RminEpsilon,
    /// Bisection stops at this bracket width, m.
    pub tolerance: Real,
    /// The hard cap on R, m: the search grows its bracket geometrically from the
    /// floor until the run is collision-free, and never tries an R above this; a
    /// point that reaches it without a collision-free run has no R_min and its
    /// reason names the cap.
    pub max_radius: Real,
}

/// Whether the scenario runs collision-free (no collision, no barrier crossing, no
/// non-finite state) at sensing radius `big_r`. `Err` for a scenario that cannot be
/// built there (e.g. R_p ≤ r_p): that R counts as not collision-free.
fn collision_free(base: &Scenario, big_r: Real) -> Result<bool, ScenarioError> {
    let mut s = base.clone();
    s.file.radii.sensing = RadiusChoice::Value(big_r);
    let mut run = s.build()?;
    let report = run.run();
    Ok(report.safe
        && !report.violations.iter().any(|v| {
            matches!(
                v,
                Violation::Collision { .. } | Violation::BarrierCrossing { .. }
            )
        }))
}

/// The ε a baseline's runs are built with (unused by law (11)): small enough that
/// every R > r is defined.
const BASELINE_EPSILON: Real = 1e-12;

/// `base` at mass `mass` (μ = thrust/m) under `controller`, with the ε rule of `st`.
fn scenario_at(
    base: &Scenario,
    mass: Real,
    controller: ControllerName,
    st: &RminSettings,
) -> Scenario {
    let mu = st.thrust / mass;
    let mut s = base.clone();
    s.file.controller = controller;
    for c in &mut s.file.classes {
        c.accel_bound = mu;
    }
    s.file.radii.epsilon = match (controller, st.epsilon) {
        (ControllerName::TwoLayer, RminEpsilon::PaperRule) => {
            EpsilonChoice::Rule(EpsilonRule::PaperRule)
        }
        (ControllerName::TwoLayer, RminEpsilon::Certified) => {
            EpsilonChoice::Rule(EpsilonRule::Certified)
        }
        (ControllerName::TwoLayer, RminEpsilon::Given(e)) => EpsilonChoice::Value(e),
        // The baselines have no virtual agents and use no ε (law (11) acts on r and
        // R alone), so their points must not depend on the ε option: under the
        // paper's rule R ≤ r + 0.02 m would otherwise be undefined (ε ≤ 0) and count
        // as a collision. Any positive ε leaves their runs unchanged.
        _ => EpsilonChoice::Value(BASELINE_EPSILON),
    };
    s
}

/// Checks that every point of a sweep can be set up at its largest R before any
/// runs (a sweep that could not is bad input, such as the certified ε with gains
/// Prop. 3 does not certify): the first that cannot, as (mass, controller, why).
pub fn rmin_check(
    base: &Scenario,
    masses: &[Real],
    controllers: &[ControllerName],
    st: &RminSettings,
) -> Result<(), (Real, ControllerName, ScenarioError)> {
    for &m in masses {
        for &c in controllers {
            let mut widest = scenario_at(base, m, c, st);
            widest.file.radii.sensing = RadiusChoice::Value(st.max_radius);
            widest.build().map_err(|e| (m, c, e))?;
        }
    }
    Ok(())
}

fn point(base: &Scenario, mass: Real, controller: ControllerName, st: &RminSettings) -> RminPoint {
    let mu = st.thrust / mass;
    let s = scenario_at(base, mass, controller, st);
    let r = s.file.radii.safety;
    let prop3_line = s
        .file
        .classes
        .iter()
        .map(|c| {
            let class = VehicleClass::new(
                ClassParams {
                    accel_bound: mu,
                    ..c.params()
                },
                "",
            )
            .ok()?;
            optimise(&class, &DesignOptions::default())
                .ok()
                .map(|d| d.analysis.epsilon)
        })
        .try_fold(0.0, |m: Real, e| e.map(|e| m.max(e)))
        .map(|e| GuaranteeRadii::new(r, None, Variant::Communicated, e).least_sensing);
    let name = controller.name();
    let mut runs = 0;
    // A scenario that cannot be built even at the largest R (e.g. "certified" ε with
    // uncertified gains) has no R_min: say why.
    // Under the paper's rule ε grows with R, so a large R may not be set up at all
    // (r_p = r + 2ε beyond the start's spacing): that R counts as not
    // collision-free, and the check is made at the floor. Otherwise ε is fixed and
    // the scenario must be set up at the cap.
    let paper_rule = controller == ControllerName::TwoLayer && st.epsilon == RminEpsilon::PaperRule;
    let mut widest = s.clone();
    widest.file.radii.sensing = RadiusChoice::Value(if paper_rule {
        (r + s.file.radii.sensing_margin) * (1.0 + 1e-9)
    } else {
        st.max_radius
    });
    let eps = match widest.build() {
        Ok(b) => b.hypotheses.epsilon,
        Err(e) => {
            return RminPoint {
                mass,
                accel_bound: mu,
                controller: name.to_owned(),
                r_min: None,
                bracket: None,
                prop3_line,
                runs,
                reason: Some(e.to_string()),
            };
        }
    };
    // The search floor: the least R at which the run is defined at all. For the
    // two-layer controller R_p > r_p needs R > r + 4ε (ε fixed), or R > r + margin
    // under the paper's rule (ε > 0); the baselines only need R > r.
    let floor = match (controller, st.epsilon) {
        (ControllerName::TwoLayer, RminEpsilon::PaperRule) => r + s.file.radii.sensing_margin,
        (ControllerName::TwoLayer, _) => {
            GuaranteeRadii::new(r, None, Variant::Communicated, eps).least_sensing
        }
        _ => r,
    } * (1.0 + 1e-9);
    let mut test = |big_r: Real| {
        runs += 1;
        collision_free(&s, big_r).unwrap_or(false)
    };
    let result = |r_min, bracket, runs, reason| RminPoint {
        mass,
        accel_bound: mu,
        controller: name.to_owned(),
        r_min,
        bracket,
        prop3_line,
        runs,
        reason,
    };
    if test(floor) {
        let why = format!(
            "collision-free already at the search floor R = {floor:.6} m: R_min is at most that"
        );
        return result(Some(floor), None, runs, Some(why));
    }
    let mut lo = floor;
    let mut hi = (2.0 * lo).max(lo + 0.05).min(st.max_radius);
    while !test(hi) {
        if hi >= st.max_radius {
            let why = format!(
                "not collision-free at any R tried, up to {} m",
                st.max_radius
            );
            // (The cap: no larger R is tried.)
            return result(None, None, runs, Some(why));
        }
        lo = hi;
        hi = (hi * 1.5).min(st.max_radius);
    }
    while hi - lo > st.tolerance {
        let mid = 0.5 * (lo + hi);
        if test(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    RminPoint {
        mass,
        accel_bound: mu,
        controller: name.to_owned(),
        r_min: Some(hi),
        bracket: Some((lo, hi)),
        prop3_line,
        runs,
        reason: None,
    }
}

/// `points` masses, kg, evenly spaced from `from` to `to` (both included):
/// `from + (to − from)·k/(points − 1)`, multiplied before dividing (the order the
/// committed sweeps were computed in, so their masses keep their bits). Meant for
/// `points ≥ 2` and finite ends, which the caller checks; one point is `[from]`,
/// none an empty list.
pub fn rmin_masses(from: Real, to: Real, points: usize) -> Vec<Real> {
    if points < 2 {
        return vec![from; points];
    }
    (0..points)
        .map(|k| from + (to - from) * k as Real / (points - 1) as Real)
        .collect()
}

/// The R_min of `base` for each mass and controller, in parallel; the points come
/// back mass by mass, controllers in the order given, whatever the thread count.
pub fn rmin_sweep(
    base: &Scenario,
    masses: &[Real],
    controllers: &[ControllerName],
    settings: &RminSettings,
) -> Vec<RminPoint> {
    rmin_sweep_observed(base, masses, controllers, settings, &|| {})
}

/// [`rmin_sweep`], calling `done` as each of its `masses.len() × controllers.len()`
/// points is found (from the pool's threads, in no set order): for a progress bar.
/// The points are the same, in the same order.
pub fn rmin_sweep_observed(
    base: &Scenario,
    masses: &[Real],
    controllers: &[ControllerName],
    settings: &RminSettings,
    done: &(dyn Fn() + Sync),
) -> Vec<RminPoint> {
    let jobs: Vec<(Real, ControllerName)> = masses
        .iter()
        .flat_map(|&m| controllers.iter().map(move |&c| (m, c)))
        .collect();
    jobs.into_par_iter()
        .map(|(m, c)| {
            let found = point(base, m, c, settings);
            done();
            found
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_hold_both_ends_evenly_spaced() {
        assert_eq!(rmin_masses(0.5, 2.0, 4), [0.5, 1.0, 1.5, 2.0]);
        let m = rmin_masses(0.5, 5.0, 10);
        assert_eq!((m.len(), m[0], m[9]), (10, 0.5, 5.0));
        assert_eq!(rmin_masses(2.0, 1.0, 3), [2.0, 1.5, 1.0]);
        assert_eq!(rmin_masses(2.0, 5.0, 1), [2.0]);
        assert!(rmin_masses(2.0, 5.0, 0).is_empty());
    }
}
