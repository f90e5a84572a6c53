//! Simulation of the two-layer controller of Tether's reference paper and of its
//! baseline: double-integrator vehicles with bounded inputs and disturbances.
//!
//! # The pipeline of one control period (see `engine`)
//!
//! 1. [`controllers`]: the tracker (8) (or the baseline (11)), held over the period;
//!    [`disturbance`]: d sampled and held.
//! 2. [`neighbours`]: the pairs of virtual agents that can interact this period,
//!    grouped into [`islands`].
//! 3. The planner (7) ([`controllers`], [`potential`]): each island integrates with
//!    its own adaptive substeps, never letting a pair's motion cross r_p.
//! 4. The dynamics (1): the exact solution for the held input.
//! 5. `metrics`: distances, bounds, arrivals, deadlocks, violations.
//!
//! `scenario` reads scenario files (and generates the standard layouts) and
//! builds a [`Simulation`]; `trace` writes time series.

pub mod campaign;
mod capture;
pub mod controllers;
pub mod disturbance;
mod engine;
mod error;
pub mod islands;
mod metrics;
pub mod neighbours;
pub mod potential;
mod rmin;
mod scenario;
mod trace;
pub mod trajectory;

pub use engine::{
    Agent, ClassModel, Controller, NoObserver, Observer, Settings, Simulation, VehicleInit,
};
pub use error::SimError;
pub use metrics::{PairAt, RunReport, Stop, VehicleReport, Violation, WorstAt};
pub use rmin::{RminEpsilon, RminPoint, RminSettings, rmin_check, rmin_sweep};
pub use scenario::{
    BaselineFile, BuiltScenario, ClassFile, ControllerName, DesignCache, DisturbanceFile,
    EpsilonChoice, EpsilonRule, GeneratorFile, Hypotheses, MAX_GENERATED, PerturbFile, RadiiFile,
    RadiusChoice, RadiusRule, Scenario, ScenarioFile, SimRun, TrajectoryFile, VehicleFile,
};
pub use trace::CsvTrace;

/// The one scalar type of Tether.
pub type Real = f64;

/// A point or vector in D dimensions.
pub type Vector<const D: usize> = nalgebra::SVector<Real, D>;

/// A D × D matrix (the barrier's Hessian).
pub type Matrix<const D: usize> = nalgebra::SMatrix<Real, D, D>;
