//! The columns of a results file, and rows to and from cells.

use super::row::{AxisValue, RunRow, Status};
use super::spec::Campaign;
use crate::Real;

/// A column's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// An unsigned integer (Parquet INT64, logical UINT_64).
    Count,
    /// A float (DOUBLE).
    Real,
    /// A flag (BOOLEAN).
    Flag,
    /// UTF-8 text (BYTE_ARRAY, logical STRING).
    Text,
}

/// One column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Its name.
    pub name: String,
    /// Its type.
    pub kind: Kind,
    /// Whether every row has a value.
    pub required: bool,
}

/// One value of a row (None: null).
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A count.
    Count(Option<u64>),
    /// A float.
    Real(Option<Real>),
    /// A flag.
    Flag(Option<bool>),
    /// Text.
    Text(Option<String>),
}

/// Reads a row's cells in order, each as the kind its column has; every read is
/// `None` when the next cell is missing or of another kind (the row does not fit).
pub struct CellReader(std::vec::IntoIter<Cell>);

impl CellReader {
    /// A reader of `cells`.
    pub fn new(cells: Vec<Cell>) -> Self {
        Self(cells.into_iter())
    }

    /// The next cell, a count.
    pub fn count(&mut self) -> Option<Option<u64>> {
        match self.0.next()? {
            Cell::Count(v) => Some(v),
            _ => None,
        }
    }

    /// The next cell, a float.
    pub fn real(&mut self) -> Option<Option<Real>> {
        match self.0.next()? {
            Cell::Real(v) => Some(v),
            _ => None,
        }
    }

    /// The next cell, a flag.
    pub fn flag(&mut self) -> Option<Option<bool>> {
        match self.0.next()? {
            Cell::Flag(v) => Some(v),
            _ => None,
        }
    }

    /// The next cell, text.
    pub fn text(&mut self) -> Option<Option<String>> {
        match self.0.next()? {
            Cell::Text(v) => Some(v),
            _ => None,
        }
    }

    /// The next cell, whatever its kind.
    pub fn any(&mut self) -> Option<Cell> {
        self.0.next()
    }
}

/// The fixed columns after `run`, `seed`, `replicate` and the axes, in order.
const METRICS: &[(&str, Kind)] = &[
    ("status", Kind::Text),
    ("reason", Kind::Text),
    ("guaranteed", Kind::Flag),
    ("controller", Kind::Text),
    ("vehicles", Kind::Count),
    ("safety_radius", Kind::Real),
    ("sensing_radius", Kind::Real),
    ("epsilon", Kind::Real),
    ("epsilon_prop3", Kind::Real),
    ("epsilon_peak", Kind::Real),
    ("reversal_limit", Kind::Real),
    ("time", Kind::Real),
    ("steps", Kind::Count),
    ("planner_substeps", Kind::Count),
    ("stopped_early", Kind::Text),
    ("safe", Kind::Flag),
    ("collided", Kind::Flag),
    ("min_vehicle_distance", Kind::Real),
    ("min_vehicle_i", Kind::Count),
    ("min_vehicle_j", Kind::Count),
    ("min_vehicle_time", Kind::Real),
    ("min_virtual_distance", Kind::Real),
    ("min_virtual_time", Kind::Real),
    ("worst_tracking_ratio", Kind::Real),
    ("worst_tracking_vehicle", Kind::Count),
    ("worst_tracking_prop3_ratio", Kind::Real),
    ("worst_tracking_peak_ratio", Kind::Real),
    ("worst_speed_ratio", Kind::Real),
    ("worst_input_ratio", Kind::Real),
    ("arrived", Kind::Count),
    ("last_arrival", Kind::Real),
    ("mean_arrival", Kind::Real),
    ("deadlocked", Kind::Count),
    ("clock_deadlock", Kind::Real),
    ("violation_count", Kind::Count),
    ("first_violation", Kind::Text),
];

/// The columns of a campaign whose axes are `fields`, numeric or not.
pub fn columns(axes: &[(String, bool)]) -> Vec<Column> {
    let required = |name: &str, kind| Column {
        name: name.to_owned(),
        kind,
        required: true,
    };
    let mut out = vec![
        required("run", Kind::Count),
        required("seed", Kind::Count),
        required("replicate", Kind::Count),
    ];
    for (field, numeric) in axes {
        out.push(required(
            &format!("vary.{field}"),
            if *numeric { Kind::Real } else { Kind::Text },
        ));
    }
    for &(name, kind) in METRICS {
        out.push(Column {
            name: name.to_owned(),
            kind,
            required: name == "status",
        });
    }
    out
}

