//! Graphviz DOT of a [`Diagram`], for those who have Graphviz: the same textbook labels, half
//! arrows as `lvee` heads, causal strokes as `tee` arrowheads and tails (`arrowhead=teelvee`
//! puts the stroke at the head, `arrowtail=tee` at the tail), culprits in red.

use phs_core::BondEnd;

use super::notation::{Diagram, Glyph, PortKind};
use super::svg::xml;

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
    level(&mut s, d, "  ");
    s.push_str("}\n");
    s
}

/// The DOT node a bond or signal ends at, with its compass port: a cluster's port node
/// (`"ctrl.plant"`), a part box's signal port (`"ctrl":i0:w`), else the node.
fn end(d: &Diagram, n: usize, port: Option<&str>, signal: Option<bool>) -> String {
    let node = &d.nodes[n];
    match (node.glyph, port) {
        (Glyph::Cluster, Some(p)) if node.inner_port(p).is_some() => {
            let inside = node.inside.as_ref().expect("a cluster has an inside");
            dot_str(&inside.nodes[node.inner_port(p).unwrap_or(0)].name)
        }
        (Glyph::Box, Some(p)) => {
            let (list, tag, side) = match signal {
                Some(true) => (&node.signal_outputs, "o", "e"),
                Some(false) => (&node.signal_inputs, "i", "w"),
                None => return dot_str(&node.name),
            };
            match list.iter().position(|s| s == p) {
                Some(k) => format!("{}:{tag}{k}:{side}", dot_str(&node.name)),
                None => dot_str(&node.name),
            }
        }
        _ => dot_str(&node.name),
    }
}

/// One level: its nodes (an expanded part as a `subgraph cluster_…` holding its own level),
/// bonds and signals.
fn level(s: &mut String, d: &Diagram, indent: &str) {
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
            Glyph::Box if n.signal_inputs.is_empty() && n.signal_outputs.is_empty() => {
                let lines: Vec<&str> = n.lines.iter().map(String::as_str).collect();
                attrs.push("shape=box".to_owned());
                attrs.push(format!("label={}", dot_label(&lines)));
            }
            Glyph::Box => {
                // an HTML-like table: signal inputs on the left, outputs on the right
                let column = |list: &[String], tag: &str| -> String {
                    if list.is_empty() {
                        return String::new();
                    }
                    let rows: Vec<String> = list
                        .iter()
                        .enumerate()
                        .map(|(k, p)| {
                            format!(r#"<tr><td port="{tag}{k}"><font point-size="10">{}</font></td></tr>"#, xml(p))
                        })
                        .collect();
                    format!(r#"<td><table border="0" cellborder="0" cellspacing="0">{}</table></td>"#, rows.concat())
                };
                let main: Vec<String> = n.lines.iter().map(|l| xml(l)).collect();
                attrs.push("shape=box".to_owned());
                attrs.push(format!(
                    r#"label=<<table border="0" cellborder="0" cellspacing="0"><tr>{}<td>{}</td>{}</tr></table>>"#,
                    column(&n.signal_inputs, "i"),
                    main.join("<br/>"),
                    column(&n.signal_outputs, "o")
                ));
            }
            Glyph::Port => {
                let filled = n.port == Some(PortKind::Power);
                attrs.push(format!(
                    "shape=square, width=0.12, height=0.12, fixedsize=true, label=\"\", xlabel={}, style=filled, fillcolor={}",
                    dot_str(&n.lines[0]),
                    if filled { "black" } else { "white" }
                ));
            }
            Glyph::Cluster => {
                let Some(inside) = &n.inside else { continue };
                let lines: Vec<&str> = n.lines.iter().map(String::as_str).collect();
                s.push_str(&format!("{indent}subgraph {} {{\n", dot_str(&format!("cluster_{}", n.name))));
                let inner = format!("{indent}  ");
                s.push_str(&format!("{inner}label={};\n{inner}style=rounded;\n", dot_label(&lines)));
                if n.culprit {
                    s.push_str(&format!("{inner}color={RED};\n{inner}fontcolor={RED};\n"));
                }
                level(s, inside, &inner);
                s.push_str(&format!("{indent}}}\n"));
                continue;
            }
        }
        if n.culprit {
            attrs.push(format!("fontcolor={RED}, color={RED}"));
        }
        s.push_str(&format!("{indent}{} [{}];\n", dot_str(&n.name), attrs.join(", ")));
    }
    let clustered = |n: usize| d.nodes[n].glyph == Glyph::Cluster;
    for b in &d.bonds {
        let head = if b.stroke == Some(BondEnd::Head) { "teelvee" } else { "lvee" };
        let tail = if b.stroke == Some(BondEnd::Tail) { "tee" } else { "none" };
        let mut attrs = vec![format!("dir=both, arrowhead={head}, arrowtail={tail}")];
        match &b.annotation {
            Some((e, f)) => attrs.push(format!("label={}", dot_label(&[e, f]))),
            None if d.numbers => attrs.push(format!("label={}", dot_str(&b.number.to_string()))),
            None => {}
        }
        if let Some(p) = b.tail_port.as_ref().filter(|_| !clustered(b.from)) {
            attrs.push(format!("taillabel={}", dot_str(p)));
        }
        if let Some(p) = b.head_port.as_ref().filter(|_| !clustered(b.to)) {
            attrs.push(format!("headlabel={}", dot_str(p)));
        }
        if b.culprit {
            attrs.push(format!("color={RED}, fontcolor={RED}"));
        }
        s.push_str(&format!(
            "{indent}{} -> {} [{}];\n",
            end(d, b.from, b.tail_port.as_deref(), None),
            end(d, b.to, b.head_port.as_deref(), None),
            attrs.join(", ")
        ));
    }
    for l in &d.signals {
        s.push_str(&format!(
            "{indent}{} -> {} [style=dashed, arrowhead=normal, label={}];\n",
            end(d, l.from, l.from_port.as_deref(), Some(true)),
            end(d, l.to, l.to_port.as_deref(), Some(false)),
            dot_str(&l.label)
        ));
    }
}
