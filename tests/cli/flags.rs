//! Advice names flags that exist: every `--flag` that an error, a warning, a
//! verdict's reason or a help text names is a flag of the command that prints it
//! (issue 23, item 7: `certify` advised "raise --budget" and has no `--budget`).
//!
//! The commands and their flags come from the binary's own `--help`, recursively;
//! the messages from the string literals of the library crates and the CLI, and
//! from the doc comments of the CLI's clap arguments (its help texts).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::common::tether;

/// Every command path (`""`, `"verify"`, `"verify certificate"`, ...) and its long
/// flags, as its `--help` lists them.
#[derive(Debug, Default)]
struct Table {
    flags: BTreeMap<String, BTreeSet<String>>,
}

impl Table {
    /// The commands, read from `tether --help` and every subcommand's `--help`.
    fn from_help() -> Self {
        let mut table = Self::default();
        let mut pending = vec![Vec::<String>::new()];
        while let Some(path) = pending.pop() {
            let out = tether().args(&path).arg("--help").output().expect("runs");
            let name = path.join(" ");
            assert!(
                out.status.success(),
                "`tether {name} --help`: {:?}",
                out.status
            );
            let text = String::from_utf8(out.stdout).expect("utf-8 help");
            let (flags, subcommands) = parse_help(&text);
            assert!(
                flags.contains("--help"),
                "`tether {name} --help` lists no flags: is the help's layout still clap's?"
            );
            table.flags.insert(name, flags);
            for sub in subcommands {
                let mut sub_path = path.clone();
                sub_path.push(sub);
                pending.push(sub_path);
            }
        }
        table
    }

    fn has(&self, command: &str, flag: &str) -> bool {
        self.flags.get(command).is_some_and(|f| f.contains(flag))
    }

    fn is_command(&self, command: &str) -> bool {
        self.flags.contains_key(command)
    }

    /// `command` and every command under it.
    fn subtree(&self, command: &str) -> Vec<String> {
        assert!(self.is_command(command), "no command `tether {command}`");
        self.flags
            .keys()
            .filter(|k| *k == command || k.starts_with(&format!("{command} ")))
            .cloned()
            .collect()
    }

    fn all(&self) -> Vec<String> {
        self.flags.keys().cloned().collect()
    }
}

