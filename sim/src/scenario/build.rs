//! Building a [`Simulation`] from a scenario file: time stepping, classes, radii,
//! vehicles, disturbance, then the hypotheses check.

use tether_design::{GuaranteeRadii, Shown, Variant, check_name};

use super::classes::{DesignCache, ResolvedClass, class_index};
use super::file::{
    ControllerName, DisturbanceFile, EpsilonChoice, EpsilonRule, RadiusChoice, RadiusRule,
    ScenarioFile,
};
use super::hypotheses::{Hypotheses, check_hypotheses};
use super::layouts::{MAX_PERIODS, generate, generator_field, perturb, worst_case_trajectory};
use super::validate::{direction, finite_positive, fraction, vector, within_range};
use crate::disturbance::Disturbance;
use crate::engine::Simulation;
use crate::error::ScenarioError;
use crate::model::{Controller, Settings, VehicleInit};
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

/// The simulation of `f` and what was found of the guarantee's hypotheses: the
/// clock, the classes (decided at the control period), the radii, the vehicles and
/// the disturbance, each checked in that order, then the start's hypotheses.
pub(super) fn build<const D: usize>(
    f: &ScenarioFile,
    cache: &DesignCache,
) -> Result<(Simulation<D>, Hypotheses), ScenarioError> {
    let timing = timing(f)?;
    let mut classes = resolve_classes(f, cache, timing.rate)?;
    let b = &f.baseline;
    let controller = match f.controller {
        ControllerName::TwoLayer => Controller::TwoLayer,
        ControllerName::Baseline => Controller::Baseline { kp: b.kp, kv: b.kv },
        ControllerName::BaselineMatched => Controller::BaselineMatched { kv: b.matched_kv },
    };
    let mut hyp = Hypotheses::default();
    let [r, big_r, rp, big_rp] = radii(f, &mut classes, controller, &mut hyp)?;
    let (vehicles, placed) = vehicles::<D>(f, &classes, timing.duration)?;
    let disturbance = disturbance::<D>(f)?;
    check_hypotheses(f, &classes, &vehicles, &placed, controller, &mut hyp)?;
    let settings = Settings {
        duration: timing.duration,
        control_step: 1.0 / timing.rate,
        planner_tolerance: timing.tolerance,
        pause_clocks: f.pause_clocks,
        controller,
        safety_radius: r,
        sensing_radius: big_r,
        virtual_safety_radius: rp,
        virtual_sensing_radius: big_rp,
        arrival_tolerance: timing.arrival,
        stall_window: timing.stall,
        stall_distance: 0.01,
    };
    let models = classes.into_iter().map(|c| c.model).collect();
    Ok((
        Simulation::new(settings, models, vehicles, disturbance),
        hyp,
    ))
}

/// The run's clock and tolerances: a run lasts whole control periods.
struct Timing {
    duration: Real,
    rate: Real,
    tolerance: Real,
    arrival: Real,
    stall: Real,
}

