//! A part expanded into a cluster: its inner layout framed, moved into place, mirrored so that
//! its ports face their outer neighbours, and its ports snapped onto the frame.

use super::*;

/// The geometry of a cluster: frame size, the offset of its centre from its cell's (so that
/// a port lines up with the outer bond), where its inside starts, the side of each port.
pub(super) struct Frame {
    pub w: f64,
    pub h: f64,
    pub dx: f64,
    pub dy: f64,
    pub ox: f64,
    pub top: f64,
    pub sides: BTreeMap<usize, (i32, i32)>,
}

/// Lays out the frame of cluster `k` around `inner` (at the origin), choosing each port's side
/// by where its outer neighbour is and mirroring the inside so that the first port is on the
/// half next to its side.
pub(super) fn frame(d: &Diagram, k: usize, cells: &[(i32, i32)], inner: &mut Layout) -> Frame {
    let node = &d.nodes[k];
    let inside = node.inside.as_deref().expect("a cluster has an inside");
    let at = cells[k];
    // the outer neighbour of each port: (cell offset)
    let mut sides: BTreeMap<usize, (i32, i32)> = BTreeMap::new();
    let mut aligned: Option<usize> = None;
    for (j, p) in inside.nodes.iter().enumerate() {
        if p.port.is_none() {
            continue;
        }
        let local = p.name.rsplit('.').next().unwrap_or(&p.name);
        let other = d
            .bonds
            .iter()
            .find_map(|b| {
                if b.from == k && b.tail_port.as_deref() == Some(local) {
                    Some(b.to)
                } else if b.to == k && b.head_port.as_deref() == Some(local) {
                    Some(b.from)
                } else {
                    None
                }
            })
            .or_else(|| {
                d.signals.iter().find_map(|s| {
                    if s.to == k && s.to_port.as_deref() == Some(local) {
                        Some(s.from)
                    } else if s.from == k && s.from_port.as_deref() == Some(local) {
                        Some(s.to)
                    } else {
                        None
                    }
                })
            });
        if let Some(o) = other {
            let (dc, dr) = (cells[o].0 - at.0, cells[o].1 - at.1);
            let side = if dc != 0 { (dc.signum(), 0) } else { (0, dr.signum().max(-1)) };
            let side = if side == (0, 0) { (-1, 0) } else { side };
            sides.insert(j, side);
            if aligned.is_none() && ((side.0 != 0 && dr == 0) || (side.1 != 0 && dc == 0)) {
                aligned = Some(j);
            }
        }
    }
    // mirror the inside so that the first port with a neighbour is on its side's half
    let (w0, h0) = (inner.width, inner.height);
    if let Some((&j, &(sx, _))) = sides.iter().find(|(_, s)| s.0 != 0)
        && (inner.boxes[j].x - w0 / 2.0) * f64::from(sx) < 0.0
    {
        mirror(inner, Some(w0), None);
    }
    if let Some((&j, &(_, sy))) = sides.iter().find(|(_, s)| s.1 != 0)
        && (inner.boxes[j].y - h0 / 2.0) * f64::from(sy) < 0.0
    {
        mirror(inner, None, Some(h0));
    }
    // ports without an outer neighbour: inputs left, outputs right, power ports nearest
    for (j, p) in inside.nodes.iter().enumerate() {
        match p.port {
            Some(_) if sides.contains_key(&j) => {}
            Some(PortKind::SignalInput) => {
                sides.insert(j, (-1, 0));
            }
            Some(PortKind::SignalOutput) => {
                sides.insert(j, (1, 0));
            }
            Some(PortKind::Power) => {
                sides.insert(j, if inner.boxes[j].x < w0 / 2.0 { (-1, 0) } else { (1, 0) });
            }
            None => {}
        }
    }
    let top = header(node);
    let label_w = node
        .lines
        .iter()
        .enumerate()
        .map(|(i, l)| text_width(l, if i == 0 { FONT } else { SMALL }))
        .fold(0.0, f64::max);
    let w = w0.max(label_w + 24.0);
    let h = top + h0;
    let ox = (w - w0) / 2.0;
    let (mut dx, mut dy) = (0.0, 0.0);
    if let Some(j) = aligned {
        let (px, py) = (ox + inner.boxes[j].x, top + inner.boxes[j].y);
        if sides[&j].0 != 0 {
            dy = h / 2.0 - py;
        } else {
            dx = w / 2.0 - px;
        }
    }
    Frame { w, h, dx, dy, ox, top, sides }
}

