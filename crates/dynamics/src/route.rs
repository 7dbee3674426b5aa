//! Handling routes driven by a [`Rider`]: the paper's steady circle,
//! slalom, lane change and obstacle avoidance (§2.6, §4), their lanes and
//! gates, the time history of a run and the route evaluation indexes
//! (Eqs. 5–9 and the delays).
//!
//! Geometry (docs/routes.md gives the sources):
//! * [`Route::steady_circle`]: a lead-in, a clothoid into a circle of
//!   radius R (ISO 4138 constant-radius method), then the circle; the
//!   steady values are averaged over its last part.
//! * [`Route::slalom`]: cones at pitch L on the centreline; the path a
//!   cosine of amplitude A and wavelength 2L between them (forcing
//!   frequency V/2L), entered and left by half-cosine shifts.
//! * [`Route::lane_change`]: ISO 3888-1 double lane change (lanes 15, 30,
//!   25, 25, 15 m; widths 1.1 b + 0.25, 1.2 b + 0.25, 1.3 b + 0.25 m; 3.5 m
//!   offset).
//! * [`Route::obstacle_avoidance`]: ISO 3888-2 (sections 12, 13.5, 11,
//!   12.5, 12 m; widths 1.1 b + 0.25, b + 1, 3 m; 1 m between lane edges).
//!
//! ## Invariants
//! * A run is a pure function of the model, route, rider and speed.
//! * Every index comes from the recorded channels by the functions of this
//!   module ([`route_torque`], [`roll_transfer`], [`lane_change_roll_index`],
//!   [`delay`]), each tested on analytic signals.

use crate::DynamicsError;
use crate::control::{Controller, SpeedHold};
use crate::model::{Coord, Model, ModelSpec};
use crate::path::{Path, Segment};
use crate::rider::{PreviewRider, Rider, Schedule};
use crate::sim::{Outcome, Profile, Simulation, State, Stats, run_controlled};
use crate::trim::{acceleration_index, roll_index, steering_ratio};
use std::f64::consts::PI;

/// The vehicle width b of a model spec, from which the ISO lanes are
/// sized: the wheels' lateral extent (centre ± crown radius), at least
/// [`MIN_WIDTH_M`] (a rider's shoulders), m.
pub fn vehicle_width_m(spec: &ModelSpec) -> f64 {
    let (lo, hi) = spec
        .linkage
        .wheels
        .iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), w| {
            (
                lo.min(w.center.y - w.crown_radius_m),
                hi.max(w.center.y + w.crown_radius_m),
            )
        });
    (hi - lo).max(MIN_WIDTH_M)
}

/// Smallest vehicle width used for lanes, m.
pub const MIN_WIDTH_M: f64 = 0.6;

/// A lane (or gate) the vehicle must stay inside: between `from_m` and
/// `to_m` of global x, the band `centre_y_m ± width_m/2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    /// Name (e.g. "A").
    pub name: String,
    /// Start, global x, m.
    pub from_m: f64,
    /// End, global x, m.
    pub to_m: f64,
    /// Lateral position of the lane's centre, m (positive left).
    pub centre_y_m: f64,
    /// Width, m.
    pub width_m: f64,
}

/// Which handling test a route is, with what its indexes need.
#[derive(Debug, Clone, PartialEq)]
pub enum RouteKind {
    /// Steady circle of `radius_m`; steady values averaged over the last
    /// `measure_m` of arc.
    SteadyCircle {
        /// Radius, m (positive left).
        radius_m: f64,
        /// Arc over which steady values are averaged, m.
        measure_m: f64,
    },
    /// Slalom of cone pitch `pitch_m`; the roll transfer is taken over the
    /// whole cycles from `from_m` to `to_m` of arc length.
    Slalom {
        /// Cone pitch L, m.
        pitch_m: f64,
        /// Amplitude of the path, m.
        amplitude_m: f64,
        /// Start of the analysed cycles, arc length, m.
        from_m: f64,
        /// End of the analysed cycles, arc length, m.
        to_m: f64,
    },
    /// ISO 3888-1 double lane change.
    LaneChange,
    /// ISO 3888-2 obstacle avoidance.
    ObstacleAvoidance,
    /// Any other path: only the common indexes.
    Custom,
}

/// A route: path, lanes and pass/fail limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Name.
    pub name: String,
    /// Kind and its parameters.
    pub kind: RouteKind,
    /// The path the rider follows.
    pub path: Path,
    /// Lanes and gates.
    pub lanes: Vec<Lane>,
    /// Half the vehicle's width b, m (lanes are checked for the whole
    /// width).
    pub half_width_m: f64,
    /// The rider has lost the path beyond this lateral error, m.
    pub max_lateral_error_m: f64,
    /// Where the run ends, arc length, m. The path may run on beyond it
    /// (the steady circle's run-out), so that the rider's preview never
    /// sees an end of the route that the run does not reach.
    pub end_m: f64,
}

