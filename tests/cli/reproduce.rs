//! `tether reproduce`: the paper's comparison and its plots.

use serde_json::Value;

use crate::common::*;

#[test]
fn reproduce_writes_the_comparison_and_the_plots() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("repro");
    let (code, rows) = json(&["reproduce", "--out", arg(&out)]);
    // The paper and Tether differ in places; the command says so with exit 1.
    assert_eq!(code, 1);
    let rows = rows.as_array().expect("rows");
    let read = |file: &str| std::fs::read_to_string(out.join(file)).expect(file);
    // The JSON file holds exactly the rows printed, and the Markdown table each of
    // them, cell by cell.
    let saved: Value = serde_json::from_str(&read("paper-vs-tether.json")).expect("JSON");
    assert_eq!(saved.as_array(), Some(rows));
    let md = read("paper-vs-tether.md");
    for r in rows {
        let cell = |k: &str| r[k].as_str().unwrap_or_else(|| panic!("{k}: {r}"));
        let agrees = if r["agrees"].as_bool().expect("agrees") {
            "yes"
        } else {
            "**no**"
        };
        let line = format!(
            "| {} | {} | {} | {} | {agrees} | {} | {} |",
            cell("figure"),
            cell("quantity"),
            cell("paper"),
            cell("tether"),
            cell("tolerance"),
            cell("note")
        );
        assert!(md.lines().any(|l| l == line), "no table line {line}");
    }
    // The same comparison as a report: every table line in report.md, and
    // report.html self-contained, with the four plots inline.
    let report = read("report.md");
    for line in md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| where"))
    {
        assert!(report.lines().any(|l| l == line), "report.md lacks {line}");
    }
    let html = read("report.html");
    assert!(html.starts_with("<!DOCTYPE html>") && !html.contains("<script"));
    assert_eq!(html.matches("<figure class=\"plot\"").count(), 4);
    for title in [
        "Fig. 4(b)",
        "Fig. 5: minimum collision-free",
        "Table 1 #1",
        "Table 1 #2",
    ] {
        assert!(html.contains(title), "report.html: no `{title}`");
    }
    // Every point of Fig. 5 has its R_min: the bracket grows past 10 m where the
    // baseline needs it (up to the hard cap of 100 m).
    let fig5 = rows
        .iter()
        .filter(|r| r["figure"] == "Sec. VI, Fig. 5")
        .collect::<Vec<_>>();
    assert_eq!(fig5.len(), 4);
    assert!(fig5.iter().all(|r| r["agrees"] == true), "{fig5:?}");
    // Each plot is a whole SVG with its title, every curve on its canvas.
    let mut longest = Vec::new();
    for (file, title) in [
        (
            "fig4-distance.svg",
            "Fig. 4(b): distance between the two vehicles",
        ),
        (
            "fig5-rmin.svg",
            "Fig. 5: minimum collision-free sensing radius",
        ),
        ("table1-1-distance.svg", "Table 1 #1 (four corners)"),
        (
            "table1-2-distance.svg",
            "Table 1 #2 (concentric circles, IV.2 on)",
        ),
    ] {
        let svg = read(file);
        assert!(
            svg.starts_with("<svg ") && svg.trim_end().ends_with("</svg>"),
            "{file}"
        );
        assert!(svg.contains(title), "{file}: no title `{title}`");
        let size = |key: &str| -> f64 {
            let at = svg.find(&format!(" {key}=\"")).expect(key) + key.len() + 3;
            svg[at..svg[at..].find('"').unwrap() + at].parse().unwrap()
        };
        let (width, height) = (size("width"), size("height"));
        let curves: Vec<Vec<(f64, f64)>> = svg
            .split("<polyline")
            .skip(1)
            .map(|p| {
                let at = p.find("points=\"").expect("points") + 8;
                p[at..p[at..].find('"').unwrap() + at]
                    .split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').expect("x,y");
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect();
        for &(x, y) in curves.iter().flatten() {
            assert!(
                (0.0..=width).contains(&x) && (0.0..=height).contains(&y),
                "{file}: ({x}, {y}) off the {width}×{height} canvas"
            );
        }
        longest.push(curves.iter().map(Vec::len).max().unwrap_or(0));
    }
    assert!(longest[1] >= 2, "Fig. 5 has a curve");
    // The distance plots sample their runs alike: as many points a second of
    // simulated time, to one point, so the circles' curve ends where Assumption IV.2
    // stopped that run (8.6 s of 60 s).
    let run_time = |scenario: &str| {
        let (_, sim) = json(&["sim", scenario]);
        sim["report"]["time"].as_f64().expect("time")
    };
    let times = [
        run_time("scenarios/paper-swap.toml"),
        run_time("scenarios/four-corners.toml"),
        run_time("scenarios/concentric-circles.toml"),
    ];
    assert!(times[2] < 10.0, "the circles stop early: {times:?}");
    let counts = [longest[0], longest[2], longest[3]];
    let rate = counts[0] as f64 / times[0];
    assert!(rate > 10.0, "{counts:?} points over {times:?} s");
    for (n, t) in counts.iter().zip(times) {
        assert!(
            (*n as f64 - rate * t).abs() <= 1.0,
            "{counts:?} points over {times:?} s"
        );
    }
    let row = |q: &str| {
        rows.iter()
            .find(|r| r["quantity"].as_str().unwrap().starts_with(q))
            .unwrap_or_else(|| panic!("no row `{q}`"))
    };
    // The closest approach agrees, and is the one `tether sim` reports.
    let closest = row("time of closest approach, two-layer");
    assert_eq!(closest["agrees"], true);
    let (_, sim) = json(&["sim", "scenarios/paper-swap.toml"]);
    let t = sim["report"]["min_vehicle_distance"]["time"]
        .as_f64()
        .unwrap();
    assert_eq!(closest["tether"], format!("{t:.3} s").as_str());
    // The printed baseline collides, which the paper does not report.
    let base = row("stays above r = 0.3 m, baseline, printed");
    assert_eq!(base["agrees"], false);
    assert!(base["tether"].as_str().unwrap().starts_with("collision"));
    // Prop. 3 does not certify R = 0.35 m.
    assert_eq!(row("R = 0.35 m satisfies Prop. 3")["agrees"], false);
    assert_eq!(
        md.matches("\n| Sec. VI").count() + md.matches("\n| Table 1").count(),
        rows.len()
    );
}
