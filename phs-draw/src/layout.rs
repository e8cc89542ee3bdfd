//! Where the nodes go: a grid layout in the textbook manner.
//!
//! Textbook bond graphs put the main power path on one horizontal line (source, junctions,
//! two-ports, the load) and hang the one-ports of each junction above and below it with
//! straight bonds. A general layered (Sugiyama) layout, such as the `layout-rs` crate's, puts
//! every one-port of a junction in the next column instead, routes bonds as curves, and would
//! need our own backend anyway to draw half arrows and causal strokes. So this module does the
//! textbook thing directly:
//!
//! 1. the *spine* of each connected component is a longest bond path (double breadth-first
//!    search; ends preferred in the order source, storage, resistor, …), placed on one row;
//! 2. every other node is placed, breadth first from the spine, in the free grid cell next to
//!    its neighbour that continues the neighbour's own direction, else perpendicular (above
//!    before below), else diagonal, else further out;
//! 3. signal blocks come last, next to the element they feed;
//! 4. column widths and row heights fit the widest label in them, so labels never overlap.
//!
//! Limits: bonds are straight lines between cell neighbours, so a graph with loops (a bond
//! between two nodes that are not neighbours in the grid) may have a bond that crosses another
//! or passes near a node; large graphs come out as wide as their longest path. Expanding parts
//! into clusters (`--expand`) would lay out each part's diagram with this same function and
//! reserve its box as a block of cells.

mod cluster;

use std::collections::{BTreeMap, HashMap, VecDeque};

use unicode_width::UnicodeWidthStr;

use super::notation::{Diagram, Glyph, Node, PortKind};
use cluster::{Frame, frame, snap_ports, translate};

/// Font size of labels (px).
pub const FONT: f64 = 14.0;
/// Font size of small text: bond numbers, annotations, port labels, junction names (px).
pub const SMALL: f64 = 10.0;
/// The shortest bond drawn between two labels (px): room for a stroke, a half arrow and an
/// annotation on each side.
const GAP_X: f64 = 72.0;
const GAP_Y: f64 = 56.0;
const MARGIN: f64 = 24.0;

/// The width of `text` at `size` px: about 0.6 em per column for sans-serif fonts, wide
/// characters counting two (there are no font metrics without a font).
pub fn text_width(text: &str, size: f64) -> f64 {
    UnicodeWidthStr::width(text) as f64 * size * 0.6
}

/// An axis-aligned rectangle by its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Centre x (px).
    pub x: f64,
    /// Centre y (px, downwards).
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// Whether two rectangles overlap (touching edges do not).
    pub fn overlaps(&self, o: &Rect) -> bool {
        (self.x - o.x).abs() * 2.0 < self.w + o.w && (self.y - o.y).abs() * 2.0 < self.h + o.h
    }
}

/// Positions of a [`Diagram`]'s nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The box of each node (its label's extent), in [`Diagram::nodes`] order.
    pub boxes: Vec<Rect>,
    /// The grid cell (column, row) of each node.
    pub cells: Vec<(i32, i32)>,
    /// Width of the drawing (px).
    pub width: f64,
    /// Height of the drawing (px), without the caption.
    pub height: f64,
    /// The inside of each expanded part (by node index; its box in [`boxes`](Self::boxes) is
    /// the cluster's frame), in the same coordinates.
    pub insides: BTreeMap<usize, Layout>,
    /// Where each port of this layout (the inside of a cluster) sits on the frame: by node
    /// index, the outward normal of its side and the box of its name.
    pub ports: BTreeMap<usize, PortPlace>,
}

/// A port on a cluster's border.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortPlace {
    /// The outward normal of the side it is on: (−1, 0) left, (1, 0) right, (0, −1) top, (0, 1) bottom.
    pub normal: (i32, i32),
    /// The box of its name, inside the frame.
    pub label: Rect,
}

/// Vertical distance between the signal ports listed in a part's box.
pub const PORT_ROW: f64 = SMALL + 6.0;

