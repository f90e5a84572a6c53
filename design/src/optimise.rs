//! The optimal design: minimise ε of (10) over α, β, λ > 0 subject to (9).
//!
//! For each λ the problem is the geometric program of `geometric_program`, and
//! its optimum has a closed form ([`alpha_at_fixed_lambda`]): with β on the
//! boundary of (9), ε is a unimodal function of α whose minimum is a root of a
//! quadratic or the kink of the max in (10). An outer search over λ finishes it.
//! λ lives on `(λ_min, ∞)` (see [`lambda_min`]); the search runs on
//! `τ = ln(λ − λ_min)`: a coarse scan brackets the best λ, then Brent's method
//! polishes it. At each λ, β is snapped to the boundary of (9) in closed form and α
//! is polished to rounding by a one-dimensional search (see [`polish_alpha`]). At
//! the best λ, clarabel solves the geometric program itself (its result used only
//! with status `Solved`), and the polish from its α is kept where it does better:
//! the closed form is checked by an independent method on every design, at the cost
//! of one solve instead of one per λ.
//!
//! The search runs at unit scale and the scaling laws (the book's design chapter) carry its
//! gains back: the optimum for (μ, Δ, ω) is the optimum for (1, Δ/μ, 1) with
//! `(α, β) → (s α, s² β)`, `s = μ/ω`, and `ε* → ε* ω²/μ`. So clarabel only ever sees
//! one well-scaled family of programs, whatever the units, and the interval check is
//! redone at the mapped gains, so the verdict is about the class as given. Inputs
//! whose mapped gains or bounds would leave binary64's range are refused up front
//! ([`NoDesign::OutOfRange`]): μ and ω from 1e-200 to 1e200 and `μ/ω` from 1e-100 to
//! 1e100 keep every intermediate of (9) and (10) within 1e±300.

use serde::Serialize;

use crate::Real;
use crate::analysis::{
    Analysis, Verdict, analyse, epsilon_float, prop3_enclosures, psi_beta_slope, psi_float,
    violated_for_every_lambda,
};
use crate::bound::Bound;
use crate::geometric_program::{FixedLambda, KktBackend, solve_fixed_lambda};
use crate::line_search::brent;
use crate::params::Gains;
use crate::params::{ClassParams, VehicleClass};
use crate::printing::{Print, Rounding, Shown, directed, in_order};

/// Settings of the optimiser.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignOptions {
    /// The relative margin kept inside (9): designs satisfy
    /// `ψ ≤ (1 − margin)(μ−Δ)/2`. Must be in (0, 0.5). Default 1e-6: it costs about
    /// a millionth of ε and dwarfs every rounding error, so each design the
    /// optimiser returns is certified by the interval check.
    pub margin: Real,
    /// Absolute tolerance of the outer search on `ln(λ − λ_min)`. Default 1e-6.
    pub lambda_tolerance: Real,
    /// clarabel's linear-system backend, for the geometric program solved at the
    /// best λ of each design.
    pub backend: KktBackend,
    /// Which certificates bound ‖q − p‖ in team designs ([`design_team`](crate::design_team)),
    /// and which one optimal gains minimise there. Default [`Bound::Prop3`]: the paper's rule.
    pub bound: Bound,
    /// The branch-and-bound's budget of cells for the invariant set (under
    /// [`Bound::Invariant`]). Default 100,000, the verify crate's.
    pub invariant_budget: u64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            margin: 1e-6,
            lambda_tolerance: 1e-6,
            backend: KktBackend::default(),
            bound: Bound::Prop3,
            invariant_budget: 100_000,
        }
    }
}

/// An optimal design of one class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Prop. 3 at the optimal gains (its verdict is the interval check).
    pub analysis: Analysis,
    /// The least λ at which (9) can hold with the margin.
    pub lambda_min: Real,
    /// How many values of λ the search tried (a closed-form fixed-λ optimum and
    /// its polish each; clarabel solves the program once, at the best λ).
    pub solves: u32,
}

