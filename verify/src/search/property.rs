//! What every case checks: each guarantee of the certificate as a property with a
//! ratio (1 is the bound), and the run that measures them.
//!
//! The ratios are float measurements of a simulation, not certificates: a search
//! finds counterexamples and the closest approach to each bound, it proves nothing.

use serde::Serialize;
use tether_sim::{
    Agent, BuiltScenario, Observer, RunReport, Scenario, ScenarioFile, Stop, Vector, Violation,
};

use super::template::{Mutant, Template};

/// A guarantee a case checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Property {
    /// ‖q_i − q_j‖ > r (ratio r / least distance).
    VehicleDistance,
    /// ‖p_i − p_j‖ > r_p (ratio r_p / least distance).
    VirtualDistance,
    /// ‖q − p‖ < ε, the ε the radii are built from (ratio max ‖q − p‖ / ε).
    TrackingRadii,
    /// ‖q − p‖ < ε of Prop. 3 for each vehicle's class.
    TrackingProp3,
    /// ‖q − p‖ ≤ ε_h of the held loop's peak certificate, for cases from rest.
    TrackingPeak,
    /// ‖q̇‖ ≤ v̄ (Prop. 1; ratio max ‖q̇‖ / v̄).
    Speed,
    /// ‖u‖ ≤ μ ((8); ratio max ‖u‖ / μ).
    Input,
    /// Assumption IV.2: no moving desired trajectory's clock advances while another
    /// virtual agent is within R_p (ratio: the periods where one did).
    ClockPause,
    /// Every state and input finite (ratio 1 when one was not).
    Finite,
}

impl Property {
    /// Every property, in report order.
    pub const ALL: [Self; 9] = [
        Self::VehicleDistance,
        Self::VirtualDistance,
        Self::TrackingRadii,
        Self::TrackingProp3,
        Self::TrackingPeak,
        Self::Speed,
        Self::Input,
        Self::ClockPause,
        Self::Finite,
    ];

    /// Its name in reports and file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::VehicleDistance => "vehicle-distance",
            Self::VirtualDistance => "virtual-distance",
            Self::TrackingRadii => "tracking-radii",
            Self::TrackingProp3 => "tracking-prop3",
            Self::TrackingPeak => "tracking-peak",
            Self::Speed => "speed",
            Self::Input => "input",
            Self::ClockPause => "clock-pause",
            Self::Finite => "finite",
        }
    }

    /// What it states.
    pub fn statement(self) -> &'static str {
        match self {
            Self::VehicleDistance => "‖q_i − q_j‖ > r",
            Self::VirtualDistance => "‖p_i − p_j‖ > r_p",
            Self::TrackingRadii => "‖q − p‖ < ε (the radii's)",
            Self::TrackingProp3 => "‖q − p‖ < ε (Prop. 3)",
            Self::TrackingPeak => "‖q − p‖ ≤ ε_h (held peak, from rest)",
            Self::Speed => "‖q̇‖ ≤ v̄ (Prop. 1)",
            Self::Input => "‖u‖ ≤ μ (8)",
            Self::ClockPause => "IV.2: clocks paused within R_p",
            Self::Finite => "finite states and inputs",
        }
    }
}

/// One property's measurement in one case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Observed {
    /// Which.
    pub property: Property,
    /// Seen over bound (1: the bound reached); for the distances, bound over seen.
    pub ratio: f64,
    /// Whether the case broke it.
    pub broken: bool,
}

/// How a case ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum CaseOutcome {
    /// It ran; each applicable property measured.
    Ran {
        /// Simulated time, s.
        simulated: f64,
        /// The measurements (a property that does not apply is absent).
        observed: Vec<Observed>,
    },
    /// Not run: the start breaks the guarantee's hypotheses (a generator that
    /// should not produce it; counted, never a counterexample).
    Refused {
        /// Why.
        reason: String,
    },
    /// Not run: the case could not be built, or its run panicked (a bug in
    /// Tether; the search reports it as an error).
    Error {
        /// What failed.
        reason: String,
    },
}

