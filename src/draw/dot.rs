//! Graphviz DOT of a [`Diagram`], for those who have Graphviz: the same textbook labels, half
//! arrows as `lvee` heads, causal strokes as `tee` arrowheads and tails (`arrowhead=teelvee`
//! puts the stroke at the head, `arrowtail=tee` at the tail), culprits in red.

use phs_core::BondEnd;

use super::notation::{Diagram, Glyph};

/// A DOT string literal: quotes and backslashes escaped, line breaks as `\n` (any name is
/// valid DOT this way).
pub fn dot_str(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\r' => {}
            c if c.is_control() => q.push(' '),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// A DOT label of lines, each escaped ([`dot_str`]) and joined by DOT's `\n`.
pub fn dot_label(lines: &[&str]) -> String {
    let parts: Vec<String> = lines.iter().map(|l| dot_str(l)).map(|q| q[1..q.len() - 1].to_owned()).collect();
    format!("\"{}\"", parts.join("\\n"))
}

const RED: &str = "\"#c00000\"";

/// The DOT text.
pub fn render(d: &Diagram) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "digraph {} {{\n  rankdir=LR;\n  node [fontname=\"Helvetica\", shape=plaintext];\n  edge [fontname=\"Helvetica\", \
         fontsize=10];\n",
        dot_str(&d.title)
    ));
    if !d.problems.is_empty() {
        let lines: Vec<String> = d.problems.iter().map(|p| format!("causality: {p}")).collect();
        let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
        s.push_str(&format!("  labelloc=b;\n  fontcolor={RED};\n  label={};\n", dot_label(&refs)));
    }
    for n in &d.nodes {
        let mut attrs = Vec::new();
        match n.glyph {
            Glyph::Junction => {
                attrs.push(format!("label={}", dot_str(&n.lines[0])));
                if let Some(name) = n.lines.get(1) {
                    attrs.push(format!("xlabel={}", dot_str(name)));
                }
            }
            Glyph::Symbol => attrs.push(format!("label={}", dot_str(&n.lines[0]))),
            Glyph::Box => {
                let lines: Vec<&str> = n.lines.iter().map(String::as_str).collect();
                attrs.push("shape=box".to_owned());
                attrs.push(format!("label={}", dot_label(&lines)));
            }
        }
        if n.culprit {
            attrs.push(format!("fontcolor={RED}, color={RED}"));
        }
        s.push_str(&format!("  {} [{}];\n", dot_str(&n.name), attrs.join(", ")));
    }
    for b in &d.bonds {
        let head = if b.stroke == Some(BondEnd::Head) { "teelvee" } else { "lvee" };
        let tail = if b.stroke == Some(BondEnd::Tail) { "tee" } else { "none" };
        let mut attrs = vec![format!("dir=both, arrowhead={head}, arrowtail={tail}")];
        match &b.annotation {
            Some((e, f)) => attrs.push(format!("label={}", dot_label(&[e, f]))),
            None if d.numbers => attrs.push(format!("label={}", dot_str(&b.number.to_string()))),
            None => {}
        }
        if let Some(p) = &b.tail_port {
            attrs.push(format!("taillabel={}", dot_str(p)));
        }
        if let Some(p) = &b.head_port {
            attrs.push(format!("headlabel={}", dot_str(p)));
        }
        if b.culprit {
            attrs.push(format!("color={RED}, fontcolor={RED}"));
        }
        s.push_str(&format!(
            "  {} -> {} [{}];\n",
            dot_str(&d.nodes[b.from].name),
            dot_str(&d.nodes[b.to].name),
            attrs.join(", ")
        ));
    }
    for l in &d.signals {
        s.push_str(&format!(
            "  {} -> {} [style=dashed, arrowhead=normal, label={}];\n",
            dot_str(&d.nodes[l.from].name),
            dot_str(&d.nodes[l.to].name),
            dot_str(&l.label)
        ));
    }
    s.push_str("}\n");
    s
}
