//! Regression tests of the hostile-user audit (issue 10): each is named after what
//! broke, and runs the `tether` binary as a user would.

use predicates::prelude::*;
use serde_json::Value;

use crate::common::*;

fn stdout_json(args: &[&str]) -> (i32, Value) {
    let out = tether().args(args).arg("--json").output().unwrap();
    let value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)));
    (out.status.code().unwrap(), value)
}

/// A shipped scenario with `from` replaced by `to` (which must occur), in `dir`.
fn edited(dir: &std::path::Path, name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(format!("scenarios/{name}")).expect("shipped");
    assert!(text.contains(from), "{from} not in {name}");
    let path = dir.join(name);
    std::fs::write(&path, text.replace(from, to)).expect("write");
    path
}

/// The paper's swap with its radii given in metres, so that it runs at any control
/// rate (a rate with no certified design has no certified ε for the radii rule):
/// the radii `"certified"` gives for continuous control (Prop. 3's optimal ε, and
/// R = r + 4ε + 2⁻¹⁰ r_p + 0.02 m), which the sim's continuous design runs with
/// where no held design exists.
fn swap_with_given_radii(dir: &std::path::Path) -> std::path::PathBuf {
    let class = tether_design::VehicleClass::new(
        tether_design::ClassParams {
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
    let request = tether_design::ClassRequest::optimal(class, tether_design::Bound::Prop3);
    let eps = tether_design::decide_class(&request, &tether_design::DesignOptions::default())
        .epsilon()
        .expect("certified in continuous time");
    let big_r =
        tether_design::GuaranteeRadii::new(0.3, None, tether_design::Variant::Communicated, eps)
            .least_sensing_plus(0.02);
    edited(
        dir,
        "paper-swap-certified.toml",
        "sensing = \"certified\"\nepsilon = \"certified\"\nsensing_margin = 0.02",
        &format!("sensing = {big_r:?}\nepsilon = {eps:?}"),
    )
}

#[test]
fn a_collision_at_a_slow_control_rate_is_reported_not_missed() {
    // It said "none within range" and `"safe": true`.
    let dir = tempfile::tempdir().expect("tmp");
    let swap = swap_with_given_radii(dir.path());
    for rate in ["0.5", "0.1", "1"] {
        let (code, v) = stdout_json(&["sim", arg(&swap), "--control-rate", rate]);
        assert_eq!(code, 1, "{rate} Hz");
        assert_eq!(v["report"]["safe"], false, "{rate} Hz");
        let least = v["report"]["min_vehicle_distance"]["distance"]
            .as_f64()
            .unwrap();
        assert!(least < 0.3, "{rate} Hz: {least}");
    }
}

#[test]
fn a_guarantee_is_not_claimed_for_a_sampled_loop_it_does_not_cover() {
    let dir = tempfile::tempdir().expect("tmp");
    let swap = swap_with_given_radii(dir.path());
    let (_, v) = stdout_json(&["sim", arg(&swap), "--control-rate", "2"]);
    assert_eq!(v["hypotheses"]["guaranteed"], false);
    tether()
        .args(["sim", "scenarios/paper-swap-certified.toml"])
        .assert()
        .code(0)
        .stdout(predicate::str::contains(
            "assuming continuous-time control, or a zero-order hold",
        ))
        .stdout(predicate::str::contains("(checked)"));
}

#[test]
fn a_campaign_over_control_rates_counts_its_collisions_outside_the_guarantee() {
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = swap_with_given_radii(dir.path());
    let campaign = dir.path().join("rates.toml");
    std::fs::write(
        &campaign,
        format!(
            "scenario = {:?}\nseed = 1\nreplicates = 1\n[[vary]]\nfield = \"control_rate\"\n\
             values = [1000.0, 2.0, 0.5]\n[[vary]]\nfield = \"duration\"\nvalues = [20.0]\n",
            scenario.display().to_string()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let (code, v) = stdout_json(&["campaign", arg(&campaign), "--out", arg(&out)]);
    assert_eq!(code, 1);
    let (collisions, outside) = (
        v["collisions"].as_u64().unwrap(),
        v["unguaranteed"].as_u64().unwrap(),
    );
    assert!(collisions >= 1, "{v}");
    assert!(
        outside >= collisions,
        "{outside} outside the guarantee, {collisions} collisions"
    );
    tether()
        .args(["campaign", "show", arg(&campaign), "--out", arg(&out)])
        .assert()
        .stdout(predicate::str::contains(
            "the guarantee assumes cooperative vehicles",
        ));
}

#[test]
fn an_overcrowded_start_of_a_million_vehicles_is_refused_without_listing_its_pairs() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = edited(
        dir.path(),
        "antipodal-circle-2d.toml",
        "count = 12",
        "count = 1000000",
    );
    tether()
        .args(["sim", arg(&path)])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("start").and(predicate::str::contains("apart")));
}

#[test]
fn an_endless_input_file_is_refused_at_the_size_limit() {
    for args in [
        vec!["sim", "/dev/zero"],
        vec!["design", "--config", "/dev/zero"],
    ] {
        tether()
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains("64 MiB"));
    }
}

#[test]
fn sweep_rmin_with_the_certified_epsilon_of_uncertified_gains_is_bad_input() {
    tether()
        .args([
            "sweep",
            "rmin",
            "--points",
            "2",
            "--controllers",
            "two-layer",
            "--epsilon",
            "certified",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("radii.epsilon"));
}

#[test]
fn sim_run_without_a_campaign_is_refused_not_ignored() {
    tether()
        .args(["sim", "scenarios/paper-swap-certified.toml", "--run", "3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--from-campaign"));
}

#[test]
fn an_empty_shard_says_so_instead_of_passing() {
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = std::fs::canonicalize("scenarios/paper-swap-certified.toml").expect("shipped");
    let campaign = dir.path().join("small.toml");
    std::fs::write(
        &campaign,
        format!(
            "scenario = {:?}\nreplicates = 2\n",
            scenario.display().to_string()
        ),
    )
    .unwrap();
    tether()
        .args([
            "campaign",
            arg(&campaign),
            "--out",
            arg(&dir.path().join("o")),
            "--shard",
            "50/100",
        ])
        .assert()
        .stdout(predicate::str::contains("EMPTY SHARD"))
        .stdout(predicate::str::contains("PASSED").not());
}

#[test]
fn an_out_that_is_a_file_a_dangling_link_the_root_or_the_campaigns_folder_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = std::fs::canonicalize("scenarios/paper-swap-certified.toml").expect("shipped");
    let campaign = dir.path().join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "scenario = {:?}\nreplicates = 1\n",
            scenario.display().to_string()
        ),
    )
    .unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let dangling = dir.path().join("dangling");
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &dangling).unwrap();
    for (out, says) in [
        (file.as_path(), "is not a directory (a file)"),
        (dangling.as_path(), "is not a directory (a link"),
        (std::path::Path::new("/"), "the file system's root"),
        (dir.path(), "the folder of the campaign file itself"),
    ] {
        let done = tether()
            .args(["campaign", arg(&campaign), "--out", arg(out)])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(2), "{out:?}: {err}");
        assert!(err.contains(says), "{out:?}: {err}");
        assert!(!err.contains("os error 17"), "{err}");
    }
    assert!(!dir.path().join("parts").exists() && !dir.path().join(".lock").exists());
}

