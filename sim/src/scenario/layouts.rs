//! Layouts: trajectories, the generators of standard layouts, and the seeded
//! perturbations of starts, goals and initial velocities.

use tether_design::Shown;

use super::classes::{ResolvedClass, class_index};
use super::file::{GeneratorFile, PerturbFile, ScenarioFile, TrajectoryFile};
use super::validate::{direction, finite_positive, vector};
use crate::error::ScenarioError;
use crate::model::VehicleInit;
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

pub(super) fn trajectory<const D: usize>(
    field: &str,
    t: &TrajectoryFile,
) -> Result<Trajectory<D>, ScenarioError> {
    Ok(match t {
        TrajectoryFile::Goal { goal } => {
            Trajectory::Goal(vector::<D>(&format!("{field}.goal"), goal)?)
        }
        TrajectoryFile::Circle {
            center,
            radius,
            period,
            turn,
            phase,
        } => Trajectory::Circle {
            center: vector::<D>(&format!("{field}.center"), center)?,
            radius: finite_positive(&format!("{field}.radius"), *radius, "the radius (m)")?,
            period: finite_positive(&format!("{field}.period"), *period, "the period (s)")?,
            turn: *turn,
            phase: if phase.is_finite() {
                *phase
            } else {
                return Err(ScenarioError::invalid(
                    format!("{field}.phase"),
                    "must be finite",
                ));
            },
        },
        TrajectoryFile::Lemniscate {
            center,
            size,
            period,
            phase,
        } => Trajectory::Lemniscate {
            center: vector::<D>(&format!("{field}.center"), center)?,
            size: finite_positive(&format!("{field}.size"), *size, "the size (m)")?,
            period: finite_positive(&format!("{field}.period"), *period, "the period (s)")?,
            phase: if phase.is_finite() {
                *phase
            } else {
                return Err(ScenarioError::invalid(
                    format!("{field}.phase"),
                    "must be finite",
                ));
            },
        },
        TrajectoryFile::WorstCase { .. } => {
            // Its switch times come from the vehicle's class gains: resolved by
            // `worst_case_trajectory` once the class is known.
            return Err(ScenarioError::invalid(
                field,
                "a `worst-case` trajectory is for a listed vehicle (it needs its class's gains)",
            ));
        }
        TrajectoryFile::Waypoints { points, speed } => {
            if points.is_empty() {
                return Err(ScenarioError::invalid(
                    format!("{field}.points"),
                    "needs at least one point",
                ));
            }
            let points = points
                .iter()
                .enumerate()
                .map(|(k, p)| vector::<D>(&format!("{field}.points[{k}]"), p))
                .collect::<Result<Vec<_>, _>>()?;
            Trajectory::Waypoints {
                points,
                speed: finite_positive(&format!("{field}.speed"), *speed, "the speed (m/s)")?,
            }
        }
    })
}

/// The most switches a `worst-case` trajectory may have.
const MAX_SWITCHES: usize = 1_000_000;

/// A `worst-case` trajectory (see [`TrajectoryFile::WorstCase`]) for gains α, β,
/// as waypoints up to `duration` (s): from `start`, each leg along the aligned
/// motion's sign at its midpoint, ending past the run's end so that it never holds.
pub(super) fn worst_case_trajectory<const D: usize>(
    field: &str,
    t: &TrajectoryFile,
    (alpha, beta): (Real, Real),
    duration: Real,
) -> Result<Trajectory<D>, ScenarioError> {
    let TrajectoryFile::WorstCase {
        start,
        direction: d,
        speed,
        peak_time,
    } = t
    else {
        return trajectory(field, t);
    };
    let start = vector::<D>(&format!("{field}.start"), start)?;
    let u = match d {
        Some(d) => direction::<D>(&format!("{field}.direction"), d)?,
        None => Vector::<D>::from_fn(|i, _| if i == 0 { 1.0 } else { 0.0 }),
    };
    let speed = finite_positive(&format!("{field}.speed"), *speed, "the speed (m/s)")?;
    let peak_time = finite_positive(
        &format!("{field}.peak_time"),
        *peak_time,
        "the peak time (s)",
    )?;
    let switches =
        tether_design::aligned_motion_switches(alpha, beta, peak_time, duration, MAX_SWITCHES)
            .ok_or_else(|| {
                ScenarioError::invalid(
                    field,
                    format!(
                        "more than {MAX_SWITCHES} reversals before the run ends: shorten the \
                         duration"
                    ),
                )
            })?;
    // Leg ends: each switch, then one leg past the end of the run.
    let mut ends = switches;
    ends.push(duration + 1.0);
    let (mut at, mut from) = (start, 0.0);
    let mut points = vec![start];
    for to in ends {
        let sign = tether_design::aligned_motion_sign(alpha, beta, peak_time, 0.5 * (from + to));
        at += u * (sign * speed * (to - from));
        points.push(at);
        from = to;
    }
    Ok(Trajectory::Waypoints { points, speed })
}

