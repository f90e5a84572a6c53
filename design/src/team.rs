//! Team quantities: one design per class, then the radii, margins and initial
//! conditions the guarantee of Props. 3-4 needs.
//!
//! Radii are rounded in the safe direction: `r_p`, the least sensing radius, the
//! neighbour bound and the initial spacing upward, `R_p` and the margin of R
//! downward, so that a certified verdict holds for the exact values.
//!
//! A team whose vehicles hold the tracker (8) over a control period h
//! ([`TeamReport::held`]) is designed class by class with
//! [`optimise_sampled`](crate::optimise_sampled), and given gains are checked
//! for the hold with [`HoldCoverage`].

use serde::Serialize;

use crate::Real;
use crate::analysis::{Analysis, Gains, Verdict, analyse};
use crate::bound::{Bound, Certificate, TrackingBound};
use crate::enclosure::point;
use crate::error::{Print, in_order};
use crate::error::{Rounding, Shown, directed};
use crate::optimise::{DesignOptions, NoDesign, analyse_best_lambda, optimise};
use crate::optimise_peak::{PeakDesign, optimise_peak_moving};
use crate::params::{Team, TeamClass, Variant};
use crate::peak::{PeakAnalysis, analyse_peak, reversal_limit};
use crate::sampling::{HoldCoverage, optimise_peak_sampled, optimise_sampled};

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
    /// Prop. 3 at the gains, when there are any (for a held loop, of the class
    /// designed for Δ_d).
    pub analysis: Option<Analysis>,
    /// For a held loop: whether the gains cover the hold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<HoldCoverage>,
    /// Why the optimiser returned no gains, when it did not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_design: Option<NoDesign>,
    /// The peak certificate at the gains, for the class's initial-speed bound v₀ (of
    /// the class as designed: for Δ_d with a held loop).
    pub peak: Option<PeakAnalysis>,
    /// With optimal gains and [`Bound::Best`], the peak-optimal design beside the
    /// Prop. 3 one the class uses; with [`Bound::Peak`], the design it uses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_design: Option<PeakDesign>,
    /// `ω²/(μ − Δ)`, lower end: no causal tracker with ‖u‖ ≤ μ keeps ‖q − p‖ below
    /// it, m.
    pub reversal_limit: Real,
    /// The smallest certified bound on ‖q − p‖ the team's bound admits, and which
    /// certificate proved it (absent when none is certified).
    pub tracking_bound: Option<TrackingBound>,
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
    /// h, the control period the classes were designed for, s (absent: continuous
    /// control).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_step: Option<Real>,
    /// Which certificates may bound ‖q − p‖.
    pub bound: Bound,
    /// max ε of Prop. 3 over the classes, m (upper bound). `None` if a class has
    /// no certified Prop. 3 bound.
    pub max_epsilon: Option<Real>,
    /// The bound the radii use, m: the largest over the classes of each class's
    /// smallest certified bound (under [`TeamReport::bound`]). With
    /// [`Bound::Prop3`] it is `max_epsilon`.
    pub radii_epsilon: Option<Real>,
    /// The certificate that proved `radii_epsilon`, and so set the radii.
    pub radii_certificate: Option<Certificate>,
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
    /// agent at once (their avoidance terms are the ones summed in (7)), rounded up
    /// (present when R is given and certified; ∞ where it overflows).
    pub neighbour_bound: Option<Real>,
    /// Prop. 4's start hypothesis: vehicles at least this far apart, m, rounded up.
    pub initial_spacing: Option<Real>,
    /// Prop. 1's start hypothesis, per class: `‖q̇(0)‖ ≤ v̄`, m/s.
    pub initial_speed_bounds: Vec<(String, Real)>,
    /// Certified when every class is and, if R is given, R exceeds the least radius.
    pub verdict: Verdict,
}

/// The least width of the barrier's band, `R_p − r_p ≥ κ r_p`, as the fraction
/// κ = 2⁻¹⁰ (about 0.1 %; a power of two, so that `1 + κ` is exact in binary64).
///
/// Props. 3-4 need only `R_p > r_p`, but the barrier A(·, r_p, R_p) rises from 0 to
/// ∞ across the band, and the planner (7) must resolve it, in a simulation and on
/// board alike: an integrator steps about band/ω at a time there, so a band of
/// 1.7e-9 m (R a part in 10⁹ above r + 4ε) costs 10⁹ steps per simulated second,
/// and one of an ulp cannot be told from no band at all (the barrier's own
/// obligations fail in binary64). With a band of at least κ r_p the planner needs
/// at most about ω/(κ r_p) steps a second (500 for the two rotorcraft, fewer than
/// their 1000 control periods), whatever R is. This is Tether's choice, not the
/// paper's: the radii rule below asks it, and the certificate checks it (the
/// verify crate's `sensing-radius` and `virtual-radii` obligations).
pub const LEAST_BAND: Real = 1.0 / 1024.0;

