//! `trike kinematics`: lowers each section of a vehicle into a
//! `trike_kinematics` linkage, picks its driven coordinates, solves the design
//! position and the sweeps, and reports the geometry.
//!
//! Driven coordinates are chosen from the file, in this order, each kept only
//! if it is independent of those before (it raises the rank of the driven
//! Jacobian): the steering joint's angle, each wheel centre's height (wheel
//! travel), then the angle of every joint that has a motion limit (the
//! research vehicle's co-link, held at its design angle). The count must
//! equal the numeric mobility of the reduced linkage.

use crate::spec::{BODY, Section, Vehicle};
use serde::Serialize;
use trike_kinematics::linkage::{
    JointKind, JointSpec, Linkage, LinkageSpec, MarkerSpec, Reduced, WheelId, WheelSpec,
};
use trike_kinematics::metrics::{self, FrontViewPoint};
use trike_kinematics::solve::{
    Driver, Metric, Pose, PoseInput, SolvedPose, SolverParams, derivative_along, driven_rank,
    numeric_mobility, solve_pose, tangent,
};

/// The role of a driven coordinate.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Handlebar angle, rad.
    Steer,
    /// Wheel centre height above its design height, m.
    Travel(String),
    /// Joint held at an angle, rad.
    Hold(String),
}

/// A section ready to solve.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The linkage.
    pub linkage: Linkage,
    /// Driver roles, in driver order.
    pub roles: Vec<Role>,
    /// Drivers at their design values, in role order.
    pub base: Vec<Driver>,
    /// Numeric mobility of the reduced linkage at the design position.
    pub mobility: usize,
}

fn kind(k: trike_topology::JointKind) -> JointKind {
    match k {
        trike_topology::JointKind::Revolute => JointKind::Revolute,
        trike_topology::JointKind::Prismatic => JointKind::Prismatic,
        trike_topology::JointKind::Spherical => JointKind::Spherical,
        trike_topology::JointKind::Cylindrical => JointKind::Cylindrical,
        trike_topology::JointKind::Universal => JointKind::Universal,
    }
}

/// The linkage description of a section: its links and joints, its wheels,
/// and a marker at every spring and damper mount (`<element>.from` / `.to`).
pub fn linkage_spec(s: &Section) -> LinkageSpec {
    let mut markers = Vec::new();
    let mounts = s
        .springs
        .iter()
        .map(|x| (&x.name, &x.from, &x.to))
        .chain(s.dampers.iter().map(|x| (&x.name, &x.from, &x.to)));
    for (name, from, to) in mounts {
        for (end, m) in [("from", from), ("to", to)] {
            markers.push(MarkerSpec {
                name: format!("{name}.{end}"),
                body: m.link.clone(),
                at: m.position_m,
            });
        }
    }
    LinkageSpec {
        ground: BODY.to_string(),
        bodies: s.links.iter().map(|l| l.name.clone()).collect(),
        joints: s
            .joints
            .iter()
            .map(|j| JointSpec {
                name: j.name.clone(),
                kind: kind(j.kind),
                bodies: j.links.clone(),
                at: j.location_m,
                axis: j.axis,
                axis2: j.axis2,
            })
            .collect(),
        wheels: s
            .wheels
            .iter()
            .map(|w| WheelSpec {
                name: w.name.clone(),
                body: w.link.clone(),
                center: w.center_m,
                spin_axis: w.spin_axis,
                radius_m: w.radius_m,
                crown_radius_m: w.crown_radius_m,
            })
            .collect(),
        markers,
    }
}

/// Steering lock in the units of the steering driver: rad for a handlebar,
/// m of travel for a rack.
pub fn steer_lock(s: &crate::spec::Steering) -> f64 {
    s.rack_lock_m.unwrap_or(s.lock_rad)
}

/// Builds the linkage of a section and chooses its drivers.
pub fn setup(s: &Section) -> Result<Setup, String> {
    let linkage = Linkage::new(&linkage_spec(s)).map_err(|e| format!("[{}]: {e}", s.id.key()))?;
    let design = Pose::design(&linkage);
    let mobility =
        numeric_mobility(&linkage, &design).map_err(|e| format!("[{}]: {e}", s.id.key()))?;
    let mut candidates: Vec<(Role, Driver)> = Vec::new();
    if let Some(st) = &s.steering
        && let Some(j) = linkage.joint(&st.joint)
    {
        candidates.push((Role::Steer, Driver::design_of(&linkage, j)));
    }
    for (i, w) in linkage.wheels.iter().enumerate() {
        if w.body.0 != 0 {
            candidates.push((
                Role::Travel(w.name.clone()),
                Driver::PointHeight {
                    body: w.body,
                    point: w.center,
                    z_m: w.center.z,
                },
            ));
        }
        let _ = i;
    }
    for lim in &s.limits {
        if let Some(j) = linkage.joint(&lim.joint)
            && linkage.joints[j.0].kind == JointKind::Revolute
        {
            candidates.push((
                Role::Hold(lim.joint.clone()),
                Driver::JointAngle {
                    joint: j,
                    angle_rad: 0.0,
                },
            ));
        }
    }
    let mut roles = Vec::new();
    let mut drivers: Vec<Driver> = Vec::new();
    let rank = |d: &[Driver]| {
        driven_rank(&linkage, d, &design).map_err(|e| format!("[{}]: {e}", s.id.key()))
    };
    let base_rank = rank(&[])?;
    for (role, d) in candidates {
        let mut trial = drivers.clone();
        trial.push(d.clone());
        if rank(&trial)? > base_rank + drivers.len() {
            drivers.push(d);
            roles.push(role);
        }
    }
    if drivers.len() != mobility {
        return Err(format!(
            "[{}]: the linkage has {} DoF at the design position but {} driven coordinates were found (steering, wheel travel, limited joints; see the mobility rule in docs/schema.md)",
            s.id.key(),
            mobility,
            drivers.len()
        ));
    }
    Ok(Setup {
        linkage,
        roles,
        base: drivers,
        mobility,
    })
}

/// Where in the file a mobility problem lies.
#[derive(Debug, Clone, PartialEq)]
pub enum MobilityAt {
    /// The section's `[steering]` table.
    Steering,
    /// A wheel, by its (mirrored) name.
    Wheel(String),
    /// A joint, by its (mirrored) name.
    Joint(String),
    /// A link, by its (mirrored) name.
    Link(String),
    /// The section as a whole.
    Section,
}

/// A mechanism whose numeric mobility differs from what its roles imply.
#[derive(Debug, Clone, PartialEq)]
pub struct MobilityProblem {
    /// Where.
    pub at: MobilityAt,
    /// What is missing or extra.
    pub message: String,
}

/// The mobility rule of `docs/schema.md`: the numeric mobility of a
/// section's reduced linkage at the design position must equal the freedoms
/// its roles imply — the steering (with `[steering]`), one travel per wheel
/// on a `wheel_carrier` or `swing_arm` link, and one per `[[limits]]` joint
/// that moves independently of those (a declared extra freedom such as the
/// research vehicle's co-link). Each freedom that is missing (implied but
/// locked) or extra (free but implied by no role) is one problem, named.
pub fn mobility_check(s: &Section) -> Vec<MobilityProblem> {
    let key = s.id.key();
    let whole = |message: String| {
        vec![MobilityProblem {
            at: MobilityAt::Section,
            message,
        }]
    };
    if s.links.is_empty() {
        return Vec::new();
    }
    let linkage = match Linkage::new(&linkage_spec(s)) {
        Ok(l) => l,
        Err(e) => return whole(format!("[{key}] mechanism: {e}")),
    };
    let design = Pose::design(&linkage);
    let mobility = match numeric_mobility(&linkage, &design) {
        Ok(m) => m,
        Err(e) => return whole(format!("[{key}] mechanism: {e}")),
    };
    let rank = |d: &[Driver]| driven_rank(&linkage, d, &design);
    let Ok(base) = rank(&[]) else {
        return whole(format!(
            "[{key}] mechanism: the closure Jacobian is not finite"
        ));
    };
    let mut drivers: Vec<Driver> = Vec::new();
    let mut out = Vec::new();
    let try_add = |d: Driver, drivers: &mut Vec<Driver>| -> bool {
        let mut trial = drivers.clone();
        trial.push(d);
        match rank(&trial) {
            Ok(r) if r > base + drivers.len() => {
                *drivers = trial;
                true
            }
            _ => false,
        }
    };
    let angle_or_slide = |j| Driver::design_of(&linkage, j);
    if let Some(st) = &s.steering
        && let Some(j) = linkage.joint(&st.joint)
        && !try_add(angle_or_slide(j), &mut drivers)
    {
        out.push(MobilityProblem {
            at: MobilityAt::Steering,
            message: format!(
                "[{key}] missing freedom: the steering joint `{}` cannot move (the mechanism locks it)",
                st.joint
            ),
        });
    }
    for w in &s.wheels {
        let suspended = s.link(&w.link).is_some_and(|l| {
            matches!(
                l.role,
                crate::spec::LinkRole::WheelCarrier | crate::spec::LinkRole::SwingArm
            )
        });
        let Some(wid) = linkage.wheel(&w.name) else {
            continue;
        };
        let body = linkage.wheels[wid.0].body;
        if !suspended || body.0 == 0 {
            continue;
        }
        let d = Driver::PointHeight {
            body,
            point: w.center_m,
            z_m: w.center_m.z,
        };
        if !try_add(d, &mut drivers) {
            out.push(MobilityProblem {
                at: MobilityAt::Wheel(w.name.clone()),
                message: format!(
                    "[{key}] missing freedom: wheel `{}` has no travel of its own (its carrier `{}` is locked or moves only with the steering or another wheel)",
                    w.name, w.link
                ),
            });
        }
    }
    for lim in &s.limits {
        if let Some(j) = linkage.joint(&lim.joint)
            && matches!(
                linkage.joints[j.0].kind,
                JointKind::Revolute | JointKind::Prismatic
            )
        {
            let _ = try_add(angle_or_slide(j), &mut drivers);
        }
    }
    let intended = drivers.len();
    if mobility > intended {
        let extra = mobility - intended;
        let mut named = 0;
        // Name the extra freedoms by the joints that move in them: slides of
        // cylindrical and prismatic joints first (a pivot made cylindrical
        // frees its slide), then joint angles.
        let slides = linkage
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| matches!(j.kind, JointKind::Cylindrical | JointKind::Prismatic));
        let angles = linkage
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| matches!(j.kind, JointKind::Cylindrical | JointKind::Revolute));
        let candidates = slides
            .map(|(k, j)| (k, j, true))
            .chain(angles.map(|(k, j)| (k, j, false)));
        for (k, jt, slide) in candidates {
            if named == extra {
                break;
            }
            let joint = trike_kinematics::linkage::JointId(k);
            let (what, d) = if slide {
                (
                    "slides",
                    Driver::JointSlide {
                        joint,
                        travel_m: 0.0,
                    },
                )
            } else {
                (
                    "turns",
                    Driver::JointAngle {
                        joint,
                        angle_rad: 0.0,
                    },
                )
            };
            if try_add(d, &mut drivers) {
                named += 1;
                out.push(extra_problem(key, &jt.name, what, extra));
            }
        }
        if named < extra {
            // Freedoms no lower-pair joint carries (spherical joints only):
            // name the links whose own motion is free.
            for (b, name) in linkage.bodies.iter().enumerate().skip(1) {
                if named == extra {
                    break;
                }
                let body = trike_kinematics::linkage::BodyId(b);
                let mut moved = false;
                for axis in 0..3 {
                    let mut point = nalgebra::Point3::origin();
                    point[axis] = 1.0;
                    let d = Driver::PointHeight {
                        body,
                        point,
                        z_m: point.z,
                    };
                    if try_add(d, &mut drivers) {
                        moved = true;
                        named += 1;
                        if named == extra {
                            break;
                        }
                    }
                }
                if moved {
                    out.push(MobilityProblem {
                        at: MobilityAt::Link(name.clone()),
                        message: format!(
                            "[{key}] extra freedom: link `{name}` moves with the steering and every wheel held ({mobility} DoF where the roles imply {intended}: steering, one travel per suspended wheel, the [[limits]] joints)"
                        ),
                    });
                }
            }
        }
        if named < extra {
            out.push(MobilityProblem {
                at: MobilityAt::Section,
                message: format!(
                    "[{key}] {} more extra freedom(s) that no single joint or link carries: {mobility} DoF where the roles imply {intended} (steering, one travel per suspended wheel, the [[limits]] joints)",
                    extra - named
                ),
            });
        }
    }
    out
}

