//! A certificate of the tracker (8) where its linear regime does not reach: a
//! sublevel set of a quadratic that the saturated loop cannot leave.
//!
//! # The statement
//!
//! Per vehicle, with e = p − q and v = q̇, (1) and (8) give
//! `ė = w − v`, `v̇ = −α sat_v̄(v) + β sat_ε̄(e) + d`, ‖w‖ ≤ ω = v^d + ρ, ‖d‖ ≤ Δ.
//! Take a rotation-invariant quadratic `V(e, v) = p₁‖e‖² + 2p₂ e·v + p₃‖v‖²` with
//! P = [[p₁, p₂], [p₂, p₃]] ≻ 0 and `S_c = {V ≤ c}`. With `a = p₁e + p₂v` and
//! `b = p₂e + p₃v` (so ∇V = 2(a, b)), for every admissible input
//!
//! `V̇ ≤ B(e, v) := 2[−a·v − α s_v (b·v) + β s_e (b·e) + ω‖a‖ + Δ‖b‖]`,
//!
//! with `s_v = min(1, v̄/‖v‖)`, `s_e = min(1, ε̄/‖e‖)` (sat is a scalar multiple of
//! its argument), and the bound is the supremum over the inputs (w along a, d
//! along b). **If B < 0 on ∂S_c and the start lies in S_c (p₃v₀² ≤ c), then
//! ‖q − p‖ = ‖e(t)‖ ≤ ε_inv := sqrt(c (P⁻¹)₁₁) = sqrt(c p₃/(p₁p₃ − p₂²)) for all
//! t ≥ 0**, whatever the inputs (exogenous or feedback, only their bounds are used).
//!
//! Where Prop. 1's condition `β ε̄ ≤ α v̄ − Δ` is proven for the controller's
//! levels and v₀ ≤ v̄ ([`TrackerLoop::speed_cap`]), ‖v(t)‖ ≤ v̄ for all t, so only
//! `∂S_c ∩ {‖v‖ ≤ v̄}` can be reached and is decided (there s_v = 1): the set is
//! `S_c ∩ {‖v‖ ≤ v̄}`, not an ellipse. At the paper's Sec. VI gains this cap is what
//! makes a set exist: without it the float search finds none (at large ‖v‖ the
//! saturated damping α v̄ loses to the cross term).
//!
//! # Why it is sound
//!
//! - The field is globally Lipschitz in (e, v) (both saturations are 1-Lipschitz),
//!   so for measurable bounded inputs the Carathéodory solution exists for all t,
//!   is unique and absolutely continuous; no Filippov convexification is needed,
//!   because the field is continuous in the state (the kinks of sat are kinks, not
//!   jumps). V is C¹, so t ↦ V(x(t)) is absolutely continuous with
//!   d/dt V = ∇V·ẋ ≤ B(x(t)) for almost every t.
//! - B is continuous and ∂S_c (or its part with ‖v‖ ≤ v̄, under the cap) is
//!   compact, so B < 0 there gives B < 0 on a neighbourhood of it. If V(x(t₁)) > c, let t₀ be the last time before t₁ with
//!   V = c; just after t₀ the trajectory is in that neighbourhood, V decreases,
//!   and V > c there is impossible.
//! - max{‖e‖ : V ≤ c} = sqrt(c (P⁻¹)₁₁) per axis, and P ⊗ I makes it the norm
//!   bound in any dimension.
//! - B depends on (‖e‖, ‖v‖, e·v) only, and every such triple with
//!   |e·v| ≤ ‖e‖‖v‖ is realised in any dimension n ≥ 2 (for n = 1 a subset), so
//!   one decision covers n = 2 and n = 3.
//!
//! # The decision
//!
//! Up to rotation, e = (e₁, 0, ..), v = (v₁, v₂, 0, ..) with e₁ ≥ 0 (the
//! reflection (e, v) → (−e, −v) leaves B unchanged, so e₁ ≥ 0 covers e₁ ≤ 0) and
//! v₂ ≥ 0. On ∂S_c, `v₂² = (c − Q(e₁, v₁))/p₃` with
//! `Q = p₁e₁² + 2p₂e₁v₁ + p₃v₁²`, so ∂S_c is covered by the box of (e₁, v₁) that
//! holds the ellipse Q ≤ c, and B is a function of (e₁, v₁) through
//! ‖e‖ = e₁, e·v = e₁v₁ and ‖v‖² = v₁² + v₂² — no square root of v₂² is taken, so
//! the rim (v₂ = 0) is not ill-conditioned. Cells wholly outside the ellipse hold
//! no boundary point and are dismissed; the rest are decided by the shared
//! branch-and-bound ([`crate::bnb`]) with outward rounding.
//!
//! # The search
//!
//! (P, c) come from a float search (p₃ = 1; a grid and Nelder–Mead over
//! ln p₁ and the correlation p₂/sqrt(p₁p₃), each point scored by the least ε_inv
//! whose boundary passes a sampled float check), then the interval decision at a
//! slightly larger level. A search result is never certified until that decision
//! says so.

