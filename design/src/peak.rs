//! The peak certificate for the tracker (8) (`paper/PEAK.md`): the exact worst case of
//! ‖q − p‖ in the tracker's linear regime, as a peak-to-peak (L1) gain in closed
//! form, enclosed with outward rounding, and a sound verdict on whether the regime
//! holds.
//!
//! The closed forms, with `den(s) = s² + αs + β`, `σ = α/2`, `w = 4β/α²` and
//! `z = 1 − w` (the sign of `z` is the sign of the discriminant), are derived in the
//! book's design chapter ("The peak certificate in closed form").

use inari::Interval;
use serde::Serialize;

use crate::Real;
use crate::analysis::Verdict;
use crate::enclosure::{between, point};
use crate::error::ParamError;
use crate::impulse::{ImpulseNorms, Roots, UNKNOWN, impulse_norms};
use crate::levels::saturation_levels;
use crate::params::VehicleClass;
use crate::peak_transient::transient_suprema;
use crate::printing::{Print, Rounding, Shown, directed, in_order};

/// The enclosures behind a [`PeakAnalysis`]: `ε_pp`, `sup W` and the reversal limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakEnclosures {
    /// The impulse-response norms at the gains.
    pub norms: ImpulseNorms,
    /// `ε_pp = sup_t E(t)` with `v₀ = 0`: `ω∫|h_ew| + Δ∫|h_ed|`, m. Exact worst case.
    pub epsilon_at_rest: Interval,
    /// `sup_t W(t)` with `v₀ = 0`: `ω∫|h_vw| + Δ∫|h_vd|`, m/s. Exact worst case.
    pub speed_at_rest: Interval,
    /// An upper bound of `sup_t E(t)` for `‖v(0)‖ ≤ v₀`:
    /// `epsilon_at_rest + v₀ sup|h_ed|`, m (equal to it for `v₀ = 0`).
    pub epsilon_pp: Interval,
    /// An upper bound of `sup_t W(t)` for `‖v(0)‖ ≤ v₀`: `speed_at_rest + v₀`, m/s.
    pub speed_peak: Interval,
    /// `ω²/(μ − Δ)`, the least worst-case error of any causal tracker, m.
    pub reversal_limit: Interval,
}

/// The peak certificate evaluated for one class, gains and initial-speed bound.
///
/// Upper bounds (`epsilon_pp`, `speed_peak`) are upper ends of their enclosures, the
/// reversal limit a lower end, and the levels the floats the controller uses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakAnalysis {
    /// α, 1/s.
    pub alpha: Real,
    /// β, 1/s².
    pub beta: Real,
    /// v₀, the bound on the initial speed ‖q̇(0)‖, m/s.
    pub initial_speed: Real,
    /// ε_pp: an upper bound of `sup_t ‖q − p‖` in the linear regime, m. With `v₀ = 0`
    /// it is the exact worst case (rounded up); with `v₀ > 0` it adds
    /// `v₀ sup|h_ed|` to it, which may be loose. A bound on `‖q − p‖` only when the
    /// verdict is certified.
    pub epsilon_pp: Real,
    /// An upper bound of `sup_t ‖q̇‖` in the linear regime, m/s (same reading).
    pub speed_peak: Real,
    /// ε̄ of (8), the controller's float level, m.
    pub error_saturation: Real,
    /// v̄ of (8), the controller's float level, m/s.
    pub speed_bound: Real,
    /// ω = v^d + ρ, m/s.
    pub virtual_speed_bound: Real,
    /// `ω²/(μ − Δ)`, lower end: no causal tracker with `‖u‖ ≤ μ` does better, m.
    pub reversal_limit: Real,
    /// Which closed form the norms come from.
    pub roots: Roots,
    /// Whether `sup W < v̄` and `ε_pp < ε̄` are proven (then the tracker never leaves
    /// its linear region and `‖q − p‖ ≤ ε_pp` for all t).
    pub verdict: Verdict,
}

