//! Outward-rounded enclosures of `exp`, `1 − e^{−x}`, `sin`, `cos` and `atan`, from
//! inari's `+ − × ÷ √` alone (inari is built without its `gmp` feature, which holds
//! its elementary functions).
//!
//! Each function reduces its argument to a small range, sums a Taylor series there
//! in interval arithmetic, and adds the series' truncation error as an interval:
//! - `exp`: monotone, from [`exp_neg`] at the two ends;
//! - `1 − e^{−x}`: the alternating series `x − x²/2! + x³/3! − …` for `x < 1/2`,
//!   where `1 − e^{−x}` computed from `e^{−x}` would cancel;
//! - `sin`, `cos`: `x = kπ/2 + r` with `|r| ≤ π/4`, by a three-part splitting of π/2
//!   whose first two parts are short enough that `k·part` is exact for
//!   `|k| < 2^23` (Cody and Waite), the last an interval; then the alternating
//!   series in `r`;
//! - `atan`: `atan x = π/2 − atan(1/x)` for `|x| > 1`, two halvings
//!   `atan y = 2 atan(y/(1 + √(1+y²)))` down to `|y| ≤ tan(π/16) < 0.2`, then the
//!   alternating series `y − y³/3 + y⁵/5 − …`.
//!
//! An alternating series with terms decreasing in size differs from its partial
//! sum by at most the first omitted term: that is the truncation interval each
//! series adds. Interval functions are evaluated at the interval's ends where the
//! function is monotone (`exp`, `atan`, `1 − e^{−x}`), and by the mean-value bound
//! `|sin a − sin b| ≤ |a − b|` otherwise.

use inari::{Interval, const_interval};

use crate::Real;
use crate::enclosure::{exp_neg, point};

/// `[−1, 1]`, the range of sine and cosine.
const UNIT: Interval = const_interval!(-1.0, 1.0);

/// π/2 = `PI_2_HI + PI_2_MID + PI_2_LO`, with `PI_2_HI` and `PI_2_MID` of 30
/// significant bits (so `k · part` is exact for `|k| < 2^23`) and `PI_2_LO` an
/// enclosure of the rest (computed at 400 bits with mpmath; the tests check the sum
/// against inari's π/2).
const PI_2_HI: Real = 1.570_796_325_802_803;
const PI_2_MID: Real = 9.920_935_791_635_221e-10;
const PI_2_LO: Interval = const_interval!(5.170_182_981_794_104e-19, 5.170_182_981_794_106e-19);

/// Taylor degree bound for sin and cos on `|r| ≤ 0.8`: `0.8^28/28! < 1e-31`.
const TRIG_TERMS: u32 = 13;
/// Series terms for atan on `|y| ≤ 0.2`: `0.2^29/29 < 1e-21`.
const ATAN_TERMS: u32 = 14;
/// Terms of `1 − e^{−x}` for `x < 1/2`: `0.5^21/21! < 1e-25`.
const EXPM1_TERMS: u32 = 20;
/// Terms of `S(z) = Σ z^k/(2k+1)` for `|z| ≤ 1/4`: `0.25^31/63/(3/4) < 1e-20`.
const RATIO_TERMS: u32 = 30;

/// `[−t, t]` for `t ≥ 0`.
fn symmetric(t: Real) -> Interval {
    Interval::try_from((-t, t)).unwrap_or(Interval::ENTIRE)
}

/// An interval from two ends, the entire line if they are not in order.
fn between(lo: Real, hi: Real) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// An interval containing `e^y` for one float `y` (any sign, infinities allowed).
fn exp_point(y: Real) -> Interval {
    if y.is_nan() {
        between(0.0, Real::INFINITY)
    } else if y == Real::NEG_INFINITY {
        const_interval!(0.0, 0.0)
    } else if y <= 0.0 {
        exp_neg(-y) // −y is exact
    } else if y == Real::INFINITY {
        between(Real::MAX, Real::INFINITY)
    } else {
        // e^y = 1 / e^{−y}; a denominator near the least subnormal gives [big, +∞].
        point(1.0) / exp_neg(y)
    }
}

/// An interval containing `e^x` for every `x` in `x`, m-less (dimensionless).
///
/// Edges: `exp` of the empty interval is empty; an end at `−∞` maps to 0 and an end
/// at `+∞` (or past `ln(MAX)`) to `+∞`.
pub fn exp(x: Interval) -> Interval {
    if x.is_empty() {
        return Interval::EMPTY;
    }
    between(exp_point(x.inf()).inf(), exp_point(x.sup()).sup())
}

