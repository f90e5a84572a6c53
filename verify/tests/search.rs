//! Property-test campaigns (`tether_verify::search`): a certified team survives,
//! planted bugs are found and shrunk, runs replay bit for bit on any thread count.

use std::path::{Path, PathBuf};

use tether_sim::Scenario;
use tether_verify::search::{
    CaseOutcome, Limits, Mutant, Property, SavedSearch, SearchOptions, Silent, Template,
    case_scenario, run_search,
};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(name)
}

fn template(name: &str, max_vehicles: Option<usize>) -> Template {
    let scenario = Scenario::load(&shipped(name)).expect("a shipped scenario");
    Template::new(&scenario, max_vehicles).expect("a template")
}

fn options(cases: u64, seed: u64, max_duration: f64) -> SearchOptions {
    SearchOptions {
        cases,
        seed,
        limits: Limits {
            max_duration,
            both_dimensions: true,
        },
        ..SearchOptions::default()
    }
}

/// The search on a pool of `threads` threads.
fn on_threads(threads: usize, t: &Template, opts: &SearchOptions) -> tether_verify::search::Search {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a pool")
        .install(|| run_search(t, opts, &Silent).expect("runs"))
}

#[test]
fn a_certified_team_breaks_nothing_and_every_ratio_is_below_one() {
    let t = template("scenarios/four-corners-certified.toml", None);
    let search = run_search(&t, &options(24, 1, 4.0), &Silent).expect("runs");
    let s = &search.summary;
    assert_eq!(s.ran, 24, "{s:#?}");
    assert_eq!(s.refused, 0, "the generator meets the hypotheses: {s:#?}");
    assert_eq!(s.failures, 0, "{s:#?}");
    assert!(s.counterexamples.is_empty());
    assert!(s.simulated_seconds >= 24.0);
    for p in [
        Property::Finite,
        Property::TrackingRadii,
        Property::TrackingProp3,
        Property::Speed,
        Property::Input,
    ] {
        let p = s.property(p).expect("listed");
        assert!(p.cases > 0, "{p:?}");
        let worst = p.worst_ratio.expect("measured");
        assert!((0.0..1.0).contains(&worst), "{p:?}");
    }
}

#[test]
fn the_worst_ratio_is_the_replayed_cases_own() {
    // Independently of the search: the case's scenario file, run alone by the sim
    // crate, reports the same worst ‖q − p‖/ε bit for bit.
    let t = template("scenarios/four-corners-certified.toml", None);
    let opts = options(8, 5, 3.0);
    let search = run_search(&t, &opts, &Silent).expect("runs");
    let p = search
        .summary
        .property(Property::TrackingRadii)
        .expect("listed");
    let (k, worst) = (
        p.worst_case.expect("a case"),
        p.worst_ratio.expect("a ratio"),
    );
    assert_eq!(
        p.worst_seed,
        Some(tether_verify::search::case_seed(opts.seed, k))
    );
    let file = case_scenario(&t, &opts, k);
    let text = toml::to_string(&file).expect("serialises");
    let replay = Scenario::from_toml_str(&text, Path::new("case.toml")).expect("parses");
    let report = replay.build().expect("builds").run();
    assert_eq!(report.worst_tracking.expect("two-layer").ratio, worst);
}

#[test]
fn a_saved_summary_draws_every_case_again() {
    // The summary's JSON alone (template, seed, vehicle bound, limits) gives back
    // each case's scenario file, and running it gives back the case's outcome.
    let t = template("scenarios/four-corners-certified.toml", Some(3));
    let mut opts = options(5, 11, 2.0);
    opts.limits.both_dimensions = false;
    let search = run_search(&t, &opts, &Silent).expect("runs");
    let text = serde_json::to_string(&search.summary).expect("serialises");
    let saved = SavedSearch::parse(&text, Path::new("summary.json")).expect("a summary");
    assert_eq!(saved.options.limits, opts.limits);
    assert_eq!(saved.template.max_vehicles, 3);
    for row in &search.rows {
        let (k, outcome) = (&row.case, &row.outcome);
        let file = saved.case(*k).expect("in range");
        assert_eq!(file, case_scenario(&t, &opts, *k));
        let from_rest = file.vehicles.iter().all(|v| {
            v.velocity
                .as_ref()
                .is_none_or(|u| u.iter().all(|x| *x == 0.0))
        });
        let again = tether_verify::search::evaluate(&t, file, from_rest, &Default::default())
            .expect("builds");
        assert_eq!(&again, outcome, "case {k}");
    }
    let e = saved.case(5).expect_err("past the end");
    assert!(e.to_string().contains("--case"), "{e}");
    let e = SavedSearch::parse("[1, 2]", Path::new("x.json")).expect_err("not a summary");
    assert!(e.to_string().contains("not the summary of a search"), "{e}");
}

#[test]
fn the_same_seed_gives_the_same_search_on_one_or_two_threads() {
    let t = template("scenarios/four-corners-certified.toml", None);
    let opts = options(10, 9, 2.0);
    let on = |threads| on_threads(threads, &t, &opts);
    let (one, two) = (on(1), on(2));
    assert_eq!(one.summary, two.summary);
    assert_eq!(one.rows, two.rows);
    let other = run_search(&t, &options(10, 10, 2.0), &Silent).expect("runs");
    assert_ne!(other.rows, one.rows, "another seed draws other cases");
}

