//! The obligations of one vehicle class at given gains: the input bound (8),
//! Prop. 1 and Prop. 3 step by step. Class parameters may be ranges: every
//! obligation is then decided for every value in the box.
//!
//! # The controller a range runs
//!
//! A vehicle whose μ is known only to a range runs one controller. Tether builds
//! its saturation levels for the worst case, `μ = μ_lo` and `Δ = Δ_hi` (so the
//! input bound holds for the weakest actuator and Prop. 1 for the strongest
//! disturbance), and decides the rest over the whole box.
//!
//! # Rotation invariance
//!
//! The input bound and Prop. 1 are statements about every state `(q̇, q̃, d)` in
//! `R^{3n}`. Both quantities are invariant under a rotation applied to all three
//! vectors, and depend on them only through norms and the angles to `q̇`:
//! - `‖u‖² = α²a² + β²b² − 2αβ ab c` with `a = ‖sat_v̄(q̇)‖ ∈ [0, v̄]`,
//!   `b = ‖sat_ε̄(q̃)‖ ∈ [0, ε̄]`, `c` the cosine between `q̇` and `q̃`;
//! - on `‖q̇‖ = v̄`, `d/dt ½‖q̇‖² = −α v̄² + β v̄ m c + v̄ n c_d` with
//!   `m = ‖sat_ε̄(q̃)‖`, `n = ‖d‖`, `c`, `c_d` the cosines to `q̇`.
//!
//! In 2-D and 3-D every combination of cosines in `[−1, 1]²` occurs (the
//! components of `sat(q̃)` and `d` along `q̇` are free), so these scalar boxes are
//! exactly the state spaces' images: nothing is lost and nothing added.

use inari::Interval;
use tether_design::enclosure::{between, exp_neg, point};
use tether_design::{Bound, ClassParams, EpsilonSource, Gains, SaturationLevels, VehicleClass};

use crate::bnb::{Goal, Objective, decide};
use crate::model::Model;
use crate::obligation::{Coordinate, Obligation, Status};
use crate::quadrature::window_integral;

/// One class's parameters, each a range (a point for a nominal class).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassBox {
    /// μ, m/s².
    pub accel_bound: Interval,
    /// Δ, m/s² (the design disturbance bound Δ_d, when the hold adds to it).
    pub disturbance_bound: Interval,
    /// v^d, m/s.
    pub desired_speed_bound: Interval,
    /// ρ, m/s.
    pub planner_speed: Interval,
    /// σ, m (the planner's; a point).
    pub sigma: f64,
    /// γ, m (the planner's; a point).
    pub gamma: f64,
}

impl ClassBox {
    /// A point box at `p`.
    pub fn at(p: &ClassParams) -> Self {
        Self {
            accel_bound: point(p.accel_bound),
            disturbance_bound: point(p.disturbance_bound),
            desired_speed_bound: point(p.desired_speed_bound),
            planner_speed: point(p.planner_speed),
            sigma: p.sigma,
            gamma: p.gamma,
        }
    }

    /// ω = v^d + ρ, m/s.
    pub fn omega(&self) -> Interval {
        self.desired_speed_bound + self.planner_speed
    }

    /// The parameters at the box's centre (for the closed form, a point formula).
    pub fn centre(&self) -> ClassParams {
        ClassParams {
            accel_bound: self.accel_bound.mid(),
            disturbance_bound: self.disturbance_bound.mid(),
            desired_speed_bound: self.desired_speed_bound.mid(),
            planner_speed: self.planner_speed.mid(),
            sigma: self.sigma,
            gamma: self.gamma,
        }
    }

    /// The worst case the controller is built for: the least μ and the largest Δ.
    pub fn worst_case(&self) -> (f64, f64) {
        (self.accel_bound.inf(), self.disturbance_bound.sup())
    }

    /// Whether any parameter is a range.
    pub fn is_range(&self) -> bool {
        [
            self.accel_bound,
            self.disturbance_bound,
            self.desired_speed_bound,
            self.planner_speed,
        ]
        .iter()
        .any(|x| !x.is_singleton())
    }
}

/// The controller that runs: gains and the float saturation levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// α, β, λ.
    pub gains: Gains,
    /// v̄, ε̄ as the controller holds them.
    pub levels: SaturationLevels,
}

