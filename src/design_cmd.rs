//! `tether design`: arguments, validation into design-crate types, and printing.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use tether_design::{
    Analysis, ClassParams, Design, DesignOptions, Dimension, GainSource, Gains, HoldCoverage,
    InverseResult, KktBackend, NoDesign, ParamError, SampledDesign, Shown, SweepAxis, SweepRow,
    Team, TeamClass, TeamReport, Variant, VehicleClass, Verdict, analyse, analyse_best_lambda,
    design_team, max_planner_speed, min_accel_bound, optimise, optimise_sampled, sweep,
};

use crate::Outcome;
use crate::table::{Print, Table, in_order, num, num_down, num_up};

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
    /// The gains (α, β, λ) that minimise ε subject to (9) (the default).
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
    /// the Prop. 3 line of the paper's Fig. 5.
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
enum VariantArg {
    #[default]
    Communicated,
    Sensed,
}

impl From<VariantArg> for Variant {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Communicated => Variant::Communicated,
            VariantArg::Sensed => Variant::Sensed,
        }
    }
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
        let h = 1.0 / f;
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

#[derive(Debug, Args)]
struct OptimiseArgs {
    /// A team file (TOML): classes, r, R, dimension, variant. Classes with a `gains`
    /// table are analysed at those gains; the others are optimised.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(flatten)]
    class: ClassArgs,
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
    #[command(flatten)]
    class: ClassArgs,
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
    #[command(flatten)]
    class: ClassArgs,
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

fn finite_positive(flag: &str, value: f64, what: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        bail!(
            "invalid `{flag}` = {}: {what} must be a finite positive number",
            Shown(value)
        )
    }
}

