//! `report.md`: the report for review in a repository (the plots are in
//! `report.html`; Markdown names each).

use super::derive::Certification;
use super::page::{Block, blocks};

/// A table cell: pipes and line breaks escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The report as Markdown.
pub fn markdown(c: &Certification) -> String {
    render(&blocks(c))
}

/// Blocks as Markdown (shared with the reproduction report).
pub(crate) fn render(blocks: &[Block]) -> String {
    let mut out = String::new();
    let mut figures = 0;
    for b in blocks.iter().cloned() {
        match b {
            Block::Heading(level, text) => {
                out.push_str(&format!("{} {text}\n\n", "#".repeat(level as usize)));
            }
            Block::Paragraph(text) => out.push_str(&format!("{text}\n\n")),
            Block::List(items) => {
                for i in items {
                    out.push_str(&format!("- {}\n", i.replace('\n', " ")));
                }
                out.push('\n');
            }
            Block::Table(header, rows) => {
                let line = |cells: &[String]| {
                    format!(
                        "| {} |\n",
                        cells
                            .iter()
                            .map(|c| cell(c))
                            .collect::<Vec<_>>()
                            .join(" | ")
                    )
                };
                out.push_str(&line(&header));
                out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
                for r in rows {
                    out.push_str(&line(&r));
                }
                out.push('\n');
            }
            Block::Code(lang, text) => {
                out.push_str(&format!("```{lang}\n{}", text));
                if !text.ends_with('\n') {
                    out.push('\n');
                }
                out.push_str("```\n\n");
            }
            Block::Figure(_, caption) => {
                figures += 1;
                out.push_str(&format!(
                    "*Figure {figures} (in report.html): {caption}*\n\n"
                ));
            }
            Block::Links(links) => {
                for (href, text, rest) in links {
                    out.push_str(&format!("- [{text}]({href}){}\n", rest.replace('\n', " ")));
                }
                out.push('\n');
            }
            Block::Verdict(certified, summary) => {
                out.push_str(&format!(
                    "> **{}** {summary}\n\n",
                    if certified { "✅" } else { "❌" }
                ));
            }
        }
    }
    out
}
