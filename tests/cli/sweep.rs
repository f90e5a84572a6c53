//! `tether sweep rmin`: the simulated R_min of Fig. 5.

use predicates::prelude::*;
use serde_json::Value;

use crate::common::*;

#[test]
fn sweep_rmin_reports_json_and_rejects_bad_ranges() {
    let out = tether()
        .args([
            "sweep",
            "rmin",
            "--points",
            "2",
            "--duration",
            "12",
            "--controllers",
            "two-layer",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for p in points {
        let r_min = p["r_min"].as_f64().unwrap();
        assert!(r_min > 0.3 && r_min < p["prop3_line"].as_f64().unwrap());
    }
    let svg = std::env::temp_dir().join(format!("tether-fig5-{}.svg", std::process::id()));
    tether()
        .args([
            "sweep",
            "rmin",
            "--points",
            "2",
            "--duration",
            "12",
            "--controllers",
            "two-layer",
            "--svg",
        ])
        .arg(&svg)
        .assert()
        .code(0);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("Prop. 3") && text.contains("two-layer"));
    tether()
        .args(["sweep", "rmin", "--mass-range", "0", "5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--mass-range"));
    tether()
        .args(["sweep", "rmin", "--epsilon-value", "-1"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--epsilon-value"));
}
