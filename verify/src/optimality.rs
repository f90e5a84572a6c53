//! A rigorous lower bound on the least ε that (9)-(10) allow for a class, by
//! interval branch-and-bound over the gains, so that a certificate can say how
//! close its gains' ε is to the best Prop. 3 allows.
//!
//! # The reduction to (α, λ)
//!
//! For fixed (α, λ), ψ is affine in β, `ψ = ψ₀ + β s` with
//! `ψ₀ = Δ + αω/D + α v̄ E/D` and slope `s = (v̄+ω)(1 − λE/D)/α`, while the
//! transient bound does not depend on β. (9) allows exactly `β < β* =
//! ((μ−Δ)/2 − ψ₀)/s`, and `ψ/β = ψ₀/β + s` decreases in β, so the least ε at
//! (α, λ) is the limit `max{(μ−Δ)/(2β*), (v̄+ω)λ/α}`. A cell of (α, λ) is
//! pruned when `ψ₀ ≥ (μ−Δ)/2` on all of it (no β works) or when its lower bound
//! reaches the upper bound (the given gains' certified ε).
//!
//! # The domain
//!
//! (9) needs `αω/D < (μ−Δ)/2` with `D < 1`, so `α < (μ−Δ)/(2ω)`; and
//! `ε ≥ ωλ/α` bounds λ by `ε_U α/ω`. Both ends are rounded outward; α and λ start
//! at 0, where cells are pruned by (9) as they shrink.
//!
//! Every enclosure uses monotone pieces: `E` and `E/D = 1/(e^λ − 1)` decrease in
//! λ, `K = 1 − λE/D` increases.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use inari::Interval;
use serde::Serialize;
use tether_design::enclosure::{between, exp_neg, point};
use tether_design::{Gains, VehicleClass, analyse};

use crate::bnb::Keyed;

/// How close a design's ε is to the least Prop. 3 allows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Optimality {
    /// The gains' certified ε (the upper bound), m.
    pub epsilon: f64,
    /// A proven lower bound on the least ε over every (α, β, λ) satisfying (9), m.
    pub lower_bound: f64,
    /// `(ε − lower bound)/ε`: ε is within this fraction of the best.
    pub gap: f64,
    /// Cells examined.
    pub cells: u64,
}

/// The relative gap the search stops at.
pub const TARGET_GAP: f64 = 1e-5;

struct Problem {
    c_v: Interval,
    delta: Interval,
    omega: Interval,
    limit: Interval,
}

impl Problem {
    /// `K(λ) = 1 − λ/(e^λ − 1)` at a point, enclosed (0 at λ = 0).
    fn k_at(lambda: f64) -> Interval {
        if lambda <= 0.0 {
            return point(0.0);
        }
        let e = exp_neg(lambda);
        point(1.0) - point(lambda) * e / (point(1.0) - e)
    }

    /// A lower bound of the least ε over the cell, or +∞ when no β satisfies (9)
    /// anywhere in it.
    fn lower(&self, alpha: Interval, lambda: Interval) -> f64 {
        let (l1, l2) = (lambda.inf(), lambda.sup());
        let e = between(exp_neg(l2).inf(), exp_neg(l1).sup());
        let d = point(1.0) - e;
        // E/D = 1/(e^λ − 1), decreasing: from the ends.
        let ed_at = |l: f64| {
            if l <= 0.0 {
                Interval::try_from((0.0, f64::INFINITY)).expect("valid")
            } else {
                let e = exp_neg(l);
                e / (point(1.0) - e)
            }
        };
        let ed = between(ed_at(l2).inf(), ed_at(l1).sup());
        let psi0 = self.delta + alpha * self.omega / d + self.c_v * ed;
        let room = self.limit.sup() - psi0.inf();
        if room.is_nan() || room <= 0.0 {
            return f64::INFINITY;
        }
        let k = between(Self::k_at(l1).inf().max(0.0), Self::k_at(l2).sup().max(0.0));
        let v = self.c_v / alpha;
        let slope = (v + self.omega) * k / alpha;
        // β* ≤ room / slope.inf; ψ/β ≥ (μ−Δ)/2 / β*.
        let beta_star = (point(room) / point(slope.inf())).sup();
        let ultimate = if beta_star.is_finite() && beta_star > 0.0 {
            (self.limit / point(beta_star)).inf()
        } else {
            0.0
        };
        let transient = ((v + self.omega) * lambda / alpha).inf();
        let lower = ultimate.max(transient);
        if lower.is_nan() { 0.0 } else { lower }
    }
}

/// The optimality of `gains` for `class`: their certified ε against a proven lower
/// bound on the least ε, searched within `budget` cells. `None` when the gains do
/// not certify (9).
pub fn optimality(class: &VehicleClass, gains: &Gains, budget: u64) -> Option<Optimality> {
    let a = analyse(class, *gains);
    if !a.verdict.is_certified() {
        return None;
    }
    let upper = a.epsilon;
    let p = class.params();
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let problem = Problem {
        c_v: (mu + delta) / point(2.0),
        delta,
        omega: point(p.desired_speed_bound) + point(p.planner_speed),
        limit: (mu - delta) / point(2.0),
    };
    let alpha_hi = (problem.limit / problem.omega).sup();
    let lambda_hi = (point(upper) * point(alpha_hi) / problem.omega).sup();
    let mut heap = BinaryHeap::new();
    let root = (between(0.0, alpha_hi), between(0.0, lambda_hi));
    heap.push(Reverse(Keyed {
        key: problem.lower(root.0, root.1),
        item: root,
    }));
    let mut cells = 0u64;
    let lower_bound = loop {
        let Some(Reverse(Keyed {
            key: lower,
            item: (cell_alpha, cell_lambda),
        })) = heap.pop()
        else {
            // Every cell pruned: nothing beats the upper bound.
            break upper;
        };
        cells += 1;
        if lower >= upper || lower * (1.0 + TARGET_GAP) >= upper || cells >= budget {
            break lower.min(upper);
        }
        // Split the wider side, relative to the domain.
        let split_alpha = cell_alpha.wid() / alpha_hi >= cell_lambda.wid() / lambda_hi;
        let halves = if split_alpha {
            let m = cell_alpha.mid();
            [
                (between(cell_alpha.inf(), m), cell_lambda),
                (between(m, cell_alpha.sup()), cell_lambda),
            ]
        } else {
            let m = cell_lambda.mid();
            [
                (cell_alpha, between(cell_lambda.inf(), m)),
                (cell_alpha, between(m, cell_lambda.sup())),
            ]
        };
        for (alpha, lambda) in halves {
            let lower = problem.lower(alpha, lambda);
            if lower < upper {
                heap.push(Reverse(Keyed {
                    key: lower,
                    item: (alpha, lambda),
                }));
            }
        }
    };
    Some(Optimality {
        epsilon: upper,
        lower_bound,
        gap: ((upper - lower_bound) / upper).max(0.0),
        cells,
    })
}
