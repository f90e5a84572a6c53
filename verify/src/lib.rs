//! Interval certificates of the proof obligations behind Tether's guarantee.
//!
//! (filled in below)

pub mod bnb;
pub mod certificate;
pub mod class;
pub mod model;
pub mod obligation;
pub mod optimality;
pub mod planner;
pub mod quadrature;
pub mod team;
