//! Route files (`configs/routes/*.toml`, format in docs/routes.md) and the
//! library call "this vehicle on this route at these speeds": lowering of
//! a route file into a [`trike_dynamics::route::Route`] for a vehicle of a
//! given width, the rider's gain schedule from the vehicle's own
//! linearisation, and the runs (in parallel, collected in order, so the
//! results do not depend on the thread count), each turned into a
//! serialisable [`RunReport`].
//!
//! No physics lives here: the rider, the routes and the indexes are
//! `trike_dynamics`'s ([`trike_dynamics::rider`], [`trike_dynamics::route`]).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use trike_dynamics::model::{Model, ModelSpec};
use trike_dynamics::rider::{RiderWeights, Schedule};
use trike_dynamics::route::{Route, RouteKind, RouteOptions, RouteRun, run_route};
use trike_dynamics::sim::{Integrator, Outcome, Simulation};

/// A route file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteFile {
    /// Name (defaults to the kind).
    pub name: Option<String>,
    /// `steady_circle`, `slalom`, `lane_change` or `obstacle_avoidance`.
    pub kind: String,
    /// What the route is, with its source.
    pub description: Option<String>,
    /// Speeds to run, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Vehicle width b used for lane widths, m (default: from the wheels).
    pub vehicle_width_m: Option<f64>,
    /// Steady-circle geometry.
    pub steady_circle: Option<CircleFile>,
    /// Slalom geometry.
    pub slalom: Option<SlalomFile>,
    /// Lane-change geometry.
    pub lane_change: Option<LaneChangeFile>,
    /// Obstacle-avoidance geometry.
    pub obstacle_avoidance: Option<AvoidanceFile>,
    /// Rider weights.
    pub rider: Option<RiderFile>,
    /// Integration.
    pub integration: Option<IntegrationFile>,
}

/// `[steady_circle]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleFile {
    /// Radius, m (positive: left).
    pub radius_m: f64,
    /// Clothoid entry, m.
    pub transition_m: f64,
    /// Arc driven, m.
    pub arc_m: f64,
    /// Arc at the end over which steady values are averaged, m.
    pub measure_m: f64,
}

/// `[slalom]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlalomFile {
    /// Cone pitch L, m.
    pub pitch_m: f64,
    /// Path amplitude A, m (positive: first cone passed on the left).
    pub amplitude_m: f64,
    /// Number of cones.
    pub cones: usize,
}

/// `[lane_change]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneChangeFile {
    /// Lateral offset of lane B, m (positive: left).
    pub offset_m: f64,
}

/// `[obstacle_avoidance]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvoidanceFile {
    /// `left` or `right`: the side of lane B.
    pub side: String,
}

/// `[rider]`: acceptable sizes of the cost terms (Bryson's rule).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RiderFile {
    /// Lateral error, m.
    pub lateral_m: Option<f64>,
    /// Integral of the lateral error, m·s.
    pub integral_ms: Option<f64>,
    /// Steering torque, N·m.
    pub torque_nm: Option<f64>,
    /// Steering-torque rate, N·m/s.
    pub torque_rate_nmps: Option<f64>,
    /// Neuromuscular lag between command and applied torque, s (0: none).
    pub neuromuscular_lag_s: Option<f64>,
    /// Reaction delay of the command, s (0: none).
    pub reaction_delay_s: Option<f64>,
    /// Gains designed about steady turns as well as straight running,
    /// interpolated in the path's lateral acceleration (default: on for a
    /// steady circle, off otherwise).
    pub turn_schedule: Option<bool>,
}

/// `[integration]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegrationFile {
    /// The integrator: `"rk43"` (default) or `"dopri5"` (docs/dynamics.md).
    pub method: Option<RouteIntegrator>,
    /// Relative (and absolute) tolerance of the integrator.
    pub rtol: Option<f64>,
    /// Output step, s.
    pub output_step_s: Option<f64>,
}

/// A route ready to run: its geometry for one vehicle width and the
/// settings of its file.
#[derive(Debug, Clone)]
pub struct RouteSetup {
    /// The file it came from.
    pub file: PathBuf,
    /// Description from the file.
    pub description: String,
    /// The route.
    pub route: Route,
    /// Speeds, m/s.
    pub speeds_mps: Vec<f64>,
    /// Rider weights.
    pub weights: RiderWeights,
    /// The largest path curvature the rider's gains are also designed
    /// for, about steady turns (`[rider] turn_schedule`), 1/m; `None`:
    /// gains about straight running only.
    pub turn_kappa_max: Option<f64>,
    /// Integration options.
    pub simulation: Simulation,
}

fn positive(file: &Path, key: &str, x: f64) -> Result<f64, String> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!(
            "{}: error at `{key}`: {x} must be positive and finite",
            file.display()
        ))
    }
}

/// Parses a small TOML file (route or study) into `T`; a syntax or schema
/// error names `file:line:col` and the key.
pub fn parse_toml_file<T: serde::de::DeserializeOwned>(file: &Path) -> Result<(T, String), String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("{}: error: cannot read: {e}", file.display()))?;
    let value = toml::from_str(&text).map_err(|e| {
        let (line, col) = e
            .span()
            .map(|s| {
                let before = &text[..s.start.min(text.len())];
                (
                    before.matches('\n').count() + 1,
                    before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1,
                )
            })
            .unwrap_or((0, 0));
        let at = value_key(&text, e.span()).map_or(String::new(), |k| format!(" (at `{k}`)"));
        format!(
            "{}:{line}:{col}: error: {}{at}",
            file.display(),
            e.message()
        )
    })?;
    Ok((value, text))
}

