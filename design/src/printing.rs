//! How numbers print: [`Shown`] for messages (shortest round-trip digits), and
//! directed printing for bounds ([`directed`], [`in_order`], [`related`]), so that a
//! printed upper bound is never below the value it claims to bound.

/// A number as messages show it: Rust's shortest round-trip digits, in exponent form
/// at 1e16 and beyond or below 1e-5 in magnitude, so that `1e300` reads `1e300`, not
/// 301 digits (plain `{}` of an `f64` never uses an exponent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_finite() && x != 0.0 && !(1e-5..1e16).contains(&x.abs()) {
            std::fmt::LowerExp::fmt(&x, f)
        } else {
            std::fmt::Display::fmt(&x, f)
        }
    }
}

/// Which way a printed bound rounds: an upper bound prints at or above its value,
/// a lower bound at or below, so that a certified claim survives its printing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rounding {
    /// Toward +∞ (upper bounds: ε, the least sensing radius).
    Up,
    /// Toward −∞ (lower bounds: margins).
    Down,
}

/// `x` with `digits` significant digits (at least 1), rounded in the direction
/// `dir` from its exact binary value (never from a nearest-rounded string): fixed
/// notation for magnitudes from 1e-4 to below 1e6, exponent form beyond, as the
/// CLI's tables print numbers. Non-finite values and zero print as `{}` does.
pub fn directed(x: f64, digits: usize, dir: Rounding) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = digits.max(1);
    // Every f64 has a finite decimal expansion of at most 767 significant digits:
    // this one is exact.
    let exact = format!("{:.767e}", x.abs());
    let (mantissa, exp) = exact.split_once('e').expect("exponent form");
    let mut exp: i32 = exp.parse().expect("an integer exponent");
    let all: Vec<u8> = mantissa.bytes().filter(u8::is_ascii_digit).collect();
    let mut kept = all[..digits].to_vec();
    let inexact = all[digits..].iter().any(|&d| d != b'0');
    // Rounding the magnitude up is rounding x up for x > 0, down for x < 0.
    if inexact && ((dir == Rounding::Up) == (x > 0.0)) {
        let mut k = digits;
        loop {
            if k == 0 {
                kept.insert(0, b'1');
                kept.pop();
                exp += 1;
                break;
            }
            k -= 1;
            if kept[k] == b'9' {
                kept[k] = b'0';
            } else {
                kept[k] += 1;
                break;
            }
        }
    }
    let sign = if x < 0.0 { "-" } else { "" };
    let body = String::from_utf8(kept).expect("ASCII digits");
    if (-4..6).contains(&exp) {
        // Fixed: the digits placed around the decimal point.
        let point = exp + 1; // digits before the point
        let text = if point <= 0 {
            format!("0.{}{body}", "0".repeat((-point) as usize))
        } else if point as usize >= body.len() {
            format!("{body}{}", "0".repeat(point as usize - body.len()))
        } else {
            format!("{}.{}", &body[..point as usize], &body[point as usize..])
        };
        format!("{sign}{text}")
    } else {
        let tail = if body.len() > 1 {
            format!(".{}", &body[1..])
        } else {
            String::new()
        };
        format!("{sign}{}{tail}e{exp}", &body[..1])
    }
}

/// `x` to `digits` significant digits (at least 1), nearest-rounded, in the notation
/// of [`directed`]: for observed values, not bounds.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = digits.max(1);
    // The exponent after rounding (9.9999995 at 7 digits is 10.00000).
    let rounded: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap_or(x);
    let magnitude = rounded.abs().log10().floor() as i32;
    if (-4..6).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits - 1)
    }
}

/// How one number of a printed relation rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Print {
    /// Up from its exact binary value (an upper bound).
    Up,
    /// Down (a lower bound, a margin).
    Down,
    /// Rust's shortest round-trip digits (an input, which names its binary64 value).
    Exact,
    /// Nearest, at the digits asked (an observed value).
    Nearest,
}

fn print(x: f64, how: Print, digits: usize) -> String {
    match how {
        // + 0.0 makes a −0 (an interval's lower end at zero) print as 0.
        Print::Up => directed(x + 0.0, digits, Rounding::Up),
        Print::Down => directed(x + 0.0, digits, Rounding::Down),
        Print::Exact => Shown(x).to_string(),
        Print::Nearest => significant(x, digits),
    }
}

