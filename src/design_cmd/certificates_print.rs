//! How a class decision prints: the certificates at its gains, line by line and
//! as tables (`tether design`, `design analyse` and `design inverse`).

use super::*;

/// The held loop's own peak certificate at the gains, in one line.
pub(super) fn print_held_peak(held: Option<&HeldPeakAnalysis>) {
    let Some(h) = held else { return };
    match (&h.verdict, h.epsilon) {
        (Verdict::Certified, Some(e)) => println!(
            "the held loop's peak certificate (h = {} s, the hold modelled exactly): ε_h = {} \
             m, certified",
            Shown(h.control_step),
            num_up(e, 7)
        ),
        (verdict, _) => println!(
            "the held loop's peak certificate (h = {} s): NOT certified: {}",
            Shown(h.control_step),
            verdict.reason().unwrap_or("")
        ),
    }
}

/// Prop. 3's optimal design beside a peak-optimal one that bounds ε better.
pub(super) fn print_prop3_beside(d: &Design) {
    let a = &d.analysis;
    if a.verdict.is_certified() {
        println!(
            "Prop. 3's optimal design (α = {}, β = {}) certifies ε = {} m: the peak-optimal \
             design bounds ‖q − p‖ better",
            Shown(a.gains.alpha),
            Shown(a.gains.beta),
            num_up(a.epsilon, 7)
        );
    }
}

/// Where v₀ exceeds Prop. 3's v̄, the line saying Prop. 3 does not apply.
pub(super) fn print_prop1_start(a: &Analysis, v0: f64) {
    if v0 > a.speed_bound {
        println!(
            "Prop. 1 needs ‖q̇(0)‖ ≤ v̄: v₀ = {} m/s exceeds v̄ = {} m/s, so Prop. 3's ε does \
             not bound these starts",
            Shown(v0),
            num_up(a.speed_bound, 7)
        );
    }
}

/// The peak-optimal design: its gains and the peak certificate's quantities, as
/// `at_gains` evaluates them (the class decision's sharp moving-start bound, or the
/// design's own analysis).
pub(super) fn print_peak_design(d: &PeakDesign, at_gains: &PeakAnalysis) {
    let v0 = at_gains.initial_speed;
    if v0 > 0.0 {
        println!(
            "Peak-optimal design (minimises ε_pp, `--bound peak`) for starts ‖q̇(0)‖ ≤ v₀ = {} m/s:",
            Shown(v0)
        );
    } else {
        println!("Peak-optimal design (minimises ε_pp, `--bound peak`):");
    }
    print!("{}", peak_gains_table(at_gains, d.damping_ratio).render());
    println!(
        "({} closed-form evaluations: scaling laws, a scan and golden section over 4β/α²)",
        d.evaluations
    );
    print_peak_verdict(at_gains);
}

/// The peak certificate with the gains it is evaluated at, for a design.
pub(super) fn print_peak_gains(a: &PeakAnalysis) {
    print!(
        "{}",
        peak_gains_table(a, 4.0 * a.beta / (a.alpha * a.alpha)).render()
    );
    print_peak_verdict(a);
}

pub(super) fn peak_gains_table(a: &PeakAnalysis, damping_ratio: f64) -> Table {
    let mut t = Table::with_header(&["quantity", "", "value", "unit"]);
    t.row(&["α", "derivative gain", &Shown(a.alpha).to_string(), "1/s"]);
    t.row(&["β", "proportional gain", &Shown(a.beta).to_string(), "1/s²"]);
    t.row(&[
        "4β/α²",
        "damping (< 1: real roots)",
        &num(damping_ratio, 6),
        "-",
    ]);
    peak_rows(&mut t, a, true);
    t
}