/// The key whose value an error's span points into: a bad value's
/// message does not say whose it is. `None` unless the span starts after
/// the `=` of a `key = value` line (a missing field's span is the whole
/// document's, an unknown key's is the key itself).
fn value_key(text: &str, span: Option<std::ops::Range<usize>>) -> Option<&str> {
    let start = span?.start;
    if start == 0 || start > text.len() {
        return None;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next()?;
    let eq = line.find('=')?;
    let key = line[..eq].trim();
    (start > line_start + eq && !key.is_empty() && !key.starts_with('[')).then_some(key)
}

/// Reads a route file.
pub fn read_route(file: &Path) -> Result<RouteFile, String> {
    parse_toml_file(file).map(|(r, _)| r)
}

pub use trike_dynamics::route::{MIN_WIDTH_M, vehicle_width_m};

/// Lowers a route file for a vehicle of width `width_m` (the file's
/// `vehicle_width_m` wins).
pub fn setup(file: &Path, rf: &RouteFile, width_m: f64) -> Result<RouteSetup, String> {
    let b = match rf.vehicle_width_m {
        Some(b) => positive(file, "vehicle_width_m", b)?,
        None => width_m,
    };
    let need = |what: &str| {
        format!(
            "{}: error: a `{}` route needs its `[{what}]` table",
            file.display(),
            rf.kind
        )
    };
    let dyn_err = |e: trike_dynamics::DynamicsError| format!("{}: error: {e}", file.display());
    let mut route = match rf.kind.as_str() {
        "steady_circle" => {
            let c = rf
                .steady_circle
                .as_ref()
                .ok_or_else(|| need("steady_circle"))?;
            Route::steady_circle(c.radius_m, c.transition_m, c.arc_m, c.measure_m, b)
                .map_err(dyn_err)?
        }
        "slalom" => {
            let s = rf.slalom.as_ref().ok_or_else(|| need("slalom"))?;
            Route::slalom(s.pitch_m, s.amplitude_m, s.cones, b).map_err(dyn_err)?
        }
        "lane_change" => {
            let l = rf.lane_change.as_ref().ok_or_else(|| need("lane_change"))?;
            Route::lane_change(b, l.offset_m).map_err(dyn_err)?
        }
        "obstacle_avoidance" => {
            let o = rf
                .obstacle_avoidance
                .as_ref()
                .ok_or_else(|| need("obstacle_avoidance"))?;
            let left = match o.side.as_str() {
                "left" => true,
                "right" => false,
                s => {
                    return Err(format!(
                        "{}: error at `obstacle_avoidance.side`: `{s}` (left or right)",
                        file.display()
                    ));
                }
            };
            Route::obstacle_avoidance(b, left).map_err(dyn_err)?
        }
        k => {
            return Err(format!(
                "{}: error at `kind`: unknown route kind `{k}` (steady_circle, slalom, lane_change, obstacle_avoidance)",
                file.display()
            ));
        }
    };
    if let Some(n) = &rf.name {
        route.name = n.clone();
    }
    if rf.speeds_kmh.is_empty() || rf.speeds_kmh.len() > 100 {
        return Err(format!(
            "{}: error at `speeds_kmh`: give 1 to 100 speeds",
            file.display()
        ));
    }
    let mut speeds_mps = Vec::new();
    for v in &rf.speeds_kmh {
        speeds_mps.push(positive(file, "speeds_kmh", *v)? / 3.6);
    }
    let mut weights = RiderWeights::default();
    if let Some(r) = &rf.rider {
        for (key, val, slot) in [
            ("rider.lateral_m", r.lateral_m, &mut weights.lateral_m),
            ("rider.integral_ms", r.integral_ms, &mut weights.integral_ms),
            ("rider.torque_nm", r.torque_nm, &mut weights.torque_nm),
            (
                "rider.torque_rate_nmps",
                r.torque_rate_nmps,
                &mut weights.torque_rate_nmps,
            ),
        ] {
            if let Some(x) = val {
                *slot = positive(file, key, x)?;
            }
        }
        for (key, val, slot) in [
            (
                "rider.neuromuscular_lag_s",
                r.neuromuscular_lag_s,
                &mut weights.neuromuscular_lag_s,
            ),
            (
                "rider.reaction_delay_s",
                r.reaction_delay_s,
                &mut weights.reaction_delay_s,
            ),
        ] {
            if let Some(x) = val {
                if !(x.is_finite() && (0.0..=2.0).contains(&x)) {
                    return Err(format!(
                        "{}: error at `{key}`: {x} s must lie in [0, 2] s",
                        file.display()
                    ));
                }
                *slot = x;
            }
        }
    }
    // Turn levels for a steady circle by default: its purpose is the
    // steady state, which a tight circle puts far from upright running.
    let turn_schedule = rf
        .rider
        .as_ref()
        .and_then(|r| r.turn_schedule)
        .unwrap_or(matches!(route.kind, RouteKind::SteadyCircle { .. }));
    let turn_kappa_max = turn_schedule.then(|| route.largest_curvature());
    let (mut rtol, mut dt) = (DEFAULT_RTOL, 0.01);
    let mut method = RouteIntegrator::Rk43;
    if let Some(i) = &rf.integration {
        if let Some(m) = i.method {
            method = m;
        }
        if let Some(r) = i.rtol {
            rtol = positive(file, "integration.rtol", r)?;
        }
        if let Some(d) = i.output_step_s {
            dt = positive(file, "integration.output_step_s", d)?;
        }
    }
    Ok(RouteSetup {
        file: file.to_path_buf(),
        description: rf.description.clone().unwrap_or_default(),
        route,
        speeds_mps,
        weights,
        turn_kappa_max,
        simulation: Simulation {
            integrator: method.with_tolerance(rtol),
            output_step_s: dt,
            ..Simulation::default()
        },
    })
}

/// Default tolerance of route runs (relative and absolute): by RK43 the
/// route torques agree with DOPRI5's at 1e-9 to about 6e-4 relative at
/// 10 km/h and below 1e-4 from 30 km/h (docs/routes.md).
pub const DEFAULT_RTOL: f64 = 1e-5;

/// The integrator of route runs (`[integration] method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RouteIntegrator {
    /// Classical RK4 with its FSAL third-order error estimate (the
    /// default): at the default tolerance 29–32 % fewer evaluations than
    /// DOPRI5 over the shipped routes, with a smaller largest torque
    /// difference from a tight reference (the route torque at 10 km/h a
    /// little further off; docs/dynamics.md).
    Rk43,
    /// Dormand–Prince 5(4), the default before session 14.
    Dopri5,
}

impl RouteIntegrator {
    /// The integrator at relative and absolute tolerance `rtol`, steps of
    /// at most 0.05 s.
    pub fn with_tolerance(self, rtol: f64) -> Integrator {
        let (atol, max_step_s) = (rtol, 0.05);
        match self {
            RouteIntegrator::Rk43 => Integrator::Rk43 {
                rtol,
                atol,
                max_step_s,
            },
            RouteIntegrator::Dopri5 => Integrator::Dopri5 {
                rtol,
                atol,
                max_step_s,
            },
        }
    }
}

/// A vehicle ready for routes: its model, static equilibrium, steering
/// joint and drive wheel.
#[derive(Debug, Clone)]
pub struct RouteVehicle {
    /// Vehicle name.
    pub name: String,
    /// Model spec.
    pub spec: ModelSpec,
    /// The model on its tires.
    pub model: Model,
    /// Static equilibrium.
    pub q_ref: nalgebra::DVector<f64>,
    /// Steering joint.
    pub steer_joint: String,
    /// Driven wheel (the last, rear one).
    pub drive_wheel: String,
}

impl RouteVehicle {
    /// Loads and lowers a vehicle file for route runs.
    pub fn load(file: &Path) -> Result<RouteVehicle, String> {
        let v = crate::spec::load(file).map_err(|e| format!("{e}"))?;
        RouteVehicle::from_vehicle(&v).map_err(|e| format!("{}: error: {e}", file.display()))
    }

