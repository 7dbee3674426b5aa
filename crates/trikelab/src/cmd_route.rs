//! `trike route` and `trike routes`: vehicles driven by the preview rider
//! along route files, summarised as text, JSON or CSV, with time-history
//! CSVs and SVG figures laid out like the paper's Figs. 18–29 under
//! `--out`.

use crate::render::route::{render_text, summary_csv, write_outputs};
use crate::routes::{RouteFile, RouteSetup, RunReport, read_route, report, setup, vehicle_width_m};
use clap::{Args, ValueEnum};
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
pub struct Block {
    /// Vehicle name.
    pub vehicle: String,
    /// The route as lowered for the vehicle.
    pub setup: RouteSetup,
    /// The runs, in speed order.
    pub runs: Vec<Result<RouteRun, String>>,
}

/// Reads every route file; the exit code and message of the first that
/// cannot be read.
fn read_routes(files: &[PathBuf]) -> Result<Vec<(PathBuf, RouteFile)>, String> {
    files
        .iter()
        .map(|f| read_route(f).map(|r| (f.clone(), r)))
        .collect()
}

/// A vehicle file loaded for the routes, with the route setups sized for
/// it.
struct Loaded {
    /// The file, for messages.
    file: PathBuf,
    /// The vehicle's name.
    name: String,
    /// The vehicle lowered for the routes.
    vehicle: std::sync::Arc<crate::routes::RouteVehicle>,
    /// One setup per route, in route order.
    setups: Vec<RouteSetup>,
}

/// Loads `vf` for `routes`. `Err` is a file that cannot be loaded or a
/// route that cannot be lowered for it (the command stops).
fn load_vehicle(vf: &Path, routes: &[(PathBuf, RouteFile)]) -> Result<Loaded, String> {
    let lowering = |e: crate::ApiError| match e {
        crate::ApiError::Lowering { file, message, .. } => {
            format!("{}: error: {message}", file.display())
        }
        e => e.to_string(),
    };
    let v = crate::Vehicle::load(vf).map_err(lowering)?;
    let rv = v.route_vehicle().map_err(lowering)?;
    let width = vehicle_width_m(&rv.spec);
    let setups = routes
        .iter()
        .map(|(f, rf)| setup(f, rf, width))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Loaded {
        file: vf.to_path_buf(),
        name: v.name().to_string(),
        vehicle: rv,
        setups,
    })
}

/// Every vehicle on every route, all runs on one pool
/// ([`crate::routes::drive_groups`]): the blocks in vehicle and route
/// order, and whether every run passed. A rider that cannot be designed
/// for a route is reported and the other routes go on.
fn drive_all(
    vehicles: &[Loaded],
    speeds: Option<&[f64]>,
    err: &mut dyn Write,
) -> (Vec<Block>, bool) {
    let speed_lists: Vec<Vec<Vec<f64>>> = vehicles
        .iter()
        .map(|l| {
            l.setups
                .iter()
                .map(|st| speeds.map_or_else(|| st.speeds_mps.clone(), <[f64]>::to_vec))
                .collect()
        })
        .collect();
    let mut groups = Vec::new();
    for (l, lists) in vehicles.iter().zip(&speed_lists) {
        for (st, sp) in l.setups.iter().zip(lists) {
            groups.push(crate::routes::DriveGroup {
                vehicle: &l.vehicle,
                setup: st,
                speeds_mps: sp,
            });
        }
    }
    let mut results = crate::routes::drive_groups(&groups, crate::routes::threads()).into_iter();
    let mut blocks = Vec::new();
    let mut ok = true;
    for l in vehicles {
        for st in &l.setups {
            match results.next() {
                Some(Ok(runs)) => {
                    ok &= runs.iter().all(|r| r.as_ref().is_ok_and(|r| r.passed));
                    blocks.push(Block {
                        vehicle: l.name.clone(),
                        setup: st.clone(),
                        runs,
                    });
                }
                Some(Err(m)) => {
                    let _ = writeln!(err, "{}: {m}", l.file.display());
                    ok = false;
                }
                None => ok = false,
            }
        }
    }
    (blocks, ok)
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
    let mut vehicles = Vec::new();
    for vf in &a.files {
        match load_vehicle(vf, &routes) {
            Ok(l) => vehicles.push(l),
            Err(e) => {
                let _ = writeln!(err, "{e}");
                return crate::cli::EXIT_INVALID;
            }
        }
    }
    let (blocks, ok) = drive_all(&vehicles, speeds.as_deref(), err);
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
