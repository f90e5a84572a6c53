//! How the report's cells print numbers: bounds rounded up, margins down, inputs
//! exactly, measurements to the nearest.

use tether_design::{Rounding, Shown, directed, significant};

use crate::Real;

pub(super) fn up(x: Real) -> String {
    directed(x + 0.0, 7, Rounding::Up)
}

pub(super) fn down(x: Real) -> String {
    directed(x + 0.0, 3, Rounding::Down)
}

pub(super) fn near(x: Real) -> String {
    significant(x, 7)
}

pub(super) fn opt(x: Option<Real>, f: fn(Real) -> String) -> String {
    x.map_or("—".to_owned(), f)
}

pub(super) fn exact(x: Real) -> String {
    Shown(x).to_string()
}