impl CaseOutcome {
    /// The properties this case broke.
    pub fn broken(&self) -> Vec<Property> {
        match self {
            Self::Ran { observed, .. } => observed
                .iter()
                .filter(|o| o.broken)
                .map(|o| o.property)
                .collect(),
            Self::Refused { .. } | Self::Error { .. } => Vec::new(),
        }
    }

    /// Whether it broke `property`.
    pub fn breaks(&self, property: Property) -> bool {
        self.broken().contains(&property)
    }
}

/// Watches Assumption IV.2: a moving trajectory's clock that advances over a period
/// that began with another virtual agent closer than R_p − 2ωh (so within R_p for
/// the whole period, each agent moving at most ωh) breaks it.
struct ClockWatch {
    inner: f64,
    moving: Vec<bool>,
    previous: Vec<([f64; 3], f64)>,
    broken: u64,
}

impl ClockWatch {
    fn remember<const D: usize>(&mut self, agents: &[Agent<D>]) {
        self.previous.clear();
        self.previous.extend(agents.iter().map(|a| {
            let mut p = [0.0; 3];
            p[..D].copy_from_slice(a.virtual_position.as_slice());
            (p, a.clock)
        }));
    }
}

impl<const D: usize> Observer<D> for ClockWatch {
    fn on_start(&mut self, _t: f64, agents: &[Agent<D>]) {
        self.remember(agents);
    }

