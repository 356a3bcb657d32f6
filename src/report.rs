//! A report as a list of blocks, written as Markdown and as one
//! self-contained HTML page (figures linked, not embedded): the pipeline's
//! `report.md` and `report.html` say the same thing.

use std::fmt::Write as _;

/// A piece of a report.
#[derive(Clone, Debug)]
pub enum Block {
    /// A heading of level 1 to 3.
    Heading(u8, String),
    /// A paragraph; `code` spans between backticks.
    Paragraph(String),
    /// Preformatted text.
    Code(String),
    /// A table: the header, then the rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// Figures side by side: (caption, relative path).
    Figures(Vec<(String, String)>),
    /// Links, one per line: (text, relative path).
    Links(Vec<(String, String)>),
}

/// A report.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Its blocks, in order.
    pub blocks: Vec<Block>,
}

impl Report {
    /// Appends `b`.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// The report as Markdown (GitHub flavour: pipe tables).
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let _ = writeln!(s, "{} {text}\n", "#".repeat(usize::from(*level).max(1)));
                }
                Block::Paragraph(text) => {
                    let _ = writeln!(s, "{text}\n");
                }
                Block::Code(text) => {
                    let _ = writeln!(s, "```text\n{}\n```\n", text.trim_end());
                }
                Block::Table(header, rows) => {
                    let cell = |c: &String| c.replace('|', "\\|");
                    let _ = writeln!(
                        s,
                        "| {} |",
                        header.iter().map(cell).collect::<Vec<_>>().join(" | ")
                    );
                    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
                    for r in rows {
                        let _ = writeln!(
                            s,
                            "| {} |",
                            r.iter().map(cell).collect::<Vec<_>>().join(" | ")
                        );
                    }
                    s.push('\n');
                }
                Block::Figures(figures) => {
                    for (caption, path) in figures {
                        let _ = writeln!(s, "![{caption}]({path})");
                    }
                    s.push('\n');
                }
                Block::Links(links) => {
                    for (text, path) in links {
                        let _ = writeln!(s, "- [{text}]({path})");
                    }
                    s.push('\n');
                }
            }
        }
        s
    }

    /// The report as one HTML page titled `title`.
    pub fn to_html(&self, title: &str) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\nbody {{ font-family: sans-serif; max-width: 1250px; margin: 2em auto; padding: 0 1em; color: #222; }}\ntable {{ border-collapse: collapse; margin: 1em 0; }}\nth, td {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }}\nth {{ background: #f0f0f0; }}\npre {{ background: #f6f6f6; padding: 0.8em; overflow-x: auto; }}\nfigure {{ display: inline-block; margin: 0.5em; }}\nfigure img {{ max-width: 100%; }}\nfigcaption {{ font-size: 0.9em; color: #555; }}\n</style>\n</head>\n<body>\n",
            escape(title)
        );
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let l = level.clamp(&1, &3);
                    let _ = writeln!(
                        s,
                        "<h{l} id=\"{}\">{}</h{l}>",
                        escape(&anchor(text)),
                        inline(text)
                    );
                }
                Block::Paragraph(text) => {
                    let _ = writeln!(s, "<p>{}</p>", inline(text));
                }
                Block::Code(text) => {
                    let _ = writeln!(s, "<pre>{}</pre>", escape(text.trim_end()));
                }
                Block::Table(header, rows) => {
                    s.push_str("<table>\n<tr>");
                    for h in header {
                        let _ = write!(s, "<th>{}</th>", inline(h));
                    }
                    s.push_str("</tr>\n");
                    for r in rows {
                        s.push_str("<tr>");
                        for c in r {
                            let _ = write!(s, "<td>{}</td>", inline(c));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</table>\n");
                }
                Block::Figures(figures) => {
                    s.push_str("<div>\n");
                    for (caption, path) in figures {
                        let _ = writeln!(
                            s,
                            "<figure><a href=\"{p}\"><img src=\"{p}\" alt=\"{c}\"></a><figcaption>{c}</figcaption></figure>",
                            p = escape(path),
                            c = escape(caption)
                        );
                    }
                    s.push_str("</div>\n");
                }
                Block::Links(links) => {
                    s.push_str("<ul>\n");
                    for (text, path) in links {
                        let _ = writeln!(
                            s,
                            "<li><a href=\"{}\">{}</a></li>",
                            escape(path),
                            inline(text)
                        );
                    }
                    s.push_str("</ul>\n");
                }
            }
        }
        s.push_str("</body>\n</html>\n");
        s
    }
}

