//! The largest planner speed for vehicles that may start moving (`‖q̇(0)‖ ≤ v₀`,
//! v₀ > 0): a bracketed search on the certified verdict at v₀, no scaling law.
//!
//! From rest, ε* ∝ ω² exactly, and the search for ρ leans on it. With v₀ fixed it
//! fails: v₀ scales like ω, so at fixed v₀ the problem at ω is the unit problem at
//! `v₀/ω`, and ε_pp* is no longer `ω² ε_pp*(1)`. What is left are monotonicities,
//! each exact in the mathematics (not in the optimiser's floats, which the checks of
//! both ends cover):
//!
//! - The certified set at v₀ lies inside the one from rest: each certificate's bound
//!   at v₀ is at least its bound from rest (ε_pp adds `v₀ sup|h_ed|`; Prop. 3's ε is
//!   the same but needs `v₀ ≤ v̄` too). So the search from rest, `(ρ₀, ρ₁)`, caps it.
//! - Each certificate's part of the certified set is an interval `[a, b)`:
//!   certified exactly above a threshold `a` (Prop. 3: `v₀ ≤ v̄` with `v̄ ∝ ω`; the
//!   peak certificate at Prop. 3's gains: `W_rest + v₀ < v̄` and `ε_rest + v₀ S_ed <
//!   ε̄` scale as `c·(1, 1, 1)` and `c²·(1, c⁻¹, 1)` with `c ∝ ω`; the peak-optimal
//!   design: always, `a = 0`), and within it fitting exactly below `b`, since each
//!   bound grows with ω (ε_pp* does: at fixed gains ε_pp grows with ω and the
//!   feasible set shrinks).
//!
//! With [`Bound::Best`] the certified set is the union of two such intervals, which
//! need not meet, so each certificate's interval is searched on its own: down from
//! ρ₁ by halving until the certificate fits (then bisect up to the last value where
//! it was too big) or is no longer certified (then bisect for its threshold `a`,
//! and where it fits there, for `b`). The answer is the largest end found, certified
//! with its design; its bracket's far end is evaluated again and must not fit.

use super::*;

/// What one certificate says at a value: which part of its interval the value is in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum State {
    /// Below the threshold `a`: not certified at v₀.
    Uncertified,
    /// Certified, but `r + k ε ≥ R`: at or above `b`.
    TooBig,
    /// Certified and `r + k ε < R`.
    Fits,
}

/// The certificates a bound may use.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Part {
    Prop3,
    Peak,
}

impl Part {
    fn of(bound: Bound) -> &'static [Part] {
        match bound {
            Bound::Prop3 => &[Part::Prop3],
            Bound::Peak => &[Part::Peak],
            Bound::Best | Bound::Invariant => &[Part::Prop3, Part::Peak],
        }
    }

    fn what(self) -> &'static str {
        match self {
            Part::Prop3 => "Prop. 3's ε",
            Part::Peak => "the peak certificate's ε_pp",
        }
    }
}

/// The design at one value and what each certificate says there.
struct Probe {
    fit: Option<Fit>,
    prop3: State,
    peak: State,
}

impl Probe {
    fn state(&self, part: Part) -> State {
        match part {
            Part::Prop3 => self.prop3,
            Part::Peak => self.peak,
        }
    }

    /// The bound's design where `part` fits: then the bound, the smallest certified
    /// of those it admits, fits too.
    fn fit_by(self, part: Part) -> Result<Option<Fit>, NoDesign> {
        match (self.state(part), self.fit) {
            (State::Fits, Some(fit)) => Ok(Some(fit)),
            (State::Fits, None) => Err(NoDesign::SolverFailure {
                reason: format!("{} fits R but the bound's design does not", part.what()),
            }),
            _ => Ok(None),
        }
    }
}