impl Controller {
    /// The controller for `class`'s worst case under `model`: levels for the
    /// least μ and the larger of the largest Δ and `design_disturbance` (Δ_d, the
    /// bound given gains were designed for).
    pub fn for_class(
        class: &ClassBox,
        gains: Gains,
        design_disturbance: Option<f64>,
        model: &Model,
    ) -> Self {
        let (mu, delta) = class.worst_case();
        let delta = design_disturbance.map_or(delta, |d| d.max(delta));
        Self {
            gains,
            levels: (model.levels)(mu, delta, gains.alpha, gains.beta),
        }
    }
}

/// Prop. 3's chain of bounds, each enclosed on its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    /// `E = e^{−λ}`.
    pub e: Interval,
    /// `D = 1 − E`.
    pub d: Interval,
    /// The window integral `∫_0^{λ/α} e^{−αs}(β(v̄+ω)s + Δ) ds`, m/s.
    pub integral: Interval,
    /// `‖Φ‖max = E v̄ + integral`, m/s.
    pub phi: Interval,
    /// `ψ = α(ω + ‖Φ‖max)/D`, m/s².
    pub psi: Interval,
    /// `ψ/β`, m.
    pub ultimate: Interval,
    /// `(v̄ + ω)λ/α`, m.
    pub transient: Interval,
    /// `ε = max{ψ/β, (v̄+ω)λ/α}`, (10), m.
    pub epsilon: Interval,
}

/// The chain for gains `g`, a speed bound `v` (an enclosure of the v̄ the proof
/// uses), disturbance `delta` and `omega`.
pub fn chain(g: &Gains, v: Interval, delta: Interval, omega: Interval) -> Chain {
    let (alpha, beta) = (point(g.alpha), point(g.beta));
    let e = exp_neg(g.lambda);
    let d = point(1.0) - e;
    // Step 2: ‖g(q̃(τ)) − g(q̃(t))‖ ≤ β(v̄+ω)(t−τ) and ‖d‖ ≤ Δ under the window's
    // weight e^{−α(t−τ)}; with x = α(t−τ) the integral is (1/α)∫_0^λ e^{−x}(ax + b).
    let a = beta * (v + omega) / alpha;
    let integral = window_integral(a, delta, g.lambda) / alpha;
    let phi = e * v + integral;
    // Step 3: dṼ/dt ≤ ‖q̃‖ (ω + ‖Φ‖ − ‖g‖ D/α), negative once ‖g‖ > α(ω + ‖Φ‖)/D.
    let psi = alpha * (omega + phi) / d;
    let ultimate = psi / beta;
    let transient = (v + omega) * point(g.lambda) / alpha;
    Chain {
        e,
        d,
        integral,
        phi,
        psi,
        ultimate,
        transient,
        epsilon: ultimate.max(transient),
    }
}

/// The budget and the model the obligations are decided with.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// The most cells a branch-and-bound may examine.
    pub budget: u64,
    /// The formulas under test.
    pub model: Model,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            budget: 100_000,
            model: Model::tether(),
        }
    }
}

/// `‖u‖² − μ²` over `(a, b, c, μ)`.
struct InputBound {
    alpha: Interval,
    beta: Interval,
}

impl Objective for InputBound {
    fn enclose(&self, x: &[Interval]) -> Interval {
        let (pa, pb) = (self.alpha * x[0], self.beta * x[1]);
        let natural = pa.sqr() + pb.sqr() - point(2.0) * pa * pb * x[2] - x[3].sqr();
        // −2αβab c ≤ 2αβab for c ≥ −1, so ‖u‖² − μ² ≤ (αa + βb − μ)(αa + βb + μ).
        let sum = pa + pb;
        let factored = (sum - x[3]) * (sum + x[3]);
        between(natural.inf(), natural.sup().min(factored.sup()))
    }
}

/// `d/dt ½‖q̇‖² + v̄(Δ − ‖d‖)` on `‖q̇‖ = v̄`, over `(m, c, θ, c_d, Δ)` with
/// `‖d‖ = θΔ`: the form the proof of Prop. 1 uses.
struct SpeedInvariance {
    alpha: Interval,
    beta: Interval,
    v: Interval,
}

impl Objective for SpeedInvariance {
    fn enclose(&self, x: &[Interval]) -> Interval {
        let (m, c, theta, cd, delta) = (x[0], x[1], x[2], x[3], x[4]);
        // v̄ (β c m − α v̄ + Δ + θΔ(c_d − 1)): the n(c_d − 1) grouping keeps the
        // dependency on ‖d‖ out of the enclosure.
        self.v
            * (self.beta * c * m - self.alpha * self.v + delta + theta * delta * (cd - point(1.0)))
    }
}