/// The widths of the columns of signal inputs (left) and outputs (right) in a part's box.
pub fn signal_columns(node: &Node) -> (f64, f64) {
    let col = |v: &[String]| {
        if v.is_empty() { 0.0 } else { v.iter().map(|s| text_width(s, SMALL)).fold(0.0, f64::max) + 10.0 }
    };
    (col(&node.signal_inputs), col(&node.signal_outputs))
}

/// How far above the middle of a part's box its signal inputs are listed: a power bond meets
/// the box's side near the middle, with its port's name below it, and an arrow into an input
/// must not run along it.
pub const INPUT_LIFT: f64 = 1.5 * PORT_ROW;

/// Where the signal port `name` of a part's box `r` is: the point on the border where the
/// arrow meets it and the centre of its name (inputs on the left side, [`INPUT_LIFT`] above the
/// middle; outputs on the right).
pub fn signal_port(node: &Node, r: &Rect, name: &str, output: bool) -> Option<((f64, f64), (f64, f64))> {
    let list = if output { &node.signal_outputs } else { &node.signal_inputs };
    let k = list.iter().position(|s| s == name)?;
    let lift = if output { 0.0 } else { INPUT_LIFT };
    let y = r.y - lift - (list.len() - 1) as f64 * PORT_ROW / 2.0 + k as f64 * PORT_ROW;
    let tw = text_width(name, SMALL);
    Some(if output {
        ((r.x + r.w / 2.0, y), (r.x + r.w / 2.0 - 5.0 - tw / 2.0, y))
    } else {
        ((r.x - r.w / 2.0, y), (r.x - r.w / 2.0 + 5.0 + tw / 2.0, y))
    })
}

/// Height of a cluster's header (its name and type).
pub fn header(node: &Node) -> f64 {
    8.0 + FONT + node.lines.len().saturating_sub(1) as f64 * (SMALL + 4.0) + 4.0
}

/// The box of a cluster's header text (its name and type), for a frame `r`.
pub fn header_text(node: &Node, r: &Rect) -> Rect {
    let w = node
        .lines
        .iter()
        .enumerate()
        .map(|(i, l)| text_width(l, if i == 0 { FONT } else { SMALL }))
        .fold(0.0, f64::max);
    let h = header(node) - 8.0;
    Rect { x: r.x, y: r.y - r.h / 2.0 + 4.0 + h / 2.0, w, h }
}

/// Side length of a port's square on a cluster's border.
pub const PORT_SIZE: f64 = 8.0;

/// The extent of a node's label.
fn size(d: &Diagram, n: usize) -> (f64, f64) {
    let node = &d.nodes[n];
    let main = node.lines.first().map_or(0.0, |l| text_width(l, FONT));
    let rest = node.lines.iter().skip(1).map(|l| text_width(l, SMALL)).fold(0.0, f64::max);
    let extra = node.lines.len().saturating_sub(1) as f64 * (SMALL + 4.0);
    match node.glyph {
        Glyph::Symbol => (main + 8.0, FONT + 8.0),
        Glyph::Junction => ((main + 10.0).max(rest + 4.0), FONT + 8.0 + extra),
        Glyph::Box | Glyph::Cluster => {
            let (li, ro) = signal_columns(node);
            // the inputs sit INPUT_LIFT above the middle, clear of a bond that meets the box there
            let inputs = node.signal_inputs.len() as f64;
            let rows = (node.signal_outputs.len() as f64).max(if inputs > 0.0 {
                inputs + 2.0 * INPUT_LIFT / PORT_ROW
            } else {
                0.0
            });
            (main.max(rest) + 20.0 + li + ro, (FONT + 14.0 + extra).max(rows * PORT_ROW + 8.0))
        }
        // inside the cluster until placed on its border
        Glyph::Port => (text_width(&node.lines[0], SMALL) + 8.0, SMALL + 8.0),
    }
}

/// End preference of a spine (lower is better): a part's ports (inside a cluster, so that
/// they start the row at the border), sources, storages, resistors, the rest.
fn rank(d: &Diagram, n: usize) -> u8 {
    if d.nodes[n].glyph == Glyph::Port {
        return 0;
    }
    let l = d.nodes[n].lines.first().map(String::as_str).unwrap_or("");
    match l.split(':').next().unwrap_or("") {
        "Se" | "Sf" | "MSe" | "MSf" => 1,
        "I" => 2,
        "C" => 3,
        "R" | "MR" => 4,
        _ => 5,
    }
}

