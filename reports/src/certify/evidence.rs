//! The evidence of a certification: a Monte Carlo campaign of the team (through
//! the sim crate's campaign runner, one run per case, in parallel, each from its
//! own seed) and any given scenario files, each run once; the worst margins with
//! the case that gave each, and the worst case's time series for the plots.
//!
//! The campaign's summary is a [`CampaignEvidence`]: any other campaign (the
//! property-test campaign of `tether verify`) reports through the same type.

use std::path::Path;

use rayon::prelude::*;
use tether_sim::campaign::{Campaign, CampaignFile, RunRow, Status, run_one};
use tether_sim::{Agent, DesignCache, Hypotheses, Observer, RunReport, Scenario, Vector};

use super::model::{CampaignEvidence, ScenarioEvidence, WorstMargin};
use crate::Real;
use crate::error::ReportError;

/// Receives the campaign's progress (from any thread).
pub trait Progress: Sync {
    /// A step with no count, as it starts (`proofs`: the design and every
    /// obligation).
    fn stage(&self, what: &str) {
        let _ = what;
    }
    /// Before the first case of `what` (`campaign`, `property search`): how many
    /// there are.
    fn begin(&self, what: &str, cases: u64) {
        let _ = (what, cases);
    }
    /// After each case.
    fn advance(&self) {}
    /// After the last.
    fn finish(&self) {}
}

/// Progress nobody watches.
pub struct Silent;

impl Progress for Silent {}

/// How many samples a trace keeps at most (one every few control periods).
const TRACE_SAMPLES: u64 = 1500;

/// The series of one run, sampled every few control periods: what the report plots.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    every: u64,
    ticks: u64,
    /// t, s.
    pub time: Vec<Real>,
    /// min ‖q_i − q_j‖ over the pairs, m.
    pub least_distance: Vec<Real>,
    /// max ‖q − p‖ over the vehicles, m.
    pub tracking_error: Vec<Real>,
    /// max ‖q̇‖ over the vehicles, m/s.
    pub speed: Vec<Real>,
    /// max ‖u‖ over the vehicles (held over the period just ended), m/s².
    pub input: Vec<Real>,
    /// Per vehicle, its (x, y) positions, m.
    pub paths: Vec<Vec<(Real, Real)>>,
}

impl Trace {
    /// A recorder for a run of `steps` control periods.
    pub fn new(steps: u64) -> Self {
        Self {
            every: steps.div_ceil(TRACE_SAMPLES).max(1),
            ..Self::default()
        }
    }

    fn record<const D: usize>(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        let mut least = Real::INFINITY;
        for (i, a) in agents.iter().enumerate() {
            for b in &agents[i + 1..] {
                least = least.min((a.position - b.position).norm());
            }
        }
        let most = |f: &dyn Fn(usize) -> Real| (0..agents.len()).map(f).fold(0.0, Real::max);
        self.time.push(t);
        self.least_distance.push(least);
        self.tracking_error
            .push(most(&|k| agents[k].tracking_error()));
        self.speed.push(most(&|k| agents[k].velocity.norm()));
        self.input
            .push(most(&|k| inputs.get(k).map_or(0.0, |u| u.norm())));
        if self.paths.len() < agents.len() {
            self.paths.resize(agents.len(), Vec::new());
        }
        for (k, a) in agents.iter().enumerate() {
            let y = if D > 1 { a.position[1] } else { 0.0 };
            self.paths[k].push((a.position[0], y));
        }
    }
}

impl<const D: usize> Observer<D> for Trace {
    fn on_start(&mut self, t: Real, agents: &[Agent<D>]) {
        let zero = vec![Vector::<D>::zeros(); agents.len()];
        self.record(t, agents, &zero);
    }

    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.ticks += 1;
        if self.ticks.is_multiple_of(self.every) {
            self.record(t, agents, inputs);
        }
    }
}

