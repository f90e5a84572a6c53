//! One Parquet row per case of a search ([`CaseRow`]): what the case was (its
//! seed, dimension, vehicles, layout, disturbance, duration) and what it measured,
//! for each [`Property`] its ratio and whether the case broke it.

use serde::Serialize;
use tether_sim::campaign::{BatchRow, Cell, CellReader, Column, Kind};

use super::case::Case;
use super::property::{CaseOutcome, Observed, Property};

/// One case of a search: what was drawn and what it measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseRow {
    /// The case's index.
    pub case: u64,
    /// Its seed (splitmix64(search seed ⊕ splitmix64(case))).
    pub seed: u64,
    /// 2 or 3 (`None`: the case could not be drawn).
    pub dimension: Option<u64>,
    /// How many vehicles.
    pub vehicles: Option<u64>,
    /// The layout's name.
    pub layout: Option<String>,
    /// The disturbance's kind.
    pub disturbance: Option<String>,
    /// The case's duration, s.
    pub duration: Option<f64>,
    /// How it ended.
    pub outcome: CaseOutcome,
}

impl CaseRow {
    /// The row of `case` (drawn as case `index`) and its outcome.
    pub fn new(index: u64, seed: u64, case: &Case, outcome: CaseOutcome) -> Self {
        Self {
            case: index,
            seed,
            dimension: Some(u64::from(case.dimension)),
            vehicles: Some(case.vehicles.len() as u64),
            layout: Some(case.layout.name().to_owned()),
            disturbance: Some(case.disturbance.name().to_owned()),
            duration: Some(case.duration),
            outcome,
        }
    }

    /// Whether the case broke a property.
    pub fn broke(&self) -> bool {
        !self.outcome.broken().is_empty()
    }
}

/// The columns of a search's rows: the case, then each property's ratio and
/// whether it broke, in [`Property::ALL`]'s order.
pub fn case_columns() -> Vec<Column> {
    let column = |name: &str, kind, required| Column {
        name: name.to_owned(),
        kind,
        required,
    };
    let mut out = vec![
        column("case", Kind::Count, true),
        column("seed", Kind::Count, true),
        column("status", Kind::Text, true),
        column("reason", Kind::Text, false),
        column("dimension", Kind::Count, false),
        column("vehicles", Kind::Count, false),
        column("layout", Kind::Text, false),
        column("disturbance", Kind::Text, false),
        column("duration", Kind::Real, false),
        column("simulated", Kind::Real, false),
    ];
    for p in Property::ALL {
        let stem = p.name().replace('-', "_");
        out.push(column(&format!("{stem}_ratio"), Kind::Real, false));
        out.push(column(&format!("{stem}_broken"), Kind::Flag, false));
    }
    out
}

impl BatchRow for CaseRow {
    fn index(&self) -> u64 {
        self.case
    }

    fn cells(&self) -> Vec<Cell> {
        use Cell::{Count, Flag, Real, Text};
        let (status, reason, simulated, observed): (_, _, _, &[Observed]) = match &self.outcome {
            CaseOutcome::Ran {
                simulated,
                observed,
            } => ("ran", None, Some(*simulated), observed),
            CaseOutcome::Refused { reason } => ("refused", Some(reason.clone()), None, &[]),
            CaseOutcome::Error { reason } => ("error", Some(reason.clone()), None, &[]),
        };
        let mut out = vec![
            Count(Some(self.case)),
            Count(Some(self.seed)),
            Text(Some(status.to_owned())),
            Text(reason),
            Count(self.dimension),
            Count(self.vehicles),
            Text(self.layout.clone()),
            Text(self.disturbance.clone()),
            Real(self.duration),
            Real(simulated),
        ];
        for p in Property::ALL {
            let o = observed.iter().find(|o| o.property == p);
            out.push(Real(o.map(|o| o.ratio)));
            out.push(Flag(o.map(|o| o.broken)));
        }
        out
    }