/// `lo` and `hi` printed so that the decimals read `lo < hi` (`strict`) or
/// `lo ≤ hi`, from `digits` significant digits up: digits are added until the
/// relation shows (by 20 digits for any two distinct binary64 values; equal values
/// print alike, which reads right for `≤`). `parse(a) < parse(b)` implies that the
/// decimals are ordered, since parsing rounds monotonically. For two values in
/// the wrong order it gives up at 21 digits, and the printing tells the truth.
pub fn in_order(
    (lo, lo_how): (f64, Print),
    (hi, hi_how): (f64, Print),
    strict: bool,
    digits: usize,
) -> (String, String) {
    if !strict && lo == hi {
        return (Shown(lo).to_string(), Shown(hi).to_string());
    }
    let read = |t: &str| t.parse::<f64>().unwrap_or(f64::NAN);
    let mut d = digits.max(1);
    loop {
        let (a, b) = (print(lo, lo_how, d), print(hi, hi_how, d));
        if read(&a) < read(&b) || d >= 21 {
            return (a, b);
        }
        d += 1;
    }
}

/// Two observed values `a` and `b` as a message that states `a ≥ b` (or `a > b`,
/// `strict`) shows them: six significant digits, or as many more as it takes for
/// the printed numbers to show the relation (`0.3000004 > 0.3`, not
/// `0.300000 > 0.300000`); see [`in_order`].
pub fn related(a: f64, b: f64, strict: bool) -> (String, String) {
    let (b, a) = in_order((b, Print::Nearest), (a, Print::Nearest), strict, 6);
    (a, b)
}

#[cfg(test)]
mod directed_tests {
    use super::*;

    #[test]
    fn related_numbers_show_their_relation() {
        assert_eq!(
            related(0.007684, 0.0075, false),
            ("0.00768400".into(), "0.00750000".into())
        );
        let (a, b) = related(0.30000004, 0.3, true);
        assert!(
            a.parse::<f64>().unwrap() > b.parse::<f64>().unwrap(),
            "{a} {b}"
        );
        assert_eq!(
            related(4.29e-4, 1e-300, false),
            ("0.000429000".into(), "1.00000e-300".into())
        );
        assert_eq!(significant(9.9999999, 3), "10.0");
        assert_eq!(significant(1.398621e-17, 6), "1.39862e-17");
    }

    #[test]
    fn printed_bounds_round_the_way_they_claim() {
        // 0.1 is 0.1000000000000000055…: up to 17 digits it is above its shortest form.
        assert_eq!(directed(0.1, 3, Rounding::Up), "0.101");
        assert_eq!(directed(0.1, 3, Rounding::Down), "0.100");
        assert_eq!(directed(0.48799241, 7, Rounding::Up), "0.4879925");
        assert_eq!(directed(-0.48799241, 7, Rounding::Up), "-0.4879924");
        assert_eq!(directed(-0.48799241, 7, Rounding::Down), "-0.4879925");
        assert_eq!(directed(9.9999999, 3, Rounding::Up), "10.0");
        assert_eq!(directed(2.0, 4, Rounding::Up), "2.000");
        assert_eq!(directed(123456.0, 3, Rounding::Down), "123000");
        assert_eq!(directed(1234567.0, 3, Rounding::Down), "1.23e6");
        assert_eq!(directed(1.5e-7, 3, Rounding::Up), "1.50e-7");
        assert_eq!(directed(1e300, 2, Rounding::Up), "1.1e300");
        // Against exact rational comparisons of the printed decimal with the value.
        for &x in &[0.1, 0.2, 0.3, 2.251969421166, 1.0 / 3.0, 7e-5, 6.02e23, 0.5] {
            for d in 1..17 {
                let up: f64 = directed(x, d, Rounding::Up).parse().unwrap();
                let down: f64 = directed(x, d, Rounding::Down).parse().unwrap();
                assert!(up >= x && down <= x, "{x} at {d} digits");
            }
        }
    }
}

#[cfg(test)]
mod shown_tests {
    use super::Shown;

    #[test]
    fn numbers_show_in_exponent_form_only_at_extreme_magnitudes() {
        let shown = |x: f64| Shown(x).to_string();
        assert_eq!(shown(5.0), "5");
        assert_eq!(shown(0.1), "0.1");
        assert_eq!(shown(-12.5), "-12.5");
        assert_eq!(shown(123456789012345.0), "123456789012345");
        assert_eq!(shown(1e16), "1e16");
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(-2.5e-300), "-2.5e-300");
        assert_eq!(shown(0.00001), "0.00001");
        assert_eq!(shown(1e-6), "1e-6");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
        // Width and precision pass through.
        assert_eq!(format!("{:>6}", Shown(2.5)), "   2.5");
        assert_eq!(format!("{:.2}", Shown(1e300)), "1.00e300");
    }
}
