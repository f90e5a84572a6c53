//! `tether design inverse`: the fastest planner or the least acceleration that a
//! sensing radius certifies.

use super::*;

#[derive(Serialize)]
pub(super) struct InverseJson<'a> {
    command: &'a str,
    solve_for: &'a str,
    bound: Bound,
    /// v₀, the initial-speed bound designed for, m/s (present when not 0).
    #[serde(skip_serializing_if = "is_zero")]
    initial_speed: f64,
    certified: bool,
    result: Option<&'a InverseResult>,
    no_design: Option<&'a NoDesign>,
}

pub(super) fn run_inverse(a: InverseArgs) -> Result<Outcome> {
    let mut opts = a.common.options()?;
    if a.bound == BoundArg::Invariant {
        bail!(
            "invalid `--bound invariant`: the inverse design decides a design for every value \
             it tries, and the invariant set takes about a second each; use --bound best, then \
             `tether design analyse --bound invariant` on the design found"
        );
    }
    opts.bound = a.bound.into();
    let v0 = a.start.initial_speed()?;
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
        Unknown::PlannerSpeed => max_planner_speed(&class, r, big_r, variant, &opts, v0),
        Unknown::AccelBound => min_accel_bound(&class, r, big_r, variant, &opts, v0),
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
            bound: opts.bound,
            initial_speed: v0,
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
            let d = &res.design;
            match &d.design {
                Some(prop3) => {
                    print_class_header_from("Optimal design at that value", "class-0", &c, v0);
                    print_analysis(&prop3.analysis, Some(prop3), None);
                    print_peak_at_gains(d.peak.as_ref());
                }
                None => {
                    print_class_header_from("Peak-optimal design at that value", "class-0", &c, v0);
                    if let Some(peak) = &d.peak {
                        print_peak_gains(peak);
                    }
                }
            }
            print_tracking_bound(Some(d.tracking_bound), opts.bound);
            println!("{BINARY64}");
        }
        Err(no) => println!("not certified: {}", no.reason()),
    }
    Ok(outcome(certified))
}
