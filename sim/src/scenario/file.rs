//! The scenario file format: the serde types of a scenario as written, with
//! their defaults (validated later, when the scenario is built).

use serde::{Deserialize, Serialize};
use tether_design::{Bound, ClassParams};

use crate::Real;
use crate::trajectory::Turn;

/// A number, or a rule that computes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RadiusChoice {
    /// Given, m.
    Value(Real),
    /// A named rule.
    Rule(RadiusRule),
}

/// How R is chosen when not given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RadiusRule {
    /// R = r + 4 max ε_certified + margin.
    Certified,
}

/// Which ε sets r_p = r + 2ε and R_p = R − 2ε.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EpsilonChoice {
    /// Given, m.
    Value(Real),
    /// A named rule.
    Rule(EpsilonRule),
}

/// The named rules for ε.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EpsilonRule {
    /// The certified ε of each class (Prop. 3 at its gains); r_p, R_p use the max.
    Certified,
    /// The paper's Sec. VI rule R = r + 4ε + margin, solved for ε.
    PaperRule,
}

fn default_margin() -> Real {
    0.02
}

/// The radii of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadiiFile {
    /// r, m.
    pub safety: Real,
    /// R, m, or "certified".
    pub sensing: RadiusChoice,
    /// The ε for r_p and R_p: a number, "certified" or "paper-rule". Default certified.
    #[serde(default = "default_epsilon")]
    pub epsilon: EpsilonChoice,
    /// The margin in R = r + 4ε + margin, m (default 0.02, the paper's).
    #[serde(default = "default_margin")]
    pub sensing_margin: Real,
}

fn default_epsilon() -> EpsilonChoice {
    EpsilonChoice::Rule(EpsilonRule::Certified)
}

/// A class in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassFile {
    /// Its name, used by vehicles.
    pub name: String,
    /// μ, m/s².
    pub accel_bound: Real,
    /// Δ, m/s².
    #[serde(default)]
    pub disturbance_bound: Real,
    /// v^d, m/s: every trajectory of the class must respect it.
    #[serde(default)]
    pub desired_speed_bound: Real,
    /// ρ, m/s.
    pub planner_speed: Real,
    /// σ, m.
    #[serde(default = "default_sigma")]
    pub sigma: Real,
    /// γ, m.
    #[serde(default = "default_gamma")]
    pub gamma: Real,
    /// α, 1/s (with β; both absent: optimal gains).
    pub alpha: Option<Real>,
    /// β, 1/s².
    pub beta: Option<Real>,
    /// Δ_d, m/s²: the disturbance bound the gains and the tracker's saturation
    /// levels are designed for, at least Δ. Default: for optimal gains, the least
    /// that covers the zero-order hold at the control rate (Δ + δ_h, see
    /// `tether_design::optimise_sampled`); for given gains, Δ.
    #[serde(default)]
    pub design_disturbance_bound: Option<Real>,
}

fn default_sigma() -> Real {
    tether_design::DEFAULT_SIGMA
}

impl ClassFile {
    /// The class's design parameters (not yet validated).
    pub fn params(&self) -> ClassParams {
        ClassParams {
            accel_bound: self.accel_bound,
            disturbance_bound: self.disturbance_bound,
            desired_speed_bound: self.desired_speed_bound,
            planner_speed: self.planner_speed,
            sigma: self.sigma,
            gamma: self.gamma,
        }
    }
}

fn default_gamma() -> Real {
    tether_design::DEFAULT_GAMMA
}

/// A desired trajectory in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectoryFile {
    /// A fixed goal.
    Goal {
        /// m.
        goal: Vec<Real>,
    },
    /// A circle in the x–y plane.
    Circle {
        /// m.
        center: Vec<Real>,
        /// m.
        radius: Real,
        /// s.
        period: Real,
        /// "ccw" (default) or "cw".
        #[serde(default)]
        turn: Turn,
        /// rad.
        #[serde(default)]
        phase: Real,
    },
    /// Gerono's lemniscate in the x–y plane.
    Lemniscate {
        /// m.
        center: Vec<Real>,
        /// Half-width, m.
        size: Real,
        /// s.
        period: Real,
        /// rad.
        #[serde(default)]
        phase: Real,
    },
    /// A polyline at constant speed.
    Waypoints {
        /// m.
        points: Vec<Vec<Real>>,
        /// m/s.
        speed: Real,
    },
    /// The tracker's aligned worst-case motion for the vehicle's class gains
    /// (PEAK.md): from `start`, back and forth along `direction` at `speed`, moving
    /// along `sign h_ew(T − t)·direction`, so that a virtual agent following it
    /// drives ‖q − p‖ towards `speed·∫₀ᵀ|h_ew|` at T = `peak_time` (pair it with
    /// `[disturbance] kind = "worst-case"` at the same T and direction for the
    /// whole worst case). Resolved into waypoints when the scenario is built.
    WorstCase {
        /// m.
        start: Vec<Real>,
        /// A non-zero direction (default the first axis).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        direction: Option<Vec<Real>>,
        /// m/s (at most the class's v^d, as every trajectory).
        speed: Real,
        /// The time T at which the error peaks, s.
        peak_time: Real,
    },
}

