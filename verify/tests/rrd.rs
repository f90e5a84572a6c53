//! Rerun recordings read back with Rerun's own decoder (`re_log_encoding`, the
//! same version as the writer) and checked against the runs that wrote them:
//! entity paths, rows per entity, the time range, and logged values against the
//! report (least distance and its time, worst ‖q − p‖/ε); the recorder changes no
//! result; bad paths are refused; and the `rerun` command-line tool of
//! `rerun-sdk` verifies a recording.
#![cfg(feature = "rerun")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use re_log_encoding::DecoderApp;
use rerun::Scalars;
use rerun::log::{Chunk, LogMsg};
use tether_sim::{NoObserver, RunReport, Scenario};
use tether_verify::rrd::paths::{self, Series};
use tether_verify::rrd::{
    Layout, LogRate, RrdError, RrdOptions, RrdRecorder, check_output_dir, check_output_path,
    record_scenario,
};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    Scenario::load(&path).expect("a shipped scenario")
}

/// What a recording holds, per entity: its chunks.
struct Decoded {
    chunks: BTreeMap<String, Vec<Chunk>>,
}

fn decode(path: &Path) -> Decoded {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the recording"));
    let mut chunks: BTreeMap<String, Vec<Chunk>> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(_, arrow) = msg.expect("a valid message") {
            let chunk = Chunk::from_arrow_msg(&arrow).expect("a valid chunk");
            // Entity paths print with a leading slash.
            let name = chunk.entity_path().to_string();
            let name = name.trim_start_matches('/').to_owned();
            chunks.entry(name).or_default().push(chunk);
        }
    }
    Decoded { chunks }
}

impl Decoded {
    fn has(&self, entity: &str) -> bool {
        self.chunks.contains_key(entity)
    }

    /// Rows on the timeline (static ones excluded).
    fn temporal_rows(&self, entity: &str) -> usize {
        self.chunks.get(entity).map_or(0, |c| {
            c.iter()
                .filter(|c| !c.is_static())
                .map(Chunk::num_rows)
                .sum()
        })
    }

    /// (time in ns, values) of every temporal row of a Scalars entity, in time order.
    fn scalars(&self, entity: &str) -> Vec<(i64, Vec<f64>)> {
        let component = Scalars::descriptor_scalars().component;
        let timeline = rerun::TimelineName::from(paths::TIMELINE);
        let mut out = Vec::new();
        for chunk in self.chunks.get(entity).into_iter().flatten() {
            if chunk.is_static() {
                continue;
            }
            let times = chunk.timelines()[&timeline].times_raw().to_vec();
            let values = chunk.iter_slices::<f64>(component).map(|s| s.to_vec());
            out.extend(times.into_iter().zip(values));
        }
        out.sort_by_key(|(t, _)| *t);
        out
    }

    /// The least and greatest time over every temporal chunk, ns.
    fn time_range(&self) -> (i64, i64) {
        let timeline = rerun::TimelineName::from(paths::TIMELINE);
        let mut range = (i64::MAX, i64::MIN);
        for chunk in self.chunks.values().flatten().filter(|c| !c.is_static()) {
            for &t in chunk.timelines()[&timeline].times_raw() {
                range = (range.0.min(t), range.1.max(t));
            }
        }
        range
    }

    fn text(&self, entity: &str) -> Vec<String> {
        let component = rerun::TextLog::descriptor_text().component;
        let document = rerun::TextDocument::descriptor_text().component;
        let mut out = Vec::new();
        for chunk in self.chunks.get(entity).into_iter().flatten() {
            for c in [component, document] {
                out.extend(
                    chunk
                        .iter_slices::<String>(c)
                        .flat_map(|s| s.into_iter().map(|x| x.to_string()).collect::<Vec<_>>()),
                );
            }
        }
        out
    }
}

fn ns(t: f64) -> i64 {
    (t * 1e9).round() as i64
}

fn temp(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join(name);
    (dir, path)
}