/// The most control periods a run may have.
pub(super) const MAX_PERIODS: u64 = (u32::MAX - 2) as u64;

/// The most vehicles a generator makes.
pub const MAX_GENERATED: usize = 10_000_000;
/// The most random pairs (rejection sampling against every earlier draw).
pub(super) const MAX_RANDOM_PAIRS: usize = 20_000;

/// The generated vehicles of a layout.
pub(super) fn generate<const D: usize>(
    g: &GeneratorFile,
    classes: &[ResolvedClass],
    seed: u64,
) -> Result<Vec<VehicleInit<D>>, ScenarioError> {
    match g {
        GeneratorFile::AntipodalCircle {
            count,
            radius,
            class,
        } => antipodal_circle(*count, *radius, class.as_deref(), classes),
        GeneratorFile::RandomPairs {
            count,
            size,
            min_spacing,
            class,
        } => random_pairs(*count, size, *min_spacing, class.as_deref(), classes, seed),
        GeneratorFile::GridSwap {
            rows,
            columns,
            layers,
            spacing,
            class,
        } => grid_swap(
            [*rows, *columns, *layers],
            *spacing,
            class.as_deref(),
            classes,
        ),
    }
}

/// A vehicle at rest at `start`, bound for `goal`.
fn goal_vehicle<const D: usize>(class: usize, start: Vector<D>, goal: Vector<D>) -> VehicleInit<D> {
    VehicleInit {
        class,
        start,
        velocity: Vector::<D>::zeros(),
        trajectory: Trajectory::Goal(goal),
    }
}

/// `count` vehicles evenly on a circle (2-D) or a Fibonacci sphere (3-D), each
/// bound for its antipode.
fn antipodal_circle<const D: usize>(
    count: usize,
    radius: Real,
    class: Option<&str>,
    classes: &[ResolvedClass],
) -> Result<Vec<VehicleInit<D>>, ScenarioError> {
    let zero = Vector::<D>::zeros();
    let class = class_index(classes, class, "generator.class")?;
    let radius = finite_positive("generator.radius", radius, "the radius (m)")?;
    if count > MAX_GENERATED {
        return Err(ScenarioError::invalid(
            "generator.count",
            format!("at most {MAX_GENERATED} vehicles"),
        ));
    }
    if count < 2 {
        return Err(ScenarioError::invalid(
            "generator.count",
            "needs at least 2 vehicles",
        ));
    }
    Ok((0..count)
        .map(|k| {
            let mut p = zero;
            if D == 2 {
                let theta = std::f64::consts::TAU * k as Real / count as Real;
                p[0] = radius * theta.cos();
                p[1] = radius * theta.sin();
            } else {
                // Fibonacci sphere.
                let z = 1.0 - 2.0 * (k as Real + 0.5) / count as Real;
                let rho = (1.0 - z * z).sqrt();
                let theta = k as Real * 2.399_963_229_728_653;
                p[0] = radius * rho * theta.cos();
                p[1] = radius * rho * theta.sin();
                p[2] = radius * z;
            }
            goal_vehicle(class, p, -p)
        })
        .collect())
}

