//! The formulas under test: what the design and sim crates compute, gathered in
//! one place so that a test can swap one for a wrong one (a mutant) and see an
//! obligation fail.
//!
//! [`Model::tether`] is what Tether runs. Everything the obligations take as
//! the truth (the proof's chain of inequalities, the barrier (2) and its
//! derivative, the statement of each hypothesis) lives in the obligation modules,
//! written from the paper and not from these formulas.

use inari::Interval;
use tether_design::{
    Gains, GuaranteeRadii, Prop3Enclosures, SaturationLevels, Variant, VehicleClass,
};

/// The saturation levels (8) of the controller for (μ, Δ, α, β).
pub type LevelsFn = fn(f64, f64, f64, f64) -> SaturationLevels;
/// The closed form of Prop. 3 (the design crate's).
pub type ClosedFormFn = fn(&VehicleClass, &Gains) -> Prop3Enclosures;
/// The radii rule: (r, R, variant, ε).
pub type RadiiFn = fn(f64, Option<f64>, Variant, f64) -> GuaranteeRadii;
/// The barrier (2) as a function of `s = ‖x − y‖²`, with `a²`, `b²`.
pub type BarrierFn = fn(Interval, Interval, Interval) -> Interval;
/// The planner's gradient of `A(x, y, a, b)` with respect to `x`, from both
/// positions (so that a gradient that is not antisymmetric can be written).
pub type PairGradientFn = fn(&[Interval], &[Interval], Interval, Interval) -> Vec<Interval>;
/// The deadlock rule's matrix `J_l` for dimension `n` and first non-zero axis `l`
/// (`v = J_l g`), row-major.
pub type PerturbationFn = fn(usize, usize) -> Vec<f64>;

/// The formulas under test.
#[derive(Clone, Copy)]
pub struct Model {
    /// The controller's saturation levels.
    pub levels: LevelsFn,
    /// The closed form of ψ and ε.
    pub closed_form: ClosedFormFn,
    /// The radii rule.
    pub radii: RadiiFn,
    /// The barrier.
    pub barrier: BarrierFn,
    /// The planner's pair gradient.
    pub pair_gradient: PairGradientFn,
    /// The deadlock perturbation's matrix.
    pub perturbation: PerturbationFn,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Model")
    }
}

impl Model {
    /// The formulas Tether runs.
    pub fn tether() -> Self {
        Self {
            levels: tether_design::saturation_levels,
            closed_form: tether_design::prop3_enclosures,
            radii: GuaranteeRadii::new,
            barrier,
            pair_gradient,
            perturbation: perturbation_matrix,
        }
    }
}

/// `A = (min{0, (s − b²)/(s − a²)})²`, (2): the sim's barrier, as an interval
/// extension (`a² < s` assumed; at `s ≤ a²` the enclosure is unbounded).
pub fn barrier(s: Interval, a2: Interval, b2: Interval) -> Interval {
    let ratio = (s - b2) / (s - a2);
    ratio
        .min(Interval::try_from((0.0, 0.0)).expect("zero"))
        .sqr()
}

/// `∂A/∂x = 4(b² − a²)(s − b²)/(s − a²)³ · (x − y)` inside `(a, b)`, zero outside
/// `b`: the sim's `barrier_gradient` on the offset `x − y`.
pub fn pair_gradient(x: &[Interval], y: &[Interval], a2: Interval, b2: Interval) -> Vec<Interval> {
    let offset: Vec<Interval> = x.iter().zip(y).map(|(a, b)| *a - *b).collect();
    let s = offset
        .iter()
        .fold(Interval::try_from((0.0, 0.0)).expect("zero"), |acc, o| {
            acc + o.sqr()
        });
    let four = Interval::try_from((4.0, 4.0)).expect("four");
    let coefficient = four * (b2 - a2) * (s - b2) / (s - a2).sqr() / (s - a2);
    // Outside b the coefficient is zero (the min{0, ·} of (2)).
    let coefficient = coefficient.min(Interval::try_from((0.0, 0.0)).expect("zero"));
    offset.iter().map(|o| coefficient * *o).collect()
}

/// The sim's deadlock rule (`controllers::perturbation_direction`): `v_k = g_l` for
/// `k ≠ l`, `v_l = −Σ_{k≠l} g_k`, as the matrix `J_l` with `v = J_l g`.
pub fn perturbation_matrix(n: usize, l: usize) -> Vec<f64> {
    let mut j = vec![0.0; n * n];
    for k in (0..n).filter(|&k| k != l) {
        j[k * n + l] = 1.0;
        j[l * n + k] = -1.0;
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_sim::Vector;
    use tether_sim::controllers::{barrier_gradient, perturbation_direction};

    fn p(x: f64) -> Interval {
        Interval::try_from((x, x)).unwrap()
    }

    /// The interval formulas here are the sim's float ones: at points, the float
    /// value lies in (or within an ulp of) the enclosure.
    #[test]
    fn the_interval_formulas_enclose_the_sims_floats() {
        let (a2, b2) = (0.25, 0.49);
        for &(dx, dy) in &[(0.55, 0.1), (-0.3, 0.45), (0.6, -0.2), (0.9, 0.9)] {
            let g = barrier_gradient(&Vector::<2>::new(dx, dy), a2, b2);
            let gi = pair_gradient(&[p(dx), p(dy)], &[p(0.0), p(0.0)], p(a2), p(b2));
            for k in 0..2 {
                let tol = 4.0 * f64::EPSILON * g[k].abs();
                assert!(
                    gi[k].inf() - tol <= g[k] && g[k] <= gi[k].sup() + tol,
                    "{dx} {dy}: {gi:?} vs {g:?}"
                );
            }
        }
        for &(gx, gy, gz) in &[(1.0, 2.0, 3.0), (0.0, -1.5, 0.5), (0.0, 0.0, 2.0)] {
            let g = Vector::<3>::new(gx, gy, gz);
            let v = perturbation_direction(&g);
            let l = (0..3).find(|&k| g[k] != 0.0).unwrap();
            let j = perturbation_matrix(3, l);
            for r in 0..3 {
                let jv: f64 = (0..3).map(|c| j[r * 3 + c] * g[c]).sum();
                assert_eq!(jv, v[r], "{g:?}");
            }
        }
    }
}
