//! The planner's obligations: the barrier (2) and its gradient (3), the planner
//! speed of (7), the deadlock perturbation, and Prop. 4's Lyapunov argument for a
//! pair of virtual agents.

use inari::Interval;
use tether_design::enclosure::{between, point};

use crate::bnb::{Enclosure, Goal, Objective, decide};
use crate::model::Model;
use crate::obligation::{Coordinate, Obligation, Status};

/// The planner of one class inside the team's virtual radii.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerBox {
    /// r_p, m.
    pub virtual_safety: f64,
    /// R_p, m.
    pub virtual_sensing: f64,
    /// ρ, m/s (a range allowed).
    pub planner_speed: Interval,
    /// σ, m.
    pub sigma: f64,
    /// γ, m.
    pub gamma: f64,
    /// The dimension n (2 or 3).
    pub dimension: usize,
    /// The half-width L of the box of goal offsets `p_i − q_i^d ∈ [−L, L]^n` of
    /// the Lyapunov obligation, m.
    pub goal_offset: f64,
}

/// A violated status if any, else an inconclusive one, else certified (margin 0:
/// the parts bound different quantities, so their margins do not compare).
fn worst(statuses: Vec<Status>) -> Status {
    if let Some(s) = statuses
        .iter()
        .find(|s| matches!(s, Status::Violated { .. }))
        .or_else(|| statuses.iter().find(|s| !s.is_certified()))
    {
        return s.clone();
    }
    let cells = statuses
        .iter()
        .map(|s| match s {
            Status::Certified { cells, .. } => *cells,
            _ => 0,
        })
        .sum();
    Status::Certified {
        margin: 0.0,
        at: Vec::new(),
        cells,
    }
}

/// The planner obligations.
pub fn planner_obligations(planner: &PlannerBox, model: &Model, budget: u64) -> Vec<Obligation> {
    let (rp, big_rp) = (planner.virtual_safety, planner.virtual_sensing);
    // The squared radii as the planner computes them (`r_p.powi(2)`, one
    // rounding): the barrier the sim runs, whose zero set starts exactly at b².
    let a2 = point(rp.powi(2));
    let b2 = point(big_rp.powi(2));
    let barrier = model.barrier;
    let mut out = Vec::new();

    // (2): zero outside R_p.
    let domain = vec![Coordinate::new(
        "s = ‖x − y‖²",
        "m²",
        between(b2.sup(), f64::INFINITY),
    )];
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let f = Enclosure(|x: &[Interval]| barrier(x[0], a2, b2));
    out.push(Obligation {
        name: "barrier-vanishes",
        reference: "(2)",
        statement: "A(x, y, r_p, R_p) = 0 for ‖x − y‖ ≥ R_p (bounded: A, which is a square)".into(),
        domain,
        value: None,
        status: Status::from_outcome(decide(&f, &x, Goal::NonPositive, budget), "A"),
    });

    // (2): positive inside, growing towards r_p, without bound.
    let inner = between(a2.sup(), b2.inf().next_down());
    let positive = decide(
        &Enclosure(|x: &[Interval]| -barrier(x[0], a2, b2)),
        &[inner],
        Goal::Negative,
        budget,
    );
    // Radial gradient at offset (t, 0, ...): ≤ 0 means A grows towards r_p.
    let n = planner.dimension;
    let gradient = model.pair_gradient;
    let radial = Enclosure(|x: &[Interval]| {
        let mut p = vec![point(0.0); n];
        p[0] = x[0];
        gradient(&p, &vec![point(0.0); n], a2, b2)[0]
    });
    let growing = decide(&radial, &[between(rp, big_rp)], Goal::NonPositive, budget);
    // Unbounded: A ≥ 10¹² within κ of r_p², κ = (R_p² − r_p²)·10⁻⁷.
    let kappa = ((b2 - a2) * point(1e-7)).inf();
    let near = between(a2.sup(), (a2 + point(kappa)).inf().max(a2.sup()));
    let unbounded = decide(
        &Enclosure(|x: &[Interval]| point(1e12) - barrier(x[0], a2, b2)),
        &[near],
        Goal::NonPositive,
        budget,
    );
    out.push(Obligation {
        name: "barrier-grows",
        reference: "(2)",
        statement: "for r_p < ‖x − y‖ < R_p: A > 0; its gradient points towards the \
                    neighbour (∂A/∂x · (x − y) ≤ 0, so A grows towards r_p); and A ≥ 10¹² \
                    within 10⁻⁷ (R_p² − r_p²) of r_p² (it is unbounded there)"
            .into(),
        domain: vec![Coordinate::new("‖x − y‖", "m", between(rp, big_rp))],
        value: None,
        status: worst(vec![
            Status::from_outcome(positive, "−A"),
            Status::from_outcome(growing, "the radial gradient"),
            Status::from_outcome(unbounded, "10¹² − A"),
        ]),
    });

    out.push(antisymmetry(planner, model, a2, b2, budget));
    out.push(planner_speed(planner, budget));
    out.push(perpendicular(planner, model));
    out.push(lyapunov(planner, model, a2, b2, budget));
    out
}

