//! The design-position analysis of a mechanism: wheel geometry, rates,
//! instant centres, roll centres, velocity ratios, changes over the stroke
//! and full lock.
//!
//! ```
//! use trike_kinematics::analysis::{Rig, design, examples};
//! let rig = Rig::new(examples::double_wishbone_corner())?;
//! let d = design::analyse(&rig, &design::Context::default())?;
//! // One wheel, travel and steering driven: camber gain and bump steer exist.
//! assert!(d.rates[0].camber_gain.is_some() && d.rates[0].steer_ratio.is_some());
//! # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
//! ```

use super::{AnalysisError, Axle, Rig, Role, all_travel, steer_label};
use crate::linkage::{Reduced, WheelId};
use crate::metrics::{self, Ackermann, FrontViewPoint, WheelGeometry};
use crate::solve::{Driver, Pose, PoseInput, SolverParams, derivative_along, tangent};
use nalgebra::Vector2;

/// What the analysis needs from outside the mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Context {
    /// The rear contact (x, y), m: the turn centre of the Ackermann figures
    /// lies on the lateral line through it.
    pub rear_contact: Vector2<f64>,
}

/// A wheel's geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelDesign {
    /// Wheel.
    pub name: String,
    /// Geometry.
    pub geometry: WheelGeometry,
}

/// Rates of one wheel at the design position (None when the driver they
/// follow is not a driven coordinate).
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    /// Wheel.
    pub wheel: String,
    /// Steer per m of the wheel's own travel, rad/m.
    pub bump_steer: Option<f64>,
    /// Toe-in per m of the wheel's own travel, rad/m.
    pub bump_toe: Option<f64>,
    /// Camber per m of the wheel's own travel, rad/m.
    pub camber_gain: Option<f64>,
    /// Wheel steer per unit of steering input (rad/rad, or rad/m of rack).
    pub steer_ratio: Option<f64>,
    /// Roll steer, deg/deg (two-wheel mechanisms).
    pub roll_steer: Option<f64>,
    /// Roll camber to the road, deg/deg (two-wheel mechanisms).
    pub roll_camber: Option<f64>,
}

/// Front-view instant centre of a wheel carrier and its tie-rod alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct InstantCentre {
    /// Wheel.
    pub wheel: String,
    /// The centre (y, z m) or the arms' direction.
    pub centre: FrontViewPoint,
    /// Tie rod: distance of its line from the centre (m), or its angle to
    /// the arms (rad) when the centre is at infinity.
    pub tie_rod: Option<f64>,
}

/// Side-view geometry of one wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct SideView {
    /// Wheel.
    pub wheel: String,
    /// Side-view instant centre (x, z), m; None at infinity.
    pub centre: Option<[f64; 2]>,
    /// Longitudinal distance from the contact to the centre, m.
    pub swing_arm_length: Option<f64>,
    /// Lateral distance from the contact to the front-view centre, m.
    pub front_view_swing_arm_length: Option<f64>,
    /// Anti angle, rad, positive rising towards the vehicle's middle.
    pub anti_angle: f64,
}

/// A roll centre and its migration, m.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RollCentre {
    /// At the design position (y, z).
    pub design: Option<[f64; 2]>,
    /// Height range (min, max) over ± stroke of parallel travel.
    pub height_over_travel: Option<[f64; 2]>,
    /// Height range above the road over ± 5° of body roll.
    pub height_over_roll: Option<[f64; 2]>,
    /// Lateral range over that roll.
    pub y_over_roll: Option<[f64; 2]>,
}

/// Geometric and kinematic roll centres of a two-wheel mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct RollCentres {
    /// Geometric.
    pub geometric: RollCentre,
    /// Kinematic.
    pub kinematic: RollCentre,
}

/// Velocity ratio of a spring or damper along parallel travel.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityRatio {
    /// Element.
    pub element: String,
    /// Whether the element is a spring (a damper otherwise).
    pub spring: bool,
    /// Wheel velocity over compression velocity.
    pub ratio: f64,
}

