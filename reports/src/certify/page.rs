//! The report's content as blocks (headings, paragraphs, tables, code, figures),
//! made once from a [`Certification`] and rendered twice: Markdown
//! ([`super::markdown`]) and HTML ([`super::html`]). Bounds print rounded up,
//! margins rounded down, inputs exactly, measurements to the nearest.

use tether_design::{Rounding, directed};

use super::cells::{down, exact, near, opt, up};
use super::derive::{Certification, Plots, RadiusLines};
use super::evidence::Trace;
use super::model::{CertificateReport, Decision, FixKind, TeamDesign, WorstMargin};
use super::plot::{Chart, Series, svg};
use crate::Real;

/// One block of the report.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A heading of level 1 to 3.
    Heading(u8, String),
    /// A paragraph (inline `code` in backticks, **bold** in double stars).
    Paragraph(String),
    /// A list.
    List(Vec<String>),
    /// A table: header and rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// Preformatted text, with its language for Markdown.
    Code(&'static str, String),
    /// A figure: an inline SVG and its caption (HTML only; Markdown names it).
    Figure(String, String),
    /// The verdict, as a banner.
    Verdict(bool, String),
    /// A list of links: (relative address, the link's text, what follows it).
    Links(Vec<(String, String, String)>),
}

/// One cell of the design table: a class's value as text.
type ClassCell = Box<dyn Fn(&super::model::ClassDesign) -> String>;

fn design_blocks(r: &CertificateReport, out: &mut Vec<Block>) {
    out.push(Block::Heading(2, "2. The design".into()));
    out.push(Block::Paragraph(
        "Per class: the gains, the saturation levels of (8), condition (9), every certified \
         bound on ‖q − p‖ beside the reversal limit ω²/(μ − Δ) that no tracker with ‖u‖ ≤ μ \
         beats, and how far Prop. 3's ε is from the least Prop. 3 allows. Δ_d is the \
         disturbance the gains and levels are designed for: Δ for continuous control, at \
         least Δ plus the hold's excess δ_h when (8) is computed and held at a control rate \
         (the held loop is then the continuous one with a disturbance below Δ_d)."
            .into(),
    ));
    let classes = &r.design.classes;
    let mut header = vec!["quantity".to_owned(), "unit".to_owned()];
    header.extend(classes.iter().map(|c| format!("`{}`", c.name)));
    let rows: Vec<(&str, &str, ClassCell)> = vec![
        ("vehicles", "", Box::new(|c| c.count.to_string())),
        (
            "μ, acceleration bound",
            "m/s²",
            Box::new(|c| exact(c.accel_bound)),
        ),
        (
            "Δ, disturbance bound",
            "m/s²",
            Box::new(|c| exact(c.disturbance_bound)),
        ),
        (
            "v^d, desired speed bound",
            "m/s",
            Box::new(|c| exact(c.desired_speed_bound)),
        ),
        (
            "ρ, planner speed",
            "m/s",
            Box::new(|c| exact(c.planner_speed)),
        ),
        (
            "Δ_d, the disturbance (8) is designed for",
            "m/s²",
            Box::new(|c| exact(c.design_disturbance)),
        ),
        ("gains", "", Box::new(|c| c.gains_from.clone())),
        (
            "α, derivative gain",
            "1/s",
            Box::new(|c| opt(c.alpha, exact)),
        ),
        (
            "β, proportional gain",
            "1/s²",
            Box::new(|c| opt(c.beta, exact)),
        ),
        ("λ, proof window", "", Box::new(|c| opt(c.lambda, exact))),
        (
            "v̄ = (μ+Δ_d)/(2α)",
            "m/s",
            Box::new(|c| opt(c.speed_bound, near)),
        ),
        (
            "ε̄ = (μ−Δ_d)/(2β)",
            "m",
            Box::new(|c| opt(c.error_saturation, near)),
        ),
        ("ψ, left side of (9)", "m/s²", Box::new(|c| opt(c.psi, up))),
        (
            "(9) margin (μ−Δ_d)/2 − ψ",
            "m/s²",
            Box::new(|c| opt(c.margin_9, down)),
        ),
        (
            "ε, Prop. 3 (10)",
            "m",
            Box::new(|c| opt(c.epsilon_prop3, up)),
        ),
        (
            "ε_pp, peak certificate (continuous loop at Δ_d)",
            "m",
            Box::new(|c| opt(c.epsilon_peak, up)),
        ),
        (
            "ε_pp, the held loop's peak certificate",
            "m",
            Box::new(|c| opt(c.epsilon_peak_held, up)),
        ),
        (
            "ω²/(μ−Δ), reversal limit",
            "m",
            Box::new(|c| near(c.reversal_limit)),
        ),
        (
            "certified ε (the least that holds for the loop that runs)",
            "m",
            Box::new(|c| opt(c.epsilon, up)),
        ),
        (
            "ε from",
            "",
            Box::new(|c| c.epsilon_from.clone().unwrap_or("—".into())),
        ),
        (
            "optimality gap of Prop. 3's ε",
            "",
            Box::new(|c| {
                opt(c.optimality_gap, |g| {
                    format!("{} %", directed(100.0 * g, 2, Rounding::Up))
                })
            }),
        ),
    ];
    out.push(Block::Table(
        header,
        rows.iter()
            .map(|(q, u, f)| {
                let mut row = vec![(*q).to_owned(), (*u).to_owned()];
                row.extend(classes.iter().map(f));
                row
            })
            .collect(),
    ));
    out.push(team_table(&r.design.team));
}

