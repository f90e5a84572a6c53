//! The class decision: for one vehicle class, which gains, designed for which
//! disturbance, bounded by which certificate, for which start.
//!
//! Every caller asks [`decide_class`] (`tether design` for a class and for each class of a
//! team, the sim's scenario resolver, the verify crate's certificate and so
//! `tether certify`); none decides on its own, so one question has one answer.
//!
//! # The rule
//!
//! 1. **Gains.** Given gains are analysed as designed for Δ_d (the request's, else
//!    the class's Δ). Optimal gains come from the optimisers the bound asks for:
//!    Prop. 3's ([`optimise`]) under [`Bound::Prop3`], the peak certificate's
//!    ([`optimise_peak`], designed for the start bound v₀) under
//!    [`Bound::Peak`], and both under [`Bound::Best`], which keeps the one with the
//!    smaller certified ε (Prop. 3's on a tie). A held loop designs for the fixed
//!    point Δ_d = Δ + δ_h ([`optimise_sampled`], [`optimise_peak_sampled`]) unless
//!    the request fixes Δ_d; where no held design exists, the request's
//!    [`HeldFallback`] says whether to stop there or design for continuous time
//!    and let the held loop's certificates judge those gains.
//! 2. **Certificates**, each at the gains, each with its verdict
//!    ([`CertificateResult`]):
//!    - Prop. 3 at Δ_d: needs v₀ ≤ v̄ (Prop. 1's start) and, for a held loop, the
//!      hold covered (Δ + δ_h ≤ Δ_d, [`HoldCoverage`]);
//!    - the peak certificate at Δ_d, with the sharp moving-start bound
//!      ([`analyse_peak_sharp`]): [`EpsilonSource::Peak`] for continuous control,
//!      [`EpsilonSource::PeakAtDesign`] for a held loop, where the hold must be
//!      covered;
//!    - for a held loop, its own peak certificate ([`analyse_held_peak`],
//!      [`EpsilonSource::SampledPeak`]), which models the hold exactly and needs no
//!      coverage, from rest.
//! 3. **The ε that counts** is the least certified ε among the certificates the
//!    bound admits ([`EpsilonSource::admitted_by`]); the class is certified when
//!    there is one. Otherwise the verdict gives every admitted certificate's reason.
//!
//! The invariant set ([`EpsilonSource::InvariantSet`], [`crate::invariant_set`]) is
//! decided only when the request's bound is [`Bound::Invariant`]: its search and
//! branch-and-bound take about a second per class, too slow for the sweeps, the
//! inverse searches and every run's resolver that ask this function, so `best` is
//! every other certificate. Under `invariant` it is the only certificate admitted
//! (the others are still evaluated and reported), at the loop's worst disturbance
//! (Δ, plus the hold's excess δ_h for a held loop, where it then needs Prop. 1 at
//! that disturbance, as the hold's bound does), within
//! [`DesignOptions::invariant_budget`] cells.

use serde::{Deserialize, Serialize};

use crate::Real;
use crate::analysis::{Analysis, Verdict, analyse};
use crate::bound::{Bound, EpsilonSource, TrackingBound};
use crate::enclosure::point;
use crate::invariant_set::{TrackerLoop, certify_set};
use crate::levels::{SaturationLevels, saturation_levels};
use crate::optimise::{Design, DesignOptions, NoDesign, analyse_best_lambda, optimise};
use crate::optimise_peak::{PeakDesign, optimise_peak};
use crate::params::Gains;
use crate::params::VehicleClass;
use crate::peak::{PeakAnalysis, analyse_peak_sharp, reversal_limit};
use crate::printing::{Rounding, Shown, directed};
use crate::sampled_peak::{HeldPeakAnalysis, analyse_held_peak};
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

/// Which optimiser produced optimal gains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainObjective {
    /// Prop. 3's: the gains minimise ε of (10).
    Prop3,
    /// The peak certificate's: the gains minimise ε_pp.
    Peak,
}

