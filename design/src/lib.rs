//! Gain design for the two-layer controller of Tether's reference paper: the
//! tracking bounds (Prop. 3 and the peak certificate), the optimisers that minimise
//! them, the one class decision every caller asks, and the team quantities (radii,
//! sensing radius, neighbour bound), inverse design and sweeps around them. The
//! mathematics is derived in the book (`docs/src/design.md`, "The design
//! mathematics"); this page is the crate's table of contents.
//!
//! # The modules, from the ground up
//!
//! Each module uses only the ones above it (`tests/cli/module_order.rs` checks
//! that no crate's files import each other in a circle).
//!
//! | Stage | Module | What it holds |
//! |---|---|---|
//! | numbers | `printing` | how numbers print: [`Shown`], [`directed`] bounds, [`in_order`] |
//! | | `error` | bad input, named by field: [`ParamError`], [`DesignError`] |
//! | | `input` | reading input files with a size cap: [`read_input`] |
//! | | [`enclosure`] | outward-rounded e^{−λ} and the point enclosures the bounds start from |
//! | | [`elementary`] | outward-rounded `exp`, `1 − e^{−x}`, `sin`, `cos`, `atan` |
//! | | `line_search` | Brent's method on one variable |
//! | | [`bnb`] | interval branch-and-bound: prove `f ≤ 0` over a box |
//! | the class | `bound` | which certificates may bound ‖q − p‖ ([`Bound`]) and which did ([`EpsilonSource`]) |
//! | | `params` | vehicle classes, gains and teams, validated once: [`VehicleClass`], [`Gains`], [`Team`] |
//! | | `levels` | the saturation levels v̄, ε̄ as the controller uses them: [`saturation_levels`] |
//! | certificates | `analysis` | Prop. 3 at given gains and its [`Verdict`]: [`analyse`] |
//! | | `impulse` | the L1 norms of the linear error system in closed form: [`impulse_norms`] |
//! | | `peak_transient` | the moving start's sharper suprema |
//! | | `peak` | the peak certificate: [`analyse_peak`], [`analyse_peak_sharp`], [`reversal_limit`] |
//! | | `sampled_peak` | the held loop's own peak certificate: [`analyse_held_peak`] |
//! | | [`invariant_set`] | a quadratic set the saturated loop cannot leave: [`invariant_set::certify_set`] |
//! | optimisers | `geometric_program` | the fixed-λ program on clarabel ([`KktBackend`]) |
//! | | `optimise` | Prop. 3's optimal gains: [`optimise`] |
//! | | `optimise_peak` | the peak-optimal gains: [`optimise_peak`] |
//! | | `sampling` | the held loop: the hold's error δ_h, its coverage ([`covers_hold`]) and the held designs |
//! | the decision | `decision` | one class decided: [`decide_class`], [`ClassRequest`] → [`ClassDecision`] |
//! | around it | `team` | per-class decisions and the team's radii: [`design_team`], [`TeamReport`] |
//! | | `inverse` | the fastest planner, the least μ: [`bounded_design`], [`max_planner_speed`], [`min_accel_bound`] |
//! | | `sweep` | ε*(μ) tables: [`sweep`] |
//!
//! # What "certified" means here
//!
//! Verdicts are computed with outward-rounded interval arithmetic (inari), never
//! from a float comparison: condition (9) is certified when the upper end of an
//! enclosure of ψ lies strictly below the lower end of an enclosure of (μ−Δ)/2,
//! and every reported ε is the upper end of its enclosure. The optimiser keeps a
//! relative margin ([`DesignOptions::margin`]) inside (9), so a design that it
//! returns is certified with room to spare; a clarabel status short of `Solved` is
//! never used as a result.
//!

mod analysis;
pub mod bnb;
mod bound;
mod decision;
pub mod elementary;
pub mod enclosure;
mod error;
mod geometric_program;
mod impulse;
mod input;
pub mod invariant_set;
mod inverse;
mod levels;
mod line_search;
mod optimise;
mod optimise_peak;
mod params;
mod peak;
mod peak_transient;
mod printing;
mod sampled_peak;
mod sampling;
mod sweep;
mod team;

pub use analysis::{Analysis, Prop3Enclosures, Verdict, analyse, prop3_enclosures};
pub use bound::{Bound, EpsilonSource, TrackingBound};
pub use decision::{
    CertificateResult, ClassDecision, ClassRequest, GainObjective, GainRequest, GainSource,
    HeldFallback, decide_class,
};
pub use error::{DesignError, ParamError};
pub use geometric_program::KktBackend;
pub use impulse::{ImpulseNorms, Roots, impulse_norms};
pub use input::{MAX_INPUT_BYTES, read_input};
pub use inverse::{
    BoundedDesign, InverseResult, bounded_design, max_planner_speed, min_accel_bound,
};
pub use levels::{SaturationLevels, saturation_levels};
pub use optimise::{Design, DesignOptions, NoDesign, analyse_best_lambda, lambda_min, optimise};
pub use optimise_peak::PeakDesign;
pub use optimise_peak::optimise_peak;
pub use params::{
    ClassConfig, ClassParams, DEFAULT_GAMMA, DEFAULT_SIGMA, Dimension, Gains, GainsConfig, Team,
    TeamClass, TeamConfig, Variant, VehicleClass, check_name,
};
pub use peak::{
    PeakAnalysis, PeakEnclosures, aligned_disturbance_sign, aligned_motion_sign,
    aligned_motion_switches, analyse_peak, analyse_peak_sharp, disturbance_half_period,
    peak_enclosures, peak_enclosures_sharp, reversal_limit,
};
pub use printing::{Print, Rounding, Shown, directed, in_order, related, significant};
pub use sampled_peak::{HeldPeakAnalysis, SampledPeak, analyse_held_peak, sampled_peak};
pub use sampling::{
    HoldCoverage, SampledDesign, control_period, covers_hold, hold_excess, optimise_peak_sampled,
    optimise_sampled,
};
pub use sweep::{Spacing, SweepAxis, SweepRow, spaced, sweep};
pub use team::{
    ClassReport, GuaranteeRadii, LEAST_BAND, TeamReport, design_team, least_sensing_radius,
    neighbour_bound,
};

/// The one scalar type of Tether.
pub type Real = f64;