/// The anchor of a heading, as GitHub makes it for Markdown and the HTML
/// page gives it as its id: lower case, spaces as hyphens, every other
/// character but letters, digits, `-` and `_` dropped ("Speed profile
/// (Figure 5)" is `speed-profile-figure-5`).
pub fn anchor(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .flat_map(char::to_lowercase)
        .collect()
}

impl Report {
    /// A line of links to every heading of `level` so far: the report's
    /// contents.
    pub fn contents(&self, level: u8) -> String {
        self.blocks
            .iter()
            .filter_map(|b| match b {
                Block::Heading(l, text) if *l == level => {
                    Some(format!("[{text}](#{})", anchor(text)))
                }
                _ => None,
            })
            .collect::<Vec<_>>()
            .join(" · ")
    }
}

/// `text` with &, <, > and " escaped for HTML.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c => s.push(c),
        }
    }
    s
}

/// `text` escaped, its `code` spans as <code> and its [text](href)
/// links as <a>.
fn inline(text: &str) -> String {
    let mut s = String::new();
    for (i, part) in text.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(s, "<code>{}</code>", escape(part));
        } else {
            s.push_str(&links(part));
        }
    }
    s
}

/// `text` escaped, its [text](href) links as <a>.
fn links(text: &str) -> String {
    let mut s = String::new();
    let mut rest = text;
    while let Some(open) = rest.find('[') {
        let Some(mid) = rest[open..].find("](").map(|m| open + m) else {
            break;
        };
        let Some(close) = rest[mid..].find(')').map(|c| mid + c) else {
            break;
        };
        s.push_str(&escape(&rest[..open]));
        let _ = write!(
            s,
            "<a href=\"{}\">{}</a>",
            escape(&rest[mid + 2..close]),
            escape(&rest[open + 1..mid])
        );
        rest = &rest[close + 1..];
    }
    s.push_str(&escape(rest));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_carry_every_block() {
        let mut r = Report::default();
        r.push(Block::Heading(1, "A <report>".into()));
        r.push(Block::Paragraph("see `db/` & more".into()));
        r.push(Block::Table(
            vec!["a".into(), "b|c".into()],
            vec![vec!["1".into(), "[r](x.json)".into()]],
        ));
        r.push(Block::Figures(vec![("fig".into(), "f.svg".into())]));
        r.push(Block::Code("x < y\n".into()));
        let md = r.to_markdown();
        assert!(md.starts_with("# A <report>\n"));
        assert!(md.contains("| a | b\\|c |\n|---|---|\n| 1 | [r](x.json) |"));
        assert!(md.contains("![fig](f.svg)"));
        let html = r.to_html("t");
        assert!(html.contains("<h1 id=\"a-report\">A &lt;report&gt;</h1>"));
        assert_eq!(
            anchor("Speed profile (Figure 5) and the Coons model"),
            "speed-profile-figure-5-and-the-coons-model"
        );
        assert_eq!(r.contents(1), "[A <report>](#a-report)");
        assert!(html.contains("<p>see <code>db/</code> &amp; more</p>"));
        assert!(html.contains("<td><a href=\"x.json\">r</a></td>"));
        assert!(html.contains("<img src=\"f.svg\" alt=\"fig\">"));
        assert!(html.contains("<pre>x &lt; y</pre>"));
        assert!(html.trim_end().ends_with("</html>"));
    }
}
