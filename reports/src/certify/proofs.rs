//! The proofs behind a report: the team's design, decided for the loop that runs,
//! and its interval certificate. The verdict (`derive`) and every fix (`fixes`)
//! ask the same function.

use tether_design::{Bound, DesignOptions, Team, TeamReport, control_period, design_team};
use tether_verify::certificate::{Request, TeamCertificate, certify};
use tether_verify::class::Settings;

use crate::Real;

/// The team's optimal design (under the best certificate, for the loop held at
/// `control_rate` Hz, or continuous time) and its interval certificate.
pub(super) fn design_and_certify(
    team: &Team,
    control_rate: Option<Real>,
) -> (TeamReport, TeamCertificate) {
    // The team file's `bound`, else the best certified design.
    let opts = DesignOptions {
        bound: team.bound.unwrap_or(Bound::Best),
        ..DesignOptions::default()
    };
    let control_step = control_rate.map(control_period);
    let design = match control_step {
        Some(h) => {
            let dd: Vec<Option<Real>> = team.classes.iter().map(|c| c.design_disturbance).collect();
            TeamReport::held(team, &opts, h, &dd)
        }
        None => design_team(team, &opts),
    };
    let cert = certify(
        team,
        &Request {
            control_step,
            bound: opts.bound,
            ..Request::new(Settings::default())
        },
    );
    (design, cert)
}
