//! Disturbances d_i(t), always strictly inside the ball of radius Δ_i.
//!
//! Each model is given as a fraction `f < 1` of each vehicle's own Δ, so that one
//! scenario fits a heterogeneous team and `‖d‖ < Δ` holds by construction.
//! Disturbances are sampled at the controller's ticks and held (zero-order hold).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::controllers::TrackerGains;
use crate::{Real, Vector};

/// A disturbance model.
#[derive(Debug, Clone, PartialEq)]
pub enum Disturbance<const D: usize> {
    /// d = 0.
    None,
    /// A constant wind `f Δ u`, `u` a unit vector.
    Wind {
        /// f ∈ [0, 1).
        fraction: Real,
        /// Unit direction.
        direction: Vector<D>,
    },
    /// A new uniform draw in the ball of radius `f Δ` every `period` seconds, from a
    /// generator seeded by (seed, vehicle, interval): reproducible, order-independent.
    Random {
        /// f ∈ [0, 1).
        fraction: Real,
        /// Hold time, s.
        period: Real,
        /// Seed.
        seed: u64,
    },
    /// `f Δ u sin(2π t/T + φ_i)`, the phase spread over vehicles (φ_i = i·golden angle).
    Gusts {
        /// f ∈ [0, 1).
        fraction: Real,
        /// Unit direction.
        direction: Vector<D>,
        /// Period T, s.
        period: Real,
    },
    /// `f Δ (q − p)/‖q − p‖`: always pushing the vehicle away from its virtual agent
    /// (for the baseline, away from its desired position). The worst case of Prop. 3's
    /// proof.
    Adversarial {
        /// f ∈ [0, 1).
        fraction: Real,
    },
    /// The tracker's aligned worst case (`paper/PEAK.md`): `f Δ s(t) u` with
    /// `s(t) = sign h_ed(T − t)` for each vehicle's own gains (α, β)
    /// ([`tether_design::aligned_disturbance_sign`]): in the linear regime it drives
    /// ‖q − p‖ (from rest, virtual agent still) to `f Δ ∫₀ᵀ |h_ed|` at T, the
    /// disturbance part of ε_pp as T grows, and back to at least that every 2π/ν after.
    WorstCase {
        /// f ∈ [0, 1).
        fraction: Real,
        /// Unit direction u.
        direction: Vector<D>,
        /// The peak time T, s.
        peak_time: Real,
    },
}

/// A uniform point in the unit ball, by rejection.
fn unit_ball<const D: usize>(rng: &mut Pcg64Mcg) -> Vector<D> {
    loop {
        let v = Vector::<D>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        if v.norm_squared() <= 1.0 {
            return v;
        }
    }
}

impl<const D: usize> Disturbance<D> {
    /// d, m/s², for vehicle `index` with bound `delta` (Δ, m/s²) and tracker `gains`
    /// (its class's, which the worst case is for) at time `t`, s; `away` is the
    /// vector the adversary pushes along (q − p for the two-layer controller, m).
    /// Zero for no disturbance.
    #[inline]
    pub fn sample(
        &self,
        index: usize,
        delta: Real,
        gains: &TrackerGains,
        t: Real,
        away: &Vector<D>,
    ) -> Vector<D> {
        // None, the common case, inline at every call; the rest out of line.
        match self {
            Self::None => Vector::<D>::zeros(),
            _ => self.sample_some(index, delta, gains, t, away),
        }
    }

