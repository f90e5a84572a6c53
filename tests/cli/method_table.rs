//! The method chapter's table from the equations to the code: every function and
//! obligation it names exists, and every equation and result of the method has a row.

use std::path::Path;

/// The table: the method chapter from its heading to the end.
fn table() -> String {
    let text = std::fs::read_to_string("docs/src/method.md").expect("the book");
    let at = text
        .find("## From the equations to the code")
        .expect("the method chapter has its table");
    text[at..].to_owned()
}

/// Every `.rs` file below `dir`, concatenated.
fn sources(dir: &Path) -> String {
    let mut out = String::new();
    for entry in std::fs::read_dir(dir).expect("a source folder") {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.push_str(&sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push_str(&std::fs::read_to_string(&path).unwrap());
        }
    }
    out
}

/// The backticked names of column `k` (0-based) of the table's rows.
fn column(table: &str, k: usize) -> Vec<String> {
    table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| equation") && !l.starts_with("|---"))
        .filter_map(|l| l.split(" | ").nth(k).map(str::to_owned))
        .flat_map(|cell| {
            cell.split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_owned)
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn every_function_the_method_table_names_exists() {
    let table = table();
    let crates = [
        ("tether_design", sources(Path::new("design/src"))),
        ("tether_sim", sources(Path::new("sim/src"))),
        ("tether_verify", sources(Path::new("verify/src"))),
    ];
    let named: Vec<String> = column(&table, 1)
        .into_iter()
        .chain(column(&table, 2).into_iter().filter(|n| n.contains("::")))
        .collect();
    assert!(named.len() > 20, "{named:?}");
    for name in named {
        let (krate, function) = name.split_once("::").expect("crate::name");
        let (_, source) = crates
            .iter()
            .find(|(c, _)| *c == krate)
            .unwrap_or_else(|| panic!("`{name}`: no crate {krate}"));
        let defined = [format!("fn {function}("), format!("fn {function}<")]
            .iter()
            .any(|d| source.contains(d.as_str()));
        assert!(defined, "`{name}` names no function of {krate}");
    }
}

#[test]
fn every_obligation_the_method_table_names_is_one_of_the_certificates() {
    let table = table();
    let verify = sources(Path::new("verify/src"));
    let obligations: Vec<String> = column(&table, 2)
        .into_iter()
        .filter(|n| !n.contains("::"))
        .collect();
    assert!(obligations.len() > 15, "{obligations:?}");
    for name in obligations {
        assert!(
            verify.contains(&format!("\"{name}\"")),
            "`{name}` is no obligation of the verify crate"
        );
    }
}

#[test]
fn every_equation_and_result_of_the_method_has_a_row() {
    let table = table();
    let firsts: Vec<&str> = table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("|---"))
        .filter_map(|l| l.split(" | ").next())
        .collect();
    let has = |needle: &str| firsts.iter().any(|c| c.contains(needle));
    for needle in [
        "(1)",
        "(2)",
        "(3)",
        "(4)",
        "(6)",
        "(7)",
        "(8)",
        "(9)",
        "(10)",
        "(11)",
        "Prop. 1",
        "Prop. 2",
        "Prop. 3",
        "Prop. 4",
        "Remark 3",
        "peak certificate",
        "sampled loop",
        "held loop",
    ] {
        assert!(has(needle), "no row for {needle}");
    }
}
