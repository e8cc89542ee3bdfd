//! Golden tests of the bond-graph drawings of the shipped example models (and of one model
//! whose causality fails): the DOT text is pinned whole, the SVG by its structure (every node
//! with its labels, every bond with its half arrow, causal stroke and texts, signals, the
//! caption), read back with an XML parser so that it is also checked to be well-formed.
//! `PHS_BLESS=1 cargo test -p phs-draw --test it drawings` rewrites `phs-draw/tests/golden/drawings.txt`.

use std::path::{Path, PathBuf};

use phs_core::{BondGraph, causality, compile};
use phs_draw::layout::layout;
use phs_draw::layout::{Layout, Rect, header, header_text};
use phs_draw::notation::Glyph;
use phs_draw::{Diagram, DrawOptions, Expand};
use phs_elements::*;
use phs_model::Model;
use quick_xml::events::Event;

const CLASH: &str = r#"name = "rigid masses"

[[element]]
name = "v"
type = "1"

[[element]]
name = "push"
type = "se"
value = 1.0

[[element]]
name = "m1"
type = "mass"
mass = 1.0

[[element]]
name = "m2"
type = "mass"
mass = 2.0

[[bond]]
from = "push"
to = "v"

[[bond]]
from = "v"
to = "m1"

[[bond]]
from = "v"
to = "m2"
"#;

fn examples() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// (case name, title, graph, options of the model's boxes)
fn models() -> Vec<(String, String, BondGraph, DrawOptions)> {
    let mut v: Vec<Model> = examples().iter().map(|p| Model::from_file(p).unwrap()).collect();
    v.push(Model::from_toml(CLASH, "clash.toml").unwrap());
    v.push(Model::from_file(&plant()).unwrap());
    v.into_iter()
        .map(|m| {
            let g = m.graph().unwrap();
            let opts = DrawOptions::default().with_types_of(&m, &g);
            let name = m.name.clone().unwrap();
            (name.clone(), name, g, opts)
        })
        .collect()
}

/// A mass driven by a file part with a power port and signal ports (`tests/drawing_models`).
fn plant() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/drawing_models/plant.toml")
}

/// The models drawn with `--expand`: the built-in energy-tank controller (a built-in part is a
/// subsystem like any other, so it expands too) and the file part with signal ports.
fn expanded() -> Vec<(String, BondGraph, DrawOptions)> {
    let tank = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models/energy_tank_a.toml");
    [tank, plant()]
        .iter()
        .map(|p| {
            let m = Model::from_file(p).unwrap();
            let g = m.graph().unwrap();
            let mut opts = DrawOptions::default().with_types_of(&m, &g);
            opts.expand = Expand::All;
            (m.name.clone().unwrap(), g, opts)
        })
        .collect()
}

fn all(mut o: DrawOptions) -> DrawOptions {
    o.numbers = true;
    o.names = true;
    o.annotate = true;
    o
}