impl Campaign {
    /// The columns of this campaign's results files.
    pub fn columns(&self) -> Vec<Column> {
        let axes: Vec<(String, bool)> = self
            .fields()
            .iter()
            .enumerate()
            .map(|(a, f)| ((*f).to_owned(), self.axis_is_numeric(a)))
            .collect();
        columns(&axes)
    }
}

impl RunRow {
    /// The row's cells, in the order of [`columns`].
    pub fn cells(&self) -> Vec<Cell> {
        use Cell::{Count, Flag, Real, Text};
        let mut out = vec![
            Count(Some(self.run)),
            Count(Some(self.seed)),
            Count(Some(self.replicate)),
        ];
        out.extend(self.values.iter().map(|v| match v {
            AxisValue::Number(x) => Real(Some(*x)),
            AxisValue::Text(t) => Text(Some(t.clone())),
        }));
        out.extend([
            Text(Some(self.status.name().to_owned())),
            Text(self.reason.clone()),
            Flag(self.guaranteed),
            Text(self.controller.clone()),
            Count(self.vehicles),
            Real(self.safety_radius),
            Real(self.sensing_radius),
            Real(self.epsilon),
            Real(self.epsilon_prop3),
            Real(self.epsilon_peak),
            Real(self.reversal_limit),
            Real(self.time),
            Count(self.steps),
            Count(self.planner_substeps),
            Text(self.stopped_early.clone()),
            Flag(self.safe),
            Flag(self.collided),
            Real(self.min_vehicle_distance),
            Count(self.min_vehicle_i),
            Count(self.min_vehicle_j),
            Real(self.min_vehicle_time),
            Real(self.min_virtual_distance),
            Real(self.min_virtual_time),
            Real(self.worst_tracking_ratio),
            Count(self.worst_tracking_vehicle),
            Real(self.worst_tracking_prop3_ratio),
            Real(self.worst_tracking_peak_ratio),
            Real(self.worst_speed_ratio),
            Real(self.worst_input_ratio),
            Count(self.arrived),
            Real(self.last_arrival),
            Real(self.mean_arrival),
            Count(self.deadlocked),
            Real(self.clock_deadlock),
            Count(self.violation_count),
            Text(self.first_violation.clone()),
        ]);
        out
    }

    /// The inverse of [`RunRow::cells`] for a campaign with `axes` axes; `None` if the
    /// cells do not fit the columns.
    pub fn from_cells(cells: Vec<Cell>, axes: usize) -> Option<Self> {
        if cells.len() != 3 + axes + METRICS.len() {
            return None;
        }
        let mut c = CellReader::new(cells);
        let run = c.count()??;
        let seed = c.count()??;
        let replicate = c.count()??;
        let mut values = Vec::with_capacity(axes);
        for _ in 0..axes {
            values.push(match c.any()? {
                Cell::Real(Some(x)) => AxisValue::Number(x),
                Cell::Text(Some(t)) => AxisValue::Text(t),
                _ => return None,
            });
        }
        Some(Self {
            run,
            seed,
            replicate,
            values,
            status: Status::from_name(&c.text()??)?,
            reason: c.text()?,
            guaranteed: c.flag()?,
            controller: c.text()?,
            vehicles: c.count()?,
            safety_radius: c.real()?,
            sensing_radius: c.real()?,
            epsilon: c.real()?,
            epsilon_prop3: c.real()?,
            epsilon_peak: c.real()?,
            reversal_limit: c.real()?,
            time: c.real()?,
            steps: c.count()?,
            planner_substeps: c.count()?,
            stopped_early: c.text()?,
            safe: c.flag()?,
            collided: c.flag()?,
            min_vehicle_distance: c.real()?,
            min_vehicle_i: c.count()?,
            min_vehicle_j: c.count()?,
            min_vehicle_time: c.real()?,
            min_virtual_distance: c.real()?,
            min_virtual_time: c.real()?,
            worst_tracking_ratio: c.real()?,
            worst_tracking_vehicle: c.count()?,
            worst_tracking_prop3_ratio: c.real()?,
            worst_tracking_peak_ratio: c.real()?,
            worst_speed_ratio: c.real()?,
            worst_input_ratio: c.real()?,
            arrived: c.count()?,
            last_arrival: c.real()?,
            mean_arrival: c.real()?,
            deadlocked: c.count()?,
            clock_deadlock: c.real()?,
            violation_count: c.count()?,
            first_violation: c.text()?,
        })
    }
}
