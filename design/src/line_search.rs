//! One-dimensional minimisation: Brent's method (golden section with parabolic
//! steps), for the outer searches over λ.

use crate::Real;

/// The result of a one-dimensional minimisation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Minimum {
    pub x: Real,
    pub f: Real,
}

/// Minimises `f` on `[a, b]`, assumed unimodal there, to absolute tolerance `tol`
/// in x (plus a relative `sqrt(eps)` term), with at most `max_evals` evaluations.
///
/// `f` may return `+∞` (an infeasible or failed point); such points are never the
/// returned minimum unless every evaluation was infinite.
pub(crate) fn brent(
    mut f: impl FnMut(Real) -> Real,
    a: Real,
    b: Real,
    tol: Real,
    max_evals: u32,
) -> Minimum {
    const GOLDEN: Real = 0.381_966_011_250_105_1; // (3 − √5)/2
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + GOLDEN * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let mut evaluations = 1;
    let (mut d, mut e): (Real, Real) = (0.0, 0.0);
    while evaluations < max_evals {
        let m = 0.5 * (a + b);
        let tol1 = Real::EPSILON.sqrt() * x.abs() + tol / 3.0;
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 && fx.is_finite() && fw.is_finite() && fv.is_finite() {
            // Parabola through (v, fv), (w, fw), (x, fx).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_prev = e;
            e = d;
            if p.abs() < (0.5 * q * e_prev).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if x < m { tol1 } else { -tol1 };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else if d > 0.0 {
            x + tol1
        } else {
            x - tol1
        };
        let fu = f(u);
        evaluations += 1;
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    Minimum { x, f: fx }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_smooth_function() {
        let m = brent(|x| (x - 1.234).powi(2) + 3.0, -5.0, 5.0, 1e-10, 200);
        assert!((m.x - 1.234).abs() < 1e-7, "{m:?}");
        assert!((m.f - 3.0).abs() < 1e-12);
    }

    #[test]
    fn finds_the_minimum_of_a_kinked_function() {
        let m = brent(
            |x: Real| (x - 0.3).abs().max(0.5 * (x - 0.3).abs()),
            0.0,
            2.0,
            1e-10,
            300,
        );
        assert!((m.x - 0.3).abs() < 1e-8, "{m:?}");
    }

    #[test]
    fn steps_off_infinite_plateaus() {
        let m = brent(
            |x| {
                if x < 0.5 {
                    Real::INFINITY
                } else {
                    (x - 0.7).powi(2)
                }
            },
            0.0,
            1.0,
            1e-10,
            200,
        );
        assert!((m.x - 0.7).abs() < 1e-7, "{m:?}");
    }
}