/// The long flags (`--name`, and `[aliases: --other]`) and the subcommands (but
/// `help`) of one `--help` page. Clap indents a flag's line by 2 (`  -h, --help`)
/// or 6 (`      --out <DIR>`) and its description by 10 or more, so a description
/// that happens to start with a flag is not read as one.
fn parse_help(text: &str) -> (BTreeSet<String>, Vec<String>) {
    let mut flags = BTreeSet::new();
    let mut subcommands = Vec::new();
    let mut section = "";
    for line in text.lines() {
        if !line.starts_with(' ') && line.ends_with(':') {
            section = line;
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        let item = line.trim_start();
        if section == "Commands:" && indent == 2 {
            let name = item.split_whitespace().next().unwrap_or("");
            if name != "help" && !name.is_empty() {
                subcommands.push(name.to_owned());
            }
        } else if item.starts_with('-') && (indent == 2 || indent == 6) {
            let head = item.split("  ").next().unwrap_or(item);
            flags.extend(
                head.split([',', ' '])
                    .filter_map(|w| w.strip_prefix("--"))
                    .map(|w| format!("--{}", flag_name(w))),
            );
        }
        if let Some((_, aliases)) = line.split_once("[aliases: ") {
            flags.extend(
                aliases
                    .split([',', ' ', ']'])
                    .filter_map(|w| w.strip_prefix("--"))
                    .map(|w| format!("--{}", flag_name(w))),
            );
        }
    }
    (flags, subcommands)
}

/// The leading `[a-z0-9-]` of `rest`, without a trailing `-`.
fn flag_name(rest: &str) -> &str {
    let end = rest
        .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
        .unwrap_or(rest.len());
    rest[..end].trim_end_matches('-')
}

/// A text the binary may print: a string literal (escapes resolved, a `\` line
/// continuation joined) or a block of `///` lines, each character with its line.
type Text = Vec<(char, usize)>;

/// A token of Rust source, as far as this scan needs.
#[derive(Debug)]
enum Token {
    Ident(String),
    Punct(char),
    Str(Text),
    /// One `///` line: its text and its line.
    Doc(String, usize),
}

/// The tokens of `source`: comments dropped but for `///` lines, strings
/// (normal, raw, byte, C) kept with their lines, char literals and lifetimes
/// told apart.
fn tokens(source: &str) -> Vec<Token> {
    let s: Vec<char> = source.chars().collect();
    let at = |i: usize| s.get(i).copied().unwrap_or('\0');
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < s.len() {
        let c = s[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && at(i + 1) == '/' {
            let end = s[i..]
                .iter()
                .position(|&c| c == '\n')
                .map_or(s.len(), |p| i + p);
            if at(i + 2) == '/' && at(i + 3) != '/' {
                out.push(Token::Doc(s[i + 3..end].iter().collect(), line));
            }
            i = end;
        } else if c == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < s.len() {
                if s[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if s[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(s[i] == '\n');
                    i += 1;
                }
            }
        } else if c == '"' {
            let (text, next, lines) = string(&s, i + 1, line);
            out.push(Token::Str(text));
            line = lines;
            i = next;
        } else if c == '\'' {
            i = if at(i + 1) == '\\' {
                // '\n', '\'', '\u{..}': past the escaped character, then to the quote.
                let mut j = i + 3;
                while j < s.len() && s[j] != '\'' {
                    j += 1;
                }
                j + 1
            } else if at(i + 2) == '\'' {
                i + 3
            } else {
                i + 1 // a lifetime or a label
            };
        } else if c.is_alphanumeric() || c == '_' {
            let start = i;
            while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
                i += 1;
            }
            let ident: String = s[start..i].iter().collect();
            let hashes = s[i..].iter().take_while(|&&c| c == '#').count();
            if matches!(ident.as_str(), "r" | "br" | "cr") && at(i + hashes) == '"' {
                let (text, next, lines) = raw_string(&s, i + hashes + 1, hashes, line);
                out.push(Token::Str(text));
                line = lines;
                i = next;
            } else if matches!(ident.as_str(), "b" | "c") && at(i) == '"' {
                let (text, next, lines) = string(&s, i + 1, line);
                out.push(Token::Str(text));
                line = lines;
                i = next;
            } else {
                out.push(Token::Ident(ident));
            }
        } else {
            out.push(Token::Punct(c));
            i += 1;
        }
    }
    out
}

/// The string whose text starts at `s[i]`: its text, the index past its closing
/// quote and the line there.
fn string(s: &[char], mut i: usize, mut line: usize) -> (Text, usize, usize) {
    let mut text = Vec::new();
    while i < s.len() && s[i] != '"' {
        if s[i] == '\\' {
            let e = s.get(i + 1).copied().unwrap_or('\0');
            i += 2;
            match e {
                'n' => text.push(('\n', line)),
                't' => text.push(('\t', line)),
                '\n' => {
                    line += 1;
                    while i < s.len() && s[i].is_whitespace() {
                        line += usize::from(s[i] == '\n');
                        i += 1;
                    }
                }
                'u' | 'x' | 'r' | '0' => {
                    while e == 'u' && i < s.len() && s[i] != '}' {
                        i += 1;
                    }
                    i += match e {
                        'u' => 1,
                        'x' => 2,
                        _ => 0,
                    };
                    text.push(('?', line));
                }
                other => text.push((other, line)),
            }
        } else {
            text.push((s[i], line));
            line += usize::from(s[i] == '\n');
            i += 1;
        }
    }
    (text, i + 1, line)
}

/// The raw string (`hashes` of `#`) whose text starts at `s[i]`.
fn raw_string(s: &[char], mut i: usize, hashes: usize, mut line: usize) -> (Text, usize, usize) {
    let mut text = Vec::new();
    while i < s.len() {
        let closes = s[i + 1..].iter().take_while(|&&c| c == '#').count() >= hashes;
        if s[i] == '"' && closes {
            return (text, i + 1 + hashes, line);
        }
        text.push((s[i], line));
        line += usize::from(s[i] == '\n');
        i += 1;
    }
    (text, i, line)
}

/// The texts of `source` that the binary may print: its string literals but for
/// those of `#[cfg(test)]` items, and, with `clap_docs`, the `///` blocks inside
/// the items that derive clap's `Parser`, `Args`, `Subcommand` or `ValueEnum`
/// (their fields' and variants' docs are the help texts).
fn texts(source: &str, clap_docs: bool) -> Vec<Text> {
    let toks = tokens(source);
    let punct = |i: usize, c: char| matches!(toks.get(i), Some(Token::Punct(p)) if *p == c);
    let ident = |i: usize, w: &str| matches!(toks.get(i), Some(Token::Ident(x)) if x == w);
    // The index past the item that starts at `i`: its braced body, or its `;`.
    let item_end = |mut i: usize| {
        let mut depth = 0usize;
        while i < toks.len() {
            match toks[i] {
                Token::Punct('{') => depth += 1,
                Token::Punct('}') => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        return i + 1;
                    }
                }
                Token::Punct(';') if depth == 0 => return i + 1,
                _ => {}
            }
            i += 1;
        }
        i
    };
    let mut out = Vec::new();
    let mut clap_until = 0; // tokens before this index are in a clap item's body
    let mut derives_clap = false;
    let mut doc: Text = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        if !matches!(toks[i], Token::Doc(..)) && !doc.is_empty() {
            out.push(std::mem::take(&mut doc));
        }
        match &toks[i] {
            Token::Punct('#')
                if punct(i + 1, '[')
                    && ident(i + 2, "cfg")
                    && punct(i + 3, '(')
                    && ident(i + 4, "test")
                    && punct(i + 5, ')') =>
            {
                i = item_end(i + 7);
                continue;
            }
            Token::Punct('#') if punct(i + 1, '[') && ident(i + 2, "derive") => {
                let close = (i..toks.len())
                    .find(|&j| punct(j, ']'))
                    .unwrap_or(toks.len());
                derives_clap |= (i..close).any(|j| {
                    ["Parser", "Args", "Subcommand", "ValueEnum"]
                        .iter()
                        .any(|w| ident(j, w))
                });
                i = close;
            }
            Token::Ident(w) if derives_clap && (w == "struct" || w == "enum") => {
                derives_clap = false;
                clap_until = item_end(i);
            }
            Token::Str(text) => out.push(text.clone()),
            Token::Doc(line_text, line) if clap_docs && i < clap_until => {
                if !doc.is_empty() {
                    doc.push((' ', *line));
                }
                doc.extend(line_text.chars().map(|c| (c, *line)));
            }
            _ => {}
        }
        i += 1;
    }
    if !doc.is_empty() {
        out.push(doc);
    }
    out
}

