//! `trike atlas` and `trike synthesize` reports: JSON and SVG sheets of
//! chain sketches.

use super::xml_escape;
use serde_json::{Value, json};
use std::fmt::Write as _;
use trike_topology::JointKind;
use trike_topology::atlas::{AtlasChain, ChainClass};
use trike_topology::graph::SimpleGraph;
use trike_topology::specialize::{Synthesis, SynthesisSpec};

/// One atlas chain as JSON.
pub fn chain_json(c: &AtlasChain) -> Value {
    json!({
        "graph6": c.graph.to_graph6(),
        "edges": c.graph.edges(),
        "assortment": c.assortment(),
        "automorphisms": c.automorphisms,
        "fractionated": c.fractionated,
    })
}

/// A JSON value pretty-printed, with a final newline.
pub fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_default();
    s.push('\n');
    s
}

/// The JSON report of a synthesis.
pub fn synthesis_json(spec: &SynthesisSpec, r: &Synthesis) -> Value {
    let designs: Vec<Value> = r
        .designs
        .iter()
        .map(|d| {
            let roles: serde_json::Map<String, Value> = d
                .roles
                .iter()
                .enumerate()
                .filter_map(|(v, x)| x.map(|ri| (spec.roles[ri].name.clone(), json!(v))))
                .collect();
            let joints: Vec<Value> = d
                .joints
                .iter()
                .map(|(a, b, k)| {
                    json!({
                        "links": [a, b],
                        "kind": k.map_or("free".to_string(), |k| k.symbol().to_string()),
                    })
                })
                .collect();
            let options: Vec<Value> = d
                .options
                .iter()
                .map(|o| {
                    let placements: Vec<Value> = o
                        .placements
                        .iter()
                        .map(|p| {
                            let kinds: String = p.kinds.iter().map(|k| k.symbol()).collect();
                            json!({
                                "kinds": kinds,
                                "passive": p.passive,
                                "effective_dof": p.effective,
                            })
                        })
                        .collect();
                    json!({"signature": o.signature, "dof": o.dof, "placements": placements})
                })
                .collect();
            json!({
                "chain": d.chain,
                "graph6": d.graph.to_graph6(),
                "roles": roles,
                "joints": joints,
                "joint_options": options,
            })
        })
        .collect();
    json!({
        "atlas": {
            "links": spec.atlas.links,
            "joints": spec.atlas.joints,
            "class": match spec.atlas.class {
                ChainClass::Kinematic => "kinematic",
                ChainClass::Generalized => "generalized",
            },
            "fractionated_included": spec.atlas.fractionated,
            "count": r.atlas.len(),
        },
        "role_assignments": r.raw_assignments,
        "distinct_assignments": r.distinct_assignments,
        "feasible_designs": r.designs.len(),
        "designs": designs,
    })
}

/// One drawing of a sheet.
pub struct Sketch {
    /// Title line.
    pub title: String,
    /// The chain.
    pub graph: SimpleGraph,
    /// Vertex labels (empty: none).
    pub labels: Vec<String>,
    /// Joint kind symbol per edge in `graph.edges()` order (empty: all R).
    pub joints: Vec<char>,
}

/// One sketch per feasible design, its links labelled by role and its
/// joints by kind.
pub fn design_sketches(spec: &SynthesisSpec, r: &Synthesis) -> Vec<Sketch> {
    r.designs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let labels = d
                .roles
                .iter()
                .enumerate()
                .map(|(v, x)| x.map_or(format!("K{v}"), |ri| spec.roles[ri].name.clone()))
                .collect();
            let joints = d
                .joints
                .iter()
                .map(|(_, _, k)| k.map_or('?', JointKind::symbol))
                .collect();
            let sigs: Vec<&str> = d.options.iter().map(|o| o.signature.as_str()).collect();
            Sketch {
                title: format!("design {} (chain {}): {}", i + 1, d.chain, sigs.join(", ")),
                graph: d.graph,
                labels,
                joints,
            }
        })
        .collect()
}

