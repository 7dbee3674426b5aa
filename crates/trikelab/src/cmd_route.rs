//! `trike route` and `trike routes`: vehicles driven by the preview rider
//! along route files, summarised as text, JSON or CSV, with time-history
//! CSVs and SVG figures laid out like the paper's Figs. 18–29 under
//! `--out`.

use crate::plot::{Series, line_plot};
use crate::routes::{RouteFile, RouteSetup, RunReport, read_route, report, setup, vehicle_width_m};
use clap::{Args, ValueEnum};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use trike_dynamics::route::RouteRun;

/// Output format of `trike route`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RouteFormat {
    /// A table per vehicle and route.
    Text,
    /// Every run's summary.
    Json,
    /// One summary row per run.
    Csv,
}

/// `trike route` / `trike routes`.
#[derive(Debug, Args)]
pub struct RouteArgs {
    /// Vehicle files (several are plotted together).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Route files (repeatable). `trike routes` takes every `*.toml` of
    /// `--routes-dir` instead.
    #[arg(long = "route")]
    pub route: Vec<PathBuf>,
    /// Folder of route files for `trike routes`.
    #[arg(long, default_value = "configs/routes")]
    pub routes_dir: PathBuf,
    /// Speeds as START:STOP:STEP or one speed, in m/s or with a unit on
    /// any number (`10:50:10km/h`); default: the route file's.
    #[arg(long, allow_hyphen_values = true)]
    pub speeds: Option<String>,
    /// Write time-history CSVs, `summary.json` and SVG figures here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Summary format on standard output.
    #[arg(long, value_enum, default_value_t = RouteFormat::Text)]
    pub format: RouteFormat,
}

/// Parses `START:STOP:STEP` or one speed with `trikelab::units` (the
/// convention of every command: a bare number is m/s, a unit written after
/// the last part applies to all, `10:50:10km/h`). Returns m/s.
pub fn parse_speed_list(s: &str) -> Result<Vec<f64>, String> {
    let [a, b, c] = crate::units::parse_speed_range(s, crate::units::SpeedUnit::MetresPerSecond)?;
    let n = if b > a {
        ((b - a) / c + 1e-9).floor() as usize
    } else {
        0
    };
    if n > 200 {
        return Err(format!("`{s}`: more than 200 speeds"));
    }
    let out: Vec<f64> = (0..=n).map(|k| a + k as f64 * c).collect();
    if let Some(v) = out.iter().find(|v| v.is_nan() || **v <= 0.0) {
        return Err(format!("`{s}`: speed {v} m/s must be positive"));
    }
    Ok(out)
}

fn route_files(a: &RouteArgs, all: bool) -> Result<Vec<PathBuf>, String> {
    if !all {
        if a.route.is_empty() {
            return Err("error: give --route FILE (or use `trike routes` for every route)".into());
        }
        return Ok(a.route.clone());
    }
    let rd = std::fs::read_dir(&a.routes_dir)
        .map_err(|e| format!("{}: cannot read: {e}", a.routes_dir.display()))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(format!("{}: no route files", a.routes_dir.display()));
    }
    Ok(v)
}

/// One vehicle's runs on one route.
struct Block {
    vehicle: String,
    setup: RouteSetup,
    runs: Vec<Result<RouteRun, String>>,
}

/// Reads every route file; the exit code and message of the first that
/// cannot be read.
fn read_routes(files: &[PathBuf]) -> Result<Vec<(PathBuf, RouteFile)>, String> {
    files
        .iter()
        .map(|f| read_route(f).map(|r| (f.clone(), r)))
        .collect()
}