    fn on_tick(&mut self, _t: f64, agents: &[Agent<D>], _inputs: &[Vector<D>]) {
        let inner2 = self.inner * self.inner;
        for (i, a) in agents.iter().enumerate() {
            let (p, clock) = self.previous[i];
            if !self.moving[i] || a.clock <= clock {
                continue;
            }
            let near = self.previous.iter().enumerate().any(|(j, (q, _))| {
                j != i && (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>() < inner2
            });
            if near {
                self.broken += 1;
            }
        }
        self.remember(agents);
    }
}

/// Which trajectories move, the fastest of them (m/s) and the control period (s).
fn clocks<const D: usize>(s: &tether_sim::Simulation<D>) -> (Vec<bool>, f64, f64) {
    let t = s.trajectories();
    (
        t.iter().map(|t| t.is_moving()).collect(),
        t.iter().map(|t| t.speed_bound()).fold(0.0, f64::max),
        s.settings().control_step,
    )
}

fn run_with(simulation: &mut BuiltScenario, watch: Option<&mut ClockWatch>) -> RunReport {
    match (simulation, watch) {
        (BuiltScenario::Two(s), Some(w)) => s.run(w),
        (BuiltScenario::Three(s), Some(w)) => s.run(w),
        (BuiltScenario::Two(s), None) => s.run(&mut tether_sim::NoObserver),
        (BuiltScenario::Three(s), None) => s.run(&mut tether_sim::NoObserver),
    }
}

/// Builds and runs `file` (a case of `template`) and measures every property.
/// `from_rest` says whether the peak certificate's hypothesis holds. An error is a
/// case Tether cannot build (a bug in the generator).
pub fn evaluate(
    template: &Template,
    file: ScenarioFile,
    from_rest: bool,
    cache: &tether_sim::DesignCache,
) -> Result<CaseOutcome, tether_sim::ScenarioError> {
    let scenario = Scenario { file };
    let mut run = scenario.build_with(cache)?;
    if !run.hypotheses.violations.is_empty() {
        return Ok(CaseOutcome::Refused {
            reason: run.hypotheses.violations.join("; "),
        });
    }
    if template.mutant == Some(Mutant::BarrierZeroInside) {
        match &mut run.simulation {
            BuiltScenario::Two(s) => s.plant_barrier_hole(),
            BuiltScenario::Three(s) => s.plant_barrier_hole(),
        }
    }
    let [r, _, rp, big_rp] = run.hypotheses.radii;
    let (moving, omega, h) = match &run.simulation {
        BuiltScenario::Two(s) => clocks(s),
        BuiltScenario::Three(s) => clocks(s),
    };
    let rho = scenario
        .file
        .classes
        .iter()
        .map(|c| c.planner_speed)
        .fold(0.0, f64::max);
    let mut watch = moving.iter().any(|&m| m).then(|| ClockWatch {
        inner: (big_rp - 2.0 * (omega + rho) * h) * (1.0 - 1e-9),
        moving: moving.clone(),
        previous: Vec::new(),
        broken: 0,
    });
    let report = run_with(&mut run.simulation, watch.as_mut());
    let mut observed = Vec::new();
    let mut add = |property, ratio: f64, broken: bool| {
        observed.push(Observed {
            property,
            ratio,
            broken,
        })
    };
    let finite = !matches!(
        report.stopped_early,
        Some(Stop::NonFiniteInput { .. } | Stop::NonFiniteState { .. })
    ) && !report
        .violations
        .iter()
        .any(|v| matches!(v, Violation::NonFinite { .. }));
    add(Property::Finite, if finite { 0.0 } else { 1.0 }, !finite);
    // Broken where the sim recorded the violation (with its tolerances for the
    // rounding of the saturations: ‖q̇‖ > v̄ (1 + 10⁻⁹), ‖u‖ > μ (1 + 10⁻¹²)).
    let recorded = |kind: fn(&Violation) -> bool| report.violations.iter().any(kind);
    let collided = recorded(|v| matches!(v, Violation::Collision { .. }));
    if let Some(m) = report.min_vehicle_distance {
        add(
            Property::VehicleDistance,
            r / m.distance,
            collided || m.distance <= r,
        );
    }
    let crossed = matches!(report.stopped_early, Some(Stop::BarrierCrossing { .. }));
    if let Some(m) = report.min_virtual_distance {
        add(
            Property::VirtualDistance,
            rp / m.distance,
            crossed || m.distance <= rp,
        );
    } else if crossed {
        add(Property::VirtualDistance, 1.0, true);
    }
    if let Some(w) = report.worst_tracking {
        let broken = recorded(|v| matches!(v, Violation::TrackingBound { .. }));
        add(Property::TrackingRadii, w.ratio, broken);
    }
    // Per vehicle against its class's certified bounds.
    let bound_of = |v: &tether_sim::VehicleReport, peak: bool| {
        template
            .classes
            .iter()
            .find(|c| c.name == v.class)
            .and_then(|c| {
                if peak {
                    c.peak_epsilon
                } else {
                    c.prop3_epsilon
                }
            })
    };
    for (property, peak) in [
        (Property::TrackingProp3, false),
        (Property::TrackingPeak, true),
    ] {
        if peak && !from_rest {
            continue;
        }
        let worst = report
            .vehicles
            .iter()
            .filter_map(|v| bound_of(v, peak).map(|e| (v.max_tracking_error / e, v, e)))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((ratio, v, e)) = worst {
            // Prop. 3's bound is strict, the peak certificate's is not.
            let broken = if peak {
                v.max_tracking_error > e
            } else {
                v.max_tracking_error >= e
            };
            add(property, ratio, broken);
        }
    }
    if let Some(w) = report.worst_speed {
        let broken = recorded(|v| matches!(v, Violation::SpeedBound { .. }));
        add(Property::Speed, w.ratio, broken);
    }
    if let Some(w) = report.worst_input {
        let broken = recorded(|v| matches!(v, Violation::InputBound { .. }));
        add(Property::Input, w.ratio, broken);
    }
    if let Some(w) = &watch {
        add(Property::ClockPause, w.broken as f64, w.broken > 0);
    }
    // In report order, so that a row read back from disk is the row written.
    observed.sort_by_key(|o| o.property);
    Ok(CaseOutcome::Ran {
        simulated: report.time,
        observed,
    })
}