use inari::Interval;
use serde::Serialize;

use crate::analysis::Verdict;
use crate::bnb::{Goal, Objective, Outcome, decide};
use crate::enclosure::{between, point};
use crate::levels::SaturationLevels;
use crate::params::VehicleClass;
use crate::printing::Shown;

/// The error system's data: gains, the controller's float levels and the input
/// bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackerLoop {
    /// α, 1/s.
    pub alpha: f64,
    /// β, 1/s².
    pub beta: f64,
    /// v̄, m/s, as the controller holds it.
    pub speed_bound: f64,
    /// ε̄, m, as the controller holds it.
    pub error_saturation: f64,
    /// ω ≥ ‖w‖, m/s (rounded up).
    pub agent_speed: f64,
    /// Δ ≥ ‖d‖, m/s².
    pub disturbance_bound: f64,
}

impl TrackerLoop {
    /// The loop of `class` (its ω = v^d + ρ rounded up, its Δ) at gains (α, β)
    /// with the controller's `levels`.
    pub fn new(class: &VehicleClass, levels: &SaturationLevels, alpha: f64, beta: f64) -> Self {
        let p = class.params();
        Self {
            alpha,
            beta,
            speed_bound: levels.speed_bound,
            error_saturation: levels.error_saturation,
            agent_speed: (point(p.desired_speed_bound) + point(p.planner_speed)).sup(),
            disturbance_bound: p.disturbance_bound,
        }
    }

    /// Prop. 1 for this loop from ‖v(0)‖ ≤ `initial_speed`, proven with outward
    /// rounding: `β ε̄ ≤ α v̄ − Δ` and `v₀ ≤ v̄`. Then, wherever ‖v‖ ≥ v̄,
    /// d/dt ‖v‖² ≤ 2‖v‖(−αv̄ + βε̄ + Δ) ≤ 0, so ‖v(t)‖ ≤ v̄ for all t, and only the
    /// part of ∂S_c with ‖v‖ ≤ v̄ can be reached. `Some(v̄)` then.
    pub fn speed_cap(&self, initial_speed: f64) -> Option<f64> {
        let push = point(self.beta) * point(self.error_saturation);
        let room = point(self.alpha) * point(self.speed_bound) - point(self.disturbance_bound);
        (push.sup() <= room.inf() && initial_speed <= self.speed_bound).then_some(self.speed_bound)
    }

    /// The same loop with the disturbance bound `delta`, m/s².
    pub fn with_disturbance_bound(self, delta: f64) -> Self {
        Self {
            disturbance_bound: delta,
            ..self
        }
    }
}

/// The set `S_c = {p₁‖e‖² + 2p₂ e·v + p₃‖v‖² ≤ c}` (e in m, v in m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuadraticSet {
    /// p₁, 1/m² (relative units: only ratios and c/p matter).
    pub p1: f64,
    /// p₂.
    pub p2: f64,
    /// p₃.
    pub p3: f64,
    /// c.
    pub level: f64,
}