fn extra_problem(key: &str, joint: &str, what: &str, extra: usize) -> MobilityProblem {
    MobilityProblem {
        at: MobilityAt::Joint(joint.to_string()),
        message: format!(
            "[{key}] extra freedom: joint `{joint}` {what} with the steering and every wheel held ({extra} freedom(s) more than the roles imply: steering, one travel per suspended wheel, the [[limits]] joints); declare an intended one with a [[{key}.limits]] entry"
        ),
    }
}

impl Setup {
    /// Drivers with values: steer angle (rad), travel per wheel (m, by name),
    /// held joints at their design angle.
    pub fn input(&self, steer_rad: f64, travel: &dyn Fn(&str) -> f64) -> PoseInput {
        let drivers = self
            .roles
            .iter()
            .zip(&self.base)
            .map(|(r, d)| match (r, d) {
                (Role::Steer, Driver::JointAngle { joint, .. }) => Driver::JointAngle {
                    joint: *joint,
                    angle_rad: steer_rad,
                },
                // A rack: the steering input is its travel, m.
                (Role::Steer, Driver::JointSlide { joint, .. }) => Driver::JointSlide {
                    joint: *joint,
                    travel_m: steer_rad,
                },
                (Role::Travel(w), Driver::PointHeight { body, point, .. }) => Driver::PointHeight {
                    body: *body,
                    point: *point,
                    z_m: point.z + travel(w),
                },
                (_, d) => d.clone(),
            })
            .collect();
        PoseInput { drivers }
    }

    /// Solves one pose from a warm start.
    pub fn solve(&self, inp: &PoseInput, warm: &Pose, label: &str) -> Result<SolvedPose, String> {
        solve_pose(&self.linkage, inp, warm, &SolverParams::default(), label)
            .map_err(|e| e.to_string())
    }

    /// Whether the section has a steering driver.
    pub fn steers(&self) -> bool {
        self.roles.contains(&Role::Steer)
    }

    /// Whether the steering input is a rack (a prismatic joint's travel, m)
    /// rather than a handlebar angle (rad).
    pub fn rack(&self) -> bool {
        self.base
            .iter()
            .any(|d| matches!(d, Driver::JointSlide { .. }))
            && self.steers()
    }
}

/// The steering input in the unit of its joint, for messages: `rack
/// 30.0 mm` for a prismatic steering joint (value in m), `handlebar 1.7°`
/// for a revolute one (value in rad), with `decimals` decimals.
pub fn steer_label(rack: bool, value: f64, decimals: usize) -> String {
    if rack {
        format!("rack {:.*} mm", decimals, value * 1e3)
    } else {
        format!("handlebar {:.*}°", decimals, value.to_degrees())
    }
}

/// A steering input in report units: mm of rack travel or deg of handlebar.
pub fn steer_report_value(rack: bool, value: f64) -> f64 {
    if rack {
        value * 1e3
    } else {
        value.to_degrees()
    }
}

/// Geometry of one wheel, in report units (deg, mm).
#[derive(Debug, Clone, Serialize)]
pub struct WheelRow {
    /// Wheel.
    pub wheel: String,
    /// Steer, deg (left positive).
    pub steer_deg: f64,
    /// Toe-in, deg.
    pub toe_deg: f64,
    /// Camber, deg.
    pub camber_deg: f64,
    /// Caster, deg.
    pub caster_deg: f64,
    /// Kingpin inclination, deg.
    pub kpi_deg: f64,
    /// Ground trail, mm.
    pub ground_trail_mm: f64,
    /// Mechanical (normal) trail, mm.
    pub mechanical_trail_mm: f64,
    /// Scrub radius, mm.
    pub scrub_radius_mm: f64,
    /// Kingpin offset at the wheel centre, mm.
    pub kingpin_offset_mm: f64,
    /// Hub trail (steering axis ahead of the wheel centre at its height), mm.
    pub hub_trail_mm: f64,
    /// Wheel centre, mm.
    pub center_mm: [f64; 3],
    /// Contact point, mm.
    pub contact_mm: [f64; 3],
}

fn wheel_row(name: &str, g: &metrics::WheelGeometry) -> WheelRow {
    WheelRow {
        wheel: name.to_string(),
        steer_deg: g.steer_rad.to_degrees(),
        toe_deg: g.toe_rad.to_degrees(),
        camber_deg: g.camber_rad.to_degrees(),
        caster_deg: g.caster_rad.to_degrees(),
        kpi_deg: g.kpi_rad.to_degrees(),
        ground_trail_mm: g.ground_trail_m * 1e3,
        mechanical_trail_mm: g.mechanical_trail_m * 1e3,
        scrub_radius_mm: g.scrub_radius_m * 1e3,
        kingpin_offset_mm: g.kingpin_offset_m * 1e3,
        hub_trail_mm: g.hub_trail_m * 1e3,
        center_mm: [g.center_m.x * 1e3, g.center_m.y * 1e3, g.center_m.z * 1e3],
        contact_mm: [
            g.contact_m.x * 1e3,
            g.contact_m.y * 1e3,
            g.contact_m.z * 1e3,
        ],
    }
}

/// Rates of one wheel at the design position.
#[derive(Debug, Clone, Serialize)]
pub struct RateRow {
    /// Wheel.
    pub wheel: String,
    /// Bump steer, deg per m of the wheel's own travel (None when the
    /// wheel's travel is not a driven coordinate).
    pub bump_steer_deg_per_m: Option<f64>,
    /// Bump steer as toe change, deg per m of the wheel's own travel
    /// (toe-in positive on both sides, as LSA and Adams/Car report it).
    pub bump_toe_deg_per_m: Option<f64>,
    /// The same, deg per mm.
    pub bump_toe_deg_per_mm: Option<f64>,
    /// Camber gain, deg per m of the wheel's own travel.
    pub camber_gain_deg_per_m: Option<f64>,
    /// Steer ratio: wheel steer per handlebar angle (None without steering).
    pub steer_ratio: Option<f64>,
    /// Roll steer: wheel steer (relative to the body) per degree of body
    /// roll with both wheels on the road, deg/deg (two-wheel sections).
    pub roll_steer_deg_per_deg: Option<f64>,
    /// Roll camber: camber relative to the road per degree of body roll,
    /// deg/deg (two-wheel sections).
    pub roll_camber_deg_per_deg: Option<f64>,
}

/// Front-view instant centre and tie-rod alignment of a wheel carrier.
#[derive(Debug, Clone, Serialize)]
pub struct InstantCentreRow {
    /// Wheel.
    pub wheel: String,
    /// The instant centre (y, z) in mm, or None when at infinity.
    pub ic_mm: Option<[f64; 2]>,
    /// Direction (y, z) of the parallel arms when at infinity.
    pub at_infinity_direction: Option<[f64; 2]>,
    /// Tie rod: distance of its line from the centre (mm), or angle to the
    /// arms (deg) when the centre is at infinity.
    pub tie_rod_misalignment: Option<f64>,
    /// Unit of `tie_rod_misalignment`.
    pub misalignment_unit: &'static str,
}

/// Side-view geometry of one wheel (docs/conventions.md).
#[derive(Debug, Clone, Serialize)]
pub struct SideViewRow {
    /// Wheel.
    pub wheel: String,
    /// Side-view instant centre (x, z) mm, in the plane through the wheel
    /// centre; None when at infinity (arms parallel in side view).
    pub ic_mm: Option<[f64; 2]>,
    /// Side-view swing-arm length: longitudinal distance from the contact
    /// to the instant centre, mm (None at infinity).
    pub swing_arm_length_mm: Option<f64>,
    /// Front-view swing-arm length: lateral distance from the contact to the
    /// front-view instant centre, mm (None without one or at infinity).
    pub front_view_swing_arm_length_mm: Option<f64>,
    /// Anti angle: the slope of the line from the contact to the side-view
    /// instant centre, deg, positive when it rises towards the vehicle's
    /// middle (behind a front wheel, ahead of a rear one); with the centre
    /// at infinity the arms' side-view slope, same sign.
    pub anti_angle_deg: f64,
    /// Anti-dive (front) or anti-lift (rear) under braking with outboard
    /// brakes, all the braking on this axle: 100 tan(anti angle) L / h, %
    /// (L wheelbase, h centre-of-mass height of the parts and wheels); None
    /// without a wheelbase (a corner rig).
    pub anti_percent: Option<f64>,
}

/// Velocity ratio of a spring or damper.
#[derive(Debug, Clone, Serialize)]
pub struct RatioRow {
    /// Element.
    pub element: String,
    /// Wheel velocity over compression velocity when every wheel of the
    /// section moves together (parallel travel), at the design position.
    pub velocity_ratio: f64,
    /// Installation (motion) ratio: compression per unit of wheel travel,
    /// 1 / velocity ratio.
    pub motion_ratio: f64,
    /// Wheel rate of a spring with a rate in the file: rate / VR², N/mm
    /// (each wheel of the section moving together; dampers: None).
    pub wheel_rate_n_per_mm: Option<f64>,
    /// Design value typed in the file, if any.
    pub file_value: Option<f64>,
}

/// Steering at full lock.
#[derive(Debug, Clone, Serialize)]
pub struct LockRow {
    /// Handlebar angle, deg (handlebar steering; absent for a rack).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handlebar_deg: Option<f64>,
    /// Rack travel, mm (rack steering; absent for a handlebar).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rack_mm: Option<f64>,
    /// Inner wheel steer, deg.
    pub inner_deg: f64,
    /// Outer wheel steer, deg.
    pub outer_deg: f64,
    /// Ideal (Ackermann) outer steer, deg.
    pub ideal_outer_deg: f64,
    /// Ackermann error (outer − ideal), deg.
    pub error_deg: f64,
    /// Ackermann percentage, simple definition.
    pub percent_simple: f64,
    /// Ackermann percentage, exact definition.
    pub percent_exact: f64,
    /// Turning radius of the outer front contact point, mm (the same figure
    /// as `outer_front_radius_mm`; the name study files read).
    pub turning_radius_mm: f64,
    /// Turning radius of the outer front contact point about the turn
    /// centre, mm.
    pub outer_front_radius_mm: f64,
    /// Turning radius of the rear contact (the rear-centre radius the
    /// paper's requirement reads), mm.
    pub rear_centre_radius_mm: f64,
    /// Kerb-to-kerb turning circle (diameter), mm.
    pub kerb_to_kerb_diameter_mm: f64,
}

/// One roll centre of a two-wheel section and its migration.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RollCentre {
    /// At the design position, (y, z) mm; None at infinity or undefined.
    pub design_mm: Option<[f64; 2]>,
    /// Range (min, max) of its height over ± stroke of parallel travel, mm.
    pub height_over_travel_mm: Option<[f64; 2]>,
    /// Range of its height above the road over ± 5° of body roll (both
    /// wheels on the road, as in the tilt sweep), mm.
    pub height_over_roll_mm: Option<[f64; 2]>,
    /// Range of its lateral position (body y) over that roll, mm.
    pub y_over_roll_mm: Option<[f64; 2]>,
}

/// Geometric and kinematic roll centres of a two-wheel section
/// (docs/models.md).
#[derive(Debug, Clone, Serialize)]
pub struct RollCentreRow {
    /// Geometric: where the lines from each contact through its carrier's
    /// front-view instant centre cross.
    pub geometric: RollCentre,
    /// Kinematic: the point the body rolls about for a small roll with both
    /// contacts on the road and not sliding sideways, from the linkage's
    /// velocities.
    pub kinematic: RollCentre,
}

/// Kinematics of one section.
#[derive(Debug, Clone, Serialize)]
pub struct SectionKinematics {
    /// Section.
    pub section: String,
    /// Driven coordinates.
    pub drivers: Vec<Role>,
    /// Numeric DoF of the reduced linkage (Jacobian rank).
    pub numeric_dof: usize,
    /// Passive DoF removed by the reduction (S–S links, S–P–S dyads).
    pub reduced_passive: Vec<String>,
    /// Grübler–Kutzbach DoF of the same links and joints.
    pub grubler_dof: i64,
    /// Grübler passive DoF.
    pub grubler_passive: i64,
    /// Whether numeric + reduced passive equals Grübler.
    pub mobility_agrees: bool,
    /// Design-position closure residual.
    pub design_residual: f64,
    /// Design-position geometry.
    pub wheels: Vec<WheelRow>,
    /// Rates.
    pub rates: Vec<RateRow>,
    /// Instant centres.
    pub instant_centres: Vec<InstantCentreRow>,
    /// Side-view instant centres, swing-arm lengths, anti geometry.
    pub side_view: Vec<SideViewRow>,
    /// Geometric roll centre height, mm (two-wheel sections with a finite
    /// geometric roll centre): kept under its former name.
    pub roll_centre_height_mm: Option<f64>,
    /// Geometric and kinematic roll centres and their migration (two-wheel
    /// sections whose wheels both have a front-view instant centre).
    pub roll_centres: Option<RollCentreRow>,
    /// Velocity ratios of springs and dampers.
    pub ratios: Vec<RatioRow>,
    /// Largest toe change over ± stroke of parallel travel, deg.
    pub max_toe_change_deg: Option<f64>,
    /// Largest change of the track between the section's two wheels over ±
    /// stroke, mm (signed: the extreme value).
    pub track_change_mm: Option<f64>,
    /// Largest change of the section's mean contact x over ± stroke (the
    /// wheelbase changes by this against a fixed other axle), mm.
    pub contact_x_change_mm: Option<f64>,
    /// Full lock (left turn).
    pub lock: Option<LockRow>,
    /// Whether the steering input is a rack (mm) rather than a handlebar (deg).
    pub rack_steering: bool,
}