/// The team's radii, rate and spacing, one row each.
fn team_table(t: &TeamDesign) -> Block {
    Block::Table(
        vec!["team".into(), "value".into()],
        vec![
            vec![
                "r, safety radius".into(),
                format!("{} m", exact(t.safety_radius)),
            ],
            vec![
                "R, sensing radius (given)".into(),
                t.sensing_radius
                    .map_or("not given".into(), |x| format!("{} m", exact(x))),
            ],
            vec![
                "control".into(),
                t.control_rate.map_or("continuous time".into(), |f| {
                    format!("held at {} Hz (h = {} s)", exact(f), exact(f.recip()))
                }),
            ],
            vec![
                "vehicles, dimension, variant".into(),
                format!("{}, n = {}, {}", t.vehicles, t.dimension, t.variant),
            ],
            vec![
                "ε of the team (largest certified)".into(),
                t.epsilon.map_or("—".into(), |x| format!("{} m", up(x))),
            ],
            vec![
                "radii set by".into(),
                t.radii_set_by.clone().unwrap_or("—".into()),
            ],
            vec![
                "r_p, virtual safety radius".into(),
                t.virtual_safety_radius
                    .map_or("—".into(), |x| format!("{} m", up(x))),
            ],
            vec![
                "least R (R must exceed)".into(),
                t.least_sensing_radius
                    .map_or("—".into(), |x| format!("{} m", up(x))),
            ],
            vec![
                "R_p, virtual sensing radius".into(),
                t.virtual_sensing_radius.map_or("—".into(), |x| {
                    format!("{} m", directed(x, 7, Rounding::Down))
                }),
            ],
            vec![
                "R margin".into(),
                t.sensing_margin
                    .map_or("—".into(), |x| format!("{} m", down(x))),
            ],
            vec![
                "neighbours acting on a virtual agent (Remark 3)".into(),
                t.neighbour_bound
                    .map_or("—".into(), |x| format!("at most {}", up(x))),
            ],
            vec![
                "initial spacing at least".into(),
                t.initial_spacing
                    .map_or("—".into(), |x| format!("{} m", up(x))),
            ],
        ],
    )
}

