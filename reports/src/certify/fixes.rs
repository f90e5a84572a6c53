//! What would fix a team that is not certified, by inverse design under each
//! certificate: the least R at the optimal gains, and, for the R given, per class
//! the largest ρ and the least μ with their gains. Every value comes from the
//! design crate ([`bounded_design_moving`], [`max_planner_speed_moving`],
//! [`min_accel_bound_moving`], each for the class's initial-speed bound v₀,
//! with [`Bound::Prop3`] or [`Bound::Peak`]): each is the certified end of its
//! search, with the certified design there.

use tether_design::{
    Bound, BoundedDesign, DesignOptions, GuaranteeRadii, InverseResult, NoDesign, Team,
    bounded_design_moving, max_planner_speed_moving, min_accel_bound_moving,
};

use super::model::{Fix, FixKind};
use crate::Real;

/// The two certificates, as the report names them, with their bounds.
const CERTIFICATES: [(&str, Bound); 2] = [("Prop. 3", Bound::Prop3), ("peak", Bound::Peak)];

fn fix(kind: FixKind, certificate: &str, class: Option<&str>, unit: &str) -> Fix {
    Fix {
        kind,
        certificate: certificate.into(),
        class: class.map(str::to_owned),
        value: None,
        unit: unit.into(),
        alpha: None,
        beta: None,
        epsilon: None,
        note: String::new(),
    }
}

fn gains_of(f: &mut Fix, d: &BoundedDesign) {
    let (alpha, beta) = d.gains();
    (f.alpha, f.beta, f.epsilon) = (Some(alpha), Some(beta), Some(d.tracking_bound.epsilon));
}

fn gains_words(bound: Bound, moving: bool) -> &'static str {
    match (bound, moving) {
        (Bound::Peak, false) => "the peak-optimal gains, starting at rest",
        (Bound::Peak, true) => "the peak-optimal gains for its initial-speed bound v₀",
        _ => "the Prop. 3-optimal gains",
    }
}

/// The fixes of `team` under both certificates.
pub fn fixes(team: &Team) -> Vec<Fix> {
    let (r, variant) = (team.safety_radius, team.variant);
    let mut out = Vec::new();
    let single = team.classes.len() == 1;
    for (certificate, bound) in CERTIFICATES {
        let opts = DesignOptions {
            bound,
            ..DesignOptions::default()
        };
        // The least R: r + k·max ε at this certificate's optimal gains.
        let mut f = fix(FixKind::LeastSensingRadius, certificate, None, "m");
        let designs: Result<Vec<BoundedDesign>, NoDesign> = team
            .classes
            .iter()
            .map(|c| bounded_design_moving(&c.vehicle, &opts, c.initial_speed))
            .collect();
        match designs {
            Ok(d) => {
                let eps = d
                    .iter()
                    .map(|x| x.tracking_bound.epsilon)
                    .fold(0.0, Real::max);
                let radii = GuaranteeRadii::new(r, None, variant, eps);
                f.value = Some(radii.least_sensing_plus(0.0));
                if single {
                    gains_of(&mut f, &d[0]);
                }
                f.epsilon = Some(eps);
                f.note = format!(
                    "R must exceed r + {}·ε = {} m, every class at {}",
                    variant.sensing_inflation(),
                    radii.least_sensing,
                    gains_words(bound, team.classes.iter().any(|c| c.initial_speed > 0.0))
                );
            }
            Err(no) => f.note = format!("none: {}", no.reason()),
        }
        out.push(f);
        let Some(big_r) = team.sensing_radius else {
            continue;
        };
        let others = if single {
            ""
        } else {
            ", the other classes as they are"
        };
        type Search = fn(
            &tether_design::VehicleClass,
            Real,
            Real,
            tether_design::Variant,
            &DesignOptions,
            Real,
        ) -> Result<InverseResult, NoDesign>;
        let searches: [(FixKind, &str, &str, Search); 2] = [
            (
                FixKind::LargestPlannerSpeed,
                "m/s",
                "ρ ≤",
                max_planner_speed_moving,
            ),
            (
                FixKind::LeastAccelBound,
                "m/s²",
                "μ ≥",
                min_accel_bound_moving,
            ),
        ];
        for c in &team.classes {
            for (kind, unit, relation, search) in searches {
                let mut f = fix(kind, certificate, Some(&c.name), unit);
                match search(&c.vehicle, r, big_r, variant, &opts, c.initial_speed) {
                    Ok(found) => {
                        f.value = Some(found.value);
                        gains_of(&mut f, &found.design);
                        f.note = format!(
                            "{relation} this certifies R = {big_r} m at {}{others}",
                            gains_words(bound, c.initial_speed > 0.0)
                        );
                    }
                    Err(no) => f.note = format!("none: {}", no.reason()),
                }
                out.push(f);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_design::{optimise_peak, optimise_peak_moving};

    /// The shipped two-rotorcraft team, its class starting at up to `v0` m/s.
    fn team(v0: Real) -> Team {
        let text = std::fs::read_to_string("../examples/two-rotorcraft.toml").expect("shipped");
        let text = text.replace(
            "[[class]]\n",
            &format!("[[class]]\ninitial_speed = {v0:?}\n"),
        );
        Team::from_toml_str(&text, std::path::Path::new("moving.toml")).expect("a team")
    }

    #[test]
    fn a_moving_class_gets_the_least_radius_of_gains_designed_for_its_start() {
        let moving = team(0.1);
        let vehicle = &moving.classes[0].vehicle;
        let opts = DesignOptions {
            bound: Bound::Peak,
            ..DesignOptions::default()
        };
        let at_rest = optimise_peak(vehicle, &opts).expect("designs").analysis;
        let for_start = optimise_peak_moving(vehicle, &opts, 0.1)
            .expect("designs")
            .analysis;
        let all = fixes(&moving);
        let least = all
            .iter()
            .find(|f| f.kind == FixKind::LeastSensingRadius && f.certificate == "peak")
            .expect("listed");
        // Bounded by the sharp moving-start bound at those gains.
        let sharp =
            tether_design::analyse_peak_sharp(vehicle, for_start.alpha, for_start.beta, 0.1)
                .unwrap();
        assert_eq!(least.epsilon, Some(sharp.epsilon_pp));
        assert!(sharp.epsilon_pp > at_rest.epsilon_pp);
        assert!(least.note.contains("initial-speed bound"), "{}", least.note);
        // The inverse fixes are designed for the start too: the largest ρ certifies
        // R at v₀, and is below the one from rest.
        let rho = |t: &[Fix]| {
            t.iter()
                .find(|f| f.kind == FixKind::LargestPlannerSpeed && f.certificate == "peak")
                .and_then(|f| f.value)
                .expect("a planner speed")
        };
        let still = fixes(&team(0.0));
        let (moving_rho, resting_rho) = (rho(&all), rho(&still));
        assert!(moving_rho < resting_rho, "{moving_rho} vs {resting_rho}");
        let at = bounded_design_moving(
            &vehicle.with_planner_speed(moving_rho).expect("valid"),
            &opts,
            0.1,
        )
        .expect("designs");
        let radii = GuaranteeRadii::new(
            moving.safety_radius,
            None,
            moving.variant,
            at.tracking_bound.epsilon,
        );
        assert!(radii.least_sensing < moving.sensing_radius.expect("given"));
        let least = still
            .iter()
            .find(|f| f.kind == FixKind::LeastSensingRadius && f.certificate == "peak")
            .expect("listed");
        assert_eq!(least.epsilon, Some(at_rest.epsilon_pp));
    }
}
