//! Desired trajectories q^d(τ), each on its own clock τ, each with a speed bound v^d.

use serde::{Deserialize, Serialize};

use crate::{Real, Vector};

/// Which way a circle turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Turn {
    /// Counter-clockwise (seen from +z).
    #[default]
    Ccw,
    /// Clockwise.
    Cw,
}

/// A desired trajectory in the x–y plane (at constant z in 3-D for the periodic ones).
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory<const D: usize> {
    /// A fixed goal: `q^d = goal`, `q̇^d = 0`.
    Goal(Vector<D>),
    /// `q^d = c + a (cos θ, sin θ)`, `θ = φ ± 2πτ/T`.
    Circle {
        /// Centre, m.
        center: Vector<D>,
        /// Radius a, m.
        radius: Real,
        /// Period T, s.
        period: Real,
        /// Sense.
        turn: Turn,
        /// Phase φ at τ = 0, rad.
        phase: Real,
    },
    /// Gerono's lemniscate `q^d = c + a (sin θ, sin θ cos θ)`, `θ = φ + 2πτ/T`.
    Lemniscate {
        /// Centre, m.
        center: Vector<D>,
        /// Half-width a, m.
        size: Real,
        /// Period T, s.
        period: Real,
        /// Phase φ, rad.
        phase: Real,
    },
    /// A polyline through `points` at constant `speed`, holding the last point.
    Waypoints {
        /// At least one point, m.
        points: Vec<Vector<D>>,
        /// Speed along the path, m/s.
        speed: Real,
    },
}

fn planar<const D: usize>(center: &Vector<D>, x: Real, y: Real) -> Vector<D> {
    let mut v = *center;
    v[0] += x;
    v[1] += y;
    v
}

fn planar_velocity<const D: usize>(x: Real, y: Real) -> Vector<D> {
    let mut v = Vector::<D>::zeros();
    v[0] = x;
    v[1] = y;
    v
}

impl<const D: usize> Trajectory<D> {
    /// `(q^d(τ), q̇^d(τ))`, m and m/s, at the trajectory's own time `tau` = τ, s
    /// (its clock, which Assumption IV.2 may pause).
    #[inline]
    pub fn sample(&self, tau: Real) -> (Vector<D>, Vector<D>) {
        // A fixed goal, the common case, inline at every call; the rest out of line.
        match self {
            Self::Goal(g) => (*g, Vector::<D>::zeros()),
            _ => self.sample_moving(tau),
        }
    }

    /// [`Self::sample`] for the trajectories that move.
    fn sample_moving(&self, tau: Real) -> (Vector<D>, Vector<D>) {
        use std::f64::consts::TAU;
        match self {
            Self::Goal(_) => unreachable!("sampled inline"),
            Self::Circle {
                center,
                radius,
                period,
                turn,
                phase,
            } => {
                let sense = if *turn == Turn::Ccw { 1.0 } else { -1.0 };
                let rate = sense * TAU / period;
                let theta = phase + rate * tau;
                let (s, c) = theta.sin_cos();
                (
                    planar(center, radius * c, radius * s),
                    planar_velocity(-radius * rate * s, radius * rate * c),
                )
            }
            Self::Lemniscate {
                center,
                size,
                period,
                phase,
            } => {
                let rate = TAU / period;
                let theta = phase + rate * tau;
                let (s, c) = theta.sin_cos();
                (
                    planar(center, size * s, size * s * c),
                    planar_velocity(size * rate * c, size * rate * (2.0 * theta).cos()),
                )
            }
            Self::Waypoints { points, speed } => {
                let mut left = speed * tau;
                for pair in points.windows(2) {
                    let leg = pair[1] - pair[0];
                    let len = leg.norm();
                    if left < len {
                        let dir = leg / len;
                        return (pair[0] + dir * left, dir * *speed);
                    }
                    left -= len;
                }
                (
                    *points.last().expect("validated non-empty"),
                    Vector::<D>::zeros(),
                )
            }
        }
    }

    /// v^d, a bound on ‖q̇^d‖ over all τ, m/s.
    pub fn speed_bound(&self) -> Real {
        use std::f64::consts::TAU;
        match self {
            Self::Goal(_) => 0.0,
            Self::Circle { radius, period, .. } => TAU * radius / period,
            // ‖(cos θ, cos 2θ)‖ ≤ √2, reached at θ = 0.
            Self::Lemniscate { size, period, .. } => std::f64::consts::SQRT_2 * TAU * size / period,
            Self::Waypoints { points, speed } => {
                if points.len() > 1 {
                    *speed
                } else {
                    0.0
                }
            }
        }
    }

    /// [`Self::speed_bound`] rounded up, m/s: at least the exact bound. The float
    /// expressions take at most four roundings of half an ulp each (and `TAU` and
    /// `SQRT_2` one each), so a relative 8ε above them is safely above the exact
    /// value; a waypoint speed is exact as given.
    pub fn speed_bound_up(&self) -> Real {
        match self {
            Self::Goal(_) | Self::Waypoints { .. } => self.speed_bound(),
            Self::Circle { .. } | Self::Lemniscate { .. } => {
                self.speed_bound() * (1.0 + 8.0 * Real::EPSILON)
            }
        }
    }

