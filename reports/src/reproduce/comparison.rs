//! What the reproduction compares: a [`Comparison`] of one reported figure, the
//! plots' series, and the helpers each part (`sec_vi`, `fig5`, `table1`) runs
//! its shipped cases and words its rows with.

use serde::Serialize;
use tether_design::significant;
use tether_sim::{PairAt, RunReport, Scenario};

use crate::Real;
use crate::distances::Distances;
use crate::error::ReportError;
use crate::paper::Shipped;

/// One figure the paper reports, beside Tether's: a row of the report (its JSON
/// form is the row as written here).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Where in the paper, e.g. `Sec. VI, Fig. 4`.
    pub figure: &'static str,
    /// What is compared.
    pub quantity: String,
    /// The paper's value, as it states it.
    pub paper: String,
    /// Tether's value, with its unit.
    pub tether: String,
    /// The verdict: whether the two agree within `tolerance`.
    pub agrees: bool,
    /// The tolerance or criterion of agreement.
    pub tolerance: String,
    /// Why they differ, when known (empty otherwise).
    pub note: String,
}

/// The distance series of Fig. 4(b).
#[derive(Debug, Clone, PartialEq)]
pub struct Fig4Series {
    /// The two-layer controller (the paper's proposal).
    pub two_layer: Distances,
    /// The baseline (11) with the printed gains.
    pub baseline: Distances,
    /// Tether's speed-matched baseline.
    pub matched: Distances,
    /// The safety radius r, m, drawn as a line.
    pub safety_radius: Real,
}

/// The distance series of Table 1's cases (as Fig. 7).
#[derive(Debug, Clone, PartialEq)]
pub struct Table1Series {
    /// #1, four corners.
    pub corners: Distances,
    /// #2, concentric circles, Assumption IV.2 on.
    pub circles: Distances,
    /// The safety radius r of both, m, drawn as a line.
    pub safety_radius: Real,
}

/// One shipped case, run.
pub(super) struct Case {
    pub(super) report: RunReport,
    pub(super) distances: Distances,
    /// The ε of the run's hypotheses, m.
    pub(super) epsilon: Real,
}

/// Runs `shipped` after `edit`, sampling its distances every 10 periods.
pub(super) fn run_case(
    shipped: Shipped,
    edit: impl FnOnce(&mut Scenario),
) -> Result<Case, ReportError> {
    let mut s = shipped.scenario()?;
    edit(&mut s);
    let mut run = s.build()?;
    let mut distances = Distances::new(10);
    let report = run.run_observed(&mut distances);
    Ok(Case {
        report,
        distances,
        epsilon: run.hypotheses.epsilon,
    })
}

/// A distance, m, to 4 significant digits.
pub(super) fn m(x: Real) -> String {
    format!("{} m", significant(x, 4))
}

/// A time, s, to 4 significant digits.
pub(super) fn s(x: Real) -> String {
    format!("{} s", significant(x, 4))
}

/// The least vehicle distance, m; infinite when no pair came within R.
pub(super) fn min_distance(closest: Option<PairAt>) -> Real {
    closest.map_or(Real::INFINITY, |p| p.distance)
}

fn collision_text(closest: Option<PairAt>, safety: Real) -> String {
    match closest {
        Some(p) if p.distance <= safety => {
            format!("collision: {} at t = {}", m(p.distance), s(p.time))
        }
        Some(p) => format!("min {} at t = {}", m(p.distance), s(p.time)),
        None => "never within R".to_owned(),
    }
}

/// Whether every vehicle arrived, and what to say of it.
pub(super) fn arrivals(r: &RunReport) -> (bool, String) {
    let all = r.arrived == r.vehicles_count;
    let text = match r.last_arrival {
        Some(t) if all => format!("yes, the last at t = {}", s(t)),
        _ => format!("{} of {} arrived", r.arrived, r.vehicles_count),
    };
    (all, text)
}

/// The comparison "no two vehicles came within r", as the paper claims for every
/// case; `note` is kept only when they did.
pub(super) fn no_collision(
    figure: &'static str,
    quantity: String,
    closest: Option<PairAt>,
    r: Real,
    note: String,
) -> Comparison {
    let safe = min_distance(closest) > r;
    Comparison {
        figure,
        quantity,
        paper: "yes".into(),
        tether: collision_text(closest, r),
        agrees: safe,
        tolerance: "min distance > r".into(),
        note: if safe { String::new() } else { note },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(distance: Real, time: Real) -> Option<PairAt> {
        Some(PairAt {
            distance,
            vehicles: (0, 1),
            time,
        })
    }

    #[test]
    fn no_collision_agrees_strictly_above_r_and_keeps_the_note_only_otherwise() {
        let above = no_collision("f", "q".into(), pair(0.30871, 7.2119), 0.3, "why".into());
        assert!(above.agrees && above.note.is_empty());
        assert_eq!(above.tether, "min 0.3087 m at t = 7.212 s");
        let at = no_collision("f", "q".into(), pair(0.3, 1.0), 0.3, "why".into());
        assert!(!at.agrees);
        assert_eq!(
            (at.tether.as_str(), at.note.as_str()),
            ("collision: 0.3000 m at t = 1.000 s", "why")
        );
        let never = no_collision("f", "q".into(), None, 0.3, "why".into());
        assert!(never.agrees);
        assert_eq!(never.tether, "never within R");
    }
}
