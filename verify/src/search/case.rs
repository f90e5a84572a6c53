//! A case: one random scenario that meets the guarantee's hypotheses, drawn by a
//! proptest strategy from a template, and the scenario file it becomes.
//!
//! The strategy lists every choice simplest first (a fixed goal before a circle, no
//! disturbance before wind and the tracker's worst case last, rest before motion, the template's dimension before
//! the other), so proptest's shrinking (`ValueTree::simplify`) moves towards fewer
//! vehicles, shorter runs, simpler trajectories and smaller disturbances.

use proptest::prelude::*;
use proptest::strategy::SBoxedStrategy;
use serde::{Deserialize, Serialize};
use tether_sim::{DisturbanceFile, PerturbFile, ScenarioFile, TrajectoryFile, VehicleFile};

use super::layout::{Layout, Point, place};
use super::template::Template;

/// A desired trajectory, relative to the vehicle's goal.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TrajectoryDraw {
    /// The goal itself.
    Goal,
    /// A circle about the goal: radius `size` × spacing, speed `speed` × v^d.
    Circle {
        /// Radius over the start spacing.
        size: f64,
        /// Speed over v^d, in (0, 1].
        speed: f64,
        /// Clockwise.
        clockwise: bool,
    },
    /// Gerono's lemniscate about the goal: half-width `size` × spacing.
    Lemniscate {
        /// Half-width over the start spacing.
        size: f64,
        /// Peak speed over v^d, in (0, 1].
        speed: f64,
    },
    /// Through a detour point (`detour` × spacing off the straight line) to the
    /// goal, at `speed` × v^d.
    Waypoints {
        /// Offset of the middle point over the start spacing.
        detour: f64,
        /// Speed over v^d, in (0, 1].
        speed: f64,
    },
    /// The tracker's aligned worst-case motion for the vehicle's gains
    /// (`paper/PEAK.md`, the motion part of ε_pp): from the start, back and forth
    /// along `angle` (rad, in the x–y plane) at `speed` × v^d, peaking at `peak` ×
    /// the case's duration (the goal is not used).
    WorstCase {
        /// Speed over v^d, in (0, 1].
        speed: f64,
        /// rad.
        angle: f64,
        /// The peak time over the duration, in (0, 1].
        peak: f64,
    },
}

/// One vehicle of a case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleDraw {
    /// Its class, an index into the template's classes (taken modulo their count).
    pub class: usize,
    /// Its desired trajectory.
    pub trajectory: TrajectoryDraw,
    /// ‖q̇(0)‖ over its class's v̄, in [0, 1).
    pub initial_speed: f64,
    /// The direction of q̇(0): azimuth, rad.
    pub heading: f64,
    /// The direction of q̇(0): elevation, rad (3-D only).
    pub elevation: f64,
}

/// A disturbance, as a fraction of each vehicle's Δ.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DisturbanceDraw {
    /// d = 0.
    None,
    /// Constant wind at `angle` (rad, in the x–y plane).
    Wind {
        /// f ∈ [0, 1).
        fraction: f64,
        /// rad.
        angle: f64,
    },
    /// Piecewise-constant random draws.
    Random {
        /// f ∈ [0, 1).
        fraction: f64,
        /// Hold time, s.
        period: f64,
    },
    /// Sinusoidal gusts.
    Gusts {
        /// f ∈ [0, 1).
        fraction: f64,
        /// rad.
        angle: f64,
        /// s.
        period: f64,
    },
    /// Pushing each vehicle away from its virtual agent (along q − p): the worst
    /// case of Prop. 3's proof.
    Adversarial {
        /// f ∈ [0, 1).
        fraction: f64,
    },
    /// The tracker's aligned worst case for each vehicle's gains (`paper/PEAK.md`),
    /// along `angle` (rad, in the x–y plane), peaking at `peak` × the case's duration.
    WorstCase {
        /// f ∈ [0, 1).
        fraction: f64,
        /// rad.
        angle: f64,
        /// The peak time over the duration, in (0, 1].
        peak: f64,
    },
}

