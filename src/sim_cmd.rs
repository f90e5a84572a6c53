//! `tether sim`: run one scenario and report its metrics.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;
use tether_design::{Bound, EpsilonSource};
use tether_sim::campaign::{Campaign, failures};
use tether_sim::{Agent, CsvTrace, Hypotheses, Observer, Real, RunReport, Scenario, Vector};
use tether_verify::rrd::{RecordingSummary, RrdRecorder, check_output_path};
use tether_verify::search::SavedSearch;

use crate::Outcome;
use crate::flags::ControllerArg;
use crate::table::{Table, num, num_down, num_up};

/// Arguments of `tether sim`.
#[derive(Debug, Args)]
#[command(
    allow_negative_numbers = true,
    after_long_help = "\
Exit codes: 0 the run was safe, free of violations and every vehicle arrived; 1 it was
not (collision, a bound exceeded, a deadlock, a vehicle short of its goal: the reason is
printed); 2 bad input, or a start that violates the guarantee's hypotheses (spacing
r_p + 2ε, initial speed ≤ v̄, v^d within the design) without --force. The code is the
run's outcome, whether or not Props. 3-4 guarantee it: the `guarantee` line (and
`hypotheses.guaranteed` in JSON) says which."
)]
pub struct SimArgs {
    /// The scenario file (TOML); shipped ones are in scenarios/.
    #[arg(required_unless_present_any = ["from_campaign", "from_verify"])]
    file: Option<PathBuf>,
    /// Run one run of a campaign instead of a scenario file (with --run): the same
    /// scenario, seed and policy as in the campaign, so the report equals its row.
    #[arg(
        long,
        value_name = "CAMPAIGN.toml",
        conflicts_with = "file",
        requires = "run"
    )]
    from_campaign: Option<PathBuf>,
    /// The run's index in the campaign (from 0).
    #[arg(long, value_name = "K", requires = "from_campaign")]
    run: Option<u64>,
    /// Run one case of a saved property search instead of a scenario file (with
    /// --case): the summary.json of `tether verify search --out DIR` (or its --json).
    /// Case K is drawn again from the summary's template, seed and limits and run as
    /// the search ran it, so its worst ratios equal the search's, bit for bit.
    #[arg(
        long,
        value_name = "SUMMARY.json",
        conflicts_with_all = ["file", "from_campaign"],
        requires = "case"
    )]
    from_verify: Option<PathBuf>,
    /// The case's index in the search (from 0).
    #[arg(long, value_name = "K", requires = "from_verify")]
    case: Option<u64>,
    /// Run this controller instead of the file's.
    #[arg(long, value_enum)]
    controller: Option<ControllerArg>,
    /// Print one JSON document (hypotheses and metrics) instead of tables.
    #[arg(long)]
    json: bool,
    /// Write the time series (t, vehicle, q, q̇, p, u, clock) to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// Write every K-th control period to the trace.
    #[arg(long, default_value_t = 10, value_name = "K",
          value_parser = clap::value_parser!(u64).range(1..))]
    trace_every: u64,
    #[command(flatten)]
    rrd: crate::flags::RrdArgs,
    /// Run even if the start violates the guarantee's hypotheses.
    #[arg(long)]
    force: bool,
    /// Override the duration, s.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Override the control rate, Hz.
    #[arg(long, value_name = "HZ")]
    control_rate: Option<f64>,
    /// Override the seed of the random draws (disturbance, jitter, generated layouts):
    /// any u64, such as a campaign row's `seed`, which a TOML file cannot hold above
    /// 2^63 − 1.
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Override the planner's error tolerance per control period, m.
    #[arg(long, value_name = "M")]
    planner_tolerance: Option<f64>,
    /// Turn Assumption IV.2 off: desired trajectories keep their clocks running while a
    /// neighbour is within R_p. The guarantee of Prop. 4 then no longer applies.
    #[arg(long)]
    no_pause_clocks: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
}

#[derive(Serialize)]
struct SimJson<'a> {
    scenario: &'a str,
    hypotheses: &'a Hypotheses,
    passed: bool,
    reasons: &'a [String],
    report: &'a RunReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<&'a RecordingSummary>,
}

/// Two observers side by side.
struct Tee<A, B>(A, B);

