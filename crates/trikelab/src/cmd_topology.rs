//! `trike atlas` and `trike synthesize`: number synthesis and specialization
//! (paper §2.2) from the command line. The synthesis file format (TOML) is
//! parsed here into [`trike_topology::specialize::SynthesisSpec`]; every
//! problem names the file, line, column and key. See docs/topology.md.

use crate::cli::{EXIT_INVALID, EXIT_USAGE, report_spec_error};
use crate::spec::SpecError;
use crate::spec::error::{KeyPath, Problem, ProblemKind, line_col, span_of, toml_problem};
use clap::{Args, ValueEnum};
use serde::Deserialize;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::de::DeTable;
use trike_topology::JointKind;
use trike_topology::atlas::{self, AtlasChain, AtlasRequest, ChainClass};
use trike_topology::graph::SimpleGraph;
use trike_topology::specialize::{
    self, DofTarget, Role, Rule, SpecializeError, Synthesis, SynthesisSpec,
};

/// Output format of `trike atlas`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AtlasFormat {
    /// One graph6 string per line (McKay's format, readable by nauty tools).
    G6,
    /// JSON: request, count and per chain graph6, edges, assortment, |Aut|.
    Json,
    /// SVG sheet of skeleton drawings.
    Svg,
}

/// `trike atlas`: enumerate all non-isomorphic (N, J) chains.
#[derive(Debug, Args)]
pub struct AtlasArgs {
    /// Number of links N (3..=14).
    #[arg(long)]
    pub links: usize,
    /// Number of joints J (N ..= N(N−1)/2).
    #[arg(long)]
    pub joints: usize,
    /// Only kinematic chains (no rigid sub-chain).
    #[arg(long)]
    pub kinematic: bool,
    /// Include fractionated chains (with a cut link).
    #[arg(long)]
    pub fractionated: bool,
    /// Only planar graphs.
    #[arg(long)]
    pub planar: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = AtlasFormat::G6)]
    pub format: AtlasFormat,
    /// Worker threads (the output does not depend on it).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Only chains whose links have at most K joints (K ≥ 2), applied during
    /// generation.
    #[arg(long, value_name = "K")]
    pub max_degree: Option<usize>,
    /// Only chains whose links have at least K joints (K ≥ 3 excludes
    /// binary links).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub min_degree: usize,
    /// List part i of n (0 ≤ i < n): the outputs of 0/n … (n−1)/n,
    /// concatenated in that order, are the full atlas.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// Output format of `trike synthesize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SynthFormat {
    /// JSON report.
    Json,
    /// SVG sheet of the feasible designs.
    Svg,
}

/// `trike synthesize`: specialize an atlas under requirements and
/// constraints read from a TOML file.
#[derive(Debug, Args)]
pub struct SynthesizeArgs {
    /// Synthesis file (TOML), e.g. configs/synthesis/paper_2f1r.toml.
    pub file: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = SynthFormat::Json)]
    pub format: SynthFormat,
    /// Worker threads for the atlas.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// Runs `trike atlas`; returns the exit code (2 for an impossible request).
