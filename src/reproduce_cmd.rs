//! `tether reproduce`: the paper's Sec. VI (Fig. 4), Fig. 5 and Table 1 #1 and #2,
//! run as published, each reported figure set beside Tether's number.
//!
//! Nothing here is tuned to agree: every Tether value comes from a run of a shipped
//! scenario (built into the binary, so the command runs anywhere), and a row
//! agrees only if the value falls within the stated tolerance of the paper's.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use tether_sim::{
    Agent, ControllerName, Observer, Real, RminEpsilon, RminPoint, RminSettings, RunReport,
    Scenario, Vector, rmin_sweep,
};

use crate::Outcome;
use crate::plot::{Line, YScale, write_svg};
use crate::table::{Table, num};

const PAPER_SWAP: &str = include_str!("../scenarios/paper-swap.toml");
const PAPER_SWAP_BASELINE: &str = include_str!("../scenarios/paper-swap-baseline.toml");
const PAPER_SWAP_MATCHED: &str = include_str!("../scenarios/paper-swap-matched-baseline.toml");
const FOUR_CORNERS: &str = include_str!("../scenarios/four-corners.toml");
const CONCENTRIC: &str = include_str!("../scenarios/concentric-circles.toml");

/// Arguments of `tether reproduce`.
#[derive(Debug, Args)]
#[command(after_long_help = "\
Writes to DIR: paper-vs-tether.md and .json (every figure the paper reports, its value,
Tether's, and whether they agree within the stated tolerance), fig4-distance.svg (the two
controllers' distance over time, log axis), fig5-rmin.svg (R_min against μ with the
Prop. 3 line), table1-1-distance.svg and table1-2-distance.svg (least distance over time).

Exit codes: 0 every row agrees with the paper; 1 some do not (the table says which and
why); 2 bad input or an output that cannot be written.")]
pub struct ReproduceArgs {
    /// The output directory.
    #[arg(long, value_name = "DIR", default_value = "reproduce")]
    out: PathBuf,
    /// Print the comparison as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// One figure the paper reports, beside Tether's.
#[derive(Debug, Clone, Serialize)]
struct Row {
    /// Where in the paper.
    figure: &'static str,
    /// What.
    quantity: String,
    /// The paper's value.
    paper: String,
    /// Tether's value.
    tether: String,
    /// Whether they agree (within `tolerance`).
    agrees: bool,
    /// The tolerance or criterion of agreement.
    tolerance: String,
    /// Why they differ, when known.
    note: String,
}

/// Records the least vehicle and virtual-agent distances every `every` ticks.
struct Distances {
    every: u64,
    ticks: u64,
    vehicle: Vec<(Real, Real)>,
    virtual_agents: Vec<(Real, Real)>,
}

impl Distances {
    fn new(every: u64) -> Self {
        Self {
            every,
            ticks: 0,
            vehicle: Vec::new(),
            virtual_agents: Vec::new(),
        }
    }

    /// The first time the least vehicle distance is at most `d`.
    fn first_within(&self, d: Real) -> Option<Real> {
        self.vehicle.iter().find(|p| p.1 <= d).map(|p| p.0)
    }
}

impl<const D: usize> Observer<D> for Distances {
    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], _: &[Vector<D>]) {
        self.ticks += 1;
        if !self.ticks.is_multiple_of(self.every) {
            return;
        }
        let (mut q, mut p) = (Real::INFINITY, Real::INFINITY);
        for (i, a) in agents.iter().enumerate() {
            for b in &agents[i + 1..] {
                q = q.min((a.position - b.position).norm());
                p = p.min((a.virtual_position - b.virtual_position).norm());
            }
        }
        self.vehicle.push((t, q));
        self.virtual_agents.push((t, p));
    }
}

struct Case {
    report: RunReport,
    distances: Distances,
    epsilon: Real,
}

