//! What would fix a team that is not certified, under each certificate: the least
//! R at the optimal gains (the class decisions for the loop the report certifies),
//! and, for the R given, per class the largest ρ and the least μ with their gains
//! (by inverse design, [`max_planner_speed`] and [`min_accel_bound`],
//! for the class's initial-speed bound v₀, with [`Bound::Prop3`] or [`Bound::Peak`]:
//! each the certified end of its search, with the certified design there).
//!
//! A fix is a request to the same decision as the verdict: the team with the fix
//! applied (and the fix's certificate as its `bound`) is designed and certified
//! again, held at the report's control rate, and the fix is printed only where
//! that certifies it; otherwise it says why the fixed team still fails. The
//! searches are for continuous control, so at a coarse rate a fix may not survive.

use tether_design::{
    Bound, BoundedDesign, DesignOptions, GuaranteeRadii, InverseResult, NoDesign, Team,
    max_planner_speed, min_accel_bound,
};

use super::model::{Fix, FixKind};
use super::proofs::design_and_certify;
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

/// The fixes of `team` under both certificates, each confirmed by designing and
/// certifying the fixed team again for the loop held at `control_rate` Hz
/// (`None`: continuous control).
pub fn fixes(team: &Team, control_rate: Option<Real>) -> Vec<Fix> {
    let mut out = candidates(team, control_rate);
    for f in &mut out {
        confirm(team, control_rate, f);
    }
    out
}

/// `team` with `f` applied: every class at the optimal gains under the certificate
/// `f` was computed for, and the value.
fn fixed(team: &Team, f: &Fix, value: Real) -> Option<Team> {
    let bound = CERTIFICATES
        .iter()
        .find(|(name, _)| *name == f.certificate)
        .map(|(_, b)| *b)?;
    let mut fixed = at_optimal_gains(team, bound);
    match f.kind {
        FixKind::LeastSensingRadius => fixed.sensing_radius = Some(value),
        FixKind::LargestPlannerSpeed | FixKind::LeastAccelBound => {
            let class = fixed
                .classes
                .iter_mut()
                .find(|c| Some(c.name.as_str()) == f.class.as_deref())?;
            class.vehicle = match f.kind {
                FixKind::LargestPlannerSpeed => class.vehicle.with_planner_speed(value),
                _ => class.vehicle.with_accel_bound(value),
            }
            .ok()?;
        }
    }
    Some(fixed)
}

/// Keeps `f` only where the fixed team certifies, saying so; else says why not.
fn confirm(team: &Team, control_rate: Option<Real>, f: &mut Fix) {
    let Some(value) = f.value else { return };
    let why = match fixed(team, f, value) {
        None => Some("the fixed class is not a valid class".to_owned()),
        Some(fixed) => {
            let (design, cert) = design_and_certify(&fixed, control_rate);
            still_failing(&design, &cert)
        }
    };
    match why {
        None => f.note.push_str("; checked: the team with it certifies"),
        Some(why) => {
            (f.value, f.alpha, f.beta, f.epsilon) = (None, None, None, None);
            f.note = format!(
                "none that certifies: with {value} {} the team still fails: {why}",
                f.unit
            );
        }
    }
}

/// Why a team's design or certificate does not certify it (`None`: both do).
fn still_failing(
    design: &tether_design::TeamReport,
    cert: &tether_verify::certificate::TeamCertificate,
) -> Option<String> {
    if let Some(why) = design.verdict.reason() {
        return Some(why.to_owned());
    }
    if cert.certified {
        return None;
    }
    // The first obligation that fails and that no other certificate of ε replaces.
    let failing = cert.obligations().find(|(class, o)| {
        let replaced = o.epsilon_certificate().is_some()
            && class.is_some_and(|name| {
                cert.classes
                    .iter()
                    .any(|c| c.name == name && c.epsilon.is_some())
            });
        !o.status.is_certified() && !replaced
    });
    Some(match failing {
        Some((class, o)) => format!(
            "{} `{}` is not certified",
            class.map_or("the team's".to_owned(), |c| format!("class {c}'s")),
            o.name
        ),
        None => "the certificate does not hold".to_owned(),
    })
}