fn bad(m: String) -> DynamicsError {
    DynamicsError::InvalidOption(m)
}

fn check_positive(what: &str, x: f64) -> Result<(), DynamicsError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(bad(format!(
            "route: {what} {x} must be positive and finite"
        )))
    }
}

/// Lead-in before every manoeuvre, m: the rider starts on a straight.
pub const LEAD_IN_M: f64 = 20.0;

/// Arc of the steady circle beyond the end of the run, m: longer than the
/// rider's preview (1.5 s, 21 m at 50 km/h), so that the measured part of
/// the circle is driven as if it went on for ever.
pub const CIRCLE_RUN_OUT_M: f64 = 60.0;

impl Route {
    /// The largest path curvature over the run, 1/m: the circle's for a
    /// steady circle, otherwise the largest `|κ|` at 0.25 m spacing of arc
    /// up to [`Route::end_m`] (what the rider's turn levels are designed
    /// up to, [`crate::rider::Schedule::with_turns`]).
    pub fn largest_curvature(&self) -> f64 {
        if let RouteKind::SteadyCircle { radius_m, .. } = self.kind {
            return 1.0 / radius_m.abs();
        }
        let n = (self.end_m / 0.25).ceil() as usize;
        (0..=n)
            .map(|k| {
                self.path
                    .curvature_at((k as f64 * 0.25).min(self.end_m))
                    .abs()
            })
            .fold(0.0, f64::max)
    }

    /// A steady circle: [`LEAD_IN_M`] straight, a clothoid of `transition_m`
    /// into the circle of `radius_m` (positive left), then `arc_m` of
    /// circle of which the last `measure_m` is averaged.
    pub fn steady_circle(
        radius_m: f64,
        transition_m: f64,
        arc_m: f64,
        measure_m: f64,
        vehicle_width_m: f64,
    ) -> Result<Route, DynamicsError> {
        check_positive("circle radius", radius_m.abs())?;
        check_positive("transition length", transition_m)?;
        check_positive("arc length", arc_m)?;
        check_positive("measured arc", measure_m)?;
        check_positive("vehicle width", vehicle_width_m)?;
        if measure_m > arc_m {
            return Err(bad(format!(
                "route: measured arc {measure_m} m is longer than the arc {arc_m} m"
            )));
        }
        let k = 1.0 / radius_m;
        let path = Path::new(&[
            Segment::Line {
                length_m: LEAD_IN_M,
            },
            Segment::Clothoid {
                length_m: transition_m,
                start_curvature: 0.0,
                end_curvature: k,
            },
            Segment::Arc {
                length_m: arc_m + CIRCLE_RUN_OUT_M,
                radius_m,
            },
        ])?;
        Ok(Route {
            end_m: LEAD_IN_M + transition_m + arc_m,
            name: "steady_circle".into(),
            kind: RouteKind::SteadyCircle {
                radius_m,
                measure_m,
            },
            path,
            lanes: Vec::new(),
            half_width_m: 0.5 * vehicle_width_m,
            max_lateral_error_m: 0.5,
        })
    }