pub fn run_atlas(args: &AtlasArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let shard = match args.shard.as_deref().map(crate::cmd_study::parse_shard) {
        None => atlas::Shard::FULL,
        Some(Ok((index, count))) => atlas::Shard { index, count },
        Some(Err(e)) => {
            let _ = writeln!(err, "error: {e}");
            return EXIT_USAGE;
        }
    };
    let req = AtlasRequest {
        class: if args.kinematic {
            ChainClass::Kinematic
        } else {
            ChainClass::Generalized
        },
        fractionated: args.fractionated,
        planar_only: args.planar,
        threads: args.threads,
        min_degree: args.min_degree,
        max_degree: args.max_degree,
        shard,
        ..AtlasRequest::generalized(args.links, args.joints)
    };
    let graphs = {
        let progress = AtlasProgress::new();
        let r = atlas::enumerate_graphs_with_progress(&req, &|p| progress.update(p));
        progress.finish();
        r
    };
    let graphs = match graphs {
        Ok(g) => g,
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return EXIT_USAGE;
        }
    };
    if args.format == AtlasFormat::G6 {
        // graph6 needs no automorphism group: written in blocks of lines.
        let mut s = String::new();
        for g in &graphs {
            let _ = writeln!(s, "{}", g.to_graph6());
            if s.len() > 1 << 20 {
                if out.write_all(s.as_bytes()).is_err() {
                    return EXIT_INVALID;
                }
                s.clear();
            }
        }
        if out.write_all(s.as_bytes()).is_err() {
            return EXIT_INVALID;
        }
        return 0;
    }
    let chains: Vec<AtlasChain> = graphs.iter().map(atlas_chain).collect();
    let text = match args.format {
        AtlasFormat::G6 => String::new(), // written above
        AtlasFormat::Json => {
            let v = json!({
                "links": req.links,
                "joints": req.joints,
                "class": if args.kinematic { "kinematic" } else { "generalized" },
                "fractionated_included": req.fractionated,
                "planar_only": req.planar_only,
                "min_degree": req.min_degree,
                "max_degree": req.max_degree,
                "shard": format!("{}/{}", req.shard.index, req.shard.count),
                "planar_dof": atlas::planar_dof(req.links, req.joints),
                "count": chains.len(),
                "chains": chains.iter().map(chain_json).collect::<Vec<_>>(),
            });
            pretty(&v)
        }
        AtlasFormat::Svg => {
            let items: Vec<Sketch> = chains
                .iter()
                .enumerate()
                .map(|(i, c)| Sketch {
                    title: format!(
                        "{} #{}  |Aut| {}",
                        c.graph.to_graph6(),
                        i + 1,
                        c.automorphisms
                    ),
                    graph: c.graph,
                    labels: Vec::new(),
                    joints: Vec::new(),
                })
                .collect();
            svg_sheet(&items)
        }
    };
    if out.write_all(text.as_bytes()).is_err() {
        return EXIT_INVALID;
    }
    0
}

/// An atlas chain with its automorphism group order and fractionated flag.
fn atlas_chain(g: &SimpleGraph) -> AtlasChain {
    let c = g.canonical();
    AtlasChain {
        graph: c.graph,
        automorphisms: c.group_order(),
        fractionated: atlas::is_fractionated(g),
    }
}

/// Progress of `trike atlas` on a terminal: an indicatif bar (kernels done
/// of all, chains so far) that appears once the enumeration has run for
/// [`AtlasProgress::DELAY`], so short atlases print nothing; nothing at all
/// when stderr is not a terminal.
struct AtlasProgress {
    bar: Option<indicatif::ProgressBar>,
    shown: std::sync::atomic::AtomicBool,
}

impl AtlasProgress {
    const DELAY: std::time::Duration = std::time::Duration::from_secs(2);

    fn new() -> Self {
        use std::io::IsTerminal as _;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::hidden();
            if let Ok(st) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} kernels, ETA {eta}, {msg}",
            ) {
                b.set_style(st);
            }
            b
        });
        AtlasProgress {
            bar,
            shown: std::sync::atomic::AtomicBool::new(false),
        }
    }

    fn update(&self, p: atlas::Progress) {
        let Some(b) = &self.bar else {
            return;
        };
        b.set_length(p.total as u64);
        b.set_position(p.done as u64);
        b.set_message(format!("{} chains", p.chains));
        if b.elapsed() >= Self::DELAY
            && !self.shown.swap(true, std::sync::atomic::Ordering::Relaxed)
        {
            b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn chain_json(c: &AtlasChain) -> Value {
    json!({
        "graph6": c.graph.to_graph6(),
        "edges": c.graph.edges(),
        "assortment": c.assortment(),
        "automorphisms": c.automorphisms,
        "fractionated": c.fractionated,
    })
}

fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_default();
    s.push('\n');
    s
}

/// Runs `trike synthesize FILE`; returns the exit code (1 for a file with
/// problems).
pub fn run_synthesize(args: &SynthesizeArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let spec = match load_synthesis(&args.file) {
        Ok(s) => s,
        Err(e) => {
            report_spec_error(&e, err);
            return EXIT_INVALID;
        }
    };
    let mut spec = spec;
    spec.atlas.threads = args.threads;
    let result = match specialize::synthesize(&spec) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(err, "{}: error: {e}", args.file.display());
            return EXIT_INVALID;
        }
    };
    let text = match args.format {
        SynthFormat::Json => pretty(&synthesis_json(&spec, &result)),
        SynthFormat::Svg => svg_sheet(&design_sketches(&spec, &result)),
    };
    if out.write_all(text.as_bytes()).is_err() {
        return EXIT_INVALID;
    }
    0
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