/// What each certificate of `bound` says of a [`bounded_design`] result.
fn probe(
    radii: &Radii,
    bound: Bound,
    design: Result<BoundedDesign, NoDesign>,
) -> Result<Probe, NoDesign> {
    let state = |epsilon: Option<Real>| match epsilon {
        None => State::Uncertified,
        Some(eps) if radii.margin_of(eps).is_some() => State::Fits,
        Some(_) => State::TooBig,
    };
    match design {
        Ok(d) => Ok(Probe {
            // Prop. 3's design in a bounded design is certified, and admitted for v₀.
            prop3: state(d.design.as_ref().map(|p| p.analysis.epsilon)),
            peak: state(
                d.peak
                    .as_ref()
                    .filter(|p| p.verdict.is_certified())
                    .map(|p| p.epsilon_pp),
            ),
            fit: radii.fit(Some(d)),
        }),
        // (9) infeasible (at every ρ, by the ω law), or v₀ above Prop. 3's v̄.
        Err(NoDesign::Infeasible { .. }) => Ok(Probe {
            fit: None,
            prop3: State::Uncertified,
            peak: State::Uncertified,
        }),
        Err(NoDesign::OutOfRange { field, .. })
            if field == "initial_speed" && bound != Bound::Peak =>
        {
            Ok(Probe {
                fit: None,
                prop3: State::Uncertified,
                peak: State::Uncertified,
            })
        }
        Err(other) => Err(other),
    }
}

/// The largest value in `part`'s interval, searched down from `from` (ρ₀) by
/// halving, with `top` (ρ₁, when finite) a value where the bound from rest, and so
/// at v₀, does not fit. `None` where the interval is empty, or lies below the last
/// value tried (the floor, 2⁻⁶⁰ ρ₀, or where the values leave the supported range);
/// then `Err` holds the least value tried.
fn search_part(
    at: &impl Fn(Real) -> Result<Probe, NoDesign>,
    part: Part,
    top: Option<Real>,
    from: Real,
) -> Result<Result<InverseResult, Real>, NoDesign> {
    let fits = |x: Real| at(x)?.fit_by(part);
    // The least value tried so far at which `part` is certified and too big.
    let mut above = None;
    if let Some(t) = top {
        match at(t)?.state(part) {
            State::Uncertified => return Ok(Err(t)),
            State::TooBig => above = Some(t),
            State::Fits => {
                return Err(NoDesign::SolverFailure {
                    reason: format!(
                        "{} at v₀ fits R at ρ = {} m/s, where the bound from rest does not",
                        part.what(),
                        Shown(t)
                    ),
                });
            }
        }
    }
    let mut x = from;
    let mut least = top.unwrap_or(from);
    for _ in 0..=ESTIMATE_STEPS {
        let p = match at(x) {
            Ok(p) => p,
            Err(NoDesign::OutOfRange { .. }) => return Ok(Err(least)),
            Err(no) => return Err(no),
        };
        least = x;
        match p.state(part) {
            State::Fits => {
                let fit = p.fit_by(part)?.expect("fits");
                return match above {
                    Some(bad) => bisect(fits, x, fit, bad).map(Ok),
                    // ρ₀ is where the search from rest stopped, still certified.
                    None => Ok(Ok(capped(x, fit, Real::INFINITY))),
                };
            }
            State::TooBig => {
                above = Some(x);
                x *= 0.5;
            }
            State::Uncertified => {
                let Some(mut certified) = above else {
                    return Ok(Err(x));
                };
                // The threshold a lies in (x, certified]; the part fits, if anywhere,
                // just above it (the bound grows with ρ).
                let mut below = x;
                while certified - below > RELATIVE_TOLERANCE * certified {
                    let mid = 0.5 * (below + certified);
                    let p = at(mid)?;
                    match p.state(part) {
                        State::Fits => {
                            let fit = p.fit_by(part)?.expect("fits");
                            return bisect(fits, mid, fit, certified).map(Ok);
                        }
                        State::TooBig => certified = mid,
                        State::Uncertified => below = mid,
                    }
                }
                return Ok(Err(x));
            }
        }
    }
    Ok(Err(least))
}

