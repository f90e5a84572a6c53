//! Certificates of scenario files: the classes and radii a scenario runs, and its
//! start against the hypotheses of Props. 1 and 4.
//!
//! The start checks (initial spacing ≥ r_p + 2ε, initial speeds ≤ v̄, trajectory
//! speeds ≤ v^d, the clocks of Assumption IV.2, the hold of the control period)
//! are the sim crate's, which decides them with directed rounding when it builds
//! the scenario; the certificate reports them as two obligations beside the
//! class and team obligations.

use tether_design::enclosure::point;
use tether_design::{
    Bound, DesignOptions, Dimension, Team, TeamClass, Variant, VehicleClass, control_period,
    optimise, optimise_peak, optimise_peak_sampled, optimise_sampled,
};
use tether_sim::{BuiltScenario, Scenario, ScenarioError};

use crate::obligation::{Obligation, Status};

/// A scenario as a team to certify, and its start obligations.
#[derive(Debug, Clone)]
pub struct ScenarioTeam {
    /// The classes (with the gains the scenario runs) and the radii.
    pub team: Team,
    /// `start-hypotheses` and `scenario-conditions`.
    pub obligations: Vec<Obligation>,
    /// The ε the scenario's radii are built from, m: the certificate's ε must not
    /// exceed it.
    pub epsilon: f64,
    /// The largest initial speed ‖q̇(0)‖ of any vehicle, rounded up, m/s: the v₀ of
    /// the peak certificates.
    pub initial_speed: f64,
}

fn listed(
    name: &'static str,
    reference: &'static str,
    statement: &str,
    reasons: &[String],
) -> Obligation {
    Obligation {
        name,
        reference,
        statement: statement.into(),
        domain: Vec::new(),
        value: None,
        status: if reasons.is_empty() {
            Status::scalar_certified(0.0, Vec::new())
        } else {
            Status::Violated {
                witness: Vec::new(),
                reason: reasons.join("; "),
            }
        },
    }
}

