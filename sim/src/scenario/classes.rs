//! Class resolution: each class's gains (given, or designed for the control
//! rate's hold), their Prop. 3 analysis and hold coverage, and the design cache
//! that lets a campaign design each class once.

use serde::Serialize;
use tether_design::{
    Bound, ClassParams, ClassRequest, DesignOptions, EpsilonSource, GainRequest, HeldFallback,
    HoldCoverage, Rounding, Shown, VehicleClass, analyse_peak_sharp, decide_class, directed,
};

use super::file::ClassFile;
use super::validate::finite_positive;
use crate::Real;
use crate::controllers::{PlannerGains, TrackerGains};
use crate::error::ScenarioError;
use crate::model::ClassModel;

/// Class designs shared between builds: a class with the same parameters is
/// designed (or analysed) once. Campaigns build thousands of scenarios from a few
/// classes, and a design costs milliseconds. Under Prop. 3 alone the design does
/// not depend on v₀, so every v₀ shares it; the certificates reported beside it
/// are evaluated again for each v₀ (analyses, not designs).
#[derive(Debug, Default)]
pub struct DesignCache {
    designs: std::sync::Mutex<std::collections::HashMap<ClassKey, ResolvedClass>>,
}

/// A class's parameters, bit for bit (so equal keys mean equal designs).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(super) struct ClassKey {
    pub(super) name: String,
    pub(super) numbers: [u64; 7],
    pub(super) design_disturbance: Option<u64>,
    pub(super) gains: Option<(u64, u64)>,
    pub(super) bound: Bound,
    pub(super) initial_speed: u64,
}

impl ClassKey {
    fn of(c: &ClassFile, h: Real, bound: Bound, initial_speed: Real) -> Option<Self> {
        let gains = match (c.alpha, c.beta) {
            (None, None) => None,
            (Some(a), Some(b)) => Some((a.to_bits(), b.to_bits())),
            _ => return None,
        };
        Some(Self {
            name: c.name.clone(),
            numbers: [
                c.accel_bound,
                c.disturbance_bound,
                c.desired_speed_bound,
                c.planner_speed,
                c.sigma,
                c.gamma,
                h,
            ]
            .map(Real::to_bits),
            design_disturbance: c.design_disturbance_bound.map(Real::to_bits),
            gains,
            bound,
            // Only the peak certificate depends on v₀: under Prop. 3 alone every
            // v₀ resolves alike (the cached copy is given its own v₀), so a
            // campaign that draws each case's start speed still designs once.
            initial_speed: match bound {
                Bound::Prop3 => 0,
                _ => initial_speed.to_bits(),
            },
        })
    }
}

impl DesignCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// How many class designs it holds.
    pub fn len(&self) -> usize {
        self.designs.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub(super) fn resolve(
        &self,
        k: usize,
        c: &ClassFile,
        h: Real,
        bound: Bound,
        initial_speed: Real,
    ) -> Result<ResolvedClass, ScenarioError> {
        let Some(key) = ClassKey::of(c, h, bound, initial_speed) else {
            return resolve_class(k, c, h, bound, initial_speed);
        };
        let lock = || self.designs.lock().unwrap_or_else(|e| e.into_inner());
        let found = lock().get(&key).cloned();
        let mut resolved = match found {
            Some(found) => found,
            None => {
                // Designed outside the lock: two threads may both design a new
                // class, and get the same answer.
                let resolved = decide_resolved(k, c, h, bound, initial_speed)?;
                lock().insert(key, resolved.clone());
                resolved
            }
        };
        resolved.reassess_for(initial_speed);
        Ok(resolved)
    }
}

