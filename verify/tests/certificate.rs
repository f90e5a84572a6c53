//! End-to-end certificates of the shipped examples.

use std::path::Path;

use tether_design::Team;
use tether_verify::certificate::{Request, certify};
use tether_verify::class::Settings;

fn request() -> Request {
    Request::new(Settings::default())
}

fn example(name: &str) -> Team {
    Team::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../examples")
            .join(name),
    )
    .unwrap()
}

#[test]
fn the_two_rotorcraft_are_certified_in_full() {
    let cert = certify(&example("two-rotorcraft.toml"), &request());
    for (class, o) in cert.obligations() {
        println!("{class:?} {} {:?} {:?}", o.name, o.value, o.status);
    }
    println!("{:?}", cert.classes[0].optimality);
    assert!(cert.certified);
}