/// Encloses ε_pp, `sup W` and the reversal limit for `class` at gains (α, β) and
/// initial-speed bound v₀ (m/s), with outward rounding.
///
/// Domain: finite positive α, β and `v₀ ≥ 0`; elsewhere the enclosures are
/// `[0, +∞]`-wide. The `v₀` terms use `v₀ sup_t|h_ed|` and `v₀ sup_t|h_vd| = v₀`:
/// sound, and loose when the initial transient and the input's worst case peak at
/// different times.
pub fn peak_enclosures(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
) -> PeakEnclosures {
    enclosures(class, alpha, beta, initial_speed, Cover::SumOfSups)
}

/// How `sup_t E` and `sup_t W` are bounded for a moving start.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cover {
    /// `v₀ sup|h| +` the limits: a closed form, fast (the designs use it).
    SumOfSups,
    /// The smaller of that and the cover in t of `peak_transient` (complex roots).
    InTime,
}

/// [`peak_enclosures`] with the sharper bound of `sup_t E(t)` and `sup_t W(t)` for
/// v₀ > 0 (`peak_transient`'s cover of `[0, T]` and its tail, for complex roots; the
/// smaller of it and the sum of the sups, never larger). Equal to
/// [`peak_enclosures`] at v₀ = 0 and for real or repeated roots. Some milliseconds a
/// call: for the analysis of given gains, not inside the design's search.
pub fn peak_enclosures_sharp(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
) -> PeakEnclosures {
    enclosures(class, alpha, beta, initial_speed, Cover::InTime)
}

fn enclosures(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
    cover: Cover,
) -> PeakEnclosures {
    let p = class.params();
    let norms = impulse_norms(alpha, beta);
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let delta = point(p.disturbance_bound);
    let v0 = if initial_speed.is_finite() && initial_speed >= 0.0 {
        point(initial_speed)
    } else {
        UNKNOWN
    };
    // PEAK.md: E(t) ≤ v₀|h_ed(t)| + ω∫₀ᵗ|h_ew| + Δ∫₀ᵗ|h_ed|, increasing to its limit for v₀ = 0.
    let epsilon_at_rest = omega * norms.error_per_speed + delta * norms.error_per_disturbance;
    let speed_at_rest = omega * norms.speed_per_speed + delta * norms.speed_per_disturbance;
    // The sum of the sups, and with v₀ > 0 the cover of `peak_transient` where it is
    // smaller (never at v₀ = 0, where the limits are exact).
    let (mut epsilon_pp, mut speed_peak) = (
        epsilon_at_rest + v0 * norms.error_per_initial_speed,
        speed_at_rest + v0,
    );
    let sharp = (cover == Cover::InTime)
        .then(|| transient_suprema(alpha, beta, omega, delta, initial_speed, &norms))
        .flatten();
    if let Some([e, w]) = sharp {
        // sup E ≥ E(∞) = ε_rest and ≥ v₀ sup|h_ed|; sup W ≥ W(0) = v₀ and ≥ W_rest.
        let sharper = |old: Interval, up: Real, low: Real| {
            if up < old.sup() {
                between(low.min(up), up)
            } else {
                old
            }
        };
        let low_e = epsilon_at_rest
            .inf()
            .max((v0 * norms.error_per_initial_speed).inf());
        let low_w = speed_at_rest.inf().max(v0.inf());
        epsilon_pp = sharper(epsilon_pp, e, low_e);
        speed_peak = sharper(speed_peak, w, low_w);
    }
    PeakEnclosures {
        norms,
        epsilon_at_rest,
        speed_at_rest,
        epsilon_pp,
        speed_peak,
        reversal_limit: reversal_enclosure(class),
    }
}

/// Encloses ω²/(μ − Δ), m: no causal tracker with ‖u‖ ≤ μ keeps ‖q − p‖ below it.
fn reversal_enclosure(class: &VehicleClass) -> Interval {
    let p = class.params();
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    omega.sqr() / (point(p.accel_bound) - point(p.disturbance_bound))
}

/// The reversal limit ω²/(μ − Δ) of `class`, m, rounded down: no causal tracker
/// with ‖u‖ ≤ μ keeps ‖q − p‖ below it, whatever its gains.
pub fn reversal_limit(class: &VehicleClass) -> Real {
    reversal_enclosure(class).inf()
}