/// Changes over ± stroke of parallel travel.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeChanges {
    /// Largest toe change, rad.
    pub max_toe_change: f64,
    /// Largest (signed) change of the first two wheels' track, m.
    pub track_change: Option<f64>,
    /// Largest (signed) change of the mean contact x, m.
    pub contact_x_change: f64,
}

/// Full lock (left turn).
#[derive(Debug, Clone, PartialEq)]
pub struct Lock {
    /// Steering input at the last pose solved (rad, or m for a rack).
    pub input: f64,
    /// Whether the input is a rack's travel.
    pub rack: bool,
    /// The Ackermann figures there.
    pub ackermann: Ackermann,
}

/// The design-position analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Driven coordinates.
    pub roles: Vec<Role>,
    /// Numeric mobility.
    pub mobility: usize,
    /// Passive freedoms removed by the reduction.
    pub reduced: Vec<Reduced>,
    /// Closure residual of the design pose.
    pub design_residual: f64,
    /// Per wheel.
    pub wheels: Vec<WheelDesign>,
    /// Rates per wheel.
    pub rates: Vec<Rates>,
    /// Front-view instant centres.
    pub instant_centres: Vec<InstantCentre>,
    /// Side views.
    pub side_view: Vec<SideView>,
    /// Geometric roll centre height, m (two wheels with a finite centre).
    pub roll_centre_height: Option<f64>,
    /// Roll centres and their migration (two-wheel mechanisms).
    pub roll_centres: Option<RollCentres>,
    /// Velocity ratios of springs and dampers.
    pub velocity_ratios: Vec<VelocityRatio>,
    /// Changes over the stroke (mechanisms with a stroke).
    pub stroke_changes: Option<StrokeChanges>,
    /// Full lock (two steered wheels).
    pub lock: Option<Lock>,
    /// Whether the steering is a rack.
    pub rack: bool,
}

/// The design pose of a rig with its input.
struct At<'a> {
    rig: &'a Rig,
    input: PoseInput,
    pose: Pose,
}

impl At<'_> {
    fn geo(&self, p: &Pose, w: WheelId) -> WheelGeometry {
        metrics::wheel_geometry(&self.rig.linkage, p, w)
    }
    fn wheels(&self) -> Vec<(String, WheelId)> {
        let l = &self.rig.linkage;
        l.wheels
            .iter()
            .enumerate()
            .map(|(i, w)| (w.name.clone(), WheelId(i)))
            .collect()
    }
    fn label(&self, what: &str) -> String {
        format!("{} {what}", self.rig.name())
    }
}

/// Analyses the design position of a rig.
///
/// ```
/// use trike_kinematics::analysis::{Rig, design, examples};
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// let d = design::analyse(&rig, &design::Context::default())?;
/// assert!(d.design_residual < 1e-10);
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn analyse(rig: &Rig, ctx: &Context) -> Result<Design, AnalysisError> {
    let l = &rig.linkage;
    let input = rig.input(0.0, &all_travel(0.0));
    let solved = rig.solve(
        &input,
        &Pose::design(l),
        &format!("{} design position", rig.name()),
    )?;
    let at = At {
        rig,
        input,
        pose: solved.pose,
    };
    let wheels = at
        .wheels()
        .iter()
        .map(|(n, w)| WheelDesign {
            name: n.clone(),
            geometry: at.geo(&at.pose, *w),
        })
        .collect();
    let (instant_centres, ic_points) = instant_centres(&at);
    let roll_centre_height = match ic_points.as_slice() {
        [(ca, ia), (cb, ib)] => match metrics::roll_centre(ca, ia, cb, ib) {
            FrontViewPoint::Finite(p) => Some(p.y),
            FrontViewPoint::AtInfinity(_) => None,
        },
        _ => None,
    };
    Ok(Design {
        roles: rig.roles.clone(),
        mobility: rig.mobility,
        reduced: l.reduced.clone(),
        design_residual: solved.max_residual,
        wheels,
        rates: rates(&at),
        instant_centres,
        side_view: side_view(&at),
        roll_centre_height,
        roll_centres: roll_centre_migration(&at),
        velocity_ratios: velocity_ratios(&at),
        stroke_changes: rig.mechanism.stroke_m.and_then(|s| stroke_changes(&at, s)),
        lock: lock(&at, ctx.rear_contact),
        rack: rig.rack(),
    })
}