    /// Whether τ matters (everything but a fixed goal).
    pub fn is_moving(&self) -> bool {
        self.speed_bound() > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v2(x: Real, y: Real) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    /// The velocity is the derivative of the position, and never exceeds v^d.
    fn check(traj: &Trajectory<2>, t_end: Real) {
        let h = 1e-6;
        let mut t = 0.05;
        while t < t_end {
            let (p0, _) = traj.sample(t - h);
            let (p1, _) = traj.sample(t + h);
            let (_, v) = traj.sample(t);
            let fd = (p1 - p0) / (2.0 * h);
            assert!((fd - v).norm() < 1e-6, "t={t}: {fd:?} vs {v:?}");
            assert!(v.norm() <= traj.speed_bound() * (1.0 + 1e-12));
            t += 0.137;
        }
    }

    #[test]
    fn velocities_are_derivatives_and_respect_the_speed_bound() {
        check(
            &Trajectory::Circle {
                center: v2(1.0, 2.0),
                radius: 1.6,
                period: 30.0,
                turn: Turn::Ccw,
                phase: 0.3,
            },
            40.0,
        );
        check(
            &Trajectory::Circle {
                center: v2(0.0, 0.0),
                radius: 1.4,
                period: 30.0,
                turn: Turn::Cw,
                phase: 0.0,
            },
            40.0,
        );
        check(
            &Trajectory::Lemniscate {
                center: v2(0.0, 0.0),
                size: 1.0,
                period: 20.0,
                phase: 0.0,
            },
            40.0,
        );
        check(
            &Trajectory::Waypoints {
                points: vec![v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 1.0)],
                speed: 0.3,
            },
            10.0,
        );
    }

    /// The largest speed over one period `T` by central differences of the sampled
    /// positions (not the sampled velocities), every T/20000, from τ = 0.
    fn largest_speed_by_differences(traj: &Trajectory<2>, period: Real) -> Real {
        let n = 20_000;
        let h = 1e-6 * period;
        (0..n)
            .map(|k| {
                let t = period * k as Real / n as Real;
                ((traj.sample(t + h).0 - traj.sample(t - h).0) / (2.0 * h)).norm()
            })
            .fold(0.0, Real::max)
    }

    #[test]
    fn the_bounds_are_reached() {
        use std::f64::consts::{SQRT_2, TAU};
        // A circle of radius a and period T moves at 2πa/T, computed here: on the
        // circle, at that speed by differences of the positions, back where it
        // started after T and opposite after T/2 (so a wrong period or radius fails
        // even where the sampled velocity agrees with `speed_bound`).
        let (a, period) = (1.6, 30.0);
        let expected = TAU * a / period;
        for (turn, phase) in [(Turn::Ccw, 0.0), (Turn::Cw, 0.7)] {
            let centre = v2(1.0, -2.0);
            let c = Trajectory::Circle {
                center: centre,
                radius: a,
                period,
                turn,
                phase,
            };
            for t in [0.0, 3.0, 11.3, 29.9] {
                let (q, v) = c.sample(t);
                assert!(((q - centre).norm() - a).abs() < 1e-12, "on the circle");
                assert!(
                    (v.norm() - expected).abs() < 1e-12,
                    "{} vs {expected}",
                    v.norm()
                );
                let (q1, _) = c.sample(t + period);
                assert!((q1 - q).norm() < 1e-12, "periodic");
                let (q2, _) = c.sample(t + 0.5 * period);
                assert!(
                    (q2 - centre + (q - centre)).norm() < 1e-12,
                    "opposite at T/2"
                );
            }
            let fd = largest_speed_by_differences(&c, period);
            assert!(
                (fd - expected).abs() < 1e-8 * expected,
                "{fd} vs {expected}"
            );
            assert!(
                (c.speed_bound() - expected).abs() < 1e-15,
                "{}",
                c.speed_bound()
            );
        }
        // Gerono's lemniscate a (sin θ, sin θ cos θ): its velocity a θ' (cos θ, cos 2θ)
        // has norm at most √2 a θ', reached at θ = 0, with θ' = 2π/T.
        let (size, period) = (1.0, 20.0);
        let l = Trajectory::Lemniscate {
            center: v2(0.0, 0.0),
            size,
            period,
            phase: 0.0,
        };
        let expected = SQRT_2 * size * TAU / period;
        assert!((l.sample(0.0).1.norm() - expected).abs() < 1e-12);
        let fd = largest_speed_by_differences(&l, period);
        assert!(
            (fd - expected).abs() < 1e-8 * expected,
            "{fd} vs {expected}"
        );
        assert!(
            (l.speed_bound() - expected).abs() < 1e-15,
            "{}",
            l.speed_bound()
        );
    }

    #[test]
    fn waypoints_hold_the_last_point() {
        let w = Trajectory::Waypoints {
            points: vec![v2(0.0, 0.0), v2(1.0, 0.0)],
            speed: 0.5,
        };
        assert_eq!(w.sample(10.0), (v2(1.0, 0.0), v2(0.0, 0.0)));
        assert_eq!(w.sample(1.0).0, v2(0.5, 0.0));
    }
}