/// Breadth-first distances over `adj` from `start`, within `allowed`.
fn bfs(adj: &[Vec<usize>], start: usize) -> Vec<Option<usize>> {
    let mut dist = vec![None; adj.len()];
    dist[start] = Some(0);
    let mut q = VecDeque::from([start]);
    while let Some(n) = q.pop_front() {
        for &m in &adj[n] {
            if dist[m].is_none() {
                dist[m] = dist[n].map(|x| x + 1);
                q.push_back(m);
            }
        }
    }
    dist
}

/// The farthest node from `start` (ties: better rank, then graph order).
fn farthest(d: &Diagram, dist: &[Option<usize>]) -> usize {
    (0..dist.len())
        .filter(|&n| dist[n].is_some())
        .max_by_key(|&n| (dist[n], std::cmp::Reverse((rank(d, n), n))))
        .unwrap_or(0)
}

/// The path from `a` to `b` along decreasing distances to `a`.
fn path(adj: &[Vec<usize>], dist: &[Option<usize>], b: usize) -> Vec<usize> {
    let mut p = vec![b];
    let mut n = b;
    while let Some(k) = dist[n].filter(|&k| k > 0) {
        let Some(&m) = adj[n].iter().find(|&&m| dist[m] == Some(k - 1)) else { break };
        p.push(m);
        n = m;
    }
    p.reverse();
    p
}

/// Lays out a diagram on a grid (see the module docs).
pub fn layout(d: &Diagram) -> Layout {
    let n = d.nodes.len();
    // the insides of the expanded parts first, each at the origin
    let mut insides: BTreeMap<usize, Layout> = BTreeMap::new();
    for (k, node) in d.nodes.iter().enumerate() {
        if let (Glyph::Cluster, Some(inside)) = (node.glyph, &node.inside) {
            insides.insert(k, layout(inside));
        }
    }
    let cells = cells_of(d);
    let sizes: Vec<(f64, f64)> = (0..n).map(|k| size(d, k)).collect();
    // each node's extent around its cell's centre: (left, right, above, below); a cluster's
    // frame is off centre by the offset that lines its port up with the outer bond
    let mut extents: Vec<(f64, f64, f64, f64)> =
        sizes.iter().map(|&(w, h)| (w / 2.0, w / 2.0, h / 2.0, h / 2.0)).collect();
    let mut frames: BTreeMap<usize, Frame> = BTreeMap::new();
    for (&k, inner) in &mut insides {
        let f = frame(d, k, &cells, inner);
        extents[k] = (f.w / 2.0 - f.dx, f.w / 2.0 + f.dx, f.h / 2.0 - f.dy, f.h / 2.0 + f.dy);
        frames.insert(k, f);
    }
    // (left, right) of each column, (above, below) of each row
    let mut col_w: BTreeMap<i32, (f64, f64)> = BTreeMap::new();
    let mut row_h: BTreeMap<i32, (f64, f64)> = BTreeMap::new();
    for (k, &(c, r)) in cells.iter().enumerate() {
        let (l, rt, a, b) = extents[k];
        let w = col_w.entry(c).or_insert((0.0, 0.0));
        *w = (w.0.max(l), w.1.max(rt));
        let h = row_h.entry(r).or_insert((0.0, 0.0));
        *h = (h.0.max(a), h.1.max(b));
    }
    // every column and row between the extremes exists (an empty one is a gap)
    let (c0, c1) = (col_w.keys().next().copied().unwrap_or(0), col_w.keys().last().copied().unwrap_or(0));
    let (r0, r1) = (row_h.keys().next().copied().unwrap_or(0), row_h.keys().last().copied().unwrap_or(0));
    // a horizontal bond needs room for its port labels and its number or annotation
    let mut gap: BTreeMap<i32, f64> = BTreeMap::new();
    for b in &d.bonds {
        let ((ca, ra), (cb, rb)) = (cells[b.from], cells[b.to]);
        if ra == rb && (ca - cb).abs() == 1 {
            let port = |p: &Option<String>| p.as_deref().map_or(0.0, |p| text_width(p, SMALL) + 6.0);
            let mid = match &b.annotation {
                Some((e, f)) => text_width(e, SMALL).max(text_width(f, SMALL)),
                None if d.numbers => text_width(&b.number.to_string(), SMALL),
                None => 0.0,
            };
            let need = 2.0 * (port(&b.tail_port).max(port(&b.head_port)) + 14.0) + mid + 8.0;
            let g = gap.entry(ca.min(cb)).or_insert(GAP_X);
            *g = g.max(need);
        }
    }
    let mut xs = BTreeMap::new();
    let mut x = MARGIN;
    let mut last_gap = GAP_X;
    for c in c0..=c1 {
        let (l, r) = col_w.get(&c).copied().unwrap_or((0.0, 0.0));
        xs.insert(c, x + l);
        last_gap = gap.get(&c).copied().unwrap_or(GAP_X);
        x += l + r + last_gap;
    }
    let mut ys = BTreeMap::new();
    let mut y = MARGIN;
    for r in r0..=r1 {
        let (a, b) = row_h.get(&r).copied().unwrap_or((0.0, 0.0));
        ys.insert(r, y + a);
        y += a + b + GAP_Y;
    }
    let mut boxes: Vec<Rect> = cells
        .iter()
        .zip(&sizes)
        .map(|(&(c, r), &(w, h))| Rect {
            x: xs.get(&c).copied().unwrap_or(0.0),
            y: ys.get(&r).copied().unwrap_or(0.0),
            w,
            h,
        })
        .collect();
    for (&k, f) in &frames {
        let r = Rect { x: boxes[k].x + f.dx, y: boxes[k].y + f.dy, w: f.w, h: f.h };
        boxes[k] = r;
        let inner = insides.get_mut(&k).expect("a frame per inside");
        translate(inner, r.x - r.w / 2.0 + f.ox, r.y - r.h / 2.0 + f.top);
        if let Some(inside) = &d.nodes[k].inside {
            snap_ports(inside, inner, &r, &f.sides, &header_text(&d.nodes[k], &r));
        }
    }
    Layout { boxes, cells, width: x - last_gap + MARGIN, height: y - GAP_Y + MARGIN, insides, ports: BTreeMap::new() }
}

