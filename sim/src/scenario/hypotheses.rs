//! The check of the guarantee's hypotheses before a run: collisions and starts
//! inside r_p (errors), the spacing, speed and v^d hypotheses of Props. 1, 3, 4,
//! and everything that voids the guarantee.

use serde::Serialize;
use tether_design::{
    Bound, EpsilonSource, GuaranteeRadii, HoldCoverage, LEAST_BAND, Print, Shown, Variant, in_order,
};

use super::classes::{ResolvedClass, TrackingBounds, up};
use super::file::ScenarioFile;
use super::layouts::generator_field;
use crate::error::ScenarioError;
use crate::model::{Controller, VehicleInit};
use crate::neighbours::{NeighbourGrid, crowded_pair};
use crate::{Real, Vector};

/// What was found about the guarantee's hypotheses, before running.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Hypotheses {
    /// Hypotheses of Props. 1, 3, 4 that the start violates (the run is refused
    /// unless forced).
    pub violations: Vec<String>,
    /// Why the guarantee does not apply even if the run is safe (radii or gains not
    /// certified, IV.2 off, baseline).
    pub not_certified: Vec<String>,
    /// Whether Props. 3-4 guarantee this run (no violations, nothing uncertified).
    pub guaranteed: bool,
    /// The ε behind r_p and R_p, m.
    pub epsilon: Real,
    /// r, R, r_p, R_p, m.
    pub radii: [Real; 4],
    /// Certified ε per class, when the class's gains are certified, m: the smallest
    /// certified bound the scenario's `bound` admits.
    pub certified_epsilon: Vec<(String, Option<Real>)>,
    /// Per class, the certificate that proved its ε.
    pub certificates: Vec<(String, Option<EpsilonSource>)>,
    /// Per class, every certified bound on ‖q − p‖ at its gains (whether or not
    /// the scenario's `bound` admits it) beside the reversal limit.
    pub bounds: Vec<(String, TrackingBounds)>,
    /// Which certificates the scenario admits (its `bound`).
    pub bound: Bound,
    /// Per class, whether its gains and saturation levels cover the zero-order
    /// hold of the control period (Δ + δ_h ≤ Δ_d, soundly).
    pub hold: Vec<(String, HoldCoverage)>,
    /// What the guarantee assumes rather than checks (two-layer).
    pub assumptions: Vec<String>,
}

impl Hypotheses {
    /// The largest of `get` over the classes (the team's bound, where every class
    /// has one; `None` if any class has none), m.
    pub fn team_bound(&self, get: fn(&TrackingBounds) -> Option<Real>) -> Option<Real> {
        self.bounds
            .iter()
            .map(|(_, b)| get(b))
            .try_fold(Real::NEG_INFINITY, |m, b| b.map(|b| m.max(b)))
            .filter(|m| m.is_finite())
    }

    /// The worst ‖q − p‖ of `report`'s vehicles over `get` of each one's class
    /// (over the vehicles whose class has that bound; `None` if none has).
    pub fn worst_tracking_against(
        &self,
        report: &crate::metrics::RunReport,
        get: fn(&TrackingBounds) -> Option<Real>,
    ) -> Option<Real> {
        report
            .vehicles
            .iter()
            .filter_map(|v| {
                let (_, b) = self.bounds.iter().find(|(name, _)| *name == v.class)?;
                get(b).map(|e| v.max_tracking_error / e)
            })
            .reduce(Real::max)
    }
}

/// The start checks: collisions at t = 0 are errors; the hypotheses of Props. 1 and
/// 4 (spacing, initial speed, v^d) are reported; so is everything that voids the
/// guarantee (recorded in `hyp`).
pub(super) fn check_hypotheses<const D: usize>(
    f: &ScenarioFile,
    classes: &[ResolvedClass],
    vehicles: &[VehicleInit<D>],
    placed: &[Vector<D>],
    controller: Controller,
    hyp: &mut Hypotheses,
) -> Result<(), ScenarioError> {
    check_start_pairs(f, vehicles, placed, controller, hyp)?;
    if controller == Controller::TwoLayer {
        check_band(hyp);
        check_starts(classes, vehicles, hyp);
        record_assumptions(f, classes, hyp);
        check_certified_radii(classes, hyp);
        if !f.pause_clocks {
            hyp.not_certified.push(
                "pause_clocks = false: Assumption IV.2 is off, so Prop. 4's proof no longer applies".to_owned(),
            );
        }
    } else {
        hyp.not_certified.push(format!(
            "the {} controller carries no guarantee",
            controller.name()
        ));
    }
    hyp.guaranteed = hyp.violations.is_empty() && hyp.not_certified.is_empty();
    Ok(())
}

