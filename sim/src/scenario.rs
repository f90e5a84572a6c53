//! Scenario files: the format, its validation, the standard generated layouts, and
//! the check of the guarantee's hypotheses before a run.
//!
//! A scenario names its classes (gains optimal from the design crate, or given), its
//! radii (r; R given or certified; the ε behind r_p and R_p: certified, the paper's
//! rule R = r + 4ε + margin, or given), its vehicles (listed, or generated), a
//! disturbance, a controller and the time stepping.

use std::path::Path;

use serde::{Deserialize, Serialize};
use tether_design::{
    ClassParams, DesignOptions, HoldCoverage, Rounding, Shown, VehicleClass, analyse_best_lambda,
    check_name, directed, optimise, optimise_sampled,
};

use crate::controllers::{PlannerGains, TrackerGains};
use crate::disturbance::Disturbance;
use crate::engine::{
    ClassModel, Controller, NoObserver, Observer, Settings, Simulation, VehicleInit,
};
use crate::error::SimError;
use crate::metrics::RunReport;
use crate::neighbours::{NeighbourGrid, crowded_pair};
use crate::trajectory::{Trajectory, Turn};
use crate::{Real, Vector};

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
    #[serde(default = "one")]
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

fn one() -> Real {
    1.0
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
    0.05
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
    /// Shorthand for a fixed-goal trajectory.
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
    fn is_none(&self) -> bool {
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

/// A parsed scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The content.
    pub file: ScenarioFile,
}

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
    /// Certified ε per class, when the class's gains are certified, m.
    pub certified_epsilon: Vec<(String, Option<Real>)>,
    /// Per class, whether its gains and saturation levels cover the zero-order
    /// hold of the control period (Δ + δ_h ≤ Δ_d, soundly).
    pub hold: Vec<(String, HoldCoverage)>,
    /// What the guarantee assumes rather than checks (two-layer).
    pub assumptions: Vec<String>,
}

/// A scenario ready to run, in its dimension.
pub enum BuiltScenario {
    /// n = 2.
    Two(Simulation<2>),
    /// n = 3.
    Three(Simulation<3>),
}

/// A built scenario with its hypotheses report.
pub struct SimRun {
    /// The simulation.
    pub simulation: BuiltScenario,
    /// The hypotheses check.
    pub hypotheses: Hypotheses,
    /// The scenario's name.
    pub name: String,
}

impl SimRun {
    /// Runs with no observer.
    pub fn run(&mut self) -> RunReport {
        match &mut self.simulation {
            BuiltScenario::Two(s) => s.run(&mut NoObserver),
            BuiltScenario::Three(s) => s.run(&mut NoObserver),
        }
    }

    /// Runs with an observer for either dimension.
    pub fn run_observed<O: Observer<2> + Observer<3>>(&mut self, observer: &mut O) -> RunReport {
        match &mut self.simulation {
            BuiltScenario::Two(s) => s.run(observer),
            BuiltScenario::Three(s) => s.run(observer),
        }
    }
}

fn finite_positive(field: &str, v: Real, what: &str) -> Result<Real, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::invalid(
            field,
            format!("{what} must be a finite positive number, not {}", Shown(v)),
        ))
    }
}

fn fraction(field: &str, f: Real) -> Result<Real, SimError> {
    if f.is_finite() && (0.0..1.0).contains(&f) {
        Ok(f)
    } else {
        Err(SimError::invalid(
            field,
            format!(
                "must lie in [0, 1) so that ‖d‖ < Δ strictly, not {}",
                Shown(f)
            ),
        ))
    }
}

/// The largest coordinate a scenario may give (m, or m/s for a velocity): 10,000
/// km, beyond Earth-centred coordinates, where a double still resolves 2e-9 m.
const MAX_COORDINATE: Real = 1e7;