/// Each node's cell in the grid: each connected component of bonds along its longest path,
/// then its other nodes beside their neighbours; the signal blocks next to what they feed or
/// read; anything else on a row of its own.
fn cells_of(d: &Diagram) -> Vec<(i32, i32)> {
    let n = d.nodes.len();
    let mut bonds = vec![Vec::new(); n];
    for b in &d.bonds {
        bonds[b.from].push(b.to);
        bonds[b.to].push(b.from);
    }
    let mut links = vec![Vec::new(); n];
    for s in &d.signals {
        links[s.from].push(s.to);
        links[s.to].push(s.from);
    }
    let mut cell: Vec<Option<(i32, i32)>> = vec![None; n];
    // the direction each node was placed in from its neighbour
    let mut dir: Vec<(i32, i32)> = vec![(1, 0); n];
    let mut taken: HashMap<(i32, i32), usize> = HashMap::new();
    let mut next_row = 0;
    // each connected component on its own rows, in graph order of its first node
    // the components already laid out: a node that found no free cell near its neighbours must
    // not start its component again (that was quadratic: 10⁴ springs on one junction, 15 s)
    let mut in_done_component = vec![false; n];
    for s in 0..n {
        if cell[s].is_some() || bonds[s].is_empty() || in_done_component[s] {
            continue;
        }
        let d0 = bfs(&bonds, s);
        for (k, d) in d0.iter().enumerate() {
            if d.is_some() {
                in_done_component[k] = true;
            }
        }
        let a = farthest(d, &d0);
        let da = bfs(&bonds, a);
        let b = farthest(d, &da);
        let mut spine = path(&bonds, &da, b);
        // the better end first (a source on the left)
        if let (Some(&f), Some(&l)) = (spine.first(), spine.last())
            && (rank(d, l), l) < (rank(d, f), f)
        {
            spine.reverse();
        }
        let mut local: HashMap<(i32, i32), usize> = HashMap::new();
        for (k, &m) in spine.iter().enumerate() {
            cell[m] = Some((k as i32, 0));
            local.insert((k as i32, 0), m);
        }
        let mut q: VecDeque<usize> = spine.iter().copied().collect();
        while let Some(p) = q.pop_front() {
            for &m in &bonds[p] {
                if cell[m].is_none() && place_from(p, m, &mut cell, &mut dir, &mut local) {
                    q.push_back(m);
                }
            }
        }
        let top = local.keys().map(|c| c.1).min().unwrap_or(0);
        let bottom = local.keys().map(|c| c.1).max().unwrap_or(0);
        for (&(c, r), &m) in &local {
            let moved = (c, r - top + next_row);
            cell[m] = Some(moved);
            taken.insert(moved, m);
        }
        next_row += bottom - top + 2;
    }
    // signal blocks next to what they feed or read, as long as that places any
    let mut progress = true;
    while progress {
        progress = false;
        for s in 0..n {
            if cell[s].is_none() && place_near(s, &links, &mut cell, &mut dir, &mut taken) {
                progress = true;
            }
        }
    }
    // anything else on a row of its own
    for k in 0..n {
        if cell[k].is_none() {
            let c = (0, next_row);
            cell[k] = Some(c);
            taken.insert(c, k);
            next_row += 2;
        }
    }
    cell.into_iter().map(|c| c.unwrap_or((0, 0))).collect()
}