/// Builds the scenario (bad input is an error) and turns it into a team: each
/// class with its given gains, or the optimal design for the scenario's control
/// rate (designed for Δ_d, which covers the hold).
pub fn scenario_team(scenario: &Scenario) -> Result<ScenarioTeam, ScenarioError> {
    let run = scenario.build()?;
    let speed_up = |v: &[f64]| {
        v.iter()
            .fold(point(0.0), |acc, x| acc + point(*x).sqr())
            .sqrt()
            .sup()
    };
    let initial_speed = match &run.simulation {
        BuiltScenario::Two(sim) => sim
            .agents()
            .iter()
            .map(|a| speed_up(a.velocity.as_slice()))
            .fold(0.0, f64::max),
        BuiltScenario::Three(sim) => sim
            .agents()
            .iter()
            .map(|a| speed_up(a.velocity.as_slice()))
            .fold(0.0, f64::max),
    };
    let f = &scenario.file;
    let hyp = &run.hypotheses;
    let [r, big_r, _, _] = hyp.radii;
    let h = control_period(f.control_rate);
    let mut classes = Vec::new();
    for (k, c) in f.classes.iter().enumerate() {
        // The build above validated every class.
        let Ok(vehicle) = VehicleClass::new(c.params(), "") else {
            continue;
        };
        // The gains the sim runs (scenario::classes): given; or optimal (Prop. 3's,
        // or the peak certificate's with `bound = "peak"`) for a given Δ_d; or
        // optimal for the hold (Δ_d = Δ + δ_h), else the continuous design.
        // Peak-optimal gains are designed for the class's v₀ as the sim's build
        // bounds it (listed velocities plus the perturbation's), not for the speeds
        // this build happened to draw.
        let opts = DesignOptions::default();
        let peak = f.bound == Bound::Peak;
        let v0 = scenario.initial_speed_bound(k);
        let optimal_for = |dd: f64| {
            let v = vehicle.with_disturbance_bound(dd).ok()?;
            if peak {
                let a = optimise_peak(&v, &opts, v0).ok()?.analysis;
                Some((a.alpha, a.beta, None))
            } else {
                let g = optimise(&v, &opts).ok()?.analysis.gains;
                Some((g.alpha, g.beta, Some(g.lambda)))
            }
        };
        let sampled = if peak {
            optimise_peak_sampled(&vehicle, &opts, h, v0).map(|s| {
                (
                    (s.design.analysis.alpha, s.design.analysis.beta, None),
                    s.design_disturbance,
                )
            })
        } else {
            optimise_sampled(&vehicle, &opts, h).map(|s| {
                let g = s.design.analysis.gains;
                ((g.alpha, g.beta, Some(g.lambda)), s.design_disturbance)
            })
        };
        let (gains, design_disturbance) = match (c.alpha, c.beta, c.design_disturbance_bound) {
            (Some(a), Some(b), dd) => (Some((a, b, None)), dd),
            (_, _, Some(dd)) => (optimal_for(dd), Some(dd)),
            _ => match sampled {
                Ok((g, dd)) => (Some(g), Some(dd)),
                Err(_) => (optimal_for(c.disturbance_bound), None),
            },
        };
        classes.push(TeamClass {
            name: c.name.clone(),
            count: 1,
            vehicle,
            gains,
            design_disturbance,
            initial_speed,
        });
    }
    let dimension = if f.dimension == 3 {
        Dimension::Three
    } else {
        Dimension::Two
    };
    let team =
        Team::new(r, Some(big_r), dimension, Variant::Communicated, classes).map_err(|e| {
            ScenarioError::Invalid {
                field: e.field.clone(),
                reason: e.reason.clone(),
            }
        })?;
    let obligations = vec![
        listed(
            "start-hypotheses",
            "Props. 1, 4, Assumption IV.1",
            "the start meets the hypotheses: every pair at least r_p + 2ε apart, every \
             initial speed at most its class's v̄, every desired trajectory at most v^d",
            &hyp.violations,
        ),
        listed(
            "scenario-conditions",
            "Props. 3-4, Assumption IV.2",
            "the scenario runs under the guarantee: the two-layer controller, certified \
             gains and radii, paused clocks, a covered hold",
            &hyp.not_certified,
        ),
    ];
    Ok(ScenarioTeam {
        team,
        obligations,
        epsilon: hyp.epsilon,
        initial_speed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's swap under `bound = "peak"`, its first vehicle starting at
    /// `speed` m/s, plus `extra` at the end.
    fn moving_swap(speed: f64, extra: &str) -> Scenario {
        let shipped = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/paper-swap-peak.toml"
        ))
        .expect("the shipped scenario");
        let text = shipped.replacen(
            "start = [-3.0, 0.0]\n",
            &format!("start = [-3.0, 0.0]\nvelocity = [{speed:?}, 0.0]\n"),
            1,
        ) + extra;
        Scenario::from_toml_str(&text, std::path::Path::new("moving.toml")).unwrap()
    }

    #[test]
    fn the_rebuilt_peak_gains_are_the_sims_for_a_moving_start() {
        // Listed at 0.1 m/s, and with the perturbation's draw up to 0.05 m/s on top:
        // the sim designs for v₀ = 0.1 and 0.15, whatever speeds a build draws.
        for (extra, v0) in [("", 0.1), ("\n[perturb]\ninitial_speed = 0.05\n", 0.15)] {
            let scenario = moving_swap(0.1, extra);
            assert!(
                (scenario.initial_speed_bound(0) - v0).abs() < 1e-15,
                "{}",
                scenario.initial_speed_bound(0)
            );
            let run = scenario.build().unwrap();
            assert!(run.hypotheses.guaranteed, "{:?}", run.hypotheses);
            let BuiltScenario::Two(sim) = &run.simulation else {
                panic!("a plane scenario")
            };
            let t = sim.classes()[0].tracker;
            let st = scenario_team(&scenario).unwrap();
            let (alpha, beta, _) = st.team.classes[0].gains.unwrap();
            assert_eq!((alpha, beta), (t.alpha, t.beta), "{extra}");
        }
    }
}
