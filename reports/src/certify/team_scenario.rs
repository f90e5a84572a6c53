//! The team as a scenario, for the Monte Carlo campaign: every vehicle on a
//! circle (in the x–y plane, also in 3-D), each going to the antipodal point, at
//! the certified gains and radii, starts and goals jittered per case, at rest, with
//! a random disturbance of up to 90 % of Δ where Δ > 0, at the certificate's
//! control rate (1 kHz for a continuous-time certificate).
//!
//! Antipodal swaps send every vehicle through the centre at once: the densest
//! encounter a team of this size has, where the barrier and the deadlock rule
//! are all exercised.

use tether_design::{Team, TeamReport};
use tether_verify::certificate::TeamCertificate;
use toml::Value;
use toml::map::Map;

use crate::Real;

/// The campaign's scenario and what it varies, in words.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamScenario {
    /// The scenario file's text.
    pub text: String,
    /// What the cases vary.
    pub description: String,
}

/// The starts' jitter, as a fraction of the least initial spacing.
const JITTER: Real = 0.05;

fn table(pairs: Vec<(&str, Value)>) -> Value {
    let mut m = Map::new();
    for (k, v) in pairs {
        m.insert(k.to_owned(), v);
    }
    Value::Table(m)
}

/// The most control periods a campaign case may simulate: 10⁸, a day at 1 kHz,
/// already minutes of wall time for a pair; a team that needs more (a planner of
/// nanometres per second, a sensing radius of a light year) is judged on its
/// proofs alone, and the report says why.
const MAX_CASE_PERIODS: Real = 1e8;

/// The simulations' control rate for a continuous-time certificate, Hz.
const CONTINUOUS_RUN_RATE: Real = 1000.0;

/// The team's vehicle count, or why its campaign cannot be built in the team
/// file's own fields: more vehicles than a run builds, or an R (with the certified
/// ε, when there is one) not above the least sensing radius.
fn runnable_team(team: &Team, epsilon: Option<Real>, big_r: Real) -> Result<usize, String> {
    let total = team.vehicle_count();
    if total > tether_sim::MAX_GENERATED as u64 {
        return Err(format!(
            "the team has {total} vehicles (`count`), and a campaign builds at most {}",
            tether_sim::MAX_GENERATED
        ));
    }
    if let Some(e) = epsilon {
        let g =
            tether_design::GuaranteeRadii::new(team.safety_radius, Some(big_r), team.variant, e);
        if g.sensing_suffices != Some(true) {
            return Err(format!(
                "`sensing_radius` R = {big_r} m does not exceed the least radius {} m (r + {}ε \
                 with ε = {e} m, and the barrier's least band 2⁻¹⁰ r_p), so the virtual \
                 agents' barrier has no room the planner resolves",
                g.least_sensing,
                team.variant.sensing_inflation()
            ));
        }
    }
    Ok(total as usize)
}

/// Why a case of the campaign on a circle of `radius` (m) lasting `duration` (s)
/// cannot run, at `rate` Hz with the slowest planner speed `slowest` (m/s) and the
/// sensing radius `big_r` (m): a circle wider than binary64, or more than
/// [`MAX_CASE_PERIODS`] control periods.
fn runnable_case(
    radius: Real,
    duration: Real,
    (rate, slowest, big_r): (Real, Real, Real),
) -> Result<(), String> {
    if !radius.is_finite() {
        return Err(format!(
            "the campaign's circle (radius 1.5 R, or wide enough for the starts' spacing) is \
             not finite with `sensing_radius` R = {big_r} m"
        ));
    }
    let periods = duration * rate;
    if periods.is_nan() || periods > MAX_CASE_PERIODS {
        return Err(format!(
            "a case would simulate {duration:.3e} s ({periods:.3e} control periods at {rate} Hz, \
             more than the {MAX_CASE_PERIODS:e} a case may take) for the slowest planner \
             (`planner_speed` ρ = {slowest} m/s) to cross a circle of radius {radius:.3e} m \
             three times: raise `planner_speed` or lower `sensing_radius`"
        ));
    }
    Ok(())
}

