//! Golden outputs of every `trike` command on the shipped configs
//! (issue 14): written before the orchestrator was restructured, so that a
//! move of analysis between crates that changes any byte of any command's
//! output — stdout or the files it writes — fails here.
//!
//! `TRIKE_BLESS=1 cargo test --test e2e golden` rewrites the files under
//! `tests/golden/`; a commit that does so must say why the output changed.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One command: a case name (the directory under `tests/golden/`) and its
/// arguments; `{out}` is replaced by the case's output directory.
struct Case {
    name: &'static str,
    args: &'static [&'static str],
}

const R: &str = "configs/vehicles/research_2f1r.toml";
const F: &str = "configs/vehicles/reference_2f1r.toml";
const B: &str = "configs/vehicles/benchmark_bicycle.toml";
const BT: &str = "configs/vehicles/benchmark_bicycle_tires.toml";
const RIG: &str = "configs/rigs/double_wishbone_rack.toml";

macro_rules! case {
    ($name:expr, [$($a:expr),* $(,)?]) => {
        Case { name: $name, args: &[$($a),*] }
    };
}

/// Cases fast enough for a debug build.
const FAST: &[Case] = &[
    case!("check_research_json", ["check", R, "--format", "json"]),
    case!("check_research_text", ["check", R]),
    case!("check_reference_json", ["check", F, "--format", "json"]),
    case!("check_bicycle_json", ["check", B, "--format", "json"]),
    case!(
        "check_bicycle_tires_json",
        ["check", BT, "--format", "json"]
    ),
    case!("check_rig_json", ["check", RIG, "--format", "json"]),
    case!("springs_research_json", ["springs", R, "--format", "json"]),
    case!("springs_research_text", ["springs", R]),
    case!("springs_research_paper", ["springs", R, "--paper"]),
    case!("springs_reference_json", ["springs", F, "--format", "json"]),
    case!(
        "kinematics_research_json",
        ["kinematics", R, "--format", "json"]
    ),
    case!("kinematics_research_text", ["kinematics", R]),
    case!(
        "kinematics_reference_json",
        ["kinematics", F, "--format", "json"]
    ),
    case!("kinematics_reference_text", ["kinematics", F]),
    case!(
        "kinematics_bicycle_json",
        ["kinematics", B, "--format", "json"]
    ),
    case!(
        "kinematics_rig_json",
        ["kinematics", RIG, "--format", "json"]
    ),
    case!("kinematics_rig_text", ["kinematics", RIG]),
    case!("clearance_research", ["kinematics", R, "--clearance"]),
    case!("clearance_reference", ["kinematics", F, "--clearance"]),
    case!(
        "sweep_research_travel",
        ["kinematics", R, "--sweep", "travel", "--out", "{out}"]
    ),
    case!(
        "sweep_research_steer",
        ["kinematics", R, "--sweep", "steer", "--out", "{out}"]
    ),
    case!(
        "sweep_research_tilt",
        ["kinematics", R, "--sweep", "tilt", "--out", "{out}"]
    ),
    case!(
        "sweep_reference_opposite",
        ["kinematics", F, "--sweep", "opposite", "--out", "{out}"]
    ),
    case!(
        "sweep_reference_single",
        ["kinematics", F, "--sweep", "single", "--out", "{out}"]
    ),
    case!(
        "sweep_rig_grid",
        ["kinematics", RIG, "--sweep", "grid", "--out", "{out}"]
    ),
    case!(
        "sensitivity_research_json",
        ["sensitivity", R, "--format", "json"]
    ),
    case!("sensitivity_reference_text", ["sensitivity", F]),
    case!(
        "sensitivity_rig_json",
        ["sensitivity", RIG, "--format", "json"]
    ),
    case!("eigen_bicycle_json", ["eigen", B, "--format", "json"]),
    case!("eigen_bicycle_text", ["eigen", B, "--out", "{out}"]),
    case!(
        "atlas_9_11_json",
        [
            "atlas", "--links", "9", "--joints", "11", "--format", "json"
        ]
    ),
    case!(
        "atlas_10_13_kinematic",
        ["atlas", "--links", "10", "--joints", "13", "--kinematic"]
    ),
    case!(
        "atlas_8_10_svg",
        ["atlas", "--links", "8", "--joints", "10", "--format", "svg"]
    ),
    case!(
        "synthesize_json",
        [
            "synthesize",
            "configs/synthesis/paper_2f1r.toml",
            "--format",
            "json"
        ]
    ),
    case!(
        "synthesize_text",
        ["synthesize", "configs/synthesis/paper_2f1r.toml"]
    ),
    case!(
        "synthesize_svg",
        [
            "synthesize",
            "configs/synthesis/paper_2f1r.toml",
            "--format",
            "svg"
        ]
    ),
    case!(
        "taguchi_array_l16",
        ["taguchi", "array", "L16(4^5)", "--format", "json"]
    ),
    case!("taguchi_array_l18", ["taguchi", "array", "L18(2^1 3^7)"]),
    case!(
        "taguchi_analyze_text",
        [
            "taguchi",
            "analyze",
            "--array",
            "L9(3^4)",
            "--data",
            "tests/golden/inputs/l9_worksheet.csv",
            "--sn",
            "larger",
            "--pool",
            "D",
            "--predict",
            "A3B3C3D1",
            "--confirm-runs",
            "3"
        ]
    ),
    case!(
        "taguchi_analyze_json",
        [
            "taguchi",
            "analyze",
            "--array",
            "L9(3^4)",
            "--data",
            "tests/golden/inputs/l9_worksheet.csv",
            "--response",
            "y2",
            "--sn",
            "larger",
            "--pool",
            "B",
            "--format",
            "json"
        ]
    ),
    case!(
        "taguchi_analyze_svg",
        [
            "taguchi",
            "analyze",
            "--array",
            "L9(3^4)",
            "--data",
            "tests/golden/inputs/l9_worksheet.csv",
            "--sn",
            "smaller",
            "--format",
            "svg"
        ]
    ),
];