/// Tools whose flags a text may name: a flag after one of them (`cargo test
/// --release`) is theirs.
const OTHER_TOOLS: [&str; 7] = ["cargo", "mdbook", "rerun", "chromium", "pip", "git", "perf"];

/// Who a flag in a text belongs to.
#[derive(Debug, Clone, PartialEq)]
enum Owner {
    /// No command named before it in its sentence: the file decides.
    File,
    /// `tether <command>` named before it.
    Command(String),
    /// Another tool named before it.
    OtherTool,
}

/// The `--flag`s of a text, each with its line and its owner. A command named
/// (`tether verify certificate`, the longest run of words that is a command)
/// owns the flags after it to the end of its sentence (`. `, `; `, a blank line).
fn flags_in(text: &Text, table: &Table) -> Vec<(String, usize, Owner)> {
    let chars: Vec<char> = text.iter().map(|&(c, _)| c).collect();
    let at = |i: usize| chars.get(i).copied().unwrap_or('\0');
    let word_at = |i: usize, w: &str| {
        let starts = i == 0 || !(at(i - 1).is_alphanumeric() || "_-./:'".contains(at(i - 1)));
        starts
            && w.chars().enumerate().all(|(k, c)| at(i + k) == c)
            && at(i + w.chars().count()) == ' '
    };
    let mut out = Vec::new();
    let mut owner = Owner::File;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let sentence_ends = ((c == '.' || c == ';')
            && (at(i + 1).is_whitespace() || i + 1 == chars.len()))
            || (c == '\n' && at(i + 1) == '\n');
        if sentence_ends {
            owner = Owner::File;
        } else if word_at(i, "tether") {
            let mut path: Vec<String> = Vec::new();
            let mut j = i + "tether ".len();
            loop {
                let end = (j..=chars.len())
                    .find(|&k| {
                        !(at(k).is_ascii_lowercase() || at(k).is_ascii_digit() || at(k) == '-')
                    })
                    .unwrap_or(chars.len());
                let word: String = chars[j..end].iter().collect();
                let mut longer = path.clone();
                longer.push(word.clone());
                if word.is_empty() || !table.is_command(&longer.join(" ")) {
                    break;
                }
                path = longer;
                j = end;
                if at(j) != ' ' {
                    break;
                }
                j += 1;
            }
            owner = Owner::Command(path.join(" "));
            i = j;
            continue;
        } else if OTHER_TOOLS.iter().any(|w| word_at(i, w)) {
            owner = Owner::OtherTool;
        } else if c == '-'
            && at(i + 1) == '-'
            && at(i + 2).is_ascii_lowercase()
            && (i == 0 || !(at(i - 1).is_alphanumeric() || "-_!<".contains(at(i - 1))))
        {
            let rest: String = chars[i + 2..].iter().collect();
            let name = flag_name(&rest);
            out.push((format!("--{name}"), text[i].1, owner.clone()));
            i += 2 + name.len();
            continue;
        }
        i += 1;
    }
    out
}

