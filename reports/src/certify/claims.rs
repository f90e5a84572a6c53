//! What the report claims, from the design and the certificate: the design
//! section (gains, levels, every certified ε, the radii), one row per proof
//! obligation, and the assumptions the guarantee rests on.

use tether_design::{
    EpsilonSource, GainSource, GuaranteeRadii, Team, TeamReport, Variant, neighbour_bound,
};
use tether_verify::certificate::{ClassCertificate, TeamCertificate};
use tether_verify::obligation::{Obligation, Status};

use super::model::{
    Assumption, AssumptionStatus, ClassDesign, Decision, DesignSection, ObligationRow, TeamDesign,
};
use crate::Real;

fn source_word(s: GainSource) -> &'static str {
    match s {
        GainSource::Optimal => "optimal",
        GainSource::Given => "given",
        GainSource::GivenBestLambda => "given, best λ",
    }
}

fn certified_value(c: &ClassCertificate, name: &str) -> Option<Real> {
    c.obligations
        .iter()
        .find(|o| o.name == name)
        .filter(|o| o.status.is_certified())
        .and_then(|o| o.value)
}

/// The radii the certificate's team obligations were decided at: from its ε
/// (the largest certified over the classes) when there is one, else the design
/// crate's (the two apply the same rules, but the verify crate's ε is the one its
/// obligations were decided for).
struct Radii {
    epsilon: Option<Real>,
    set_by: Option<String>,
    virtual_safety: Option<Real>,
    least_sensing: Option<Real>,
    virtual_sensing: Option<Real>,
    sensing_margin: Option<Real>,
    neighbour_bound: Option<Real>,
    initial_spacing: Option<Real>,
}

fn radii(team: &Team, report: &TeamReport, cert: &TeamCertificate) -> Radii {
    let Some(eps) = cert.epsilon else {
        return Radii {
            epsilon: None,
            set_by: report.radii_certificate.map(|c| c.label().to_owned()),
            virtual_safety: report.virtual_safety_radius,
            least_sensing: report.min_sensing_radius,
            virtual_sensing: report.virtual_sensing_radius,
            sensing_margin: report.sensing_margin,
            neighbour_bound: report.neighbour_bound,
            initial_spacing: report.initial_spacing,
        };
    };
    let (r, big_r, variant) = (team.safety_radius, team.sensing_radius, team.variant);
    let g = GuaranteeRadii::new(r, big_r, variant, eps);
    // The class whose ε is the team's (the first on ties) names the certificate.
    let set_by = cert
        .classes
        .iter()
        .find(|c| c.epsilon == Some(eps))
        .and_then(|c| c.epsilon_from)
        .map(|from| from.label().to_owned());
    let suffices = g.sensing_suffices == Some(true);
    Radii {
        epsilon: Some(eps),
        set_by,
        virtual_safety: Some(g.virtual_safety),
        least_sensing: Some(g.least_sensing),
        virtual_sensing: g.virtual_sensing,
        sensing_margin: g.sensing_margin,
        neighbour_bound: big_r
            .filter(|_| suffices)
            .map(|big_r| neighbour_bound(r, big_r, variant, eps, team.dimension.n())),
        initial_spacing: Some(g.initial_spacing),
    }
}

pub(super) fn design_section(
    team: &Team,
    report: &TeamReport,
    cert: &TeamCertificate,
) -> DesignSection {
    let classes = team
        .classes
        .iter()
        .zip(&cert.classes)
        .zip(&report.classes)
        .map(|((tc, cc), dc)| {
            let p = tc.vehicle.params();
            let analysis = dc.decision.analysis.as_ref();
            ClassDesign {
                name: tc.name.clone(),
                count: tc.count,
                accel_bound: p.accel_bound,
                disturbance_bound: p.disturbance_bound,
                desired_speed_bound: p.desired_speed_bound,
                planner_speed: p.planner_speed,
                sigma: p.sigma,
                gamma: p.gamma,
                gains_from: source_word(cc.source).into(),
                alpha: cc.gains.map(|g| g.alpha),
                beta: cc.gains.map(|g| g.beta),
                lambda: cc.gains.map(|g| g.lambda),
                design_disturbance: dc.decision.design_disturbance,
                speed_bound: cc.levels.map(|l| l.speed_bound),
                error_saturation: cc.levels.map(|l| l.error_saturation),
                psi: analysis.map(|a| a.psi),
                margin_9: analysis.map(|a| a.margin),
                epsilon_prop3: certified_value(cc, "prop3-epsilon"),
                epsilon_peak: certified_value(cc, "peak-linear-regime"),
                epsilon_peak_held: certified_value(cc, "peak-sampled"),
                reversal_limit: dc.decision.reversal_limit,
                epsilon: cc.epsilon,
                epsilon_from: cc.epsilon_from.map(|s| s.short_label().to_owned()),
                optimality_gap: cc.optimality.map(|o| o.gap),
            }
        })
        .collect();
    let radii = radii(team, report, cert);
    DesignSection {
        classes,
        team: TeamDesign {
            safety_radius: team.safety_radius,
            sensing_radius: team.sensing_radius,
            variant: variant_word(team.variant).into(),
            dimension: team.dimension.n(),
            vehicles: team.vehicle_count(),
            control_rate: report.control_step.map(|h| h.recip()),
            epsilon: radii.epsilon,
            radii_set_by: radii.set_by,
            virtual_safety_radius: radii.virtual_safety,
            least_sensing_radius: radii.least_sensing,
            virtual_sensing_radius: radii.virtual_sensing,
            sensing_margin: radii.sensing_margin,
            neighbour_bound: radii.neighbour_bound,
            initial_spacing: radii.initial_spacing,
        },
    }
}