/// A vehicle in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Its class (may be left out when there is one class).
    pub class: Option<String>,
    /// q(0), m (default: the trajectory's point at τ = 0).
    pub start: Option<Vec<Real>>,
    /// q̇(0), m/s (default 0).
    pub velocity: Option<Vec<Real>>,
    /// Shorthand for a fixed-goal trajectory: the goal q^d, m.
    pub goal: Option<Vec<Real>>,
    /// The desired trajectory.
    pub trajectory: Option<TrajectoryFile>,
}

/// A generated layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum GeneratorFile {
    /// `count` vehicles evenly on a circle (2-D) or a Fibonacci sphere (3-D) of
    /// `radius`, each going to its antipode.
    AntipodalCircle {
        /// How many.
        count: usize,
        /// m.
        radius: Real,
        /// The class (default: the only one).
        class: Option<String>,
    },
    /// `count` random start/goal pairs in a box of side lengths `size` centred at the
    /// origin, with starts and goals each at least `min_spacing` apart.
    RandomPairs {
        /// How many.
        count: usize,
        /// m, one per axis.
        size: Vec<Real>,
        /// m.
        min_spacing: Real,
        /// The class.
        class: Option<String>,
    },
    /// A `rows × columns (× layers)` grid whose vehicles swap to the mirrored position
    /// through the centre.
    GridSwap {
        /// Rows.
        rows: usize,
        /// Columns.
        columns: usize,
        /// Layers (3-D only, default 1).
        #[serde(default = "one_usize")]
        layers: usize,
        /// m.
        spacing: Real,
        /// The class.
        class: Option<String>,
    },
}

fn one_usize() -> usize {
    1
}

/// A disturbance in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceFile {
    /// d = 0.
    None,
    /// Constant wind `f Δ u`.
    Wind {
        /// f ∈ [0, 1).
        fraction: Real,
        /// A non-zero direction.
        direction: Vec<Real>,
    },
    /// Piecewise-constant random draws in the ball of radius `f Δ`.
    Random {
        /// f ∈ [0, 1).
        fraction: Real,
        /// Hold time, s.
        period: Real,
    },
    /// Sinusoidal gusts `f Δ u sin(2πt/T + φ_i)`.
    Gusts {
        /// f ∈ [0, 1).
        fraction: Real,
        /// A non-zero direction.
        direction: Vec<Real>,
        /// s.
        period: Real,
    },
    /// Always pushing each vehicle away from its virtual agent, at `f Δ`.
    Adversarial {
        /// f ∈ [0, 1) (default 0.999).
        #[serde(default = "adversarial_default")]
        fraction: Real,
    },
    /// The tracker's aligned worst case for each vehicle's gains: `f Δ u`, its sign
    /// flipping at the zeros of the error response `h_ed(T − t)` (`paper/PEAK.md`).
    WorstCase {
        /// f ∈ [0, 1) (default 0.999).
        #[serde(default = "adversarial_default")]
        fraction: Real,
        /// A non-zero direction (default the first axis).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        direction: Option<Vec<Real>>,
        /// The time T at which the error peaks, s.
        peak_time: Real,
    },
}

fn adversarial_default() -> Real {
    0.999
}

/// The baseline's gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineFile {
    /// k_p of (11), 1/s² (default 100).
    #[serde(default = "default_kp")]
    pub kp: Real,
    /// k_v of (11), 1/s (default 60).
    #[serde(default = "default_kv")]
    pub kv: Real,
    /// k_v of the speed-matched variant, 1/s (default 60).
    #[serde(default = "default_kv")]
    pub matched_kv: Real,
}

fn default_kp() -> Real {
    100.0
}

fn default_kv() -> Real {
    60.0
}

impl Default for BaselineFile {
    fn default() -> Self {
        Self {
            kp: default_kp(),
            kv: default_kv(),
            matched_kv: default_kv(),
        }
    }
}

/// The controller named in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerName {
    /// Planner + tracker.
    #[default]
    TwoLayer,
    /// The paper's (11).
    Baseline,
    /// The speed-matched baseline.
    BaselineMatched,
}

impl ControllerName {
    /// The name as files and flags spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::TwoLayer => "two-layer",
            Self::Baseline => "baseline",
            Self::BaselineMatched => "baseline-matched",
        }
    }
}

