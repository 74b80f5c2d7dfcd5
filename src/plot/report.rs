//! `report.html`: one self-contained page (no script, no stylesheet or font fetched, every
//! figure inlined as SVG) with the run's summary tables, its manifest and its figures.

use super::chart::{Figure, Rgb};

/// The page's sections, in order: anchor, heading, and the colour of the bar beside the
/// heading (the browser test finds each section on the screenshot by it).
pub const SECTIONS: [(&str, &str, Rgb); 4] = [
    ("summary", "Summary", Rgb(192, 57, 43)),
    ("figures", "Figures", Rgb(39, 174, 96)),
    ("tables", "Tables", Rgb(142, 68, 173)),
    ("manifest", "Manifest", Rgb(243, 156, 18)),
];

/// A table for the page: its caption, header and rows (numbers shortened for reading; the CSV
/// files keep every digit).
pub struct HtmlTable {
    pub caption: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// What the page says of the run besides the figures.
pub struct ReportText {
    pub title: String,
    /// The answer first: a few sentences the summary opens with (what exceeds which limit and
    /// how often, what drives the risks, what failed), before any table.
    pub answers: Vec<String>,
    /// (key, value) facts shown first: the kind, the source directory, backend, counts.
    pub facts: Vec<(String, String)>,
    pub tables: Vec<HtmlTable>,
    /// The manifest, pretty-printed, or a sentence when the job writes none.
    pub manifest: String,
}

pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Significant digits of every number in the page's tables and sentences (the page says so).
pub const SIGNIFICANT_DIGITS: i32 = 4;

/// A number as the page writes it: whole numbers as they are; from 10,000 up to the unit
/// (all of the integer part: 140046, never 1.400e5 beside 606000); from 0.001 up with
/// `SIGNIFICANT_DIGITS` significant digits, trailing zeros kept (0.5906 beside 0.5880);
/// smaller in scientific notation with as many (3.688e-4).
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    let a = v.abs();
    if a >= 1e4 || v.fract() == 0.0 {
        return format!("{v:.0}");
    }
    if a < 1e-3 {
        return format!("{v:.*e}", (SIGNIFICANT_DIGITS - 1) as usize);
    }
    let decimals = (SIGNIFICANT_DIGITS - 1 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// A cell as read: a number as `number` writes it, text as it is.
fn cell(s: &str) -> String {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => number(v),
        _ => escape(s),
    }
}

fn table_html(t: &HtmlTable) -> String {
    let mut h = format!(
        "<table>\n<caption>{}</caption>\n<thead><tr>",
        escape(&t.caption)
    );
    for c in &t.header {
        h.push_str(&format!("<th>{}</th>", escape(c)));
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    // sobol.csv's and morris.csv's flagged rows are greyed, as in the figures.
    let flag = t.header.iter().position(|c| c == "flag");
    for r in &t.rows {
        let flagged = flag.and_then(|i| r.get(i)).is_some_and(|f| f != "ok");
        h.push_str(if flagged {
            "<tr class=\"flagged\">"
        } else {
            "<tr>"
        });
        for (i, c) in r.iter().enumerate() {
            if i == 0 {
                h.push_str(&format!("<th>{}</th>", escape(c)));
            } else {
                h.push_str(&format!("<td>{}</td>", cell(c)));
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
    h
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

fn heading(i: usize) -> String {
    let (id, title, colour) = SECTIONS[i];
    format!(
        "<section id=\"{id}\">\n<h2 style=\"border-left: 18px solid {}\">{title}</h2>\n",
        hex(colour)
    )
}

/// The SVG document without an XML declaration, ready to sit in HTML.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// The page. `figures` pairs each figure with its SVG text; `images` says which files sit
/// beside the page (linked under each figure).
pub fn report_html(text: &ReportText, figures: &[(&Figure, String)], images: &[&str]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", escape(&text.title)));
    h.push_str(
        "<style>\nbody { font-family: sans-serif; margin: 24px auto; max-width: 1400px; color: #222; }\n\
         h1 { font-size: 26px; } h2 { padding-left: 10px; margin-top: 36px; }\n\
         table { border-collapse: collapse; margin: 10px 0 24px; font-size: 13px; display: block; max-width: 100%; overflow-x: auto; }\n\
         caption { text-align: left; font-weight: bold; padding: 4px 0; }\n\
         th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: right; }\n\
         thead th { background: #f0f0f0; } tbody th { text-align: left; font-weight: normal; }\n\
         tr.flagged td, tr.flagged th { color: #999; }\n\
         figure { margin: 18px 0 30px; } figcaption { max-width: 1100px; font-size: 14px; }\n\
         svg { max-width: 100%; height: auto; border: 1px solid #eee; }\n\
         pre { background: #f7f7f7; padding: 10px; font-size: 12px; max-height: 480px; overflow: auto; }\n\
         nav a { margin-right: 14px; }\n</style>\n</head>\n<body>\n",
    );
    h.push_str(&format!("<h1>{}</h1>\n<nav>", escape(&text.title)));
    for (id, title, _) in SECTIONS {
        h.push_str(&format!("<a href=\"#{id}\">{title}</a>"));
    }
    h.push_str("</nav>\n");

    h.push_str(&heading(0));
    if !text.answers.is_empty() {
        h.push_str("<ul class=\"answers\">\n");
        for a in &text.answers {
            h.push_str(&format!("<li>{}</li>\n", escape(a)));
        }
        h.push_str("</ul>\n");
    }
    h.push_str(&format!(
        "<p>Numbers: {SIGNIFICANT_DIGITS} significant digits (whole numbers and those from \
         10,000 up to the unit, below 0.001 in scientific notation); the CSV files keep every \
         digit.</p>\n"
    ));
    h.push_str("<table>\n<tbody>\n");
    for (k, v) in &text.facts {
        h.push_str(&format!(
            "<tr><th>{}</th><td style=\"text-align:left\">{}</td></tr>\n",
            escape(k),
            escape(v)
        ));
    }
    h.push_str("</tbody></table>\n");
    if let Some(first) = text.tables.first() {
        h.push_str(&table_html(first));
    }
    h.push_str("</section>\n");

    h.push_str(&heading(1));
    h.push_str(&format!("<p>{} figure(s).", figures.len()));
    if !figures.is_empty() {
        h.push_str(" Contents: ");
        let links: Vec<String> = figures
            .iter()
            .map(|(f, _)| {
                format!(
                    "<a href=\"#fig-{}\">{}</a>",
                    escape(&f.name),
                    escape(&f.name)
                )
            })
            .collect();
        h.push_str(&links.join(", "));
    }
    h.push_str("</p>\n");
    for (fig, svg) in figures {
        h.push_str(&format!("<figure id=\"fig-{}\">\n", escape(&fig.name)));
        h.push_str(inline_svg(svg));
        h.push_str(&format!("\n<figcaption>{}", escape(&fig.caption)));
        let files: Vec<String> = images
            .iter()
            .map(|ext| format!("<a href=\"{0}.{ext}\">{0}.{ext}</a>", escape(&fig.name)))
            .collect();
        if !files.is_empty() {
            h.push_str(&format!(" Files: {}.", files.join(", ")));
        }
        h.push_str("</figcaption>\n</figure>\n");
    }
    h.push_str("</section>\n");

    h.push_str(&heading(2));
    if text.tables.len() <= 1 {
        h.push_str("<p>The summary above is the whole table of this run.</p>\n");
    }
    for t in text.tables.iter().skip(1) {
        h.push_str(&table_html(t));
    }
    h.push_str("</section>\n");

    h.push_str(&heading(3));
    h.push_str(&format!(
        "<pre>{}</pre>\n</section>\n",
        escape(&text.manifest)
    ));
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_numbers_shortened() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        // One rule for every number: 0.590616 beside 0.588 reads 0.5906 beside 0.5880;
        // 140046.3 beside 6.06e5 reads 140046 beside 606000.
        assert_eq!(
            (cell("0.590616"), cell("0.588")),
            ("0.5906".into(), "0.5880".into())
        );
        assert_eq!(
            (cell("140046.3"), cell("606000.5")),
            ("140046".into(), "606000".into())
        );
        assert_eq!(cell("338.619894349"), "338.6");
        assert_eq!(cell("42"), "42");
        assert_eq!(cell("ok"), "ok");
        assert_eq!(cell("0.00036881991275372616"), "3.688e-4");
        assert_eq!(cell("-0.0022332333030916324"), "-0.002233");
        assert_eq!(number(338.619894349), "338.6");
        assert_eq!(
            inline_svg("<?xml version=\"1.0\"?>\n<svg a=\"1\"/>"),
            "<svg a=\"1\"/>"
        );
    }

    #[test]
    fn every_section_is_written_once_in_order() {
        let text = ReportText {
            title: "t".into(),
            answers: vec!["an answer".into()],
            facts: vec![("kind".into(), "sweep".into())],
            tables: vec![],
            manifest: "{}".into(),
        };
        let html = report_html(&text, &[], &[]);
        let mut at = 0;
        for (id, _, _) in SECTIONS {
            let needle = format!("<section id=\"{id}\">");
            assert_eq!(html.matches(&needle).count(), 1, "{id}");
            let i = html.find(&needle).unwrap();
            assert!(i > at);
            at = i;
        }
        assert!(!html.contains("<script"));
        assert!(!html.contains("http://") && !html.contains("https://"));
    }
}