impl DisturbanceDraw {
    /// Its kind's name in reports and results (as serialised).
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Wind { .. } => "wind",
            Self::Random { .. } => "random",
            Self::Gusts { .. } => "gusts",
            Self::Adversarial { .. } => "adversarial",
            Self::WorstCase { .. } => "worst-case",
        }
    }
}

/// One generated case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// 2 or 3.
    pub dimension: u8,
    /// The layout of starts and goals.
    pub layout: Layout,
    /// The start spacing over the least Prop. 4 allows, ≥ 1 (1: exactly the least).
    pub spacing: f64,
    /// The vehicles (1 to the template's bound).
    pub vehicles: Vec<VehicleDraw>,
    /// Simulated time, s.
    pub duration: f64,
    /// The disturbance.
    pub disturbance: DisturbanceDraw,
    /// The seed of the random layouts and of random disturbances (below 2⁶³).
    pub seed: u64,
}

/// The shortest case, s.
pub const MIN_DURATION: f64 = 1.0;

/// How a search draws its cases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// The longest case, s (at least [`MIN_DURATION`]).
    pub max_duration: f64,
    /// Whether to draw 3-D cases from a 2-D template and the reverse.
    pub both_dimensions: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_duration: 15.0,
            both_dimensions: true,
        }
    }
}

/// A fraction k/1000 for k in `range`: proptest shrinks integers to the least
/// that still fails (its float search gives up after one try).
fn per_mille(range: std::ops::RangeInclusive<u32>) -> impl Strategy<Value = f64> {
    range.prop_map(|k| f64::from(k) / 1000.0)
}

/// A speed fraction in (0, 1], shrinking towards the slowest.
fn speed() -> impl Strategy<Value = f64> {
    prop_oneof![Just(1.0), per_mille(50..=1000)]
}

fn trajectory(moving: bool) -> SBoxedStrategy<TrajectoryDraw> {
    if !moving {
        return Just(TrajectoryDraw::Goal).sboxed();
    }
    prop_oneof![
        Just(TrajectoryDraw::Goal),
        (0.2..2.0, speed()).prop_map(|(detour, speed)| TrajectoryDraw::Waypoints { detour, speed }),
        (0.1..2.0, speed(), any::<bool>()).prop_map(|(size, speed, clockwise)| {
            TrajectoryDraw::Circle {
                size,
                speed,
                clockwise,
            }
        }),
        (0.1..2.0, speed()).prop_map(|(size, speed)| TrajectoryDraw::Lemniscate { size, speed }),
        // Last, so that shrinking moves away from it.
        (speed(), 0.0..std::f64::consts::TAU, per_mille(1..=1000))
            .prop_map(|(speed, angle, peak)| TrajectoryDraw::WorstCase { speed, angle, peak }),
    ]
    .sboxed()
}

fn disturbance(disturbed: bool) -> SBoxedStrategy<DisturbanceDraw> {
    if !disturbed {
        return Just(DisturbanceDraw::None).sboxed();
    }
    let fraction = || prop_oneof![per_mille(0..=999), Just(0.999)];
    let angle = || 0.0..std::f64::consts::TAU;
    prop_oneof![
        Just(DisturbanceDraw::None),
        (fraction(), angle())
            .prop_map(|(fraction, angle)| DisturbanceDraw::Wind { fraction, angle }),
        (fraction(), 0.05..2.0)
            .prop_map(|(fraction, period)| DisturbanceDraw::Random { fraction, period }),
        (fraction(), angle(), 0.2..5.0).prop_map(|(fraction, angle, period)| {
            DisturbanceDraw::Gusts {
                fraction,
                angle,
                period,
            }
        }),
        fraction().prop_map(|fraction| DisturbanceDraw::Adversarial { fraction }),
        (fraction(), angle(), per_mille(1..=1000)).prop_map(|(fraction, angle, peak)| {
            DisturbanceDraw::WorstCase {
                fraction,
                angle,
                peak,
            }
        }),
    ]
    .sboxed()
}