fn vector<const D: usize>(field: &str, v: &[Real]) -> Result<Vector<D>, SimError> {
    if v.len() != D {
        return Err(SimError::invalid(
            field,
            format!(
                "needs {D} coordinates (the scenario is {D}-D), got {}",
                v.len()
            ),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(SimError::invalid(
            field,
            format!("coordinates must be finite, got {x}"),
        ));
    }
    within_range(field, "", v)?;
    Ok(Vector::<D>::from_column_slice(v))
}

/// Refuses a coordinate beyond ±[`MAX_COORDINATE`] (or NaN) in `v`, naming `field`
/// and, if not empty, `what` of it.
fn within_range(field: &str, what: &str, v: &[Real]) -> Result<(), SimError> {
    match v.iter().find(|c| c.is_nan() || c.abs() > MAX_COORDINATE) {
        None => Ok(()),
        Some(c) => Err(SimError::invalid(
            field,
            format!(
                "{what}{c:e} is beyond ±{MAX_COORDINATE:e}: a double resolves only 2e-9 \
                 there, and farther out the planner's tolerance is lost and squares \
                 overflow; move the origin into the scene"
            ),
        )),
    }
}

fn direction<const D: usize>(field: &str, v: &[Real]) -> Result<Vector<D>, SimError> {
    let d = vector::<D>(field, v)?;
    let n = d.norm();
    if n > 0.0 {
        Ok(d / n)
    } else {
        Err(SimError::invalid(field, "a direction must be non-zero"))
    }
}

impl Scenario {
    /// Parses scenario TOML; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, SimError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| SimError::Parse {
            path: path.to_owned(),
            what: "scenario",
            message: e.to_string(),
        })?;
        Ok(Self { file })
    }

    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = tether_design::read_input(path).map_err(|error| SimError::Read {
            path: path.to_owned(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Validates, designs the gains, generates the layout, checks the hypotheses and
    /// builds the simulation.
    pub fn build(&self) -> Result<SimRun, SimError> {
        self.build_with(&DesignCache::new())
    }

    /// [`Scenario::build`], taking class designs from (and adding them to) `cache`.
    pub fn build_with(&self, cache: &DesignCache) -> Result<SimRun, SimError> {
        match self.file.dimension {
            2 => build::<2>(&self.file, cache).map(|(s, h)| SimRun {
                simulation: BuiltScenario::Two(s),
                hypotheses: h,
                name: self.name(),
            }),
            3 => build::<3>(&self.file, cache).map(|(s, h)| SimRun {
                simulation: BuiltScenario::Three(s),
                hypotheses: h,
                name: self.name(),
            }),
            n => Err(SimError::invalid(
                "dimension",
                format!("must be 2 or 3, not {n}"),
            )),
        }
    }

    /// The scenario's name.
    pub fn name(&self) -> String {
        self.file
            .name
            .clone()
            .unwrap_or_else(|| "scenario".to_owned())
    }
}

/// Class designs shared between builds: a class with the same parameters is
/// designed (or analysed) once. Campaigns build thousands of scenarios from a few
/// classes, and a design costs milliseconds.
#[derive(Debug, Default)]
pub struct DesignCache {
    designs: std::sync::Mutex<std::collections::HashMap<ClassKey, ResolvedClass>>,
}

/// A class's parameters, bit for bit (so equal keys mean equal designs).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct ClassKey {
    name: String,
    numbers: [u64; 7],
    design_disturbance: Option<u64>,
    gains: Option<(u64, u64)>,
}

impl ClassKey {
    fn of(c: &ClassFile, h: Real) -> Option<Self> {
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
        })
    }
}

impl DesignCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    fn resolve(&self, k: usize, c: &ClassFile, h: Real) -> Result<ResolvedClass, SimError> {
        let Some(key) = ClassKey::of(c, h) else {
            return resolve_class(k, c, h);
        };
        let lock = || self.designs.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(found) = lock().get(&key) {
            return Ok(found.clone());
        }
        // Designed outside the lock: two threads may both design a new class, and
        // get the same answer.
        let resolved = resolve_class(k, c, h)?;
        lock().insert(key, resolved.clone());
        Ok(resolved)
    }
}