    /// Lowers a validated vehicle for route runs: its dynamics model on
    /// tires, the static equilibrium, the steering joint and the drive
    /// (last, rear) wheel. [`crate::Vehicle::route_vehicle`] does this once
    /// per vehicle.
    pub fn from_vehicle(v: &crate::spec::Vehicle) -> Result<RouteVehicle, String> {
        let spec = crate::dynamics::model_spec(v)?;
        let (model, _, _) = crate::dynamics::model_with_elements(v)?;
        RouteVehicle::from_dynamics(&v.name, &spec, &model)
    }

    /// [`RouteVehicle::from_vehicle`] from a dynamics lowering already made.
    pub fn from_dynamics(
        name: &str,
        spec: &ModelSpec,
        model: &Model,
    ) -> Result<RouteVehicle, String> {
        if !model.has_tires() {
            return Err(
                "route runs need a vehicle on tires (the file's wheels roll without slip)".into(),
            );
        }
        let steer = model.internal(0);
        if !model.independent_coords().contains(&steer) {
            return Err("the model has no free steering coordinate".into());
        }
        let steer_joint = crate::dynamics::coordinate_name(spec, steer);
        let drive_wheel = spec
            .linkage
            .wheels
            .last()
            .map(|w| w.name.clone())
            .unwrap_or_default();
        let q_ref = model
            .static_equilibrium(&nalgebra::DVector::zeros(model.n_coords()))
            .map_err(|e| format!("static equilibrium: {e}"))?;
        Ok(RouteVehicle {
            name: name.to_string(),
            spec: spec.clone(),
            model: model.clone(),
            q_ref,
            steer_joint,
            drive_wheel,
        })
    }

    /// The rider's gain schedule at `speeds_mps`, about straight running.
    pub fn schedule(&self, speeds_mps: &[f64], weights: &RiderWeights) -> Result<Schedule, String> {
        Schedule::new(
            &self.model,
            &self.q_ref,
            &self.steer_joint,
            speeds_mps,
            weights,
        )
        .map_err(|e| format!("{}: rider design: {e}", self.name))
    }

    /// The rider's gain schedule for `setup` at `speeds_mps`: about
    /// straight running, and about steady turns up to the route's largest
    /// curvature when `setup.turn_kappa_max` asks for it
    /// ([`Schedule::with_turns`]).
    pub fn schedule_for(&self, setup: &RouteSetup, speeds_mps: &[f64]) -> Result<Schedule, String> {
        match setup.turn_kappa_max {
            None => self.schedule(speeds_mps, &setup.weights),
            Some(kappa) => Schedule::with_turns(
                &self.model,
                &self.q_ref,
                &self.steer_joint,
                &self.drive_wheel,
                speeds_mps,
                kappa,
                &setup.weights,
            )
            .map_err(|e| format!("{}: rider design: {e}", self.name)),
        }
    }
}

/// One run's summary (SI units in the names; angles in degrees).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Vehicle.
    pub vehicle: String,
    /// Route.
    pub route: String,
    /// Target speed, km/h.
    pub speed_kmh: f64,
    /// Completed, on the path and through every lane.
    pub passed: bool,
    /// `completed`, `capsized` or `failed: …`.
    pub outcome: String,
    /// Seconds simulated.
    pub duration_s: f64,
    /// RMS lateral error, m.
    pub rms_lateral_error_m: f64,
    /// Largest lateral error, m.
    pub max_lateral_error_m: f64,
    /// Lanes: name, passed, clearance (m).
    pub lanes: Vec<(String, bool, f64)>,
    /// Route steering torque (left peak + right peak), N·m.
    pub route_torque_nm: f64,
    /// Largest |steering torque|, N·m.
    pub peak_torque_nm: f64,
    /// Largest |roll|, deg.
    pub peak_roll_deg: f64,
    /// Kind-specific indexes by name (units in the names).
    pub indexes: Vec<(String, f64)>,
    /// Integration steps accepted, rejected; evaluations.
    pub steps: [usize; 3],
}

/// The named indexes of a run.
pub fn named_indexes(run: &RouteRun) -> Vec<(String, f64)> {
    let ix = &run.indexes;
    let mut v: Vec<(String, f64)> = Vec::new();
    let mut put = |n: &str, x: Option<f64>| {
        if let Some(x) = x {
            v.push((n.to_string(), x));
        }
    };
    put("steady_torque_nm", ix.steady_torque_nm);
    put("steady_roll_deg", ix.steady_roll_rad.map(f64::to_degrees));
    put("roll_index_nm_per_rad", ix.roll_index);
    put("acceleration_index_nm_per_mps2", ix.acceleration_index);
    put("steering_ratio_inner", ix.steering_ratio_inner);
    put("steering_ratio_outer", ix.steering_ratio_outer);
    if let Some([a, b, c]) = ix.slip_angles_rad {
        put("slip_inner_deg", Some(a.to_degrees()));
        put("slip_outer_deg", Some(b.to_degrees()));
        put("slip_rear_deg", Some(c.to_degrees()));
    }
    put("cone_frequency_hz", ix.cone_frequency_hz);
    put(
        "roll_transfer_deg_per_nm",
        ix.roll_transfer.map(f64::to_degrees),
    );
    put(
        "roll_transfer_phase_deg",
        ix.roll_transfer_phase_rad.map(f64::to_degrees),
    );
    put("roll_lag_s", ix.roll_lag_s);
    put("lane_change_roll_index", ix.lane_change_roll_index);
    put("yaw_rate_delay_s", ix.yaw_rate_delay_s);
    put("roll_rate_delay_s", ix.roll_rate_delay_s);
    v
}

/// The summary of a run.
pub fn report(vehicle: &str, run: &RouteRun) -> RunReport {
    let outcome = match &run.outcome {
        Outcome::Completed => "completed".to_string(),
        Outcome::Capsized { t_s, roll_rad } => {
            format!(
                "capsized at {t_s:.3} s (roll {:.1}°)",
                roll_rad.to_degrees()
            )
        }
        Outcome::ConstraintFailure { t_s, error } => format!("failed at {t_s:.3} s: {error}"),
    };
    RunReport {
        vehicle: vehicle.to_string(),
        route: run.route.clone(),
        speed_kmh: crate::units::SpeedUnit::MetresPerSecond
            .convert(run.speed_mps, crate::units::SpeedUnit::KilometresPerHour),
        passed: run.passed,
        outcome,
        duration_s: run.samples.last().map_or(0.0, |s| s.t_s),
        rms_lateral_error_m: run.rms_lateral_error_m,
        max_lateral_error_m: run.max_lateral_error_m,
        lanes: run
            .lanes
            .iter()
            .map(|l| (l.name.clone(), l.passed, l.clearance_m))
            .collect(),
        route_torque_nm: run.indexes.route_torque_nm,
        peak_torque_nm: run.indexes.peak_torque_nm,
        peak_roll_deg: run
            .samples
            .iter()
            .fold(0.0f64, |m, s| m.max(s.roll_rad.abs()))
            .to_degrees(),
        indexes: named_indexes(run),
        steps: [
            run.stats.accepted_steps,
            run.stats.rejected_steps,
            run.stats.evaluations,
        ],
    }
}