/// Why no design was returned: an answer, not an input error.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum NoDesign {
    /// No gains satisfy (9) (with the margin).
    Infeasible {
        /// Why, with the numbers.
        reason: String,
    },
    /// The solver did not reach `Solved` anywhere useful.
    SolverFailure {
        /// The statuses seen.
        reason: String,
    },
    /// The class lies outside the numeric range the design supports (see the module
    /// docs): bad input, not an answer about the class.
    OutOfRange {
        /// The parameter to change, e.g. `accel_bound`.
        field: String,
        /// Its value, as messages show numbers.
        value: String,
        /// The supported range and the numbers that leave it.
        reason: String,
    },
}

impl NoDesign {
    /// The reason, for messages.
    pub fn reason(&self) -> &str {
        match self {
            Self::Infeasible { reason }
            | Self::SolverFailure { reason }
            | Self::OutOfRange { reason, .. } => reason,
        }
    }
}

/// The range of μ (m/s²) and of ω (m/s) that the design supports.
pub(crate) const VALUE_RANGE: (Real, Real) = (1e-200, 1e200);
/// The range of `μ/ω` (1/s), the scale of α (β scales as its square).
const GAIN_SCALE_RANGE: (Real, Real) = (1e-100, 1e100);

/// The parameter that sets ω in messages: ρ, or v^d where it is the larger part.
fn omega_field(p: &ClassParams) -> (&'static str, Real) {
    if p.planner_speed >= p.desired_speed_bound {
        ("planner_speed", p.planner_speed)
    } else {
        ("desired_speed_bound", p.desired_speed_bound)
    }
}

/// Of μ and ω, the parameter furthest from 1 in its unit: the one to blame for a
/// scale out of range.
fn furthest_out(class: &VehicleClass) -> (&'static str, Real) {
    let p = class.params();
    if p.accel_bound.log10().abs() >= class.virtual_speed_bound().log10().abs() {
        ("accel_bound", p.accel_bound)
    } else {
        omega_field(p)
    }
}

/// [`NoDesign::OutOfRange`] when `class` lies outside the supported numeric range
/// (see the module docs), naming the parameter to change.
pub(crate) fn range_error(class: &VehicleClass) -> Option<NoDesign> {
    let p = class.params();
    let (mu, omega) = (p.accel_bound, class.virtual_speed_bound());
    let inside = |x: Real, (lo, hi): (Real, Real)| x >= lo && x <= hi;
    let scale = mu / omega;
    let (field, value) = if !inside(mu, VALUE_RANGE) {
        ("accel_bound", mu)
    } else if !inside(omega, VALUE_RANGE) {
        omega_field(p)
    } else if !inside(scale, GAIN_SCALE_RANGE) {
        furthest_out(class)
    } else {
        return None;
    };
    // μ/ω may itself overflow: shown as a power of ten then.
    let scale = if scale.is_finite() && scale > 0.0 {
        directed(scale, 3, Rounding::Up)
    } else {
        format!("1e{:.0}", mu.log10() - omega.log10())
    };
    Some(NoDesign::OutOfRange {
        field: field.to_owned(),
        value: Shown(value).to_string(),
        reason: format!(
            "outside the supported numeric range: the design needs μ and ω = v^d + ρ each \
             from 1e-200 to 1e200 (m/s², m/s) and μ/ω from 1e-100 to 1e100 1/s (the gains \
             scale as α ∝ μ/ω, β ∝ (μ/ω)² and ε as ω²/μ); here μ = {} m/s², ω = {} m/s, \
             μ/ω = {scale} 1/s",
            Shown(mu),
            Shown(omega)
        ),
    })
}

/// The least λ at which (9) can hold with relative margin `margin`, or `None` when
/// no λ can: `ψ > Δ + c_v/(e^λ − 1)` for all gains, so (9) needs
/// `λ > ln(1 + c_v/(T − Δ))` with `c_v = (μ+Δ)/2`, `T = (1 − margin)(μ−Δ)/2`,
/// and `T > Δ` (roughly μ > 3Δ) for any λ at all.
pub fn lambda_min(class: &VehicleClass, margin: Real) -> Option<Real> {
    let p = class.params();
    let c_v = 0.5 * (p.accel_bound + p.disturbance_bound);
    let slack = (1.0 - margin) * 0.5 * (p.accel_bound - p.disturbance_bound) - p.disturbance_bound;
    (slack > 0.0).then(|| (c_v / slack).ln_1p())
}

