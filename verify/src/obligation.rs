//! Proof obligations and their verdicts.

use inari::Interval;
use serde::Serialize;
use tether_design::EpsilonSource;
use tether_design::enclosure::between;

use crate::bnb::Outcome;

/// One coordinate of an obligation's domain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coordinate {
    /// Its name, as the docs write it (`‖d‖`, `cos∠(q̇, q̃)`).
    pub name: &'static str,
    /// Its unit (`m/s`, `1` for dimensionless).
    pub unit: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Upper end (may be +∞).
    pub hi: f64,
}

impl Coordinate {
    /// A coordinate ranging over `x`.
    pub fn new(name: &'static str, unit: &'static str, x: Interval) -> Self {
        Self {
            name,
            unit,
            lo: x.inf(),
            hi: x.sup(),
        }
    }

    /// The coordinate as an interval.
    pub fn interval(&self) -> Interval {
        between(self.lo, self.hi)
    }
}

/// The verdict on one obligation.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Status {
    /// Proven with outward rounding over the whole domain.
    Certified {
        /// The least margin proven (how far the bounded quantity stays inside its
        /// limit, in the obligation's unit; 0 for a bound that is attained).
        margin: f64,
        /// Where the least margin was found: the centre of its cell.
        at: Vec<f64>,
        /// Cells of the partition examined.
        cells: u64,
    },
    /// Proven false at a witness point.
    Violated {
        /// The point (one value per coordinate).
        witness: Vec<f64>,
        /// What fails there, with the numbers.
        reason: String,
    },
    /// Undecided when the budget ran out.
    Inconclusive {
        /// How many cells were left undecided.
        undecided: u64,
        /// The fraction of the domain they cover.
        fraction: f64,
        /// Why, with the numbers.
        reason: String,
    },
}

impl Status {
    /// Whether this is [`Status::Certified`].
    pub fn is_certified(&self) -> bool {
        matches!(self, Self::Certified { .. })
    }

    /// `certified`, `violated` or `inconclusive`.
    pub fn word(&self) -> &'static str {
        match self {
            Self::Certified { .. } => "certified",
            Self::Violated { .. } => "violated",
            Self::Inconclusive { .. } => "inconclusive",
        }
    }

    /// A certified status for a scalar obligation (a one-cell domain).
    pub fn scalar_certified(margin: f64, at: Vec<f64>) -> Self {
        Self::Certified {
            margin: margin + 0.0,
            at,
            cells: 1,
        }
    }

    /// The status of a branch-and-bound outcome, with `what` naming the bounded
    /// quantity for the reasons.
    pub fn from_outcome(outcome: Outcome, what: &str) -> Self {
        match outcome {
            Outcome::Certified { worst, at, cells } => Self::Certified {
                margin: (-worst).max(0.0) + 0.0,
                at: at.iter().map(|x| crate::bnb::centre_of(*x)).collect(),
                cells,
            },
            Outcome::Violated { witness, value, .. } => Self::Violated {
                witness,
                reason: format!(
                    "{what} ≥ {} > 0 at the witness",
                    tether_design::Shown(value.inf())
                ),
            },
            Outcome::Inconclusive {
                undecided,
                fraction,
                worst,
                cells,
            } => Self::Inconclusive {
                undecided: undecided.len() as u64,
                fraction,
                reason: format!(
                    "{} of {cells} cells undecided (a fraction {fraction:.3e} of the domain); \
                     {what} ≤ {} there: raise the budget (`tether verify certificate --budget`)",
                    undecided.len(),
                    tether_design::Shown(worst)
                ),
            },
        }
    }
}

/// The certificates of the tracking bound ε, each a group of obligations: any
/// one whose obligations all hold gives a valid ε (Prop. 4 and the radii use ε only
/// as a bound on ‖q − p‖), so a class needs one, and takes the least.
/// `(group, obligations)`.
pub const EPSILON_CERTIFICATES: [(EpsilonSource, &[&str]); 5] = [
    (
        EpsilonSource::Prop3,
        &[
            "prop1-speed-invariance",
            "prop3-window-integral",
            "prop3-psi",
            "condition-9",
            "prop3-ultimate-bound",
            "prop3-transient-bound",
            "prop3-epsilon",
        ],
    ),
    (EpsilonSource::Peak, &["peak-linear-regime"]),
    (
        EpsilonSource::PeakAtDesign,
        &["peak-linear-regime", "hold-covered"],
    ),
    (EpsilonSource::SampledPeak, &["peak-sampled"]),
    // Present only when a request asks for it ([`crate::invariant`]).
    (EpsilonSource::InvariantSet, &["invariant-set"]),
];

/// A named proof obligation with its verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obligation {
    /// A stable identifier (`input-bound`, `prop1-speed-invariance`, ...).
    pub name: &'static str,
    /// The paper's reference (`(8)`, `Prop. 1`, `(9)`, ...).
    pub reference: &'static str,
    /// What is proven, in words and symbols.
    pub statement: String,
    /// The domain: the box over which it is decided (empty for a scalar fact).
    pub domain: Vec<Coordinate>,
    /// The bound the obligation produces, for steps that produce one (the upper
    /// end of its enclosure over the domain, in the unit its statement names).
    pub value: Option<f64>,
    /// The verdict.
    pub status: Status,
}

impl Obligation {
    /// The certificate of ε this obligation belongs to ([`EPSILON_CERTIFICATES`]),
    /// if any.
    pub fn epsilon_certificate(&self) -> Option<EpsilonSource> {
        EPSILON_CERTIFICATES
            .iter()
            .find(|(_, names)| names.contains(&self.name))
            .map(|(group, _)| *group)
    }
}
