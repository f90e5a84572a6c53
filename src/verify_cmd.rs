//! `tether verify certificate`: every proof obligation behind the guarantee, as
//! interval certificates, with their verdicts.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use tether_design::{ClassParams, Dimension, EpsilonSource, Shown, Team, TeamClass, VehicleClass};
use tether_verify::certificate::{Request, TeamCertificate, certify};
use tether_verify::class::{ClassBox, Settings};
use tether_verify::obligation::Status;

use crate::Outcome;
use crate::flags::{BoundArg, RangeArg, VariantArg, chosen_bound, finite_positive};
use crate::table::{Table, num_down, num_up};

const OBLIGATIONS: &str = "\
Obligations, per class: input-bound (8), prop1-speed-invariance (Prop. 1), \
prop3-window-integral, prop3-psi, condition-9, prop3-ultimate-bound, \
prop3-transient-bound, prop3-epsilon (Prop. 3, (9), (10)), prop3-closed-form; the \
peak certificate peak-closed-form, peak-linear-regime (PEAK.md) and, with a control \
rate, peak-sampled; with --invariant-set or --bound invariant, invariant-set; the planner's \
barrier-vanishes, barrier-grows (2), gradient-antisymmetric (3), planner-speed, \
perturbation-perpendicular (7), lyapunov-decrease (Prop. 4); for the team: \
sensing-radius, radii-rule, virtual-radii. Each is decided by interval \
branch-and-bound over its domain: certified (with its least margin), violated (with \
a witness point) or inconclusive (the budget ran out). The book's chapter \
`verify.md` states each one.

Ranges: any class flag takes a value (5), a range (4.75..5.25) or a centre and a \
half-width (5±5%, 5+-5%, 5±0.25). The controller is built for the worst case (least \
μ, largest Δ) and every obligation is decided for every value in the box.

Certificates of ε: Prop. 3's obligations, the peak certificate, the held loop's \
peak certificate and (asked for) the invariant-set certificate each prove a bound on \
‖q − p‖; a class needs one that holds in full among those --bound admits (best: all but \
the invariant set; invariant: the invariant set alone) and takes the least. Exit: 0 the guarantee is certified; 1 an obligation it needs is \
violated or inconclusive (which, and why); 2 bad input.";

