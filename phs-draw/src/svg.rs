//! SVG of a laid-out [`Diagram`]: no Graphviz, no fonts needed to write it.
//!
//! Bonds are straight lines with a half arrow (the barb on the left of the power direction)
//! and the causal stroke across the end that receives the effort. Every part carries a
//! `class` (`node`, `bond`, `half-arrow`, `causal-stroke`, `signal`, …) and the element's
//! name in `data-name`, so tests and style sheets can find them; all text is XML-escaped.

use std::fmt::Write as _;

use phs_core::BondEnd;

use super::layout::{FONT, Layout, PORT_SIZE, Rect, SMALL, header, signal_columns, signal_port, text_width};
use super::notation::{Bond, Diagram, Glyph, Node, PortKind, Signal};

const RED: &str = "#c00000";
const INK: &str = "#000000";
const GREY: &str = "#555555";

/// Text and attribute values as XML: the five special characters escaped, characters that
/// XML 1.0 forbids (control characters) replaced by U+FFFD.
pub fn xml(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' | '\n' | '\r' => o.push(' '),
            c if c.is_control() || c == '\u{FFFE}' || c == '\u{FFFF}' => o.push('\u{FFFD}'),
            c => o.push(c),
        }
    }
    o
}

type P = (f64, f64);

fn add(a: P, b: P) -> P {
    (a.0 + b.0, a.1 + b.1)
}
fn mul(a: P, k: f64) -> P {
    (a.0 * k, a.1 * k)
}

/// Where the segment from `r`'s centre towards `to` leaves `r` (grown by `pad`).
fn clip(r: &Rect, to: P, pad: f64) -> P {
    let d = (to.0 - r.x, to.1 - r.y);
    let (hx, hy) = (r.w / 2.0 + pad, r.h / 2.0 + pad);
    let tx = if d.0.abs() > 1e-9 { hx / d.0.abs() } else { f64::INFINITY };
    let ty = if d.1.abs() > 1e-9 { hy / d.1.abs() } else { f64::INFINITY };
    let t = tx.min(ty).min(1.0);
    (r.x + d.0 * t, r.y + d.1 * t)
}

/// The centre of a label of size (w, h) placed `gap` beside point `at` in direction `n`.
fn beside(at: P, n: P, w: f64, h: f64, gap: f64) -> P {
    add(at, mul(n, gap + n.0.abs() * w / 2.0 + n.1.abs() * h / 2.0))
}

fn text(o: &mut String, class: &str, at: P, size: f64, color: &str, s: &str) {
    // baseline a third of the size below the centre: vertically centred without relying on
    // dominant-baseline, which not every renderer implements
    let _ = writeln!(
        o,
        r#"<text class="{class}" x="{:.1}" y="{:.1}" font-size="{size}" fill="{color}" text-anchor="middle">{}</text>"#,
        at.0,
        at.1 + size * 0.35,
        xml(s)
    );
}

fn line(o: &mut String, class: &str, a: P, b: P, color: &str, extra: &str) {
    let _ = writeln!(
        o,
        r#"<line class="{class}" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="1.5"{extra}/>"#,
        a.0, a.1, b.0, b.1
    );
}