/// The least sensing radius for safety radius `r` (m), the `variant` and ε (m), as
/// an enclosure: `(1 + κ) r_p + 2ε` with `r_p = r + kε` (k = 2 communicated, 3
/// sensed) and κ = [`LEAST_BAND`], so that `R_p = R − 2ε ≥ (1 + κ) r_p`. R must
/// exceed its upper end. For ε ≥ 0, r > 0.
pub fn least_sensing_radius(r: Real, variant: Variant, epsilon: Real) -> inari::Interval {
    let eps = point(epsilon);
    let r_p = point(r) + point(variant.avoidance_inflation()) * eps;
    r_p * point(1.0 + LEAST_BAND) + point(2.0) * eps
}

/// The radii the guarantee of Props. 3-4 needs from the safety radius r, the
/// variant and a certified bound ε on every ‖q − p‖: the one home of the rule, for
/// teams, scenarios, sweeps and reports. Every value is rounded in the safe
/// direction (outward rounding), so that a claim made from them holds for the
/// exact values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GuaranteeRadii {
    /// r_p = r + 2ε (communicated) or r + 3ε (sensed), m, rounded up.
    pub virtual_safety: Real,
    /// The least sensing radius: R must exceed (1 + κ) r_p + 2ε (so that the band
    /// R_p − r_p is at least κ r_p, κ = [`LEAST_BAND`]), m, rounded up.
    pub least_sensing: Real,
    /// Prop. 4's start hypothesis, r_p + 2ε, m, rounded up.
    pub initial_spacing: Real,
    /// R_p = R − 2ε for the R given, m, rounded down.
    pub virtual_sensing: Option<Real>,
    /// Whether the R given exceeds the least sensing radius (so R_p ≥ (1 + κ) r_p): decided
    /// on the rounded-up least radius, so `true` is sound.
    pub sensing_suffices: Option<bool>,
    /// R − the least sensing radius for the R given, m, rounded down.
    pub sensing_margin: Option<Real>,
}

impl GuaranteeRadii {
    /// The radii for safety radius `r`, the sensing radius `sensing` if given, the
    /// `variant` and ε (m), the bound on ‖q − p‖ of every class.
    pub fn new(r: Real, sensing: Option<Real>, variant: Variant, epsilon: Real) -> Self {
        let (r_i, eps_i) = (point(r), point(epsilon));
        let r_p = r_i + point(variant.avoidance_inflation()) * eps_i;
        let least = least_sensing_radius(r, variant, epsilon);
        let least_sensing = least.sup();
        Self {
            virtual_safety: r_p.sup(),
            least_sensing,
            initial_spacing: (r_p + point(2.0) * eps_i).sup(),
            virtual_sensing: sensing.map(|big_r| (point(big_r) - point(2.0) * eps_i).inf()),
            sensing_suffices: sensing.map(|big_r| big_r > least_sensing),
            // (+ 0.0: an interval's lower end at zero is −0.)
            sensing_margin: sensing.map(|big_r| (point(big_r) - least).inf() + 0.0),
        }
    }

    /// The least sensing radius plus `margin` (m), rounded up: the R of the paper's
    /// rule `R = r + 4ε + margin` with a certified ε.
    /// With no margin, the next binary64 above the least radius: R must exceed it.
    pub fn least_sensing_plus(&self, margin: Real) -> Real {
        let r = (point(self.least_sensing) + point(margin)).sup();
        if r > self.least_sensing {
            r
        } else {
            self.least_sensing.next_up()
        }
    }
}

/// Remark 3's bound on the neighbours acting on a virtual agent,
/// ((n + 2)/2)·(R_p/(√2 r_p))^n, from the upper end of R_p = R − 2ε and the lower
/// end of r_p, rounded up: for safety radius `r`, sensing radius `big_r`, the
/// `variant`, ε (m) and the dimension `n`.
pub fn neighbour_bound(r: Real, big_r: Real, variant: Variant, epsilon: Real, n: u32) -> Real {
    let eps_i = point(epsilon);
    let big_r_p = point(big_r) - point(2.0) * eps_i;
    let r_p = point(r) + point(variant.avoidance_inflation()) * eps_i;
    let ratio = big_r_p / (r_p * point(2.0).sqrt());
    let power = (1..n).fold(ratio, |acc, _| acc * ratio); // ratio^n, n = 2 or 3
    (point(0.5 * Real::from(n + 2)) * power).sup()
}

