//! `tether certify`: a team's certification report (`tether_reports::certify_team`)
//! written as report.html, report.md and certificate.json, or a recorded
//! certificate re-derived (`--check`). This file reads the files, shows the
//! campaign's progress and prints the summary.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use tether_reports::{
    CertificateReport, CertifyInput, Decision, Progress, RecordableRun, TraceFile, certify_team,
};
use tether_verify::rrd::{LogRate, RrdOptions, check_output_dir, record_scenario};

use crate::Outcome;

/// Arguments of `tether certify`.
#[derive(Debug, Args)]
#[command(after_long_help = "\
Writes to DIR: report.html (one self-contained page: inline SVG plots, no scripts, readable \
on a phone, printable), report.md (for review in a repository), certificate.json (every \
claim with its numbers and the inputs verbatim; its JSON Schema is \
schemas/certificate.schema.json) and, unless --no-traces, traces/: a Rerun recording (20 \
samples per second) of the campaign's worst case (least distance), of the property search's \
case closest to breaking a guarantee, and of each --scenario, linked from both reports and \
listed in certificate.json.

The control rate: the certificates are for the loop that runs, the tracker (8) computed every \
h = 1/f and held in between, at f = --control-rate (default 1000 Hz, the rate of the \
simulations): Prop. 3 for gains and levels designed for Δ_d ≥ Δ + δ_h, and the held loop's peak \
certificate. The campaigns run at f. --continuous-time certifies the continuous-time loop \
instead (the paper's setting), which the 1 kHz simulations then only approximate.

The report: the inputs with their SHA-256 hashes, Tether's version and commit, the date and \
the seed; the design (gains, levels, (9), Prop. 3's ε and the peak certificate's ε_pp beside \
the reversal limit, the radii); every proof obligation with its verdict and margin, and what is \
assumed rather than checked; the evidence (a Monte Carlo campaign of the team, every vehicle \
swapping to the antipode of a circle with jittered starts and goals, and the scenarios given), \
with its worst margins and plots; the verdict and, for a team that is not certified, the fixes \
of inverse design under each certificate.

--check FILE re-derives every claim of a recorded certificate from its own inputs with this \
Tether, and names each one that no longer holds or an input whose hash changed.

Exit codes: 0 certified (or, with --check, every claim holds); 1 not certified (the report \
is still written; the reasons are printed) or a claim no longer holds; 2 bad input.")]
pub struct CertifyArgs {
    /// The team file (as for `tether design --config`).
    #[arg(value_name = "TEAM.toml", required_unless_present = "check")]
    team: Option<PathBuf>,
    /// The output directory (created if needed).
    #[arg(long, value_name = "DIR", required_unless_present = "check")]
    out: Option<PathBuf>,
    /// A scenario file (as for `tether sim`) to run as evidence; may be repeated.
    #[arg(long, value_name = "FILE")]
    scenario: Vec<PathBuf>,
    /// The campaign's seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
    /// The campaign's cases (0: no campaign).
    #[arg(long, value_name = "K", default_value_t = 200)]
    cases: u64,
    /// The property-test search's cases (`tether verify search` over the team's
    /// scenario; 0: none).
    #[arg(long, value_name = "K", default_value_t = 50)]
    property_cases: u64,
    /// Do not write the Rerun recordings of the worst cases to DIR/traces/.
    #[arg(long)]
    no_traces: bool,
    /// The rate f at which the tracker is computed and held, Hz: the
    /// certificates cover that held loop, and the campaigns run at it.
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    control_rate: f64,
    /// Certify continuous-time control (the paper's setting) instead of the
    /// held loop at --control-rate.
    #[arg(long, conflicts_with = "control_rate")]
    continuous_time: bool,
    /// Re-derive a recorded certificate.json and report every claim that changed.
    #[arg(long, value_name = "CERTIFICATE.json", conflicts_with_all = ["team", "out", "scenario", "seed", "cases", "property_cases", "no_traces", "control_rate", "continuous_time"])]
    check: Option<PathBuf>,
}