/// Checks the clock, the tolerances and the baseline's gains (in this order: the
/// first bad field is the one reported).
fn timing(f: &ScenarioFile) -> Result<Timing, ScenarioError> {
    let duration = finite_positive("duration", f.duration, "the duration (s)")?;
    let rate = finite_positive("control_rate", f.control_rate, "the control rate (Hz)")?;
    let tolerance = finite_positive(
        "planner_tolerance",
        f.planner_tolerance,
        "the planner tolerance (m)",
    )?;
    let arrival = finite_positive(
        "arrival_tolerance",
        f.arrival_tolerance,
        "the arrival tolerance (m)",
    )?;
    let stall = finite_positive("stall_window", f.stall_window, "the stall window (s)")?;
    let b = &f.baseline;
    finite_positive("baseline.kp", b.kp, "k_p")?;
    finite_positive("baseline.kv", b.kv, "k_v")?;
    finite_positive("baseline.matched_kv", b.matched_kv, "k_v")?;
    // A run lasts whole control periods: a duration between two is refused rather
    // than rounded. The product is allowed its own rounding (a few ulps: 0.1 s at
    // 1 kHz is 100.000000000000006 periods before rounding).
    let periods = duration * rate;
    let (d, hz) = (Shown(duration), Shown(rate));
    if periods < 0.5 {
        return Err(ScenarioError::invalid(
            "duration",
            format!(
                "{d} s is shorter than one control period ({} s at {hz} Hz)",
                Shown(1.0 / rate)
            ),
        ));
    }
    if (periods - periods.round()).abs() > 8.0 * Real::EPSILON * periods {
        let above = Shown(periods.ceil() / rate);
        let choices = if periods >= 1.0 {
            format!("{} s or {above} s", Shown(periods.floor() / rate))
        } else {
            format!("{above} s")
        };
        return Err(ScenarioError::invalid(
            "duration",
            format!(
                "{d} s is {} control periods at {hz} Hz; a run lasts whole periods: use \
                 {choices}, or another control_rate",
                Shown(periods)
            ),
        ));
    }
    // Metrics record times as 32-bit period counts (see `metrics::Tick`).
    if duration * rate >= MAX_PERIODS as Real {
        return Err(ScenarioError::invalid(
            "duration",
            format!(
                "{d} s at {hz} Hz is {:.3e} control periods, more than the {MAX_PERIODS} a run \
                 can record: shorten it or lower control_rate",
                duration * rate
            ),
        ));
    }
    Ok(Timing {
        duration,
        rate,
        tolerance,
        arrival,
        stall,
    })
}

/// Every class resolved (its gains decided or checked) at the control period,
/// names checked and unique.
fn resolve_classes(
    f: &ScenarioFile,
    cache: &DesignCache,
    rate: Real,
) -> Result<Vec<ResolvedClass>, ScenarioError> {
    if f.classes.is_empty() {
        return Err(ScenarioError::invalid(
            "class",
            "a scenario needs at least one [[class]]",
        ));
    }
    if let Some(name) = &f.name {
        check_name("name", name)?;
    }
    for (k, c) in f.classes.iter().enumerate() {
        check_name(&format!("class[{k}].name"), &c.name)?;
    }
    let classes = f
        .classes
        .iter()
        .enumerate()
        .map(|(k, c)| cache.resolve(k, c, 1.0 / rate, f.bound, initial_speed(f, k)))
        .collect::<Result<Vec<_>, _>>()?;
    for (k, c) in classes.iter().enumerate() {
        if classes[..k].iter().any(|o| o.model.name == c.model.name) {
            return Err(ScenarioError::invalid(
                format!("class[{k}].name"),
                format!("`{}` is used twice", c.model.name),
            ));
        }
    }
    Ok(classes)
}