/// v₀ (m/s) must be finite, zero or positive.
pub(super) fn check_initial_speed(initial_speed: Real) -> Result<(), NoDesign> {
    if initial_speed.is_finite() && initial_speed >= 0.0 {
        Ok(())
    } else {
        Err(NoDesign::OutOfRange {
            field: "initial_speed".to_owned(),
            value: Shown(initial_speed).to_string(),
            reason: "the initial-speed bound v₀ (m/s) must be finite, zero (at rest) or \
                     positive"
                .to_owned(),
        })
    }
}

/// What a failed search adds for a moving start (empty at v₀ = 0).
pub(super) fn moving_note(bound: Bound, initial_speed: Real) -> String {
    if initial_speed == 0.0 {
        return String::new();
    }
    let prop3 = if bound == Bound::Peak {
        ""
    } else {
        "; Prop. 3 needs v₀ ≤ v̄ of its optimal gains (the peak certificate's gains are \
         designed for v₀: `tether design inverse --bound peak`)"
    };
    format!(
        " for starts ‖q̇(0)‖ ≤ v₀ = {} m/s{prop3}",
        Shown(initial_speed)
    )
}

/// The largest planner speed ρ for which the optimal design of `class` (its own ρ
/// is ignored) certifies the sensing radius R (`R > r + 4ε*`, or `r + 5ε*` sensed)
/// for vehicles whose initial speed ‖q̇(0)‖ is at most `initial_speed` = v₀ (m/s):
/// every value is designed by [`bounded_design`] at v₀ (under
/// [`Bound::Peak`], the peak-optimal gains for v₀). At v₀ = 0 this is the search
/// from rest (`max_planner_speed_from_rest`), bit for bit; above, the bracketed
/// search of this module's docs. The value returned is certified with its design, and the bracket's far end
/// was evaluated at v₀ and does not fit.
///
/// [`NoDesign::Infeasible`] where no value from the floor of the search (2⁻⁶⁰ times
/// the limit from rest) up fits: ε_pp* keeps a positive limit as ρ → 0 (the start's
/// own transient), and Prop. 3 needs `v₀ ≤ v̄ ∝ v^d + ρ`. Errors otherwise as the
/// search from rest's, plus [`NoDesign::OutOfRange`] naming `initial_speed`
/// where v₀ is negative or not finite.
pub fn max_planner_speed(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Result<InverseResult, NoDesign> {
    check_initial_speed(initial_speed)?;
    let from_rest =
        max_planner_speed_from_rest(class, safety_radius, sensing_radius, variant, opts)?;
    if initial_speed == 0.0 {
        return Ok(from_rest);
    }
    let radii = Radii {
        safety: safety_radius,
        sensing: sensing_radius,
        variant,
    };
    let at = |rho: Real| {
        let c = class
            .with_planner_speed(rho)
            .map_err(|e| NoDesign::SolverFailure {
                reason: format!("the search left the valid planner speeds: {e}"),
            })?;
        probe(&radii, opts.bound, bounded_design(&c, opts, initial_speed))
    };
    let (from, upper) = from_rest.limit_bracket;
    let top = upper.is_finite().then_some(upper);
    let mut best: Option<InverseResult> = None;
    let mut floor = Real::INFINITY;
    for &part in Part::of(opts.bound) {
        let found = match search_part(&at, part, top, from)? {
            Ok(found) => found,
            Err(least) => {
                floor = floor.min(least);
                continue;
            }
        };
        best = Some(match best {
            None => found,
            Some(b) => {
                let (hi, lo) = if found.value > b.value {
                    (found, b)
                } else {
                    (b, found)
                };
                // The union's end lies in [hi.value, the larger far end above it].
                let far = if lo.limit_bracket.1 > hi.value {
                    hi.limit_bracket.1.max(lo.limit_bracket.1)
                } else {
                    hi.limit_bracket.1
                };
                InverseResult {
                    limit_bracket: (hi.value, far),
                    ..hi
                }
            }
        });
    }
    let Some(best) = best else {
        let p = class.params();
        let limit = (point(initial_speed).sqr()
            / (point(2.0) * (point(p.accel_bound) - point(p.disturbance_bound))))
        .inf();
        return Err(NoDesign::Infeasible {
            reason: format!(
                "no planner speed ρ certifies R = {} m{}: every bound grows with ρ, and \
                 none fits from {} m/s up (from rest, ρ up to {} m/s fits); as ρ → 0 \
                 the peak certificate keeps the start's own transient, and no tracker keeps \
                 ‖q − p‖ below v₀²/(2(μ−Δ)) = {} m: raise R or μ, or lower v₀",
                Shown(sensing_radius),
                moving_note(opts.bound, initial_speed),
                directed(floor, 3, Rounding::Up),
                Shown(from_rest.value),
                directed(limit, 4, Rounding::Down),
            ),
        });
    };
    // Both ends checked: the far end, evaluated once more, does not fit.
    let far = best.limit_bracket.1;
    if far.is_finite() && at(far)?.fit.is_some() {
        return Err(NoDesign::SolverFailure {
            reason: format!(
                "the bracket's far end ρ = {} m/s fits R at v₀ = {} m/s",
                Shown(far),
                Shown(initial_speed)
            ),
        });
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
        VehicleClass::for_test(mu, delta, vd, rho)
    }

    fn with(bound: Bound) -> DesignOptions {
        DesignOptions {
            bound,
            ..DesignOptions::default()
        }
    }

    const BOUNDS: [Bound; 3] = [Bound::Prop3, Bound::Peak, Bound::Best];

    #[test]
    fn the_searches_from_rest_are_unchanged_bit_for_bit() {
        // The bits of the searches before v₀ entered them (commit 2df5823), for
        // [ρ, its bracket, ε] (communicated) and [μ, its bracket, ε] (sensed); `None`
        // where the search ends without a design. Pinned from Tether's own output,
        // again when the radii rule gained the least band (issue 23): they guard
        // that the searches from rest and at v₀ = 0 stay the same, not their values
        // (which the scaling-law tests check). `best` takes the better certified of
        // the two designs (issue 24), which for both cases is the peak
        // certificate's: its searches are the peak bound's.
        type Bits = Option<[u64; 8]>;
        let peak_bits = |b: &[(Bound, [Bits; 2])]| b[1].1;
        let mut golden: Vec<(Bound, [Bits; 2])> = vec![
            (
                Bound::Prop3,
                [
                    Some([
                        0x3fd3277e3158e0b2,
                        0x3fd3277e3158e0b2,
                        0x3fd3277e31a57ea6,
                        0x3fc66133d8ffcdbb,
                        0x4045cea8e8189bb4,
                        0x4045cea8e7c1610b,
                        0x4045cea8e8189bb4,
                        0x3fc1e6ea2977e7ac,
                    ]),
                    None,
                ],
            ),
            (
                Bound::Peak,
                [
                    Some([
                        0x3fe4d70b2b97afed,
                        0x3fe4d70b2b97afed,
                        0x3fe4d70b2beb0c14,
                        0x3fc66133d8ffcdc0,
                        0x40226c0703dcebdb,
                        0x40226c0703933bba,
                        0x40226c0703dcebdb,
                        0x3fc1e6ea2977e7aa,
                    ]),
                    Some([
                        0x3fc09e4d9c9a45ba,
                        0x3fc09e4d9c9a45ba,
                        0x3fc09e4d9cdcbeec,
                        0x3fb32c00e61cc360,
                        0x4047c635c3b315a7,
                        0x4047c635c36665b8,
                        0x4047c635c3b315a7,
                        0x3faeac0a08a10dfc,
                    ]),
                ],
            ),
        ];
        golden.push((Bound::Best, peak_bits(&golden)));
        let cases = [
            (class(12.5, 0.0, 0.0, 0.5), 0.3, 1.0),
            (class(12.5, 1.0, 0.2, 0.5), 0.3, 0.6),
        ];
        for (bound, want) in golden {
            let opts = with(bound);
            for ((c, r, big_r), want) in cases.iter().zip(want) {
                let rho = |v0| max_planner_speed(c, *r, *big_r, Variant::Communicated, &opts, v0);
                let mu = |v0| min_accel_bound(c, *r, *big_r, Variant::Sensed, &opts, v0);
                let bits = |a: &InverseResult, b: &InverseResult| {
                    [
                        a.value,
                        a.limit_bracket.0,
                        a.limit_bracket.1,
                        a.design.tracking_bound.epsilon,
                        b.value,
                        b.limit_bracket.0,
                        b.limit_bracket.1,
                        b.design.tracking_bound.epsilon,
                    ]
                    .map(Real::to_bits)
                };
                let got = match (rho(0.0), mu(0.0)) {
                    (Ok(a), Ok(b)) => Some(bits(&a, &b)),
                    _ => None,
                };
                assert_eq!(got, want, "{bound:?}");
                // The functions from rest are the same searches.
                let old = match (
                    max_planner_speed(c, *r, *big_r, Variant::Communicated, &opts, 0.0),
                    min_accel_bound(c, *r, *big_r, Variant::Sensed, &opts, 0.0),
                ) {
                    (Ok(a), Ok(b)) => Some(bits(&a, &b)),
                    _ => None,
                };
                assert_eq!(old, want, "{bound:?}");
            }
        }
    }

    /// Whether the forward design of `c` under `opts`, for starts ‖q̇(0)‖ ≤ v₀,
    /// certifies R (`r + 4ε < R`, rounded outward), independently of the search.
    fn forward_fits(
        c: &VehicleClass,
        opts: &DesignOptions,
        v0: Real,
        r: Real,
        big_r: Real,
    ) -> bool {
        match bounded_design(c, opts, v0) {
            Ok(d) => super::super::tests::least(r, d.tracking_bound.epsilon) < big_r,
            Err(NoDesign::OutOfRange { field, .. }) if field == "initial_speed" => false,
            Err(NoDesign::Infeasible { .. }) => false,
            Err(no) => panic!("{no:?}"),
        }
    }

    #[test]
    fn the_planner_speed_for_a_moving_start_certifies_r_and_a_faster_one_does_not() {
        // The paper's 2 kg rotorcraft (μ = 12.5 m/s²), r = 0.3 m, R = 1 m, and a
        // disturbed class with a desired speed.
        let v = Variant::Communicated;
        for (c, r, big_r) in [
            (class(12.5, 0.0, 0.0, 0.5), 0.3, 1.0),
            (class(12.5, 1.0, 0.2, 0.5), 0.3, 1.0),
        ] {
            for bound in BOUNDS {
                let opts = with(bound);
                let rest = max_planner_speed(&c, r, big_r, v, &opts, 0.0).unwrap();
                for v0 in [0.1, 0.3] {
                    let found = max_planner_speed(&c, r, big_r, v, &opts, v0)
                        .unwrap_or_else(|no| panic!("{bound:?} v₀ = {v0}: {no:?}"));
                    let rho = found.value;
                    let at = c.with_planner_speed(rho).unwrap();
                    assert!(forward_fits(&at, &opts, v0, r, big_r), "{bound:?} {v0}");
                    // The design returned is the forward design there, for v₀.
                    assert_eq!(
                        found.design,
                        bounded_design(&at, &opts, v0).unwrap(),
                        "{bound:?} {v0}"
                    );
                    if let Some(p) = &found.design.peak {
                        assert_eq!(p.initial_speed, v0);
                    }
                    let faster = c.with_planner_speed(rho * (1.0 + 1e-6)).unwrap();
                    assert!(
                        !forward_fits(&faster, &opts, v0, r, big_r),
                        "{bound:?} {v0}"
                    );
                    let (lo, hi) = found.limit_bracket;
                    assert!(lo == rho && hi > lo && hi - lo <= 1e-8 * hi, "{lo} {hi}");
                    let far = c.with_planner_speed(hi).unwrap();
                    assert!(!forward_fits(&far, &opts, v0, r, big_r));
                    assert!(rho <= rest.value, "{bound:?} {v0}: {rho} {}", rest.value);
                }
            }
        }
    }

    #[test]
    fn a_faster_start_never_allows_a_faster_planner_nor_a_smaller_acceleration() {
        let v = Variant::Communicated;
        let (r, big_r) = (0.3, 1.0);
        let c = class(12.5, 0.5, 0.1, 0.5);
        for bound in BOUNDS {
            let opts = with(bound);
            // The limits move monotonically; the values found, within their brackets:
            // a value is at most its limit, which is at most the previous limit, which
            // is at most the previous bracket's far end (for μ, mirrored).
            let (mut last_rho, mut last_mu) = (Real::INFINITY, 0.0);
            for v0 in [0.0, 0.05, 0.1, 0.2, 0.4, 0.8] {
                match max_planner_speed(&c, r, big_r, v, &opts, v0) {
                    Ok(found) => {
                        assert!(found.value <= last_rho, "{bound:?} {v0}: {}", found.value);
                        last_rho = found.limit_bracket.1;
                    }
                    // Once nothing fits, nothing fits from a faster start.
                    Err(NoDesign::Infeasible { .. }) => last_rho = 0.0,
                    Err(no) => panic!("{bound:?} {v0}: {no:?}"),
                }
                match min_accel_bound(&c, r, big_r, v, &opts, v0) {
                    Ok(found) => {
                        assert!(found.value >= last_mu, "{bound:?} {v0}: {}", found.value);
                        last_mu = found.limit_bracket.0;
                        let at = c.with_accel_bound(found.value).unwrap();
                        assert!(forward_fits(&at, &opts, v0, r, big_r));
                        let (lo, _) = found.limit_bracket;
                        let below = c.with_accel_bound(lo).unwrap();
                        assert!(!forward_fits(&below, &opts, v0, r, big_r), "{bound:?} {v0}");
                    }
                    Err(NoDesign::Infeasible { .. }) => last_mu = Real::INFINITY,
                    Err(no) => panic!("{bound:?} {v0}: {no:?}"),
                }
            }
            // The peak certificate designs for v₀: it has an answer at every start here.
            if bound == Bound::Peak {
                assert!(last_rho > 0.0 && last_mu.is_finite());
            }
        }
    }

    #[test]
    fn a_start_too_fast_for_any_planner_is_a_proof_and_a_bad_start_an_error() {
        let v = Variant::Communicated;
        let c = class(12.5, 0.0, 0.0, 0.5);
        // v₀ = 5 m/s: no tracker keeps ‖q − p‖ below v₀²/(2μ) = 1 m, and R − r = 0.7 m.
        let no = max_planner_speed(&c, 0.3, 1.0, v, &with(Bound::Peak), 5.0).unwrap_err();
        assert!(matches!(no, NoDesign::Infeasible { .. }), "{no:?}");
        assert!(no.reason().contains("v₀ = 5 m/s"), "{}", no.reason());
        // Prop. 3 (with Δ = 0, v̄ ∝ ω): v₀ above v̄ of its gains at the limit from rest.
        let no = max_planner_speed(&c, 0.3, 1.0, v, &with(Bound::Prop3), 5.0).unwrap_err();
        assert!(matches!(no, NoDesign::Infeasible { .. }), "{no:?}");
        assert!(no.reason().contains("v₀ ≤ v̄"), "{}", no.reason());
        for bad in [-0.1, Real::NAN, Real::INFINITY] {
            for bound in BOUNDS {
                for found in [
                    max_planner_speed(&c, 0.3, 1.0, v, &with(bound), bad),
                    min_accel_bound(&c, 0.3, 1.0, v, &with(bound), bad),
                ] {
                    match found {
                        Err(NoDesign::OutOfRange { field, .. }) => {
                            assert_eq!(field, "initial_speed")
                        }
                        other => panic!("{bad}: {other:?}"),
                    }
                }
            }
        }
    }
}
