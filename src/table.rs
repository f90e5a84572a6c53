//! Plain-text tables for terminal output.

use std::fmt::Write as _;

use tether_design::{Rounding, directed};

/// The printed width of `s`: characters, less combining marks (the bar of v̄).
fn width(s: &str) -> usize {
    s.chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count()
}

/// A table of rows of cells, printed with each column padded to its widest cell.
#[derive(Debug, Default)]
pub struct Table {
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with a header row.
    pub fn with_header<S: ToString>(header: &[S]) -> Self {
        Self {
            rows: vec![header.iter().map(ToString::to_string).collect()],
        }
    }

    /// Appends a row.
    pub fn row<S: ToString>(&mut self, cells: &[S]) {
        self.rows
            .push(cells.iter().map(ToString::to_string).collect());
    }

    /// Renders with two spaces between columns and a rule under the header.
    pub fn render(&self) -> String {
        let columns = self.rows.iter().map(Vec::len).max().unwrap_or(0);
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                self.rows
                    .iter()
                    .filter_map(|r| r.get(c))
                    .map(|s| width(s))
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = String::new();
        for (i, row) in self.rows.iter().enumerate() {
            let mut line = String::new();
            for (c, cell) in row.iter().enumerate() {
                let pad = widths[c] - width(cell);
                let _ = write!(line, "{cell}{}  ", " ".repeat(pad));
            }
            out.push_str(line.trim_end());
            out.push('\n');
            if i == 0 {
                let total: usize = widths.iter().sum::<usize>() + 2 * columns.saturating_sub(1);
                out.push_str(&"-".repeat(total));
                out.push('\n');
            }
        }
        out
    }
}

/// A number with `digits` significant digits, in plain or scientific notation as
/// suits its size.
pub fn num(x: f64, digits: usize) -> String {
    tether_design::significant(x, digits)
}

/// An upper bound with `digits` significant digits, rounded up from its exact
/// binary value (so the printed number is a bound too).
pub fn num_up(x: f64, digits: usize) -> String {
    // + 0.0 makes a −0 (an interval's lower end at zero) print as 0.
    directed(x + 0.0, digits, Rounding::Up)
}

/// A lower bound (a margin) with `digits` significant digits, rounded down.
pub fn num_down(x: f64, digits: usize) -> String {
    directed(x + 0.0, digits, Rounding::Down)
}

pub use tether_design::{Print, in_order};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_align() {
        let mut t = Table::with_header(&["a", "long header"]);
        t.row(&["value", "1"]);
        let s = t.render();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "a      long header");
        assert_eq!(lines[2], "value  1");
    }

    #[test]
    fn combining_marks_take_no_width() {
        let mut t = Table::with_header(&["v̄", "x"]);
        t.row(&["ab", "y"]);
        assert_eq!(t.render().lines().next(), Some("v̄   x"));
    }

    #[test]
    fn numbers_keep_significant_digits() {
        assert_eq!(num(0.487992, 4), "0.4880");
        assert_eq!(num(12.5, 4), "12.50");
        assert_eq!(num(1.5e-7, 3), "1.50e-7");
        assert_eq!(num(0.0, 3), "0");
    }

    #[test]
    fn close_bounds_print_with_the_digits_that_show_their_order() {
        // The audit's case: R = 2.25196942116671 m against a least R a few ulps
        // above it read "2.25196942116671 does not exceed 2.251969".
        let given: f64 = 2.25196942116671;
        let least = f64::from_bits(given.to_bits() + 3);
        let (a, b) = in_order((given, Print::Exact), (least, Print::Up), false, 7);
        assert_eq!(a, "2.25196942116671");
        assert!(b.parse::<f64>().unwrap() > given, "{b}");
        // Certified ψ below (μ−Δ)/2 by a hair: both printed outward, still ordered.
        let (psi, limit) = (6.25 * (1.0 - 1e-12), 6.25);
        let (p, l) = in_order((psi, Print::Up), (limit, Print::Down), true, 7);
        assert!(
            p.parse::<f64>().unwrap() < l.parse::<f64>().unwrap(),
            "{p} {l}"
        );
        assert!(p.parse::<f64>().unwrap() >= psi);
        // Equal values print alike.
        assert_eq!(
            in_order((0.1, Print::Exact), (0.1, Print::Up), false, 7),
            ("0.1".to_owned(), "0.1".to_owned())
        );
        // Far apart, the minimum digits suffice.
        assert_eq!(
            in_order((0.5, Print::Up), (2.0 / 3.0, Print::Down), true, 3),
            ("0.500".to_owned(), "0.666".to_owned())
        );
    }
}
