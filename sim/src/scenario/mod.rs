//! Scenario files: the format, its validation, the standard generated layouts, and
//! the check of the guarantee's hypotheses before a run.
//!
//! A scenario names its classes (gains optimal from the design crate, or given), its
//! radii (r; R given or certified; the ε behind r_p and R_p: certified, the paper's
//! rule R = r + 4ε + margin, or given), its vehicles (listed, or generated), a
//! disturbance, a controller and the time stepping.
//!
//! The modules, in the order a scenario passes through them: `file` (the format),
//! `validate` (field checks), `classes` (gains, designs and their cache),
//! `layouts` (trajectories, generators, perturbations), `build` (the
//! [`Simulation`]) and `hypotheses` (what the guarantee needs of the start).

mod build;
mod classes;
mod file;
mod hypotheses;
mod layouts;
mod validate;

use std::path::Path;

use crate::engine::Simulation;
use crate::error::ScenarioError;
use crate::metrics::RunReport;
use crate::model::{NoObserver, Observer};
use build::build;
pub use classes::{DesignCache, TrackingBounds};
pub use file::{
    BaselineFile, ClassFile, ControllerName, DisturbanceFile, EpsilonChoice, EpsilonRule,
    GeneratorFile, PerturbFile, RadiiFile, RadiusChoice, RadiusRule, ScenarioFile, TrajectoryFile,
    VehicleFile,
};
pub use hypotheses::Hypotheses;
pub use layouts::MAX_GENERATED;

/// A parsed scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The content.
    pub file: ScenarioFile,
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

impl Scenario {
    /// Parses scenario TOML; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            what: "scenario",
            message: e.to_string(),
        })?;
        Ok(Self { file })
    }

    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = tether_design::read_input(path).map_err(|error| ScenarioError::Read {
            path: path.to_owned(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Validates, designs the gains, generates the layout, checks the hypotheses and
    /// builds the simulation.
    pub fn build(&self) -> Result<SimRun, ScenarioError> {
        self.build_with(&DesignCache::new())
    }

    /// [`Scenario::build`], taking class designs from (and adding them to) `cache`.
    pub fn build_with(&self, cache: &DesignCache) -> Result<SimRun, ScenarioError> {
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
            n => Err(ScenarioError::invalid(
                "dimension",
                format!("must be 2 or 3, not {n}"),
            )),
        }
    }

    /// v₀ of class `k`, m/s: the bound on its vehicles' initial speeds ‖q̇(0)‖ that
    /// the build designs its peak-optimal gains (under `bound = "peak"`) and evaluates
    /// its peak certificate for. The largest `velocity` listed for the class plus the
    /// perturbation's `initial_speed`, rounded up (0 for a class that starts at rest).
    pub fn initial_speed_bound(&self, k: usize) -> crate::Real {
        build::initial_speed(&self.file, k)
    }

    /// The scenario's name.
    pub fn name(&self) -> String {
        self.file
            .name
            .clone()
            .unwrap_or_else(|| "scenario".to_owned())
    }
}

/// What the modules' tests share: a small scenario, as text, and its build.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// A certified two-vehicle swap, 1 s at 100 Hz, with `extra` appended.
    pub(crate) fn swap(extra: &str) -> String {
        format!(
            r#"
duration = 1.0
control_rate = 100.0
[radii]
safety = 0.3
sensing = "certified"
epsilon = "certified"
sensing_margin = 0.02
[[class]]
name = "c"
accel_bound = 12.5
planner_speed = 0.5
{extra}
"#
        )
    }

    pub(crate) fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(text, Path::new("test.toml"))
    }

    pub(crate) fn built(text: &str) -> Result<SimRun, ScenarioError> {
        parse(text)?.build()
    }

    /// The field an error names.
    pub(crate) fn field(e: &ScenarioError) -> String {
        match e {
            ScenarioError::Invalid { field, .. } | ScenarioError::Start { field, .. } => {
                field.clone()
            }
            ScenarioError::Design(p) => p.field.clone(),
            other => panic!("not a field error: {other}"),
        }
    }
}