/// Where a class's gains come from, and how they are held.
struct Control {
    /// h, s, for a held loop.
    control_step: Option<Real>,
    /// Δ_d of given gains (None: the class's Δ).
    design_disturbance: Option<Real>,
}

fn class_report(class: &TeamClass, opts: &DesignOptions, control: &Control) -> ClassReport {
    let report = |source, analysis: Result<Analysis, NoDesign>, hold: Option<HoldCoverage>| {
        let (analysis, no_design, verdict) = match analysis {
            Ok(a) => {
                let verdict = match hold {
                    // The hold's rule is sufficient, not necessary: failing it leaves
                    // the sampled loop undecided, not proven unsafe.
                    Some(cover) if a.verdict.is_certified() && !cover.covered => {
                        Verdict::Inconclusive {
                            reason: not_covered(class, &cover),
                        }
                    }
                    _ => a.verdict.clone(),
                };
                (Some(a), None, verdict)
            }
            Err(no) => {
                let verdict = match &no {
                    NoDesign::Infeasible { reason } => Verdict::Violated {
                        reason: reason.clone(),
                    },
                    NoDesign::SolverFailure { reason } | NoDesign::OutOfRange { reason, .. } => {
                        Verdict::Inconclusive {
                            reason: reason.clone(),
                        }
                    }
                };
                (None, Some(no), verdict)
            }
        };
        ClassReport {
            name: class.name.clone(),
            count: class.count,
            source,
            analysis,
            hold,
            no_design,
            peak: None,
            peak_design: None,
            reversal_limit: reversal_limit(&class.vehicle),
            tracking_bound: None,
            verdict,
        }
    };
    let vehicle = &class.vehicle;
    // Peak-optimal gains are designed for the class's initial-speed bound v₀.
    let v0 = class.initial_speed;
    let Some((alpha, beta, lambda)) = class.gains else {
        return match control.control_step {
            None if opts.bound == Bound::Peak => match optimise_peak_moving(vehicle, opts, v0) {
                Ok(d) => {
                    let (a, b) = (d.analysis.alpha, d.analysis.beta);
                    let mut r = report(
                        GainSource::Optimal,
                        Ok(analyse_best_lambda(vehicle, a, b, opts)),
                        None,
                    );
                    r.peak = Some(d.analysis.clone());
                    r.peak_design = Some(d);
                    with_bound(r, opts.bound, class)
                }
                Err(no) => report(GainSource::Optimal, Err(no), None),
            },
            None => {
                let mut r = with_peak(
                    report(
                        GainSource::Optimal,
                        optimise(vehicle, opts).map(|d| d.analysis),
                        None,
                    ),
                    vehicle,
                    opts.bound,
                    class,
                );
                if opts.bound == Bound::Best {
                    r.peak_design = optimise_peak_moving(vehicle, opts, v0).ok();
                }
                r
            }
            Some(h) if opts.bound == Bound::Peak => {
                match optimise_peak_sampled(vehicle, opts, h, v0) {
                    Ok(s) => {
                        let peak = s.design.analysis.clone();
                        let g = (peak.alpha, peak.beta);
                        let cover = HoldCoverage::of(vehicle, s.design_disturbance, g, h);
                        let prop3 = vehicle
                            .with_disturbance_bound(s.design_disturbance)
                            .map(|designed| analyse_best_lambda(&designed, g.0, g.1, opts))
                            .map_err(|e| NoDesign::Infeasible {
                                reason: format!("the design disturbance bound Δ_d: {e}"),
                            });
                        let mut r = report(GainSource::Optimal, prop3, Some(cover));
                        // Of the class designed for Δ_d, at v₀: the design's own analysis.
                        r.peak = Some(peak);
                        r.peak_design = Some(s.design);
                        with_bound(r, Bound::Peak, class)
                    }
                    Err(no) => report(GainSource::Optimal, Err(no), None),
                }
            }
            Some(h) => match optimise_sampled(vehicle, opts, h) {
                Ok(s) => {
                    let g = &s.design.analysis.gains;
                    let cover =
                        HoldCoverage::of(vehicle, s.design_disturbance, (g.alpha, g.beta), h);
                    let designed = vehicle.with_disturbance_bound(s.design_disturbance).ok();
                    let mut r = report(GainSource::Optimal, Ok(s.design.analysis), Some(cover));
                    if opts.bound == Bound::Best {
                        r.peak_design = optimise_peak_sampled(vehicle, opts, h, v0)
                            .ok()
                            .map(|s| s.design);
                    }
                    match designed {
                        Some(designed) => with_peak(r, &designed, opts.bound, class),
                        None => with_bound(r, opts.bound, class),
                    }
                }
                Err(no) => report(GainSource::Optimal, Err(no), None),
            },
        };
    };
    // Given gains: analysed as designed for Δ_d (the saturation levels of (8) use it).
    let design_disturbance = control
        .design_disturbance
        .unwrap_or(vehicle.disturbance_bound());
    let designed = match vehicle.with_disturbance_bound(design_disturbance) {
        Ok(c) => c,
        Err(e) => {
            let no = NoDesign::Infeasible {
                reason: format!("the design disturbance bound Δ_d: {e}"),
            };
            return report(GainSource::Given, Err(no), None);
        }
    };
    let (source, analysis) = match lambda {
        Some(lambda) => (
            GainSource::Given,
            analyse(
                &designed,
                Gains {
                    alpha,
                    beta,
                    lambda,
                },
            ),
        ),
        None => (
            GainSource::GivenBestLambda,
            analyse_best_lambda(&designed, alpha, beta, opts),
        ),
    };
    let hold = control
        .control_step
        .map(|h| HoldCoverage::of(vehicle, design_disturbance, (alpha, beta), h));
    let r = report(source, Ok(analysis), hold);
    // The peak certificate of the class as designed (its levels use Δ_d, and for a
    // held loop Δ_d covers the hold's excess too).
    with_peak(r, &designed, opts.bound, class)
}