/// The largest β with `ψ ≤ (1 − margin)(μ−Δ)/2` at fixed (α, λ) (ψ is affine in β),
/// or `None` when even β → 0 violates it.
pub(crate) fn beta_on_boundary(
    class: &VehicleClass,
    alpha: Real,
    lambda: Real,
    margin: Real,
) -> Option<Real> {
    let p = class.params();
    let target = (1.0 - margin) * 0.5 * (p.accel_bound - p.disturbance_bound);
    let at_zero = psi_float(
        class,
        &Gains {
            alpha,
            beta: 0.0,
            lambda,
        },
    );
    let slope = psi_beta_slope(class, alpha, lambda);
    let beta = (target - at_zero) / slope;
    (beta.is_finite() && beta > 0.0).then_some(beta)
}

/// ε at (α, λ) with β on the margin boundary of (9), or `None` where no β > 0 fits.
fn epsilon_on_boundary(
    class: &VehicleClass,
    alpha: Real,
    lambda: Real,
    margin: Real,
) -> Option<(Gains, Real)> {
    let beta = beta_on_boundary(class, alpha, lambda, margin)?;
    let gains = Gains {
        alpha,
        beta,
        lambda,
    };
    Some((gains, epsilon_float(class, &gains)))
}

/// The α of the fixed-λ optimum (β on the margin boundary of (9)) in closed form,
/// or `None` where no β > 0 fits (9) at λ (`B ≤ 0` or `K ≤ 0` below).
///
/// With `a = αω`, `c_v = (μ+Δ)/2`, `T = (1 − margin)(μ−Δ)/2`, `E = e^{−λ}`,
/// `D = 1 − E`, `K = 1 − λE/D`, `B = T − Δ − c_v E/D` and `s = D B`, (9) on its
/// boundary gives `β = (B − a/D) α²/((c_v + a) K)`, so that (10) is
///
/// `ε(α) = ((c_v + a)/α²) · max{T K D/(s − a), λ}`, for `0 < a < s`.
///
/// The first factor falls with a. The transient branch λ wins below the kink
/// `a_k = s − T K D/λ`, where ε falls. On the ultimate branch,
/// `d/da ln ε = 1/(c_v + a) − 2/a + 1/(s − a)`, whose sign is that of
/// `2a² + (3c_v − s) a − 2 c_v s`: negative at 0 and positive at s, so one root
/// `a_u` in (0, s), a minimum. Hence ε is unimodal in α with its minimum at
/// `α* = max(a_u, a_k)/ω`. Units: α in 1/s; λ dimensionless. The polish
/// ([`polish_alpha`]) takes it from here to the float optimum.
pub(crate) fn alpha_at_fixed_lambda(
    class: &VehicleClass,
    lambda: Real,
    margin: Real,
) -> Option<Real> {
    let FixedLambda {
        omega,
        c_v,
        target,
        d,
        k,
        b,
        ..
    } = FixedLambda::at(class, lambda, margin)?;
    let s = d * b;
    // The positive root of 2a² + (3c_v − s) a − 2 c_v s, in the form that does not
    // cancel: (√disc − l)/4 = 4 c_v s/(l + √disc) for l = 3c_v − s ≥ 0.
    let l = 3.0 * c_v - s;
    let root = (l * l + 16.0 * c_v * s).sqrt();
    let a_u = if l >= 0.0 {
        4.0 * c_v * s / (l + root)
    } else {
        0.25 * (root - l)
    };
    let a_k = s - target * k * d / lambda;
    let alpha = a_u.max(a_k) / omega;
    (alpha.is_finite() && alpha > 0.0).then_some(alpha)
}

/// Half-width, in `ln α`, of the first bracket of the α polish.
const ALPHA_BRACKET: Real = 0.05;