/// Kinematics of the whole vehicle.
#[derive(Debug, Clone, Serialize)]
pub struct KinematicsReport {
    /// Vehicle.
    pub vehicle: String,
    /// Sections.
    pub sections: Vec<SectionKinematics>,
}

fn all_travel(w: f64) -> impl Fn(&str) -> f64 {
    move |_| w
}

/// Analyses every section with a mechanism.
pub fn analyse(v: &Vehicle) -> Result<KinematicsReport, String> {
    let rear_contact = v
        .rear
        .wheels
        .first()
        .map(|w| {
            let c = w.design_contact_m();
            nalgebra::Vector2::new(c.x, c.y)
        })
        .unwrap_or_else(nalgebra::Vector2::zeros);
    let front_x: Vec<f64> = v
        .front
        .wheels
        .iter()
        .map(|w| w.design_contact_m().x)
        .collect();
    let mass: f64 = v.parts.iter().map(|p| p.mass_kg).sum::<f64>()
        + v.sections()
            .into_iter()
            .flat_map(|s| s.wheels.iter())
            .map(|w| w.mass_kg)
            .sum::<f64>();
    let moment: f64 = v.parts.iter().map(|p| p.mass_kg * p.com_m.z).sum::<f64>()
        + v.sections()
            .into_iter()
            .flat_map(|s| s.wheels.iter())
            .map(|w| w.mass_kg * w.center_m.z)
            .sum::<f64>();
    let wheelbase = (!front_x.is_empty() && !v.rear.wheels.is_empty())
        .then(|| front_x.iter().sum::<f64>() / front_x.len() as f64 - rear_contact.x);
    let ctx = VehicleContext {
        rear_contact,
        wheelbase_and_cg_height_m: match wheelbase {
            Some(wb) if wb > 0.0 && mass > 0.0 && moment > 0.0 => Some((wb, moment / mass)),
            _ => None,
        },
    };
    let mut sections = Vec::new();
    for s in v.sections() {
        if s.links.is_empty() {
            continue;
        }
        sections.push(analyse_section(s, &ctx)?);
    }
    Ok(KinematicsReport {
        vehicle: v.name.clone(),
        sections,
    })
}

/// Vehicle figures a section's analysis needs.
struct VehicleContext {
    /// Rear contact (x, y), m.
    rear_contact: nalgebra::Vector2<f64>,
    /// Wheelbase (front contacts' mean x − rear contact x) and the height
    /// of the centre of mass of the parts and wheels, m; None for a rig.
    wheelbase_and_cg_height_m: Option<(f64, f64)>,
}