/// The most cases a certification runs (a campaign of more belongs to `tether
/// campaign`).
const MAX_CASES: u64 = 100_000;

/// The certification's progress on stderr (hidden when stderr is not a
/// terminal): a spinner while the proofs run, a bar with an ETA per batch of cases.
#[derive(Default)]
struct Bar(std::sync::Mutex<Option<indicatif::ProgressBar>>);

impl Bar {
    fn new() -> Self {
        Self::default()
    }

    /// Replaces the current line with a new one drawn from `template`.
    fn show(&self, template: &str, what: &str, length: Option<u64>) {
        let bar = indicatif::ProgressBar::with_draw_target(
            length,
            indicatif::ProgressDrawTarget::stderr(),
        );
        bar.set_style(indicatif::ProgressStyle::with_template(template).expect("a valid template"));
        bar.set_message(what.to_owned());
        if length.is_none() {
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
        }
        let mut current = self.0.lock().expect("not poisoned");
        if let Some(old) = current.replace(bar) {
            old.finish_and_clear();
        }
    }
}

impl Drop for Bar {
    /// A line left by a step that failed is cleared before the error prints.
    fn drop(&mut self) {
        self.finish();
    }
}

impl Progress for Bar {
    fn stage(&self, what: &str) {
        self.show("{spinner} {msg} {elapsed_precise}", what, None);
    }
    fn begin(&self, what: &str, cases: u64) {
        self.show(
            "{msg} {elapsed_precise} [{bar:30}] {pos}/{len} cases, ETA {eta}",
            what,
            Some(cases),
        );
    }
    fn advance(&self) {
        if let Some(bar) = &*self.0.lock().expect("not poisoned") {
            bar.inc(1);
        }
    }
    fn finish(&self) {
        if let Some(bar) = self.0.lock().expect("not poisoned").take() {
            bar.finish_and_clear();
        }
    }
}

fn read(path: &Path, what: &str) -> Result<String> {
    tether_design::read_input(path)
        .with_context(|| format!("cannot read the {what} `{}`", path.display()))
}

/// What `tether certify` writes into its output directory, in the order they
/// move into place: the certificate, which vouches for the rest, last.
const OUTPUT_ENTRIES: [&str; 4] = ["traces", "report.html", "report.md", "certificate.json"];

