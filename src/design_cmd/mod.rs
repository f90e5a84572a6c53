//! `tether design`: arguments, validation into design-crate types, and printing.

mod certificates_print;
mod inverse;
mod optimise;
mod sweep;

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use tether_design::{
    Analysis, Bound, ClassDecision, ClassParams, ClassRequest, Design, DesignOptions, Dimension,
    GainObjective, GainRequest, GainSource, Gains, HeldFallback, HeldPeakAnalysis, HoldCoverage,
    InverseResult, KktBackend, NoDesign, ParamError, PeakAnalysis, PeakDesign, Shown, SweepAxis,
    SweepRow, Team, TeamClass, TeamReport, TrackingBound, Variant, VehicleClass, Verdict,
    decide_class, design_team, max_planner_speed, min_accel_bound, sweep,
};

use crate::Outcome;
use crate::flags::{BoundArg, VariantArg, chosen_bound, finite_positive};
use crate::table::{Print, Table, in_order, num, num_down, num_up};
use certificates_print::*;
use inverse::*;
use optimise::*;
pub use sweep::MAX_POINTS;
use sweep::*;

const QUANTITIES: &str = "\
Quantities (SI units throughout):
  μ  --accel-bound          bound on the control input ‖u‖, m/s²
  Δ  --disturbance-bound    bound on the disturbance ‖d‖, m/s² (0: none; must be < μ)
  v^d --desired-speed-bound bound on the desired velocity ‖q̇^d‖, m/s (0: fixed goals)
  ρ  --planner-speed        the planner's speed: ‖ṗ − q̇^d‖ < ρ, m/s
  σ, γ                      planner smoothing and deadlock perturbation, m (not in Prop. 3)
  α, β                      the tracker's derivative (1/s) and proportional (1/s²) gains
  λ                         the proof's window δ = λ/α, dimensionless
  v̄ = (μ+Δ)/(2α)            velocity saturation and speed bound (Prop. 1), m/s
  ε̄ = (μ−Δ)/(2β)            position-error saturation, m
  ω = v^d + ρ               bound on the virtual agent's speed, m/s
  ψ                         left side of (9); (9) is ψ < (μ−Δ)/2, m/s²
  ε                         tracking bound (10): ‖q − p‖ < ε at all times, m
  ε_pp                      the peak certificate: ‖q − p‖'s exact worst case in the
                            linear regime, from rest (continuous control), m; from
                            starts ‖q̇(0)‖ ≤ v₀, that plus v₀ sup|h_ed|
  v₀ --initial-speed        the fastest start ‖q̇(0)‖, m/s (0: at rest)
  ω²/(μ−Δ)                  the reversal limit: no causal tracker does better, m
  r, R                      safety and sensing radii, m
  r_p, R_p                  the virtual agents' radii: r + 2ε (r + 3ε sensed), R − 2ε, m
  f  --control-rate         the rate at which (8) is computed and held, Hz (h = 1/f)
  δ_h = h(α(μ+Δ) + β(v̄+ω))  what holding (8) for h adds to the disturbance, m/s²
  Δ_d                       the disturbance bound the gains are designed for (≥ Δ + δ_h)

Verdicts are sound: (9) is checked with outward-rounded interval arithmetic, and
bounds print rounded outward (ε, ψ and radii up; margins down), for the inputs as
parsed to binary64 (the values listed). Exit codes: 0 certified, 1 not certified,
2 bad input (including values outside the supported numeric range).";

/// Arguments of `tether design`.
#[derive(Debug, Args)]
#[command(
    args_conflicts_with_subcommands = true,
    allow_negative_numbers = true,
    after_long_help = QUANTITIES
)]
pub struct DesignArgs {
    #[command(subcommand)]
    command: Option<DesignCommand>,
    /// With no subcommand, `tether design` optimises.
    #[command(flatten)]
    optimise: OptimiseArgs,
}