    fn passed(&self) -> bool {
        matches!(self.outcome, CaseOutcome::Ran { .. }) && !self.broke()
    }
}

/// The inverse of [`BatchRow::cells`] for a [`CaseRow`].
pub(super) fn row_from_cells(cells: Vec<Cell>) -> Option<CaseRow> {
    if cells.len() != 10 + 2 * Property::ALL.len() {
        return None;
    }
    let mut c = CellReader::new(cells);
    let case = c.count()??;
    let seed = c.count()??;
    let status = c.text()??;
    let reason = c.text()?;
    let dimension = c.count()?;
    let vehicles = c.count()?;
    let layout = c.text()?;
    let disturbance = c.text()?;
    let duration = c.real()?;
    let simulated = c.real()?;
    let mut observed = Vec::new();
    for property in Property::ALL {
        match (c.real()?, c.flag()?) {
            (Some(ratio), Some(broken)) => observed.push(Observed {
                property,
                ratio,
                broken,
            }),
            (None, None) => {}
            _ => return None,
        }
    }
    let outcome = match (status.as_str(), reason, simulated) {
        ("ran", None, Some(simulated)) => CaseOutcome::Ran {
            simulated,
            observed,
        },
        ("refused", Some(reason), None) if observed.is_empty() => CaseOutcome::Refused { reason },
        ("error", Some(reason), None) if observed.is_empty() => CaseOutcome::Error { reason },
        _ => return None,
    };
    Some(CaseRow {
        case,
        seed,
        dimension,
        vehicles,
        layout,
        disturbance,
        duration,
        outcome,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(outcome: CaseOutcome) -> CaseRow {
        CaseRow {
            case: 7,
            seed: 0xdead_beef,
            dimension: Some(3),
            vehicles: Some(4),
            layout: Some("swap".into()),
            disturbance: Some("worst-case".into()),
            duration: Some(2.5),
            outcome,
        }
    }

    #[test]
    fn every_outcome_survives_its_cells() {
        let ran = CaseOutcome::Ran {
            simulated: 2.5,
            observed: vec![
                Observed {
                    property: Property::VehicleDistance,
                    ratio: 0.25,
                    broken: false,
                },
                Observed {
                    property: Property::ClockPause,
                    ratio: 3.0,
                    broken: true,
                },
            ],
        };
        let rows = [
            row(ran),
            row(CaseOutcome::Refused {
                reason: "too close".into(),
            }),
            CaseRow {
                dimension: None,
                vehicles: None,
                layout: None,
                disturbance: None,
                duration: None,
                ..row(CaseOutcome::Error {
                    reason: "a panic".into(),
                })
            },
        ];
        let columns = case_columns();
        for r in rows {
            let cells = r.cells();
            assert_eq!(cells.len(), columns.len());
            for (cell, column) in cells.iter().zip(&columns) {
                let kind = match cell {
                    Cell::Count(_) => Kind::Count,
                    Cell::Real(_) => Kind::Real,
                    Cell::Flag(_) => Kind::Flag,
                    Cell::Text(_) => Kind::Text,
                };
                assert_eq!(kind, column.kind, "{}", column.name);
            }
            assert_eq!(row_from_cells(cells), Some(r.clone()));
        }
        assert!(!row(CaseOutcome::Refused { reason: "x".into() }).passed());
    }

    #[test]
    fn cells_that_do_not_fit_are_refused() {
        let mut cells = row(CaseOutcome::Refused { reason: "x".into() }).cells();
        // A refused case with a measurement, and a property with half of its pair.
        let ratio = cells.len() - 2;
        cells[ratio] = Cell::Real(Some(0.5));
        assert_eq!(row_from_cells(cells.clone()), None);
        cells[ratio + 1] = Cell::Flag(Some(false));
        assert_eq!(row_from_cells(cells.clone()), None);
        cells.pop();
        assert_eq!(row_from_cells(cells), None);
    }
}