    /// A slalom of `cones` cones at pitch `pitch_m` (the first at
    /// [`LEAD_IN_M`] + L/2), path amplitude `amplitude_m` (first to the
    /// left when positive), each cone passed with the vehicle's whole
    /// width clear of it.
    pub fn slalom(
        pitch_m: f64,
        amplitude_m: f64,
        cones: usize,
        vehicle_width_m: f64,
    ) -> Result<Route, DynamicsError> {
        check_positive("cone pitch", pitch_m)?;
        check_positive("amplitude", amplitude_m.abs())?;
        check_positive("vehicle width", vehicle_width_m)?;
        if !(5..=200).contains(&cones) {
            return Err(bad(format!(
                "route: {cones} cones (5 to 200: two settling cycles and two analysed)"
            )));
        }
        let a = amplitude_m;
        // Cone k (from 0) at x_k = LEAD_IN_M + L/2 + k L on the centreline;
        // the path passes it at its extreme, +A for even k (−A for odd),
        // so between cones it is the cosine A cos(π (x − x_0)/L).
        let mut segs = vec![
            Segment::Line {
                length_m: LEAD_IN_M,
            },
            Segment::Shift {
                length_m: 0.5 * pitch_m,
                offset_m: a,
            },
        ];
        let mut side = a;
        for _ in 1..cones {
            segs.push(Segment::Shift {
                length_m: pitch_m,
                offset_m: -2.0 * side,
            });
            side = -side;
        }
        segs.push(Segment::Shift {
            length_m: 0.5 * pitch_m,
            offset_m: -side,
        });
        segs.push(Segment::Line {
            length_m: LEAD_IN_M,
        });
        let path = Path::new(&segs)?;
        // Gates: at each cone the whole vehicle on the path's side of it
        // (a 10 m band from the cone outwards).
        let mut lanes = Vec::new();
        let x0 = LEAD_IN_M + 0.5 * pitch_m;
        let mut side = a;
        let w = 10.0;
        for c in 0..cones {
            let xc = x0 + c as f64 * pitch_m;
            lanes.push(Lane {
                name: format!("cone {}", c + 1),
                from_m: xc - 0.05,
                to_m: xc + 0.05,
                centre_y_m: side.signum() * 0.5 * w,
                width_m: w,
            });
            side = -side;
        }
        // Two cycles settle; the analysis takes the whole cycles after.
        let cycles = (cones - 1) / 2;
        let from_m = LEAD_IN_M + 0.5 * pitch_m + 2.0 * pitch_m;
        let to_m = LEAD_IN_M + 0.5 * pitch_m + 2.0 * pitch_m * cycles as f64;
        if cycles < 2 {
            return Err(bad(
                "route: a slalom needs at least 4 cones for its analysis".into(),
            ));
        }
        Ok(Route {
            end_m: path.length_m(),
            name: "slalom".into(),
            kind: RouteKind::Slalom {
                pitch_m,
                amplitude_m,
                from_m: from_m.min(to_m - 2.0 * pitch_m),
                to_m,
            },
            path,
            lanes,
            half_width_m: 0.5 * vehicle_width_m,
            max_lateral_error_m: 0.5 * amplitude_m.abs().max(0.5),
        })
    }

    /// The ISO 3888-1 double lane change for a vehicle of width b; `offset_m`
    /// the lateral offset of lane B (3.5 m in the standard; positive left).
    pub fn lane_change(vehicle_width_m: f64, offset_m: f64) -> Result<Route, DynamicsError> {
        check_positive("vehicle width", vehicle_width_m)?;
        check_positive("lane offset", offset_m.abs())?;
        let b = vehicle_width_m;
        let h = offset_m;
        let path = Path::new(&[
            Segment::Line {
                length_m: LEAD_IN_M + 15.0,
            },
            Segment::Shift {
                length_m: 30.0,
                offset_m: h,
            },
            Segment::Line { length_m: 25.0 },
            Segment::Shift {
                length_m: 25.0,
                offset_m: -h,
            },
            Segment::Line {
                length_m: 15.0 + LEAD_IN_M,
            },
        ])?;
        let x0 = LEAD_IN_M;
        let lanes = vec![
            Lane {
                name: "A".into(),
                from_m: x0,
                to_m: x0 + 15.0,
                centre_y_m: 0.0,
                width_m: 1.1 * b + 0.25,
            },
            Lane {
                name: "B".into(),
                from_m: x0 + 45.0,
                to_m: x0 + 70.0,
                centre_y_m: h,
                width_m: 1.2 * b + 0.25,
            },
            Lane {
                name: "C".into(),
                from_m: x0 + 95.0,
                to_m: x0 + 110.0,
                centre_y_m: 0.0,
                width_m: 1.3 * b + 0.25,
            },
        ];
        Ok(Route {
            end_m: path.length_m(),
            name: "lane_change".into(),
            kind: RouteKind::LaneChange,
            path,
            lanes,
            half_width_m: 0.5 * b,
            max_lateral_error_m: 1.0,
        })
    }

    /// The ISO 3888-2 obstacle avoidance for a vehicle of width b (lane B
    /// to the left when `left`).
    pub fn obstacle_avoidance(vehicle_width_m: f64, left: bool) -> Result<Route, DynamicsError> {
        check_positive("vehicle width", vehicle_width_m)?;
        let b = vehicle_width_m;
        let (wa, wb, wc) = (1.1 * b + 0.25, b + 1.0, 3.0);
        let sgn = if left { 1.0 } else { -1.0 };
        // Lane B's near edge 1 m beyond lane A's far edge.
        let yb = sgn * (0.5 * wa + 1.0 + 0.5 * wb);
        // Lane C's near edge on lane A's (the standard's layout): its
        // centre where the vehicle returns.
        let yc = -sgn * (0.5 * wa) + sgn * 0.5 * wc;
        let x0 = LEAD_IN_M;
        let path = Path::new(&[
            Segment::Line {
                length_m: LEAD_IN_M + 12.0,
            },
            Segment::Shift {
                length_m: 13.5,
                offset_m: yb,
            },
            Segment::Line { length_m: 11.0 },
            Segment::Shift {
                length_m: 12.5,
                offset_m: yc - yb,
            },
            Segment::Line {
                length_m: 12.0 + LEAD_IN_M,
            },
        ])?;
        let lanes = vec![
            Lane {
                name: "A".into(),
                from_m: x0,
                to_m: x0 + 12.0,
                centre_y_m: 0.0,
                width_m: wa,
            },
            Lane {
                name: "B".into(),
                from_m: x0 + 25.5,
                to_m: x0 + 36.5,
                centre_y_m: yb,
                width_m: wb,
            },
            Lane {
                name: "C".into(),
                from_m: x0 + 49.0,
                to_m: x0 + 61.0,
                centre_y_m: yc,
                width_m: wc,
            },
        ];
        Ok(Route {
            end_m: path.length_m(),
            name: "obstacle_avoidance".into(),
            kind: RouteKind::ObstacleAvoidance,
            path,
            lanes,
            half_width_m: 0.5 * b,
            max_lateral_error_m: 1.0,
        })
    }

