//! `trike run FILE…` and `trike compare A B …`: the whole pipeline on one
//! or more vehicles — check, kinematics, springs, stability on the file's
//! tires, and the four routes with the preview rider — into one
//! self-contained HTML report (with the same tables as text beside it).
//! Several files are compared side by side (the paper's §4: reference,
//! research and optimised): every route figure plots them together.
//!
//! Argument parsing, [`crate::pipeline::run_vehicle`] per file, and
//! [`crate::render::run`]. Each section is the library call of its command
//! (`check::summarize`, `Vehicle::kinematics`, `springs::size_springs`, the
//! stability analysis of `trike eigen`, `routes::drive`), rendered.

use crate::pipeline::{VehicleRun, read_routes_dir, run_vehicle};
use crate::render::run::{render_html, render_text};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// `trike run` / `trike compare`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Vehicle files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Folder of route files.
    #[arg(long, default_value = "configs/routes")]
    pub routes_dir: PathBuf,
    /// Output directory for `report.html` and `report.txt` (default:
    /// `run_<first vehicle>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Speeds of the routes (default: each route file's), as in `trike
    /// route`.
    #[arg(long, allow_hyphen_values = true)]
    pub speeds: Option<String>,
}

/// Runs the command: exit 0 when the report is written with every section
/// computed (a route not passed is a result, listed in the report, not an
/// error), 1 when a section could not be computed (the report is written
/// with what was), 2 for bad arguments.
pub fn run(a: &RunArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let speeds = match a
        .speeds
        .as_deref()
        .map(crate::cmd_route::parse_speed_list)
        .transpose()
    {
        Ok(s) => s,
        Err(e) => {
            let _ = writeln!(err, "error: --speeds {e}");
            return crate::cli::EXIT_USAGE;
        }
    };
    let routes = match read_routes_dir(&a.routes_dir) {
        Ok(r) => r,
        Err((usage, e)) => {
            let _ = writeln!(err, "{e}");
            return if usage {
                crate::cli::EXIT_USAGE
            } else {
                crate::cli::EXIT_INVALID
            };
        }
    };
    let t0 = std::time::Instant::now();
    let runs: Vec<VehicleRun> = a
        .files
        .iter()
        .map(|f| run_vehicle(f, &routes, &speeds))
        .collect();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("run_{}", runs[0].name)));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        let _ = writeln!(err, "{}: cannot create: {e}", dir.display());
        return crate::cli::EXIT_INVALID;
    }
    let text = render_text(&runs);
    let html = render_html(&runs, t0.elapsed().as_secs_f64());
    for (name, body) in [("report.txt", &text), ("report.html", &html)] {
        if let Err(e) = crate::study::write_atomic(&dir.join(name), body.as_bytes()) {
            let _ = writeln!(err, "{e}");
            return crate::cli::EXIT_INVALID;
        }
    }
    let _ = out.write_all(text.as_bytes());
    let _ = writeln!(out, "wrote {}/report.html and report.txt", dir.display());
    let problems: Vec<&String> = runs.iter().flat_map(|r| r.problems.iter()).collect();
    for p in &problems {
        let _ = writeln!(err, "problem: {p}");
    }
    for r in &runs {
        for f in &r.findings {
            let _ = writeln!(out, "{}: not passed: {f}", r.name);
        }
    }
    if problems.is_empty() {
        0
    } else {
        crate::cli::EXIT_INVALID
    }
}
