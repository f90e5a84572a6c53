//! Field checks shared by the builders: finite and positive numbers, fractions,
//! coordinates within range, directions.

use tether_design::Shown;

use crate::error::ScenarioError;
use crate::{Real, Vector};

pub(super) fn finite_positive(field: &str, v: Real, what: &str) -> Result<Real, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("{what} must be a finite positive number, not {}", Shown(v)),
        ))
    }
}

pub(super) fn fraction(field: &str, f: Real) -> Result<Real, ScenarioError> {
    if f.is_finite() && (0.0..1.0).contains(&f) {
        Ok(f)
    } else {
        Err(ScenarioError::invalid(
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
pub(super) const MAX_COORDINATE: Real = 1e7;

pub(super) fn vector<const D: usize>(field: &str, v: &[Real]) -> Result<Vector<D>, ScenarioError> {
    if v.len() != D {
        return Err(ScenarioError::invalid(
            field,
            format!(
                "needs {D} coordinates (the scenario is {D}-D), got {}",
                v.len()
            ),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(ScenarioError::invalid(
            field,
            format!("coordinates must be finite, got {x}"),
        ));
    }
    within_range(field, "", v)?;
    Ok(Vector::<D>::from_column_slice(v))
}

/// Refuses a coordinate beyond ±[`MAX_COORDINATE`] (or NaN) in `v`, naming `field`
/// and, if not empty, `what` of it.
pub(super) fn within_range(field: &str, what: &str, v: &[Real]) -> Result<(), ScenarioError> {
    match v.iter().find(|c| c.is_nan() || c.abs() > MAX_COORDINATE) {
        None => Ok(()),
        Some(c) => Err(ScenarioError::invalid(
            field,
            format!(
                "{what}{c:e} is beyond ±{MAX_COORDINATE:e}: a double resolves only 2e-9 \
                 there, and farther out the planner's tolerance is lost and squares \
                 overflow; move the origin into the scene"
            ),
        )),
    }
}

pub(super) fn direction<const D: usize>(
    field: &str,
    v: &[Real],
) -> Result<Vector<D>, ScenarioError> {
    let d = vector::<D>(field, v)?;
    let n = d.norm();
    if n > 0.0 {
        Ok(d / n)
    } else {
        Err(ScenarioError::invalid(
            field,
            "a direction must be non-zero",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_must_be_finite_and_positive_and_fractions_below_one() {
        for bad in [0.0, -1.0, Real::NAN, Real::INFINITY] {
            let e = finite_positive("duration", bad, "the duration (s)").unwrap_err();
            assert!(e.to_string().contains("`duration`"), "{e}");
        }
        assert_eq!(finite_positive("x", 2.5, "x").unwrap(), 2.5);
        assert_eq!(fraction("f", 0.0).unwrap(), 0.0);
        assert!(fraction("f", 1.0).is_err() && fraction("f", -0.1).is_err());
    }

    #[test]
    fn vectors_need_their_dimension_finite_coordinates_within_range() {
        assert_eq!(
            vector::<2>("v", &[1.0, 2.0]).unwrap(),
            Vector::<2>::new(1.0, 2.0)
        );
        assert!(vector::<2>("v", &[1.0]).is_err());
        assert!(vector::<3>("v", &[1.0, 2.0]).is_err());
        assert!(vector::<2>("v", &[Real::NAN, 0.0]).is_err());
        assert!(vector::<2>("v", &[MAX_COORDINATE * 1.5, 0.0]).is_err());
        assert!(vector::<2>("v", &[MAX_COORDINATE, 0.0]).is_ok());
        assert!(direction::<2>("d", &[0.0, 0.0]).is_err());
        assert!(direction::<2>("d", &[0.0, 3.0]).is_ok());
    }
}
