//! The invariant-set certificate as an obligation: the quadratic set of
//! [`tether_design::invariant_set`] (its statement, why it is sound, its search and
//! its interval decision are there, in the design crate, so that the class
//! decision can count it), decided for a class's loop and reported with its
//! witness or its margin.

use tether_design::bnb::Outcome;
use tether_design::enclosure::point;
pub use tether_design::invariant_set::{QuadraticSet, TrackerLoop, search_set, worst_rate};
use tether_design::invariant_set::{SetDecision, boundary_domain};

use crate::obligation::{Coordinate, Obligation, Status};

/// A [`SetDecision`] as an obligation's status: the design crate's reason (its
/// verdict's), with the witness, or the branch-and-bound's margin.
fn status(decision: SetDecision, s: Option<&QuadraticSet>, initial_speed: f64) -> Status {
    let reason = || {
        decision
            .verdict(initial_speed)
            .reason()
            .unwrap_or_default()
            .to_owned()
    };
    match &decision {
        SetDecision::NotDefinite => {
            let s = s.expect("a set was decided");
            Status::Violated {
                witness: vec![s.p1, s.p2, s.p3, s.level],
                reason: reason(),
            }
        }
        SetDecision::StartOutside(..) => Status::Violated {
            witness: vec![0.0, initial_speed],
            reason: reason(),
        },
        SetDecision::Decided(Outcome::Violated { witness, .. }) => Status::Violated {
            witness: witness.clone(),
            reason: reason(),
        },
        SetDecision::NotFound => Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: reason(),
        },
        SetDecision::Decided(outcome) => {
            Status::from_outcome(outcome.clone(), "the worst-case V̇/2 on ∂S_c")
        }
    }
}

/// The verdict on `S_c` for loop `l` from ‖v(0)‖ ≤ `initial_speed`, within
/// `budget` cells ([`tether_design::invariant_set::decide_set`]), as a status.
pub fn decide_set(l: &TrackerLoop, s: &QuadraticSet, initial_speed: f64, budget: u64) -> Status {
    let decision = tether_design::invariant_set::decide_set(l, s, initial_speed, budget);
    status(decision, Some(s), initial_speed)
}

/// A set found and decided ([`tether_design::invariant_set::certify_set`]), with
/// its status.
pub fn certify_set(
    l: &TrackerLoop,
    initial_speed: f64,
    budget: u64,
) -> (Option<QuadraticSet>, Status) {
    let (set, decision) = tether_design::invariant_set::certify_set(l, initial_speed, budget);
    let status = status(decision, set.as_ref(), initial_speed);
    (set, status)
}

/// The invariant-set obligation for loop `l` from ‖v(0)‖ ≤ `initial_speed`
/// (value: ε_inv, m).
///
/// With a control period (`held`, s) the loop is the continuous one with the
/// hold's excess δ_h counted in `l`'s Δ; δ_h is derived for ‖q̇‖ ≤ v̄
/// ([`tether_design::hold_excess`]), so the obligation then needs Prop. 1 at that
/// Δ ([`TrackerLoop::speed_cap`]) and is inconclusive without it.
pub fn invariant_obligation(
    l: &TrackerLoop,
    initial_speed: f64,
    held: Option<f64>,
    budget: u64,
) -> Obligation {
    let (set, status) = match held {
        Some(h) if l.speed_cap(initial_speed).is_none() => (
            None,
            Status::Inconclusive {
                undecided: 1,
                fraction: 1.0,
                reason: format!(
                    "held every {h} s: the hold's excess δ_h is derived for ‖q̇‖ ≤ v̄, which \
                     Prop. 1 gives only when β ε̄ ≤ α v̄ − (Δ + δ_h) = {} m/s², and here β ε̄ \
                     = {} m/s² (design the gains and levels for Δ + δ_h)",
                    tether_design::Shown(
                        (point(l.alpha) * point(l.speed_bound) - point(l.disturbance_bound)).inf()
                    ),
                    tether_design::Shown((point(l.beta) * point(l.error_saturation)).sup()),
                ),
            },
        ),
        _ => certify_set(l, initial_speed, budget),
    };
    let statement = match &set {
        Some(s) => format!(
            "S_c = {{{p1}‖e‖² + 2·{p2} e·v + {p3}‖v‖² ≤ {c}}} holds the start (‖v(0)‖ ≤ \
             {initial_speed} m/s) and the worst case over ‖w‖ ≤ ω = {w} m/s, ‖d‖ ≤ Δ = {d} \
             m/s² of V̇ is negative on ∂S_c: the saturated loop (8) never leaves S_c, so \
             ‖q − p‖ ≤ sqrt(c (P⁻¹)₁₁) (value: ε_inv, m)",
            p1 = s.p1,
            p2 = s.p2,
            p3 = s.p3,
            c = s.level,
            w = l.agent_speed,
            d = l.disturbance_bound,
        ),
        None => format!(
            "a quadratic S_c holding the start (‖v(0)‖ ≤ {initial_speed} m/s) whose boundary \
             the saturated loop (8) crosses inward for every ‖w‖ ≤ {} m/s, ‖d‖ ≤ {} m/s² \
             (value: ε_inv, m)",
            l.agent_speed, l.disturbance_bound
        ),
    };
    let domain = match &set {
        Some(s) => {
            let [e, v] = boundary_domain(s, l.speed_cap(initial_speed));
            vec![
                Coordinate::new("‖e‖", "m", e),
                Coordinate::new("e·v/‖e‖", "m/s", v),
            ]
        }
        None => Vec::new(),
    };
    Obligation {
        name: "invariant-set",
        reference: "(8), PEAK.md",
        statement,
        domain,
        value: match (&set, &status) {
            (Some(s), Status::Certified { .. }) => Some(s.error_bound().sup()),
            _ => None,
        },
        status,
    }
}
