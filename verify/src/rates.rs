//! The certified ε against the control rate: for one class, at each rate, the
//! least ε each certificate proves for the loop that runs (the tracker computed
//! every h = 1/F s and held), from continuous time down to the rate where no
//! certificate holds.
//!
//! Three columns per rate:
//! - Prop. 3 with the hold's excess δ_h counted as disturbance, at the gains the
//!   design crate optimises for it (`optimise_sampled`);
//! - the held loop's peak certificate
//!   ([`analyse_held_peak`]) at the peak-optimal
//!   continuous gains (`optimise_peak`);
//! - the same certificate at Prop. 3's continuous optimal gains.

use serde::Serialize;
use tether_design::{
    DesignOptions, VehicleClass, analyse_held_peak, control_period, optimise, optimise_peak,
    optimise_sampled, saturation_levels,
};

/// One rate of the curve; every ε is an upper bound, m, present only where its
/// certificate holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RatePoint {
    /// F, Hz (`None`: continuous-time control).
    pub rate: Option<f64>,
    /// h = 1/F rounded up, s.
    pub period: Option<f64>,
    /// Prop. 3 with δ_h, at the gains designed for the hold.
    pub prop3_held: Option<f64>,
    /// The held loop's peak certificate at the peak-optimal continuous gains.
    pub peak_held: Option<f64>,
    /// The held loop's peak certificate at Prop. 3's continuous optimal gains.
    pub peak_held_prop3_gains: Option<f64>,
}

impl RatePoint {
    /// The least certified ε at this rate.
    pub fn best(&self) -> Option<f64> {
        [self.prop3_held, self.peak_held, self.peak_held_prop3_gains]
            .into_iter()
            .flatten()
            .reduce(f64::min)
    }
}

/// The held loop's certified ε at gains (α, β) and period h, from rest, with the
/// levels built for the class's Δ.
fn held(class: &VehicleClass, alpha: f64, beta: f64, h: f64) -> Option<f64> {
    let p = class.params();
    let levels = saturation_levels(p.accel_bound, p.disturbance_bound, alpha, beta);
    let held = analyse_held_peak(class, &levels, (alpha, beta), h, 0.0);
    held.epsilon.filter(|_| held.verdict.is_certified())
}

/// The curve at `rates` (Hz), after a continuous-time row.
pub fn rate_curve(class: &VehicleClass, rates: &[f64]) -> Vec<RatePoint> {
    let opts = DesignOptions::default();
    let peak_gains = optimise_peak(class, &opts, 0.0)
        .ok()
        .map(|d| (d.analysis.alpha, d.analysis.beta, d.analysis.epsilon_pp));
    let prop3 = optimise(class, &opts).ok().map(|d| d.analysis);
    let mut out = vec![RatePoint {
        rate: None,
        period: None,
        prop3_held: prop3
            .as_ref()
            .filter(|a| a.verdict.is_certified())
            .map(|a| a.epsilon),
        peak_held: peak_gains.map(|g| g.2),
        peak_held_prop3_gains: prop3.as_ref().and_then(|a| {
            tether_design::analyse_peak(class, a.gains.alpha, a.gains.beta, 0.0)
                .ok()
                .filter(|p| p.verdict.is_certified())
                .map(|p| p.epsilon_pp)
        }),
    }];
    for &rate in rates {
        let h = control_period(rate);
        out.push(RatePoint {
            rate: Some(rate),
            period: Some(h),
            prop3_held: optimise_sampled(class, &opts, h)
                .ok()
                .filter(|s| s.design.analysis.verdict.is_certified())
                .map(|s| s.design.analysis.epsilon),
            peak_held: peak_gains.and_then(|(a, b, _)| held(class, a, b, h)),
            peak_held_prop3_gains: prop3
                .as_ref()
                .and_then(|a| held(class, a.gains.alpha, a.gains.beta, h)),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_design::ClassParams;

    #[test]
    fn the_curve_tends_to_continuous_time_and_ends_where_nothing_holds() {
        let class = VehicleClass::new(
            ClassParams {
                accel_bound: 12.5,
                disturbance_bound: 0.0,
                desired_speed_bound: 0.0,
                planner_speed: 0.5,
                sigma: 1.0,
                gamma: 0.05,
            },
            "",
        )
        .unwrap();
        let curve = rate_curve(&class, &[2_000.0, 100.0, 10.0, 1.0]);
        let continuous = curve[0];
        let fast = curve[1];
        // At 2 kHz the held peak certificates are within 0.1 % of their continuous
        // values; Prop. 3's δ_h rule costs more (a few %: it is conservative).
        for (held, cont, within) in [
            (fast.peak_held, continuous.peak_held, 1e-3),
            (
                fast.peak_held_prop3_gains,
                continuous.peak_held_prop3_gains,
                1e-3,
            ),
            (fast.prop3_held, continuous.prop3_held, 5e-2),
        ] {
            let (h, c) = (held.unwrap(), cont.unwrap());
            assert!(
                h >= c * (1.0 - 1e-6) && h <= c * (1.0 + within),
                "{h} vs {c}"
            );
        }
        // At 10 Hz only the held peak certificate still holds, at Prop. 3's
        // milder gains (Prop. 3's δ_h rule gives up below about 30 Hz for this
        // class, and the aggressive peak-optimal gains do not survive a 0.1 s
        // hold); at 1 Hz nothing holds.
        assert!(curve[3].prop3_held.is_none() && curve[3].peak_held_prop3_gains.is_some());
        assert_eq!(curve[4].best(), None, "{:?}", curve[4]);
    }
}