/// Runs `tether certify`.
pub fn run(a: CertifyArgs) -> Result<Outcome> {
    if let Some(path) = &a.check {
        return run_check(path);
    }
    let (Some(team), Some(out)) = (&a.team, &a.out) else {
        bail!("give a team file and --out DIR (or --check CERTIFICATE.json)")
    };
    if a.property_cases > MAX_CASES {
        bail!(
            "invalid `--property-cases` = {}: at most {MAX_CASES} (run larger searches with `tether verify search`)",
            a.property_cases
        );
    }
    if a.cases > MAX_CASES {
        bail!(
            "invalid `--cases` = {}: at most {MAX_CASES} (run larger campaigns with `tether campaign`)",
            a.cases
        );
    }
    if !a.control_rate.is_finite() || a.control_rate <= 0.0 {
        bail!(
            "invalid `--control-rate` = {}: the rate of the tracker must be a positive number \
             of Hz (or give --continuous-time)",
            a.control_rate
        );
    }
    let input = CertifyInput {
        team: (team.display().to_string(), read(team, "team file")?),
        scenarios: a
            .scenario
            .iter()
            .map(|p| Ok((p.display().to_string(), read(p, "scenario file")?)))
            .collect::<Result<_>>()?,
        seed: a.seed,
        cases: a.cases,
        property_cases: a.property_cases,
        control_rate: (!a.continuous_time).then_some(a.control_rate),
    };
    // Bad input is refused by `certify_team` before anything is written; a
    // `traces` that is a file is refused before the campaign runs.
    crate::output_dir::check_target(out)?;
    let traces = out.join("traces");
    // A build without Rerun writes no traces, and says so below.
    let record = !a.no_traces && cfg!(feature = "rerun");
    if record && traces.exists() && !traces.is_dir() {
        bail!(
            "`{}` is not a folder: remove it, choose another --out, or give --no-traces",
            traces.display()
        );
    }
    let bar = Bar::new();
    let mut found = certify_team(&input, &bar)?;
    // Written whole or not at all (see `output_dir`): certificate.json last.
    crate::output_dir::write_whole(out, &OUTPUT_ENTRIES, |stage| {
        if record {
            let traces = stage.join("traces");
            check_output_dir(&traces)?;
            bar.stage("recording the traces");
            found.report.traces = record_traces(&found.recordable, &traces)?;
            bar.finish();
        }
        let mut json = serde_json::to_string_pretty(&found.report)?;
        json.push('\n');
        for (name, text) in [
            ("report.html", tether_reports::html(&found)),
            ("report.md", tether_reports::markdown(&found)),
            ("certificate.json", json),
        ] {
            let path = stage.join(name);
            std::fs::write(&path, text)
                .with_context(|| format!("cannot write `{}`", out.join(name).display()))?;
        }
        Ok(())
    })?;
    print!("{}", summary(&found.report));
    println!(
        "written: {}, report.md, certificate.json",
        out.join("report.html").display()
    );
    if !found.report.traces.is_empty() {
        println!(
            "traces: {} Rerun recording(s) in {} (linked from the report)",
            found.report.traces.len(),
            traces.display()
        );
    } else if !a.no_traces && !cfg!(feature = "rerun") {
        println!(
            "traces: none (this tether was built without Rerun; rebuild it with the default \
             features, `cargo install --path .`, for the recordings of the worst cases)"
        );
    }
    Ok(if found.report.verdict.certified {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}

/// Samples per second of simulated time in a recording: every run of the shipped
/// examples stays well under a few MB.
const TRACE_RATE_HZ: tether_reports::Real = 20.0;

/// Records each run in `dir` (which [`check_output_dir`] accepted).
fn record_traces(runs: &[RecordableRun], dir: &Path) -> Result<Vec<TraceFile>> {
    let options = RrdOptions {
        rate: LogRate::Hz(TRACE_RATE_HZ),
        ..RrdOptions::default()
    };
    runs.iter()
        .map(|r| {
            let recorded = record_scenario(&r.scenario, &dir.join(&r.file), &options)?;
            Ok(TraceFile {
                file: r.file.clone(),
                run: r.run.clone(),
                samples: recorded.recording.samples,
                last_time: recorded.recording.last_time,
            })
        })
        .collect()
}

/// The report in a few lines.
fn summary(r: &CertificateReport) -> String {
    let mut s = format!("certify {}\n", r.inputs.team.path);
    let count = |d: Decision| r.obligations.iter().filter(|o| o.decision == d).count();
    let unneeded = r.obligations.iter().filter(|o| !o.needed).count();
    s.push_str(&format!(
        "obligations: {} certified, {} violated, {} inconclusive{}\n",
        count(Decision::Certified),
        count(Decision::Violated),
        count(Decision::Inconclusive),
        if unneeded > 0 {
            format!(" ({unneeded} not needed: another certificate of ε holds)")
        } else {
            String::new()
        }
    ));
    for c in &r.design.classes {
        s.push_str(&format!(
            "class {}: ε = {} ({})\n",
            c.name,
            c.epsilon.map_or("none certified".into(), |e| format!(
                "{} m",
                tether_design::directed(e, 7, tether_design::Rounding::Up)
            )),
            c.epsilon_from.as_deref().unwrap_or("no certificate holds")
        ));
    }
    match &r.evidence.campaign {
        Some(e) => {
            s.push_str(&format!(
                "campaign: {} cases (seed {}): {} passed, {} with violations, {} refused, {} errors",
                e.cases, r.inputs.seed, e.passed, e.violations, e.refused, e.errors
            ));
            if let Some(w) = e.worst.first() {
                s.push_str(&format!(
                    "; least distance {} m (r = {} m) in case {}",
                    tether_design::significant(w.value, 6),
                    w.limit,
                    w.case
                ));
            }
            s.push('\n');
        }
        None => s.push_str(&format!("{}\n", r.evidence.campaign_note)),
    }
    match &r.evidence.property {
        Some(e) => s.push_str(&format!(
            "property search: {} cases: {} passed, {} broke a property, {} refused\n",
            e.cases, e.passed, e.violations, e.refused
        )),
        None => s.push_str(&format!("{}\n", r.evidence.property_note)),
    }
    for e in &r.evidence.scenarios {
        s.push_str(&format!(
            "scenario {}: {}, {} violation(s)\n",
            e.path,
            if e.passed { "passed" } else { "did not pass" },
            e.violations
        ));
    }
    s.push_str(&format!("verdict: {}\n", r.verdict.summary));
    for reason in &r.verdict.reasons {
        s.push_str(&format!("  - {reason}\n"));
    }
    if !r.fixes.is_empty() {
        s.push_str("fixes (inverse design, see the report):\n");
        for f in &r.fixes {
            let what = match f.kind {
                tether_reports::FixKind::LeastSensingRadius => "least R",
                tether_reports::FixKind::LargestPlannerSpeed => "largest ρ",
                tether_reports::FixKind::LeastAccelBound => "least μ",
            };
            let value = f.value.map_or("none".to_owned(), |v| {
                let dir = if f.kind == tether_reports::FixKind::LargestPlannerSpeed {
                    tether_design::Rounding::Down
                } else {
                    tether_design::Rounding::Up
                };
                format!("{} {}", tether_design::directed(v, 6, dir), f.unit)
            });
            s.push_str(&format!(
                "  - {what} ({}{}): {value}\n",
                f.certificate,
                f.class
                    .as_ref()
                    .map_or(String::new(), |c| format!(", class {c}"))
            ));
        }
    }
    s
}

/// The reports `--check` renders again from the checked certificate and
/// compares, when they are beside it.
const RENDERED: [&str; 2] = ["report.md", "report.html"];

fn run_check(path: &Path) -> Result<Outcome> {
    let text = read(path, "certificate")?;
    let checked = tether_reports::check(&text, &path.display().to_string(), &Bar::new())?;
    let recorded = &checked.recorded;
    let mut differences = checked.differences.clone();
    // The reports beside it: rendered again from the certificate (its date
    // included) and compared whole, once every claim of the certificate holds.
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut reports = Vec::new();
    if differences.is_empty() {
        for name in RENDERED {
            let file = dir.join(name);
            match std::fs::read_to_string(&file) {
                Ok(text) => {
                    differences.extend(checked.report_difference(name, &text));
                    reports.push(name);
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot read `{}`", file.display()));
                }
            }
        }
    }
    if differences.is_empty() {
        println!(
            "check {}: every claim holds: re-derived from its inputs (hash {}), {} obligations, \
             verdict {}",
            path.display(),
            &recorded.inputs.hash[..16],
            recorded.obligations.len(),
            if recorded.verdict.certified {
                "certified"
            } else {
                "not certified"
            }
        );
        println!(
            "reports: {}",
            if reports.is_empty() {
                "none beside the certificate (only certificate.json was checked)".to_owned()
            } else {
                format!(
                    "{} rendered again from the certificate: identical",
                    reports.join(" and ")
                )
            }
        );
        if recorded.tether.version != env!("CARGO_PKG_VERSION") {
            println!(
                "note: written by Tether {}, checked with {}",
                recorded.tether.version,
                env!("CARGO_PKG_VERSION")
            );
        }
        Ok(Outcome::Certified)
    } else {
        println!(
            "check {}: FAILED: {} claim(s) no longer hold:",
            path.display(),
            differences.len()
        );
        for d in &differences {
            println!(
                "  - {}: recorded {}, derived {}",
                d.claim, d.recorded, d.derived
            );
        }
        Ok(Outcome::NotCertified)
    }
}