fn variant_word(v: Variant) -> &'static str {
    match v {
        Variant::Communicated => "communicated",
        Variant::Sensed => "sensed",
    }
}

fn row(scope: &str, o: &Obligation, epsilon_from: Option<EpsilonSource>) -> ObligationRow {
    let (decision, margin, cells, reason, witness) = match &o.status {
        Status::Certified { margin, cells, .. } => {
            (Decision::Certified, Some(*margin), Some(*cells), None, None)
        }
        Status::Violated { witness, reason } => {
            let named = if witness.is_empty() {
                None
            } else if witness.len() == o.domain.len() {
                Some(
                    o.domain
                        .iter()
                        .zip(witness)
                        .map(|(c, w)| format!("{} = {w}", c.name))
                        .collect::<Vec<_>>()
                        .join(", "),
                )
            } else {
                Some(
                    witness
                        .iter()
                        .map(|w| w.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                )
            };
            (Decision::Violated, None, None, Some(reason.clone()), named)
        }
        Status::Inconclusive { reason, .. } => (
            Decision::Inconclusive,
            None,
            None,
            Some(reason.clone()),
            None,
        ),
    };
    // A certificate of ε that fails is not needed when another one gave ε.
    let needed = match (o.epsilon_certificate(), epsilon_from) {
        (Some(group), Some(from)) => group == from || o.status.is_certified(),
        _ => true,
    };
    ObligationRow {
        id: format!("{scope}/{}", o.name),
        scope: scope.to_owned(),
        name: o.name.to_owned(),
        reference: o.reference.to_owned(),
        statement: o.statement.clone(),
        decision,
        margin,
        value: o.value,
        cells,
        reason,
        witness,
        needed,
    }
}

pub(super) fn obligations(cert: &TeamCertificate) -> Vec<ObligationRow> {
    let mut out = Vec::new();
    for c in &cert.classes {
        for o in &c.obligations {
            out.push(row(&c.name, o, c.epsilon_from));
        }
    }
    for o in &cert.team_obligations {
        out.push(row("team", o, None));
    }
    out
}

pub(super) fn assumptions(team: &Team, control_rate: Option<Real>) -> Vec<Assumption> {
    let moving = team
        .classes
        .iter()
        .any(|c| c.vehicle.params().desired_speed_bound > 0.0);
    let mut out = vec![
        Assumption {
            id: "cooperative".into(),
            statement: "every vehicle runs the same planner and tracker (the guarantee says \
                        nothing about non-cooperative vehicles)"
                .into(),
            status: AssumptionStatus::Assumed,
            how: "the operator ensures it".into(),
        },
        match team.variant {
            Variant::Communicated => Assumption {
                id: "communicated-virtual-positions".into(),
                statement: "each vehicle knows the virtual positions p_j of the agents within R, \
                            exactly and without delay"
                    .into(),
                status: AssumptionStatus::Assumed,
                how: "the communication link is not modelled; the simulations share p_j exactly"
                    .into(),
            },
            Variant::Sensed => Assumption {
                id: "sensed-positions".into(),
                statement: "each vehicle senses the positions q_j within R exactly (r_p = r + 3ε)"
                    .into(),
                status: AssumptionStatus::Assumed,
                how: "sensing errors are not modelled".into(),
            },
        },
        Assumption {
            id: "assumption-iv2".into(),
            statement: "Assumption IV.2: q̇^d = 0 whenever another virtual agent is within R_p"
                .into(),
            status: if moving {
                AssumptionStatus::Enforced
            } else {
                AssumptionStatus::Assumed
            },
            how: if moving {
                "enforced in the simulations by pausing the desired trajectory's clock; the \
                 operator's trajectory generator must do the same"
                    .into()
            } else {
                "holds trivially: v^d = 0 for every class (fixed goals)".into()
            },
        },
        Assumption {
            id: "disturbance-bound".into(),
            statement: "‖d_i‖ < Δ_i at all times".into(),
            status: AssumptionStatus::Assumed,
            how: "a property of the vehicles and their environment".into(),
        },
        match control_rate {
            Some(f) => Assumption {
                id: "control-rate".into(),
                statement: format!(
                    "the tracker (8) is computed every h = 1/{f} s and its input held in \
                     between (a zero-order hold at {f} Hz)"
                ),
                status: AssumptionStatus::Assumed,
                how: format!(
                    "the certificates are for this held loop (Prop. 3 at the design \
                     disturbance Δ_d ≥ Δ + δ_h, and the held loop's peak certificate), and the \
                     simulations run at {f} Hz; the vehicles' controllers must run at this rate \
                     (a different rate needs its own certificate: --control-rate)"
                ),
            },
            None => Assumption {
                id: "continuous-control".into(),
                statement: "the tracker (8) acts in continuous time (the certificates are for it)"
                    .into(),
                status: AssumptionStatus::Assumed,
                how: "--continuous-time: the simulations hold the input for 1 ms (1 kHz), which \
                      the certificates do not cover; certify the held loop with --control-rate"
                    .into(),
            },
        },
        Assumption {
            id: "start".into(),
            statement: "every vehicle starts at rest, p(0) = q(0), pairs at least the design's \
                        initial spacing apart"
                .into(),
            status: AssumptionStatus::Assumed,
            how: "a team file has no initial conditions: the campaign's starts meet it, and a \
                  scenario's start is checked by its own hypotheses"
                .into(),
        },
    ];
    out.shrink_to_fit();
    out
}