/// Moves a layout (and the insides in it) by (dx, dy).
pub(super) fn translate(l: &mut Layout, dx: f64, dy: f64) {
    for b in &mut l.boxes {
        b.x += dx;
        b.y += dy;
    }
    for p in l.ports.values_mut() {
        p.label.x += dx;
        p.label.y += dy;
    }
    for i in l.insides.values_mut() {
        translate(i, dx, dy);
    }
}

/// Mirrors a layout (and the insides in it) left to right within `width`, top to bottom
/// within `height`.
pub(super) fn mirror(l: &mut Layout, width: Option<f64>, height: Option<f64>) {
    let fx = |x: f64| width.map_or(x, |w| w - x);
    let fy = |y: f64| height.map_or(y, |h| h - y);
    for b in &mut l.boxes {
        (b.x, b.y) = (fx(b.x), fy(b.y));
    }
    for p in l.ports.values_mut() {
        (p.label.x, p.label.y) = (fx(p.label.x), fy(p.label.y));
        if width.is_some() {
            p.normal.0 = -p.normal.0;
        }
        if height.is_some() {
            p.normal.1 = -p.normal.1;
        }
    }
    for i in l.insides.values_mut() {
        mirror(i, width, height);
    }
}

/// Puts the ports of a cluster's inside on its frame `r`, each on its side, its name inside
/// the frame beside it (above a horizontal bond, right of a vertical one); ports on one side
/// keep at least a label's height apart.
pub(super) fn snap_ports(
    inside: &Diagram,
    inner: &mut Layout,
    r: &Rect,
    sides: &BTreeMap<usize, (i32, i32)>,
    head: &Rect,
) {
    let (left, right, top, bottom) = (r.x - r.w / 2.0, r.x + r.w / 2.0, r.y - r.h / 2.0, r.y + r.h / 2.0);
    let mut on_side: BTreeMap<(i32, i32), Vec<usize>> = BTreeMap::new();
    for (&j, &s) in sides {
        on_side.entry(s).or_default().push(j);
    }
    for (side, mut js) in on_side {
        let along = |b: &Rect| if side.0 != 0 { b.y } else { b.x };
        js.sort_by(|&a, &b| along(&inner.boxes[a]).total_cmp(&along(&inner.boxes[b])).then(a.cmp(&b)));
        let mut last = f64::NEG_INFINITY;
        for j in js {
            let b = inner.boxes[j];
            let name = &inside.nodes[j].lines[0];
            let tw = text_width(name, SMALL);
            let space = if side.0 != 0 { 2.0 * SMALL + 10.0 } else { tw + PORT_SIZE + 10.0 };
            let pos = along(&b).max(last + space);
            last = pos;
            let (c, label) = match side {
                (-1, _) => ((left, pos), (left + 6.0 + tw / 2.0, pos - 3.0 - SMALL / 2.0)),
                (1, _) => ((right, pos), (right - 6.0 - tw / 2.0, pos - 3.0 - SMALL / 2.0)),
                (_, -1) => ((pos, top), (pos + 6.0 + tw / 2.0, top + 6.0 + SMALL / 2.0)),
                _ => ((pos, bottom), (pos + 6.0 + tw / 2.0, bottom - 6.0 - SMALL / 2.0)),
            };
            let mut label = Rect { x: label.0, y: label.1, w: tw, h: SMALL };
            if label.overlaps(head) {
                // on the top side, clear of the cluster's name
                label.y = head.y + head.h / 2.0 + 2.0 + SMALL / 2.0;
            }
            inner.boxes[j] = Rect { x: c.0, y: c.1, w: PORT_SIZE, h: PORT_SIZE };
            inner.ports.insert(j, PortPlace { normal: side, label });
        }
    }
}
