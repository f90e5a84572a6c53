//! Gain design for the two-layer controller of Tether's reference paper:
//! the tracking bound of Proposition 3, the optimiser that minimises it, team
//! quantities (virtual radii, sensing radius, neighbour bound) and inverse design.
//!
//! # The pipeline
//!
//! 1. `params`: a vehicle class (μ, Δ, v^d, ρ, σ, γ) and a team, validated once
//!    when built ([`VehicleClass::new`], [`Team::from_config`]).
//! 2. `analysis`: for given gains (α, β, λ), the quantities of Prop. 3 and a
//!    sound [`Verdict`] on condition (9).
//! 3. `optimise`: the gains minimising ε of (10) subject to (9): a geometric
//!    program in (α, β) for each λ, whose optimum has a closed form (a root of a
//!    quadratic in α, or the kink of the max in (10)), inside a one-dimensional
//!    search over λ; clarabel's exponential cones solve the program at the best λ,
//!    an independent check of the closed form.
//! 4. `team`: per-class designs and the team's radii, margins and hypotheses.
//! 5. `inverse` and `sweep`: monotone searches and tables around the optimiser.
//!
//! Beside the pipeline, `peak` evaluates a second certificate for the same tracker
//! ([`analyse_peak`], below), on the enclosures of `elementary` (exp, sin, cos,
//! atan under outward rounding), and `optimise_peak` designs the gains that minimise
//! it ([`optimise_peak`]: scaling laws, a closed-form α per damping, a scan and
//! golden section over the damping, then the interval check).
//!
//! # Proposition 3, step by step
//!
//! Vehicle `i` obeys `q̈ = u + d` with `‖d‖ < Δ` and the tracker (8),
//! `u = −α sat_v̄(q̇) + β sat_ε̄(q̃)`, `q̃ = p − q`, `v̄ = (μ+Δ)/(2α)`,
//! `ε̄ = (μ−Δ)/(2β)`; the virtual agent moves with `‖ṗ‖ ≤ ω = v^d + ρ`.
//! Write `g = β sat_ε̄(q̃)`, `E = e^{−λ}`, `D = 1 − E`, `δ = λ/α`.
//!
//! 1. Prop. 1 keeps `‖q̇‖ ≤ v̄`, so the velocity saturation is inactive and
//!    `q̈ = −α q̇ + g(q̃) + d`. Over a window `[t − δ, t]`,
//!    `q̇(t) = Φ(t) + g(q̃(t)) (1 − e^{−αδ})/α` with
//!    `Φ(t) = e^{−αδ} q̇(t−δ) + ∫ e^{−α(t−τ)} (g(q̃(τ)) − g(q̃(t)) + d(τ)) dτ`.
//! 2. `g` is β-Lipschitz and `‖d/dt q̃‖ ≤ v̄ + ω`, so the integrand is at most
//!    `β(v̄+ω)(t−τ) + Δ`, and integrating term by term
//!    `‖Φ‖ ≤ β(v̄+ω)(1 − (λ+1)E)/α² + Δ D/α + E v̄`.
//! 3. With `Ṽ = ½‖q̃‖²`, `dṼ/dt ≤ ‖q̃‖ (ω + ‖Φ‖ − ‖g‖ D/α)
//!    = ‖q̃‖ (D/α) (ψ − ‖g‖)` where
//!    `ψ = α(ω + ‖Φ‖max)/D`, which expands (using `(1 − (λ+1)E)/D = 1 − λE/D`) to
//!
//!    `ψ = Δ + αω/D + (β(v̄+ω)/α)(1 − λE/D) + α v̄ E/D`.
//!
//! 4. `‖g‖ ≤ β ε̄ = (μ−Δ)/2`, so `dṼ/dt < 0` on a non-empty set `‖g‖ ∈ (ψ, βε̄]`
//!    only if (9): `ψ < (μ−Δ)/2`. Then `‖q̃‖ ≤ ψ/β` ultimately (for `t ≥ δ`).
//! 5. For `t < δ`, `q̃(0) = 0` and `‖d/dt q̃‖ ≤ v̄ + ω` give `‖q̃‖ < (v̄+ω)λ/α`.
//!    Hence (10): `ε = max{ψ/β, (v̄+ω)λ/α}` bounds `‖q − p‖` for all t.
//!
//! The crate's tests evaluate steps 2-3 by quadrature of the proof's integrals, not
//! by re-typing the closed form.
//!
//! # Facts the optimiser uses (each is tested)
//!
//! - `α v̄ = (μ+Δ)/2` does not depend on α.
//! - `K(λ) = 1 − λE/D = 1 − λ/(e^λ − 1)` lies in (0, 1) for λ > 0.
//! - For fixed (α, λ), ψ is affine increasing in β and `ψ/β` decreases in β, while
//!   the transient branch of (10) does not depend on β: the best β lies on the
//!   boundary of (9).
//! - `ψ > Δ + (μ+Δ)/(2(e^λ − 1))` for every gain, so (9) is feasible at λ only if
//!   `λ > λ_min = ln(1 + (μ+Δ)/(μ − 3Δ))`, and at some λ only if `μ > 3Δ`.
//! - For fixed λ, (9) and both branches of (10) are posynomials in (α, β): a
//!   geometric program, convex in (log α, log β). With β on the boundary of (9),
//!   ε is unimodal in α, with its minimum in closed form (`optimise`).
//! - Scaling laws: (μ, Δ) → k(μ, Δ) maps optimal gains (α, β) → (kα, k²β) and
//!   ε* → ε*/k; ω → cω maps (α, β) → (α/c, β/c²) and ε* → c²ε*. Hence
//!   `ε*(μ, Δ, ω) = (ω²/μ) f(Δ/μ)` for a single function `f`.
//!
//! # What "certified" means here
//!
//! Verdicts are computed with outward-rounded interval arithmetic (inari), never
//! from a float comparison: condition (9) is certified when the upper end of an
//! enclosure of ψ lies strictly below the lower end of an enclosure of (μ−Δ)/2,
//! and every reported ε is the upper end of its enclosure. The optimiser keeps a
//! relative margin ([`DesignOptions::margin`]) inside (9), so a design that it
//! returns is certified with room to spare; a clarabel status short of `Solved` is
//! never used as a result.
//!
//! # The peak certificate (`paper/PEAK.md`)
//!
//! In `Ω = {‖q̇‖ < v̄, ‖q̃‖ < ε̄}` both saturations of (8) are the identity, and the
//! error `e = p − q`, speed `v = q̇` obey the linear `ė = w − v`,
//! `v̇ = −αv + βe + d` with `‖w‖ ≤ ω`, `‖d‖ < Δ`, `e(0) = 0`, `‖v(0)‖ ≤ v₀`. With
//! `den(s) = s² + αs + β` its impulse responses are `h_ew = L⁻¹[(s+α)/den]`,
//! `h_ed = L⁻¹[−1/den]`, `h_vw = L⁻¹[β/den]`, `h_vd = L⁻¹[s/den] = −ḣ_ed`, and
//! `‖e(t)‖ ≤ E(t) = v₀|h_ed(t)| + ω∫₀ᵗ|h_ew| + Δ∫₀ᵗ|h_ed|` (likewise W for v),
//! approached by aligned inputs. If `sup W < v̄` and `sup E < ε̄`, the saturated
//! loop, equal to the linear one until its first exit from Ω, never exits (at the
//! exit time the linear trajectory would be on ∂Ω, yet it stays strictly inside):
//! `‖q − p‖ ≤ ε_pp = sup E` for all t, and ε_pp is the worst case itself.
//!
//! The L1 norms in closed form ([`impulse_norms`]), with `σ = α/2`, `w = 4β/α²`:
//! - Real roots `−σ(1 ± u)`, `u = √(1 − w)`: `h_ew`, `h_ed`, `h_vw` keep one sign, so
//!   their norms are the DC gains `α/β`, `1/β`, `1`; `h_vd` changes sign once, at the
//!   peak of `|h_ed|`, so `∫|h_vd| = 2 sup|h_ed| = 2e^{−T}/(σ(1+u))` with
//!   `T = (1 − u) atanh(u)/u` (for roots `−a, −b`: `(2/b)(a/b)^{a/(b−a)}`).
//! - Complex roots `−σ ± iν`, `x = ν/σ = √(w − 1)`, `φ = atan x`: each response is
//!   `C e^{−σt} sin(νt + φ₀)`, its lobes between zeros shrink by `q = e^{−π/x}`, and
//!   summing the geometric series, `∫|h_ew| = (α/β)(1 + √w e^{−(π−φ)/x}/(1−q))`,
//!   `∫|h_ed| = (1/β)(1+q)/(1−q)`, `∫|h_vw| = (1+q)/(1−q)`,
//!   `∫|h_vd| = 2 sup|h_ed|/(1−q)` with `sup|h_ed| = e^{−φ/x}/(σ√w)`.
//! - Both meet at the repeated root (`w = 1`): `atanh(u)/u` and `atan(x)/x` are one
//!   analytic series `Σ z^k/(2k+1)` in `z = 1 − w`, used on both sides of `z = 0`;
//!   where rounding cannot tell the sign of `z` the result is the hull of both forms.
//!
//! With `v₀ = 0`, E and W increase to their limits `ω∫|h_ew| + Δ∫|h_ed|` and
//! `ω∫|h_vw| + Δ∫|h_vd|`, which are exact. With `v₀ > 0` Tether adds
//! `v₀ sup|h_ed|` to the first and `v₀ sup|h_vd| = v₀` to the second (energy
//! `½v² + ½βe²` does not increase): sound, and loose, since the initial transient
//! and the input's worst case need not peak together. Both laws of Prop. 3's
//! optimum hold here too, exactly: `(μ, Δ) → k(μ, Δ)`, `(α, β) → (kα, k²β)` maps
//! ε_pp → ε_pp/k, and `ω → cω`, `(α, β) → (α/c, β/c²)` maps ε_pp → c² ε_pp, with the
//! verdict unchanged. Every ε is reported beside the reversal limit `ω²/(μ − Δ)`,
//! below which no causal tracker with `‖u‖ ≤ μ` can go.