/// A one-class team from flags, when a safety radius is given.
fn team_from_flags(
    class: VehicleClass,
    gains: Option<(f64, f64, Option<f64>)>,
    team: &TeamArgs,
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

/// The hold a design covers, for JSON.
#[derive(Serialize)]
struct ControlJson {
    /// f, Hz.
    control_rate: f64,
    /// h = 1/f, s.
    control_step: f64,
    /// Δ_d, m/s².
    design_disturbance: f64,
    /// δ_h, rounded up, m/s².
    hold_excess: f64,
    /// Whether Δ + δ_h ≤ Δ_d holds (soundly).
    covered: bool,
    /// How many designs the fixed point took (optimised designs).
    #[serde(skip_serializing_if = "Option::is_none")]
    iterations: Option<u32>,
}

impl ControlJson {
    fn new(rate: f64, cover: &HoldCoverage, iterations: Option<u32>) -> Self {
        Self {
            control_rate: rate,
            control_step: cover.control_step,
            design_disturbance: cover.design_disturbance,
            hold_excess: cover.hold_excess,
            covered: cover.covered,
            iterations,
        }
    }
}

#[derive(Serialize)]
struct ClassDesignJson<'a> {
    command: &'a str,
    class: &'a ClassParams,
    certified: bool,
    /// Present for a control loop with a rate: the hold and its coverage.
    #[serde(skip_serializing_if = "Option::is_none")]
    control: Option<ControlJson>,
    design: Option<&'a Analysis>,
    no_design: Option<&'a NoDesign>,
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

fn run_optimise(a: OptimiseArgs) -> Result<Outcome> {
    let opts = a.common.options()?;
    let rate = a.control.rate()?;
    let control = TeamControl {
        rate,
        design_disturbance: None,
    };
    if let Some(path) = &a.config {
        if a.class.any() || a.team.safety_radius.is_some() || a.team.sensing_radius.is_some() {
            bail!(
                "--config gives the whole team: drop the class and radius flags, or drop --config"
            );
        }
        let team = Team::load(path)?;
        return report_team("optimise", &team, &opts, &control, true, a.common.json);
    }
    let class = a
        .class
        .class(None)
        .map_err(|e| anyhow::anyhow!("{e} (or give a team file with --config)"))?;
    if let Some(team) = team_from_flags(class, None, &a.team)? {
        return report_team("optimise", &team, &opts, &control, false, a.common.json);
    }
    // Continuous control is the sampled design at h = 0 in all but its iterations;
    // it stays the plain optimiser, so that its output is unchanged.
    let result: Result<(Design, Option<SampledDesign>), NoDesign> = match rate {
        None => optimise(&class, &opts).map(|d| (d, None)),
        Some((_, h)) => optimise_sampled(&class, &opts, h).map(|s| (s.design.clone(), Some(s))),
    };
    if let Err(no) = &result {
        out_of_range(no, None)?;
    }
    let (analysis, no_design) = match &result {
        Ok((d, _)) => (Some(&d.analysis), None),
        Err(no) => (None, Some(no)),
    };
    let cover = match (&result, rate) {
        (Ok((d, Some(s))), Some((_, h))) => Some(HoldCoverage::of(
            &class,
            s.design_disturbance,
            (d.analysis.gains.alpha, d.analysis.gains.beta),
            h,
        )),
        _ => None,
    };
    let certified = analysis.is_some_and(|a| a.verdict.is_certified())
        && cover.as_ref().is_none_or(|c| c.covered);
    if a.common.json {
        let iterations = result
            .as_ref()
            .ok()
            .and_then(|(_, s)| s.as_ref())
            .map(|s| s.iterations);
        print_json(&ClassDesignJson {
            command: "optimise",
            class: class.params(),
            certified,
            control: rate
                .zip(cover.as_ref())
                .map(|((f, _), c)| ControlJson::new(f, c, iterations)),
            design: analysis,
            no_design,
        })?;
        return Ok(outcome(certified));
    }
    print_class_header("Optimal design", "class-0", &class);
    match &result {
        Ok((d, _)) => {
            let hold = rate.map(|(f, _)| f).zip(cover.as_ref());
            print_analysis(&d.analysis, Some(d), hold);
            if certified {
                println!("{BINARY64}");
            }
        }
        Err(no) => println!("not certified: {}", no.reason()),
    }
    println!("\nGive --safety-radius (and --sensing-radius) for r_p, R_p and the least R.");
    Ok(outcome(certified))
}

fn run_analyse(a: AnalyseArgs) -> Result<Outcome> {
    let opts = a.common.options()?;
    let class = a.class.class(None)?;
    let rate = a.control.rate()?;
    finite_positive("--alpha", a.alpha, "the derivative gain α (1/s)")?;
    finite_positive("--beta", a.beta, "the proportional gain β (1/s²)")?;
    if let Some(l) = a.lambda {
        finite_positive("--lambda", l, "the window λ")?;
    }
    // Δ_d: what the gains and the saturation levels of (8) were designed for.
    let design_disturbance = a
        .design_disturbance_bound
        .unwrap_or(class.disturbance_bound());
    let designed = class
        .with_disturbance_bound(design_disturbance)
        .map_err(|e| {
            flag_error(ParamError {
                field: "design_disturbance_bound".into(),
                ..e
            })
        })?;
    let control = TeamControl {
        rate,
        design_disturbance: a.design_disturbance_bound,
    };
    if let Some(team) = team_from_flags(class, Some((a.alpha, a.beta, a.lambda)), &a.team)? {
        return report_team("analyse", &team, &opts, &control, false, a.common.json);
    }
    let analysis = match a.lambda {
        Some(lambda) => analyse(
            &designed,
            Gains::new(a.alpha, a.beta, lambda).map_err(flag_error)?,
        ),
        None => analyse_best_lambda(&designed, a.alpha, a.beta, &opts),
    };
    let cover =
        rate.map(|(_, h)| HoldCoverage::of(&class, design_disturbance, (a.alpha, a.beta), h));
    let certified = analysis.verdict.is_certified() && cover.as_ref().is_none_or(|c| c.covered);
    if a.common.json {
        print_json(&ClassDesignJson {
            command: "analyse",
            class: class.params(),
            certified,
            control: rate
                .zip(cover.as_ref())
                .map(|((f, _), c)| ControlJson::new(f, c, None)),
            design: Some(&analysis),
            no_design: None,
        })?;
        return Ok(outcome(certified));
    }
    print_class_header("Analysis of given gains", "class-0", &class);
    print_analysis(&analysis, None, rate.map(|(f, _)| f).zip(cover.as_ref()));
    if certified {
        println!("{BINARY64}");
    }
    Ok(outcome(certified))
}

fn report_team(
    command: &str,
    team: &Team,
    opts: &DesignOptions,
    control: &TeamControl,
    from_file: bool,
    json: bool,
) -> Result<Outcome> {
    let report = match control.rate {
        None => design_team(team, opts),
        Some((_, h)) => TeamReport::held(team, opts, h, &[control.design_disturbance]),
    };
    for (k, class) in report.classes.iter().enumerate() {
        if let Some(no) = &class.no_design {
            out_of_range(
                no,
                from_file
                    .then_some(&format!("class[{k}]."))
                    .map(String::as_str),
            )?;
        }
    }
    let certified = report.verdict.is_certified();
    if json {
        print_json(&TeamJson {
            command,
            certified,
            control_rate: control.rate.map(|(f, _)| f),
            team: &report,
        })?;
        return Ok(outcome(certified));
    }
    for (class, entry) in report.classes.iter().zip(&team.classes) {
        let title = match class.source {
            GainSource::Optimal => "Optimal design",
            GainSource::Given => "Analysis of given gains",
            GainSource::GivenBestLambda => "Analysis of given gains (best λ)",
        };
        print_class_header(title, &class.name, &entry.vehicle);
        match &class.analysis {
            Some(a) => {
                let hold = control.rate.map(|(f, _)| f).zip(class.hold.as_ref());
                print_analysis(a, None, hold);
                // A class that fails only its hold says so under its verdict.
                if a.verdict.is_certified() && !class.verdict.is_certified() {
                    println!(
                        "class verdict: NOT certified: {}",
                        class.verdict.reason().unwrap_or("")
                    );
                }
            }
            None => println!("not certified: {}", class.verdict.reason().unwrap_or("")),
        }
        println!();
    }
    print_team(&report);
    Ok(outcome(certified))
}

fn print_class_header(title: &str, name: &str, class: &VehicleClass) {
    let p = class.params();
    println!(
        "{title}: class `{name}`\n  μ = {} m/s², Δ = {} m/s², v^d = {} m/s, ρ = {} m/s (ω = {} m/s)\n",
        Shown(p.accel_bound),
        Shown(p.disturbance_bound),
        Shown(p.desired_speed_bound),
        Shown(p.planner_speed),
        Shown(class.virtual_speed_bound())
    );
}

/// Prop. 3's quantities at the gains of `a`; `hold`, for a control rate, is the
/// rate f (Hz) and the coverage of its hold (then the quantities are those of the
/// design for Δ_d).
fn print_analysis(a: &Analysis, design: Option<&Design>, hold: Option<(f64, &HoldCoverage)>) {
    let d = if hold.is_some() { "Δ_d" } else { "Δ" };
    let mut t = Table::with_header(&["quantity", "", "value", "unit"]);
    let g = &a.gains;
    // The gains are what the controller uses: in full, so that the certificate is
    // about the numbers printed.
    t.row(&["α", "derivative gain", &Shown(g.alpha).to_string(), "1/s"]);
    t.row(&["β", "proportional gain", &Shown(g.beta).to_string(), "1/s²"]);
    t.row(&[
        "λ",
        "proof window, δ = λ/α",
        &Shown(g.lambda).to_string(),
        "-",
    ]);
    if let Some((_, cover)) = hold {
        t.row(&[
            "Δ_d",
            "disturbance bound designed for",
            &Shown(cover.design_disturbance).to_string(),
            "m/s²",
        ]);
        t.row(&[
            "δ_h",
            "hold excess h(α(μ+Δ) + β(v̄+ω))",
            &num_up(cover.hold_excess, 7),
            "m/s²",
        ]);
    }
    t.row(&[
        "v̄",
        &format!("speed bound (μ+{d})/(2α)"),
        &num_up(a.speed_bound, 7),
        "m/s",
    ]);
    t.row(&[
        "ε̄",
        &format!("error saturation (μ−{d})/(2β)"),
        &num(a.error_saturation, 7),
        "m",
    ]);
    // ψ up, (μ−Δ)/2 down, with the digits that show their order when (9) holds.
    let (psi, limit) = if a.margin > 0.0 {
        in_order((a.psi, Print::Up), (a.psi_limit, Print::Down), true, 9)
    } else {
        (num_up(a.psi, 9), num_down(a.psi_limit, 9))
    };
    t.row(&["ψ", "left side of (9)", &psi, "m/s²"]);
    t.row(&[&format!("(μ−{d})/2"), "right side of (9)", &limit, "m/s²"]);
    t.row(&[
        "margin",
        &format!("(μ−{d})/2 − ψ"),
        &format!(
            "{} ({} relative)",
            num_down(a.margin, 4),
            num_down(a.relative_margin, 3)
        ),
        "m/s²",
    ]);
    t.row(&["ψ/β", "ultimate bound", &num_up(a.ultimate_bound, 7), "m"]);
    t.row(&[
        "(v̄+ω)λ/α",
        "transient bound",
        &num_up(a.transient_bound, 7),
        "m",
    ]);
    let label = match &a.verdict {
        Verdict::Certified => "tracking bound (10)",
        // (9) is proven (its margin's lower end is positive): ε itself overflows.
        _ if a.margin > 0.0 => "(10), NOT a bound: it overflows",
        Verdict::Violated { .. } => "(10), NOT a bound: (9) fails",
        Verdict::Inconclusive { .. } => "(10), NOT a bound: (9) not proven",
    };
    t.row(&["ε", label, &num_up(a.epsilon, 7), "m"]);
    print!("{}", t.render());
    if let Some(d) = design {
        println!(
            "(λ searched above λ_min = {}, {} values of λ tried)",
            num(d.lambda_min, 6),
            d.solves
        );
    }
    match a.verdict.reason() {
        None => {
            println!("verdict: certified, (9) holds (interval check), ‖q − p‖ < ε at all times")
        }
        Some(why) => println!("verdict: NOT certified: {why}"),
    }
    if let Some((rate, cover)) = hold {
        if cover.covered {
            println!(
                "hold: the gains cover the zero-order hold at {} Hz (h = {} s): Δ + δ_h ≤ Δ_d \
                 (outward rounding), so the held input stays within the disturbance bound \
                 the gains were designed for",
                Shown(rate),
                Shown(cover.control_step)
            );
        } else {
            println!(
                "hold: NOT covered at {} Hz (h = {} s): Δ + δ_h exceeds Δ_d = {} m/s² \
                 (δ_h ≤ {} m/s²), so the held input may leave what the gains were designed \
                 for: optimise for the rate (`tether design --control-rate {}`), or give the \
                 --design-disturbance-bound they were designed for",
                Shown(rate),
                Shown(cover.control_step),
                Shown(cover.design_disturbance),
                num_up(cover.hold_excess, 7),
                Shown(rate)
            );
        }
    }
}

fn opt_num(x: Option<f64>, unit: &str, how: Print) -> String {
    x.map_or_else(
        || "-".to_owned(),
        |v| {
            let text = match how {
                Print::Up => num_up(v, 7),
                Print::Down => num_down(v, 7),
                Print::Exact => Shown(v).to_string(),
                Print::Nearest => num(v, 7),
            };
            format!("{text} {unit}")
        },
    )
}

fn print_team(r: &TeamReport) {
    let variant = match r.variant {
        Variant::Communicated => "communicated virtual positions",
        Variant::Sensed => "sensed vehicle positions",
    };
    let control = r.control_step.map_or(String::new(), |h| {
        format!(", control held for h = {} s", Shown(h))
    });
    println!(
        "Team: r = {} m, n = {}, {variant}{control}\n",
        Shown(r.safety_radius),
        r.dimension
    );
    // The least R against the given R, with the digits that show which is larger.
    let (least, given) = match (r.min_sensing_radius, r.sensing_radius) {
        (Some(least), Some(big_r)) => {
            let (a, b) = if r.sensing_margin.is_some_and(|m| m > 0.0) {
                in_order((least, Print::Up), (big_r, Print::Exact), true, 7)
            } else {
                let (b, a) = in_order((big_r, Print::Exact), (least, Print::Up), false, 7);
                (a, b)
            };
            (format!("{a} m"), format!("{b} m"))
        }
        (least, big_r) => (
            opt_num(least, "m", Print::Up),
            opt_num(big_r, "m", Print::Exact),
        ),
    };
    let mut t = Table::with_header(&["quantity", "value"]);
    t.row(&["max ε", &opt_num(r.max_epsilon, "m", Print::Up)]);
    t.row(&[
        "r_p, virtual safety radius",
        &opt_num(r.virtual_safety_radius, "m", Print::Up),
    ]);
    t.row(&["least sensing radius (R must exceed)", &least]);
    t.row(&["R, sensing radius", &given]);
    t.row(&[
        "R_p, virtual sensing radius",
        &opt_num(r.virtual_sensing_radius, "m", Print::Down),
    ]);
    t.row(&["R margin", &opt_num(r.sensing_margin, "m", Print::Down)]);
    // Remark 3 bounds a count: at most its floor acts at once.
    t.row(&[
        "neighbours acting on a virtual agent",
        &r.neighbour_bound.map_or("-".into(), |b| {
            if b.is_finite() {
                format!(
                    "at most {} (Remark 3's bound: {})",
                    Shown(b.floor()),
                    num_up(b, 4)
                )
            } else {
                "no finite bound (Remark 3's bound overflows)".to_owned()
            }
        }),
    ]);
    t.row(&[
        "initial spacing at least",
        &opt_num(r.initial_spacing, "m", Print::Up),
    ]);
    for (name, v) in &r.initial_speed_bounds {
        t.row(&[
            &format!("initial speed of `{name}` at most"),
            &format!("{} m/s", num_down(*v, 7)),
        ]);
    }
    print!("{}", t.render());
    match r.verdict.reason() {
        None if r.sensing_radius.is_some() => {
            println!("verdict: CERTIFIED, no two vehicles closer than r")
        }
        None => println!(
            "verdict: CERTIFIED for any R above the least sensing radius (give --sensing-radius to check one)"
        ),
        Some(why) => println!("verdict: NOT certified: {why}"),
    }
    if r.verdict.is_certified() {
        println!("{BINARY64}");
    }
}

#[derive(Serialize)]
struct InverseJson<'a> {
    command: &'a str,
    solve_for: &'a str,
    certified: bool,
    result: Option<&'a InverseResult>,
    no_design: Option<&'a NoDesign>,
}