fn obligation_blocks(r: &CertificateReport, out: &mut Vec<Block>) {
    out.push(Block::Heading(2, "3. Proof obligations".into()));
    out.push(Block::Paragraph(
        "Each decided by interval branch-and-bound with outward rounding: certified (with its \
         least margin), violated (with a witness) or inconclusive. A certificate of ε that \
         fails while another holds is not needed (marked so)."
            .into(),
    ));
    let rows = r
        .obligations
        .iter()
        .map(|o| {
            let verdict = match (o.decision, o.needed) {
                (Decision::Certified, _) => "certified".to_owned(),
                (d, true) => format!("**{}**", d.word()),
                (d, false) => format!("{} (not needed)", d.word()),
            };
            let result = match o.decision {
                Decision::Certified => match (o.value, o.margin) {
                    (Some(v), Some(m)) if m > 0.0 => format!("≤ {}, margin {}", up(v), down(m)),
                    (Some(v), _) => format!("≤ {}", up(v)),
                    (None, Some(m)) if m > 0.0 => format!("margin {}", down(m)),
                    _ => "holds".into(),
                },
                _ => {
                    let mut s = o.reason.clone().unwrap_or_default();
                    if let Some(w) = &o.witness {
                        s.push_str(&format!(" (witness: {w})"));
                    }
                    s
                }
            };
            vec![
                o.scope.clone(),
                format!("`{}`", o.name),
                o.reference.clone(),
                verdict,
                result,
            ]
        })
        .collect();
    out.push(Block::Table(
        ["scope", "obligation", "ref", "verdict", "result"]
            .map(String::from)
            .to_vec(),
        rows,
    ));
    out.push(Block::Heading(3, "Assumed, not checked".into()));
    out.push(Block::List(
        r.assumptions
            .iter()
            .map(|a| {
                format!(
                    "`{}` ({}): {}; {}",
                    a.id,
                    match a.status {
                        super::model::AssumptionStatus::Assumed => "assumed",
                        super::model::AssumptionStatus::Enforced => "enforced in simulation",
                    },
                    a.statement,
                    a.how
                )
            })
            .collect(),
    ));
}

fn worst_rows(worst: &[WorstMargin], case_word: bool) -> Vec<Vec<String>> {
    worst
        .iter()
        .map(|w| {
            let mut row = vec![
                w.quantity.clone(),
                near(w.value),
                near(w.limit),
                near(w.margin),
            ];
            if case_word {
                row.push(w.case.to_string());
            }
            row
        })
        .collect()
}

fn trace_figures(title: &str, trace: &Trace, plots: &Plots, out: &mut Vec<Block>) {
    let t = &trace.time;
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let zip = |y: &[Real]| t.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>();
    let mut figure = |chart: Chart, caption: String| {
        if let Some(s) = svg(&chart) {
            out.push(Block::Figure(s, caption));
        }
    };
    figure(
        Chart {
            title: &format!("{title}: least distance between vehicles"),
            x_label: "t (s)",
            y_label: "min ‖q_i − q_j‖ (m), log scale",
            log_y: true,
            series: vec![
                Series::line("least distance", zip(&trace.least_distance)),
                Series::bound(
                    format!("r = {} m", exact(plots.safety_radius)),
                    plots.safety_radius,
                    t0,
                    t1,
                ),
            ],
        },
        format!("{title}: the least distance between two vehicles over time (log axis), with r."),
    );
    let mut series = vec![Series::line("max ‖q − p‖", zip(&trace.tracking_error))];
    for b in &plots.bounds {
        if let Some(e) = b.prop3 {
            series.push(Series::bound(format!("ε Prop. 3, {}", b.name), e, t0, t1));
        }
        if let Some(e) = b.peak {
            series.push(Series::bound(format!("ε_pp peak, {}", b.name), e, t0, t1));
        }
    }
    figure(
        Chart {
            title: &format!("{title}: tracking error"),
            x_label: "t (s)",
            y_label: "‖q − p‖ (m)",
            log_y: false,
            series,
        },
        format!(
            "{title}: the largest tracking error ‖q − p‖ over the vehicles, against each certified ε."
        ),
    );
    let mut series = vec![Series::line("max ‖q̇‖", zip(&trace.speed))];
    for b in &plots.bounds {
        if let Some(v) = b.speed_bound {
            series.push(Series::bound(format!("v̄, {}", b.name), v, t0, t1));
        }
    }
    figure(
        Chart {
            title: &format!("{title}: speed"),
            x_label: "t (s)",
            y_label: "‖q̇‖ (m/s)",
            log_y: false,
            series,
        },
        format!("{title}: the largest speed over the vehicles, against v̄ (Prop. 1)."),
    );
    let mut series = vec![Series::line("max ‖u‖", zip(&trace.input))];
    for b in &plots.bounds {
        series.push(Series::bound(
            format!("μ, {}", b.name),
            b.accel_bound,
            t0,
            t1,
        ));
    }
    figure(
        Chart {
            title: &format!("{title}: input"),
            x_label: "t (s)",
            y_label: "‖u‖ (m/s²)",
            log_y: false,
            series,
        },
        format!("{title}: the largest input over the vehicles, against μ."),
    );
    let series = trace
        .paths
        .iter()
        .enumerate()
        .map(|(k, p)| Series::line(format!("vehicle {k}"), p.clone()))
        .collect();
    figure(
        Chart {
            title: &format!("{title}: trajectories"),
            x_label: "x (m)",
            y_label: "y (m)",
            log_y: false,
            series,
        },
        format!("{title}: the vehicles' paths in the x–y plane."),
    );
}