/// A grid of skeleton drawings: links placed on a circle, each joint halfway
/// between its two links, each link drawn as the polygon through its joints
/// (binary links as bars), joints as symbols by kind (R open circle, P
/// square, S filled circle, free dashed ring).
/// A sheet of chain sketches as one SVG document.
pub fn svg_sheet(items: &[Sketch]) -> String {
    const CELL: f64 = 260.0;
    const COLS: usize = 4;
    let rows = items.len().div_ceil(COLS).max(1);
    let (w, h) = (CELL * COLS as f64, CELL * rows as f64);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="10">"#
    );
    for (i, it) in items.iter().enumerate() {
        let (ox, oy) = ((i % COLS) as f64 * CELL, (i / COLS) as f64 * CELL);
        sketch(&mut s, it, ox, oy, CELL);
    }
    s.push_str("</svg>\n");
    s
}

/// One chain drawn in the cell at (`ox`, `oy`): links as polygons through
/// their joints on a circle, joints by kind (R open, S filled, P square).
fn sketch(s: &mut String, it: &Sketch, ox: f64, oy: f64, cell: f64) {
    let n = it.graph.n();
    let (cx, cy, rad) = (ox + cell / 2.0, oy + cell / 2.0 + 8.0, cell * 0.36);
    let pos: Vec<(f64, f64)> = (0..n)
        .map(|v| {
            let a = std::f64::consts::TAU * v as f64 / n as f64 - std::f64::consts::FRAC_PI_2;
            (cx + rad * a.cos(), cy + rad * a.sin())
        })
        .collect();
    let _ = writeln!(
        s,
        r#"<g><text x="{:.1}" y="{:.1}">{}</text>"#,
        ox + 6.0,
        oy + 14.0,
        xml_escape(&it.title)
    );
    let edges = it.graph.edges();
    // A joint sits halfway between the two link positions; each link is
    // the polygon through its joints, so adjacent links share a corner.
    let joint_at = |a: usize, b: usize| {
        let (pa, pb) = (pos[a], pos[b]);
        ((pa.0 + pb.0) / 2.0, (pa.1 + pb.1) / 2.0)
    };
    for (v, &pv) in pos.iter().enumerate() {
        let mut corners: Vec<(f64, f64)> = edges
            .iter()
            .filter_map(|&(a, b)| match (a == v, b == v) {
                (true, _) => Some(joint_at(a, b)),
                (_, true) => Some(joint_at(b, a)),
                _ => None,
            })
            .collect();
        corners.sort_by(|p, q| {
            let ang = |c: &(f64, f64)| (c.1 - pv.1).atan2(c.0 - pv.0);
            ang(p).total_cmp(&ang(q))
        });
        let pts: Vec<String> = corners
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        let fill = if corners.len() > 2 { "#dde6f0" } else { "none" };
        let _ = writeln!(
            s,
            r##"<polygon points="{}" fill="{fill}" stroke="#234" stroke-width="2"/>"##,
            pts.join(" ")
        );
        if let Some(l) = it.labels.get(v) {
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                pv.0,
                pv.1 - 6.0,
                xml_escape(l)
            );
        }
    }
    for (k, &(a, b)) in edges.iter().enumerate() {
        let (mx, my) = joint_at(a, b);
        let sym = it.joints.get(k).copied().unwrap_or('R');
        let _ = match sym {
            'P' => writeln!(
                s,
                r##"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="white" stroke="#a20"/>"##,
                mx - 4.0,
                my - 4.0
            ),
            'S' => writeln!(
                s,
                r##"<circle cx="{mx:.1}" cy="{my:.1}" r="4" fill="#a20"/>"##
            ),
            'R' => writeln!(
                s,
                r##"<circle cx="{mx:.1}" cy="{my:.1}" r="4" fill="white" stroke="#234"/>"##
            ),
            _ => writeln!(
                s,
                r##"<circle cx="{mx:.1}" cy="{my:.1}" r="4" fill="white" stroke="#888" stroke-dasharray="2,1"/>"##
            ),
        };
    }
    let _ = writeln!(s, "</g>");
}
