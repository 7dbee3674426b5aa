//! `trike run FILE…` and `trike compare A B …`: the whole pipeline on one
//! or more vehicles — check, kinematics, springs, stability on the file's
//! tires, and the four routes with the preview rider — into one
//! self-contained HTML report (with the same tables as text beside it).
//! Several files are compared side by side (the paper's §4: reference,
//! research and optimised): every route figure plots them together.
//!
//! Glue only: each section is the library call of its command
//! (`check::summarize`, `Vehicle::kinematics`, `springs::size_springs`, the
//! stability analysis of `trike eigen`, `routes::drive`), rendered.

use crate::plot::{Series, line_plot};
use crate::routes::{RunReport, read_route, report, setup, vehicle_width_m};
use clap::Args;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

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

use crate::render::xml_escape as esc;

struct VehicleRun {
    name: String,
    sections: Vec<(String, String)>,
    routes: Vec<(String, Vec<RunReport>, Vec<trike_dynamics::route::RouteRun>)>,
    /// What could not be computed (errors).
    problems: Vec<String>,
    /// Handling tests not passed (results, not errors).
    findings: Vec<String>,
}

fn one(
    file: &Path,
    routes: &[(PathBuf, crate::routes::RouteFile)],
    speeds: &Option<Vec<f64>>,
) -> VehicleRun {
    let mut r = VehicleRun {
        name: file.display().to_string(),
        sections: Vec::new(),
        routes: Vec::new(),
        problems: Vec::new(),
        findings: Vec::new(),
    };
    let v = match crate::Vehicle::load(file) {
        Ok(v) => v,
        Err(e) => {
            r.problems.push(e.to_string());
            return r;
        }
    };
    r.name = v.name().to_string();
    r.sections
        .push(("Vehicle".into(), crate::check::render_text(&v.check())));
    match v.kinematics() {
        Ok(k) => r.sections.push((
            "Kinematics".into(),
            crate::render::kinematics::render_text(&k),
        )),
        Err(e) => r.problems.push(format!(
            "kinematics: {}",
            crate::vehicle::kinematics::message(&e)
        )),
    }
    match v.springs(
        (1.0, 2.0),
        &trike_suspension::sizing::SizingOptions::exact(),
    ) {
        Ok(s) => r.sections.push((
            "Springs and dampers".into(),
            crate::springs::render_text(&s),
        )),
        Err(crate::ApiError::Analysis { message, .. }) => {
            r.problems.push(format!("springs: {message}"))
        }
        Err(e) => r.problems.push(format!("springs: {e}")),
    }
    let f = file.display().to_string();
    let (code, out, err) = crate::cli::run_args(&["eigen", &f, "--speeds", "0.5:15:0.5"]);
    if code == 0 {
        r.sections
            .push(("Stability of straight running (0.5–15 m/s)".into(), out));
    } else {
        r.problems.push(format!("stability: {err}"));
    }
    let veh = match v.route_vehicle() {
        Ok(x) => x,
        Err(crate::ApiError::Lowering { message, .. }) => {
            r.problems.push(format!("routes: {message}"));
            return r;
        }
        Err(e) => {
            r.problems.push(format!("routes: {e}"));
            return r;
        }
    };
    for (rp, rf) in routes {
        let st = match setup(rp, rf, vehicle_width_m(&veh.spec)) {
            Ok(s) => s,
            Err(e) => {
                r.problems.push(e);
                continue;
            }
        };
        let sp = speeds.clone().unwrap_or_else(|| st.speeds_mps.clone());
        match v.drive(&st, &sp, crate::routes::threads()) {
            Ok(runs) => {
                let mut reps = Vec::new();
                let mut keep = Vec::new();
                for run in runs {
                    match run {
                        Ok(run) => {
                            let rep = report(&veh.name, &run);
                            if !rep.passed {
                                r.findings.push(format!(
                                    "{} at {:.0} km/h: {}",
                                    rep.route, rep.speed_kmh, rep.outcome
                                ));
                            }
                            reps.push(rep);
                            keep.push(run);
                        }
                        Err(e) => r.problems.push(e),
                    }
                }
                r.routes.push((st.route.name.clone(), reps, keep));
            }
            Err(crate::ApiError::Analysis { message, .. }) => r.problems.push(message),
            Err(e) => r.problems.push(e.to_string()),
        }
    }
    r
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
    let mut routes = Vec::new();
    match std::fs::read_dir(&a.routes_dir) {
        Ok(rd) => {
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            files.sort();
            for f in files {
                match read_route(&f) {
                    Ok(r) => routes.push((f, r)),
                    Err(e) => {
                        let _ = writeln!(err, "{e}");
                        return crate::cli::EXIT_INVALID;
                    }
                }
            }
        }
        Err(e) => {
            let _ = writeln!(err, "{}: cannot read: {e}", a.routes_dir.display());
            return crate::cli::EXIT_USAGE;
        }
    }
    let t0 = std::time::Instant::now();
    let runs: Vec<VehicleRun> = a.files.iter().map(|f| one(f, &routes, &speeds)).collect();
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

fn render_text(runs: &[VehicleRun]) -> String {
    let mut s = String::new();
    for r in runs {
        let _ = writeln!(s, "==== {}", r.name);
        for (title, body) in &r.sections {
            let _ = writeln!(s, "--- {title}\n{body}");
        }
        let _ = writeln!(
            s,
            "--- Routes (route torque N·m, peak torque N·m, RMS lateral error mm, pass)"
        );
        for (route, reps, _) in &r.routes {
            let cells: Vec<String> = reps
                .iter()
                .map(|x| {
                    format!(
                        "{:.0} km/h {:.3}/{:.3}/{:.1}/{}",
                        x.speed_kmh,
                        x.route_torque_nm,
                        x.peak_torque_nm,
                        x.rms_lateral_error_m * 1e3,
                        if x.passed { "pass" } else { "FAIL" }
                    )
                })
                .collect();
            let _ = writeln!(s, "  {route}: {}", cells.join("; "));
        }
        for p in &r.problems {
            let _ = writeln!(s, "  problem: {p}");
        }
        for f in &r.findings {
            let _ = writeln!(s, "  not passed: {f}");
        }
    }
    s
}

fn render_html(runs: &[VehicleRun], seconds: f64) -> String {
    let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>trike run: {}</title><style>\
body{{font-family:sans-serif;margin:2em;max-width:1100px}}pre{{background:#f6f6f6;padding:0.6em;overflow-x:auto;font-size:12px}}\
table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}th{{background:#eee}}\
td.l{{text-align:left}}.bad{{color:#b00}}</style></head><body>\n",
        esc(&names.join(", "))
    );
    let _ = writeln!(
        h,
        "<h1>{}</h1><p>check, kinematics, springs, stability and the four routes with the preview rider ({seconds:.1} s).</p>",
        esc(&names.join(" vs "))
    );
    for r in runs {
        for p in &r.problems {
            let _ = writeln!(
                h,
                "<p class=\"bad\">{}: could not compute: {}</p>",
                esc(&r.name),
                esc(p)
            );
        }
        for f in &r.findings {
            let _ = writeln!(
                h,
                "<p class=\"bad\">{}: not passed: {}</p>",
                esc(&r.name),
                esc(f)
            );
        }
    }
    // Routes first: the vehicles side by side.
    let mut route_names: Vec<String> = runs
        .iter()
        .flat_map(|r| r.routes.iter().map(|x| x.0.clone()))
        .collect();
    route_names.sort();
    route_names.dedup();
    for rn in &route_names {
        let _ = writeln!(h, "<h2>Route {}</h2>", esc(rn));
        let per: Vec<(&str, &Vec<RunReport>, &Vec<trike_dynamics::route::RouteRun>)> = runs
            .iter()
            .filter_map(|r| {
                r.routes
                    .iter()
                    .find(|x| &x.0 == rn)
                    .map(|x| (r.name.as_str(), &x.1, &x.2))
            })
            .collect();
        let series = |f: &dyn Fn(&RunReport) -> Option<f64>| -> Vec<Series> {
            per.iter()
                .map(|(n, reps, _)| Series {
                    name: n.to_string(),
                    points: reps
                        .iter()
                        .filter_map(|x| f(x).map(|y| (x.speed_kmh, y)))
                        .collect(),
                    dashed: false,
                })
                .collect()
        };
        h.push_str(&line_plot(
            &format!("{rn}: route steering torque"),
            "speed, km/h",
            "steering torque, N·m",
            &series(&|x| Some(x.route_torque_nm)),
        ));
        let mut ix: Vec<String> = per
            .iter()
            .flat_map(|(_, reps, _)| {
                reps.iter()
                    .flat_map(|x| x.indexes.iter().map(|i| i.0.clone()))
            })
            .collect();
        ix.sort();
        ix.dedup();
        for n in ix
            .iter()
            .filter(|n| !n.starts_with("slip_") && n.as_str() != "cone_frequency_hz")
        {
            h.push_str(&line_plot(
                &format!("{rn}: {n}"),
                "speed, km/h",
                n,
                &series(&|x| x.indexes.iter().find(|i| &i.0 == n).map(|i| i.1)),
            ));
        }
        // Time histories at the middle speed.
        let mut hist = Vec::new();
        for (n, _, kept) in &per {
            if let Some(run) = kept.get(kept.len() / 2) {
                hist.push(Series {
                    name: format!("{n} torque at {:.0} km/h, N·m", run.speed_mps * 3.6),
                    points: run
                        .samples
                        .iter()
                        .map(|s| (s.t_s, s.steer_torque_nm))
                        .collect(),
                    dashed: false,
                });
                hist.push(Series {
                    name: format!("{n} roll, deg"),
                    points: run
                        .samples
                        .iter()
                        .map(|s| (s.t_s, s.roll_rad.to_degrees()))
                        .collect(),
                    dashed: true,
                });
            }
        }
        h.push_str(&line_plot(
            &format!("{rn}: time histories"),
            "time, s",
            "torque (N·m), roll (deg)",
            &hist,
        ));
        h.push_str("<table><tr><th class=\"l\">vehicle</th><th>km/h</th><th>result</th><th>route τ, N·m</th><th>peak τ, N·m</th><th>RMS error, mm</th><th>peak roll, °</th></tr>\n");
        for (n, reps, _) in &per {
            for x in reps.iter() {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\">{}</td><td>{:.0}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.2}</td><td>{:.2}</td></tr>",
                    esc(n),
                    x.speed_kmh,
                    if x.passed {
                        "pass"
                    } else {
                        "<span class=\"bad\">FAIL</span>"
                    },
                    x.route_torque_nm,
                    x.peak_torque_nm,
                    x.rms_lateral_error_m * 1e3,
                    x.peak_roll_deg
                );
            }
        }
        h.push_str("</table>\n");
    }
    for r in runs {
        for (title, body) in &r.sections {
            let _ = writeln!(
                h,
                "<h2>{}: {}</h2><pre>{}</pre>",
                esc(&r.name),
                esc(title),
                esc(body)
            );
        }
    }
    h.push_str("</body></html>\n");
    h
}