#[test]
fn the_paper_swap_reads_back_with_the_runs_metrics() {
    let (_dir, path) = temp("swap.rrd");
    let recorded =
        record_scenario(&scenario("paper-swap.toml"), &path, &RrdOptions::default()).unwrap();
    let (report, summary) = (&recorded.report, &recorded.recording);
    // 2 vehicles over 30,000 periods: every period fits the default budget.
    assert_eq!(summary.every, 1);
    assert_eq!(summary.layout, Layout::PerVehicle);
    let steps = report.steps as usize;
    assert_eq!(summary.samples as usize, steps + 1);
    assert!(summary.bytes > 0);
    assert_eq!(summary.bytes, std::fs::metadata(&path).unwrap().len());
    let d = decode(&path);
    for i in 0..2 {
        for entity in [
            paths::vehicle(i),
            paths::vehicle_safety(i),
            paths::virtual_agent(i),
            paths::virtual_epsilon(i),
            paths::desired(i),
        ] {
            assert_eq!(d.temporal_rows(&entity), steps + 1, "{entity}");
        }
        assert!(d.has(&paths::trail(i)));
        assert_eq!(d.temporal_rows(&paths::trail(i)), 0, "a trail is static");
        assert!(!d.has(&paths::virtual_sensing(i)), "R_p only on demand");
        for s in [
            Series::NearestDistance,
            Series::TrackingRatio,
            Series::SpeedRatio,
        ] {
            assert_eq!(d.temporal_rows(&s.of_vehicle(i)), steps + 1);
        }
        // No input is held before the first period.
        assert_eq!(d.temporal_rows(&Series::InputRatio.of_vehicle(i)), steps);
    }
    assert_eq!(d.time_range(), (0, ns(30.0)));
    assert!(d.has(paths::SUMMARY) && d.has(paths::EVENTS));

    // The least distance: the samples, plus the report's closest approach.
    let least = report.min_vehicle_distance.expect("the vehicles meet");
    let series = d.scalars(paths::LEAST_DISTANCE);
    assert_eq!(series.len(), steps + 2);
    let (t_min, v_min) = series
        .iter()
        .map(|(t, v)| (*t, v[0]))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert_eq!(v_min, least.distance);
    assert_eq!(t_min, ns(least.time));
    // Every sample lies at or above the closest approach, and the nearest-neighbour
    // series of the two vehicles are the team's least distance.
    let near0 = d.scalars(&Series::NearestDistance.of_vehicle(0));
    let near1 = d.scalars(&Series::NearestDistance.of_vehicle(1));
    assert_eq!(near0, near1);
    let samples_min = near0
        .iter()
        .map(|(_, v)| v[0])
        .fold(f64::INFINITY, f64::min);
    assert!(samples_min >= least.distance);
    assert!(
        samples_min - least.distance < 0.01,
        "{samples_min} vs {}",
        least.distance
    );

    // The worst ‖q − p‖/ε over every sampled period is the report's, where it says.
    let worst = report.worst_tracking.expect("two-layer");
    let (mut best, mut at) = (f64::NEG_INFINITY, (0, 0));
    for i in 0..2 {
        for (t, v) in d.scalars(&Series::TrackingRatio.of_vehicle(i)) {
            if v[0] > best {
                (best, at) = (v[0], (i, t));
            }
        }
    }
    assert_eq!(best, worst.ratio);
    assert_eq!(at, (worst.vehicle, ns(worst.time)));

    let events = d.text(paths::EVENTS);
    assert!(
        events
            .iter()
            .any(|e| e.starts_with("closest approach: vehicles 0 and 1"))
    );
    assert_eq!(
        events.iter().filter(|e| e.contains("arrived")).count(),
        report.arrived
    );
    let summary_text = d.text(paths::SUMMARY).join("\n");
    assert!(summary_text.contains("## Verdict"), "{summary_text}");
    assert!(summary_text.contains(&format!("{} m", least.distance)));
}

/// The report of a run of `s` without any observer and with a recorder.
fn both_ways(s: &Scenario, options: &RrdOptions) -> (RunReport, RunReport) {
    let plain = s.build().unwrap().run_observed(&mut NoObserver);
    let (_dir, path) = temp("run.rrd");
    let mut run = s.build().unwrap();
    let mut recorder = RrdRecorder::create(&run, &path, options).unwrap();
    let observed = run.run_observed(&mut recorder);
    recorder.finish(&observed, &run.hypotheses).unwrap();
    (plain, observed)
}

