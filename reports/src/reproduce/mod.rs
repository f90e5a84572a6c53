//! The paper reproduced: Sec. VI (Fig. 4), Fig. 5 and Table 1 #1 and #2 run as
//! published, each figure the paper reports beside Tether's, with a verdict.
//!
//! Nothing here is tuned to agree: every Tether value comes from a run of a shipped
//! scenario ([`crate::paper`]), and a comparison agrees only if the value falls
//! within the stated tolerance of the paper's.

mod comparison;
mod fig5;
mod report;
mod sec_vi;
mod table1;

pub use comparison::{Comparison, Fig4Series, Table1Series};
pub use report::{Figure, reproduction_figures, reproduction_report, rmin_svg};

use tether_sim::RminPoint;

use crate::error::ReportError;

/// Everything `reproduce` found: the comparisons, in the paper's order, and the
/// series its plots draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Reproduction {
    /// Every reported figure beside Tether's.
    pub comparisons: Vec<Comparison>,
    /// Fig. 4(b)'s series.
    pub fig4: Fig4Series,
    /// Fig. 5's R_min points: each mass under the two-layer controller, the baseline
    /// and the speed-matched baseline.
    pub fig5: Vec<RminPoint>,
    /// Table 1's series.
    pub table1: Table1Series,
}

impl Reproduction {
    /// How many comparisons disagree.
    pub fn disagreements(&self) -> usize {
        self.comparisons.iter().filter(|c| !c.agrees).count()
    }
}

/// Runs every case of the paper (a few seconds) and compares. `Err` only if a
/// shipped scenario does not load or build, which the tests rule out.
pub fn reproduce() -> Result<Reproduction, ReportError> {
    let mut comparisons = Vec::new();
    let fig4 = sec_vi::compare(&mut comparisons)?;
    let fig5 = fig5::compare(&mut comparisons)?;
    let table1 = table1::compare(&mut comparisons)?;
    Ok(Reproduction {
        comparisons,
        fig4,
        fig5,
        table1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distances::Distances;

    #[test]
    fn disagreements_count_the_rows_that_do_not_agree() {
        let row = |agrees| Comparison {
            figure: "f",
            quantity: String::new(),
            paper: String::new(),
            tether: String::new(),
            agrees,
            tolerance: String::new(),
            note: String::new(),
        };
        let r = Reproduction {
            comparisons: vec![row(true), row(false), row(false)],
            fig4: Fig4Series {
                two_layer: Distances::new(1),
                baseline: Distances::new(1),
                matched: Distances::new(1),
                safety_radius: 0.3,
            },
            fig5: Vec::new(),
            table1: Table1Series {
                corners: Distances::new(1),
                circles: Distances::new(1),
                safety_radius: 0.1,
            },
        };
        assert_eq!(r.disagreements(), 2);
    }
}