/// The band next to r_p that the antisymmetry obligation leaves out, relative to
/// r_p, in 2-D and 3-D: at ‖x − y‖ = r_p the barrier has a pole and no enclosure
/// is bounded, and the cells that cover a sphere grow like 1/band^(n−1).
pub const POLE_BAND: [f64; 2] = [1e-2, 1e-1];

/// (3): `∂A/∂x (x, y) = −∂A/∂x (y, x)`, the pair's terms cancel in V̇_C.
///
/// Decided over pairs `(x, 0)` with `r_p(1 + κ) ≤ ‖x‖`, `x ∈ [−R_p, R_p]^n` (κ
/// from [`POLE_BAND`]; the barrier and its gradient depend on the pair only through
/// the offset in every formula the paper gives, and the sim's too), cell by cell:
/// a cell passes when the enclosure of the gradient with the pair swapped is
/// exactly the negation of the enclosure unswapped (interval negation is exact).
/// A gradient computed from the offset alone passes wherever its enclosure is
/// bounded, for the swapped pair's offset is the exact negation of the offset and
/// every later step is odd; this is also why the float planner's terms cancel bit
/// for bit. Cells that touch the pole (‖x‖ ≤ r_p) are split until they leave
/// it or fall inside the band; a cell that fails is split and its centre checked:
/// if there the sum's enclosure excludes zero, that is a witness.
fn antisymmetry(
    planner: &PlannerBox,
    model: &Model,
    a2: Interval,
    b2: Interval,
    budget: u64,
) -> Obligation {
    let n = planner.dimension;
    let big = planner.virtual_sensing;
    let band = POLE_BAND[usize::from(n == 3)];
    let band2 = (point(planner.virtual_safety) * point(1.0 + band))
        .sqr()
        .inf();
    let domain: Vec<Coordinate> = (0..n)
        .map(|k| {
            Coordinate::new(
                ["x₁ − y₁", "x₂ − y₂", "x₃ − y₃"][k],
                "m",
                between(-big, big),
            )
        })
        .collect();
    let g = model.pair_gradient;
    let origin = vec![point(0.0); n];
    let bounded = |v: &[Interval]| v.iter().all(|c| c.inf().is_finite() && c.sup().is_finite());
    let root: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let mut stack = vec![root];
    let mut cells = 0u64;
    let status = loop {
        let Some(cell) = stack.pop() else {
            break Status::Certified {
                margin: 0.0,
                at: Vec::new(),
                cells,
            };
        };
        cells += 1;
        let s = cell.iter().fold(point(0.0), |acc, c| acc + c.sqr());
        if s.sup() < band2 {
            continue; // inside the band: outside the statement
        }
        let forward = g(&cell, &origin, a2, b2);
        let back = g(&origin, &cell, a2, b2);
        let odd = bounded(&forward)
            && forward
                .iter()
                .zip(&back)
                .all(|(f, b)| f.inf() == -b.sup() && f.sup() == -b.inf());
        if odd {
            continue;
        }
        let mid: Vec<f64> = cell.iter().map(|c| c.mid()).collect();
        let at: Vec<Interval> = mid.iter().map(|&m| point(m)).collect();
        let s_mid = at.iter().fold(point(0.0), |acc, c| acc + c.sqr());
        if s_mid.inf() >= band2 {
            let sum: Vec<Interval> = g(&at, &origin, a2, b2)
                .iter()
                .zip(g(&origin, &at, a2, b2))
                .map(|(f, b)| *f + b)
                .collect();
            if let Some(k) = sum.iter().position(|x| !x.contains(0.0)) {
                break Status::Violated {
                    witness: mid,
                    reason: format!(
                        "∂A/∂x(x, y) + ∂A/∂x(y, x) has component {k} in [{:e}, {:e}], not 0 \
                         (y = 0, x − y at the witness)",
                        sum[k].inf(),
                        sum[k].sup()
                    ),
                };
            }
        }
        if cells >= budget {
            break Status::Inconclusive {
                undecided: stack.len() as u64 + 1,
                fraction: 1.0,
                reason: format!(
                    "undecided after {cells} cells: raise the budget \
                     (`tether verify certificate --budget`)"
                ),
            };
        }
        let i = (0..cell.len())
            .max_by(|&a, &b| cell[a].wid().total_cmp(&cell[b].wid()))
            .expect("non-empty");
        let m = cell[i].mid();
        let (mut lo, mut hi) = (cell.clone(), cell);
        lo[i] = between(lo[i].inf(), m);
        hi[i] = between(m, hi[i].sup());
        stack.push(lo);
        stack.push(hi);
    };
    Obligation {
        name: "gradient-antisymmetric",
        reference: "(3)",
        statement: format!(
            "∂A(x, y)/∂x = −∂A(y, x)/∂y for every offset r_p(1 + {band}) ≤ ‖x − y‖: \
             the planner's pair terms cancel (decided as exact oddness of the interval \
             gradient under swapping the pair, cell by cell)"
        ),
        domain,
        value: None,
        status,
    }
}