/// Cases on tires (eigen, trims, simulations, routes): release only.
const SLOW: &[Case] = &[
    case!("eigen_research_json", ["eigen", R, "--format", "json"]),
    case!(
        "eigen_research_text",
        ["eigen", R, "--frf", "0.2:3:0.4", "--out", "{out}"]
    ),
    case!("eigen_reference_csv", ["eigen", F, "--format", "csv"]),
    case!(
        "eigen_research_rolling_json",
        ["eigen", R, "--rolling", "--format", "json"]
    ),
    case!(
        "eigen_bicycle_tires_json",
        ["eigen", BT, "--format", "json"]
    ),
    case!(
        "trim_research_json",
        [
            "trim",
            R,
            "--speeds",
            "10:20:5km/h",
            "--radius",
            "20",
            "--format",
            "json"
        ]
    ),
    case!(
        "trim_reference_text",
        [
            "trim", F, "--speed", "15km/h", "--radius", "-20", "--modes", "--out", "{out}"
        ]
    ),
    case!(
        "simulate_research",
        [
            "simulate",
            R,
            "--speed",
            "30km/h",
            "--duration",
            "3",
            "--out",
            "{out}"
        ]
    ),
    case!(
        "simulate_reference_torque",
        [
            "simulate",
            F,
            "--speed",
            "20km/h",
            "--torque",
            "step:1:0.5",
            "--hold-speed",
            "--duration",
            "3",
            "--out",
            "{out}"
        ]
    ),
    case!(
        "simulate_research_rolling",
        [
            "simulate",
            R,
            "--speed",
            "5",
            "--rolling",
            "--duration",
            "2",
            "--out",
            "{out}"
        ]
    ),
    case!(
        "simulate_bicycle_json",
        [
            "simulate",
            B,
            "--speed",
            "5",
            "--duration",
            "0.5",
            "--dt",
            "0.1",
            "--format",
            "json"
        ]
    ),
    case!(
        "simulate_bicycle",
        [
            "simulate",
            B,
            "--speed",
            "5",
            "--duration",
            "3",
            "--out",
            "{out}"
        ]
    ),
    case!(
        "route_research_lane_change_json",
        [
            "route",
            R,
            "--route",
            "configs/routes/lane_change.toml",
            "--speeds",
            "30km/h",
            "--format",
            "json"
        ]
    ),
    case!(
        "route_reference_slalom",
        [
            "route",
            F,
            "--route",
            "configs/routes/slalom.toml",
            "--speeds",
            "20km/h",
            "--out",
            "{out}"
        ]
    ),
    case!(
        "route_research_circle_csv",
        [
            "route",
            R,
            "--route",
            "configs/routes/steady_circle.toml",
            "--speeds",
            "20km/h",
            "--format",
            "csv"
        ]
    ),
];

