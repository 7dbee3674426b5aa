//! The whole pipeline on one vehicle — check, kinematics, springs,
//! stability on the file's tires, the four routes with the preview rider —
//! as library calls through [`crate::Vehicle`] (`trike run` and `trike
//! compare` render it, [`crate::render::run`]).

use crate::routes::{RouteFile, RunReport, read_route, report, setup, vehicle_width_m};
use std::path::{Path, PathBuf};

/// Every route file (`*.toml`) of a folder, sorted by name.
pub fn read_routes_dir(dir: &Path) -> Result<Vec<(PathBuf, RouteFile)>, (bool, String)> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| (true, format!("{}: cannot read: {e}", dir.display())))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| read_route(&f).map(|r| (f, r)).map_err(|e| (false, e)))
        .collect()
}

/// One vehicle through the whole pipeline: its name, the rendered text
/// sections (vehicle, kinematics, springs, stability), the route results
/// with their time histories, what could not be computed, and the handling
/// tests not passed.
pub struct VehicleRun {
    /// Vehicle name (the file name when it could not be read).
    pub name: String,
    /// Section title and its text table.
    pub sections: Vec<(String, String)>,
    /// Route name, its reports and runs, in speed order.
    pub routes: Vec<(String, Vec<RunReport>, Vec<trike_dynamics::route::RouteRun>)>,
    /// What could not be computed (errors).
    pub problems: Vec<String>,
    /// Handling tests not passed (results, not errors).
    pub findings: Vec<String>,
}

/// Runs the pipeline on one vehicle file; never fails: what cannot be
/// computed is listed in `problems` and the other sections go on.
pub fn run_vehicle(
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
    tables(&v, &mut r);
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
    // Every route's runs on one pool, the longest first
    // (`routes::drive_groups`); the results are read in route order.
    let setups: Vec<Result<(crate::routes::RouteSetup, Vec<f64>), String>> = routes
        .iter()
        .map(|(rp, rf)| {
            setup(rp, rf, vehicle_width_m(&veh.spec)).map(|st| {
                let sp = speeds.clone().unwrap_or_else(|| st.speeds_mps.clone());
                (st, sp)
            })
        })
        .collect();
    let groups: Vec<crate::routes::DriveGroup> = setups
        .iter()
        .filter_map(|x| x.as_ref().ok())
        .map(|(st, sp)| crate::routes::DriveGroup {
            vehicle: &veh,
            setup: st,
            speeds_mps: sp,
        })
        .collect();
    let mut results = crate::routes::drive_groups(&groups, crate::routes::threads()).into_iter();
    for x in &setups {
        let st = match x {
            Ok((st, _)) => st,
            Err(e) => {
                r.problems.push(e.clone());
                continue;
            }
        };
        match results.next() {
            Some(Ok(runs)) => {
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
            Some(Err(message)) => r.problems.push(message),
            None => r
                .problems
                .push(format!("{}: the runs were not made", st.route.name)),
        }
    }
    r
}

/// The text sections: the vehicle check, kinematics, springs and dampers,
/// and the stability of straight running; what fails is a problem.
fn tables(v: &crate::Vehicle, r: &mut VehicleRun) {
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
    // Straight running from 0.5 to 15 m/s in 0.5 m/s steps, as `trike
    // eigen --speeds 0.5:15:0.5` prints it.
    let range = crate::dyn_args::SpeedRange {
        start: 0.5,
        stop: 15.0,
        step: 0.5,
    };
    let stability = v.stability(&crate::vehicle::dynamics::StabilityOptions {
        speeds_mps: range.speeds(),
        scan_start_mps: Some(range.start),
        rolling: false,
        frf_hz: None,
    });
    match stability {
        Ok(st) => r.sections.push((
            "Stability of straight running (0.5–15 m/s)".into(),
            crate::render::dynamics::eigen_text(&st),
        )),
        Err(e) => {
            let mut msg = Vec::new();
            crate::dyn_args::report_api_error(&e, &mut msg);
            r.problems
                .push(format!("stability: {}", String::from_utf8_lossy(&msg)));
        }
    }
}
