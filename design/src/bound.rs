//! Which certificates may bound ‖q − p‖ ([`Bound`]), and which one did
//! ([`EpsilonSource`]): Prop. 3's ε of (10), the peak certificate's ε_pp
//! (`paper/PEAK.md`) for continuous control or at Δ_d for a held loop, the held
//! loop's own peak certificate, the invariant set.
//!
//! Each is a sound bound on every ‖q_i − p_i‖, and the team argument (Prop. 4,
//! `r_p = r + 2ε`, `R > r + 4ε`) uses ε only as such a bound, so the radii rule
//! ([`GuaranteeRadii`](crate::GuaranteeRadii)) takes whichever is certified and
//! smallest ([`decide_class`](crate::decide_class) chooses it).

use serde::{Deserialize, Serialize};

use crate::Real;

/// Which certificates a design may use (and, for optimal gains, which it
/// optimises).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bound {
    /// Prop. 3 alone: the paper's rule (the default of the library, so that callers
    /// that do not choose see the paper's numbers).
    #[default]
    Prop3,
    /// The peak certificate alone; optimal gains minimise ε_pp.
    Peak,
    /// Every certificate but the invariant set; optimal gains are the design
    /// (Prop. 3's or the peak certificate's) with the smaller certified ε.
    Best,
    /// The invariant set alone ([`invariant_set`](crate::invariant_set): a quadratic
    /// the saturated loop cannot leave, found by a float search and decided by
    /// branch-and-bound, about a second per class, so it is never part of
    /// [`Bound::Best`]); optimal gains are the designs `best` tries, the one whose
    /// invariant set is smaller kept.
    Invariant,
}

impl Bound {
    /// The name files and flags give it (`prop3`, `peak`, `best`, `invariant`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Prop3 => "prop3",
            Self::Peak => "peak",
            Self::Best => "best",
            Self::Invariant => "invariant",
        }
    }
}

/// Where a bound on ‖q − p‖ came from: one of Tether's certificates of ε.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EpsilonSource {
    /// Prop. 3: ε of (10) (for a held loop, with the hold's excess δ_h counted as
    /// disturbance, so the hold must be covered).
    Prop3,
    /// The peak certificate (PEAK.md), for continuous-time control.
    Peak,
    /// The peak certificate at the design disturbance Δ_d, for a held loop whose
    /// hold is covered (Δ + δ_h ≤ Δ_d).
    PeakAtDesign,
    /// The held loop's own peak certificate (the tracker computed every h and
    /// held), from rest.
    SampledPeak,
    /// The invariant set (a quadratic the saturated loop cannot leave,
    /// [`invariant_set`](crate::invariant_set)).
    InvariantSet,
}

impl EpsilonSource {
    /// Every source, in the order decisions and certificates list them.
    pub const ALL: [Self; 5] = [
        Self::Prop3,
        Self::Peak,
        Self::PeakAtDesign,
        Self::SampledPeak,
        Self::InvariantSet,
    ];

    /// The name users read in a sentence ("bound … by the peak certificate").
    pub fn label(self) -> &'static str {
        match self {
            Self::Prop3 => "Prop. 3",
            Self::Peak => "the peak certificate",
            Self::PeakAtDesign => "the peak certificate at Δ_d (covering the hold)",
            Self::SampledPeak => "the held loop's peak certificate",
            Self::InvariantSet => "the invariant set",
        }
    }

    /// The short name of a table's column or a certificate's group.
    pub fn short_label(self) -> &'static str {
        match self {
            Self::Prop3 => "Prop. 3",
            Self::Peak => "peak",
            Self::PeakAtDesign => "peak at Δ_d",
            Self::SampledPeak => "sampled peak",
            Self::InvariantSet => "invariant set",
        }
    }

    /// Whether `bound` lets this certificate bound ‖q − p‖: Prop. 3 only Prop. 3,
    /// the peak bound the peak certificates (continuous, at Δ_d and the held
    /// loop's), the best bound every one but the invariant set, the invariant
    /// bound the invariant set alone.
    pub fn admitted_by(self, bound: Bound) -> bool {
        match bound {
            Bound::Prop3 => self == Self::Prop3,
            Bound::Peak => matches!(self, Self::Peak | Self::PeakAtDesign | Self::SampledPeak),
            Bound::Best => self != Self::InvariantSet,
            Bound::Invariant => self == Self::InvariantSet,
        }
    }
}

/// A certified bound on ‖q − p‖ and what proved it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingBound {
    /// Which certificate.
    pub certificate: EpsilonSource,
    /// The bound, m (an upper end of its enclosure).
    pub epsilon: Real,
}