mod analysis;
mod bound;
mod decision;
pub mod elementary;
pub mod enclosure;
mod error;
mod geometric_program;
mod input;
mod inverse;
mod levels;
mod line_search;
mod optimise;
mod optimise_peak;
mod params;
mod peak;
mod peak_transient;
mod sampled_peak;
mod sampling;
mod sweep;
mod team;

pub use analysis::{Analysis, Gains, Prop3Enclosures, Verdict, analyse, prop3_enclosures};
pub use bound::{Bound, EpsilonSource, TrackingBound};
pub use decision::{
    CertificateResult, ClassDecision, ClassRequest, GainObjective, GainRequest, GainSource,
    HeldFallback, decide_class,
};
pub use error::{
    DesignError, ParamError, Print, Rounding, Shown, directed, in_order, related, significant,
};
pub use geometric_program::KktBackend;
pub use input::{MAX_INPUT_BYTES, read_input};
pub use inverse::{
    BoundedDesign, InverseResult, bounded_design, bounded_design_moving, max_planner_speed,
    max_planner_speed_moving, min_accel_bound, min_accel_bound_moving,
};
pub use levels::{SaturationLevels, saturation_levels};
pub use optimise::{Design, DesignOptions, NoDesign, analyse_best_lambda, lambda_min, optimise};
pub use optimise_peak::PeakDesign;
pub use optimise_peak::{optimise_peak, optimise_peak_moving};
pub use params::{
    ClassConfig, ClassParams, DEFAULT_GAMMA, DEFAULT_SIGMA, Dimension, GainsConfig, Team,
    TeamClass, TeamConfig, Variant, VehicleClass, check_name,
};
pub use peak::{
    ImpulseNorms, PeakAnalysis, PeakEnclosures, Roots, aligned_disturbance_sign,
    aligned_motion_sign, aligned_motion_switches, analyse_peak, analyse_peak_sharp,
    disturbance_half_period, impulse_norms, peak_enclosures, peak_enclosures_sharp, reversal_limit,
};
pub use sampled_peak::{HeldPeakAnalysis, SampledPeak, analyse_held_peak, sampled_peak};
pub use sampling::{
    HoldCoverage, SampledDesign, control_period, covers_hold, hold_excess, optimise_peak_sampled,
    optimise_sampled,
};
pub use sweep::{Spacing, SweepAxis, SweepRow, spaced, sweep, sweep_moving};
pub use team::{
    ClassReport, GuaranteeRadii, LEAST_BAND, TeamReport, design_team, least_sensing_radius,
    neighbour_bound,
};

/// The one scalar type of Tether.
pub type Real = f64;
