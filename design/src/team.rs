//! Team quantities: one design per class, then the radii, margins and initial
//! conditions the guarantee of Props. 3-4 needs.
//!
//! Radii are rounded in the safe direction: `r_p`, the least sensing radius and
//! the initial spacing upward, `R_p` downward, so that a certified verdict holds
//! for the exact values.

use serde::Serialize;

use crate::Real;
use crate::analysis::{Analysis, Gains, Verdict, analyse};
use crate::enclosure::point;
use crate::optimise::{DesignOptions, NoDesign, analyse_best_lambda, optimise};
use crate::params::{Team, Variant};

/// How a class's gains were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainSource {
    /// By the optimiser.
    Optimal,
    /// Given (α, β, λ).
    Given,
    /// Given (α, β); λ chosen to suit them.
    GivenBestLambda,
}

/// The design of one class of a team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassReport {
    /// The class name.
    pub name: String,
    /// How many vehicles.
    pub count: u64,
    /// Where the gains come from.
    pub source: GainSource,
    /// Prop. 3 at the gains, when there are any.
    pub analysis: Option<Analysis>,
    /// Certified, or why not.
    pub verdict: Verdict,
}

/// Everything the guarantee needs, for a whole team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamReport {
    /// Per class.
    pub classes: Vec<ClassReport>,
    /// r, m.
    pub safety_radius: Real,
    /// Communicated or sensed.
    pub variant: Variant,
    /// n.
    pub dimension: u32,
    /// max ε over the classes, m (upper bound). `None` if a class has no design.
    pub max_epsilon: Option<Real>,
    /// r_p = r + 2 max ε (communicated) or r + 3 max ε (sensed), m, rounded up.
    pub virtual_safety_radius: Option<Real>,
    /// The least sensing radius: R must exceed r + 4 max ε (communicated) or
    /// r + 5 max ε (sensed), m, rounded up. Strict.
    pub min_sensing_radius: Option<Real>,
    /// R, when given, m.
    pub sensing_radius: Option<Real>,
    /// R_p = R − 2 max ε, m, rounded down.
    pub virtual_sensing_radius: Option<Real>,
    /// R minus the least sensing radius, m (positive when R suffices).
    pub sensing_margin: Option<Real>,
    /// Remark 3: at most `(n+2)/2 · (R_p/(r_p √2))^n` neighbours act on a virtual
    /// agent (present when R is given and `R_p > r_p`).
    pub neighbour_bound: Option<Real>,
    /// Prop. 4's start hypothesis: vehicles at least this far apart, m, rounded up.
    pub initial_spacing: Option<Real>,
    /// Prop. 1's start hypothesis, per class: `‖q̇(0)‖ ≤ v̄`, m/s.
    pub initial_speed_bounds: Vec<(String, Real)>,
    /// Certified when every class is and, if R is given, R exceeds the least radius.
    pub verdict: Verdict,
}

fn class_report(class: &crate::params::TeamClass, opts: &DesignOptions) -> ClassReport {
    let (source, analysis) = match class.gains {
        None => match optimise(&class.vehicle, opts) {
            Ok(design) => (GainSource::Optimal, Ok(design.analysis)),
            Err(no) => (GainSource::Optimal, Err(no)),
        },
        Some((alpha, beta, Some(lambda))) => (
            GainSource::Given,
            Ok(analyse(
                &class.vehicle,
                Gains {
                    alpha,
                    beta,
                    lambda,
                },
            )),
        ),
        Some((alpha, beta, None)) => (
            GainSource::GivenBestLambda,
            Ok(analyse_best_lambda(&class.vehicle, alpha, beta, opts)),
        ),
    };
    match analysis {
        Ok(a) => ClassReport {
            name: class.name.clone(),
            count: class.count,
            source,
            verdict: a.verdict.clone(),
            analysis: Some(a),
        },
        Err(no) => ClassReport {
            name: class.name.clone(),
            count: class.count,
            source,
            analysis: None,
            verdict: match no {
                NoDesign::Infeasible { reason } => Verdict::Violated { reason },
                NoDesign::SolverFailure { reason } => Verdict::Inconclusive { reason },
            },
        },
    }
}

/// Designs (or analyses) every class of `team` and derives the team quantities.
pub fn design_team(team: &Team, opts: &DesignOptions) -> TeamReport {
    let classes: Vec<ClassReport> = team.classes.iter().map(|c| class_report(c, opts)).collect();
    let r = team.safety_radius;
    let n = team.dimension.n();
    let initial_speed_bounds = classes
        .iter()
        .filter_map(|c| c.analysis.as_ref().map(|a| (c.name.clone(), a.speed_bound)))
        .collect();
    let failed: Vec<String> = classes
        .iter()
        .filter_map(|c| {
            c.verdict
                .reason()
                .map(|why| format!("class `{}`: {why}", c.name))
        })
        .collect();
    let mut report = TeamReport {
        safety_radius: r,
        variant: team.variant,
        dimension: n,
        max_epsilon: None,
        virtual_safety_radius: None,
        min_sensing_radius: None,
        sensing_radius: team.sensing_radius,
        virtual_sensing_radius: None,
        sensing_margin: None,
        neighbour_bound: None,
        initial_spacing: None,
        initial_speed_bounds,
        verdict: Verdict::Certified,
        classes,
    };
    if !failed.is_empty() {
        report.verdict = Verdict::Violated {
            reason: failed.join("; "),
        };
        return report;
    }
    let eps = report
        .classes
        .iter()
        .filter_map(|c| c.analysis.as_ref().map(|a| a.epsilon))
        .fold(0.0, Real::max);
    let eps_i = point(eps);
    let r_i = point(r);
    let r_p = r_i + point(team.variant.avoidance_inflation()) * eps_i;
    let min_big_r = r_i + point(team.variant.sensing_inflation()) * eps_i;
    report.max_epsilon = Some(eps);
    report.virtual_safety_radius = Some(r_p.sup());
    report.min_sensing_radius = Some(min_big_r.sup());
    report.initial_spacing = Some((r_p + point(2.0) * eps_i).sup());
    if let Some(big_r) = team.sensing_radius {
        let big_r_p = point(big_r) - point(2.0) * eps_i;
        report.virtual_sensing_radius = Some(big_r_p.inf());
        report.sensing_margin = Some(big_r - min_big_r.sup());
        if big_r_p.inf() > r_p.sup() {
            let ratio = big_r_p.inf() / (r_p.sup() * std::f64::consts::SQRT_2);
            report.neighbour_bound = Some(0.5 * Real::from(n + 2) * ratio.powi(n as i32));
        } else {
            report.verdict = Verdict::Violated {
                reason: format!(
                    "the sensing radius R = {big_r} m does not exceed r + {}·max ε = {:.6} m \
                     (max ε = {:.6} m), so R_p ≤ r_p and the barrier has no room",
                    team.variant.sensing_inflation(),
                    min_big_r.sup(),
                    eps
                ),
            };
        }
    }
    report
}
