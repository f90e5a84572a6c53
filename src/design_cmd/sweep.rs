//! `tether design sweep`: the Prop. 3 line of Fig. 5 over masses or acceleration
//! bounds.

use super::*;
use tether_design::{Spacing, spaced};

/// The most points a sweep takes (each is an optimal design, a few ms).
pub const MAX_POINTS: usize = 100_000;

pub(super) fn range(flag: &str, ends: &[f64], points: usize, log: bool) -> Result<Vec<f64>> {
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
    let spacing = if log {
        Spacing::Geometric
    } else {
        Spacing::Even
    };
    Ok(spaced(a, b, points, spacing))
}

/// A swept class's parameters: μ, which each row gives, is null.
#[derive(Serialize)]
pub(super) struct SweptClass {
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
pub(super) struct SweepJson<'a> {
    command: &'a str,
    class: SweptClass,
    /// v₀, the initial-speed bound the peak line is designed for, m/s (present when
    /// not 0).
    #[serde(skip_serializing_if = "is_zero")]
    initial_speed: f64,
    safety_radius: Option<f64>,
    rows: &'a [SweepRow],
}

pub(super) fn run_sweep(a: SweepArgs) -> Result<Outcome> {
    let opts = a.common.options()?;
    let v0 = a.start.initial_speed()?;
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
    let rows = sweep(&class, &axis, a.team.safety_radius, variant, &opts, v0);
    let certified = rows.iter().all(|r| r.epsilon.is_some());
    if a.common.json {
        print_json(&SweepJson {
            command: "sweep",
            class: class.params().into(),
            initial_speed: v0,
            safety_radius: a.team.safety_radius,
            rows: &rows,
        })?;
        return Ok(outcome(certified));
    }
    if v0 > 0.0 {
        println!(
            "For starts no faster than v₀ = {} m/s (‖q̇(0)‖ ≤ v₀):",
            Shown(v0)
        );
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
        "ε_pp* (m)",
        "least R, peak (m)",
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
            up(row.peak_epsilon),
            up(row.peak_min_sensing_radius),
        ]);
    }
    print!("{}", t.render());
    for row in rows.iter().filter(|r| r.reason.is_some()) {
        // Gains without ε: Prop. 3's design exists, but does not bound these starts.
        let what = if row.gains.is_some() {
            "no Prop. 3 bound"
        } else {
            "no design"
        };
        println!(
            "μ = {}: {what}: {}",
            Shown(row.accel_bound),
            row.reason.as_deref().unwrap_or("")
        );
    }
    if a.team.safety_radius.is_none() {
        println!(
            "(give --safety-radius for the least certified sensing radius, r + 4ε* and the least band)"
        );
    }
    if v0 > 0.0 && rows.iter().any(|r| r.peak_epsilon.is_some()) {
        println!(
            "(ε_pp*: the peak-optimal design for starts ‖q̇(0)‖ ≤ v₀ = {} m/s, `tether \
             design --bound peak --initial-speed {}`)",
            Shown(v0),
            Shown(v0)
        );
    } else if rows.iter().any(|r| r.peak_epsilon.is_some()) {
        println!(
            "(ε_pp*: the peak-optimal design, `tether design --bound peak`; its line lies \
             below Prop. 3's, and its least R needs vehicles that start at rest)"
        );
    }
    Ok(outcome(certified))
}