fn golden_dir(case: &str) -> PathBuf {
    root().join("tests/golden").join(case)
}

/// Runs a case; returns its files: `exit` (the code), `stdout`, `stderr`,
/// and every file it wrote under `{out}` (as `out/<name>`), sorted.
fn run(case: &Case) -> Vec<(String, Vec<u8>)> {
    let out_rel = format!("target/golden/{}", case.name);
    let out_abs = root().join(&out_rel);
    let _ = std::fs::remove_dir_all(&out_abs);
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| a.replace("{out}", &out_rel))
        .collect();
    let o = Command::new(env!("CARGO_BIN_EXE_trike"))
        .args(&args)
        .current_dir(root())
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let mut files = vec![
        (
            "exit".to_string(),
            format!("{}\n", o.status.code().unwrap_or(-1)).into_bytes(),
        ),
        ("stdout".to_string(), o.stdout),
        ("stderr".to_string(), o.stderr),
    ];
    if out_abs.is_dir() {
        let mut names: Vec<PathBuf> = walk(&out_abs);
        names.sort();
        for p in names {
            let rel = p.strip_prefix(&out_abs).unwrap_or(&p).display().to_string();
            files.push((format!("out/{rel}"), std::fs::read(&p).unwrap_or_default()));
        }
    }
    files
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                v.extend(walk(&p));
            } else {
                v.push(p);
            }
        }
    }
    v
}

/// The first line where `a` and `b` differ, for the failure message.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let a = String::from_utf8_lossy(a);
    let b = String::from_utf8_lossy(b);
    for (i, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x != y {
            return format!("line {}:\n  golden: {x}\n  now:    {y}", i + 1);
        }
    }
    format!(
        "lengths differ: golden {} lines, now {} lines",
        a.lines().count(),
        b.lines().count()
    )
}

fn check(cases: &[Case]) {
    let bless = std::env::var_os("TRIKE_BLESS").is_some();
    let mut failures = Vec::new();
    for case in cases {
        let files = run(case);
        let dir = golden_dir(case.name);
        if bless {
            let _ = std::fs::remove_dir_all(&dir);
            for (name, bytes) in &files {
                let p = dir.join(name);
                std::fs::create_dir_all(p.parent().unwrap_or(&dir)).unwrap();
                std::fs::write(&p, bytes).unwrap();
            }
            continue;
        }
        let mut expected: Vec<PathBuf> = walk(&dir);
        expected.sort();
        let expected: Vec<String> = expected
            .iter()
            .map(|p| p.strip_prefix(&dir).unwrap_or(p).display().to_string())
            .collect();
        let got: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
        let mut want = expected.clone();
        want.sort();
        let mut have = got.clone();
        have.sort();
        if want != have {
            failures.push(format!(
                "{}: files differ: golden {want:?}, now {have:?}",
                case.name
            ));
            continue;
        }
        for (name, bytes) in &files {
            let g = std::fs::read(dir.join(name)).unwrap_or_default();
            if &g != bytes {
                failures.push(format!(
                    "{} {name}: {}",
                    case.name,
                    first_difference(&g, bytes)
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} golden output(s) changed (TRIKE_BLESS=1 rewrites them; say why in the commit):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn golden_outputs_of_the_fast_commands() {
    check(FAST);
}

#[test]
#[ignore = "release: eigen, trims, simulations and routes on tires"]
fn golden_outputs_of_the_commands_on_tires() {
    check(SLOW);
}