/// The report's blocks.
pub fn blocks(c: &Certification) -> Vec<Block> {
    let r = &c.report;
    let mut out = vec![
        Block::Heading(1, format!("Certification report: `{}`", r.inputs.team.path)),
        Block::Verdict(r.verdict.certified, r.verdict.summary.clone()),
    ];
    input_blocks(r, &mut out);
    design_blocks(r, &mut out);
    obligation_blocks(r, &mut out);
    evidence_blocks(c, &mut out);
    radius_figure(&c.plots.radius_lines, &mut out);
    verdict_blocks(r, &mut out);
    out.push(Block::Paragraph(
        "Re-derive every claim from the recorded inputs: `tether certify --check \
         certificate.json`."
            .into(),
    ));
    out
}

/// Section 1: the input files with their hashes, the seed and the team file.
fn input_blocks(r: &CertificateReport, out: &mut Vec<Block>) {
    // 1. Inputs.
    out.push(Block::Heading(2, "1. Inputs".into()));
    let mut files = vec![vec![
        "team".to_owned(),
        format!("`{}`", r.inputs.team.path),
        format!("`{}`", r.inputs.team.sha256),
    ]];
    for s in &r.inputs.scenarios {
        files.push(vec![
            "scenario".into(),
            format!("`{}`", s.path),
            format!("`{}`", s.sha256),
        ]);
    }
    out.push(Block::Table(
        ["input", "file", "SHA-256"].map(String::from).to_vec(),
        files,
    ));
    out.push(Block::List(vec![
        format!(
            "seed {}: {} Monte Carlo cases, {} property-search cases",
            r.inputs.seed, r.inputs.cases, r.inputs.property_cases
        ),
        format!("inputs hash (SHA-256): `{}`", r.inputs.hash),
        format!("Tether {}, commit `{}`", r.tether.version, r.tether.commit),
        format!("date: {}", r.date),
    ]));
    out.push(Block::Code("toml", r.inputs.team.text.clone()));
}

/// Section 4: the campaign's and the property search's evidence, each scenario's,
/// their plots and the Rerun traces.
fn evidence_blocks(c: &Certification, out: &mut Vec<Block>) {
    let r = &c.report;
    // 4. Evidence.
    out.push(Block::Heading(2, "4. Evidence".into()));
    for (campaign, note) in [
        (&r.evidence.campaign, &r.evidence.campaign_note),
        (&r.evidence.property, &r.evidence.property_note),
    ] {
        match campaign {
            Some(e) => {
                out.push(Block::Paragraph(format!(
                    "Campaign ({}): {}. {}.",
                    e.kind, e.description, note
                )));
                out.push(Block::Table(
                    [
                        "cases",
                        "ran",
                        "passed",
                        "violations",
                        "collisions",
                        "refused",
                        "errors",
                        "unfinished (liveness)",
                    ]
                    .map(String::from)
                    .to_vec(),
                    vec![
                        [
                            e.cases,
                            e.ran,
                            e.passed,
                            e.violations,
                            e.collisions,
                            e.refused,
                            e.errors,
                            e.unfinished,
                        ]
                        .map(|x| x.to_string())
                        .to_vec(),
                    ],
                ));
                out.push(Block::Table(
                    ["worst over the cases", "value", "limit", "margin", "case"]
                        .map(String::from)
                        .to_vec(),
                    worst_rows(&e.worst, true),
                ));
                if !e.first_violations.is_empty() {
                    out.push(Block::List(e.first_violations.clone()));
                }
            }
            None => out.push(Block::Paragraph(note.clone())),
        }
    }
    if let Some((case, trace)) = &c.plots.campaign_worst {
        trace_figures(
            &format!("Campaign case {case} (least distance)"),
            trace,
            &c.plots,
            out,
        );
    }
    for (s, (name, trace)) in r.evidence.scenarios.iter().zip(&c.plots.scenarios) {
        out.push(Block::Heading(
            3,
            format!("Scenario `{}` (`{}`)", s.name, s.path),
        ));
        out.push(Block::Paragraph(format!(
            "{}; the guarantee's hypotheses {}; {} violation(s).",
            if s.passed { "passed" } else { "did not pass" },
            if s.guaranteed {
                "hold"
            } else {
                "do not all hold"
            },
            s.violations
        )));
        out.push(Block::Table(
            ["worst over the run", "value", "limit", "margin"]
                .map(String::from)
                .to_vec(),
            worst_rows(&s.worst, false),
        ));
        if !s.first_violations.is_empty() {
            out.push(Block::List(s.first_violations.clone()));
        }
        trace_figures(&format!("Scenario {name}"), trace, &c.plots, out);
    }
    if !r.traces.is_empty() {
        out.push(Block::Heading(3, "Rerun traces".into()));
        out.push(Block::Paragraph(
            "Each worst case recorded again for Rerun, exactly as it ran (open one with \
             `rerun traces/FILE.rrd`):"
                .into(),
        ));
        out.push(Block::Links(
            r.traces
                .iter()
                .map(|t| {
                    (
                        format!("traces/{}", t.file),
                        t.file.clone(),
                        format!(
                            ": {}, {} samples to t = {} s",
                            t.run, t.samples, t.last_time
                        ),
                    )
                })
                .collect(),
        ));
    }
}