#[test]
fn shards_split_the_cases_exactly() {
    let t = template("scenarios/four-corners-certified.toml", Some(2));
    let whole = run_search(&t, &options(6, 3, 1.5), &Silent).expect("runs");
    let mut joined = Vec::new();
    for k in 1..=2 {
        let mut o = options(6, 3, 1.5);
        o.shard = tether_sim::campaign::Shard::parse(&format!("{k}/2")).expect("a shard");
        joined.extend(run_search(&t, &o, &Silent).expect("runs").rows);
    }
    joined.sort_by_key(|r| r.case);
    assert_eq!(joined, whole.rows);
}

/// Asserts that `mutant` on `name` breaks `property` within `cases` cases, and
/// that the shrunk counterexample is no bigger and still breaks it when replayed.
fn finds_and_shrinks(name: &str, mutant: Mutant, property: Property, cases: u64) {
    let t = template(name, None).with_mutant(mutant);
    let opts = options(cases, 2, 15.0);
    let search = run_search(&t, &opts, &Silent).expect("runs");
    let s = &search.summary;
    let first = s
        .property(property)
        .and_then(|p| p.first_broken)
        .unwrap_or_else(|| panic!("{mutant:?} not found: {s:#?}"));
    let c = s
        .counterexamples
        .iter()
        .find(|c| c.property == property)
        .expect("shrunk");
    assert_eq!(c.case, first);
    let original = tether_verify::search::draw(
        &tether_verify::search::case_strategy(&t, &opts.limits),
        opts.seed,
        first,
    );
    assert!(c.shrunk.vehicles.len() <= original.vehicles.len());
    assert!(c.shrunk.duration <= original.duration);
    assert!(c.shrink_runs > 0);
    let file = &search.files[s
        .counterexamples
        .iter()
        .position(|x| x.property == property)
        .expect("listed")];
    let outcome = tether_verify::search::evaluate(
        &t,
        file.clone(),
        c.shrunk.from_rest(),
        &Default::default(),
    )
    .expect("builds");
    assert!(outcome.breaks(property), "{outcome:?}");
    assert!(matches!(outcome, CaseOutcome::Ran { .. }));
}

#[test]
fn a_tracker_with_half_its_beta_is_found_and_shrunk() {
    finds_and_shrinks(
        "scenarios/search-gusty-team.toml",
        Mutant::HalvedBeta,
        Property::TrackingRadii,
        200,
    );
}

#[test]
fn a_planner_without_the_clock_pause_is_found_and_shrunk() {
    finds_and_shrinks(
        "scenarios/search-gusty-team.toml",
        Mutant::NoClockPause,
        Property::ClockPause,
        200,
    );
}

#[test]
fn stop_at_first_keeps_the_cases_up_to_the_first_failure_on_any_threads() {
    let t = template("scenarios/search-gusty-team.toml", None).with_mutant(Mutant::NoClockPause);
    let mut opts = options(60, 2, 15.0);
    opts.stop_at_first = true;
    opts.shrink_budget = 0;
    let on = |threads| on_threads(threads, &t, &opts);
    let (one, two) = (on(1), on(2));
    assert_eq!(one.summary, two.summary);
    let s = &one.summary;
    assert!(s.stopped_at_first);
    assert_eq!(s.failures, 1, "{s:#?}");
    let last = one.rows.last().expect("cases").case;
    assert_eq!(one.rows.len() as u64, last + 1);
    assert!(one.rows.last().expect("cases").broke());
}

#[test]
fn the_shipped_counterexamples_still_break_their_property() {
    // Each file in counterexamples/ was shrunk by a search of its template; replayed
    // against the template's bounds it must still break what it was shrunk for.
    for (file, template_file, property) in [
        (
            "paper-sec-vi-collision.toml",
            "scenarios/paper-swap.toml",
            Property::VehicleDistance,
        ),
        (
            "paper-sec-vi-tracking.toml",
            "scenarios/paper-swap.toml",
            Property::TrackingRadii,
        ),
        (
            "table1-1-tracking.toml",
            "scenarios/four-corners.toml",
            Property::TrackingRadii,
        ),
        (
            "table1-2-collision.toml",
            "scenarios/concentric-circles.toml",
            Property::VehicleDistance,
        ),
        (
            "no-clock-pause.toml",
            "scenarios/search-gusty-team-no-pause.toml",
            Property::ClockPause,
        ),
    ] {
        let t = template(template_file, None);
        let scenario = Scenario::load(&shipped(&format!("counterexamples/{file}"))).expect(file);
        let from_rest = scenario.file.vehicles.iter().all(|v| {
            v.velocity
                .as_ref()
                .is_none_or(|u| u.iter().all(|x| *x == 0.0))
        });
        let outcome =
            tether_verify::search::evaluate(&t, scenario.file, from_rest, &Default::default())
                .expect(file);
        assert!(outcome.breaks(property), "{file}: {outcome:?}");
    }
}