/// An interval containing `1 − e^{−x}` (that is `−expm1(−x)`) for every `x ≥ 0` in
/// `x`, accurate in relative terms for small `x`, where `1 − e^{−x}` computed from an
/// enclosure of `e^{−x}` would lose all its digits.
///
/// Domain: `x ⊆ [0, +∞]`; an `x` reaching below 0 gives the sound `(−∞, 1]`. An end at
/// `+∞` maps to 1. Empty in, empty out.
pub fn one_minus_exp_neg(x: Interval) -> Interval {
    if x.is_empty() {
        return Interval::EMPTY;
    }
    if x.inf() < 0.0 {
        return between(Real::NEG_INFINITY, 1.0);
    }
    let at = |y: Real| -> Interval {
        if y == Real::INFINITY {
            const_interval!(1.0, 1.0)
        } else if y >= 0.5 {
            point(1.0) - exp_neg(y)
        } else {
            // Horner form of y − y²/2! + y³/3! − …: y (1 − y/2 (1 − y/3 (1 − …))).
            let y_i = point(y);
            let one = point(1.0);
            let mut sum = one;
            for j in (2..=EXPM1_TERMS).rev() {
                sum = one - y_i * sum / point(Real::from(j));
            }
            sum = y_i * sum;
            // The first omitted term, y^{J+1}/(J+1)!.
            let mut tail = one;
            for j in 1..=EXPM1_TERMS + 1 {
                tail = tail * y_i / point(Real::from(j));
            }
            sum + symmetric(tail.sup())
        }
    };
    between(at(x.inf()).inf(), at(x.sup()).sup())
}

/// `sin r` and `cos r` for `|r| ≤ 0.8` (every point of `r`), by their alternating
/// series with the first omitted term as the error.
fn sin_cos_reduced(r: Interval) -> (Interval, Interval) {
    let m = r.mag();
    let r2 = r.sqr();
    let one = point(1.0);
    // sin r = r (1 − r²/(2·3) (1 − r²/(4·5) (1 − …))), terms up to r^{2J−1}.
    let mut s = one;
    for j in (1..TRIG_TERMS).rev() {
        let k = Real::from(2 * j);
        s = one - r2 * s / point(k * (k + 1.0));
    }
    s = r * s;
    // cos r = 1 − r²/(1·2) (1 − r²/(3·4) (1 − …)), terms up to r^{2J−2}.
    let mut c = one;
    for j in (1..TRIG_TERMS).rev() {
        let k = Real::from(2 * j);
        c = one - r2 * c / point((k - 1.0) * k);
    }
    // First omitted terms: m^{2J}/(2J)! for cos, m^{2J+1}/(2J+1)! for sin.
    let mut tail = one;
    let m_i = point(m);
    for j in 1..=2 * TRIG_TERMS - 1 {
        tail = tail * m_i / point(Real::from(j));
    }
    let cos_tail = tail * m_i / point(Real::from(2 * TRIG_TERMS));
    let sin_tail = cos_tail * m_i / point(Real::from(2 * TRIG_TERMS + 1));
    (s + symmetric(sin_tail.sup()), c + symmetric(cos_tail.sup()))
}

/// `sin x` and `cos x` for one finite float `x`.
fn sin_cos_point(x: Real) -> (Interval, Interval) {
    if !x.is_finite() {
        return (UNIT, UNIT);
    }
    let k = (x * std::f64::consts::FRAC_2_PI).round();
    if k.abs() >= 2f64.powi(52) {
        // No float lies strictly between consecutive multiples of 2π at this size
        // in a way the reduction can use: say nothing rather than pretend.
        return (UNIT, UNIT);
    }
    let k_i = point(k);
    // r = x − k π/2, each product exact for |k| < 2^23 and rounded outward beyond.
    let r = point(x) - k_i * point(PI_2_HI) - k_i * point(PI_2_MID) - k_i * PI_2_LO;
    if r.mag() > 0.8 {
        return (UNIT, UNIT);
    }
    let (s, c) = sin_cos_reduced(r);
    let (s, c) = match (k.rem_euclid(4.0)) as u8 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (s.intersection(UNIT), c.intersection(UNIT))
}

/// The mean-value enclosure of a 1-Lipschitz function `f` over `x`, from an
/// enclosure of `f` at one float inside `x`.
fn lipschitz_one(x: Interval, f: impl Fn(Real) -> Interval) -> Interval {
    let mid = x.mid();
    let rad = (point(x.sup()) - point(mid))
        .sup()
        .max((point(mid) - point(x.inf())).sup());
    (f(mid) + symmetric(rad)).intersection(UNIT)
}

