//! A small document model rendered to Markdown and to self-contained HTML.

use std::fmt::Write;

/// A table: header and rows of already formatted cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Columns after the first are right-aligned (numbers).
    pub numeric: bool,
}

/// One block of a document.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    Heading(usize, String),
    Paragraph(String),
    /// Lines kept as they are (a Markdown quote in `.md`, a `<pre>`-free note in HTML).
    Note(String),
    Table(Table),
    /// An SVG figure: file name under `figures/`, caption, SVG text.
    Figure {
        file: String,
        caption: String,
        svg: String,
    },
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Markdown inline `code` and **bold** to HTML (enough for our own texts).
fn inline_html(s: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    for (i, part) in esc(s).split('`').enumerate() {
        if i > 0 {
            out += if code { "</code>" } else { "<code>" };
            code = !code;
        }
        let mut bold = false;
        for (j, p) in part.split("**").enumerate() {
            if j > 0 {
                out += if bold { "</b>" } else { "<b>" };
                bold = !bold;
            }
            out += p;
        }
    }
    out
}

pub fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "{} {t}\n", "#".repeat(*l));
            }
            Block::Paragraph(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::Note(t) => {
                for line in t.lines() {
                    let _ = writeln!(s, "> {line}");
                }
                s.push('\n');
            }
            Block::Table(t) => {
                let _ = writeln!(s, "| {} |", t.header.join(" | "));
                let align: Vec<&str> = (0..t.header.len())
                    .map(|i| if t.numeric && i > 0 { "---:" } else { "---" })
                    .collect();
                let _ = writeln!(s, "|{}|", align.join("|"));
                for r in &t.rows {
                    let _ = writeln!(s, "| {} |", r.join(" | "));
                }
                s.push('\n');
            }
            Block::Figure { file, caption, .. } => {
                let _ = writeln!(s, "![{caption}](figures/{file})\n\n*{caption}*\n");
            }
        }
    }
    s
}

pub fn html(title: &str, blocks: &[Block]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\n\
body{{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}}\n\
table{{border-collapse:collapse;margin:1em 0;font-size:0.85em}}\n\
th,td{{border:1px solid #ccc;padding:0.25em 0.5em}}th{{background:#f2f2f2}}\n\
td.n{{text-align:right;font-variant-numeric:tabular-nums}}\n\
blockquote{{color:#555;border-left:4px solid #ddd;margin:1em 0;padding:0.2em 1em}}\n\
figure{{margin:1.5em 0}}figcaption{{font-style:italic;color:#555}}\n\
code{{background:#f6f6f6;padding:0 0.2em}}\n</style></head><body>\n",
        esc(title)
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "<h{l}>{}</h{l}>", inline_html(t));
            }
            Block::Paragraph(t) => {
                let _ = writeln!(s, "<p>{}</p>", inline_html(t));
            }
            Block::Note(t) => {
                let _ = writeln!(
                    s,
                    "<blockquote>{}</blockquote>",
                    t.lines().map(inline_html).collect::<Vec<_>>().join("<br>")
                );
            }
            Block::Table(t) => {
                s += "<table><thead><tr>";
                for h in &t.header {
                    let _ = write!(s, "<th>{}</th>", inline_html(h));
                }
                s += "</tr></thead><tbody>\n";
                for r in &t.rows {
                    s += "<tr>";
                    for (i, c) in r.iter().enumerate() {
                        let class = if t.numeric && i > 0 {
                            " class=\"n\""
                        } else {
                            ""
                        };
                        let _ = write!(s, "<td{class}>{}</td>", inline_html(c));
                    }
                    s += "</tr>\n";
                }
                s += "</tbody></table>\n";
            }
            Block::Figure { caption, svg, .. } => {
                let body = svg.find("<svg").map(|i| &svg[i..]).unwrap_or(svg);
                let _ = writeln!(
                    s,
                    "<figure>{body}<figcaption>{}</figcaption></figure>",
                    esc(caption)
                );
            }
        }
    }
    s += "</body></html>\n";
    s
}