/// The radii `[r, R, r_p, R_p]` (m) by the file's rules, each class's ε set, and the
/// certificates recorded in the hypotheses.
fn radii(
    f: &ScenarioFile,
    classes: &mut [ResolvedClass],
    controller: Controller,
    hyp: &mut Hypotheses,
) -> Result<[Real; 4], ScenarioError> {
    // Radii.
    let r = finite_positive("radii.safety", f.radii.safety, "the safety radius r (m)")?;
    let margin = f.radii.sensing_margin;
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(ScenarioError::invalid(
            "radii.sensing_margin",
            "must be finite and non-negative (m)",
        ));
    }
    let certified_max = classes
        .iter()
        .map(|c| c.certified_epsilon)
        .try_fold(0.0, |m: Real, e| e.map(|e| m.max(e)));
    hyp.certified_epsilon = classes
        .iter()
        .map(|c| (c.model.name.clone(), c.certified_epsilon))
        .collect();
    hyp.bound = f.bound;
    hyp.certificates = classes
        .iter()
        .map(|c| (c.model.name.clone(), c.certificate))
        .collect();
    hyp.bounds = classes
        .iter()
        .map(|c| (c.model.name.clone(), c.bounds))
        .collect();
    let big_r = match f.radii.sensing {
        RadiusChoice::Value(v) => finite_positive("radii.sensing", v, "the sensing radius R (m)")?,
        RadiusChoice::Rule(RadiusRule::Certified) => {
            let e = certified_max.ok_or_else(|| {
                ScenarioError::invalid(
                    "radii.sensing",
                    format!(
                        "\"certified\" needs every class's gains certified (give R in m to \
                         simulate outside the guarantee): {}",
                        uncertified(classes)
                    ),
                )
            })?;
            GuaranteeRadii::new(r, None, Variant::Communicated, e).least_sensing_plus(margin)
        }
    };
    if big_r <= r {
        return Err(ScenarioError::invalid(
            "radii.sensing",
            format!("R = {} m must exceed r = {} m", Shown(big_r), Shown(r)),
        ));
    }
    let epsilon = match f.radii.epsilon {
        EpsilonChoice::Value(e) => finite_positive("radii.epsilon", e, "ε (m)")?,
        EpsilonChoice::Rule(EpsilonRule::Certified) => certified_max.ok_or_else(|| {
            ScenarioError::invalid(
                "radii.epsilon",
                format!(
                    "\"certified\" needs every class's gains certified (give ε, or \
                     \"paper-rule\"): {}",
                    uncertified(classes)
                ),
            )
        })?,
        EpsilonChoice::Rule(EpsilonRule::PaperRule) => {
            let e = (big_r - r - margin) / 4.0;
            if e.is_nan() || e <= 0.0 {
                return Err(ScenarioError::invalid(
                    "radii.epsilon",
                    format!(
                        "the paper's rule R = r + 4ε + {} gives ε = {} ≤ 0",
                        Shown(margin),
                        Shown(e)
                    ),
                ));
            }
            e
        }
    };
    // The one radii rule (communicated virtual positions): r_p rounded up, R_p down.
    let radii = GuaranteeRadii::new(r, Some(big_r), Variant::Communicated, epsilon);
    let rp = radii.virtual_safety;
    let big_rp = radii.virtual_sensing.expect("R is given");
    if controller == Controller::TwoLayer && big_rp <= rp {
        return Err(ScenarioError::invalid(
            "radii",
            format!(
                "R_p = R − 2ε = {} m must exceed r_p = r + 2ε = {} m (R > r + 4ε)",
                Shown(big_rp),
                Shown(rp)
            ),
        ));
    }
    hyp.epsilon = epsilon;
    hyp.radii = [r, big_r, rp, big_rp];
    for c in classes.iter_mut() {
        c.model.epsilon = match f.radii.epsilon {
            EpsilonChoice::Rule(EpsilonRule::Certified) => {
                c.certified_epsilon.expect("checked above")
            }
            _ => epsilon,
        };
    }
    Ok([r, big_r, rp, big_rp])
}

/// The vehicles: listed, generated and jittered, each checked; with the starts
/// before the jitter, to tell whether the jitter caused a conflict.
#[allow(clippy::type_complexity)]
fn vehicles<const D: usize>(
    f: &ScenarioFile,
    classes: &[ResolvedClass],
    duration: Real,
) -> Result<(Vec<VehicleInit<D>>, Vec<Vector<D>>), ScenarioError> {
    // Vehicles.
    let mut vehicles = Vec::new();
    for (k, v) in f.vehicles.iter().enumerate() {
        let field = format!("vehicle[{k}]");
        let class = class_index(classes, v.class.as_deref(), &format!("{field}.class"))?;
        let traj = match (&v.goal, &v.trajectory) {
            (Some(g), None) => Trajectory::Goal(vector::<D>(&format!("{field}.goal"), g)?),
            (None, Some(t)) => {
                let gains = &classes[class].model.tracker;
                worst_case_trajectory::<D>(
                    &format!("{field}.trajectory"),
                    t,
                    (gains.alpha, gains.beta),
                    duration,
                )?
            }
            _ => {
                return Err(ScenarioError::invalid(
                    &field,
                    "give exactly one of `goal` and `trajectory`",
                ));
            }
        };
        let start = match &v.start {
            Some(s) => vector::<D>(&format!("{field}.start"), s)?,
            None => traj.sample(0.0).0,
        };
        let velocity = match &v.velocity {
            Some(s) => vector::<D>(&format!("{field}.velocity"), s)?,
            None => Vector::<D>::zeros(),
        };
        vehicles.push(VehicleInit {
            class,
            start,
            velocity,
            trajectory: traj,
        });
    }
    if let Some(g) = &f.generator {
        vehicles.extend(generate::<D>(g, classes, f.seed)?);
    }
    // The starts before the jitter, to tell whether the jitter caused a conflict.
    let placed: Vec<Vector<D>> = vehicles.iter().map(|v| v.start).collect();
    perturb(&f.perturb, f.seed, &mut vehicles)?;
    if vehicles.is_empty() {
        return Err(ScenarioError::invalid(
            "vehicle",
            "a scenario needs vehicles: [[vehicle]] tables or a [generator]",
        ));
    }
    // Generators and the jitter scale what the file gives: check what they built.
    for (k, v) in vehicles.iter().enumerate() {
        let field = if k < f.vehicles.len() {
            format!("vehicle[{k}]")
        } else {
            generator_field(f).0.to_owned()
        };
        for (what, x) in [
            ("start", v.start),
            ("velocity", v.velocity),
            ("desired position at t = 0", v.trajectory.sample(0.0).0),
        ] {
            within_range(&field, &format!("vehicle {k}'s {what}: "), x.as_slice())?;
        }
    }
    Ok((vehicles, placed))
}