impl ResolvedClass {
    /// Under Prop. 3 alone, one answer serves every v₀ (see [`resolve_class`]): the
    /// peak certificates reported beside it are evaluated for this one.
    fn reassess_for(&mut self, initial_speed: Real) {
        if self.initial_speed.to_bits() == initial_speed.to_bits() {
            return;
        }
        self.initial_speed = initial_speed;
        self.bounds.peak = peak_epsilon(
            &self.params,
            self.hold.design_disturbance,
            (self.model.tracker.alpha, self.model.tracker.beta),
            initial_speed,
        );
        // The held loop's own certificate is for a start at rest.
        if initial_speed > 0.0 {
            self.bounds.held_peak = None;
        }
    }
}

/// The peak certificate's ε_pp for a class of `params` designed for Δ_d = `dd`
/// at `gains`, from starts no faster than `v0` (m/s), where certified: the class
/// decision's peak certificate (the sharp moving-start bound).
fn peak_epsilon(params: &ClassParams, dd: Real, gains: (Real, Real), v0: Real) -> Option<Real> {
    let designed = VehicleClass::new(*params, "")
        .ok()?
        .with_disturbance_bound(dd)
        .ok()?;
    analyse_peak_sharp(&designed, gains.0, gains.1, v0)
        .ok()
        .filter(|p| p.verdict.is_certified())
        .map(|p| p.epsilon_pp)
}

/// An upper bound as messages print it: six digits, rounded up.
pub(super) fn up(x: Real) -> String {
    directed(x, 6, Rounding::Up)
}

/// A class's certified bounds on ‖q − p‖ at its gains, m: Prop. 3's ε and the
/// peak certificate's ε_pp (for the class's v₀), where each holds, and the
/// reversal limit ω²/(μ − Δ) that no tracker with ‖u‖ ≤ μ beats.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct TrackingBounds {
    /// Prop. 3's ε, m, where (9) holds.
    pub prop3: Option<Real>,
    /// The peak certificate's ε_pp, m, where it holds (for the loop held at the
    /// control rate, of the class designed for Δ_d and only where the hold is
    /// covered).
    pub peak: Option<Real>,
    /// The held loop's own peak certificate's ε_h, m, where it holds (from rest).
    pub held_peak: Option<Real>,
    /// ω²/(μ − Δ), m (lower end).
    pub reversal_limit: Real,
}

impl TrackingBounds {
    /// The bounds a class decision certifies at its gains, admitted by the
    /// scenario's bound or not.
    pub(super) fn of(decision: &tether_design::ClassDecision) -> Self {
        Self {
            prop3: decision
                .analysis
                .as_ref()
                .filter(|a| a.verdict.is_certified())
                .map(|a| a.epsilon),
            peak: decision
                .peak
                .as_ref()
                .filter(|p| p.verdict.is_certified())
                .map(|p| p.epsilon_pp),
            held_peak: decision.certified(tether_design::EpsilonSource::SampledPeak),
            reversal_limit: decision.reversal_limit,
        }
    }
}

/// A class resolved: its model plus its certified ε (if its gains are certified).
#[derive(Debug, Clone)]
pub(super) struct ResolvedClass {
    pub(super) model: ClassModel,
    pub(super) params: ClassParams,
    /// The smallest certified bound on ‖q − p‖ the scenario's bound admits, m.
    pub(super) certified_epsilon: Option<Real>,
    /// The certificate that proved it.
    pub(super) certificate: Option<EpsilonSource>,
    /// v₀, the initial-speed bound the peak certificate was evaluated for, m/s
    /// (the start checks hold every vehicle of the class to it).
    pub(super) initial_speed: Real,
    /// Whether the gains and saturation levels cover the zero-order hold.
    pub(super) hold: HoldCoverage,
    /// Every certified bound on ‖q − p‖ at the gains, admitted by the
    /// scenario's `bound` or not, beside the reversal limit.
    pub(super) bounds: TrackingBounds,
    /// Why the guarantee does not cover this class (its gains, or its hold).
    pub(super) notes: Vec<String>,
}