/// The worst margins of a set of runs: `(case, least distance − r ...)`.
#[derive(Debug, Clone, Copy)]
struct Measured {
    case: u64,
    safety_radius: Real,
    least_distance: Option<Real>,
    tracking_ratio: Option<Real>,
    tracking_prop3_ratio: Option<Real>,
    tracking_peak_ratio: Option<Real>,
    speed_ratio: Option<Real>,
    input_ratio: Option<Real>,
}

fn worst_margins(runs: &[Measured]) -> Vec<WorstMargin> {
    let mut out = Vec::new();
    // The least distance: smaller is worse; its limit is r.
    if let Some((m, d)) = runs
        .iter()
        .filter_map(|m| m.least_distance.map(|d| (m, d)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.case.cmp(&b.0.case)))
    {
        out.push(WorstMargin {
            quantity: "min ‖q_i − q_j‖ (m), limit r".into(),
            value: d,
            limit: m.safety_radius,
            margin: d - m.safety_radius,
            case: m.case,
        });
    }
    // Ratios: larger is worse; the limit is 1.
    for (quantity, pick) in [
        (
            "max ‖q − p‖/ε",
            (|m: &Measured| m.tracking_ratio) as fn(&Measured) -> Option<Real>,
        ),
        ("max ‖q − p‖/ε of Prop. 3", |m: &Measured| {
            m.tracking_prop3_ratio
        }),
        (
            "max ‖q − p‖/ε_pp of the peak certificate",
            |m: &Measured| m.tracking_peak_ratio,
        ),
        ("max ‖q̇‖/v̄", |m: &Measured| m.speed_ratio),
        ("max ‖u‖/μ", |m: &Measured| m.input_ratio),
    ] {
        if let Some((m, v)) = runs
            .iter()
            .filter_map(|m| pick(m).map(|v| (m, v)))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.case.cmp(&a.0.case)))
        {
            out.push(WorstMargin {
                quantity: quantity.into(),
                value: v,
                limit: 1.0,
                margin: 1.0 - v,
                case: m.case,
            });
        }
    }
    out
}

fn measured_row(r: &RunRow) -> Measured {
    Measured {
        case: r.run,
        safety_radius: r.safety_radius.unwrap_or(0.0),
        least_distance: r.min_vehicle_distance,
        tracking_ratio: r.worst_tracking_ratio,
        tracking_prop3_ratio: r.worst_tracking_prop3_ratio,
        tracking_peak_ratio: r.worst_tracking_peak_ratio,
        speed_ratio: r.worst_speed_ratio,
        input_ratio: r.worst_input_ratio,
    }
}

fn measured_report(report: &RunReport, hyp: &Hypotheses, safety_radius: Real) -> Measured {
    Measured {
        case: 0,
        safety_radius,
        least_distance: report.min_vehicle_distance.map(|p| p.distance),
        tracking_ratio: report.worst_tracking.map(|w| w.ratio),
        tracking_prop3_ratio: hyp.worst_tracking_against(report, |b| b.prop3),
        tracking_peak_ratio: hyp.worst_tracking_against(report, |b| b.peak),
        speed_ratio: report.worst_speed.map(|w| w.ratio),
        input_ratio: report.worst_input.map(|w| w.ratio),
    }
}

/// How many violating cases a summary lists.
const LISTED: usize = 5;