/// Evaluates the peak certificate for `class` at gains α (1/s), β (1/s²) and
/// initial-speed bound v₀ (m/s, 0 for a team at rest).
///
/// Certified iff `sup W < v̄` and `ε_pp < ε̄` are proven against the controller's
/// float levels ([`saturation_levels`](crate::saturation_levels)) and `v₀ < v̄`.
/// Violated when `v₀ ≥ v̄`, or when the worst case from rest already leaves the
/// linear region (`sup W ≥ v̄` or `ε_pp ≥ ε̄` proven at `v₀ = 0`, which every
/// `v₀ ≥ 0` admits): the certificate then says nothing. Inconclusive otherwise
/// (within rounding, or only the loose `v₀` term crosses a level).
///
/// Errors: α or β not finite and positive, v₀ not finite and non-negative.
pub fn analyse_peak(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
) -> Result<PeakAnalysis, ParamError> {
    analyse_with(class, alpha, beta, initial_speed, Cover::SumOfSups)
}

/// [`analyse_peak`] with [`peak_enclosures_sharp`]: for a moving start (v₀ > 0) and
/// complex roots, ε_pp and `sup ‖q̇‖` bound `sup_t E(t)` and `sup_t W(t)` by a cover
/// in t instead of adding the transient's peak to the input's, so the bound is
/// smaller and some gains are certified here that [`analyse_peak`] leaves
/// inconclusive. The same at v₀ = 0. The designs use [`analyse_peak`]: their
/// closed-form search minimises the sum of the sups.
pub fn analyse_peak_sharp(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
) -> Result<PeakAnalysis, ParamError> {
    analyse_with(class, alpha, beta, initial_speed, Cover::InTime)
}

fn analyse_with(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    initial_speed: Real,
    cover: Cover,
) -> Result<PeakAnalysis, ParamError> {
    for (field, value, what) in [
        ("alpha", alpha, "the derivative gain α (1/s)"),
        ("beta", beta, "the proportional gain β (1/s²)"),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ParamError::new(
                field,
                Shown(value),
                format!("{what} must be a finite positive number"),
            ));
        }
    }
    if !(initial_speed.is_finite() && initial_speed >= 0.0) {
        return Err(ParamError::new(
            "initial_speed",
            Shown(initial_speed),
            "the initial-speed bound v₀ (m/s) must be a finite number, zero or positive",
        ));
    }
    let p = class.params();
    let levels = saturation_levels(p.accel_bound, p.disturbance_bound, alpha, beta);
    let enc = enclosures(class, alpha, beta, initial_speed, cover);
    let verdict = peak_verdict(
        &enc,
        initial_speed,
        levels.speed_bound,
        levels.error_saturation,
    );
    Ok(PeakAnalysis {
        alpha,
        beta,
        initial_speed,
        epsilon_pp: enc.epsilon_pp.sup(),
        speed_peak: enc.speed_peak.sup(),
        error_saturation: levels.error_saturation,
        speed_bound: levels.speed_bound,
        virtual_speed_bound: class.virtual_speed_bound(),
        reversal_limit: enc.reversal_limit.inf(),
        roots: enc.norms.roots,
        verdict,
    })
}

/// The spacing π/ν (s) of the zeros of `h_ed = L⁻¹[−1/den] = −e^{−σt} sin(νt)/ν`
/// (PEAK.md) at gains α (1/s) and β (1/s²), for complex roots `−σ ± iν`
/// (`ν² = β − α²/4 > 0` in floats). `None` where `h_ed` keeps one sign on (0, ∞):
/// real or repeated roots, or α, β not finite and positive.
///
/// The floats are those of the simulated input, not an enclosure: the aligned
/// worst case switches there (see [`aligned_disturbance_sign`]).
pub fn disturbance_half_period(alpha: Real, beta: Real) -> Option<Real> {
    let positive = |x: Real| x.is_finite() && x > 0.0;
    if !(positive(alpha) && positive(beta)) {
        return None;
    }
    let sigma = 0.5 * alpha;
    let nu2 = beta - sigma * sigma;
    let half = std::f64::consts::PI / nu2.sqrt();
    (nu2 > 0.0 && half.is_finite()).then_some(half)
}