fn run_case(text: &str, name: &str, edit: impl FnOnce(&mut Scenario)) -> Result<Case> {
    let mut s = Scenario::from_toml_str(text, Path::new(name))?;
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

fn m(x: Real) -> String {
    format!("{} m", num(x, 4))
}

fn s(x: Real) -> String {
    format!("{} s", num(x, 4))
}

fn min_distance(r: &RunReport) -> Real {
    r.min_vehicle_distance
        .map_or(Real::INFINITY, |p| p.distance)
}

fn collision_text(r: &RunReport, safety: Real) -> String {
    match r.min_vehicle_distance {
        Some(p) if p.distance <= safety => {
            format!("collision: {} at t = {}", m(p.distance), s(p.time))
        }
        Some(p) => format!("min {} at t = {}", m(p.distance), s(p.time)),
        None => "never within R".to_owned(),
    }
}

/// Whether every vehicle arrived, and what to say of it.
fn arrivals(r: &RunReport) -> (bool, String) {
    let all = r.arrived == r.vehicles_count;
    let text = match r.last_arrival {
        Some(t) if all => format!("yes, the last at t = {}", s(t)),
        _ => format!("{} of {} arrived", r.arrived, r.vehicles_count),
    };
    (all, text)
}

/// The row "no two vehicles came within r", as the paper claims for every case.
fn no_collision_row(
    figure: &'static str,
    quantity: String,
    report: &RunReport,
    r: Real,
    note: String,
) -> Row {
    let safe = min_distance(report) > r;
    Row {
        figure,
        quantity,
        paper: "yes".into(),
        tether: collision_text(report, r),
        agrees: safe,
        tolerance: "min distance > r".into(),
        note: if safe { String::new() } else { note },
    }
}

fn final_distance(c: &Case) -> Real {
    c.distances.vehicle.last().map_or(Real::NAN, |p| p.1)
}

/// Sec. VI: Fig. 4 and the text around it.
fn sec_vi(out: &Path, rows: &mut Vec<Row>) -> Result<()> {
    let two = run_case(PAPER_SWAP, "paper-swap.toml", |_| {})?;
    let base = run_case(PAPER_SWAP_BASELINE, "paper-swap-baseline.toml", |_| {})?;
    let matched = run_case(
        PAPER_SWAP_MATCHED,
        "paper-swap-matched-baseline.toml",
        |_| {},
    )?;
    let r = 0.3;
    let fig = "Sec. VI, Fig. 4";
    let closest = two.report.min_vehicle_distance;
    let t_closest = closest.map_or(Real::NAN, |p| p.time);
    rows.push(Row {
        figure: fig,
        quantity: "time of closest approach, two-layer".into(),
        paper: "about 7 s".into(),
        tether: s(t_closest),
        agrees: (t_closest - 7.0).abs() <= 0.5,
        tolerance: "±0.5 s".into(),
        note: String::new(),
    });
    for (name, c, note) in [
        ("two-layer", &two, ""),
        (
            "baseline, printed k_p = 100, k_v = 60",
            &base,
            "saturated at μ, the printed gains reach far higher speeds than the two-layer \
             controller, and R = 0.35 m leaves no room to brake",
        ),
        ("baseline, speed-matched (Tether's variant)", &matched, ""),
    ] {
        rows.push(no_collision_row(
            fig,
            format!("stays above r = 0.3 m, {name}"),
            &c.report,
            r,
            note.into(),
        ));
    }
    for (name, c) in [("printed gains", &base), ("speed-matched", &matched)] {
        let deadlocked = !c.report.deadlocked.is_empty();
        let d = final_distance(c);
        let collided = min_distance(&c.report) <= r;
        rows.push(Row {
            figure: fig,
            quantity: format!("baseline deadlock, steady distance, {name}"),
            paper: "deadlock at 0.31 m".into(),
            tether: if collided {
                "collision (no deadlock)".into()
            } else if deadlocked {
                format!("deadlock at {}", m(d))
            } else {
                format!("no deadlock; final distance {}", m(d))
            },
            agrees: deadlocked && !collided && (d - 0.31).abs() <= 0.005,
            tolerance: "deadlock, distance 0.31 ± 0.005 m".into(),
            note: if deadlocked && !collided {
                "the deadlock is reproduced; its distance depends on the gains, which the \
                 paper's printed values do not explain"
                    .into()
            } else {
                String::new()
            },
        });
    }
    let (arrived, text) = arrivals(&two.report);
    rows.push(Row {
        figure: fig,
        quantity: "two-layer: both vehicles reach their goals".into(),
        paper: "yes".into(),
        tether: text,
        agrees: arrived,
        tolerance: "every vehicle arrives".into(),
        note: String::new(),
    });
    let track = two.report.worst_tracking.map_or(Real::NAN, |w| w.value);
    rows.push(Row {
        figure: fig,
        quantity: "max ‖q − p‖ within ε (ε = 0.0075 m from R = r + 4ε + 0.02)".into(),
        paper: format!("≤ {}", m(two.epsilon)),
        tether: m(track),
        agrees: track < two.epsilon,
        tolerance: "max ‖q − p‖ < ε".into(),
        note: "the rule R = r + 4ε + 0.02 with R = 0.35 m implies ε = 0.0075 m, which the \
               gains α = 8.9, β = 80 do not achieve"
            .into(),
    });
    // Is R = 0.35 m certified by Prop. 3 at the paper's gains?
    // The class and gains of the shipped scenario, not typed in again.
    let swap = Scenario::from_toml_str(PAPER_SWAP, Path::new("paper-swap.toml"))?;
    let c = &swap.file.classes[0];
    let class = tether_design::VehicleClass::new(c.params(), "class[0].")?;
    let (alpha, beta) = c
        .alpha
        .zip(c.beta)
        .context("paper-swap.toml gives the paper's gains")?;
    let opts = tether_design::DesignOptions::default();
    let at_paper = tether_design::analyse_best_lambda(&class, alpha, beta, &opts);
    let optimal = tether_design::optimise(&class, &opts).ok();
    let least_r = optimal
        .as_ref()
        .filter(|d| d.analysis.verdict.is_certified())
        .map(|d| {
            tether_design::GuaranteeRadii::new(
                r,
                None,
                tether_design::Variant::Communicated,
                d.analysis.epsilon,
            )
            .least_sensing
        });
    rows.push(Row {
        figure: fig,
        quantity: "R = 0.35 m satisfies Prop. 3 (m = 2 kg)".into(),
        paper: "yes".into(),
        tether: format!(
            "{}; least certified R (optimal gains, continuous-time control) {}",
            if at_paper.verdict.is_certified() {
                "(9) holds at α = 8.9, β = 80"
            } else {
                "no: (9) fails at α = 8.9, β = 80"
            },
            least_r.map_or("none".into(), m)
        ),
        agrees: at_paper.verdict.is_certified() && least_r.is_some_and(|l| l <= 0.35),
        tolerance: "interval-certified (9) and R > r + 4ε".into(),
        note: format!(
            "Prop. 3 is far more conservative than the paper's numbers: {}",
            at_paper.verdict.reason().unwrap_or("(9) holds")
        ),
    });
    let series = |c: &Case, label: &str| Line {
        label: label.to_owned(),
        points: c.distances.vehicle.clone(),
        dashed: false,
    };
    let span = two.distances.vehicle.last().map_or(30.0, |p| p.0);
    write_svg(
        &out.join("fig4-distance.svg"),
        "Fig. 4(b): distance between the two vehicles (m = 2 kg, R = 0.35 m)",
        "t (s)",
        "‖q₁ − q₂‖ (m), log scale",
        &[
            series(&two, "two-layer (proposed)"),
            series(&base, "baseline, k_p = 100, k_v = 60"),
            series(&matched, "baseline, speed-matched"),
            Line {
                label: "r = 0.3 m".into(),
                points: vec![(0.0, r), (span, r)],
                dashed: true,
            },
        ],
        YScale::Log,
    )?;
    Ok(())
}

/// Fig. 5: R_min against μ for both controllers, beside the Prop. 3 line.
fn fig5(out: &Path, rows: &mut Vec<Row>) -> Result<()> {
    let base = Scenario::from_toml_str(PAPER_SWAP, Path::new("paper-swap.toml"))?;
    let masses: Vec<Real> = (0..10).map(|k| 0.5 + 0.5 * k as Real).collect();
    let controllers = [
        ControllerName::TwoLayer,
        ControllerName::Baseline,
        ControllerName::BaselineMatched,
    ];
    let settings = RminSettings {
        thrust: 25.0,
        epsilon: RminEpsilon::PaperRule,
        tolerance: 1e-3,
        max_radius: 10.0,
    };
    let points = rmin_sweep(&base, &masses, &controllers, &settings);
    let fig = "Sec. VI, Fig. 5";
    for c in ["two-layer", "baseline", "baseline-matched"] {
        let line: Vec<&RminPoint> = points.iter().filter(|p| p.controller == c).collect();
        let found: Vec<(Real, Real)> = line
            .iter()
            .filter_map(|p| p.r_min.map(|r| (p.mass, r)))
            .collect();
        let missing = line.len() - found.len();
        // R_min grows as μ shrinks: non-decreasing in the mass (to the bisection's
        // tolerance).
        let grows = missing == 0 && found.windows(2).all(|w| w[1].1 >= w[0].1 - 2e-3);
        let range = match (found.first(), found.last()) {
            (Some(a), Some(b)) => format!(
                "{} at m = {} kg … {} at m = {} kg",
                m(a.1),
                num(a.0, 2),
                m(b.1),
                num(b.0, 2)
            ),
            _ => "none found".into(),
        };
        rows.push(Row {
            figure: fig,
            quantity: format!("R_min grows as μ shrinks, {c}"),
            paper: "yes".into(),
            tether: if missing > 0 {
                format!("{range}; no collision-free R ≤ 10 m at {missing} masses")
            } else {
                range
            },
            agrees: grows,
            tolerance: "R_min non-decreasing in m (±2 mm), found at every mass".into(),
            note: if c == "baseline" && !grows {
                "with the printed gains the baseline collides at every R up to 10 m for \
                 the heavier vehicles"
                    .into()
            } else {
                String::new()
            },
        });
    }
    let two: Vec<&RminPoint> = points
        .iter()
        .filter(|p| p.controller == "two-layer")
        .collect();
    let below = two
        .iter()
        .all(|p| matches!((p.r_min, p.prop3_line), (Some(r), Some(l)) if r < l));
    rows.push(Row {
        figure: fig,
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
    });
    write_svg(
        &out.join("fig5-rmin.svg"),
        "Fig. 5: minimum collision-free sensing radius (Sec. VI swap, ε by the paper's rule)",
        "acceleration bound μ (m/s²)",
        "R (m)",
        &crate::plot::rmin_lines(&points),
        YScale::Linear,
    )?;
    Ok(())
}

/// Table 1 #1 (four corners) and #2 (concentric circles).
fn table1(out: &Path, rows: &mut Vec<Row>) -> Result<()> {
    let r = 0.1;
    let corners = run_case(FOUR_CORNERS, "four-corners.toml", |_| {})?;
    let fig = "Table 1 #1, Figs. 6-9";
    rows.push(no_collision_row(
        fig,
        "no collision (least distance > r = 0.1 m)".into(),
        &corners.report,
        r,
        String::new(),
    ));
    // v̄ of the tracker (8) at the table's gains, as the run checked it.
    let vbar = corners
        .report
        .worst_speed
        .map_or("?".to_owned(), |w| num(w.bound, 3));
    let meet = corners.distances.first_within(1.1);
    rows.push(Row {
        figure: fig,
        quantity: "vehicles meet near the centre (within R = 1.1 m)".into(),
        paper: "t ≈ 4 s".into(),
        tether: meet.map_or("never".into(), s),
        agrees: meet.is_some_and(|t| (t - 4.0).abs() <= 1.0),
        tolerance: "±1 s".into(),
        note: format!("the vehicles fly at v̄ = {vbar} m/s (α = 11.2, μ = 5), not ρ = 0.5 m/s"),
    });
    let (arrived, text) = arrivals(&corners.report);
    rows.push(Row {
        figure: fig,
        quantity: "every vehicle reaches its corner".into(),
        paper: "yes (conflict resolved by t ≈ 6 s)".into(),
        tether: text,
        agrees: arrived,
        tolerance: "every vehicle arrives".into(),
        note: format!("Tether's vehicles are slower (v̄ = {vbar} m/s at α = 11.2, μ = 5)"),
    });
    let track = corners.report.worst_tracking.map_or(Real::NAN, |w| w.value);
    rows.push(Row {
        figure: fig,
        quantity: "‖q − p‖ stays within ε = 0.2 m (Fig. 8)".into(),
        paper: "yes".into(),
        tether: format!("max {}", m(track)),
        agrees: track < 0.2,
        tolerance: "max ‖q − p‖ < 0.2 m".into(),
        note: format!(
            "the paper's ε was measured on its quadrotors; in the model, ρ = 0.5 m/s is \
             above v̄ = {vbar} m/s, so vehicles cannot keep up with their virtual agents"
        ),
    });
    let speed = corners.report.worst_speed.map_or(Real::NAN, |w| w.value);
    let input = corners.report.worst_input.map_or(Real::NAN, |w| w.value);
    rows.push(Row {
        figure: fig,
        quantity: "speed within v̄ = 1 m/s, acceleration within μ = 5 m/s² (Fig. 9)".into(),
        paper: "yes".into(),
        tether: format!(
            "max ‖q̇‖ = {} m/s, max ‖u‖ = {} m/s²",
            num(speed, 4),
            num(input, 4)
        ),
        agrees: speed <= 1.0 && input <= 5.0,
        tolerance: "max ‖q̇‖ ≤ 1, max ‖u‖ ≤ 5".into(),
        note: String::new(),
    });

    let circles = run_case(CONCENTRIC, "concentric-circles.toml", |_| {})?;
    let free = run_case(CONCENTRIC, "concentric-circles.toml", |s| {
        s.file.pause_clocks = false;
    })?;
    let fig = "Table 1 #2, Figs. 10-11";
    rows.push(no_collision_row(
        fig,
        "no collision, Assumption IV.2 on".into(),
        &circles.report,
        r,
        String::new(),
    ));
    rows.push(Row {
        figure: fig,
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
    rows.push(no_collision_row(
        fig,
        "no collision, Assumption IV.2 off".into(),
        &free.report,
        r,
        format!(
            "without IV.2 the guarantee does not apply; v̄ = {vbar} m/s is below the \
             circles' 0.335 m/s"
        ),
    ));
    for (case, name, title) in [
        (
            &corners,
            "table1-1-distance.svg",
            "Table 1 #1 (four corners): least distance over time",
        ),
        (
            &circles,
            "table1-2-distance.svg",
            "Table 1 #2 (concentric circles, IV.2 on): least distance over time",
        ),
    ] {
        let span = case.distances.vehicle.last().map_or(1.0, |p| p.0);
        write_svg(
            &out.join(name),
            title,
            "t (s)",
            "least distance (m)",
            &[
                Line {
                    label: "vehicles, min ‖q_i − q_j‖".into(),
                    points: case.distances.vehicle.clone(),
                    dashed: false,
                },
                Line {
                    label: "virtual agents, min ‖p_i − p_j‖".into(),
                    points: case.distances.virtual_agents.clone(),
                    dashed: false,
                },
                Line {
                    label: "r = 0.1 m".into(),
                    points: vec![(0.0, r), (span, r)],
                    dashed: true,
                },
            ],
            YScale::Linear,
        )?;
    }
    Ok(())
}

fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "# The paper reproduced by Tether\n\n\
         Every value on the right comes from a run of a shipped scenario; a row agrees only \
         within its stated tolerance.\n\n\
         | where | quantity | paper | Tether | agrees | tolerance | note |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.figure,
            r.quantity,
            r.paper,
            r.tether,
            if r.agrees { "yes" } else { "**no**" },
            r.tolerance,
            r.note
        ));
    }
    out
}