/// The strategy of a template's cases.
pub fn case_strategy(template: &Template, limits: &Limits) -> SBoxedStrategy<Case> {
    let moving = template.desired_speed_bound() > 0.0;
    let disturbed = template.disturbance_bound() > 0.0;
    let classes = template.classes.len().max(1);
    let vehicle = (
        0..classes,
        trajectory(moving),
        prop_oneof![Just(0.0), per_mille(0..=999)],
        0.0..std::f64::consts::TAU,
        -1.5..1.5,
    )
        .prop_map(
            |(class, trajectory, initial_speed, heading, elevation)| VehicleDraw {
                class,
                trajectory,
                initial_speed,
                heading,
                elevation,
            },
        );
    let own = template.file.dimension;
    let dimension = if limits.both_dimensions {
        prop_oneof![Just(own), Just(5 - own)].sboxed()
    } else {
        Just(own).sboxed()
    };
    let layout = prop_oneof![
        Just(Layout::RandomPairs),
        Just(Layout::Swap),
        Just(Layout::Circle),
        Just(Layout::CrossingFlows),
        Just(Layout::DenseCluster),
    ];
    // In whole milliseconds: proptest's integer search shrinks a duration to the
    // least that fails, its float search gives up after one try.
    let most = (limits.max_duration.max(MIN_DURATION) * 1000.0).round() as u64;
    let least = (MIN_DURATION * 1000.0) as u64;
    let duration = (least..=most.max(least)).prop_map(|ms| ms as f64 / 1000.0);
    // proptest shrinks a tuple member by member, in order: what makes a
    // counterexample small comes first.
    (
        proptest::collection::vec(vehicle, 1..=template.max_vehicles),
        duration,
        disturbance(disturbed),
        dimension,
        layout,
        prop_oneof![Just(1.0), 1.0..3.0],
        // Below 2⁶³: TOML integers are signed.
        0..=i64::MAX as u64,
    )
        .prop_map(
            |(vehicles, duration, disturbance, dimension, layout, spacing, seed)| Case {
                dimension,
                layout,
                spacing,
                vehicles,
                duration,
                disturbance,
                seed,
            },
        )
        .sboxed()
}

/// A point as a coordinate list of `dimension` entries.
fn coordinates(p: &Point, dimension: u8) -> Vec<f64> {
    p[..usize::from(dimension)].to_vec()
}

/// A direction in the x–y plane (and z = 0 in 3-D).
fn planar(angle: f64, dimension: u8) -> Vec<f64> {
    let mut d = vec![angle.cos(), angle.sin()];
    if dimension == 3 {
        d.push(0.0);
    }
    d
}