/// A Monte Carlo campaign: `cases` runs of `base` (a scenario's TOML text, which
/// errors call `origin`: the user's file it was made from), each the base with its
/// own seed drawn from `seed`. Returns its summary and the trace
/// of its worst case (the least distance), rerun with a recorder, with that case's
/// scenario (to record it again for Rerun).
pub fn monte_carlo(
    (base, origin): (&str, &str),
    description: &str,
    seed: u64,
    cases: u64,
    progress: &dyn Progress,
) -> Result<(CampaignEvidence, Option<(Trace, Scenario)>), ReportError> {
    let file = CampaignFile {
        name: Some("certify".into()),
        description: Some(description.to_owned()),
        scenario: origin.into(),
        seed,
        replicates: cases,
        force: false,
        axes: Vec::new(),
    };
    let campaign = Campaign::new(file, Path::new(origin), base, Path::new(origin))?;
    let cache = DesignCache::new();
    progress.begin("campaign", cases);
    let indices: Vec<u64> = (0..cases).collect();
    let rows: Vec<RunRow> = indices
        .par_iter()
        .with_max_len(1)
        .map(|&k| {
            let row = run_one(&campaign, k, &cache);
            progress.advance();
            row
        })
        .collect();
    progress.finish();
    let count = |f: &dyn Fn(&RunRow) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
    let violating = |r: &RunRow| {
        r.violation_count.unwrap_or(0) > 0 || r.collided == Some(true) || r.safe == Some(false)
    };
    let ran: Vec<&RunRow> = rows
        .iter()
        .filter(|r| matches!(r.status, Status::Passed | Status::Failed))
        .collect();
    let evidence = CampaignEvidence {
        kind: "monte-carlo".into(),
        description: description.to_owned(),
        cases,
        ran: ran.len() as u64,
        passed: count(&|r| r.status == Status::Passed),
        refused: count(&|r| r.status == Status::Refused),
        errors: count(&|r| matches!(r.status, Status::Invalid | Status::Error)),
        violations: count(&violating),
        collisions: count(&|r| r.collided == Some(true)),
        unfinished: count(&|r| r.status == Status::Failed && !violating(r)),
        worst: worst_margins(&ran.iter().map(|r| measured_row(r)).collect::<Vec<_>>()),
        first_violations: rows
            .iter()
            .filter(|r| violating(r) || matches!(r.status, Status::Invalid | Status::Error))
            .take(LISTED)
            .map(|r| {
                format!(
                    "case {}: {}",
                    r.run,
                    r.first_violation
                        .clone()
                        .or_else(|| r.reason.clone())
                        .unwrap_or_else(|| r.status.name().to_owned())
                )
            })
            .collect(),
    };
    // The worst case again, recorded.
    let worst = evidence.worst.first().map(|w| w.case);
    let trace = match worst {
        Some(k) => {
            let spec = campaign.run(k)?;
            let mut run = spec.scenario.build_with(&cache)?;
            let steps = (spec.scenario.file.duration * spec.scenario.file.control_rate) as u64;
            let mut trace = Trace::new(steps);
            run.run_observed(&mut trace);
            Some((trace, spec.scenario))
        }
        None => None,
    };
    Ok((evidence, trace))
}

/// A property search's case closest to breaking a guarantee: its index, the
/// property, and its scenario (the case exactly as the search drew it).
pub struct ClosestCase {
    /// The case's index.
    pub case: u64,
    /// The property whose ratio to its bound was the highest.
    pub property: &'static str,
    /// The case as a scenario.
    pub scenario: Scenario,
}