/// The pairs of starts: a collision at t = 0, or a start inside r_p under the
/// two-layer controller, is an error naming the field that placed it; a pair
/// closer than Prop. 4's spacing r_p + 2ε is a reported violation.
fn check_start_pairs<const D: usize>(
    f: &ScenarioFile,
    vehicles: &[VehicleInit<D>],
    placed: &[Vector<D>],
    controller: Controller,
    hyp: &mut Hypotheses,
) -> Result<(), ScenarioError> {
    let [r, _, rp, _] = hyp.radii;
    let eps = hyp.epsilon;
    let starts: Vec<Vector<D>> = vehicles.iter().map(|v| v.start).collect();
    // Prop. 4's spacing r_p + 2ε, rounded up (the one radii rule); a computed
    // distance is within a few ulps of the true one, so pairs are searched a little
    // farther out and one that comes out within `flag` is reported: the start is
    // called guaranteed only where every pair is provably at least `need` apart.
    let need = GuaranteeRadii::new(r, None, Variant::Communicated, eps).initial_spacing;
    let flag = need * (1.0 + 8.0 * Real::EPSILON);
    let two_layer = controller == Controller::TwoLayer;
    // The radius a start conflict lies within, and the search for the pairs the
    // checks below look at: O(N) pairs once no two starts share a cube of the
    // conflict radius (see `crowded_pair`), which is itself a conflict.
    // The search is strict (`‹`) and a collision is `≤ r`: the baselines search
    // just beyond r.
    let (within, search) = if two_layer {
        (rp, flag * (1.0 + 8.0 * Real::EPSILON))
    } else {
        (r, r.next_up())
    };
    let crowded = crowded_pair(&starts, within);
    let mut pairs = Vec::new();
    match crowded {
        Some(pair) => pairs.push(pair),
        None => NeighbourGrid::new().pairs_within(&starts, search, &mut pairs),
    }
    pairs.sort_unstable();
    // What put a pair within `limit`, for the message: the jitter, if the pair was
    // farther apart before it; else the table or the generator that placed the later
    // vehicle. Whether that depends on the seed (the jitter, or random pairs) decides
    // whether a campaign's run is refused or invalid.
    let jitter = f.perturb.start_jitter;
    let conflict = |i: u32, j: u32, limit: Real, what: String| {
        let (i, j) = (i as usize, j as usize);
        let d = (starts[i] - starts[j]).norm();
        let k = i.max(j);
        let (field, random, how) = if jitter > 0.0 && (placed[i] - placed[j]).norm() > limit {
            (
                "perturb.start_jitter".to_owned(),
                true,
                format!(" after jittering the starts by up to {} m", Shown(jitter)),
            )
        } else if k < f.vehicles.len() {
            (format!("vehicle[{k}].start"), false, String::new())
        } else {
            let (field, random) = generator_field(f);
            (field.to_owned(), random, String::new())
        };
        ScenarioError::Start {
            field,
            random,
            reason: format!(
                "vehicles {i} and {j} start {} m apart{how}, {what}: start them more than \
                 {} m apart (r_p + 2ε)",
                Shown(d),
                Shown(need)
            ),
        }
    };
    for &(i, j) in &pairs {
        let d = (starts[i as usize] - starts[j as usize]).norm();
        if d <= r {
            return Err(conflict(
                i,
                j,
                r,
                format!("a collision at t = 0 (r = {} m)", Shown(r)),
            ));
        }
        if controller == Controller::TwoLayer && d <= rp {
            return Err(conflict(
                i,
                j,
                rp,
                format!(
                    "inside r_p = {} m where the barrier is undefined",
                    Shown(rp)
                ),
            ));
        }
        if controller == Controller::TwoLayer && d < flag && hyp.violations.len() < 20 {
            let (apart, least) = in_order((d, Print::Nearest), (need, Print::Up), true, 7);
            let relation = if d < need {
                "less than"
            } else {
                "within rounding of"
            };
            hyp.violations.push(format!(
                "Prop. 4: vehicles {i} and {j} start {apart} m apart, {relation} r_p + 2ε = \
                 {least} m"
            ));
        }
    }
    Ok(())
}