/// The structure of an SVG document, one line per drawn thing; panics if it is not
/// well-formed XML.
fn structure(svg: &str) -> String {
    let mut r = quick_xml::Reader::from_str(svg);
    r.config_mut().trim_text(false);
    let mut lines: Vec<String> = Vec::new();
    // (class, texts, parts) of the open <g>
    let mut group: Option<(String, Vec<String>, Vec<String>)> = None;
    let mut in_text = false;
    let mut text = String::new();
    let mut depth = 0usize;
    let mut root = None;
    loop {
        match r.read_event().unwrap_or_else(|e| panic!("not well-formed XML: {e}\n{svg}")) {
            Event::Start(e) => {
                depth += 1;
                let name = e.name().as_ref().to_owned();
                root.get_or_insert(name.clone());
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k)
                        .map(|a| a.normalized_value(quick_xml::XmlVersion::Explicit1_0).unwrap().into_owned())
                };
                if name == "g" {
                    let class = attr("class").unwrap_or_default();
                    let what = match (attr("data-name"), attr("data-number"), attr("data-from"), attr("data-to")) {
                        (Some(n), ..) => format!("{class} '{n}'"),
                        (None, Some(k), Some(f), Some(t)) => format!("{class} {k} '{f}' -> '{t}'"),
                        (None, None, Some(f), Some(t)) => format!("{class} '{f}' -> '{t}'"),
                        _ => class,
                    };
                    group = Some((what, Vec::new(), Vec::new()));
                } else if name == "text" {
                    in_text = true;
                    text.clear();
                    let class = attr("class").unwrap_or_default();
                    text.push_str(&format!("{class}="));
                }
            }
            Event::Empty(e) => {
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k)
                        .map(|a| a.normalized_value(quick_xml::XmlVersion::Explicit1_0).unwrap().into_owned())
                };
                if let (Some((_, _, parts)), Some(class)) = (group.as_mut(), attr("class")) {
                    let end = attr("data-end").map_or(String::new(), |e| format!(" at {e}"));
                    let head = if attr("marker-end").is_some() { " with arrowhead" } else { "" };
                    parts.push(format!("{class}{end}{head}"));
                }
            }
            Event::Text(t) if in_text => text.push_str(&t.xml10_content()),
            Event::GeneralRef(g) if in_text => {
                let name = g.xml10_content();
                text.push_str(quick_xml::escape::resolve_predefined_entity(&name).expect("a predefined entity"));
            }
            Event::End(e) => {
                depth -= 1;
                match e.name().as_ref() {
                    "text" => {
                        in_text = false;
                        match group.as_mut() {
                            Some((_, texts, _)) => texts.push(text.clone()),
                            None => lines.push(format!("text {text}")),
                        }
                    }
                    "g" => {
                        if let Some((what, texts, parts)) = group.take() {
                            let mut l = what;
                            if !parts.is_empty() {
                                l.push_str(&format!(" [{}]", parts.join(", ")));
                            }
                            if !texts.is_empty() {
                                l.push_str(&format!(" {{{}}}", texts.join("; ")));
                            }
                            lines.push(l);
                        }
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "every element closed");
    assert_eq!(root.as_deref(), Some("svg"));
    lines.join("\n")
}

fn render() -> String {
    let mut out = String::new();
    for (name, title, g, opts) in models() {
        let c = causality(&g).unwrap();
        out.push_str(&format!("=== {name}: dot\n{}", phs_draw::dot(&title, &g, Some(&c), &opts)));
        out.push_str(&format!(
            "=== {name}: dot --numbers --names --annotate\n{}",
            phs_draw::dot(&title, &g, Some(&c), &all(opts.clone()))
        ));
        out.push_str(&format!("=== {name}: svg\n{}\n", structure(&phs_draw::svg(&title, &g, Some(&c), &opts))));
        out.push_str(&format!(
            "=== {name}: svg --numbers --names --annotate\n{}\n",
            structure(&phs_draw::svg(&title, &g, Some(&c), &all(opts)))
        ));
    }
    for (name, g, opts) in expanded() {
        let c = causality(&g).unwrap();
        out.push_str(&format!("=== {name}: dot --expand\n{}", phs_draw::dot(&name, &g, Some(&c), &opts)));
        out.push_str(&format!(
            "=== {name}: dot --expand --numbers --names --annotate\n{}",
            phs_draw::dot(&name, &g, Some(&c), &all(opts.clone()))
        ));
        out.push_str(&format!("=== {name}: svg --expand\n{}\n", structure(&phs_draw::svg(&name, &g, Some(&c), &opts))));
        out.push_str(&format!(
            "=== {name}: svg --expand --numbers --names --annotate\n{}\n",
            structure(&phs_draw::svg(&name, &g, Some(&c), &all(opts)))
        ));
    }
    out
}

/// The label boxes of one level of a laid-out drawing (a port's name, a cluster's header), each
/// with what it is; checks that no two overlap and recurses into the clusters, whose labels must
/// lie inside their frames.
fn check_level(name: &str, d: &Diagram, l: &Layout) -> usize {
    let mut labels: Vec<(String, Rect)> = Vec::new();
    let mut checked = 0;
    for (k, node) in d.nodes.iter().enumerate() {
        match node.glyph {
            Glyph::Port => labels.push((format!("port {}", node.name), l.ports[&k].label)),
            Glyph::Cluster => {
                let r = l.boxes[k];
                let h = header(node);
                labels.push((format!("header {}", node.name), header_text(node, &r)));
                let (inside, il) = (node.inside.as_ref().unwrap(), &l.insides[&k]);
                for (j, b) in il.boxes.iter().enumerate() {
                    let port = inside.nodes[j].glyph == Glyph::Port;
                    let b = if port { il.ports[&j].label } else { *b };
                    // labels inside the frame, nodes also below its header
                    let h = if port { 0.0 } else { h };
                    assert!(
                        b.x - b.w / 2.0 >= r.x - r.w / 2.0 - 1e-9
                            && b.x + b.w / 2.0 <= r.x + r.w / 2.0 + 1e-9
                            && b.y - b.h / 2.0 >= r.y - r.h / 2.0 + h - 1e-9
                            && b.y + b.h / 2.0 <= r.y + r.h / 2.0 + 1e-9,
                        "{name}: {} sticks out of {}",
                        inside.nodes[j].name,
                        node.name
                    );
                }
                checked += 1 + check_level(name, inside, il);
            }
            _ => labels.push((node.name.clone(), l.boxes[k])),
        }
    }
    for i in 0..labels.len() {
        for j in i + 1..labels.len() {
            assert!(!labels[i].1.overlaps(&labels[j].1), "{name}: {} and {} overlap", labels[i].0, labels[j].0);
        }
    }
    checked
}

#[test]
fn expanded_parts_are_clusters_whose_labels_do_not_overlap() {
    for (name, g, opts) in expanded() {
        let c = causality(&g).unwrap();
        for o in [opts.clone(), all(opts.clone())] {
            let d = Diagram::new(&name, &g, Some(&c), &o);
            assert_eq!(check_level(&name, &d, &layout(&d)), 1, "{name}: one cluster");
        }
        let s = structure(&phs_draw::svg(&name, &g, Some(&c), &opts));
        // every bond, inner ones included, has its half arrow and causal stroke
        let bonds: Vec<&str> = s.lines().filter(|l| l.starts_with("bond")).collect();
        let inner = g.subsystem_at("ctrl").unwrap().bonds().len();
        assert_eq!(bonds.len(), g.bonds().len() + inner, "{name}");
        for b in bonds {
            assert!(b.contains("half-arrow") && b.contains("causal-stroke at "), "{name}: {b}");
        }
        assert!(s.lines().any(|l| l.starts_with("cluster 'ctrl'")), "{s}");
        assert!(s.lines().any(|l| l == "node port 'ctrl.plant' {port-label=plant}"), "{s}");
    }
}

#[test]
fn expanding_only_named_parts() {
    let m = Model::from_file(&plant()).unwrap();
    let g = m.graph().unwrap();
    let c = causality(&g).unwrap();
    let mut opts = DrawOptions::default().with_types_of(&m, &g);
    opts.expand = Expand::Only(vec!["ctrl".into()]);
    assert!(phs_draw::dot("p", &g, Some(&c), &opts).contains("subgraph \"cluster_ctrl\""));
    opts.expand = Expand::Only(vec!["other".into()]);
    let dot = phs_draw::dot("p", &g, Some(&c), &opts);
    assert!(!dot.contains("subgraph"), "{dot}");
    // not expanded, the part is a box showing its signal ports, the links meet them
    assert!(dot.contains(r#""reference" -> "ctrl":i0:w"#) && dot.contains(r#""ctrl":o0:e -> "probe""#), "{dot}");
    let s = structure(&phs_draw::svg("p", &g, Some(&c), &opts));
    assert!(
        s.lines().any(|l| l == "node part 'ctrl' {label=ctrl; sublabel=impedance; signal-in=x_d; signal-out=F_c}"),
        "{s}"
    );
}

#[test]
fn drawings_of_the_example_models_are_pinned() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/drawings.txt");
    let actual = render();
    if std::env::var_os("PHS_BLESS").is_some() {
        std::fs::write(&path, &actual).unwrap();
    }
    let expected = std::fs::read_to_string(&path).expect("golden file (run with PHS_BLESS=1 to create it)");
    for (a, e) in actual.split("\n=== ").zip(expected.split("\n=== ")) {
        assert_eq!(a, e, "a drawing changed; rerun with PHS_BLESS=1 if the change is intended");
    }
    assert_eq!(actual, expected);
}

#[test]
fn every_example_draws_every_bond_with_a_half_arrow_and_a_causal_stroke() {
    for (name, title, g, opts) in models() {
        let c = causality(&g).unwrap();
        let s = structure(&phs_draw::svg(&title, &g, Some(&c), &opts));
        let bonds: Vec<&str> = s.lines().filter(|l| l.starts_with("bond")).collect();
        assert_eq!(bonds.len(), g.bonds().len(), "{name}");
        for b in bonds {
            assert!(b.contains("half-arrow") && b.contains("causal-stroke at "), "{name}: {b}");
        }
        // the drawing of a model that compiles has no caption; the one that does not names it
        assert_eq!(s.contains("problem=causality:"), compile(&g).is_err(), "{name}");
    }
}

#[test]
fn labels_of_the_examples_do_not_overlap_and_bonds_have_room() {
    for (name, title, g, opts) in models() {
        let c = causality(&g).unwrap();
        let d = Diagram::new(&title, &g, Some(&c), &all(opts));
        let l = layout(&d);
        for i in 0..l.boxes.len() {
            for j in i + 1..l.boxes.len() {
                assert!(!l.boxes[i].overlaps(&l.boxes[j]), "{name}: {} and {}", d.nodes[i].name, d.nodes[j].name);
            }
        }
        for b in &d.bonds {
            let (p, q) = (l.boxes[b.from], l.boxes[b.to]);
            // the gap between the two labels along the bond: room for stroke and half arrow
            let gap = ((p.x - q.x).abs() - (p.w + q.w) / 2.0).max((p.y - q.y).abs() - (p.h + q.h) / 2.0);
            assert!(gap >= 40.0, "{name}: bond {} is {gap} px", b.number);
        }
    }
}

#[test]
fn a_part_is_a_box_with_its_port_named_at_the_bond() {
    let m =
        Model::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models/energy_tank_a.toml")).unwrap();
    let g = m.graph().unwrap();
    let c = causality(&g).unwrap();
    let s = structure(&phs_draw::svg("tank", &g, Some(&c), &DrawOptions::default()));
    assert!(s.lines().any(|l| l == "node part 'ctrl' {label=ctrl; sublabel=part}"), "{s}");
    assert!(s.lines().any(|l| l.starts_with("bond 2 'v' -> 'ctrl'") && l.contains("port=plant")), "{s}");
}

#[test]
fn any_name_gives_valid_dot_and_svg() {
    // names cannot hold white space, but quotes, backslashes, markup, Unicode and control
    // characters they can
    let odd = "q\"uo\\te<&>'ü→∂\u{1}x";
    let mut g = BondGraph::new();
    let v = g.add_one(odd).unwrap();
    let m = g.add("mass<", Mass::new(1.0)).unwrap();
    let s = g.add("\"", Spring::new(1.0)).unwrap();
    g.bond(v, m).unwrap();
    g.bond(v, s).unwrap();
    let c = causality(&g).unwrap();
    let opts = DrawOptions { names: true, ..DrawOptions::default() };
    let svg = structure(&phs_draw::svg("a \"title\" & <more>", &g, Some(&c), &opts));
    assert!(svg.contains("sublabel=q\"uo\\te<&>'ü→∂\u{FFFD}x"), "{svg}");
    assert!(svg.contains("label=C: \""), "{svg}");
    let dot = phs_draw::dot("a \"title\"", &g, Some(&c), &opts);
    // every line's string literals are closed: unescaped quotes come in pairs
    for line in dot.lines() {
        let mut quotes = 0;
        let mut escaped = false;
        for ch in line.chars() {
            match (escaped, ch) {
                (false, '\\') => escaped = true,
                (false, '"') => quotes += 1,
                _ => escaped = false,
            }
            assert!(!ch.is_control(), "{line:?}");
        }
        assert_eq!(quotes % 2, 0, "{line}");
    }
    assert!(dot.contains(r#"xlabel="q\"uo\\te<&>'ü→∂ x""#), "{dot}");
}

/// The numbers of attribute `key` in one SVG element's text (`points="1,2 3,4"` or `x1="…"`).
fn numbers_of(element: &str, key: &str) -> Vec<f64> {
    let Some(at) = element.find(&format!(" {key}=\"")) else { return Vec::new() };
    let rest = &element[at + key.len() + 3..];
    let value = &rest[..rest.find('"').unwrap()];
    value.split([',', ' ']).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect()
}

#[test]
fn signal_links_go_around_part_boxes_and_their_labels_stay_outside() {
    let mut seen_polyline = false;
    for (name, title, g, opts) in models() {
        let c = causality(&g).unwrap();
        let svg = phs_draw::svg(&title, &g, Some(&c), &opts);
        // every part box: (left, top, right, bottom), shrunk by a pixel for the border
        let boxes: Vec<[f64; 4]> = svg
            .split("<g class=\"node part\"")
            .skip(1)
            .filter_map(|g| g.lines().find(|l| l.starts_with("<rect")))
            .map(|r| {
                let n = |k| numbers_of(r, k)[0];
                [n("x") + 1.0, n("y") + 1.0, n("x") + n("width") - 1.0, n("y") + n("height") - 1.0]
            })
            .collect();
        let inside = |x: f64, y: f64| boxes.iter().any(|b| x > b[0] && x < b[2] && y > b[1] && y < b[3]);
        for group in svg.split("<g class=\"signal\"").skip(1) {
            let group = &group[..group.find("</g>").unwrap()];
            let line = group.lines().find(|l| l.contains("class=\"signal-line\"")).unwrap();
            let pts: Vec<(f64, f64)> = if line.starts_with("<polyline") {
                seen_polyline = true;
                numbers_of(line, "points").chunks(2).map(|c| (c[0], c[1])).collect()
            } else {
                let n = |k| numbers_of(line, k)[0];
                vec![(n("x1"), n("y1")), (n("x2"), n("y2"))]
            };
            // sampled along each segment: no point of the arrow inside a part's box
            for w in pts.windows(2) {
                for s in 0..=20 {
                    let t = s as f64 / 20.0;
                    let (x, y) = (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1));
                    assert!(!inside(x, y), "{name}: a signal link crosses a part's box at ({x}, {y}): {line}");
                }
            }
            let label = group.lines().find(|l| l.contains("class=\"signal-label\"")).unwrap();
            let (x, y) = (numbers_of(label, "x")[0], numbers_of(label, "y")[0]);
            assert!(!inside(x, y), "{name}: a signal label inside a part's box: {label}");
        }
    }
    assert!(seen_polyline, "some example links a signal into a part's input");
}
