//! The fixed-λ design problem as a geometric program, solved with clarabel's
//! exponential cones. clarabel stays inside this module: no clarabel type leaves it.
//!
//! With `x = (a, b, z) = (log α, log β, log t)`, `c_v = (μ+Δ)/2`, the (9)-target
//! `T = (1 − m)(μ−Δ)/2` (m the relative margin), `E = e^{−λ}`, `D = 1 − E`,
//! `K = 1 − λE/D` and `B = T − Δ − c_v E/D > 0`:
//!
//! - (9) with margin:   `(ω/(DB)) α + (K c_v/B) β α⁻² + (Kω/B) β α⁻¹ ≤ 1`
//! - `ψ/β ≤ t`:          `(Δ + c_v E/D) β⁻¹t⁻¹ + (ω/D) α β⁻¹ t⁻¹ + K c_v α⁻² t⁻¹ + Kω α⁻¹ t⁻¹ ≤ 1`
//! - `(v̄+ω)λ/α ≤ t`:     `λ c_v α⁻² t⁻¹ + λω α⁻¹ t⁻¹ ≤ 1`
//!
//! minimise `z`. Each monomial term `c·e^{g·x}` gets an epigraph variable `u` with
//! `(g·x + log c, 1, u) ∈ K_exp` (that is, `u ≥ c e^{g·x}`), and each posynomial
//! becomes `Σ u ≤ 1` in the non-negative cone.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::Real;
use crate::params::VehicleClass;

/// The linear-system backend of clarabel's interior-point iterations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KktBackend {
    /// faer's sparse LDLᵀ (clarabel's `faer-sparse` feature), the default.
    #[default]
    Faer,
    /// clarabel's built-in sparse LDLᵀ (about 10 % faster on these tiny systems).
    /// The two reach α within clarabel's tolerance of each other; after the
    /// optimiser's polish their designs agree to about 1e-15 relative.
    Qdldl,
}

/// The optimum of the fixed-λ problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GpOptimum {
    pub alpha: Real,
    pub beta: Real,
    /// The optimal value t = ε at these gains, as the solver sees it.
    pub epsilon: Real,
}

/// A monomial `coef · exp(ga·a + gb·b + gz·z)`.
struct Term {
    coef: Real,
    g: [Real; 3],
}

/// The constants of (9) and (10) at one λ, for a class and a relative margin
/// inside (9): what the geometric program and the closed-form optimum
/// ([`crate::optimise`]) are both written in.
pub(crate) struct FixedLambda {
    /// Δ, m/s².
    pub(crate) delta: Real,
    /// ω = v^d + ρ, m/s.
    pub(crate) omega: Real,
    /// c_v = (μ + Δ)/2, m/s².
    pub(crate) c_v: Real,
    /// (1 − margin)(μ − Δ)/2, the right side of (9) kept inside, m/s².
    pub(crate) target: Real,
    /// e^{−λ}.
    pub(crate) e: Real,
    /// D = 1 − e^{−λ}.
    pub(crate) d: Real,
    /// K = 1 − λ e^{−λ}/D.
    pub(crate) k: Real,
    /// B = target − Δ − c_v e^{−λ}/D.
    pub(crate) b: Real,
}

impl FixedLambda {
    /// The constants at λ, or `None` if (9) is infeasible there (`B ≤ 0` or
    /// `K ≤ 0`, NaN included).
    pub(crate) fn at(class: &VehicleClass, lambda: Real, margin: Real) -> Option<Self> {
        let p = class.params();
        let (mu, delta) = (p.accel_bound, p.disturbance_bound);
        let c_v = 0.5 * (mu + delta);
        let target = (1.0 - margin) * 0.5 * (mu - delta);
        let e = (-lambda).exp();
        let d = -(-lambda).exp_m1();
        let k = 1.0 - lambda * e / d;
        let b = target - delta - c_v * e / d;
        // NaN-safe: a NaN b or k also ends here.
        if b.is_nan() || k.is_nan() || b <= 0.0 || k <= 0.0 {
            return None;
        }
        Some(Self {
            delta,
            omega: class.virtual_speed_bound(),
            c_v,
            target,
            e,
            d,
            k,
            b,
        })
    }
}

