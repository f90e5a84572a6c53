//! `tether design` (optimise) and `design analyse`: the optimal or given gains of a
//! class or a team, printed as tables or JSON.

use super::*;

pub(super) fn run_optimise(a: OptimiseArgs) -> Result<Outcome> {
    let mut opts = a.common.options()?;
    let rate = a.control.rate()?;
    let v0 = a.start.initial_speed()?;
    opts.bound = chosen_bound(a.bound, None);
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
        if a.start.initial_speed.is_some() {
            bail!(
                "--config gives the whole team: set `initial_speed` (m/s) per class in the \
                 file, or drop --config"
            );
        }
        let team = Team::load(path)?;
        opts.bound = chosen_bound(a.bound, team.bound);
        return report_team("optimise", &team, &opts, &control, true, a.common.json);
    }
    let class = a
        .class
        .class(None)
        .map_err(|e| anyhow::anyhow!("{e} (or give a team file with --config)"))?;
    if let Some(team) = team_from_flags(class, None, &a.team, v0)? {
        return report_team("optimise", &team, &opts, &control, false, a.common.json);
    }
    let request = ClassRequest {
        control_step: rate.map(|(_, h)| h),
        initial_speed: v0,
        ..ClassRequest::optimal(class, opts.bound)
    };
    let decision = decide_class(&request, &opts);
    if let Some(no) = &decision.no_design {
        out_of_range(no, None)?;
    }
    let title = match decision.objective {
        Some(GainObjective::Peak) => "Peak-optimal design",
        _ => "Optimal design",
    };
    let shown = ShownClass {
        class: &class,
        rate,
        bound: opts.bound,
        initial_speed: v0,
    };
    report_class("optimise", title, &shown, &decision, a.common.json)
}

/// What a class report prints beside its decision: the class as requested.
struct ShownClass<'a> {
    class: &'a VehicleClass,
    rate: Option<(f64, f64)>,
    bound: Bound,
    initial_speed: f64,
}

/// One class decided, as JSON (the answer type itself, with the request's class,
/// start, bound and rate) or as tables.
fn report_class(
    command: &str,
    title: &str,
    shown: &ShownClass,
    decision: &ClassDecision,
    json: bool,
) -> Result<Outcome> {
    let certified = decision.verdict.is_certified();
    let v0 = shown.initial_speed;
    if json {
        print_json(&ClassJson {
            command,
            class: *shown.class.params(),
            initial_speed: v0,
            control_rate: shown.rate.map(|(f, _)| f),
            bound: shown.bound,
            certified,
            decision,
        })?;
        return Ok(outcome(certified));
    }
    print_class_header_from(title, "class-0", shown.class, v0);
    print_decision(decision, shown.rate.map(|(f, _)| f), shown.bound, v0);
    if certified {
        println!("{BINARY64}");
    }
    if command == "optimise" {
        println!("\nGive --safety-radius (and --sensing-radius) for r_p, R_p and the least R.");
    }
    Ok(outcome(certified))
}

/// A class decision's tables: the gains and the certificate they were designed
/// for, every other certificate at them, the bound that counts, and notes.
pub(super) fn print_decision(d: &ClassDecision, rate: Option<f64>, bound: Bound, v0: f64) {
    let Some(a) = &d.analysis else {
        println!("not certified: {}", d.verdict.reason().unwrap_or(""));
        return;
    };
    let hold = rate.zip(d.hold.as_ref());
    match (d.objective, &d.peak_design, &d.peak) {
        (Some(GainObjective::Peak), Some(pd), Some(peak)) => {
            print_peak_design(pd, peak);
            if let Some((f, c)) = hold {
                print_hold(f, c);
            }
            print_prop3_line(a);
            print_prop1_start(a, v0);
            print_held_peak(d.held_peak.as_ref());
            if let Some(p3) = &d.prop3_design {
                print_prop3_beside(p3);
            }
        }
        _ => {
            let design = d
                .prop3_design
                .as_ref()
                .filter(|_| d.objective == Some(GainObjective::Prop3));
            print_analysis(a, design, hold);
            print_prop1_start(a, v0);
            print_peak_at_gains(d.peak.as_ref());
            print_held_peak(d.held_peak.as_ref());
            if let Some(pd) = &d.peak_design {
                println!();
                print_peak_design(pd, &pd.analysis);
            }
        }
    }
    for note in &d.notes {
        println!("note: {note}");
    }
    print_tracking_bound(d.tracking_bound, bound);
    if !d.verdict.is_certified() && a.verdict.is_certified() {
        // A class whose Prop. 3 analysis holds but whose verdict does not says why.
        println!(
            "class verdict: NOT certified: {}",
            d.verdict.reason().unwrap_or("")
        );
    }
}