    /// The mirror image of the route (left for right).
    pub fn mirrored(&self) -> Route {
        let kind = match &self.kind {
            RouteKind::SteadyCircle {
                radius_m,
                measure_m,
            } => RouteKind::SteadyCircle {
                radius_m: -radius_m,
                measure_m: *measure_m,
            },
            RouteKind::Slalom {
                pitch_m,
                amplitude_m,
                from_m,
                to_m,
            } => RouteKind::Slalom {
                pitch_m: *pitch_m,
                amplitude_m: -amplitude_m,
                from_m: *from_m,
                to_m: *to_m,
            },
            k => k.clone(),
        };
        Route {
            kind,
            path: self.path.mirrored(),
            lanes: self
                .lanes
                .iter()
                .map(|l| Lane {
                    centre_y_m: -l.centre_y_m,
                    ..l.clone()
                })
                .collect(),
            ..self.clone()
        }
    }
}

/// One recorded instant of a route run.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteSample {
    /// Time, s.
    pub t_s: f64,
    /// Station along the path, m.
    pub s_m: f64,
    /// Position, m.
    pub x_m: f64,
    /// Position, m.
    pub y_m: f64,
    /// Yaw, rad.
    pub yaw_rad: f64,
    /// Lateral error (left of the path positive), m.
    pub lateral_error_m: f64,
    /// Heading error, rad.
    pub heading_error_rad: f64,
    /// Roll, rad (ISO: positive leaning right).
    pub roll_rad: f64,
    /// Roll rate, rad/s.
    pub roll_rate_radps: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_radps: f64,
    /// Forward speed, m/s.
    pub speed_mps: f64,
    /// Rider's steering torque, N·m (positive turning left).
    pub steer_torque_nm: f64,
    /// Drive torque, N·m.
    pub drive_torque_nm: f64,
    /// Lateral acceleration of the reference point, `V ψ̇ + v̇_y`, m/s².
    pub lateral_accel_mps2: f64,
    /// Per wheel: steer angle, rad.
    pub wheel_steer_rad: Vec<f64>,
    /// Per wheel: side-slip angle, rad.
    pub wheel_slip_rad: Vec<f64>,
}

/// A lane's verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneResult {
    /// Lane name.
    pub name: String,
    /// Whether the whole vehicle stayed inside it.
    pub passed: bool,
    /// Smallest clearance to the lane's edges over the lane, m (negative:
    /// outside).
    pub clearance_m: f64,
}

/// The route evaluation indexes of one run (those of its kind; the
/// others `None`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Indexes {
    /// The paper's route steering torque: the largest torque turning left
    /// plus the largest turning right (Fig. 18), N·m.
    pub route_torque_nm: f64,
    /// Largest |steering torque|, N·m.
    pub peak_torque_nm: f64,
    /// Steady circle: mean steering torque, N·m.
    pub steady_torque_nm: Option<f64>,
    /// Steady circle: mean roll, rad.
    pub steady_roll_rad: Option<f64>,
    /// Eq. 5: τ/φ, N·m/rad.
    pub roll_index: Option<f64>,
    /// Eq. 6: τ/(V²/R), N·m per m/s².
    pub acceleration_index: Option<f64>,
    /// Eq. 7 for the inner front wheel.
    pub steering_ratio_inner: Option<f64>,
    /// Eq. 7 for the outer front wheel.
    pub steering_ratio_outer: Option<f64>,
    /// Mean side-slip angles: front inner, front outer, rear, rad.
    pub slip_angles_rad: Option<[f64; 3]>,
    /// Eq. 8: |φ/τ| at the cone frequency, rad/(N·m).
    pub roll_transfer: Option<f64>,
    /// Phase of φ/τ at the cone frequency, rad.
    pub roll_transfer_phase_rad: Option<f64>,
    /// Time lag of the roll behind the torque at the cone frequency, s.
    pub roll_lag_s: Option<f64>,
    /// Cone frequency V/2L, Hz.
    pub cone_frequency_hz: Option<f64>,
    /// Eq. 9: τ_pp/(φ̇_pp V_avg), N·m per (rad/s · m/s).
    pub lane_change_roll_index: Option<f64>,
    /// Obstacle avoidance: delay of the yaw rate behind the steering
    /// torque, s.
    pub yaw_rate_delay_s: Option<f64>,
    /// Obstacle avoidance: delay of the roll rate behind the steering
    /// torque, s.
    pub roll_rate_delay_s: Option<f64>,
}