#[derive(Debug, Subcommand)]
enum DesignCommand {
    /// The gains (α, β, λ) that minimise ε subject to (9), or with `--bound peak` the
    /// gains (α, β) that minimise the peak certificate's ε_pp (the default command).
    #[command(allow_negative_numbers = true, after_long_help = QUANTITIES)]
    Optimise(OptimiseArgs),
    /// Prop. 3 for given gains: v̄, ε̄, ψ, the margin of (9), ε and a verdict.
    #[command(allow_negative_numbers = true, after_long_help = QUANTITIES)]
    Analyse(AnalyseArgs),
    /// The fastest planner speed ρ, or the least acceleration bound μ, for which an
    /// optimal design certifies the sensing radius R.
    #[command(allow_negative_numbers = true, after_long_help = QUANTITIES)]
    Inverse(InverseArgs),
    /// ε* and the least sensing radius over a range of μ or of mass (μ = thrust/m):
    /// the Prop. 3 line of the paper's Fig. 5, and the peak certificate's below it.
    #[command(allow_negative_numbers = true, after_long_help = QUANTITIES)]
    Sweep(SweepArgs),
}

/// One vehicle class from flags.
#[derive(Debug, Args, Default)]
struct ClassArgs {
    /// μ: the bound on the control input ‖u‖, m/s².
    #[arg(long, value_name = "M/S²")]
    accel_bound: Option<f64>,
    /// Δ: the bound on the disturbance ‖d‖, m/s² [default: 0].
    #[arg(long, value_name = "M/S²")]
    disturbance_bound: Option<f64>,
    /// v^d: the bound on the desired velocity ‖q̇^d‖, m/s [default: 0, fixed goals].
    #[arg(long, value_name = "M/S")]
    desired_speed_bound: Option<f64>,
    /// ρ: the planner speed, ‖ṗ − q̇^d‖ < ρ, m/s.
    #[arg(long, value_name = "M/S")]
    planner_speed: Option<f64>,
    /// σ: the planner's smoothing constant, m [default: 1].
    #[arg(long, value_name = "M")]
    sigma: Option<f64>,
    /// γ: the size of the deadlock perturbation η, m [default: 0.05].
    #[arg(long, value_name = "M")]
    gamma: Option<f64>,
}

impl ClassArgs {
    fn any(&self) -> bool {
        [
            self.accel_bound,
            self.disturbance_bound,
            self.desired_speed_bound,
            self.planner_speed,
            self.sigma,
            self.gamma,
        ]
        .iter()
        .any(Option::is_some)
    }

    /// A validated class; `solved_for` names a flag that may be absent because it is
    /// the unknown of an inverse search (a placeholder value is used).
    fn class(&self, solved_for: Option<&str>) -> Result<VehicleClass> {
        let required = |value: Option<f64>, flag: &str, what: &str| match value {
            Some(v) => Ok(v),
            None if solved_for == Some(flag) => Ok(f64::NAN),
            None => bail!("{flag} is required: {what}"),
        };
        let mut params = ClassParams {
            accel_bound: required(
                self.accel_bound,
                "--accel-bound",
                "the acceleration bound μ, m/s²",
            )?,
            disturbance_bound: self.disturbance_bound.unwrap_or(0.0),
            desired_speed_bound: self.desired_speed_bound.unwrap_or(0.0),
            planner_speed: required(
                self.planner_speed,
                "--planner-speed",
                "the planner speed ρ, m/s",
            )?,
            sigma: self.sigma.unwrap_or(tether_design::DEFAULT_SIGMA),
            gamma: self.gamma.unwrap_or(tether_design::DEFAULT_GAMMA),
        };
        // The unknown of an inverse search gets a valid placeholder.
        match solved_for {
            Some("--accel-bound") => params.accel_bound = 4.0 * params.disturbance_bound + 1.0,
            Some("--planner-speed") => params.planner_speed = 1.0,
            _ => {}
        }
        VehicleClass::new(params, "").map_err(flag_error)
    }
}

/// Renames a design-crate field (`accel_bound`) to its flag (`--accel-bound`).
fn flag_error(e: ParamError) -> anyhow::Error {
    let flag = format!("--{}", e.field.replace('_', "-"));
    anyhow::Error::new(ParamError { field: flag, ..e })
}