impl QuadraticSet {
    /// An enclosure of p₁p₃ − p₂².
    fn det(&self) -> Interval {
        point(self.p1) * point(self.p3) - point(self.p2).sqr()
    }

    /// Whether P ≻ 0 is proven (p₁ > 0, p₃ > 0, det > 0, outward).
    pub fn is_positive_definite(&self) -> bool {
        self.p1 > 0.0 && self.p3 > 0.0 && self.det().inf() > 0.0 && self.level > 0.0
    }

    /// An enclosure of ε_inv = sup_{S_c} ‖e‖ = sqrt(c p₃/(p₁p₃ − p₂²)), m, for a
    /// proven P ≻ 0 (else the whole line).
    pub fn error_bound(&self) -> Interval {
        if !self.is_positive_definite() {
            return Interval::ENTIRE;
        }
        (point(self.level) * point(self.p3) / self.det()).sqrt()
    }

    /// An enclosure of sup_{S_c} ‖v‖ = sqrt(c p₁/(p₁p₃ − p₂²)), m/s.
    pub fn speed_bound(&self) -> Interval {
        if !self.is_positive_definite() {
            return Interval::ENTIRE;
        }
        (point(self.level) * point(self.p1) / self.det()).sqrt()
    }
}

/// B/2 of the module docs in floats, at ‖e‖ = `x`, e·v = `ev`, ‖v‖² = `y2`.
fn rate_float(l: &TrackerLoop, s: &QuadraticSet, x: f64, ev: f64, y2: f64) -> f64 {
    let (p1, p2, p3) = (s.p1, s.p2, s.p3);
    let x2 = x * x;
    let av = p1 * ev + p2 * y2;
    let bv = p2 * ev + p3 * y2;
    let be = p2 * x2 + p3 * ev;
    let a2 = p1 * p1 * x2 + 2.0 * p1 * p2 * ev + p2 * p2 * y2;
    let b2 = p2 * p2 * x2 + 2.0 * p2 * p3 * ev + p3 * p3 * y2;
    let y = y2.max(0.0).sqrt();
    let sv = if y > l.speed_bound {
        l.speed_bound / y
    } else {
        1.0
    };
    let se = if x > l.error_saturation {
        l.error_saturation / x
    } else {
        1.0
    };
    -av - l.alpha * sv * bv
        + l.beta * se * be
        + l.agent_speed * a2.max(0.0).sqrt()
        + l.disturbance_bound * b2.max(0.0).sqrt()
}

/// The worst-case V̇/2 at a state (e, v) of the plane (n = 2), floats: what the
/// adversarial simulations of the tests push with.
pub fn worst_rate(l: &TrackerLoop, s: &QuadraticSet, e: [f64; 2], v: [f64; 2]) -> f64 {
    let x = e[0].hypot(e[1]);
    rate_float(
        l,
        s,
        x,
        e[0] * v[0] + e[1] * v[1],
        v[0] * v[0] + v[1] * v[1],
    )
}

/// The largest B/2 over a sampled ∂S_c, floats: the search's check.
fn sampled_max_rate(
    l: &TrackerLoop,
    s: &QuadraticSet,
    cap: Option<f64>,
    angles: usize,
    heights: usize,
) -> f64 {
    let cap = cap.map_or(f64::INFINITY, |v| v * v);
    let mut worst = f64::NEG_INFINITY;
    for i in 0..=angles {
        // φ ∈ [−π/2, π/2]: e₁ ≥ 0.
        let phi = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / angles as f64;
        let (dv, de) = phi.sin_cos();
        let q = s.p1 * de * de + 2.0 * s.p2 * de * dv + s.p3 * dv * dv;
        let k = (s.level / q).sqrt();
        for j in 0..=heights {
            // v₂ = h sqrt(c/p₃), (e₁, v₁) on the ellipse Q = (1 − h²) c.
            let h = j as f64 / heights as f64;
            let r = (1.0 - h * h).max(0.0).sqrt() * k;
            let (e1, v1) = (r * de, r * dv);
            let y2 = v1 * v1 + h * h * s.level / s.p3;
            if y2 <= cap {
                worst = worst.max(rate_float(l, s, e1, e1 * v1, y2));
            }
        }
    }
    worst
}