/// The scenario of `team` at the gains and ε of `cert` (with `design`'s initial
/// spacing, and its design disturbance Δ_d where the classes hold the tracker at
/// `control_rate`), or why there is none (no gains, or no R and no certified ε to
/// build radii from).
pub fn team_scenario(
    team: &Team,
    cert: &TeamCertificate,
    design: &TeamReport,
    control_rate: Option<Real>,
) -> Result<TeamScenario, String> {
    let spacing = design.initial_spacing;
    let rate = control_rate.unwrap_or(CONTINUOUS_RUN_RATE);
    let big_r = team
        .sensing_radius
        .or(cert.team.sensing_radius_used)
        .ok_or("the team gives no R and no ε is certified to choose one")?;
    let r = team.safety_radius;
    // ε for r_p and R_p: the certified one, else the paper's rule R = r + 4ε + 0.02 m
    // (the paper's own choice for its Sec. VI runs).
    let epsilon = match cert.epsilon {
        Some(e) => Value::Float(e),
        None => Value::String("paper-rule".into()),
    };
    let n = runnable_team(team, cert.epsilon, big_r)?;
    // The least spacing the guarantee asks (r_p + 2ε), or R where none is certified.
    let spacing = spacing.unwrap_or(big_r).max(r);
    let jitter = JITTER * spacing;
    // Neighbours on the circle must start `spacing` apart after jitter, and the
    // circle must be wide enough for the vehicles to meet at full speed.
    let chord = spacing * 1.05 + 2.0 * jitter;
    let by_chord = if n > 1 {
        chord / (2.0 * (std::f64::consts::PI / n as Real).sin())
    } else {
        0.0
    };
    let radius = by_chord.max(1.5 * big_r).max(1.0);
    let slowest = team
        .classes
        .iter()
        .map(|c| c.vehicle.params().planner_speed)
        .fold(Real::INFINITY, Real::min);
    let duration = (3.0 * 2.0 * radius / slowest + 10.0).ceil();
    runnable_case(radius, duration, (rate, slowest, big_r))?;
    let classes = class_tables(team, cert, design, control_rate)?;
    let dim = team.dimension.n() as usize;
    let vehicles = circle_vehicles(team, n, radius);
    let disturbed = team
        .classes
        .iter()
        .any(|c| c.vehicle.params().disturbance_bound > 0.0);
    let mut doc = vec![
        ("name", Value::String("certify-campaign".into())),
        ("dimension", Value::Integer(dim as i64)),
        ("duration", Value::Float(duration)),
        ("control_rate", Value::Float(rate)),
        ("controller", Value::String("two-layer".into())),
        // The certificate's own rule (the team file's `bound`, else `best`), so that
        // the sim checks each run against the ε the radii are built from.
        (
            "bound",
            Value::String(
                team.bound
                    .unwrap_or(tether_design::Bound::Best)
                    .name()
                    .into(),
            ),
        ),
        (
            "radii",
            table(vec![
                ("safety", Value::Float(r)),
                ("sensing", Value::Float(big_r)),
                ("epsilon", epsilon),
            ]),
        ),
        ("class", Value::Array(classes)),
        ("vehicle", Value::Array(vehicles)),
        (
            "perturb",
            table(vec![
                ("start_jitter", Value::Float(jitter)),
                ("goal_jitter", Value::Float(jitter)),
            ]),
        ),
    ];
    if disturbed {
        doc.push((
            "disturbance",
            table(vec![
                ("kind", Value::String("random".into())),
                ("fraction", Value::Float(0.9)),
                ("period", Value::Float(0.5)),
            ]),
        ));
    }
    let text = toml::to_string(&table(doc)).map_err(|e| e.to_string())?;
    let description = format!(
        "{n} vehicles on a circle of radius {radius:.3} m, each to its antipode, at rest, \
         starts and goals jittered by up to {jitter:.3} m per case{}, {duration} s at {rate} Hz, \
         at the gains certified (or given) and the team's R{}",
        if disturbed {
            ", a random disturbance of up to 0.9 Δ held 0.5 s"
        } else {
            ", no disturbance (Δ = 0)"
        },
        if cert.epsilon.is_none() {
            " (no ε is certified: r_p and R_p from the paper's rule R = r + 4ε + 0.02 m)"
        } else {
            ""
        }
    );
    Ok(TeamScenario { text, description })
}

/// The scenario's `[[class]]` tables: each class's parameters and its certified
/// (or given) gains, with the Δ_d of the held loop.
fn class_tables(
    team: &Team,
    cert: &TeamCertificate,
    design: &TeamReport,
    control_rate: Option<Real>,
) -> Result<Vec<Value>, String> {
    let mut classes = Vec::new();
    for ((tc, cc), dc) in team.classes.iter().zip(&cert.classes).zip(&design.classes) {
        let p = tc.vehicle.params();
        let mut c = vec![
            ("name", Value::String(tc.name.clone())),
            ("accel_bound", Value::Float(p.accel_bound)),
            ("disturbance_bound", Value::Float(p.disturbance_bound)),
            ("desired_speed_bound", Value::Float(p.desired_speed_bound)),
            ("planner_speed", Value::Float(p.planner_speed)),
            ("sigma", Value::Float(p.sigma)),
            ("gamma", Value::Float(p.gamma)),
        ];
        let g = cc
            .gains
            .ok_or_else(|| format!("class `{}` has no gains to run", tc.name))?;
        c.push(("alpha", Value::Float(g.alpha)));
        c.push(("beta", Value::Float(g.beta)));
        // The Δ_d the held loop's gains and levels are built for (the sim checks
        // that it covers the hold, as the certificate did).
        if let Some(hold) = dc.decision.hold.as_ref().filter(|_| control_rate.is_some()) {
            c.push((
                "design_disturbance_bound",
                Value::Float(hold.design_disturbance),
            ));
        }
        classes.push(table(c));
    }
    Ok(classes)
}

/// The team's `n` vehicles evenly on a circle of `radius`, class after class, each
/// bound for its antipode.
fn circle_vehicles(team: &Team, n: usize, radius: Real) -> Vec<Value> {
    let dim = team.dimension.n() as usize;
    let mut vehicles = Vec::new();
    let mut k = 0usize;
    for tc in &team.classes {
        for _ in 0..tc.count {
            let angle = 2.0 * std::f64::consts::PI * k as Real / n as Real;
            let at = |s: Real| {
                let mut v = vec![
                    Value::Float(s * radius * angle.cos()),
                    Value::Float(s * radius * angle.sin()),
                ];
                v.resize(dim, Value::Float(0.0));
                Value::Array(v)
            };
            vehicles.push(table(vec![
                ("class", Value::String(tc.name.clone())),
                ("start", at(1.0)),
                ("goal", at(-1.0)),
            ]));
            k += 1;
        }
    }
    vehicles
}
