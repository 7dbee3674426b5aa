//! `trike route` / `trike routes` output: text, the CSV summary and time
//! histories (the csv crate, [`super::csv`]), and the figures of `--out`
//! (Figs. 18–29 style, [`crate::plot`]).

use crate::cmd_route::Block;
use crate::plot::{Series, line_plot};
use crate::routes::{RunReport, report};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;
use trike_dynamics::route::RouteRun;

/// The runs as text: per vehicle and route, one line per speed.
pub fn render_text(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        let r = &b.setup.route;
        let _ = writeln!(
            s,
            "{} on {} — {} (vehicle width {:.3} m, path {:.1} m)",
            b.vehicle,
            r.name,
            crate::routes::kind_label(r),
            2.0 * r.half_width_m,
            r.end_m
        );
        let _ = writeln!(
            s,
            "  {:>6}  {:<6}  {:>8}  {:>8}  {:>9}  {:>9}  {:>7}  indexes",
            "km/h", "result", "rms e mm", "max e mm", "route τ", "peak τ", "roll °"
        );
        for run in &b.runs {
            match run {
                Ok(run) => {
                    let rep = report(&b.vehicle, run);
                    let ix: Vec<String> = rep
                        .indexes
                        .iter()
                        .map(|(n, v)| format!("{n} {v:.4}"))
                        .collect();
                    let _ = writeln!(
                        s,
                        "  {:>6.1}  {:<6}  {:>8.2}  {:>8.2}  {:>9.3}  {:>9.3}  {:>7.2}  {}",
                        rep.speed_kmh,
                        if rep.passed { "pass" } else { "FAIL" },
                        rep.rms_lateral_error_m * 1e3,
                        rep.max_lateral_error_m * 1e3,
                        rep.route_torque_nm,
                        rep.peak_torque_nm,
                        rep.peak_roll_deg,
                        ix.join(", ")
                    );
                    if !rep.passed {
                        let lanes: Vec<String> = rep
                            .lanes
                            .iter()
                            .filter(|l| !l.1)
                            .map(|l| format!("{} (clearance {:.3} m)", l.0, l.2))
                            .collect();
                        let _ = writeln!(
                            s,
                            "          {}; lanes failed: {}",
                            rep.outcome,
                            lanes.join(", ")
                        );
                    }
                }
                Err(e) => {
                    let _ = writeln!(s, "  error: {e}");
                }
            }
        }
    }
    s
}

/// One CSV row per run (`trike route --format csv`).
pub fn summary_csv(reports: &[RunReport]) -> String {
    let header = [
        "vehicle",
        "route",
        "speed_kmh",
        "passed",
        "outcome",
        "rms_lateral_error_m",
        "max_lateral_error_m",
        "route_torque_nm",
        "peak_torque_nm",
        "peak_roll_deg",
        "indexes",
    ];
    let rows = reports.iter().map(|r| {
        let ix: Vec<String> = r
            .indexes
            .iter()
            .map(|(n, v)| format!("{n}={v:e}"))
            .collect();
        vec![
            r.vehicle.clone(),
            r.route.clone(),
            r.speed_kmh.to_string(),
            r.passed.to_string(),
            r.outcome.clone(),
            format!("{:e}", r.rms_lateral_error_m),
            format!("{:e}", r.max_lateral_error_m),
            format!("{:e}", r.route_torque_nm),
            format!("{:e}", r.peak_torque_nm),
            format!("{:e}", r.peak_roll_deg),
            ix.join(";"),
        ]
    });
    crate::render::csv::document(&header, rows)
}

/// The time history of one run as CSV (full precision; units in the
/// header; angles in degrees).
pub fn history_csv(run: &RouteRun) -> String {
    let nw = run.samples.first().map_or(0, |s| s.wheel_steer_rad.len());
    let mut header: Vec<String> = [
        "t_s",
        "s_m",
        "x_m",
        "y_m",
        "yaw_deg",
        "lateral_error_m",
        "heading_error_deg",
        "roll_deg",
        "roll_rate_degps",
        "yaw_rate_degps",
        "speed_mps",
        "steer_torque_nm",
        "drive_torque_nm",
        "lateral_accel_mps2",
    ]
    .iter()
    .map(|h| h.to_string())
    .collect();
    for w in 0..nw {
        header.push(format!("steer_{w}_deg"));
        header.push(format!("slip_{w}_deg"));
    }
    let deg = |v: &[f64], w: usize| v.get(w).copied().unwrap_or(f64::NAN).to_degrees();
    let rows = run.samples.iter().map(|x| {
        let mut row: Vec<String> = [
            x.t_s,
            x.s_m,
            x.x_m,
            x.y_m,
            x.yaw_rad.to_degrees(),
            x.lateral_error_m,
            x.heading_error_rad.to_degrees(),
            x.roll_rad.to_degrees(),
            x.roll_rate_radps.to_degrees(),
            x.yaw_rate_radps.to_degrees(),
            x.speed_mps,
            x.steer_torque_nm,
            x.drive_torque_nm,
            x.lateral_accel_mps2,
        ]
        .iter()
        .map(f64::to_string)
        .collect();
        for w in 0..nw {
            row.push(deg(&x.wheel_steer_rad, w).to_string());
            row.push(deg(&x.wheel_slip_rad, w).to_string());
        }
        row
    });
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    crate::render::csv::document(&header, rows)
}

