//! A certificate: every obligation of a team, with the inputs it was computed
//! from.

use serde::Serialize;
use tether_design::{
    Bound, ClassParams, ClassRequest, DesignOptions, EpsilonSource, GainRequest, GainSource, Gains,
    HeldFallback, SaturationLevels, Team, Variant, VehicleClass, decide_class,
};

use tether_design::enclosure::{between, point};

use crate::class::{ClassBox, Controller, Settings, certified_epsilon, class_obligations};
use crate::invariant::{TrackerLoop, invariant_obligation};
use crate::obligation::{Obligation, Status};
use crate::optimality::{Optimality, optimality};
use crate::peak::{peak_closed_form_obligation, peak_obligation, sampled_peak_obligation};
use crate::planner::{PlannerBox, planner_obligations};
use crate::team::{TeamBox, team_obligations, virtual_radii};

/// Without a given R, the certificate uses the least R the chain's ε allows,
/// times `1 + DEFAULT_ROOM`.
pub const DEFAULT_ROOM: f64 = 1e-3;

/// One parameter's range, as certified.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    fn of(x: inari::Interval) -> Self {
        Self {
            lo: x.inf() + 0.0,
            hi: x.sup() + 0.0,
        }
    }
}

/// A class's parameters as certified.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClassRanges {
    /// μ, m/s².
    pub accel_bound: Range,
    /// Δ, m/s².
    pub disturbance_bound: Range,
    /// v^d, m/s.
    pub desired_speed_bound: Range,
    /// ρ, m/s.
    pub planner_speed: Range,
    /// σ, m.
    pub sigma: f64,
    /// γ, m.
    pub gamma: f64,
}

/// One class's part of a certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassCertificate {
    /// The class name.
    pub name: String,
    /// Its parameters (ranges where given so).
    pub params: ClassRanges,
    /// The gains, when there are any.
    pub gains: Option<Gains>,
    /// Where they came from.
    pub source: GainSource,
    /// The controller's saturation levels, built for the least μ and the largest Δ.
    pub levels: Option<SaturationLevels>,
    /// The obligations.
    pub obligations: Vec<Obligation>,
    /// The class's certified ε, m: the least of Prop. 3's and the peak
    /// certificate's, where certified.
    pub epsilon: Option<f64>,
    /// Which certificate gave it.
    pub epsilon_from: Option<EpsilonSource>,
    /// How close ε is to the least Prop. 3 allows (point classes with optimal or
    /// given gains).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimality: Option<Optimality>,
}

/// The inputs a certificate was computed from, besides the classes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TeamInputs {
    /// r, m.
    pub safety_radius: f64,
    /// R as given, m (absent: the least R the certificate proves is used).
    pub sensing_radius: Option<f64>,
    /// The R the team obligations were decided for, m.
    pub sensing_radius_used: Option<f64>,
    /// Communicated or sensed.
    pub variant: Variant,
    /// n.
    pub dimension: u32,
    /// The branch-and-bound budget, cells per obligation.
    pub budget: u64,
}

/// A team's certificate: its obligations, decided.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamCertificate {
    /// Whether the guarantee is certified: every obligation outside the
    /// certificates of ε holds, every class has one certificate of ε that holds in
    /// full, and every team obligation holds.
    pub certified: bool,
    /// The team's inputs.
    pub team: TeamInputs,
    /// The largest ε of the classes' chains, m (when every class has one).
    pub epsilon: Option<f64>,
    /// Per class.
    pub classes: Vec<ClassCertificate>,
    /// The team obligations (absent when a class has no certified ε).
    pub team_obligations: Vec<Obligation>,
}

impl TeamCertificate {
    /// Every obligation, with the class it belongs to (`None`: the team's).
    pub fn obligations(&self) -> impl Iterator<Item = (Option<&str>, &Obligation)> {
        self.classes
            .iter()
            .flat_map(|c| {
                c.obligations
                    .iter()
                    .map(move |o| (Some(c.name.as_str()), o))
            })
            .chain(self.team_obligations.iter().map(|o| (None, o)))
    }
}

