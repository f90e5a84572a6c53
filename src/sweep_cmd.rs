//! `tether sweep rmin`: the smallest collision-free sensing radius per acceleration
//! bound, for each controller, beside the Prop. 3 line (the paper's Fig. 5).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use tether_design::Shown;
use tether_sim::{
    ControllerName, RminEpsilon, RminPoint, RminSettings, Scenario, rmin_check, rmin_masses,
    rmin_sweep_observed,
};

use crate::Outcome;
use crate::design_cmd::MAX_POINTS;
use crate::flags::ControllerArg;
use crate::table::{Table, num};

/// Arguments of `tether sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    what: SweepCommand,
}

#[derive(Debug, Subcommand)]
enum SweepCommand {
    /// For each mass (μ = thrust/m), the smallest R at which the scenario runs
    /// collision-free, by bisection, for each controller, beside r + 4ε*(μ).
    #[command(allow_negative_numbers = true)]
    Rmin(RminArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EpsilonArg {
    /// ε from the paper's rule R = r + 4ε + margin: r_p and R_p follow R.
    PaperRule,
    /// The certified ε* of the scenario's gains (they must be certified).
    Certified,
}

#[derive(Debug, Args)]
struct RminArgs {
    /// The base scenario (its classes' μ is replaced by thrust/m).
    #[arg(long, default_value = "scenarios/paper-swap.toml")]
    scenario: PathBuf,
    /// Masses from FROM to TO kg.
    #[arg(long, value_names = ["FROM", "TO"], num_args = 2, default_values_t = [0.5, 5.0])]
    mass_range: Vec<f64>,
    /// Points in the mass range (at least 2).
    #[arg(long, default_value_t = 10)]
    points: usize,
    /// The force bound c in μ = c/m, N.
    #[arg(long, default_value_t = 25.0)]
    thrust: f64,
    /// Controllers, comma-separated (each runs once, in the order first named).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "two-layer,baseline"
    )]
    controllers: Vec<ControllerArg>,
    /// The ε behind r_p and R_p of the two-layer controller.
    #[arg(long, value_enum, default_value_t = EpsilonArg::PaperRule, conflicts_with = "epsilon_value")]
    epsilon: EpsilonArg,
    /// A given ε instead, m.
    #[arg(long, value_name = "M")]
    epsilon_value: Option<f64>,
    /// Bisection tolerance on R, m.
    #[arg(long, default_value_t = 1e-3)]
    tolerance: f64,
    /// The largest R tried, m.
    #[arg(long, default_value_t = 10.0)]
    max_radius: f64,
    /// Shorten every run to this duration, s (default: the scenario's).
    #[arg(long)]
    duration: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also write the plot (R_min against μ, with the Prop. 3 line) to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    svg: Option<PathBuf>,
}

#[derive(Serialize)]
struct RminJson<'a> {
    scenario: &'a str,
    epsilon: RminEpsilon,
    points: &'a [RminPoint],
}