/// The result of one route run.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteRun {
    /// Route name.
    pub route: String,
    /// Target speed, m/s.
    pub speed_mps: f64,
    /// The time history.
    pub samples: Vec<RouteSample>,
    /// How the run ended.
    pub outcome: Outcome,
    /// Every lane's verdict.
    pub lanes: Vec<LaneResult>,
    /// RMS lateral error over the run, m.
    pub rms_lateral_error_m: f64,
    /// Largest |lateral error|, m.
    pub max_lateral_error_m: f64,
    /// Whether the rider stayed within the route's lateral-error limit.
    pub on_path: bool,
    /// Whether the run completed, stayed on the path and passed every lane.
    pub passed: bool,
    /// The indexes.
    pub indexes: Indexes,
    /// Integration work.
    pub stats: Stats,
}

/// How to run a route.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteOptions {
    /// Integration options (`duration_s` is set from the path length).
    pub simulation: Simulation,
    /// Wheel driven by the speed hold.
    pub drive_wheel: String,
    /// Speed-hold time constant, s.
    pub hold_time_constant_s: f64,
    /// Largest drive and brake torques, N·m.
    pub max_drive_torque_nm: f64,
}

/// Names of the wheels of `model` that are front wheels (all but the
/// last, rear one) split into (left-most, right-most) by their design
/// centres.
fn front_sides(model: &Model) -> Option<(usize, usize)> {
    let n = model.n_wheels();
    if n < 3 {
        return None;
    }
    let ys: Vec<(usize, f64)> = (0..n - 1)
        .filter_map(|i| model.wheel_design_center(i).map(|c| (i, c.y)))
        .collect();
    let l = ys
        .iter()
        .copied()
        .fold(None, |a: Option<(usize, f64)>, b| match a {
            Some(a) if a.1 >= b.1 => Some(a),
            _ => Some(b),
        })?;
    let r = ys
        .iter()
        .copied()
        .fold(None, |a: Option<(usize, f64)>, b| match a {
            Some(a) if a.1 <= b.1 => Some(a),
            _ => Some(b),
        })?;
    (l.0 != r.0).then_some((l.0, r.0))
}

/// Drives `route` at `speed_mps` with a preview rider of `schedule` and a
/// speed hold, from straight running at the path's start (the static
/// equilibrium at that speed), and evaluates the run.
pub fn run_route(
    model: &Model,
    route: &Route,
    schedule: &Schedule,
    speed_mps: f64,
    opts: &RouteOptions,
) -> Result<RouteRun, DynamicsError> {
    check_positive("speed", speed_mps)?;
    let rider = PreviewRider::new(schedule.clone(), route.path.clone());
    let hold = SpeedHold::new(
        model,
        &opts.drive_wheel,
        Profile::Constant { value: speed_mps },
        opts.hold_time_constant_s,
        opts.max_drive_torque_nm,
        opts.max_drive_torque_nm,
    )?;
    let q0 = schedule.q_ref.clone();
    let u0 = model.forward_speeds(&q0, speed_mps)?;
    let duration = route.end_m / speed_mps;
    let sim = Simulation {
        duration_s: duration,
        ..opts.simulation
    };
    let controllers: [&dyn Controller; 2] = [&rider, &hold];
    let run = run_controlled(model, &State::new(0.0, q0, u0), &[], &controllers, &sim)?;
    evaluate(
        model,
        route,
        &rider,
        speed_mps,
        run.samples,
        run.outcome,
        run.stats,
    )
}

