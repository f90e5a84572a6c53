//! What the paper reports, as numbers: the radii of its cases, the values it
//! states and the tolerance within which Tether's value counts as agreeing, and the
//! shipped scenarios that run its cases as published.
//!
//! Each tolerance is Tether's choice, stated in the report beside the row it
//! judges; none is tuned to make a row agree.

use std::path::Path;

use tether_sim::{RminEpsilon, RminSettings, Scenario, ScenarioError};

use crate::Real;

/// A value the paper states, and how far from it Tether's value may lie and still
/// agree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Around {
    /// The paper's value, in the quantity's unit.
    pub value: Real,
    /// The largest admitted |x − value|, same unit.
    pub within: Real,
}

impl Around {
    /// Whether `x` lies within `within` of `value` (the ends included); false for
    /// a NaN `x`.
    pub fn admits(self, x: Real) -> bool {
        (x - self.value).abs() <= self.within
    }
}

/// Sec. VI and its Fig. 4: two vehicles swap places, m = 2 kg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecVi {
    /// The safety radius r, m.
    pub safety_radius: Real,
    /// The sensing radius R the paper calls sufficient, m.
    pub sensing_radius: Real,
    /// When the two-layer vehicles come closest, s ("about 7 s").
    pub closest_approach: Around,
    /// The steady distance of the baseline's deadlock, m.
    pub deadlock_distance: Around,
}

/// The paper's Sec. VI.
pub const SEC_VI: SecVi = SecVi {
    safety_radius: 0.3,
    sensing_radius: 0.35,
    closest_approach: Around {
        value: 7.0,
        within: 0.5,
    },
    deadlock_distance: Around {
        value: 0.31,
        within: 0.005,
    },
};

/// Fig. 5: R_min against μ = thrust/m on the Sec. VI swap, and how Tether's sweep
/// of it is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fig5 {
    /// The force bound c in μ = c/m, N.
    pub thrust: Real,
    /// The lightest mass, kg.
    pub first_mass: Real,
    /// The step between masses, kg.
    pub mass_step: Real,
    /// How many masses.
    pub mass_count: usize,
    /// The bisection's tolerance on R, m.
    pub tolerance: Real,
    /// The search's hard cap on R, m: R grows geometrically from the search floor
    /// until the run is collision-free (the baseline's heavier masses need a little
    /// more than 10 m), and a mass with no collision-free R up to the cap says so.
    pub max_radius: Real,
    /// How far R_min may fall from one mass to the next and still count as
    /// non-decreasing, m (twice the bisection's tolerance).
    pub growth_slack: Real,
}

/// The paper's Fig. 5, with Tether's sweep settings.
pub const FIG_5: Fig5 = Fig5 {
    thrust: 25.0,
    first_mass: 0.5,
    mass_step: 0.5,
    mass_count: 10,
    tolerance: 1e-3,
    max_radius: 100.0,
    growth_slack: 2e-3,
};

impl Fig5 {
    /// The masses, kg, lightest first: `first_mass + k · mass_step`.
    pub fn masses(&self) -> Vec<Real> {
        (0..self.mass_count)
            .map(|k| self.first_mass + self.mass_step * k as Real)
            .collect()
    }

    /// The sweep's settings, with ε by the paper's rule R = r + 4ε + margin.
    pub fn settings(&self) -> RminSettings {
        RminSettings {
            thrust: self.thrust,
            epsilon: RminEpsilon::PaperRule,
            tolerance: self.tolerance,
            max_radius: self.max_radius,
        }
    }
}

/// Table 1 #1 (four corners) and #2 (concentric circles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1 {
    /// The safety radius r of both cases, m.
    pub safety_radius: Real,
    /// The sensing radius R of #1, m: the vehicles "meet" when within it.
    pub meeting_radius: Real,
    /// When the vehicles of #1 meet near the centre, s ("t ≈ 4 s").
    pub meeting_time: Around,
    /// The bound on ‖q − p‖ of #1 (Fig. 8), m.
    pub tracking_bound: Real,
    /// The speed bound v̄ of #1 (Fig. 9), m/s.
    pub speed_bound: Real,
    /// The acceleration bound μ of #1 (Fig. 9), m/s².
    pub accel_bound: Real,
}

/// The paper's Table 1.
pub const TABLE_1: Table1 = Table1 {
    safety_radius: 0.1,
    meeting_radius: 1.1,
    meeting_time: Around {
        value: 4.0,
        within: 1.0,
    },
    tracking_bound: 0.2,
    speed_bound: 1.0,
    accel_bound: 5.0,
};

/// A shipped scenario, built into the library so that a report runs anywhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shipped {
    /// Its file name under `scenarios/`.
    pub name: &'static str,
    /// Its text.
    pub text: &'static str,
}

impl Shipped {
    /// The scenario, parsed (not yet validated).
    pub fn scenario(self) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(self.text, Path::new(self.name))
    }
}

/// The shipped scenario `scenarios/<name>`.
macro_rules! shipped {
    ($name:literal) => {
        Shipped {
            name: $name,
            text: include_str!(concat!("../../scenarios/", $name)),
        }
    };
}

/// Sec. VI as published: the two-layer controller.
pub const PAPER_SWAP: Shipped = shipped!("paper-swap.toml");
/// Sec. VI as published: the baseline (11) with the printed gains.
pub const PAPER_SWAP_BASELINE: Shipped = shipped!("paper-swap-baseline.toml");
/// Sec. VI with Tether's speed-matched baseline.
pub const PAPER_SWAP_MATCHED: Shipped = shipped!("paper-swap-matched-baseline.toml");
/// Table 1 #1.
pub const FOUR_CORNERS: Shipped = shipped!("four-corners.toml");
/// Table 1 #2.
pub const CONCENTRIC: Shipped = shipped!("concentric-circles.toml");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn around_admits_its_ends_and_refuses_beyond_and_nan() {
        let a = Around {
            value: 7.0,
            within: 0.5,
        };
        assert!(a.admits(6.5) && a.admits(7.5) && a.admits(7.0));
        assert!(!a.admits(7.5001) && !a.admits(6.4999));
        assert!(!a.admits(Real::NAN));
    }

    #[test]
    fn fig5_masses_run_from_half_a_kilo_to_five() {
        let m = FIG_5.masses();
        assert_eq!(m.len(), 10);
        assert_eq!((m[0], m[9]), (0.5, 5.0));
        assert!(m.windows(2).all(|w| w[1] - w[0] == 0.5));
    }

    #[test]
    fn every_shipped_case_builds_and_uses_the_papers_radii() {
        for s in [
            PAPER_SWAP,
            PAPER_SWAP_BASELINE,
            PAPER_SWAP_MATCHED,
            FOUR_CORNERS,
            CONCENTRIC,
        ] {
            let scenario = s.scenario().expect(s.name);
            scenario.build().expect(s.name);
            let r = if s.name.starts_with("paper-swap") {
                SEC_VI.safety_radius
            } else {
                TABLE_1.safety_radius
            };
            assert_eq!(scenario.file.radii.safety, r, "{}", s.name);
        }
    }
}