    /// [`Self::sample`] for the disturbances that are not none.
    fn sample_some(
        &self,
        index: usize,
        delta: Real,
        gains: &TrackerGains,
        t: Real,
        away: &Vector<D>,
    ) -> Vector<D> {
        match self {
            Self::None => unreachable!("sampled inline"),
            Self::Wind {
                fraction,
                direction,
            } => direction * (fraction * delta),
            Self::Random {
                fraction,
                period,
                seed,
            } => {
                let interval = (t / period).floor() as u64;
                let key = seed
                    ^ (index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                    ^ interval.wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
                let mut rng = Pcg64Mcg::seed_from_u64(key);
                unit_ball::<D>(&mut rng) * (fraction * delta)
            }
            Self::Gusts {
                fraction,
                direction,
                period,
            } => {
                let phase = index as Real * 2.399_963_229_728_653; // the golden angle
                direction * (fraction * delta * (std::f64::consts::TAU * t / period + phase).sin())
            }
            Self::Adversarial { fraction } => {
                let n = away.norm();
                if n > 0.0 {
                    away * (fraction * delta / n)
                } else {
                    Vector::<D>::zeros()
                }
            }
            Self::WorstCase {
                fraction,
                direction,
                peak_time,
            } => {
                let sign =
                    tether_design::aligned_disturbance_sign(gains.alpha, gains.beta, *peak_time, t);
                direction * (sign * fraction * delta)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_model_stays_strictly_inside_the_ball() {
        let dir = Vector::<3>::new(1.0, 0.0, 0.0);
        let models = [
            Disturbance::None,
            Disturbance::Wind {
                fraction: 0.9,
                direction: dir,
            },
            Disturbance::Random {
                fraction: 0.99,
                period: 0.5,
                seed: 7,
            },
            Disturbance::Gusts {
                fraction: 0.95,
                direction: dir,
                period: 3.0,
            },
            Disturbance::Adversarial { fraction: 0.999 },
            Disturbance::WorstCase {
                fraction: 0.999,
                direction: dir,
                peak_time: 4.0,
            },
        ];
        let gains = TrackerGains::new(4.0, 20.0, 10.0, 2.0);
        for m in &models {
            for k in 0..500 {
                let d = m.sample(
                    k % 7,
                    2.0,
                    &gains,
                    k as Real * 0.037,
                    &Vector::<3>::new(0.3, -1.0, 2.0),
                );
                assert!(d.norm() < 2.0, "{m:?}: {d:?}");
            }
        }
    }

    #[test]
    fn random_draws_are_reproducible_and_held() {
        let m = Disturbance::<2>::Random {
            fraction: 0.5,
            period: 1.0,
            seed: 42,
        };
        let z = Vector::<2>::zeros();
        let g = TrackerGains::new(4.0, 20.0, 10.0, 1.0);
        let at = |i: usize, t: Real| m.sample(i, 1.0, &g, t, &z);
        assert_eq!(at(3, 0.2), at(3, 0.9));
        assert_ne!(at(3, 0.2), at(3, 1.2));
        assert_ne!(at(3, 0.2), at(4, 0.2));
    }

    #[test]
    fn the_worst_case_flips_at_the_zeros_of_the_error_response() {
        // α = 4, β = 20: σ = 2, ν = 4, zeros of h_ed every π/4 s.
        let m = Disturbance::<2>::WorstCase {
            fraction: 0.5,
            direction: Vector::<2>::new(0.0, 1.0),
            peak_time: 3.0,
        };
        let g = TrackerGains::new(4.0, 20.0, 10.0, 1.0);
        let z = Vector::<2>::zeros();
        let half = std::f64::consts::FRAC_PI_4;
        let at = |t: Real| m.sample(0, 2.0, &g, t, &z)[1];
        // Just before T, h_ed(T − t) < 0: pushing along −u; one zero earlier, +u.
        assert_eq!(at(3.0 - 0.1), -1.0);
        assert_eq!(at(3.0 - half - 0.1), 1.0);
        assert_eq!(at(3.0 - 2.0 * half - 0.1), -1.0);
        // Past T the pattern goes on with period 2π/ν.
        assert_eq!(at(3.0 + 0.1), at(3.0 + 0.1 - 2.0 * half));
        // Real roots (α² > 4β): a constant push along −u.
        let real = TrackerGains::new(6.0, 4.0, 10.0, 1.0);
        for t in [0.0, 1.0, 2.9, 7.0] {
            assert_eq!(m.sample(0, 2.0, &real, t, &z)[1], -1.0);
        }
    }
}