fn analyse_section(s: &Section, ctx: &VehicleContext) -> Result<SectionKinematics, String> {
    let rear_contact = ctx.rear_contact;
    let st = setup(s)?;
    let l = &st.linkage;
    let design_in = st.input(0.0, &all_travel(0.0));
    let design = st.solve(
        &design_in,
        &Pose::design(l),
        &format!("{} design position", s.id.key()),
    )?;
    let g = crate::lower::chain_graph(s);
    let m = trike_topology::spatial_mobility(&g);
    let reduced_passive: Vec<String> = l
        .reduced
        .iter()
        .map(|r| match r {
            Reduced::SsLink { link, .. } => {
                format!("self-spin of `{link}` (S–S link, reduced to a distance)")
            }
            Reduced::SpsDyad { links, .. } => format!(
                "spin of `{}`+`{}` (S–P–S dyad, removed)",
                links[0], links[1]
            ),
        })
        .collect();
    let numeric_total = st.mobility + reduced_passive.len();
    let wheels: Vec<(String, WheelId)> = l
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| (w.name.clone(), WheelId(i)))
        .collect();
    let geo = |p: &Pose, w: WheelId| metrics::wheel_geometry(l, p, w);
    let wheel_rows = wheels
        .iter()
        .map(|(n, w)| wheel_row(n, &geo(&design.pose, *w)))
        .collect();
    // Rates by implicit differentiation along single-wheel travel and steer.
    let mut rates = Vec::new();
    let roll_rates = roll_coefficients(&st, &design_in, &design.pose);
    for (n, w) in &wheels {
        let k = st.roles.iter().position(|r| *r == Role::Travel(n.clone()));
        let steer_k = st.roles.iter().position(|r| *r == Role::Steer);
        let along = |k: Option<usize>, f: &dyn Fn(&Pose) -> f64| {
            k.and_then(|k| {
                let mut wts = vec![0.0; st.roles.len()];
                wts[k] = 1.0;
                tangent(l, &design_in, &design.pose, &wts)
                    .map(|dq| derivative_along(&design.pose, &dq, f))
            })
        };
        let steer = |p: &Pose| geo(p, *w).steer_rad;
        let camber = |p: &Pose| geo(p, *w).camber_rad;
        let toe = |p: &Pose| geo(p, *w).toe_rad;
        let bump_toe = along(k, &toe).map(f64::to_degrees);
        rates.push(RateRow {
            wheel: n.clone(),
            bump_steer_deg_per_m: along(k, &steer).map(f64::to_degrees),
            bump_toe_deg_per_m: bump_toe,
            bump_toe_deg_per_mm: bump_toe.map(|x| x * 1e-3),
            camber_gain_deg_per_m: along(k, &camber).map(f64::to_degrees),
            steer_ratio: along(steer_k, &steer),
            roll_steer_deg_per_deg: roll_rates.get(w.0).and_then(|r| r.0),
            roll_camber_deg_per_deg: roll_rates.get(w.0).and_then(|r| r.1),
        });
    }
    // Instant centres and roll centre.
    let mut ics = Vec::new();
    let mut ic_points = Vec::new();
    for (n, w) in &wheels {
        let body = l.wheels[w.0].body;
        if let Some((ic, _)) = metrics::carrier_instant_centre(l, &design.pose, body) {
            let tie = l
                .distances
                .iter()
                .find(|d| d.bodies.contains(&body))
                .map(|d| {
                    let pa = design.pose.body(d.bodies[0]).point(&d.points[0]);
                    let pb = design.pose.body(d.bodies[1]).point(&d.points[1]);
                    metrics::tie_rod_alignment(
                        &ic,
                        nalgebra::Vector2::new(pa.y, pa.z),
                        nalgebra::Vector2::new(pb.y, pb.z),
                    )
                });
            let (ic_mm, dir, unit, mis) = match ic {
                FrontViewPoint::Finite(p) => (
                    Some([p.x * 1e3, p.y * 1e3]),
                    None,
                    "mm",
                    tie.map(|t| t * 1e3),
                ),
                FrontViewPoint::AtInfinity(d) => {
                    (None, Some([d.x, d.y]), "deg", tie.map(f64::to_degrees))
                }
            };
            ics.push(InstantCentreRow {
                wheel: n.clone(),
                ic_mm,
                at_infinity_direction: dir,
                tie_rod_misalignment: mis,
                misalignment_unit: unit,
            });
            ic_points.push((geo(&design.pose, *w).contact_m, ic));
        }
    }
    let roll_centre_height_mm = match ic_points.as_slice() {
        [(ca, ia), (cb, ib)] => match metrics::roll_centre(ca, ia, cb, ib) {
            FrontViewPoint::Finite(p) => Some(p.y * 1e3),
            FrontViewPoint::AtInfinity(_) => None,
        },
        _ => None,
    };
    let roll_centres = roll_centre_row(s, &st, &design_in, &design.pose);
    let front_axle = s.id == crate::spec::SectionId::Front;
    let side_view: Vec<SideViewRow> = wheels
        .iter()
        .filter_map(|(n, w)| {
            let body = l.wheels[w.0].body;
            let sv = metrics::side_view_instant_centre(l, &design.pose, body)?;
            let g = geo(&design.pose, *w);
            let c = g.contact_m;
            // Towards the vehicle's middle: rearwards from a front wheel.
            let inward = if front_axle { -1.0 } else { 1.0 };
            let (ic_mm, length, angle) = match sv {
                FrontViewPoint::Finite(p) => (
                    Some([p.x * 1e3, p.y * 1e3]),
                    Some((p.x - c.x).abs() * 1e3),
                    (p.y - c.z).atan2((p.x - c.x) * inward),
                ),
                FrontViewPoint::AtInfinity(d) => {
                    let d = if d.x * inward < 0.0 { -d } else { d };
                    (None, None, d.y.atan2(d.x * inward))
                }
            };
            let fv =
                metrics::carrier_instant_centre(l, &design.pose, body).and_then(
                    |(ic, _)| match ic {
                        FrontViewPoint::Finite(p) => Some((p.x - c.y).abs() * 1e3),
                        FrontViewPoint::AtInfinity(_) => None,
                    },
                );
            // Rounding noise (−1e−17 rad) is shown as 0.
            let angle = if angle.abs() < 1e-12 { 0.0 } else { angle };
            Some(SideViewRow {
                wheel: n.clone(),
                ic_mm,
                swing_arm_length_mm: length,
                front_view_swing_arm_length_mm: fv,
                anti_angle_deg: angle.to_degrees(),
                anti_percent: ctx
                    .wheelbase_and_cg_height_m
                    .map(|(wb, h)| 100.0 * angle.tan() * wb / h),
            })
        })
        .collect();
    // Velocity ratios along parallel travel of every wheel of the section.
    let mut ratios = Vec::new();
    let travel_w: Vec<f64> = st
        .roles
        .iter()
        .map(|r| {
            if matches!(r, Role::Travel(_)) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let all_wheels_driven = wheels
        .iter()
        .all(|(n, _)| st.roles.contains(&Role::Travel(n.clone())));
    if all_wheels_driven
        && travel_w.iter().any(|w| *w > 0.0)
        && let Some(dq) = tangent(l, &design_in, &design.pose, &travel_w)
    {
        let elements = s
            .springs
            .iter()
            .map(|x| (&x.name, x.velocity_ratio, x.rate_n_per_m))
            .chain(s.dampers.iter().map(|x| (&x.name, None, None)));
        for (name, file_value, rate) in elements {
            let (a, b) = (
                marker(l, &format!("{name}.from")),
                marker(l, &format!("{name}.to")),
            );
            if let (Some(a), Some(b)) = (a, b) {
                let len = |p: &Pose| metrics::point_distance(p, (a.0, &a.1), (b.0, &b.1));
                let dl = derivative_along(&design.pose, &dq, &len);
                if dl.abs() > 1e-12 {
                    let vr = -1.0 / dl;
                    ratios.push(RatioRow {
                        element: name.clone(),
                        velocity_ratio: vr,
                        motion_ratio: 1.0 / vr,
                        wheel_rate_n_per_mm: rate.map(|k| k / (vr * vr) * 1e-3),
                        file_value,
                    });
                }
            }
        }
    }
    // Over ± stroke of parallel travel: largest toe change, and the track
    // (between the first two wheels' contacts) and wheelbase (mean contact x)
    // changes.
    let mut track_change_mm = None;
    let mut contact_x_change_mm = None;
    let max_toe_change_deg = s.stroke_m.and_then(|stroke| {
        let n = 12;
        let toe0: Vec<f64> = wheels
            .iter()
            .map(|(_, w)| geo(&design.pose, *w).toe_rad)
            .collect();
        let track = |p: &Pose| match wheels.as_slice() {
            [(_, a), (_, b), ..] => Some((geo(p, *a).contact_m.y - geo(p, *b).contact_m.y).abs()),
            _ => None,
        };
        let mean_x = |p: &Pose| {
            wheels
                .iter()
                .map(|(_, w)| geo(p, *w).contact_m.x)
                .sum::<f64>()
                / wheels.len().max(1) as f64
        };
        let (t0, x0) = (track(&design.pose), mean_x(&design.pose));
        let (mut worst, mut dt, mut dx): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for dir in [1.0, -1.0] {
            let mut warm = design.pose.clone();
            for i in 1..=n {
                let x = dir * stroke * i as f64 / n as f64;
                let inp = st.input(0.0, &all_travel(x));
                let sol = st
                    .solve(
                        &inp,
                        &warm,
                        &format!("{} travel {:.1} mm", s.id.key(), x * 1e3),
                    )
                    .ok()?;
                for ((_, w), t0) in wheels.iter().zip(&toe0) {
                    worst = worst.max((geo(&sol.pose, *w).toe_rad - t0).abs());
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
        track_change_mm = t0.map(|_| dt * 1e3);
        contact_x_change_mm = Some(dx * 1e3);
        Some(worst.to_degrees())
    });
    // Full lock, left turn.
    let lock = match (&s.steering, wheels.as_slice()) {
        (Some(steer), [(_, a), (_, b)]) if st.steers() => {
            let rack = st.rack();
            let n = 20;
            let mut warm = design.pose.clone();
            let mut last = None;
            for i in 1..=n {
                let ang = steer_lock(steer) * i as f64 / n as f64;
                let inp = st.input(ang, &all_travel(0.0));
                match st.solve(
                    &inp,
                    &warm,
                    &format!("{} {}", s.id.key(), steer_label(rack, ang, 1)),
                ) {
                    Ok(sol) => {
                        warm = sol.pose.clone();
                        last = Some((ang, sol));
                    }
                    Err(_) => break,
                }
            }
            last.and_then(|(ang, sol)| {
                let (ga, gb) = (geo(&sol.pose, *a), geo(&sol.pose, *b));
                let (left, right) = if ga.center_m.y > gb.center_m.y {
                    (ga, gb)
                } else {
                    (gb, ga)
                };
                metrics::ackermann(&left, &right, rear_contact).map(|ak| LockRow {
                    handlebar_deg: (!rack).then(|| ang.to_degrees()),
                    rack_mm: rack.then_some(ang * 1e3),
                    inner_deg: ak.inner_rad.to_degrees(),
                    outer_deg: ak.outer_rad.to_degrees(),
                    ideal_outer_deg: ak.ideal_outer_rad.to_degrees(),
                    error_deg: ak.error_rad.to_degrees(),
                    percent_simple: ak.percent_simple,
                    percent_exact: ak.percent_exact,
                    turning_radius_mm: ak.outer_radius_m * 1e3,
                    outer_front_radius_mm: ak.outer_radius_m * 1e3,
                    rear_centre_radius_mm: ak.rear_centre_radius_m * 1e3,
                    kerb_to_kerb_diameter_mm: ak.kerb_to_kerb_diameter_m * 1e3,
                })
            })
        }
        _ => None,
    };
    Ok(SectionKinematics {
        section: s.id.key().to_string(),
        drivers: st.roles.clone(),
        numeric_dof: st.mobility,
        reduced_passive,
        grubler_dof: m.grubler,
        grubler_passive: m.passive_count(),
        mobility_agrees: numeric_total as i64 == m.grubler,
        design_residual: design.max_residual,
        wheels: wheel_rows,
        rates,
        instant_centres: ics,
        side_view,
        roll_centre_height_mm,
        roll_centres,
        ratios,
        max_toe_change_deg,
        track_change_mm,
        contact_x_change_mm,
        lock,
        rack_steering: st.rack(),
    })
}

/// Roll steer and roll camber of each wheel of a two-wheel section (both
/// travels driven): `trike_kinematics::metrics::roll_rates` at ± 0.5° of
/// roll, deg per deg. Empty otherwise.
fn roll_coefficients(
    st: &Setup,
    design_in: &PoseInput,
    design: &Pose,
) -> Vec<(Option<f64>, Option<f64>)> {
    let l = &st.linkage;
    let names: Vec<String> = l.wheels.iter().map(|w| w.name.clone()).collect();
    let k: Vec<usize> = names
        .iter()
        .filter_map(|n| st.roles.iter().position(|r| *r == Role::Travel(n.clone())))
        .collect();
    let ([_, _], [k0, k1]) = (names.as_slice(), k.as_slice()) else {
        return Vec::new();
    };
    let params = SolverParams {
        tolerance: 1e-13,
        ..Default::default()
    };
    match metrics::roll_rates(
        l,
        design_in,
        design,
        [WheelId(0), WheelId(1)],
        [*k0, *k1],
        0.5f64.to_radians(),
        &params,
    ) {
        Some(r) => r.iter().map(|(a, b)| (Some(*a), Some(*b))).collect(),
        None => vec![(None, None); 2],
    }
}

/// Roll centres of a two-wheel section whose two wheel travels are driven:
/// at the design position, over ± stroke of parallel travel (13 poses each
/// way) and over ± 5° of body roll (1° steps, both wheels on the road).
fn roll_centre_row(
    s: &Section,
    st: &Setup,
    design_in: &PoseInput,
    design: &Pose,
) -> Option<RollCentreRow> {
    let l = &st.linkage;
    if l.wheels.len() != 2 {
        return None;
    }
    let names: Vec<String> = l.wheels.iter().map(|w| w.name.clone()).collect();
    let k0 = st
        .roles
        .iter()
        .position(|r| *r == Role::Travel(names[0].clone()))?;
    let k1 = st
        .roles
        .iter()
        .position(|r| *r == Role::Travel(names[1].clone()))?;
    let wheels = [WheelId(0), WheelId(1)];
    let at = |inp: &PoseInput, p: &Pose| metrics::roll_centres(l, inp, p, wheels, [k0, k1]);
    let geo_point = |g: Option<FrontViewPoint>| match g {
        Some(FrontViewPoint::Finite(p)) => Some(p),
        _ => None,
    };
    // Rounding noise (−1e−15 m) is shown as 0, not "−0.0".
    let clean = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
    let mm = |p: nalgebra::Vector2<f64>| [clean(p.x) * 1e3, clean(p.y) * 1e3];
    let d = at(design_in, design);
    let mut row = RollCentreRow {
        geometric: RollCentre {
            design_mm: geo_point(d.geometric).map(mm),
            ..Default::default()
        },
        kinematic: RollCentre {
            design_mm: d.kinematic.map(mm),
            ..Default::default()
        },
    };
    let widen = |r: &mut Option<[f64; 2]>, v: Option<f64>| {
        if let Some(v) = v {
            let v = clean(v) * 1e3;
            *r = Some(r.map_or([v, v], |r| [r[0].min(v), r[1].max(v)]));
        }
    };
    let params = SolverParams::default();
    let stroke = s.stroke_m.unwrap_or(0.03);
    let mut seeds = vec![d];
    for dir in [1.0, -1.0] {
        let inputs: Vec<PoseInput> = (1..=12)
            .map(|i| st.input(0.0, &all_travel(dir * stroke * i as f64 / 12.0)))
            .collect();
        let res = trike_kinematics::solve::sweep_from(l, &inputs, design, &params, &|i| {
            format!(
                "{} travel {:.1} mm",
                s.id.key(),
                dir * stroke * (i + 1) as f64 / 12.0 * 1e3
            )
        });
        for (inp, r) in inputs.iter().zip(res) {
            if let Ok(sol) = r {
                seeds.push(at(inp, &sol.pose));
            }
        }
    }
    for rc in &seeds {
        widen(
            &mut row.geometric.height_over_travel_mm,
            geo_point(rc.geometric).map(|p| p.y),
        );
        widen(
            &mut row.kinematic.height_over_travel_mm,
            rc.kinematic.map(|p| p.y),
        );
    }
    // Body roll: the road rolled by φ about x through the origin, as seen
    // from the body; heights above that road.
    for dir in [1.0, -1.0] {
        let steps: Vec<Step> = (0..=5)
            .map(|i| Step {
                steer: 0.0,
                travel: vec![f64::NAN; 2],
                tilt: Some(dir * (i as f64).to_radians()),
            })
            .collect();
        let inputs: Vec<PoseInput> = steps.iter().map(|x| step_input(st, l, &names, x)).collect();
        let res = trike_kinematics::solve::sweep_from(l, &inputs, design, &params, &|i| {
            format!("{} roll {:.0}°", s.id.key(), dir * i as f64)
        });
        for ((inp, stp), r) in inputs.iter().zip(&steps).zip(res) {
            let Ok(sol) = r else { continue };
            let phi = stp.tilt.unwrap_or(0.0);
            let height = |p: nalgebra::Vector2<f64>| p.x * phi.sin() + p.y * phi.cos();
            let rc = at(inp, &sol.pose);
            widen(
                &mut row.geometric.height_over_roll_mm,
                geo_point(rc.geometric).map(height),
            );
            widen(
                &mut row.geometric.y_over_roll_mm,
                geo_point(rc.geometric).map(|p| p.x),
            );
            widen(
                &mut row.kinematic.height_over_roll_mm,
                rc.kinematic.map(height),
            );
            widen(&mut row.kinematic.y_over_roll_mm, rc.kinematic.map(|p| p.x));
        }
    }
    Some(row)
}

fn marker(
    l: &Linkage,
    name: &str,
) -> Option<(trike_kinematics::linkage::BodyId, nalgebra::Point3<f64>)> {
    l.markers
        .iter()
        .find(|m| m.name == name)
        .map(|m| (m.body, m.at))
}

/// Renders the report for a designer.
pub fn render_text(r: &KinematicsReport) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Kinematics — {} (design position; ISO 8855; deg, mm)",
        r.vehicle
    );
    for s in &r.sections {
        let _ = writeln!(
            o,
            "[{}] drivers: {}",
            s.section,
            s.drivers
                .iter()
                .map(|d| match d {
                    Role::Steer => "steering input".to_string(),
                    Role::Travel(w) => format!("travel {w}"),
                    Role::Hold(j) => format!("{j} held"),
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(
            o,
            "  mobility: numeric {} + {} passive (reduced) = {}; Grübler {} with {} passive → {}",
            s.numeric_dof,
            s.reduced_passive.len(),
            s.numeric_dof + s.reduced_passive.len(),
            s.grubler_dof,
            s.grubler_passive,
            if s.mobility_agrees {
                "agree"
            } else {
                "DIFFER (special geometry)"
            }
        );
        let _ = writeln!(o, "  design closure residual {:.1e}", s.design_residual);
        for w in &s.wheels {
            let _ = writeln!(
                o,
                "  {:<10} steer {:+.3} toe {:+.3} camber {:+.3} caster {:.3} KPI {:.3} trail {:.1} (normal {:.1}) scrub {:.1} offset {:.1} hub trail {:.1}",
                w.wheel,
                w.steer_deg,
                w.toe_deg,
                w.camber_deg,
                w.caster_deg,
                w.kpi_deg,
                w.ground_trail_mm,
                w.mechanical_trail_mm,
                w.scrub_radius_mm,
                w.kingpin_offset_mm,
                w.hub_trail_mm
            );
        }
        for rr in &s.rates {
            let f = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:+.3} °/m"));
            let _ = write!(
                o,
                "  {:<10} bump steer {}, camber gain {}",
                rr.wheel,
                f(rr.bump_steer_deg_per_m),
                f(rr.camber_gain_deg_per_m)
            );
            if let Some(t) = rr.bump_toe_deg_per_mm {
                let _ = write!(o, ", bump toe {t:+.5} °/mm (toe-in positive)");
            }
            if let (Some(a), Some(b)) = (rr.roll_steer_deg_per_deg, rr.roll_camber_deg_per_deg) {
                let _ = write!(
                    o,
                    ", roll steer {a:+.4} °/°, roll camber {b:+.4} °/° (to the road)"
                );
            }
            if let Some(k) = rr.steer_ratio {
                let _ = write!(
                    o,
                    ", steer gain {k:.4} ({})",
                    if s.rack_steering {
                        "wheel rad per m of rack"
                    } else {
                        "wheel rad per rad of handlebar"
                    }
                );
            }
            let _ = writeln!(o);
        }
        for ic in &s.instant_centres {
            match (ic.ic_mm, ic.at_infinity_direction) {
                (Some(p), _) => {
                    let _ = write!(
                        o,
                        "  {:<10} front-view IC at y {:.1} z {:.1} mm",
                        ic.wheel, p[0], p[1]
                    );
                }
                (_, Some(d)) => {
                    let _ = write!(
                        o,
                        "  {:<10} front-view IC at infinity (arms parallel, direction {:.3}, {:.3})",
                        ic.wheel, d[0], d[1]
                    );
                }
                _ => {}
            }
            if let Some(m) = ic.tie_rod_misalignment {
                let _ = write!(o, "; tie rod off by {m:.3} {}", ic.misalignment_unit);
            }
            let _ = writeln!(o);
        }
        for sv in &s.side_view {
            let _ = write!(
                o,
                "  {:<10} side-view IC {}",
                sv.wheel,
                sv.ic_mm.map_or("at infinity".to_string(), |p| format!(
                    "at x {:.1} z {:.1} mm (swing arm {:.1} mm)",
                    p[0],
                    p[1],
                    sv.swing_arm_length_mm.unwrap_or(f64::NAN)
                ))
            );
            if let Some(f) = sv.front_view_swing_arm_length_mm {
                let _ = write!(o, ", front-view swing arm {f:.1} mm");
            }
            let _ = write!(o, ", anti angle {:+.2}°", sv.anti_angle_deg);
            if let Some(a) = sv.anti_percent {
                let _ = write!(
                    o,
                    ", {} {a:+.1} % (all braking on this axle)",
                    if s.section == "front" {
                        "anti-dive"
                    } else {
                        "anti-lift"
                    }
                );
            }
            let _ = writeln!(o);
        }
        if let Some(rc) = &s.roll_centres {
            let p = |x: Option<[f64; 2]>| {
                x.map_or("at infinity".to_string(), |p| {
                    format!("at y {:.1} z {:.1} mm", p[0], p[1])
                })
            };
            let range = |x: Option<[f64; 2]>| {
                x.map_or("—".to_string(), |r| {
                    format!("{:.1} … {:.1} mm", r[0], r[1])
                })
            };
            if rc.geometric.design_mm.is_some() || rc.geometric.height_over_travel_mm.is_some() {
                let _ = writeln!(
                    o,
                    "  geometric roll centre {} (height over ± stroke {}, over ± 5° roll {})",
                    p(rc.geometric.design_mm),
                    range(rc.geometric.height_over_travel_mm),
                    range(rc.geometric.height_over_roll_mm)
                );
            }
            let _ = writeln!(
                o,
                "  kinematic roll centre {} (height over ± stroke {}, over ± 5° roll {}, lateral {})",
                p(rc.kinematic.design_mm),
                range(rc.kinematic.height_over_travel_mm),
                range(rc.kinematic.height_over_roll_mm),
                range(rc.kinematic.y_over_roll_mm)
            );
        }
        for v in &s.ratios {
            let _ = write!(
                o,
                "  velocity ratio {:<14} {:.4}",
                v.element, v.velocity_ratio
            );
            if let Some(f) = v.file_value {
                let _ = write!(o, " (file: {f})");
            }
            let _ = write!(o, ", motion ratio {:.4}", v.motion_ratio);
            if let Some(k) = v.wheel_rate_n_per_mm {
                let _ = write!(o, ", wheel rate {k:.2} N/mm");
            }
            let _ = writeln!(o);
        }
        if let Some(t) = s.track_change_mm {
            let _ = writeln!(o, "  largest track change over ± stroke: {t:+.2} mm");
        }
        if let Some(t) = s.contact_x_change_mm {
            let _ = writeln!(
                o,
                "  largest wheelbase change over ± stroke (contact x): {t:+.2} mm"
            );
        }
        if let Some(t) = s.max_toe_change_deg {
            let _ = writeln!(
                o,
                "  largest toe change over ± stroke (parallel travel): {t:.3}°"
            );
        }
        if let Some(k) = &s.lock {
            let input = match (k.handlebar_deg, k.rack_mm) {
                (_, Some(r)) => format!("rack {r:.1} mm"),
                (Some(h), _) => format!("{h:.1}°"),
                _ => String::new(),
            };
            let _ = writeln!(
                o,
                "  full lock {}: inner {:.2}° outer {:.2}° (Ackermann {:.2}°, error {:+.2}°, {:.0} % simple / {:.0} % exact); turning radius: rear centre {:.0} mm, outer front contact {:.0} mm; kerb-to-kerb turning circle {:.0} mm",
                input,
                k.inner_deg,
                k.outer_deg,
                k.ideal_outer_deg,
                k.error_deg,
                k.percent_simple,
                k.percent_exact,
                k.rear_centre_radius_mm,
                k.outer_front_radius_mm,
                k.kerb_to_kerb_diameter_mm
            );
        }
    }
    o
}

/// A kinematic sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepKind {
    /// Every wheel of the section up and down together, ± stroke.
    Travel,
    /// Left up, right down (two-wheel sections), ± stroke.
    Opposite,
    /// The first wheel alone, ± stroke.
    Single,
    /// Handlebar from −lock to +lock.
    Steer,
    /// Body tilt ± 40° with both wheels on the road (two-wheel sections).
    Tilt,
    /// Travel (61 points over ± stroke) × steer (41 points over ± lock).
    Grid,
}

/// One pose of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// Steering input in the unit of its joint: handlebar angle, deg, or
    /// rack travel, mm (the CSV column is `handlebar_deg` or `rack_mm`).
    pub steer_input: f64,
    /// Travel of each wheel, mm (NaN when not driven).
    pub travel_mm: Vec<f64>,
    /// Body tilt, deg (tilt sweeps).
    pub tilt_deg: f64,
    /// Wheel geometry (None when the pose failed).
    pub wheels: Option<Vec<WheelRow>>,
    /// Per wheel: inclination to the road (deg, top outboard positive) and
    /// the contact point on that road (y, z mm, body frame) — in tilt sweeps
    /// the rolled road, otherwise the design road (the camber and contact).
    pub road: Vec<[f64; 3]>,
    /// Spring and damper lengths, mm.
    pub element_lengths_mm: Vec<f64>,
    /// Spring and damper velocity ratios along parallel travel of every
    /// wheel of the section at this pose (NaN in tilt sweeps or when the
    /// wheel travels are not all driven).
    pub element_velocity_ratios: Vec<f64>,
    /// Newton iterations.
    pub iterations: usize,
    /// Closure residual.
    pub residual: f64,
    /// Why the pose failed.
    pub error: Option<String>,
    /// Steer sweeps of two-wheel sections with the rear contact known:
    /// ideal (Ackermann) outer steer, error (outer − ideal), deg, exact
    /// Ackermann percentage, rear-centre turning radius (mm); None when
    /// straight ahead or not applicable.
    pub ackermann: Option<[f64; 4]>,
    /// Steer sweeps: wheel lift of each wheel, mm — how far its contact
    /// rose above the design road with the wheel centre held at its height
    /// (the body is lifted by as much when the contact stays on the road).
    pub wheel_lift_mm: Vec<f64>,
    /// Joint motion limits of the file exceeded at this pose.
    pub limit_violations: Vec<String>,
    /// Wheels whose travel at this pose lies beyond the section's stroke
    /// (tilt sweeps, where the travel follows from the road), or, for a
    /// pose that failed, the reason it is taken to lie beyond the stroke.
    pub beyond_stroke: Vec<String>,
}

struct Step {
    steer: f64,
    travel: Vec<f64>,
    tilt: Option<f64>,
}

fn step_input(st: &Setup, l: &Linkage, names: &[String], s: &Step) -> PoseInput {
    let mut inp = st.input(s.steer, &|w| {
        names
            .iter()
            .position(|n| n == w)
            .map_or(0.0, |i| s.travel[i])
    });
    if let Some(phi) = s.tilt {
        // The road as seen from the body, rolled by φ about x through the origin.
        let normal =
            nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.0, phi.sin(), phi.cos()));
        for (r, d) in st.roles.iter().zip(inp.drivers.iter_mut()) {
            if let Role::Travel(w) = r
                && let Some(wid) = l.wheel(w)
            {
                *d = Driver::WheelOnPlane {
                    wheel: wid,
                    normal,
                    offset_m: 0.0,
                };
            }
        }
    }
    inp
}