/// Threads used for batches of runs: `TRIKE_THREADS`, else the machine's
/// parallelism. Results never depend on it.
pub fn threads() -> usize {
    std::env::var("TRIKE_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|n| *n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Runs `setup`'s route on `vehicle` at each speed of `speeds_mps`
/// (the gain schedule made once over all of them), in parallel; results in
/// speed order. A run that cannot start is an `Err` in its slot; the
/// others go on.
pub fn drive(
    vehicle: &RouteVehicle,
    setup: &RouteSetup,
    speeds_mps: &[f64],
) -> Result<Vec<Result<RouteRun, String>>, String> {
    drive_with(vehicle, setup, speeds_mps, threads())
}

/// [`drive`] on `threads` threads (results in speed order whatever the
/// count).
pub fn drive_with(
    vehicle: &RouteVehicle,
    setup: &RouteSetup,
    speeds_mps: &[f64],
    threads: usize,
) -> Result<Vec<Result<RouteRun, String>>, String> {
    let group = DriveGroup {
        vehicle,
        setup,
        speeds_mps,
    };
    drive_groups(&[group], threads)
        .pop()
        .unwrap_or_else(|| Err("no runs".into()))
}

/// One vehicle on one route at several speeds, for [`drive_groups`].
#[derive(Debug, Clone, Copy)]
pub struct DriveGroup<'a> {
    /// The vehicle.
    pub vehicle: &'a RouteVehicle,
    /// The route and its rider.
    pub setup: &'a RouteSetup,
    /// The speeds, m/s.
    pub speeds_mps: &'a [f64],
}

/// Several [`drive_with`] calls on one pool of `threads` threads: each
/// group's gain schedule (one over its speeds), then every run of every
/// group as a task of its own, the longest first (route length over
/// speed), so that a long run of one group overlaps the short runs of the
/// others instead of each group waiting for its slowest run. Per group,
/// in group order: its runs in speed order, or the error of a schedule
/// that cannot be designed. The runs are independent, so the results are
/// the same whatever the thread count and order.
pub fn drive_groups(
    groups: &[DriveGroup<'_>],
    threads: usize,
) -> Vec<Result<Vec<Result<RouteRun, String>>, String>> {
    let tasks: usize = groups.iter().map(|g| g.speeds_mps.len()).sum();
    let nt = threads.min(tasks.max(groups.len())).max(1);
    if nt == 1 {
        // On the calling thread (a study's trial, itself one task of a
        // pool): no pool of its own.
        return groups
            .iter()
            .map(|g| {
                let sch = g.vehicle.schedule_for(g.setup, g.speeds_mps)?;
                Ok(g.speeds_mps
                    .iter()
                    .map(|&v| run_one(g.vehicle, g.setup, &sch, v))
                    .collect())
            })
            .collect();
    }
    let work = || {
        let schedules: Vec<Result<Schedule, String>> = groups
            .par_iter()
            .map(|g| g.vehicle.schedule_for(g.setup, g.speeds_mps))
            .collect();
        let mut jobs: Vec<(usize, usize)> = groups
            .iter()
            .enumerate()
            .filter(|(gi, _)| schedules[*gi].is_ok())
            .flat_map(|(gi, g)| (0..g.speeds_mps.len()).map(move |k| (gi, k)))
            .collect();
        let length = |&(gi, k): &(usize, usize)| {
            let g = &groups[gi];
            g.setup.route.end_m / g.speeds_mps[k].abs().max(1e-3)
        };
        // Longest first; ties keep group and speed order (a stable sort).
        jobs.sort_by(|a, b| length(b).total_cmp(&length(a)));
        let runs: Vec<((usize, usize), Result<RouteRun, String>)> = jobs
            .par_iter()
            .with_max_len(1)
            .map(|&(gi, k)| {
                let g = &groups[gi];
                let out = match &schedules[gi] {
                    Ok(sch) => run_one(g.vehicle, g.setup, sch, g.speeds_mps[k]),
                    Err(e) => Err(e.clone()),
                };
                ((gi, k), out)
            })
            .collect();
        let mut slots: Vec<Vec<Option<Result<RouteRun, String>>>> = groups
            .iter()
            .map(|g| (0..g.speeds_mps.len()).map(|_| None).collect())
            .collect();
        for ((gi, k), r) in runs {
            slots[gi][k] = Some(r);
        }
        schedules
            .into_iter()
            .zip(slots)
            .map(|(sch, runs)| {
                sch.map(|_| {
                    runs.into_iter()
                        .map(|r| r.unwrap_or_else(|| Err("the run was not made".into())))
                        .collect()
                })
            })
            .collect()
    };
    match rayon::ThreadPoolBuilder::new().num_threads(nt).build() {
        Ok(pool) => pool.install(work),
        Err(e) => groups
            .iter()
            .map(|_| Err(format!("cannot start {nt} threads: {e}")))
            .collect(),
    }
}

/// One run of [`drive_groups`]: a panic inside it is its error, naming the
/// route and speed; the other runs go on.
fn run_one(
    vehicle: &RouteVehicle,
    setup: &RouteSetup,
    schedule: &Schedule,
    v: f64,
) -> Result<RouteRun, String> {
    let opts = RouteOptions {
        simulation: setup.simulation,
        drive_wheel: vehicle.drive_wheel.clone(),
        hold_time_constant_s: 1.0,
        max_drive_torque_nm: 500.0,
    };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_route(&vehicle.model, &setup.route, schedule, v, &opts)
    }))
    .map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        format!("the run panicked: {what}")
    })
    .and_then(|r| r.map_err(|e| e.to_string()))
    .map_err(|e| format!("{} at {:.1} km/h: {e}", setup.route.name, v * 3.6))
}