pub(super) fn peak_rows(t: &mut Table, a: &PeakAnalysis, levels: bool) {
    if levels {
        t.row(&[
            "v̄",
            "speed bound (μ+Δ)/(2α)",
            &num_up(a.speed_bound, 7),
            "m/s",
        ]);
        t.row(&[
            "ε̄",
            "error saturation (μ−Δ)/(2β)",
            &num(a.error_saturation, 7),
            "m",
        ]);
    }
    if a.initial_speed > 0.0 {
        t.row(&[
            "v₀",
            "initial-speed bound ‖q̇(0)‖",
            &Shown(a.initial_speed).to_string(),
            "m/s",
        ]);
    }
    t.row(&[
        "sup ‖q̇‖",
        if a.initial_speed > 0.0 {
            "worst speed, from ‖q̇(0)‖ ≤ v₀"
        } else {
            "worst speed, from rest"
        },
        &num_up(a.speed_peak, 7),
        "m/s",
    ]);
    let label = if a.verdict.is_certified() && a.initial_speed > 0.0 {
        // With v₀ > 0 the free transient's peak is added to the input's: a bound.
        "bound on ‖q − p‖ (peak certificate)"
    } else if a.verdict.is_certified() {
        "worst ‖q − p‖ (peak certificate)"
    } else {
        "NOT a bound: the loop may saturate"
    };
    t.row(&["ε_pp", label, &num_up(a.epsilon_pp, 7), "m"]);
    t.row(&[
        "ω²/(μ−Δ)",
        "reversal limit (any tracker)",
        &num_down(a.reversal_limit, 7),
        "m",
    ]);
}

pub(super) fn print_peak_verdict(a: &PeakAnalysis) {
    match a.verdict.reason() {
        None if a.initial_speed > 0.0 => println!(
            "peak verdict: certified, sup ‖q̇‖ < v̄ and ε_pp < ε̄ (interval check): from \
             ‖q̇(0)‖ ≤ v₀ = {} m/s the loop stays linear and ‖q − p‖ ≤ ε_pp at all times",
            Shown(a.initial_speed)
        ),
        None => println!(
            "peak verdict: certified, sup ‖q̇‖ < v̄ and ε_pp < ε̄ (interval check): from rest \
             the loop stays linear and ‖q − p‖ ≤ ε_pp at all times"
        ),
        Some(why) => println!("peak verdict: NOT certified: {why}"),
    }
}

/// The peak certificate at a design's gains, where its domain admits them.
pub(super) fn print_peak_at_gains(peak: Option<&PeakAnalysis>) {
    if let Some(a) = peak {
        if a.initial_speed > 0.0 {
            println!(
                "\nThe peak certificate at these gains (PEAK.md, from ‖q̇(0)‖ ≤ v₀ = {} m/s):",
                Shown(a.initial_speed)
            );
        } else {
            println!("\nThe peak certificate at these gains (PEAK.md, from rest):");
        }
        let mut t = Table::with_header(&["quantity", "", "value", "unit"]);
        peak_rows(&mut t, a, false);
        print!("{}", t.render());
        print_peak_verdict(a);
    }
}

/// The hold a peak-optimal design covers, in one line: its certificate is of the
/// class designed for Δ_d.
pub(super) fn print_hold(rate: f64, cover: &HoldCoverage) {
    println!(
        "held at {} Hz: designed for Δ_d = {} m/s² ≥ Δ + δ_h, δ_h ≤ {} m/s²: {}",
        Shown(rate),
        Shown(cover.design_disturbance),
        num_up(cover.hold_excess, 7),
        if cover.covered {
            "the hold is covered (interval check)"
        } else {
            "the hold is NOT proven covered"
        }
    );
}

/// Prop. 3 at the peak-optimal gains, in one line.
pub(super) fn print_prop3_line(a: &Analysis) {
    match a.verdict.reason() {
        None => println!(
            "Prop. 3 at these gains (best λ = {}): ε = {} m, certified",
            num(a.gains.lambda, 6),
            num_up(a.epsilon, 7)
        ),
        Some(why) => println!("Prop. 3 at these gains: NOT certified: {why}"),
    }
}

/// Which certificate bounds ‖q − p‖, under the bound chosen.
pub(super) fn print_tracking_bound(b: Option<TrackingBound>, bound: Bound) {
    let rule = match bound {
        Bound::Prop3 => "`--bound prop3`: Prop. 3 alone",
        Bound::Peak => "`--bound peak`: the peak certificate alone",
        Bound::Best => "`--bound best`: the least certified bound",
        Bound::Invariant => "`--bound invariant`: the invariant set alone",
    };
    match b {
        Some(b) => println!(
            "\nbound on ‖q − p‖: {} m, by {} ({rule})",
            num_up(b.epsilon, 7),
            b.certificate.label()
        ),
        None => println!("\nbound on ‖q − p‖: none certified ({rule})"),
    }
}