/// Tether's least band (`tether_design::LEAST_BAND`): narrower, the planner must
/// step about band/ω at a time inside it, and a run never ends.
fn check_band(hyp: &mut Hypotheses) {
    let [r, _, rp, big_rp] = hyp.radii;
    let eps = hyp.epsilon;
    // This asks what the engine can resolve, not what is certified (the radii rule
    // decides that, rounded outward), so a band short of it by rounding alone (R at
    // the least certified radius exactly) runs.
    let least_band = rp * LEAST_BAND;
    if big_rp - rp < least_band * (1.0 - 1e-9) {
        let (band, least) = in_order(
            (big_rp - rp, Print::Nearest),
            (least_band, Print::Up),
            false,
            7,
        );
        hyp.violations.push(format!(
            "the barrier's band R_p − r_p = {band} m is narrower than the least band 2⁻¹⁰ \
             r_p = {least} m that the planner resolves (inside it, it steps about band/ω \
             at a time): raise radii.sensing to at least {} m",
            Shown(GuaranteeRadii::new(r, None, Variant::Communicated, eps).least_sensing)
        ));
    }
}

/// Each vehicle's start: Prop. 1's initial speed, the peak certificate's v₀ and
/// Assumption IV.1's v^d.
fn check_starts<const D: usize>(
    classes: &[ResolvedClass],
    vehicles: &[VehicleInit<D>],
    hyp: &mut Hypotheses,
) {
    for (i, v) in vehicles.iter().enumerate() {
        let c = &classes[v.class];
        let bound = c.model.tracker.speed_bound;
        // v̄ and the norm are each within a few ulps of their exact values: a
        // start is accepted only where it is provably at most v̄.
        let speed = v.velocity.norm();
        if speed > bound * (1.0 - 8.0 * Real::EPSILON) {
            let (start, most) = in_order((bound, Print::Down), (speed, Print::Nearest), false, 7);
            hyp.violations.push(format!(
                "Prop. 1: vehicle {i} starts at {most} m/s, not provably at most \
                 v̄ = {start} m/s"
            ));
        }
        // The peak certificate holds for starts no faster than the v₀ it was
        // evaluated for (the class's listed velocities and drawn speeds, rounded
        // up): checked here against the start as built (the run goes ahead,
        // outside the guarantee, if one is faster).
        let by_peak = c.certificate.filter(|&s| s != EpsilonSource::Prop3);
        if let Some(source) = by_peak
            && speed > c.initial_speed
        {
            hyp.not_certified.push(format!(
                "class `{}` is bounded by {} for starts at most v₀ = {} m/s, and \
                 vehicle {i} starts at {} m/s (set `bound = \"prop3\"`, or start it \
                 slower)",
                c.model.name,
                source.label(),
                Shown(c.initial_speed),
                Shown(speed)
            ));
        }
        // The trajectory's speed bound rounded up: accepted only where it is
        // provably within the class's v^d.
        let vd = v.trajectory.speed_bound_up();
        let bound = c.params.desired_speed_bound;
        if vd > bound {
            let (most, reaches) = in_order((bound, Print::Exact), (vd, Print::Up), true, 7);
            hyp.violations.push(format!(
                "Assumption IV.1: vehicle {i}'s trajectory reaches up to {reaches} m/s, above \
                 its class's desired_speed_bound = {most} m/s (raise it in [[class]] `{}`: \
                 the design must know it)",
                c.model.name
            ));
        }
        if hyp.violations.len() > 40 {
            break;
        }
    }
}

/// The classes' notes, their hold coverage and the assumptions the guarantee rests on.
fn record_assumptions(f: &ScenarioFile, classes: &[ResolvedClass], hyp: &mut Hypotheses) {
    for c in classes {
        hyp.not_certified.extend(c.notes.iter().cloned());
    }
    hyp.hold = classes
        .iter()
        .map(|c| (c.model.name.clone(), c.hold))
        .collect();
    let worst = classes
        .iter()
        .map(|c| c.hold.hold_excess)
        .fold(0.0, Real::max);
    hyp.assumptions = vec![
        "cooperative vehicles, all running these rules".to_owned(),
        "communicated virtual positions".to_owned(),
        "the inputs as parsed to binary64 (the guarantee covers those values, not the \
         decimals typed)"
            .to_owned(),
        "the planner's Filippov solutions: a virtual agent held at a point of g = 0 jumps \
         by at most the capture radius (5e-6 m at 1 kHz and 0.5 m/s), which the hold's \
         Lipschitz bound does not cover"
            .to_owned(),
        format!(
            "continuous-time control, or a zero-order hold covered as extra \
             disturbance (h = {} s: δ_h ≤ {} m/s², within each class's Δ_d − Δ {})",
            Shown(1.0 / f.control_rate),
            up(worst),
            if classes.iter().all(|c| c.hold.covered) {
                "(checked)"
            } else if classes
                .iter()
                .all(|c| { c.hold.covered || c.certificate == Some(EpsilonSource::SampledPeak) })
            {
                "(not needed: the held loop's own peak certificate bounds ε where the \
                 hold is not covered)"
            } else {
                "(NOT met)"
            }
        ),
    ];
}

