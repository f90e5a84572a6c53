//! The control laws: the planner (7), the tracker (8) and the baseline (11).
//!
//! Each is a pure function of the states it reads, so it can be tested alone and
//! called from any integration scheme.

use crate::potential::barrier_gradient_coefficient;
use crate::{Real, Vector};

/// `sat_x(v) = v` if `‖v‖ ≤ x`, else `x v/‖v‖` (Sec. III-B).
#[inline]
pub fn saturate<const D: usize>(v: &Vector<D>, bound: Real) -> Vector<D> {
    let n2 = v.norm_squared();
    if n2 <= bound * bound {
        *v
    } else {
        v * (bound / n2.sqrt())
    }
}

/// The parameters of one vehicle's planner (7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerGains {
    /// ρ, m/s.
    pub planner_speed: Real,
    /// σ, m.
    pub sigma: Real,
    /// γ, m.
    pub gamma: Real,
}

/// The deadlock perturbation direction `v` of (7): with `l` the first axis where
/// `g_l ≠ 0`, `v_k = g_l` for `k ≠ l` and `v_l = −Σ_{k≠l} g_k`, so `v · g = 0` and
/// `v ≠ 0`. In 2-D with `g_x ≠ 0` this is `(−g_y, g_x)`: `g` turned a quarter
/// anticlockwise, so that `−g + η` veers clockwise off the descent direction. Returns
/// zero for `g = 0`.
#[inline]
pub fn perturbation_direction<const D: usize>(g: &Vector<D>) -> Vector<D> {
    let Some(l) = (0..D).find(|&k| g[k] != 0.0) else {
        return Vector::<D>::zeros();
    };
    let mut v = Vector::<D>::repeat(g[l]);
    v[l] = -(g.sum() - g[l]);
    v
}

/// What the planner computed for one virtual agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOutput<const D: usize> {
    /// `w`, the virtual agent's velocity, m/s.
    pub velocity: Vector<D>,
    /// `g = ∂V/∂p`, m.
    pub gradient: Vector<D>,
    /// `η`, m.
    pub perturbation: Vector<D>,
}

/// The planner (7) for one virtual agent, given `Σ_j ∂A(p, p_j)/∂p` and whether
/// `Σ_j A > 0` (some neighbour within R_p).
///
/// `w = q̇^d − ρ (g − η)/(‖g − η‖ + σ)`, `g = (p − q^d) + Σ_j ∂A/∂p`, `η = 0` if
/// `T(p, q^d) · Σ_j A = 0`, else `γ v/‖v‖`. Hence `‖w − q̇^d‖ < ρ`.
#[inline]
pub fn planner_velocity<const D: usize>(
    position: &Vector<D>,
    desired: &Vector<D>,
    desired_velocity: &Vector<D>,
    barrier_gradient: &Vector<D>,
    neighbour_in_range: bool,
    gains: &PlannerGains,
) -> PlannerOutput<D> {
    let attraction = position - desired;
    let gradient = attraction + barrier_gradient;
    let perturbation = if neighbour_in_range && attraction.norm_squared() > 0.0 {
        let v = perturbation_direction(&gradient);
        let n = v.norm();
        if n > 0.0 { v * (gains.gamma / n) } else { v }
    } else {
        Vector::<D>::zeros()
    };
    let push = gradient - perturbation;
    let velocity = desired_velocity - push * (gains.planner_speed / (push.norm() + gains.sigma));
    PlannerOutput {
        velocity,
        gradient,
        perturbation,
    }
}

/// `Σ ∂A(p, p_j, a, b)/∂p` contribution of one neighbour at offset `p − p_j`.
#[inline]
pub fn barrier_gradient<const D: usize>(
    offset: &Vector<D>,
    inner2: Real,
    outer2: Real,
) -> Vector<D> {
    offset * barrier_gradient_coefficient(offset.norm_squared(), inner2, outer2)
}

