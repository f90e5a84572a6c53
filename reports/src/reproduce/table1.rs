//! Table 1 #1 (four corners) and #2 (concentric circles, Assumption IV.2 on and
//! off).

use tether_design::significant;

use super::comparison::{Case, Comparison, Table1Series, arrivals, m, no_collision, run_case, s};
use crate::Real;
use crate::error::ReportError;
use crate::paper::{CONCENTRIC, FOUR_CORNERS, TABLE_1};

/// Runs both cases, appends their comparisons to `rows` and returns their series.
pub(super) fn compare(rows: &mut Vec<Comparison>) -> Result<Table1Series, ReportError> {
    let r = TABLE_1.safety_radius;
    let corners = run_case(FOUR_CORNERS, |_| {})?;
    // v̄ of the tracker (8) at the table's gains, as the run checked it.
    let vbar = corners
        .report
        .worst_speed
        .map_or("?".to_owned(), |w| significant(w.bound, 3));
    four_corners(rows, &corners, &vbar);
    let circles = run_case(CONCENTRIC, |_| {})?;
    let free = run_case(CONCENTRIC, |s| {
        s.file.pause_clocks = false;
    })?;
    concentric(rows, &circles, &free, &vbar);
    Ok(Table1Series {
        corners: corners.distances,
        circles: circles.distances,
        safety_radius: r,
    })
}

/// #1, Figs. 6-9; `vbar` is the tracker's speed bound v̄ as printed, m/s.
fn four_corners(rows: &mut Vec<Comparison>, corners: &Case, vbar: &str) {
    let figure = "Table 1 #1, Figs. 6-9";
    rows.push(no_collision(
        figure,
        "no collision (least distance > r = 0.1 m)".into(),
        corners.report.min_vehicle_distance,
        TABLE_1.safety_radius,
        String::new(),
    ));
    let meet = corners.distances.first_within(TABLE_1.meeting_radius);
    rows.push(Comparison {
        figure,
        quantity: "vehicles meet near the centre (within R = 1.1 m)".into(),
        paper: "t ≈ 4 s".into(),
        tether: meet.map_or("never".into(), s),
        agrees: meet.is_some_and(|t| TABLE_1.meeting_time.admits(t)),
        tolerance: "±1 s".into(),
        note: format!("the vehicles fly at v̄ = {vbar} m/s (α = 11.2, μ = 5), not ρ = 0.5 m/s"),
    });
    let (arrived, text) = arrivals(&corners.report);
    rows.push(Comparison {
        figure,
        quantity: "every vehicle reaches its corner".into(),
        paper: "yes (conflict resolved by t ≈ 6 s)".into(),
        tether: text,
        agrees: arrived,
        tolerance: "every vehicle arrives".into(),
        note: format!("Tether's vehicles are slower (v̄ = {vbar} m/s at α = 11.2, μ = 5)"),
    });
    let track = corners.report.worst_tracking.map_or(Real::NAN, |w| w.value);
    rows.push(Comparison {
        figure,
        quantity: "‖q − p‖ stays within ε = 0.2 m (Fig. 8)".into(),
        paper: "yes".into(),
        tether: format!("max {}", m(track)),
        agrees: track < TABLE_1.tracking_bound,
        tolerance: "max ‖q − p‖ < 0.2 m".into(),
        note: format!(
            "the paper's ε was measured on its quadrotors; in the model, ρ = 0.5 m/s is \
             above v̄ = {vbar} m/s, so vehicles cannot keep up with their virtual agents"
        ),
    });
    let speed = corners.report.worst_speed.map_or(Real::NAN, |w| w.value);
    let input = corners.report.worst_input.map_or(Real::NAN, |w| w.value);
    rows.push(Comparison {
        figure,
        quantity: "speed within v̄ = 1 m/s, acceleration within μ = 5 m/s² (Fig. 9)".into(),
        paper: "yes".into(),
        tether: format!(
            "max ‖q̇‖ = {} m/s, max ‖u‖ = {} m/s²",
            significant(speed, 4),
            significant(input, 4)
        ),
        agrees: speed <= TABLE_1.speed_bound && input <= TABLE_1.accel_bound,
        tolerance: "max ‖q̇‖ ≤ 1, max ‖u‖ ≤ 5".into(),
        note: String::new(),
    });
}

/// #2, Figs. 10-11: `circles` with Assumption IV.2 on, `free` with it off; `vbar`
/// is #1's speed bound v̄ as printed, m/s.
fn concentric(rows: &mut Vec<Comparison>, circles: &Case, free: &Case, vbar: &str) {
    let figure = "Table 1 #2, Figs. 10-11";
    let r = TABLE_1.safety_radius;
    rows.push(no_collision(
        figure,
        "no collision, Assumption IV.2 on".into(),
        circles.report.min_vehicle_distance,
        r,
        String::new(),
    ));
    rows.push(Comparison {
        figure,
        quantity: "vehicles return to their circles, Assumption IV.2 on".into(),
        paper: "yes".into(),
        tether: match circles.report.clock_deadlock {
            Some(t) => format!("no: every clock paused, nobody moving, from t = {}", s(t)),
            None => "yes".into(),
        },
        agrees: circles.report.clock_deadlock.is_none(),
        tolerance: "no clock deadlock".into(),
        note: "the four virtual agents stop within R_p of each other and Assumption IV.2 \
               pauses every desired trajectory for good"
            .into(),
    });
    rows.push(no_collision(
        figure,
        "no collision, Assumption IV.2 off".into(),
        free.report.min_vehicle_distance,
        r,
        format!(
            "without IV.2 the guarantee does not apply; v̄ = {vbar} m/s is below the \
             circles' 0.335 m/s"
        ),
    ));
}