/// A scenario file as written (not yet validated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A name.
    pub name: Option<String>,
    /// What it shows.
    pub description: Option<String>,
    /// 2 or 3.
    #[serde(default = "two")]
    pub dimension: u8,
    /// Simulated time, s.
    pub duration: Real,
    /// The controller's rate, Hz (default 1000).
    #[serde(default = "default_rate")]
    pub control_rate: Real,
    /// The planner's error tolerance per control period, m (default 1e-7).
    #[serde(default = "default_tolerance")]
    pub planner_tolerance: Real,
    /// Which controller.
    #[serde(default)]
    pub controller: ControllerName,
    /// Assumption IV.2 (default true). Turning it off voids the guarantee.
    #[serde(default = "yes")]
    pub pause_clocks: bool,
    /// Seed of the random disturbance and generators.
    #[serde(default)]
    pub seed: u64,
    /// Arrival tolerance, m (default 0.05).
    #[serde(default = "default_arrival")]
    pub arrival_tolerance: Real,
    /// Stall window for deadlocks, s (default 2).
    #[serde(default = "default_stall")]
    pub stall_window: Real,
    /// Which certificate bounds ‖q − p‖ for `radii.epsilon = "certified"` and
    /// `radii.sensing = "certified"`, and which one optimal gains minimise:
    /// `"prop3"` (the default: the paper's rule, so that a file keeps its meaning),
    /// `"peak"` (the peak certificate alone, from rest) or `"best"` (Prop. 3's
    /// gains, bounded by the smaller certified of ε and ε_pp).
    #[serde(default)]
    pub bound: Bound,
    /// The radii.
    pub radii: RadiiFile,
    /// The baseline's gains.
    #[serde(default)]
    pub baseline: BaselineFile,
    /// Classes.
    #[serde(rename = "class")]
    pub classes: Vec<ClassFile>,
    /// The disturbance (default none).
    pub disturbance: Option<DisturbanceFile>,
    /// Listed vehicles.
    #[serde(default, rename = "vehicle")]
    pub vehicles: Vec<VehicleFile>,
    /// A generated layout, added after the listed vehicles.
    pub generator: Option<GeneratorFile>,
    /// Seeded random perturbations of every vehicle's start, goal and initial
    /// velocity (default none).
    #[serde(default)]
    pub perturb: PerturbFile,
}

/// Random perturbations of the vehicles, drawn from the scenario's seed: what a
/// Monte Carlo campaign varies between runs.
///
/// Each vehicle, in order (listed ones, then generated ones), draws its start offset,
/// its goal offset and its extra initial velocity, each uniform in a ball.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PerturbFile {
    /// Each start moves by a uniform draw from the ball of this radius, m (default 0).
    #[serde(default)]
    pub start_jitter: Real,
    /// Each fixed goal moves likewise, m (default 0; other trajectories are kept).
    #[serde(default)]
    pub goal_jitter: Real,
    /// Each initial velocity gains a uniform draw from the ball of this radius, m/s
    /// (default 0).
    #[serde(default)]
    pub initial_speed: Real,
}

impl PerturbFile {
    pub(super) fn is_none(&self) -> bool {
        self.start_jitter == 0.0 && self.goal_jitter == 0.0 && self.initial_speed == 0.0
    }
}

fn two() -> u8 {
    2
}
fn default_rate() -> Real {
    1000.0
}
fn default_tolerance() -> Real {
    1e-7
}
fn yes() -> bool {
    true
}
fn default_arrival() -> Real {
    0.05
}
fn default_stall() -> Real {
    2.0
}

impl ScenarioFile {
    /// The controller name for the two-layer controller.
    pub fn two_layer() -> ControllerName {
        ControllerName::TwoLayer
    }
    /// The controller name for the paper's baseline.
    pub fn baseline() -> ControllerName {
        ControllerName::Baseline
    }
    /// The controller name for the speed-matched baseline.
    pub fn baseline_matched() -> ControllerName {
        ControllerName::BaselineMatched
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{parse, swap};
    use super::*;

    #[test]
    fn defaults_fill_what_a_file_leaves_out() {
        let s = parse(&swap("[[vehicle]]\nstart = [0.0, 0.0]\ngoal = [1.0, 0.0]")).unwrap();
        let f = &s.file;
        assert_eq!(f.dimension, 2);
        assert_eq!(f.planner_tolerance, 1e-7);
        assert!(f.pause_clocks);
        assert_eq!(f.controller, ControllerName::TwoLayer);
        assert_eq!(f.classes[0].sigma, 1.0);
        assert_eq!(f.classes[0].gamma, 0.05);
        assert_eq!(f.classes[0].design_disturbance_bound, None);
        assert_eq!((f.baseline.kp, f.baseline.kv), (100.0, 60.0));
        assert!(f.perturb.is_none());
        assert_eq!(ControllerName::BaselineMatched.name(), "baseline-matched");
    }

    #[test]
    fn a_class_file_carries_exactly_the_design_crates_class_fields() {
        // The serde copy of `ClassParams` (`ClassFile` adds the name, gains and Δ_d):
        // its other fields, read back as `ClassParams` (which refuses unknown and
        // needs every required field), are `params()`.
        let s = parse(&swap("sigma = 0.7\ngamma = 0.2\ndisturbance_bound = 1.5")).unwrap();
        let c = &s.file.classes[0];
        let mut table = toml::Value::try_from(c).unwrap();
        let t = table.as_table_mut().unwrap();
        for own in ["name", "alpha", "beta", "design_disturbance_bound"] {
            t.remove(own);
        }
        let back: ClassParams = table.try_into().expect("the same fields");
        assert_eq!(back, c.params());
    }

    #[test]
    fn unknown_keys_are_refused() {
        let e = parse(&swap("colour = \"red\"")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
    }
}