/// Adds the peak certificate at the report's gains for `designed`, the class with
/// the disturbance bound Δ_d the gains and saturation levels are designed for
/// (Δ itself for continuous control), then [`with_bound`].
fn with_peak(
    mut r: ClassReport,
    designed: &crate::params::VehicleClass,
    bound: Bound,
    class: &TeamClass,
) -> ClassReport {
    r.peak = r.analysis.as_ref().and_then(|a| {
        analyse_peak(designed, a.gains.alpha, a.gains.beta, class.initial_speed).ok()
    });
    with_bound(r, bound, class)
}

/// The class's smallest certified bound under `bound`, and its verdict: certified
/// when some certificate `bound` admits is and, for a held loop, the hold is
/// covered (δ_h within Δ_d, which both certificates then absorb as disturbance).
fn with_bound(mut r: ClassReport, bound: Bound, class: &TeamClass) -> ClassReport {
    let uncovered = r.hold.filter(|c| !c.covered);
    // Prop. 1 (and so Prop. 3) needs ‖q̇(0)‖ ≤ v̄: a team whose v₀ exceeds v̄ is
    // outside Prop. 3's hypotheses.
    let v0 = class.initial_speed;
    let too_fast = r.analysis.as_ref().filter(|a| v0 > a.speed_bound).map(|a| {
        format!(
            "the initial-speed bound v₀ = {} m/s exceeds v̄ = {} m/s: Prop. 1 needs \
                 ‖q̇(0)‖ ≤ v̄",
            Shown(v0),
            Shown(a.speed_bound)
        )
    });
    let prop3 = r.analysis.as_ref().filter(|_| too_fast.is_none());
    r.tracking_bound = match uncovered {
        None => bound.smallest(prop3, r.peak.as_ref()),
        Some(_) => None,
    };
    if let (Some(why), true) = (&too_fast, r.verdict.is_certified()) {
        r.verdict = Verdict::Violated {
            reason: why.clone(),
        };
    }
    let proven = |v: Option<&Verdict>| v.is_some_and(Verdict::is_certified);
    r.verdict = match (bound, &r.tracking_bound, uncovered) {
        (Bound::Prop3, _, _) => r.verdict,
        (_, Some(_), _) => Verdict::Certified,
        (_, None, Some(cover))
            if proven(r.peak.as_ref().map(|p| &p.verdict))
                || proven(r.analysis.as_ref().map(|a| &a.verdict)) =>
        {
            Verdict::Inconclusive {
                reason: not_covered(class, &cover),
            }
        }
        (Bound::Peak, None, _) => match &r.peak {
            Some(p) => p.verdict.clone(),
            None => r.verdict,
        },
        (Bound::Best, None, _) => match (&r.peak, r.verdict.reason()) {
            (Some(p), Some(why)) => Verdict::Violated {
                reason: format!(
                    "neither certificate holds: Prop. 3: {why}; the peak certificate: {}",
                    p.verdict.reason().unwrap_or("")
                ),
            },
            _ => r.verdict,
        },
    };
    r
}