/// Arguments of `tether verify`: a subcommand, or `tether verify SCENARIO.toml
/// --cases K` for `tether verify search`.
#[derive(Debug, Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_long_help = "`tether verify SCENARIO.toml --cases K ...` is `tether verify search \
SCENARIO.toml --cases K ...` (see `tether verify search --help`)."
)]
pub struct VerifyArgs {
    #[command(subcommand)]
    command: Option<VerifyCommand>,
    #[command(flatten)]
    search: crate::verify_search_cmd::SearchArgs,
}

#[derive(Debug, Subcommand)]
enum VerifyCommand {
    /// Every proof obligation of a class or team (Props. 1, 3, 4, (8)-(10), the
    /// barrier and the radii) as an interval certificate, with its verdict.
    #[command(allow_negative_numbers = true, after_long_help = OBLIGATIONS)]
    Certificate(Box<CertificateArgs>),
    /// The certified ε against the control rate, per class of a team: Prop. 3 with
    /// the hold's excess δ_h, and the held loop's peak certificate at the
    /// peak-optimal and at Prop. 3's gains, from continuous time down to the rate
    /// where no certificate holds.
    Rates(RatesArgs),
    /// A property-test campaign: K random cases of a certified team that try to
    /// break every guarantee, the worst ratio to each bound, and each failure
    /// shrunk to a scenario file (also `tether verify SCENARIO.toml --cases K`).
    #[command(after_long_help = crate::verify_search_cmd::SEARCH_HELP)]
    Search(Box<crate::verify_search_cmd::SearchCommandArgs>),
}

/// Arguments of `tether verify rates`.
#[derive(Debug, Args)]
struct RatesArgs {
    /// A team file (as for `tether design --config`).
    #[arg(long, value_name = "TEAM.toml")]
    config: PathBuf,
    /// The control rates, Hz.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "HZ,...",
        default_value = "1000,500,200,100,50,20,10,5,2,1"
    )]
    rates: Vec<f64>,
    /// Print one JSON document on stdout instead of tables.
    #[arg(long)]
    json: bool,
}

/// Arguments of `tether verify certificate`.
#[derive(Debug, Args)]
struct CertificateArgs {
    /// A team file (as for `tether design --config`); its classes' gains are used
    /// where given, else the optimal design.
    #[arg(long, value_name = "TEAM.toml", conflicts_with_all = [
        "accel_bound", "disturbance_bound", "desired_speed_bound", "planner_speed",
        "sigma", "gamma", "alpha", "beta", "lambda", "safety_radius"
    ])]
    config: Option<PathBuf>,
    /// A scenario file (as for `tether sim`): its classes with the gains it runs
    /// (given, or optimal for its control rate), its radii, and its start checked
    /// against the hypotheses of Props. 1 and 4.
    #[arg(long, value_name = "SCENARIO.toml", conflicts_with_all = [
        "config", "accel_bound", "disturbance_bound", "desired_speed_bound", "planner_speed",
        "sigma", "gamma", "alpha", "beta", "lambda", "safety_radius", "sensing_radius",
        "control_rate"
    ])]
    scenario: Option<PathBuf>,
    /// μ: the bound on ‖u‖, m/s² (a value or a range).
    #[arg(long, value_name = "M/S²", allow_hyphen_values = true)]
    accel_bound: Option<RangeArg>,
    /// Δ: the bound on ‖d‖, m/s² [default: 0].
    #[arg(long, value_name = "M/S²", allow_hyphen_values = true)]
    disturbance_bound: Option<RangeArg>,
    /// v^d: the bound on ‖q̇^d‖, m/s [default: 0].
    #[arg(long, value_name = "M/S", allow_hyphen_values = true)]
    desired_speed_bound: Option<RangeArg>,
    /// ρ: the planner speed, m/s.
    #[arg(long, value_name = "M/S", allow_hyphen_values = true)]
    planner_speed: Option<RangeArg>,
    /// σ: the planner's smoothing constant, m [default: 1].
    #[arg(long, value_name = "M")]
    sigma: Option<f64>,
    /// γ: the deadlock perturbation's size, m [default: 0.05].
    #[arg(long, value_name = "M")]
    gamma: Option<f64>,
    /// r: the safety radius, m (required without --config).
    #[arg(long, value_name = "M")]
    safety_radius: Option<f64>,
    /// R: the sensing radius, m [default: the least the certificate proves, plus
    /// 0.1 %].
    #[arg(long, value_name = "M")]
    sensing_radius: Option<f64>,
    /// n: the dimension, 2 or 3.
    #[arg(long, value_name = "N", default_value_t = 2)]
    dimension: u8,
    /// How vehicles learn their neighbours.
    #[arg(long, value_enum, default_value_t = VariantArg::Communicated)]
    variant: VariantArg,
    /// Given α, 1/s (with --beta; else the optimal design).
    #[arg(long, value_name = "1/S", requires = "beta")]
    alpha: Option<f64>,
    /// Given β, 1/s².
    #[arg(long, value_name = "1/S²", requires = "alpha")]
    beta: Option<f64>,
    /// Given λ [default: the best for α, β].
    #[arg(long, requires = "alpha")]
    lambda: Option<f64>,
    /// The most cells each branch-and-bound may examine.
    #[arg(long, value_name = "CELLS", default_value_t = 100_000)]
    budget: u64,
    /// The half-width of the box of goal offsets p_i − q_i^d in Prop. 4's
    /// obligation, m [default: R_p].
    #[arg(long, value_name = "M")]
    goal_offset: Option<f64>,
    /// The control rate, Hz: the tracker is computed every 1/F s and held, and the
    /// certificate adds the held loop's own peak certificate (a scenario brings its
    /// own rate).
    #[arg(long, value_name = "HZ")]
    control_rate: Option<f64>,
    /// Which certificates may bound ‖q − p‖, and so which gains are optimal
    /// [default: best, or a team file's `bound`; a scenario brings its own].
    #[arg(long, value_enum)]
    bound: Option<BoundArg>,
    /// Skip the optimality bound (a proven lower bound on the least ε).
    #[arg(long)]
    no_optimality: bool,
    /// Evaluate and report the invariant-set certificate of ε (invariant-set): a
    /// quadratic set the saturated tracker cannot leave, for gains whose linear
    /// regime does not reach (a float search, then interval branch-and-bound: about a
    /// second per class). It bounds ε only under --bound invariant, which evaluates it
    /// without this flag.
    #[arg(long)]
    invariant_set: bool,
    /// Print one JSON document on stdout instead of tables.
    #[arg(long)]
    json: bool,
}

/// Runs `tether verify`.
pub fn run(args: VerifyArgs) -> Result<Outcome> {
    match args.command {
        Some(VerifyCommand::Certificate(a)) => run_certificate(*a),
        Some(VerifyCommand::Rates(a)) => run_rates(a),
        Some(VerifyCommand::Search(a)) => crate::verify_search_cmd::run_command(*a),
        None => crate::verify_search_cmd::run(args.search),
    }
}

/// A class box from flags, validated at both of its corners.
fn class_from_flags(a: &CertificateArgs) -> Result<(ClassBox, ClassParams)> {
    let zero = RangeArg { lo: 0.0, hi: 0.0 };
    let Some(mu) = a.accel_bound else {
        bail!("--accel-bound is required (without --config): the acceleration bound μ, m/s²")
    };
    let Some(rho) = a.planner_speed else {
        bail!("--planner-speed is required (without --config): the planner speed ρ, m/s")
    };
    let delta = a.disturbance_bound.unwrap_or(zero);
    let vd = a.desired_speed_bound.unwrap_or(zero);
    let sigma = a.sigma.unwrap_or(tether_design::DEFAULT_SIGMA);
    let gamma = a.gamma.unwrap_or(tether_design::DEFAULT_GAMMA);
    let at = |pick: fn(&RangeArg) -> f64| ClassParams {
        accel_bound: pick(&mu),
        disturbance_bound: pick(&delta),
        desired_speed_bound: pick(&vd),
        planner_speed: pick(&rho),
        sigma,
        gamma,
    };
    // Both corners must be valid classes (so is every point between).
    for (corner, params) in [("lower", at(|r| r.lo)), ("upper", at(|r| r.hi))] {
        VehicleClass::new(params, "").map_err(|e| {
            anyhow::anyhow!(
                "invalid `--{}` at the {corner} end of its range: {}",
                e.field.replace('_', "-"),
                e.reason
            )
        })?;
    }
    if delta.hi >= mu.lo {
        bail!(
            "invalid ranges: the largest Δ ({}) must stay below the least μ ({}), m/s²",
            delta.hi,
            mu.lo
        );
    }
    let b = ClassBox {
        accel_bound: mu.interval(),
        disturbance_bound: delta.interval(),
        desired_speed_bound: vd.interval(),
        planner_speed: rho.interval(),
        sigma,
        gamma,
    };
    Ok((b, at(RangeArg::centre)))
}

fn run_certificate(a: CertificateArgs) -> Result<Outcome> {
    let mut start = Vec::new();
    let mut initial_speed = 0.0;
    let mut radii_epsilon = None;
    let mut bound = chosen_bound(a.bound, None);
    let mut control_step = match a.control_rate {
        Some(f) => Some(tether_design::control_period(finite_positive(
            "--control-rate",
            f,
            "the control rate (Hz)",
        )?)),
        None => None,
    };
    let (team, boxes, source) = match (&a.config, &a.scenario) {
        (Some(path), _) => {
            let team = Team::load(path)?;
            bound = chosen_bound(a.bound, team.bound);
            let n = team.classes.len();
            (team, vec![None; n], path.display().to_string())
        }
        (None, Some(path)) => {
            let scenario = tether_sim::Scenario::load(path)?;
            control_step = control_step.or(Some(tether_design::control_period(
                scenario.file.control_rate,
            )));
            let st = tether_verify::scenario::scenario_team(&scenario)?;
            start = st.obligations;
            initial_speed = st.initial_speed;
            radii_epsilon = Some(st.epsilon);
            bound = scenario.file.bound;
            let n = st.team.classes.len();
            (st.team, vec![None; n], path.display().to_string())
        }
        (None, None) => {
            let (b, centre) = class_from_flags(&a)?;
            let Some(r) = a.safety_radius else {
                bail!("--safety-radius is required (without --config): r, m")
            };
            finite_positive("--safety-radius", r, "the safety radius r (m)")?;
            if let Some(big_r) = a.sensing_radius {
                finite_positive("--sensing-radius", big_r, "the sensing radius R (m)")?;
            }
            let gains = match (a.alpha, a.beta) {
                (Some(alpha), Some(beta)) => {
                    finite_positive("--alpha", alpha, "α (1/s)")?;
                    finite_positive("--beta", beta, "β (1/s²)")?;
                    if let Some(l) = a.lambda {
                        finite_positive("--lambda", l, "λ")?;
                    }
                    Some((alpha, beta, a.lambda))
                }
                _ => None,
            };
            let dimension = Dimension::try_from(a.dimension)
                .map_err(|e| anyhow::anyhow!("invalid `--dimension` = {}: {e}", a.dimension))?;
            let class = TeamClass {
                name: "class-0".into(),
                count: 1,
                vehicle: VehicleClass::new(centre, "")?,
                gains,
                design_disturbance: None,
                initial_speed: 0.0,
            };
            let team = Team::new(
                r,
                a.sensing_radius,
                dimension,
                a.variant.into(),
                vec![class],
            )?;
            (team, vec![Some(b)], "flags".to_owned())
        }
    };
    if a.budget == 0 {
        bail!("invalid `--budget` = 0: at least one cell is needed");
    }
    if let Some(l) = a.goal_offset {
        finite_positive("--goal-offset", l, "the goal-offset half-width (m)")?;
    }
    let request = Request {
        boxes,
        settings: Settings {
            budget: a.budget,
            ..Settings::default()
        },
        goal_offset: a.goal_offset,
        optimality: !a.no_optimality,
        start,
        control_step,
        initial_speed,
        radii_epsilon,
        invariant_set: a.invariant_set,
        bound,
    };
    let spinner =
        crate::spinner::Spinner::start("deciding the obligations (interval branch-and-bound)");
    let cert = certify(&team, &request);
    drop(spinner);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&cert)?);
    } else {
        print!("{}", render(&cert, &source));
    }
    Ok(if cert.certified {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}

fn range(lo: f64, hi: f64) -> String {
    if lo == hi {
        Shown(lo).to_string()
    } else {
        format!("[{}, {}]", Shown(lo), Shown(hi))
    }
}

fn result_cell(status: &Status, value: Option<f64>) -> String {
    match status {
        Status::Certified { margin, .. } => match value {
            Some(v) if *margin > 0.0 => {
                format!("≤ {}, margin {}", num_up(v, 7), num_down(*margin, 3))
            }
            Some(v) => format!("≤ {}", num_up(v, 7)),
            None if *margin > 0.0 => format!("margin {}", num_down(*margin, 3)),
            None => "holds".into(),
        },
        Status::Violated { .. } => "FAILS".into(),
        Status::Inconclusive { .. } => "undecided".into(),
    }
}

/// The certificate as tables.
fn render(cert: &TeamCertificate, source: &str) -> String {
    let mut out = String::new();
    let t = &cert.team;
    let _ = writeln!(
        out,
        "certificate ({source}): r = {} m, R = {}, {}, n = {}, budget {} cells per obligation",
        Shown(t.safety_radius),
        match (t.sensing_radius, t.sensing_radius_used) {
            (Some(r), _) => format!("{} m", Shown(r)),
            (None, Some(r)) => format!(
                "{} m (none given: the least proven plus {} %)",
                num_up(r, 6),
                100.0 * tether_verify::certificate::DEFAULT_ROOM
            ),
            (None, None) => "not given".into(),
        },
        match t.variant {
            tether_design::Variant::Communicated => "communicated",
            tether_design::Variant::Sensed => "sensed",
        },
        t.dimension,
        t.budget
    );
    let mut failures = Vec::new();
    for c in &cert.classes {
        let p = &c.params;
        let _ = writeln!(
            out,
            "\nclass {}: μ = {}, Δ = {} m/s², v^d = {}, ρ = {} m/s, σ = {}, γ = {} m",
            c.name,
            range(p.accel_bound.lo, p.accel_bound.hi),
            range(p.disturbance_bound.lo, p.disturbance_bound.hi),
            range(p.desired_speed_bound.lo, p.desired_speed_bound.hi),
            range(p.planner_speed.lo, p.planner_speed.hi),
            Shown(p.sigma),
            Shown(p.gamma),
        );
        if let (Some(g), Some(l)) = (c.gains, c.levels) {
            let source = match c.source {
                tether_design::GainSource::Optimal => "optimal",
                tether_design::GainSource::Given => "given",
                tether_design::GainSource::GivenBestLambda => "given, best λ",
            };
            let _ = writeln!(
                out,
                "gains ({source}): α = {} 1/s, β = {} 1/s², λ = {}; levels v̄ = {} m/s, ε̄ = {} m",
                Shown(g.alpha),
                Shown(g.beta),
                Shown(g.lambda),
                Shown(l.speed_bound),
                Shown(l.error_saturation)
            );
        }
        out.push_str(&table(
            &c.obligations,
            &mut failures,
            Some(&c.name),
            c.epsilon_from,
        ));
        if let (Some(e), Some(from)) = (c.epsilon, c.epsilon_from) {
            let _ = writeln!(
                out,
                "certified ε = {} m, from {} (the least of those that hold)",
                num_up(e, 7),
                from.label()
            );
        }
        if let Some(o) = &c.optimality {
            let _ = writeln!(
                out,
                "optimality: Prop. 3's ε = {} m is within {} % of the least Prop. 3 allows for this \
                 class (≥ {} m, {} cells)",
                num_up(o.epsilon, 6),
                num_up(100.0 * o.gap, 2),
                num_down(o.lower_bound, 6),
                o.cells
            );
        }
    }
    if !cert.team_obligations.is_empty() {
        out.push_str("\nteam\n");
        out.push_str(&table(&cert.team_obligations, &mut failures, None, None));
    }
    let total = cert.obligations().count();
    let (notes, failures): (Vec<String>, Vec<String>) =
        failures.into_iter().partition(|f| f.starts_with("note: "));
    out.push('\n');
    if cert.certified {
        let _ = writeln!(
            out,
            "certified: every obligation the guarantee needs holds ({total} decided), ε ≤ {} m",
            cert.epsilon.map_or("?".into(), |e| num_up(e, 6))
        );
    } else {
        let _ = writeln!(
            out,
            "not certified: {} of {total} obligations do not hold",
            failures.len()
        );
        if cert.team_obligations.is_empty() {
            let _ = writeln!(
                out,
                "  the team obligations and the planner's need a certified ε for every class"
            );
        }
        for f in failures {
            let _ = writeln!(out, "  {f}");
        }
    }
    for n in notes {
        let _ = writeln!(out, "  {n}");
    }
    out
}

fn table(
    obligations: &[tether_verify::obligation::Obligation],
    failures: &mut Vec<String>,
    class: Option<&str>,
    epsilon_from: Option<EpsilonSource>,
) -> String {
    let mut t = Table::with_header(&["obligation", "ref", "verdict", "result", "cells"]);
    for o in obligations {
        let cells = match &o.status {
            Status::Certified { cells, .. } => cells.to_string(),
            Status::Violated { .. } | Status::Inconclusive { .. } => String::new(),
        };
        t.row(&[
            o.name.to_string(),
            o.reference.to_string(),
            o.status.word().to_string(),
            result_cell(&o.status, o.value),
            cells,
        ]);
        let who = class.map_or("team".to_owned(), |c| format!("class {c}"));
        // A failing certificate of ε is a note when another one holds.
        let who = match (o.epsilon_certificate(), epsilon_from) {
            (Some(group), Some(from)) if group != from => format!(
                "note: {who} ({} certificate, not needed: ε comes from {})",
                group.short_label(),
                from.short_label()
            ),
            _ => who,
        };
        match &o.status {
            Status::Violated { witness, reason } => failures.push(format!(
                "{who}, {} {}: violated: {reason}{}",
                o.name,
                o.reference,
                if witness.is_empty() {
                    String::new()
                } else {
                    let named: Vec<String> = if witness.len() == o.domain.len() {
                        o.domain
                            .iter()
                            .zip(witness)
                            .map(|(c, w)| format!("{} = {}", c.name, Shown(*w)))
                            .collect()
                    } else {
                        witness.iter().map(|w| Shown(*w).to_string()).collect()
                    };
                    format!(" (witness: {})", named.join(", "))
                }
            )),
            Status::Inconclusive { reason, .. } => failures.push(format!(
                "{who}, {} {}: inconclusive: {reason}",
                o.name, o.reference
            )),
            Status::Certified { .. } => {}
        }
    }
    t.render()
}

fn run_rates(a: RatesArgs) -> Result<Outcome> {
    let team = Team::load(&a.config)?;
    for &f in &a.rates {
        finite_positive("--rates", f, "every control rate (Hz)")?;
    }
    let spinner = crate::spinner::Spinner::start(&format!(
        "certifying {} class(es) at {} control rate(s)",
        team.classes.len(),
        a.rates.len()
    ));
    let curves: Vec<(String, Vec<tether_verify::rates::RatePoint>)> = team
        .classes
        .iter()
        .map(|c| {
            (
                c.name.clone(),
                tether_verify::rates::rate_curve(&c.vehicle, &a.rates),
            )
        })
        .collect();
    drop(spinner);
    let all = curves
        .iter()
        .all(|(_, curve)| curve.iter().all(|p| p.best().is_some()));
    if a.json {
        let doc: Vec<serde_json::Value> = curves
            .iter()
            .map(|(name, curve)| serde_json::json!({ "class": name, "curve": curve }))
            .collect();
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let cell = |x: Option<f64>| x.map_or("—".to_owned(), |e| num_up(e, 5));
        for (name, curve) in &curves {
            println!("class {name}: certified ε (m) against the control rate");
            let mut t = Table::with_header(&[
                "rate (Hz)",
                "Prop. 3 + δ_h",
                "peak, peak gains",
                "peak, Prop. 3 gains",
                "best",
            ]);
            for p in curve {
                t.row(&[
                    p.rate
                        .map_or("continuous".to_owned(), |r| Shown(r).to_string()),
                    cell(p.prop3_held),
                    cell(p.peak_held),
                    cell(p.peak_held_prop3_gains),
                    cell(p.best()),
                ]);
            }
            print!("{}", t.render());
            if let Some(p) = curve.iter().find(|p| p.best().is_none()) {
                println!(
                    "no certificate holds at {} Hz",
                    p.rate
                        .map_or("continuous".to_owned(), |r| Shown(r).to_string())
                );
            }
            println!();
        }
    }
    Ok(if all {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}
