//! The reproduction as a report of the same kind as a certification's:
//! `report.md` and a self-contained `report.html` (inline SVG), beside the
//! comparison's own files.

use tether_design::significant;
use tether_sim::RminPoint;

use super::Reproduction;
use crate::Real;
use crate::certify::page::Block;
use crate::certify::plot::{Chart, Series, svg};
use crate::certify::{html, markdown};

/// One plot of a reproduction: the file `tether reproduce` writes it to, the SVG
/// (`None` when nothing in it is finite) and its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The file name, in the output directory.
    pub file: &'static str,
    /// The SVG document.
    pub svg: Option<String>,
    /// The caption the reports print under it.
    pub caption: String,
}

fn distance_series(label: &str, points: &[(Real, Real)]) -> Series {
    Series::line(label, points.to_vec())
}

/// The lines of Fig. 5 from R_min points: one per controller (markers on its
/// simulated R_min), and Prop. 3's line r + 4ε*(μ), dashed.
fn rmin_series(points: &[RminPoint]) -> Vec<Series> {
    let mut controllers: Vec<&str> = Vec::new();
    for p in points {
        if !controllers.contains(&p.controller.as_str()) {
            controllers.push(&p.controller);
        }
    }
    let mut series: Vec<Series> = controllers
        .iter()
        .map(|c| Series {
            markers: true,
            ..Series::line(
                format!("{c}: simulated R_min"),
                points
                    .iter()
                    .filter(|p| p.controller == *c)
                    .filter_map(|p| p.r_min.map(|x| (p.accel_bound, x)))
                    .collect(),
            )
        })
        .collect();
    series.push(Series {
        dashed: true,
        ..Series::line(
            "Prop. 3: r + 4ε*(μ)",
            points
                .iter()
                .filter(|p| Some(&p.controller.as_str()) == controllers.first())
                .filter_map(|p| p.prop3_line.map(|x| (p.accel_bound, x)))
                .collect(),
        )
    });
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    series
}

/// The R_min plot of an R_min sweep (`tether sweep rmin --svg`, and Fig. 5):
/// R_min against μ per controller beside Prop. 3's line, log axis. `None` when no
/// point has a finite value.
pub fn rmin_svg(title: &str, points: &[RminPoint]) -> Option<String> {
    svg(&Chart {
        title,
        x_label: "acceleration bound μ (m/s²)",
        y_label: "R (m), log scale",
        log_y: true,
        series: rmin_series(points),
    })
}

/// The plots of a reproduction, in the order the report shows them: Fig. 4(b),
/// Fig. 5 and Table 1's two distance plots.
pub fn reproduction_figures(r: &Reproduction) -> Vec<Figure> {
    let f4 = &r.fig4;
    let span = f4.two_layer.vehicle.last().map_or(30.0, |p| p.0);
    let r_line = |r: Real, span: Real| Series::bound(format!("r = {r} m"), r, 0.0, span);
    let mut figures = vec![
        Figure {
            file: "fig4-distance.svg",
            svg: svg(&Chart {
                title: "Fig. 4(b): distance between the two vehicles (m = 2 kg, R = 0.35 m)",
                x_label: "t (s)",
                y_label: "‖q₁ − q₂‖ (m), log scale",
                log_y: true,
                series: vec![
                    distance_series("two-layer (proposed)", &f4.two_layer.vehicle),
                    distance_series("baseline, k_p = 100, k_v = 60", &f4.baseline.vehicle),
                    distance_series("baseline, speed-matched", &f4.matched.vehicle),
                    r_line(f4.safety_radius, span),
                ],
            }),
            caption: "Fig. 4(b): the distance between the two vehicles under each controller, \
                      log axis."
                .to_owned(),
        },
        Figure {
            file: "fig5-rmin.svg",
            svg: rmin_svg(
                "Fig. 5: minimum collision-free sensing radius (ε by the paper's rule)",
                &r.fig5,
            ),
            caption: "Fig. 5: the least collision-free R against μ for each controller, beside \
                      Prop. 3's line."
                .to_owned(),
        },
    ];
    for (case, file, title) in [
        (
            &r.table1.corners,
            "table1-1-distance.svg",
            "Table 1 #1 (four corners): least distance over time",
        ),
        (
            &r.table1.circles,
            "table1-2-distance.svg",
            "Table 1 #2 (concentric circles, IV.2 on): least distance over time",
        ),
    ] {
        let span = case.vehicle.last().map_or(1.0, |p| p.0);
        figures.push(Figure {
            file,
            svg: svg(&Chart {
                title,
                x_label: "t (s)",
                y_label: "least distance (m)",
                log_y: false,
                series: vec![
                    distance_series("vehicles, min ‖q_i − q_j‖", &case.vehicle),
                    distance_series("virtual agents, min ‖p_i − p_j‖", &case.virtual_agents),
                    r_line(r.table1.safety_radius, span),
                ],
            }),
            caption: format!("{title}."),
        });
    }
    figures
}

/// The report's blocks.
fn blocks(r: &Reproduction) -> Vec<Block> {
    let differ = r.disagreements();
    let mut out =
        vec![
        Block::Heading(1, "The paper reproduced by Tether".into()),
        Block::Verdict(
            differ == 0,
            if differ == 0 {
                "every reported figure agrees".to_owned()
            } else {
                format!(
                    "{differ} of {} reported figures differ (see the notes)",
                    r.comparisons.len()
                )
            },
        ),
        Block::Paragraph(
            "Every value on the right comes from a run of a shipped scenario; a row agrees only \
             within its stated tolerance."
                .into(),
        ),
        Block::Table(
            ["where", "quantity", "paper", "Tether", "agrees", "tolerance", "note"]
                .map(String::from)
                .to_vec(),
            r.comparisons
                .iter()
                .map(|c| {
                    vec![
                        c.figure.to_owned(),
                        c.quantity.clone(),
                        c.paper.clone(),
                        c.tether.clone(),
                        if c.agrees { "yes" } else { "**no**" }.to_owned(),
                        c.tolerance.clone(),
                        c.note.clone(),
                    ]
                })
                .collect(),
        ),
        Block::Heading(2, "Plots".into()),
    ];
    for figure in reproduction_figures(r) {
        if let Some(svg) = figure.svg {
            out.push(Block::Figure(svg, figure.caption));
        }
    }
    let unfound: Vec<String> = r
        .fig5
        .iter()
        .filter(|p| p.r_min.is_none())
        .map(|p| format!("m = {} kg, {}", significant(p.mass, 3), p.controller))
        .collect();
    if !unfound.is_empty() {
        out.push(Block::Paragraph(format!(
            "No collision-free R up to the search's hard cap at: {}.",
            unfound.join("; ")
        )));
    }
    out
}

/// `report.md` and `report.html` of a reproduction.
pub fn reproduction_report(r: &Reproduction) -> (String, String) {
    let b = blocks(r);
    (
        markdown::render(&b),
        html::render("Tether: the paper reproduced", &b),
    )
}