/// The tracker's gains and saturations (8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerGains {
    /// α, 1/s.
    pub alpha: Real,
    /// β, 1/s².
    pub beta: Real,
    /// v̄ = (μ+Δ)/(2α), m/s.
    pub speed_bound: Real,
    /// ε̄ ≈ (μ−Δ)/(2β), rounded down by [`tether_design::saturation_levels`] so that
    /// the floats keep ‖u‖ ≤ μ and Prop. 1, m.
    pub error_saturation: Real,
}

impl TrackerGains {
    /// The gains of (8) for acceleration bound μ and disturbance bound Δ.
    pub fn new(alpha: Real, beta: Real, accel_bound: Real, disturbance_bound: Real) -> Self {
        let levels = tether_design::saturation_levels(accel_bound, disturbance_bound, alpha, beta);
        Self {
            alpha,
            beta,
            speed_bound: levels.speed_bound,
            error_saturation: levels.error_saturation,
        }
    }
}

/// The tracker (8): `u = −α sat_v̄(q̇) + β sat_ε̄(p − q)`, so `‖u‖ ≤ (μ+Δ)/2 + (μ−Δ)/2 = μ`.
#[inline]
pub fn tracker_input<const D: usize>(
    position: &Vector<D>,
    velocity: &Vector<D>,
    virtual_position: &Vector<D>,
    gains: &TrackerGains,
) -> Vector<D> {
    saturate(velocity, gains.speed_bound) * (-gains.alpha)
        + saturate(&(virtual_position - position), gains.error_saturation) * gains.beta
}

/// The baseline's attractive term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaselineLaw {
    /// The paper's (11): `u = −sat_μ(k_p (q − q^d) + Σ ∂A(q, q_j, r, R) + k_v q̇)`.
    Paper {
        /// k_p, 1/s².
        kp: Real,
        /// k_v, 1/s.
        kv: Real,
    },
    /// Speed-matched: `u = −sat_μ(k_v (q̇ + ρ (q − q^d)/(‖q − q^d‖ + σ)) + Σ ∂A)`. Without
    /// neighbours the vehicle tracks exactly the velocity the two-layer planner gives its
    /// virtual agent, `−ρ (q − q^d)/(‖q − q^d‖ + σ)`, so both controllers approach goals at
    /// the same speed and a symmetric swap meets at the same time.
    SpeedMatched {
        /// k_v, 1/s.
        kv: Real,
        /// ρ, m/s.
        planner_speed: Real,
        /// σ, m.
        sigma: Real,
    },
}

