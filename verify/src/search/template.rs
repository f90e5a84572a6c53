//! The team a search attacks: a scenario file used as a template, with the bounds
//! its certificates give (per class: Prop. 3's ε and the held loop's peak
//! certificate ε_h), its radii and the least start spacing Prop. 4 allows.

use serde::Serialize;
use tether_design::{control_period, saturation_levels};
use tether_sim::{EpsilonChoice, RadiusChoice, Scenario, ScenarioFile};

use crate::peak::sampled_peak_obligation;
use crate::scenario::scenario_team;

use super::error::SearchError;

/// One class of the template: what the generator respects and the bounds the
/// properties are checked against.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassBounds {
    /// The class's name.
    pub name: String,
    /// μ, m/s².
    pub accel_bound: f64,
    /// Δ, m/s²: disturbances are drawn strictly inside it.
    pub disturbance_bound: f64,
    /// v^d, m/s: desired trajectories are drawn within it.
    pub desired_speed_bound: f64,
    /// v̄ of (8), m/s: initial speeds are drawn below it.
    pub speed_bound: f64,
    /// α the class runs, 1/s.
    pub alpha: f64,
    /// β the class runs, 1/s².
    pub beta: f64,
    /// Δ_d the gains and levels are designed for, m/s².
    pub design_disturbance_bound: f64,
    /// Prop. 3's certified ε at these gains, m (`None`: not certified).
    pub prop3_epsilon: Option<f64>,
    /// The held loop's peak certificate ε_h at these gains and the control rate,
    /// from rest, m (`None`: not certified).
    pub peak_epsilon: Option<f64>,
}

/// A scenario used as the template of a search.
#[derive(Debug, Clone)]
pub struct Template {
    /// The scenario as read (its vehicles, generator and perturbations are replaced
    /// by each case's).
    pub file: ScenarioFile,
    /// Its name.
    pub name: String,
    /// The most vehicles a case has (the template's own count by default).
    pub max_vehicles: usize,
    /// The classes, in file order.
    pub classes: Vec<ClassBounds>,
    /// r, R, r_p, R_p of the template, m.
    pub radii: [f64; 4],
    /// The ε behind r_p and R_p, m.
    pub epsilon: f64,
    /// The least start spacing Prop. 4 allows, r_p + 2ε, rounded up by a relative
    /// 10⁻⁹ (the placement's rounding), m.
    pub spacing: f64,
    /// The control period h, s.
    pub control_step: f64,
    /// Why the template runs outside the guarantee (empty: Props. 3-4 apply).
    pub not_certified: Vec<String>,
    /// The planted bug, if any (tests only).
    pub mutant: Option<Mutant>,
}

/// A planted bug, for testing that a search finds and shrinks what breaks a
/// guarantee. Never read from a file: only code that builds a [`Template`] and calls
/// [`Template::with_mutant`] runs one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mutant {
    /// The tracker (8) runs with half the designed β, while the radii keep the
    /// designed ε.
    HalvedBeta,
    /// The planner ignores Assumption IV.2: desired trajectories never pause.
    NoClockPause,
    /// The planner's barrier is the paper's formula (2) taken literally, zero inside
    /// r_p, and nothing checks a step against r_p: a pair that one step carries
    /// across r_p meets no barrier (the sim's hook
    /// `Simulation::plant_barrier_hole`; not in the scenario file).
    BarrierZeroInside,
}

impl Template {
    /// Reads the template from a parsed scenario: builds it (bad input is an
    /// error), and takes each class's gains and certified bounds. `max_vehicles`
    /// (at least 1) overrides the template's own vehicle count.
    pub fn new(scenario: &Scenario, max_vehicles: Option<usize>) -> Result<Self, SearchError> {
        let run = scenario.build()?;
        let team = scenario_team(scenario)?;
        let hyp = &run.hypotheses;
        let h = control_period(scenario.file.control_rate);
        let own_count = match &run.simulation {
            tether_sim::BuiltScenario::Two(s) => s.agents().len(),
            tether_sim::BuiltScenario::Three(s) => s.agents().len(),
        };
        let max_vehicles = max_vehicles.unwrap_or(own_count);
        if max_vehicles == 0 {
            return Err(SearchError::invalid(
                "--max-vehicles",
                "must be at least 1 (cases have 1 to this many vehicles)",
            ));
        }
        let mut classes = Vec::new();
        for (k, c) in team.team.classes.iter().enumerate() {
            let p = c.vehicle.params();
            let Some((alpha, beta, _)) = c.gains else {
                return Err(SearchError::invalid(
                    format!("class[{k}]"),
                    "no gains to run: give alpha and beta, or a class Prop. 3 can design",
                ));
            };
            let dd = c.design_disturbance.unwrap_or(p.disturbance_bound);
            let levels = saturation_levels(p.accel_bound, dd, alpha, beta);
            // Prop. 3's own, whichever certificate the scenario's `bound` lets set
            // the radii.
            let prop3_epsilon = hyp
                .bounds
                .iter()
                .find(|(name, _)| *name == c.name)
                .and_then(|(_, b)| b.prop3);
            let peak = sampled_peak_obligation(&c.vehicle, &levels, (alpha, beta), h, 0.0);
            let peak_epsilon = if peak.status.is_certified() {
                peak.value
            } else {
                None
            };
            classes.push(ClassBounds {
                name: c.name.clone(),
                accel_bound: p.accel_bound,
                disturbance_bound: p.disturbance_bound,
                desired_speed_bound: p.desired_speed_bound,
                speed_bound: levels.speed_bound,
                alpha,
                beta,
                design_disturbance_bound: dd,
                prop3_epsilon,
                peak_epsilon,
            });
        }
        let [_, _, rp, _] = hyp.radii;
        Ok(Self {
            file: scenario.file.clone(),
            name: scenario.name(),
            max_vehicles,
            classes,
            radii: hyp.radii,
            epsilon: hyp.epsilon,
            spacing: (rp + 2.0 * hyp.epsilon) * (1.0 + 1e-9),
            control_step: h,
            not_certified: hyp.not_certified.clone(),
            mutant: None,
        })
    }

    /// The template with a planted bug (tests of the search itself). The bounds
    /// checked stay the designed ones.
    pub fn with_mutant(mut self, mutant: Mutant) -> Self {
        match mutant {
            Mutant::HalvedBeta => {
                for (c, b) in self.file.classes.iter_mut().zip(&self.classes) {
                    c.alpha = Some(b.alpha);
                    c.beta = Some(b.beta / 2.0);
                    c.design_disturbance_bound = Some(b.design_disturbance_bound);
                }
                self.file.radii.epsilon = EpsilonChoice::Value(self.epsilon);
                self.file.radii.sensing = RadiusChoice::Value(self.radii[1]);
            }
            Mutant::NoClockPause => self.file.pause_clocks = false,
            // Planted in the built simulation, by `evaluate`.
            Mutant::BarrierZeroInside => {}
        }
        self.mutant = Some(mutant);
        self
    }

    /// The largest v^d of any class, m/s.
    pub fn desired_speed_bound(&self) -> f64 {
        self.classes
            .iter()
            .map(|c| c.desired_speed_bound)
            .fold(0.0, f64::max)
    }

    /// The largest Δ of any class, m/s².
    pub fn disturbance_bound(&self) -> f64 {
        self.classes
            .iter()
            .map(|c| c.disturbance_bound)
            .fold(0.0, f64::max)
    }
}