/// Why gains that satisfy (9) for Δ_d do not cover their hold.
fn not_covered(class: &TeamClass, cover: &HoldCoverage) -> String {
    format!(
        "the gains are not proven to cover the zero-order hold at h = {} s: holding (8) \
         adds up to δ_h ≤ {} m/s² to the disturbance, and Δ + δ_h (Δ = {} m/s²) is not \
         proven within Δ_d = {} m/s², the disturbance bound the gains and saturation \
         levels were designed for: optimise them for the hold, or check them for a larger \
         Δ_d",
        Shown(cover.control_step),
        directed(cover.hold_excess, 7, Rounding::Up),
        Shown(class.vehicle.disturbance_bound()),
        Shown(cover.design_disturbance),
    )
}

/// Designs (or analyses) every class of `team` for continuous-time control and
/// derives the team quantities.
pub fn design_team(team: &Team, opts: &DesignOptions) -> TeamReport {
    build(team, opts, None, &[])
}

impl TeamReport {
    /// [`design_team`] for vehicles that hold (8) over a control period of
    /// `control_step` seconds: classes without gains are optimised for the hold
    /// ([`optimise_sampled`](crate::optimise_sampled)); given gains are analysed as
    /// designed for `design_disturbance[k]` (missing or `None`: the class's Δ) and
    /// must cover the hold ([`HoldCoverage`]).
    pub fn held(
        team: &Team,
        opts: &DesignOptions,
        control_step: Real,
        design_disturbance: &[Option<Real>],
    ) -> Self {
        build(team, opts, Some(control_step), design_disturbance)
    }
}

