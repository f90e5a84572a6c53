//! Benchmarks of the obligations: the class obligations (input bound, Prop. 1,
//! Prop. 3) and the team's, the planner's over a pair box, and a robust
//! certificate over a ±5 % box in μ, Δ, v^d and ρ.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use inari::Interval;
use tether_design::{ClassParams, DesignOptions, Variant, VehicleClass, optimise};
use tether_verify::class::{ClassBox, Controller, Settings, class_obligations};
use tether_verify::model::Model;
use tether_verify::planner::{PlannerBox, planner_obligations};
use tether_verify::team::{TeamBox, team_obligations};

fn params() -> ClassParams {
    ClassParams {
        accel_bound: 12.5,
        disturbance_bound: 1.0,
        desired_speed_bound: 0.2,
        planner_speed: 0.5,
        sigma: 1.0,
        gamma: 0.05,
    }
}

fn widen(x: f64, fraction: f64) -> Interval {
    Interval::try_from((x * (1.0 - fraction), x * (1.0 + fraction))).unwrap()
}

fn bench(c: &mut Criterion) {
    let p = params();
    let class = VehicleClass::new(p, "").unwrap();
    let gains = optimise(&class, &DesignOptions::default())
        .unwrap()
        .analysis
        .gains;
    let settings = Settings::default();
    let b = ClassBox::at(&p);
    let controller = Controller::for_class(&b, gains, None, &settings.model);
    let team = TeamBox {
        safety_radius: 0.3,
        sensing_radius: 8.5,
        variant: Variant::Communicated,
        epsilon: 1.9,
        design_epsilon: 1.9,
    };
    c.bench_function("class and team obligations (1-3, 5)", |bench| {
        bench.iter(|| {
            let mut o = class_obligations(&b, &controller, &settings);
            o.extend(team_obligations(&team, &Model::tether()));
            o
        })
    });
    let planner = PlannerBox {
        virtual_safety: 4.1,
        virtual_sensing: 4.7,
        planner_speed: b.planner_speed,
        sigma: 1.0,
        gamma: 0.05,
        dimension: 2,
        goal_offset: 4.7,
    };
    c.bench_function("planner obligations over a pair box (4)", |bench| {
        bench.iter(|| planner_obligations(&planner, &Model::tether(), settings.budget))
    });
    // ±5 % in all four parameters, the controller built for the worst case.
    let robust = ClassBox {
        accel_bound: widen(p.accel_bound, 0.05),
        disturbance_bound: widen(p.disturbance_bound, 0.05),
        desired_speed_bound: widen(p.desired_speed_bound, 0.05),
        planner_speed: widen(p.planner_speed, 0.05),
        sigma: p.sigma,
        gamma: p.gamma,
    };
    let worst = VehicleClass::new(
        ClassParams {
            accel_bound: robust.accel_bound.inf(),
            disturbance_bound: robust.disturbance_bound.sup(),
            desired_speed_bound: robust.desired_speed_bound.sup(),
            planner_speed: robust.planner_speed.sup(),
            ..p
        },
        "",
    )
    .unwrap();
    let worst_gains = optimise(&worst, &DesignOptions::default())
        .unwrap()
        .analysis
        .gains;
    let robust_controller = Controller::for_class(&robust, worst_gains, None, &settings.model);
    c.bench_function("robust class obligations over a ±5 % box", |bench| {
        bench.iter(|| class_obligations(&robust, &robust_controller, &settings))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