#[test]
fn bad_settings_name_the_field() {
    let scenario =
        Scenario::load(&shipped("scenarios/four-corners-certified.toml")).expect("a file");
    let e = Template::new(&scenario, Some(0)).expect_err("no vehicles");
    assert!(e.to_string().contains("--max-vehicles"), "{e}");
}

#[test]
fn a_barrier_that_is_zero_inside_r_p_is_never_reached_so_no_search_can_find_it() {
    // The third planted bug of issue 15. The planner's wall at r_p is infinite and
    // ‖w‖ ≤ v^d + ρ, so a pair can enter r_p only by one step jumping the gap; the
    // closest pair of 300 cases stays 0.35 % outside r_p, far more than a period's
    // move. So the bug never acts: the search with it is the search without it,
    // bit for bit (which also checks that the hook changes nothing outside r_p),
    // and there is nothing to find or shrink.
    let t = template("scenarios/search-gusty-team.toml", None);
    let mut opts = options(300, 2, 15.0);
    opts.shrink_budget = 0;
    let clean = run_search(&t, &opts, &Silent).expect("runs");
    let planted =
        run_search(&t.with_mutant(Mutant::BarrierZeroInside), &opts, &Silent).expect("runs");
    assert_eq!(planted.rows, clean.rows);
    let s = &planted.summary;
    assert_eq!(s.mutant, Some(Mutant::BarrierZeroInside));
    assert_eq!(s.failures, 0, "{s:#?}");
    let closest = s
        .property(Property::VirtualDistance)
        .and_then(|p| p.worst_ratio)
        .expect("pairs met");
    assert!(
        closest < 1.0 && closest > 0.99,
        "r_p / least distance {closest}"
    );
}

#[test]
fn the_trackers_worst_case_is_drawn_replays_from_its_file_and_shrinks_to_simpler() {
    use tether_sim::DisturbanceFile;
    use tether_verify::search::{DisturbanceDraw, case_strategy, draw, shrink};
    let t = template("scenarios/search-gusty-team.toml", Some(2));
    let limits = Limits::default();
    let strategy = case_strategy(&t, &limits);
    let seed = 7;
    let (k, case) = (0..400)
        .map(|k| (k, draw(&strategy, seed, k)))
        .find(|(_, c)| matches!(c.disturbance, DisturbanceDraw::WorstCase { .. }))
        .expect("the strategy draws the tracker's worst case");
    let file = case.scenario(&t, "worst");
    match &file.disturbance {
        Some(DisturbanceFile::WorstCase {
            fraction,
            direction: Some(u),
            peak_time,
        }) => {
            assert!((0.0..1.0).contains(fraction), "{fraction}");
            assert!(
                *peak_time > 0.0 && *peak_time <= file.duration,
                "{peak_time}"
            );
            let n: f64 = u.iter().map(|x| x * x).sum();
            assert!((n - 1.0).abs() < 1e-12 && u.len() == usize::from(file.dimension));
        }
        other => panic!("{other:?}"),
    }
    // Written and read back, the file is the same, and so is its run.
    let text = toml::to_string(&file).expect("serialises");
    let again = Scenario::from_toml_str(&text, Path::new("worst.toml")).expect("parses");
    assert_eq!(again.file, file);
    let run = |f: &tether_sim::ScenarioFile| {
        tether_verify::search::evaluate(&t, f.clone(), case.from_rest(), &Default::default())
            .expect("builds")
    };
    assert_eq!(run(&again.file), run(&file));
    // Shrinking a failure that needs only some disturbance ends at a simpler kind.
    let shrunk = shrink(&strategy, seed, k, 2_000, |c| {
        c.disturbance != DisturbanceDraw::None
    });
    assert!(
        !matches!(
            shrunk.case.disturbance,
            DisturbanceDraw::None | DisturbanceDraw::WorstCase { .. }
        ),
        "{:?}",
        shrunk.case.disturbance
    );
}

#[test]
fn a_search_into_a_directory_is_the_search_in_memory() {
    let t = template("scenarios/four-corners-certified.toml", Some(3));
    let memory = run_search(&t, &options(4, 21, 1.5), &Silent).expect("runs");
    let dir = tempfile::tempdir().expect("tmp");
    let mut opts = options(4, 21, 1.5);
    opts.out = Some(dir.path().to_owned());
    let disk = run_search(&t, &opts, &Silent).expect("runs");
    assert_eq!(disk.summary, memory.summary);
    assert_eq!(disk.rows, memory.rows);
    // The rows read back from results.parquet are the rows of the run.
    let saved = SavedSearch::load(&dir.path().join("summary.json")).expect("a summary");
    assert_eq!(saved.rows(dir.path()).expect("rows"), memory.rows);
    assert_eq!(
        memory.summary.fingerprint,
        tether_verify::search::fingerprint(&t, &opts)
    );
    // Resumed from a complete directory: nothing runs again, the same search.
    let again = run_search(&t, &opts, &Silent).expect("runs");
    assert_eq!(again.summary, memory.summary);
}