/// What to certify beyond the team: ranges for the classes, the budget and the
/// model.
#[derive(Debug, Clone)]
pub struct Request {
    /// Per class of the team, in order, its parameter box (a point box of the
    /// team's parameters when `None`).
    pub boxes: Vec<Option<ClassBox>>,
    /// Budget and model.
    pub settings: Settings,
    /// The half-width of the goal-offset box of Prop. 4's obligation, m (default
    /// R_p).
    pub goal_offset: Option<f64>,
    /// Whether to bound the optimality gap.
    pub optimality: bool,
    /// The ε a scenario's radii are built from, m: the team obligations are then
    /// decided at those radii, and that ε must be at least the certified one.
    pub radii_epsilon: Option<f64>,
    /// v₀, the largest initial speed ‖q̇(0)‖, m/s (0: the team starts at rest), for
    /// the peak certificates.
    pub initial_speed: f64,
    /// The control period h, s, when the tracker is computed every h and held
    /// (`None`: continuous-time control): adds the sampled peak certificate.
    pub control_step: Option<f64>,
    /// Obligations decided elsewhere that the certificate carries with the team's
    /// (a scenario's start checks, see [`crate::scenario`]).
    pub start: Vec<Obligation>,
    /// Whether to add the invariant-set certificate of ε ([`crate::invariant`]):
    /// a float search and an interval decision, seconds per class, so asked for.
    pub invariant_set: bool,
    /// Which certificates may bound ‖q − p‖, and so which gains are optimal (the
    /// design crate's class decision).
    pub bound: Bound,
}

impl Request {
    /// A request for the team as given: its own parameters (no ranges), continuous
    /// control, a start at rest, the best certified design, the optimality bound
    /// on, nothing carried from a scenario.
    pub fn new(settings: Settings) -> Self {
        Self {
            boxes: Vec::new(),
            settings,
            goal_offset: None,
            optimality: true,
            start: Vec::new(),
            control_step: None,
            initial_speed: 0.0,
            radii_epsilon: None,
            invariant_set: false,
            bound: Bound::Best,
        }
    }
}

fn no_gains(reason: String, violated: bool) -> Obligation {
    Obligation {
        name: "design",
        reference: "(9)",
        statement: "gains exist that satisfy (9)".into(),
        domain: Vec::new(),
        value: None,
        status: if violated {
            Status::Violated {
                witness: Vec::new(),
                reason,
            }
        } else {
            Status::Inconclusive {
                undecided: 1,
                fraction: 1.0,
                reason,
            }
        },
    }
}

/// Whether the hold is covered: `hi`, an upper bound of Δ + δ_h (outward, with
/// the hold's excess δ_h ≤ `excess` at the largest μ), is at most the `dd` = Δ_d
/// the gains and levels are built for. Then the held loop is the continuous loop
/// with a disturbance of norm below Δ_d, and the peak certificate at Δ_d
/// (`peak-linear-regime`) bounds it: the group `peak at Δ_d`.
fn hold_covered_obligation(hi: f64, excess: f64, dd: f64) -> Obligation {
    Obligation {
        name: "hold-covered",
        reference: "(8) held",
        statement: format!(
            "Δ + δ_h ≤ Δ_d: the disturbance bound plus the hold's excess (δ_h ≤ {excess} \
             m/s²) stays within the Δ_d = {dd} m/s² the gains and levels are built for, so \
             the held loop is the continuous one with ‖d‖ < Δ_d"
        ),
        domain: Vec::new(),
        value: Some(hi),
        status: if hi <= dd {
            Status::scalar_certified((point(dd) - point(hi)).inf().max(0.0), Vec::new())
        } else {
            Status::Violated {
                witness: Vec::new(),
                reason: format!(
                    "Δ + δ_h may reach {hi} m/s², above Δ_d = {dd} m/s²: the continuous peak \
                     certificate at Δ_d does not cover this hold (design the gains for the \
                     control rate)"
                ),
            }
        },
    }
}

/// A held loop's box: its disturbance widened to [Δ, Δ + δ_h] (δ_h at the largest
/// μ of the box, for gains `g` designed for `design_delta` = Δ_d), and the
/// obligation that Δ + δ_h stays within Δ_d.
fn held_box(
    b: ClassBox,
    worst: &VehicleClass,
    design_delta: f64,
    g: &Gains,
    h: f64,
) -> (ClassBox, Option<Obligation>) {
    let strongest = worst
        .with_accel_bound(b.accel_bound.sup())
        .unwrap_or(*worst);
    let excess = tether_design::hold_excess(&strongest, design_delta, (g.alpha, g.beta), h);
    let hi = (point(b.disturbance_bound.sup()) + point(excess)).sup();
    let widened = ClassBox {
        disturbance_bound: between(b.disturbance_bound.inf(), hi),
        ..b
    };
    (
        widened,
        Some(hold_covered_obligation(hi, excess, design_delta)),
    )
}