/// B/2 enclosed over the boundary points whose (e₁, v₁) lie in a cell.
struct BoundaryRate {
    alpha: Interval,
    beta: Interval,
    speed_bound: Interval,
    error_saturation: Interval,
    omega: Interval,
    delta: Interval,
    p1: Interval,
    p2: Interval,
    p3: Interval,
    level: Interval,
    /// ‖v‖² ≤ this on the part of ∂S_c decided (v̄² rounded up where Prop. 1 holds).
    speed_cap: f64,
}

impl BoundaryRate {
    fn new(l: &TrackerLoop, s: &QuadraticSet, cap: Option<f64>) -> Self {
        Self {
            speed_cap: cap.map_or(f64::INFINITY, |v| point(v).sqr().sup()),
            alpha: point(l.alpha),
            beta: point(l.beta),
            speed_bound: point(l.speed_bound),
            error_saturation: point(l.error_saturation),
            omega: point(l.agent_speed),
            delta: point(l.disturbance_bound),
            p1: point(s.p1),
            p2: point(s.p2),
            p3: point(s.p3),
            level: point(s.level),
        }
    }
}

/// The factor `min(1, L/‖x‖)` of sat_L over the squared norms `sq` (L ≥ 0 as a
/// point): 1 where ‖x‖ ≤ L on the whole cell (so ‖x‖ = 0 needs no quotient), else
/// the quotient, unbounded above where ‖x‖ may be 0, capped at 1.
fn factor(level: Interval, sq: Interval) -> Interval {
    let one = point(1.0);
    if sq.sup() <= level.sqr().inf() {
        one
    } else {
        one.min(level / sq.sqrt())
    }
}

/// What a cell without boundary points encloses: far below any goal.
fn off_boundary() -> Interval {
    point(f64::MIN)
}

impl Objective for BoundaryRate {
    fn enclose(&self, x: &[Interval]) -> Interval {
        let (e1, v1) = (x[0], x[1]);
        let (p1, p2, p3) = (self.p1, self.p2, self.p3);
        let two = point(2.0);
        let x2 = e1.sqr();
        let ev = e1 * v1;
        let q = p1 * x2 + two * p2 * ev + p3 * v1.sqr();
        // v₂² = (c − Q)/p₃ ≥ 0 on the boundary: the cell's part outside Q ≤ c
        // holds no boundary point.
        let v2sq = ((self.level - q) / p3).intersection(between(0.0, f64::INFINITY));
        if v2sq.is_empty() {
            return off_boundary();
        }
        // Where Prop. 1 holds, only the part of ∂S_c with ‖v‖ ≤ v̄ is reached.
        let y2 = (v1.sqr() + v2sq).intersection(between(0.0, self.speed_cap));
        if y2.is_empty() {
            return off_boundary();
        }
        let av = p1 * ev + p2 * y2;
        let bv = p2 * ev + p3 * y2;
        let be = p2 * x2 + p3 * ev;
        let a2 = p1.sqr() * x2 + two * p1 * p2 * ev + p2.sqr() * y2;
        let b2 = p2.sqr() * x2 + two * p2 * p3 * ev + p3.sqr() * y2;
        let sv = factor(self.speed_bound, y2);
        let se = factor(self.error_saturation, x2);
        let rate = -av - self.alpha * sv * bv
            + self.beta * se * be
            + self.omega * a2.sqrt()
            + self.delta * b2.sqrt();
        // Empty says nothing (and must never read as a witness): the whole line.
        if rate.is_empty() {
            Interval::ENTIRE
        } else {
            rate
        }
    }
}