#[test]
fn a_recorder_changes_no_result() {
    let mut sphere = scenario("antipodal-sphere-3d.toml");
    sphere.file.duration = 5.0;
    let mut corners = scenario("four-corners.toml");
    corners.file.duration = 10.0;
    for (s, options) in [
        (scenario("paper-swap.toml"), RrdOptions::default()),
        (
            sphere,
            RrdOptions {
                rate: LogRate::Hz(50.0),
                virtual_sensing: true,
                ..RrdOptions::default()
            },
        ),
        (
            corners,
            RrdOptions {
                per_vehicle_limit: 2,
                ..RrdOptions::default()
            },
        ),
    ] {
        let (plain, observed) = both_ways(&s, &options);
        assert_eq!(plain, observed);
        // Bit for bit, NaNs and signed zeros included.
        assert_eq!(format!("{plain:?}"), format!("{observed:?}"));
    }
}

#[test]
fn a_large_team_is_one_entity_per_role_with_an_instance_per_vehicle() {
    let mut s = scenario("antipodal-circle-2d.toml");
    s.file.duration = 4.0;
    let options = RrdOptions {
        rate: LogRate::Hz(10.0),
        per_vehicle_limit: 4,
        virtual_sensing: true,
    };
    let (_dir, path) = temp("circle.rrd");
    let recorded = record_scenario(&s, &path, &options).unwrap();
    let n = recorded.report.vehicles_count;
    assert_eq!(n, 12);
    let summary = &recorded.recording;
    assert_eq!(summary.layout, Layout::Team);
    let periods = (s.file.control_rate / 10.0).round() as u64;
    assert_eq!(summary.every, periods);
    let rows = (recorded.report.steps / periods) as usize + 1;
    assert_eq!(summary.samples as usize, rows);
    let d = decode(&path);
    for entity in [
        paths::TEAM_VEHICLES,
        paths::TEAM_VIRTUAL_AGENTS,
        paths::TEAM_VIRTUAL_SENSING,
        paths::TEAM_DESIRED,
    ] {
        assert_eq!(d.temporal_rows(entity), rows, "{entity}");
    }
    assert!(!d.has(&paths::vehicle(0)));
    let positions = rerun::Points2D::descriptor_positions().component;
    for chunk in d.chunks[paths::TEAM_VEHICLES]
        .iter()
        .filter(|c| !c.is_static())
    {
        assert!(
            chunk
                .iter_slices::<[f32; 2]>(positions)
                .all(|row| row.len() == n)
        );
    }
    for s in [
        Series::NearestDistance,
        Series::TrackingRatio,
        Series::SpeedRatio,
    ] {
        let series = d.scalars(&s.of_team());
        assert_eq!(series.len(), rows);
        assert!(series.iter().all(|(_, v)| v.len() == n));
    }
    assert_eq!(d.scalars(&Series::InputRatio.of_team()).len(), rows - 1);
    let last = recorded.report.steps as f64 / s.file.control_rate;
    assert_eq!(d.time_range(), (0, ns(last)));
    // Each sampled ratio lies within the run's worst, which a sample may miss.
    let worst = recorded.report.worst_tracking.unwrap().ratio;
    for (_, v) in d.scalars(&Series::TrackingRatio.of_team()) {
        assert!(v.iter().all(|&x| x <= worst));
    }
}

#[test]
fn the_default_rate_keeps_large_teams_within_the_budget() {
    let o = RrdOptions::default();
    // Small teams: every period.
    assert_eq!(o.every_for(2, 30_000, 1e-3).unwrap(), 1);
    // 10,000 vehicles for 10,000 periods: 100 samples of every 100 periods.
    let every = o.every_for(10_000, 10_000, 1e-3).unwrap();
    assert_eq!(every, 102);
    assert!(10_000 * (10_000 / every + 1) <= tether_verify::rrd::DEFAULT_BUDGET);
    // A rate: rounded to whole periods, at least one.
    let hz = |r| RrdOptions {
        rate: LogRate::Hz(r),
        ..RrdOptions::default()
    };
    assert_eq!(hz(10.0).every_for(5, 1000, 1e-3).unwrap(), 100);
    assert_eq!(hz(1e9).every_for(5, 1000, 1e-3).unwrap(), 1);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            hz(bad).every_for(5, 1000, 1e-3),
            Err(RrdError::Rate(_))
        ));
    }
}

