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
}