/// The baseline input, given `Σ_j ∂A(q, q_j, r, R)/∂q` already summed.
pub fn baseline_input<const D: usize>(
    position: &Vector<D>,
    velocity: &Vector<D>,
    desired: &Vector<D>,
    barrier_gradient: &Vector<D>,
    law: &BaselineLaw,
    accel_bound: Real,
) -> Vector<D> {
    let error = position - desired;
    let demand = match *law {
        BaselineLaw::Paper { kp, kv } => error * kp + velocity * kv,
        BaselineLaw::SpeedMatched {
            kv,
            planner_speed,
            sigma,
        } => (velocity + error * (planner_speed / (error.norm() + sigma))) * kv,
    } + barrier_gradient;
    -saturate(&demand, accel_bound)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v3(x: Real, y: Real, z: Real) -> Vector<3> {
        Vector::<3>::new(x, y, z)
    }

    proptest! {
        #[test]
        fn eta_is_perpendicular_to_g_and_has_size_gamma(x in -5.0f64..5.0, y in -5.0f64..5.0, z in -5.0f64..5.0) {
            let g = v3(x, y, z);
            prop_assume!(g.norm() > 1e-9);
            let v = perturbation_direction(&g);
            prop_assert!(v.norm() > 0.0);
            prop_assert!(v.dot(&g).abs() <= 1e-12 * v.norm() * g.norm());
            let gains = PlannerGains { planner_speed: 0.5, sigma: 1.0, gamma: 0.05 };
            let out = planner_velocity(&g, &Vector::<3>::zeros(), &Vector::<3>::zeros(), &Vector::<3>::zeros(), true, &gains);
            prop_assert!((out.perturbation.norm() - 0.05).abs() < 1e-15);
            prop_assert!(out.perturbation.dot(&out.gradient).abs() <= 1e-12 * g.norm());
        }

        #[test]
        fn the_planner_speed_bound_holds(
            px in -5.0f64..5.0, py in -5.0f64..5.0, gx in -1e6f64..1e6, gy in -1e6f64..1e6,
            vx in -1.0f64..1.0, vy in -1.0f64..1.0, rho in 0.01f64..3.0, in_range: bool,
        ) {
            let gains = PlannerGains { planner_speed: rho, sigma: 0.3, gamma: 0.1 };
            let qd_dot = Vector::<2>::new(vx, vy);
            let out = planner_velocity(&Vector::<2>::new(px, py), &Vector::<2>::zeros(), &qd_dot, &Vector::<2>::new(gx, gy), in_range, &gains);
            prop_assert!((out.velocity - qd_dot).norm() < rho);
        }

        #[test]
        fn the_inputs_respect_the_acceleration_bound(
            qx in -5.0f64..5.0, qy in -5.0f64..5.0, vx in -9.0f64..9.0, vy in -9.0f64..9.0,
            px in -5.0f64..5.0, py in -5.0f64..5.0, mu in 0.5f64..30.0, dfrac in 0.0f64..0.99,
            alpha in 0.1f64..50.0, beta in 0.1f64..500.0, bx in -1e3f64..1e3,
        ) {
            let (q, v, p) = (Vector::<2>::new(qx, qy), Vector::<2>::new(vx, vy), Vector::<2>::new(px, py));
            let gains = TrackerGains::new(alpha, beta, mu, dfrac * mu);
            let u = tracker_input(&q, &v, &p, &gains);
            prop_assert!(u.norm() <= mu * (1.0 + 1e-12));
            for law in [BaselineLaw::Paper { kp: 100.0, kv: 60.0 }, BaselineLaw::SpeedMatched { kv: 60.0, planner_speed: 0.5, sigma: 1.0 }] {
                let u = baseline_input(&q, &v, &p, &Vector::<2>::new(bx, 0.0), &law, mu);
                prop_assert!(u.norm() <= mu * (1.0 + 1e-12));
            }
        }
    }

    #[test]
    fn the_2d_perturbation_turns_g_anticlockwise() {
        let v = perturbation_direction(&Vector::<2>::new(1.0, 0.0));
        assert_eq!(v, Vector::<2>::new(0.0, 1.0));
        let v = perturbation_direction(&Vector::<2>::new(0.0, 2.0));
        assert_eq!(v, Vector::<2>::new(2.0, 0.0), "l = 1 when g_x = 0");
    }

    #[test]
    fn no_perturbation_without_neighbours_or_at_the_goal() {
        let gains = PlannerGains {
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
        };
        let p = Vector::<2>::new(1.0, 0.0);
        let z = Vector::<2>::zeros();
        assert_eq!(
            planner_velocity(&p, &z, &z, &z, false, &gains).perturbation,
            z
        );
        assert_eq!(
            planner_velocity(&z, &z, &z, &p, true, &gains).perturbation,
            z
        );
    }

    #[test]
    fn the_speed_matched_baseline_cruises_at_the_planner_speed() {
        // At the velocity the planner would give, the demand vanishes.
        let law = BaselineLaw::SpeedMatched {
            kv: 60.0,
            planner_speed: 0.5,
            sigma: 1.0,
        };
        let q = Vector::<2>::new(-3.0, 0.0);
        let goal = Vector::<2>::new(3.0, 0.0);
        let v = Vector::<2>::new(0.5 * 6.0 / 7.0, 0.0);
        let u = baseline_input(&q, &v, &goal, &Vector::<2>::zeros(), &law, 10.0);
        assert!(u.norm() < 1e-12);
    }
}