/// Rates by implicit differentiation along single-wheel travel and steer.
fn rates(at: &At<'_>) -> Vec<Rates> {
    let (rig, l) = (at.rig, &at.rig.linkage);
    let roll = roll_coefficients(at);
    let steer_k = rig.driver_of(&Role::Steer);
    let mut out = Vec::new();
    for (n, w) in &at.wheels() {
        let k = rig.driver_of(&Role::Travel(n.clone()));
        let along = |k: Option<usize>, f: &dyn Fn(&Pose) -> f64| {
            k.and_then(|k| {
                let mut wts = vec![0.0; rig.roles.len()];
                wts[k] = 1.0;
                tangent(l, &at.input, &at.pose, &wts).map(|dq| derivative_along(&at.pose, &dq, f))
            })
        };
        let steer = |p: &Pose| at.geo(p, *w).steer_rad;
        let camber = |p: &Pose| at.geo(p, *w).camber_rad;
        let toe = |p: &Pose| at.geo(p, *w).toe_rad;
        out.push(Rates {
            wheel: n.clone(),
            bump_steer: along(k, &steer),
            bump_toe: along(k, &toe),
            camber_gain: along(k, &camber),
            steer_ratio: along(steer_k, &steer),
            roll_steer: roll.get(w.0).and_then(|r| r.0),
            roll_camber: roll.get(w.0).and_then(|r| r.1),
        });
    }
    out
}

/// Roll steer and roll camber of each wheel of a two-wheel mechanism (both
/// travels driven): [`metrics::roll_rates`] at ± 0.5° of roll, deg per deg.
/// Empty otherwise.
fn roll_coefficients(at: &At<'_>) -> Vec<(Option<f64>, Option<f64>)> {
    let Some([k0, k1]) = two_travels(at.rig) else {
        return Vec::new();
    };
    let params = SolverParams {
        tolerance: 1e-13,
        ..Default::default()
    };
    match metrics::roll_rates(
        &at.rig.linkage,
        &at.input,
        &at.pose,
        [WheelId(0), WheelId(1)],
        [k0, k1],
        0.5f64.to_radians(),
        &params,
    ) {
        Some(r) => r.iter().map(|(a, b)| (Some(*a), Some(*b))).collect(),
        None => vec![(None, None); 2],
    }
}

/// The drivers of both wheels' travels of a two-wheel rig.
fn two_travels(rig: &Rig) -> Option<[usize; 2]> {
    let l = &rig.linkage;
    if l.wheels.len() != 2 {
        return None;
    }
    let k0 = rig.driver_of(&Role::Travel(l.wheels[0].name.clone()))?;
    let k1 = rig.driver_of(&Role::Travel(l.wheels[1].name.clone()))?;
    Some([k0, k1])
}

type IcPoints = Vec<(nalgebra::Point3<f64>, FrontViewPoint)>;

/// Front-view instant centres with tie-rod alignment, and (contact, centre)
/// pairs for the roll centre.
fn instant_centres(at: &At<'_>) -> (Vec<InstantCentre>, IcPoints) {
    let l = &at.rig.linkage;
    let (mut ics, mut points) = (Vec::new(), Vec::new());
    for (n, w) in &at.wheels() {
        let body = l.wheels[w.0].body;
        let Some((ic, _)) = metrics::carrier_instant_centre(l, &at.pose, body) else {
            continue;
        };
        let tie = l
            .distances
            .iter()
            .find(|d| d.bodies.contains(&body))
            .map(|d| {
                let pa = at.pose.body(d.bodies[0]).point(&d.points[0]);
                let pb = at.pose.body(d.bodies[1]).point(&d.points[1]);
                metrics::tie_rod_alignment(&ic, Vector2::new(pa.y, pa.z), Vector2::new(pb.y, pb.z))
            });
        ics.push(InstantCentre {
            wheel: n.clone(),
            centre: ic,
            tie_rod: tie,
        });
        points.push((at.geo(&at.pose, *w).contact_m, ic));
    }
    (ics, points)
}