/// Runs `tether reproduce`.
pub fn run(a: ReproduceArgs) -> Result<Outcome> {
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create `{}`", a.out.display()))?;
    let mut rows = Vec::new();
    sec_vi(&a.out, &mut rows)?;
    fig5(&a.out, &mut rows)?;
    table1(&a.out, &mut rows)?;
    let json = serde_json::to_string_pretty(&rows)?;
    for (name, text) in [
        ("paper-vs-tether.json", format!("{json}\n")),
        ("paper-vs-tether.md", markdown(&rows)),
    ] {
        let path = a.out.join(name);
        std::fs::write(&path, text)
            .with_context(|| format!("cannot write `{}`", path.display()))?;
    }
    if a.json {
        println!("{json}");
    } else {
        let mut t = Table::with_header(&["where", "quantity", "paper", "Tether", "agrees"]);
        for r in &rows {
            t.row(&[
                r.figure.to_owned(),
                r.quantity.clone(),
                r.paper.clone(),
                r.tether.clone(),
                if r.agrees { "yes" } else { "NO" }.to_owned(),
            ]);
        }
        print!("{}", t.render());
        println!(
            "written: {} (with tolerances and notes), paper-vs-tether.json, fig4-distance.svg, \
             fig5-rmin.svg, table1-1-distance.svg, table1-2-distance.svg",
            a.out.join("paper-vs-tether.md").display()
        );
    }
    let differ = rows.iter().filter(|r| !r.agrees).count();
    if differ == 0 {
        if !a.json {
            println!("result: every reported figure agrees");
        }
        Ok(Outcome::Certified)
    } else {
        if !a.json {
            println!(
                "result: {differ} of {} reported figures differ (see the notes)",
                rows.len()
            );
        }
        Ok(Outcome::NotCertified)
    }
}