impl<A: Observer<D>, B: Observer<D>, const D: usize> Observer<D> for Tee<A, B> {
    fn on_start(&mut self, t: f64, agents: &[Agent<D>]) {
        self.0.on_start(t, agents);
        self.1.on_start(t, agents);
    }

    fn on_tick(&mut self, t: f64, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.0.on_tick(t, agents, inputs);
        self.1.on_tick(t, agents, inputs);
    }
}

/// An observer, or none.
struct Maybe<O>(Option<O>);

impl<O: Observer<D>, const D: usize> Observer<D> for Maybe<O> {
    fn on_start(&mut self, t: f64, agents: &[Agent<D>]) {
        if let Some(o) = &mut self.0 {
            o.on_start(t, agents);
        }
    }

    fn on_tick(&mut self, t: f64, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        if let Some(o) = &mut self.0 {
            o.on_tick(t, agents, inputs);
        }
    }
}

/// Shows simulated time on stderr (only when stderr is a terminal), then forwards to
/// an inner observer.
struct Progress<O> {
    bar: indicatif::ProgressBar,
    inner: O,
    ticks: u64,
}

impl<O> Progress<O> {
    fn new(steps: u64, inner: O) -> Self {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(steps),
            indicatif::ProgressDrawTarget::stderr(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {percent}% simulated, ETA {eta}",
            )
            .expect("a valid template"),
        );
        Self {
            bar,
            inner,
            ticks: 0,
        }
    }
}

impl<O: Observer<2> + Observer<3>, const D: usize> Observer<D> for Progress<O>
where
    O: Observer<D>,
{
    fn on_start(&mut self, t: f64, agents: &[Agent<D>]) {
        self.inner.on_start(t, agents);
    }

    fn on_tick(&mut self, t: f64, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.ticks += 1;
        if self.ticks.is_multiple_of(100) {
            self.bar.set_position(self.ticks);
        }
        self.inner.on_tick(t, agents, inputs);
    }
}