/// The fixed-λ optimum to rounding: a starting α (the closed form's, or
/// clarabel's) refined by Brent's method on `ln α`, with β on the boundary.
///
/// clarabel stops at its tolerances (about 1e-8 relative), and ε at its α inherits
/// an error of that size that varies irregularly with λ. The outer search over λ
/// compares values a few 1e-8 apart, so that noise misleads it (it once settled
/// 1.3e-5 above the optimum); the closed form's α carries rounding of its own. The
/// polish is sound: for fixed λ the program is convex in `(ln α, ln β, ln t)`, so
/// its value, `ln ε` minimised over `ln β` (that is, β on the boundary, since ε
/// falls as β grows), is convex in `ln α` and Brent's unimodal search finds its
/// minimum. The search runs on the offset from the starting `ln α`, so that its
/// tolerance is absolute, and widens its bracket while the minimum sits at an end.
fn polish_alpha(
    class: &VehicleClass,
    alpha: Real,
    lambda: Real,
    margin: Real,
) -> Option<(Gains, Real)> {
    let at = |offset: Real| epsilon_on_boundary(class, alpha * offset.exp(), lambda, margin);
    let objective = |offset: Real| at(offset).map_or(Real::INFINITY, |(_, e)| e);
    let mut best = at(0.0).map_or((0.0, Real::INFINITY), |(_, e)| (0.0, e));
    let mut half = ALPHA_BRACKET;
    for _ in 0..8 {
        let m = brent(objective, -half, half, 1e-12, 200);
        if m.f < best.1 {
            best = (m.x, m.f);
        }
        if m.x.abs() < 0.99 * half {
            break;
        }
        half *= 4.0;
    }
    at(best.0)
}

/// The outer search's evaluations of ε(λ), with the best design seen.
struct LambdaSearch<'a> {
    class: &'a VehicleClass,
    opts: &'a DesignOptions,
    lambda_min: Real,
    scale: Real,
    best: Option<(Gains, Real)>,
    failures: Vec<String>,
    solves: u32,
}

impl LambdaSearch<'_> {
    /// ε at the fixed-λ optimum for `λ = λ_min + scale·e^τ`, or ∞ when no design
    /// was found there: the closed form's α ([`alpha_at_fixed_lambda`]), polished.
    fn epsilon(&mut self, tau: Real) -> Real {
        let lambda = self.lambda_min + self.scale * tau.exp();
        self.solves += 1;
        let margin = self.opts.margin;
        let Some((gains, eps)) = alpha_at_fixed_lambda(self.class, lambda, margin)
            .and_then(|alpha| polish_alpha(self.class, alpha, lambda, margin))
        else {
            self.failures
                .push(format!("no β > 0 satisfies (9) at λ = {lambda}"));
            return Real::INFINITY;
        };
        if self.best.is_none_or(|(_, best)| eps < best) {
            self.best = Some((gains, eps));
        }
        eps
    }
}

/// The scan offsets `λ − λ_min`, in units of `max(1, λ_min)`: half-decades from
/// 1e-3 to 1e3.
const SCAN: [Real; 13] = [
    1e-3, 3.16e-3, 1e-2, 3.16e-2, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0, 316.0, 1000.0,
];