fn evaluate(
    model: &Model,
    route: &Route,
    rider: &dyn Rider,
    speed_mps: f64,
    raw: Vec<crate::sim::Sample>,
    outcome: Outcome,
    stats: Stats,
) -> Result<RouteRun, DynamicsError> {
    let mut samples: Vec<RouteSample> = Vec::with_capacity(raw.len());
    for s in &raw {
        let q = &s.state.q;
        let u = &s.state.u;
        // The station: projected around the previous sample's.
        let s_prev = samples.last().map_or(0.0, |p: &RouteSample| p.s_m);
        let err = rider.errors(q, &[0.0, 0.0, s_prev]);
        samples.push(RouteSample {
            t_s: s.state.t,
            s_m: err.projection.point.s_m,
            x_m: q[Coord::X as usize],
            y_m: q[Coord::Y as usize],
            yaw_rad: q[Coord::Yaw as usize],
            lateral_error_m: err.projection.lateral_m,
            heading_error_rad: err.heading_rad,
            roll_rad: q[Coord::Roll as usize],
            roll_rate_radps: u[Coord::Roll as usize],
            yaw_rate_radps: u[Coord::Yaw as usize],
            speed_mps: u[Coord::X as usize],
            steer_torque_nm: s.controls.first().copied().unwrap_or(0.0),
            drive_torque_nm: s.controls.get(1).copied().unwrap_or(0.0),
            lateral_accel_mps2: u[Coord::X as usize] * u[Coord::Yaw as usize],
            wheel_steer_rad: s.wheel_steer_rad.clone(),
            wheel_slip_rad: model.slip_angles(&s.state.aux),
        });
    }
    // v̇_y by central differences.
    let n = samples.len();
    let vy: Vec<f64> = raw
        .iter()
        .take(n)
        .map(|s| s.state.u[Coord::Y as usize])
        .collect();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        if b > a {
            let dt = samples[b].t_s - samples[a].t_s;
            if dt > 0.0 {
                samples[i].lateral_accel_mps2 += (vy[b] - vy[a]) / dt;
            }
        }
    }
    let lanes = route
        .lanes
        .iter()
        .map(|l| {
            let mut clearance = f64::INFINITY;
            for s in samples
                .iter()
                .filter(|s| s.x_m >= l.from_m && s.x_m <= l.to_m)
            {
                let c = 0.5 * l.width_m - (s.y_m - l.centre_y_m).abs() - route.half_width_m;
                clearance = clearance.min(c);
            }
            // A lane the run never reached is failed.
            let reached = samples.iter().any(|s| s.x_m >= l.to_m);
            LaneResult {
                name: l.name.clone(),
                passed: reached && clearance >= 0.0,
                clearance_m: if clearance.is_finite() {
                    clearance
                } else {
                    f64::NAN
                },
            }
        })
        .collect::<Vec<_>>();
    let ey: Vec<f64> = samples.iter().map(|s| s.lateral_error_m).collect();
    let rms = (ey.iter().map(|e| e * e).sum::<f64>() / ey.len().max(1) as f64).sqrt();
    let max_e = ey.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let on_path = max_e <= route.max_lateral_error_m;
    let completed = matches!(outcome, Outcome::Completed);
    let indexes = indexes(model, route, &samples, speed_mps)?;
    Ok(RouteRun {
        route: route.name.clone(),
        speed_mps,
        passed: completed && on_path && lanes.iter().all(|l| l.passed),
        samples,
        outcome,
        lanes,
        rms_lateral_error_m: rms,
        max_lateral_error_m: max_e,
        on_path,
        indexes,
        stats,
    })
}

/// The route steering torque of Fig. 18: the largest torque turning left
/// plus the largest turning right (each counted from zero), N·m.
pub fn route_torque(torque_nm: &[f64]) -> f64 {
    let left = torque_nm.iter().fold(0.0f64, |m, &t| m.max(t));
    let right = torque_nm.iter().fold(0.0f64, |m, &t| m.max(-t));
    left + right
}

/// Eq. 9: the lane change roll index `τ_pp / (φ̇_pp · V_avg)`.
pub fn lane_change_roll_index(
    torque_nm: &[f64],
    roll_rate_radps: &[f64],
    speed_mps: &[f64],
) -> Option<f64> {
    let pp = |x: &[f64]| {
        let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
        hi - lo
    };
    let v = speed_mps.iter().sum::<f64>() / speed_mps.len().max(1) as f64;
    let d = pp(roll_rate_radps) * v;
    (d > 0.0 && d.is_finite()).then(|| pp(torque_nm) / d)
}

/// Eq. 8: `φ/τ` at `f_hz` from uniformly sampled `t`, `roll`, `torque`
/// over a whole number of periods (single-frequency Fourier
/// coefficients): magnitude, phase (rad, in (−π, π]) and the lag of the
/// roll behind the torque in `[0, 1/f)`, s.
pub fn roll_transfer(
    t: &[f64],
    roll: &[f64],
    torque: &[f64],
    f_hz: f64,
) -> Option<(f64, f64, f64)> {
    let w = 2.0 * PI * f_hz;
    let n = t.len().min(roll.len()).min(torque.len());
    if n < 4 || w.is_nan() || w <= 0.0 {
        return None;
    }
    // Trapezoid over a closed period grid == rectangle on all but the last.
    let (mut pr, mut pi, mut tr, mut ti) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..n - 1 {
        let (c, s) = ((w * t[k]).cos(), (w * t[k]).sin());
        pr += roll[k] * c;
        pi -= roll[k] * s;
        tr += torque[k] * c;
        ti -= torque[k] * s;
    }
    let den = tr * tr + ti * ti;
    if den.is_nan() || den <= 0.0 {
        return None;
    }
    // (pr + i pi) / (tr + i ti)
    let re = (pr * tr + pi * ti) / den;
    let im = (pi * tr - pr * ti) / den;
    let mag = (re * re + im * im).sqrt();
    let phase = im.atan2(re);
    let period = 1.0 / f_hz;
    let lag = ((-phase / w) % period + period) % period;
    Some((mag, phase, lag))
}