/// Runs `tether sim`.
pub fn run(a: SimArgs) -> Result<Outcome> {
    // clap's `requires` lets `--run` pass beside a scenario file: say it, never
    // ignore it.
    if a.run.is_some() && a.from_campaign.is_none() {
        bail!(
            "`--run K` picks a run of a campaign: give `--from-campaign CAMPAIGN.toml` \
             instead of a scenario file"
        );
    }
    if a.case.is_some() && a.from_verify.is_none() {
        bail!(
            "`--case K` picks a case of a saved search: give `--from-verify SUMMARY.json` \
             instead of a scenario file"
        );
    }
    crate::set_threads(a.threads)?;
    // A recording path that cannot be written is refused before anything runs.
    let rrd_options = a.rrd.options()?;
    if let Some(path) = &a.rrd.rrd {
        check_output_path(path)?;
    }
    let (mut scenario, force) = match (&a.file, &a.from_campaign, a.run) {
        _ if a.from_verify.is_some() => {
            let (Some(path), Some(k)) = (&a.from_verify, a.case) else {
                bail!("give --from-verify SUMMARY.json --case K");
            };
            let saved = SavedSearch::load(path)?;
            (
                Scenario {
                    file: saved.case(k)?,
                },
                a.force,
            )
        }
        (_, Some(c), Some(k)) => {
            let campaign = Campaign::load(c)?;
            let spec = campaign.run(k)?;
            (spec.scenario, a.force || campaign.file.force)
        }
        (Some(f), _, _) => (Scenario::load(f)?, a.force),
        _ => bail!("give a scenario file, or --from-campaign FILE --run K"),
    };
    let f = &mut scenario.file;
    if let Some(c) = a.controller {
        f.controller = c.into();
    }
    if let Some(d) = a.duration {
        f.duration = d;
    }
    if let Some(r) = a.control_rate {
        f.control_rate = r;
    }
    if let Some(t) = a.planner_tolerance {
        f.planner_tolerance = t;
    }
    if let Some(seed) = a.seed {
        f.seed = seed;
    }
    if a.no_pause_clocks {
        f.pause_clocks = false;
        eprintln!(
            "warning: --no-pause-clocks: Assumption IV.2 is off, Prop. 4 no longer guarantees safety"
        );
    }
    let mut run = scenario.build()?;
    let hyp = run.hypotheses.clone();
    if !hyp.violations.is_empty() && !force {
        let mut msg = String::from(
            "the start violates the guarantee's hypotheses (use --force to run anyway):",
        );
        for v in &hyp.violations {
            msg.push_str("\n  - ");
            msg.push_str(v);
        }
        bail!(msg);
    }
    if !a.json {
        print_hypotheses(&run.name, &hyp, force);
    }
    let steps = (scenario.file.duration * scenario.file.control_rate).round() as u64;
    let trace = match &a.trace {
        Some(path) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("cannot create `{}`", path.display()))?;
            let out = std::io::BufWriter::new(file);
            Some(match &run.simulation {
                tether_sim::BuiltScenario::Two(_) => CsvTrace::new::<2>(out, a.trace_every)?,
                tether_sim::BuiltScenario::Three(_) => CsvTrace::new::<3>(out, a.trace_every)?,
            })
        }
        None => None,
    };
    let recorder = match &a.rrd.rrd {
        Some(path) => Some(RrdRecorder::create(&run, path, &rrd_options)?),
        None => None,
    };
    let mut progress = Progress::new(steps, Tee(Maybe(trace), Maybe(recorder)));
    let report = run.run_observed(&mut progress);
    progress.bar.finish_and_clear();
    let Tee(Maybe(trace), Maybe(recorder)) = progress.inner;
    if let (Some(trace), Some(path)) = (trace, &a.trace) {
        trace
            .finish()
            .with_context(|| format!("writing `{}`", path.display()))?;
    }
    // Written before the report is printed, reported after it.
    let recording = recorder.map(|r| r.finish(&report, &hyp));
    let recording = match recording {
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => {
            print_report(&report);
            return Err(e.into());
        }
        None => None,
    };
    let reasons = failures(&report);
    let passed = reasons.is_empty();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&SimJson {
                scenario: &run.name,
                hypotheses: &hyp,
                passed,
                reasons: &reasons,
                report: &report,
                recording: recording.as_ref(),
            })?
        );
    } else {
        print_report(&report);
        if passed {
            println!("result: PASSED: safe, no violations, every vehicle arrived");
        } else {
            println!("result: FAILED: {}", reasons.join("; "));
        }
        if let Some(r) = &recording {
            println!("recording: {}", r.describe());
        }
    }
    Ok(if passed {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}

fn print_hypotheses(name: &str, h: &Hypotheses, forced: bool) {
    let [r, big_r, rp, big_rp] = h.radii;
    println!(
        "Scenario `{name}`: r = {r} m, R = {} m, ε = {} m, r_p = {} m, R_p = {} m",
        num(big_r, 6),
        // ε bounds ‖q − p‖ (when certified): rounded up, as r_p is; R_p down.
        num_up(h.epsilon, 6),
        num_up(rp, 6),
        num_down(big_rp, 6)
    );
    let admitted = |which: Bound| h.bound == Bound::Best || h.bound == which;
    let show = |e: Option<Real>, which: Bound| match e {
        None => "not certified".to_owned(),
        Some(e) if admitted(which) => format!("= {} m", num_up(e, 6)),
        Some(e) => format!(
            "= {} m (not used: the scenario's bound is {})",
            num_up(e, 6),
            match h.bound {
                Bound::Peak => "the peak certificate",
                _ => "Prop. 3",
            }
        ),
    };
    let classes = h
        .certified_epsilon
        .iter()
        .zip(&h.certificates)
        .zip(&h.bounds);
    for (((class, e), (_, by)), (_, b)) in classes {
        match (e, by) {
            // An upper bound: printed rounded up. Prop. 3 is the paper's rule, and
            // goes unnamed; the other certificates are named.
            (Some(e), Some(source)) if *source != EpsilonSource::Prop3 => println!(
                "  class `{class}`: certified ε = {} m, by {}",
                num_up(*e, 6),
                source.label()
            ),
            (Some(e), _) => println!("  class `{class}`: certified ε = {} m", num_up(*e, 6)),
            (None, _) => println!(
                "  class `{class}`: gains not certified by {}",
                match h.bound {
                    Bound::Prop3 => "Prop. 3",
                    Bound::Peak => "the peak certificate",
                    Bound::Best => "any certificate",
                    Bound::Invariant => "the invariant set",
                }
            ),
        }
        // Every certified bound beside the one used, and the reversal limit.
        println!(
            "    Prop. 3: ε {}; peak certificate: ε_pp {}; held loop's peak certificate: ε_h \
             {}; reversal limit ω²/(μ − Δ) = {} m",
            show(b.prop3, Bound::Prop3),
            show(b.peak, Bound::Peak),
            show(b.held_peak, Bound::Peak),
            num(b.reversal_limit, 6)
        );
    }
    if h.guaranteed {
        println!("guarantee: Props. 3-4 apply: no two vehicles can come closer than r");
        for a in &h.assumptions {
            println!("  assuming {a}");
        }
    } else {
        println!("guarantee: NOT certified:");
        for why in h.not_certified.iter().chain(&h.violations) {
            println!("  - {why}");
        }
        if forced && !h.violations.is_empty() {
            println!("  (running anyway: --force)");
        }
    }
    println!();
}

fn print_report(r: &RunReport) {
    let mut t = Table::with_header(&["metric", "value", "where"]);
    t.row(&["controller", &r.controller, ""]);
    t.row(&[
        "simulated",
        &format!(
            "{} s, {} steps, {} planner substeps",
            num(r.time, 6),
            r.steps,
            r.planner_substeps
        ),
        "",
    ]);
    let pair = |p: &Option<tether_sim::PairAt>| match p {
        Some(p) => (
            format!("{} m", num(p.distance, 7)),
            format!(
                "vehicles {} and {} at t = {} s",
                p.vehicles.0,
                p.vehicles.1,
                num(p.time, 5)
            ),
        ),
        None => ("none within range".to_owned(), String::new()),
    };
    let (d, w) = pair(&r.min_vehicle_distance);
    t.row(&["min vehicle distance", &d, &w]);
    let (d, w) = pair(&r.min_virtual_distance);
    t.row(&["min virtual distance", &d, &w]);
    let worst = |name: &str, x: &Option<tether_sim::WorstAt>, unit: &str, t: &mut Table| {
        if let Some(x) = x {
            t.row(&[
                name,
                &format!(
                    "{} {unit} of {} ({}%)",
                    num(x.value, 6),
                    num(x.bound, 6),
                    num(100.0 * x.ratio, 4)
                ),
                &format!("vehicle {} at t = {} s", x.vehicle, num(x.time, 5)),
            ]);
        }
    };
    worst("max ‖q − p‖ vs ε", &r.worst_tracking, "m", &mut t);
    worst("max ‖q̇‖ vs v̄", &r.worst_speed, "m/s", &mut t);
    worst("max ‖u‖ vs μ", &r.worst_input, "m/s²", &mut t);
    t.row(&[
        "arrived",
        &format!("{} of {}", r.arrived, r.vehicles_count),
        &r.last_arrival
            .map_or(String::new(), |a| format!("last at t = {} s", num(a, 5))),
    ]);
    t.row(&[
        "deadlocked",
        &format!("{}", r.deadlocked.len()),
        &format!("{:?}", r.deadlocked),
    ]);
    if let Some(since) = r.clock_deadlock {
        t.row(&[
            "IV.2 clock deadlock",
            "every clock paused, nobody moving",
            &format!("since t = {} s", num(since, 5)),
        ]);
    }
    t.row(&["violations", &r.violation_count.to_string(), ""]);
    print!("{}", t.render());
    for v in r.violations.iter().take(10) {
        println!("  - {}", v.describe());
    }
    if r.vehicles_count <= 12 {
        let mut v = Table::with_header(&[
            "vehicle",
            "class",
            "arrival (s)",
            "final error (m)",
            "max ‖q − p‖ (m)",
            "max ‖q̇‖ (m/s)",
            "max ‖u‖ (m/s²)",
        ]);
        for (i, x) in r.vehicles.iter().enumerate() {
            v.row(&[
                i.to_string(),
                x.class.clone(),
                x.arrival_time.map_or("-".into(), |a| num(a, 5)),
                num(x.final_goal_error, 4),
                num(x.max_tracking_error, 4),
                num(x.max_speed, 4),
                num(x.max_input, 4),
            ]);
        }
        println!();
        print!("{}", v.render());
    }
}