/// The `[[limits]]` of a section exceeded at a pose, described.
pub fn limit_violations(s: &Section, l: &Linkage, pose: &Pose) -> Vec<String> {
    let mut out = Vec::new();
    for lim in &s.limits {
        let Some(j) = l.joint(&lim.joint) else {
            continue;
        };
        let (value, unit, scale) = match l.joints[j.0].kind {
            JointKind::Revolute => (
                trike_kinematics::solve::joint_angle(l, pose, j),
                "°",
                180.0 / std::f64::consts::PI,
            ),
            _ => (trike_kinematics::solve::joint_slide(l, pose, j), " mm", 1e3),
        };
        if let Some(v) = value
            && (v < lim.min - 1e-12 || v > lim.max + 1e-12)
        {
            out.push(format!(
                "{} at {:.3}{unit} outside [{:.3}, {:.3}]{unit}",
                lim.joint,
                v * scale,
                lim.min * scale,
                lim.max * scale
            ));
        }
    }
    out
}

/// Runs a sweep of one section. Each half runs outwards from the design
/// position with warm starts; the rows come back in ascending order of the
/// swept input. A failed pose is recorded and the sweep goes on.
pub fn run_sweep(s: &Section, kind: SweepKind) -> Result<Vec<SweepRow>, String> {
    run_sweep_with(s, kind, &SweepRanges::default())
}

/// Sweep ranges from the command line (`--travel`, `--steer`, `--roll`);
/// None: the defaults of each sweep kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepRanges {
    /// Wheel travel START:STOP:STEP, m.
    pub travel_m: Option<[f64; 3]>,
    /// Steering input as typed: an angle range for a handlebar (deg), a
    /// length range for a rack (m; `-30:30:0.5mm`), parsed per section by
    /// [`crate::units`].
    pub steer: Option<String>,
    /// Body roll START:STOP:STEP, deg.
    pub roll_deg: Option<[f64; 3]>,
    /// The vehicle's rear contact (x, y), m: with it a steer sweep of a
    /// two-wheel section reports the Ackermann figures at every pose.
    pub rear_contact_m: Option<[f64; 2]>,
}

/// Most poses one sweep may ask for.
pub const MAX_SWEEP_POSES: usize = 200_000;

fn range_values(r: [f64; 3]) -> Vec<f64> {
    let n = ((r[1] - r[0]) / r[2] + 1e-9).floor() as usize;
    (0..=n).map(|i| r[0] + r[2] * i as f64).collect()
}

