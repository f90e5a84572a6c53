//! `tether reproduce`: the paper's Sec. VI (Fig. 4), Fig. 5 and Table 1 #1 and #2,
//! run as published by `tether_reports::reproduce`, each reported figure set beside
//! Tether's number. This file prints: the table, the Markdown and JSON files, the
//! plots.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use clap::Args;
use tether_reports::{
    CONCENTRIC, Comparison, FOUR_CORNERS, PAPER_SWAP, PAPER_SWAP_BASELINE, PAPER_SWAP_MATCHED,
    Reproduction, Shipped, reproduce,
};
use tether_verify::rrd::{RrdOptions, check_output_dir, record_scenario};

use crate::Outcome;
use crate::table::Table;

/// Arguments of `tether reproduce`.
#[derive(Debug, Args)]
#[command(after_long_help = "\
Writes to DIR: paper-vs-tether.md and .json (every figure the paper reports, its value,
Tether's, and whether they agree within the stated tolerance), fig4-distance.svg (the two
controllers' distance over time, log axis), fig5-rmin.svg (R_min against μ with the
Prop. 3 line), table1-1-distance.svg and table1-2-distance.svg (least distance over time),
and all of it as one report, report.md and report.html (self-contained, as `tether
certify` writes).

Exit codes: 0 every row agrees with the paper; 1 some do not (the table says which and
why); 2 bad input or an output that cannot be written.")]
pub struct ReproduceArgs {
    /// The output directory.
    #[arg(long, value_name = "DIR", default_value = "reproduce")]
    out: PathBuf,
    /// Print the comparison as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also write a Rerun recording of each paper scenario run (Sec. VI: the
    /// two-layer controller and both baselines; Table 1 #1 and #2) to this folder,
    /// as `<scenario>.rrd`.
    #[arg(long, value_name = "DIR")]
    rrd_dir: Option<PathBuf>,
    #[command(flatten)]
    rrd_how: crate::flags::RrdHow,
}

/// The paper's scenarios as `tether reproduce` runs them.
const RECORDED: [Shipped; 5] = [
    PAPER_SWAP,
    PAPER_SWAP_BASELINE,
    PAPER_SWAP_MATCHED,
    FOUR_CORNERS,
    CONCENTRIC,
];

/// Records every scenario of [`RECORDED`] in `dir`; one line each.
fn record_paper(dir: &Path, options: &RrdOptions) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    for shipped in RECORDED {
        let path = dir.join(shipped.name.replace(".toml", ".rrd"));
        let recorded = record_scenario(&shipped.scenario()?, &path, options)?;
        lines.push(format!("recording: {}", recorded.recording.describe()));
    }
    Ok(lines)
}

/// Writes each plot of the reproduction to its file in `out`.
fn write_figures(out: &Path, found: &Reproduction) -> Result<()> {
    for figure in tether_reports::reproduction_figures(found) {
        let path = out.join(figure.file);
        let svg = figure.svg.ok_or_else(|| {
            anyhow!(
                "nothing to plot in `{}`: no point has a value",
                path.display()
            )
        })?;
        std::fs::write(&path, svg).with_context(|| format!("cannot write `{}`", path.display()))?;
    }
    Ok(())
}

fn markdown(rows: &[Comparison]) -> String {
    let mut out = String::from(
        "# The paper reproduced by Tether\n\n\
         Every value on the right comes from a run of a shipped scenario; a row agrees only \
         within its stated tolerance.\n\n\
         | where | quantity | paper | Tether | agrees | tolerance | note |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.figure,
            r.quantity,
            r.paper,
            r.tether,
            if r.agrees { "yes" } else { "**no**" },
            r.tolerance,
            r.note
        ));
    }
    out
}

/// Runs `tether reproduce`.
pub fn run(a: ReproduceArgs) -> Result<Outcome> {
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create `{}`", a.out.display()))?;
    let rrd_options = a.rrd_how.options()?;
    if let Some(dir) = &a.rrd_dir {
        check_output_dir(dir)?;
    }
    let spinner =
        crate::spinner::Spinner::start("reproducing the paper: the runs and the comparisons");
    let found = reproduce()?;
    drop(spinner);
    write_figures(&a.out, &found)?;
    let rows = &found.comparisons;
    let json = serde_json::to_string_pretty(rows)?;
    let (report_md, report_html) = tether_reports::reproduction_report(&found);
    for (name, text) in [
        ("paper-vs-tether.json", format!("{json}\n")),
        ("paper-vs-tether.md", markdown(rows)),
        ("report.md", report_md),
        ("report.html", report_html),
    ] {
        let path = a.out.join(name);
        std::fs::write(&path, text)
            .with_context(|| format!("cannot write `{}`", path.display()))?;
    }
    if a.json {
        println!("{json}");
    } else {
        let mut t = Table::with_header(&["where", "quantity", "paper", "Tether", "agrees"]);
        for r in rows {
            t.row(&[
                r.figure.to_owned(),
                r.quantity.clone(),
                r.paper.clone(),
                r.tether.clone(),
                if r.agrees { "yes" } else { "NO" }.to_owned(),
            ]);
        }
        print!("{}", t.render());
        println!(
            "written: {} (with tolerances and notes), paper-vs-tether.json, fig4-distance.svg, \
             fig5-rmin.svg, table1-1-distance.svg, table1-2-distance.svg, and the same as a \
             report: report.md, report.html",
            a.out.join("paper-vs-tether.md").display()
        );
    }
    if let Some(dir) = &a.rrd_dir {
        for line in record_paper(dir, &rrd_options)? {
            if a.json {
                eprintln!("{line}");
            } else {
                println!("{line}");
            }
        }
    }
    let differ = found.disagreements();
    if differ == 0 {
        if !a.json {
            println!("result: every reported figure agrees");
        }
        Ok(Outcome::Certified)
    } else {
        if !a.json {
            println!(
                "result: {differ} of {} reported figures differ (see the notes)",
                rows.len()
            );
        }
        Ok(Outcome::NotCertified)
    }
}