#[test]
fn a_name_with_a_terminal_escape_is_refused_and_shown_escaped() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = edited(
        dir.path(),
        "paper-swap-certified.toml",
        "name = \"rotorcraft-2kg\"",
        "name = \"a\\u001b[31mRED\"",
    );
    let out = tether().args(["sim", arg(&path)]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains('\u{1b}'),
        "the escape reached the terminal: {err:?}"
    );
    assert!(
        err.contains("class[0].name") && err.contains("\\u{1b}"),
        "{err}"
    );
    let team = dir.path().join("team.toml");
    let text = std::fs::read_to_string("examples/two-rotorcraft.toml").unwrap();
    std::fs::write(
        &team,
        text.replace("name = \"rotorcraft-2kg\"", "name = \"a\\u001b[31mRED\""),
    )
    .unwrap();
    let out = tether()
        .args(["design", "--config", arg(&team)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&out.stderr).contains('\u{1b}'));
}

#[test]
fn a_zero_side_of_the_random_pairs_box_names_generator_size() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = edited(
        dir.path(),
        "random-pairs-2d.toml",
        "size = [16.0, 16.0]",
        "size = [0.0, 16.0]",
    );
    tether()
        .args(["sim", arg(&path)])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("generator.size"))
        .stderr(predicate::str::contains("generator.count").not());
}

#[test]
fn a_controller_named_twice_runs_once() {
    let (code, v) = stdout_json(&[
        "sweep",
        "rmin",
        "--points",
        "2",
        "--controllers",
        "baseline,baseline",
        "--duration",
        "2",
    ]);
    assert!(matches!(code, 0 | 1));
    assert_eq!(v["points"].as_array().unwrap().len(), 2, "one point a mass");
    tether()
        .args(["sweep", "rmin", "--help"])
        .assert()
        .stdout(predicate::str::contains("[default: two-layer,baseline]"));
}

#[test]
fn violations_print_enough_digits_to_show_their_relation() {
    // "collision: vehicles 0 and 1 at 0.000000 m (≤ r)" for a distance of 1e-17 m.
    let dir = tempfile::tempdir().expect("tmp");
    let swap = swap_with_given_radii(dir.path());
    let args = ["sim", arg(&swap), "--control-rate", "1"];
    let (_, v) = stdout_json(&args);
    let least = v["report"]["min_vehicle_distance"]["distance"]
        .as_f64()
        .unwrap();
    assert!(least > 0.0 && least < 1e-6, "{least}");
    let out = tether().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("collision: vehicles 0 and 1"))
        .expect("a collision");
    let shown: f64 = line
        .split(" at ")
        .nth(1)
        .and_then(|s| {
            s.strip_suffix(" m (≤ r)")
                .or_else(|| s.split(" m (≤ r)").next())
        })
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no distance in {line}"));
    assert!(
        (shown - least).abs() <= 1e-5 * least,
        "{line} against {least}"
    );
}

#[test]
fn a_reader_that_closes_stdout_early_ends_tether_quietly() {
    use std::io::Read;
    // 340 kB of JSON: far more than a pipe holds, so the writes after the reader
    // leaves fail with a broken pipe (it panicked in `println!`).
    let bin = assert_cmd::cargo::cargo_bin("tether");
    let mut child = std::process::Command::new(bin)
        .args([
            "design",
            "sweep",
            "--accel-range",
            "1",
            "100",
            "--points",
            "1000",
        ])
        .args(["--planner-speed", "0.5", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let out = child.wait_with_output().expect("exits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.is_empty(), "{err}");
    assert_eq!(out.status.code(), Some(141));
}

#[test]
fn extreme_control_rates_print_in_exponent_form() {
    for rate in ["1e-300", "1e300"] {
        let out = tether()
            .args([
                "sim",
                "scenarios/paper-swap-certified.toml",
                "--control-rate",
                rate,
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("0000000000"), "{rate}: {err}");
    }
}

#[test]
fn a_path_with_a_terminal_escape_is_shown_escaped() {
    let out = tether()
        .args(["sim", "a\u{1b}[31mRED.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains('\u{1b}') && err.contains("\\u{1b}"),
        "{err:?}"
    );
}