// ---------------------------------------------------------------- TOML ----

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSynthesis {
    #[serde(default)]
    note: Option<String>,
    atlas: RawAtlas,
    free_joints: Vec<String>,
    dof: RawDof,
    #[serde(rename = "role")]
    roles: Vec<RawRole>,
    #[serde(rename = "rule", default)]
    rules: Vec<RawRule>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAtlas {
    links: usize,
    joints: usize,
    class: String,
    #[serde(default)]
    fractionated: bool,
    #[serde(default)]
    planar_only: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDof {
    min: i64,
    #[serde(default)]
    max: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRole {
    name: String,
    class: String,
    min_degree: usize,
    #[serde(default)]
    max_degree: Option<usize>,
    #[serde(default)]
    ground: bool,
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    #[serde(default)]
    adjacent: Option<Vec<String>>,
    #[serde(default)]
    not_adjacent: Option<Vec<String>>,
    #[serde(default)]
    joints_of: Option<String>,
    #[serde(default)]
    to: Option<String>,
    #[serde(default)]
    joint: Option<String>,
    #[serde(default)]
    any: bool,
    #[serde(default)]
    except: Vec<String>,
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

/// Reads and parses a synthesis file.
pub fn load_synthesis(path: &Path) -> Result<SynthesisSpec, SpecError> {
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::io(path, &e))?;
    parse_synthesis(&text, path)
}

/// Parses synthesis-file text (`path` is used in messages only). Checks
/// syntax, keys and types, joint kinds, role references and the library's
/// consistency rules, each problem located by line, column and key.
pub fn parse_synthesis(text: &str, path: &Path) -> Result<SynthesisSpec, SpecError> {
    let fail = |problems: Vec<Problem>| SpecError {
        file: path.to_path_buf(),
        source_text: Arc::new(text.to_string()),
        problems,
    };
    let (doc, syntax) = DeTable::parse_recoverable(text);
    let doc = doc.get_ref();
    if !syntax.is_empty() {
        let problems = syntax
            .iter()
            .map(|e| toml_problem(text, doc, e, ProblemKind::Syntax, None))
            .collect();
        return Err(fail(problems));
    }
    let raw: RawSynthesis = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let hint = Some("the keys of a synthesis file are listed in docs/topology.md".into());
            return Err(fail(vec![toml_problem(
                text,
                doc,
                &e,
                ProblemKind::Schema,
                hint,
            )]));
        }
    };
    let _ = &raw.note;
    let problems: std::cell::RefCell<Vec<Problem>> = std::cell::RefCell::new(Vec::new());
    let mut problem = |path: KeyPath, kind: ProblemKind, message: String, hint: Option<&str>| {
        let span = span_of(doc, &path);
        let (line, col) = span.as_ref().map_or((0, 0), |s| line_col(text, s.start));
        let mut p = problems.borrow_mut();
        p.push(Problem {
            kind,
            path,
            message,
            hint: hint.map(str::to_string),
            span,
            line,
            col,
        });
        p.len()
    };
    let root = KeyPath::root();
    let class = match raw.atlas.class.as_str() {
        "kinematic" => ChainClass::Kinematic,
        "generalized" => ChainClass::Generalized,
        other => {
            problem(
                root.key("atlas").key("class"),
                ProblemKind::Value,
                format!("unknown chain class `{other}`"),
                Some("use \"kinematic\" or \"generalized\""),
            );
            ChainClass::Kinematic
        }
    };
    let atlas = AtlasRequest {
        links: raw.atlas.links,
        joints: raw.atlas.joints,
        class,
        fractionated: raw.atlas.fractionated,
        planar_only: raw.atlas.planar_only,
        threads: 1,
        ..AtlasRequest::generalized(raw.atlas.links, raw.atlas.joints)
    };
    let kind = |path: KeyPath, s: &str, problem: &mut ProblemFn<'_>| match s.parse::<JointKind>() {
        Ok(k) => Some(k),
        Err(e) => {
            problem(path, ProblemKind::Value, e.to_string(), None);
            None
        }
    };
    let mut free_joints = Vec::new();
    for (i, s) in raw.free_joints.iter().enumerate() {
        if let Some(k) = kind(root.key("free_joints").index(i), s, &mut problem) {
            free_joints.push(k);
        }
    }
    let roles: Vec<Role> = raw
        .roles
        .iter()
        .map(|r| Role {
            name: r.name.clone(),
            class: r.class.clone(),
            min_degree: r.min_degree,
            max_degree: r.max_degree,
            ground: r.ground,
        })
        .collect();
    let mut rules = Vec::new();
    for (i, r) in raw.rules.iter().enumerate() {
        let at = root.key("rule").index(i);
        let forms = [
            r.adjacent.is_some(),
            r.not_adjacent.is_some(),
            r.joints_of.is_some(),
        ]
        .iter()
        .filter(|x| **x)
        .count();
        if forms != 1 {
            problem(
                at.clone(),
                ProblemKind::Schema,
                format!(
                    "a rule needs exactly one of `adjacent`, `not_adjacent`, `joints_of`; found {forms}"
                ),
                None,
            );
            continue;
        }
        let joint = match &r.joint {
            Some(s) => match kind(at.key("joint"), s, &mut problem) {
                Some(k) => Some(k),
                None => continue,
            },
            None => None,
        };
        if let Some(role) = &r.joints_of {
            let Some(joint) = joint else {
                problem(
                    at.clone(),
                    ProblemKind::Schema,
                    "a `joints_of` rule needs `joint`".into(),
                    None,
                );
                continue;
            };
            rules.push(Rule::JointsOf {
                role: role.clone(),
                joint,
                except: r.except.clone(),
            });
            continue;
        }
        let Some(to) = r.to.clone() else {
            problem(
                at.clone(),
                ProblemKind::Schema,
                "an adjacency rule needs `to`".into(),
                None,
            );
            continue;
        };
        if let Some(list) = &r.adjacent {
            rules.push(Rule::Adjacent {
                roles: list.clone(),
                to,
                joint,
                any: r.any,
            });
        } else if let Some(list) = &r.not_adjacent {
            rules.push(Rule::NotAdjacent {
                roles: list.clone(),
                to,
            });
        }
    }
    let spec = SynthesisSpec {
        atlas,
        roles,
        rules,
        free_joints,
        dof: DofTarget {
            min: raw.dof.min,
            max: raw.dof.max,
        },
    };
    if problems.borrow().is_empty() {
        // The library's own consistency checks, located where possible.
        if let Err(e) = specialize::validate(&spec) {
            let path = match &e {
                SpecializeError::UnknownRole { rule, role } => {
                    role_key(&raw.rules, *rule, role, &root.key("rule").index(*rule))
                }
                SpecializeError::SelfRule { rule, .. } => root.key("rule").index(*rule),
                SpecializeError::Atlas(_) => root.key("atlas"),
                SpecializeError::NoFreeJoints => root.key("free_joints"),
                SpecializeError::DuplicateRole(name)
                | SpecializeError::BadDegree { role: name, .. }
                | SpecializeError::TwoGrounds(_, name) => raw
                    .roles
                    .iter()
                    .position(|r| &r.name == name)
                    .map_or(root.key("role"), |i| root.key("role").index(i)),
                _ => root.key("rule"),
            };
            let path = if let SpecializeError::DuplicateRole(name) = &e {
                raw.roles
                    .iter()
                    .rposition(|r| &r.name == name)
                    .map_or(path, |i| root.key("role").index(i))
            } else {
                path
            };
            problem(path, ProblemKind::Reference, e.to_string(), None);
        }
    }
    let mut problems = problems.into_inner();
    if problems.is_empty() {
        Ok(spec)
    } else {
        problems.sort_by_key(|p| p.span.as_ref().map_or(usize::MAX, |s| s.start));
        Err(fail(problems))
    }
}

