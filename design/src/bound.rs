//! Which certificate bounds ‖q − p‖: Prop. 3's ε of (10), the peak certificate's
//! ε_pp (`paper/PEAK.md`), or the smaller of the two where both are certified.
//!
//! Both are sound bounds on every ‖q_i − p_i‖, and the team argument (Prop. 4,
//! `r_p = r + 2ε`, `R > r + 4ε`) uses ε only as such a bound, so the radii rule
//! ([`GuaranteeRadii`](crate::GuaranteeRadii)) takes whichever is certified and
//! smallest. The peak certificate is for control from rest (v₀ = 0), so a class
//! it bounds must start at rest; it covers a loop held over a control period the
//! way Prop. 3 does, evaluated for the class designed for Δ_d ≥ Δ + δ_h
//! ([`optimise_peak_sampled`](crate::optimise_peak_sampled)).

use serde::{Deserialize, Serialize};

use crate::Real;
use crate::analysis::Analysis;
use crate::peak::PeakAnalysis;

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
    /// Prop. 3's optimal gains, bounded by the smaller certified of ε and ε_pp.
    Best,
}

/// The certificate that proved a bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Certificate {
    /// Prop. 3: ε of (10).
    Prop3,
    /// The peak certificate: ε_pp, from rest.
    Peak,
}

impl Certificate {
    /// The name users see.
    pub fn label(self) -> &'static str {
        match self {
            Self::Prop3 => "Prop. 3",
            Self::Peak => "the peak certificate",
        }
    }
}

/// A certified bound on ‖q − p‖ and what proved it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingBound {
    /// Which certificate.
    pub certificate: Certificate,
    /// The bound, m (an upper end of its enclosure).
    pub epsilon: Real,
}

impl Bound {
    /// The smallest bound that `self` admits among the certified ones, or `None`
    /// when none is certified. Ties go to Prop. 3.
    pub fn smallest(
        self,
        prop3: Option<&Analysis>,
        peak: Option<&PeakAnalysis>,
    ) -> Option<TrackingBound> {
        let prop3 = prop3
            .filter(|a| a.verdict.is_certified() && self != Bound::Peak)
            .map(|a| TrackingBound {
                certificate: Certificate::Prop3,
                epsilon: a.epsilon,
            });
        let peak = peak
            .filter(|a| a.verdict.is_certified() && self != Bound::Prop3)
            .map(|a| TrackingBound {
                certificate: Certificate::Peak,
                epsilon: a.epsilon_pp,
            });
        match (prop3, peak) {
            (Some(a), Some(b)) => Some(if b.epsilon < a.epsilon { b } else { a }),
            (a, b) => a.or(b),
        }
    }
}