/// [`run_sweep`] over given ranges. The steering range is in the unit of the
/// steering joint; the solve runs outwards from the value nearest the design
/// position, starting from the design position.
pub fn run_sweep_with(
    s: &Section,
    kind: SweepKind,
    ranges: &SweepRanges,
) -> Result<Vec<SweepRow>, String> {
    let st = setup(s)?;
    let l = &st.linkage;
    let names: Vec<String> = l.wheels.iter().map(|w| w.name.clone()).collect();
    let stroke = s.stroke_m.unwrap_or(0.03);
    let lock = s.steering.as_ref().map_or(0.0, steer_lock);
    let rack = st.rack();
    let nw = names.len();
    let two = nw == 2
        && names
            .iter()
            .all(|n| st.roles.contains(&Role::Travel(n.clone())));
    let line = |n: usize, max: f64| -> Vec<f64> {
        (0..=2 * n)
            .map(|i| max * (i as f64 - n as f64) / n as f64)
            .collect()
    };
    let steer_range = match &ranges.steer {
        None => None,
        Some(t) if rack => Some(
            crate::units::parse_length_range(t)
                .map_err(|e| format!("[{}] --steer (rack travel): {e}", s.id.key()))?,
        ),
        Some(t) => Some(
            crate::units::parse_angle_range(t)
                .map(|r| r.map(f64::to_radians))
                .map_err(|e| format!("[{}] --steer (handlebar angle): {e}", s.id.key()))?,
        ),
    };
    let count = |r: [f64; 3]| ((r[1] - r[0]) / r[2]).floor() + 1.0;
    for r in [ranges.travel_m, steer_range, ranges.roll_deg]
        .into_iter()
        .flatten()
    {
        if count(r) > MAX_SWEEP_POSES as f64 {
            return Err(format!(
                "[{}]: a sweep range of {} poses; at most {MAX_SWEEP_POSES}",
                s.id.key(),
                count(r)
            ));
        }
    }
    let travels = |n: usize| {
        ranges
            .travel_m
            .map_or_else(|| line(n, stroke), range_values)
    };
    let steers = |n: usize| steer_range.map_or_else(|| line(n, lock), range_values);
    let rolls = || {
        ranges.roll_deg.map_or_else(
            || line(20, 40f64.to_radians()),
            |r| range_values(r).into_iter().map(f64::to_radians).collect(),
        )
    };
    let mut steps: Vec<Step> = Vec::new();
    let (mut grid_shape, mut grid_mid) = ((0, 0), 0);
    match kind {
        SweepKind::Travel => steps.extend(travels(15).into_iter().map(|x| Step {
            steer: 0.0,
            travel: vec![x; nw],
            tilt: None,
        })),
        SweepKind::Opposite if two => steps.extend(travels(15).into_iter().map(|x| Step {
            steer: 0.0,
            travel: vec![x, -x],
            tilt: None,
        })),
        SweepKind::Single => steps.extend(travels(15).into_iter().map(|x| {
            let mut t = vec![0.0; nw];
            if let Some(f) = t.first_mut() {
                *f = x;
            }
            Step {
                steer: 0.0,
                travel: t,
                tilt: None,
            }
        })),
        SweepKind::Steer if lock > 0.0 => steps.extend(steers(20).into_iter().map(|d| Step {
            steer: d,
            travel: vec![0.0; nw],
            tilt: None,
        })),
        SweepKind::Tilt if two => steps.extend(rolls().into_iter().map(|p| Step {
            steer: 0.0,
            travel: vec![f64::NAN; nw],
            tilt: Some(p),
        })),
        SweepKind::Grid if lock > 0.0 => {
            let (ts, ds) = (travels(30), steers(20));
            if ts.len() * ds.len() > MAX_SWEEP_POSES {
                return Err(format!(
                    "[{}]: a grid of {} × {} poses; at most {MAX_SWEEP_POSES}",
                    s.id.key(),
                    ts.len(),
                    ds.len()
                ));
            }
            grid_shape = (ts.len(), ds.len());
            grid_mid = nearest_zero(&ds);
            for t in ts {
                for &d in &ds {
                    steps.push(Step {
                        steer: d,
                        travel: vec![t; nw],
                        tilt: None,
                    });
                }
            }
        }
        _ => {
            return Err(format!(
                "[{}]: a {kind:?} sweep does not apply to this section",
                s.id.key()
            ));
        }
    }
    // Solve outwards from the design position: indices of the centre, then each half.
    // Each run starts at the design position (its input first, its result
    // dropped), so that the first requested pose can be reached in
    // subdivided steps when it lies far from the design position.
    let design_step = Step {
        steer: 0.0,
        travel: vec![
            if kind == SweepKind::Tilt {
                f64::NAN
            } else {
                0.0
            };
            nw
        ],
        tilt: (kind == SweepKind::Tilt).then_some(0.0),
    };
    let solve_order = |idx: Vec<usize>| -> Vec<(usize, Result<SolvedPose, String>)> {
        let inputs: Vec<PoseInput> = std::iter::once(&design_step)
            .chain(idx.iter().map(|i| &steps[*i]))
            .map(|x| step_input(&st, l, &names, x))
            .collect();
        let res = trike_kinematics::solve::sweep(l, &inputs, &SolverParams::default(), &|k| {
            let st = if k == 0 {
                &design_step
            } else {
                &steps[idx[k - 1]]
            };
            let tilt = st
                .tilt
                .map_or(String::new(), |p| format!(" tilt {:.1}°", p.to_degrees()));
            format!(
                "{} {}{tilt} travel {:?} mm",
                s.id.key(),
                steer_label(rack, st.steer, 2),
                st.travel
                    .iter()
                    .map(|t| (t * 1e4).round() / 10.0)
                    .collect::<Vec<_>>()
            )
        });
        idx.into_iter()
            .zip(
                res.into_iter()
                    .skip(1)
                    .map(|r| r.map_err(|e| e.to_string())),
            )
            .collect()
    };
    let mut solved: Vec<Option<Result<SolvedPose, String>>> = vec![None; steps.len()];
    let mut solve_mid = 0;
    if kind == SweepKind::Grid {
        // Rows of steer sweeps; each row starts from the centre column outwards.
        let (nt, ns) = grid_shape;
        for r in 0..nt {
            let base = r * ns;
            let up: Vec<usize> = (grid_mid..ns).map(|c| base + c).collect();
            let down: Vec<usize> = (0..=grid_mid).rev().map(|c| base + c).collect();
            for (i, res) in solve_order(up).into_iter().chain(solve_order(down)) {
                solved[i] = Some(res);
            }
        }
    } else {
        let swept: Vec<f64> = steps
            .iter()
            .map(|x| match kind {
                SweepKind::Steer => x.steer,
                SweepKind::Tilt => x.tilt.unwrap_or(0.0),
                SweepKind::Single => x.travel.first().copied().unwrap_or(0.0),
                _ => x.travel.first().copied().unwrap_or(0.0),
            })
            .collect();
        let mid = nearest_zero(&swept);
        solve_mid = mid;
        let up: Vec<usize> = (mid..steps.len()).collect();
        let down: Vec<usize> = (0..=mid).rev().collect();
        for (i, res) in solve_order(up).into_iter().chain(solve_order(down)) {
            solved[i] = Some(res);
        }
    }
    let elements: Vec<(String, String)> = s
        .springs
        .iter()
        .map(|x| x.name.clone())
        .chain(s.dampers.iter().map(|x| x.name.clone()))
        .map(|n| (format!("{n}.from"), format!("{n}.to")))
        .collect();
    // Velocity ratios along parallel travel of every wheel.
    let two_or_all_travel = !names.is_empty()
        && names
            .iter()
            .all(|n| st.roles.contains(&Role::Travel(n.clone())));
    let travel_w: Vec<f64> = st
        .roles
        .iter()
        .map(|r| f64::from(u8::from(matches!(r, Role::Travel(_)))))
        .collect();
    let mut rows: Vec<SweepRow> = steps
        .iter()
        .zip(solved)
        .map(|(stp, res)| {
            let mut row = SweepRow {
                steer_input: steer_report_value(rack, stp.steer),
                travel_mm: stp.travel.iter().map(|t| t * 1e3).collect(),
                tilt_deg: stp.tilt.map_or(0.0, f64::to_degrees),
                wheels: None,
                road: Vec::new(),
                element_lengths_mm: Vec::new(),
                element_velocity_ratios: Vec::new(),
                iterations: 0,
                residual: f64::NAN,
                error: None,
                ackermann: None,
                wheel_lift_mm: Vec::new(),
                limit_violations: Vec::new(),
                beyond_stroke: Vec::new(),
            };
            match res {
                Some(Ok(sol)) => {
                    row.wheels = Some(
                        (0..nw)
                            .map(|i| {
                                wheel_row(
                                    &names[i],
                                    &metrics::wheel_geometry(l, &sol.pose, WheelId(i)),
                                )
                            })
                            .collect(),
                    );
                    row.element_lengths_mm = elements
                        .iter()
                        .filter_map(|(a, b)| {
                            let (a, b) = (marker(l, a)?, marker(l, b)?);
                            Some(metrics::point_distance(&sol.pose, (a.0, &a.1), (b.0, &b.1)) * 1e3)
                        })
                        .collect();
                    let phi = stp.tilt.unwrap_or(0.0);
                    let n = nalgebra::Vector3::new(0.0, phi.sin(), phi.cos());
                    row.road = (0..nw)
                        .map(|i| {
                            let (c, inc) = metrics::wheel_on_road(l, &sol.pose, WheelId(i), &n);
                            [inc.to_degrees(), c.y * 1e3, c.z * 1e3]
                        })
                        .collect();
                    let inp = step_input(&st, l, &names, stp);
                    let dq = if stp.tilt.is_none() && two_or_all_travel {
                        tangent(l, &inp, &sol.pose, &travel_w)
                    } else {
                        None
                    };
                    row.element_velocity_ratios = elements
                        .iter()
                        .map(|(a, b)| {
                            let (Some(a), Some(b), Some(dq)) = (marker(l, a), marker(l, b), &dq)
                            else {
                                return f64::NAN;
                            };
                            let dl = derivative_along(&sol.pose, dq, &|q| {
                                metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
                            });
                            -1.0 / dl
                        })
                        .collect();
                    if kind == SweepKind::Steer {
                        let g: Vec<metrics::WheelGeometry> = (0..nw)
                            .map(|i| metrics::wheel_geometry(l, &sol.pose, WheelId(i)))
                            .collect();
                        row.wheel_lift_mm = g.iter().map(|x| x.contact_m.z * 1e3).collect();
                        if let ([a, b], Some(rc)) = (g.as_slice(), ranges.rear_contact_m) {
                            let (left, right) = if a.center_m.y > b.center_m.y {
                                (a, b)
                            } else {
                                (b, a)
                            };
                            row.ackermann = metrics::ackermann(
                                left,
                                right,
                                nalgebra::Vector2::new(rc[0], rc[1]),
                            )
                            .map(|k| {
                                [
                                    k.ideal_outer_rad.to_degrees(),
                                    k.error_rad.to_degrees(),
                                    k.percent_exact,
                                    k.rear_centre_radius_m * 1e3,
                                ]
                            });
                        }
                    }
                    row.iterations = sol.iterations;
                    row.residual = sol.max_residual;
                    row.limit_violations = limit_violations(s, l, &sol.pose);
                    if stp.tilt.is_some() {
                        for (i, w) in l.wheels.iter().enumerate() {
                            let t = sol.pose.body(w.body).point(&w.center).z - w.center.z;
                            if t.abs() > stroke + 1e-12 {
                                row.beyond_stroke.push(format!(
                                    "{} travel {:+.1} mm beyond the ± {:.1} mm stroke",
                                    names[i],
                                    t * 1e3,
                                    stroke * 1e3
                                ));
                            }
                        }
                    }
                }
                Some(Err(e)) => row.error = Some(e),
                None => row.error = Some("not solved".into()),
            }
            row
        })
        .collect();
    // A failed pose outwards of a solved one already beyond the stroke lies
    // beyond the stroke too: the mechanism is asked for more than it has.
    if kind != SweepKind::Grid && !rows.is_empty() {
        let mid = solve_mid;
        let halves: [Vec<usize>; 2] = [(mid..rows.len()).collect(), (0..=mid).rev().collect()];
        for half in halves {
            let mut past: Option<String> = None;
            for i in half {
                let r = &mut rows[i];
                if r.wheels.is_some() {
                    if past.is_none() && !r.beyond_stroke.is_empty() {
                        past = Some(r.beyond_stroke.join("; "));
                    }
                } else if let Some(p) = &past {
                    r.beyond_stroke
                        .push(format!("past a pose beyond the stroke ({p})"));
                }
            }
        }
    }
    Ok(rows)
}

/// Index of the value nearest zero (the design position), the first of equals.
fn nearest_zero(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if x.abs() < v[best].abs() {
            best = i;
        }
    }
    best
}

/// CSV of a sweep: one line per pose; columns documented in docs/schema.md
/// (`handlebar_deg`, `travel_<wheel>_mm`…, `tilt_deg`, then per wheel steer, toe,
/// camber, caster, kpi (deg), trail, scrub (mm), centre and contact x y z
/// (mm), then each spring/damper length (mm), iterations, residual, error).
pub fn sweep_csv(s: &Section, rows: &[SweepRow]) -> String {
    use std::fmt::Write as _;
    let wheels: Vec<&str> = s.wheels.iter().map(|w| w.name.as_str()).collect();
    let rack = s.steering.as_ref().is_some_and(|x| x.rack_lock_m.is_some());
    let mut o = String::from(if rack { "rack_mm" } else { "handlebar_deg" });
    for w in &wheels {
        let _ = write!(o, ",travel_{w}_mm");
    }
    o.push_str(",tilt_deg");
    for w in &wheels {
        for c in [
            "steer_deg",
            "toe_deg",
            "camber_deg",
            "caster_deg",
            "kpi_deg",
            "ground_trail_mm",
            "scrub_mm",
            "mechanical_trail_mm",
            "kingpin_offset_mm",
            "hub_trail_mm",
            "center_x_mm",
            "center_y_mm",
            "center_z_mm",
            "contact_x_mm",
            "contact_y_mm",
            "contact_z_mm",
            "road_inclination_deg",
            "road_contact_y_mm",
            "road_contact_z_mm",
        ] {
            let _ = write!(o, ",{w}_{c}");
        }
    }
    for e in s
        .springs
        .iter()
        .map(|x| &x.name)
        .chain(s.dampers.iter().map(|x| &x.name))
    {
        let _ = write!(o, ",{e}_length_mm");
    }
    for e in s
        .springs
        .iter()
        .map(|x| &x.name)
        .chain(s.dampers.iter().map(|x| &x.name))
    {
        let _ = write!(o, ",{e}_velocity_ratio");
    }
    let steer_cols = rows.iter().any(|r| !r.wheel_lift_mm.is_empty());
    if steer_cols {
        o.push_str(
            ",ideal_outer_deg,ackermann_error_deg,ackermann_percent_exact,rear_centre_radius_mm",
        );
        for w in &wheels {
            let _ = write!(o, ",{w}_lift_mm");
        }
    }
    o.push_str(",iterations,residual,error,limits,beyond_stroke\n");
    for r in rows {
        let _ = write!(o, "{}", r.steer_input);
        for t in &r.travel_mm {
            let _ = write!(o, ",{t}");
        }
        let _ = write!(o, ",{}", r.tilt_deg);
        match &r.wheels {
            Some(ws) => {
                for (k, w) in ws.iter().enumerate() {
                    let road = r.road.get(k).copied().unwrap_or([f64::NAN; 3]);
                    for v in [
                        w.steer_deg,
                        w.toe_deg,
                        w.camber_deg,
                        w.caster_deg,
                        w.kpi_deg,
                        w.ground_trail_mm,
                        w.scrub_radius_mm,
                        w.mechanical_trail_mm,
                        w.kingpin_offset_mm,
                        w.hub_trail_mm,
                        w.center_mm[0],
                        w.center_mm[1],
                        w.center_mm[2],
                        w.contact_mm[0],
                        w.contact_mm[1],
                        w.contact_mm[2],
                        road[0],
                        road[1],
                        road[2],
                    ] {
                        let _ = write!(o, ",{v}");
                    }
                }
            }
            None => {
                for _ in 0..19 * wheels.len() {
                    o.push(',');
                }
            }
        }
        for v in &r.element_lengths_mm {
            let _ = write!(o, ",{v}");
        }
        for v in &r.element_velocity_ratios {
            if v.is_finite() {
                let _ = write!(o, ",{v}");
            } else {
                o.push(',');
            }
        }
        if r.wheels.is_none() {
            for _ in 0..2 * (s.springs.len() + s.dampers.len()) {
                o.push(',');
            }
        }
        if steer_cols {
            match r.ackermann {
                Some(a) => {
                    for v in a {
                        let _ = write!(o, ",{v}");
                    }
                }
                None => o.push_str(",,,,"),
            }
            for k in 0..wheels.len() {
                match r.wheel_lift_mm.get(k) {
                    Some(v) => {
                        let _ = write!(o, ",{v}");
                    }
                    None => o.push(','),
                }
            }
        }
        let err = r
            .error
            .as_deref()
            .unwrap_or("")
            .replace([',', '\n', '"'], " ");
        let lim = r.limit_violations.join("; ").replace([',', '\n', '"'], " ");
        let beyond = r.beyond_stroke.join("; ").replace([',', '\n', '"'], " ");
        let _ = writeln!(
            o,
            ",{},{:.3e},{err},{lim},{beyond}",
            r.iterations, r.residual
        );
    }
    o
}