/// The key of rule `i` that names `role` (for locating an unknown role).
fn role_key(rules: &[RawRule], i: usize, role: &str, at: &KeyPath) -> KeyPath {
    let Some(r) = rules.get(i) else {
        return at.clone();
    };
    let in_list = |key: &str, list: &Option<Vec<String>>| {
        list.as_ref()
            .and_then(|l| l.iter().position(|x| x == role))
            .map(|k| at.key(key).index(k))
    };
    if r.to.as_deref() == Some(role) {
        return at.key("to");
    }
    if r.joints_of.as_deref() == Some(role) {
        return at.key("joints_of");
    }
    in_list("adjacent", &r.adjacent)
        .or_else(|| in_list("not_adjacent", &r.not_adjacent))
        .or_else(|| in_list("except", &Some(r.except.clone())))
        .unwrap_or_else(|| at.clone())
}

/// Records a problem at a key path; returns the problem count.
type ProblemFn<'a> = dyn FnMut(KeyPath, ProblemKind, String, Option<&str>) -> usize + 'a;

// ----------------------------------------------------------------- SVG ----

/// One drawing of a sheet.
struct Sketch {
    title: String,
    graph: SimpleGraph,
    /// Vertex labels (empty: none).
    labels: Vec<String>,
    /// Joint kind symbol per edge in `graph.edges()` order (empty: all R).
    joints: Vec<char>,
}