/// The disturbance model of the file, checked.
fn disturbance<const D: usize>(f: &ScenarioFile) -> Result<Disturbance<D>, ScenarioError> {
    // Disturbance.
    Ok(
        match f.disturbance.as_ref().unwrap_or(&DisturbanceFile::None) {
            DisturbanceFile::None => Disturbance::None,
            DisturbanceFile::Wind {
                fraction: fr,
                direction: d,
            } => Disturbance::Wind {
                fraction: fraction("disturbance.fraction", *fr)?,
                direction: direction::<D>("disturbance.direction", d)?,
            },
            DisturbanceFile::Random {
                fraction: fr,
                period,
            } => Disturbance::Random {
                fraction: fraction("disturbance.fraction", *fr)?,
                period: finite_positive("disturbance.period", *period, "the hold time (s)")?,
                seed: f.seed,
            },
            DisturbanceFile::Gusts {
                fraction: fr,
                direction: d,
                period,
            } => Disturbance::Gusts {
                fraction: fraction("disturbance.fraction", *fr)?,
                direction: direction::<D>("disturbance.direction", d)?,
                period: finite_positive("disturbance.period", *period, "the period (s)")?,
            },
            DisturbanceFile::Adversarial { fraction: fr } => Disturbance::Adversarial {
                fraction: fraction("disturbance.fraction", *fr)?,
            },
            DisturbanceFile::WorstCase {
                fraction: fr,
                direction: d,
                peak_time,
            } => Disturbance::WorstCase {
                fraction: fraction("disturbance.fraction", *fr)?,
                direction: match d {
                    Some(d) => direction::<D>("disturbance.direction", d)?,
                    None => Vector::<D>::from_fn(|i, _| if i == 0 { 1.0 } else { 0.0 }),
                },
                peak_time: finite_positive(
                    "disturbance.peak_time",
                    *peak_time,
                    "the peak time (s)",
                )?,
            },
        },
    )
}

/// v₀ of class `k`: a bound on the initial speed ‖q̇(0)‖ of its vehicles, m/s, for
/// the peak certificate. The largest listed `velocity` of the class, plus the
/// perturbation's `initial_speed` (which every vehicle may draw, generated ones
/// too), rounded up. Malformed entries count as zero here: the vehicles' own checks
/// refuse them with the field named.
pub(super) fn initial_speed(f: &ScenarioFile, k: usize) -> Real {
    use tether_design::enclosure::point;
    let ours = |v: &&super::file::VehicleFile| match &v.class {
        Some(name) => f.classes.get(k).is_some_and(|c| &c.name == name),
        None => f.classes.len() == 1,
    };
    let listed = f
        .vehicles
        .iter()
        .filter(ours)
        .filter_map(|v| v.velocity.as_ref())
        .map(|v| {
            let squares = v
                .iter()
                .fold(point(0.0), |acc, &x| acc + point(x) * point(x));
            squares.sqrt().sup()
        })
        .filter(|s| s.is_finite())
        .fold(0.0, Real::max);
    let drawn = f.perturb.initial_speed;
    let drawn = if drawn.is_finite() && drawn > 0.0 {
        drawn
    } else {
        0.0
    };
    (point(listed) + point(drawn)).sup()
}

