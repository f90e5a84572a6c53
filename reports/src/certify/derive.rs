//! The certification pipeline, in order: the inputs recorded, the design
//! (`tether-design`), every proof obligation (`tether-verify`), the evidence
//! (`tether-sim`: the campaign and the given scenarios), the verdict, and, for a
//! team that is not certified, the fixes.

use std::path::Path;

use tether_design::{DesignOptions, Team};
use tether_verify::certificate::TeamCertificate;

use super::claims::{assumptions, design_section, obligations};
use super::evidence::{Progress, Trace, monte_carlo, property_search, scenario};
use super::fixes::fixes;
use super::inputs::{input_file, inputs, now, provenance};
use super::model::{
    CampaignEvidence, CertificateReport, Decision, Evidence, FORMAT, ObligationRow,
    ScenarioEvidence, TeamVerdict,
};
use super::proofs::design_and_certify;
use super::team_scenario::{TeamScenario, team_scenario};
use crate::Real;
use crate::error::ReportError;

/// What to certify: the team file and the scenario files (path as given, and
/// text), the campaign's seed and case count.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyInput {
    /// The team file: (path, text).
    pub team: (String, String),
    /// The scenario files: (path, text) each.
    pub scenarios: Vec<(String, String)>,
    /// The campaign's seed.
    pub seed: u64,
    /// The campaign's cases (0: no campaign).
    pub cases: u64,
    /// The property-test search's cases (0: none).
    pub property_cases: u64,
    /// The control rate f, Hz, at which the tracker is computed and held (`None`:
    /// continuous-time control): the certificates are then for the held loop, the
    /// design is [`TeamReport::held`](tether_design::TeamReport::held), and the campaigns run at f.
    pub control_rate: Option<Real>,
}

/// Per class, the bounds its plots draw.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassBounds {
    /// The class name.
    pub name: String,
    /// Prop. 3's ε, m, when certified.
    pub prop3: Option<Real>,
    /// The peak certificate's ε_pp, m, when certified.
    pub peak: Option<Real>,
    /// v̄, m/s.
    pub speed_bound: Option<Real>,
    /// μ, m/s².
    pub accel_bound: Real,
}

/// The least certified R against μ for one class (the others as they are not
/// drawn): `(μ, r + k ε*(μ))` for each certificate at its optimal gains.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RadiusLines {
    /// The class the μ axis belongs to.
    pub class: String,
    /// Prop. 3's line.
    pub prop3: Vec<(Real, Real)>,
    /// The peak certificate's line.
    pub peak: Vec<(Real, Real)>,
    /// The team's (μ, R), when R is given.
    pub team: Option<(Real, Real)>,
}

/// What the report's plots draw (not part of `certificate.json`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plots {
    /// The campaign's worst case (least distance), recorded.
    pub campaign_worst: Option<(u64, Trace)>,
    /// Each given scenario's run.
    pub scenarios: Vec<(String, Trace)>,
    /// The bounds, per class.
    pub bounds: Vec<ClassBounds>,
    /// r, m.
    pub safety_radius: Real,
    /// The least certified R against μ.
    pub radius_lines: RadiusLines,
}

/// A certification: the report and its plots' series.
#[derive(Debug, Clone, PartialEq)]
pub struct Certification {
    /// The report (`certificate.json`).
    pub report: CertificateReport,
    /// The plotted series.
    pub plots: Plots,
    /// The runs worth a Rerun recording (`tether certify` writes them to
    /// `traces/` and lists them in [`CertificateReport::traces`]): the
    /// campaign's worst case, the property search's case closest to breaking a
    /// guarantee, then each given scenario.
    pub recordable: Vec<RecordableRun>,
}

/// A run of the evidence that can be recorded again, exactly as it ran.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordableRun {
    /// The recording's file name (`campaign-case-17.rrd`).
    pub file: String,
    /// The run, in words (`campaign case 17 (least distance)`).
    pub run: String,
    /// Its scenario (with the case's seed).
    pub scenario: tether_sim::Scenario,
}