/// The commands a flag with no command named before it must belong to: some of
/// them (`Any`) or each (`Every`).
#[derive(Debug)]
enum Scope {
    Any(Vec<String>),
    Every(Vec<String>),
}

/// Where the messages of `file` (relative to the workspace, with `/`) are printed,
/// after src/main.rs: a command's own file prints its command (or one of its
/// subcommands); the certification report is `certify`'s; the obligations'
/// reasons are printed by `certify` and by `verify certificate`, inverse design's
/// by `design inverse` and by `certify` (its fixes); any other library message,
/// and the CLI's shared files, by some command.
fn scope(file: &str, table: &Table) -> Scope {
    let own = [
        ("src/certify_cmd.rs", "certify"),
        ("src/design_cmd/", "design"),
        ("src/sim_cmd.rs", "sim"),
        ("src/campaign_cmd.rs", "campaign"),
        ("src/sweep_cmd.rs", "sweep"),
        ("src/reproduce_cmd.rs", "reproduce"),
        ("src/verify_cmd.rs", "verify"),
        ("src/verify_search_cmd.rs", "verify search"),
        ("src/bench_cmd.rs", "bench"),
        ("src/bench_campaign.rs", "bench campaign"),
        ("src/bench_rrd.rs", "bench rrd"),
        ("src/bench_search.rs", "bench search"),
    ];
    if let Some((_, command)) = own.iter().find(|(f, _)| file.starts_with(f)) {
        return Scope::Any(table.subtree(command));
    }
    if file.starts_with("reports/src/certify/") {
        return Scope::Every(vec!["certify".into()]);
    }
    // Inverse design: `tether design inverse`, and the fixes of a `tether certify`
    // report, which quote its reasons.
    if file == "design/src/inverse.rs" || file.starts_with("design/src/inverse/") {
        return Scope::Every(vec!["design inverse".into(), "certify".into()]);
    }
    // The obligations (verify/src/*.rs, not the property search or the traces):
    // `tether certify` decides them as `tether verify certificate` does.
    let obligation = file
        .strip_prefix("verify/src/")
        .is_some_and(|rest| !rest.contains('/'));
    if obligation {
        return Scope::Every(vec!["certify".into(), "verify certificate".into()]);
    }
    Scope::Any(table.all())
}