/// (7): `‖w − q̇^d‖ = ρ t/(t + σ) ≤ ρ` for every `t = ‖g − η‖ ≥ 0`.
fn planner_speed(planner: &PlannerBox, budget: u64) -> Obligation {
    let sigma = point(planner.sigma);
    let domain = vec![
        Coordinate::new("‖g − η‖", "m", between(0.0, f64::INFINITY)),
        Coordinate::new("ρ", "m/s", planner.planner_speed),
    ];
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let f = Enclosure(|x: &[Interval]| {
        // ρ (t/(t+σ) − 1), with t/(t+σ) = 1/(1 + σ/t) increasing in t: enclosed
        // from the cell's ends (0 at t = 0, at most 1 on unbounded cells).
        let at = |t: f64| {
            if t.is_infinite() {
                point(1.0)
            } else if t > 0.0 {
                point(1.0) / (point(1.0) + sigma / point(t))
            } else {
                point(0.0)
            }
        };
        let ratio = between(at(x[0].inf()).inf(), at(x[0].sup()).sup());
        x[1] * (ratio - point(1.0))
    });
    out_of(
        "planner-speed",
        "(7)",
        "‖w − q̇^d‖ = ρ‖g − η‖/(‖g − η‖ + σ) ≤ ρ, strictly for exact reals since σ > 0: \
         the virtual agent's speed is at most ω = v^d + ρ (bounded: ‖w − q̇^d‖ − ρ, m/s)",
        domain,
        decide(&f, &x, Goal::NonPositive, budget),
        "‖w − q̇^d‖ − ρ",
    )
}

fn out_of(
    name: &'static str,
    reference: &'static str,
    statement: &str,
    domain: Vec<Coordinate>,
    outcome: crate::bnb::Outcome,
    what: &str,
) -> Obligation {
    Obligation {
        name,
        reference,
        statement: statement.into(),
        domain,
        value: None,
        status: Status::from_outcome(outcome, what),
    }
}

/// `η · g = 0`: the deadlock rule's matrix `J_l` (`v = J_l g`) is skew for every
/// dimension and choice of `l`, so `g · J_l g = 0` exactly.
fn perpendicular(planner: &PlannerBox, model: &Model) -> Obligation {
    let n = planner.dimension;
    let mut status = Status::scalar_certified(0.0, Vec::new());
    'rules: for l in 0..n {
        let j = (model.perturbation)(n, l);
        for r in 0..n {
            for c in r..n {
                let sym = j[r * n + c] + j[c * n + r];
                if sym != 0.0
                    || (j[r * n + c] != 0.0 && j[r * n + c] != 1.0 && j[r * n + c] != -1.0)
                {
                    // g = e_r + e_c (or e_r) gives g · J g = (J + Jᵀ)_rc (or J_rr).
                    let mut witness = vec![0.0; n];
                    witness[r] = 1.0;
                    witness[c] = 1.0;
                    let gjg: f64 = (0..n)
                        .flat_map(|a| (0..n).map(move |b| (a, b)))
                        .map(|(a, b)| witness[a] * j[a * n + b] * witness[b])
                        .sum();
                    if gjg != 0.0 {
                        status = Status::Violated {
                            witness,
                            reason: format!(
                                "with l = {l}, g · J g = {gjg} ≠ 0: η is not perpendicular to g"
                            ),
                        };
                        break 'rules;
                    }
                }
            }
        }
    }
    Obligation {
        name: "perturbation-perpendicular",
        reference: "(7)",
        statement: format!(
            "η · g = 0: the deadlock rule v = J_l g has J_l + J_lᵀ = 0 for every first \
             non-zero axis l in {n} dimensions, so g · v = 0 exactly and η = γ v/‖v‖ \
             only turns the descent"
        ),
        domain: Vec::new(),
        value: None,
        status,
    }
}