/// `count` pairs of start and goal drawn uniformly in a box, each at least
/// `min_spacing` from the earlier ones, from the seed.
fn random_pairs<const D: usize>(
    count: usize,
    size: &[Real],
    min_spacing: Real,
    class: Option<&str>,
    classes: &[ResolvedClass],
    seed: u64,
) -> Result<Vec<VehicleInit<D>>, ScenarioError> {
    use rand::{Rng, SeedableRng};
    let class = class_index(classes, class, "generator.class")?;
    let size = vector::<D>("generator.size", size)?;
    if let Some(k) = size.iter().position(|&x| x <= 0.0) {
        return Err(ScenarioError::invalid(
            "generator.size",
            format!(
                "side {k} is {} m: every side of the box must be positive",
                Shown(size[k])
            ),
        ));
    }
    let spacing = finite_positive("generator.min_spacing", min_spacing, "the spacing (m)")?;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x05ee_d0f1_a7e5);
    if count > MAX_RANDOM_PAIRS {
        return Err(ScenarioError::invalid(
            "generator.count",
            format!("at most {MAX_RANDOM_PAIRS} random pairs (each draw checks every earlier one)"),
        ));
    }
    let mut draw = |taken: &[Vector<D>]| -> Option<Vector<D>> {
        for _ in 0..10_000 {
            let p = Vector::<D>::from_fn(|k, _| (rng.r#gen::<Real>() - 0.5) * size[k]);
            if taken.iter().all(|q| (p - q).norm() >= spacing) {
                return Some(p);
            }
        }
        None
    };
    let (mut starts, mut goals) = (Vec::new(), Vec::new());
    for _ in 0..count {
        let s = draw(&starts).ok_or_else(|| {
            ScenarioError::invalid(
                "generator.count",
                "the box is too small for that many vehicles at that spacing",
            )
        })?;
        starts.push(s);
        let g = draw(&goals).ok_or_else(|| {
            ScenarioError::invalid(
                "generator.count",
                "the box is too small for that many vehicles at that spacing",
            )
        })?;
        goals.push(g);
    }
    Ok(starts
        .into_iter()
        .zip(goals)
        .map(|(s, g)| goal_vehicle(class, s, g))
        .collect())
}

/// A grid of `[rows, columns, layers]` (layers in 3-D only) at `spacing`, each
/// vehicle bound for its mirror image through the centre.
fn grid_swap<const D: usize>(
    [rows, columns, layers]: [usize; 3],
    spacing: Real,
    class: Option<&str>,
    classes: &[ResolvedClass],
) -> Result<Vec<VehicleInit<D>>, ScenarioError> {
    let zero = Vector::<D>::zeros();
    let class = class_index(classes, class, "generator.class")?;
    let spacing = finite_positive("generator.spacing", spacing, "the spacing (m)")?;
    let layers = if D == 3 { layers } else { 1 };
    let total = rows
        .checked_mul(columns)
        .and_then(|x| x.checked_mul(layers));
    if total.is_none_or(|n| n > MAX_GENERATED) {
        return Err(ScenarioError::invalid(
            "generator.rows",
            format!("at most {MAX_GENERATED} vehicles"),
        ));
    }
    if rows * columns * layers < 2 {
        return Err(ScenarioError::invalid(
            "generator.rows",
            "needs at least 2 vehicles",
        ));
    }
    let mut out = Vec::new();
    for l in 0..layers {
        for r in 0..rows {
            for c in 0..columns {
                let mut p = zero;
                p[0] = (c as Real - (columns as Real - 1.0) / 2.0) * spacing;
                p[1] = (r as Real - (rows as Real - 1.0) / 2.0) * spacing;
                if D == 3 {
                    p[2] = (l as Real - (layers as Real - 1.0) / 2.0) * spacing;
                }
                out.push(goal_vehicle(class, p, -p));
            }
        }
    }
    Ok(out)
}

/// Draws uniformly from the ball of `radius` (rejection from its cube).
pub(super) fn in_ball<const D: usize>(rng: &mut impl rand::Rng, radius: Real) -> Vector<D> {
    if radius == 0.0 {
        return Vector::<D>::zeros();
    }
    loop {
        let v = Vector::<D>::from_fn(|_, _| 2.0 * rng.r#gen::<Real>() - 1.0);
        if v.norm_squared() <= 1.0 {
            return v * radius;
        }
    }
}

/// Applies the seeded perturbations, vehicle by vehicle in order.
pub(super) fn perturb<const D: usize>(
    p: &PerturbFile,
    seed: u64,
    vehicles: &mut [VehicleInit<D>],
) -> Result<(), ScenarioError> {
    use rand::SeedableRng;
    for (field, v) in [
        ("perturb.start_jitter", p.start_jitter),
        ("perturb.goal_jitter", p.goal_jitter),
        ("perturb.initial_speed", p.initial_speed),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ScenarioError::invalid(
                field,
                format!("must be a finite radius ≥ 0, not {}", Shown(v)),
            ));
        }
    }
    if p.is_none() {
        return Ok(());
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x9e27_b5a1_0c3d_4f68);
    for v in vehicles {
        v.start += in_ball::<D>(&mut rng, p.start_jitter);
        let goal_offset = in_ball::<D>(&mut rng, p.goal_jitter);
        if let Trajectory::Goal(g) = &mut v.trajectory {
            *g += goal_offset;
        }
        v.velocity += in_ball::<D>(&mut rng, p.initial_speed);
    }
    Ok(())
}