fn write(path: &Path, text: &str, out: &mut dyn Write) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    let _ = writeln!(out, "wrote {}", path.display());
    Ok(())
}

/// Writes `--out`: each run's time history (CSV), `summary.json`, and
/// the figures (torque and each index against speed; time histories).
pub fn write_outputs(
    dir: &Path,
    blocks: &[Block],
    reports: &[RunReport],
    out: &mut dyn Write,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    for b in blocks {
        for run in b.runs.iter().filter_map(|r| r.as_ref().ok()) {
            let name = format!(
                "{}_{}_{:.0}kmh.csv",
                b.vehicle,
                run.route,
                run.speed_mps * 3.6
            );
            write(&dir.join(name), &history_csv(run), out)?;
        }
    }
    let j =
        serde_json::to_string_pretty(reports).map_err(|e| format!("cannot encode JSON: {e}"))?;
    write(&dir.join("summary.json"), &(j + "\n"), out)?;
    index_figures(dir, blocks, reports, out)?;
    history_figures(dir, blocks, out)
}

/// Per route: torque against speed (Fig. 18 style) and each index, every
/// vehicle in one figure.
fn index_figures(
    dir: &Path,
    blocks: &[Block],
    reports: &[RunReport],
    out: &mut dyn Write,
) -> Result<(), String> {
    let mut route_names: Vec<&str> = blocks.iter().map(|b| b.setup.route.name.as_str()).collect();
    route_names.dedup();
    for rn in route_names {
        let of_route: Vec<&RunReport> = reports.iter().filter(|r| r.route == rn).collect();
        let mut vehicles: Vec<&str> = of_route.iter().map(|r| r.vehicle.as_str()).collect();
        vehicles.sort();
        vehicles.dedup();
        let series = |f: &dyn Fn(&RunReport) -> Option<f64>| -> Vec<Series> {
            vehicles
                .iter()
                .map(|v| Series {
                    name: v.to_string(),
                    points: of_route
                        .iter()
                        .filter(|r| r.vehicle == *v)
                        .filter_map(|r| f(r).map(|y| (r.speed_kmh, y)))
                        .collect(),
                    dashed: false,
                })
                .collect()
        };
        let svg = line_plot(
            &format!("{rn}: route steering torque (left peak + right peak)"),
            "speed, km/h",
            "steering torque, N·m",
            &series(&|r| Some(r.route_torque_nm)),
        );
        write(&dir.join(format!("{rn}_torque.svg")), &svg, out)?;
        let mut names: Vec<String> = of_route
            .iter()
            .flat_map(|r| r.indexes.iter().map(|i| i.0.clone()))
            .collect();
        names.sort();
        names.dedup();
        for n in names {
            let svg = line_plot(
                &format!("{rn}: {n}"),
                "speed, km/h",
                &n,
                &series(&|r| r.indexes.iter().find(|i| i.0 == n).map(|i| i.1)),
            );
            write(&dir.join(format!("{rn}_{n}.svg")), &svg, out)?;
        }
    }
    Ok(())
}

/// Time histories: torque and roll against time per route and speed,
/// every vehicle in one figure.
fn history_figures(dir: &Path, blocks: &[Block], out: &mut dyn Write) -> Result<(), String> {
    let mut keys: Vec<(String, i64)> = blocks
        .iter()
        .flat_map(|b| {
            b.runs
                .iter()
                .filter_map(|r| r.as_ref().ok())
                .map(|r| (r.route.clone(), (r.speed_mps * 3.6).round() as i64))
        })
        .collect();
    keys.sort();
    keys.dedup();
    for (rn, kmh) in keys {
        let mut s = Vec::new();
        for b in blocks {
            for run in b.runs.iter().filter_map(|r| r.as_ref().ok()) {
                if run.route == rn && (run.speed_mps * 3.6).round() as i64 == kmh {
                    s.push(Series {
                        name: format!("{} torque, N·m", b.vehicle),
                        points: run
                            .samples
                            .iter()
                            .map(|x| (x.t_s, x.steer_torque_nm))
                            .collect(),
                        dashed: false,
                    });
                    s.push(Series {
                        name: format!("{} roll, deg", b.vehicle),
                        points: run
                            .samples
                            .iter()
                            .map(|x| (x.t_s, x.roll_rad.to_degrees()))
                            .collect(),
                        dashed: true,
                    });
                }
            }
        }
        let svg = line_plot(
            &format!("{rn} at {kmh} km/h"),
            "time, s",
            "steering torque (N·m), roll (deg)",
            &s,
        );
        write(&dir.join(format!("{rn}_{kmh}kmh_history.svg")), &svg, out)?;
    }
    Ok(())
}