/// `ψ − β ε̄` over `(Δ, v^d, ρ)`: (9) for the controller that runs.
struct Condition9 {
    gains: Gains,
    v: Interval,
    limit: Interval,
}

impl Objective for Condition9 {
    fn enclose(&self, x: &[Interval]) -> Interval {
        chain(&self.gains, self.v, x[0], x[1] + x[2]).psi - self.limit
    }
}

/// All class obligations.
pub fn class_obligations(
    class: &ClassBox,
    controller: &Controller,
    settings: &Settings,
) -> Vec<Obligation> {
    let g = controller.gains;
    let (alpha, beta) = (point(g.alpha), point(g.beta));
    let v = point(controller.levels.speed_bound);
    let e_bar = controller.levels.error_saturation;
    let mut out = Vec::new();

    // 1. The input bound.
    let domain = [
        Coordinate::new(
            "‖sat q̇‖",
            "m/s",
            between(0.0, controller.levels.speed_bound),
        ),
        Coordinate::new("‖sat q̃‖", "m", between(0.0, e_bar)),
        Coordinate::new("cos∠(q̇, q̃)", "1", between(-1.0, 1.0)),
        Coordinate::new("μ", "m/s²", class.accel_bound),
    ];
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let outcome = decide(
        &InputBound { alpha, beta },
        &x,
        Goal::NonPositive,
        settings.budget,
    );
    out.push(Obligation {
        name: "input-bound",
        reference: "(8)",
        statement: "‖u‖ ≤ μ for every state: α‖sat_v̄(q̇)‖ + β‖sat_ε̄(q̃)‖ never exceeds μ \
                    (bounded: ‖u‖² − μ², m²/s⁴)"
            .into(),
        domain: domain.to_vec(),
        value: None,
        status: Status::from_outcome(outcome, "‖u‖² − μ²"),
    });

    // 2. Prop. 1.
    let domain = [
        Coordinate::new("‖sat q̃‖", "m", between(0.0, e_bar)),
        Coordinate::new("cos∠(q̇, q̃)", "1", between(-1.0, 1.0)),
        Coordinate::new("‖d‖/Δ", "1", between(0.0, 1.0)),
        Coordinate::new("cos∠(q̇, d)", "1", between(-1.0, 1.0)),
        Coordinate::new("Δ", "m/s²", class.disturbance_bound),
    ];
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let outcome = decide(
        &SpeedInvariance { alpha, beta, v },
        &x,
        Goal::NonPositive,
        settings.budget,
    );
    out.push(Obligation {
        name: "prop1-speed-invariance",
        reference: "Prop. 1",
        statement: "on ‖q̇‖ = v̄, d/dt ½‖q̇‖² ≤ −v̄ (Δ − ‖d‖) for every q̃ and ‖d‖ ≤ Δ, \
                    so ‖q̇‖ ≤ v̄ is invariant while ‖d‖ < Δ (bounded: d/dt ½‖q̇‖² + \
                    v̄(Δ − ‖d‖), m²/s³)"
            .into(),
        domain: domain.to_vec(),
        value: None,
        status: Status::from_outcome(outcome, "d/dt ½‖q̇‖² + v̄(Δ − ‖d‖)"),
    });

    out.extend(prop3_obligations(class, controller, settings));
    out
}

fn params_domain(class: &ClassBox) -> Vec<Coordinate> {
    vec![
        Coordinate::new("Δ", "m/s²", class.disturbance_bound),
        Coordinate::new("v^d", "m/s", class.desired_speed_bound),
        Coordinate::new("ρ", "m/s", class.planner_speed),
    ]
}

/// Whether two enclosures of one quantity agree (they must intersect: both
/// contain its exact value).
fn agree(a: Interval, b: Interval) -> bool {
    !a.intersection(b).is_empty()
}

fn up(x: Interval) -> f64 {
    x.sup()
}