/// The field that sets where the generator places its vehicles, and whether the
/// placement depends on the seed.
pub(super) fn generator_field(f: &ScenarioFile) -> (&'static str, bool) {
    match &f.generator {
        Some(GeneratorFile::AntipodalCircle { .. }) => ("generator.radius", false),
        Some(GeneratorFile::RandomPairs { .. }) => ("generator.min_spacing", true),
        Some(GeneratorFile::GridSwap { .. }) => ("generator.spacing", false),
        None => ("generator", false),
    }
}

#[cfg(test)]
mod tests {
    use super::super::BuiltScenario;
    use super::super::testing::{built, swap};
    use super::*;

    fn starts_and_goals(text: &str) -> Vec<(Vector<2>, Vector<2>)> {
        let run = built(text).expect("builds");
        let BuiltScenario::Two(sim) = &run.simulation else {
            panic!("2-D")
        };
        sim.agents()
            .iter()
            .zip(sim.trajectories())
            .map(|(a, t)| (a.position, t.sample(0.0).0))
            .collect()
    }

    #[test]
    fn the_antipodal_circle_sends_each_vehicle_across_the_centre() {
        let text = swap("[generator]\nkind = \"antipodal-circle\"\ncount = 6\nradius = 5.0");
        for (s, g) in starts_and_goals(&text) {
            assert!((s.norm() - 5.0).abs() < 1e-12 && (s + g).norm() < 1e-12);
        }
    }

    #[test]
    fn random_pairs_keep_their_spacing_and_the_jitter_its_ball() {
        let text = format!(
            "seed = 3\n{}",
            swap(
                "[generator]\nkind = \"random-pairs\"\ncount = 8\nsize = [30.0, 30.0]\nmin_spacing = 3.5"
            )
        );
        let pairs = starts_and_goals(&text);
        for (k, (s, g)) in pairs.iter().enumerate() {
            assert!(s.iter().chain(g.iter()).all(|x| x.abs() <= 15.0));
            for (t, h) in &pairs[k + 1..] {
                assert!((s - t).norm() >= 3.5 && (g - h).norm() >= 3.5);
            }
        }
        let jittered = format!("{text}\n[perturb]\nstart_jitter = 0.1");
        for ((s, _), (j, _)) in pairs.iter().zip(starts_and_goals(&jittered)) {
            assert!((s - j).norm() <= 0.1);
        }
    }
}