/// The gains a request asks about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GainRequest {
    /// The optimal gains for the bound.
    Optimal,
    /// Given gains: α (1/s), β (1/s²), and Prop. 3's window λ (`None`: the λ that
    /// suits them best).
    Given {
        /// α, 1/s.
        alpha: Real,
        /// β, 1/s².
        beta: Real,
        /// λ, or `None` for the best.
        lambda: Option<Real>,
    },
}

/// What a held loop's optimal design does when no gains cover the hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeldFallback {
    /// Answer with no gains, and why (`tether design` reports it so).
    Refuse,
    /// Design for continuous time instead, with a note, and judge those gains by
    /// the held loop's certificates (its own peak certificate may still hold): what
    /// a simulation or a certificate of the loop that runs needs.
    #[default]
    Continuous,
}

/// One question about a class.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRequest {
    /// The vehicle class (its Δ is the true disturbance bound).
    pub class: VehicleClass,
    /// Given or optimal gains.
    pub gains: GainRequest,
    /// h, s, when the tracker is computed every h and held (`None`: continuous).
    pub control_step: Option<Real>,
    /// Δ_d, m/s², the disturbance bound the gains and saturation levels are
    /// designed for, when fixed (`None`: Δ for given gains, the hold's fixed point
    /// for optimal ones).
    pub design_disturbance: Option<Real>,
    /// v₀, the bound on ‖q̇(0)‖, m/s (0: from rest).
    pub initial_speed: Real,
    /// Which certificates may bound ‖q − p‖, and so which gains are optimal.
    pub bound: Bound,
    /// What to do when no held design exists.
    pub fallback: HeldFallback,
}

impl ClassRequest {
    /// The optimal design of `class` under `bound`, continuous-time control, from
    /// rest; the other fields are public to change.
    pub fn optimal(class: VehicleClass, bound: Bound) -> Self {
        Self {
            class,
            gains: GainRequest::Optimal,
            control_step: None,
            design_disturbance: None,
            initial_speed: 0.0,
            bound,
            fallback: HeldFallback::default(),
        }
    }
}

/// One certificate's answer at a decision's gains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateResult {
    /// Which certificate.
    pub source: EpsilonSource,
    /// Its ε, m (an upper end), where it computed one: a bound on ‖q − p‖ only when
    /// certified.
    pub epsilon: Option<Real>,
    /// Whether the decision's bound lets it bound ‖q − p‖.
    pub admitted: bool,
    /// Certified, or why not.
    pub verdict: Verdict,
}

/// The answer about a class: its gains, its levels, Δ_d and the hold, every
/// certificate's ε with its verdict, the ε that counts and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassDecision {
    /// Where the gains come from.
    pub source: GainSource,
    /// For optimal gains, which optimiser produced them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective: Option<GainObjective>,
    /// Prop. 3 at the gains, of the class designed for Δ_d (absent without gains).
    pub analysis: Option<Analysis>,
    /// The controller's saturation levels (v̄, ε̄), built for Δ_d.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<SaturationLevels>,
    /// Δ_d, the disturbance bound the gains and levels are designed for, m/s².
    pub design_disturbance: Real,
    /// For a held loop: whether the gains cover the hold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<HoldCoverage>,
    /// For a held optimal design: how many designs the fixed point of Δ_d took.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u32>,
    /// Why the optimiser returned no gains, when it did not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_design: Option<NoDesign>,
    /// The peak certificate at the gains, of the class designed for Δ_d, for starts
    /// no faster than v₀ (the sharp moving-start bound).
    pub peak: Option<PeakAnalysis>,
    /// For a held loop: its own peak certificate at the gains.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_peak: Option<HeldPeakAnalysis>,
    /// Prop. 3's optimal design, where one was made.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prop3_design: Option<Design>,
    /// The peak-optimal design, where one was made (with [`Bound::Best`], beside
    /// Prop. 3's whichever won).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_design: Option<PeakDesign>,
    /// Every certificate at the gains, in the order Prop. 3, peak, held peak.
    pub certificates: Vec<CertificateResult>,
    /// `ω²/(μ − Δ)`, lower end: no causal tracker with ‖u‖ ≤ μ keeps ‖q − p‖ below
    /// it, m.
    pub reversal_limit: Real,
    /// The least certified bound on ‖q − p‖ the bound admits, and its certificate.
    pub tracking_bound: Option<TrackingBound>,
    /// Certified (a tracking bound exists), or why not.
    pub verdict: Verdict,
    /// What the caller should say beside the answer (a fallback taken).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl ClassDecision {
    /// The gains (α, β, λ), when there are any.
    pub fn gains(&self) -> Option<Gains> {
        self.analysis.as_ref().map(|a| a.gains)
    }

    /// The ε that counts, m.
    pub fn epsilon(&self) -> Option<Real> {
        self.tracking_bound.map(|b| b.epsilon)
    }

    /// The certified ε of one certificate, m, whether the bound admits it or not.
    pub fn certified(&self, source: EpsilonSource) -> Option<Real> {
        self.certificates
            .iter()
            .find(|c| c.source == source && c.verdict.is_certified())
            .and_then(|c| c.epsilon)
    }

    /// An answer without gains, and why the optimiser returned none.
    fn without_gains(request: &ClassRequest, source: GainSource, no: NoDesign) -> Self {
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
        Self {
            source,
            objective: None,
            analysis: None,
            levels: None,
            design_disturbance: request
                .design_disturbance
                .unwrap_or(request.class.disturbance_bound()),
            hold: None,
            iterations: None,
            no_design: Some(no),
            peak: None,
            held_peak: None,
            prop3_design: None,
            peak_design: None,
            certificates: Vec::new(),
            reversal_limit: reversal_limit(&request.class),
            tracking_bound: None,
            verdict,
            notes: Vec::new(),
        }
    }
}