fn design_sketches(spec: &SynthesisSpec, r: &Synthesis) -> Vec<Sketch> {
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
fn svg_sheet(items: &[Sketch]) -> String {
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
        let n = it.graph.n();
        let (cx, cy, rad) = (ox + CELL / 2.0, oy + CELL / 2.0 + 8.0, CELL * 0.36);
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
            xml(&it.title)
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
                    xml(l)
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
    s.push_str("</svg>\n");
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const PAPER: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/synthesis/paper_2f1r.toml"
    );

    fn atlas_args(links: usize, joints: usize, format: AtlasFormat) -> AtlasArgs {
        AtlasArgs {
            links,
            joints,
            kinematic: true,
            fractionated: false,
            planar: false,
            format,
            threads: 2,
            max_degree: None,
            min_degree: 0,
            shard: None,
        }
    }

    fn run_a(a: &AtlasArgs) -> (i32, String, String) {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let code = run_atlas(a, &mut out, &mut err);
        (
            code,
            String::from_utf8(out).unwrap(),
            String::from_utf8(err).unwrap(),
        )
    }

    #[test]
    fn atlas_g6_json_svg() {
        let (code, out, _) = run_a(&atlas_args(9, 11, AtlasFormat::G6));
        assert_eq!(code, 0);
        assert_eq!(out.lines().count(), 35);
        for line in out.lines() {
            let g = SimpleGraph::from_graph6(line).unwrap();
            assert_eq!((g.n(), g.edge_count()), (9, 11));
        }
        let mut a = atlas_args(9, 11, AtlasFormat::Json);
        a.fractionated = true;
        let (code, out, _) = run_a(&a);
        assert_eq!(code, 0);
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["count"], 40);
        assert_eq!(v["planar_dof"], 2);
        let (code, out, _) = run_a(&atlas_args(6, 7, AtlasFormat::Svg));
        assert_eq!(code, 0);
        assert!(out.starts_with("<svg") && out.trim_end().ends_with("</svg>"));
        assert_eq!(out.matches("<g>").count(), 2);
    }

    #[test]
    fn subcommands_are_wired_into_the_cli() {
        use crate::cli::{Cli, Command, run};
        use clap::Parser;
        let cli = Cli::try_parse_from([
            "trike",
            "atlas",
            "--links",
            "8",
            "--joints",
            "10",
            "--kinematic",
        ])
        .unwrap();
        assert!(matches!(cli.command, Command::Atlas(_)));
        let (mut out, mut err) = (Vec::new(), Vec::new());
        assert_eq!(run(cli, &mut out, &mut err), 0);
        assert_eq!(String::from_utf8(out).unwrap().lines().count(), 16);
        let cli = Cli::try_parse_from(["trike", "synthesize", PAPER, "--format", "json"]).unwrap();
        assert!(matches!(cli.command, Command::Synthesize(_)));
        let e = Cli::try_parse_from([
            "trike", "atlas", "--links", "8", "--joints", "10", "--format", "png",
        ])
        .unwrap_err();
        assert!(e.use_stderr());
        assert!(Cli::try_parse_from(["trike", "atlas", "--links", "8"]).is_err());
    }

    #[test]
    fn atlas_bad_request_exits_2() {
        let (code, out, err) = run_a(&atlas_args(9, 8, AtlasFormat::G6));
        assert_eq!(code, EXIT_USAGE);
        assert!(out.is_empty());
        assert!(err.contains("at least 9 joints"), "{err}");
        let (code, _, err) = run_a(&atlas_args(15, 20, AtlasFormat::G6));
        assert_eq!(code, EXIT_USAGE);
        assert!(err.contains("at most 14 links"));
        let mut a = atlas_args(9, 11, AtlasFormat::G6);
        a.shard = Some("2/2".into());
        let (code, _, err) = run_a(&a);
        assert_eq!(code, EXIT_USAGE);
        assert!(err.contains("0 ≤ i < n"), "{err}");
        a.shard = None;
        a.max_degree = Some(1);
        let (code, _, err) = run_a(&a);
        assert_eq!(code, EXIT_USAGE);
        assert!(err.contains("link degrees in 0..=1"), "{err}");
    }

    #[test]
    fn atlas_degree_bounds_and_shards() {
        // links with at most three joints: 19 kinematic (9, 11) chains
        let mut a = atlas_args(9, 11, AtlasFormat::G6);
        a.max_degree = Some(3);
        let (code, out, _) = run_a(&a);
        assert_eq!(code, 0);
        assert_eq!(out.lines().count(), 19);
        for line in out.lines() {
            let g = SimpleGraph::from_graph6(line).unwrap();
            assert!((0..g.n()).all(|v| g.degree(v) <= 3));
        }
        // no binary link on 8 links and 12 joints: the 5 connected cubic
        // graphs on 8 vertices (none has a cut vertex)
        let mut a = atlas_args(8, 12, AtlasFormat::G6);
        a.kinematic = false;
        a.min_degree = 3;
        let (_, out, _) = run_a(&a);
        assert_eq!(out.lines().count(), 5);
        assert!(out.lines().all(|l| {
            let g = SimpleGraph::from_graph6(l).unwrap();
            (0..g.n()).all(|v| g.degree(v) == 3)
        }));
        // shards concatenate into the full output, byte for byte
        let mut a = atlas_args(10, 13, AtlasFormat::G6);
        let (_, full, _) = run_a(&a);
        let mut cat = String::new();
        for i in 0..3 {
            a.shard = Some(format!("{i}/3"));
            let (code, part, _) = run_a(&a);
            assert_eq!(code, 0);
            cat.push_str(&part);
        }
        assert_eq!(cat, full);
        assert_eq!(full.lines().count(), 230);
    }

    #[test]
    fn paper_synthesis_file() {
        let spec = load_synthesis(Path::new(PAPER)).unwrap();
        assert_eq!(spec.roles.len(), 8);
        assert_eq!(spec.rules.len(), 15);
        assert_eq!(
            spec.free_joints,
            [JointKind::Revolute, JointKind::Spherical]
        );
        let a = SynthesizeArgs {
            file: PAPER.into(),
            format: SynthFormat::Json,
            threads: 2,
        };
        let (mut out, mut err) = (Vec::new(), Vec::new());
        assert_eq!(run_synthesize(&a, &mut out, &mut err), 0);
        let v: Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v["atlas"]["count"], 35);
        assert_eq!(v["feasible_designs"], 2);
        assert_eq!(v["designs"][0]["joint_options"][0]["signature"], "5R1P5S");
        let a = SynthesizeArgs {
            format: SynthFormat::Svg,
            ..a
        };
        let mut out = Vec::new();
        assert_eq!(run_synthesize(&a, &mut out, &mut err), 0);
        assert!(String::from_utf8(out).unwrap().contains("KS1"));
    }

    fn problem_of(text: &str) -> Problem {
        let e = parse_synthesis(text, Path::new("x.toml")).unwrap_err();
        e.problems[0].clone()
    }

    #[test]
    fn synthesis_errors_name_line_column_and_key() {
        let text = std::fs::read_to_string(PAPER).unwrap();
        // unknown joint type
        let bad = text.replacen("joint = \"P\"", "joint = \"X\"", 1);
        let p = problem_of(&bad);
        assert_eq!(p.path.to_string(), "rule[3].joint");
        assert!(p.message.contains("unknown joint type `X`"));
        let line = bad.lines().position(|l| l.contains("\"X\"")).unwrap() + 1;
        assert_eq!((p.line, p.col), (line, 9));
        // unknown role in a rule
        let p = problem_of(&text.replacen("to = \"KS\"", "to = \"KQ\"", 1));
        assert_eq!(p.path.to_string(), "rule[9].to");
        assert!(p.message.contains("`KQ`"));
        let line = text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.contains("to = \"KS\""))
            .map(|(i, _)| i + 1)
            .next()
            .unwrap();
        assert_eq!((p.line, p.col), (line, 6));
        let p = problem_of(&text.replacen(
            "adjacent = [\"KY\", \"KI\"]",
            "adjacent = [\"KY\", \"KJ\"]",
            1,
        ));
        assert_eq!(p.path.to_string(), "rule[6].adjacent[1]");
        // contradictory constraints
        let extra = "\n[[rule]]\nadjacent = [\"KW\"]\nto = \"KF\"\n";
        let p = problem_of(&format!("{text}{extra}"));
        assert!(p.message.contains("contradictory"), "{}", p.message);
        // unknown key, with location
        let p = problem_of(&text.replacen("min_degree = 3 ", "min_degre = 3 ", 1));
        assert!(p.message.contains("unknown field"), "{}", p.message);
        assert!(p.line > 0);
        // bad class and bad atlas
        let p = problem_of(&text.replacen("class = \"kinematic\"", "class = \"rigid\"", 1));
        assert_eq!(p.path.to_string(), "atlas.class");
        let p = problem_of(&text.replacen("joints = 11", "joints = 3", 1));
        assert_eq!(p.path.to_string(), "atlas");
        // syntax
        let p = problem_of("[atlas\nlinks = 9");
        assert_eq!(p.kind, ProblemKind::Syntax);
        assert_eq!(p.line, 1);
        // missing file
        let a = SynthesizeArgs {
            file: "/nonexistent/x.toml".into(),
            format: SynthFormat::Json,
            threads: 1,
        };
        let (mut out, mut err) = (Vec::new(), Vec::new());
        assert_eq!(run_synthesize(&a, &mut out, &mut err), EXIT_INVALID);
    }
}