/// Delay of `y` behind `x` (both sampled at the times `t`, uniform): the
/// lag in `[0, max_lag_s]` maximising |Σ x(t) y(t + lag)| (sign-blind: a
/// roll rate opposite to the torque counts), refined by a parabola
/// through the three best lags. `None` for flat signals.
pub fn delay(t: &[f64], x: &[f64], y: &[f64], max_lag_s: f64) -> Option<f64> {
    let n = t.len().min(x.len()).min(y.len());
    if n < 3 {
        return None;
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return None;
    }
    let max_k = ((max_lag_s / dt).round() as usize).min(n - 2);
    let corr = |k: usize| -> f64 { (0..n - k).map(|i| x[i] * y[i + k]).sum::<f64>().abs() };
    let c: Vec<f64> = (0..=max_k + 1).map(corr).collect();
    let (kb, cb) = c[..=max_k]
        .iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (k, &v)| if v > a.1 { (k, v) } else { a },
        );
    if cb.is_nan() || cb <= 0.0 {
        return None;
    }
    let mut off = 0.0;
    if kb > 0 && kb + 1 < c.len() {
        let (a, b, d) = (c[kb - 1], c[kb], c[kb + 1]);
        let den = a - 2.0 * b + d;
        if den < 0.0 {
            off = (0.5 * (a - d) / den).clamp(-0.5, 0.5);
        }
    }
    Some((kb as f64 + off) * dt)
}