/// The sign (±1) of the tracker's aligned worst-case disturbance along its direction
/// at time `t` (s), for a peak at `peak_time` T (s), at gains α (1/s), β (1/s²):
/// `sign h_ed(T − t)` (PEAK.md, "the linear region"), so that `d = Δ s(t) u` drives
/// the linear loop's error e = p − q to `Δ ∫₀ᵀ |h_ed| u` at T, the disturbance part
/// of ε_pp as T → ∞.
///
/// With complex roots the sign flips at the zeros `T − kπ/ν` and is continued past
/// T with the same period 2π/ν (the sign of `−sin(ν(T − t))`), so the error comes
/// back to at least its value at T every 2π/ν; with real or repeated roots `h_ed < 0`
/// throughout and the sign is −1 at every t. Computed from `floor((T − t)/(π/ν))`
/// (no sine): the same bits on every machine. Domain: any finite t and T; a
/// non-finite quotient gives −1.
pub fn aligned_disturbance_sign(alpha: Real, beta: Real, peak_time: Real, t: Real) -> Real {
    let Some(half) = disturbance_half_period(alpha, beta) else {
        return -1.0;
    };
    let k = ((peak_time - t) / half).floor();
    // h_ed < 0 on (0, π/ν), then alternates; k even ⇔ negative.
    if !k.is_finite() || k.rem_euclid(2.0) == 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The sign (±1) of the tracker's aligned worst-case virtual-agent motion along its
/// direction at time `t` (s), for a peak at `peak_time` T (s), at gains α (1/s) and
/// β (1/s²): `sign h_ew(T − t)` (PEAK.md, "the linear region"), so that a virtual
/// agent moving as `w = ω s(t) u` drives the linear loop's error e = p − q to
/// `ω ∫₀ᵀ |h_ew| u` at T, the motion part of ε_pp as T → ∞. The matching
/// disturbance is [`aligned_disturbance_sign`]; both push e along +u.
///
/// `h_ew = L⁻¹[(s + α)/den]`. With real or repeated roots it is positive on
/// [0, ∞) (`(b e^{−at} − a e^{−bt})/(b − a)` with 0 < a < b: its only zero is at a
/// negative time), so the sign is +1 at every t. With complex roots `−σ ± iν`,
/// `h_ew(τ) = e^{−στ}(cos ντ + (σ/ν) sin ντ) ∝ sin(ντ + φ)` with φ = atan(ν/σ), so
/// the sign flips at `τ = (kπ − φ)/ν`, and is continued past T with the same period.
/// Computed from `floor((T − t + φ/ν)/(π/ν))`; φ comes from the platform's `atan`,
/// so the switch times may differ by an ulp between machines (not between runs).
pub fn aligned_motion_sign(alpha: Real, beta: Real, peak_time: Real, t: Real) -> Real {
    let Some((half, lead)) = motion_zeros(alpha, beta) else {
        return 1.0;
    };
    let k = ((peak_time - t + lead) / half).floor();
    // sin(ντ + φ) > 0 for ντ + φ in (0, π): k even ⇔ positive.
    if !k.is_finite() || k.rem_euclid(2.0) == 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// The zeros of `h_ew` for complex roots: their spacing π/ν and the lead φ/ν
/// (s), φ = atan(ν/σ), so that they fall at `(kπ − φ)/ν`; `None` for real or
/// repeated roots, where `h_ew > 0`.
fn motion_zeros(alpha: Real, beta: Real) -> Option<(Real, Real)> {
    let half = disturbance_half_period(alpha, beta)?;
    let nu = std::f64::consts::PI / half;
    Some((half, (nu / (0.5 * alpha)).atan() / nu))
}

/// The times in (0, `until`) (s) at which [`aligned_motion_sign`] flips, ascending,
/// for a peak at `peak_time` (s) at gains α, β: none for real or repeated roots;
/// for complex ones, `T − (kπ − φ)/ν` for every integer k that lands in the range.
/// `None` if there would be more than `most` of them.
pub fn aligned_motion_switches(
    alpha: Real,
    beta: Real,
    peak_time: Real,
    until: Real,
    most: usize,
) -> Option<Vec<Real>> {
    let Some((half, lead)) = motion_zeros(alpha, beta) else {
        return Some(Vec::new());
    };
    // t_k = T + lead − k·half lies in (0, until) for k between these.
    let first = ((peak_time + lead - until) / half).floor() as i64;
    let last = ((peak_time + lead) / half).ceil() as i64;
    let count = usize::try_from(last.saturating_sub(first)).ok()?;
    if count > most.saturating_add(2) {
        return None;
    }
    let mut out: Vec<Real> = (first..=last)
        .rev()
        .map(|k| peak_time + lead - k as Real * half)
        .filter(|&t| t > 0.0 && t < until)
        .collect();
    out.dedup();
    (out.len() <= most).then_some(out)
}

/// The sound verdict of the peak certificate against the float levels v̄ and ε̄.
fn peak_verdict(
    enc: &PeakEnclosures,
    initial_speed: Real,
    speed_bound: Real,
    error_saturation: Real,
) -> Verdict {
    let up = |x: Real| directed(x, 7, Rounding::Up);
    let down = |x: Real| directed(x, 7, Rounding::Down);
    if initial_speed >= speed_bound {
        return Verdict::Violated {
            reason: format!(
                "the initial speed bound v₀ = {} m/s is not below v̄ = {} m/s: the start \
                 may lie outside the linear region",
                Shown(initial_speed),
                Shown(speed_bound)
            ),
        };
    }
    if enc.speed_peak.sup() < speed_bound && enc.epsilon_pp.sup() < error_saturation {
        return Verdict::Certified;
    }
    // A proven excess, with its relative size (lower end).
    let excess = |value: Interval, level: Real, what: &str, unit: &str| -> Option<String> {
        (value.inf() >= level).then(|| {
            let (lvl, val) = in_order((level, Print::Exact), (value.inf(), Print::Down), false, 7);
            let by = ((value - point(level)) / point(level)).inf().max(0.0) * 100.0;
            format!("{what} ≥ {val} ≥ {lvl} {unit} (by {}%)", down(by))
        })
    };
    let speed = excess(
        enc.speed_at_rest,
        speed_bound,
        "sup ‖q̇‖ (from rest)",
        "m/s = v̄",
    );
    let error = excess(
        enc.epsilon_at_rest,
        error_saturation,
        "ε_pp (from rest)",
        "m = ε̄",
    );
    if speed.is_some() || error.is_some() {
        let parts: Vec<String> = [speed, error].into_iter().flatten().collect();
        return Verdict::Violated {
            reason: format!(
                "outside the linear regime: {}; the loop saturates for some admissible \
                 input and the peak certificate says nothing",
                parts.join(", ")
            ),
        };
    }
    let loose = initial_speed > 0.0
        && enc.speed_at_rest.sup() < speed_bound
        && enc.epsilon_at_rest.sup() < error_saturation;
    Verdict::Inconclusive {
        reason: if loose {
            format!(
                "from rest the certificate holds, but the bound for ‖q̇(0)‖ ≤ v₀ = {} m/s \
                 (ε_pp ≤ {} m vs ε̄ = {} m, sup ‖q̇‖ ≤ {} m/s vs v̄ = {} m/s) adds the \
                 initial transient's peak to the input's and crosses a level",
                Shown(initial_speed),
                up(enc.epsilon_pp.sup()),
                Shown(error_saturation),
                up(enc.speed_peak.sup()),
                Shown(speed_bound)
            )
        } else {
            format!(
                "undecided within rounding: ε_pp ∈ [{}, {}] m vs ε̄ = {} m, sup ‖q̇‖ ∈ [{}, {}] \
                 m/s vs v̄ = {} m/s",
                down(enc.epsilon_pp.inf()),
                up(enc.epsilon_pp.sup()),
                Shown(error_saturation),
                down(enc.speed_peak.inf()),
                up(enc.speed_peak.sup()),
                Shown(speed_bound)
            )
        },
    }
}

#[cfg(test)]
mod tests;