/// The radii against the certified max ε: the ε they assume, and R > r + 4 max ε.
fn check_certified_radii(classes: &[ResolvedClass], hyp: &mut Hypotheses) {
    let [r, big_r, _, _] = hyp.radii;
    let eps = hyp.epsilon;
    if let Some(cert) = classes
        .iter()
        .map(|c| c.certified_epsilon)
        .try_fold(0.0, |m: Real, e| e.map(|e| m.max(e)))
    {
        if eps < cert {
            hyp.not_certified.push(format!(
                "the radii assume ε = {eps:.6} m, below the certified max ε = {cert:.6} m"
            ));
        }
        // The one radii rule, with outward rounding: R must exceed r + 4 max ε
        // rounded up.
        let radii = GuaranteeRadii::new(r, Some(big_r), Variant::Communicated, cert);
        if radii.sensing_suffices != Some(true) {
            let (given, least) = in_order(
                (big_r, Print::Exact),
                (radii.least_sensing, Print::Up),
                false,
                7,
            );
            hyp.not_certified.push(format!(
                "R = {given} m does not exceed r + 4 max ε plus the least band = {least} m \
                 (the least certified sensing radius)"
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{built, field, swap};

    fn pair(a: &str, b: &str) -> String {
        swap(&format!(
            "[[vehicle]]\nstart = {a}\ngoal = [9.0, 9.0]\n[[vehicle]]\nstart = {b}\n\
             goal = [-9.0, -9.0]"
        ))
    }

    #[test]
    fn a_collision_at_t_0_and_a_start_inside_r_p_name_the_later_vehicle() {
        let e = built(&pair("[0.0, 0.0]", "[0.2, 0.0]")).err().unwrap();
        assert_eq!(field(&e), "vehicle[1].start");
        assert!(e.to_string().contains("a collision at t = 0"), "{e}");
        let e = built(&pair("[0.0, 0.0]", "[1.0, 0.0]")).err().unwrap();
        assert!(e.to_string().contains("inside r_p"), "{e}");
    }

    #[test]
    fn a_start_closer_than_r_p_plus_two_eps_is_reported_not_refused() {
        // Designed for the hold at 100 Hz, ε ≈ 1.1 m: r_p ≈ 2.5 m, r_p + 2ε ≈ 4.7 m.
        let run = built(&pair("[0.0, 0.0]", "[3.5, 0.0]")).expect("builds");
        let h = &run.hypotheses;
        assert!(!h.guaranteed);
        assert!(
            h.violations.iter().any(|v| v.starts_with("Prop. 4")),
            "{h:?}"
        );
        let run = built(&pair("[0.0, 0.0]", "[6.0, 0.0]")).expect("builds");
        assert!(run.hypotheses.guaranteed, "{:?}", run.hypotheses);
    }

    #[test]
    fn a_trajectory_at_its_speed_bound_to_rounding_is_not_called_within_it() {
        // v^d equal to the float 2πr/T: the exact speed may lie above it, and the
        // old tolerance (1 + 1e-12) let it pass.
        let (r, t) = (1.6, 30.0);
        let vd = std::f64::consts::TAU * r / t;
        let text = |bound: f64| {
            swap(&format!(
                "desired_speed_bound = {bound:?}\n[[vehicle]]\ntrajectory = {{ kind = \"circle\", \
                 center = [0.0, 0.0], radius = {r:?}, period = {t:?}, turn = \"ccw\", phase = 0.0 }}"
            ))
        };
        let at = built(&text(vd)).expect("builds");
        assert!(
            at.hypotheses
                .violations
                .iter()
                .any(|v| v.starts_with("Assumption IV.1"))
        );
        let above = built(&text(vd * (1.0 + 1e-9))).expect("builds");
        assert!(
            !above
                .hypotheses
                .violations
                .iter()
                .any(|v| v.starts_with("Assumption IV.1"))
        );
    }

    #[test]
    fn a_fast_start_breaks_prop_1() {
        let text =
            swap("[[vehicle]]\nstart = [0.0, 0.0]\nvelocity = [5.0, 0.0]\ngoal = [1.0, 0.0]");
        let run = built(&text).expect("builds");
        assert!(
            run.hypotheses
                .violations
                .iter()
                .any(|v| v.starts_with("Prop. 1"))
        );
    }
}