fn mean(x: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

fn indexes(
    model: &Model,
    route: &Route,
    s: &[RouteSample],
    v: f64,
) -> Result<Indexes, DynamicsError> {
    let tau: Vec<f64> = s.iter().map(|x| x.steer_torque_nm).collect();
    let mut ix = Indexes {
        route_torque_nm: route_torque(&tau),
        peak_torque_nm: tau.iter().fold(0.0f64, |m, t| m.max(t.abs())),
        ..Default::default()
    };
    match &route.kind {
        RouteKind::SteadyCircle {
            radius_m,
            measure_m,
        } => {
            let end = route.end_m;
            let tail: Vec<&RouteSample> = s.iter().filter(|x| x.s_m >= end - measure_m).collect();
            let t = mean(tail.iter().map(|x| x.steer_torque_nm));
            let phi = mean(tail.iter().map(|x| x.roll_rad));
            if let (Some(t), Some(phi)) = (t, phi) {
                ix.steady_torque_nm = Some(t);
                ix.steady_roll_rad = Some(phi);
                ix.roll_index = Some(roll_index(t, phi));
                ix.acceleration_index = Some(acceleration_index(t, v, *radius_m));
            }
            if let Some((l, r)) = front_sides(model) {
                let (inner, outer) = if *radius_m > 0.0 { (l, r) } else { (r, l) };
                let rear = model.n_wheels() - 1;
                let m = |w: usize, f: fn(&RouteSample, usize) -> f64| {
                    mean(tail.iter().map(|x| f(x, w)))
                };
                let slip = |x: &RouteSample, w: usize| {
                    x.wheel_slip_rad.get(w).copied().unwrap_or(f64::NAN)
                };
                let steer = |x: &RouteSample, w: usize| {
                    x.wheel_steer_rad.get(w).copied().unwrap_or(f64::NAN)
                };
                if let (Some(ai), Some(ao), Some(ar), Some(di), Some(d_o)) = (
                    m(inner, slip),
                    m(outer, slip),
                    m(rear, slip),
                    m(inner, steer),
                    m(outer, steer),
                ) {
                    ix.slip_angles_rad = Some([ai, ao, ar]);
                    ix.steering_ratio_inner = Some(steering_ratio(ar, ai, di));
                    ix.steering_ratio_outer = Some(steering_ratio(ar, ao, d_o));
                }
            }
        }
        RouteKind::Slalom {
            pitch_m,
            from_m,
            to_m,
            ..
        } => {
            let f = v / (2.0 * pitch_m);
            ix.cone_frequency_hz = Some(f);
            // Whole periods in time from the first sample past `from_m`.
            if let Some(i0) = s.iter().position(|x| x.s_m >= *from_m) {
                let t0 = s[i0].t_s;
                let periods = ((to_m - from_m) / (2.0 * pitch_m)).floor().max(1.0);
                let t1 = t0 + periods / f;
                let win: Vec<&RouteSample> =
                    s[i0..].iter().filter(|x| x.t_s <= t1 + 1e-9).collect();
                if win.last().is_some_and(|x| x.t_s >= t1 - 1e-6) {
                    let t: Vec<f64> = win.iter().map(|x| x.t_s).collect();
                    let r: Vec<f64> = win.iter().map(|x| x.roll_rad).collect();
                    let q: Vec<f64> = win.iter().map(|x| x.steer_torque_nm).collect();
                    if let Some((m, p, lag)) = roll_transfer(&t, &r, &q, f) {
                        ix.roll_transfer = Some(m);
                        ix.roll_transfer_phase_rad = Some(p);
                        ix.roll_lag_s = Some(lag);
                    }
                }
            }
        }
        RouteKind::LaneChange => {
            let rr: Vec<f64> = s.iter().map(|x| x.roll_rate_radps).collect();
            let vv: Vec<f64> = s.iter().map(|x| x.speed_mps).collect();
            ix.lane_change_roll_index = lane_change_roll_index(&tau, &rr, &vv);
        }
        RouteKind::ObstacleAvoidance => {
            let t: Vec<f64> = s.iter().map(|x| x.t_s).collect();
            let r: Vec<f64> = s.iter().map(|x| x.yaw_rate_radps).collect();
            let p: Vec<f64> = s.iter().map(|x| x.roll_rate_radps).collect();
            ix.yaw_rate_delay_s = delay(&t, &tau, &r, 2.0);
            ix.roll_rate_delay_s = delay(&t, &tau, &p, 2.0);
        }
        RouteKind::Custom => {}
    }
    Ok(ix)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn route_torque_adds_both_directions() {
        assert_eq!(route_torque(&[0.0, 3.0, -1.0, 2.0, -4.5]), 7.5);
        assert_eq!(route_torque(&[1.0, 2.0]), 2.0);
    }

    #[test]
    fn lane_change_roll_index_of_analytic_signals() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let tau: Vec<f64> = t.iter().map(|t| 3.0 * (1.3 * t).sin()).collect();
        let rr: Vec<f64> = t
            .iter()
            .map(|t| 0.5 * (1.3 * t - 0.4).sin() + 0.1)
            .collect();
        let v = vec![10.0; t.len()];
        let ix = lane_change_roll_index(&tau, &rr, &v).unwrap();
        let pp = |x: &[f64]| {
            x.iter().copied().fold(f64::MIN, f64::max) - x.iter().copied().fold(f64::MAX, f64::min)
        };
        assert_eq!(ix, pp(&tau) / (pp(&rr) * 10.0));
        assert!((ix - 6.0 / (1.0 * 10.0)).abs() < 1e-4);
    }

    #[test]
    fn roll_transfer_of_a_shifted_sine_is_exact() {
        let f: f64 = 0.4;
        let w = 2.0 * PI * f;
        let n = 2000; // 4 periods at 1/(500 f) spacing
        let t: Vec<f64> = (0..=n).map(|k| k as f64 / (500.0 * f)).collect();
        let tau: Vec<f64> = t.iter().map(|t| 2.0 * (w * t).sin()).collect();
        let lag = 0.3;
        let roll: Vec<f64> = t.iter().map(|t| -0.05 * (w * (t - lag)).sin()).collect();
        let (m, p, l) = roll_transfer(&t, &roll, &tau, f).unwrap();
        assert!((m - 0.025).abs() < 1e-12, "{m}");
        // −sin(x) = sin(x − π): phase −w·lag − π (mod 2π).
        let expect_lag = lag + 0.5 / f;
        assert!((l - expect_lag).abs() < 1e-12, "{l} vs {expect_lag}");
        assert!(
            ((p + w * lag + PI).rem_euclid(2.0 * PI)).abs() < 1e-12
                || (p + w * lag - PI).abs() < 1e-12
        );
    }

    #[test]
    fn delay_of_a_shifted_pulse_is_exact() {
        let t: Vec<f64> = (0..=600).map(|k| k as f64 * 0.01).collect();
        let pulse = |t: f64| (-(t - 1.5f64).powi(2) / 0.08).exp();
        let x: Vec<f64> = t.iter().map(|&t| pulse(t)).collect();
        let y: Vec<f64> = t.iter().map(|&t| -0.7 * pulse(t - 0.23)).collect();
        let d = delay(&t, &x, &y, 1.0).unwrap();
        assert!((d - 0.23).abs() < 1e-9, "{d}");
        assert_eq!(delay(&t, &vec![0.0; t.len()], &y, 1.0), None);
    }
}
