//! Benchmarks of the simulation step.
#![allow(missing_docs)]
fn main() {}