/// A class outside the supported numeric range is bad input (exit 2): the error
/// names its field, as a flag (`prefix` None) or in a team file (`class[k].`).
fn out_of_range(no: &NoDesign, prefix: Option<&str>) -> Result<()> {
    let NoDesign::OutOfRange {
        field,
        value,
        reason,
    } = no
    else {
        return Ok(());
    };
    let e = ParamError {
        field: field.clone(),
        value: value.clone(),
        reason: reason.clone(),
    };
    Err(match prefix {
        None => flag_error(e),
        Some(prefix) => anyhow::Error::new(ParamError {
            field: format!("{prefix}{field}"),
            ..e
        }),
    })
}

/// Team-level flags.
#[derive(Debug, Args, Default)]
struct TeamArgs {
    /// r: the safety radius, m. Vehicles must stay farther apart than r.
    #[arg(long, value_name = "M")]
    safety_radius: Option<f64>,
    /// R: the sensing (or communication) radius, m. Required by `design inverse`;
    /// elsewhere optional: without it, the least certified R is reported.
    #[arg(long, value_name = "M")]
    sensing_radius: Option<f64>,
    /// n: the dimension of the space, 2 or 3 (for the neighbour bound of Remark 3).
    #[arg(long, value_name = "N", default_value_t = 2)]
    dimension: u8,
    /// How vehicles learn their neighbours: communicated virtual positions
    /// (r_p = r + 2ε) or sensed vehicle positions (r_p = r + 3ε).
    #[arg(long, value_enum, default_value_t = VariantArg::Communicated)]
    variant: VariantArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
enum BackendArg {
    /// faer's sparse LDLᵀ.
    #[default]
    Faer,
    /// clarabel's own sparse LDLᵀ (slightly faster on these tiny programs).
    Qdldl,
}

/// Flags every design command shares.
#[derive(Debug, Args)]
struct CommonArgs {
    /// Print one JSON document on stdout instead of tables.
    #[arg(long)]
    json: bool,
    /// The relative margin kept inside (9): designs satisfy ψ ≤ (1 − margin)(μ−Δ)/2.
    #[arg(long, default_value_t = 1e-6, value_name = "FRACTION")]
    margin: f64,
    /// clarabel's linear-system backend.
    #[arg(long, value_enum, default_value_t = BackendArg::Faer)]
    backend: BackendArg,
}

impl CommonArgs {
    fn options(&self) -> Result<DesignOptions> {
        if !(self.margin > 0.0 && self.margin < 0.5) {
            bail!(
                "invalid `--margin` = {}: the relative margin inside (9) must lie in (0, 0.5); \
                 the default 1e-6 suits almost every use",
                Shown(self.margin)
            );
        }
        Ok(DesignOptions {
            margin: self.margin,
            backend: match self.backend {
                BackendArg::Qdldl => KktBackend::Qdldl,
                BackendArg::Faer => KktBackend::Faer,
            },
            ..DesignOptions::default()
        })
    }
}

/// The control loop's rate.
#[derive(Debug, Args)]
struct ControlArgs {
    /// f: the rate at which the tracker (8) is computed and held between updates
    /// (a zero-order hold), Hz. The design then covers the hold: it is made for the
    /// disturbance bound Δ_d ≥ Δ + δ_h, δ_h = h(α(μ+Δ) + β(v̄+ω)), h = 1/f. Without
    /// it, the control is continuous-time.
    #[arg(long, value_name = "HZ")]
    control_rate: Option<f64>,
}

impl ControlArgs {
    /// The validated rate and its period h = 1/f, s.
    fn rate(&self) -> Result<Option<(f64, f64)>> {
        let Some(f) = self.control_rate else {
            return Ok(None);
        };
        let h = tether_design::control_period(f);
        if !(f.is_finite() && f > 0.0 && h.is_finite() && h > 0.0) {
            bail!(
                "invalid `--control-rate` = {}: the control rate f must be a positive number \
                 of Hz whose period 1/f is a finite number of seconds",
                Shown(f)
            );
        }
        Ok(Some((f, h)))
    }
}

/// How fast the vehicles may start.
#[derive(Debug, Args)]
struct StartArgs {
    /// v₀: the fastest start ‖q̇(0)‖, m/s [default: 0, at rest]; enters the peak
    /// certificate and Prop. 1. With `--bound peak` the gains are designed for it.
    #[arg(long, value_name = "M/S")]
    initial_speed: Option<f64>,
}

impl StartArgs {
    /// The validated v₀, m/s (0 when not given).
    fn initial_speed(&self) -> Result<f64> {
        let v0 = self.initial_speed.unwrap_or(0.0);
        if !(v0.is_finite() && v0 >= 0.0) {
            bail!(
                "invalid `--initial-speed` = {}: the initial-speed bound v₀ must be a finite \
                 number of m/s, zero (at rest) or positive",
                Shown(v0)
            );
        }
        Ok(v0)
    }
}

#[derive(Debug, Args)]
struct OptimiseArgs {
    /// Which certificates may bound ‖q − p‖ and set the team's radii, and so which
    /// gains are optimal: Prop. 3's ε alone, the peak certificates alone, or every
    /// certificate (the better certified of the two optimal designs) [default:
    /// best, or a team file's `bound`].
    #[arg(long, value_enum)]
    bound: Option<BoundArg>,
    /// A team file (TOML): classes, r, R, dimension, variant. Classes with a `gains`
    /// table are analysed at those gains; the others are optimised.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(flatten)]
    class: ClassArgs,
    #[command(flatten)]
    start: StartArgs,
    #[command(flatten)]
    team: TeamArgs,
    #[command(flatten)]
    control: ControlArgs,
    #[command(flatten)]
    common: CommonArgs,
}

#[derive(Debug, Args)]
struct AnalyseArgs {
    /// α: the derivative (velocity) gain of (8), 1/s.
    #[arg(long, value_name = "1/S")]
    alpha: f64,
    /// β: the proportional (position) gain of (8), 1/s².
    #[arg(long, value_name = "1/S²")]
    beta: f64,
    /// λ: the proof's window δ = λ/α. Without it, the λ that suits (α, β) best is
    /// searched, and if (9) fails for every λ that is proven.
    #[arg(long)]
    lambda: Option<f64>,
    /// Δ_d: the disturbance bound the gains and the saturation levels of (8) were
    /// designed for, m/s², when they must cover a --control-rate [default: Δ].
    #[arg(long, value_name = "M/S²", requires = "control_rate")]
    design_disturbance_bound: Option<f64>,
    /// Which certificates may bound ‖q − p‖ and set the team's radii, and so which
    /// gains are optimal: Prop. 3's ε alone, the peak certificates alone, or every
    /// certificate (the better certified of the two optimal designs) [default:
    /// best, or a team file's `bound`].
    #[arg(long, value_enum)]
    bound: Option<BoundArg>,
    #[command(flatten)]
    class: ClassArgs,
    #[command(flatten)]
    start: StartArgs,
    #[command(flatten)]
    team: TeamArgs,
    #[command(flatten)]
    control: ControlArgs,
    #[command(flatten)]
    common: CommonArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Unknown {
    /// The largest planner speed ρ, m/s (for given μ, Δ, v^d, r, R).
    PlannerSpeed,
    /// The least acceleration bound μ, m/s² (for given Δ, v^d, ρ, r, R).
    AccelBound,
}

#[derive(Debug, Args)]
struct InverseArgs {
    /// What to solve for.
    #[arg(long, value_enum)]
    solve_for: Unknown,
    /// Which certificate's bound must fit R: Prop. 3's optimal ε*, the peak
    /// certificate's optimal ε_pp*, or the better certified of the two designs (the
    /// rule of `tether design`). Not `invariant`: the search decides a design per
    /// value it tries, and the invariant set takes about a second each.
    #[arg(long, value_enum, default_value_t = BoundArg::Best)]
    bound: BoundArg,
    #[command(flatten)]
    class: ClassArgs,
    #[command(flatten)]
    start: StartArgs,
    #[command(flatten)]
    team: TeamArgs,
    #[command(flatten)]
    common: CommonArgs,
}

/// The flags a sweep refuses (μ is what it varies, R what it prints, n unused) are
/// kept, to be refused with a reason, but left out of its help.
#[derive(Debug, Args)]
#[command(
    mut_arg("accel_bound", |a| a.hide(true)),
    mut_arg("sensing_radius", |a| a.hide(true)),
    mut_arg("dimension", |a| a.hide(true))
)]
struct SweepArgs {
    /// The acceleration bounds μ to design for, m/s², comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "M/S²,...")]
    accel_bounds: Vec<f64>,
    /// Masses m, kg, comma-separated, with μ = thrust/m.
    #[arg(long, value_delimiter = ',', value_name = "KG,...")]
    masses: Vec<f64>,
    /// A range of masses from FROM to TO kg, with --points points.
    #[arg(long, value_names = ["FROM", "TO"], num_args = 2)]
    mass_range: Option<Vec<f64>>,
    /// A range of acceleration bounds from FROM to TO m/s², with --points points.
    #[arg(long, value_names = ["FROM", "TO"], num_args = 2)]
    accel_range: Option<Vec<f64>>,
    /// Points in a range (at least 2; default 10).
    #[arg(long)]
    points: Option<usize>,
    /// Space range points geometrically instead of evenly.
    #[arg(long)]
    log_spacing: bool,
    /// The force bound c, N, in μ = c/m, for masses (default 25, as in the paper's
    /// Sec. VI).
    #[arg(long, value_name = "N")]
    thrust: Option<f64>,
    #[command(flatten)]
    class: ClassArgs,
    #[command(flatten)]
    start: StartArgs,
    #[command(flatten)]
    team: TeamArgs,
    #[command(flatten)]
    common: CommonArgs,
}