/// The coefficients of the three posynomials at one λ, or `None` if (9) is
/// infeasible there (`B ≤ 0`).
fn posynomials(class: &VehicleClass, lambda: Real, margin: Real) -> Option<[Vec<Term>; 3]> {
    let FixedLambda {
        delta,
        omega,
        c_v,
        e,
        d,
        k,
        b,
        ..
    } = FixedLambda::at(class, lambda, margin)?;
    let t = |coef: Real, g: [Real; 3]| Term { coef, g };
    // ω ≥ ρ > 0 and c_v > 0 for a validated class, so every coefficient is positive.
    let nine = vec![
        t(omega / (d * b), [1.0, 0.0, 0.0]),
        t(k * c_v / b, [-2.0, 1.0, 0.0]),
        t(k * omega / b, [-1.0, 1.0, 0.0]),
    ];
    let ultimate = vec![
        t(delta + c_v * e / d, [0.0, -1.0, -1.0]),
        t(omega / d, [1.0, -1.0, -1.0]),
        t(k * c_v, [-2.0, 0.0, -1.0]),
        t(k * omega, [-1.0, 0.0, -1.0]),
    ];
    let transient = vec![
        t(lambda * c_v, [-2.0, 0.0, -1.0]),
        t(lambda * omega, [-1.0, 0.0, -1.0]),
    ];
    Some([nine, ultimate, transient])
}

/// Solves the fixed-λ geometric program.
///
/// Returns `Err(reason)` when (9) cannot hold at this λ or clarabel ends with any
/// status but `Solved` (its "almost solved" included): such a point is never used.
pub(crate) fn solve_fixed_lambda(
    class: &VehicleClass,
    lambda: Real,
    margin: Real,
    backend: KktBackend,
) -> Result<GpOptimum, String> {
    let groups = posynomials(class, lambda, margin)
        .ok_or_else(|| format!("(9) is infeasible at λ = {lambda}"))?;
    let terms: usize = groups.iter().map(Vec::len).sum();
    let n = 3 + terms; // a, b, z, then one u per term
    let m = 3 * terms + groups.len();
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut rhs = vec![0.0; m];
    let mut cones = Vec::with_capacity(terms + 1);
    let mut term_index = 0;
    for group in &groups {
        for term in group {
            let row = 3 * term_index;
            // s = b − A x: s₀ = log c + g·x, s₁ = 1, s₂ = u.
            for (j, &gj) in term.g.iter().enumerate() {
                if gj != 0.0 {
                    rows.push(row);
                    cols.push(j);
                    vals.push(-gj);
                }
            }
            rhs[row] = term.coef.ln();
            rhs[row + 1] = 1.0;
            rows.push(row + 2);
            cols.push(3 + term_index);
            vals.push(-1.0);
            cones.push(SupportedConeT::ExponentialConeT());
            term_index += 1;
        }
    }
    let mut first = 0;
    for (g, group) in groups.iter().enumerate() {
        let row = 3 * terms + g;
        for k in 0..group.len() {
            rows.push(row);
            cols.push(3 + first + k);
            vals.push(1.0);
        }
        rhs[row] = 1.0;
        first += group.len();
    }
    cones.push(SupportedConeT::NonnegativeConeT(groups.len()));

    let a = CscMatrix::new_from_triplets(m, n, rows, cols, vals);
    let p = CscMatrix::zeros((n, n));
    let mut q = vec![0.0; n];
    q[2] = 1.0;
    let settings = DefaultSettings {
        verbose: false,
        direct_solve_method: match backend {
            KktBackend::Qdldl => "qdldl",
            KktBackend::Faer => "faer",
        }
        .to_owned(),
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)
        .map_err(|e| format!("clarabel rejected the problem at λ = {lambda}: {e}"))?;
    solver.solve();
    let sol = &solver.solution;
    if sol.status != SolverStatus::Solved {
        return Err(format!(
            "clarabel ended with status {:?} at λ = {lambda}",
            sol.status
        ));
    }
    let (alpha, beta, epsilon) = (sol.x[0].exp(), sol.x[1].exp(), sol.x[2].exp());
    if !(alpha.is_finite() && beta.is_finite() && epsilon.is_finite() && alpha > 0.0 && beta > 0.0)
    {
        return Err(format!(
            "clarabel returned non-finite gains at λ = {lambda}"
        ));
    }
    Ok(GpOptimum {
        alpha,
        beta,
        epsilon,
    })
}