/// The least certified R against μ for the class with the largest ε (the first
/// when none has one): 33 values of μ around the class's, log-spaced over a factor
/// of 4 either side (kept above 3Δ, where designs exist).
fn radius_lines(team: &Team, cert: &TeamCertificate) -> RadiusLines {
    let k = cert
        .classes
        .iter()
        .enumerate()
        .max_by(|a, b| {
            a.1.epsilon
                .unwrap_or(0.0)
                .total_cmp(&b.1.epsilon.unwrap_or(0.0))
                .then(b.0.cmp(&a.0))
        })
        .map_or(0, |(k, _)| k);
    let tc = &team.classes[k];
    let p = tc.vehicle.params();
    let opts = DesignOptions::default();
    let (lo, hi) = (
        (p.accel_bound / 4.0).max(3.5 * p.disturbance_bound),
        p.accel_bound * 4.0,
    );
    let mut lines = RadiusLines {
        class: tc.name.clone(),
        team: team.sensing_radius.map(|r| (p.accel_bound, r)),
        ..RadiusLines::default()
    };
    let least = |eps: Real| {
        tether_design::GuaranteeRadii::new(team.safety_radius, None, team.variant, eps)
            .least_sensing
    };
    for j in 0..=32 {
        let mu = lo * (hi / lo).powf(Real::from(j) / 32.0);
        let Ok(class) = tc.vehicle.with_accel_bound(mu) else {
            continue;
        };
        if let Ok(d) = tether_design::optimise(&class, &opts)
            && d.analysis.verdict.is_certified()
        {
            lines.prop3.push((mu, least(d.analysis.epsilon)));
        }
        if let Ok(d) = tether_design::optimise_peak(&class, &opts, 0.0)
            && d.analysis.verdict.is_certified()
        {
            lines.peak.push((mu, least(d.analysis.epsilon_pp)));
        }
    }
    lines
}

/// The scenario a team file stands for, as `tether certify` runs it: its campaign
/// scenario (every vehicle on a circle to its antipode, at the certified gains and
/// radii, at `control_rate` Hz, or 1 kHz for continuous time), for a property
/// search's template; or why there is none.
pub fn team_template(team: &Team, control_rate: Option<Real>) -> Result<TeamScenario, String> {
    let (design, cert) = design_and_certify(team, control_rate);
    team_scenario(team, &cert, &design, control_rate)
}

/// Refuses a team whose vehicles the campaign's scenario cannot hold, before
/// anything is built.
pub(crate) fn check_buildable(team: &Team, path: &str) -> Result<(), ReportError> {
    let total = team.vehicle_count();
    if total <= tether_sim::MAX_GENERATED as u64 {
        return Ok(());
    }
    let (index, class) = team
        .classes
        .iter()
        .enumerate()
        .max_by_key(|(k, c)| (c.count, std::cmp::Reverse(*k)))
        .expect("a team with vehicles has a class");
    Err(ReportError::TeamTooLarge {
        path: path.to_owned(),
        index,
        count: class.count,
        total,
        limit: tether_sim::MAX_GENERATED,
    })
}

/// The team's scenario, or why there is none, and what errors call it.
type TeamRuns<'a> = (&'a Result<TeamScenario, String>, &'a str);

/// The Monte Carlo campaign of the team's scenario and its note, recording its
/// worst case's trace and run; none, with the reason, when it cannot run. The
/// team scenario is Tether's, not the user's: a campaign it cannot run is a
/// reason, never an error about a file the user never wrote.
fn campaign_evidence(
    (team_scenario, origin): TeamRuns,
    input: &CertifyInput,
    progress: &dyn Progress,
    plots: &mut Plots,
    recordable: &mut Vec<RecordableRun>,
) -> (Option<CampaignEvidence>, String) {
    if input.cases == 0 {
        return (None, "no campaign: --cases 0".to_owned());
    }
    let ts = match team_scenario {
        Ok(ts) => ts,
        Err(why) => return (None, format!("no campaign: {why}")),
    };
    let run = monte_carlo(
        (&ts.text, origin),
        &ts.description,
        input.seed,
        input.cases,
        progress,
    );
    match run {
        Err(e) => (
            None,
            format!("no campaign: the team's campaign cannot run: {e}"),
        ),
        Ok((e, worst)) => {
            let case = e.worst.first().map_or(0, |w| w.case);
            if let Some((t, s)) = worst {
                plots.campaign_worst = Some((case, t));
                recordable.push(RecordableRun {
                    file: format!("campaign-case-{case}.rrd"),
                    run: format!("campaign case {case} (least distance)"),
                    scenario: s,
                });
            }
            (
                Some(e),
                "Run by the sim crate's campaign runner, each case from its own seed".to_owned(),
            )
        }
    }
}