/// The worst case of a box as a class: least μ, largest Δ, v^d and ρ.
fn worst_class(b: &ClassBox) -> Option<VehicleClass> {
    VehicleClass::new(
        ClassParams {
            accel_bound: b.accel_bound.inf(),
            disturbance_bound: b.disturbance_bound.sup(),
            desired_speed_bound: b.desired_speed_bound.sup(),
            planner_speed: b.planner_speed.sup(),
            sigma: b.sigma,
            gamma: b.gamma,
        },
        "",
    )
    .ok()
}

/// The gains a class is certified at, the Δ_d its levels are built for and the
/// class designed with it: the design crate's class decision
/// ([`decide_class`]) for the box's worst case, with the team's gains (at its Δ_d,
/// at least the box's largest Δ), the request's loop, start and bound, and for a
/// held loop without a held design the continuous one, which the held loop's
/// certificates judge. Err: the `design` obligation that says why there are no
/// gains.
fn choose_gains(
    tc: &tether_design::TeamClass,
    worst: &VehicleClass,
    b: &ClassBox,
    request: &Request,
    opts: &DesignOptions,
) -> Result<(tether_design::Analysis, f64, VehicleClass), Box<Obligation>> {
    let gains = match tc.gains {
        Some((alpha, beta, Some(lambda))) => {
            if Gains::new(alpha, beta, lambda).is_err() {
                return Err(Box::new(no_gains(
                    "the given gains are not valid".into(),
                    true,
                )));
            }
            GainRequest::Given {
                alpha,
                beta,
                lambda: Some(lambda),
            }
        }
        Some((alpha, beta, None)) => GainRequest::Given {
            alpha,
            beta,
            lambda: None,
        },
        None => GainRequest::Optimal,
    };
    let class_request = ClassRequest {
        class: *worst,
        gains,
        control_step: request.control_step,
        design_disturbance: tc
            .design_disturbance
            .map(|dd| dd.max(b.disturbance_bound.sup())),
        initial_speed: request.initial_speed,
        bound: request.bound,
        fallback: HeldFallback::Continuous,
    };
    let decision = decide_class(&class_request, opts);
    if let Some(no) = decision.no_design {
        let violated = matches!(no, tether_design::NoDesign::Infeasible { .. });
        return Err(Box::new(no_gains(no.reason().to_owned(), violated)));
    }
    let dd = decision.design_disturbance;
    let designed = worst.with_disturbance_bound(dd).unwrap_or(*worst);
    let analysis = decision
        .analysis
        .expect("a decision with a design has gains");
    Ok((analysis, dd, designed))
}

