//! Benchmarks of the simulation: one control period of the two-layer controller on
//! N agents on the antipodal circle (2-D), and the neighbour search alone.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use tether_sim::neighbours::NeighbourGrid;
use tether_sim::{BuiltScenario, Scenario, Vector};

fn antipodal(n: usize) -> BuiltScenario {
    let radius = 2.0 * n as f64 / std::f64::consts::TAU;
    let text = format!(
        "duration = 1000.0\n[radii]\nsafety = 0.2\nsensing = \"certified\"\n\
         [[class]]\nname = \"q\"\naccel_bound = 25.0\ndisturbance_bound = 1.0\nplanner_speed = 0.5\n\
         [generator]\nkind = \"antipodal-circle\"\ncount = {n}\nradius = {radius}\n"
    );
    Scenario::from_toml_str(&text, Path::new("<bench>"))
        .and_then(|s| s.build())
        .expect("the benchmark scenario builds")
        .simulation
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    for n in [1_000, 10_000] {
        let BuiltScenario::Two(mut sim) = antipodal(n) else {
            unreachable!("2-D")
        };
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| black_box(sim.step()).expect("no violation"))
        });
    }
    group.finish();
    let points: Vec<Vector<2>> = (0..10_000)
        .map(|k| {
            let t = k as f64 * 0.618_034;
            Vector::<2>::new(100.0 * t.fract(), (k as f64 * 0.01).floor())
        })
        .collect();
    let mut grid = NeighbourGrid::new();
    let mut out = Vec::new();
    c.bench_function("neighbours/10000", |b| {
        b.iter(|| grid.pairs_within(black_box(&points), 1.5, &mut out))
    });
}

criterion_group!(sim, benches);
criterion_main!(sim);