fn build(
    team: &Team,
    opts: &DesignOptions,
    control_step: Option<Real>,
    design_disturbance: &[Option<Real>],
) -> TeamReport {
    let classes: Vec<ClassReport> = team
        .classes
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let control = Control {
                control_step,
                design_disturbance: design_disturbance.get(k).copied().flatten(),
            };
            class_report(c, opts, &control)
        })
        .collect();
    let r = team.safety_radius;
    let n = team.dimension.n();
    // A class bounded by the peak certificate starts no faster than its v₀ (the
    // certificate's hypothesis); one bounded by Prop. 3, no faster than v̄.
    let initial_speed_bounds = classes
        .iter()
        .zip(&team.classes)
        .filter_map(|(c, t)| {
            let by_peak = c
                .tracking_bound
                .is_some_and(|b| b.certificate == Certificate::Peak);
            c.analysis.as_ref().map(|a| {
                let bound = if by_peak {
                    t.initial_speed
                } else {
                    a.speed_bound
                };
                (c.name.clone(), bound)
            })
        })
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
        control_step,
        bound: opts.bound,
        max_epsilon: None,
        radii_epsilon: None,
        radii_certificate: None,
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
    // Every class is certified here, so each has a tracking bound; the largest sets
    // the radii (first class on ties).
    let largest = report.classes.iter().filter_map(|c| c.tracking_bound).fold(
        None,
        |acc: Option<TrackingBound>, b| match acc {
            Some(a) if a.epsilon >= b.epsilon => Some(a),
            _ => Some(b),
        },
    );
    let eps = largest.map_or(0.0, |b| b.epsilon);
    let radii = GuaranteeRadii::new(r, team.sensing_radius, team.variant, eps);
    report.max_epsilon = report
        .classes
        .iter()
        .map(|c| {
            c.analysis
                .as_ref()
                .filter(|a| a.verdict.is_certified())
                .map(|a| a.epsilon)
        })
        .try_fold(0.0, |m: Real, e| e.map(|e| m.max(e)));
    report.radii_epsilon = Some(eps);
    report.radii_certificate = largest.map(|b| b.certificate);
    report.virtual_safety_radius = Some(radii.virtual_safety);
    report.min_sensing_radius = Some(radii.least_sensing);
    report.initial_spacing = Some(radii.initial_spacing);
    if let Some(big_r) = team.sensing_radius {
        report.virtual_sensing_radius = radii.virtual_sensing;
        report.sensing_margin = radii.sensing_margin;
        // R above the upper end of (1 + κ) r_p + 2 max ε gives R_p ≥ (1 + κ) r_p exactly.
        if radii.sensing_suffices == Some(true) {
            report.neighbour_bound = Some(neighbour_bound(r, big_r, team.variant, eps, n));
        } else {
            let (given, least) = in_order(
                (big_r, Print::Exact),
                (radii.least_sensing, Print::Up),
                false,
                7,
            );
            report.verdict = Verdict::Violated {
                reason: format!(
                    "the sensing radius R = {given} m does not exceed the least radius r + \
                     {}·max ε + 2⁻¹⁰ r_p = {least} m (max ε ≤ {} m{}; the last term is the \
                     barrier's least band): raise `sensing_radius`",
                    team.variant.sensing_inflation(),
                    directed(eps, 7, Rounding::Up),
                    match report.radii_certificate {
                        Some(Certificate::Peak) => ", by the peak certificate",
                        _ => "",
                    }
                ),
            };
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Dimension, VehicleClass};

    fn team(
        big_r: Option<Real>,
        dimension: Dimension,
        gains: Option<(Real, Real, Option<Real>)>,
    ) -> Team {
        let vehicle = VehicleClass::for_test(12.5, 0.0, 0.0, 0.5);
        let class = TeamClass {
            name: "rotorcraft".into(),
            count: 2,
            vehicle,
            gains,
            design_disturbance: None,
            initial_speed: 0.0,
        };
        Team::new(0.3, big_r, dimension, Variant::Communicated, vec![class]).unwrap()
    }

    #[test]
    fn the_neighbour_bound_is_rounded_up_and_infinite_where_it_overflows() {
        // The audit: "neighbour bound inf (≤ inf)" beside CERTIFIED at R = 1e300 in
        // 3-D, and "1.013 (≤ 1)" in the shipped example. The bound is a count's upper
        // bound: from R_p's upper end and r_p's lower end.
        let opts = DesignOptions::default();
        let shipped = design_team(&team(Some(2.26), Dimension::Two, None), &opts);
        assert!(shipped.verdict.is_certified());
        let eps = shipped.max_epsilon.unwrap();
        let (r_p, big_r_p) = (0.3 + 2.0 * eps, 2.26 - 2.0 * eps);
        let by_hand = 2.0 * (big_r_p / (r_p * std::f64::consts::SQRT_2)).powi(2);
        let bound = shipped.neighbour_bound.unwrap();
        assert!(
            bound >= by_hand && bound < by_hand * (1.0 + 1e-12),
            "{bound} {by_hand}"
        );
        let huge = design_team(&team(Some(1e300), Dimension::Three, None), &opts);
        assert!(huge.verdict.is_certified());
        assert_eq!(huge.neighbour_bound, Some(Real::INFINITY));
    }

    #[test]
    fn a_sensing_radius_just_short_of_the_least_prints_digits_that_show_it() {
        let opts = DesignOptions::default();
        let least = design_team(&team(None, Dimension::Two, None), &opts)
            .min_sensing_radius
            .unwrap();
        let short = f64::from_bits(least.to_bits() - 2);
        let report = design_team(&team(Some(short), Dimension::Two, None), &opts);
        let why = report.verdict.reason().expect("not certified").to_owned();
        // "R = a m does not exceed ... r + 4·max ε + 2⁻¹⁰ r_p = b m": b must read above a.
        let number = |after: &str| -> Real {
            let rest = &why[why.find(after).unwrap() + after.len()..];
            rest.split(' ').next().unwrap().parse().unwrap()
        };
        let (a, b) = (number("R = "), number("2⁻¹⁰ r_p = "));
        assert_eq!(a, short);
        assert!(b > a && b >= least, "{why}");
        assert_eq!(
            report.sensing_margin.map(Real::is_sign_negative),
            Some(true)
        );
    }

    #[test]
    fn a_held_team_covers_its_hold_and_given_gains_must_too() {
        let opts = DesignOptions::default();
        let h = 1e-2;
        let held = TeamReport::held(&team(Some(6.0), Dimension::Two, None), &opts, h, &[]);
        assert!(held.verdict.is_certified(), "{:?}", held.verdict);
        assert_eq!(held.control_step, Some(h));
        let class = &held.classes[0];
        let cover = class.hold.expect("a held class reports its hold");
        assert!(cover.covered && cover.design_disturbance >= cover.hold_excess);
        // A slower loop pays with a larger ε than continuous control.
        let continuous = design_team(&team(Some(6.0), Dimension::Two, None), &opts);
        assert!(held.max_epsilon > continuous.max_epsilon);
        // Given gains designed for Δ = 0 cannot cover any hold: δ_h > 0.
        let g = class.analysis.as_ref().unwrap().gains;
        let given = Some((g.alpha, g.beta, Some(g.lambda)));
        let plain = TeamReport::held(&team(Some(6.0), Dimension::Two, given), &opts, h, &[]);
        let why = plain.verdict.reason().unwrap_or("");
        assert!(
            why.contains("not proven to cover the zero-order hold"),
            "{why}"
        );
        // The same gains, checked as designed for the Δ_d they were designed for.
        let dd = [Some(cover.design_disturbance)];
        let covered = TeamReport::held(&team(Some(6.0), Dimension::Two, given), &opts, h, &dd);
        assert!(covered.verdict.is_certified(), "{:?}", covered.verdict);
    }

    #[test]
    fn radii_use_the_smallest_certified_bound_of_the_bound_chosen() {
        let with = |bound| {
            let opts = DesignOptions {
                bound,
                ..DesignOptions::default()
            };
            design_team(&team(None, Dimension::Two, None), &opts)
        };
        let (prop3, peak, best) = (with(Bound::Prop3), with(Bound::Peak), with(Bound::Best));
        for r in [&prop3, &peak, &best] {
            assert!(r.verdict.is_certified(), "{:?}", r.verdict);
        }
        // Prop. 3 alone: today's numbers, set by Prop. 3.
        let a = prop3.classes[0].analysis.as_ref().unwrap();
        assert_eq!(prop3.max_epsilon, Some(a.epsilon));
        assert_eq!(prop3.radii_epsilon, Some(a.epsilon));
        assert_eq!(prop3.radii_certificate, Some(Certificate::Prop3));
        assert_eq!(
            prop3.min_sensing_radius,
            Some(GuaranteeRadii::new(0.3, None, Variant::Communicated, a.epsilon).least_sensing)
        );
        // Best: the same gains, bounded by ε_pp there (smaller), which must start at rest.
        let b = &best.classes[0];
        assert_eq!(b.analysis.as_ref().unwrap().gains, a.gains);
        let at_gains = b.peak.as_ref().unwrap().epsilon_pp;
        assert!(at_gains < a.epsilon);
        assert_eq!(best.max_epsilon, prop3.max_epsilon);
        assert_eq!(best.radii_epsilon, Some(at_gains));
        assert_eq!(best.radii_certificate, Some(Certificate::Peak));
        assert_eq!(best.initial_speed_bounds[0].1, 0.0);
        assert!(b.peak_design.is_some());
        // Peak: the peak-optimal gains, smaller still.
        let optimum = peak.radii_epsilon.unwrap();
        assert!(optimum < at_gains);
        assert_eq!(peak.radii_certificate, Some(Certificate::Peak));
        assert!(optimum >= peak.classes[0].reversal_limit);
    }

    #[test]
    fn the_initial_speed_bound_enters_the_peak_certificate_and_prop_1() {
        let opts = DesignOptions {
            bound: Bound::Best,
            ..DesignOptions::default()
        };
        let with_v0 = |v0| {
            let mut t = team(None, Dimension::Two, None);
            t.classes[0].initial_speed = v0;
            design_team(&t, &opts)
        };
        let (rest, moving) = (with_v0(0.0), with_v0(0.05));
        assert!(rest.verdict.is_certified() && moving.verdict.is_certified());
        let p = moving.classes[0].peak.as_ref().unwrap();
        assert_eq!(p.initial_speed, 0.05);
        // The v₀ term adds v₀ sup|h_ed| to ε_pp (PEAK.md), independently of the
        // input's part: re-derived here from the enclosures.
        let g = moving.classes[0].analysis.as_ref().unwrap().gains;
        let free = crate::peak::impulse_norms(g.alpha, g.beta)
            .error_per_initial_speed
            .sup();
        let (e0, e1) = (rest.radii_epsilon.unwrap(), moving.radii_epsilon.unwrap());
        assert!(
            e1 > e0 && e1 <= e0 + 0.05 * free * (1.0 + 1e-9),
            "{e0} {e1} {free}"
        );
        assert_eq!(moving.radii_certificate, Some(Certificate::Peak));
        assert_eq!(moving.initial_speed_bounds[0].1, 0.05);
        // Faster than v̄ = 0.77 m/s: outside Prop. 1, and the peak certificate
        // refuses v₀ ≥ v̄ too.
        let fast = with_v0(1.0);
        let why = fast.verdict.reason().unwrap_or("");
        assert!(why.contains("v₀ = 1 m/s exceeds v̄"), "{why}");
        assert_eq!(fast.radii_epsilon, None);
        let prop3 = DesignOptions::default();
        let mut t = team(None, Dimension::Two, None);
        t.classes[0].initial_speed = 1.0;
        assert!(!design_team(&t, &prop3).verdict.is_certified());
    }

    #[test]
    fn under_the_peak_bound_a_moving_team_gets_gains_designed_for_its_initial_speed() {
        let opts = DesignOptions {
            bound: Bound::Peak,
            ..DesignOptions::default()
        };
        let with_v0 = |v0, held: Option<Real>| {
            let mut t = team(None, Dimension::Two, None);
            t.classes[0].initial_speed = v0;
            match held {
                None => design_team(&t, &opts),
                Some(h) => TeamReport::held(&t, &opts, h, &[]),
            }
        };
        let rest = with_v0(0.0, None);
        // 1 m/s is past v̄ of Prop. 3's and of the at-rest peak design's gains: the
        // design for v₀ lowers α until v̄ clears it.
        for v0 in [0.05, 1.0] {
            for held in [None, Some(1e-3)] {
                let r = with_v0(v0, held);
                assert!(r.verdict.is_certified(), "v₀ = {v0}: {:?}", r.verdict);
                let c = &r.classes[0];
                let p = c.peak.as_ref().unwrap();
                assert_eq!(p.initial_speed, v0);
                assert!(p.verdict.is_certified() && v0 < p.speed_bound);
                assert_eq!(c.peak_design.as_ref().unwrap().analysis, *p);
                assert_eq!(r.radii_epsilon, Some(p.epsilon_pp));
                assert_eq!(r.initial_speed_bounds[0].1, v0);
                assert!(p.epsilon_pp > rest.radii_epsilon.unwrap());
                if held.is_none() {
                    let direct = optimise_peak_moving(&t_vehicle(), &opts, v0).unwrap();
                    assert_eq!(direct.analysis, *p);
                }
            }
        }
    }

    /// The vehicle class of `team`'s first class.
    fn t_vehicle() -> crate::params::VehicleClass {
        team(None, Dimension::Two, None).classes[0].vehicle
    }

    #[test]
    fn a_held_loop_is_bounded_by_either_certificate_once_its_hold_is_covered() {
        let opts = |bound| DesignOptions {
            bound,
            ..DesignOptions::default()
        };
        let h = 1e-3;
        let best = TeamReport::held(
            &team(None, Dimension::Two, None),
            &opts(Bound::Best),
            h,
            &[],
        );
        assert!(best.verdict.is_certified(), "{:?}", best.verdict);
        let class = &best.classes[0];
        let cover = class.hold.expect("a held class reports its hold");
        assert!(cover.covered);
        // Best: Prop. 3's gains for the hold, bounded by ε_pp of the class designed
        // for Δ_d (the levels the tracker runs with), which is smaller.
        let a = class.analysis.as_ref().unwrap();
        let p = class
            .peak
            .as_ref()
            .expect("the peak certificate at the held gains");
        let levels =
            crate::saturation_levels(12.5, cover.design_disturbance, a.gains.alpha, a.gains.beta);
        assert_eq!((p.alpha, p.beta), (a.gains.alpha, a.gains.beta));
        assert_eq!(p.speed_bound, levels.speed_bound);
        assert!(p.verdict.is_certified() && p.epsilon_pp < a.epsilon);
        assert_eq!(best.radii_certificate, Some(Certificate::Peak));
        assert_eq!(best.radii_epsilon, Some(p.epsilon_pp));
        // Peak: the peak-optimal gains for the hold, smaller still.
        let peak = TeamReport::held(
            &team(None, Dimension::Two, None),
            &opts(Bound::Peak),
            h,
            &[],
        );
        assert!(peak.verdict.is_certified(), "{:?}", peak.verdict);
        assert!(peak.classes[0].hold.unwrap().covered);
        assert!(peak.radii_epsilon.unwrap() < p.epsilon_pp);
        // Gains designed for Δ alone do not cover any hold, whichever certificate.
        let g = a.gains;
        let given = Some((g.alpha, g.beta, Some(g.lambda)));
        for bound in [Bound::Best, Bound::Peak] {
            let plain = TeamReport::held(&team(None, Dimension::Two, given), &opts(bound), h, &[]);
            let why = plain.verdict.reason().unwrap_or("");
            assert!(
                why.contains("not proven to cover the zero-order hold"),
                "{bound:?}: {why}"
            );
            assert_eq!(plain.radii_epsilon, None);
        }
    }
}