/// The property-test search over the team's scenario and its note, recording the
/// case closest to breaking a guarantee; none, with the reason, when it cannot run.
fn property_evidence(
    (team_scenario, origin): TeamRuns,
    input: &CertifyInput,
    progress: &dyn Progress,
    recordable: &mut Vec<RecordableRun>,
) -> (Option<CampaignEvidence>, String) {
    if input.property_cases == 0 {
        return (None, "no property search: --property-cases 0".to_owned());
    }
    let ts = match team_scenario {
        Ok(ts) => ts,
        Err(why) => return (None, format!("no property search: {why}")),
    };
    match property_search(
        (&ts.text, origin),
        input.seed,
        input.property_cases,
        progress,
    ) {
        Ok((e, closest)) => {
            if let Some(c) = closest {
                recordable.push(RecordableRun {
                    file: format!("property-case-{}.rrd", c.case),
                    run: format!(
                        "property search case {} (closest to breaking {})",
                        c.case, c.property
                    ),
                    scenario: c.scenario,
                });
            }
            (
                Some(e),
                "The verify crate's property-test search, each case drawn from the seed".to_owned(),
            )
        }
        Err(why) => (None, format!("no property search: {why}")),
    }
}

/// Certifies a team: every section of the report, with the plots' series.
/// `Err` for bad input (a file that does not parse or build), naming it.
pub fn certify_team(
    input: &CertifyInput,
    progress: &dyn Progress,
) -> Result<Certification, ReportError> {
    let (team_path, team_text) = &input.team;
    let team = Team::from_toml_str(team_text, Path::new(team_path))?;
    if input.cases > 0 || input.property_cases > 0 {
        check_buildable(&team, team_path)?;
    }
    progress.stage("proofs: the design and every obligation");
    let (design, cert) = design_and_certify(&team, input.control_rate);
    progress.finish();
    let design_section = design_section(&team, &design, &cert);
    let obligations = obligations(&cert);

    // Evidence: the given scenarios (bad input if one does not run), then the
    // campaign.
    let mut plots = Plots {
        safety_radius: team.safety_radius,
        ..Plots::default()
    };
    let (scenario_evidence, scenario_runs) = given_scenarios(input, &mut plots)?;
    let mut recordable = Vec::new();
    let team_scenario = team_scenario(&team, &cert, &design, input.control_rate);
    // What errors call the campaign's scenario: the user's team file it is made of.
    let origin = format!("{team_path} (its campaign scenario)");
    let runs = (&team_scenario, origin.as_str());
    let (campaign, campaign_note) =
        campaign_evidence(runs, input, progress, &mut plots, &mut recordable);
    let (property, property_note) = property_evidence(runs, input, progress, &mut recordable);
    let evidence = Evidence {
        campaign,
        campaign_note,
        property,
        property_note,
        scenarios: scenario_evidence,
    };

    let verdict = verdict(&team, &cert, &obligations, &evidence);
    let certified = verdict.certified;
    let fixes = if certified {
        Vec::new()
    } else {
        fixes(&team, input.control_rate)
    };

    plots.bounds = team
        .classes
        .iter()
        .zip(&design_section.classes)
        .map(|(tc, d)| ClassBounds {
            name: tc.name.clone(),
            prop3: d.epsilon_prop3,
            peak: d.epsilon_peak,
            speed_bound: d.speed_bound,
            accel_bound: tc.vehicle.params().accel_bound,
        })
        .collect();
    plots.radius_lines = radius_lines(&team, &cert);

    let team_file = input_file(team_path, team_text);
    let scenario_files = input
        .scenarios
        .iter()
        .map(|(p, t)| input_file(p, t))
        .collect();
    let report = CertificateReport {
        format: FORMAT.into(),
        tether: provenance(),
        date: now(),
        inputs: inputs(
            team_file,
            scenario_files,
            input.seed,
            (input.cases, input.property_cases),
            input.control_rate,
        ),
        design: design_section,
        obligations,
        assumptions: assumptions(&team, input.control_rate),
        evidence,
        verdict,
        fixes,
        traces: Vec::new(),
    };
    recordable.extend(scenario_runs);
    Ok(Certification {
        report,
        plots,
        recordable,
    })
}

