//! What goes into the recording, in the order it is written: the stream and its
//! static geometry ([`open`], [`static_geometry`]), the sampled columns a block at
//! a time ([`block`]), and, once the report is in, the closest approach, the
//! events, the trails and the summary ([`closing`]). Every temporal entity is sent
//! as columns (`send_columns`), one chunk per entity and block.

use std::path::Path;

use rerun::components::TextLogLevel;
use rerun::{
    Color, Ellipses2D, Ellipsoids3D, LineStrips2D, LineStrips3D, Points2D, Points3D,
    RecordingStream, RecordingStreamBuilder, Scalars, SerializedComponentColumn, TextDocument,
    TextLog, TimeColumn, ViewCoordinates,
};
use tether_sim::trajectory::Trajectory;
use tether_sim::{Hypotheses, Real, RunReport, Violation};

use super::frame::Frame;
use super::options::{Layout, RrdError};
use super::paths::{self, Series};

/// What a write failed on, as text (Rerun's errors stay inside this module).
type Written = Result<(), String>;

/// One block of samples: per sample (`times`, `least`), then per sample and
/// vehicle, sample-major (`q`, `p`, `desired` hold `dim` values each).
pub(super) struct Block<'a> {
    pub times: &'a [Real],
    pub least: &'a [Real],
    pub q: &'a [f32],
    pub p: &'a [f32],
    pub desired: &'a [f32],
    pub nearest: &'a [Real],
    pub tracking: &'a [Real],
    pub speed: &'a [Real],
    pub input_times: &'a [Real],
    pub input: &'a [Real],
}