/// Resolves class `k` for a loop with control period `h` (s) under `bound`: the
/// design crate's class decision ([`decide_class`]) of its gains (given, or optimal
/// for the held loop; without a held design, the continuous one, judged by the held
/// loop's certificates, with a note), for vehicles that start no faster than
/// `initial_speed` (m/s), and the class's model for the engine.
pub(super) fn resolve_class(
    k: usize,
    c: &ClassFile,
    h: Real,
    bound: Bound,
    initial_speed: Real,
) -> Result<ResolvedClass, ScenarioError> {
    let mut resolved = decide_resolved(k, c, h, bound, initial_speed)?;
    resolved.reassess_for(initial_speed);
    Ok(resolved)
}

/// [`resolve_class`] before the certificates beside are evaluated for v₀ (what
/// the cache shares).
fn decide_resolved(
    k: usize,
    c: &ClassFile,
    h: Real,
    bound: Bound,
    initial_speed: Real,
) -> Result<ResolvedClass, ScenarioError> {
    let prefix = format!("class[{k}].");
    let params = c.params();
    let vehicle = VehicleClass::new(params, &prefix)?;
    let dd_field = format!("{prefix}design_disturbance_bound");
    let given_dd = match c.design_disturbance_bound {
        None => None,
        Some(dd) => {
            if !(dd.is_finite() && dd >= c.disturbance_bound) {
                return Err(ScenarioError::invalid(
                    dd_field,
                    format!(
                        "Δ_d = {} must be finite and at least disturbance_bound = {} (m/s²)",
                        Shown(dd),
                        Shown(c.disturbance_bound)
                    ),
                ));
            }
            vehicle
                .with_disturbance_bound(dd)
                .map_err(|e| ScenarioError::invalid(&dd_field, e.to_string()))?;
            Some(dd)
        }
    };
    let gains = match (c.alpha, c.beta) {
        (None, None) => GainRequest::Optimal,
        (Some(a), Some(b)) => GainRequest::Given {
            alpha: finite_positive(&format!("{prefix}alpha"), a, "α (1/s)")?,
            beta: finite_positive(&format!("{prefix}beta"), b, "β (1/s²)")?,
            lambda: None,
        },
        _ => {
            return Err(ScenarioError::invalid(
                format!("{prefix}alpha"),
                "give both alpha and beta, or neither (for the optimal gains)",
            ));
        }
    };
    // Under Prop. 3 alone the answer does not depend on v₀ but for Prop. 1's start,
    // ‖q̇(0)‖ ≤ v̄, which is a hypothesis of the run: the start checks report a
    // faster start (exit 2 without --force), as for any start hypothesis, so the
    // class is decided from rest and its radii stay Prop. 3's.
    let request = ClassRequest {
        class: vehicle,
        gains,
        control_step: Some(h),
        design_disturbance: given_dd,
        initial_speed: if bound == Bound::Prop3 {
            0.0
        } else {
            initial_speed
        },
        bound,
        fallback: HeldFallback::Continuous,
    };
    let decision = decide_class(&request, &DesignOptions::default());
    if let Some(no) = &decision.no_design {
        return Err(ScenarioError::invalid(
            format!("class[{k}]"),
            format!(
                "no optimal gains exist ({}); give alpha and beta to simulate anyway",
                no.reason()
            ),
        ));
    }
    let g = decision
        .gains()
        .expect("a decision with a design has gains");
    let hold = decision.hold.expect("a held loop's decision has its hold");
    let mut notes: Vec<String> = decision
        .notes
        .iter()
        .map(|n| format!("class `{}`: {n}", c.name))
        .collect();
    if decision.tracking_bound.is_none() {
        notes.push(format!(
            "class `{}`: its gains are not certified: {}",
            c.name,
            decision.verdict.reason().unwrap_or("")
        ));
    }
    let model = ClassModel {
        name: c.name.clone(),
        accel_bound: c.accel_bound,
        disturbance_bound: c.disturbance_bound,
        tracker: TrackerGains::new(g.alpha, g.beta, c.accel_bound, decision.design_disturbance),
        planner: PlannerGains {
            planner_speed: c.planner_speed,
            sigma: c.sigma,
            gamma: c.gamma,
        },
        epsilon: Real::NAN, // set once the ε rule is known
    };
    Ok(ResolvedClass {
        model,
        params,
        certified_epsilon: decision.epsilon(),
        certificate: decision.tracking_bound.map(|t| t.certificate),
        initial_speed: request.initial_speed,
        hold,
        bounds: TrackingBounds::of(&decision),
        notes,
    })
}

