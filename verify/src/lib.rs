//! Interval certificates of the proof obligations behind Tether's guarantee.
//!
//! The paper's guarantee rests on more than condition (9): an input bound, a speed
//! bound that must be invariant (Prop. 1), a chain of inequalities that produces ψ
//! and ε (Prop. 3), a barrier and a planner whose Lyapunov function does not
//! increase (Prop. 4), and radii. Each is an [`obligation::Obligation`] here: a
//! name, the paper's reference, a domain (a box of states or parameters) and a
//! verdict, certified (with the least margin and where), violated (with a witness
//! point, itself an interval computation) or inconclusive (the undecided cells and
//! the fraction of the domain they cover).
//!
//! # Layout, in the order a certificate is built
//!
//! 1. [`bnb`]: interval branch-and-bound (bisect the widest coordinate, the
//!    monotonicity test, best-first so that violations surface early); the design
//!    crate's (`tether_design::bnb`, which its invariant set needs), re-exported.
//! 2. [`quadrature`]: a validated interval Taylor form of Prop. 3's window
//!    integral, independent of the closed form.
//! 3. [`model`]: the formulas under test (what the design and sim crates compute),
//!    swappable for mutants.
//! 4. [`class`]: the input bound, Prop. 1 and Prop. 3 step by step, for a class
//!    whose parameters may be ranges.
//! 5. [`planner`]: the barrier (2), its gradient (3), the planner speed and the
//!    deadlock rule of (7), and Prop. 4's V̇ ≤ 0 for a pair.
//! 6. [`team`]: the sensing radius, the radii rule and R_p > r_p.
//! 7. [`optimality`]: a proven lower bound on the least ε Prop. 3 allows.
//! 8. [`certificate`]: everything for a team, with the inputs.
//! 9. [`scenario`]: a scenario file as a team, with its start checks.
//! 10. [`peak`]: the peak certificates of the tracker (PEAK.md), continuous and
//!     held (the design crate's `sampled_peak`), with a validated time-domain check
//!     of the closed forms.
//! 11. [`invariant`]: a quadratic set the saturated tracker cannot leave, for
//!     gains whose linear regime does not reach (the loop saturates), as an
//!     obligation (the set, its search and its decision are the design crate's
//!     `invariant_set`, so that the class decision counts it).
//! 12. [`search`]: property-test campaigns, simulated cases that try to break
//!     every guarantee, and the shrinking of what breaks one.
//! 13. [`rrd`]: Rerun recordings of runs (traces), an observer of the sim engine.
//!
//! Data flows one way: this crate reads `tether-design` (gains, levels, the closed
//! form, the radii rule, the branch-and-bound) and `tether-sim` (its float control laws, checked against
//! the interval ones); neither depends on it.
//!
//! # What "certified" means
//!
//! Every enclosure is computed with inari's outward rounding (its elementary
//! functions are not built; `exp`, `sin`, `cos` and `atan` come from
//! `tether_design::enclosure` and `tether_design::elementary`), and
//! a verdict is certified only when the goal holds for the upper end of every
//! cell's enclosure. Where the paper's statement is strict but its supremum is
//! attained in the closure (Prop. 1 at ‖d‖ = Δ, ‖w − q̇^d‖ < ρ as ‖g‖ → ∞), the
//! obligation proves the form the proof uses instead (a bound proportional to
//! Δ − ‖d‖; `‖w − q̇^d‖ ≤ ρ`), and says so in its statement.

pub use tether_design::bnb;
pub mod certificate;
pub mod class;
pub mod invariant;
pub mod model;
pub mod obligation;
pub mod optimality;
pub mod peak;
pub mod planner;
pub mod quadrature;
pub mod rates;
pub mod rrd;
pub mod scenario;
pub mod search;
pub mod team;