/// Runs `tether sweep`.
pub fn run(a: SweepArgs) -> Result<Outcome> {
    let SweepCommand::Rmin(a) = a.what;
    check_flags(&a)?;
    let epsilon = match (a.epsilon_value, a.epsilon) {
        (Some(e), _) if e.is_finite() && e > 0.0 => RminEpsilon::Given(e),
        (Some(e), _) => {
            bail!(
                "invalid `--epsilon-value` = {}: ε must be a finite positive number (m)",
                Shown(e)
            )
        }
        (None, EpsilonArg::PaperRule) => RminEpsilon::PaperRule,
        (None, EpsilonArg::Certified) => RminEpsilon::Certified,
    };
    let mut base = Scenario::load(&a.scenario)?;
    if let Some(d) = a.duration {
        base.file.duration = d;
    }
    base.build()?; // validate once, with the scenario's own radii
    let r = base.file.radii.safety;
    if a.max_radius <= r {
        bail!(
            "invalid `--max-radius` = {} m: the search runs from r = {r} m (the scenario's \
             safety radius) up to it, so it must exceed r",
            a.max_radius
        );
    }
    let masses = rmin_masses(a.mass_range[0], a.mass_range[1], a.points);
    let mut controllers: Vec<ControllerName> = Vec::new();
    for c in &a.controllers {
        let c = ControllerName::from(*c);
        if !controllers.contains(&c) {
            controllers.push(c);
        }
    }
    let settings = RminSettings {
        thrust: a.thrust,
        epsilon,
        tolerance: a.tolerance,
        max_radius: a.max_radius,
    };
    if let Err((m, c, why)) = rmin_check(&base, &masses, &controllers, &settings) {
        bail!(
            "at m = {} kg with the {} controller: {why}",
            Shown(m),
            c.name()
        );
    }
    // A bar on stderr (hidden when it is not a terminal), a point per step.
    let bar = indicatif::ProgressBar::with_draw_target(
        Some((masses.len() * controllers.len()) as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "bisecting R_min {elapsed_precise} [{bar:30}] {pos}/{len} (mass, controller) \
             points, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let points = rmin_sweep_observed(&base, &masses, &controllers, &settings, &|| bar.inc(1));
    bar.finish_and_clear();
    if let Some(path) = &a.svg {
        let title = format!("Minimum collision-free sensing radius ({})", base.name());
        let svg = tether_reports::rmin_svg(&title, &points).ok_or_else(|| {
            anyhow::anyhow!(
                "nothing to plot in `{}`: no point has a value",
                path.display()
            )
        })?;
        std::fs::write(path, svg).with_context(|| format!("cannot write `{}`", path.display()))?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&RminJson {
                scenario: &base.name(),
                epsilon,
                points: &points
            })?
        );
    } else {
        print_points(&points);
    }
    Ok(if points.iter().all(|p| p.r_min.is_some()) {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}

/// The flags' ranges, checked before anything runs.
fn check_flags(a: &RminArgs) -> Result<()> {
    let (from, to) = (a.mass_range[0], a.mass_range[1]);
    if !(from.is_finite() && to.is_finite() && from > 0.0 && to > 0.0) {
        bail!(
            "invalid `--mass-range` = {} {}: masses must be finite and positive (kg)",
            Shown(from),
            Shown(to)
        );
    }
    if !(2..=MAX_POINTS).contains(&a.points) {
        bail!(
            "invalid `--points` = {}: a range needs 2 to {MAX_POINTS} points (each is a \
             bisection of simulations)",
            a.points
        );
    }
    for (flag, v) in [
        ("--thrust", a.thrust),
        ("--tolerance", a.tolerance),
        ("--max-radius", a.max_radius),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!(
                "invalid `{flag}` = {}: must be a finite positive number",
                Shown(v)
            );
        }
    }
    // Bisection on R halves a bracket below --max-radius: past a few ulps of R it
    // cannot shrink and would never stop.
    if a.tolerance < 1e-9 * a.max_radius {
        bail!(
            "invalid `--tolerance` = {}: at least 1e-9 × --max-radius = {} m (a double \
             resolves no finer)",
            Shown(a.tolerance),
            Shown(1e-9 * a.max_radius)
        );
    }
    Ok(())
}

/// The points as a table, then the reason of each point without an R_min.
fn print_points(points: &[RminPoint]) {
    let mut t = Table::with_header(&[
        "m (kg)",
        "μ (m/s²)",
        "controller",
        "R_min (m)",
        "bracket (m)",
        "least R (m)",
        "runs",
    ]);
    for p in points {
        t.row(&[
            num(p.mass, 4),
            num(p.accel_bound, 5),
            p.controller.clone(),
            p.r_min.map_or("none".into(), |r| num(r, 5)),
            p.bracket.map_or(String::new(), |(lo, hi)| {
                format!("[{}, {}]", num(lo, 5), num(hi, 5))
            }),
            p.prop3_line.map_or("-".into(), |r| num(r, 5)),
            p.runs.to_string(),
        ]);
    }
    print!("{}", t.render());
    for p in points.iter().filter(|p| p.reason.is_some()) {
        println!(
            "m = {} kg, {}: {}",
            p.mass,
            p.controller,
            p.reason.as_deref().unwrap_or("")
        );
    }
}
