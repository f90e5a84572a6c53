//! Class resolution: each class's gains (given, or designed for the control
//! rate's hold), their Prop. 3 analysis and hold coverage, and the design cache
//! that lets a campaign design each class once.

use tether_design::{
    Analysis, Bound, Certificate, ClassParams, DesignOptions, HoldCoverage, NoDesign, Rounding,
    Shown, VehicleClass, analyse_best_lambda, analyse_peak, directed, optimise,
    optimise_peak_moving, optimise_peak_sampled, optimise_sampled, reversal_limit,
};

use super::file::ClassFile;
use super::validate::finite_positive;
use crate::Real;
use crate::controllers::{PlannerGains, TrackerGains};
use crate::engine::ClassModel;
use crate::error::ScenarioError;
use crate::scenario::hypotheses::TrackingBounds;

/// Class designs shared between builds: a class with the same parameters is
/// designed (or analysed) once. Campaigns build thousands of scenarios from a few
/// classes, and a design costs milliseconds.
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
                let resolved = resolve_class(k, c, h, bound, initial_speed)?;
                lock().insert(key, resolved.clone());
                resolved
            }
        };
        if resolved.initial_speed.to_bits() != initial_speed.to_bits() {
            // Shared under Prop. 3 alone: the peak certificate, reported beside
            // it, is for this v₀.
            resolved.initial_speed = initial_speed;
            resolved.bounds.peak = peak_epsilon(
                &resolved.params,
                resolved.hold.design_disturbance,
                (resolved.model.tracker.alpha, resolved.model.tracker.beta),
                initial_speed,
            );
        }
        Ok(resolved)
    }
}

/// The peak certificate's ε_pp for a class of `params` designed for Δ_d = `dd`
/// at `gains`, from starts no faster than `v0` (m/s), where certified.
fn peak_epsilon(params: &ClassParams, dd: Real, gains: (Real, Real), v0: Real) -> Option<Real> {
    let designed = VehicleClass::new(*params, "")
        .ok()?
        .with_disturbance_bound(dd)
        .ok()?;
    analyse_peak(&designed, gains.0, gains.1, v0)
        .ok()
        .filter(|p| p.verdict.is_certified())
        .map(|p| p.epsilon_pp)
}

/// An upper bound as messages print it: six digits, rounded up.
pub(super) fn up(x: Real) -> String {
    directed(x, 6, Rounding::Up)
}

