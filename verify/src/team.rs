//! The team's obligations: the sensing radius, the radii rule of the design crate,
//! and R_p > r_p.
//!
//! The statement is the paper's, written here and not taken from the rule under
//! test: with ε the largest certified bound of the team's classes,
//! `r_p = r + 2ε` and `R > r + 4ε` when virtual positions are communicated,
//! `r_p = r + 3ε` and `R > r + 5ε` when vehicle positions are sensed, and
//! `R_p = R − 2ε` in both; Prop. 4 starts from spacing `r_p + 2ε`. Tether adds
//! one requirement of its own: the barrier's band is at least κ r_p wide,
//! `R_p − r_p ≥ κ r_p` (κ = [`LEAST_BAND`], 2⁻¹⁰), so that the planner can
//! resolve it; with it, `R` must exceed `(1 + κ) r_p + 2ε`.

use inari::Interval;
use tether_design::enclosure::point;
use tether_design::{LEAST_BAND, Variant};

use crate::model::Model;
use crate::obligation::{Coordinate, Obligation, Status};

/// The team-level inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamBox {
    /// r, m.
    pub safety_radius: f64,
    /// R, m.
    pub sensing_radius: f64,
    /// Communicated or sensed.
    pub variant: Variant,
    /// The largest ε of the proof's chain over the classes (upper end), m.
    pub epsilon: f64,
    /// The largest ε the design crate reports (what its radii rule is fed), m.
    pub design_epsilon: f64,
}

/// `(r_p inflation, R inflation)`: the paper's multiples of ε.
fn multiples(variant: Variant) -> (f64, f64) {
    match variant {
        Variant::Communicated => (2.0, 4.0),
        Variant::Sensed => (3.0, 5.0),
    }
}

/// r_p and R_p enclosures from `epsilon`.
pub fn virtual_radii(team: &TeamBox, epsilon: f64) -> (Interval, Interval) {
    let (k_p, _) = multiples(team.variant);
    let eps = point(epsilon);
    (
        point(team.safety_radius) + point(k_p) * eps,
        point(team.sensing_radius) - point(2.0) * eps,
    )
}

/// The team obligations.
pub fn team_obligations(team: &TeamBox, model: &Model) -> Vec<Obligation> {
    let (k_p, k_s) = multiples(team.variant);
    let (r, big_r) = (point(team.safety_radius), point(team.sensing_radius));
    let eps = point(team.epsilon);
    let mut out = Vec::new();

    // Restated here, not taken from the rule under test: (1 + κ)(r + k_p ε) + 2ε.
    let grow = point(1.0) + point(LEAST_BAND);
    let least = (r + point(k_p) * eps) * grow + point(2.0) * eps;
    let margin = (big_r - least).inf();
    out.push(Obligation {
        name: "sensing-radius",
        reference: "Props. 3-4",
        statement: format!(
            "R > r + {k_s}ε plus the barrier's least band κ r_p (κ = 2⁻¹⁰), i.e. R > (1 + κ)(r \
             + {k_p}ε) + 2ε, with ε = {:e} m, the largest certified tracking bound (value: the \
             least R, m)",
            team.epsilon
        ),
        domain: Vec::new(),
        value: Some(least.sup()),
        status: if margin > 0.0 {
            Status::scalar_certified(margin, Vec::new())
        } else if big_r.sup() <= least.inf() {
            Status::Violated {
                witness: Vec::new(),
                reason: format!(
                    "R = {} m does not exceed (1 + κ)(r + {k_p}ε) + 2ε ≥ {:e} m (r + {k_s}ε and \
                     the barrier's least band): raise `sensing_radius`",
                    team.sensing_radius,
                    least.inf()
                ),
            }
        } else {
            Status::Inconclusive {
                undecided: 1,
                fraction: 1.0,
                reason: "R and r + kε agree within rounding".into(),
            }
        },
    });

    // The design crate's rule, fed its own ε, against the paper's statement.
    let d_eps = point(team.design_epsilon);
    let rule = (model.radii)(
        team.safety_radius,
        Some(team.sensing_radius),
        team.variant,
        team.design_epsilon,
    );
    let r_p = r + point(k_p) * d_eps;
    let checks = [
        (
            "r_p",
            rule.virtual_safety >= r_p.sup(),
            rule.virtual_safety,
            r_p.sup(),
            "at least",
        ),
        (
            "the least R",
            rule.least_sensing >= ((r + point(k_p) * d_eps) * grow + point(2.0) * d_eps).sup(),
            rule.least_sensing,
            ((r + point(k_p) * d_eps) * grow + point(2.0) * d_eps).sup(),
            "at least",
        ),
        (
            "Prop. 4's start spacing",
            rule.initial_spacing >= (r_p + point(2.0) * d_eps).sup(),
            rule.initial_spacing,
            (r_p + point(2.0) * d_eps).sup(),
            "at least",
        ),
        (
            "R_p",
            rule.virtual_sensing
                .is_some_and(|v| v <= (big_r - point(2.0) * d_eps).inf()),
            rule.virtual_sensing.unwrap_or(f64::NAN),
            (big_r - point(2.0) * d_eps).inf(),
            "at most",
        ),
    ];
    let status = checks
        .iter()
        .find(|c| !c.1)
        .map(|(what, _, got, want, dir)| Status::Violated {
            witness: vec![team.design_epsilon],
            reason: format!(
                "the radii rule gives {what} = {got:e} m, which must be {dir} {want:e} m \
                 (with ε = {:e} m)",
                team.design_epsilon
            ),
        })
        .unwrap_or_else(|| Status::scalar_certified(0.0, vec![team.design_epsilon]));
    out.push(Obligation {
        name: "radii-rule",
        reference: "Sec. IV, Prop. 4",
        statement: format!(
            "the design crate's radii rule is the paper's with the least band: r_p ≥ r + \
             {k_p}ε, least R ≥ (1 + κ)(r + {k_p}ε) + 2ε, start spacing ≥ r_p + 2ε, R_p ≤ R − 2ε \
             (each rounded the safe way)"
        ),
        domain: vec![Coordinate::new("ε", "m", point(team.design_epsilon))],
        value: None,
        status,
    });

    let (r_p, big_rp) = virtual_radii(team, team.epsilon);
    let gap = (big_rp - r_p * grow).inf();
    out.push(Obligation {
        name: "virtual-radii",
        reference: "Sec. IV",
        statement: format!(
            "R_p = R − 2ε exceeds r_p = r + {k_p}ε by at least the least band κ r_p (κ = 2⁻¹⁰), \
             so the barrier has room the planner resolves (margin: R_p − (1 + κ) r_p, m)"
        ),
        domain: Vec::new(),
        value: None,
        status: if gap > 0.0 {
            Status::scalar_certified(gap, Vec::new())
        } else {
            Status::Violated {
                witness: Vec::new(),
                reason: format!(
                    "R_p − r_p ≤ {:e} m, below the least band κ r_p ≥ {:e} m: raise \
                     `sensing_radius`",
                    (big_rp - r_p).sup(),
                    (r_p * point(LEAST_BAND)).inf()
                ),
            }
        },
    });
    out
}