/// The (e₁, v₁) box that holds the ellipse Q ≤ c, e₁ ≥ 0, rounded outward.
pub fn boundary_domain(s: &QuadraticSet, cap: Option<f64>) -> [Interval; 2] {
    let e = s.error_bound().sup();
    let v = s.speed_bound().sup().min(cap.unwrap_or(f64::INFINITY));
    [between(0.0, e), between(-v, v)]
}

/// How a quadratic set was decided (the verify crate turns it into an
/// obligation's status, the class decision into a [`Verdict`]).
#[derive(Debug, Clone, PartialEq)]
pub enum SetDecision {
    /// P ≻ 0 is not proven (or c ≤ 0): S_c is not a bounded set about the start.
    NotDefinite,
    /// The start may lie outside S_c: `p₃v₀²` (its upper end, the first value) can
    /// exceed c (the second).
    StartOutside(f64, f64),
    /// The branch-and-bound's outcome for "the worst-case V̇/2 on ∂S_c is negative".
    Decided(Outcome),
    /// The float search found no candidate set.
    NotFound,
}

impl SetDecision {
    /// Whether the set is proven invariant.
    pub fn is_certified(&self) -> bool {
        matches!(self, Self::Decided(Outcome::Certified { .. }))
    }

    /// The decision as a [`Verdict`], with the reason where it is not certified.
    pub fn verdict(&self, initial_speed: f64) -> Verdict {
        match self {
            Self::Decided(Outcome::Certified { .. }) => Verdict::Certified,
            Self::NotDefinite => Verdict::Violated {
                reason: "P is not proven positive definite (or c ≤ 0): S_c is not a bounded set \
                         about the start"
                    .into(),
            },
            Self::StartOutside(start, level) => Verdict::Violated {
                reason: format!(
                    "the start ‖v(0)‖ = {initial_speed} m/s may lie outside S_c: p₃v₀² ≤ {start} \
                     > c = {level}"
                ),
            },
            Self::Decided(Outcome::Violated { witness, value, .. }) => Verdict::Violated {
                reason: format!(
                    "at ‖e‖ = {} m, e·v/‖e‖ = {} m/s on ∂S_c, an admissible input gives V̇ ≥ {} \
                     > 0: S_c is not invariant",
                    witness[0],
                    witness[1],
                    Shown(2.0 * value.inf())
                ),
            },
            Self::Decided(Outcome::Inconclusive {
                undecided, cells, ..
            }) => Verdict::Inconclusive {
                reason: format!(
                    "{} of {cells} cells of ∂S_c undecided: raise the budget",
                    undecided.len()
                ),
            },
            Self::NotFound => Verdict::Inconclusive {
                reason: "the float search found no quadratic set whose sampled boundary the \
                         field crosses inward"
                    .into(),
            },
        }
    }
}

/// The decision on `S_c` for loop `l` from ‖v(0)‖ ≤ `initial_speed`, within
/// `budget` cells: certified when P ≻ 0, p₃v₀² ≤ c and B < 0 on ∂S_c are proven;
/// violated at a boundary point where some admissible input pushes V up (B > 0
/// proven there), or where P is not positive definite or the start is outside.
pub fn decide_set(
    l: &TrackerLoop,
    s: &QuadraticSet,
    initial_speed: f64,
    budget: u64,
) -> SetDecision {
    if !s.is_positive_definite() {
        return SetDecision::NotDefinite;
    }
    let start = point(s.p3) * point(initial_speed).sqr();
    if start.sup() > s.level {
        return SetDecision::StartOutside(start.sup(), s.level);
    }
    let cap = l.speed_cap(initial_speed);
    let f = BoundaryRate::new(l, s, cap);
    SetDecision::Decided(decide(&f, &boundary_domain(s, cap), Goal::Negative, budget))
}

