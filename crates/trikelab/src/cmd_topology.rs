//! `trike atlas` and `trike synthesize`: number synthesis and specialization
//! (paper §2.2) from the command line — arguments, one call to
//! `trike-topology`, rendering by [`crate::render::topology`]. The synthesis
//! file is read by [`crate::spec::synthesis`]. See docs/topology.md.

use crate::cli::{EXIT_INVALID, EXIT_USAGE, report_spec_error};
use crate::progress::DelayedBar;
use crate::render::topology::{
    Sketch, chain_json, design_sketches, pretty, svg_sheet, synthesis_json,
};
use crate::spec::synthesis::load_synthesis;
use clap::{Args, ValueEnum};
use serde_json::json;
use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;
use trike_topology::atlas::{self, AtlasChain, AtlasRequest, ChainClass};
use trike_topology::graph::SimpleGraph;
use trike_topology::specialize;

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

/// The library request of `trike atlas`'s arguments.
fn request(args: &AtlasArgs) -> Result<AtlasRequest, String> {
    let shard = match args.shard.as_deref().map(crate::cmd_study::parse_shard) {
        None => atlas::Shard::FULL,
        Some(Ok((index, count))) => atlas::Shard { index, count },
        Some(Err(e)) => return Err(e),
    };
    Ok(AtlasRequest {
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
    })
}

/// Runs `trike atlas`; returns the exit code (2 for an impossible request).
pub fn run_atlas(args: &AtlasArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let graphs = request(args).and_then(|req| {
        let bar =
            DelayedBar::new("{elapsed_precise} [{bar:30}] {pos}/{len} kernels, ETA {eta}, {msg}");
        let r = atlas::enumerate_graphs_with_progress(&req, &|p| {
            bar.update(p.done, p.total, || format!("{} chains", p.chains))
        });
        bar.finish();
        r.map(|g| (req, g)).map_err(|e| e.to_string())
    });
    let (req, graphs) = match graphs {
        Ok(g) => g,
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return EXIT_USAGE;
        }
    };
    let written = match args.format {
        AtlasFormat::G6 => write_graph6(&graphs, out),
        AtlasFormat::Json => out.write_all(atlas_json(args, &req, &graphs).as_bytes()),
        AtlasFormat::Svg => out.write_all(atlas_svg(&graphs).as_bytes()),
    };
    if written.is_err() {
        return EXIT_INVALID;
    }
    0
}

/// graph6 needs no automorphism group: written in blocks of lines.
fn write_graph6(graphs: &[SimpleGraph], out: &mut dyn Write) -> std::io::Result<()> {
    let mut s = String::new();
    for g in graphs {
        let _ = writeln!(s, "{}", g.to_graph6());
        if s.len() > 1 << 20 {
            out.write_all(s.as_bytes())?;
            s.clear();
        }
    }
    out.write_all(s.as_bytes())
}

fn atlas_json(args: &AtlasArgs, req: &AtlasRequest, graphs: &[SimpleGraph]) -> String {
    let chains: Vec<AtlasChain> = graphs.iter().map(atlas_chain).collect();
    pretty(&json!({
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
    }))
}

fn atlas_svg(graphs: &[SimpleGraph]) -> String {
    let items: Vec<Sketch> = graphs
        .iter()
        .map(atlas_chain)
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

/// An atlas chain with its automorphism group order and fractionated flag.
fn atlas_chain(g: &SimpleGraph) -> AtlasChain {
    let c = g.canonical();
    AtlasChain {
        graph: c.graph,
        automorphisms: c.group_order(),
        fractionated: atlas::is_fractionated(g),
    }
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

#[cfg(test)]
#[path = "cmd_topology_tests.rs"]
mod tests;
