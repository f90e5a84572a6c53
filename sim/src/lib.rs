//! Simulation of the two-layer controller of Tether's reference paper and of its
//! baseline: double-integrator vehicles with bounded inputs and disturbances.
//!
//! # The pipeline of one control period (`engine`)
//!
//! 1. `engine::vehicle_pass`: the tracker (8) (or the baseline (11),
//!    [`controllers`]) held over the period, and the disturbance
//!    ([`disturbance`]) sampled and held.
//! 2. `engine::island_pass` and `engine::planner_step`: the pairs of virtual
//!    agents that can interact this period ([`neighbours`]), grouped into
//!    [`islands`]; the planner (7) ([`controllers`], [`potential`]) integrates each
//!    island on its own adaptive substeps, never letting a pair's motion cross
//!    r_p, with Filippov's solutions for the sliding modes it recognises
//!    (`capture`).
//! 3. `engine::vehicle_pass` again: the dynamics (1), exact for the held input.
//! 4. `engine::pair_search`: the vehicle pairs met in the period, each at its exact
//!    closest approach within it.
//! 5. `metrics`: distances, bounds, arrivals, deadlocks, clock deadlocks,
//!    violations, and the [`Stop`] that ends a run early, recorded period by
//!    period into the [`RunReport`].
//!
//! # Around it
//!
//! - `scenario`: scenario files (format, validation, classes and their designs,
//!   layouts, building a [`Simulation`], the check of the guarantee's hypotheses).
//! - `trace`: time series as CSV ([`CsvTrace`], an [`Observer`]).
//! - `rmin`: R_min sweeps, the paper's Fig. 5 ([`rmin_sweep`]).
//! - [`campaign`]: Monte Carlo campaigns: files, runs, Parquet results, shards,
//!   resumption.
//!
//! Modules named in plain text are private; what they offer is re-exported below.
//! The public modules ([`controllers`], [`disturbance`], [`islands`],
//! [`neighbours`], [`potential`], [`trajectory`]) are the building blocks a bench
//! or another engine reaches into.

pub mod campaign;
mod capture;
pub mod controllers;
pub mod disturbance;
mod engine;
mod error;
pub mod islands;
mod metrics;
mod model;
pub mod neighbours;
pub mod potential;
mod rmin;
mod scenario;
mod trace;
pub mod trajectory;

pub use engine::{
    Agent, ClassModel, Controller, NoObserver, Observer, Settings, Simulation, VehicleInit,
};
pub use error::ScenarioError;
pub use metrics::{PairAt, RunReport, Stop, VehicleReport, Violation, WorstAt};
pub use rmin::{
    RminEpsilon, RminPoint, RminSettings, rmin_check, rmin_masses, rmin_sweep, rmin_sweep_observed,
};
pub use scenario::{
    BaselineFile, BuiltScenario, ClassFile, ControllerName, DesignCache, DisturbanceFile,
    EpsilonChoice, EpsilonRule, GeneratorFile, Hypotheses, MAX_GENERATED, PerturbFile, RadiiFile,
    RadiusChoice, RadiusRule, Scenario, ScenarioFile, SimRun, TrackingBounds, TrajectoryFile,
    VehicleFile,
};
pub use trace::CsvTrace;

/// The one scalar type of Tether.
pub type Real = f64;

/// A point or vector in D dimensions.
pub type Vector<const D: usize> = nalgebra::SVector<Real, D>;

/// A D × D matrix (the barrier's Hessian).
pub type Matrix<const D: usize> = nalgebra::SMatrix<Real, D, D>;