pub(super) fn class_index(
    classes: &[ResolvedClass],
    name: Option<&str>,
    field: &str,
) -> Result<usize, ScenarioError> {
    match name {
        Some(n) => classes
            .iter()
            .position(|c| c.model.name == n)
            .ok_or_else(|| {
                let known: Vec<&str> = classes.iter().map(|c| c.model.name.as_str()).collect();
                ScenarioError::invalid(
                    field,
                    format!("no class named `{n}` (classes: {})", known.join(", ")),
                )
            }),
        None if classes.len() == 1 => Ok(0),
        None => Err(ScenarioError::invalid(
            field,
            "several classes exist: name one",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(alpha: Option<Real>) -> ClassFile {
        ClassFile {
            name: "c".into(),
            accel_bound: 12.5,
            disturbance_bound: 0.0,
            desired_speed_bound: 0.0,
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
            alpha,
            beta: alpha.map(|_| 80.0),
            design_disturbance_bound: None,
        }
    }

    #[test]
    fn a_class_is_designed_for_its_control_rate_once() {
        let cache = DesignCache::new();
        assert!(cache.is_empty());
        let fast = cache
            .resolve(0, &class(None), 1e-3, Bound::Prop3, 0.0)
            .unwrap();
        let again = cache
            .resolve(0, &class(None), 1e-3, Bound::Prop3, 0.0)
            .unwrap();
        assert_eq!(cache.len(), 1, "designed once");
        let slow = cache
            .resolve(0, &class(None), 5e-3, Bound::Prop3, 0.0)
            .unwrap();
        assert_eq!(cache.len(), 2, "another rate, another design");
        assert_eq!(fast.model.tracker, again.model.tracker);
        assert!(fast.hold.covered && slow.hold.covered);
        // A slower loop is designed for a larger Δ_d and pays with a larger ε.
        assert!(slow.hold.design_disturbance > fast.hold.design_disturbance);
        assert!(slow.certified_epsilon.unwrap() > fast.certified_epsilon.unwrap());
        assert_ne!(
            ClassKey::of(&class(None), 1e-3, Bound::Prop3, 0.0),
            ClassKey::of(&class(None), 5e-3, Bound::Prop3, 0.0)
        );
        // Another bound, another design.
        let peak = cache
            .resolve(0, &class(None), 1e-3, Bound::Peak, 0.0)
            .unwrap();
        assert_eq!(cache.len(), 3);
        assert!(matches!(
            peak.certificate,
            Some(EpsilonSource::PeakAtDesign | EpsilonSource::SampledPeak)
        ));
        assert!(peak.hold.covered);
        assert!(peak.certified_epsilon.unwrap() < 0.5 * fast.certified_epsilon.unwrap());
    }

    #[test]
    fn under_prop_3_every_initial_speed_shares_one_design() {
        let cache = DesignCache::new();
        let slow = cache
            .resolve(0, &class(None), 1e-3, Bound::Prop3, 0.0)
            .unwrap();
        let fast = cache
            .resolve(0, &class(None), 1e-3, Bound::Prop3, 0.3)
            .unwrap();
        assert_eq!(cache.len(), 1, "v₀ does not enter Prop. 3");
        // Each copy carries its own v₀, and is what an uncached resolution gives.
        let direct = resolve_class(0, &class(None), 1e-3, Bound::Prop3, 0.3).unwrap();
        assert_eq!((slow.initial_speed, fast.initial_speed), (0.0, 0.3));
        assert_eq!(fast.model.tracker, direct.model.tracker);
        assert_eq!(
            fast.certified_epsilon.map(Real::to_bits),
            direct.certified_epsilon.map(Real::to_bits)
        );
        assert_eq!(fast.initial_speed, direct.initial_speed);
        assert_eq!(fast.notes, direct.notes);
        // The peak certificate depends on v₀: one design per v₀.
        for v0 in [0.0, 0.1] {
            cache
                .resolve(0, &class(None), 1e-3, Bound::Best, v0)
                .unwrap();
        }
        assert_eq!(cache.len(), 3);
    }

    #[test]
    fn under_the_peak_bound_a_moving_class_gets_gains_designed_for_its_initial_speed() {
        // From rest the peak-optimal gains sit on ε_pp = ε̄: at v₀ = 0.1 m/s they
        // are not certified, so the class is designed for v₀ (and cached per v₀).
        let cache = DesignCache::new();
        let h = 1e-3;
        let rest = cache.resolve(0, &class(None), h, Bound::Peak, 0.0).unwrap();
        let moving = cache.resolve(0, &class(None), h, Bound::Peak, 0.1).unwrap();
        assert_eq!(cache.len(), 2);
        // From v₀ > 0 the held loop's own certificate (from rest) does not apply.
        assert_eq!(moving.certificate, Some(EpsilonSource::PeakAtDesign));
        assert!(
            moving.hold.covered && moving.notes.is_empty(),
            "{:?}",
            moving.notes
        );
        assert!(moving.certified_epsilon.unwrap() > rest.certified_epsilon.unwrap());
        // The gains are the design crate's for v₀, and certified at v₀.
        let vehicle = VehicleClass::new(class(None).params(), "").unwrap();
        let opts = DesignOptions::default();
        let d = tether_design::optimise_peak_sampled(&vehicle, &opts, h, 0.1).unwrap();
        let t = moving.model.tracker;
        assert_eq!(
            (t.alpha, t.beta),
            (d.design.analysis.alpha, d.design.analysis.beta)
        );
        // Bounded by the sharp moving-start bound, never above the design's own.
        let sharp = peak_epsilon(
            &moving.params,
            moving.hold.design_disturbance,
            (t.alpha, t.beta),
            0.1,
        );
        assert_eq!(moving.certified_epsilon, sharp);
        assert!(sharp.unwrap() <= d.design.analysis.epsilon_pp);
        // The gains from rest, at v₀ = 0.1, are not certified by the sum of the
        // suprema (they sit on its edge ε_pp = ε̄).
        let r = rest.model.tracker;
        let designed = vehicle
            .with_disturbance_bound(rest.hold.design_disturbance)
            .unwrap();
        let summed = tether_design::analyse_peak(&designed, r.alpha, r.beta, 0.1).unwrap();
        assert!(!summed.verdict.is_certified());
    }

    #[test]
    fn given_gains_that_prop_3_does_not_certify_carry_a_note() {
        // The paper's α = 8.9, β = 80: (9) fails for every λ.
        let r = resolve_class(0, &class(Some(8.9)), 1e-3, Bound::Prop3, 0.0).unwrap();
        assert_eq!(r.certified_epsilon, None);
        assert!(!r.hold.covered);
        assert!(
            r.notes
                .iter()
                .any(|n| n.contains("its gains are not certified: (9) fails"))
        );
        // Half the gains: refused.
        let mut half = class(Some(8.9));
        half.beta = None;
        assert!(resolve_class(0, &half, 1e-3, Bound::Prop3, 0.0).is_err());
        // The peak certificate says nothing for them either: they saturate.
        let r = resolve_class(0, &class(Some(8.9)), 1e-3, Bound::Best, 0.0).unwrap();
        assert_eq!(r.certified_epsilon, None);
        assert!(r.notes.iter().any(|n| n.contains("no certificate holds")));
    }
}