/// The least ε (m) in `[lo, hi]` whose level set {V ≤ c(ε)} passes the sampled
/// float check for shape (p₁, p₂, p₃): a geometric scan for the first pass, then
/// a bisection. `None` when none passes.
fn least_passing(
    l: &TrackerLoop,
    shape: (f64, f64, f64),
    cap: Option<f64>,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let (p1, p2, p3) = shape;
    let det = p1 * p3 - p2 * p2;
    if !(p1 > 0.0 && p3 > 0.0 && det > 0.0) {
        return None;
    }
    let set = |eps: f64| QuadraticSet {
        p1,
        p2,
        p3,
        level: eps * eps * det / p3,
    };
    let passes = |eps: f64| sampled_max_rate(l, &set(eps), cap, 48, 12) < 0.0;
    let mut fail = lo;
    let mut eps = lo;
    let pass = loop {
        if eps > hi {
            return None;
        }
        if passes(eps) {
            break eps;
        }
        fail = eps;
        eps *= 1.15;
    };
    if pass == lo {
        return Some(lo);
    }
    let (mut a, mut b) = (fail, pass);
    for _ in 0..30 {
        let m = 0.5 * (a + b);
        if passes(m) {
            b = m;
        } else {
            a = m;
        }
    }
    // The dense check at the end: the coarse one may pass between samples.
    for _ in 0..20 {
        if sampled_max_rate(l, &set(b), cap, 400, 60) < 0.0 {
            return Some(b);
        }
        b *= 1.01;
    }
    None
}

/// The shape for search coordinates (ln p₁, u): p₃ = 1, p₂ = tanh(u) sqrt(p₁).
fn shape_of(z: [f64; 2]) -> (f64, f64, f64) {
    let p1 = z[0].exp();
    (p1, z[1].tanh() * p1.sqrt(), 1.0)
}

/// A float search for the quadratic set with the least ε_inv (the result is not
/// a certificate). From ‖v(0)‖ ≤ `initial_speed`.
pub fn search_set(l: &TrackerLoop, initial_speed: f64) -> Option<QuadraticSet> {
    // Scales: the reversal limit ω²/μ-ish and the linear loop's ω α/β.
    let scale = l.agent_speed.max(l.disturbance_bound / l.alpha).max(1e-9);
    let lo = 1e-3 * scale / l.alpha.max(1.0);
    let hi = 1e3 * (scale / l.alpha + l.error_saturation + l.speed_bound / l.alpha);
    let cap = l.speed_cap(initial_speed);
    let score = |z: [f64; 2]| -> f64 {
        let (p1, p2, p3) = shape_of(z);
        // The start: p₃v₀² ≤ c = ε² det/p₃, so ε ≥ v₀ p₃/sqrt(det).
        let start = initial_speed * p3 / (p1 * p3 - p2 * p2).sqrt();
        least_passing(l, (p1, p2, p3), cap, lo.max(start * (1.0 + 1e-9)), hi)
            .unwrap_or(f64::INFINITY)
    };
    // A grid about p₁ = β (the energy of the spring) for a start.
    let centre = l.beta.ln();
    let mut best = ([centre, 0.0], f64::INFINITY);
    for i in 0..=12 {
        for j in 0..=12 {
            let z = [
                centre - 4.0 + 8.0 * f64::from(i) / 12.0,
                -2.5 + 5.0 * f64::from(j) / 12.0,
            ];
            let f = score(z);
            if f < best.1 {
                best = (z, f);
            }
        }
    }
    if !best.1.is_finite() {
        return None;
    }
    let z = nelder_mead(score, best.0, 0.3, 120);
    let (p1, p2, p3) = shape_of(z.0);
    let eps = if z.1 <= best.1 { z.1 } else { best.1 };
    let (p1, p2, p3) = if z.1 <= best.1 {
        (p1, p2, p3)
    } else {
        shape_of(best.0)
    };
    Some(QuadraticSet {
        p1,
        p2,
        p3,
        level: eps * eps * (p1 * p3 - p2 * p2) / p3,
    })
}