/// Sensitivities of the design-position geometry to every hardpoint
/// coordinate of a section.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityReport {
    /// Section.
    pub section: String,
    /// Metric names with units per mm of hardpoint movement.
    pub metrics: Vec<String>,
    /// Metric values at the design position.
    pub values: Vec<f64>,
    /// One row per hardpoint coordinate: (`name.x`, derivatives).
    pub rows: Vec<(String, Vec<f64>)>,
}

/// Moves hardpoint `base` (both sides when mirrored) by `d` (m) and updates
/// every joint, axis, mount and wheel centre that uses it.
fn move_hardpoint(s: &mut Section, base: &str, d: nalgebra::Vector3<f64>) {
    let targets: Vec<(String, nalgebra::Vector3<f64>)> = if s.hardpoints.contains_key(base) {
        vec![(base.to_string(), d)]
    } else {
        vec![
            (format!("{base}_l"), d),
            (format!("{base}_r"), nalgebra::Vector3::new(d.x, -d.y, d.z)),
        ]
    };
    for (name, delta) in &targets {
        if let Some(p) = s.hardpoints.get_mut(name) {
            *p += delta;
        }
    }
    let hp = s.hardpoints.clone();
    for j in &mut s.joints {
        if let Some(p) = hp.get(&j.at) {
            j.location_m = *p;
        }
        if let (Some(to), Some(at)) = (&j.axis_to, hp.get(&j.at))
            && let Some(q) = hp.get(to)
            && (q - at).norm() > 1e-12
        {
            j.axis = Some(nalgebra::Unit::new_normalize(q - at));
        }
    }
    for w in &mut s.wheels {
        if let Some(p) = hp.get(&w.center) {
            w.center_m = *p;
        }
    }
    for m in s
        .springs
        .iter_mut()
        .flat_map(|x| [&mut x.from, &mut x.to])
        .chain(s.dampers.iter_mut().flat_map(|x| [&mut x.from, &mut x.to]))
    {
        if let Some(p) = hp.get(&m.point) {
            m.position_m = *p;
        }
    }
}

/// The drivers of `roles` for a (perturbed) linkage, at the design values.
fn design_input(l: &Linkage, s: &Section, roles: &[Role]) -> Option<PoseInput> {
    let mut drivers = Vec::new();
    for r in roles {
        drivers.push(match r {
            Role::Steer => {
                let joint = l.joint(&s.steering.as_ref()?.joint)?;
                // The driver follows the joint kind: a rack's travel, a
                // handlebar's angle (an angle driver on a prismatic joint
                // left the rack free: "singular Jacobian", issue 17).
                Driver::design_of(l, joint)
            }
            Role::Travel(w) => {
                let wh = &l.wheels[l.wheel(w)?.0];
                Driver::PointHeight {
                    body: wh.body,
                    point: wh.center,
                    z_m: wh.center.z,
                }
            }
            Role::Hold(j) => Driver::JointAngle {
                joint: l.joint(j)?,
                angle_rad: 0.0,
            },
        });
    }
    Some(PoseInput { drivers })
}

/// Derivatives of the first wheel's geometry, the steer ratio and every
/// spring's velocity ratio with respect to each hardpoint coordinate (per mm),
/// at the design position, by implicit differentiation.
pub fn sensitivity(s: &Section) -> Result<SensitivityReport, String> {
    let st = setup(s)?;
    let roles = st.roles.clone();
    // Parameters: hardpoint base names (mirrored pairs once) × x, y, z.
    let mut bases: Vec<String> = Vec::new();
    for name in s.hardpoints.keys() {
        let base = match name.strip_suffix("_l").or_else(|| name.strip_suffix("_r")) {
            Some(b)
                if s.hardpoints.contains_key(&format!("{b}_l"))
                    && s.hardpoints.contains_key(&format!("{b}_r")) =>
            {
                b.to_string()
            }
            _ => name.clone(),
        };
        if !bases.contains(&base) {
            bases.push(base);
        }
    }
    let theta = vec![0.0; 3 * bases.len()];
    let build = |t: &[f64]| -> Option<(Linkage, PoseInput)> {
        let mut sec = s.clone();
        for (i, b) in bases.iter().enumerate() {
            let d = nalgebra::Vector3::new(t[3 * i], t[3 * i + 1], t[3 * i + 2]);
            if d.norm() > 0.0 {
                move_hardpoint(&mut sec, b, d);
            }
        }
        let l = Linkage::new(&linkage_spec(&sec)).ok()?;
        let inp = design_input(&l, &sec, &roles)?;
        Some((l, inp))
    };
    let w0 = WheelId(0);
    let mut names: Vec<String> = Vec::new();
    let mut fns: Vec<Box<Metric<'_>>> = Vec::new();
    let wname = st
        .linkage
        .wheels
        .first()
        .map(|w| w.name.clone())
        .unwrap_or_default();
    for (label, f) in [
        (
            "toe_deg",
            (|g: &metrics::WheelGeometry| g.toe_rad * 180.0 / std::f64::consts::PI)
                as fn(&metrics::WheelGeometry) -> f64,
        ),
        ("camber_deg", |g| {
            g.camber_rad * 180.0 / std::f64::consts::PI
        }),
        ("caster_deg", |g| {
            g.caster_rad * 180.0 / std::f64::consts::PI
        }),
        ("kpi_deg", |g| g.kpi_rad * 180.0 / std::f64::consts::PI),
        ("ground_trail_mm", |g| g.ground_trail_m * 1e3),
        ("scrub_mm", |g| g.scrub_radius_m * 1e3),
    ] {
        // Caster, kingpin inclination, trail and scrub are angles and
        // distances of a steering axis: a section that does not steer (the
        // rear swing arm) has none, and the carrier's pivot taken for one
        // gave "caster 90000 °/mm" (issue 18).
        let steering_metric = !matches!(label, "toe_deg" | "camber_deg");
        if steering_metric && !roles.contains(&Role::Steer) {
            continue;
        }
        names.push(format!("{wname}.{label}"));
        fns.push(Box::new(move |l: &Linkage, _: &PoseInput, p: &Pose| {
            f(&metrics::wheel_geometry(l, p, w0))
        }));
    }
    if let Some(k) = roles.iter().position(|r| *r == Role::Steer) {
        // Wheel rad per rad of handlebar, or per m of rack travel.
        names.push(if st.rack() {
            format!("{wname}.steer_ratio_rad_per_m")
        } else {
            format!("{wname}.steer_ratio")
        });
        fns.push(Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
            let mut w = vec![0.0; inp.drivers.len()];
            w[k] = 1.0;
            tangent(l, inp, p, &w).map_or(f64::NAN, |dq| {
                derivative_along(p, &dq, &|q| metrics::wheel_geometry(l, q, w0).steer_rad)
            })
        }));
    }
    if let Some(k) = roles.iter().position(|r| *r == Role::Travel(wname.clone())) {
        names.push(format!("{wname}.camber_gain_deg_per_m"));
        fns.push(Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
            let mut w = vec![0.0; inp.drivers.len()];
            w[k] = 1.0;
            tangent(l, inp, p, &w).map_or(f64::NAN, |dq| {
                derivative_along(p, &dq, &|q| metrics::wheel_geometry(l, q, w0).camber_rad)
                    .to_degrees()
            })
        }));
    }
    if let Some(k) = roles.iter().position(|r| *r == Role::Travel(wname.clone())) {
        names.push(format!("{wname}.bump_steer_deg_per_m"));
        fns.push(Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
            let mut w = vec![0.0; inp.drivers.len()];
            w[k] = 1.0;
            tangent(l, inp, p, &w).map_or(f64::NAN, |dq| {
                derivative_along(p, &dq, &|q| metrics::wheel_geometry(l, q, w0).steer_rad)
                    .to_degrees()
            })
        }));
    }
    let travel_w: Vec<f64> = roles
        .iter()
        .map(|r| {
            if matches!(r, Role::Travel(_)) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    for sp in &s.springs {
        let (from, to) = (format!("{}.from", sp.name), format!("{}.to", sp.name));
        let tw = travel_w.clone();
        names.push(format!("{}.velocity_ratio", sp.name));
        fns.push(Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
            let (Some(a), Some(b)) = (marker(l, &from), marker(l, &to)) else {
                return f64::NAN;
            };
            tangent(l, inp, p, &tw).map_or(f64::NAN, |dq| {
                -1.0 / derivative_along(p, &dq, &|q| {
                    metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
                })
            })
        }));
    }
    let design = Pose::design(&st.linkage);
    let (l0, i0) = build(&theta).ok_or("cannot build the design linkage")?;
    let values: Vec<f64> = fns.iter().map(|f| f(&l0, &i0, &design)).collect();
    let refs: Vec<&Metric<'_>> = fns.iter().map(|f| f.as_ref()).collect();
    let m = trike_kinematics::solve::parameter_sensitivity(&build, &theta, &design, &refs, 1e-6)
        .ok_or_else(|| format!("[{}]: singular Jacobian at the design position", s.id.key()))?;
    let mut rows = Vec::new();
    for (i, b) in bases.iter().enumerate() {
        for (c, axis) in ["x", "y", "z"].iter().enumerate() {
            // Per mm of hardpoint movement: the parameters are in metres.
            rows.push((
                format!("{b}.{axis}"),
                (0..fns.len()).map(|k| m[(3 * i + c, k)] * 1e-3).collect(),
            ));
        }
    }
    Ok(SensitivityReport {
        section: s.id.key().to_string(),
        metrics: names,
        values,
        rows,
    })
}

/// Renders a sensitivity table: rows are hardpoint coordinates, columns the
/// metrics (change per mm of movement).
pub fn render_sensitivity(r: &SensitivityReport) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "[{}] sensitivity at the design position: change of each metric per +1 mm of hardpoint movement (mirrored hardpoints move on both sides)",
        r.section
    );
    let _ = write!(o, "{:<22}", "hardpoint");
    for m in &r.metrics {
        let _ = write!(o, " {m:>24}");
    }
    let _ = writeln!(o);
    let _ = write!(o, "{:<22}", "(value)");
    for v in &r.values {
        let _ = write!(o, " {v:>24.5}");
    }
    let _ = writeln!(o);
    for (name, d) in &r.rows {
        if d.iter().all(|x| x.abs() < 1e-12) {
            continue;
        }
        let _ = write!(o, "{name:<22}");
        for v in d {
            let _ = write!(o, " {v:>24.6}");
        }
        let _ = writeln!(o);
    }
    o
}

