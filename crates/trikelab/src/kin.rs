//! Lowering of a vehicle-file section into the kinematics crate's
//! TOML-free description ([`trike_kinematics::analysis::Mechanism`]) and
//! the rig built from it ([`setup`]); the mobility rule of the file format
//! ([`mobility_check`], a validation rule).
//!
//! The analyses themselves live in `trike_kinematics::analysis`; the
//! library API asks for them through [`crate::Vehicle`]
//! ([`crate::vehicle::kinematics`]), which lowers each section once. The
//! functions at the end of this module ([`analyse`], [`run_sweep_with`],
//! [`sensitivity`], [`velocity_ratio_curve`]) are the same
//! analyses on a bare [`Vehicle`] or [`Section`], lowering afresh at each
//! call: for callers that hold no [`crate::Vehicle`].

use crate::spec::{BODY, Section, SectionId, Vehicle};
use crate::vehicle::kinematics as vk;
use std::path::Path;
use std::sync::Arc;
use trike_kinematics::analysis::{self as ka, Mechanism, Rig};
use trike_kinematics::linkage::{
    JointKind, JointSpec, Linkage, LinkageSpec, MarkerSpec, WheelSpec,
};
use trike_kinematics::solve::{Driver, Pose, driven_rank, numeric_mobility};

pub use crate::render::kinematics::{render_sensitivity, render_text, sweep_csv, sweep_plots};
pub use crate::vehicle::kinematics::{
    InstantCentreRow, KinematicsReport, LockRow, MAX_SWEEP_POSES, RateRow, RatioRow, Role,
    RollCentre, RollCentreRow, SectionKinematics, SensitivityReport, SideViewRow, SweepKind,
    SweepRanges, SweepRow, WheelRow, steer_report_value,
};
pub use trike_kinematics::analysis::steer_label;

/// A section ready to solve: its linkage with the driven coordinates chosen
/// (see [`Rig`]).
pub type Setup = Rig;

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

/// The TOML-free description of a section's mechanism: its linkage spec,
/// steering (lock in the unit of the steering joint), `[[limits]]`, stroke,
/// springs and dampers, and the hardpoint each point comes from.
pub fn mechanism(s: &Section) -> Mechanism {
    let mounts = s
        .springs
        .iter()
        .flat_map(|x| [&x.from, &x.to])
        .chain(s.dampers.iter().flat_map(|x| [&x.from, &x.to]));
    Mechanism {
        name: s.id.key().to_string(),
        linkage: linkage_spec(s),
        axle: if s.id == SectionId::Front {
            ka::Axle::Front
        } else {
            ka::Axle::Rear
        },
        steering: s.steering.as_ref().map(|st| ka::Steering {
            joint: st.joint.clone(),
            lock: steer_lock(st),
        }),
        limits: s
            .limits
            .iter()
            .map(|l| ka::JointLimit {
                joint: l.joint.clone(),
                min: l.min,
                max: l.max,
            })
            .collect(),
        stroke_m: s.stroke_m,
        elements: s
            .springs
            .iter()
            .map(|x| (&x.name, true))
            .chain(s.dampers.iter().map(|x| (&x.name, false)))
            .map(|(name, spring)| ka::Element {
                name: name.clone(),
                spring,
            })
            .collect(),
        hardpoints: ka::Hardpoints {
            points: s.hardpoints.iter().map(|(k, p)| (k.clone(), *p)).collect(),
            joints: s
                .joints
                .iter()
                .map(|j| (Some(j.at.clone()), j.axis_to.clone()))
                .collect(),
            wheels: s.wheels.iter().map(|w| Some(w.center.clone())).collect(),
            markers: mounts.map(|m| Some(m.point.clone())).collect(),
        },
    }
}

/// Builds the linkage of a section and chooses its drivers (the order of
/// [`Rig`]); the error names the section.
pub fn setup(s: &Section) -> Result<Setup, String> {
    Rig::new(mechanism(s)).map_err(|e| e.to_string())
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
    let Ok(base) = driven_rank(&linkage, &[], &design) else {
        return whole(format!(
            "[{key}] mechanism: the closure Jacobian is not finite"
        ));
    };
    let mut r = Ranker {
        linkage: &linkage,
        design,
        base,
        drivers: Vec::new(),
    };
    let mut out = missing_freedoms(s, &mut r);
    let intended = r.drivers.len();
    if mobility > intended {
        extra_freedoms(key, &mut r, (mobility, intended), &mut out);
    }
    out
}

/// Drivers added one at a time, each kept when it raises the rank of the
/// driven Jacobian at the design position.
struct Ranker<'a> {
    linkage: &'a Linkage,
    design: Pose,
    base: usize,
    drivers: Vec<Driver>,
}

impl Ranker<'_> {
    fn try_add(&mut self, d: Driver) -> bool {
        let mut trial = self.drivers.clone();
        trial.push(d);
        match driven_rank(self.linkage, &trial, &self.design) {
            Ok(r) if r > self.base + self.drivers.len() => {
                self.drivers = trial;
                true
            }
            _ => false,
        }
    }
}

