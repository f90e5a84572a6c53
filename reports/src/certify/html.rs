//! `report.html`: one self-contained page (inline SVG and CSS, no scripts, no
//! network), readable on a phone (the plots scale to the screen's width) and
//! printable (no figure is split across pages).

use super::derive::Certification;
use super::page::{Block, blocks};

/// `s` escaped for HTML text and attributes.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Inline Markdown (`code`, **bold**) of an escaped text, as HTML.
fn inline(s: &str) -> String {
    let escaped = escape(s);
    let mut out = String::new();
    for (k, part) in escaped.split('`').enumerate() {
        if k % 2 == 1 {
            out.push_str(&format!("<code>{part}</code>"));
        } else {
            for (j, p) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    out.push_str(&format!("<strong>{p}</strong>"));
                } else {
                    out.push_str(p);
                }
            }
        }
    }
    out
}

const STYLE: &str = "\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;line-height:1.45;\
margin:0 auto;max-width:60rem;padding:0.8rem;color:#111;background:#fff}\
h1{font-size:1.5rem}h2{font-size:1.25rem;border-bottom:1px solid #ccc;margin-top:2rem}\
h3{font-size:1.05rem}\
.scroll{overflow-x:auto;-webkit-overflow-scrolling:touch}\
table{border-collapse:collapse;margin:0.5rem 0;font-size:0.9rem}\
th,td{border:1px solid #bbb;padding:0.25rem 0.45rem;text-align:left;vertical-align:top}\
th{background:#eee}\
code{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:0.88em;overflow-wrap:anywhere}\
pre{background:#f6f6f6;padding:0.6rem;overflow-x:auto;font-size:0.85rem}\
figure{margin:1rem 0;break-inside:avoid;page-break-inside:avoid}\
figure svg{width:100%;height:auto;max-width:800px;display:block}\
figcaption{font-size:0.88rem;color:#333}\
.verdict{padding:0.7rem 0.9rem;border-radius:0.3rem;font-weight:600;border:2px solid}\
.ok{background:#e6f3fa;border-color:#0072B2}.no{background:#fbeee6;border-color:#D55E00}\
@media print{body{max-width:none}a{color:inherit}.scroll{overflow:visible}}";

/// The report as one HTML page.
pub fn html(c: &Certification) -> String {
    render(
        &format!("Tether certification: {}", c.report.inputs.team.path),
        &blocks(c),
    )
}

/// Blocks as one HTML page titled `title` (shared with the reproduction report).
pub(crate) fn render(title: &str, blocks: &[Block]) -> String {
    let mut body = String::new();
    let mut figures = 0;
    for b in blocks.iter().cloned() {
        match b {
            Block::Heading(level, text) => {
                body.push_str(&format!("<h{level}>{}</h{level}>\n", inline(&text)));
            }
            Block::Paragraph(text) => body.push_str(&format!("<p>{}</p>\n", inline(&text))),
            Block::List(items) => {
                body.push_str("<ul>\n");
                for i in items {
                    body.push_str(&format!("<li>{}</li>\n", inline(&i)));
                }
                body.push_str("</ul>\n");
            }
            Block::Table(header, rows) => {
                body.push_str("<div class=\"scroll\"><table>\n<thead><tr>");
                for h in header {
                    body.push_str(&format!("<th scope=\"col\">{}</th>", inline(&h)));
                }
                body.push_str("</tr></thead>\n<tbody>\n");
                for r in rows {
                    body.push_str("<tr>");
                    for cell in r {
                        body.push_str(&format!("<td>{}</td>", inline(&cell)));
                    }
                    body.push_str("</tr>\n");
                }
                body.push_str("</tbody></table></div>\n");
            }
            Block::Code(_, text) => {
                body.push_str(&format!("<pre><code>{}</code></pre>\n", escape(&text)));
            }
            Block::Figure(svg, caption) => {
                figures += 1;
                // plotters writes a fixed width and height: keep its aspect and let
                // CSS scale it to the screen.
                let svg = svg.replacen(
                    "<svg ",
                    "<svg role=\"img\" preserveAspectRatio=\"xMidYMid meet\" ",
                    1,
                );
                body.push_str(&format!(
                    "<figure class=\"plot\" id=\"figure-{figures}\">\n{svg}\n<figcaption>Figure \
                     {figures}: {}</figcaption>\n</figure>\n",
                    inline(&caption)
                ));
            }
            Block::Links(links) => {
                body.push_str("<ul>\n");
                for (href, text, rest) in links {
                    body.push_str(&format!(
                        "<li><a href=\"{}\">{}</a>{}</li>\n",
                        escape(&href),
                        escape(&text),
                        inline(&rest)
                    ));
                }
                body.push_str("</ul>\n");
            }
            Block::Verdict(certified, summary) => {
                body.push_str(&format!(
                    "<p class=\"verdict {}\">{}</p>\n",
                    if certified { "ok" } else { "no" },
                    inline(&summary)
                ));
            }
        }
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta \
         name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_inline_marks_become_tags() {
        assert_eq!(escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        assert_eq!(
            inline("see `x < y` and **no**"),
            "see <code>x &lt; y</code> and <strong>no</strong>"
        );
    }
}