/// An upper bound as messages print it: six digits, rounded up.
fn up(x: Real) -> String {
    directed(x, 6, Rounding::Up)
}

/// A class resolved: its model plus its certified ε (if its gains are certified).
#[derive(Debug, Clone)]
struct ResolvedClass {
    model: ClassModel,
    params: ClassParams,
    certified_epsilon: Option<Real>,
    /// Whether the gains and saturation levels cover the zero-order hold.
    hold: HoldCoverage,
    /// Why the guarantee does not cover this class (its gains, or its hold).
    notes: Vec<String>,
}

/// Resolves class `k` for a loop with control period `h` (s): its gains (given,
/// or optimal for the sampled loop), their Prop. 3 analysis at the disturbance
/// bound Δ_d they are designed for, and whether that covers the hold.
fn resolve_class(k: usize, c: &ClassFile, h: Real) -> Result<ResolvedClass, SimError> {
    let prefix = format!("class[{k}].");
    let params = c.params();
    let vehicle = VehicleClass::new(params, &prefix)?;
    let given_dd = match c.design_disturbance_bound {
        None => None,
        Some(dd) => {
            let field = format!("{prefix}design_disturbance_bound");
            if !(dd.is_finite() && dd >= c.disturbance_bound) {
                return Err(SimError::invalid(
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
            SimError::invalid(format!("{prefix}design_disturbance_bound"), e.to_string())
        })
    };
    let opts = DesignOptions::default();
    let mut notes = Vec::new();
    let mut too_slow = false;
    let no_design = |reason: &str| {
        SimError::invalid(
            format!("class[{k}]"),
            format!("no optimal gains exist ({reason}); give alpha and beta to simulate anyway"),
        )
    };
    let (alpha, beta, dd, certified_epsilon) = match (c.alpha, c.beta) {
        (None, None) => {
            let design = match given_dd {
                Some(dd) => optimise(&designed_as(dd)?, &opts).map(|d| (d, dd)),
                None => match optimise_sampled(&vehicle, &opts, h) {
                    Ok(s) => Ok((s.design, s.design_disturbance)),
                    // Too slow a loop for any covering design: the continuous
                    // design runs, outside the guarantee (the note says why).
                    Err(slow) => optimise(&vehicle, &opts).map(|d| {
                        notes.push(format!("class `{}`: {}", c.name, slow.reason()));
                        too_slow = true;
                        (d, c.disturbance_bound)
                    }),
                },
            };
            match design {
                Ok((d, dd)) if d.analysis.verdict.is_certified() => (
                    d.analysis.gains.alpha,
                    d.analysis.gains.beta,
                    dd,
                    Some(d.analysis.epsilon),
                ),
                Ok(d) => {
                    return Err(SimError::invalid(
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
                (a, b, dd, Some(analysis.epsilon))
            } else {
                let why = analysis.verdict.reason().unwrap_or("");
                notes.push(format!(
                    "class `{}`: its gains are not certified by Prop. 3: {why}",
                    c.name
                ));
                (a, b, dd, None)
            }
        }
        _ => {
            return Err(SimError::invalid(
                format!("{prefix}alpha"),
                "give both alpha and beta, or neither (for the optimal gains)",
            ));
        }
    };
    let hold = HoldCoverage::of(&vehicle, dd, (alpha, beta), h);
    if !hold.covered && !too_slow {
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
        hold,
        notes,
    })
}

fn class_index(
    classes: &[ResolvedClass],
    name: Option<&str>,
    field: &str,
) -> Result<usize, SimError> {
    match name {
        Some(n) => classes
            .iter()
            .position(|c| c.model.name == n)
            .ok_or_else(|| {
                let known: Vec<&str> = classes.iter().map(|c| c.model.name.as_str()).collect();
                SimError::invalid(
                    field,
                    format!("no class named `{n}` (classes: {})", known.join(", ")),
                )
            }),
        None if classes.len() == 1 => Ok(0),
        None => Err(SimError::invalid(field, "several classes exist: name one")),
    }
}

fn trajectory<const D: usize>(field: &str, t: &TrajectoryFile) -> Result<Trajectory<D>, SimError> {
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
                return Err(SimError::invalid(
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
                return Err(SimError::invalid(
                    format!("{field}.phase"),
                    "must be finite",
                ));
            },
        },
        TrajectoryFile::Waypoints { points, speed } => {
            if points.is_empty() {
                return Err(SimError::invalid(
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

/// The most control periods a run may have.
const MAX_PERIODS: u64 = (u32::MAX - 2) as u64;

/// The most vehicles a generator makes.
pub const MAX_GENERATED: usize = 10_000_000;
/// The most random pairs (rejection sampling against every earlier draw).
const MAX_RANDOM_PAIRS: usize = 20_000;

/// The generated vehicles of a layout.
fn generate<const D: usize>(
    g: &GeneratorFile,
    classes: &[ResolvedClass],
    seed: u64,
) -> Result<Vec<VehicleInit<D>>, SimError> {
    use rand::{Rng, SeedableRng};
    let zero = Vector::<D>::zeros();
    let goal_vehicle = |class, start: Vector<D>, goal: Vector<D>| VehicleInit {
        class,
        start,
        velocity: zero,
        trajectory: Trajectory::Goal(goal),
    };
    match g {
        GeneratorFile::AntipodalCircle {
            count,
            radius,
            class,
        } => {
            let class = class_index(classes, class.as_deref(), "generator.class")?;
            let radius = finite_positive("generator.radius", *radius, "the radius (m)")?;
            if *count > MAX_GENERATED {
                return Err(SimError::invalid(
                    "generator.count",
                    format!("at most {MAX_GENERATED} vehicles"),
                ));
            }
            if *count < 2 {
                return Err(SimError::invalid(
                    "generator.count",
                    "needs at least 2 vehicles",
                ));
            }
            Ok((0..*count)
                .map(|k| {
                    let mut p = zero;
                    if D == 2 {
                        let theta = std::f64::consts::TAU * k as Real / *count as Real;
                        p[0] = radius * theta.cos();
                        p[1] = radius * theta.sin();
                    } else {
                        // Fibonacci sphere.
                        let z = 1.0 - 2.0 * (k as Real + 0.5) / *count as Real;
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
        GeneratorFile::RandomPairs {
            count,
            size,
            min_spacing,
            class,
        } => {
            let class = class_index(classes, class.as_deref(), "generator.class")?;
            let size = vector::<D>("generator.size", size)?;
            if let Some(k) = size.iter().position(|&x| x <= 0.0) {
                return Err(SimError::invalid(
                    "generator.size",
                    format!(
                        "side {k} is {} m: every side of the box must be positive",
                        Shown(size[k])
                    ),
                ));
            }
            let spacing =
                finite_positive("generator.min_spacing", *min_spacing, "the spacing (m)")?;
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x05ee_d0f1_a7e5);
            if *count > MAX_RANDOM_PAIRS {
                return Err(SimError::invalid(
                    "generator.count",
                    format!(
                        "at most {MAX_RANDOM_PAIRS} random pairs (each draw checks every earlier one)"
                    ),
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
            for _ in 0..*count {
                let s = draw(&starts).ok_or_else(|| {
                    SimError::invalid(
                        "generator.count",
                        "the box is too small for that many vehicles at that spacing",
                    )
                })?;
                starts.push(s);
                let g = draw(&goals).ok_or_else(|| {
                    SimError::invalid(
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
        GeneratorFile::GridSwap {
            rows,
            columns,
            layers,
            spacing,
            class,
        } => {
            let class = class_index(classes, class.as_deref(), "generator.class")?;
            let spacing = finite_positive("generator.spacing", *spacing, "the spacing (m)")?;
            let layers = if D == 3 { *layers } else { 1 };
            let total = rows
                .checked_mul(*columns)
                .and_then(|x| x.checked_mul(layers));
            if total.is_none_or(|n| n > MAX_GENERATED) {
                return Err(SimError::invalid(
                    "generator.rows",
                    format!("at most {MAX_GENERATED} vehicles"),
                ));
            }
            if rows * columns * layers < 2 {
                return Err(SimError::invalid(
                    "generator.rows",
                    "needs at least 2 vehicles",
                ));
            }
            let mut out = Vec::new();
            for l in 0..layers {
                for r in 0..*rows {
                    for c in 0..*columns {
                        let mut p = zero;
                        p[0] = (c as Real - (*columns as Real - 1.0) / 2.0) * spacing;
                        p[1] = (r as Real - (*rows as Real - 1.0) / 2.0) * spacing;
                        if D == 3 {
                            p[2] = (l as Real - (layers as Real - 1.0) / 2.0) * spacing;
                        }
                        out.push(goal_vehicle(class, p, -p));
                    }
                }
            }
            Ok(out)
        }
    }
}

/// Draws uniformly from the ball of `radius` (rejection from its cube).
fn in_ball<const D: usize>(rng: &mut impl rand::Rng, radius: Real) -> Vector<D> {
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
fn perturb<const D: usize>(
    p: &PerturbFile,
    seed: u64,
    vehicles: &mut [VehicleInit<D>],
) -> Result<(), SimError> {
    use rand::SeedableRng;
    for (field, v) in [
        ("perturb.start_jitter", p.start_jitter),
        ("perturb.goal_jitter", p.goal_jitter),
        ("perturb.initial_speed", p.initial_speed),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimError::invalid(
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

fn build<const D: usize>(
    f: &ScenarioFile,
    cache: &DesignCache,
) -> Result<(Simulation<D>, Hypotheses), SimError> {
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
    if periods < 0.5 {
        return Err(SimError::invalid(
            "duration",
            format!(
                "{duration} s is shorter than one control period ({} s at {rate} Hz)",
                1.0 / rate
            ),
        ));
    }
    if (periods - periods.round()).abs() > 8.0 * Real::EPSILON * periods {
        let above = periods.ceil() / rate;
        let choices = if periods >= 1.0 {
            format!("{} s or {above} s", periods.floor() / rate)
        } else {
            format!("{above} s")
        };
        return Err(SimError::invalid(
            "duration",
            format!(
                "{duration} s is {periods} control periods at {rate} Hz; a run lasts whole \
                 periods: use {choices}, or another control_rate"
            ),
        ));
    }
    // Metrics record times as 32-bit period counts (see `metrics::Tick`).
    if duration * rate >= MAX_PERIODS as Real {
        return Err(SimError::invalid(
            "duration",
            format!(
                "{duration} s at {rate} Hz is {:.3e} control periods, more than the {MAX_PERIODS} a run can record: shorten it or lower control_rate",
                duration * rate
            ),
        ));
    }
    if f.classes.is_empty() {
        return Err(SimError::invalid(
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
    let mut classes = f
        .classes
        .iter()
        .enumerate()
        .map(|(k, c)| cache.resolve(k, c, 1.0 / rate))
        .collect::<Result<Vec<_>, _>>()?;
    for (k, c) in classes.iter().enumerate() {
        if classes[..k].iter().any(|o| o.model.name == c.model.name) {
            return Err(SimError::invalid(
                format!("class[{k}].name"),
                format!("`{}` is used twice", c.model.name),
            ));
        }
    }
    let controller = match f.controller {
        ControllerName::TwoLayer => Controller::TwoLayer,
        ControllerName::Baseline => Controller::Baseline { kp: b.kp, kv: b.kv },
        ControllerName::BaselineMatched => Controller::BaselineMatched { kv: b.matched_kv },
    };

    // Radii.
    let r = finite_positive("radii.safety", f.radii.safety, "the safety radius r (m)")?;
    let margin = f.radii.sensing_margin;
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(SimError::invalid(
            "radii.sensing_margin",
            "must be finite and non-negative (m)",
        ));
    }
    let mut hyp = Hypotheses::default();
    let certified_max = classes
        .iter()
        .map(|c| c.certified_epsilon)
        .try_fold(0.0, |m: Real, e| e.map(|e| m.max(e)));
    hyp.certified_epsilon = classes
        .iter()
        .map(|c| (c.model.name.clone(), c.certified_epsilon))
        .collect();
    let big_r = match f.radii.sensing {
        RadiusChoice::Value(v) => finite_positive("radii.sensing", v, "the sensing radius R (m)")?,
        RadiusChoice::Rule(RadiusRule::Certified) => {
            let e = certified_max.ok_or_else(|| {
                SimError::invalid(
                    "radii.sensing",
                    "\"certified\" needs every class's gains certified",
                )
            })?;
            r + 4.0 * e + margin
        }
    };
    if big_r <= r {
        return Err(SimError::invalid(
            "radii.sensing",
            format!("R = {} m must exceed r = {} m", Shown(big_r), Shown(r)),
        ));
    }
    let epsilon = match f.radii.epsilon {
        EpsilonChoice::Value(e) => finite_positive("radii.epsilon", e, "ε (m)")?,
        EpsilonChoice::Rule(EpsilonRule::Certified) => certified_max.ok_or_else(|| {
            SimError::invalid(
                "radii.epsilon",
                "\"certified\" needs every class's gains certified: give ε, or \"paper-rule\"",
            )
        })?,
        EpsilonChoice::Rule(EpsilonRule::PaperRule) => {
            let e = (big_r - r - margin) / 4.0;
            if e.is_nan() || e <= 0.0 {
                return Err(SimError::invalid(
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
    let (rp, big_rp) = (r + 2.0 * epsilon, big_r - 2.0 * epsilon);
    if controller == Controller::TwoLayer && big_rp <= rp {
        return Err(SimError::invalid(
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
    for c in &mut classes {
        c.model.epsilon = match f.radii.epsilon {
            EpsilonChoice::Rule(EpsilonRule::Certified) => {
                c.certified_epsilon.expect("checked above")
            }
            _ => epsilon,
        };
    }

    // Vehicles.
    let mut vehicles = Vec::new();
    for (k, v) in f.vehicles.iter().enumerate() {
        let field = format!("vehicle[{k}]");
        let class = class_index(&classes, v.class.as_deref(), &format!("{field}.class"))?;
        let traj = match (&v.goal, &v.trajectory) {
            (Some(g), None) => Trajectory::Goal(vector::<D>(&format!("{field}.goal"), g)?),
            (None, Some(t)) => trajectory::<D>(&format!("{field}.trajectory"), t)?,
            _ => {
                return Err(SimError::invalid(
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
        vehicles.extend(generate::<D>(g, &classes, f.seed)?);
    }
    // The starts before the jitter, to tell whether the jitter caused a conflict.
    let placed: Vec<Vector<D>> = vehicles.iter().map(|v| v.start).collect();
    perturb(&f.perturb, f.seed, &mut vehicles)?;
    if vehicles.is_empty() {
        return Err(SimError::invalid(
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

    // Disturbance.
    let disturbance = match f.disturbance.as_ref().unwrap_or(&DisturbanceFile::None) {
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
    };

    check_hypotheses(f, &classes, &vehicles, &placed, controller, &mut hyp)?;
    let settings = Settings {
        duration,
        control_step: 1.0 / rate,
        planner_tolerance: tolerance,
        pause_clocks: f.pause_clocks,
        controller,
        safety_radius: r,
        sensing_radius: big_r,
        virtual_safety_radius: rp,
        virtual_sensing_radius: big_rp,
        arrival_tolerance: arrival,
        stall_window: stall,
        stall_distance: 0.01,
    };
    let models = classes.into_iter().map(|c| c.model).collect();
    Ok((
        Simulation::new(settings, models, vehicles, disturbance),
        hyp,
    ))
}

/// The start checks: collisions at t = 0 are errors; the hypotheses of Props. 1 and
/// 4 (spacing, initial speed, v^d) are reported; so is everything that voids the
/// guarantee.
/// The field that sets where the generator places its vehicles, and whether the
/// placement depends on the seed.
fn generator_field(f: &ScenarioFile) -> (&'static str, bool) {
    match &f.generator {
        Some(GeneratorFile::AntipodalCircle { .. }) => ("generator.radius", false),
        Some(GeneratorFile::RandomPairs { .. }) => ("generator.min_spacing", true),
        Some(GeneratorFile::GridSwap { .. }) => ("generator.spacing", false),
        None => ("generator", false),
    }
}

fn check_hypotheses<const D: usize>(
    f: &ScenarioFile,
    classes: &[ResolvedClass],
    vehicles: &[VehicleInit<D>],
    placed: &[Vector<D>],
    controller: Controller,
    hyp: &mut Hypotheses,
) -> Result<(), SimError> {
    let [r, big_r, rp, _] = hyp.radii;
    let eps = hyp.epsilon;
    let starts: Vec<Vector<D>> = vehicles.iter().map(|v| v.start).collect();
    let need = rp + 2.0 * eps;
    let two_layer = controller == Controller::TwoLayer;
    // The radius a start conflict lies within, and the search for the pairs the
    // checks below look at: O(N) pairs once no two starts share a cube of the
    // conflict radius (see `crowded_pair`), which is itself a conflict.
    let (within, search) = if two_layer { (rp, need) } else { (r, r) };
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
        SimError::Start {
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
        if controller == Controller::TwoLayer && hyp.violations.len() < 20 {
            hyp.violations.push(format!(
                "Prop. 4: vehicles {i} and {j} start {d:.6} m apart, less than r_p + 2ε = {need:.6} m"
            ));
        }
    }
    if controller == Controller::TwoLayer {
        for (i, v) in vehicles.iter().enumerate() {
            let c = &classes[v.class];
            let bound = c.model.tracker.speed_bound;
            if v.velocity.norm() > bound {
                hyp.violations.push(format!(
                    "Prop. 1: vehicle {i} starts at {:.6} m/s, above v̄ = {bound:.6} m/s",
                    v.velocity.norm()
                ));
            }
            let vd = v.trajectory.speed_bound();
            if vd > c.params.desired_speed_bound * (1.0 + 1e-12) {
                hyp.violations.push(format!(
                    "Assumption IV.1: vehicle {i}'s trajectory reaches {vd:.6} m/s, above its class's \
                     desired_speed_bound = {} m/s (raise it in [[class]] `{}`: the design must know it)",
                    c.params.desired_speed_bound, c.model.name
                ));
            }
            if hyp.violations.len() > 40 {
                break;
            }
        }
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
            format!(
                "continuous-time control, or a zero-order hold covered as extra \
                 disturbance (h = {} s: δ_h ≤ {} m/s², within each class's Δ_d − Δ {})",
                Shown(1.0 / f.control_rate),
                up(worst),
                if classes.iter().all(|c| c.hold.covered) {
                    "(checked)"
                } else {
                    "(NOT met)"
                }
            ),
        ];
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
            // r + 4ε in floats is within 2 ulp of its exact value (every ε here is
            // already an upper bound): the factor makes the comparison sound.
            if big_r <= (r + 4.0 * cert) * (1.0 + 4.0 * Real::EPSILON) {
                hyp.not_certified.push(format!(
                    "R = {big_r} m does not exceed r + 4 max ε = {:.6} m (the least certified sensing radius)",
                    r + 4.0 * cert
                ));
            }
        }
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