/// Runs `tether design`.
pub fn run(args: DesignArgs) -> Result<Outcome> {
    match args.command {
        None => run_optimise(args.optimise),
        Some(DesignCommand::Optimise(a)) => run_optimise(a),
        Some(DesignCommand::Analyse(a)) => run_analyse(a),
        Some(DesignCommand::Inverse(a)) => run_inverse(a),
        Some(DesignCommand::Sweep(a)) => run_sweep(a),
    }
}

/// A one-class team from flags, when a safety radius is given.
fn team_from_flags(
    class: VehicleClass,
    gains: Option<(f64, f64, Option<f64>)>,
    team: &TeamArgs,
    initial_speed: f64,
) -> Result<Option<Team>> {
    let Some(r) = team.safety_radius else {
        if team.sensing_radius.is_some() {
            bail!("--sensing-radius needs --safety-radius (r, m) to be checked");
        }
        return Ok(None);
    };
    let dimension = Dimension::try_from(team.dimension)
        .map_err(|e| anyhow::anyhow!("invalid `--dimension` = {}: {e}", team.dimension))?;
    let class = TeamClass {
        name: "class-0".into(),
        count: 1,
        vehicle: class,
        gains,
        design_disturbance: None,
        initial_speed,
    };
    let team = Team::new(
        r,
        team.sensing_radius,
        dimension,
        team.variant.into(),
        vec![class],
    )
    .map_err(flag_error)?;
    Ok(Some(team))
}