/// One class's part of a certificate, for its parameter box `b`: the gains the
/// class decision chooses, every obligation of the class at them (the planner's
/// are added once the team's radii are known), and the ε the design crate's radii
/// rule is fed (its Prop. 3 bound where that holds, else the certified ε of this
/// certificate: the radii rule is checked for whichever bound sets the radii).
fn class_certificate(
    tc: &tether_design::TeamClass,
    b: ClassBox,
    request: &Request,
    opts: &DesignOptions,
) -> (ClassCertificate, Option<f64>) {
    let settings = &request.settings;
    let params = ClassRanges {
        accel_bound: Range::of(b.accel_bound),
        disturbance_bound: Range::of(b.disturbance_bound),
        desired_speed_bound: Range::of(b.desired_speed_bound),
        planner_speed: Range::of(b.planner_speed),
        sigma: b.sigma,
        gamma: b.gamma,
    };
    let mut cert = ClassCertificate {
        name: tc.name.clone(),
        params,
        gains: None,
        source: GainSource::Optimal,
        levels: None,
        obligations: Vec::new(),
        epsilon: None,
        epsilon_from: None,
        optimality: None,
    };
    let Some(worst) = worst_class(&b) else {
        cert.obligations.push(no_gains(
            "the box's worst case (least μ, largest Δ) is not a valid class: Δ must stay \
             below μ"
                .into(),
            true,
        ));
        return (cert, None);
    };
    cert.source = match tc.gains {
        Some((_, _, Some(_))) => GainSource::Given,
        Some((_, _, None)) => GainSource::GivenBestLambda,
        None => GainSource::Optimal,
    };
    let chosen = choose_gains(tc, &worst, &b, request, opts);
    let (analysis, design_delta, designed) = match chosen {
        Ok(c) => c,
        Err(no) => {
            cert.obligations.push(*no);
            return (cert, None);
        }
    };
    let controller = Controller::for_class(&b, analysis.gains, Some(design_delta), &settings.model);
    // A point class stays one for the optimality bound when the hold widens its
    // disturbance to [Δ, Δ + δ_h] below: the bound is for the class at Δ_d.
    let point_class = !b.is_range();
    // A held loop: Prop. 1 and Prop. 3 are decided with the hold's excess δ_h
    // counted as disturbance (the design crate's rule, δ_h rounded up at the
    // largest μ), which the levels built for Δ_d must cover; so is the
    // continuous peak certificate at Δ_d, where Δ + δ_h ≤ Δ_d is proven.
    let (b, hold_covered) = match request.control_step {
        Some(h) => held_box(b, &worst, design_delta, &analysis.gains, h),
        None => (b, None),
    };
    cert.gains = Some(analysis.gains);
    cert.levels = Some(controller.levels);
    cert.obligations = class_obligations(&b, &controller, settings);
    // For given (α, β), the design crate decides (9) over every λ: say so.
    if cert.source == GainSource::GivenBestLambda
        && let (Some(reason), Some(nine)) = (
            analysis.verdict.reason(),
            cert.obligations
                .iter_mut()
                .find(|o| o.name == "condition-9"),
        )
        && let Status::Violated { reason: r, .. } = &mut nine.status
    {
        r.push_str(&format!(
            " (λ = {}; the design crate: {reason})",
            analysis.gains.lambda
        ));
    }
    // The peak certificate at the worst case (ε_pp and sup W increase in Δ and
    // ω; `designed` has the largest v^d and ρ), for the levels the controller
    // holds (built for Δ_d).
    cert.obligations.push(peak_closed_form_obligation(
        &designed,
        analysis.gains.alpha,
        analysis.gains.beta,
    ));
    cert.obligations.push(peak_obligation(
        &designed,
        &controller.levels,
        analysis.gains.alpha,
        analysis.gains.beta,
        request.initial_speed,
    ));
    if let Some(h) = request.control_step {
        // The box's worst case with its own Δ: the hold is modelled exactly.
        cert.obligations.push(sampled_peak_obligation(
            &worst,
            &controller.levels,
            (analysis.gains.alpha, analysis.gains.beta),
            h,
            request.initial_speed,
        ));
    }
    cert.obligations.extend(hold_covered);
    if request.invariant_set || request.bound == Bound::Invariant {
        // The worst case of the box: largest ω (`designed`), largest Δ (with
        // the hold's excess when held), the levels the controller holds.
        let tracker = TrackerLoop::new(
            &designed,
            &controller.levels,
            analysis.gains.alpha,
            analysis.gains.beta,
        )
        .with_disturbance_bound(b.disturbance_bound.sup());
        cert.obligations.push(invariant_obligation(
            &tracker,
            request.initial_speed,
            request.control_step,
            settings.budget,
        ));
    }
    if let Some((e, from)) = certified_epsilon(&cert.obligations, request.bound) {
        cert.epsilon = Some(e);
        cert.epsilon_from = Some(from);
    }
    if request.optimality && point_class {
        cert.optimality = optimality(&designed, &analysis.gains, settings.budget);
    }
    // The ε the design crate's radii rule is fed: its Prop. 3 bound where that
    // holds, else the certified ε of this certificate (the peak certificate's,
    // for gains Prop. 3 does not certify): the radii rule is checked for
    // whichever bound sets the radii.
    let design_epsilon = analysis
        .verdict
        .is_certified()
        .then_some(analysis.epsilon)
        .or(cert.epsilon);
    (cert, design_epsilon)
}