/// The given scenarios' evidence, their plots' traces and their runs to record
/// (bad input if one does not run).
fn given_scenarios(
    input: &CertifyInput,
    plots: &mut Plots,
) -> Result<(Vec<ScenarioEvidence>, Vec<RecordableRun>), ReportError> {
    let mut scenario_evidence = Vec::new();
    let mut scenario_runs = Vec::new();
    for (k, (path, text)) in input.scenarios.iter().enumerate() {
        let (e, trace) = scenario(path, text).map_err(|e| ReportError::Evidence {
            path: path.clone(),
            error: Box::new(e),
        })?;
        plots.scenarios.push((e.name.clone(), trace));
        // It parsed and ran above.
        if let Ok(s) = tether_sim::Scenario::from_toml_str(text, Path::new(path)) {
            scenario_runs.push(RecordableRun {
                file: format!("scenario-{}-{}.rrd", k + 1, file_stem(path)),
                run: format!("scenario {path}"),
                scenario: s,
            });
        }
        scenario_evidence.push(e);
    }
    Ok((scenario_evidence, scenario_runs))
}

/// The verdict: certified when every needed obligation holds and the evidence has
/// no violation, with one reason a line otherwise.
fn verdict(
    team: &Team,
    cert: &TeamCertificate,
    obligations: &[ObligationRow],
    evidence: &Evidence,
) -> TeamVerdict {
    let mut reasons = Vec::new();
    for o in obligations.iter().filter(|o| o.needed) {
        if o.decision != Decision::Certified {
            reasons.push(format!(
                "{} {}: {}: {}",
                o.id,
                o.reference,
                o.decision.word(),
                o.reason.as_deref().unwrap_or("")
            ));
        }
    }
    if !cert.classes.is_empty() && cert.team_obligations.is_empty() {
        reasons.push(
            "team: the team obligations and the planner's need a certified ε for every class"
                .into(),
        );
    }
    for c in evidence.campaign.iter().chain(&evidence.property) {
        if c.violations > 0 {
            reasons.push(format!(
                "evidence: {} of {} {} cases broke a bound or collided (first: {})",
                c.violations,
                c.cases,
                c.kind,
                c.first_violations.first().map_or("", String::as_str)
            ));
        }
        if c.errors > 0 {
            reasons.push(format!(
                "evidence: {} campaign cases could not run",
                c.errors
            ));
        }
    }
    for s in &evidence.scenarios {
        if s.violations > 0 {
            reasons.push(format!(
                "evidence: scenario `{}` ({}): {} violation(s), first: {}",
                s.name,
                s.path,
                s.violations,
                s.first_violations.first().map_or("", String::as_str)
            ));
        }
    }
    let certified = cert.certified && reasons.is_empty();
    let total = obligations.len();
    let summary = if certified {
        let evidence_word = if evidence.campaign.is_none()
            && evidence.property.is_none()
            && evidence.scenarios.is_empty()
        {
            // Nothing ran: the proofs are the whole of the verdict, and it says so.
            format!(
                "; the verdict rests on the proofs alone, with no simulation evidence ({}; {})",
                evidence.campaign_note, evidence.property_note
            )
        } else {
            ", and the evidence has no violation".to_owned()
        };
        // A certificate of ε that fails while another holds is not needed.
        let unneeded = obligations.iter().filter(|o| !o.needed).count();
        let holds = if unneeded == 0 {
            format!("every obligation holds ({total} decided)")
        } else {
            format!(
                "every needed obligation holds ({total} decided, {unneeded} not needed: another \
                 certificate of ε holds)"
            )
        };
        format!(
            "CERTIFIED: {holds}, ε ≤ {} m{evidence_word}: no two vehicles come closer than r = {} \
             m",
            tether_design::directed(
                cert.epsilon.unwrap_or(Real::NAN),
                7,
                tether_design::Rounding::Up
            ),
            team.safety_radius
        )
    } else {
        format!("NOT CERTIFIED: {} reason(s)", reasons.len().max(1))
    };
    if !certified && reasons.is_empty() {
        reasons.push("the certificate does not hold".into());
    }
    TeamVerdict {
        certified,
        summary,
        reasons,
    }
}

/// A file name's stem in letters, digits, `-` and `_` only (`paper-swap`).
fn file_stem(path: &str) -> String {
    let stem = Path::new(path)
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() {
        "scenario".into()
    } else {
        clean
    }
}
