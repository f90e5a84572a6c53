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
//! for the hold with [`HoldCoverage`](crate::HoldCoverage).

use serde::Serialize;

use crate::Real;
use crate::analysis::Verdict;
use crate::bound::{Bound, EpsilonSource, TrackingBound};
use crate::decision::{ClassDecision, ClassRequest, GainRequest, HeldFallback, decide_class};
use crate::enclosure::point;
use crate::optimise::DesignOptions;
use crate::params::{Team, TeamClass, Variant};
use crate::printing::{Print, in_order};
use crate::printing::{Rounding, directed};

/// The design of one class of a team: its name and count, and the class decision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassReport {
    /// The class name.
    pub name: String,
    /// How many vehicles.
    pub count: u64,
    /// The answer about the class ([`decide_class`]).
    #[serde(flatten)]
    pub decision: ClassDecision,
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
    pub radii_certificate: Option<EpsilonSource>,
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

/// How a team's classes are held.
struct Control {
    /// h, s, for a held loop.
    control_step: Option<Real>,
    /// Δ_d of given gains (None: the class's Δ).
    design_disturbance: Option<Real>,
}

/// One class of a team, decided: its gains (given, or optimal under the team's
/// bound), for its v₀, for the team's loop.
fn class_report(class: &TeamClass, opts: &DesignOptions, control: &Control) -> ClassReport {
    let gains = match class.gains {
        Some((alpha, beta, lambda)) => GainRequest::Given {
            alpha,
            beta,
            lambda,
        },
        None => GainRequest::Optimal,
    };
    let request = ClassRequest {
        class: class.vehicle,
        gains,
        control_step: control.control_step,
        design_disturbance: control.design_disturbance,
        initial_speed: class.initial_speed,
        bound: opts.bound,
        fallback: HeldFallback::Continuous,
    };
    ClassReport {
        name: class.name.clone(),
        count: class.count,
        decision: decide_class(&request, opts),
    }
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
    /// must cover the hold ([`HoldCoverage`](crate::HoldCoverage)).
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
            // The caller's Δ_d for the class, else the team file's.
            let control = Control {
                control_step,
                design_disturbance: design_disturbance
                    .get(k)
                    .copied()
                    .flatten()
                    .or(c.design_disturbance),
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
                .decision
                .tracking_bound
                .is_some_and(|b| b.certificate != EpsilonSource::Prop3);
            c.decision.analysis.as_ref().map(|a| {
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
            c.decision
                .verdict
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
    let largest = report
        .classes
        .iter()
        .filter_map(|c| c.decision.tracking_bound)
        .fold(None, |acc: Option<TrackingBound>, b| match acc {
            Some(a) if a.epsilon >= b.epsilon => Some(a),
            _ => Some(b),
        });
    let eps = largest.map_or(0.0, |b| b.epsilon);
    let radii = GuaranteeRadii::new(r, team.sensing_radius, team.variant, eps);
    report.max_epsilon = report
        .classes
        .iter()
        .map(|c| {
            c.decision
                .analysis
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
                        Some(EpsilonSource::Prop3) | None => String::new(),
                        Some(source) => format!(", by {}", source.label()),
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
    use crate::optimise_peak::optimise_peak;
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
    fn a_held_team_covers_its_hold_and_given_gains_are_judged_by_the_held_loop() {
        let opts = DesignOptions {
            bound: Bound::Prop3,
            ..DesignOptions::default()
        };
        let h = 1e-2;
        let held = TeamReport::held(&team(Some(6.0), Dimension::Two, None), &opts, h, &[]);
        assert!(held.verdict.is_certified(), "{:?}", held.verdict);
        assert_eq!(held.control_step, Some(h));
        let class = &held.classes[0].decision;
        let cover = class.hold.expect("a held class reports its hold");
        assert!(cover.covered && cover.design_disturbance >= cover.hold_excess);
        // A slower loop pays with a larger ε than continuous control.
        let continuous = design_team(&team(Some(6.0), Dimension::Two, None), &opts);
        assert!(held.max_epsilon > continuous.max_epsilon);
        // Given gains designed for Δ = 0 cannot cover any hold: δ_h > 0, so Prop. 3
        // does not bound them.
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
        // Under `best` the held loop's own certificate judges the uncovered gains:
        // it models the hold exactly.
        let best = DesignOptions {
            bound: Bound::Best,
            ..DesignOptions::default()
        };
        let judged = TeamReport::held(&team(Some(6.0), Dimension::Two, given), &best, h, &[]);
        let c = &judged.classes[0].decision;
        assert!(!c.hold.unwrap().covered);
        assert_eq!(judged.radii_certificate, Some(EpsilonSource::SampledPeak));
        assert_eq!(judged.radii_epsilon, c.held_peak.as_ref().unwrap().epsilon);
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
        let a = prop3.classes[0].decision.analysis.as_ref().unwrap();
        assert_eq!(prop3.max_epsilon, Some(a.epsilon));
        assert_eq!(prop3.radii_epsilon, Some(a.epsilon));
        assert_eq!(prop3.radii_certificate, Some(EpsilonSource::Prop3));
        assert_eq!(
            prop3.min_sensing_radius,
            Some(GuaranteeRadii::new(0.3, None, Variant::Communicated, a.epsilon).least_sensing)
        );
        // Peak: the peak-optimal gains, below ε_pp at Prop. 3's gains and above the
        // reversal limit.
        let at_prop3_gains = prop3.classes[0].decision.peak.as_ref().unwrap().epsilon_pp;
        let optimum = peak.radii_epsilon.unwrap();
        assert!(optimum < at_prop3_gains && at_prop3_gains < a.epsilon);
        assert_eq!(peak.radii_certificate, Some(EpsilonSource::Peak));
        assert!(optimum >= peak.classes[0].decision.reversal_limit);
        // Best: the better of the two designs (here the peak certificate's), with
        // Prop. 3's beside it.
        let b = &best.classes[0].decision;
        assert_eq!(b.objective, Some(crate::GainObjective::Peak));
        assert_eq!(best.radii_epsilon, Some(optimum));
        assert_eq!(b.gains(), peak.classes[0].decision.gains());
        assert_eq!(best.radii_certificate, Some(EpsilonSource::Peak));
        assert_eq!(best.initial_speed_bounds[0].1, 0.0);
        assert_eq!(
            b.prop3_design.as_ref().map(|d| d.analysis.gains),
            Some(a.gains)
        );
    }

    #[test]
    fn the_initial_speed_bound_enters_the_peak_certificate_and_prop_1() {
        let with_v0 = |v0, bound| {
            let opts = DesignOptions {
                bound,
                ..DesignOptions::default()
            };
            let mut t = team(None, Dimension::Two, None);
            t.classes[0].initial_speed = v0;
            design_team(&t, &opts)
        };
        let (rest, moving) = (with_v0(0.0, Bound::Best), with_v0(0.05, Bound::Best));
        assert!(rest.verdict.is_certified() && moving.verdict.is_certified());
        let c = &moving.classes[0].decision;
        let p = c.peak.as_ref().unwrap();
        assert_eq!(p.initial_speed, 0.05);
        // The sharp bound at the gains, never above the sum of the suprema, which
        // adds v₀ sup|h_ed| to the input's part (PEAK.md): re-derived here from the
        // enclosures.
        let g = c.gains().unwrap();
        let summed = crate::peak::analyse_peak(&t_vehicle(), g.alpha, g.beta, 0.05).unwrap();
        let at_rest = crate::peak::analyse_peak(&t_vehicle(), g.alpha, g.beta, 0.0).unwrap();
        let free = crate::impulse::impulse_norms(g.alpha, g.beta)
            .error_per_initial_speed
            .sup();
        let e1 = moving.radii_epsilon.unwrap();
        assert!(e1 <= summed.epsilon_pp, "{e1} {}", summed.epsilon_pp);
        assert!(
            summed.epsilon_pp <= at_rest.epsilon_pp + 0.05 * free * (1.0 + 1e-9),
            "{summed:?} {at_rest:?} {free}"
        );
        assert!(e1 > rest.radii_epsilon.unwrap());
        assert_eq!(moving.radii_certificate, Some(EpsilonSource::Peak));
        assert_eq!(moving.initial_speed_bounds[0].1, 0.05);
        // Faster than v̄ = 0.77 m/s of Prop. 3's gains: outside Prop. 1, so Prop. 3
        // alone certifies nothing, while the peak design for v₀ lowers α until v̄
        // clears it.
        let fast = with_v0(1.0, Bound::Prop3);
        let why = fast.verdict.reason().unwrap_or("");
        assert!(why.contains("v₀ = 1 m/s exceeds v̄"), "{why}");
        assert_eq!(fast.radii_epsilon, None);
        let best = with_v0(1.0, Bound::Best);
        assert!(best.verdict.is_certified(), "{:?}", best.verdict);
        assert_eq!(best.radii_certificate, Some(EpsilonSource::Peak));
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
                let c = &r.classes[0].decision;
                let p = c.peak.as_ref().unwrap();
                assert_eq!(p.initial_speed, v0);
                assert!(p.verdict.is_certified() && v0 < p.speed_bound);
                let designed = &c.peak_design.as_ref().unwrap().analysis;
                assert_eq!((designed.alpha, designed.beta), (p.alpha, p.beta));
                assert!(p.epsilon_pp <= designed.epsilon_pp);
                assert_eq!(r.radii_epsilon, Some(p.epsilon_pp));
                assert_eq!(r.initial_speed_bounds[0].1, v0);
                assert!(p.epsilon_pp > rest.radii_epsilon.unwrap());
                if held.is_none() {
                    let direct = optimise_peak(&t_vehicle(), &opts, v0).unwrap();
                    assert_eq!(direct.analysis, *designed);
                }
            }
        }
    }

    /// The vehicle class of `team`'s first class.
    fn t_vehicle() -> crate::params::VehicleClass {
        team(None, Dimension::Two, None).classes[0].vehicle
    }

    #[test]
    fn a_held_loop_is_bounded_by_the_least_certified_of_its_certificates() {
        let opts = |bound| DesignOptions {
            bound,
            ..DesignOptions::default()
        };
        let h = 1e-3;
        let held = |bound, gains| {
            TeamReport::held(&team(None, Dimension::Two, gains), &opts(bound), h, &[])
        };
        let prop3 = held(Bound::Prop3, None);
        let c = &prop3.classes[0].decision;
        let cover = c.hold.expect("a held class reports its hold");
        assert!(cover.covered);
        // Prop. 3's gains for the hold: ε_pp of the class designed for Δ_d (the
        // levels the tracker runs with) is smaller, and the held loop's own
        // certificate, which needs no Δ_d, smaller still.
        let a = c.analysis.as_ref().unwrap();
        let p = c
            .peak
            .as_ref()
            .expect("the peak certificate at the held gains");
        let levels =
            crate::saturation_levels(12.5, cover.design_disturbance, a.gains.alpha, a.gains.beta);
        assert_eq!((p.alpha, p.beta), (a.gains.alpha, a.gains.beta));
        assert_eq!(p.speed_bound, levels.speed_bound);
        assert_eq!(c.levels, Some(levels));
        assert!(p.verdict.is_certified() && p.epsilon_pp < a.epsilon);
        let sampled = c.certified(EpsilonSource::SampledPeak).unwrap();
        assert!(sampled < p.epsilon_pp, "{sampled} {}", p.epsilon_pp);
        // Best and peak: the peak-optimal gains for the hold, bounded by the least
        // of the peak certificates there.
        for bound in [Bound::Best, Bound::Peak] {
            let r = held(bound, None);
            assert!(r.verdict.is_certified(), "{:?}", r.verdict);
            let c = &r.classes[0].decision;
            assert!(c.hold.unwrap().covered);
            assert_eq!(c.objective, Some(crate::GainObjective::Peak));
            let least = [EpsilonSource::PeakAtDesign, EpsilonSource::SampledPeak]
                .map(|s| c.certified(s).unwrap())
                .into_iter()
                .reduce(Real::min);
            assert_eq!(r.radii_epsilon, least);
            assert!(r.radii_epsilon.unwrap() < sampled);
        }
        // Gains designed for Δ alone do not cover any hold: Prop. 3 and the peak
        // certificate at Δ_d say so, and the held loop's own certificate decides.
        let g = a.gains;
        let given = Some((g.alpha, g.beta, Some(g.lambda)));
        for bound in [Bound::Best, Bound::Peak] {
            let plain = held(bound, given);
            let c = &plain.classes[0].decision;
            for source in [EpsilonSource::Prop3, EpsilonSource::PeakAtDesign] {
                let r = c.certificates.iter().find(|r| r.source == source).unwrap();
                let why = r.verdict.reason().unwrap_or("");
                assert!(
                    why.contains("not proven to cover the zero-order hold"),
                    "{why}"
                );
            }
            assert_eq!(plain.radii_certificate, Some(EpsilonSource::SampledPeak));
        }
    }
}