/// Side-view instant centres, swing-arm lengths and anti angles.
fn side_view(at: &At<'_>) -> Vec<SideView> {
    let l = &at.rig.linkage;
    // Towards the vehicle's middle: rearwards from a front wheel.
    let inward = if at.rig.mechanism.axle == Axle::Front {
        -1.0
    } else {
        1.0
    };
    at.wheels()
        .iter()
        .filter_map(|(n, w)| {
            let body = l.wheels[w.0].body;
            let sv = metrics::side_view_instant_centre(l, &at.pose, body)?;
            let c = at.geo(&at.pose, *w).contact_m;
            let (centre, length, angle) = match sv {
                FrontViewPoint::Finite(p) => (
                    Some([p.x, p.y]),
                    Some((p.x - c.x).abs()),
                    (p.y - c.z).atan2((p.x - c.x) * inward),
                ),
                FrontViewPoint::AtInfinity(d) => {
                    let d = if d.x * inward < 0.0 { -d } else { d };
                    (None, None, d.y.atan2(d.x * inward))
                }
            };
            let fv =
                metrics::carrier_instant_centre(l, &at.pose, body).and_then(|(ic, _)| match ic {
                    FrontViewPoint::Finite(p) => Some((p.x - c.y).abs()),
                    FrontViewPoint::AtInfinity(_) => None,
                });
            // Rounding noise (−1e−17 rad) is taken as 0.
            let angle = if angle.abs() < 1e-12 { 0.0 } else { angle };
            Some(SideView {
                wheel: n.clone(),
                centre,
                swing_arm_length: length,
                front_view_swing_arm_length: fv,
                anti_angle: angle,
            })
        })
        .collect()
}

/// Velocity ratios along parallel travel of every wheel.
fn velocity_ratios(at: &At<'_>) -> Vec<VelocityRatio> {
    let (rig, l) = (at.rig, &at.rig.linkage);
    let travel_w = rig.travel_weights();
    let mut out = Vec::new();
    if rig.all_wheels_driven()
        && travel_w.iter().any(|w| *w > 0.0)
        && let Some(dq) = tangent(l, &at.input, &at.pose, &travel_w)
    {
        for e in &rig.mechanism.elements {
            if let Some([a, b]) = rig.element_markers(&e.name) {
                let len = |p: &Pose| metrics::point_distance(p, (a.0, &a.1), (b.0, &b.1));
                let dl = derivative_along(&at.pose, &dq, &len);
                if dl.abs() > 1e-12 {
                    out.push(VelocityRatio {
                        element: e.name.clone(),
                        spring: e.spring,
                        ratio: -1.0 / dl,
                    });
                }
            }
        }
    }
    out
}