/// Opens the file sink, Rerun's own `log_time` timeline off (the only time is
/// simulated time).
pub(super) fn open(path: &Path, frame: &Frame) -> Result<RecordingStream, RrdError> {
    let rec = RecordingStreamBuilder::new("tether")
        .recording_id(format!("tether-{}", frame.name))
        .recording_name(frame.name.clone())
        .enabled(true)
        .save(path)
        .map_err(|e| RrdError::Create {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
    Ok(rec)
}

/// Vehicle `i`'s colour (a fixed palette, repeated).
fn colour(i: usize) -> Color {
    const PALETTE: [[u8; 3]; 8] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [23, 190, 207],
    ];
    let [r, g, b] = PALETTE[i % PALETTE.len()];
    Color::from_rgb(r, g, b)
}

fn translucent(c: Color, alpha: u8) -> Color {
    let [r, g, b, _] = c.to_array();
    Color::from_unmultiplied_rgba(r, g, b, alpha)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Static radius and colour of point entities (their positions are temporal).
fn static_points(
    rec: &RecordingStream,
    dim: usize,
    path: &str,
    radii: &[f32],
    colour: Color,
) -> Written {
    let radii = radii.iter().copied();
    if dim == 2 {
        rec.log_static(
            path,
            &Points2D::update_fields()
                .with_radii(radii)
                .with_colors([colour]),
        )
    } else {
        rec.log_static(
            path,
            &Points3D::update_fields()
                .with_radii(radii)
                .with_colors([colour]),
        )
    }
    .map_err(err)
}

/// Static radius and colour of a circle (2-D) or sphere (3-D) whose centre is
/// temporal.
fn static_ball(
    rec: &RecordingStream,
    dim: usize,
    path: &str,
    radius: Real,
    colour: Color,
) -> Written {
    let r = radius as f32;
    if dim == 2 {
        rec.log_static(
            path,
            &Ellipses2D::update_fields()
                .with_half_sizes([[r, r]])
                .with_colors([colour]),
        )
    } else {
        rec.log_static(
            path,
            &Ellipsoids3D::update_fields()
                .with_half_sizes([[r, r, r]])
                .with_colors([colour]),
        )
    }
    .map_err(err)
}

/// A static polyline through `flat` (`dim` values a point).
fn static_strip(
    rec: &RecordingStream,
    dim: usize,
    path: &str,
    flat: &[f32],
    colour: Color,
) -> Written {
    if dim == 2 {
        let strip: Vec<[f32; 2]> = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        rec.log_static(path, &LineStrips2D::new([strip]).with_colors([colour]))
    } else {
        let strip: Vec<[f32; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        rec.log_static(path, &LineStrips3D::new([strip]).with_colors([colour]))
    }
    .map_err(err)
}

/// Points sampled on the desired trajectory over `[0, duration]` of its own clock.
const PATH_POINTS: usize = 512;

/// The static parts: the 3-D view's axes, every entity's radius and colour, the
/// desired trajectories.
pub(super) fn static_geometry<const D: usize>(
    rec: &RecordingStream,
    f: &Frame,
    trajectories: &[Trajectory<D>],
) -> Written {
    if f.dim == 3 {
        rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(err)?;
    }
    let r = f.safety_radius;
    let mark = (r / 8.0) as f32;
    match f.layout {
        Layout::PerVehicle => {
            for (i, trajectory) in trajectories.iter().enumerate() {
                let c = colour(i);
                static_points(rec, f.dim, &paths::vehicle(i), &[mark], c)?;
                static_ball(rec, f.dim, &paths::vehicle_safety(i), r / 2.0, c)?;
                if f.two_layer {
                    let light = translucent(c, 160);
                    static_points(rec, f.dim, &paths::virtual_agent(i), &[mark / 2.0], light)?;
                    static_ball(rec, f.dim, &paths::virtual_epsilon(i), f.epsilon[i], light)?;
                    if f.sensing_circles {
                        static_ball(
                            rec,
                            f.dim,
                            &paths::virtual_sensing(i),
                            f.virtual_sensing_radius,
                            translucent(c, 60),
                        )?;
                    }
                }
                static_points(
                    rec,
                    f.dim,
                    &paths::desired(i),
                    &[mark / 2.0],
                    translucent(c, 110),
                )?;
                if trajectory.is_moving() {
                    let mut flat = Vec::with_capacity(PATH_POINTS * D);
                    for k in 0..PATH_POINTS {
                        let tau = f.duration * k as Real / (PATH_POINTS - 1) as Real;
                        flat.extend(trajectory.sample(tau).0.iter().map(|&x| x as f32));
                    }
                    static_strip(
                        rec,
                        f.dim,
                        &paths::desired_path(i),
                        &flat,
                        translucent(c, 90),
                    )?;
                }
            }
        }
        Layout::Team => {
            let blue = colour(0);
            static_points(rec, f.dim, paths::TEAM_VEHICLES, &[(r / 2.0) as f32], blue)?;
            if f.two_layer {
                let eps: Vec<f32> = f.epsilon.iter().map(|&e| e as f32).collect();
                let eps = if eps.iter().all(|&e| e == eps[0]) {
                    &eps[..1]
                } else {
                    &eps[..]
                };
                static_points(
                    rec,
                    f.dim,
                    paths::TEAM_VIRTUAL_AGENTS,
                    eps,
                    translucent(colour(1), 90),
                )?;
                if f.sensing_circles {
                    static_points(
                        rec,
                        f.dim,
                        paths::TEAM_VIRTUAL_SENSING,
                        &[f.virtual_sensing_radius as f32],
                        translucent(colour(1), 30),
                    )?;
                }
            }
            static_points(
                rec,
                f.dim,
                paths::TEAM_DESIRED,
                &[mark],
                translucent(colour(2), 140),
            )?;
        }
    }
    Ok(())
}

/// The time column of `times`, s.
fn time_column(times: &[Real]) -> TimeColumn {
    TimeColumn::new_duration_secs(paths::TIMELINE, times.iter().copied())
}

/// How `flat` (rows of `per_row` points) is drawn at `path`.
#[derive(Clone, Copy)]
enum Shape {
    Point,
    Ball,
}

fn send(
    rec: &RecordingStream,
    path: &str,
    t: &TimeColumn,
    columns: impl IntoIterator<Item = SerializedComponentColumn>,
) -> Written {
    rec.send_columns(path, [t.clone()], columns).map_err(err)
}

fn send_shape(
    rec: &RecordingStream,
    dim: usize,
    path: &str,
    shape: Shape,
    t: &TimeColumn,
    flat: &[f32],
    per_row: usize,
) -> Written {
    let rows = flat.len() / (dim * per_row);
    let lengths = std::iter::repeat_n(per_row, rows);
    let two = || flat.chunks_exact(2).map(|c| [c[0], c[1]]);
    let three = || flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]);
    match (dim, shape) {
        (2, Shape::Point) => send(
            rec,
            path,
            t,
            Points2D::update_fields()
                .with_positions(two())
                .columns(lengths)
                .map_err(err)?,
        ),
        (2, Shape::Ball) => send(
            rec,
            path,
            t,
            Ellipses2D::update_fields()
                .with_centers(two())
                .columns(lengths)
                .map_err(err)?,
        ),
        (_, Shape::Point) => send(
            rec,
            path,
            t,
            Points3D::update_fields()
                .with_positions(three())
                .columns(lengths)
                .map_err(err)?,
        ),
        (_, Shape::Ball) => send(
            rec,
            path,
            t,
            Ellipsoids3D::update_fields()
                .with_centers(three())
                .columns(lengths)
                .map_err(err)?,
        ),
    }
}

fn send_scalars(
    rec: &RecordingStream,
    path: &str,
    t: &TimeColumn,
    values: impl IntoIterator<Item = Real>,
    per_row: usize,
    rows: usize,
) -> Written {
    let columns = Scalars::update_fields()
        .with_scalars(values)
        .columns(std::iter::repeat_n(per_row, rows))
        .map_err(err)?;
    send(rec, path, t, columns)
}

/// Sends one block of samples.
pub(super) fn block(rec: &RecordingStream, f: &Frame, b: &Block) -> Written {
    let (n, d) = (f.n, f.dim);
    let rows = b.times.len();
    let t = time_column(b.times);
    let ti = time_column(b.input_times);
    let inputs = b.input_times.len();
    send_scalars(
        rec,
        paths::LEAST_DISTANCE,
        &t,
        b.least.iter().copied(),
        1,
        rows,
    )?;
    let series = |s: Series| -> Option<(&[Real], &TimeColumn, usize)> {
        match s {
            Series::NearestDistance => Some((b.nearest, &t, rows)),
            Series::TrackingRatio => f.two_layer.then_some((b.tracking, &t, rows)),
            Series::SpeedRatio => f.two_layer.then_some((b.speed, &t, rows)),
            Series::InputRatio => Some((b.input, &ti, inputs)),
        }
    };
    match f.layout {
        Layout::PerVehicle => {
            let mut flat = Vec::with_capacity(rows * d);
            let mut column = |all: &[f32], i: usize| -> Vec<f32> {
                flat.clear();
                for s in 0..rows {
                    flat.extend_from_slice(&all[(s * n + i) * d..][..d]);
                }
                flat.clone()
            };
            for i in 0..n {
                let q = column(b.q, i);
                send_shape(rec, d, &paths::vehicle(i), Shape::Point, &t, &q, 1)?;
                send_shape(rec, d, &paths::vehicle_safety(i), Shape::Ball, &t, &q, 1)?;
                if f.two_layer {
                    let p = column(b.p, i);
                    send_shape(rec, d, &paths::virtual_agent(i), Shape::Point, &t, &p, 1)?;
                    send_shape(rec, d, &paths::virtual_epsilon(i), Shape::Ball, &t, &p, 1)?;
                    if f.sensing_circles {
                        send_shape(rec, d, &paths::virtual_sensing(i), Shape::Ball, &t, &p, 1)?;
                    }
                }
                let goal = column(b.desired, i);
                send_shape(rec, d, &paths::desired(i), Shape::Point, &t, &goal, 1)?;
                for s in Series::ALL {
                    if let Some((values, time, rows)) = series(s) {
                        let one = (0..rows).map(|k| values[k * n + i]);
                        send_scalars(rec, &s.of_vehicle(i), time, one, 1, rows)?;
                    }
                }
            }
        }
        Layout::Team => {
            send_shape(rec, d, paths::TEAM_VEHICLES, Shape::Point, &t, b.q, n)?;
            if f.two_layer {
                send_shape(rec, d, paths::TEAM_VIRTUAL_AGENTS, Shape::Point, &t, b.p, n)?;
                if f.sensing_circles {
                    send_shape(
                        rec,
                        d,
                        paths::TEAM_VIRTUAL_SENSING,
                        Shape::Point,
                        &t,
                        b.p,
                        n,
                    )?;
                }
            }
            send_shape(rec, d, paths::TEAM_DESIRED, Shape::Point, &t, b.desired, n)?;
            for s in Series::ALL {
                if let Some((values, time, rows)) = series(s) {
                    send_scalars(rec, &s.of_team(), time, values.iter().copied(), n, rows)?;
                }
            }
        }
    }
    Ok(())
}

/// A text event: when, how bad, what.
struct Event {
    time: Real,
    level: &'static str,
    text: String,
}

fn violation_time(v: &Violation) -> Real {
    match *v {
        Violation::Collision { time, .. }
        | Violation::BarrierCrossing { time, .. }
        | Violation::TrackingBound { time, .. }
        | Violation::SpeedBound { time, .. }
        | Violation::InputBound { time, .. }
        | Violation::NonFinite { time, .. } => time,
    }
}

/// The events of a run, from its report, in time order (ties in the report's order).
fn events(f: &Frame, report: &RunReport) -> Vec<Event> {
    let mut out = Vec::new();
    for v in &report.violations {
        out.push(Event {
            time: violation_time(v),
            level: TextLogLevel::ERROR,
            text: v.describe(),
        });
    }
    if report.violation_count > report.violations.len() as u64 {
        out.push(Event {
            time: report.time,
            level: TextLogLevel::ERROR,
            text: format!(
                "{} first violations in all, {} listed",
                report.violation_count,
                report.violations.len()
            ),
        });
    }
    if let Some(stop) = &report.stopped_early {
        out.push(Event {
            time: report.time,
            level: TextLogLevel::ERROR,
            text: format!("the run stopped early: {stop}"),
        });
    }
    if let Some(pair) = &report.min_vehicle_distance {
        out.push(Event {
            time: pair.time,
            level: TextLogLevel::INFO,
            text: format!(
                "closest approach: vehicles {} and {} at {} m (r = {} m)",
                pair.vehicles.0, pair.vehicles.1, pair.distance, f.safety_radius
            ),
        });
    }
    for (i, v) in report.vehicles.iter().enumerate() {
        if let Some(t) = v.arrival_time {
            out.push(Event {
                time: t,
                level: TextLogLevel::INFO,
                text: format!(
                    "vehicle {i} arrived (within the arrival tolerance of q^d from then on)"
                ),
            });
        }
    }
    for &i in &report.deadlocked {
        out.push(Event {
            time: report.time,
            level: TextLogLevel::WARN,
            text: format!("vehicle {i} deadlocked: stalled away from q^d"),
        });
    }
    if let Some(since) = report.clock_deadlock {
        out.push(Event {
            time: since,
            level: TextLogLevel::WARN,
            text: "Assumption IV.2 clock deadlock: every clock paused, nobody moving".to_owned(),
        });
    }
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    out
}

/// What is written once the report is in: the closest approach on the
/// least-distance plot, r beside it, the events, the trails and the summary.
pub(super) fn closing(
    rec: &RecordingStream,
    f: &Frame,
    trails: &[Vec<f32>],
    report: &RunReport,
    hypotheses: &Hypotheses,
) -> Written {
    if let Some(pair) = &report.min_vehicle_distance {
        // The engine finds the closest approach within a period, between samples.
        send_scalars(
            rec,
            paths::LEAST_DISTANCE,
            &time_column(&[pair.time]),
            [pair.distance],
            1,
            1,
        )?;
    }
    send_scalars(
        rec,
        paths::SAFETY_RADIUS,
        &time_column(&[0.0, report.time]),
        [f.safety_radius; 2],
        1,
        2,
    )?;
    let events = events(f, report);
    if !events.is_empty() {
        let t = TimeColumn::new_duration_secs(paths::TIMELINE, events.iter().map(|e| e.time));
        let columns = TextLog::update_fields()
            .with_many_text(events.iter().map(|e| e.text.clone()))
            .with_many_level(events.iter().map(|e| e.level))
            .columns_of_unit_batches()
            .map_err(err)?;
        send(rec, paths::EVENTS, &t, columns)?;
    }
    for (i, trail) in trails.iter().enumerate() {
        static_strip(
            rec,
            f.dim,
            &paths::trail(i),
            trail,
            translucent(colour(i), 120),
        )?;
    }
    rec.log_static(
        paths::SUMMARY,
        &TextDocument::from_markdown(super::summary::markdown(f, report, hypotheses)),
    )
    .map_err(err)
}