fn run_inverse(a: InverseArgs) -> Result<Outcome> {
    let opts = a.common.options()?;
    let (flag, name, field) = match a.solve_for {
        Unknown::PlannerSpeed => ("--planner-speed", "planner-speed", "planner_speed"),
        Unknown::AccelBound => ("--accel-bound", "accel-bound", "accel_bound"),
    };
    let given = match a.solve_for {
        Unknown::PlannerSpeed => a.class.planner_speed,
        Unknown::AccelBound => a.class.accel_bound,
    };
    if given.is_some() {
        bail!("{flag} is the unknown of `--solve-for {name}`: leave it out");
    }
    let class = a.class.class(Some(flag))?;
    let r = a
        .team
        .safety_radius
        .context("--safety-radius (r, m) is required for inverse design")?;
    let big_r = a
        .team
        .sensing_radius
        .context("--sensing-radius (R, m) is required for inverse design")?;
    finite_positive("--safety-radius", r, "the safety radius r (m)")?;
    if !(big_r.is_finite() && big_r > r) {
        bail!(
            "invalid `--sensing-radius` = {}: R must be finite and exceed r = {} m",
            Shown(big_r),
            Shown(r)
        );
    }
    let variant: Variant = a.team.variant.into();
    let result = match a.solve_for {
        Unknown::PlannerSpeed => max_planner_speed(&class, r, big_r, variant, &opts),
        Unknown::AccelBound => min_accel_bound(&class, r, big_r, variant, &opts),
    };
    match &result {
        // The answer itself out of range: no flag to blame, the reason says why.
        Err(NoDesign::OutOfRange {
            field: f, reason, ..
        }) if f == field => bail!("{reason}"),
        Err(no) => out_of_range(no, None)?,
        Ok(_) => {}
    }
    let certified = result.is_ok();
    if a.common.json {
        print_json(&InverseJson {
            command: "inverse",
            solve_for: name,
            certified,
            result: result.as_ref().ok(),
            no_design: result.as_ref().err(),
        })?;
        return Ok(outcome(certified));
    }
    match &result {
        Ok(res) => {
            let (what, unit) = match a.solve_for {
                Unknown::PlannerSpeed => ("largest planner speed ρ", "m/s"),
                Unknown::AccelBound => ("least acceleration bound μ", "m/s²"),
            };
            // The value is certified as it is: printed in full.
            let (lower, upper) = res.limit_bracket;
            if upper.is_infinite() || lower == 0.0 {
                println!(
                    "{what}: {} {unit} certified, where the search stops: the limit lies \
                     beyond it (every value searched fits)",
                    Shown(res.value)
                );
            } else {
                let (lo, hi) = in_order((lower, Print::Down), (upper, Print::Up), true, 9);
                println!(
                    "{what}: {} {unit} (the exact limit lies in [{lo}, {hi}])",
                    Shown(res.value)
                );
            }
            println!(
                "with r = {} m, R = {} m: R exceeds the least sensing radius by {} m\n",
                Shown(r),
                Shown(big_r),
                num_down(res.sensing_margin, 4)
            );
            let c = match a.solve_for {
                Unknown::PlannerSpeed => class.with_planner_speed(res.value),
                Unknown::AccelBound => class.with_accel_bound(res.value),
            }
            .map_err(flag_error)?;
            print_class_header("Optimal design at that value", "class-0", &c);
            print_analysis(&res.design.analysis, Some(&res.design), None);
            println!("{BINARY64}");
        }
        Err(no) => println!("not certified: {}", no.reason()),
    }
    Ok(outcome(certified))
}