/// Over ± stroke of parallel travel (12 poses each way): the largest toe
/// change, and the track (first two wheels' contacts) and mean contact x
/// changes. None when a pose fails.
fn stroke_changes(at: &At<'_>, stroke: f64) -> Option<StrokeChanges> {
    let wheels = at.wheels();
    let n = 12;
    let toe0: Vec<f64> = wheels
        .iter()
        .map(|(_, w)| at.geo(&at.pose, *w).toe_rad)
        .collect();
    let track = |p: &Pose| match wheels.as_slice() {
        [(_, a), (_, b), ..] => Some((at.geo(p, *a).contact_m.y - at.geo(p, *b).contact_m.y).abs()),
        _ => None,
    };
    let mean_x = |p: &Pose| {
        wheels
            .iter()
            .map(|(_, w)| at.geo(p, *w).contact_m.x)
            .sum::<f64>()
            / wheels.len().max(1) as f64
    };
    let (t0, x0) = (track(&at.pose), mean_x(&at.pose));
    let (mut worst, mut dt, mut dx): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for dir in [1.0, -1.0] {
        let mut warm = at.pose.clone();
        for i in 1..=n {
            let x = dir * stroke * i as f64 / n as f64;
            let inp = at.rig.input(0.0, &all_travel(x));
            let label = at.label(&format!("travel {:.1} mm", x * 1e3));
            let sol = at.rig.solve(&inp, &warm, &label).ok()?;
            for ((_, w), t0) in wheels.iter().zip(&toe0) {
                worst = worst.max((at.geo(&sol.pose, *w).toe_rad - t0).abs());
            }
            if let (Some(t), Some(t0)) = (track(&sol.pose), t0) {
                dt = if (t - t0).abs() > dt.abs() {
                    t - t0
                } else {
                    dt
                };
            }
            let mx = mean_x(&sol.pose) - x0;
            dx = if mx.abs() > dx.abs() { mx } else { dx };
            warm = sol.pose;
        }
    }
    Some(StrokeChanges {
        max_toe_change: worst,
        track_change: t0.map(|_| dt),
        contact_x_change: dx,
    })
}

/// Full lock to the left, reached in 20 steps; the Ackermann figures at the
/// last pose that solved.
fn lock(at: &At<'_>, rear_contact: Vector2<f64>) -> Option<Lock> {
    let rig = at.rig;
    let wheels = at.wheels();
    let ([(_, a), (_, b)], Some(steering)) = (wheels.as_slice(), &rig.mechanism.steering) else {
        return None;
    };
    if !rig.steers() {
        return None;
    }
    let rack = rig.rack();
    let n = 20;
    let mut warm = at.pose.clone();
    let mut last = None;
    for i in 1..=n {
        let ang = steering.lock * i as f64 / n as f64;
        let inp = rig.input(ang, &all_travel(0.0));
        match rig.solve(&inp, &warm, &at.label(&steer_label(rack, ang, 1))) {
            Ok(sol) => {
                warm = sol.pose.clone();
                last = Some((ang, sol));
            }
            Err(_) => break,
        }
    }
    let (ang, sol) = last?;
    let (ga, gb) = (at.geo(&sol.pose, *a), at.geo(&sol.pose, *b));
    let (left, right) = if ga.center_m.y > gb.center_m.y {
        (ga, gb)
    } else {
        (gb, ga)
    };
    metrics::ackermann(&left, &right, rear_contact).map(|ackermann| Lock {
        input: ang,
        rack,
        ackermann,
    })
}

/// Roll centres of a two-wheel mechanism whose two travels are driven: at
/// the design position, over ± stroke of parallel travel (12 poses each
/// way) and over ± 5° of body roll (1° steps, both wheels on the road).
fn roll_centre_migration(at: &At<'_>) -> Option<RollCentres> {
    let free = two_travels(at.rig)?;
    let l = &at.rig.linkage;
    let rc_at = |inp: &PoseInput, p: &Pose| {
        metrics::roll_centres(l, inp, p, [WheelId(0), WheelId(1)], free)
    };
    let d = rc_at(&at.input, &at.pose);
    let mut row = RollCentres {
        geometric: RollCentre {
            design: finite(d.geometric).map(|p| [clean(p.x), clean(p.y)]),
            ..Default::default()
        },
        kinematic: RollCentre {
            design: d.kinematic.map(|p| [clean(p.x), clean(p.y)]),
            ..Default::default()
        },
    };
    let mut seeds = vec![d];
    seeds.extend(travel_roll_centres(at, &rc_at));
    for rc in &seeds {
        widen(
            &mut row.geometric.height_over_travel,
            finite(rc.geometric).map(|p| p.y),
        );
        widen(
            &mut row.kinematic.height_over_travel,
            rc.kinematic.map(|p| p.y),
        );
    }
    roll_over_body_roll(at, &rc_at, &mut row);
    Some(row)
}

