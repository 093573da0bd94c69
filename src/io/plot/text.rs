//! Subscripts in SVG text. plotters writes a label as it is given, so a
//! label marks a subscript as `_{…}` and [`subscripts`] turns the rendered
//! SVG's marks into `<tspan>`s, smaller and lowered by `dy`. That needs only
//! the plain letters every font has, drawn in the viewer's own sans-serif:
//! the crate embeds no font (the SVG backend writes `<text>` elements and
//! estimates their width without one), and Unicode has no subscript A or U
//! (ᵩ is in few fonts).

/// A subscript's size and drop, as fractions of its text's font size.
const SIZE: f64 = 0.7;
const DROP: f64 = 0.3;

/// `svg` with every `_{…}` inside a `<text>` element drawn as a subscript.
///
/// `<text …>σ_{A}·U/σ_{U}</text>` becomes `σ`, a smaller `A` lowered by
/// `dy`, `·U/σ` raised back, and a smaller, lowered `U`.
pub(super) fn subscripts(svg: String) -> String {
    if !svg.contains("_{") {
        return svg;
    }
    let mut out = String::with_capacity(svg.len() + 256);
    let mut rest = svg.as_str();
    while let Some(at) = rest.find("<text") {
        let (before, tail) = rest.split_at(at);
        out.push_str(before);
        let (Some(open_end), Some(close)) = (tail.find('>'), tail.find("</text>")) else {
            out.push_str(tail);
            return out;
        };
        let open = &tail[..=open_end];
        let content = &tail[open_end + 1..close];
        out.push_str(open);
        let size = attribute(open, "font-size")
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(12.0);
        out.push_str(&rich(content, size));
        rest = &tail[close..];
    }
    out.push_str(rest);
    out
}

/// The value of attribute `name` in an opening tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let from = tag.find(&key)? + key.len();
    let len = tag[from..].find('"')?;
    Some(&tag[from..from + len])
}

/// Text content with its `_{…}` marks as lowered `<tspan>`s of a font
/// `size` px high; every run after a subscript is raised back.
fn rich(content: &str, size: f64) -> String {
    let drop = format!("{:.1}", DROP * size);
    let small = format!("{:.1}", SIZE * size);
    let mut out = String::new();
    let mut rest = content;
    let mut lowered = false;
    while let Some(at) = rest.find("_{") {
        let Some(len) = rest[at + 2..].find('}') else {
            break;
        };
        let (run, sub) = (&rest[..at], &rest[at + 2..at + 2 + len]);
        push_run(&mut out, run, &mut lowered, &drop);
        if !lowered {
            out.push_str(&format!(
                "<tspan dy=\"{drop}\" font-size=\"{small}\">{sub}</tspan>"
            ));
        } else {
            out.push_str(&format!("<tspan font-size=\"{small}\">{sub}</tspan>"));
        }
        lowered = true;
        rest = &rest[at + 3 + len..];
    }
    push_run(&mut out, rest, &mut lowered, &drop);
    out
}

/// Appends a run of normal text, raised back first if the text before it
/// was a subscript.
fn push_run(out: &mut String, run: &str, lowered: &mut bool, drop: &str) {
    if run.is_empty() {
        return;
    }
    if *lowered {
        out.push_str(&format!("<tspan dy=\"-{drop}\">{run}</tspan>"));
        *lowered = false;
    } else {
        out.push_str(run);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_become_lowered_tspans_and_the_rest_is_untouched() {
        let svg = r#"<svg><text x="1" font-size="20">σ_{A}·U/σ_{U} (k = 1)</text><text font-size="10">a_b</text></svg>"#;
        let out = subscripts(svg.to_string());
        assert_eq!(
            out,
            r#"<svg><text x="1" font-size="20">σ<tspan dy="6.0" font-size="14.0">A</tspan><tspan dy="-6.0">·U/σ</tspan><tspan dy="6.0" font-size="14.0">U</tspan><tspan dy="-6.0"> (k = 1)</tspan></text><text font-size="10">a_b</text></svg>"#
        );
        assert!(roxmltree::Document::parse(&out).is_ok());
        let plain = "<svg><text>x</text></svg>".to_string();
        assert_eq!(subscripts(plain.clone()), plain);
    }

    #[test]
    fn a_subscript_at_the_end_needs_no_raising_back() {
        assert_eq!(
            rich("σ_{U}", 10.0),
            r#"σ<tspan dy="3.0" font-size="7.0">U</tspan>"#
        );
    }
}