/// Prop. 3, step by step, and its agreement with the closed form.
fn prop3_obligations(
    class: &ClassBox,
    controller: &Controller,
    settings: &Settings,
) -> Vec<Obligation> {
    let g = controller.gains;
    let v = point(controller.levels.speed_bound);
    let beta = point(g.beta);
    let limit = beta * point(controller.levels.error_saturation);
    let omega = class.omega();
    let over_box = chain(&g, v, class.disturbance_bound, omega);
    let domain = params_domain(class);

    let mut out = Vec::new();
    out.push(Obligation {
        name: "prop3-window-integral",
        reference: "Prop. 3 (step 2)",
        statement: "‖Φ‖ ≤ E v̄ + ∫_0^{λ/α} e^{−αs}(β(v̄+ω)s + Δ) ds, the integral enclosed \
                    by an interval Taylor form (value: ‖Φ‖max, m/s)"
            .into(),
        domain: domain.clone(),
        value: Some(up(over_box.phi)),
        status: finite_status(over_box.phi, "‖Φ‖max"),
    });
    let psi_status = finite_status(over_box.psi, "ψ");
    out.push(Obligation {
        name: "prop3-psi",
        reference: "Prop. 3 (step 3), (9)",
        statement: "ψ = α(ω + ‖Φ‖max)/D (value: ψ, m/s²)".into(),
        domain: domain.clone(),
        value: Some(up(over_box.psi)),
        status: psi_status,
    });
    // (9) over the box, for the controller's β ε̄.
    let x: Vec<Interval> = domain.iter().map(Coordinate::interval).collect();
    let outcome = decide(
        &Condition9 { gains: g, v, limit },
        &x,
        Goal::Negative,
        settings.budget,
    );
    let nine = Status::from_outcome(outcome, "ψ − β ε̄");
    let holds = nine.is_certified();
    out.push(Obligation {
        name: "condition-9",
        reference: "(9)",
        statement: format!(
            "ψ < β ε̄ = {:e} ≤ (μ−Δ)/2, m/s²: the tracking error's Lyapunov function \
             decreases once ‖q̃‖ > ψ/β (bounded: ψ − β ε̄)",
            limit.inf()
        ),
        domain: domain.clone(),
        value: Some(up(over_box.psi)),
        status: nine,
    });
    let needs_nine = |s: Status| -> Status {
        if holds {
            s
        } else {
            Status::Inconclusive {
                undecided: 1,
                fraction: 1.0,
                reason: "rests on (9), which is not certified".into(),
            }
        }
    };
    out.push(Obligation {
        name: "prop3-ultimate-bound",
        reference: "Prop. 3 (step 4)",
        statement: "‖q − p‖ ≤ ψ/β once t ≥ λ/α (value: ψ/β, m)".into(),
        domain: domain.clone(),
        value: Some(up(over_box.ultimate)),
        status: needs_nine(finite_status(over_box.ultimate, "ψ/β")),
    });
    out.push(Obligation {
        name: "prop3-transient-bound",
        reference: "Prop. 3 (step 5)",
        statement: "‖q − p‖ < (v̄ + ω)λ/α before t = λ/α, from q̃(0) = 0 and ‖d/dt q̃‖ ≤ v̄ + ω \
                    (value: m)"
            .into(),
        domain: domain.clone(),
        value: Some(up(over_box.transient)),
        status: finite_status(over_box.transient, "(v̄+ω)λ/α"),
    });
    let eps_status = finite_status(over_box.epsilon, "ε");
    out.push(Obligation {
        name: "prop3-epsilon",
        reference: "(10)",
        statement: "‖q − p‖ < ε = max{ψ/β, (v̄+ω)λ/α} for all t (value: ε, m)".into(),
        domain: domain.clone(),
        value: Some(up(over_box.epsilon)),
        status: needs_nine(eps_status),
    });
    out.push(Obligation {
        name: "prop3-closed-form",
        reference: "Prop. 3, (9)-(10)",
        statement: "the design crate's closed forms ψ = Δ + αω/D + (β(v̄+ω)/α)(1 − λE/D) + \
                    α v̄ E/D and ε agree with the proof's chain at the box's centre, with the \
                    exact v̄ = (μ+Δ)/(2α)"
            .into(),
        domain,
        value: None,
        status: closed_form_agreement(class, &g, settings),
    });
    out
}

/// Whether `x`'s enclosure is finite: certified, or inconclusive because `what`
/// overflows binary64 at these gains.
fn finite_status(x: Interval, what: &str) -> Status {
    if x.sup().is_finite() {
        Status::scalar_certified(0.0, Vec::new())
    } else {
        Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: format!("{what} overflows binary64 at these gains"),
        }
    }
}

