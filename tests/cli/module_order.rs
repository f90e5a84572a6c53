//! The files of each crate read bottom-up: no two of them import each other in a
//! circle (directly or around a longer loop), and the design crate's modules use
//! only the ones its table of contents (`design/src/lib.rs`) lists above them.
//!
//! A file's imports are the module paths it names outside comments and its test
//! module: `crate::a::b`, `super::a`, `self::a`, and a child's name `a::` from its
//! parent. A parent's `pub use child::X` counts too (a re-export is a use), so a
//! child that names its parent's items (`super::Item`) closes a circle; shared
//! types live in a module below both. The crate root's own items (the scalar type
//! `Real`) are the ground every file stands on: naming them is not an import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module's path inside its crate (`["engine", "geometry"]`; empty for the root).
type ModulePath = Vec<String>;

/// Every `.rs` file below `dir` (tests aside: `tests.rs` and `tests/`).
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("a source folder")
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            if name != "tests" {
                files(&path, out);
            }
        } else if name.ends_with(".rs") && name != "tests.rs" {
            out.push(path);
        }
    }
}

/// The module a file holds, from its path below the crate's `src/`.
fn module_of(src: &Path, file: &Path) -> ModulePath {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: ModulePath = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The code of a file: up to its test module, without comments.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The identifier path that starts at byte `at` of `s` (`a::b::C`), as segments.
fn path_at(s: &str, at: usize) -> Vec<String> {
    let rest = &s[at..];
    let end = rest
        .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
        .unwrap_or(rest.len());
    rest[..end]
        .split("::")
        .filter(|p| !p.is_empty())
        .map(str::to_owned)
        .collect()
}

/// The modules `code` (of module `me`) names, among `modules`.
fn imports(me: &ModulePath, code: &str, modules: &BTreeSet<ModulePath>) -> BTreeSet<ModulePath> {
    let mut named: Vec<ModulePath> = Vec::new();
    let bytes = code.as_bytes();
    let starts_word = |i: usize| {
        i == 0
            || !(bytes[i - 1].is_ascii_alphanumeric()
                || bytes[i - 1] == b'_'
                || bytes[i - 1] == b':')
    };
    for (i, _) in code.char_indices() {
        if !starts_word(i) {
            continue;
        }
        let path = path_at(code, i);
        if path.len() < 2 {
            continue;
        }
        let absolute = match path[0].as_str() {
            "crate" => path[1..].to_vec(),
            "self" => me
                .iter()
                .cloned()
                .chain(path[1..].iter().cloned())
                .collect(),
            "super" => {
                let ups = path.iter().take_while(|p| *p == "super").count();
                let base = &me[..me.len().saturating_sub(ups)];
                base.iter()
                    .cloned()
                    .chain(path[ups..].iter().cloned())
                    .collect()
            }
            child => {
                let mut own = me.clone();
                own.push(child.to_owned());
                if !modules.contains(&own) {
                    continue;
                }
                own.into_iter().chain(path[1..].iter().cloned()).collect()
            }
        };
        named.push(absolute);
    }
    named
        .into_iter()
        .filter_map(|path| {
            (1..=path.len())
                .rev()
                .map(|k| path[..k].to_vec())
                .find(|prefix| modules.contains(prefix))
        })
        .filter(|m| m != me)
        .collect()
}

/// The file graph of the crate whose sources are in `src`.
fn graph(src: &str) -> BTreeMap<ModulePath, BTreeSet<ModulePath>> {
    let src = Path::new(src);
    let mut all = Vec::new();
    files(src, &mut all);
    let texts: Vec<(ModulePath, String)> = all
        .iter()
        .map(|f| {
            (
                module_of(src, f),
                code(&std::fs::read_to_string(f).unwrap()),
            )
        })
        .collect();
    let modules: BTreeSet<ModulePath> = texts.iter().map(|(m, _)| m.clone()).collect();
    texts
        .iter()
        .map(|(m, text)| (m.clone(), imports(m, text, &modules)))
        .collect()
}

/// A circle of `graph`, if it has one (depth-first search).
fn circle(graph: &BTreeMap<ModulePath, BTreeSet<ModulePath>>) -> Option<Vec<ModulePath>> {
    fn visit(
        at: &ModulePath,
        graph: &BTreeMap<ModulePath, BTreeSet<ModulePath>>,
        state: &mut BTreeMap<ModulePath, bool>,
        stack: &mut Vec<ModulePath>,
    ) -> Option<Vec<ModulePath>> {
        state.insert(at.clone(), false);
        stack.push(at.clone());
        for next in &graph[at] {
            match state.get(next) {
                Some(false) => {
                    let from = stack.iter().position(|m| m == next).unwrap();
                    return Some(stack[from..].to_vec());
                }
                Some(true) => {}
                None => {
                    if let Some(c) = visit(next, graph, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(at.clone(), true);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if !state.contains_key(m)
            && let Some(c) = visit(m, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

fn shown(m: &ModulePath) -> String {
    if m.is_empty() {
        "<root>".to_owned()
    } else {
        m.join("::")
    }
}

#[test]
fn no_crate_has_an_import_circle_among_its_files() {
    for src in ["design/src", "sim/src", "verify/src", "reports/src", "src"] {
        let g = graph(src);
        assert!(g.len() > 5, "{src}: {} files", g.len());
        if let Some(c) = circle(&g) {
            let names: Vec<String> = c.iter().map(shown).collect();
            panic!("{src}: an import circle: {} → back", names.join(" → "));
        }
    }
}

#[test]
fn the_circle_check_finds_a_circle() {
    // Two files that name each other, and a child that names its parent's item.
    let modules: BTreeSet<ModulePath> = [vec![], vec!["a".to_owned()], vec!["b".to_owned()]]
        .into_iter()
        .collect();
    let a = imports(&vec!["a".to_owned()], "use crate::b::Thing;", &modules);
    let b = imports(&vec!["b".to_owned()], "use super::a::Other;", &modules);
    let root = imports(&vec![], "pub use a::Thing;", &modules);
    let g: BTreeMap<ModulePath, BTreeSet<ModulePath>> = [
        (vec!["a".to_owned()], a),
        (vec!["b".to_owned()], b),
        (vec![], root),
    ]
    .into_iter()
    .collect();
    assert!(circle(&g).is_some());
    let nested: BTreeSet<ModulePath> = [vec!["a".to_owned()], vec!["a".to_owned(), "c".to_owned()]]
        .into_iter()
        .collect();
    let child = imports(
        &vec!["a".to_owned(), "c".to_owned()],
        "use super::Item;",
        &nested,
    );
    assert!(child.contains(&vec!["a".to_owned()]), "{child:?}");
    let parent = imports(&vec!["a".to_owned()], "pub use c::Item;", &nested);
    assert!(
        parent.contains(&vec!["a".to_owned(), "c".to_owned()]),
        "{parent:?}"
    );
}

#[test]
fn the_design_crate_uses_only_the_modules_its_table_lists_above() {
    let lib = std::fs::read_to_string("design/src/lib.rs").unwrap();
    // The table's module column, in order: `name` or [`name`], one or two a row.
    let order: Vec<String> = lib
        .lines()
        .filter(|l| {
            l.starts_with("//! | ") && !l.starts_with("//! | Stage") && !l.starts_with("//! |---")
        })
        .flat_map(|l| {
            let cell = l.split('|').nth(2).unwrap_or("").to_owned();
            cell.split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_owned)
                .collect::<Vec<_>>()
        })
        .collect();
    let g = graph("design/src");
    let top: BTreeSet<String> = g
        .keys()
        .filter(|m| m.len() == 1)
        .map(|m| m[0].clone())
        .collect();
    let listed: BTreeSet<String> = order.iter().cloned().collect();
    assert_eq!(
        listed, top,
        "every module of the design crate has its row, once"
    );
    assert_eq!(order.len(), listed.len(), "{order:?}");
    let rank = |name: &str| order.iter().position(|o| o == name).unwrap();
    for (m, uses) in &g {
        let Some(first) = m.first() else { continue };
        for used in uses {
            let Some(other) = used.first() else { continue };
            if other != first {
                assert!(
                    rank(other) < rank(first),
                    "design: `{first}` uses `{other}`, which its table lists below it"
                );
            }
        }
    }
}