/// The gains that minimise ε of (10) subject to (9) with the margin of `opts`.
///
/// Returns [`NoDesign::Infeasible`] when (9) cannot hold (μ ≤ 3Δ, up to the
/// margin), [`NoDesign::OutOfRange`] outside the supported numeric range (see the
/// module docs) and [`NoDesign::SolverFailure`] when clarabel never reached `Solved`.
/// The search runs at unit scale (μ = 1, ω = 1) and the gains are mapped back by the
/// scaling laws; the analysis, and so the verdict, is of `class` at those gains.
pub fn optimise(class: &VehicleClass, opts: &DesignOptions) -> Result<Design, NoDesign> {
    let p = class.params();
    if lambda_min(class, opts.margin).is_none() {
        return Err(NoDesign::Infeasible {
            reason: format!(
                "no gains satisfy (9): ψ > Δ for every choice, so (9) needs (μ−Δ)/2 > Δ, \
                 i.e. μ > 3Δ (with the relative margin {}); here μ = {} and Δ = {} m/s². \
                 Raise the acceleration bound above {} m/s² or reduce the disturbance bound",
                Shown(opts.margin),
                Shown(p.accel_bound),
                Shown(p.disturbance_bound),
                directed(
                    3.0 * p.disturbance_bound / (1.0 - 2.0 * opts.margin),
                    7,
                    Rounding::Up
                )
            ),
        });
    }
    if let Some(out) = range_error(class) {
        return Err(out);
    }
    // The unit-scale class: μ = 1, Δ/μ, ω = 1 (only ω enters Prop. 3, not v^d and ρ
    // apart). Valid: Δ/μ < 1/3 here, since (9) is feasible.
    let unit = VehicleClass::new(
        ClassParams {
            accel_bound: 1.0,
            disturbance_bound: p.disturbance_bound / p.accel_bound,
            desired_speed_bound: 0.0,
            planner_speed: 1.0,
            ..*p
        },
        "",
    )
    .map_err(|e| NoDesign::Infeasible {
        reason: e.to_string(),
    })?;
    let at_unit = optimise_at_unit_scale(&unit, opts)?;
    // (μ, Δ) → μ(1, Δ/μ) maps (α, β) → (μα, μ²β); ω: 1 → ω maps them → (α/ω, β/ω²).
    let scale = p.accel_bound / class.virtual_speed_bound();
    let g = at_unit.analysis.gains;
    let gains = Gains {
        alpha: g.alpha * scale,
        beta: g.beta * scale * scale,
        lambda: g.lambda,
    };
    let analysis = analyse(class, gains);
    if at_unit.analysis.verdict.is_certified() && !analysis.verdict.is_certified() {
        // Rounding in the mapping moves ψ by ulps, far inside the margin, and the
        // supported range keeps every intermediate far from overflow: this is not
        // expected, and is reported rather than hidden.
        return Err(NoDesign::SolverFailure {
            reason: format!(
                "the optimal gains, α = {} 1/s and β = {} 1/s² (mapped from unit scale, \
                 where they are certified), are not certified for this class: {}",
                Shown(gains.alpha),
                Shown(gains.beta),
                analysis.verdict.reason().unwrap_or("")
            ),
        });
    }
    Ok(Design {
        analysis,
        lambda_min: at_unit.lambda_min,
        solves: at_unit.solves,
    })
}

/// [`optimise`] for a class at unit scale (μ = 1, ω = 1): the λ search itself.
fn optimise_at_unit_scale(class: &VehicleClass, opts: &DesignOptions) -> Result<Design, NoDesign> {
    let Some(lambda_min) = lambda_min(class, opts.margin) else {
        return Err(NoDesign::Infeasible {
            reason: format!(
                "no gains satisfy (9) at Δ/μ = {}: (9) needs μ > 3Δ",
                Shown(class.disturbance_bound())
            ),
        });
    };
    let mut search = LambdaSearch {
        class,
        opts,
        lambda_min,
        scale: lambda_min.max(1.0),
        best: None,
        failures: Vec::new(),
        solves: 0,
    };
    let taus: Vec<Real> = SCAN.iter().map(|s| s.ln()).collect();
    let values: Vec<Real> = taus.iter().map(|&tau| search.epsilon(tau)).collect();
    let (best, _) = values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("the scan is not empty");
    if !values[best].is_finite() {
        let n = search.failures.len();
        let first = search.failures.first().map_or("", String::as_str);
        return Err(NoDesign::SolverFailure {
            reason: format!(
                "no λ of the scan gave a design ({} values tried): {first}{}",
                SCAN.len(),
                if n > 1 {
                    format!(" (and {} more failures)", n - 1)
                } else {
                    String::new()
                }
            ),
        });
    }
    let lo = taus[best.saturating_sub(1)] - if best == 0 { 2.0 } else { 0.0 };
    let hi = taus[(best + 1).min(taus.len() - 1)] + if best == taus.len() - 1 { 4.0 } else { 0.0 };
    brent(
        |tau| search.epsilon(tau),
        lo,
        hi,
        opts.lambda_tolerance,
        200,
    );
    let (mut gains, eps) = search.best.expect("the scan found a design");
    // The independent check of the closed form at the best λ: clarabel's optimum of
    // the geometric program (used only when `Solved`), polished the same way. Both
    // polishes reach the same minimum (to about 1e-15 relative in ε); should the
    // closed form ever miss it, the solver's start is kept.
    if let Some((g, e)) = solve_fixed_lambda(class, gains.lambda, opts.margin, opts.backend)
        .ok()
        .and_then(|gp| polish_alpha(class, gp.alpha, gains.lambda, opts.margin))
        && e < eps
    {
        gains = g;
    }
    Ok(Design {
        analysis: analyse(class, gains),
        lambda_min,
        solves: search.solves,
    })
}

