//! The recording's static summary, as Markdown: the team, its radii, each class's
//! gains and ε with the certificate that proved it, the guarantee, the verdict and the run's
//! extremes.

use std::fmt::Write;

use tether_sim::campaign::failures;
use tether_sim::{Hypotheses, RunReport};

use super::frame::Frame;

/// The summary document of a run.
pub(super) fn markdown(f: &Frame, report: &RunReport, h: &Hypotheses) -> String {
    let mut s = String::new();
    let rate = 1.0 / f.control_step;
    let _ = writeln!(s, "# {}\n", f.name);
    let _ = writeln!(
        s,
        "{} vehicles in {}-D, controller `{}`, {} s at {rate} Hz; one sample every {} \
         period(s) ({} Hz).\n",
        f.n,
        f.dim,
        report.controller,
        f.duration,
        f.every,
        rate / f.every as f64
    );
    let [r, big_r, rp, big_rp] = h.radii;
    let _ = writeln!(s, "## Radii\n");
    let _ = writeln!(
        s,
        "r = {r} m, R = {big_r} m, r_p = {rp} m, R_p = {big_rp} m; the ε behind r_p and \
         R_p: {} m.\n",
        h.epsilon
    );
    let _ = writeln!(s, "## Classes\n");
    let _ = writeln!(
        s,
        "| class | μ (m/s²) | Δ (m/s²) | α (1/s) | β (1/s²) | v̄ (m/s) | ρ (m/s) | σ (m) | γ (m) | ε (m) | certified ε, and its certificate |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for c in &f.classes {
        let by = h
            .certificates
            .iter()
            .find(|(name, _)| *name == c.name)
            .and_then(|(_, c)| *c);
        let certified = h
            .certified_epsilon
            .iter()
            .find(|(name, _)| *name == c.name)
            .and_then(|(_, e)| *e)
            .map_or("not certified".to_owned(), |e| match by {
                Some(by) => format!("{e} m, by {}", by.label()),
                None => format!("{e} m"),
            });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {certified} |",
            c.name,
            c.accel_bound,
            c.disturbance_bound,
            c.tracker.alpha,
            c.tracker.beta,
            c.tracker.speed_bound,
            c.planner.planner_speed,
            c.planner.sigma,
            c.planner.gamma,
            c.epsilon
        );
    }
    let _ = writeln!(s, "\n## Guarantee\n");
    if h.guaranteed {
        let _ = writeln!(
            s,
            "Props. 3-4 apply: no two vehicles can come closer than r."
        );
        for a in &h.assumptions {
            let _ = writeln!(s, "- assuming {a}");
        }
    } else {
        let _ = writeln!(s, "NOT certified:");
        for why in h.not_certified.iter().chain(&h.violations) {
            let _ = writeln!(s, "- {why}");
        }
    }
    let reasons = failures(report);
    let _ = writeln!(s, "\n## Verdict\n");
    if reasons.is_empty() {
        let _ = writeln!(s, "PASSED: safe, no violations, every vehicle arrived.");
    } else {
        let _ = writeln!(s, "FAILED: {}.", reasons.join("; "));
    }
    let _ = writeln!(s, "\n## Extremes\n");
    match &report.min_vehicle_distance {
        Some(p) => {
            let _ = writeln!(
                s,
                "- least vehicle distance: {} m, vehicles {} and {}, t = {} s",
                p.distance, p.vehicles.0, p.vehicles.1, p.time
            );
        }
        None => {
            let _ = writeln!(s, "- least vehicle distance: no pair came within R");
        }
    }
    if let Some(w) = &report.worst_tracking {
        let _ = writeln!(
            s,
            "- worst ‖q − p‖: {} m = {} ε, vehicle {}, t = {} s",
            w.value, w.ratio, w.vehicle, w.time
        );
    }
    if let Some(w) = &report.worst_speed {
        let _ = writeln!(
            s,
            "- worst ‖q̇‖/v̄: {}, vehicle {}, t = {} s",
            w.ratio, w.vehicle, w.time
        );
    }
    if let Some(w) = &report.worst_input {
        let _ = writeln!(
            s,
            "- worst ‖u‖/μ: {}, vehicle {}, t = {} s",
            w.ratio, w.vehicle, w.time
        );
    }
    let _ = writeln!(
        s,
        "- arrived: {} of {}",
        report.arrived, report.vehicles_count
    );
    s
}