/// The least certified R against μ under each certificate, with the team's point.
fn radius_figure(lines: &RadiusLines, out: &mut Vec<Block>) {
    let mut series = vec![
        Series {
            markers: true,
            ..Series::line("Prop. 3: r + k·ε*(μ)", lines.prop3.clone())
        },
        Series {
            markers: true,
            ..Series::line("peak: r + k·ε_pp*(μ)", lines.peak.clone())
        },
    ];
    if let Some(p) = lines.team {
        series.push(Series {
            markers: true,
            ..Series::line("the team's (μ, R)", vec![p])
        });
    }
    if let Some(s) = svg(&Chart {
        title: &format!("Least certified R against μ, class {}", lines.class),
        x_label: "acceleration bound μ (m/s²)",
        y_label: "least sensing radius R (m)",
        log_y: true,
        series,
    }) {
        out.push(Block::Figure(
            s,
            format!(
                "The least sensing radius each certificate proves at its optimal gains, against μ \
                 (class {}; the other parameters as given), and the team's R.",
                lines.class
            ),
        ));
    }
}

/// Section 5: the verdict, its reasons and the fixes.
fn verdict_blocks(r: &CertificateReport, out: &mut Vec<Block>) {
    // 5. Verdict and fixes.
    out.push(Block::Heading(2, "5. Verdict".into()));
    out.push(Block::Verdict(
        r.verdict.certified,
        r.verdict.summary.clone(),
    ));
    if !r.verdict.reasons.is_empty() {
        out.push(Block::List(r.verdict.reasons.clone()));
    }
    if !r.fixes.is_empty() {
        out.push(Block::Heading(
            3,
            "What would fix it (inverse design)".into(),
        ));
        if let Some(f) = r.inputs.control_rate {
            out.push(Block::Paragraph(format!(
                "Each fix is searched for by the design crate's inverse design for \
                 continuous-time control, then applied to the team and certified again, as the \
                 verdict above, for (8) held at {} Hz: a value is listed only where that \
                 certifies it, and the note says why a fixed team still fails.",
                exact(f)
            )));
        }
        out.push(Block::Table(
            [
                "fix",
                "certificate",
                "class",
                "value",
                "α (1/s)",
                "β (1/s²)",
                "ε (m)",
                "note",
            ]
            .map(String::from)
            .to_vec(),
            r.fixes
                .iter()
                .map(|f| {
                    let value = match (f.value, f.kind) {
                        (None, _) => "none".to_owned(),
                        (Some(v), FixKind::LargestPlannerSpeed) => {
                            format!("{} {}", directed(v, 6, Rounding::Down), f.unit)
                        }
                        (Some(v), _) => format!("{} {}", up(v), f.unit),
                    };
                    vec![
                        match f.kind {
                            FixKind::LeastSensingRadius => "least R",
                            FixKind::LargestPlannerSpeed => "largest ρ",
                            FixKind::LeastAccelBound => "least μ",
                        }
                        .to_owned(),
                        f.certificate.clone(),
                        f.class.clone().unwrap_or("team".into()),
                        value,
                        opt(f.alpha, exact),
                        opt(f.beta, exact),
                        opt(f.epsilon, up),
                        f.note.clone(),
                    ]
                })
                .collect(),
        ));
    }
}