/// Where the continuous search's `start` does not certify the loop held at `rate`
/// Hz (the hold's excess δ_h asks more), the value that does, by the class
/// decisions at the rate: ρ halved, or μ doubled, until the fixed team's design
/// certifies, then bisected (60 steps) to the certified end. Every value it keeps
/// is one whose design certifies; `confirm` certifies it again in full.
fn held_search(team: &Team, f: &mut Fix, rate: Real, start: Real) {
    let h = tether_design::control_period(rate);
    let design = |v: Real| {
        let fixed = fixed(team, f, v)?;
        let opts = DesignOptions {
            bound: fixed.bound.unwrap_or(Bound::Best),
            ..DesignOptions::default()
        };
        let report = tether_design::TeamReport::held(&fixed, &opts, h, &[]);
        report.verdict.is_certified().then_some(report)
    };
    let grows = f.kind == FixKind::LeastAccelBound;
    let step = |v: Real| if grows { v * 2.0 } else { v / 2.0 };
    let (mut good, mut bad) = (start, start);
    let mut tries = 0;
    while design(good).is_none() {
        (bad, good) = (good, step(good));
        tries += 1;
        if tries > 40 || !good.is_finite() {
            (f.value, f.alpha, f.beta, f.epsilon) = (None, None, None, None);
            f.note = format!("none for the loop held at {rate} Hz: {}", f.note);
            return;
        }
    }
    if tries > 0 {
        for _ in 0..60 {
            let mid = 0.5 * (good + bad);
            if design(mid).is_some() {
                good = mid
            } else {
                bad = mid
            }
        }
    }
    if let Some(report) = design(good) {
        f.value = Some(good);
        let class = report
            .classes
            .iter()
            .find(|c| Some(&c.name) == f.class.as_ref());
        if let Some(g) = class.and_then(|c| c.decision.gains()) {
            (f.alpha, f.beta) = (Some(g.alpha), Some(g.beta));
        }
        f.epsilon = report.radii_epsilon;
        f.note
            .push_str(&format!(" (for the loop held at {rate} Hz)"));
    }
}

/// `team` with every class at the optimal gains (the fixes' gains) under `bound`.
fn at_optimal_gains(team: &Team, bound: Bound) -> Team {
    let mut optimal = team.clone();
    optimal.bound = Some(bound);
    for c in &mut optimal.classes {
        (c.gains, c.design_disturbance) = (None, None);
    }
    optimal
}

/// The fixes of `team` under both certificates, before they are confirmed: the
/// least R from the class decisions for the loop held at `control_rate` Hz, the
/// largest ρ and least μ by the inverse searches (continuous control).
fn candidates(team: &Team, control_rate: Option<Real>) -> Vec<Fix> {
    let (r, variant) = (team.safety_radius, team.variant);
    let mut out = Vec::new();
    let single = team.classes.len() == 1;
    for (certificate, bound) in CERTIFICATES {
        let opts = DesignOptions {
            bound,
            ..DesignOptions::default()
        };
        // The least R: r + k·max ε of the class decisions at this certificate's
        // optimal gains, for the loop the report certifies.
        let mut f = fix(FixKind::LeastSensingRadius, certificate, None, "m");
        let optimal = at_optimal_gains(team, bound);
        let report = match control_rate.map(tether_design::control_period) {
            Some(h) => tether_design::TeamReport::held(&optimal, &opts, h, &[]),
            None => tether_design::design_team(&optimal, &opts),
        };
        match report.radii_epsilon {
            Some(eps) => {
                let radii = GuaranteeRadii::new(r, None, variant, eps);
                f.value = Some(radii.least_sensing_plus(0.0));
                if single && let Some(g) = report.classes[0].decision.gains() {
                    (f.alpha, f.beta) = (Some(g.alpha), Some(g.beta));
                }
                f.epsilon = Some(eps);
                f.note = format!(
                    "R must exceed r + {}·ε = {} m, every class at {}",
                    variant.sensing_inflation(),
                    radii.least_sensing,
                    gains_words(bound, team.classes.iter().any(|c| c.initial_speed > 0.0))
                );
            }
            None => {
                f.note = format!("none: {}", report.verdict.reason().unwrap_or(""));
            }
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
                max_planner_speed,
            ),
            (FixKind::LeastAccelBound, "m/s²", "μ ≥", min_accel_bound),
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
                        if let Some(rate) = control_rate {
                            held_search(team, &mut f, rate, found.value);
                        }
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
    use tether_design::{bounded_design, optimise_peak};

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
        let at_rest = optimise_peak(vehicle, &opts, 0.0)
            .expect("designs")
            .analysis;
        let for_start = optimise_peak(vehicle, &opts, 0.1)
            .expect("designs")
            .analysis;
        let all = fixes(&moving, None);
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
        let still = fixes(&team(0.0), None);
        let (moving_rho, resting_rho) = (rho(&all), rho(&still));
        assert!(moving_rho < resting_rho, "{moving_rho} vs {resting_rho}");
        let at = bounded_design(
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