/// SVG plots of a sweep: toe and camber against wheel travel (travel,
/// opposite, single sweeps), steer angle of each wheel against the handlebar
/// with the ideal (Ackermann) outer-wheel angle (steer sweeps), camber
/// against tilt (tilt sweeps). Returns (file stem suffix, SVG) pairs.
pub fn sweep_plots(
    s: &Section,
    kind: SweepKind,
    rows: &[SweepRow],
    rear_contact_x_m: f64,
) -> Vec<(String, String)> {
    use crate::plot::{Series, line_plot};
    let names: Vec<String> = s.wheels.iter().map(|w| w.name.clone()).collect();
    let per_wheel =
        |x: &dyn Fn(&SweepRow, usize) -> f64, y: &dyn Fn(&WheelRow) -> f64| -> Vec<Series> {
            names
                .iter()
                .enumerate()
                .map(|(i, n)| Series {
                    name: n.clone(),
                    points: rows
                        .iter()
                        .map(|r| (x(r, i), r.wheels.as_ref().map_or(f64::NAN, |w| y(&w[i]))))
                        .collect(),
                    dashed: false,
                })
                .collect()
        };
    let travel = |r: &SweepRow, i: usize| r.travel_mm.get(i).copied().unwrap_or(f64::NAN);
    match kind {
        SweepKind::Travel | SweepKind::Opposite | SweepKind::Single => vec![
            (
                "toe".to_string(),
                line_plot(
                    &format!("[{}] toe vs wheel travel ({kind:?})", s.id.key()),
                    "wheel travel [mm]",
                    "toe-in [deg]",
                    &per_wheel(&travel, &|w| w.toe_deg),
                ),
            ),
            (
                "camber".to_string(),
                line_plot(
                    &format!("[{}] camber vs wheel travel ({kind:?})", s.id.key()),
                    "wheel travel [mm]",
                    "camber [deg]",
                    &per_wheel(&travel, &|w| w.camber_deg),
                ),
            ),
        ],
        SweepKind::Steer => {
            let mut series = per_wheel(&|r, _| r.steer_input, &|w| w.steer_deg);
            if names.len() == 2 {
                // Ideal outer angle for the inner wheel's angle: cot δo − cot δi = t/L.
                let ideal: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|r| {
                        let w = r.wheels.as_ref()?;
                        let (l, rr) = (&w[0], &w[1]);
                        let wb =
                            0.5 * (l.contact_mm[0] + rr.contact_mm[0]) - rear_contact_x_m * 1e3;
                        let track = (l.contact_mm[1] - rr.contact_mm[1]).abs();
                        let inner = if r.steer_input >= 0.0 {
                            l.steer_deg
                        } else {
                            rr.steer_deg
                        };
                        if inner.abs() < 1e-6 {
                            return Some((r.steer_input, 0.0));
                        }
                        let di = inner.abs().to_radians();
                        let o = (1.0 / (1.0 / di.tan() + track / wb)).atan().to_degrees();
                        Some((r.steer_input, o * inner.signum()))
                    })
                    .collect();
                series.push(Series {
                    name: "ideal outer (Ackermann)".into(),
                    points: ideal,
                    dashed: true,
                });
            }
            let rack = s.steering.as_ref().is_some_and(|x| x.rack_lock_m.is_some());
            vec![(
                "steer".to_string(),
                line_plot(
                    &format!(
                        "[{}] wheel steer vs {}",
                        s.id.key(),
                        if rack { "rack travel" } else { "handlebar" }
                    ),
                    if rack {
                        "rack travel [mm]"
                    } else {
                        "handlebar angle [deg]"
                    },
                    "wheel steer [deg]",
                    &series,
                ),
            )]
        }
        SweepKind::Tilt => vec![(
            "camber".to_string(),
            line_plot(
                &format!("[{}] camber (relative to the body) vs tilt", s.id.key()),
                "body tilt [deg]",
                "camber [deg]",
                &per_wheel(&|r, _| r.tilt_deg, &|w| w.camber_deg),
            ),
        )],
        SweepKind::Grid => Vec::new(),
    }
}

/// The smallest separation of a clearance pair over the kinematic envelope.
#[derive(Debug, Clone, Serialize)]
pub struct ClearanceRow {
    /// The two parts.
    pub parts: [String; 2],
    /// Required gap, mm.
    pub min_required_mm: f64,
    /// Smallest separation found, mm (None when it could not be computed).
    pub min_found_mm: Option<f64>,
    /// Where: handlebar angle (deg) of that pose (handlebar steering; 0
    /// without steering; absent for a rack).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_handlebar_deg: Option<f64>,
    /// Where: rack travel (mm) of that pose (rack steering only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_rack_mm: Option<f64>,
    /// Wheel travel of that pose, mm (all wheels of the section together).
    pub at_travel_mm: f64,
    /// Poses examined.
    pub poses: usize,
    /// `ok`, `too close`, `interference` or the reason it was not computed.
    pub verdict: String,
}

fn collider(
    v: &Vehicle,
    l: &Linkage,
    part: &str,
) -> Result<trike_kinematics::clearance::Collider, String> {
    use trike_kinematics::clearance::{Collider, ShapeSpec};
    let p = v
        .parts
        .iter()
        .find(|p| p.name == part)
        .ok_or_else(|| format!("unknown part `{part}`"))?;
    let body = l
        .body(&p.link)
        .ok_or_else(|| format!("part `{part}` is on link `{}`, which the kinematics reduced away (S–S link or S–P–S dyad) or which is in the other section", p.link))?;
    let shape = match p
        .collision
        .as_ref()
        .ok_or_else(|| format!("part `{part}` has no collision shape"))?
    {
        crate::spec::Collision::Box {
            center,
            half_extents,
        } => ShapeSpec::Box {
            center: *center,
            half_extents: *half_extents,
        },
        crate::spec::Collision::Capsule { a, b, radius } => ShapeSpec::Capsule {
            a: *a,
            b: *b,
            radius: *radius,
        },
        crate::spec::Collision::Hull(points) => ShapeSpec::Hull {
            points: points.clone(),
        },
    };
    Ok(Collider {
        name: part.to_string(),
        body,
        shape,
    })
}

/// Checks every `[[clearances]]` pair over a travel × handlebar envelope of
/// the section its parts move with (21 travels over ± stroke × 11 handlebar
/// angles over ± lock; travel only without steering). A pair that cannot be
/// placed is reported with the reason and the others go on.
pub fn clearances(v: &Vehicle) -> Vec<ClearanceRow> {
    let mut out = Vec::new();
    for c in &v.clearances {
        let mut row = ClearanceRow {
            parts: c.parts.clone(),
            min_required_mm: c.min_m * 1e3,
            min_found_mm: None,
            at_handlebar_deg: Some(0.0),
            at_rack_mm: None,
            at_travel_mm: 0.0,
            poses: 0,
            verdict: String::new(),
        };
        let section_of = |name: &str| {
            v.parts
                .iter()
                .find(|p| p.name == name)
                .and_then(|p| p.section)
        };
        let (sa, sb) = (section_of(&c.parts[0]), section_of(&c.parts[1]));
        let sec_id = match (sa, sb) {
            (Some(a), Some(b)) if a != b => {
                row.verdict = "parts move with different sections; not supported".into();
                out.push(row);
                continue;
            }
            (Some(a), _) | (None, Some(a)) => a,
            (None, None) => crate::spec::SectionId::Front,
        };
        let s = match sec_id {
            crate::spec::SectionId::Front => &v.front,
            crate::spec::SectionId::Rear => &v.rear,
        };
        let result = (|| -> Result<(f64, f64, f64, usize, bool), String> {
            let st = setup(s)?;
            let l = &st.linkage;
            let (a, b) = (collider(v, l, &c.parts[0])?, collider(v, l, &c.parts[1])?);
            let stroke = s.stroke_m.unwrap_or(0.03);
            let lock = if st.steers() {
                s.steering.as_ref().map_or(0.0, steer_lock)
            } else {
                0.0
            };
            let travels: Vec<f64> = (0..=20)
                .map(|i| -stroke + stroke * i as f64 / 10.0)
                .collect();
            let steers: Vec<f64> = if lock > 0.0 {
                (0..=10).map(|j| -lock + lock * j as f64 / 5.0).collect()
            } else {
                vec![0.0]
            };
            let mut best = (f64::INFINITY, 0.0, 0.0);
            let mut n = 0;
            for d in &steers {
                // Ramp the handlebar from straight ahead, then sweep travel.
                let ramp: Vec<PoseInput> = (1..=8)
                    .map(|k| st.input(d * k as f64 / 8.0, &all_travel(0.0)))
                    .collect();
                let start =
                    trike_kinematics::solve::sweep(l, &ramp, &SolverParams::default(), &|_| {
                        "ramp".into()
                    })
                    .pop()
                    .and_then(Result::ok)
                    .map_or_else(|| Pose::design(l), |p| p.pose);
                let inputs: Vec<PoseInput> = travels
                    .iter()
                    .map(|t| st.input(*d, &all_travel(*t)))
                    .collect();
                let up: Vec<PoseInput> = inputs[10..].to_vec();
                let down: Vec<PoseInput> = inputs[..=10].iter().rev().cloned().collect();
                for half in [up, down] {
                    for (k, r) in trike_kinematics::solve::sweep_from(
                        l,
                        &half,
                        &start,
                        &SolverParams::default(),
                        &|_| "clearance".into(),
                    )
                    .into_iter()
                    .enumerate()
                    {
                        let Ok(sol) = r else { continue };
                        let dist = trike_kinematics::clearance::separation(&sol.pose, &a, &b)
                            .map_err(|e| e.to_string())?;
                        n += 1;
                        if dist < best.0 {
                            let t = match &half[k].drivers.iter().find_map(|x| match x {
                                Driver::PointHeight { point, z_m, .. } => Some(z_m - point.z),
                                _ => None,
                            }) {
                                Some(t) => *t,
                                None => 0.0,
                            };
                            best = (dist, *d, t);
                        }
                    }
                }
            }
            Ok((best.0, best.1, best.2, n, st.rack()))
        })();
        match result {
            Ok((d, h, t, n, rack)) if n > 0 => {
                row.min_found_mm = Some(d * 1e3);
                row.at_handlebar_deg = (!rack).then(|| h.to_degrees());
                row.at_rack_mm = rack.then_some(h * 1e3);
                row.at_travel_mm = t * 1e3;
                row.poses = n;
                row.verdict = if d <= 0.0 {
                    "interference".into()
                } else if d < c.min_m {
                    "too close".into()
                } else {
                    "ok".into()
                };
            }
            Ok(_) => row.verdict = "no pose of the envelope could be solved".into(),
            Err(e) => row.verdict = e,
        }
        out.push(row);
    }
    out
}

/// Velocity ratio of a spring or damper (by element name) over parallel
/// travel of every wheel of the section: samples (wheel travel m, VR) at 13
/// points over ± stroke, each from the tangent of the solved linkage.
pub fn velocity_ratio_curve(s: &Section, element: &str) -> Result<Vec<(f64, f64)>, String> {
    let st = setup(s)?;
    let l = &st.linkage;
    let names: Vec<String> = l.wheels.iter().map(|w| w.name.clone()).collect();
    if names.is_empty()
        || !names
            .iter()
            .all(|n| st.roles.contains(&Role::Travel(n.clone())))
    {
        return Err(format!(
            "[{}]: the wheels' travels are not all independent driven coordinates, so parallel travel is not defined",
            s.id.key()
        ));
    }
    let (a, b) = match (
        marker(l, &format!("{element}.from")),
        marker(l, &format!("{element}.to")),
    ) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(format!("no element `{element}` in [{}]", s.id.key())),
    };
    let weights: Vec<f64> = st
        .roles
        .iter()
        .map(|r| {
            if matches!(r, Role::Travel(_)) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let stroke = s
        .stroke_m
        .ok_or_else(|| format!("[{}] has no stroke_mm", s.id.key()))?;
    let xs: Vec<f64> = (0..=12)
        .map(|i| -stroke + stroke * i as f64 / 6.0)
        .collect();
    let mut out = vec![(0.0, f64::NAN); xs.len()];
    for half in [(6..xs.len()).collect::<Vec<_>>(), (0..=6).rev().collect()] {
        let inputs: Vec<PoseInput> = half
            .iter()
            .map(|i| st.input(0.0, &all_travel(xs[*i])))
            .collect();
        for (k, r) in trike_kinematics::solve::sweep(l, &inputs, &SolverParams::default(), &|_| {
            format!("{} VR sweep", s.id.key())
        })
        .into_iter()
        .enumerate()
        {
            let sol = r.map_err(|e| e.to_string())?;
            let dq = tangent(l, &inputs[k], &sol.pose, &weights)
                .ok_or("singular linkage at a VR pose")?;
            let dl = derivative_along(&sol.pose, &dq, &|q| {
                metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
            });
            if dl.abs() < 1e-12 {
                return Err(format!("`{element}` does not change length with travel"));
            }
            out[half[k]] = (xs[half[k]], -1.0 / dl);
        }
    }
    Ok(out)
}