/// An interval containing `sin x` for every `x` in `x` (radians).
///
/// Domain: finite intervals; narrow (a few ulps) for a point argument of magnitude
/// up to about 2^23 π/2, sound but wider beyond. Infinite or very large arguments
/// and intervals wider than 2π give `[−1, 1]`; empty in, empty out.
pub fn sin(x: Interval) -> Interval {
    trig(x, |y| sin_cos_point(y).0)
}

/// An interval containing `cos x` for every `x` in `x` (radians). Domain and edges
/// as for [`sin`].
pub fn cos(x: Interval) -> Interval {
    trig(x, |y| sin_cos_point(y).1)
}

fn trig(x: Interval, f: impl Fn(Real) -> Interval) -> Interval {
    if x.is_empty() {
        Interval::EMPTY
    } else if x.is_singleton() {
        f(x.inf())
    } else if x.wid() >= 6.0 {
        UNIT
    } else {
        lipschitz_one(x, f)
    }
}

/// `atan y` for every `y` in `y ⊆ [−1, 1]`.
fn atan_unit(y: Interval) -> Interval {
    let one = point(1.0);
    // Two halvings: |y| ≤ 1 → ≤ tan(π/8) → ≤ tan(π/16) < 0.2.
    let mut y = y;
    for _ in 0..2 {
        y = y / (one + (one + y.sqr()).sqrt());
    }
    let m = y.mag();
    let y2 = y.sqr();
    // y (1 − y²/3 + y⁴/5 − …) in Horner form, terms up to y^{2J−1}.
    let mut s = one / point(Real::from(2 * ATAN_TERMS - 1));
    for j in (0..ATAN_TERMS - 1).rev() {
        s = one / point(Real::from(2 * j + 1)) - y2 * s;
    }
    let mut tail = point(m);
    for _ in 0..2 * ATAN_TERMS {
        tail *= point(m);
    }
    let tail = tail / point(Real::from(2 * ATAN_TERMS + 1));
    (y * s + symmetric(tail.sup())) * point(4.0)
}

/// `atan x` for one float `x` (infinities allowed).
fn atan_point(x: Real) -> Interval {
    if x.is_nan() {
        return Interval::FRAC_PI_2 * UNIT;
    }
    if x.abs() <= 1.0 {
        return atan_unit(point(x));
    }
    if x.is_infinite() {
        return Interval::FRAC_PI_2 * point(x.signum());
    }
    // atan x = sign(x) π/2 − atan(1/x).
    let inv = point(1.0) / point(x);
    Interval::FRAC_PI_2 * point(x.signum()) - atan_unit(inv.intersection(UNIT))
}

/// An interval containing `atan x` for every `x` in `x`, in radians, within
/// `[−π/2, π/2]` (outward).
///
/// Domain: any interval; an end at ±∞ maps to ±π/2. Empty in, empty out.
pub fn atan(x: Interval) -> Interval {
    if x.is_empty() {
        return Interval::EMPTY;
    }
    between(atan_point(x.inf()).inf(), atan_point(x.sup()).sup())
}

/// `S(z) = Σ_{k≥0} z^k/(2k+1)` for every `z` in `z ⊆ [−1/4, 1/4]`: the analytic
/// function equal to `atanh(√z)/√z` for `z > 0`, `atan(√−z)/√−z` for `z < 0` and 1 at
/// 0, which lets one formula cross a repeated root.
///
/// The tail after `K` terms is at most `|z|^{K+1}/((2K+3)(1 − |z|))`. Outside the
/// domain the result is the entire line.
pub(crate) fn atan_ratio_series(z: Interval) -> Interval {
    let m = z.mag();
    if m.is_nan() || m > 0.25 {
        return Interval::ENTIRE;
    }
    let one = point(1.0);
    let mut s = one / point(Real::from(2 * RATIO_TERMS - 1));
    for k in (0..RATIO_TERMS - 1).rev() {
        s = one / point(Real::from(2 * k + 1)) + z * s;
    }
    let m_i = point(m);
    let mut tail = one;
    for _ in 0..RATIO_TERMS {
        tail *= m_i;
    }
    let tail = tail / (point(Real::from(2 * RATIO_TERMS + 1)) * (one - m_i));
    s + symmetric(tail.sup())
}