/// A class resolved: its model plus its certified ε (if its gains are certified).
#[derive(Debug, Clone)]
pub(super) struct ResolvedClass {
    pub(super) model: ClassModel,
    pub(super) params: ClassParams,
    /// The smallest certified bound on ‖q − p‖ the scenario's bound admits, m.
    pub(super) certified_epsilon: Option<Real>,
    /// The certificate that proved it.
    pub(super) certificate: Option<Certificate>,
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

/// Resolves class `k` for a loop with control period `h` (s) under `bound`: its
/// gains (given, or optimal for the sampled loop: Prop. 3's, or with
/// [`Bound::Peak`] the peak certificate's), their analyses at the disturbance bound
/// Δ_d they are designed for (the peak certificate's for vehicles that start no
/// faster than `initial_speed`, m/s), the smallest certified bound on ‖q − p‖ the
/// bound admits, and whether Δ_d covers the hold.
pub(super) fn resolve_class(
    k: usize,
    c: &ClassFile,
    h: Real,
    bound: Bound,
    initial_speed: Real,
) -> Result<ResolvedClass, ScenarioError> {
    let prefix = format!("class[{k}].");
    let params = c.params();
    let vehicle = VehicleClass::new(params, &prefix)?;
    let given_dd = match c.design_disturbance_bound {
        None => None,
        Some(dd) => {
            let field = format!("{prefix}design_disturbance_bound");
            if !(dd.is_finite() && dd >= c.disturbance_bound) {
                return Err(ScenarioError::invalid(
                    field,
                    format!(
                        "Δ_d = {} must be finite and at least disturbance_bound = {} (m/s²)",
                        Shown(dd),
                        Shown(c.disturbance_bound)
                    ),
                ));
            }
            Some(dd)
        }
    };
    let designed_as = |dd: Real| {
        vehicle.with_disturbance_bound(dd).map_err(|e| {
            ScenarioError::invalid(format!("{prefix}design_disturbance_bound"), e.to_string())
        })
    };
    let opts = DesignOptions::default();
    let mut notes = Vec::new();
    // Whether a note already says why the class's design does not cover the hold.
    let mut hold_noted = false;
    let no_design = |reason: &str| {
        ScenarioError::invalid(
            format!("class[{k}]"),
            format!("no optimal gains exist ({reason}); give alpha and beta to simulate anyway"),
        )
    };
    // The gains, Δ_d, and Prop. 3's analysis where it certifies them (or why not,
    // for given gains).
    let mut prop3_failure = None;
    let (alpha, beta, dd, prop3): (Real, Real, Real, Option<Analysis>) = match (c.alpha, c.beta) {
        (None, None) if bound == Bound::Peak => {
            // Designed for the class's v₀: the gains from rest sit on the edge
            // ε_pp = ε̄, and any faster start would leave them uncertified.
            let v0 = initial_speed;
            let design = match given_dd {
                Some(dd) => optimise_peak_moving(&designed_as(dd)?, &opts, v0).map(|d| (d, dd)),
                None => optimise_peak_sampled(&vehicle, &opts, h, v0)
                    .map(|s| (s.design, s.design_disturbance))
                    .or_else(|why| {
                        continuous_instead(&mut notes, &mut hold_noted, c, &why);
                        optimise_peak_moving(&vehicle, &opts, v0).map(|d| (d, c.disturbance_bound))
                    }),
            };
            let (d, dd) = design.map_err(|no| no_design(no.reason()))?;
            (d.analysis.alpha, d.analysis.beta, dd, None)
        }
        (None, None) => {
            let design = match given_dd {
                Some(dd) => optimise(&designed_as(dd)?, &opts).map(|d| (d, dd)),
                None => optimise_sampled(&vehicle, &opts, h)
                    .map(|s| (s.design, s.design_disturbance))
                    .or_else(|why| {
                        continuous_instead(&mut notes, &mut hold_noted, c, &why);
                        optimise(&vehicle, &opts).map(|d| (d, c.disturbance_bound))
                    }),
            };
            match design {
                Ok((d, dd)) if d.analysis.verdict.is_certified() => (
                    d.analysis.gains.alpha,
                    d.analysis.gains.beta,
                    dd,
                    Some(d.analysis),
                ),
                Ok(d) => {
                    return Err(ScenarioError::invalid(
                        format!("class[{k}]"),
                        format!(
                            "no certified optimal gains: {}",
                            d.0.analysis.verdict.reason().unwrap_or("")
                        ),
                    ));
                }
                Err(no) => return Err(no_design(no.reason())),
            }
        }
        (Some(a), Some(b)) => {
            let a = finite_positive(&format!("{prefix}alpha"), a, "α (1/s)")?;
            let b = finite_positive(&format!("{prefix}beta"), b, "β (1/s²)")?;
            let dd = given_dd.unwrap_or(c.disturbance_bound);
            let analysis = analyse_best_lambda(&designed_as(dd)?, a, b, &opts);
            if analysis.verdict.is_certified() {
                (a, b, dd, Some(analysis))
            } else {
                prop3_failure = analysis.verdict.reason().map(str::to_owned);
                (a, b, dd, None)
            }
        }
        _ => {
            return Err(ScenarioError::invalid(
                format!("{prefix}alpha"),
                "give both alpha and beta, or neither (for the optimal gains)",
            ));
        }
    };
    // The peak certificate of the class as designed (for Δ_d, which covers the
    // hold when the hold is covered), for starts no faster than v₀: used where
    // the scenario's bound admits it, reported beside Prop. 3 in any case.
    let peak = analyse_peak(&designed_as(dd)?, alpha, beta, initial_speed).ok();
    let tracking = bound.smallest(prop3.as_ref(), peak.as_ref());
    // Prop. 3 at peak-optimal gains is analysed too, for the report.
    let prop3_epsilon = match &prop3 {
        Some(a) => Some(a.epsilon),
        None if c.alpha.is_none() => {
            Some(analyse_best_lambda(&designed_as(dd)?, alpha, beta, &opts))
                .filter(|a| a.verdict.is_certified())
                .map(|a| a.epsilon)
        }
        None => None,
    };
    let bounds = TrackingBounds {
        prop3: prop3_epsilon,
        peak: peak
            .as_ref()
            .filter(|p| p.verdict.is_certified())
            .map(|p| p.epsilon_pp),
        reversal_limit: reversal_limit(&vehicle),
    };
    if tracking.is_none() {
        let peak_failure = peak.as_ref().map_or("its gains leave its domain", |p| {
            p.verdict.reason().unwrap_or("")
        });
        let prop3_failure = prop3_failure.as_deref().unwrap_or("");
        notes.push(match bound {
            Bound::Prop3 => format!(
                "class `{}`: its gains are not certified by Prop. 3: {prop3_failure}",
                c.name
            ),
            Bound::Peak => format!(
                "class `{}`: its gains are not certified by the peak certificate: \
                 {peak_failure}",
                c.name
            ),
            Bound::Best => format!(
                "class `{}`: neither certificate holds at its gains: Prop. 3: \
                 {prop3_failure}; the peak certificate: {peak_failure}",
                c.name
            ),
        });
    }
    let certified_epsilon = tracking.map(|t| t.epsilon);
    let certificate = tracking.map(|t| t.certificate);
    let hold = HoldCoverage::of(&vehicle, dd, (alpha, beta), h);
    if !hold.covered && !hold_noted {
        notes.push(format!(
            "class `{}`: the zero-order hold is not covered: Props. 1 and 3 are proofs for \
             continuous-time control, and holding (8) for h = {} s adds up to δ_h = {} m/s² \
             to the disturbance, so the gains and saturation levels must be designed for \
             Δ + δ_h = {} m/s², not Δ_d = {} m/s² (leave out alpha and beta for gains \
             designed for the control rate, or raise design_disturbance_bound)",
            c.name,
            Shown(h),
            up(hold.hold_excess),
            up(c.disturbance_bound + hold.hold_excess),
            Shown(dd)
        ));
    }
    let model = ClassModel {
        name: c.name.clone(),
        accel_bound: c.accel_bound,
        disturbance_bound: c.disturbance_bound,
        tracker: TrackerGains::new(alpha, beta, c.accel_bound, dd),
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
        certified_epsilon,
        certificate,
        initial_speed,
        hold,
        bounds,
        notes,
    })
}