pub(super) fn run_analyse(a: AnalyseArgs) -> Result<Outcome> {
    let mut opts = a.common.options()?;
    let class = a.class.class(None)?;
    let rate = a.control.rate()?;
    let v0 = a.start.initial_speed()?;
    opts.bound = chosen_bound(a.bound, None);
    finite_positive("--alpha", a.alpha, "the derivative gain α (1/s)")?;
    finite_positive("--beta", a.beta, "the proportional gain β (1/s²)")?;
    if let Some(l) = a.lambda {
        finite_positive("--lambda", l, "the window λ")?;
    }
    // Δ_d: what the gains and the saturation levels of (8) were designed for.
    let design_disturbance = a
        .design_disturbance_bound
        .unwrap_or(class.disturbance_bound());
    class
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
    if let Some(team) = team_from_flags(class, Some((a.alpha, a.beta, a.lambda)), &a.team, v0)? {
        return report_team("analyse", &team, &opts, &control, false, a.common.json);
    }
    if let Some(lambda) = a.lambda {
        Gains::new(a.alpha, a.beta, lambda).map_err(flag_error)?;
    }
    let request = ClassRequest {
        class,
        gains: GainRequest::Given {
            alpha: a.alpha,
            beta: a.beta,
            lambda: a.lambda,
        },
        control_step: rate.map(|(_, h)| h),
        design_disturbance: a.design_disturbance_bound,
        initial_speed: v0,
        bound: opts.bound,
        fallback: HeldFallback::Continuous,
    };
    let decision = decide_class(&request, &opts);
    let shown = ShownClass {
        class: &class,
        rate,
        bound: opts.bound,
        initial_speed: v0,
    };
    report_class(
        "analyse",
        "Analysis of given gains",
        &shown,
        &decision,
        a.common.json,
    )
}

pub(super) fn report_team(
    command: &str,
    team: &Team,
    opts: &DesignOptions,
    control: &TeamControl,
    from_file: bool,
    json: bool,
) -> Result<Outcome> {
    let report = match control.rate {
        None => design_team(team, opts),
        Some((_, h)) => {
            // Per class: the team file's Δ_d, else the flag's (a class from flags).
            let dd: Vec<Option<f64>> = team
                .classes
                .iter()
                .map(|c| c.design_disturbance.or(control.design_disturbance))
                .collect();
            TeamReport::held(team, opts, h, &dd)
        }
    };
    for (k, class) in report.classes.iter().enumerate() {
        if let Some(no) = &class.decision.no_design {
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
        let d = &class.decision;
        let title = match (d.source, d.objective) {
            (GainSource::Optimal, Some(GainObjective::Peak)) => "Peak-optimal design",
            (GainSource::Optimal, _) => "Optimal design",
            (GainSource::Given, _) => "Analysis of given gains",
            (GainSource::GivenBestLambda, _) => "Analysis of given gains (best λ)",
        };
        print_class_header_from(title, &class.name, &entry.vehicle, entry.initial_speed);
        print_decision(
            d,
            control.rate.map(|(f, _)| f),
            report.bound,
            entry.initial_speed,
        );
        println!();
    }
    print_team(&report);
    Ok(outcome(certified))
}

/// The class header, with the start bound v₀ (m/s) when the vehicles may start
/// moving.
pub(super) fn print_class_header_from(title: &str, name: &str, class: &VehicleClass, v0: f64) {
    let p = class.params();
    println!(
        "{title}: class `{name}`\n  μ = {} m/s², Δ = {} m/s², v^d = {} m/s, ρ = {} m/s (ω = {} m/s)",
        Shown(p.accel_bound),
        Shown(p.disturbance_bound),
        Shown(p.desired_speed_bound),
        Shown(p.planner_speed),
        Shown(class.virtual_speed_bound())
    );
    if v0 > 0.0 {
        println!(
            "  starting no faster than v₀ = {} m/s (‖q̇(0)‖ ≤ v₀)",
            Shown(v0)
        );
    }
    println!();
}

/// Prop. 3's quantities at the gains of `a`; `hold`, for a control rate, is the
/// rate f (Hz) and the coverage of its hold (then the quantities are those of the
/// design for Δ_d).
pub(super) fn print_analysis(
    a: &Analysis,
    design: Option<&Design>,
    hold: Option<(f64, &HoldCoverage)>,
) {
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
                 Δ_d they were designed for (`design_disturbance_bound` in the class's \
                 `gains` of a team file, or `tether design analyse \
                 --design-disturbance-bound`)",
                Shown(rate),
                Shown(cover.control_step),
                Shown(cover.design_disturbance),
                num_up(cover.hold_excess, 7),
                Shown(rate)
            );
        }
    }
}

pub(super) fn opt_num(x: Option<f64>, unit: &str, how: Print) -> String {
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

pub(super) fn print_team(r: &TeamReport) {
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
    t.row(&["max ε (Prop. 3)", &opt_num(r.max_epsilon, "m", Print::Up)]);
    t.row(&[
        "radii set by",
        &match (r.radii_certificate, r.radii_epsilon) {
            (Some(c), Some(e)) => format!("{}, bound {} m", c.label(), num_up(e, 7)),
            _ => "-".to_owned(),
        },
    ]);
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
    let vehicles = r
        .classes
        .iter()
        .fold(0, |n: u64, c| n.saturating_add(c.count));
    if vehicles > tether_sim::MAX_GENERATED as u64 {
        println!(
            "vehicles: {vehicles}: the proofs do not depend on their number (Remark 3 bounds the \
             neighbours of each), but no simulation builds more than {} (`tether certify` needs \
             --cases 0 --property-cases 0)",
            tether_sim::MAX_GENERATED
        );
    }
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