/// The most points a sweep takes (each is an optimal design, a few ms).
pub const MAX_POINTS: usize = 100_000;

fn range(flag: &str, ends: &[f64], points: usize, log: bool) -> Result<Vec<f64>> {
    let (a, b) = (ends[0], ends[1]);
    if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0) {
        bail!(
            "invalid `{flag}` = {} {}: both ends must be finite and positive",
            Shown(a),
            Shown(b)
        );
    }
    if !(2..=MAX_POINTS).contains(&points) {
        bail!("invalid `--points` = {points}: a range needs 2 to {MAX_POINTS} points");
    }
    let step = |k: usize| k as f64 / (points - 1) as f64;
    Ok((0..points)
        .map(|k| {
            if log {
                (a.ln() + (b.ln() - a.ln()) * step(k)).exp()
            } else {
                a + (b - a) * step(k)
            }
        })
        .collect())
}

/// A swept class's parameters: μ, which each row gives, is null.
#[derive(Serialize)]
struct SweptClass {
    accel_bound: Option<f64>,
    disturbance_bound: f64,
    desired_speed_bound: f64,
    planner_speed: f64,
    sigma: f64,
    gamma: f64,
}

impl From<&ClassParams> for SweptClass {
    fn from(p: &ClassParams) -> Self {
        Self {
            accel_bound: None, // what the sweep varies
            disturbance_bound: p.disturbance_bound,
            desired_speed_bound: p.desired_speed_bound,
            planner_speed: p.planner_speed,
            sigma: p.sigma,
            gamma: p.gamma,
        }
    }
}