/// `s` cut into lines of at most `width` columns at spaces (a word longer than that stays whole).
fn wrap(s: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in s.split(' ') {
        let last = lines.last_mut().expect("lines is never empty");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_owned());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

const FRAME: &str = "#f6f6f6";

/// The box a bond ends at: the node's, or for a cluster the square of its port `port`.
fn end(d: &Diagram, l: &Layout, n: usize, port: Option<&str>) -> Rect {
    let node = &d.nodes[n];
    if node.glyph == Glyph::Cluster
        && let (Some(j), Some(il)) = (port.and_then(|p| node.inner_port(p)), l.insides.get(&n))
    {
        return il.boxes[j];
    }
    l.boxes[n]
}

/// The box a signal ends at: a cluster's port square, the point of a part box's signal port,
/// else the node's box.
fn signal_end(d: &Diagram, l: &Layout, n: usize, port: Option<&str>, output: bool) -> Rect {
    let node = &d.nodes[n];
    if node.glyph == Glyph::Box
        && let Some(((x, y), _)) = port.and_then(|p| signal_port(node, &l.boxes[n], p, output))
    {
        return Rect { x, y, w: 0.0, h: 0.0 };
    }
    end(d, l, n, port)
}

/// One level of the drawing: its clusters (frame, then inside), bonds, signals and nodes.
fn body(o: &mut String, d: &Diagram, l: &Layout) {
    // the clusters' frames first (behind), each with its inside
    for k in 0..d.nodes.len() {
        cluster(o, d, l, k);
    }
    for (b, par) in d.bonds.iter().zip(parallels(&d.bonds)) {
        bond(o, d, l, b, par);
    }
    for s in &d.signals {
        signal(o, d, l, s);
    }
    for (k, (node, r)) in d.nodes.iter().zip(&l.boxes).enumerate() {
        node_glyph(o, l, k, node, r);
    }
}

/// Node `k` of `d` if it is an expanded part: its frame, its header, then its inside.
fn cluster(o: &mut String, d: &Diagram, l: &Layout, k: usize) {
    let node = &d.nodes[k];
    let (Some(inside), Some(il)) = (&node.inside, l.insides.get(&k)) else { return };
    let r = &l.boxes[k];
    let color = if node.culprit { RED } else { GREY };
    let _ = writeln!(o, r#"<g class="cluster" data-name="{}">"#, xml(&node.name));
    let _ = writeln!(
        o,
        r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="10" fill="{FRAME}" stroke="{color}" stroke-width="1.2"/>"#,
        r.x - r.w / 2.0,
        r.y - r.h / 2.0,
        r.w,
        r.h
    );
    let mut y = r.y - r.h / 2.0 + 6.0 + FONT / 2.0;
    for (i, s) in node.lines.iter().enumerate() {
        if i == 0 {
            text(o, "cluster-label", (r.x, y), FONT, if node.culprit { RED } else { INK }, s);
            y += FONT / 2.0 + 4.0 + SMALL / 2.0;
        } else {
            text(o, "cluster-type", (r.x, y), SMALL, color, s);
            y += SMALL + 4.0;
        }
    }
    debug_assert!(y <= r.y - r.h / 2.0 + header(node) + SMALL);
    let _ = writeln!(o, "</g>");
    body(o, inside, il);
}

/// A bond: its line, half arrow, causal stroke, number or annotation, and port names.
/// How far apart bonds between the same two nodes are drawn (px).
const PARALLEL_GAP: f64 = 22.0;

/// A bond's place among the bonds between the same two nodes: the `k`-th of `count`, and
/// whether it points the other way from the first of them.
#[derive(Clone, Copy)]
struct Parallel {
    k: usize,
    count: usize,
    reversed: bool,
}

/// Each bond's [`Parallel`], in one pass over the bonds (a drawing stays linear in its size).
fn parallels(bonds: &[Bond]) -> Vec<Parallel> {
    let key = |b: &Bond| (b.from.min(b.to), b.from.max(b.to));
    // per pair of nodes: how many bonds, and the first one's direction
    let mut groups: std::collections::HashMap<(usize, usize), (usize, (usize, usize))> =
        std::collections::HashMap::with_capacity(bonds.len());
    let mut out = Vec::with_capacity(bonds.len());
    for b in bonds {
        let g = groups.entry(key(b)).or_insert((0, (b.from, b.to)));
        out.push(Parallel { k: g.0, count: 0, reversed: g.1 != (b.from, b.to) });
        g.0 += 1;
    }
    for (p, b) in out.iter_mut().zip(bonds) {
        p.count = groups.get(&key(b)).map_or(1, |g| g.0);
    }
    out
}

fn bond(o: &mut String, d: &Diagram, l: &Layout, b: &Bond, par: Parallel) {
    let (ra, rb) = (end(d, l, b.from, b.tail_port.as_deref()), end(d, l, b.to, b.head_port.as_deref()));
    let (mut p1, mut p2) = (clip(&ra, (rb.x, rb.y), 3.0), clip(&rb, (ra.x, ra.y), 3.0));
    // bonds between the same two nodes (a field's coordinate and momentum on one junction) side
    // by side, PARALLEL_GAP apart, instead of on top of each other
    if par.count > 1 {
        let len = ((rb.x - ra.x).powi(2) + (rb.y - ra.y).powi(2)).sqrt().max(1e-9);
        // the perpendicular of the line between the centres, one way whichever the bond's direction
        let sign = if par.reversed { -1.0 } else { 1.0 };
        let n = (sign * (rb.y - ra.y) / len, -sign * (rb.x - ra.x) / len);
        let off = (par.k as f64 - (par.count - 1) as f64 / 2.0) * PARALLEL_GAP;
        (p1, p2) = (add(p1, mul(n, off)), add(p2, mul(n, off)));
    }
    let len = ((p2.0 - p1.0).powi(2) + (p2.1 - p1.1).powi(2)).sqrt().max(1e-9);
    let u = ((p2.0 - p1.0) / len, (p2.1 - p1.1) / len);
    // the barb's side: left of the power direction (above a bond drawn left to right)
    let nl = (u.1, -u.0);
    let nr = mul(nl, -1.0);
    let color = if b.culprit { RED } else { INK };
    let _ = writeln!(
        o,
        r#"<g class="bond{}" data-number="{}" data-from="{}" data-to="{}">"#,
        if b.culprit { " culprit" } else { "" },
        b.number,
        xml(&d.nodes[b.from].name),
        xml(&d.nodes[b.to].name)
    );
    line(o, "bond-line", p1, p2, color, "");
    let barb = add(add(p2, mul(u, -11.0)), mul(nl, 7.0));
    let _ = writeln!(
        o,
        r#"<polyline class="half-arrow" points="{:.1},{:.1} {:.1},{:.1}" fill="none" stroke="{color}" stroke-width="1.5"/>"#,
        p2.0, p2.1, barb.0, barb.1
    );
    if let Some(end) = b.stroke {
        let (at, name) = match end {
            BondEnd::Head => (p2, "head"),
            BondEnd::Tail => (p1, "tail"),
        };
        line(
            o,
            "causal-stroke",
            add(at, mul(nl, 8.0)),
            add(at, mul(nr, 8.0)),
            color,
            &format!(r#" data-end="{name}""#),
        );
    }
    let mid = mul(add(p1, p2), 0.5);
    match &b.annotation {
        Some((e, f)) => {
            // as in Karnopp–Margolis–Rosenberg: effort above (or left of) the bond, flow below
            let up = if nl.1 < -1e-6 || (nl.1.abs() <= 1e-6 && nl.0 < 0.0) { nl } else { nr };
            let down = mul(up, -1.0);
            text(o, "effort", beside(mid, up, text_width(e, SMALL), SMALL, 5.0), SMALL, color, e);
            text(o, "flow", beside(mid, down, text_width(f, SMALL), SMALL, 5.0), SMALL, color, f);
        }
        None if d.numbers => {
            let s = b.number.to_string();
            text(o, "bond-number", beside(mid, nr, text_width(&s, SMALL), SMALL, 5.0), SMALL, color, &s);
        }
        None => {}
    }
    let clustered = |n: usize| d.nodes[n].glyph == Glyph::Cluster;
    for (port, at, toward) in [
        (if clustered(b.from) { &None } else { &b.tail_port }, p1, u),
        (if clustered(b.to) { &None } else { &b.head_port }, p2, mul(u, -1.0)),
    ] {
        if let Some(p) = port {
            let pw = text_width(p, SMALL);
            let along = 4.0 + toward.0.abs() * pw / 2.0 + toward.1.abs() * SMALL / 2.0;
            let c = beside(add(at, mul(toward, along)), nr, pw, SMALL, 4.0);
            text(o, "port", c, SMALL, GREY, p);
        }
    }
    let _ = writeln!(o, "</g>");
}

/// A signal link: a dashed arrow with its label.
fn signal(o: &mut String, d: &Diagram, l: &Layout, s: &Signal) {
    let ra = signal_end(d, l, s.from, s.from_port.as_deref(), true);
    let rb = signal_end(d, l, s.to, s.to_port.as_deref(), false);
    // a part box's own port: the link leaves (enters) it sideways, clear of the box
    let boxed =
        |n: usize, port: &Option<String>| (d.nodes[n].glyph == Glyph::Box && port.is_some()).then(|| l.boxes[n]);
    let path = signal_path(&ra, &rb, boxed(s.from, &s.from_port), boxed(s.to, &s.to_port));
    let _ = writeln!(
        o,
        r#"<g class="signal" data-from="{}" data-to="{}">"#,
        xml(&d.nodes[s.from].name),
        xml(&d.nodes[s.to].name)
    );
    let extra = r#" stroke-dasharray="5,3" marker-end="url(#signal-arrow)""#;
    if let [p1, p2] = path[..] {
        line(o, "signal-line", p1, p2, GREY, extra);
    } else {
        let points: Vec<String> = path.iter().map(|p| format!("{:.1},{:.1}", p.0, p.1)).collect();
        let _ = writeln!(
            o,
            r#"<polyline class="signal-line" points="{}" fill="none" stroke="{GREY}" stroke-width="1.5"{extra}/>"#,
            points.join(" ")
        );
    }
    // the label beside the longest segment, on the side away from the box it enters
    let (p1, p2) = path
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by(|a, b| seg_len(*a).total_cmp(&seg_len(*b)))
        .unwrap_or((path[0], path[0]));
    let len = seg_len((p1, p2)).max(1e-9);
    let n = ((p2.1 - p1.1) / len, -(p2.0 - p1.0) / len);
    let mid = mul(add(p1, p2), 0.5);
    // on the side that keeps it out of the boxes at the two ends (a lane that hugs a box's side)
    let w = text_width(&s.label, SMALL);
    let ends: Vec<Rect> =
        [s.from, s.to].iter().filter(|&&k| d.nodes[k].glyph == Glyph::Box).map(|&k| l.boxes[k]).collect();
    let clear = |c: P| ends.iter().all(|r| (c.0 - r.x).abs() >= r.w / 2.0 || (c.1 - r.y).abs() >= r.h / 2.0);
    let here = beside(mid, n, w, SMALL, 4.0);
    let at = if clear(here) { here } else { beside(mid, mul(n, -1.0), w, SMALL, 4.0) };
    text(o, "signal-label", at, SMALL, GREY, &s.label);
    let _ = writeln!(o, "</g>");
}

fn seg_len((a, b): (P, P)) -> f64 {
    ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()
}

/// The points of a signal link from `ra` to `rb`: straight between two nodes; from a part
/// box's signal output (`from_box`) out to the right, and into a part box's input (`to_box`)
/// from the left, each through a short stub outside the box and square bends that keep off
/// the boxes, so that no arrow crosses a box and no label lands inside one.
fn signal_path(ra: &Rect, rb: &Rect, from_box: Option<Rect>, to_box: Option<Rect>) -> Vec<P> {
    const STUB: f64 = 14.0;
    if from_box.is_none() && to_box.is_none() {
        return vec![clip(ra, (rb.x, rb.y), 3.0), clip(rb, (ra.x, ra.y), 3.0)];
    }
    let a = if from_box.is_some() { (ra.x + STUB, ra.y) } else { (ra.x, ra.y) };
    let b = if to_box.is_some() { (rb.x - STUB, rb.y) } else { (rb.x, rb.y) };
    let boxes: Vec<Rect> = from_box.into_iter().chain(to_box).collect();
    let clear = |y: f64| boxes.iter().all(|r| y < r.y - r.h / 2.0 - 4.0 || y > r.y + r.h / 2.0 + 4.0);
    let corners = if a.0 <= b.0 {
        // onward to the right: straight unless both ends are a box's port
        if from_box.is_some() && to_box.is_some() { vec![(b.0, a.1)] } else { Vec::new() }
    } else if clear(a.1) {
        vec![(b.0, a.1)]
    } else if clear(b.1) {
        vec![(a.0, b.1)]
    } else {
        // over the top of every box, rising to the right of them all (a box above the source
        // that spans its column would otherwise be crossed from below)
        let lane = boxes.iter().map(|r| r.y - r.h / 2.0 - 12.0).fold(f64::INFINITY, f64::min);
        let right = boxes.iter().map(|r| r.x + r.w / 2.0 + STUB).fold(a.0, f64::max);
        if right > a.0 { vec![(right, a.1), (right, lane), (b.0, lane)] } else { vec![(a.0, lane), (b.0, lane)] }
    };
    let mut pts = Vec::new();
    match from_box {
        Some(_) => pts.extend([(ra.x, ra.y), a]),
        None => pts.push(clip(ra, corners.first().copied().unwrap_or(b), 3.0)),
    }
    pts.extend(corners.iter().copied());
    let last = *corners.last().unwrap_or(&a);
    // a bend that lands on the target's own glyph: the arrow ends at its edge instead, coming
    // straight down (or up) the bend's lane, so that it never runs inside the glyph
    let inside_target = (last.0 - rb.x).abs() < rb.w / 2.0 + 3.0 && (last.1 - rb.y).abs() < rb.h / 2.0 + 3.0;
    match to_box {
        Some(_) => pts.extend([b, (rb.x - 3.0, rb.y)]),
        None if inside_target && pts.len() >= 2 => {
            let before = pts[pts.len() - 2];
            let edge = if before.1 < rb.y { rb.y - rb.h / 2.0 - 3.0 } else { rb.y + rb.h / 2.0 + 3.0 };
            if let Some(p) = pts.last_mut() {
                p.1 = edge;
            }
        }
        None => pts.push(clip(rb, last, 3.0)),
    }
    pts.dedup_by(|p, q| (p.0 - q.0).abs() < 0.05 && (p.1 - q.1).abs() < 0.05);
    pts
}

/// A node's glyph (not a cluster's: its frame is drawn behind, by [`cluster`]).
fn node_glyph(o: &mut String, l: &Layout, k: usize, node: &Node, r: &Rect) {
    let kind = match node.glyph {
        Glyph::Symbol => "element",
        Glyph::Junction => "junction",
        Glyph::Box => "part",
        Glyph::Cluster => return,
        Glyph::Port => "port",
    };
    let culprit = if node.culprit { " culprit" } else { "" };
    let color = if node.culprit { RED } else { INK };
    let _ = writeln!(o, r#"<g class="node {kind}{culprit}" data-name="{}">"#, xml(&node.name));
    if node.glyph == Glyph::Box || node.culprit {
        let dash = if node.glyph == Glyph::Box { "" } else { r#" stroke-dasharray="3,2""# };
        let _ = writeln!(
            o,
            r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="3" fill="none" stroke="{color}" stroke-width="1.2"{dash}/>"#,
            r.x - r.w / 2.0,
            r.y - r.h / 2.0,
            r.w,
            r.h
        );
    }
    if node.glyph == Glyph::Port {
        let (fill, stroke) = match node.port {
            Some(PortKind::Power) => (INK, INK),
            _ => ("white", GREY),
        };
        let _ = writeln!(
            o,
            r#"<rect x="{:.1}" y="{:.1}" width="{PORT_SIZE}" height="{PORT_SIZE}" fill="{fill}" stroke="{stroke}" stroke-width="1.2"/>"#,
            r.x - PORT_SIZE / 2.0,
            r.y - PORT_SIZE / 2.0
        );
        if let Some(p) = l.ports.get(&k) {
            text(o, "port-label", (p.label.x, p.label.y), SMALL, GREY, &node.lines[0]);
        }
        let _ = writeln!(o, "</g>");
        return;
    }
    let extra = node.lines.len().saturating_sub(1) as f64 * (SMALL + 4.0);
    let (li, ro) = signal_columns(node);
    let cx = r.x + (li - ro) / 2.0;
    let mut y = r.y - extra / 2.0;
    for (k, s) in node.lines.iter().enumerate() {
        if k == 0 {
            text(o, "label", (cx, y), FONT, color, s);
            y += FONT / 2.0 + 4.0 + SMALL / 2.0;
        } else {
            text(o, "sublabel", (cx, y), SMALL, if node.culprit { RED } else { GREY }, s);
            y += SMALL + 4.0;
        }
    }
    for (names, output, class) in
        [(&node.signal_inputs, false, "signal-in"), (&node.signal_outputs, true, "signal-out")]
    {
        for name in names {
            if let Some((_, at)) = signal_port(node, r, name, output) {
                text(o, class, at, SMALL, GREY, name);
            }
        }
    }
    let _ = writeln!(o, "</g>");
}

/// How much larger than its drawing units a drawing is shown (its `width` and `height` against
/// its `viewBox`): the layout's sizes are in units of the text it places.
pub const DISPLAY_SCALE: f64 = 1.3;

/// The SVG document.
pub fn render(d: &Diagram, l: &Layout) -> String {
    // the caption: each problem wrapped to the drawing's width (at least 60 columns)
    let cols = ((l.width - 48.0) / (SMALL * 0.6)).max(60.0) as usize;
    let caption: Vec<String> = d.problems.iter().flat_map(|p| wrap(&format!("causality: {p}"), cols)).collect();
    let caption_h = caption.len() as f64 * (SMALL + 6.0);
    let caption_w = caption.iter().map(|p| text_width(p, SMALL)).fold(0.0, f64::max) + 48.0;
    let (w, h) = (l.width.max(caption_w).ceil(), (l.height + caption_h).ceil());
    let mut o = String::new();
    let _ = writeln!(o, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    // shown 1.3 times its drawing units, so that the smallest text (bond numbers) reads at 13 px
    // where the page has room; a page narrower than that scales it down to fit
    let (dw, dh) = ((DISPLAY_SCALE * w).ceil(), (DISPLAY_SCALE * h).ceil());
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{dw}" height="{dh}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif">"#
    );
    let _ = writeln!(o, "<title>{}</title>", xml(&d.title));
    let _ = writeln!(
        o,
        r#"<defs><marker id="signal-arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" markerHeight="8" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="{GREY}"/></marker></defs>"#
    );
    let _ = writeln!(o, r#"<rect class="background" width="{w}" height="{h}" fill="white"/>"#);
    body(&mut o, d, l);
    for (k, p) in caption.iter().enumerate() {
        let at = (w / 2.0, l.height + k as f64 * (SMALL + 6.0));
        text(&mut o, "problem", at, SMALL, RED, p);
    }
    let _ = writeln!(o, "</svg>");
    o
}