/// The team's part of a certificate, once its classes are: the inputs, the team
/// obligations at the radii the classes' ε gives (or the scenario's), and the
/// planner's obligations added to each class at those radii. Returns the team's ε
/// (the largest of the classes', when every class has one).
fn team_part(
    team: &Team,
    request: &Request,
    classes: &mut [ClassCertificate],
    design_eps: Vec<Option<f64>>,
) -> (Option<f64>, TeamInputs, Vec<Obligation>) {
    let settings = &request.settings;
    let chain_eps: Option<Vec<f64>> = classes.iter().map(|c| c.epsilon).collect();
    let epsilon = chain_eps.map(|e| e.into_iter().fold(0.0, f64::max));
    let design_epsilon: Option<f64> = design_eps
        .into_iter()
        .collect::<Option<Vec<_>>>()
        .map(|e| e.into_iter().fold(0.0, f64::max));
    let mut inputs = TeamInputs {
        safety_radius: team.safety_radius,
        sensing_radius: team.sensing_radius,
        sensing_radius_used: None,
        variant: team.variant,
        dimension: team.dimension.n(),
        budget: settings.budget,
    };
    let mut team_obls = Vec::new();
    if let (Some(eps), Some(d_eps)) = (epsilon, design_epsilon) {
        // Without R, the least R the chain's ε allows plus DEFAULT_ROOM of it, so
        // that the barrier has room between r_p and R_p.
        let big_r = team.sensing_radius.unwrap_or_else(|| {
            let least = tether_design::least_sensing_radius(team.safety_radius, team.variant, eps);
            (least * point(1.0 + DEFAULT_ROOM)).sup()
        });
        inputs.sensing_radius_used = Some(big_r);
        // A scenario builds its radii from its own ε: the team is decided there, if
        // that ε covers the certified one.
        let radii_eps = request.radii_epsilon.unwrap_or(eps);
        let tb = TeamBox {
            safety_radius: team.safety_radius,
            sensing_radius: big_r,
            variant: team.variant,
            epsilon: radii_eps,
            design_epsilon: d_eps,
        };
        team_obls = team_obligations(&tb, &settings.model);
        if let Some(e_s) = request.radii_epsilon {
            team_obls.push(Obligation {
                name: "scenario-epsilon",
                reference: "Props. 3-4",
                statement: format!(
                    "the ε the scenario's radii are built from, {e_s} m, is at least the \
                     certified ε, {eps} m"
                ),
                domain: Vec::new(),
                value: None,
                status: if e_s >= eps {
                    Status::scalar_certified(((point(e_s) - point(eps)).inf()).max(0.0), Vec::new())
                } else {
                    Status::Violated {
                        witness: vec![e_s, eps],
                        reason: format!(
                            "the scenario's radii use ε = {e_s} m, below the certified {eps} m"
                        ),
                    }
                },
            });
        }
        let (r_p, big_rp) = virtual_radii(&tb, radii_eps);
        if big_rp.inf() > r_p.sup() {
            for (k, c) in classes.iter_mut().enumerate() {
                let b = request
                    .boxes
                    .get(k)
                    .copied()
                    .flatten()
                    .unwrap_or_else(|| ClassBox::at(team.classes[k].vehicle.params()));
                let planner = PlannerBox {
                    virtual_safety: r_p.sup(),
                    virtual_sensing: big_rp.inf(),
                    planner_speed: b.planner_speed,
                    sigma: b.sigma,
                    gamma: b.gamma,
                    dimension: team.dimension.n() as usize,
                    goal_offset: request.goal_offset.unwrap_or(big_rp.inf()),
                };
                c.obligations.extend(planner_obligations(
                    &planner,
                    &settings.model,
                    settings.budget,
                ));
            }
        }
    }
    (epsilon, inputs, team_obls)
}

/// Certifies `team` (its classes possibly widened to ranges by `request`).
pub fn certify(team: &Team, request: &Request) -> TeamCertificate {
    let opts = DesignOptions::default();
    let mut classes = Vec::new();
    let mut design_eps = Vec::new();
    for (k, tc) in team.classes.iter().enumerate() {
        let b = request
            .boxes
            .get(k)
            .copied()
            .flatten()
            .unwrap_or_else(|| ClassBox::at(tc.vehicle.params()));
        let (cert, design_epsilon) = class_certificate(tc, b, request, &opts);
        classes.push(cert);
        design_eps.push(design_epsilon);
    }

    let (epsilon, inputs, mut team_obls) = team_part(team, request, &mut classes, design_eps);
    // The classes' ε on their final lists (the planner's obligations included).
    for c in &mut classes {
        let best = certified_epsilon(&c.obligations, request.bound);
        c.epsilon = best.map(|b| b.0);
        c.epsilon_from = best.map(|b| b.1);
    }
    team_obls.extend(request.start.iter().cloned());
    let certified = !classes.is_empty()
        && team_obls.len() > request.start.len()
        && classes.iter().all(|c| c.epsilon.is_some())
        && team_obls.iter().all(|o| o.status.is_certified());
    TeamCertificate {
        certified,
        team: inputs,
        epsilon,
        classes,
        team_obligations: team_obls,
    }
}