/// Where no design covers the hold (too slow a loop, or the solver failed on the
/// way), the continuous design runs, outside the guarantee: the note says why.
fn continuous_instead(
    notes: &mut Vec<String>,
    hold_noted: &mut bool,
    c: &ClassFile,
    why: &NoDesign,
) {
    notes.push(format!("class `{}`: {}", c.name, why.reason()));
    *hold_noted = true;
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
        assert_eq!(peak.certificate, Some(Certificate::Peak));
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
        assert_eq!(moving.certificate, Some(Certificate::Peak));
        assert!(
            moving.hold.covered && moving.notes.is_empty(),
            "{:?}",
            moving.notes
        );
        assert!(moving.certified_epsilon.unwrap() > rest.certified_epsilon.unwrap());
        // The gains are the design crate's for v₀, and certified at v₀.
        let vehicle = VehicleClass::new(class(None).params(), "").unwrap();
        let opts = DesignOptions::default();
        let d = optimise_peak_sampled(&vehicle, &opts, h, 0.1).unwrap();
        let t = moving.model.tracker;
        assert_eq!(
            (t.alpha, t.beta),
            (d.design.analysis.alpha, d.design.analysis.beta)
        );
        assert_eq!(moving.certified_epsilon, Some(d.design.analysis.epsilon_pp));
        // The gains from rest, at v₀ = 0.1, are not certified.
        let r = rest.model.tracker;
        let at_v0 = peak_epsilon(
            &rest.params,
            rest.hold.design_disturbance,
            (r.alpha, r.beta),
            0.1,
        );
        assert_eq!(at_v0, None);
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
                .any(|n| n.contains("not certified by Prop. 3"))
        );
        assert!(r.notes.iter().any(|n| n.contains("zero-order hold")));
        // Half the gains: refused.
        let mut half = class(Some(8.9));
        half.beta = None;
        assert!(resolve_class(0, &half, 1e-3, Bound::Prop3, 0.0).is_err());
        // The peak certificate says nothing for them either: they saturate.
        let r = resolve_class(0, &class(Some(8.9)), 1e-3, Bound::Best, 0.0).unwrap();
        assert_eq!(r.certified_epsilon, None);
        assert!(r.notes.iter().any(|n| n.contains("neither certificate")));
    }
}