/// Decides a class: see the module docs for the rule.
pub fn decide_class(request: &ClassRequest, opts: &DesignOptions) -> ClassDecision {
    match request.gains {
        GainRequest::Given {
            alpha,
            beta,
            lambda,
        } => {
            let source = match lambda {
                Some(_) => GainSource::Given,
                None => GainSource::GivenBestLambda,
            };
            let gained = Gained {
                source,
                objective: None,
                gains: (alpha, beta),
                lambda,
                design_disturbance: request
                    .design_disturbance
                    .unwrap_or(request.class.disturbance_bound()),
                prop3_design: None,
                peak_design: None,
                iterations: None,
                notes: Vec::new(),
            };
            evaluate(request, opts, gained)
        }
        GainRequest::Optimal => decide_optimal(request, opts),
    }
}

/// Gains, and how they were found, before their certificates.
struct Gained {
    source: GainSource,
    objective: Option<GainObjective>,
    gains: (Real, Real),
    lambda: Option<Real>,
    design_disturbance: Real,
    prop3_design: Option<Design>,
    peak_design: Option<PeakDesign>,
    iterations: Option<u32>,
    notes: Vec<String>,
}

fn decide_optimal(request: &ClassRequest, opts: &DesignOptions) -> ClassDecision {
    let objectives: &[GainObjective] = match request.bound {
        Bound::Prop3 => &[GainObjective::Prop3],
        Bound::Peak => &[GainObjective::Peak],
        Bound::Best | Bound::Invariant => &[GainObjective::Prop3, GainObjective::Peak],
    };
    let mut first_failure = None;
    let mut decisions = Vec::new();
    for &objective in objectives {
        match design_for(request, opts, objective) {
            Ok(gained) => decisions.push(evaluate(request, opts, gained)),
            Err(no) => {
                first_failure.get_or_insert(no);
            }
        }
    }
    let prop3_design = decisions.iter().find_map(|d| d.prop3_design.clone());
    let peak_design = decisions.iter().find_map(|d| d.peak_design.clone());
    // The least certified ε wins; Prop. 3's design on a tie, or when neither is
    // certified.
    let best = decisions
        .iter()
        .enumerate()
        .filter_map(|(k, d)| d.epsilon().map(|e| (k, e)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        .map_or(0, |(k, _)| k);
    if decisions.is_empty() {
        let no = first_failure.expect("every objective was tried");
        return ClassDecision::without_gains(request, GainSource::Optimal, no);
    }
    let mut chosen = decisions.swap_remove(best);
    chosen.prop3_design = prop3_design;
    chosen.peak_design = peak_design;
    chosen
}

/// The optimal gains for `objective`: for Δ_d when the request fixes it, else for
/// the hold's fixed point, else (or when there is none and the fallback says so)
/// for continuous time.
fn design_for(
    request: &ClassRequest,
    opts: &DesignOptions,
    objective: GainObjective,
) -> Result<Gained, NoDesign> {
    let class = &request.class;
    let v0 = request.initial_speed;
    let gained = |gains, dd, prop3_design, peak_design, iterations| Gained {
        source: GainSource::Optimal,
        objective: Some(objective),
        gains,
        lambda: None,
        design_disturbance: dd,
        prop3_design,
        peak_design,
        iterations,
        notes: Vec::new(),
    };
    let continuous = |class: &VehicleClass, dd: Real| match objective {
        GainObjective::Prop3 => optimise(class, opts).map(|d| {
            let g = (d.analysis.gains.alpha, d.analysis.gains.beta);
            gained(g, dd, Some(d), None, None)
        }),
        GainObjective::Peak => optimise_peak(class, opts, v0).map(|d| {
            let g = (d.analysis.alpha, d.analysis.beta);
            gained(g, dd, None, Some(d), None)
        }),
    };
    if let Some(dd) = request.design_disturbance {
        let designed = class
            .with_disturbance_bound(dd)
            .map_err(|e| NoDesign::Infeasible {
                reason: format!("the design disturbance bound Δ_d: {e}"),
            })?;
        return continuous(&designed, dd);
    }
    let Some(h) = request.control_step else {
        return continuous(class, class.disturbance_bound());
    };
    let held = match objective {
        GainObjective::Prop3 => optimise_sampled(class, opts, h).map(|s| {
            let g = (s.design.analysis.gains.alpha, s.design.analysis.gains.beta);
            gained(
                g,
                s.design_disturbance,
                Some(s.design),
                None,
                Some(s.iterations),
            )
        }),
        GainObjective::Peak => optimise_peak_sampled(class, opts, h, v0).map(|s| {
            let g = (s.design.analysis.alpha, s.design.analysis.beta);
            gained(
                g,
                s.design_disturbance,
                None,
                Some(s.design),
                Some(s.iterations),
            )
        }),
    };
    match (held, request.fallback) {
        (Ok(g), _) => Ok(g),
        (Err(no), HeldFallback::Refuse) => Err(no),
        (Err(no), HeldFallback::Continuous) => {
            let mut g = continuous(class, class.disturbance_bound())?;
            g.notes.push(format!(
                "{} (the gains designed for continuous time are judged for the hold instead)",
                no.reason()
            ));
            Ok(g)
        }
    }
}

/// The certificates at `gained`'s gains, and the verdict.
fn evaluate(request: &ClassRequest, opts: &DesignOptions, gained: Gained) -> ClassDecision {
    let class = &request.class;
    let (alpha, beta) = gained.gains;
    let dd = gained.design_disturbance;
    let designed = match class.with_disturbance_bound(dd) {
        Ok(c) => c,
        Err(e) => {
            let no = NoDesign::Infeasible {
                reason: format!("the design disturbance bound Δ_d: {e}"),
            };
            return ClassDecision::without_gains(request, gained.source, no);
        }
    };
    let analysis = match (gained.lambda, &gained.prop3_design) {
        (Some(lambda), _) => analyse(
            &designed,
            Gains {
                alpha,
                beta,
                lambda,
            },
        ),
        (None, Some(d)) if gained.objective == Some(GainObjective::Prop3) => d.analysis.clone(),
        (None, _) => analyse_best_lambda(&designed, alpha, beta, opts),
    };
    let v0 = request.initial_speed;
    let hold = request
        .control_step
        .map(|h| HoldCoverage::of(class, dd, (alpha, beta), h));
    let uncovered = hold.filter(|c| !c.covered);
    let p = designed.params();
    let levels = saturation_levels(p.accel_bound, dd, alpha, beta);
    let peak = analyse_peak_sharp(&designed, alpha, beta, v0).ok();
    let held_peak = request
        .control_step
        .map(|h| analyse_held_peak(class, &levels, (alpha, beta), h, v0));

    let bound = request.bound;
    let mut certificates = Vec::with_capacity(3);
    let prop3_verdict = match (&uncovered, v0 > analysis.speed_bound) {
        _ if !analysis.verdict.is_certified() => analysis.verdict.clone(),
        (_, true) => Verdict::Violated {
            reason: format!(
                "the initial-speed bound v₀ = {} m/s exceeds v̄ = {} m/s: Prop. 1 needs \
                 ‖q̇(0)‖ ≤ v̄",
                Shown(v0),
                Shown(analysis.speed_bound)
            ),
        },
        (Some(cover), false) => Verdict::Inconclusive {
            reason: not_covered(class, cover),
        },
        (None, false) => Verdict::Certified,
    };
    certificates.push(CertificateResult {
        source: EpsilonSource::Prop3,
        epsilon: Some(analysis.epsilon),
        admitted: EpsilonSource::Prop3.admitted_by(bound),
        verdict: prop3_verdict,
    });
    let peak_source = match request.control_step {
        None => EpsilonSource::Peak,
        Some(_) => EpsilonSource::PeakAtDesign,
    };
    certificates.push(CertificateResult {
        source: peak_source,
        epsilon: peak.as_ref().map(|p| p.epsilon_pp),
        admitted: peak_source.admitted_by(bound),
        verdict: match (&peak, &uncovered) {
            (None, _) => Verdict::Inconclusive {
                reason: "its gains leave its domain".into(),
            },
            (Some(p), Some(cover)) if p.verdict.is_certified() => Verdict::Inconclusive {
                reason: not_covered(class, cover),
            },
            (Some(p), _) => p.verdict.clone(),
        },
    });
    if let Some(hp) = &held_peak {
        certificates.push(CertificateResult {
            source: EpsilonSource::SampledPeak,
            epsilon: hp.epsilon,
            admitted: EpsilonSource::SampledPeak.admitted_by(bound),
            verdict: hp.verdict.clone(),
        });
    }
    if bound == Bound::Invariant {
        let excess = hold.map(|c| c.hold_excess);
        certificates.push(invariant_certificate(
            &designed,
            &levels,
            (alpha, beta),
            (v0, excess),
            opts,
        ));
    }
    // The least certified admitted ε; the earlier certificate on a tie.
    let tracking_bound = certificates
        .iter()
        .filter(|c| c.admitted && c.verdict.is_certified())
        .filter_map(|c| c.epsilon.map(|epsilon| (c.source, epsilon)))
        .reduce(|a, b| if b.1 < a.1 { b } else { a })
        .map(|(source, epsilon)| TrackingBound {
            certificate: source,
            epsilon,
        });
    let verdict = match tracking_bound {
        Some(_) => Verdict::Certified,
        None => refusal(&certificates),
    };
    ClassDecision {
        source: gained.source,
        objective: gained.objective,
        analysis: Some(analysis),
        levels: Some(levels),
        design_disturbance: dd,
        hold,
        iterations: gained.iterations,
        no_design: None,
        peak,
        held_peak,
        prop3_design: gained.prop3_design,
        peak_design: gained.peak_design,
        certificates,
        reversal_limit: reversal_limit(class),
        tracking_bound,
        verdict,
        notes: gained.notes,
    }
}

/// The invariant set of the loop at gains `(α, β)` with the controller's `levels`
/// (built for Δ_d, the class `designed` for it), for starts ‖q̇(0)‖ ≤ v₀, at the
/// worst disturbance Δ + δ_h where the loop is held (`excess` = δ_h).
fn invariant_certificate(
    designed: &VehicleClass,
    levels: &SaturationLevels,
    (alpha, beta): (Real, Real),
    (v0, excess): (Real, Option<Real>),
    opts: &DesignOptions,
) -> CertificateResult {
    let delta = match excess {
        Some(e) => (point(designed.disturbance_bound()) + point(e)).sup(),
        None => designed.disturbance_bound(),
    };
    let tracker = TrackerLoop::new(designed, levels, alpha, beta).with_disturbance_bound(delta);
    let source = EpsilonSource::InvariantSet;
    if excess.is_some() && tracker.speed_cap(v0).is_none() {
        return CertificateResult {
            source,
            epsilon: None,
            admitted: true,
            verdict: Verdict::Inconclusive {
                reason: format!(
                    "the hold's excess δ_h is derived for ‖q̇‖ ≤ v̄, which Prop. 1 gives at \
                     Δ + δ_h = {} m/s² only when β ε̄ ≤ α v̄ − (Δ + δ_h) (design the gains and \
                     levels for Δ + δ_h)",
                    Shown(delta)
                ),
            },
        };
    }
    let (set, decision) = certify_set(&tracker, v0, opts.invariant_budget);
    CertificateResult {
        source,
        epsilon: set
            .filter(|_| decision.is_certified())
            .map(|s| s.error_bound().sup()),
        admitted: true,
        verdict: decision.verdict(v0),
    }
}

/// Why no admitted certificate holds: one certificate's own verdict, or every
/// admitted one's reason (violated only when every one is).
fn refusal(certificates: &[CertificateResult]) -> Verdict {
    let admitted: Vec<&CertificateResult> = certificates.iter().filter(|c| c.admitted).collect();
    if let [only] = admitted.as_slice() {
        return only.verdict.clone();
    }
    let reasons: Vec<String> = admitted
        .iter()
        .map(|c| {
            format!(
                "{}: {}",
                c.source.short_label(),
                c.verdict.reason().unwrap_or("")
            )
        })
        .collect();
    let lead = if admitted.len() == 2 {
        "neither certificate holds"
    } else {
        "no certificate holds"
    };
    let reason = format!("{lead}: {}", reasons.join("; "));
    if admitted
        .iter()
        .all(|c| matches!(c.verdict, Verdict::Violated { .. }))
    {
        Verdict::Violated { reason }
    } else {
        Verdict::Inconclusive { reason }
    }
}

/// Why gains that satisfy (9) for Δ_d do not cover their hold.
fn not_covered(class: &VehicleClass, cover: &HoldCoverage) -> String {
    format!(
        "the gains are not proven to cover the zero-order hold at h = {} s: holding (8) \
         adds up to δ_h ≤ {} m/s² to the disturbance, and Δ + δ_h (Δ = {} m/s²) is not \
         proven within Δ_d = {} m/s², the disturbance bound the gains and saturation \
         levels were designed for: optimise them for the hold, or check them for a larger \
         Δ_d",
        Shown(cover.control_step),
        directed(cover.hold_excess, 7, Rounding::Up),
        Shown(class.disturbance_bound()),
        Shown(cover.design_disturbance),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotorcraft() -> VehicleClass {
        VehicleClass::for_test(12.5, 0.0, 0.0, 0.5)
    }

    fn decide_for(request: ClassRequest) -> ClassDecision {
        decide_class(&request, &DesignOptions::default())
    }

    #[test]
    fn best_is_the_better_certified_of_the_two_designs() {
        for h in [None, Some(1e-3), Some(2e-2)] {
            let at = |bound| {
                decide_for(ClassRequest {
                    control_step: h,
                    ..ClassRequest::optimal(rotorcraft(), bound)
                })
            };
            let (prop3, peak, best) = (at(Bound::Prop3), at(Bound::Peak), at(Bound::Best));
            // Under `best` each design is judged by every certificate, so neither
            // bound alone can beat it, and its gains are one of the two designs'.
            let best_eps = best.epsilon().unwrap();
            for other in [&prop3, &peak] {
                assert!(other.epsilon().is_none_or(|e| best_eps <= e), "{h:?}");
            }
            let from = match best.objective {
                Some(GainObjective::Prop3) => &prop3,
                _ => &peak,
            };
            assert_eq!(best.gains(), from.gains(), "{h:?}");
            // Prop. 3 alone admits Prop. 3 alone; the peak bound the peak
            // certificates; every certificate is evaluated whatever the bound.
            assert!(
                prop3
                    .certificates
                    .iter()
                    .all(|c| c.admitted == (c.source == EpsilonSource::Prop3))
            );
            assert!(
                peak.certificates
                    .iter()
                    .all(|c| c.admitted != (c.source == EpsilonSource::Prop3))
            );
            assert_eq!(best.certificates.len(), if h.is_some() { 3 } else { 2 });
        }
    }

    #[test]
    fn the_invariant_bound_admits_the_invariant_set_alone_and_best_never_computes_it() {
        // The paper's Sec. VI gains: outside both linear certificates.
        let class = rotorcraft();
        let given = |bound| ClassRequest {
            gains: GainRequest::Given {
                alpha: 8.9,
                beta: 80.0,
                lambda: None,
            },
            ..ClassRequest::optimal(class, bound)
        };
        let best = decide_for(given(Bound::Best));
        assert!(!best.verdict.is_certified());
        assert!(
            best.certificates
                .iter()
                .all(|c| c.source != EpsilonSource::InvariantSet)
        );
        let inv = decide_for(given(Bound::Invariant));
        let bound = inv
            .tracking_bound
            .expect("the invariant set certifies the paper's gains");
        assert_eq!(bound.certificate, EpsilonSource::InvariantSet);
        // Every other certificate is evaluated, and none is admitted.
        assert!(
            inv.certificates
                .iter()
                .all(|c| c.admitted == (c.source == EpsilonSource::InvariantSet))
        );
        // The same set as the module's own search and decision on this loop.
        let levels = inv.levels.unwrap();
        let tracker = TrackerLoop::new(&class, &levels, 8.9, 80.0);
        let (set, decision) = certify_set(&tracker, 0.0, DesignOptions::default().invariant_budget);
        assert!(decision.is_certified());
        assert_eq!(bound.epsilon, set.unwrap().error_bound().sup());
    }

    #[test]
    fn without_a_held_design_the_fallback_is_the_request_s() {
        // At 2 Hz no gains cover the hold of the 2 kg rotorcraft.
        let request = |fallback| ClassRequest {
            control_step: Some(0.5),
            fallback,
            ..ClassRequest::optimal(rotorcraft(), Bound::Prop3)
        };
        let refused = decide_for(request(HeldFallback::Refuse));
        assert!(refused.analysis.is_none() && refused.no_design.is_some());
        assert!(!refused.verdict.is_certified());
        let continuous = decide_for(request(HeldFallback::Continuous));
        let design = optimise(&rotorcraft(), &DesignOptions::default()).unwrap();
        assert_eq!(continuous.gains(), Some(design.analysis.gains));
        assert_eq!(continuous.notes.len(), 1, "{:?}", continuous.notes);
        assert!(continuous.notes[0].contains("no gains cover the zero-order hold"));
        assert!(!continuous.hold.unwrap().covered);
        assert!(!continuous.verdict.is_certified());
    }

    #[test]
    fn given_gains_whose_hold_is_not_covered_are_bounded_by_the_held_loop_alone() {
        // α = 5, β = 20 at 50 Hz (issue 24: the sim judged them by the continuous
        // peak certificate, which does not cover this hold).
        let request = ClassRequest {
            gains: GainRequest::Given {
                alpha: 5.0,
                beta: 20.0,
                lambda: None,
            },
            control_step: Some(0.02),
            ..ClassRequest::optimal(rotorcraft(), Bound::Best)
        };
        let d = decide_for(request.clone());
        assert!(!d.hold.unwrap().covered);
        let certified: Vec<EpsilonSource> = d
            .certificates
            .iter()
            .filter(|c| c.verdict.is_certified())
            .map(|c| c.source)
            .collect();
        assert_eq!(certified, [EpsilonSource::SampledPeak]);
        // Independently: the held loop's certificate at the gains and the levels
        // built for Δ.
        let levels = saturation_levels(12.5, 0.0, 5.0, 20.0);
        let held = analyse_held_peak(&rotorcraft(), &levels, (5.0, 20.0), 0.02, 0.0);
        assert_eq!(d.epsilon(), held.epsilon);
        assert_eq!(
            d.tracking_bound.unwrap().certificate,
            EpsilonSource::SampledPeak
        );
        // From a moving start the held loop's certificate does not apply.
        let moving = decide_for(ClassRequest {
            initial_speed: 0.05,
            ..request
        });
        assert_eq!(moving.tracking_bound, None);
    }
}