#[derive(Serialize)]
struct SweepJson<'a> {
    command: &'a str,
    class: SweptClass,
    safety_radius: Option<f64>,
    rows: &'a [SweepRow],
}

fn run_sweep(a: SweepArgs) -> Result<Outcome> {
    let opts = a.common.options()?;
    if a.class.accel_bound.is_some() {
        bail!(
            "--accel-bound is what a sweep varies: use --accel-bounds, --accel-range, --masses or --mass-range"
        );
    }
    let class = a.class.class(Some("--accel-bound"))?;
    let sources = usize::from(!a.accel_bounds.is_empty())
        + usize::from(!a.masses.is_empty())
        + usize::from(a.mass_range.is_some())
        + usize::from(a.accel_range.is_some());
    if sources != 1 {
        bail!("give exactly one of --accel-bounds, --accel-range, --masses, --mass-range");
    }
    // Flags that only some sources use are refused elsewhere, never ignored.
    let by_mass = !a.masses.is_empty() || a.mass_range.is_some();
    let by_range = a.mass_range.is_some() || a.accel_range.is_some();
    if a.thrust.is_some() && !by_mass {
        bail!("--thrust sets μ = c/m for masses: drop it, or give --masses or --mass-range");
    }
    if (a.points.is_some() || a.log_spacing) && !by_range {
        bail!(
            "--points and --log-spacing shape a range: drop them, or give --mass-range or \
             --accel-range"
        );
    }
    if a.team.sensing_radius.is_some() {
        bail!(
            "--sensing-radius is not used by a sweep, which prints the least certified R \
             of each point: drop it (give --safety-radius for that column)"
        );
    }
    if a.team.dimension != 2 {
        bail!("--dimension is not used by a sweep (it sets Remark 3's neighbour bound): drop it");
    }
    let thrust = a.thrust.unwrap_or(25.0);
    let points = a.points.unwrap_or(10);
    finite_positive("--thrust", thrust, "the force bound c (N)")?;
    let axis = if let Some(ends) = &a.mass_range {
        SweepAxis::Mass {
            thrust,
            masses: range("--mass-range", ends, points, a.log_spacing)?,
        }
    } else if let Some(ends) = &a.accel_range {
        SweepAxis::AccelBound(range("--accel-range", ends, points, a.log_spacing)?)
    } else if !a.masses.is_empty() {
        for &m in &a.masses {
            finite_positive("--masses", m, "every mass (kg)")?;
        }
        SweepAxis::Mass {
            thrust,
            masses: a.masses.clone(),
        }
    } else {
        for &mu in &a.accel_bounds {
            finite_positive("--accel-bounds", mu, "every acceleration bound (m/s²)")?;
        }
        SweepAxis::AccelBound(a.accel_bounds.clone())
    };
    if let Some(r) = a.team.safety_radius {
        finite_positive("--safety-radius", r, "the safety radius r (m)")?;
    }
    let variant: Variant = a.team.variant.into();
    let rows = sweep(&class, &axis, a.team.safety_radius, variant, &opts);
    let certified = rows.iter().all(|r| r.epsilon.is_some());
    if a.common.json {
        print_json(&SweepJson {
            command: "sweep",
            class: class.params().into(),
            safety_radius: a.team.safety_radius,
            rows: &rows,
        })?;
        return Ok(outcome(certified));
    }
    let mut t = Table::with_header(&[
        "m (kg)",
        "μ (m/s²)",
        "α (1/s)",
        "β (1/s²)",
        "λ",
        "v̄ (m/s)",
        "ε* (m)",
        "least R (m)",
    ]);
    for row in &rows {
        let g = row.gains;
        let cell = |x: Option<f64>| x.map_or("-".to_owned(), |v| num(v, 6));
        // Bounds up: ε* and the least R are certified upper bounds.
        let up = |x: Option<f64>| x.map_or("-".to_owned(), |v| num_up(v, 6));
        t.row(&[
            cell(row.mass),
            num(row.accel_bound, 6),
            cell(g.map(|g| g.alpha)),
            cell(g.map(|g| g.beta)),
            cell(g.map(|g| g.lambda)),
            up(row.speed_bound),
            row.epsilon
                .map_or_else(|| "none".to_owned(), |v| num_up(v, 6)),
            up(row.min_sensing_radius),
        ]);
    }
    print!("{}", t.render());
    for row in rows.iter().filter(|r| r.reason.is_some()) {
        println!(
            "μ = {}: no design: {}",
            Shown(row.accel_bound),
            row.reason.as_deref().unwrap_or("")
        );
    }
    if a.team.safety_radius.is_none() {
        println!("(give --safety-radius for the least certified sensing radius, r + 4ε*)");
    }
    Ok(outcome(certified))
}
