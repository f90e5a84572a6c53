//! Flag types shared by several commands.

use clap::ValueEnum;
use tether_sim::ControllerName;

/// `--controller` / `--controllers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Planner (7) + tracker (8).
    TwoLayer,
    /// The paper's baseline (11).
    Baseline,
    /// The baseline with its attractive term matched to the planner's speed.
    BaselineMatched,
}

impl From<ControllerArg> for ControllerName {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::TwoLayer => Self::TwoLayer,
            ControllerArg::Baseline => Self::Baseline,
            ControllerArg::BaselineMatched => Self::BaselineMatched,
        }
    }
}