/// The cells around `at`, nearest first, in the order of preference for continuing `dir`.
fn candidates(at: (i32, i32), dir: (i32, i32)) -> Vec<((i32, i32), (i32, i32))> {
    let perp = if dir.1 == 0 { [(0, -1), (0, 1)] } else { [(1, 0), (-1, 0)] };
    let straight = [dir, perp[0], perp[1], (-dir.0, -dir.1)];
    let diag = [(1, -1), (1, 1), (-1, -1), (-1, 1)];
    let mut v = Vec::new();
    for r in 1..=4 {
        for d in straight.iter().chain(diag.iter()) {
            v.push(((at.0 + d.0 * r, at.1 + d.1 * r), *d));
        }
    }
    v
}

/// Whether the straight bond from `a` to `b` passes through a taken cell.
fn blocked(a: (i32, i32), b: (i32, i32), taken: &HashMap<(i32, i32), usize>) -> bool {
    let steps = (b.0 - a.0).abs().max((b.1 - a.1).abs());
    (1..steps).any(|k| {
        let p = (a.0 + (b.0 - a.0) * k / steps, a.1 + (b.1 - a.1) * k / steps);
        taken.contains_key(&p)
    })
}

fn place_from(
    p: usize,
    m: usize,
    cell: &mut [Option<(i32, i32)>],
    dir: &mut [(i32, i32)],
    taken: &mut HashMap<(i32, i32), usize>,
) -> bool {
    let Some(at) = cell[p] else { return false };
    for (c, d) in candidates(at, dir[p]) {
        if !taken.contains_key(&c) && !blocked(at, c, taken) {
            cell[m] = Some(c);
            dir[m] = d;
            taken.insert(c, m);
            return true;
        }
    }
    false
}

/// Places a bond-less node next to the first placed node it has a signal link with.
fn place_near(
    s: usize,
    links: &[Vec<usize>],
    cell: &mut [Option<(i32, i32)>],
    dir: &mut [(i32, i32)],
    taken: &mut HashMap<(i32, i32), usize>,
) -> bool {
    let Some(&p) = links[s].iter().find(|&&p| cell[p].is_some()) else { return false };
    let Some(at) = cell[p] else { return false };
    // above first: signals come from above in most textbook figures
    for (c, d) in candidates(at, (0, -1)) {
        if let std::collections::hash_map::Entry::Vacant(e) = taken.entry(c) {
            e.insert(s);
            cell[s] = Some(c);
            dir[s] = d;
            return true;
        }
    }
    false
}