/// One class's answer as JSON: the request's class, start, bound and rate, and
/// the class decision itself.
#[derive(Serialize)]
struct ClassJson<'a> {
    command: &'a str,
    class: ClassParams,
    /// v₀, the initial-speed bound, m/s (present when not 0).
    #[serde(skip_serializing_if = "is_zero")]
    initial_speed: f64,
    /// f, Hz, for a held loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    control_rate: Option<f64>,
    /// Which certificates may bound ‖q − p‖.
    bound: Bound,
    certified: bool,
    #[serde(flatten)]
    decision: &'a ClassDecision,
}

#[derive(Serialize)]
struct TeamJson<'a> {
    command: &'a str,
    certified: bool,
    /// f, Hz, when the team was designed for a control rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    control_rate: Option<f64>,
    team: &'a TeamReport,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn print_json(value: &impl Serialize) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

fn outcome(certified: bool) -> Outcome {
    if certified {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    }
}

/// Said once, under a certified verdict: what the certificate is about.
const BINARY64: &str = "certified for the binary64 values listed (the inputs as parsed, the \
                        gains in full); bounds print rounded outward";

/// How a team is to be designed: the hold, and Δ_d of given gains.
struct TeamControl {
    rate: Option<(f64, f64)>,
    design_disturbance: Option<f64>,
}