/// A flag that its command does not have: `file:line: --flag: what is missing`.
fn check(file: &str, source: &str, table: &Table) -> Vec<String> {
    let clap_docs = file.starts_with("src/");
    let mut out = Vec::new();
    for text in texts(source, clap_docs) {
        for (flag, line, owner) in flags_in(&text, table) {
            if ALLOWED.contains(&flag.as_str()) {
                continue;
            }
            let scope = match owner {
                Owner::OtherTool => continue,
                Owner::Command(command) => Scope::Every(vec![command]),
                Owner::File => scope(file, table),
            };
            let shown = |cs: &[String]| {
                cs.iter()
                    .map(|c| format!("`tether {c}`").replace("tether `", "tether`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            match scope {
                Scope::Any(cs) if !cs.iter().any(|c| table.has(c, &flag)) => out.push(format!(
                    "{file}:{line}: {flag}: a flag of none of {}",
                    shown(&cs)
                )),
                Scope::Every(cs) => {
                    let missing: Vec<String> =
                        cs.into_iter().filter(|c| !table.has(c, &flag)).collect();
                    if !missing.is_empty() {
                        out.push(format!(
                            "{file}:{line}: {flag}: not a flag of {}",
                            shown(&missing)
                        ));
                    }
                }
                Scope::Any(_) => {}
            }
        }
    }
    out
}

/// Flags named in messages that no `--help` lists, each for a reason. Keep it
/// tiny: a message that names a flag the command lacks is to be reworded.
const ALLOWED: [&str; 0] = [];

/// Every `*.rs` under `dir`, sorted.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("an entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs")
            // `#[cfg(test)] mod tests;`: test code, not messages.
            && path.file_name().is_some_and(|n| n != "tests.rs")
        {
            out.push(path);
        }
    }
}

#[test]
fn every_flag_a_message_names_is_a_flag_of_its_command() {
    let table = Table::from_help();
    for command in [
        "certify",
        "verify certificate",
        "verify search",
        "design inverse",
    ] {
        assert!(
            table.is_command(command),
            "no `tether {command}` in the help"
        );
    }
    assert!(table.has("verify certificate", "--budget"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "design/src", "sim/src", "verify/src", "reports/src"] {
        sources(&root.join(dir), &mut files);
    }
    let mut named = 0;
    let mut wrong = Vec::new();
    for path in &files {
        let file = path
            .strip_prefix(root)
            .expect("in the workspace")
            .to_string_lossy()
            .replace('\\', "/");
        let source = std::fs::read_to_string(path).expect("readable");
        named += texts(&source, file.starts_with("src/"))
            .iter()
            .map(|t| flags_in(t, &table).len())
            .sum::<usize>();
        wrong.extend(check(&file, &source, &table));
    }
    // The scan reads the messages at all (some 215 flags are named today).
    assert!(
        named > 150,
        "only {named} flags named in {} files",
        files.len()
    );
    assert!(
        wrong.is_empty(),
        "{} flags named that their command does not have:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

#[test]
fn the_scan_finds_a_planted_flag_that_does_not_exist() {
    let table = Table::from_help();
    let source = r###"
        /// Not a clap argument (`--not-scanned`): not a help text.
        fn advice(n: u64) -> String {
            // a comment naming --nothing is not a message
            let _ = ('"', '\'', 'x');
            let _ = "cargo test --release and perf record --call-graph: other tools";
            let _ = r#"a raw "string" naming --raw-missing"#;
            bail!("tether certify --check is fine; raise \
                   --budget-missing (or `tether verify certificate --budget`)");
            format!("undecided after {n} cells: raise --budget")
        }
        #[derive(Debug, Args)]
        struct Planted {
            /// A help text that names
            /// --doc-missing.
            x: bool,
        }
        #[cfg(test)]
        mod tests {
            const T: &str = "--test-only";
        }
    "###;
    let found = check("src/certify_cmd.rs", source, &table);
    let flags: Vec<&str> = found
        .iter()
        .map(|f| f.split(": ").nth(1).expect("file:line: flag: why"))
        .collect();
    assert_eq!(
        flags,
        [
            "--raw-missing",
            "--budget-missing",
            "--budget",
            "--doc-missing"
        ],
        "{found:#?}"
    );
    assert!(found[1].starts_with("src/certify_cmd.rs:9: "), "{found:#?}");
    assert!(
        found[3].starts_with("src/certify_cmd.rs:15: "),
        "{found:#?}"
    );
    // An obligation's reason reaches `tether certify` and `tether verify certificate`.
    let obligation = check("verify/src/planner.rs", source, &table);
    assert!(
        obligation
            .iter()
            .any(|f| f.contains(": --budget: not a flag of `tether certify`")),
        "{obligation:#?}"
    );
}