/// The property-test search of `tether verify search` over `template` (a scenario
/// file's text: the team's campaign scenario, called `origin` in errors), `cases` cases from `seed`, as a
/// campaign summary, with the case that came closest to breaking a guarantee;
/// `Err` with the reason when the search cannot run.
pub fn property_search(
    (template, origin): (&str, &str),
    seed: u64,
    cases: u64,
    progress: &dyn Progress,
) -> Result<(CampaignEvidence, Option<ClosestCase>), String> {
    use tether_verify::search::{
        SearchOptions, SearchProgress, Template, case_scenario, run_search,
    };
    struct Forward<'a>(&'a dyn Progress);
    impl SearchProgress for Forward<'_> {
        fn begin(&self, total: u64) {
            self.0.begin("property search", total);
        }
        fn finished(&self, _: bool) {
            self.0.advance();
        }
    }
    let scenario =
        Scenario::from_toml_str(template, Path::new(origin)).map_err(|e| e.to_string())?;
    let template = Template::new(&scenario, None).map_err(|e| e.to_string())?;
    let options = SearchOptions {
        cases,
        seed,
        ..SearchOptions::default()
    };
    let found = run_search(&template, &options, &Forward(progress)).map_err(|e| e.to_string())?;
    progress.finish();
    let s = found.summary;
    // The highest ratio to its bound (the first property on a tie).
    let closest = s
        .properties
        .iter()
        .filter_map(|p| Some((p.worst_ratio?, p.worst_case?, p.property.name())))
        .fold(
            None,
            |best: Option<(Real, u64, &'static str)>, x| match best {
                Some(b) if b.0 >= x.0 => Some(b),
                _ => Some(x),
            },
        )
        .map(|(_, case, property)| ClosestCase {
            case,
            property,
            scenario: Scenario {
                file: case_scenario(&template, &options, case),
            },
        });
    let worst = s
        .properties
        .iter()
        .filter_map(|p| {
            let (v, case) = (p.worst_ratio?, p.worst_case?);
            Some(WorstMargin {
                quantity: format!("{} (ratio to its bound)", p.property.name()),
                value: v,
                limit: 1.0,
                margin: 1.0 - v,
                case,
            })
        })
        .collect();
    let evidence = CampaignEvidence {
        kind: "property".into(),
        description: format!(
            "the property-test search of `tether verify search` over the team's scenario: random \
             layouts, starts, goals, trajectories and disturbances within the guarantee's \
             hypotheses, up to {} vehicles{}",
            template.max_vehicles,
            if s.template_certified {
                String::new()
            } else {
                format!(
                    " (the template is not certified: {})",
                    s.not_certified.join("; ")
                )
            }
        ),
        cases: s.planned,
        ran: s.ran,
        passed: s.ran - s.failures,
        refused: s.refused,
        errors: 0,
        violations: s.failures,
        collisions: s
            .properties
            .iter()
            .filter(|p| p.property.name() == "vehicle-distance")
            .map(|p| p.broken)
            .sum(),
        unfinished: 0,
        worst,
        first_violations: s
            .counterexamples
            .iter()
            .take(LISTED)
            .map(|c| {
                format!(
                    "case {}: {} broken (shrunk: {})",
                    c.case,
                    c.property.name(),
                    c.file
                )
            })
            .collect(),
    };
    Ok((evidence, closest))
}

/// One scenario file (its text), run once with a recorder.
pub fn scenario(path: &str, text: &str) -> Result<(ScenarioEvidence, Trace), ReportError> {
    let s = Scenario::from_toml_str(text, Path::new(path))?;
    let mut run = s.build()?;
    let steps = (s.file.duration * s.file.control_rate) as u64;
    let mut trace = Trace::new(steps);
    let report = run.run_observed(&mut trace);
    let failures = tether_sim::campaign::failures(&report);
    Ok((
        ScenarioEvidence {
            path: path.to_owned(),
            name: run.name.clone(),
            guaranteed: run.hypotheses.guaranteed,
            passed: failures.is_empty(),
            violations: report.violation_count,
            first_violations: report
                .violations
                .iter()
                .take(LISTED)
                .map(|v| v.describe())
                .collect(),
            worst: worst_margins(&[measured_report(
                &report,
                &run.hypotheses,
                s.file.radii.safety,
            )]),
        },
        trace,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(case: u64, d: Real, t: Real) -> Measured {
        Measured {
            case,
            safety_radius: 0.3,
            least_distance: Some(d),
            tracking_ratio: Some(t),
            tracking_prop3_ratio: None,
            tracking_peak_ratio: None,
            speed_ratio: None,
            input_ratio: Some(0.5),
        }
    }

    #[test]
    fn worst_margins_name_the_case_that_gave_each() {
        let w = worst_margins(&[m(0, 1.0, 0.2), m(1, 0.5, 0.1), m(2, 0.9, 0.7)]);
        assert_eq!(w.len(), 3, "no speed ratio was measured: {w:?}");
        assert_eq!((w[0].case, w[0].value), (1, 0.5));
        assert!((w[0].margin - 0.2).abs() < 1e-15);
        assert_eq!((w[1].case, w[1].value, w[1].limit), (2, 0.7, 1.0));
        // Ties go to the first case.
        assert_eq!(w[2].case, 0);
        assert!(worst_margins(&[]).is_empty());
    }

    #[test]
    fn a_trace_samples_a_long_run_sparsely() {
        assert_eq!(Trace::new(30_000).every, 20);
        assert_eq!(Trace::new(10).every, 1);
    }
}
