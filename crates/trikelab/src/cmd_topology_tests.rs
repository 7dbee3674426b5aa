//! Tests of `trike atlas`, `trike synthesize` and the synthesis file format.

#![allow(clippy::unwrap_used, clippy::expect_used)]
use super::*;
use crate::spec::error::{Problem, ProblemKind};
use crate::spec::synthesis::parse_synthesis;
use serde_json::Value;
use std::path::Path;
use trike_topology::JointKind;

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