/// Why the classes without a certified ε have none: their notes, joined.
fn uncertified(classes: &[ResolvedClass]) -> String {
    classes
        .iter()
        .filter(|c| c.certified_epsilon.is_none())
        .flat_map(|c| c.notes.iter().map(String::as_str))
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::super::testing::{built, field, swap};

    fn one_vehicle(extra: &str) -> String {
        format!(
            "{extra}\n{}",
            swap("[[vehicle]]\nstart = [0.0, 0.0]\ngoal = [1.0, 0.0]")
                .replace("duration = 1.0\n", "")
                .replace("control_rate = 100.0\n", "")
        )
    }

    #[test]
    fn a_run_lasts_whole_control_periods() {
        let e = built(&one_vehicle("duration = 0.0105\ncontrol_rate = 100.0"))
            .err()
            .unwrap();
        assert_eq!(field(&e), "duration");
        assert!(e.to_string().contains("whole"), "{e}");
        assert!(built(&one_vehicle("duration = 0.02\ncontrol_rate = 100.0")).is_ok());
        let e = built(&one_vehicle("duration = 1e9\ncontrol_rate = 1e3"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("more than"), "{e}");
    }

    #[test]
    fn the_least_certified_radius_has_the_least_band_and_a_narrower_one_breaks_a_hypothesis() {
        // R at the least certified radius exactly (no margin): the band is 2⁻¹⁰ r_p
        // but for rounding, and the run is under the guarantee.
        let text = one_vehicle("duration = 1.0\ncontrol_rate = 100.0")
            .replace("sensing_margin = 0.02", "sensing_margin = 0.0");
        let run = built(&text).unwrap();
        let [_, _, rp, big_rp] = run.hypotheses.radii;
        assert!((big_rp - rp) / rp > 0.99 / 1024.0, "{rp} {big_rp}");
        assert!(
            run.hypotheses.violations.is_empty(),
            "{:?}",
            run.hypotheses.violations
        );
        // A tenth of that band is refused without --force, naming the field to raise.
        let narrow = rp + 2.0 * run.hypotheses.epsilon + rp / 10240.0;
        let text = one_vehicle("duration = 1.0\ncontrol_rate = 100.0")
            .replace("sensing = \"certified\"", &format!("sensing = {narrow:?}"));
        let run = built(&text).unwrap();
        assert!(
            run.hypotheses
                .violations
                .iter()
                .any(|v| v.contains("least band") && v.contains("radii.sensing")),
            "{:?}",
            run.hypotheses.violations
        );
    }

    #[test]
    fn radii_follow_the_certified_rule_and_r_must_be_below_r_big() {
        let run = built(&one_vehicle("duration = 1.0\ncontrol_rate = 100.0")).unwrap();
        let [r, big_r, rp, big_rp] = run.hypotheses.radii;
        let e = run.hypotheses.epsilon;
        // r + 4ε, the least band 2⁻¹⁰ r_p (restated here), and the margin.
        let least = (1.0 + 1.0 / 1024.0) * (r + 2.0 * e) + 2.0 * e;
        assert!((big_r - (least + 0.02)).abs() < 1e-12);
        assert!((rp - (r + 2.0 * e)).abs() < 1e-12 && (big_rp - (big_r - 2.0 * e)).abs() < 1e-12);
        let text = one_vehicle("duration = 1.0\ncontrol_rate = 100.0")
            .replace("sensing = \"certified\"", "sensing = 0.2");
        let e = built(&text).err().unwrap();
        assert_eq!(field(&e), "radii.sensing");
    }
}