/// Nelder–Mead in two dimensions from `start` with initial step `step`, at most
/// `iterations`; returns the best point and value.
fn nelder_mead(
    f: impl Fn([f64; 2]) -> f64,
    start: [f64; 2],
    step: f64,
    iterations: u32,
) -> ([f64; 2], f64) {
    let mut s: Vec<([f64; 2], f64)> = [
        start,
        [start[0] + step, start[1]],
        [start[0], start[1] + step],
    ]
    .into_iter()
    .map(|z| (z, f(z)))
    .collect();
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for _ in 0..iterations {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid = lerp(s[0].0, s[1].0, 0.5);
        let worst = s[2];
        let reflected = lerp(centroid, worst.0, -1.0);
        let fr = f(reflected);
        if fr < s[0].1 {
            let expanded = lerp(centroid, worst.0, -2.0);
            let fe = f(expanded);
            s[2] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < s[1].1 {
            s[2] = (reflected, fr);
        } else {
            let contracted = lerp(centroid, worst.0, 0.5);
            let fc = f(contracted);
            if fc < worst.1 {
                s[2] = (contracted, fc);
            } else {
                let b = s[0].0;
                for vertex in s.iter_mut().skip(1) {
                    let z = lerp(b, vertex.0, 0.5);
                    *vertex = (z, f(z));
                }
            }
        }
    }
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
    s[0]
}

/// The search and the interval decision together: the least ε_inv the
/// certificate proves, with its set, or the last verdict when none is proven.
/// ε_inv is raised by 0.2 %, 2 %, 10 % and 50 % above the float search's before
/// the decision gives up: near the least level B is close to 0 on much of the
/// boundary and the budget may not resolve it (the Prop.-3-optimal gains of
/// `examples/two-rotorcraft.toml` need 50 % at 10⁵ cells).
pub fn certify_set(
    l: &TrackerLoop,
    initial_speed: f64,
    budget: u64,
) -> (Option<QuadraticSet>, SetDecision) {
    let Some(found) = search_set(l, initial_speed) else {
        return (None, SetDecision::NotFound);
    };
    let mut last = None;
    for raise in [1.002, 1.02, 1.1, 1.5] {
        let set = QuadraticSet {
            level: found.level * raise * raise,
            ..found
        };
        let status = decide_set(l, &set, initial_speed, budget);
        if status.is_certified() {
            return (Some(set), status);
        }
        last = Some((set, status));
    }
    let (set, status) = last.expect("four levels tried");
    (Some(set), status)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> TrackerLoop {
        let levels = crate::saturation_levels(12.5, 0.0, 8.9, 80.0);
        TrackerLoop {
            alpha: 8.9,
            beta: 80.0,
            speed_bound: levels.speed_bound,
            error_saturation: levels.error_saturation,
            agent_speed: 0.5,
            disturbance_bound: 0.0,
        }
    }

    #[test]
    fn a_point_value_lies_inside_its_interval_enclosure() {
        let l = paper();
        let s = QuadraticSet {
            p1: 60.0,
            p2: -2.0,
            p3: 1.0,
            level: 1.0,
        };
        let f = BoundaryRate::new(&l, &s, None);
        for (e1, v1) in [(0.01, 0.2), (0.09, -0.3), (0.05, 0.0), (0.0, 0.4)] {
            let q = s.p1 * e1 * e1 + 2.0 * s.p2 * e1 * v1 + s.p3 * v1 * v1;
            let y2 = v1 * v1 + (s.level - q) / s.p3;
            let float = rate_float(&l, &s, e1, e1 * v1, y2);
            let enc = f.enclose(&[point(e1), point(v1)]);
            assert!(q <= s.level);
            assert!(enc.inf() <= float && float <= enc.sup(), "{enc:?} {float}");
        }
    }

    #[test]
    fn a_cell_outside_the_ellipse_holds_no_boundary_point() {
        let s = QuadraticSet {
            p1: 1.0,
            p2: 0.0,
            p3: 1.0,
            level: 1.0,
        };
        let f = BoundaryRate::new(&paper(), &s, None);
        let out = f.enclose(&[between(2.0, 3.0), between(2.0, 3.0)]);
        assert_eq!(out.sup(), f64::MIN);
    }
}