/// The freedoms the roles imply that the mechanism locks (steering, the
/// travel of each suspended wheel); the `[[limits]]` joints are added as
/// intended freedoms.
fn missing_freedoms(s: &Section, r: &mut Ranker<'_>) -> Vec<MobilityProblem> {
    let key = s.id.key();
    let linkage = r.linkage;
    let mut out = Vec::new();
    if let Some(st) = &s.steering
        && let Some(j) = linkage.joint(&st.joint)
        && !r.try_add(Driver::design_of(linkage, j))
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
        if !r.try_add(d) {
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
            let _ = r.try_add(Driver::design_of(linkage, j));
        }
    }
    out
}

/// Names the `mobility − intended` extra freedoms: by the joints that move
/// in them (slides of cylindrical and prismatic joints first — a pivot made
/// cylindrical frees its slide — then joint angles), then by the links whose
/// own motion is free, then as a count.
fn extra_freedoms(
    key: &str,
    r: &mut Ranker<'_>,
    (mobility, intended): (usize, usize),
    out: &mut Vec<MobilityProblem>,
) {
    let extra = mobility - intended;
    let mut named = 0;
    let joints = &r.linkage.joints;
    let slides = joints
        .iter()
        .enumerate()
        .filter(|(_, j)| matches!(j.kind, JointKind::Cylindrical | JointKind::Prismatic));
    let angles = joints
        .iter()
        .enumerate()
        .filter(|(_, j)| matches!(j.kind, JointKind::Cylindrical | JointKind::Revolute));
    let candidates: Vec<(usize, String, bool)> = slides
        .map(|(k, j)| (k, j.name.clone(), true))
        .chain(angles.map(|(k, j)| (k, j.name.clone(), false)))
        .collect();
    for (k, name, slide) in candidates {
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
        if r.try_add(d) {
            named += 1;
            out.push(extra_problem(key, &name, what, extra));
        }
    }
    if named < extra {
        // Freedoms no lower-pair joint carries (spherical joints only):
        // name the links whose own motion is free.
        extra_links(key, r, (mobility, intended), &mut named, out);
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

/// Names the links whose own motion is free (a point of the link along
/// each axis raises the rank).
fn extra_links(
    key: &str,
    r: &mut Ranker<'_>,
    (mobility, intended): (usize, usize),
    named: &mut usize,
    out: &mut Vec<MobilityProblem>,
) {
    let extra = mobility - intended;
    let bodies = r.linkage.bodies.clone();
    for (b, name) in bodies.iter().enumerate().skip(1) {
        if *named == extra {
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
            if r.try_add(d) {
                moved = true;
                *named += 1;
                if *named == extra {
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

fn extra_problem(key: &str, joint: &str, what: &str, extra: usize) -> MobilityProblem {
    MobilityProblem {
        at: MobilityAt::Joint(joint.to_string()),
        message: format!(
            "[{key}] extra freedom: joint `{joint}` {what} with the steering and every wheel held ({extra} freedom(s) more than the roles imply: steering, one travel per suspended wheel, the [[limits]] joints); declare an intended one with a [[{key}.limits]] entry"
        ),
    }
}

fn lowered(s: &Section) -> Result<Arc<Rig>, crate::ApiError> {
    vk::lower(Path::new(""), s)
}

/// Analyses every section with a mechanism (lowering each afresh; see
/// [`crate::Vehicle::kinematics`]).
pub fn analyse(v: &Vehicle) -> Result<KinematicsReport, String> {
    vk::analyse_with(v, Path::new(""), &lowered).map_err(|e| vk::message(&e))
}

/// Runs a sweep of one section with the default ranges of its kind.
pub fn run_sweep(s: &Section, kind: SweepKind) -> Result<Vec<SweepRow>, String> {
    run_sweep_with(s, kind, &SweepRanges::default())
}

/// Runs a sweep of one section over given ranges (see
/// [`crate::Vehicle::sweep`]).
pub fn run_sweep_with(
    s: &Section,
    kind: SweepKind,
    ranges: &SweepRanges,
) -> Result<Vec<SweepRow>, String> {
    lowered(s)
        .and_then(|rig| vk::sweep_section(Path::new(""), s, &rig, kind, ranges))
        .map_err(|e| vk::message(&e))
}

/// Hardpoint sensitivities of one section (see
/// [`crate::Vehicle::sensitivity`]).
pub fn sensitivity(s: &Section) -> Result<SensitivityReport, String> {
    lowered(s)
        .and_then(|rig| vk::sensitivity_section(Path::new(""), s, &rig))
        .map_err(|e| vk::message(&e))
}

/// Velocity ratio of a spring or damper (by element name) over parallel
/// travel of every wheel of the section: samples (wheel travel m, VR) at 13
/// points over ± stroke ([`ka::envelope::velocity_ratio_curve`]).
pub fn velocity_ratio_curve(s: &Section, element: &str) -> Result<Vec<(f64, f64)>, String> {
    let rig = setup(s)?;
    ka::envelope::velocity_ratio_curve(&rig, element).map_err(|e| e.to_string())
}