/// Analyses given (α, β) at the λ that suits them best: the least ε among the λ
/// where (9) holds with the margin, or, if none, the λ where ψ is least (closest to
/// (9)), with a verdict saying whether (9) is proven to fail for every λ.
pub fn analyse_best_lambda(
    class: &VehicleClass,
    alpha: Real,
    beta: Real,
    opts: &DesignOptions,
) -> Analysis {
    let p = class.params();
    let target = (1.0 - opts.margin) * 0.5 * (p.accel_bound - p.disturbance_bound);
    let gains = |lambda| Gains {
        alpha,
        beta,
        lambda,
    };
    let feasible_eps = |ln_lambda: Real| {
        let g = gains(ln_lambda.exp());
        if psi_float(class, &g) <= target {
            epsilon_float(class, &g)
        } else {
            Real::INFINITY
        }
    };
    let psi_of = |ln_lambda: Real| psi_float(class, &gains(ln_lambda.exp()));
    // λ from 1e-4 to 1e4 on 161 log-spaced points, then Brent between neighbours.
    let grid: Vec<Real> = (0..=160)
        .map(|k| (1e-4 as Real).ln() + k as Real * (1e8 as Real).ln() / 160.0)
        .collect();
    let pick = |f: &dyn Fn(Real) -> Real| {
        let (k, _) = grid
            .iter()
            .map(|&x| f(x))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("grid is not empty");
        let (lo, hi) = (grid[k.saturating_sub(1)], grid[(k + 1).min(grid.len() - 1)]);
        let m = brent(f, lo, hi, 1e-9, 200);
        if m.f <= f(grid[k]) { m.x } else { grid[k] }
    };
    if grid.iter().any(|&x| feasible_eps(x).is_finite()) {
        return analyse(class, gains(pick(&feasible_eps).exp()));
    }
    let mut analysis = analyse(class, gains(pick(&psi_of).exp()));
    // Where (9) holds but ε overflows, the analysis's own verdict says so; only a
    // failure to prove (9) is looked at over every λ.
    if !analysis.verdict.is_certified() && analysis.margin <= 0.0 {
        let enc = prop3_enclosures(class, &analysis.gains);
        let lambda = directed(analysis.gains.lambda, 5, Rounding::Down);
        analysis.verdict = if violated_for_every_lambda(class, alpha, beta) {
            let (limit, psi) = in_order(
                (enc.psi_limit.sup(), Print::Up),
                (enc.psi.inf(), Print::Down),
                false,
                7,
            );
            Verdict::Violated {
                reason: format!(
                    "(9) fails for every λ > 0 (proven on a cover of (0, ∞)); where ψ is \
                     least, at λ ≈ {lambda}, ψ ≥ {psi} ≥ {limit} ≥ (μ−Δ)/2 (m/s²)",
                ),
            }
        } else {
            Verdict::Inconclusive {
                reason: format!(
                    "(9) is not proven at the best λ found (λ ≈ {lambda}: ψ ≤ {} and \
                     (μ−Δ)/2 ≥ {} m/s²) and not proven to fail for every λ",
                    directed(enc.psi.sup(), 7, Rounding::Up),
                    directed(enc.psi_limit.inf(), 7, Rounding::Down)
                ),
            }
        };
    }
    analysis
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
        VehicleClass::for_test(mu, delta, vd, rho)
    }

    /// Classes and λ for the checks of the closed form: ordinary, disturbed, near
    /// infeasibility (λ_min large) and far from unit scale.
    fn fixed_lambda_cases() -> Vec<(VehicleClass, Real)> {
        let mut cases = Vec::new();
        for c in [
            class(1.0, 0.0, 0.0, 1.0),
            class(1.0, 0.2, 0.0, 1.0),
            class(12.5, 0.5, 0.3, 0.5),
            class(5.0, 5.0 / 3.0 * (1.0 - 1e-3), 0.0, 0.5),
            class(1e3, 100.0, 2.0, 0.01),
        ] {
            let lmin = lambda_min(&c, 1e-6).unwrap();
            for offset in [1e-3, 0.03, 0.3, 1.0, 3.0, 30.0, 300.0] {
                cases.push((c, lmin + offset * lmin.max(1.0)));
            }
        }
        cases
    }

    #[test]
    fn the_closed_form_fixed_lambda_optimum_matches_a_dense_grid() {
        // Independent of the closed form and of the affine β boundary: at each α of
        // a dense log grid over the feasible α, β is the largest that keeps ψ within
        // the margin target (bisection on ln β with ψ evaluated whole), and ε of
        // (10) is evaluated there. The polished closed-form optimum is never beaten
        // by the grid beyond rounding, and the grid's best comes within its spacing.
        let margin = 1e-6;
        for (c, lambda) in fixed_lambda_cases() {
            let p = c.params();
            let target = (1.0 - margin) * 0.5 * (p.accel_bound - p.disturbance_bound);
            let alpha = alpha_at_fixed_lambda(&c, lambda, margin).unwrap();
            let (_, eps) = polish_alpha(&c, alpha, lambda, margin).unwrap();
            let scale = p.accel_bound / c.virtual_speed_bound();
            let at = |alpha: Real| {
                let psi = |ln_beta: Real| {
                    psi_float(
                        &c,
                        &Gains {
                            alpha,
                            beta: ln_beta.exp(),
                            lambda,
                        },
                    )
                };
                let (mut a, mut b) = ((scale * scale * 1e-30).ln(), (scale * scale * 1e10).ln());
                if psi(a) > target {
                    return Real::INFINITY;
                }
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if psi(m) <= target { a = m } else { b = m }
                }
                let g = Gains {
                    alpha,
                    beta: a.exp(),
                    lambda,
                };
                epsilon_float(&c, &g)
            };
            // A coarse grid over 11 decades of α, then a fine one around its best
            // (the minimum may sit at the kink of the max in (10), where a grid's
            // error is linear in its spacing).
            let search = |lo: Real, hi: Real| {
                let n = 2000;
                (0..=n)
                    .map(|j| lo + (hi - lo) * j as Real / n as Real)
                    .map(|x| (x, at(x.exp())))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap()
            };
            let (lo, hi) = ((scale * 1e-8).ln(), (scale * 1e3).ln());
            let step = (hi - lo) / 2000.0;
            let (x, _) = search(lo, hi);
            let (_, grid) = search(x - 2.0 * step, x + 2.0 * step);
            assert!(
                eps <= grid * (1.0 + 1e-12),
                "{:?} λ = {lambda}: closed form {eps} above the grid's {grid}",
                p
            );
            assert!(
                grid <= eps * (1.0 + 1e-4),
                "{:?} λ = {lambda}: grid {grid} far above {eps}",
                p
            );
        }
    }

    #[test]
    fn the_closed_form_fixed_lambda_optimum_matches_clarabel() {
        // The geometric program solved by clarabel (status Solved only) against the
        // closed form: α within clarabel's tolerance (ε is flat in α at its minimum,
        // so α is fixed only to about the square root of the solver's 1e-8 in ε:
        // 7e-5 relative was seen near infeasibility), and ε after the polish from
        // each start equal to rounding.
        let margin = 1e-6;
        for (c, lambda) in fixed_lambda_cases() {
            let gp = solve_fixed_lambda(&c, lambda, margin, KktBackend::Qdldl)
                .unwrap_or_else(|e| panic!("{:?} λ = {lambda}: {e}", c.params()));
            let alpha = alpha_at_fixed_lambda(&c, lambda, margin).unwrap();
            assert!(
                (alpha / gp.alpha - 1.0).abs() < 1e-3,
                "{:?} λ = {lambda}: α {alpha} vs clarabel's {}",
                c.params(),
                gp.alpha
            );
            let (_, closed) = polish_alpha(&c, alpha, lambda, margin).unwrap();
            let (_, solver) = polish_alpha(&c, gp.alpha, lambda, margin).unwrap();
            assert!(
                (closed / solver - 1.0).abs() < 1e-10,
                "{:?} λ = {lambda}: ε {closed} vs {solver}",
                c.params()
            );
            assert!(
                (closed / gp.epsilon - 1.0).abs() < 1e-6,
                "{:?} λ = {lambda}: ε {closed} vs clarabel's {}",
                c.params(),
                gp.epsilon
            );
        }
    }

    #[test]
    fn the_closed_form_fixed_lambda_optimum_refuses_infeasible_lambda() {
        let c = class(1.0, 0.2, 0.0, 1.0);
        let lmin = lambda_min(&c, 1e-6).unwrap();
        assert!(alpha_at_fixed_lambda(&c, 0.5 * lmin, 1e-6).is_none());
        assert!(alpha_at_fixed_lambda(&c, Real::NAN, 1e-6).is_none());
        assert!(alpha_at_fixed_lambda(&c, 1.01 * lmin, 1e-6).is_some());
    }

    #[test]
    fn designs_far_from_unit_scale_follow_the_scaling_laws_and_are_certified() {
        // The audit: μ = 1e200 made clarabel fail at all 13 λ of the scan and the
        // design said "not certified". Scaled classes are now solved at unit scale;
        // checked here against the ordinary-scale design (which the integration
        // tests check against an independent grid search) through the law
        // ε*(μ, Δ, ω) = (ω²/μ) f(Δ/μ), and by the interval check at the mapped gains.
        let opts = DesignOptions::default();
        for (mu, ratio, omega) in [
            (1e-20, 0.0, 0.5),
            (1e80, 0.1, 1e-10),
            (3e-150, 0.2, 7e-120),
            (2.5e199, 0.05, 3e110),
        ] {
            let ordinary = optimise(&class(12.5, 12.5 * ratio, 0.0, 0.5), &opts).unwrap();
            let scaled = optimise(&class(mu, mu * ratio, 0.0, omega), &opts)
                .unwrap_or_else(|no| panic!("μ = {mu}: {no:?}"));
            let a = &scaled.analysis;
            assert!(a.verdict.is_certified(), "μ = {mu}: {:?}", a.verdict);
            let law = ordinary.analysis.epsilon * (omega * omega / mu) / (0.25 / 12.5);
            let rel = (a.epsilon / law - 1.0).abs();
            assert!(
                rel < 1e-9,
                "μ = {mu}: ε = {} against {law} ({rel})",
                a.epsilon
            );
            // Still on the boundary of (9) with the margin, as at unit scale.
            assert!(a.relative_margin >= opts.margin * (1.0 - 1e-6));
            assert!(a.relative_margin <= opts.margin * 1.01);
            // The gains scale as (μ/ω, (μ/ω)²) times the ordinary design's.
            let s = (mu / omega) / (12.5 / 0.5);
            let g = &ordinary.analysis.gains;
            assert!((a.gains.alpha / (g.alpha * s) - 1.0).abs() < 1e-6);
            assert!((a.gains.beta / (g.beta * s * s) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn classes_outside_the_supported_range_are_refused_naming_the_field() {
        let opts = DesignOptions::default();
        let field_of = |c: VehicleClass| match optimise(&c, &opts) {
            Err(NoDesign::OutOfRange { field, reason, .. }) => {
                assert!(reason.contains("supported numeric range"), "{reason}");
                assert!(reason.contains("1e-100 to 1e100"), "{reason}");
                field
            }
            other => panic!("expected out of range, got {other:?}"),
        };
        assert_eq!(field_of(class(1e200, 0.0, 0.0, 0.5)), "accel_bound");
        assert_eq!(field_of(class(1e300, 0.0, 0.0, 1.0)), "accel_bound");
        assert_eq!(field_of(class(1.0, 0.0, 0.0, 1e-300)), "planner_speed");
        assert_eq!(field_of(class(1.0, 0.0, 1e250, 1.0)), "desired_speed_bound");
        assert_eq!(field_of(class(1e60, 0.0, 0.0, 1e-70)), "planner_speed");
        // Infeasibility is scale-free, and still an answer.
        assert!(matches!(
            optimise(&class(1e250, 5e249, 0.0, 1.0), &opts),
            Err(NoDesign::Infeasible { .. })
        ));
    }
}
