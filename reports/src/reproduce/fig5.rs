//! Fig. 5: R_min against μ for each controller, beside the Prop. 3 line.

use tether_design::significant;
use tether_sim::{ControllerName, RminPoint, rmin_sweep};

use super::comparison::{Comparison, m};
use crate::Real;
use crate::error::ReportError;
use crate::paper::{FIG_5, PAPER_SWAP};

const FIGURE: &str = "Sec. VI, Fig. 5";

/// The controllers of the sweep, in the order of the plot's lines.
const CONTROLLERS: [ControllerName; 3] = [
    ControllerName::TwoLayer,
    ControllerName::Baseline,
    ControllerName::BaselineMatched,
];

/// Runs the sweep, appends its comparisons to `rows` and returns its points.
pub(super) fn compare(rows: &mut Vec<Comparison>) -> Result<Vec<RminPoint>, ReportError> {
    let base = PAPER_SWAP.scenario()?;
    let points = rmin_sweep(&base, &FIG_5.masses(), &CONTROLLERS, &FIG_5.settings());
    for c in CONTROLLERS {
        let line: Vec<&RminPoint> = points.iter().filter(|p| p.controller == c.name()).collect();
        rows.push(grows(c, &line));
    }
    let two: Vec<&RminPoint> = points
        .iter()
        .filter(|p| p.controller == ControllerName::TwoLayer.name())
        .collect();
    rows.push(below_prop3(&two));
    Ok(points)
}

/// "R_min grows as μ shrinks": non-decreasing in the mass (to the bisection's
/// tolerance), and found at every mass.
fn grows(controller: ControllerName, line: &[&RminPoint]) -> Comparison {
    let found: Vec<(Real, Real)> = line
        .iter()
        .filter_map(|p| p.r_min.map(|r| (p.mass, r)))
        .collect();
    let missing = line.len() - found.len();
    let grows = missing == 0
        && found
            .windows(2)
            .all(|w| w[1].1 >= w[0].1 - FIG_5.growth_slack);
    let range = match (found.first(), found.last()) {
        (Some(a), Some(b)) => format!(
            "{} at m = {} kg … {} at m = {} kg",
            m(a.1),
            significant(a.0, 2),
            m(b.1),
            significant(b.0, 2)
        ),
        _ => "none found".into(),
    };
    Comparison {
        figure: FIGURE,
        quantity: format!("R_min grows as μ shrinks, {}", controller.name()),
        paper: "yes".into(),
        tether: if missing > 0 {
            format!(
                "{range}; no collision-free R up to the hard cap of {} m at {missing} masses",
                FIG_5.max_radius
            )
        } else {
            range
        },
        agrees: grows,
        tolerance: "R_min non-decreasing in m (±2 mm), found at every mass".into(),
        note: if missing > 0 {
            format!(
                "the search grows R geometrically up to its hard cap of {} m; beyond that \
                 no R is tried",
                FIG_5.max_radius
            )
        } else {
            String::new()
        },
    }
}

/// The two-layer R_min lies below the Prop. 3 line r + 4ε*(μ) at every mass.
fn below_prop3(two_layer: &[&RminPoint]) -> Comparison {
    let below = two_layer
        .iter()
        .all(|p| matches!((p.r_min, p.prop3_line), (Some(r), Some(l)) if r < l));
    Comparison {
        figure: FIGURE,
        quantity: "two-layer R_min below the Prop. 3 line r + 4ε*(μ)".into(),
        paper: "yes".into(),
        tether: if below {
            "yes, at every mass".into()
        } else {
            "not at every mass".into()
        },
        agrees: below,
        tolerance: "R_min < r + 4ε* at every mass".into(),
        note: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(mass: Real, r_min: Option<Real>, prop3_line: Option<Real>) -> RminPoint {
        RminPoint {
            mass,
            accel_bound: FIG_5.thrust / mass,
            controller: "baseline".into(),
            r_min,
            bracket: None,
            prop3_line,
            runs: 1,
            reason: None,
        }
    }

    #[test]
    fn r_min_grows_within_the_slack_and_a_missing_mass_disagrees() {
        let (a, b, c) = (
            point(0.5, Some(1.0), None),
            point(1.0, Some(1.0 - 0.5 * FIG_5.growth_slack), None),
            point(1.5, None, None),
        );
        let ok = grows(ControllerName::Baseline, &[&a, &b]);
        assert!(ok.agrees && ok.note.is_empty());
        assert_eq!(ok.tether, "1.000 m at m = 0.50 kg … 0.9990 m at m = 1.0 kg");
        let gap = grows(ControllerName::Baseline, &[&a, &b, &c]);
        assert!(!gap.agrees && !gap.note.is_empty());
        assert!(
            gap.tether
                .ends_with("no collision-free R up to the hard cap of 100 m at 1 masses")
        );
        let falls = point(1.0, Some(1.0 - 2.0 * FIG_5.growth_slack), None);
        assert!(!grows(ControllerName::TwoLayer, &[&a, &falls]).agrees);
        assert_eq!(
            grows(ControllerName::TwoLayer, &[&c]).tether,
            "none found; no collision-free R up to the hard cap of 100 m at 1 masses"
        );
    }

    #[test]
    fn below_the_line_needs_both_values_at_every_mass() {
        let under = point(0.5, Some(0.4), Some(0.5));
        let over = point(1.0, Some(0.6), Some(0.5));
        let no_line = point(1.5, Some(0.4), None);
        assert!(below_prop3(&[&under]).agrees);
        assert!(!below_prop3(&[&under, &over]).agrees);
        assert!(!below_prop3(&[&under, &no_line]).agrees);
    }
}