/// `atanh(u)/u` for `u = √z ∈ (0, 1)`, given enclosures of `z = u²` and of
/// `w = 1 − u²` computed without cancellation (the caller knows `w` directly).
///
/// Halving `atanh u = 2 atanh(u/(1 + √w))`, with `w' = 2√w/(1 + √w)` for the halved
/// argument (again free of cancellation), until `u ≤ 1/2`; then [`atan_ratio_series`].
/// Returns `[1, +∞]` (atanh(u)/u ≥ 1 always) if `w` is too close to 0 to finish in
/// 64 halvings (β/α² below the float range).
pub(crate) fn atanh_ratio(z: Interval, w: Interval) -> Interval {
    if z.sup() <= 0.25 {
        return atan_ratio_series(z);
    }
    let one = point(1.0);
    let u0 = z.sqrt();
    let (mut u, mut w) = (u0, w);
    let mut scale = one;
    for _ in 0..64 {
        if u.sup() <= 0.5 {
            let atanh = scale * u * atan_ratio_series(u.sqr());
            return (atanh / u0).intersection(between(1.0, Real::INFINITY));
        }
        let root = w.sqrt();
        u /= one + root;
        w = point(2.0) * root / (one + root);
        scale *= point(2.0);
    }
    between(1.0, Real::INFINITY)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [0, 1).
    fn uniform(seed: &mut u64) -> Real {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as Real / (1u64 << 53) as Real
    }

    /// The enclosure contains a value within `ulps` of the float `f`, and its width
    /// is at most `width_ulps` ulps of `scale`.
    fn close(e: Interval, f: Real, scale: Real, ulps: Real, width_ulps: Real) -> bool {
        let tol = ulps * Real::EPSILON * scale.abs().max(Real::MIN_POSITIVE);
        e.inf() <= f + tol
            && f - tol <= e.sup()
            && e.wid() <= width_ulps * Real::EPSILON * scale.abs().max(Real::MIN_POSITIVE)
    }

    #[test]
    fn the_split_of_pi_over_two_lies_inside_inaris_enclosure() {
        let sum = point(PI_2_HI) + point(PI_2_MID) + PI_2_LO;
        assert!(Interval::FRAC_PI_2.contains(sum.inf()) || Interval::FRAC_PI_2.contains(sum.sup()));
        assert!(!sum.intersection(Interval::FRAC_PI_2).is_empty());
        // The parts are short: k · part is exact for |k| < 2^23.
        for part in [PI_2_HI, PI_2_MID] {
            let bits = part.to_bits() & ((1 << 52) - 1);
            assert!(bits.trailing_zeros() >= 52 - 29, "{part}");
        }
    }

    #[test]
    fn sin_and_cos_enclose_the_float_functions() {
        let mut seed = 0x1234_5678_9abc_def1;
        let mut xs = vec![
            0.0,
            1e-300,
            1e-8,
            0.5,
            0.785,
            1.0,
            std::f64::consts::FRAC_PI_2,
            3.0,
        ];
        xs.extend([std::f64::consts::PI, 100.0, 1e4, 1e6, -2.5, -1e5]);
        for _ in 0..20_000 {
            let mag = 10f64.powf(uniform(&mut seed) * 12.0 - 6.0);
            xs.push(if uniform(&mut seed) < 0.5 { mag } else { -mag });
        }
        for &x in &xs {
            let (s, c) = (sin(point(x)), cos(point(x)));
            // Near a zero the relative accuracy is that of the reduced argument:
            // scale by max(|f|, ulp(x)).
            let scale = |f: Real| f.abs().max(x.abs() * Real::EPSILON).max(1e-300);
            assert!(
                close(s, x.sin(), scale(x.sin()), 4.0, 16.0),
                "sin {x}: {s:?} vs {}",
                x.sin()
            );
            assert!(
                close(c, x.cos(), scale(x.cos()), 4.0, 16.0),
                "cos {x}: {c:?} vs {}",
                x.cos()
            );
        }
    }

    #[test]
    fn sin_and_cos_of_intervals_contain_every_point() {
        let mut seed = 0x0fed_cba9_8765_4321;
        for _ in 0..2_000 {
            let a = uniform(&mut seed) * 20.0 - 10.0;
            let b = a + uniform(&mut seed) * 0.1;
            let x = between(a, b);
            let (s, c) = (sin(x), cos(x));
            assert!(s.wid() <= (b - a) + 1e-14 && c.wid() <= (b - a) + 1e-14);
            for j in 0..=10 {
                let t = a + (b - a) * Real::from(j) / 10.0;
                assert!(s.contains(t.sin()) && c.contains(t.cos()), "{a} {b} {t}");
            }
        }
    }

    #[test]
    fn trig_edges() {
        assert_eq!(sin(point(0.0)).sup(), 0.0);
        assert_eq!(cos(point(0.0)), const_interval!(1.0, 1.0));
        assert_eq!(sin(between(0.0, 7.0)), UNIT);
        assert_eq!(sin(Interval::ENTIRE), UNIT);
        assert_eq!(sin(point(1e300)), UNIT);
        assert!(sin(Interval::EMPTY).is_empty());
    }

    #[test]
    fn atan_encloses_the_float_function() {
        let mut seed = 0x2545_f491_4f6c_dd1d;
        let mut xs = vec![0.0, 1e-300, 1e-8, 0.2, 0.5, 1.0, 2.0, 1e8, 1e300];
        for _ in 0..20_000 {
            let mag = 10f64.powf(uniform(&mut seed) * 16.0 - 8.0);
            xs.push(if uniform(&mut seed) < 0.5 { mag } else { -mag });
        }
        for &x in &xs {
            let a = atan(point(x));
            assert!(
                close(a, x.atan(), x.atan(), 4.0, 16.0),
                "atan {x}: {a:?} vs {}",
                x.atan()
            );
        }
        let quarter = atan(point(1.0));
        assert!(!quarter.intersection(Interval::FRAC_PI_4).is_empty());
        let half = atan(point(Real::INFINITY));
        assert!(half.contains(std::f64::consts::FRAC_PI_2));
        assert!(atan(Interval::ENTIRE).contains(-std::f64::consts::FRAC_PI_2));
    }

    #[test]
    fn exp_and_its_complement_enclose_the_float_functions() {
        let mut seed = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            let x = (uniform(&mut seed) - 0.5) * 1400.0 * uniform(&mut seed).powi(3);
            let e = exp(point(x));
            // Each squaring in exp_neg doubles the relative width: it grows like |x|.
            let ulps = 64.0 * x.abs().max(1.0);
            assert!(close(e, x.exp(), x.exp(), 4.0, ulps), "exp {x}: {e:?}");
            if x >= 0.0 {
                let m = one_minus_exp_neg(point(x));
                let f = -(-x).exp_m1();
                assert!(close(m, f, f, 4.0, 64.0), "1 − e^−{x}: {m:?} vs {f}");
            }
        }
        for x in [1e-300, 1e-20, 1e-10, 0.49, 0.5] {
            let m = one_minus_exp_neg(point(x));
            let f = -(-x).exp_m1();
            assert!(close(m, f, f, 4.0, 16.0), "1 − e^−{x}: {m:?} vs {f}");
        }
        assert_eq!(one_minus_exp_neg(between(1.0, Real::INFINITY)).sup(), 1.0);
        assert_eq!(exp(between(Real::NEG_INFINITY, 0.0)).inf(), 0.0);
        assert!(exp(point(1000.0)).sup().is_infinite());
    }

    #[test]
    fn the_ratio_series_agrees_with_atan_and_atanh() {
        let mut seed = 0x5851_f42d_4c95_7f2d;
        for _ in 0..5_000 {
            let z = (uniform(&mut seed) - 0.5) * 0.5;
            let s = atan_ratio_series(point(z));
            let f = if z > 0.0 {
                z.sqrt().atanh() / z.sqrt()
            } else if z < 0.0 {
                (-z).sqrt().atan() / (-z).sqrt()
            } else {
                1.0
            };
            assert!(close(s, f, f, 8.0, 16.0), "S({z}) = {s:?} vs {f}");
        }
        assert!(atan_ratio_series(point(0.3)).sup().is_infinite());
    }

    #[test]
    fn the_halved_atanh_ratio_agrees_with_atanh() {
        let mut seed = 0x6a09_e667_f3bc_c909;
        for _ in 0..5_000 {
            // w = 1 − u² from 1e-300 to 1.
            let w = 10f64.powf(-300.0 * uniform(&mut seed).powi(4));
            let z = point(1.0) - point(w);
            let u = (1.0 - w).sqrt();
            let r = atanh_ratio(z, point(w));
            // (Below u = 0.3 the float formula itself cancels.)
            if u > 0.3 && u < 1.0 {
                // atanh(u) = ½ ln((1+u)²/w), free of the cancellation in 1 − u.
                let f = 0.5 * ((1.0 + u) * (1.0 + u) / w).ln() / u;
                assert!(close(r, f, f, 1e4, 1e5), "w = {w}: {r:?} vs {f}");
            }
        }
        assert_eq!(atanh_ratio(point(1.0), point(0.0)).sup(), Real::INFINITY);
    }
}