/// One vehicle on every route: its blocks, and whether every run passed.
/// `Err` is a file that cannot be loaded or a route that cannot be lowered
/// for it (the command stops); a rider that cannot be designed for a route
/// is reported and the other routes go on.
fn drive_vehicle(
    vf: &Path,
    routes: &[(PathBuf, RouteFile)],
    speeds: Option<&[f64]>,
    err: &mut dyn Write,
) -> Result<(Vec<Block>, bool), String> {
    let lowering = |e: crate::ApiError| match e {
        crate::ApiError::Lowering { file, message, .. } => {
            format!("{}: error: {message}", file.display())
        }
        e => e.to_string(),
    };
    let v = crate::Vehicle::load(vf).map_err(lowering)?;
    let width = vehicle_width_m(&v.route_vehicle().map_err(lowering)?.spec);
    let mut blocks = Vec::new();
    let mut ok = true;
    for (f, rf) in routes {
        let st = setup(f, rf, width)?;
        let sp = speeds.map_or_else(|| st.speeds_mps.clone(), <[f64]>::to_vec);
        let runs = match v.drive(&st, &sp, crate::routes::threads()) {
            Ok(r) => r,
            Err(e) => {
                let m = match e {
                    crate::ApiError::Analysis { message, .. } => message,
                    e => e.to_string(),
                };
                let _ = writeln!(err, "{}: {m}", vf.display());
                ok = false;
                continue;
            }
        };
        ok &= runs.iter().all(|r| r.as_ref().is_ok_and(|r| r.passed));
        blocks.push(Block {
            vehicle: v.name().to_string(),
            setup: st,
            runs,
        });
    }
    Ok((blocks, ok))
}

/// Runs the command (`all`: `trike routes`). Exit 0 when every run
/// passed, 1 when any failed or could not start, 2 for bad arguments.
pub fn run(a: &RouteArgs, all: bool, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let files = match route_files(a, all) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            return crate::cli::EXIT_USAGE;
        }
    };
    let speeds = match a.speeds.as_deref().map(parse_speed_list).transpose() {
        Ok(s) => s,
        Err(e) => {
            let _ = writeln!(err, "error: --speeds {e}");
            return crate::cli::EXIT_USAGE;
        }
    };
    let routes = match read_routes(&files) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            return crate::cli::EXIT_INVALID;
        }
    };
    let mut blocks = Vec::new();
    let mut ok = true;
    for vf in &a.files {
        match drive_vehicle(vf, &routes, speeds.as_deref(), err) {
            Ok((b, passed)) => {
                blocks.extend(b);
                ok &= passed;
            }
            Err(e) => {
                let _ = writeln!(err, "{e}");
                return crate::cli::EXIT_INVALID;
            }
        }
    }
    finish(a, &blocks, ok, out, err)
}

/// Renders and writes the results; the exit code.
fn finish(
    a: &RouteArgs,
    blocks: &[Block],
    ok: bool,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let reports: Vec<RunReport> = blocks
        .iter()
        .flat_map(|b| {
            b.runs
                .iter()
                .filter_map(|r| r.as_ref().ok())
                .map(|r| report(&b.vehicle, r))
        })
        .collect();
    for b in blocks {
        for r in &b.runs {
            if let Err(e) = r {
                let _ = writeln!(err, "{}: error: {e}", b.vehicle);
            }
        }
    }
    let text = match a.format {
        RouteFormat::Text => render_text(blocks),
        RouteFormat::Json => match serde_json::to_string_pretty(&reports) {
            Ok(j) => j + "\n",
            Err(e) => {
                let _ = writeln!(err, "error: cannot encode JSON: {e}");
                return crate::cli::EXIT_INVALID;
            }
        },
        RouteFormat::Csv => summary_csv(&reports),
    };
    if out.write_all(text.as_bytes()).is_err() {
        return crate::cli::EXIT_INVALID;
    }
    if let Some(dir) = &a.out
        && let Err(e) = write_outputs(dir, blocks, &reports, out)
    {
        let _ = writeln!(err, "{e}");
        return crate::cli::EXIT_INVALID;
    }
    if ok { 0 } else { crate::cli::EXIT_INVALID }
}

fn render_text(blocks: &[Block]) -> String {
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

fn summary_csv(reports: &[RunReport]) -> String {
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

fn write_outputs(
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
    // Per route: torque against speed (Fig. 18 style) and each index.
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
    // Time histories: torque and roll against time per route and speed,
    // every vehicle in one figure.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_lists_take_units() {
        let v = parse_speed_list("10:50:10km/h").unwrap();
        assert_eq!(v.len(), 5);
        assert!((v[4] - 50.0 / 3.6).abs() < 1e-12);
        assert_eq!(parse_speed_list("8.5").unwrap(), vec![8.5]);
        assert_eq!(parse_speed_list("30km/h").unwrap(), vec![30.0 / 3.6]);
        assert!(parse_speed_list("0:10:1").is_err());
        assert!(parse_speed_list("10:5:1").is_err());
        assert!(parse_speed_list("x").is_err());
        assert!(parse_speed_list("1:2").is_err());
    }
}