type RcAt<'a> = dyn Fn(&PoseInput, &Pose) -> metrics::RollCentres + 'a;

/// Roll centres over ± stroke of parallel travel.
fn travel_roll_centres(at: &At<'_>, rc_at: &RcAt<'_>) -> Vec<metrics::RollCentres> {
    let (rig, l) = (at.rig, &at.rig.linkage);
    let params = SolverParams::default();
    let stroke = rig.stroke();
    let mut out = Vec::new();
    for dir in [1.0, -1.0] {
        let inputs: Vec<PoseInput> = (1..=12)
            .map(|i| rig.input(0.0, &all_travel(dir * stroke * i as f64 / 12.0)))
            .collect();
        let res = crate::solve::sweep_from(l, &inputs, &at.pose, &params, &|i| {
            at.label(&format!(
                "travel {:.1} mm",
                dir * stroke * (i + 1) as f64 / 12.0 * 1e3
            ))
        });
        for (inp, r) in inputs.iter().zip(res) {
            if let Ok(sol) = r {
                out.push(rc_at(inp, &sol.pose));
            }
        }
    }
    out
}

/// Body roll: the road rolled by φ about x through the origin, as seen from
/// the body; heights above that road.
fn roll_over_body_roll(at: &At<'_>, rc_at: &RcAt<'_>, row: &mut RollCentres) {
    let (rig, l) = (at.rig, &at.rig.linkage);
    let params = SolverParams::default();
    for dir in [1.0, -1.0] {
        let phis: Vec<f64> = (0..=5).map(|i| dir * (i as f64).to_radians()).collect();
        let inputs: Vec<PoseInput> = phis.iter().map(|p| road_input(rig, *p)).collect();
        let res = crate::solve::sweep_from(l, &inputs, &at.pose, &params, &|i| {
            at.label(&format!("roll {:.0}°", dir * i as f64))
        });
        for ((inp, phi), r) in inputs.iter().zip(&phis).zip(res) {
            let Ok(sol) = r else { continue };
            let height = |p: Vector2<f64>| p.x * phi.sin() + p.y * phi.cos();
            let rc = rc_at(inp, &sol.pose);
            let g = finite(rc.geometric);
            widen(&mut row.geometric.height_over_roll, g.map(height));
            widen(&mut row.geometric.y_over_roll, g.map(|p| p.x));
            widen(
                &mut row.kinematic.height_over_roll,
                rc.kinematic.map(height),
            );
            widen(&mut row.kinematic.y_over_roll, rc.kinematic.map(|p| p.x));
        }
    }
}

/// The design drivers with every driven wheel on the road rolled by `phi`
/// about x through the origin (as seen from the body).
pub(crate) fn road_input(rig: &Rig, phi: f64) -> PoseInput {
    let mut inp = rig.input(0.0, &|_| f64::NAN);
    let normal = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.0, phi.sin(), phi.cos()));
    for (r, d) in rig.roles.iter().zip(inp.drivers.iter_mut()) {
        if let Role::Travel(w) = r
            && let Some(wid) = rig.linkage.wheel(w)
        {
            *d = Driver::WheelOnPlane {
                wheel: wid,
                normal,
                offset_m: 0.0,
            };
        }
    }
    inp
}

fn finite(g: Option<FrontViewPoint>) -> Option<Vector2<f64>> {
    match g {
        Some(FrontViewPoint::Finite(p)) => Some(p),
        _ => None,
    }
}

/// Rounding noise (−1e−15 m) is taken as 0, not "−0.0".
fn clean(v: f64) -> f64 {
    if v.abs() < 1e-12 { 0.0 } else { v }
}

fn widen(r: &mut Option<[f64; 2]>, v: Option<f64>) {
    if let Some(v) = v {
        let v = clean(v);
        *r = Some(r.map_or([v, v], |r| [r[0].min(v), r[1].max(v)]));
    }
}
