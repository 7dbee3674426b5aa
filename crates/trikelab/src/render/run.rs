//! `trike run` / `trike compare` reports: text, and one self-contained
//! HTML page (inline SVG figures from [`crate::plot`]).

use super::xml_escape as esc;
use crate::pipeline::VehicleRun;
use crate::plot::{Series, line_plot};
use crate::routes::RunReport;
use std::fmt::Write as _;

/// The report as text.
pub fn render_text(runs: &[VehicleRun]) -> String {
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

/// The report as one HTML page.
pub fn render_html(runs: &[VehicleRun], seconds: f64) -> String {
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
        html_route(&mut h, rn, runs);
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

/// One route: its figures (route torque and every index against speed,
/// time histories at the middle speed) and its table, the vehicles side by
/// side.
fn html_route(h: &mut String, rn: &str, runs: &[VehicleRun]) {
    let _ = writeln!(h, "<h2>Route {}</h2>", esc(rn));
    let per: Vec<PerVehicle<'_>> = runs
        .iter()
        .filter_map(|r| {
            r.routes
                .iter()
                .find(|x| x.0 == rn)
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
    html_route_table(h, &per);
}

/// Per vehicle: its name, reports and runs on one route.
type PerVehicle<'a> = (
    &'a str,
    &'a Vec<RunReport>,
    &'a Vec<trike_dynamics::route::RouteRun>,
);

fn html_route_table(h: &mut String, per: &[PerVehicle<'_>]) {
    h.push_str("<table><tr><th class=\"l\">vehicle</th><th>km/h</th><th>result</th><th>route τ, N·m</th><th>peak τ, N·m</th><th>RMS error, mm</th><th>peak roll, °</th></tr>\n");
    for (n, reps, _) in per {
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