/// Prop. 4 for a pair with paused desired trajectories: `V̇_C = Σ_i g_i · w_i ≤ 0`.
struct Lyapunov<'a> {
    planner: &'a PlannerBox,
    model: &'a Model,
    a2: Interval,
    b2: Interval,
}

impl Objective for Lyapunov<'_> {
    /// Coordinates: `t = ‖p_1 − p_2‖` (the pair's offset turned onto the first
    /// axis: V_C is invariant under rotating the whole configuration), then the
    /// goal offsets `e_i = p_i − q_i^d`, n each.
    fn enclose(&self, x: &[Interval]) -> Interval {
        let n = self.planner.dimension;
        let zero = point(0.0);
        let mut p1 = vec![zero; n];
        p1[0] = x[0];
        let p2 = vec![zero; n];
        let (e1, e2) = x[1..].split_at(n);
        let rho = self.planner.planner_speed;
        let (sigma, gamma) = (point(self.planner.sigma), point(self.planner.gamma));
        let g = self.model.pair_gradient;
        let mut total = zero;
        for (pi, pj, e) in [(&p1, &p2, e1), (&p2, &p1, e2)] {
            let grad: Vec<Interval> = g(pi, pj, self.a2, self.b2)
                .iter()
                .zip(e)
                .map(|(b, e)| *b + *e)
                .collect();
            let norm2 = grad.iter().fold(zero, |acc, c| acc + c.sqr());
            // The first non-zero axis is undecided on a cell: take every l.
            let mut numer = Interval::EMPTY;
            let mut denom = Interval::EMPTY;
            for l in 0..n {
                let j = (self.model.perturbation)(n, l);
                // g · J g through the symmetric part (exactly zero for a skew J).
                let mut gjg = zero;
                for r in 0..n {
                    gjg += point(j[r * n + r]) * grad[r].sqr();
                    for c in r + 1..n {
                        gjg += point(j[r * n + c] + j[c * n + r]) * grad[r] * grad[c];
                    }
                }
                let v: Vec<Interval> = (0..n)
                    .map(|r| (0..n).fold(zero, |acc, c| acc + point(j[r * n + c]) * grad[c]))
                    .collect();
                let vnorm = v.iter().fold(zero, |acc, c| acc + c.sqr()).sqrt();
                // g·η = γ g·v/‖v‖; η may also be off (no neighbour, or at the goal).
                let g_eta = (gamma * gjg / vnorm).convex_hull(zero);
                numer = numer.convex_hull(norm2 - g_eta);
                // ‖g − η‖ ≤ ‖g‖ + γ.
                denom = denom.convex_hull(between(0.0, (norm2.sqrt() + gamma).sup()) + sigma);
            }
            total -= rho * numer / denom;
        }
        total
    }
}

fn lyapunov(
    planner: &PlannerBox,
    model: &Model,
    a2: Interval,
    b2: Interval,
    budget: u64,
) -> Obligation {
    let n = planner.dimension;
    let big_l = planner.goal_offset;
    let mut domain = vec![Coordinate::new(
        "‖p₁ − p₂‖",
        "m",
        between(planner.virtual_safety.next_up(), planner.virtual_sensing),
    )];
    for names in [["e₁₁", "e₁₂", "e₁₃"], ["e₂₁", "e₂₂", "e₂₃"]] {
        for name in names.iter().take(n) {
            domain.push(Coordinate::new(name, "m", between(-big_l, big_l)));
        }
    }
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let f = Lyapunov {
        planner,
        model,
        a2,
        b2,
    };
    out_of(
        "lyapunov-decrease",
        "Prop. 4",
        "with q̇^d = 0, V̇_C = Σ_i g_i · w_i = −ρ Σ_i (‖g_i‖² − g_i · η_i)/(‖g_i − η_i‖ + σ) \
         ≤ 0 for every pair r_p < ‖p₁ − p₂‖ ≤ R_p and goal offsets in the box, η included \
         (bounded: V̇_C, m²/s)",
        domain,
        decide(&f, &x, Goal::NonPositive, budget),
        "V̇_C",
    )
}
