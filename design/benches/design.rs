//! Benchmarks of the design kernels: one Prop. 3 analysis, one peak-certificate
//! analysis, one optimal design (about 30 closed-form fixed-λ optima and one
//! geometric program), one peak-optimal design (about 110 closed-form
//! evaluations), a 1,000-point sweep with Δ > 0 (a design per point) and the
//! paper's 1,000-mass sweep with Δ = 0 (one design, scaled and checked at each
//! point).

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tether_design::{
    ClassParams, DesignOptions, Gains, KktBackend, SweepAxis, Variant, VehicleClass, analyse,
    analyse_peak, optimise, optimise_peak, sweep,
};

fn class() -> VehicleClass {
    VehicleClass::new(
        ClassParams {
            accel_bound: 12.5,
            disturbance_bound: 0.5,
            desired_speed_bound: 0.0,
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
        },
        "",
    )
    .expect("valid class")
}

fn benches(c: &mut Criterion) {
    let class = class();
    let gains = Gains::new(8.0, 12.0, 3.1).expect("valid gains");
    c.bench_function("analyse", |b| b.iter(|| analyse(black_box(&class), gains)));
    // Complex roots (the costlier closed form: atan and three exponentials).
    c.bench_function("analyse_peak", |b| {
        b.iter(|| analyse_peak(black_box(&class), black_box(8.0), black_box(40.0), 0.0))
    });
    for (name, backend) in [
        ("optimise/faer", KktBackend::Faer),
        ("optimise/qdldl", KktBackend::Qdldl),
    ] {
        let opts = DesignOptions {
            backend,
            ..DesignOptions::default()
        };
        c.bench_function(name, |b| b.iter(|| optimise(black_box(&class), &opts)));
    }
    let opts = DesignOptions::default();
    c.bench_function("optimise_peak", |b| {
        b.iter(|| optimise_peak(black_box(&class), &opts, 0.0))
    });
    // 1,000 values of μ from 3 to 102 m/s² with Δ = 0.5 m/s²: Δ/μ changes along
    // the axis, so no scaling shortcut, and every point is designed.
    let axis = SweepAxis::AccelBound(tether_design::spaced(
        3.0,
        102.0,
        1000,
        tether_design::Spacing::Even,
    ));
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("1000 designs, Δ > 0", |b| {
        b.iter(|| {
            sweep(
                black_box(&class),
                &axis,
                Some(0.3),
                Variant::Communicated,
                &opts,
                0.0,
            )
        })
    });
    // The paper's Fig. 5 axis, 1,000 masses from 0.5 to 5 kg, μ = 25 N/m, Δ = 0.
    let paper = VehicleClass::new(
        ClassParams {
            disturbance_bound: 0.0,
            ..*class.params()
        },
        "",
    )
    .expect("valid class");
    let masses = SweepAxis::Mass {
        thrust: 25.0,
        masses: tether_design::spaced(0.5, 5.0, 1000, tether_design::Spacing::Even),
    };
    group.bench_function("1000 masses, Δ = 0", |b| {
        b.iter(|| {
            sweep(
                black_box(&paper),
                &masses,
                Some(0.3),
                Variant::Communicated,
                &opts,
                0.0,
            )
        })
    });
    group.finish();
}

criterion_group!(design, benches);
criterion_main!(design);