#[test]
fn bad_paths_are_refused_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let named = |e: RrdError, p: &Path| {
        let text = e.to_string();
        assert!(text.contains(&p.display().to_string()), "{text}");
        text
    };
    // A directory.
    let e = check_output_path(dir.path()).unwrap_err();
    assert!(named(e, dir.path()).contains("a directory"));
    // A folder that does not exist.
    let missing = dir.path().join("no/such/folder/run.rrd");
    assert!(named(check_output_path(&missing).unwrap_err(), &missing).contains("does not exist"));
    // A file where a folder should be.
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("run.rrd");
    check_output_path(&under).unwrap_err();
    named(check_output_dir(&file).unwrap_err(), &file);
    // A good path is accepted and left untouched.
    let good = dir.path().join("run.rrd");
    check_output_path(&good).unwrap();
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no probe left"
    );
    // The recorder itself refuses a directory.
    let run = scenario("paper-swap.toml").build().unwrap();
    let e = RrdRecorder::create(&run, dir.path(), &RrdOptions::default())
        .err()
        .unwrap();
    assert!(matches!(e, RrdError::Create { .. }), "{e}");
}

#[test]
fn two_recordings_of_a_run_hold_the_same_values() {
    let mut s = scenario("four-corners.toml");
    s.file.duration = 5.0;
    let (_a, first) = temp("a.rrd");
    let (_b, second) = temp("b.rrd");
    let options = RrdOptions {
        rate: LogRate::Hz(100.0),
        ..RrdOptions::default()
    };
    record_scenario(&s, &first, &options).unwrap();
    record_scenario(&s, &second, &options).unwrap();
    let (a, b) = (decode(&first), decode(&second));
    assert_eq!(
        a.chunks.keys().collect::<Vec<_>>(),
        b.chunks.keys().collect::<Vec<_>>()
    );
    for entity in a.chunks.keys() {
        assert_eq!(a.scalars(entity), b.scalars(entity), "{entity}");
        assert_eq!(a.temporal_rows(entity), b.temporal_rows(entity), "{entity}");
    }
}

/// The `rerun` tool of PyPI's `rerun-sdk` (the writer's version): from
/// `TETHER_RERUN_CLI`, else `rerun` on PATH. `.ci/run` installs it.
fn rerun_cli() -> PathBuf {
    if let Some(p) = std::env::var_os("TETHER_RERUN_CLI") {
        return PathBuf::from(p);
    }
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("rerun"))
            .find(|p| p.is_file())
    });
    on_path.unwrap_or_else(|| {
        panic!(
            "the `rerun` command-line tool is missing: install it with \
             `python3 -m venv VENV && VENV/bin/pip install rerun-sdk==0.36.3` and set \
             TETHER_RERUN_CLI=VENV/bin/rerun (`.ci/run` does this)"
        )
    })
}

fn rerun(args: &[&std::ffi::OsStr]) -> String {
    let cli = rerun_cli();
    let out = std::process::Command::new(&cli)
        .args(args)
        .env("CI", "1") // no analytics
        .output()
        .unwrap_or_else(|e| panic!("cannot run `{}`: {e}", cli.display()));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "rerun {args:?} failed: {text}");
    text
}

#[test]
fn the_rerun_tool_verifies_a_recording_and_counts_its_chunks() {
    let version = rerun(&["--version".as_ref()]);
    assert!(version.contains("0.36.3"), "{version}");
    let mut s = scenario("antipodal-sphere-3d.toml");
    s.file.duration = 3.0;
    let (_dir, path) = temp("sphere.rrd");
    let options = RrdOptions {
        rate: LogRate::Hz(20.0),
        ..RrdOptions::default()
    };
    record_scenario(&s, &path, &options).unwrap();
    rerun(&["rrd".as_ref(), "verify".as_ref(), path.as_os_str()]);
    let stats = rerun(&["rrd".as_ref(), "stats".as_ref(), path.as_os_str()]);
    // `name = 1 234` lines of the overview (thousands apart by a narrow space).
    let stat = |name: &str| -> usize {
        let line = stats
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("no {name} in: {stats}"));
        let digits: String = line.chars().filter(char::is_ascii_digit).collect();
        digits.parse().expect(name)
    };
    let d = decode(&path);
    let chunks: usize = d.chunks.values().map(Vec::len).sum();
    let rows: usize = d.chunks.values().flatten().map(Chunk::num_rows).sum();
    assert_eq!(stat("num_chunks"), chunks, "{stats}");
    assert_eq!(stat("num_entity_paths"), d.chunks.len(), "{stats}");
    assert_eq!(stat("num_rows"), rows, "{stats}");
    // 20 vehicles: a path per vehicle.
    assert!(d.has(&paths::vehicle(19)) && d.has(&paths::virtual_epsilon(19)));
}
