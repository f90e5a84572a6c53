//! Sec. VI: Fig. 4 and the text around it (two vehicles swap places).

use tether_design::{
    DesignOptions, GuaranteeRadii, Variant, VehicleClass, analyse_best_lambda, optimise,
};

use super::comparison::{Case, Comparison, Fig4Series, m, min_distance, no_collision, run_case, s};
use crate::Real;
use crate::error::ReportError;
use crate::paper::{PAPER_SWAP, PAPER_SWAP_BASELINE, PAPER_SWAP_MATCHED, SEC_VI};

const FIGURE: &str = "Sec. VI, Fig. 4";

/// Runs the three controllers of Sec. VI, appends their comparisons to `rows` and
/// returns Fig. 4(b)'s series.
pub(super) fn compare(rows: &mut Vec<Comparison>) -> Result<Fig4Series, ReportError> {
    let two = run_case(PAPER_SWAP, |_| {})?;
    let base = run_case(PAPER_SWAP_BASELINE, |_| {})?;
    let matched = run_case(PAPER_SWAP_MATCHED, |_| {})?;
    let r = SEC_VI.safety_radius;
    let t_closest = two
        .report
        .min_vehicle_distance
        .map_or(Real::NAN, |p| p.time);
    rows.push(Comparison {
        figure: FIGURE,
        quantity: "time of closest approach, two-layer".into(),
        paper: "about 7 s".into(),
        tether: s(t_closest),
        agrees: SEC_VI.closest_approach.admits(t_closest),
        tolerance: "±0.5 s".into(),
        note: String::new(),
    });
    for (name, c, note) in [
        ("two-layer", &two, ""),
        (
            "baseline, printed k_p = 100, k_v = 60",
            &base,
            "saturated at μ, the printed gains reach far higher speeds than the two-layer \
             controller, and R = 0.35 m leaves no room to brake",
        ),
        ("baseline, speed-matched (Tether's variant)", &matched, ""),
    ] {
        rows.push(no_collision(
            FIGURE,
            format!("stays above r = 0.3 m, {name}"),
            c.report.min_vehicle_distance,
            r,
            note.into(),
        ));
    }
    for (name, c) in [("printed gains", &base), ("speed-matched", &matched)] {
        rows.push(deadlock(name, c, r));
    }
    let (arrived, text) = super::comparison::arrivals(&two.report);
    rows.push(Comparison {
        figure: FIGURE,
        quantity: "two-layer: both vehicles reach their goals".into(),
        paper: "yes".into(),
        tether: text,
        agrees: arrived,
        tolerance: "every vehicle arrives".into(),
        note: String::new(),
    });
    let track = two.report.worst_tracking.map_or(Real::NAN, |w| w.value);
    rows.push(Comparison {
        figure: FIGURE,
        quantity: "max ‖q − p‖ within ε (ε = 0.0075 m from R = r + 4ε + 0.02)".into(),
        paper: format!("≤ {}", m(two.epsilon)),
        tether: m(track),
        agrees: track < two.epsilon,
        tolerance: "max ‖q − p‖ < ε".into(),
        note: "the rule R = r + 4ε + 0.02 with R = 0.35 m implies ε = 0.0075 m, which the \
               gains α = 8.9, β = 80 do not achieve"
            .into(),
    });
    rows.push(prop3(r)?);
    Ok(Fig4Series {
        two_layer: two.distances,
        baseline: base.distances,
        matched: matched.distances,
        safety_radius: r,
    })
}

/// The baseline's deadlock: the paper's vehicles stall at 0.31 m.
fn deadlock(name: &str, c: &Case, r: Real) -> Comparison {
    let deadlocked = !c.report.deadlocked.is_empty();
    let d = c.distances.last_vehicle_distance();
    let collided = min_distance(c.report.min_vehicle_distance) <= r;
    Comparison {
        figure: FIGURE,
        quantity: format!("baseline deadlock, steady distance, {name}"),
        paper: "deadlock at 0.31 m".into(),
        tether: if collided {
            "collision (no deadlock)".into()
        } else if deadlocked {
            format!("deadlock at {}", m(d))
        } else {
            format!("no deadlock; final distance {}", m(d))
        },
        agrees: deadlocked && !collided && SEC_VI.deadlock_distance.admits(d),
        tolerance: "deadlock, distance 0.31 ± 0.005 m".into(),
        note: if deadlocked && !collided {
            "the deadlock is reproduced; its distance depends on the gains, which the \
             paper's printed values do not explain"
                .into()
        } else {
            String::new()
        },
    }
}

/// Whether R = 0.35 m is certified by Prop. 3 at the paper's gains, and the least
/// R certified at the optimal ones. The class and gains are the shipped scenario's,
/// not typed in again.
fn prop3(r: Real) -> Result<Comparison, ReportError> {
    let swap = PAPER_SWAP.scenario()?;
    let c = &swap.file.classes[0];
    let class = VehicleClass::new(c.params(), "class[0].")?;
    let (alpha, beta) = c.alpha.zip(c.beta).ok_or(ReportError::NoGains {
        scenario: PAPER_SWAP.name,
    })?;
    let opts = DesignOptions::default();
    let at_paper = analyse_best_lambda(&class, alpha, beta, &opts);
    let optimal = optimise(&class, &opts).ok();
    let least_r = optimal
        .as_ref()
        .filter(|d| d.analysis.verdict.is_certified())
        .map(|d| {
            GuaranteeRadii::new(r, None, Variant::Communicated, d.analysis.epsilon).least_sensing
        });
    Ok(Comparison {
        figure: FIGURE,
        quantity: "R = 0.35 m satisfies Prop. 3 (m = 2 kg)".into(),
        paper: "yes".into(),
        tether: format!(
            "{}; least certified R (optimal gains, continuous-time control) {}",
            if at_paper.verdict.is_certified() {
                "(9) holds at α = 8.9, β = 80"
            } else {
                "no: (9) fails at α = 8.9, β = 80"
            },
            least_r.map_or("none".into(), m)
        ),
        agrees: at_paper.verdict.is_certified()
            && least_r.is_some_and(|l| l <= SEC_VI.sensing_radius),
        tolerance: "interval-certified (9) and R > r + 4ε + 2⁻¹⁰ r_p".into(),
        note: format!(
            "Prop. 3 is far more conservative than the paper's numbers: {}",
            at_paper.verdict.reason().unwrap_or("(9) holds")
        ),
    })
}