/// What a route kind reports, for text headers.
pub fn kind_label(route: &Route) -> &'static str {
    match route.kind {
        RouteKind::SteadyCircle { .. } => "steady circle (ISO 4138 constant radius)",
        RouteKind::Slalom { .. } => "slalom",
        RouteKind::LaneChange => "double lane change (ISO 3888-1)",
        RouteKind::ObstacleAvoidance => "obstacle avoidance (ISO 3888-2)",
        RouteKind::Custom => "custom",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trike_dynamics::linear::state_space;
    use trike_dynamics::model::Coord;
    use trike_dynamics::route::RouteKind;
    use trike_dynamics::trim::{TurnSpec, steady_turn};

    const TRIKES: [&str; 2] = [
        "configs/vehicles/research_2f1r.toml",
        "configs/vehicles/reference_2f1r.toml",
    ];

    fn path(p: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
    }

    fn vehicle(p: &str) -> RouteVehicle {
        RouteVehicle::load(&path(p)).unwrap()
    }

    fn shipped(name: &str, v: &RouteVehicle) -> RouteSetup {
        let f = path(&format!("configs/routes/{name}.toml"));
        setup(&f, &read_route(&f).unwrap(), vehicle_width_m(&v.spec)).unwrap()
    }

    /// The closed loop of the linearised vehicle and rider is stable at
    /// every scheduled speed, and the preview gains decay below 1 % of
    /// their peak within the preview (both trikes, 10–50 km/h).
    #[test]
    fn the_riders_closed_loop_is_stable_and_its_preview_decays() {
        for f in TRIKES {
            let v = vehicle(f);
            let speeds: Vec<f64> = [10.0, 20.0, 30.0, 40.0, 50.0]
                .iter()
                .map(|k| k / 3.6)
                .collect();
            let s = v.schedule(&speeds, &RiderWeights::default()).unwrap();
            for g in &s.points {
                let worst = g
                    .closed_loop
                    .iter()
                    .map(|l| l.re)
                    .fold(f64::NEG_INFINITY, f64::max);
                eprintln!(
                    "{f} at {:.1} km/h: slowest closed-loop eigenvalue real part {worst:.4} 1/s, preview {:.2} s",
                    g.speed_mps * 3.6,
                    g.preview_s
                );
                assert!(worst < 0.0);
                let peak = g.preview.iter().fold(0.0f64, |m, k| m.max(k.abs()));
                let last = g.preview.last().map_or(0.0, |k| k.abs());
                // The last point carries half the trapezoidal weight.
                assert!(2.0 * last < 0.0101 * peak * 2.0, "{last} of {peak}");
                assert!(g.preview_s < trike_dynamics::rider::MAX_PREVIEW_S);
            }
        }
    }

    /// With a 0.1 s neuromuscular lag and a 0.15 s reaction delay in the
    /// design model the closed loop stays stable (both trikes, 10–50 km/h)
    /// and has the two extra states.
    #[test]
    fn the_rider_with_lag_and_delay_is_stable() {
        for f in TRIKES {
            let v = vehicle(f);
            let speeds: Vec<f64> = [10.0, 30.0, 50.0].iter().map(|k| k / 3.6).collect();
            let w = RiderWeights {
                neuromuscular_lag_s: 0.1,
                reaction_delay_s: 0.15,
                ..RiderWeights::default()
            };
            let plain = v.schedule(&speeds, &RiderWeights::default()).unwrap();
            let s = v.schedule(&speeds, &w).unwrap();
            for (g, g0) in s.points.iter().zip(&plain.points) {
                assert_eq!(g.k.len(), g0.k.len() + 2);
                let worst = g
                    .closed_loop
                    .iter()
                    .map(|l| l.re)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(worst < 0.0, "{f} at {} m/s: {worst}", g.speed_mps);
            }
        }
    }

    #[test]
    fn bad_route_files_are_located_errors() {
        let d = std::env::temp_dir().join("trike_route_tests");
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("bad.toml");
        std::fs::write(&f, "kind = \"slalom\"\nspeeds_kmh = [10]\nfoo = 1\n").unwrap();
        let e = read_route(&f).unwrap_err();
        assert!(e.contains("bad.toml:3:1") && e.contains("foo"), "{e}");
        std::fs::write(&f, "kind = \"slalom\"\nspeeds_kmh = [10]\n").unwrap();
        let e = setup(&f, &read_route(&f).unwrap(), 0.6).unwrap_err();
        assert!(e.contains("[slalom]"), "{e}");
        std::fs::write(&f, "kind = \"loop\"\nspeeds_kmh = [10]\n").unwrap();
        let e = setup(&f, &read_route(&f).unwrap(), 0.6).unwrap_err();
        assert!(e.contains("unknown route kind `loop`"), "{e}");
        std::fs::write(
            &f,
            "kind = \"lane_change\"\nspeeds_kmh = [-10]\n[lane_change]\noffset_m = 3.5\n",
        )
        .unwrap();
        let e = setup(&f, &read_route(&f).unwrap(), 0.6).unwrap_err();
        assert!(e.contains("speeds_kmh"), "{e}");
        // The integrator: RK43 by default, DOPRI5 on request, anything
        // else an error at its line and key.
        let lane = "kind = \"lane_change\"\nspeeds_kmh = [10]\n[lane_change]\noffset_m = 3.5\n";
        std::fs::write(&f, lane).unwrap();
        let st = setup(&f, &read_route(&f).unwrap(), 0.6).unwrap();
        assert_eq!(
            st.simulation.integrator,
            RouteIntegrator::Rk43.with_tolerance(DEFAULT_RTOL)
        );
        std::fs::write(
            &f,
            format!("{lane}[integration]\nmethod = \"dopri5\"\nrtol = 1e-6\n"),
        )
        .unwrap();
        let st = setup(&f, &read_route(&f).unwrap(), 0.6).unwrap();
        assert!(matches!(
            st.simulation.integrator,
            trike_dynamics::sim::Integrator::Dopri5 { rtol, atol, .. } if rtol == 1e-6 && atol == 1e-6
        ));
        std::fs::write(&f, format!("{lane}[integration]\nmethod = \"euler\"\n")).unwrap();
        let e = read_route(&f).unwrap_err();
        assert!(
            e.contains("bad.toml:6:10") && e.contains("(at `method`)"),
            "{e}"
        );
        // A missing field is the document's, not the first line's key's.
        std::fs::write(&f, "speeds_kmh = [10]\n").unwrap();
        let e = read_route(&f).unwrap_err();
        assert!(e.contains("kind") && !e.contains("(at `"), "{e}");
    }

    /// The rider on the steady circle settles on the trim of the same
    /// speed and radius: steering torque and roll within 1 % (yaw rate
    /// within 0.2 %, lateral error below 1 mm).
    #[test]
    #[ignore = "release: a 30 s route run"]
    fn the_steady_circle_by_the_rider_converges_to_the_trim() {
        let mut rows = Vec::new();
        for f in TRIKES {
            let v = vehicle(f);
            let mut st = shipped("steady_circle", &v);
            st.route =
                trike_dynamics::route::Route::steady_circle(100.0, 20.0, 200.0, 60.0, 0.6).unwrap();
            let speed = 20.0 / 3.6;
            let run = drive(&v, &st, &[speed]).unwrap().remove(0).unwrap();
            assert!(run.passed, "{:?}", run.outcome);
            let trim = steady_turn(
                &v.model,
                &TurnSpec {
                    speed_mps: speed,
                    radius_m: 100.0,
                    steer_joint: v.steer_joint.clone(),
                    drive_wheel: v.drive_wheel.clone(),
                },
                None,
            )
            .unwrap();
            let t = run.indexes.steady_torque_nm.unwrap();
            let phi = run.indexes.steady_roll_rad.unwrap();
            let tail = &run.samples[run.samples.len() - 500..];
            let vm = tail.iter().map(|s| s.speed_mps).sum::<f64>() / 500.0;
            let rm = tail.iter().map(|s| s.yaw_rate_radps).sum::<f64>() / 500.0;
            let em = tail.iter().map(|s| s.lateral_error_m).sum::<f64>() / 500.0;
            eprintln!(
                "{f}: mean speed {vm:.6} (target {speed:.6}), yaw rate {rm:.6} (V/R {:.6}), lateral error {em:.3e} m",
                speed / 100.0
            );
            assert!((rm - speed / 100.0).abs() < 0.002 * speed / 100.0);
            assert!(em.abs() < 1e-3);
            eprintln!(
                "{f}: rider τ {t:.5} N·m, φ {:.5}°; trim τ {:.5} N·m, φ {:.5}°",
                phi.to_degrees(),
                trim.steer_torque_nm,
                trim.roll_rad.to_degrees()
            );
            rows.push((f, t, trim.steer_torque_nm, phi, trim.roll_rad));
        }
        for (f, t, tt, phi, pt) in rows {
            assert!((t - tt).abs() <= 1e-3 * tt.abs(), "{f}: {t} vs {tt}");
            assert!((phi - pt).abs() <= 1e-3 * pt.abs(), "{f}: {phi} vs {pt}");
        }
    }

    /// A tight steady circle, R = 20 m (`configs/routes/tight/`), at
    /// 40 and 50 km/h (6.2 and 9.6 m/s², 36° and 49° of lean): the rider
    /// with gains designed about steady turns as well (`turn_schedule`,
    /// on for a steady circle) holds the circle, every gate passed, and
    /// settles on the trim of the same speed and radius: steering torque
    /// and roll within 1 %. Its schedule has turn levels at most 2.5 m/s²
    /// apart up to `V²/R` on either side, each closed loop stable. (With
    /// gains about upright running only, both trikes lose these circles,
    /// docs/routes.md.) The right-hand circle mirrors the left (steady
    /// values to 1e-3: error-controlled runs of the two take different
    /// steps).
    #[test]
    #[ignore = "release: route runs on a tight circle"]
    fn a_tight_circle_by_the_turn_scheduled_rider_settles_on_the_trim() {
        let f = path("configs/routes/tight/steady_circle_r20.toml");
        for tf in TRIKES {
            let v = vehicle(tf);
            let st = setup(&f, &read_route(&f).unwrap(), vehicle_width_m(&v.spec)).unwrap();
            assert_eq!(st.turn_kappa_max, Some(1.0 / 20.0));
            let speeds = [40.0 / 3.6, 50.0 / 3.6];
            let sch = v.schedule_for(&st, &speeds).unwrap();
            for (p, levels) in sch.points.iter().zip(&sch.turns) {
                let a_max = p.speed_mps.powi(2) / 20.0;
                let n = (a_max / trike_dynamics::rider::TURN_LEVEL_STEP_MPS2).floor() as usize;
                assert_eq!(levels.len(), 2 * n, "{tf}: {a_max}");
                let top = levels.last().unwrap().lateral_accel_mps2();
                assert!((top - a_max).abs() < 1e-9 * a_max, "{tf}: {top} vs {a_max}");
                for g in levels {
                    assert!(g.closed_loop.iter().all(|l| l.re < 0.0), "{tf}");
                }
            }
            // The trim of the circle at `speed`.
            let trim_at = |speed: f64| {
                steady_turn(
                    &v.model,
                    &TurnSpec {
                        speed_mps: speed,
                        radius_m: 20.0,
                        steer_joint: v.steer_joint.clone(),
                        drive_wheel: v.drive_wheel.clone(),
                    },
                    None,
                )
                .unwrap()
            };
            let runs = drive(&v, &st, &speeds).unwrap();
            let mut mirror = st.clone();
            mirror.route = trike_dynamics::route::Route::steady_circle(
                -20.0,
                30.0,
                120.0,
                40.0,
                vehicle_width_m(&v.spec),
            )
            .unwrap();
            mirror.turn_kappa_max = Some(1.0 / 20.0);
            let right = drive(&v, &mirror, &speeds).unwrap();
            for ((run, r), &speed) in runs.into_iter().zip(right).zip(&speeds) {
                let run = run.unwrap();
                let r = r.unwrap();
                assert!(
                    run.passed && r.passed,
                    "{tf}: {:?} {:?}",
                    run.outcome,
                    r.outcome
                );
                let trim = trim_at(speed);
                let t = run.indexes.steady_torque_nm.unwrap();
                let phi = run.indexes.steady_roll_rad.unwrap();
                eprintln!(
                    "{tf} at {:.0} km/h: rider τ {t:.5} N·m, φ {:.4}°; trim τ {:.5} N·m, φ {:.4}°",
                    speed * 3.6,
                    phi.to_degrees(),
                    trim.steer_torque_nm,
                    trim.roll_rad.to_degrees()
                );
                let tt = trim.steer_torque_nm;
                assert!((t - tt).abs() <= 1e-2 * tt.abs(), "{tf}: {t} vs {tt}");
                assert!(
                    (phi - trim.roll_rad).abs() <= 1e-2 * trim.roll_rad.abs(),
                    "{tf}"
                );
                let tr = r.indexes.steady_torque_nm.unwrap();
                let pr = r.indexes.steady_roll_rad.unwrap();
                assert!((t + tr).abs() <= 1e-3 * t.abs(), "{tf}: {t} vs {tr}");
                assert!((phi + pr).abs() <= 1e-3 * phi.abs(), "{tf}: {phi} vs {pr}");
            }
            // With the rider's body (0.1 s neuromuscular lag, 0.15 s
            // reaction delay, both in the design model) the turn points'
            // delayed and lagged torques are taken from the trim's torque
            // too, and the rider still settles on the trim at 40 km/h.
            let mut slow = st.clone();
            slow.weights.neuromuscular_lag_s = 0.1;
            slow.weights.reaction_delay_s = 0.15;
            let run = drive(&v, &slow, &speeds[..1]).unwrap().remove(0).unwrap();
            assert!(run.passed, "{tf} with lag and delay: {:?}", run.outcome);
            let t = run.indexes.steady_torque_nm.unwrap();
            let tt = trim_at(speeds[0]).steer_torque_nm;
            assert!(
                (t - tt).abs() <= 1e-2 * tt.abs(),
                "{tf} with lag and delay: {t} vs {tt}"
            );
        }
    }

    /// The shipped steady circle (R = 100 m, 1.9 m/s² at 50 km/h) asks for
    /// no turn levels: its rider is the upright design, so its runs are the
    /// same as before `turn_schedule` existed; the other routes do not ask
    /// for them at all.
    #[test]
    fn the_shipped_routes_keep_the_upright_rider() {
        let v = vehicle("configs/vehicles/research_2f1r.toml");
        let st = shipped("steady_circle", &v);
        assert_eq!(st.turn_kappa_max, Some(0.01));
        let sch = v.schedule_for(&st, &st.speeds_mps).unwrap();
        assert!(sch.turns.iter().all(|t| t.is_empty()));
        for name in ["slalom", "lane_change", "obstacle_avoidance"] {
            assert_eq!(shipped(name, &v).turn_kappa_max, None, "{name}");
        }
    }

    /// The slalom at small amplitude: the roll transfer function and its
    /// lag equal |φ/τ(jω)| and its phase from the linearised model at the
    /// cone frequency within 2 %.
    #[test]
    #[ignore = "release: route runs"]
    fn the_small_slalom_gives_the_linear_roll_transfer() {
        for f in TRIKES {
            let v = vehicle(f);
            let mut st = shipped("slalom", &v);
            st.route = trike_dynamics::route::Route::slalom(20.0, 0.05, 15, 0.01).unwrap();
            let speed = 30.0 / 3.6;
            let run = drive(&v, &st, &[speed]).unwrap().remove(0).unwrap();
            let fz = speed / 40.0;
            let ss = state_space(&v.model, &v.q_ref, speed, Some(&v.steer_joint)).unwrap();
            let roll = ss.position_of(Coord::Roll as usize).unwrap();
            let g = ss.frequency_response(roll, fz).unwrap();
            let (m, p) = (
                run.indexes.roll_transfer.unwrap(),
                run.indexes.roll_transfer_phase_rad.unwrap(),
            );
            eprintln!(
                "{f}: route |φ/τ| {m:.6} rad/N·m phase {:.3}°, linear {:.6} phase {:.3}°; lag {:.4} s",
                p.to_degrees(),
                g.norm(),
                g.arg().to_degrees(),
                run.indexes.roll_lag_s.unwrap()
            );
            assert!((m - g.norm()).abs() <= 0.02 * g.norm());
            let w = 2.0 * std::f64::consts::PI * fz;
            let lin_lag = ((-g.arg() / w) % (1.0 / fz) + 1.0 / fz) % (1.0 / fz);
            assert!((run.indexes.roll_lag_s.unwrap() - lin_lag).abs() <= 0.02 * lin_lag);
            assert!(
                matches!(run.route.as_str(), "slalom")
                    && matches!(st.route.kind, RouteKind::Slalom { .. })
            );
        }
    }

    /// The lane change with a rider who has a 0.1 s neuromuscular lag and
    /// a 0.15 s reaction delay: still every lane passed at 30 km/h, with
    /// the applied torque lagging the command.
    #[test]
    #[ignore = "release: a route run"]
    fn a_rider_with_lag_and_delay_still_changes_lanes() {
        let v = vehicle(TRIKES[0]);
        let mut st = shipped("lane_change", &v);
        st.weights.neuromuscular_lag_s = 0.1;
        st.weights.reaction_delay_s = 0.15;
        let run = drive(&v, &st, &[30.0 / 3.6]).unwrap().remove(0).unwrap();
        let rep = report(&v.name, &run);
        eprintln!(
            "lag + delay: rms {:.2} mm, route torque {:.3} N·m",
            rep.rms_lateral_error_m * 1e3,
            rep.route_torque_nm
        );
        assert!(rep.passed, "{}", rep.outcome);
    }

    /// Beyond what its front end can lean, a run fails with an outcome that
    /// says where and why, and keeps what it computed: the research trike
    /// through the lane change at 100 km/h (default speeds end at 50)
    /// loses the path, rolls past 70° and its linkage's pose solve gives
    /// out, naming the joint (session 12: at 3.43 s, 79° of roll; until its
    /// front end was rebuilt the run ended at 80 km/h already, at 34.9° of
    /// roll, with the generalised mass's eigenvalues spanning 0.12 to 9e15
    /// — the message that names them is the other accepted outcome).
    #[test]
    #[ignore = "release: a route run"]
    fn a_run_past_the_front_ends_lean_fails_naming_the_pose() {
        let v = vehicle(TRIKES[0]);
        let st = shipped("lane_change", &v);
        let run = drive(&v, &st, &[100.0 / 3.6]).unwrap().remove(0).unwrap();
        let rep = report(&v.name, &run);
        eprintln!("{}", rep.outcome);
        assert!(!rep.passed);
        assert!(rep.outcome.starts_with("failed at "), "{}", rep.outcome);
        // Either the pose solve or the mass matrix gives out; each message
        // names where (a joint, or the roll and a coordinate).
        assert!(
            rep.outcome.contains("singular pose") && rep.outcome.contains("° of roll")
                || rep.outcome.contains("pose `dynamics`") && rep.outcome.contains("joint"),
            "{}",
            rep.outcome
        );
        // The samples up to the failure are kept and leaned far.
        assert!(run.samples.len() > 100);
        assert!(rep.peak_roll_deg > 25.0, "{}", rep.peak_roll_deg);
    }

    /// The Whipple benchmark bicycle on linear tires
    /// (`benchmark_bicycle_tires.toml`): the rider takes it through the
    /// ISO 3888-1 lane change at 5 m/s (inside its self-stable range,
    /// 4.34–5.86 m/s on these tires), and on a 200 m circle at 5 m/s its
    /// steady torque and roll equal the linear steady turn of the same
    /// curvature (`StateSpace::steady_turn`) within 1 %.
    #[test]
    #[ignore = "release: route runs"]
    fn the_benchmark_bicycle_rides_the_lane_change_and_the_linear_steady_turn() {
        let v = vehicle("configs/vehicles/benchmark_bicycle_tires.toml");
        let speed = 5.0;
        let lc = shipped("lane_change", &v);
        let run = drive(&v, &lc, &[speed]).unwrap().remove(0).unwrap();
        let rep = report(&v.name, &run);
        eprintln!(
            "bicycle lane change at 5 m/s: {} rms {:.3} mm",
            rep.passed,
            rep.rms_lateral_error_m * 1e3
        );
        assert!(rep.passed, "{}", rep.outcome);
        let mut st = shipped("steady_circle", &v);
        st.route =
            trike_dynamics::route::Route::steady_circle(200.0, 20.0, 150.0, 50.0, 0.6).unwrap();
        let run = drive(&v, &st, &[speed]).unwrap().remove(0).unwrap();
        let t = run.indexes.steady_torque_nm.unwrap();
        let phi = run.indexes.steady_roll_rad.unwrap();
        let ss = state_space(&v.model, &v.q_ref, speed, Some(&v.steer_joint)).unwrap();
        let (x, tau) = ss.steady_turn(1.0 / 200.0).unwrap();
        let roll = x[ss.position_of(Coord::Roll as usize).unwrap()] + v.q_ref[Coord::Roll as usize];
        eprintln!(
            "bicycle R 200 m: rider τ {t:.6} N·m φ {:.5}°, linear τ {tau:.6} N·m φ {:.5}°",
            phi.to_degrees(),
            roll.to_degrees()
        );
        assert!((t - tau).abs() <= 0.01 * tau.abs(), "{t} vs {tau}");
        assert!((phi - roll).abs() <= 0.01 * roll.abs(), "{phi} vs {roll}");
    }

    /// The worst relative mirror difference (torque, roll, yaw) of a
    /// left-hand and a right-hand lane change of `v` at `speed` with fixed
    /// RK4 steps.
    fn mirror_difference(v: &RouteVehicle, speed: f64) -> f64 {
        let st = shipped("lane_change", v);
        // Fixed steps: both runs take the same steps, so what is compared
        // is the model and the rider, not two step-size sequences.
        let mut st = st;
        st.simulation.integrator = trike_dynamics::sim::Integrator::Rk4 { dt_s: 0.002 };
        let mut right = st.clone();
        right.route = st.route.mirrored();
        let a = drive(v, &st, &[speed]).unwrap().remove(0).unwrap();
        let b = drive(v, &right, &[speed]).unwrap().remove(0).unwrap();
        assert_eq!(a.samples.len(), b.samples.len());
        let scale = |f: fn(&trike_dynamics::route::RouteSample) -> f64| {
            a.samples.iter().map(|s| f(s).abs()).fold(0.0, f64::max)
        };
        let mut worst = 0.0f64;
        for f in [
            (|s: &trike_dynamics::route::RouteSample| s.steer_torque_nm) as fn(&_) -> f64,
            |s| s.roll_rad,
            |s| s.yaw_rad,
        ] {
            let sc = scale(f);
            for (x, y) in a.samples.iter().zip(&b.samples) {
                worst = worst.max((f(x) + f(y)).abs() / sc);
            }
        }
        worst
    }

    /// Each trike with its tire sets' combined-slip shift `r_By3` set to
    /// zero (copies of the sets in a temporary directory): a mirror-
    /// symmetric vehicle on mirror-symmetric tires.
    fn on_centred_tires(file: &str) -> RouteVehicle {
        let dir = std::env::temp_dir().join(format!("trikelab_centred_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let tires = path("configs/tires");
        for e in std::fs::read_dir(&tires).unwrap() {
            let p = e.unwrap().path();
            let t = std::fs::read_to_string(&p).unwrap();
            let centred: String = t
                .lines()
                .map(|l| {
                    if l.starts_with("r_by3 =") {
                        "r_by3 = 0.0".to_string()
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            std::fs::write(dir.join(p.file_name().unwrap()), centred).unwrap();
        }
        let f = path(file);
        let text = std::fs::read_to_string(&f)
            .unwrap()
            .replace("\"../tires/", &format!("\"{}/", dir.display()));
        let v = crate::spec::parse_str(&text, &f).unwrap();
        // The tire sets are read when the vehicle is lowered.
        let v = RouteVehicle::from_vehicle(&v).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        v
    }

    /// A left-hand and a right-hand lane change mirror each other: torque,
    /// roll and yaw (issue 15: to 1e-9 relative). The benchmark bicycle on
    /// tires (5 m/s) mirrors bit for bit, which checks the integrator, the
    /// rider, the path and the tires. Both trikes (30 km/h) on their tire
    /// sets with the combined-slip shift `r_By3` centred mirror to about
    /// 1e-11 (round-off: the two front wheels come in a fixed order). On
    /// the shipped sets they do not mirror: the fitted `r_By3 = −0.059`
    /// makes the tire's side force under longitudinal slip (the speed
    /// hold's drive torque) not odd in side slip, 8.7e-9 on the reference
    /// trike — a property of the tire data, not of the model
    /// (`the_combined_slip_shift_is_the_tires_only_mirror_asymmetry`,
    /// docs/routes.md).
    #[test]
    #[ignore = "release: route runs"]
    fn left_and_right_lane_changes_mirror_each_other() {
        let bicycle = vehicle("configs/vehicles/benchmark_bicycle_tires.toml");
        let d = mirror_difference(&bicycle, 5.0);
        eprintln!("mirror, benchmark bicycle: worst relative difference {d:.2e}");
        assert_eq!(d, 0.0);
        for f in TRIKES {
            let d = mirror_difference(&on_centred_tires(f), 30.0 / 3.6);
            eprintln!("mirror, {f} on centred tires: worst relative difference {d:.2e}");
            assert!(d < 1e-9, "{f}: {d:e}");
        }
        let d = mirror_difference(&vehicle(TRIKES[1]), 30.0 / 3.6);
        eprintln!("mirror, reference trike on its tires (r_By3 = -0.059): {d:.2e}");
        assert!(d > 1e-10 && d < 1e-7, "{d:e}");
    }

    /// Every shipped route at every default speed, both trikes: every lane
    /// passed with the rider on the path (issue 15). Until session 9 the
    /// research trike failed the ISO 3888-2 evasion at 50 km/h: its shock
    /// shortened as the body leaned (docs/vehicles.md).
    ///
    /// The 40 runs go through [`drive_groups`] on two threads, longest
    /// first; two of its groups are run again one at a time on one thread
    /// ([`drive_with`]) and must give the same runs to the bit.
    #[test]
    #[ignore = "release: 40 route runs"]
    fn both_trikes_drive_every_route_at_every_default_speed() {
        let routes = [
            "steady_circle",
            "slalom",
            "lane_change",
            "obstacle_avoidance",
        ];
        let vehicles: Vec<RouteVehicle> = TRIKES.iter().map(|f| vehicle(f)).collect();
        let setups: Vec<Vec<RouteSetup>> = vehicles
            .iter()
            .map(|v| routes.iter().map(|r| shipped(r, v)).collect())
            .collect();
        let groups: Vec<DriveGroup> = vehicles
            .iter()
            .zip(&setups)
            .flat_map(|(v, sts)| {
                sts.iter().map(move |st| DriveGroup {
                    vehicle: v,
                    setup: st,
                    speeds_mps: &st.speeds_mps,
                })
            })
            .collect();
        let all = drive_groups(&groups, 2);
        assert_eq!(all.len(), 8);
        for (g, runs) in groups.iter().zip(&all) {
            let runs = runs.as_ref().unwrap();
            assert_eq!(runs.len(), g.speeds_mps.len());
            for run in runs {
                let run = run.as_ref().unwrap();
                let rep = report(&g.vehicle.name, run);
                eprintln!(
                    "{} {} {:.0} km/h: {} rms {:.2} mm, route torque {:.3} N·m, peak {:.3} N·m",
                    g.vehicle.name,
                    rep.route,
                    rep.speed_kmh,
                    if rep.passed { "pass" } else { "FAIL" },
                    rep.rms_lateral_error_m * 1e3,
                    rep.route_torque_nm,
                    rep.peak_torque_nm
                );
                assert!(
                    rep.passed,
                    "{} {}: {}",
                    g.vehicle.name, rep.route, rep.outcome
                );
            }
        }
        // Research slalom and reference lane change, alone and serially.
        for gi in [1, 6] {
            let g = &groups[gi];
            let alone = drive_with(g.vehicle, g.setup, g.speeds_mps, 1).unwrap();
            // Compared as text: a NaN index (one a route does not define)
            // is never equal to itself.
            let text = |r: &[Result<RouteRun, String>]| format!("{r:?}");
            assert!(
                text(&alone) == text(all[gi].as_ref().unwrap()),
                "group {gi} differs"
            );
        }
    }
}