impl Case {
    /// The scenario file of this case of `template`: the template's classes, radii,
    /// controller and time stepping, the case's vehicles, duration and disturbance.
    pub fn scenario(&self, template: &Template, name: &str) -> ScenarioFile {
        let mut f = template.file.clone();
        let d = self.dimension;
        f.name = Some(name.to_owned());
        f.description = Some(format!(
            "A case of `tether verify search` on the template `{}`.",
            template.name
        ));
        f.dimension = d;
        // Whole control periods, as a run lasts.
        f.duration = (self.duration * f.control_rate).round().max(1.0) / f.control_rate;
        f.seed = self.seed;
        f.generator = None;
        f.perturb = PerturbFile::default();
        let s = template.spacing * self.spacing;
        let placed = place(self.layout, self.vehicles.len(), s, d, self.seed);
        let classes = template.classes.len().max(1);
        f.vehicles = self
            .vehicles
            .iter()
            .zip(&placed)
            .map(|(v, (start, goal))| {
                let k = v.class % classes;
                let class = template.classes.get(k);
                let vd = class.map_or(0.0, |c| c.desired_speed_bound);
                let vbar = class.map_or(0.0, |c| c.speed_bound);
                // Speeds a relative 10⁻⁹ inside their bounds, for the rounding of the
                // periods.
                let inside = 1.0 - 1e-9;
                let trajectory = match &v.trajectory {
                    TrajectoryDraw::Goal => TrajectoryFile::Goal {
                        goal: coordinates(goal, d),
                    },
                    TrajectoryDraw::Circle {
                        size,
                        speed,
                        clockwise,
                    } => {
                        let radius = size * s;
                        TrajectoryFile::Circle {
                            center: coordinates(goal, d),
                            radius,
                            period: std::f64::consts::TAU * radius / (speed * vd * inside),
                            turn: if *clockwise {
                                tether_sim::trajectory::Turn::Cw
                            } else {
                                tether_sim::trajectory::Turn::Ccw
                            },
                            phase: 0.0,
                        }
                    }
                    TrajectoryDraw::Lemniscate { size, speed } => {
                        let half = size * s;
                        TrajectoryFile::Lemniscate {
                            center: coordinates(goal, d),
                            size: half,
                            period: std::f64::consts::SQRT_2 * std::f64::consts::TAU * half
                                / (speed * vd * inside),
                            phase: 0.0,
                        }
                    }
                    TrajectoryDraw::Waypoints { detour, speed } => {
                        let mid: Point = [
                            (start[0] + goal[0]) / 2.0 + detour * s,
                            (start[1] + goal[1]) / 2.0 + detour * s,
                            (start[2] + goal[2]) / 2.0,
                        ];
                        TrajectoryFile::Waypoints {
                            points: vec![coordinates(&mid, d), coordinates(goal, d)],
                            speed: speed * vd * inside,
                        }
                    }
                    TrajectoryDraw::WorstCase { speed, angle, peak } => TrajectoryFile::WorstCase {
                        start: coordinates(start, d),
                        direction: Some(planar(*angle, d)),
                        speed: speed * vd * inside,
                        peak_time: peak * f.duration,
                    },
                };
                let speed = v.initial_speed * vbar * inside;
                let mut velocity = if d == 3 {
                    vec![
                        v.elevation.cos() * v.heading.cos(),
                        v.elevation.cos() * v.heading.sin(),
                        v.elevation.sin(),
                    ]
                } else {
                    vec![v.heading.cos(), v.heading.sin()]
                };
                velocity.iter_mut().for_each(|x| *x *= speed);
                VehicleFile {
                    class: class.map(|c| c.name.clone()),
                    start: Some(coordinates(start, d)),
                    velocity: Some(velocity),
                    goal: None,
                    trajectory: Some(trajectory),
                }
            })
            .collect();
        f.disturbance = Some(match &self.disturbance {
            DisturbanceDraw::None => DisturbanceFile::None,
            DisturbanceDraw::Wind { fraction, angle } => DisturbanceFile::Wind {
                fraction: *fraction,
                direction: planar(*angle, d),
            },
            DisturbanceDraw::Random { fraction, period } => DisturbanceFile::Random {
                fraction: *fraction,
                period: *period,
            },
            DisturbanceDraw::Gusts {
                fraction,
                angle,
                period,
            } => DisturbanceFile::Gusts {
                fraction: *fraction,
                direction: planar(*angle, d),
                period: *period,
            },
            DisturbanceDraw::Adversarial { fraction } => DisturbanceFile::Adversarial {
                fraction: *fraction,
            },
            DisturbanceDraw::WorstCase {
                fraction,
                angle,
                peak,
            } => DisturbanceFile::WorstCase {
                fraction: *fraction,
                direction: Some(planar(*angle, d)),
                peak_time: peak * f.duration,
            },
        });
        f
    }

    /// Whether every vehicle starts at rest (the peak certificate's hypothesis).
    pub fn from_rest(&self) -> bool {
        self.vehicles.iter().all(|v| v.initial_speed == 0.0)
    }
}