/// The design crate's closed forms of ψ and ε against the proof's chain at the
/// box's centre: a disagreement is a bug, whichever certificate of ε the class ends
/// up using, so it is its own obligation.
fn closed_form_agreement(class: &ClassBox, g: &Gains, settings: &Settings) -> Status {
    // The closed form is a point formula: compare it with the chain at the box's
    // centre, both with the exact v̄ = (μ+Δ)/(2α) the closed form assumes.
    let centre = class.centre();
    let (agreement, closed) = match VehicleClass::new(centre, "class") {
        Ok(vc) => {
            let closed = (settings.model.closed_form)(&vc, g);
            let c_v = (point(centre.accel_bound) + point(centre.disturbance_bound)) / point(2.0);
            let exact = chain(
                g,
                c_v / point(g.alpha),
                point(centre.disturbance_bound),
                point(centre.desired_speed_bound) + point(centre.planner_speed),
            );
            (Some(exact), Some(closed))
        }
        Err(_) => (None, None),
    };
    let at: Vec<f64> = vec![
        centre.disturbance_bound,
        centre.desired_speed_bound,
        centre.planner_speed,
    ];
    let compare = |name: &'static str, ours: Interval, theirs: Interval| -> Status {
        if agree(ours, theirs) {
            Status::scalar_certified(0.0, at.clone())
        } else {
            Status::Violated {
                witness: at.clone(),
                reason: format!(
                    "the proof's chain gives {name} ∈ [{:e}, {:e}], the closed form \
                     [{:e}, {:e}]: one of them is wrong",
                    ours.inf(),
                    ours.sup(),
                    theirs.inf(),
                    theirs.sup()
                ),
            }
        }
    };
    match (agreement, closed) {
        (Some(exact), Some(closed)) => match compare("ψ", exact.psi, closed.psi) {
            s @ Status::Violated { .. } => s,
            _ => compare("ε", exact.epsilon, closed.epsilon),
        },
        _ => Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: "the box's centre is not a valid class, so the closed form cannot be \
                     evaluated there"
                .into(),
        },
    }
}

/// The certified ε of a class and the certificate that proved it: the least ε
/// among the certificates ([`EPSILON_CERTIFICATES`](crate::obligation::EPSILON_CERTIFICATES))
/// whose obligations all hold, when every obligation outside them holds too. With
/// a control period (a `peak-sampled` obligation present) the continuous peak
/// certificate applies only at Δ_d with the hold covered (`peak at Δ_d`: Δ + δ_h ≤
/// Δ_d proven), beside the held loop's own; Prop. 3 then counts the hold's excess
/// δ_h as disturbance. Without one, neither held certificate applies. The
/// invariant-set certificate (present only when a request asks for it) counts in
/// both, its obligation decided with the hold's excess as disturbance. Only the
/// certificates `bound` admits count ([`EpsilonSource::admitted_by`]).
pub fn certified_epsilon(obligations: &[Obligation], bound: Bound) -> Option<(f64, EpsilonSource)> {
    let others_hold = obligations
        .iter()
        .filter(|o| o.epsilon_certificate().is_none())
        .all(|o| o.status.is_certified());
    if !others_hold {
        return None;
    }
    let held = obligations.iter().any(|o| o.name == "peak-sampled");
    let value = |name: &str| {
        obligations
            .iter()
            .find(|o| o.name == name)
            .and_then(|o| o.value)
    };
    crate::obligation::EPSILON_CERTIFICATES
        .iter()
        .filter(|(group, _)| group.admitted_by(bound))
        .filter(|(group, _)| {
            if held {
                *group != EpsilonSource::Peak
            } else {
                !matches!(
                    *group,
                    EpsilonSource::SampledPeak | EpsilonSource::PeakAtDesign
                )
            }
        })
        .filter_map(|(group, names)| {
            let members: Vec<&Obligation> = obligations
                .iter()
                .filter(|o| names.contains(&o.name))
                .collect();
            // Every obligation of the group must be present and certified.
            let holds =
                members.len() == names.len() && members.iter().all(|o| o.status.is_certified());
            let eps = match *group {
                EpsilonSource::Prop3 => value("prop3-epsilon"),
                EpsilonSource::Peak | EpsilonSource::PeakAtDesign => value("peak-linear-regime"),
                EpsilonSource::InvariantSet => value("invariant-set"),
                EpsilonSource::SampledPeak => value("peak-sampled"),
            };
            holds.then_some(eps).flatten().map(|e| (e, *group))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}
